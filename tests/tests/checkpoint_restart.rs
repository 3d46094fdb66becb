//! Checkpoint and restart: a mission saved mid-episode and restored into fresh storage makes
//! exactly the same remaining decisions, observations and rewards as the uninterrupted run, for
//! 100+ seeds on classic RockSample RS(7,8) and on Cuprite with the shipped model (SHM planner),
//! plus a POMCPOW check on Cuprite. Comparisons are bitwise (`Debug` of f32 is round-trip exact).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::belief::{ParticleBelief, UpdateEvent};
use shm_core::checkpoint::{self, Mission};
use shm_core::planner::arena::Tree;
use shm_core::planner::search::Branching;
use shm_core::planner::{
    plan, Budget, ContinuousBranching, NoTicks, PomcpowTree, SearchConfig, ShmBranching, ShmTree,
};
use shm_core::problem::{ConstInit, Problem};
use shm_core::rng::{rng_from_seed, stream_seed, Rng};
use shm_core::scenario::cuprite::{Cuprite, CupriteModel, CupriteState, EPSILON};
use shm_core::scenario::rocksample::{RockSample, RsState};

const BN: usize = 128;
const NODES: usize = 4096;
const EDGES: usize = 8192;

/// Writes a checkpoint.
type SaveFn<'a, S> = &'a dyn Fn(&ParticleBelief<S, BN>, &Mission<S>) -> Vec<u8>;
/// Reads a checkpoint into fresh storage.
type LoadFn<'a, S> = &'a dyn Fn(&[u8], &mut ParticleBelief<S, BN>) -> Mission<S>;

/// One executed step as compared between runs.
#[derive(Debug, PartialEq)]
struct StepRecord {
    t: u32,
    action: u8,
    obs: String,
    reward_bits: u32,
    event: Option<UpdateEvent>,
    truth: String,
}

/// Everything needed to continue a mission.
struct Live<S: ConstInit> {
    belief: Box<ParticleBelief<S, BN>>,
    mission: Mission<S>,
}

/// Runs the mission from `live` to the end (or `max_steps`), recording every step and a
/// checkpoint before every step.
#[allow(clippy::too_many_arguments)]
fn run<P, B, const PT: usize>(
    p: &P,
    br: &B,
    tree: &mut Tree<P::State, B::Payload, NODES, EDGES, PT>,
    cfg: &SearchConfig,
    budget: &Budget,
    live: &mut Live<P::State>,
    max_steps: u32,
    save: SaveFn<'_, P::State>,
) -> (Vec<StepRecord>, Vec<Vec<u8>>, String)
where
    P: Problem,
    B: Branching<P>,
    P::Obs: core::fmt::Debug,
{
    let mut records = Vec::new();
    let mut blobs = Vec::new();
    loop {
        let (truth, _) = live.mission.world.as_ref().unwrap();
        if p.is_terminal(truth) || live.mission.step >= max_steps {
            break;
        }
        blobs.push(save(&live.belief, &live.mission));
        let m = &mut live.mission;
        let d = plan(
            p,
            br,
            tree,
            &live.belief,
            cfg,
            budget,
            &mut m.agent_rng,
            &mut NoTicks,
        )
        .unwrap();
        let (truth, world) = m.world.as_mut().unwrap();
        let st = p.step(truth, d.action, world);
        let o = if p.is_sensing(d.action) {
            p.sample_observation(&st.state, d.action, world)
        } else {
            p.null_observation()
        };
        *truth = st.state;
        let event = live.belief.update(p, d.action, &o, &mut m.agent_rng).ok();
        records.push(StepRecord {
            t: m.step,
            action: d.action,
            obs: format!("{o:?}"),
            reward_bits: st.reward.to_bits(),
            event,
            truth: format!("{truth:?}"),
        });
        m.step += 1;
    }
    (records, blobs, format!("{:?}", live.belief))
}

/// Full run, then a resume from checkpoint `k` (of every checkpoint when `all`), compared.
#[allow(clippy::too_many_arguments)]
fn check_seed<P, B, const PT: usize>(
    p: &P,
    br: &B,
    tree: &mut Tree<P::State, B::Payload, NODES, EDGES, PT>,
    cfg: &SearchConfig,
    budget: &Budget,
    seed: u64,
    tag: u32,
    max_steps: u32,
    all: bool,
    save: SaveFn<'_, P::State>,
    load: LoadFn<'_, P::State>,
    sample_prior: &dyn Fn(&mut Rng) -> P::State,
) -> usize
where
    P: Problem,
    B: Branching<P>,
    P::Obs: core::fmt::Debug,
{
    let mut world = rng_from_seed(stream_seed(seed, 1));
    let mut agent = rng_from_seed(stream_seed(seed, 2));
    let truth = sample_prior(&mut world);
    let mut belief: Box<ParticleBelief<P::State, BN>> = Box::new(ParticleBelief::new());
    belief.fill_with(BN, &mut agent, sample_prior).unwrap();
    let mut live = Live {
        belief,
        mission: Mission {
            tag,
            step: 0,
            agent_rng: agent,
            world: Some((truth, world)),
        },
    };
    let (full, blobs, final_belief) = run(p, br, tree, cfg, budget, &mut live, max_steps, save);
    assert!(!blobs.is_empty());
    let ks: Vec<usize> = if all {
        (0..blobs.len()).collect()
    } else {
        vec![(stream_seed(seed, 3) % blobs.len() as u64) as usize]
    };
    for &k in &ks {
        // Fresh storage: nothing survives the "reset" but the checkpoint bytes.
        let mut belief: Box<ParticleBelief<P::State, BN>> = Box::new(ParticleBelief::new());
        let mission = load(&blobs[k], &mut belief);
        assert_eq!(mission.step as usize, k);
        let mut resumed = Live { belief, mission };
        let (rest, rest_blobs, rest_final) =
            run(p, br, tree, cfg, budget, &mut resumed, max_steps, save);
        assert_eq!(
            &full[k..],
            &rest[..],
            "seed {seed}: trajectory differs after restart at step {k}"
        );
        assert_eq!(
            final_belief, rest_final,
            "seed {seed}: final belief differs"
        );
        assert_eq!(
            &blobs[k..],
            &rest_blobs[..],
            "seed {seed}: later checkpoints differ"
        );
    }
    ks.len()
}

