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
use shm_core::integrity::{Corruption, Seal};
use shm_core::planner::ShmBranching;
use shm_core::planner::{Budget, SearchConfig, SearchStats, Ticks};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{rng_from_seed, Rng};

pub use shm_core::planner::NoTicks;

use crate::digest::BeliefDigest;
use crate::recovery::{Found, Recovery};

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

    /// [`Agent::save_checked`].
    ///
    /// # Errors
    /// As [`Agent::save_checked`].
    fn save_checked(
        &self,
        problem: &P,
        tag: u32,
        world: Option<(&P::State, &Rng)>,
        buf: &mut [u8],
    ) -> Result<usize, AgentError>;

    /// [`Agent::set_deadline`].
    fn set_deadline(&mut self, deadline: Option<u64>);

    /// Configures the agent again with the mission's search parameters, budget and integrity
    /// checks (from the firmware image), as a recovery or a resume does before it loads the
    /// checkpoint: a checkpoint holds the belief, the generator and the step count, not the
    /// configuration.
    ///
    /// # Errors
    /// As [`Agent::configure`].
    fn reconfigure(&mut self, mission: &Mission) -> Result<(), AgentError>;

    /// [`Agent::steps`].
    fn steps(&self) -> u32;

    /// The digest of the agent's belief ([`crate::digest`]).
    fn digest(&self) -> u32;

    /// Whether the agent's belief is sound (finite, non-negative weights with a positive total,
    /// or marginals that are distributions): what the fault campaign checks after every
    /// decision the agent accepted.
    fn sound(&self, problem: &P) -> bool;

    /// Where the belief, the tree and the generator are in memory and how large they are (for
    /// the fault campaign's memory map).
    fn regions(&self) -> (Region, Region, Region);
}

/// A region of memory: its first byte's address and its length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// First byte.
    pub addr: usize,
    /// Bytes.
    pub len: usize,
}

impl Region {
    /// The region a value occupies.
    pub fn of<T: ?Sized>(v: &T) -> Self {
        Self {
            addr: core::ptr::from_ref(v).cast::<u8>() as usize,
            len: core::mem::size_of_val(v),
        }
    }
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

        fn save_checked(
            &self,
            problem: &P,
            tag: u32,
            world: Option<(&P::State, &Rng)>,
            buf: &mut [u8],
        ) -> Result<usize, AgentError> {
            Agent::save_checked(self, problem, tag, world, buf)
        }

        fn set_deadline(&mut self, deadline: Option<u64>) {
            Agent::set_deadline(self, deadline)
        }

        fn reconfigure(&mut self, mission: &Mission) -> Result<(), AgentError> {
            self.configure(mission.search, mission.budget)?;
            self.set_integrity_checks(!cfg!(feature = "no-integrity-checks"));
            Ok(())
        }

        fn steps(&self) -> u32 {
            Agent::steps(self)
        }

        fn digest(&self) -> u32 {
            self.belief().digest()
        }

        fn sound(&self, problem: &P) -> bool {
            shm_core::belief::Belief::seal(self.belief(), problem, &mut Seal::new()).is_ok()
        }

        fn regions(&self) -> (Region, Region, Region) {
            (
                Region::of(self.belief()),
                Region::of(self.tree()),
                Region::of(self.generator()),
            )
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
        self.set_integrity_checks(!cfg!(feature = "no-integrity-checks"));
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
        self.set_integrity_checks(!cfg!(feature = "no-integrity-checks"));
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
    /// Ticks spent saving the recovery checkpoint after the step (0 without recovery).
    pub checkpoint_ticks: u64,
    /// What an integrity check found damaged during the step, if one did; the agent was then
    /// restored from the last checkpoint and the step repeated.
    pub recovered: Option<Corruption>,
    /// The recovery failed (the checkpoint or the scenario could not be restored): the step's
    /// action is the scenario's safe action and the agent stays refused.
    pub unrecovered: bool,
    /// The agent accepted a decision while its belief was unsound (never, unless an upset
    /// struck between its checks).
    pub unsound: bool,
    /// The decided action was not legal in the true state when it reached the executor (an
    /// upset struck it after the agent's own check): the executor ran the scenario's safe
    /// action instead, and `action` is that one.
    pub blocked: bool,
    /// The executed action was not one of the scenario's legal actions in the true state.
    pub illegal: bool,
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
    problem: &'a mut P,
    agent: &'a mut A,
    mission: &'a Mission,
    state: P::State,
    world: Rng,
    t: u16,
    disc: f32,
    sum: EpisodeSummary,
    recovery: Option<Recovery<'a, P>>,
}

impl<P: Problem, A: MissionAgent<P>> Runner<'_, P, A> {
    /// Whether the episode is over (terminal true state or the step limit).
    fn done(&self) -> bool {
        self.t >= self.mission.max_steps || self.problem.is_terminal(&self.state)
    }

