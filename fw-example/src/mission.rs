//! The episode loop the firmware runs, shared with the host so that both execute one code path.
//!
//! An episode: fill the execution belief from the prior; then, until the true state is terminal
//! or `max_steps` steps have run: plan with the SHM planner from the belief, execute the action
//! in the simulated world (true transition and, for a sensing action, a sampled observation),
//! and fold the observation into the belief (predict, reweight with the full likelihood,
//! resample). Randomness comes in two independent streams derived from the run seed and the
//! episode index: the world's (truth, transitions, observations) and the agent's (planning and
//! filtering), as in `host-sim`'s episodes.
//!
//! The planning step's cost is measured with the caller's [`Ticks`] source (an instruction
//! counter on firmware, [`NoTicks`] on the host); it is the only target-dependent number.
#![forbid(unsafe_code)]

use shm_core::agent::{Agent, AgentError, Decision, Fallback};
use shm_core::belief::{FactoredBelief, FactoredProblem, ParticleBelief, UpdateEvent};
use shm_core::checkpoint::{CheckpointError, Checkpointed};
use shm_core::codec::{self, Crc32};
use shm_core::planner::ShmBranching;
use shm_core::planner::{Budget, SearchConfig, SearchStats, Ticks};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{rng_from_seed, Rng};

pub use shm_core::planner::NoTicks;

use crate::digest::BeliefDigest;

/// What the mission loop needs of a configuration's agent: the core's [`Agent`] with SHM
/// branching and either belief, started the way its belief starts. The compiler checks that a
/// configuration's `Agent` type implements it.
pub trait MissionAgent<P: Problem> {
    /// Configures the agent with the mission's search parameters and budget and starts it from
    /// the agent stream `seed`; `prior` draws a state of the initial belief from a generator.
    ///
    /// # Errors
    /// The agent's refusal (an invalid configuration, zero particles).
    fn begin<Pr: FnMut(&mut Rng) -> P::State>(
        &mut self,
        problem: &P,
        mission: &Mission,
        seed: u64,
        prior: Pr,
    ) -> Result<(), AgentError>;

    /// [`Agent::decide`].
    ///
    /// # Errors
    /// As [`Agent::decide`].
    fn decide<T: Ticks>(&mut self, problem: &P, ticks: &mut T) -> Result<Decision, AgentError>;

    /// [`Agent::observe`].
    ///
    /// # Errors
    /// As [`Agent::observe`].
    fn observe(&mut self, problem: &P, a: Action, o: &P::Obs) -> Result<UpdateEvent, AgentError>;

    /// [`Agent::save`].
    ///
    /// # Errors
    /// As [`Agent::save`].
    fn save(
        &self,
        tag: u32,
        world: Option<(&P::State, &Rng)>,
        buf: &mut [u8],
    ) -> Result<usize, AgentError>;

    /// [`Agent::load`].
    ///
    /// # Errors
    /// As [`Agent::load`].
    fn load(
        &mut self,
        problem: &P,
        tag: u32,
        buf: &[u8],
    ) -> Result<Option<(P::State, Rng)>, AgentError>;

    /// [`Agent::steps`].
    fn steps(&self) -> u32;

    /// The digest of the agent's belief ([`crate::digest`]).
    fn digest(&self) -> u32;
}

/// The parts of [`MissionAgent`] every belief shares.
macro_rules! mission_agent_common {
    () => {
        fn decide<T: Ticks>(&mut self, problem: &P, ticks: &mut T) -> Result<Decision, AgentError> {
            Agent::decide(self, problem, ticks)
        }

        fn observe(
            &mut self,
            problem: &P,
            a: Action,
            o: &P::Obs,
        ) -> Result<UpdateEvent, AgentError> {
            Agent::observe(self, problem, a, o)
        }

        fn save(
            &self,
            tag: u32,
            world: Option<(&P::State, &Rng)>,
            buf: &mut [u8],
        ) -> Result<usize, AgentError> {
            Agent::save(self, tag, world, buf)
        }

        fn load(
            &mut self,
            problem: &P,
            tag: u32,
            buf: &[u8],
        ) -> Result<Option<(P::State, Rng)>, AgentError> {
            Agent::load(self, problem, tag, buf)
        }

        fn steps(&self) -> u32 {
            Agent::steps(self)
        }

        fn digest(&self) -> u32 {
            self.belief().digest()
        }
    };
}

