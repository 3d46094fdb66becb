//! The mission loop: one agent driven against a [`Platform`], checkpointed after every step into
//! two slots of [`SlotStorage`], restored from the last checkpoint when an integrity check
//! fails, resumable after a reset, with a per-step deadline and a watchdog kick.
//!
//! A step: kick the watchdog; arm the agent's deadline ([`STEP_DEADLINE`] ticks); decide
//! (restoring the last checkpoint and deciding again once if an integrity check fails);
//! execute on the platform; fold the observation into the belief (restoring and repeating the
//! step once if the update finds damage); save the checkpoint into the slot that does not hold
//! the last one; report the step to `on_event`; commit the checkpoint's record. A reset (or a
//! power loss, on storage that keeps its contents) before the commit repeats the step and
//! reports it again, so no reported step is lost; a reset after it resumes from the step's
//! checkpoint ([`crate::recovery`] for what storage holds at every point).
//!
//! The cost of each part is measured on the caller's [`Ticks`] source (an instruction counter
//! on firmware, [`NoTicks`] on the host).
#![forbid(unsafe_code)]

use shm_core::agent::{AgentError, Decision, Fallback};
use shm_core::belief::{HypothesisPosterior, UpdateEvent};
use shm_core::checkpoint::CheckpointError;
use shm_core::codec::{self, Crc32};
use shm_core::integrity::Corruption;
use shm_core::planner::{Budget, SearchConfig, SearchStats, Ticks};
use shm_core::problem::{Action, Problem};
use shm_core::rng::Rng;

pub use shm_core::planner::NoTicks;

use crate::agent::MissionAgent;
use crate::platform::{Platform, PlatformError, Watchdog};
use crate::recovery::{Found, LoadError, Rebuild, Recovery, SaveError};
use crate::storage::SlotStorage;

/// Settings of a mission's episodes.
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
    /// P(h | data) after the update ([`MissionAgent::hypotheses`]; empty for a belief without
    /// hypotheses).
    pub hypotheses: HypothesisPosterior,
    /// Ticks of the caller's counter spent in `plan` (instructions on firmware).
    pub plan_ticks: u64,
    /// Ticks spent in the belief update (predict, reweight, resample).
    pub update_ticks: u64,
    /// The search's counters.
    pub stats: SearchStats,
    /// Why the agent returned the scenario's safe action instead of the search's, if it did.
    pub fallback: Option<Fallback>,
    /// Whether the belief update was a deprivation (or was refused: the platform's observation
    /// did not pass the agent's validation, see [`StepRecord::refused`]).
    pub deprived: bool,
    /// The agent's refusal of the platform's observation (a wrong length, a NaN, a value out of
    /// range), if it refused it: the belief is then as it was before the step.
    pub refused: Option<AgentError>,
    /// Ticks spent saving the recovery checkpoint after the step (0 without recovery).
    pub checkpoint_ticks: u64,
    /// Why the step's checkpoint could not be saved, if it could not (the last committed
    /// checkpoint stays in storage).
    pub unsaved: Option<SaveError>,
    /// What an integrity check found damaged during the step, if one did; the agent was then
    /// restored from the last checkpoint and the step repeated.
    pub recovered: Option<Corruption>,
    /// The recovery failed (the checkpoint or the scenario could not be restored): the step's
    /// action is the platform's safe action and the agent stays refused.
    pub unrecovered: bool,
    /// The agent accepted a decision while its belief was unsound (never, unless an upset
    /// struck between its checks).
    pub unsound: bool,
    /// The platform's interlock refused the decided action and executed its safe action,
    /// which `action` is ([`crate::platform::Executed::blocked`]).
    pub blocked: bool,
    /// The executed action was not legal in the true state (known to a simulation only).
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
    /// Whether the platform ended the mission ([`crate::platform::Executed::go_on`] false).
    pub terminated: bool,
    /// Steps whose belief update was a deprivation or was refused.
    pub deprivations: u16,
    /// Steps whose planning failed.
    pub plan_failures: u16,
    /// Largest per-step tick count.
    pub worst_plan_ticks: u64,
}

/// Why an episode could not start or go on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MissionError {
    /// The agent refused its configuration or its start (zero particles, an invalid search
    /// configuration).
    Agent(AgentError),
    /// The platform could not execute a step; the steps before it are committed.
    Platform(PlatformError),
}

