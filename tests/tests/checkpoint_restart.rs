//! Checkpoint and restart: a mission saved mid-episode (`Agent::save`) and resumed in a fresh
//! agent (`Agent::load`) makes exactly the same remaining decisions, observations and rewards
//! as the uninterrupted run, for 100+ seeds on classic RockSample RS(7,8) and on Cuprite with
//! the shipped model (SHM agent), plus a POMCPOW check on Cuprite. Comparisons are bitwise
//! (`Debug` of f32 is round-trip exact).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, AgentError, ShmAgent};
use shm_core::belief::{ParticleBelief, UpdateEvent};
use shm_core::checkpoint::{self, CheckpointError, Checkpointed};
use shm_core::planner::search::Branching;
use shm_core::planner::{Budget, ContinuousBranching, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::Problem;
use shm_core::rng::{rng_from_seed, stream_seed, Rng};
use shm_scenarios::cuprite::{Cuprite, CupriteModel, EPSILON};
use shm_scenarios::rocksample::{RockSample, RsState};

const BN: usize = 128;
const NODES: usize = 4096;
const EDGES: usize = 8192;

/// The agent of these missions: `BN` particles, a tree of `NODES` nodes, `EDGES` edges and
/// `PT` particles.
type MissionAgent<P, B, const PT: usize> =
    Agent<P, B, ParticleBelief<<P as Problem>::State, BN>, NODES, EDGES, PT>;

/// The simulated world: its true state and its generator.
type World<S> = (S, Rng);

/// One executed step as compared between runs.
#[derive(Debug, PartialEq)]
struct StepRecord {
    t: u32,
    action: u8,
    q_bits: u32,
    obs: String,
    reward_bits: u32,
    event: UpdateEvent,
    truth: String,
}

fn big_stack(f: fn()) {
    shm_tests::on_big_stack(f);
}

/// The agent's checkpoint of the mission, with the world, as it stands.
fn save<P, B, const PT: usize>(
    agent: &MissionAgent<P, B, PT>,
    tag: u32,
    world: &World<P::State>,
) -> Vec<u8>
where
    P: Problem,
    B: Branching<P>,
    ParticleBelief<P::State, BN>: Checkpointed<P>,
{
    let mut buf = vec![0u8; checkpoint::max_len(32, BN)];
    let n = agent
        .save(tag, Some((&world.0, &world.1)), &mut buf)
        .unwrap();
    buf.truncate(n);
    buf
}

/// Runs the mission of `agent` in `world` to the end (or `max_steps`), recording every step
/// and a checkpoint before every step.
fn run<P, B, const PT: usize>(
    p: &P,
    agent: &mut MissionAgent<P, B, PT>,
    world: &mut World<P::State>,
    tag: u32,
    max_steps: u32,
) -> (Vec<StepRecord>, Vec<Vec<u8>>, String)
where
    P: Problem,
    B: Branching<P>,
    P::Obs: core::fmt::Debug,
    ParticleBelief<P::State, BN>: Checkpointed<P>,
{
    let mut records = Vec::new();
    let mut blobs = Vec::new();
    loop {
        if p.is_terminal(&world.0) || agent.steps() >= max_steps {
            break;
        }
        blobs.push(save(agent, tag, world));
        let d = agent.decide(p, &mut NoTicks).unwrap();
        assert_eq!(d.fallback, None, "the search produced no action: {d:?}");
        let (truth, wrng) = &mut *world;
        let st = p.step(truth, d.action, wrng);
        let o = if p.is_sensing(d.action) {
            p.sample_observation(&st.state, d.action, wrng)
        } else {
            p.null_observation()
        };
        *truth = st.state;
        let t = agent.steps();
        let event = agent.observe(p, d.action, &o).unwrap();
        assert_eq!(agent.steps(), t + 1);
        records.push(StepRecord {
            t,
            action: d.action,
            q_bits: d.q.to_bits(),
            obs: format!("{o:?}"),
            reward_bits: st.reward.to_bits(),
            event,
            truth: format!("{truth:?}"),
        });
    }
    (records, blobs, format!("{:?}", agent.belief()))
}

/// Full run, then a resume from checkpoint `k` (of every checkpoint when `all`) in a fresh
/// agent, compared.
#[allow(clippy::too_many_arguments)]
fn check_seed<P, B, const PT: usize>(
    p: &P,
    br: B,
    cfg: &SearchConfig,
    budget: &Budget,
    seed: u64,
    tag: u32,
    max_steps: u32,
    all: bool,
    sample_prior: &dyn Fn(&mut Rng) -> P::State,
) -> usize
where
    P: Problem,
    B: Branching<P> + Copy,
    P::Obs: core::fmt::Debug,
    ParticleBelief<P::State, BN>: Checkpointed<P>,
{
    let mut wrng = rng_from_seed(stream_seed(seed, 1));
    let truth = sample_prior(&mut wrng);
    let mut world = (truth, wrng);
    let mut agent: Box<MissionAgent<P, B, PT>> = Box::new(Agent::new(br));
    agent.configure(*cfg, *budget).unwrap();
    agent.start(stream_seed(seed, 2), BN, sample_prior).unwrap();
    let (full, blobs, final_belief) = run(p, &mut *agent, &mut world, tag, max_steps);
    assert!(!blobs.is_empty());
    let ks: Vec<usize> = if all {
        (0..blobs.len()).collect()
    } else {
        vec![(stream_seed(seed, 3) % blobs.len() as u64) as usize]
    };
    for &k in &ks {
        // A fresh agent: nothing survives the "reset" but the checkpoint bytes.
        let mut resumed: Box<MissionAgent<P, B, PT>> = Box::new(Agent::new(br));
        resumed.configure(*cfg, *budget).unwrap();
        let mut world = resumed.load(p, tag, &blobs[k]).unwrap().unwrap();
        assert_eq!(resumed.steps() as usize, k);
        let (rest, rest_blobs, rest_final) = run(p, &mut *resumed, &mut world, tag, max_steps);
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

#[test]
fn rocksample_restarts_are_exact_for_120_seeds() {
    big_stack(rocksample_restarts_are_exact_for_120_seeds_body);
}

fn rocksample_restarts_are_exact_for_120_seeds_body() {
    let p = RockSample::rs_7_8();
    let tag = 0x5253_0708;
    let prior = |r: &mut Rng| p.sample_initial(r);
    let budget = Budget::new(150, 30);
    let mut resumes = 0;
    for seed in 0..120 {
        resumes += check_seed::<_, _, 0>(
            &p,
            ShmBranching,
            &SearchConfig::DEFAULT,
            &budget,
            seed,
            tag,
            60,
            seed < 3,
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

#[test]
fn cuprite_restarts_are_exact_for_110_seeds() {
    big_stack(cuprite_restarts_are_exact_for_110_seeds_body);
}

fn cuprite_restarts_are_exact_for_110_seeds_body() {
    let p = cuprite();
    let tag = 0xC0B1_0001;
    let prior = |r: &mut Rng| p.sample_initial(r);
    let cfg = SearchConfig {
        ucb_c: 5.0,
        epsilon: EPSILON,
        ..SearchConfig::DEFAULT
    };
    let budget = Budget::new(100, 36);
    let mut resumes = 0;
    for seed in 0..110 {
        resumes += check_seed::<_, _, 0>(
            &p,
            ShmBranching,
            &cfg,
            &budget,
            seed,
            tag,
            40,
            seed < 2,
            &prior,
        );
    }
    println!("cuprite SHM: {resumes} restarts identical over 110 seeds");
    // POMCPOW, whose nodes draw from weighted particle lists, on a few seeds.
    for seed in 0..5 {
        check_seed::<_, _, 8192>(
            &p,
            ContinuousBranching,
            &cfg,
            &Budget::new(60, 36),
            1000 + seed,
            tag,
            40,
            false,
            &prior,
        );
    }
}

#[test]
fn a_checkpoint_of_another_mission_is_refused() {
    big_stack(a_checkpoint_of_another_mission_is_refused_body);
}

fn a_checkpoint_of_another_mission_is_refused_body() {
    let p = RockSample::rs_7_8();
    let prior = |r: &mut Rng| p.sample_initial(r);
    let cfg = (SearchConfig::DEFAULT, Budget::new(50, 30));
    let mut agent: Box<ShmAgent<RockSample, BN, NODES, EDGES>> = Box::new(Agent::new(ShmBranching));
    agent.configure(cfg.0, cfg.1).unwrap();
    agent.start(1, BN, prior).unwrap();
    // Three steps, so that the step count and the generator have moved.
    let mut wrng = rng_from_seed(2);
    let mut truth: RsState = p.sample_initial(&mut wrng);
    for _ in 0..3 {
        let a = agent.decide(&p, &mut NoTicks).unwrap().action;
        truth = p.step(&truth, a, &mut wrng).state;
        let o = if p.is_sensing(a) {
            p.sample_observation(&truth, a, &mut wrng)
        } else {
            p.null_observation()
        };
        agent.observe(&p, a, &o).unwrap();
    }
    let mut bytes = vec![0u8; checkpoint::max_len(32, BN)];
    let n = agent.save(1, None, &mut bytes).unwrap();
    bytes.truncate(n);
    let mut fresh: Box<ShmAgent<RockSample, BN, NODES, EDGES>> = Box::new(Agent::new(ShmBranching));
    fresh.configure(cfg.0, cfg.1).unwrap();
    assert_eq!(
        fresh.load(&p, 2, &bytes),
        Err(AgentError::Checkpoint(CheckpointError::WrongTag))
    );
    assert!(fresh.belief().is_empty() && !fresh.is_running());
    assert_eq!(fresh.load(&p, 1, &bytes), Ok(None));
    assert_eq!(fresh.steps(), 3);
    assert_eq!(
        format!("{:?}", agent.belief()),
        format!("{:?}", fresh.belief())
    );
    assert_eq!(agent.rng_mut().clone(), fresh.rng_mut().clone());
    assert_eq!(
        agent.decide(&p, &mut NoTicks),
        fresh.decide(&p, &mut NoTicks)
    );
}