/// A particle-belief agent starts with `mission.particles` states drawn by `prior`.
impl<P, const BN: usize, const N: usize, const E: usize> MissionAgent<P>
    for Agent<P, ShmBranching, ParticleBelief<P::State, BN>, N, E, 0>
where
    P: Problem,
    P::State: serde::Serialize + serde::de::DeserializeOwned,
    ParticleBelief<P::State, BN>: Checkpointed<P> + BeliefDigest,
{
    fn begin<Pr: FnMut(&mut Rng) -> P::State>(
        &mut self,
        _problem: &P,
        mission: &Mission,
        seed: u64,
        prior: Pr,
    ) -> Result<(), AgentError> {
        self.configure(mission.search, mission.budget)?;
        self.start(seed, mission.particles.clamp(1, BN), prior)
    }

    mission_agent_common!();
}

/// A factored-belief agent starts from the scenario's prior marginals; of the prior it uses one
/// draw (from a generator of its own, so the agent stream is untouched), for the observable part
/// of the start state.
impl<P, const F: usize, const K: usize, const N: usize, const E: usize> MissionAgent<P>
    for Agent<P, ShmBranching, FactoredBelief<P::State, F, K>, N, E, 0>
where
    P: FactoredProblem<F, K>,
    P::State: serde::Serialize + serde::de::DeserializeOwned,
    FactoredBelief<P::State, F, K>: Checkpointed<P> + BeliefDigest,
{
    fn begin<Pr: FnMut(&mut Rng) -> P::State>(
        &mut self,
        problem: &P,
        mission: &Mission,
        seed: u64,
        mut prior: Pr,
    ) -> Result<(), AgentError> {
        self.configure(mission.search, mission.budget)?;
        let start = prior(&mut rng_from_seed(seed));
        self.start(problem, seed, start)
    }

    mission_agent_common!();
}

/// Settings of the episodes of one firmware configuration.
#[derive(Clone, Copy, Debug)]
pub struct Mission {
    /// Search parameters.
    pub search: SearchConfig,
    /// Per-step budget.
    pub budget: Budget,
    /// Particles in the execution belief (at most its capacity).
    pub particles: usize,
    /// Episode length limit.
    pub max_steps: u16,
}

/// One executed step.
#[derive(Clone, Copy, Debug)]
pub struct StepRecord {
    /// Step index from 0.
    pub t: u16,
    /// The action executed.
    pub action: Action,
    /// The immediate reward.
    pub reward: f32,
    /// The digest of the belief after the update ([`MissionAgent::digest`]).
    pub digest: u32,
    /// Ticks of the caller's counter spent in `plan` (instructions on firmware).
    pub plan_ticks: u64,
    /// Ticks spent in the belief update (predict, reweight, resample).
    pub update_ticks: u64,
    /// The search's counters.
    pub stats: SearchStats,
    /// Why the agent returned the scenario's safe action instead of the search's, if it did.
    pub fallback: Option<Fallback>,
    /// Whether the belief update was a deprivation (or was refused).
    pub deprived: bool,
}

/// What the loop reports as it goes.
#[derive(Clone, Copy, Debug)]
pub enum Event {
    /// The belief was filled from the prior; its digest.
    Start {
        /// The digest of the initial belief ([`MissionAgent::digest`]).
        digest: u32,
    },
    /// A step was executed.
    Step(StepRecord),
}

/// The outcome of an episode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeSummary {
    /// Steps executed.
    pub steps: u16,
    /// Σ γᵗ rₜ (f32, summed in step order).
    pub discounted_return: f32,
    /// Σ rₜ.
    pub total_reward: f32,
    /// Whether the true state became terminal.
    pub terminated: bool,
    /// Steps whose belief update was a deprivation or was refused.
    pub deprivations: u16,
    /// Steps whose planning failed.
    pub plan_failures: u16,
    /// Largest per-step tick count.
    pub worst_plan_ticks: u64,
}

/// Why an episode could not start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MissionError {
    /// The agent refused its configuration or its start (zero particles, an invalid search
    /// configuration).
    Agent(AgentError),
}

/// The (world, agent) seeds of episode `index` of a run seeded with `seed`.
pub use shm_core::rng::trial_seeds as episode_seeds;

/// An episode in progress: the true state, both generators, and the running summary. Stepping
/// it is the only way the loop advances, so an uninterrupted run and a run restored from a
/// checkpoint execute the same code.
struct Runner<'a, P: Problem, A: MissionAgent<P>> {
    problem: &'a P,
    agent: &'a mut A,
    mission: &'a Mission,
    state: P::State,
    world: Rng,
    t: u16,
    disc: f32,
    sum: EpisodeSummary,
}

