//! The agent's boundary (`shm_core::agent::Agent`): what it refuses and what a refusal leaves.
//!
//! * a bad observation or action handed to `observe` is refused with its typed
//!   `AgentError::Observation(..)` and leaves the agent exactly as it was (belief states and
//!   weight bits, generator, step count, checkpoint bytes), so that its next decision is the
//!   one an untouched twin makes;
//! * the life cycle is enforced: nothing runs before `configure`, nothing decides, observes or
//!   saves before `start` or `load`;
//! * a checkpoint of another agent's shape (more particles than the capacity) or of another
//!   scenario is refused and leaves the agent unchanged;
//! * save → load into a fresh agent resumes the mission bit for bit;
//! * when the search cannot produce an action, the decision is the scenario's safe action and
//!   says why (`Fallback::NoSimulation`, `Fallback::Search(PlanError::NoRoom)`).
//!
//! On classic RockSample RS(7,8), extended RockSample (7 × 7, 10-dimensional observations) and
//! Cuprite with the shipped model.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, AgentError, Decision, Fallback, PomcpowAgent, ShmAgent};
use shm_core::belief::{BeliefError, ParticleBelief};
use shm_core::checkpoint::{self, CheckpointError, Checkpointed};
use shm_core::codec::CodecError;
use shm_core::planner::search::Branching;
use shm_core::planner::{
    Budget, ConfigError, ContinuousBranching, NoTicks, PlanError, SearchConfig, ShmBranching,
    StopReason,
};
use shm_core::problem::{Action, ObservationError, Problem};
use shm_core::rng::{rng_from_seed, Rng};
use shm_scenarios::cuprite::{
    Cuprite, CupriteModel, CupriteState, Spectrum, GOAL, OBS_DIM, OBS_RANGE, SENSE_BASE, START,
};
use shm_scenarios::ext_rocksample::{self, ExtRockSample, MapId, SensorParams};
use shm_scenarios::grid::Cell;
use shm_scenarios::rocksample::{RockSample, RsState, BAD, CHECK_BASE, GOOD, NONE};

/// An agent with a belief of `BN` particles.
type PAgent<P, B, const BN: usize, const N: usize, const E: usize, const PT: usize> =
    Agent<P, B, ParticleBelief<<P as Problem>::State, BN>, N, E, PT>;

/// The extended RockSample of these tests.
type Ext = ExtRockSample<10>;

fn ext() -> Ext {
    Ext::map(MapId::M7x7, SensorParams::DEFAULT).unwrap()
}

fn cuprite() -> Cuprite {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    let model = CupriteModel::from_blob(&std::fs::read(path).unwrap()).unwrap();
    Cuprite::new(&model, 7).unwrap()
}

/// The configuration of the Cuprite agents (as the episodes of `cuprite_model.rs`).
fn cu_config() -> SearchConfig {
    SearchConfig {
        ucb_c: 5.0,
        epsilon: shm_scenarios::cuprite::EPSILON,
        ..SearchConfig::DEFAULT
    }
}

fn big_stack(f: fn()) {
    shm_tests::on_big_stack(f);
}

const TAG: u32 = 0xB0DA_0001;

/// Everything of an agent that its next decisions depend on, bit for bit.
#[derive(Debug, PartialEq)]
struct Snapshot {
    running: bool,
    steps: u32,
    states: String,
    weights: Vec<u32>,
    uniform: bool,
    rng: Rng,
    /// The agent's own checkpoint (when it runs).
    checkpoint: Option<Vec<u8>>,
}

fn snapshot<P, B, const BN: usize, const N: usize, const E: usize, const PT: usize>(
    agent: &mut PAgent<P, B, BN, N, E, PT>,
) -> Snapshot
where
    P: Problem,
    B: Branching<P>,
    ParticleBelief<P::State, BN>: Checkpointed<P>,
{
    let checkpoint = agent.is_running().then(|| {
        let mut buf = vec![0u8; checkpoint::max_len(128, BN)];
        let n = agent.save(TAG, None, &mut buf).unwrap();
        buf.truncate(n);
        buf
    });
    let b = agent.belief();
    Snapshot {
        running: agent.is_running(),
        steps: agent.steps(),
        states: format!("{:?}", b.states()),
        weights: b.weights().iter().map(|w| w.to_bits()).collect(),
        uniform: b.is_uniform(),
        rng: agent.rng_mut().clone(),
        checkpoint,
    }
}

/// A decision compared bit for bit (its Q value by its bits, so that a NaN would differ).
fn bits(d: &Decision) -> (Action, u32, String, Option<Fallback>) {
    (
        d.action,
        d.q.to_bits(),
        format!("{:?}", d.stats),
        d.fallback,
    )
}