fn rs_save(b: &ParticleBelief<RsState, BN>, m: &Mission<RsState>) -> Vec<u8> {
    let mut buf = vec![0u8; checkpoint::max_len(32, BN)];
    let n = checkpoint::save(b, m, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

#[test]
fn rocksample_restarts_are_exact_for_120_seeds() {
    let p = RockSample::rs_7_8();
    let tag = 0x5253_0708;
    let load = |bytes: &[u8], b: &mut ParticleBelief<RsState, BN>| {
        checkpoint::load(&p, tag, bytes, b).unwrap()
    };
    let prior = |r: &mut Rng| p.sample_initial(r);
    let mut tree: Box<ShmTree<RsState, NODES, EDGES>> = Box::new(ShmTree::new());
    let budget = Budget::new(150, 30);
    let mut resumes = 0;
    for seed in 0..120 {
        resumes += check_seed(
            &p,
            &ShmBranching,
            &mut *tree,
            &SearchConfig::DEFAULT,
            &budget,
            seed,
            tag,
            60,
            seed < 3,
            &rs_save,
            &load,
            &prior,
        );
    }
    println!("rocksample: {resumes} restarts identical over 120 seeds");
}

fn cuprite() -> Cuprite {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    let model = CupriteModel::from_blob(&std::fs::read(path).unwrap()).unwrap();
    Cuprite::new(&model, 7).unwrap()
}

fn cu_save(b: &ParticleBelief<CupriteState, BN>, m: &Mission<CupriteState>) -> Vec<u8> {
    let mut buf = vec![0u8; checkpoint::max_len(32, BN)];
    let n = checkpoint::save(b, m, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

#[test]
fn cuprite_restarts_are_exact_for_110_seeds() {
    let p = cuprite();
    let tag = 0xC0B1_0001;
    let load = |bytes: &[u8], b: &mut ParticleBelief<CupriteState, BN>| {
        checkpoint::load(&p, tag, bytes, b).unwrap()
    };
    let prior = |r: &mut Rng| p.sample_initial(r);
    let cfg = SearchConfig {
        ucb_c: 5.0,
        epsilon: EPSILON,
        ..SearchConfig::DEFAULT
    };
    let budget = Budget::new(100, 36);
    let mut tree: Box<ShmTree<CupriteState, NODES, EDGES>> = Box::new(ShmTree::new());
    let mut resumes = 0;
    for seed in 0..110 {
        resumes += check_seed(
            &p,
            &ShmBranching,
            &mut *tree,
            &cfg,
            &budget,
            seed,
            tag,
            40,
            seed < 2,
            &cu_save,
            &load,
            &prior,
        );
    }
    println!("cuprite SHM: {resumes} restarts identical over 110 seeds");
    // POMCPOW, whose nodes draw from weighted particle lists, on a few seeds.
    let mut ptree: Box<PomcpowTree<CupriteState, [f32; 8], NODES, EDGES, 8192>> =
        Box::new(PomcpowTree::new());
    for seed in 0..5 {
        check_seed(
            &p,
            &ContinuousBranching,
            &mut *ptree,
            &cfg,
            &Budget::new(60, 36),
            1000 + seed,
            tag,
            40,
            false,
            &cu_save,
            &load,
            &prior,
        );
    }
}

#[test]
fn a_checkpoint_of_another_mission_is_refused() {
    let p = RockSample::rs_7_8();
    let mut agent = rng_from_seed(1);
    let mut b: Box<ParticleBelief<RsState, BN>> = Box::new(ParticleBelief::new());
    b.fill_with(BN, &mut agent, |r| p.sample_initial(r))
        .unwrap();
    let m = Mission {
        tag: 1,
        step: 3,
        agent_rng: agent,
        world: None,
    };
    let bytes = rs_save(&b, &m);
    let mut fresh: Box<ParticleBelief<RsState, BN>> = Box::new(ParticleBelief::new());
    assert_eq!(
        checkpoint::load(&p, 2, &bytes, &mut fresh),
        Err(checkpoint::CheckpointError::WrongTag)
    );
    assert!(fresh.is_empty());
    let back = checkpoint::load(&p, 1, &bytes, &mut fresh).unwrap();
    assert_eq!(back, m);
    assert_eq!(format!("{b:?}"), format!("{fresh:?}"));
}