impl<P: Problem, A: MissionAgent<P>> Runner<'_, P, A> {
    /// Whether the episode is over (terminal true state or the step limit).
    fn done(&self) -> bool {
        self.t >= self.mission.max_steps || self.problem.is_terminal(&self.state)
    }

    /// Plans, acts in the world, updates the belief; `None` when the episode is over.
    fn step<T: Ticks>(&mut self, ticks: &mut T) -> Option<StepRecord> {
        if self.done() {
            return None;
        }
        let problem = self.problem;
        let t0 = ticks.now();
        let decided = self.agent.decide(problem, ticks);
        let plan_ticks = ticks.now().wrapping_sub(t0);
        let (action, stats, fallback) = match decided {
            Ok(d) => (d.action, d.stats, d.fallback),
            // Unreachable for a started agent; the world still moves safely.
            Err(_) => (
                problem.safe_action(&self.state),
                SearchStats::default(),
                Some(Fallback::NoSimulation),
            ),
        };
        let step = problem.step(&self.state, action, &mut self.world);
        let obs = if problem.is_sensing(action) {
            problem.sample_observation(&step.state, action, &mut self.world)
        } else {
            problem.null_observation()
        };
        let u0 = ticks.now();
        let deprived = !matches!(
            self.agent.observe(problem, action, &obs),
            Ok(UpdateEvent::Normal)
        );
        let update_ticks = ticks.now().wrapping_sub(u0);
        self.state = step.state;
        let sum = &mut self.sum;
        sum.discounted_return += self.disc * step.reward;
        sum.total_reward += step.reward;
        self.disc *= problem.discount();
        let t = self.t;
        self.t += 1;
        sum.steps = self.t;
        sum.deprivations += u16::from(deprived);
        sum.plan_failures += u16::from(fallback.is_some());
        sum.worst_plan_ticks = sum.worst_plan_ticks.max(plan_ticks);
        Some(StepRecord {
            t,
            action,
            reward: step.reward,
            digest: self.agent.digest(),
            plan_ticks,
            update_ticks,
            stats,
            fallback,
            deprived,
        })
    }

    fn finish(mut self) -> EpisodeSummary {
        self.sum.terminated = self.problem.is_terminal(&self.state);
        self.sum
    }
}

/// Starts an episode: draws the truth from the world stream, configures the agent and starts
/// its mission from the agent stream (the agent fills its belief from `prior`).
fn start<'a, P, A, Tr, Pr>(
    problem: &'a P,
    agent: &'a mut A,
    mission: &'a Mission,
    seeds: (u64, u64),
    truth: Tr,
    prior: Pr,
) -> Result<Runner<'a, P, A>, MissionError>
where
    P: Problem,
    A: MissionAgent<P>,
    Tr: FnOnce(&mut Rng) -> P::State,
    Pr: FnMut(&mut Rng) -> P::State,
{
    let mut world = rng_from_seed(seeds.0);
    let state = truth(&mut world);
    agent
        .begin(problem, mission, seeds.1, prior)
        .map_err(MissionError::Agent)?;
    Ok(Runner {
        problem,
        agent,
        mission,
        state,
        world,
        t: 0,
        disc: 1.0,
        sum: EpisodeSummary::default(),
    })
}

/// Runs one episode. `truth` draws the true start state from the world stream, `prior` draws a
/// particle of the initial belief from the agent stream; `on_event` sees every step.
#[allow(clippy::too_many_arguments)]
pub fn run_episode<P, A, T, Tr, Pr, F>(
    problem: &P,
    agent: &mut A,
    mission: &Mission,
    seeds: (u64, u64),
    truth: Tr,
    prior: Pr,
    ticks: &mut T,
    mut on_event: F,
) -> Result<EpisodeSummary, MissionError>
where
    P: Problem,
    A: MissionAgent<P>,
    T: Ticks,
    Tr: FnOnce(&mut Rng) -> P::State,
    Pr: FnMut(&mut Rng) -> P::State,
    F: FnMut(&Event),
{
    let mut run = start(problem, agent, mission, seeds, truth, prior)?;
    on_event(&Event::Start {
        digest: run.agent.digest(),
    });
    while let Some(rec) = run.step(ticks) {
        on_event(&Event::Step(rec));
    }
    Ok(run.finish())
}