/// The simulated world: its true state and its generator.
type World<S> = (S, Rng);

/// Executes `a` in the world and returns the observation the sensor gives.
fn execute<P: Problem>(p: &P, world: &mut World<P::State>, a: Action) -> P::Obs {
    let (truth, wrng) = world;
    *truth = p.step(truth, a, wrng).state;
    if p.is_sensing(a) {
        p.sample_observation(truth, a, wrng)
    } else {
        p.null_observation()
    }
}

// ---------------------------------------------------------------------------------------------
// (a) Bad observations and actions

/// Runs `agent` and its `twin` (configured and started alike) through a few real steps; before
/// each, hands `agent` every bad (action, observation) of `cases` and checks that each is
/// refused with its error and changes nothing, and that the agent then decides as its twin.
fn bad_input_changes_nothing<
    P,
    B,
    const BN: usize,
    const N: usize,
    const E: usize,
    const PT: usize,
>(
    p: &P,
    agent: &mut PAgent<P, B, BN, N, E, PT>,
    twin: &mut PAgent<P, B, BN, N, E, PT>,
    world: &mut World<P::State>,
    cases: &[(Action, P::Obs, ObservationError)],
) where
    P: Problem,
    P::Obs: core::fmt::Debug,
    B: Branching<P>,
    ParticleBelief<P::State, BN>: Checkpointed<P>,
{
    assert!(!cases.is_empty());
    for step in 0..4 {
        let before = snapshot(agent);
        for (a, o, want) in cases {
            assert_eq!(
                agent.observe(p, *a, o),
                Err(AgentError::Observation(*want)),
                "step {step}: action {a}, observation {o:?}"
            );
            assert_eq!(
                snapshot(agent),
                before,
                "step {step}: a refused observation (action {a}, {o:?}) changed the agent"
            );
        }
        assert_eq!(snapshot(agent), snapshot(twin), "step {step}");
        let d = agent.decide(p, &mut NoTicks).unwrap();
        let dt = twin.decide(p, &mut NoTicks).unwrap();
        assert_eq!(
            bits(&d),
            bits(&dt),
            "step {step}: the twin decided otherwise"
        );
        assert_eq!(d.fallback, None);
        let o = execute(p, world, d.action);
        assert_eq!(
            agent.observe(p, d.action, &o),
            twin.observe(p, d.action, &o)
        );
        assert_eq!(snapshot(agent), snapshot(twin), "step {step}");
    }
}

#[test]
fn bad_rocksample_observations_are_refused_and_change_nothing() {
    let p = RockSample::rs_7_8();
    let prior = |r: &mut Rng| p.sample_initial(r);
    let mut agents: Vec<Box<ShmAgent<RockSample, 64, 1024, 2048>>> =
        (0..2).map(|_| Box::new(Agent::new(ShmBranching))).collect();
    for a in agents.iter_mut() {
        a.configure(SearchConfig::DEFAULT, Budget::new(100, 30))
            .unwrap();
        a.start(11, 64, prior).unwrap();
    }
    let [agent, twin] = &mut agents[..] else {
        unreachable!()
    };
    let mut wrng = rng_from_seed(12);
    let mut world = (p.sample_initial(&mut wrng), wrng);
    use ObservationError::*;
    let cases = [
        // Out of range: a check answers GOOD or BAD, never anything else (nor NONE).
        (CHECK_BASE, 3u8, OutOfRange),
        (CHECK_BASE + 7, 0xFF, OutOfRange),
        (CHECK_BASE + 2, NONE, OutOfRange),
        // An observation for a move.
        (0, GOOD, UnexpectedObservation),
        (4, BAD, UnexpectedObservation),
        // Actions out of range: RS(7,8) has 13 (check rock 8 would be 13).
        (13, GOOD, NoSuchAction),
        (13, NONE, NoSuchAction),
        (255, NONE, NoSuchAction),
    ];
    bad_input_changes_nothing(&p, agent, twin, &mut world, &cases);
}

#[test]
fn bad_cuprite_spectra_are_refused_and_change_nothing() {
    big_stack(bad_cuprite_spectra_are_refused_and_change_nothing_body);
}

