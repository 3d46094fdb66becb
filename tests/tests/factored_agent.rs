//! The factored agent Cuprite flies: its belief is the exact posterior, its checkpoints resume
//! it bit for bit, and a checkpoint of the other belief kind is refused by name.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, AgentError, FactoredShmAgent, ShmAgent};
use shm_core::belief::FactoredProblem;
use shm_core::checkpoint::CheckpointError;
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::Problem;
use shm_core::rng::rng_from_seed;
use shm_scenarios::cuprite::{
    Cuprite, CupriteModel, BUDGET, CHLORITE, EPSILON, NUM_CLASSES, NUM_ROCKS, PRIOR, SENSE_BASE,
};

type Factored = FactoredShmAgent<Cuprite, NUM_ROCKS, NUM_CLASSES, 2048, 512>;
type Particles = ShmAgent<Cuprite, 64, 2048, 512>;

const TAG: u32 = 0xC0FF_EE00;

fn cuprite() -> Cuprite {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    let model = CupriteModel::from_blob(&std::fs::read(path).unwrap()).unwrap();
    Cuprite::new(&model, 7).unwrap()
}

fn config() -> (SearchConfig, Budget) {
    (
        SearchConfig {
            ucb_c: 5.0,
            epsilon: EPSILON,
            ..SearchConfig::DEFAULT
        },
        Budget::new(200, BUDGET.into()),
    )
}

fn big_stack(f: fn()) {
    shm_tests::on_big_stack(f);
}

fn started(p: &Cuprite, seed: u64) -> Box<Factored> {
    let mut a: Box<Factored> = Box::new(Agent::new(ShmBranching));
    let (c, b) = config();
    a.configure(c, b).unwrap();
    a.start(p, seed, p.initial_state(&[0; NUM_ROCKS])).unwrap();
    a
}

/// Runs `steps` real steps of the agent against the truth drawn from `world_seed`; returns the
/// actions and the marginal bits after each step.
fn run(p: &Cuprite, a: &mut Factored, world_seed: u64, steps: usize) -> Vec<(u8, Vec<u32>)> {
    let mut world = rng_from_seed(world_seed);
    let mut s = p.sample_initial(&mut world);
    let mut out = Vec::new();
    for _ in 0..steps {
        if p.is_terminal(&s) {
            break;
        }
        let d = a.decide(p, &mut NoTicks).unwrap();
        let st = p.step(&s, d.action, &mut world);
        let o = if p.is_sensing(d.action) {
            p.sample_observation(&st.state, d.action, &mut world)
        } else {
            p.null_observation()
        };
        a.observe(p, d.action, &o).unwrap();
        s = st.state;
        let bits = a
            .belief()
            .marginals()
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect();
        out.push((d.action, bits));
    }
    out
}

#[test]
fn the_factored_belief_is_bayes_rule_on_the_sensed_rock_only() {
    big_stack(|| {
        let p = cuprite();
        let mut a = started(&p, 3);
        assert_eq!(a.belief().marginals(), &[PRIOR; NUM_ROCKS]);
        // A reading of rock 4 from the start: only row 4 moves, to prior × likelihood / Z.
        let act = SENSE_BASE + 4;
        let s = *a.belief().observable();
        let next = p.step(&s, act, &mut rng_from_seed(0)).state;
        let o = p.sample_observation(
            &p.with_factors(&next, &[CHLORITE as u8; 10]),
            act,
            &mut rng_from_seed(9),
        );
        let mut ll = [0.0f32; NUM_CLASSES];
        assert_eq!(p.factor_log_likelihoods(&o, &next, act, &mut ll), Some(4));
        a.observe(&p, act, &o).unwrap();
        let max = ll.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let w: Vec<f64> = (0..NUM_CLASSES)
            .map(|k| f64::from(PRIOR[k]) * f64::from(ll[k] - max).exp())
            .collect();
        let z: f64 = w.iter().sum();
        for (i, row) in a.belief().marginals().iter().enumerate() {
            for (k, &m) in row.iter().enumerate() {
                let want = if i == 4 {
                    w[k] / z
                } else {
                    f64::from(PRIOR[k])
                };
                assert!(
                    (f64::from(m) - want).abs() < 1e-5,
                    "rock {i} class {k}: {m} vs {want}"
                );
            }
        }
    });
}