/// The outcome of a checkpoint-and-restart check ([`restart_check`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RestartReport {
    /// The step after which the checkpoint was taken.
    pub at: u16,
    /// The checkpoint's length in bytes.
    pub bytes: u32,
    /// The checkpoint frame's CRC-32 (equal on every target: the format is byte-exact).
    pub checkpoint_crc: u32,
    /// Steps after the checkpoint, uninterrupted and restored.
    pub remaining: [u16; 2],
    /// CRC-32 over (action, reward bits, belief digest) of every step after the checkpoint,
    /// uninterrupted and restored.
    pub trajectory_crc: [u32; 2],
}

impl RestartReport {
    /// Whether the restored run repeated the uninterrupted one exactly.
    pub fn identical(&self) -> bool {
        self.remaining[0] == self.remaining[1] && self.trajectory_crc[0] == self.trajectory_crc[1]
    }
}

/// Why a restart check could not run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum RestartError {
    /// The episode could not start.
    Mission(MissionError),
    /// The checkpoint could not be written or read back.
    Checkpoint(AgentError),
}

/// The episode of every configuration that is checkpointed and restarted after the episodes.
pub const RESTART_EPISODE: u64 = 0;
/// The step after which that episode is checkpointed.
pub const RESTART_AT: u16 = 10;

/// The mission identifier the firmware's checkpoints carry ("SHMC").
pub const CHECKPOINT_TAG: u32 = 0x5348_4D43;

/// Checkpoint and restart, as after a reset: runs an episode for `at` steps, saves the agent
/// (belief, generator, step count) and the world (true state, generator) to `buf`, runs on to
/// the end, then loads the checkpoint back into the agent, restores the world from it alone,
/// and runs the rest again. The two continuations must be identical.
#[allow(clippy::too_many_arguments)]
pub fn restart_check<P, A, T, Tr, Pr>(
    problem: &P,
    agent: &mut A,
    mission: &Mission,
    seeds: (u64, u64),
    truth: Tr,
    prior: Pr,
    at: u16,
    buf: &mut [u8],
    ticks: &mut T,
) -> Result<RestartReport, RestartError>
where
    P: Problem,
    A: MissionAgent<P>,
    T: Ticks,
    Tr: FnOnce(&mut Rng) -> P::State,
    Pr: FnMut(&mut Rng) -> P::State,
{
    let mut run =
        start(problem, agent, mission, seeds, truth, prior).map_err(RestartError::Mission)?;
    while run.t < at && run.step(ticks).is_some() {}
    let n = run
        .agent
        .save(CHECKPOINT_TAG, Some((&run.state, &run.world)), buf)
        .map_err(RestartError::Checkpoint)?;
    let (at, disc, sum) = (run.t, run.disc, run.sum);
    let first = continuation(&mut run, ticks);
    // "Reset": everything below comes from the checkpoint bytes (and the start-of-run values of
    // the summary, which the report does not compare).
    let blob = buf.get(..n).unwrap_or_default();
    let loaded = run
        .agent
        .load(problem, CHECKPOINT_TAG, blob)
        .map_err(RestartError::Checkpoint)?;
    let Some((state, world)) = loaded else {
        return Err(RestartError::Checkpoint(AgentError::Checkpoint(
            CheckpointError::Empty,
        )));
    };
    run.state = state;
    run.world = world;
    run.t = u16::try_from(run.agent.steps()).unwrap_or(u16::MAX);
    run.disc = disc;
    run.sum = sum;
    let second = continuation(&mut run, ticks);
    Ok(RestartReport {
        at,
        bytes: n as u32,
        // The frame's own CRC-32 (its trailer): a CRC over a frame *including* its trailer is
        // the same constant residue for every frame.
        checkpoint_crc: codec::crc32(blob.get(..n.saturating_sub(4)).unwrap_or_default()),
        remaining: [first.0, second.0],
        trajectory_crc: [first.1, second.1],
    })
}

/// Runs an episode to its end; returns the steps run and the CRC-32 of their (action, reward
/// bits, digest).
fn continuation<P, A, T>(run: &mut Runner<'_, P, A>, ticks: &mut T) -> (u16, u32)
where
    P: Problem,
    A: MissionAgent<P>,
    T: Ticks,
{
    let mut crc = Crc32::new();
    let mut steps = 0u16;
    while let Some(r) = run.step(ticks) {
        crc.push(r.action);
        crc.extend(&r.reward.to_bits().to_le_bytes());
        crc.extend(&r.digest.to_le_bytes());
        steps += 1;
    }
    (steps, crc.finish())
}