fn bad_cuprite_spectra_are_refused_and_change_nothing_body() {
    let p = cuprite();
    let prior = |r: &mut Rng| p.sample_initial(r);
    let mut agents: Vec<Box<ShmAgent<Cuprite, 64, 1024, 2048>>> =
        (0..2).map(|_| Box::new(Agent::new(ShmBranching))).collect();
    for a in agents.iter_mut() {
        a.configure(cu_config(), Budget::new(100, 36)).unwrap();
        a.start(21, 64, prior).unwrap();
    }
    let [agent, twin] = &mut agents[..] else {
        unreachable!()
    };
    let mut wrng = rng_from_seed(22);
    let mut world = (p.sample_initial(&mut wrng), wrng);
    // A plausible spectrum of rock 0, each component then spoiled in one way.
    let good: Spectrum = {
        let mut r = rng_from_seed(23);
        let s = p.step(&p.sample_initial(&mut r), SENSE_BASE, &mut r).state;
        p.sample_observation(&s, SENSE_BASE, &mut r)
    };
    assert_eq!(p.validate_observation(&good, SENSE_BASE), Ok(()));
    let with = |k: usize, x: f32| {
        let mut o = good;
        o[k] = x;
        o
    };
    use ObservationError::*;
    let mut cases = vec![
        (SENSE_BASE, with(0, f32::NAN), NonFinite),
        (SENSE_BASE + 1, with(1, -f32::NAN), NonFinite),
        (SENSE_BASE, with(0, f32::INFINITY), NonFinite),
        (SENSE_BASE, with(1, f32::NEG_INFINITY), NonFinite),
        (SENSE_BASE, with(0, 1e-40), Subnormal),
        (SENSE_BASE, with(0, OBS_RANGE * 2.0), OutOfRange),
        (SENSE_BASE + 3, with(1, f32::MIN), OutOfRange),
        // A spectrum for a move.
        (0, good, UnexpectedObservation),
        // Cuprite has 4 moves and 10 rocks: 14 would sense rock 10.
        (14, good, NoSuchAction),
        (255, [0.0; OBS_DIM], NoSuchAction),
    ];
    // A component beyond the model's dimension: the spectrum is longer than the model.
    if p.dim() < OBS_DIM {
        cases.push((SENSE_BASE, with(p.dim(), 0.5), WrongLength));
    }
    bad_input_changes_nothing(&p, agent, twin, &mut world, &cases);
}

#[test]
fn bad_ext_rocksample_observations_are_refused_and_change_nothing() {
    big_stack(bad_ext_rocksample_observations_are_refused_and_change_nothing_body);
}

fn bad_ext_rocksample_observations_are_refused_and_change_nothing_body() {
    let p = ext();
    let prior = |r: &mut Rng| p.sample_initial(r);
    // POMCPOW here, so that both branching rules meet bad input.
    let mut agents: Vec<Box<PomcpowAgent<Ext, 64, 1024, 2048, 4096>>> = (0..2)
        .map(|_| Box::new(Agent::new(ContinuousBranching)))
        .collect();
    for a in agents.iter_mut() {
        a.configure(SearchConfig::DEFAULT, Budget::new(100, 30))
            .unwrap();
        a.start(31, 64, prior).unwrap();
    }
    let [agent, twin] = &mut agents[..] else {
        unreachable!()
    };
    let mut wrng = rng_from_seed(32);
    let mut world = (p.sample_initial(&mut wrng), wrng);
    let sense = ext_rocksample::SENSE_BASE;
    let with = |k: usize, x: f32| {
        let mut o = [0.25f32; 10];
        o[k] = x;
        o
    };
    assert_eq!(p.validate_observation(&with(0, 0.5), sense), Ok(()));
    let na = p.num_actions() as Action;
    use ObservationError::*;
    let cases = [
        (sense, with(0, f32::NAN), NonFinite),
        (sense, with(9, f32::INFINITY), NonFinite),
        (sense, with(3, f32::from_bits(1)), Subnormal),
        (
            sense,
            with(4, ext_rocksample::SENSOR_RANGE * 1.5),
            OutOfRange,
        ),
        (sense, with(5, -f32::MAX), OutOfRange),
        (0, with(0, 1.0), UnexpectedObservation),
        (na, [0.0; 10], NoSuchAction),
        (255, with(0, 0.5), NoSuchAction),
    ];
    bad_input_changes_nothing(&p, agent, twin, &mut world, &cases);
}

// ---------------------------------------------------------------------------------------------
// (b) The life cycle