    /// Restores the agent from the last checkpoint (rebuilding the scenario first when its
    /// tables were hit); whether that worked.
    fn restore(&mut self, what: Corruption) -> bool {
        let Some(rec) = self.recovery.as_mut() else {
            return false;
        };
        if what == Corruption::Tables && (rec.rebuild())(self.problem).is_err() {
            return false;
        }
        let blob = rec.last_checkpoint();
        !blob.is_empty()
            && self.agent.reconfigure(self.mission).is_ok()
            && self
                .agent
                .load(&*self.problem, CHECKPOINT_TAG, blob)
                .is_ok()
    }

    /// Saves the agent and the world as the recovery checkpoint, with the mission record (step,
    /// discount, summary), into the slot that does not hold the last one, checking the agent's
    /// seals before and after: the last checkpoint stays the one to restore if they are broken.
    /// Returns what was found damaged, if anything. (A restore after a failed check takes the
    /// agent only: the world has moved on. A resume after a reset takes both.)
    fn checkpoint(&mut self) -> Option<Corruption> {
        let (agent, problem) = (&*self.agent, &*self.problem);
        let world = Some((&self.state, &self.world));
        self.recovery
            .as_mut()?
            .save_with(self.t, self.disc, &self.sum, |slot| {
                agent.save_checked(problem, CHECKPOINT_TAG, world, slot)
            })
    }

    /// Makes the checkpoint saved with the step just reported the one to restore and to resume
    /// from ([`Recovery::commit`]).
    fn commit(&mut self) {
        if let Some(r) = self.recovery.as_mut() {
            r.commit();
        }
    }

    /// Arms the agent's per-step watchdog: [`STEP_DEADLINE`] ticks from now.
    fn arm_deadline<T: Ticks>(&mut self, ticks: &mut T) {
        let now = ticks.now();
        self.agent
            .set_deadline(Some(now.saturating_add(STEP_DEADLINE)));
    }

    /// Restores the last checkpoint and repeats the step's decision (so that the generator
    /// advances as it did) and update with the executed `action` and its observation `obs`;
    /// whether that worked.
    fn redo<T: Ticks>(
        &mut self,
        what: Corruption,
        action: Action,
        obs: &P::Obs,
        ticks: &mut T,
    ) -> bool {
        if !self.restore(what) {
            return false;
        }
        self.arm_deadline(ticks);
        let _ = self.agent.decide(&*self.problem, ticks);
        self.agent.observe(&*self.problem, action, obs).is_ok()
    }

    /// Decides, restoring the last checkpoint and deciding again once if an integrity check
    /// fails; returns the decision and what was found damaged.
    fn decide<T: Ticks>(
        &mut self,
        ticks: &mut T,
        recovered: &mut Option<Corruption>,
        unrecovered: &mut bool,
    ) -> Result<Decision, AgentError> {
        self.arm_deadline(ticks);
        match self.agent.decide(&*self.problem, ticks) {
            Err(AgentError::Corrupted(c)) => {
                *recovered = Some(c);
                if !self.restore(c) {
                    *unrecovered = true;
                    return Err(AgentError::Corrupted(c));
                }
                self.arm_deadline(ticks);
                self.agent.decide(&*self.problem, ticks)
            }
            d => d,
        }
    }