/// Why a mission could not be resumed from storage after a reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ResumeError {
    /// The record has already been resumed [`crate::recovery::MAX_RESUMES`] times: the reset
    /// repeats at the same point.
    ResetLoop,
    /// The agent refused its configuration or the checkpoint (a checkpoint of another
    /// configuration or mission, a frame that does not check).
    Agent(AgentError),
    /// The platform refused the checkpoint's world, or could not execute a step after it.
    Platform(PlatformError),
    /// The checkpoint could not be read back from storage, copied, or its copy committed (or
    /// the slot to resume is not the later valid one in storage: [`LoadError::Empty`]).
    Load(LoadError),
}

/// The per-step deadline: a decision stops starting simulations this many ticks
/// (instructions on the firmware) after it began, the per-step instruction budget of
/// `memory-budget`. No undisturbed step comes near it (the worst is under 10 M on every
/// configuration), so it changes no decision; it bounds a step whose own counters an upset has
/// damaged. Without a clock ([`NoTicks`]) it never fires.
pub const STEP_DEADLINE: u64 = 50_000_000;

/// The mission identifier the runtime's checkpoints carry ("SHMC").
pub const CHECKPOINT_TAG: u32 = 0x5348_4D43;

/// The episode of every configuration that is checkpointed and restarted after the episodes.
pub const RESTART_EPISODE: u64 = 0;
/// The step after which that episode is checkpointed.
pub const RESTART_AT: u16 = 10;

/// An episode in progress: the platform, the running summary and the recovery slots. Stepping
/// it is the only way the loop advances, so an uninterrupted run and a run restored from a
/// checkpoint execute the same code.
struct Runner<'a, P: Problem, A, W, S: SlotStorage, D> {
    problem: &'a mut P,
    agent: &'a mut A,
    mission: &'a Mission,
    platform: &'a mut W,
    watchdog: &'a mut D,
    t: u16,
    disc: f32,
    sum: EpisodeSummary,
    recovery: Option<Recovery<'a, P, S>>,
    /// The platform could not execute the last step.
    failed: Option<PlatformError>,
}