#[test]
fn the_life_cycle_is_enforced() {
    let p = RockSample::rs_7_8();
    let prior = |r: &mut Rng| p.sample_initial(r);
    // A valid checkpoint of another agent, to offer too early.
    let mut other: Box<ShmAgent<RockSample, 16, 64, 64>> = Box::new(Agent::new(ShmBranching));
    other
        .configure(SearchConfig::DEFAULT, Budget::new(20, 10))
        .unwrap();
    other.start(5, 8, prior).unwrap();
    let mut blob = vec![0u8; checkpoint::max_len(32, 16)];
    let n = other.save(TAG, None, &mut blob).unwrap();
    blob.truncate(n);

    let mut a: Box<ShmAgent<RockSample, 16, 64, 64>> = Box::new(Agent::new(ShmBranching));
    let mut buf = vec![0u8; checkpoint::max_len(32, 16)];
    let fresh = snapshot(&mut a);
    assert!(!fresh.running && fresh.checkpoint.is_none());
    // Not configured: start and load refuse; decide, observe and save have no mission. The
    // life cycle is checked before the input (an action out of range is not looked at).
    assert_eq!(a.start(1, 8, prior), Err(AgentError::NotConfigured));
    assert_eq!(a.load(&p, TAG, &blob), Err(AgentError::NotConfigured));
    assert_eq!(a.decide(&p, &mut NoTicks), Err(AgentError::NotStarted));
    assert_eq!(a.observe(&p, 0, &NONE), Err(AgentError::NotStarted));
    assert_eq!(a.observe(&p, 255, &0xFF), Err(AgentError::NotStarted));
    assert_eq!(a.save(TAG, None, &mut buf), Err(AgentError::NotStarted));
    // A refused configuration leaves the agent unconfigured.
    let bad = SearchConfig {
        ucb_c: f32::NAN,
        ..SearchConfig::DEFAULT
    };
    assert_eq!(
        a.configure(bad, Budget::new(20, 10)),
        Err(AgentError::Config(ConfigError::NonFinite))
    );
    assert_eq!(a.start(1, 8, prior), Err(AgentError::NotConfigured));
    assert_eq!(snapshot(&mut a), fresh);

    // Configured, not started: still no mission.
    a.configure(SearchConfig::DEFAULT, Budget::new(20, 10))
        .unwrap();
    assert_eq!(a.decide(&p, &mut NoTicks), Err(AgentError::NotStarted));
    assert_eq!(a.observe(&p, 0, &NONE), Err(AgentError::NotStarted));
    assert_eq!(a.save(TAG, None, &mut buf), Err(AgentError::NotStarted));
    // A refused start or load does not start it.
    assert_eq!(
        a.start(1, 0, prior),
        Err(AgentError::Belief(BeliefError::Empty))
    );
    assert_eq!(
        a.start(1, 17, prior),
        Err(AgentError::Belief(BeliefError::Capacity))
    );
    assert_eq!(
        a.load(&p, TAG, &blob[..blob.len() - 1]),
        Err(AgentError::Checkpoint(CheckpointError::Codec(
            CodecError::Truncated
        )))
    );
    assert_eq!(
        a.load(&p, TAG + 1, &blob),
        Err(AgentError::Checkpoint(CheckpointError::WrongTag))
    );
    assert_eq!(snapshot(&mut a), fresh);
    assert_eq!(a.decide(&p, &mut NoTicks), Err(AgentError::NotStarted));

    // Started: everything works, and a save into a buffer too small is refused.
    a.start(1, 8, prior).unwrap();
    assert!(a.is_running() && a.steps() == 0 && a.belief().len() == 8);
    let d = a.decide(&p, &mut NoTicks).unwrap();
    assert_eq!(d.fallback, None);
    assert_eq!(
        a.save(TAG, None, &mut buf[..10]),
        Err(AgentError::Checkpoint(CheckpointError::Codec(
            CodecError::BufferTooSmall
        )))
    );
    assert!(a.save(TAG, None, &mut buf).is_ok());
    // Loaded (rather than started): also running, as the saved mission.
    let mut b: Box<ShmAgent<RockSample, 16, 64, 64>> = Box::new(Agent::new(ShmBranching));
    b.configure(SearchConfig::DEFAULT, Budget::new(20, 10))
        .unwrap();
    assert_eq!(b.load(&p, TAG, &blob), Ok(None));
    assert_eq!(snapshot(&mut b), snapshot(&mut other));
}

// ---------------------------------------------------------------------------------------------
// (c) Checkpoints of another shape or scenario

/// `load` refuses `blob` with a checkpoint error (`want`, when given) and leaves `agent`
/// exactly as it was; the agent then decides as its untouched `twin`.
fn refused_checkpoint<P, B, const BN: usize, const N: usize, const E: usize, const PT: usize>(
    p: &P,
    agent: &mut PAgent<P, B, BN, N, E, PT>,
    twin: &mut PAgent<P, B, BN, N, E, PT>,
    blob: &[u8],
    want: Option<CheckpointError>,
) -> CheckpointError
where
    P: Problem,
    B: Branching<P>,
    ParticleBelief<P::State, BN>: Checkpointed<P>,
{
    let before = snapshot(agent);
    let e = match agent.load(p, TAG, blob) {
        Err(AgentError::Checkpoint(e)) => e,
        other => panic!(
            "checkpoint not refused as a checkpoint: {:?}",
            other.map(|_| ())
        ),
    };
    if let Some(w) = want {
        assert_eq!(e, w);
    }
    assert_eq!(
        snapshot(agent),
        before,
        "a refused checkpoint ({e:?}) changed the agent"
    );
    assert_eq!(snapshot(agent), snapshot(twin));
    let d = agent.decide(p, &mut NoTicks).unwrap();
    assert_eq!(bits(&d), bits(&twin.decide(p, &mut NoTicks).unwrap()));
    e
}