    /// Plans, acts in the world, updates the belief; `None` when the episode is over.
    fn step<T: Ticks>(&mut self, ticks: &mut T) -> Option<StepRecord> {
        if self.done() {
            return None;
        }
        let (mut recovered, mut unrecovered) = (None, false);
        let t0 = ticks.now();
        let decided = self.decide(ticks, &mut recovered, &mut unrecovered);
        let plan_ticks = ticks.now().wrapping_sub(t0);
        let unsound = decided.is_ok() && !self.agent.sound(&*self.problem);
        let problem = &*self.problem;
        let (action, stats, fallback) = match decided {
            Ok(d) => (d.action, d.stats, d.fallback),
            // A started agent refuses only when an integrity check failed and the checkpoint
            // could not be restored; the world still moves safely.
            Err(_) => (
                problem.safe_action(&self.state),
                SearchStats::default(),
                Some(Fallback::NoSimulation),
            ),
        };
        let (action, blocked) = interlock(problem, &self.state, action);
        let illegal = !is_legal(problem, &self.state, action);
        let step = problem.step(&self.state, action, &mut self.world);
        let obs = if problem.is_sensing(action) {
            problem.sample_observation(&step.state, action, &mut self.world)
        } else {
            problem.null_observation()
        };
        let u0 = ticks.now();
        let mut observed = self.agent.observe(problem, action, &obs);
        if let Err(AgentError::Corrupted(c)) = observed {
            // Damage found at (or left by) the update: restore, repeat the decision and fold
            // the observation in again.
            recovered = Some(c);
            observed = if self.redo(c, action, &obs, ticks) {
                Ok(UpdateEvent::Normal)
            } else {
                unrecovered = true;
                Err(AgentError::Corrupted(c))
            };
        }
        let deprived = !matches!(observed, Ok(UpdateEvent::Normal));
        let update_ticks = ticks.now().wrapping_sub(u0);
        // The world and the summary move on before the checkpoint, which records them.
        self.state = step.state;
        let sum = &mut self.sum;
        sum.discounted_return += self.disc * step.reward;
        sum.total_reward += step.reward;
        self.disc *= self.problem.discount();
        let t = self.t;
        self.t += 1;
        sum.steps = self.t;
        sum.deprivations += u16::from(deprived);
        sum.plan_failures += u16::from(fallback.is_some());
        sum.worst_plan_ticks = sum.worst_plan_ticks.max(plan_ticks);
        let c0 = ticks.now();
        if let Some(c) = self.checkpoint() {
            // Damage since the update's seal: the previous checkpoint is intact; restore it,
            // repeat the step and save again.
            recovered = Some(c);
            if self.redo(c, action, &obs, ticks) {
                let _ = self.checkpoint();
            } else {
                unrecovered = true;
            }
        }
        let checkpoint_ticks = if self.recovery.is_some() {
            ticks.now().wrapping_sub(c0)
        } else {
            0
        };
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
            checkpoint_ticks,
            recovered,
            unrecovered,
            unsound,
            blocked,
            illegal,
        })
    }

    fn finish(mut self) -> EpisodeSummary {
        self.sum.terminated = self.problem.is_terminal(&self.state);
        self.sum
    }
}

/// Whether `a` is one of the scenario's legal actions in `state` (all actions when the
/// scenario declares none).
fn is_legal<P: Problem>(problem: &P, state: &P::State, a: Action) -> bool {
    let na = problem.num_actions();
    let legal = match problem.legal_actions(state) & shm_core::problem::all_actions(na) {
        0 => shm_core::problem::all_actions(na),
        m => m,
    };
    usize::from(a) < na && (legal >> a) & 1 == 1
}

/// The executor's interlock: the agent checked its action, but the value can be struck on
/// its way to the executor; an action that is not legal in the true state is not executed,
/// the scenario's safe action is. Returns the action to execute and whether it was blocked.
fn interlock<P: Problem>(problem: &P, state: &P::State, a: Action) -> (Action, bool) {
    if is_legal(problem, state, a) {
        (a, false)
    } else {
        (problem.safe_action(state), true)
    }
}

/// Starts an episode: draws the truth from the world stream, configures the agent and starts
/// its mission from the agent stream (the agent fills its belief from `prior`); with
/// `recovery`, saves the first recovery checkpoint (committed once the start is reported).
#[allow(clippy::too_many_arguments)]
fn start<'a, P, A, Tr, Pr>(
    problem: &'a mut P,
    agent: &'a mut A,
    mission: &'a Mission,
    seeds: (u64, u64),
    truth: Tr,
    prior: Pr,
    recovery: Option<Recovery<'a, P>>,
) -> Result<Runner<'a, P, A>, MissionError>
where
    P: Problem,
    A: MissionAgent<P>,
    Tr: FnOnce(&P, &mut Rng) -> P::State,
    Pr: FnMut(&P, &mut Rng) -> P::State,
{
    let mut world = rng_from_seed(seeds.0);
    let mut prior = prior;
    let state = truth(problem, &mut world);
    {
        let p: &P = problem;
        agent
            .begin(p, mission, seeds.1, |r: &mut Rng| prior(p, r))
            .map_err(MissionError::Agent)?;
    }
    let mut run = Runner {
        problem,
        agent,
        mission,
        state,
        world,
        t: 0,
        disc: 1.0,
        sum: EpisodeSummary::default(),
        recovery,
    };
    run.checkpoint();
    Ok(run)
}