impl<P, A, W, S, D> Runner<'_, P, A, W, S, D>
where
    P: Problem,
    A: MissionAgent<P>,
    W: Platform<P>,
    S: SlotStorage,
    D: Watchdog,
{
    /// Whether the episode is over (the platform ended it, the step limit, or a platform
    /// failure).
    fn done(&self) -> bool {
        self.t >= self.mission.max_steps || self.sum.terminated || self.failed.is_some()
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
        let Ok(blob) = rec.last_checkpoint() else {
            return false;
        };
        !blob.is_empty()
            && self.agent.reconfigure(self.mission).is_ok()
            && self
                .agent
                .load(&*self.problem, CHECKPOINT_TAG, blob)
                .is_ok()
    }

    /// Saves the agent and the platform's world as the recovery checkpoint, with the mission
    /// record (step, discount, summary), into the slot that does not hold the last one,
    /// checking the agent's seals before and after: the last checkpoint stays the one to
    /// restore if they are broken. (A restore after a failed check takes the agent only: the
    /// world has moved on. A resume after a reset takes both.)
    fn checkpoint(&mut self) -> Result<(), SaveError> {
        let (agent, problem) = (&*self.agent, &*self.problem);
        let world = self.platform.world();
        match self.recovery.as_mut() {
            Some(r) => r.save_with(self.t, self.disc, &self.sum, |slot| {
                agent.save_checked(problem, CHECKPOINT_TAG, world, slot)
            }),
            None => Ok(()),
        }
    }

    /// Makes the checkpoint saved with the step just reported the one to restore and to resume
    /// from ([`Recovery::commit`]). A record that cannot be written leaves the one before it
    /// in storage, and nothing to restore in the run.
    fn commit(&mut self) {
        if let Some(r) = self.recovery.as_mut() {
            let _ = r.commit();
        }
    }

    /// Arms the agent's per-step deadline: [`STEP_DEADLINE`] ticks from now.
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

    /// Plans, executes on the platform, updates the belief, checkpoints; `None` when the
    /// episode is over (or the platform failed: see [`Runner::failed`]).
    fn step<T: Ticks>(&mut self, ticks: &mut T) -> Option<StepRecord> {
        if self.done() {
            return None;
        }
        self.watchdog.kick();
        let (mut recovered, mut unrecovered) = (None, false);
        let t0 = ticks.now();
        let decided = self.decide(ticks, &mut recovered, &mut unrecovered);
        let plan_ticks = ticks.now().wrapping_sub(t0);
        let unsound = decided.is_ok() && !self.agent.sound(&*self.problem);
        let (action, stats, fallback) = match decided {
            Ok(d) => (d.action, d.stats, d.fallback),
            // A started agent refuses only when an integrity check failed and the checkpoint
            // could not be restored; the vehicle still moves safely.
            Err(_) => (
                self.platform.safe_action(&*self.problem),
                SearchStats::default(),
                Some(Fallback::NoSimulation),
            ),
        };
        let done = match self.platform.execute(&*self.problem, action) {
            Ok(d) => d,
            Err(e) => {
                self.failed = Some(e);
                return None;
            }
        };
        let problem = &*self.problem;
        let obs = done.observation;
        let u0 = ticks.now();
        let mut observed = self.agent.observe(problem, done.action, &obs);
        if let Err(AgentError::Corrupted(c)) = observed {
            // Damage found at (or left by) the update: restore, repeat the decision and fold
            // the observation in again.
            recovered = Some(c);
            observed = if self.redo(c, done.action, &obs, ticks) {
                Ok(UpdateEvent::Normal)
            } else {
                unrecovered = true;
                Err(AgentError::Corrupted(c))
            };
        }
        let refused = match observed {
            Err(e) if !matches!(e, AgentError::Corrupted(_)) => Some(e),
            _ => None,
        };
        let deprived = !matches!(observed, Ok(UpdateEvent::Normal));
        let update_ticks = ticks.now().wrapping_sub(u0);
        // The summary moves on before the checkpoint, which records it.
        let sum = &mut self.sum;
        sum.discounted_return += self.disc * done.reward;
        sum.total_reward += done.reward;
        sum.terminated = !done.go_on;
        self.disc *= self.problem.discount();
        let t = self.t;
        self.t += 1;
        sum.steps = self.t;
        sum.deprivations += u16::from(deprived);
        sum.plan_failures += u16::from(fallback.is_some());
        sum.worst_plan_ticks = sum.worst_plan_ticks.max(plan_ticks);
        let c0 = ticks.now();
        let mut unsaved = None;
        match self.checkpoint() {
            Ok(()) => {}
            Err(SaveError::Corrupted(c)) => {
                // Damage since the update's seal: the previous checkpoint is intact; restore
                // it, repeat the step and save again.
                recovered = Some(c);
                if self.redo(c, done.action, &obs, ticks) {
                    unsaved = self.checkpoint().err();
                } else {
                    unrecovered = true;
                }
            }
            Err(e) => unsaved = Some(e),
        }
        let checkpoint_ticks = if self.recovery.is_some() {
            ticks.now().wrapping_sub(c0)
        } else {
            0
        };
        Some(StepRecord {
            t,
            action: done.action,
            reward: done.reward,
            digest: self.agent.digest(),
            hypotheses: self.agent.hypotheses(),
            plan_ticks,
            update_ticks,
            stats,
            fallback,
            deprived,
            refused,
            checkpoint_ticks,
            unsaved,
            recovered,
            unrecovered,
            unsound,
            blocked: done.blocked,
            illegal: done.illegal,
        })
    }

    /// Runs the episode to its end, reporting and committing every step.
    fn run_to_end<T: Ticks, F: FnMut(&Event)>(
        &mut self,
        ticks: &mut T,
        on_event: &mut F,
    ) -> Result<EpisodeSummary, PlatformError> {
        while let Some(rec) = self.step(ticks) {
            on_event(&Event::Step(rec));
            self.commit();
        }
        match self.failed {
            Some(e) => Err(e),
            None => Ok(self.sum),
        }
    }
}

/// What a mission runs against: the platform, its storage and scratch, its watchdog.
#[derive(Debug)]
pub struct Vehicle<'a, W, S, D> {
    /// The platform that executes the actions.
    pub platform: &'a mut W,
    /// The two checkpoint slots (`None`: no checkpoints, no recovery).
    pub storage: Option<&'a mut S>,
    /// Staging for one frame on storage that is not memory-mapped (empty otherwise).
    pub scratch: &'a mut [u8],
    /// Kicked once per step.
    pub watchdog: &'a mut D,
}