/// The checkpoint, tagged [`TAG`], of an agent started from `seed` with `n` particles drawn by
/// `prior` and run `steps` steps in its own world (which the checkpoint holds).
fn checkpoint_of<P, B, const BN: usize, const N: usize, const E: usize, const PT: usize>(
    p: &P,
    prior: &dyn Fn(&mut Rng) -> P::State,
    agent: &mut PAgent<P, B, BN, N, E, PT>,
    cfg: SearchConfig,
    n: usize,
    seed: u64,
    steps: usize,
) -> Vec<u8>
where
    P: Problem,
    B: Branching<P>,
    ParticleBelief<P::State, BN>: Checkpointed<P>,
{
    agent.configure(cfg, Budget::new(50, 20)).unwrap();
    agent.start(seed, n, prior).unwrap();
    let mut wrng = rng_from_seed(seed ^ 0xF00D);
    let mut world = (prior(&mut wrng), wrng);
    for _ in 0..steps {
        let a = agent.decide(p, &mut NoTicks).unwrap().action;
        let o = execute(p, &mut world, a);
        agent.observe(p, a, &o).unwrap();
    }
    let mut buf = vec![0u8; checkpoint::max_len(128, BN)];
    let len = agent
        .save(TAG, Some((&world.0, &world.1)), &mut buf)
        .unwrap();
    buf.truncate(len);
    buf
}

#[test]
fn checkpoints_of_another_shape_or_scenario_are_refused() {
    big_stack(checkpoints_of_another_shape_or_scenario_are_refused_body);
}

fn checkpoints_of_another_shape_or_scenario_are_refused_body() {
    let rs = RockSample::rs_7_8();
    let cu = cuprite();
    let ex = ext();
    let rs_prior = |r: &mut Rng| rs.sample_initial(r);
    let cu_prior = |r: &mut Rng| cu.sample_initial(r);
    let ex_prior = |r: &mut Rng| ex.sample_initial(r);
    // The checkpoints offered: RS(7,8) with 64 particles (this agent holds 16), Cuprite and
    // extended RockSample (other states), all with this agent's tag.
    let big = checkpoint_of(
        &rs,
        &rs_prior,
        &mut *Box::new(ShmAgent::<RockSample, 64, 256, 512>::new(ShmBranching)),
        SearchConfig::DEFAULT,
        64,
        1,
        3,
    );
    let small = checkpoint_of(
        &rs,
        &rs_prior,
        &mut *Box::new(ShmAgent::<RockSample, 16, 256, 512>::new(ShmBranching)),
        SearchConfig::DEFAULT,
        16,
        2,
        3,
    );
    let of_cuprite = checkpoint_of(
        &cu,
        &cu_prior,
        &mut *Box::new(ShmAgent::<Cuprite, 16, 256, 512>::new(ShmBranching)),
        cu_config(),
        16,
        3,
        3,
    );
    let of_ext = checkpoint_of(
        &ex,
        &ex_prior,
        &mut *Box::new(ShmAgent::<Ext, 16, 256, 512>::new(ShmBranching)),
        SearchConfig::DEFAULT,
        16,
        4,
        3,
    );

    // An RS(7,8) agent of 16 particles, in the middle of its own mission, and its twin.
    let mut agents: Vec<Box<ShmAgent<RockSample, 16, 256, 512>>> =
        (0..2).map(|_| Box::new(Agent::new(ShmBranching))).collect();
    for a in agents.iter_mut() {
        let _ = checkpoint_of(&rs, &rs_prior, &mut **a, SearchConfig::DEFAULT, 16, 9, 2);
    }
    let [agent, twin] = &mut agents[..] else {
        unreachable!()
    };
    let mut refusals = Vec::new();
    refusals.push(refused_checkpoint(
        &rs,
        agent,
        twin,
        &big,
        Some(CheckpointError::Capacity),
    ));
    refusals.push(refused_checkpoint(&rs, agent, twin, &of_cuprite, None));
    refusals.push(refused_checkpoint(&rs, agent, twin, &of_ext, None));
    // A damaged copy of a checkpoint that fits.
    let mut flipped = small.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    refusals.push(refused_checkpoint(
        &rs,
        agent,
        twin,
        &flipped,
        Some(CheckpointError::Codec(CodecError::BadChecksum)),
    ));
    println!("RS(7,8) agent of 16 refuses: {refusals:?}");
    // The one that fits is taken.
    assert!(agent.load(&rs, TAG, &small).unwrap().is_some());
    assert_eq!(agent.belief().len(), 16);

    // The other way round: a Cuprite agent refuses the RS(7,8) and extended RockSample
    // checkpoints, an extended RockSample agent the RS(7,8) and Cuprite ones.
    let mut cus: Vec<Box<ShmAgent<Cuprite, 16, 256, 512>>> =
        (0..2).map(|_| Box::new(Agent::new(ShmBranching))).collect();
    for a in cus.iter_mut() {
        let _ = checkpoint_of(&cu, &cu_prior, &mut **a, cu_config(), 16, 8, 2);
    }
    let [agent, twin] = &mut cus[..] else {
        unreachable!()
    };
    let r1 = refused_checkpoint(&cu, agent, twin, &small, None);
    let r2 = refused_checkpoint(&cu, agent, twin, &of_ext, None);
    println!("Cuprite agent refuses: RS(7,8) {r1:?}, extended {r2:?}");
    let mut exs: Vec<Box<ShmAgent<Ext, 16, 256, 512>>> =
        (0..2).map(|_| Box::new(Agent::new(ShmBranching))).collect();
    for a in exs.iter_mut() {
        let _ = checkpoint_of(&ex, &ex_prior, &mut **a, SearchConfig::DEFAULT, 16, 7, 2);
    }
    let [agent, twin] = &mut exs[..] else {
        unreachable!()
    };
    let r3 = refused_checkpoint(&ex, agent, twin, &small, None);
    let r4 = refused_checkpoint(&ex, agent, twin, &of_cuprite, None);
    println!("extended agent refuses: RS(7,8) {r3:?}, Cuprite {r4:?}");
}