#[test]
fn a_factored_checkpoint_resumes_the_mission_bit_for_bit() {
    big_stack(|| {
        let p = cuprite();
        let mut a = started(&p, 5);
        let _ = run(&p, &mut a, 11, 6);
        let mut buf = [0u8; 1024];
        let n = a.save(TAG, None, &mut buf).unwrap();
        assert!(
            n <= shm_core::checkpoint::max_len_factored(
                shm_scenarios::cuprite::CupriteState::MAX_ENCODED_LEN,
                NUM_ROCKS,
                NUM_CLASSES
            )
        );
        let mut b: Box<Factored> = Box::new(Agent::new(ShmBranching));
        let (c, bu) = config();
        b.configure(c, bu).unwrap();
        assert_eq!(b.load(&p, TAG, &buf[..n]).unwrap(), None);
        assert_eq!(b.steps(), a.steps());
        assert_eq!(run(&p, &mut a, 12, 20), run(&p, &mut b, 12, 20));
    });
}

#[test]
fn a_checkpoint_of_the_other_belief_kind_is_refused_and_changes_nothing() {
    big_stack(|| {
        let p = cuprite();
        let (c, bu) = config();
        // Factored checkpoint into a particle agent.
        let f = started(&p, 5);
        let mut buf = [0u8; 4096];
        let n = f.save(TAG, None, &mut buf).unwrap();
        let mut pa: Box<Particles> = Box::new(Agent::new(ShmBranching));
        pa.configure(c, bu).unwrap();
        pa.start(2, 64, |r| p.sample_initial(r)).unwrap();
        let before = pa.belief().clone();
        assert_eq!(
            pa.load(&p, TAG, &buf[..n]),
            Err(AgentError::Checkpoint(CheckpointError::OtherBelief))
        );
        assert_eq!(pa.belief().states(), before.states());
        // Particle checkpoint into a factored agent.
        let n = pa.save(TAG, None, &mut buf).unwrap();
        let mut fa = started(&p, 6);
        let marg = *fa.belief().marginals();
        assert_eq!(
            fa.load(&p, TAG, &buf[..n]),
            Err(AgentError::Checkpoint(CheckpointError::OtherBelief))
        );
        assert_eq!(fa.belief().marginals(), &marg);
    });
}

#[test]
fn a_factored_checkpoint_with_bad_marginals_is_refused() {
    big_stack(|| {
        let p = cuprite();
        let a = started(&p, 5);
        let mut buf = [0u8; 1024];
        let n = a.save(TAG, None, &mut buf).unwrap();
        // The last 200 payload bytes before the CRC are the 50 marginals (f32 LE). Make the
        // first one of the last rock 2.0 and fix the frame's CRC so that only the numbers are bad.
        let first = n - 4 - 4 * NUM_ROCKS * NUM_CLASSES + 4 * (NUM_ROCKS - 1) * NUM_CLASSES;
        buf[first..first + 4].copy_from_slice(&2.0f32.to_le_bytes());
        let crc = shm_core::codec::crc32(&buf[..n - 4]);
        buf[n - 4..n].copy_from_slice(&crc.to_le_bytes());
        let mut b = started(&p, 8);
        let marg = *b.belief().marginals();
        assert_eq!(
            b.load(&p, TAG, &buf[..n]),
            Err(AgentError::Checkpoint(CheckpointError::BadWeights))
        );
        assert_eq!(b.belief().marginals(), &marg);
    });
}
