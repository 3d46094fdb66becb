//! The hierarchical agent Cuprite flies: a reading at one rock moves every other rock through
//! P(h), its checkpoints resume it bit for bit, a factored checkpoint is refused by name, and
//! the hypothesis study's two objectives plan differently from the same belief.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, AgentError, FactoredShmAgent, HierarchicalShmAgent};
use shm_core::checkpoint::CheckpointError;
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::Problem;
use shm_core::rng::rng_from_seed;
use shm_scenarios::cuprite::{
    Cuprite, CupriteModel, CupriteRewards, CupriteState, Objective, BUDGET, CHLORITE, EPSILON,
    HYPOTHESIS_PRIOR, NUM_CLASSES, NUM_HYPOTHESES, NUM_ROCKS, SENSE_BASE,
};

type Hier = HierarchicalShmAgent<Cuprite, NUM_HYPOTHESES, NUM_ROCKS, NUM_CLASSES, 2048, 512>;
type Factored = FactoredShmAgent<Cuprite, NUM_ROCKS, NUM_CLASSES, 2048, 512>;

const TAG: u32 = 0xC0FF_EE01;

fn cuprite(objective: Objective) -> Cuprite {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    let model = CupriteModel::from_blob(&std::fs::read(path).unwrap()).unwrap();
    Cuprite::new(&model, 7)
        .unwrap()
        .with_rewards(CupriteRewards {
            objective,
            ..CupriteRewards::DEFAULT
        })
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

fn started(p: &Cuprite, seed: u64) -> Box<Hier> {
    let mut a: Box<Hier> = Box::new(Agent::new(ShmBranching));
    let (c, b) = config();
    a.configure(c, b).unwrap();
    a.start(p, seed, p.initial_state(&[0; NUM_ROCKS])).unwrap();
    a
}

/// Runs `steps` steps against the SHM-drawn world of `world_seed`; returns each action with
/// the bits of P(h) after it.
fn run(p: &Cuprite, a: &mut Hier, world_seed: u64, steps: usize) -> Vec<(u8, Vec<u32>)> {
    let mut world = rng_from_seed(world_seed);
    let (_, mut s) = p.sample_from_hypotheses(&mut world);
    let mut out = Vec::new();
    for _ in 0..steps {
        if p.is_terminal(&s) {
            break;
        }
        let d = a.decide(p, &mut NoTicks).unwrap();
        let st = p.step(&s, d.action, &mut world);
        let o = if p.is_sensing(d.action) && p.senses(&s, d.action) {
            p.sample_observation(&st.state, d.action, &mut world)
        } else {
            p.null_observation()
        };
        a.observe(p, d.action, &o).unwrap();
        s = st.state;
        let bits = a
            .hypothesis_posterior()
            .iter()
            .map(|x| x.to_bits())
            .collect();
        out.push((d.action, bits));
    }
    out
}

#[test]
fn a_chlorite_reading_raises_every_other_rocks_chlorite_through_h() {
    shm_tests::on_big_stack(|| {
        let p = cuprite(Objective::Minerals);
        let a = started(&p, 3);
        assert_eq!(a.hypothesis_posterior(), &HYPOTHESIS_PRIOR);
        let before: Vec<f32> = (0..NUM_ROCKS)
            .map(|i| a.belief().probability(i, CHLORITE))
            .collect();
        // A close reading of rock 4 standing on it, in a world where it is chlorite.
        let act = SENSE_BASE + 4;
        let mut s: CupriteState = *a.belief().observable();
        s.rover = p.rock(4);
        let mut b: Box<Hier> = Box::new(Agent::new(ShmBranching));
        let (c, bu) = config();
        b.configure(c, bu).unwrap();
        b.start(&p, 3, s).unwrap();
        let next = p.step(&s, act, &mut rng_from_seed(0)).state;
        let truth = shm_core::belief::FactoredProblem::with_factors(&p, &next, &[0; NUM_ROCKS]);
        let o = p.sample_observation(&truth, act, &mut rng_from_seed(2));
        b.observe(&p, act, &o).unwrap();
        assert!(
            b.hypothesis_posterior()[0] > 0.7,
            "{:?}",
            b.hypothesis_posterior()
        );
        for (i, &b0) in before.iter().enumerate().filter(|&(i, _)| i != 4) {
            let after = b.belief().probability(i, CHLORITE);
            assert!(after > b0 + 0.02, "rock {i}: {b0} → {after}");
        }
        drop(a);
    });
}

#[test]
fn a_hierarchical_checkpoint_resumes_the_mission_bit_for_bit() {
    shm_tests::on_big_stack(|| {
        let p = cuprite(Objective::Hypotheses);
        let mut a = started(&p, 5);
        let _ = run(&p, &mut a, 11, 6);
        let mut buf = [0u8; 1024];
        let n = a.save(TAG, None, &mut buf).unwrap();
        assert!(
            n <= shm_core::checkpoint::max_len_hierarchical(
                CupriteState::MAX_ENCODED_LEN,
                NUM_HYPOTHESES,
                NUM_ROCKS,
                NUM_CLASSES
            )
        );
        let mut b: Box<Hier> = Box::new(Agent::new(ShmBranching));
        let (c, bu) = config();
        b.configure(c, bu).unwrap();
        assert_eq!(b.load(&p, TAG, &buf[..n]).unwrap(), None);
        assert_eq!(b.steps(), a.steps());
        assert_eq!(b.hypothesis_posterior(), a.hypothesis_posterior());
        assert_eq!(run(&p, &mut a, 12, 20), run(&p, &mut b, 12, 20));
    });
}

#[test]
fn a_factored_checkpoint_is_refused_by_the_hierarchical_agent_and_the_other_way_round() {
    shm_tests::on_big_stack(|| {
        let p = cuprite(Objective::Minerals);
        let (c, bu) = config();
        let mut f: Box<Factored> = Box::new(Agent::new(ShmBranching));
        f.configure(c, bu).unwrap();
        f.start(&p, 5, p.initial_state(&[0; NUM_ROCKS])).unwrap();
        let mut buf = [0u8; 1024];
        let n = f.save(TAG, None, &mut buf).unwrap();
        let mut h = started(&p, 6);
        let _ = run(&p, &mut h, 3, 4);
        let post = *h.hypothesis_posterior();
        assert_eq!(
            h.load(&p, TAG, &buf[..n]),
            Err(AgentError::Checkpoint(CheckpointError::OtherBelief))
        );
        assert_eq!(h.hypothesis_posterior(), &post);
        let n = h.save(TAG, None, &mut buf).unwrap();
        let marg = *f.belief().marginals();
        assert_eq!(
            f.load(&p, TAG, &buf[..n]),
            Err(AgentError::Checkpoint(CheckpointError::OtherBelief))
        );
        assert_eq!(f.belief().marginals(), &marg);
    });
}

#[test]
fn the_two_objectives_plan_differently_from_the_same_belief() {
    shm_tests::on_big_stack(|| {
        let y = cuprite(Objective::Minerals);
        let h = cuprite(Objective::Hypotheses);
        let mut differ = 0;
        for seed in 0..6 {
            let mut a = started(&y, seed);
            let mut b = started(&h, seed);
            differ += usize::from(run(&y, &mut a, seed, 8) != run(&h, &mut b, seed, 8));
        }
        assert!(differ >= 3, "only {differ} of 6 missions differ");
    });
}