// ---------------------------------------------------------------------------------------------
// (d) Save → load → the same mission

/// Runs `original` for `warmup` steps in a world of its own, saves it with the world, loads the
/// checkpoint into `resumed` (fresh, configured alike) and checks that the next 20 decisions,
/// observations and beliefs of the two are bit-identical.
#[allow(clippy::too_many_arguments)]
fn resumes_bit_for_bit<P, B, const BN: usize, const N: usize, const E: usize, const PT: usize>(
    p: &P,
    prior: &dyn Fn(&mut Rng) -> P::State,
    original: &mut PAgent<P, B, BN, N, E, PT>,
    resumed: &mut PAgent<P, B, BN, N, E, PT>,
    cfg: SearchConfig,
    budget: Budget,
    seed: u64,
    warmup: usize,
) where
    P: Problem,
    B: Branching<P>,
    ParticleBelief<P::State, BN>: Checkpointed<P>,
{
    original.configure(cfg, budget).unwrap();
    original.start(seed, BN, prior).unwrap();
    let mut wrng = rng_from_seed(seed ^ 0x5EED);
    let mut world = (prior(&mut wrng), wrng);
    for _ in 0..warmup {
        let a = original.decide(p, &mut NoTicks).unwrap().action;
        let o = execute(p, &mut world, a);
        original.observe(p, a, &o).unwrap();
    }
    let mut blob = vec![0u8; checkpoint::max_len(128, BN)];
    let n = original
        .save(TAG, Some((&world.0, &world.1)), &mut blob)
        .unwrap();
    blob.truncate(n);
    resumed.configure(cfg, budget).unwrap();
    let mut world2 = resumed.load(p, TAG, &blob).unwrap().unwrap();
    assert_eq!(world2.0, world.0);
    assert_eq!(world2.1, world.1);
    assert_eq!(resumed.steps() as usize, warmup);
    assert_eq!(snapshot(original), snapshot(resumed));
    for i in 0..20 {
        let d1 = original.decide(p, &mut NoTicks).unwrap();
        let d2 = resumed.decide(p, &mut NoTicks).unwrap();
        assert_eq!(bits(&d1), bits(&d2), "decision {i} after the restart");
        let o1 = execute(p, &mut world, d1.action);
        let o2 = execute(p, &mut world2, d2.action);
        assert!(o1 == o2, "observation {i} after the restart");
        assert_eq!(
            original.observe(p, d1.action, &o1),
            resumed.observe(p, d2.action, &o2)
        );
        assert_eq!(
            snapshot(original),
            snapshot(resumed),
            "belief {i} after the restart"
        );
        assert_eq!(world.0, world2.0);
    }
    assert_eq!(original.steps() as usize, warmup + 20);
}