/// Runs one episode. `truth` draws the true start state from the world stream, `prior` draws a
/// particle of the initial belief from the agent stream; `on_event` sees every step. With
/// `recovery` the agent is checkpointed after every step and restored when an integrity check
/// fails (see [`Recovery`]).
#[allow(clippy::too_many_arguments)]
pub fn run_episode<P, A, T, Tr, Pr, F>(
    problem: &mut P,
    agent: &mut A,
    mission: &Mission,
    seeds: (u64, u64),
    truth: Tr,
    prior: Pr,
    recovery: Option<Recovery<'_, P>>,
    ticks: &mut T,
    mut on_event: F,
) -> Result<EpisodeSummary, MissionError>
where
    P: Problem,
    A: MissionAgent<P>,
    T: Ticks,
    Tr: FnOnce(&P, &mut Rng) -> P::State,
    Pr: FnMut(&P, &mut Rng) -> P::State,
    F: FnMut(&Event),
{
    let mut run = start(problem, agent, mission, seeds, truth, prior, recovery)?;
    on_event(&Event::Start {
        digest: run.agent.digest(),
    });
    run.commit();
    while let Some(rec) = run.step(ticks) {
        on_event(&Event::Step(rec));
        run.commit();
    }
    Ok(run.finish())
}

/// Why a mission could not be resumed from its recovery buffer after a reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ResumeError {
    /// The record has already been resumed [`crate::recovery::MAX_RESUMES`] times: the reset
    /// repeats at the same point.
    ResetLoop,
    /// The agent refused its configuration or the checkpoint.
    Agent(AgentError),
    /// The checkpoint holds no world.
    NoWorld,
}

/// Resumes an episode after a reset from the recovery buffer `buf`, whose later valid slot
/// [`crate::recovery::find`] returned as `found`: configures the agent again, loads the agent
/// and the world from that slot's checkpoint, takes step, discount and summary from its
/// record, and runs the episode to its end as [`run_episode`] would have (`on_event` sees every
/// step after the checkpoint). With the same world the steps are those of the uninterrupted
/// episode. Returns the episode's index and summary.
///
/// # Errors
/// [`ResumeError`]; the buffer's record then still counts the attempt.
#[allow(clippy::too_many_arguments)]
pub fn resume_episode<P, A, T, F>(
    problem: &mut P,
    agent: &mut A,
    mission: &Mission,
    buf: &mut [u8],
    found: &Found,
    rebuild: crate::recovery::Rebuild<P>,
    ticks: &mut T,
    mut on_event: F,
) -> Result<(u32, EpisodeSummary), ResumeError>
where
    P: Problem,
    A: MissionAgent<P>,
    T: Ticks,
    F: FnMut(&Event),
{
    let recovery = Recovery::resume(buf, found, rebuild).ok_or(ResumeError::ResetLoop)?;
    agent.reconfigure(mission).map_err(ResumeError::Agent)?;
    let loaded = agent
        .load(&*problem, CHECKPOINT_TAG, recovery.last_checkpoint())
        .map_err(ResumeError::Agent)?;
    let (state, world) = loaded.ok_or(ResumeError::NoWorld)?;
    let r = &found.record;
    let mut run = Runner {
        problem,
        agent,
        mission,
        state,
        world,
        t: r.t,
        disc: r.disc,
        sum: r.sum,
        recovery: Some(recovery),
    };
    while let Some(rec) = run.step(ticks) {
        on_event(&Event::Step(rec));
        run.commit();
    }
    Ok((found.record.episode, run.finish()))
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

/// The per-step watchdog: a decision stops starting simulations this many ticks (instructions
/// on the firmware) after it began, the per-step instruction budget of `memory-budget`. No
/// undisturbed step comes near it (the worst is under 10 M on every configuration), so it
/// changes no decision; it bounds a step whose own counters an upset has damaged. Without a
/// clock ([`NoTicks`]) it never fires.
pub const STEP_DEADLINE: u64 = 50_000_000;

/// The mission identifier the firmware's checkpoints carry ("SHMC").
pub const CHECKPOINT_TAG: u32 = 0x5348_4D43;

/// Checkpoint and restart, as after a reset: runs an episode for `at` steps, saves the agent
/// (belief, generator, step count) and the world (true state, generator) to `buf`, runs on to
/// the end, then loads the checkpoint back into the agent, restores the world from it alone,
/// and runs the rest again. The two continuations must be identical.
#[allow(clippy::too_many_arguments)]
pub fn restart_check<P, A, T, Tr, Pr>(
    problem: &mut P,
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
    Tr: FnOnce(&P, &mut Rng) -> P::State,
    Pr: FnMut(&P, &mut Rng) -> P::State,
{
    let mut run =
        start(problem, agent, mission, seeds, truth, prior, None).map_err(RestartError::Mission)?;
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
        .load(&*run.problem, CHECKPOINT_TAG, blob)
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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
#[path = "mission_tests.rs"]
mod tests;