/// Starts an episode: configures the agent and starts it from the agent stream `seed` (the
/// agent fills its belief from `prior`); with storage, saves the first recovery checkpoint
/// (committed once the start is reported).
#[allow(clippy::too_many_arguments)]
fn start<'a, P, A, W, S, D, Pr>(
    problem: &'a mut P,
    agent: &'a mut A,
    mission: &'a Mission,
    episode: u32,
    seed: u64,
    mut prior: Pr,
    vehicle: Vehicle<'a, W, S, D>,
    rebuild: Rebuild<P>,
) -> Result<Runner<'a, P, A, W, S, D>, MissionError>
where
    P: Problem,
    A: MissionAgent<P>,
    W: Platform<P>,
    S: SlotStorage,
    D: Watchdog,
    Pr: FnMut(&P, &mut Rng) -> P::State,
{
    {
        let p: &P = problem;
        agent
            .begin(p, mission, seed, |r: &mut Rng| prior(p, r))
            .map_err(MissionError::Agent)?;
    }
    let recovery = vehicle
        .storage
        .map(|s| Recovery::new(s, vehicle.scratch, episode, rebuild));
    let mut run = Runner {
        problem,
        agent,
        mission,
        platform: vehicle.platform,
        watchdog: vehicle.watchdog,
        t: 0,
        disc: 1.0,
        sum: EpisodeSummary::default(),
        recovery,
        failed: None,
    };
    let _ = run.checkpoint();
    Ok(run)
}

/// Runs episode `episode` of a mission: the agent starts from the agent stream `seed` with
/// `prior` drawing a particle of its initial belief, and is driven against the vehicle's
/// platform until the platform ends the mission or `mission.max_steps` steps have run;
/// `on_event` sees every step. With storage the agent is checkpointed after every step and
/// restored when an integrity check fails (with the scenario rebuilt by `rebuild` when its
/// tables were hit); see [`Recovery`].
///
/// # Errors
/// [`MissionError`]: the agent refused its start, or the platform failed (the steps before
/// are committed).
#[allow(clippy::too_many_arguments)]
pub fn run_episode<P, A, W, S, D, T, Pr, F>(
    problem: &mut P,
    agent: &mut A,
    mission: &Mission,
    episode: u32,
    seed: u64,
    prior: Pr,
    vehicle: Vehicle<'_, W, S, D>,
    rebuild: Rebuild<P>,
    ticks: &mut T,
    mut on_event: F,
) -> Result<EpisodeSummary, MissionError>
where
    P: Problem,
    A: MissionAgent<P>,
    W: Platform<P>,
    S: SlotStorage,
    D: Watchdog,
    T: Ticks,
    Pr: FnMut(&P, &mut Rng) -> P::State,
    F: FnMut(&Event),
{
    let mut run = start(
        problem, agent, mission, episode, seed, prior, vehicle, rebuild,
    )?;
    on_event(&Event::Start {
        digest: run.agent.digest(),
    });
    run.commit();
    run.run_to_end(ticks, &mut on_event)
        .map_err(MissionError::Platform)
}