#[test]
fn save_then_load_resumes_bit_for_bit() {
    big_stack(save_then_load_resumes_bit_for_bit_body);
}

fn save_then_load_resumes_bit_for_bit_body() {
    let rs = RockSample::rs_7_8();
    for seed in 0..4 {
        let mut a: Box<ShmAgent<RockSample, 128, 2048, 4096>> = Box::new(Agent::new(ShmBranching));
        let mut b: Box<ShmAgent<RockSample, 128, 2048, 4096>> = Box::new(Agent::new(ShmBranching));
        resumes_bit_for_bit(
            &rs,
            &|r: &mut Rng| rs.sample_initial(r),
            &mut *a,
            &mut *b,
            SearchConfig::DEFAULT,
            Budget::new(150, 30),
            seed,
            5,
        );
    }
    let cu = cuprite();
    for seed in 0..3 {
        let mut a: Box<ShmAgent<Cuprite, 128, 2048, 4096>> = Box::new(Agent::new(ShmBranching));
        let mut b: Box<ShmAgent<Cuprite, 128, 2048, 4096>> = Box::new(Agent::new(ShmBranching));
        resumes_bit_for_bit(
            &cu,
            &|r: &mut Rng| cu.sample_initial(r),
            &mut *a,
            &mut *b,
            cu_config(),
            Budget::new(100, 36),
            seed,
            6,
        );
    }
    // POMCPOW on extended RockSample: its nodes draw from weighted particle lists.
    let ex = ext();
    for seed in 0..2 {
        let mut a: Box<PomcpowAgent<Ext, 128, 2048, 4096, 8192>> =
            Box::new(Agent::new(ContinuousBranching));
        let mut b: Box<PomcpowAgent<Ext, 128, 2048, 4096, 8192>> =
            Box::new(Agent::new(ContinuousBranching));
        resumes_bit_for_bit(
            &ex,
            &|r: &mut Rng| ex.sample_initial(r),
            &mut *a,
            &mut *b,
            SearchConfig::DEFAULT,
            Budget::new(100, 30),
            seed,
            4,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// (e) No action from the search: the safe action

/// Starts `agent` with 8 copies of states from `prior`, decides under `budget`, and checks
/// that the decision is the safe action, legal, with `want` as the reason.
fn safe_decision<P, B, const N: usize, const E: usize, const PT: usize>(
    p: &P,
    agent: &mut PAgent<P, B, 16, N, E, PT>,
    cfg: SearchConfig,
    budget: Budget,
    prior: impl FnMut(&mut Rng) -> P::State,
    want: Fallback,
) -> Decision
where
    P: Problem,
    B: Branching<P>,
{
    agent.configure(cfg, budget).unwrap();
    agent.start(3, 8, prior).unwrap();
    let s0 = agent.belief().states()[0];
    let d = agent.decide(p, &mut NoTicks).unwrap();
    assert_eq!(d.fallback, Some(want), "{budget:?}: {d:?}");
    assert_eq!(d.action, p.safe_action(&s0), "{budget:?}: {d:?}");
    assert!(usize::from(d.action) < p.num_actions());
    assert!(p.legal_actions(&s0) & (1 << d.action) != 0, "{d:?}");
    assert_eq!(d.q, 0.0);
    d
}

/// Budgets under which no simulation reaches an action: zero simulations, zero depth, a
/// deadline already passed.
fn empty_budgets() -> [Budget; 3] {
    [
        Budget::new(0, 40),
        Budget::new(100, 0),
        Budget {
            deadline: Some(0),
            ..Budget::new(100, 40)
        },
    ]
}

#[test]
fn no_simulation_gives_the_safe_action() {
    big_stack(no_simulation_gives_the_safe_action_body);
}

fn no_simulation_gives_the_safe_action_body() {
    let rs = RockSample::rs_7_8();
    let rs_ref = &rs;
    let at = |c: Cell| {
        move |r: &mut Rng| {
            let mut s: RsState = rs_ref.sample_initial(r);
            s.rover = c;
            s
        }
    };
    let mut a: Box<ShmAgent<RockSample, 16, 256, 512>> = Box::new(Agent::new(ShmBranching));
    for budget in empty_budgets() {
        // On the west edge, where West is illegal (the old random fallback could pick it).
        let d = safe_decision(
            &rs,
            &mut *a,
            SearchConfig::DEFAULT,
            budget,
            at(Cell::new(0, 3)),
            Fallback::NoSimulation,
        );
        assert_eq!(d.action, 2, "East");
        assert_eq!((d.stats.transitions, d.stats.edges), (0, 0));
    }
    // Every particle terminal (the rover has exited): simulations run, none reaches an action.
    let exited = |r: &mut Rng| {
        let mut s: RsState = rs.sample_initial(r);
        s.exited = true;
        s
    };
    let d = safe_decision(
        &rs,
        &mut *a,
        SearchConfig::DEFAULT,
        Budget::new(50, 40),
        exited,
        Fallback::NoSimulation,
    );
    assert_eq!(d.stats.stop, StopReason::Terminal);
    assert_eq!(d.stats.simulations, 50);

    // Cuprite: the safe action is the homeward move, north from the start, east on the
    // goal's row.
    let cu = cuprite();
    let cu_ref = &cu;
    let cu_at = |c: Cell, t: u8, done: bool| {
        move |r: &mut Rng| {
            let mut s: CupriteState = cu_ref.sample_initial(r);
            s.rover = c;
            s.t = t;
            s.done = done;
            s
        }
    };
    let mut c: Box<PomcpowAgent<Cuprite, 16, 256, 512, 1024>> =
        Box::new(Agent::new(ContinuousBranching));
    for budget in empty_budgets() {
        let d = safe_decision(
            &cu,
            &mut *c,
            cu_config(),
            budget,
            cu_at(START, 0, false),
            Fallback::NoSimulation,
        );
        assert_eq!(d.action, Cuprite::homeward(START));
        let east = Cell::new(3, GOAL.y);
        let d = safe_decision(
            &cu,
            &mut *c,
            cu_config(),
            budget,
            cu_at(east, 5, false),
            Fallback::NoSimulation,
        );
        assert_eq!(d.action, Cuprite::homeward(east));
        assert_ne!(Cuprite::homeward(START), Cuprite::homeward(east));
    }
    // At the goal, done: every particle is terminal.
    let d = safe_decision(
        &cu,
        &mut *c,
        cu_config(),
        Budget::new(30, 36),
        cu_at(GOAL, 20, true),
        Fallback::NoSimulation,
    );
    assert_eq!(d.stats.stop, StopReason::Terminal);

    // Extended RockSample: East.
    let ex = ext();
    let mut e: Box<ShmAgent<Ext, 16, 256, 512>> = Box::new(Agent::new(ShmBranching));
    for budget in empty_budgets() {
        let d = safe_decision(
            &ex,
            &mut *e,
            SearchConfig::DEFAULT,
            budget,
            |r: &mut Rng| ex.sample_initial(r),
            Fallback::NoSimulation,
        );
        assert_eq!(d.action, 2);
    }
}

/// A node limit of zero leaves no room for the root, whatever the arena: the search refuses.
/// (An arena of no node at all does not compile: `Tree` requires at least one node and one
/// edge, so the smallest arena below is one node and one edge.)
#[test]
fn no_room_for_the_root_gives_the_safe_action() {
    let rs = RockSample::rs_7_8();
    let prior = |r: &mut Rng| rs.sample_initial(r);
    let no_room = Fallback::Search(PlanError::NoRoom);
    let zero = Budget {
        max_nodes: 0,
        ..Budget::new(100, 40)
    };
    let mut tiny: Box<ShmAgent<RockSample, 16, 1, 1>> = Box::new(Agent::new(ShmBranching));
    let d = safe_decision(&rs, &mut *tiny, SearchConfig::DEFAULT, zero, prior, no_room);
    assert_eq!(d.stats.simulations, 0);
    let mut tiny: Box<PomcpowAgent<RockSample, 16, 1, 1, 1>> =
        Box::new(Agent::new(ContinuousBranching));
    safe_decision(&rs, &mut *tiny, SearchConfig::DEFAULT, zero, prior, no_room);
    let mut some: Box<ShmAgent<RockSample, 16, 64, 64>> = Box::new(Agent::new(ShmBranching));
    safe_decision(&rs, &mut *some, SearchConfig::DEFAULT, zero, prior, no_room);
    // The same agent with room again searches.
    some.configure(SearchConfig::DEFAULT, Budget::new(100, 40))
        .unwrap();
    assert_eq!(some.decide(&rs, &mut NoTicks).unwrap().fallback, None);
    // Cuprite: the homeward move.
    let cu = cuprite();
    let mut c: Box<ShmAgent<Cuprite, 16, 64, 64>> = Box::new(Agent::new(ShmBranching));
    let d = safe_decision(
        &cu,
        &mut *c,
        cu_config(),
        Budget {
            max_nodes: 0,
            ..Budget::new(100, 36)
        },
        |r: &mut Rng| cu.sample_initial(r),
        no_room,
    );
    assert_eq!(d.action, Cuprite::homeward(START));
}
