//! Runs complete episodes of any scenario with any planner, on heap-allocated planner storage.
//!
//! Randomness is split into independent streams per trial (the world's transitions and
//! observations, and the agent's planning and filtering), each derived from the run seed and the
//! trial index, so a trial's trajectory does not depend on which thread ran it or in what order.

use shm_core::agent::{Agent, PomcpowAgent, ShmAgent};
use shm_core::belief::{ParticleBelief, UpdateEvent};
use shm_core::planner::search::Branching;
use shm_core::planner::{
    Budget, ContinuousBranching, NoTicks, SearchConfig, SearchStats, ShmBranching,
};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{below, rng_from_seed, Rng};
use std::time::Instant;

pub use shm_core::rng::trial_seeds;

/// Node capacity of the host trees: RS(7,8) grows about 1.5 nodes per simulation, so a step of
/// 128 000 simulations needs about 2¹⁷·⁶ (at 2¹⁷ a step of 100 000 already filled the pool).
pub const HOST_NODES: usize = 1 << 19;
/// Edge capacity of the host trees.
pub const HOST_EDGES: usize = 1 << 20;
/// Particle capacity of the host trees.
pub const HOST_TREE_PARTICLES: usize = 1 << 19;
/// Particle capacity of the host belief.
pub const HOST_BELIEF: usize = 4096;

/// Which planner chooses the actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum PlannerKind {
    /// The SHM planner (Algorithm 1): branches on inferred properties.
    Shm,
    /// The POMCPOW baseline: branches on raw observations with progressive widening.
    Pomcpow,
    /// Uniformly random actions.
    Random,
}

impl std::fmt::Display for PlannerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Shm => "SHM",
            Self::Pomcpow => "POMCPOW",
            Self::Random => "random",
        })
    }
}

/// The host's SHM agent: the firmware's agent type with host capacities.
pub type HostShmAgent<P> = ShmAgent<P, HOST_BELIEF, HOST_NODES, HOST_EDGES>;

/// The host's POMCPOW agent.
pub type HostPomcpowAgent<P> =
    PomcpowAgent<P, HOST_BELIEF, HOST_NODES, HOST_EDGES, HOST_TREE_PARTICLES>;

/// The agents a worker reuses across its episodes (the random baseline borrows the SHM agent's
/// belief and generator).
pub struct Workspace<P: Problem> {
    shm: Box<HostShmAgent<P>>,
    pom: Box<HostPomcpowAgent<P>>,
}

impl<P: Problem> Workspace<P> {
    /// Fresh agents (about 115 MB; run on a thread with a large stack, see `pool`).
    pub fn new() -> Self {
        Self {
            shm: Box::new(Agent::new(ShmBranching)),
            pom: Box::new(Agent::new(ContinuousBranching)),
        }
    }
}

impl<P: Problem> Default for Workspace<P> {
    fn default() -> Self {
        Self::new()
    }
}

/// Settings of an episode.
#[derive(Clone, Copy, Debug)]
pub struct EpisodeConfig {
    /// Planner.
    pub planner: PlannerKind,
    /// Search parameters.
    pub search: SearchConfig,
    /// Per-step budget.
    pub budget: Budget,
    /// Particles in the execution belief.
    pub particles: usize,
    /// Episode length limit.
    pub max_steps: usize,
    /// Keep the subtree of the real action and observation from one step to the next
    /// ([`Agent::set_tree_reuse`]).
    pub reuse: bool,
}

/// What an episode produced.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct EpisodeResult {
    /// Σ γᵗ rₜ.
    pub discounted_return: f64,
    /// Σ rₜ.
    pub total_reward: f64,
    /// Steps executed.
    pub steps: usize,
    /// Planning time of each step, seconds.
    pub step_seconds: Vec<f64>,
    /// Thread CPU time of each planning step, seconds (empty where the kernel does not
    /// report it, see [`thread_cpu_seconds`]).
    pub step_cpu_seconds: Vec<f64>,
    /// Simulations run, summed over steps (the steps' own: inherited ones are in `reused`).
    pub simulations: u64,
    /// Simulations inherited from the previous step's tree, summed over steps.
    pub reused: u64,
    /// Mean branches per visited sensing edge, over the steps that had one.
    pub branches_per_sensing_node: f64,
    /// Mean of the deepest tree depth per step.
    pub mean_depth: f64,
    /// Steps whose belief update found the observation impossible under every particle.
    pub deprivations: usize,
    /// Times a tree pool was full.
    pub arena_full: u64,
    /// Actions executed.
    pub actions: Vec<u8>,
    /// Whether the episode reached a terminal state.
    pub terminated: bool,
}