/// Resumes an episode after a reset from storage, whose later valid slot
/// [`crate::recovery::find`] returned as `found`: copies that slot's checkpoint frame into the
/// other slot, configures the agent again, loads the agent and the platform's world from the
/// copy, commits the copy under a record that counts this resume (the next sequence number:
/// the copy is now the later valid slot), takes step, discount and summary from the record,
/// and runs the episode to its end as [`run_episode`] would have (`on_event` sees every step
/// after the checkpoint). With the same platform the steps are those of the uninterrupted
/// episode. Returns the episode's index and summary.
///
/// The slot `found` names is never written, so a reset or a power loss at any point of the
/// resume finds either it, as it was, or the committed copy (see [`crate::recovery`]). The
/// copy is committed after the agent has loaded it, so that the resume counted is one whose
/// checkpoint loads, and a frame read back damaged never replaces the one it was copied from;
/// a reset after the commit (in the first step, say) counts towards
/// [`crate::recovery::MAX_RESUMES`].
///
/// # Errors
/// [`ResumeError`]. [`ResumeError::ResetLoop`] after [`crate::recovery::MAX_RESUMES`] resumes
/// from the record; [`ResumeError::Load`] if `found` is not the later valid slot in `storage`
/// ([`LoadError::Empty`]) or storage refused the copy or its record
/// ([`LoadError::Storage`]). On a refusal before the commit (the agent's or the platform's,
/// or storage's) the record is not counted and the slot `found` names is still the later valid
/// one.
#[allow(clippy::too_many_arguments)]
pub fn resume_episode<P, A, W, S, D, T, F>(
    problem: &mut P,
    agent: &mut A,
    mission: &Mission,
    platform: &mut W,
    storage: &mut S,
    scratch: &mut [u8],
    watchdog: &mut D,
    found: &Found,
    rebuild: Rebuild<P>,
    ticks: &mut T,
    mut on_event: F,
) -> Result<(u32, EpisodeSummary), ResumeError>
where
    P: Problem,
    A: MissionAgent<P>,
    W: Platform<P>,
    S: SlotStorage,
    D: Watchdog,
    T: Ticks,
    F: FnMut(&Event),
{
    let mut recovery = Recovery::resume_uncommitted(storage, scratch, found, rebuild)?;
    agent.reconfigure(mission).map_err(ResumeError::Agent)?;
    let blob = recovery.last_checkpoint().map_err(ResumeError::Load)?;
    let world = agent
        .load(&*problem, CHECKPOINT_TAG, blob)
        .map_err(ResumeError::Agent)?;
    platform
        .restore_world(world)
        .map_err(ResumeError::Platform)?;
    recovery
        .commit()
        .map_err(|e| ResumeError::Load(LoadError::Storage(e)))?;
    let r = &found.record;
    let mut run = Runner {
        problem,
        agent,
        mission,
        platform,
        watchdog,
        t: r.t,
        disc: r.disc,
        sum: r.sum,
        recovery: Some(recovery),
        failed: None,
    };
    let sum = run
        .run_to_end(ticks, &mut on_event)
        .map_err(ResumeError::Platform)?;
    Ok((found.record.episode, sum))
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
    /// The platform refused the checkpoint's world.
    Platform(PlatformError),
}

/// Checkpoint and restart, as after a reset, without storage: runs an episode for `at` steps,
/// saves the agent (belief, generator, step count) and the platform's world to `buf`, runs on
/// to the end, then loads the checkpoint back into the agent, hands the world back to the
/// platform, and runs the rest again. The two continuations must be identical.
///
/// # Errors
/// [`RestartError`].
#[allow(clippy::too_many_arguments)]
pub fn restart_check<P, A, W, T, Pr>(
    problem: &mut P,
    agent: &mut A,
    mission: &Mission,
    seed: u64,
    prior: Pr,
    platform: &mut W,
    at: u16,
    buf: &mut [u8],
    ticks: &mut T,
) -> Result<RestartReport, RestartError>
where
    P: Problem,
    A: MissionAgent<P>,
    W: Platform<P>,
    T: Ticks,
    Pr: FnMut(&P, &mut Rng) -> P::State,
{
    fn no_rebuild<P>(_: &mut P) -> Result<(), &'static str> {
        Ok(())
    }
    let vehicle = Vehicle::<W, crate::storage::RamSlots<'_>, _> {
        platform,
        storage: None,
        scratch: &mut [],
        watchdog: &mut crate::platform::NoWatchdog,
    };
    let mut run = start(problem, agent, mission, 0, seed, prior, vehicle, no_rebuild)
        .map_err(RestartError::Mission)?;
    while run.t < at && run.step(ticks).is_some() {}
    let n = run
        .agent
        .save(CHECKPOINT_TAG, run.platform.world(), buf)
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
    if loaded.is_none() && run.platform.world().is_some() {
        return Err(RestartError::Checkpoint(AgentError::Checkpoint(
            CheckpointError::Empty,
        )));
    }
    run.platform
        .restore_world(loaded)
        .map_err(RestartError::Platform)?;
    run.t = u16::try_from(run.agent.steps()).unwrap_or(u16::MAX);
    run.failed = None;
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
fn continuation<P, A, W, S, D, T>(run: &mut Runner<'_, P, A, W, S, D>, ticks: &mut T) -> (u16, u32)
where
    P: Problem,
    A: MissionAgent<P>,
    W: Platform<P>,
    S: SlotStorage,
    D: Watchdog,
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
#[path = "runtime_tests.rs"]
mod tests;