/// Runs one episode from `truth`, with the belief initialised by `prior`: the agent of the
/// chosen planner decides, the world steps and samples the observation, the agent observes.
pub fn run_episode<P, F>(
    problem: &P,
    ws: &mut Workspace<P>,
    cfg: &EpisodeConfig,
    truth: P::State,
    seeds: (u64, u64),
    prior: F,
) -> EpisodeResult
where
    P: Problem,
    F: FnMut(&mut Rng) -> P::State,
{
    match cfg.planner {
        PlannerKind::Shm => run_with(problem, &mut *ws.shm, cfg, false, truth, seeds, prior),
        PlannerKind::Pomcpow => run_with(problem, &mut *ws.pom, cfg, false, truth, seeds, prior),
        PlannerKind::Random => run_with(problem, &mut *ws.shm, cfg, true, truth, seeds, prior),
    }
}

/// The loop of [`run_episode`] for one agent; with `random`, actions are drawn uniformly from
/// the agent's generator instead of planned.
pub(crate) fn run_with<P, B, F, const PT: usize>(
    problem: &P,
    agent: &mut Agent<P, B, ParticleBelief<P::State, HOST_BELIEF>, HOST_NODES, HOST_EDGES, PT>,
    cfg: &EpisodeConfig,
    random: bool,
    truth: P::State,
    seeds: (u64, u64),
    prior: F,
) -> EpisodeResult
where
    P: Problem,
    B: Branching<P>,
    F: FnMut(&mut Rng) -> P::State,
{
    let mut world = rng_from_seed(seeds.0);
    let mut res = EpisodeResult::default();
    agent.set_tree_reuse(cfg.reuse);
    let started = agent
        .configure(cfg.search, cfg.budget)
        .and_then(|()| agent.start(seeds.1, cfg.particles.clamp(1, HOST_BELIEF), prior));
    if started.is_err() {
        return res;
    }
    let mut state = truth;
    let gamma = f64::from(problem.discount());
    let mut disc = 1.0f64;
    let (mut branch_sum, mut branch_steps, mut depth_sum) = (0.0f64, 0usize, 0.0f64);
    for t in 0..cfg.max_steps {
        if problem.is_terminal(&state) {
            res.terminated = true;
            break;
        }
        let start = Instant::now();
        let cpu0 = thread_cpu_seconds();
        let (action, stats) = if random {
            (
                below(agent.rng_mut(), problem.num_actions()) as Action,
                SearchStats::default(),
            )
        } else {
            match agent.decide(problem, &mut NoTicks) {
                Ok(d) => (d.action, d.stats),
                // Unreachable for a started agent with a valid scenario.
                Err(_) => (problem.safe_action(&state), SearchStats::default()),
            }
        };
        res.step_seconds.push(start.elapsed().as_secs_f64());
        if let (Some(a), Some(b)) = (cpu0, thread_cpu_seconds()) {
            res.step_cpu_seconds.push(b - a);
        }
        res.simulations += u64::from(stats.simulations);
        res.reused += u64::from(stats.reused);
        res.arena_full += u64::from(stats.arena_full);
        depth_sum += f64::from(stats.max_depth);
        if stats.sensing_edges > 0 {
            branch_sum += f64::from(stats.sensing_children) / f64::from(stats.sensing_edges);
            branch_steps += 1;
        }
        let step = problem.step(&state, action, &mut world);
        res.discounted_return += disc * f64::from(step.reward);
        res.total_reward += f64::from(step.reward);
        disc *= gamma;
        let obs = if problem.is_sensing(action) {
            problem.sample_observation(&step.state, action, &mut world)
        } else {
            problem.null_observation()
        };
        match agent.observe(problem, action, &obs) {
            Ok(UpdateEvent::Deprived) => res.deprivations += 1,
            Ok(UpdateEvent::Normal) => {}
            Err(_) => res.deprivations += 1,
        }
        state = step.state;
        res.actions.push(action);
        res.steps = t + 1;
    }
    if problem.is_terminal(&state) {
        res.terminated = true;
    }
    res.branches_per_sensing_node = if branch_steps > 0 {
        branch_sum / branch_steps as f64
    } else {
        0.0
    };
    res.mean_depth = if res.steps > 0 {
        depth_sum / res.steps as f64
    } else {
        0.0
    };
    res
}

/// CPU time of the calling thread, seconds (`CLOCK_THREAD_CPUTIME_ID`, nanosecond
/// resolution). Unlike wall-clock time it does not count the time the thread waited for a
/// core, which on a loaded machine can be most of it.
pub fn thread_cpu_seconds() -> Option<f64> {
    cpu_time::ThreadTime::try_now()
        .ok()
        .map(|t| t.as_duration().as_secs_f64())
}

/// A rayon pool whose threads have stacks large enough to build the planner storage.
pub fn pool(threads: Option<usize>) -> rayon::ThreadPool {
    let mut b = rayon::ThreadPoolBuilder::new().stack_size(512 << 20);
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    match b.build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("cannot build thread pool: {e}");
            std::process::exit(2)
        }
    }
}
