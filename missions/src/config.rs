//! What a firmware configuration is, as a trait the compiler checks, and the generic code that
//! runs any configuration: its episodes, its checkpoint-and-restart check, its sizes.
//!
//! A configuration ([`crate::configs`] holds the project's) names its scenario and agent types,
//! its mission (search parameters, budget, particles, episode length), its seeds and its
//! checkpoint buffer, and says how its scenario is built in place and how start states are
//! drawn. Everything else (the host run, the firmware entry point, the memory-budget tool's
//! sizes) is generic over [`Configuration`], so a configuration cannot be half-wired.
#![forbid(unsafe_code)]

use crate::line::Line;
use crate::world::{episode_seeds, SimWorld};
use shm_core::planner::{Budget, NoTicks, Ticks};
use shm_core::problem::{ConstInit, Problem};
use shm_core::rng::Rng;
use shm_flight::agent::MissionAgent;
use shm_flight::platform::{NoWatchdog, Watchdog};
use shm_flight::recovery::{slot_bytes, Found};
use shm_flight::runtime::{
    restart_check, resume_episode, run_episode, EpisodeSummary, Event, Mission, MissionError,
    RestartError, RestartReport, ResumeError, Vehicle, RESTART_AT, RESTART_EPISODE,
};
use shm_flight::storage::RamSlots;

/// One firmware configuration.
pub trait Configuration {
    /// The name in traces, in `memory-budget/budget.toml` and in the binary `fw-NAME`.
    const NAME: &'static str;
    /// The scenario.
    type Scenario: Problem;
    /// The agent (tree, belief, generator, configuration) the firmware keeps in a `static`.
    type Agent: MissionAgent<Self::Scenario>;
    /// The agent's tree type, whose size the tools report.
    type Tree;
    /// The agent's belief type, whose size the tools report.
    type Belief;
    /// Tree nodes, tree edges and belief particles (0 for a factored belief).
    const CAPACITIES: [usize; 3];
    /// Search parameters, per-step budget, particles, episode length.
    const MISSION: Mission;
    /// Run seed: episode `i` uses [`episode_seeds`]`(SEED, i)`.
    const SEED: u64;
    /// Episodes per firmware run.
    const EPISODES: u64;
    /// Bytes of one checkpoint slot: the largest checkpoint of this agent.
    const CHECKPOINT_BYTES: usize;
    /// Bytes of the recovery buffer: two checkpoint slots, each a mission record and a
    /// checkpoint (see [`shm_flight::recovery`]).
    const RECOVERY_BYTES: usize = 2 * slot_bytes(Self::CHECKPOINT_BYTES);
    /// Storage for the scenario before [`Configuration::init_problem`] (all zero bytes where
    /// possible, so that a `static` of it costs no flash).
    const PLACEHOLDER: Self::Scenario;
    /// The unconfigured agent (`Agent::new`), for a `static` initialiser.
    const EMPTY_AGENT: Self::Agent;

    /// Builds the scenario into `p` in place.
    ///
    /// # Errors
    /// The trace name of the scenario's typed error (see [`crate::trace`]) if its data were
    /// refused, such as `blob_crc` for a model blob whose CRC-32 does not match.
    fn init_problem(p: &mut Self::Scenario) -> Result<(), &'static str>;

    /// Draws a start state: the truth from the world stream, and the initial belief's states
    /// from the agent stream.
    fn initial_state(p: &Self::Scenario, rng: &mut Rng) -> <Self::Scenario as Problem>::State;
}

/// Episode `index` of configuration `C` (seeds [`episode_seeds`]`(C::SEED, index)`) in the
/// simulated world, kicking `watchdog` once per step.
///
/// # Errors
/// [`MissionError`] if the agent refused its configuration or start.
///
/// With `recovery_buf` (at least `C::RECOVERY_BYTES`: two checkpoint slots) the agent is
/// checkpointed into it after every step and restored from it, with the scenario rebuilt by
/// [`Configuration::init_problem`] when its tables were hit, if an integrity check fails.
pub fn episode<C: Configuration, T: Ticks, D: Watchdog, F: FnMut(&Event)>(
    p: &mut C::Scenario,
    agent: &mut C::Agent,
    index: u64,
    recovery_buf: Option<&mut [u8]>,
    watchdog: &mut D,
    ticks: &mut T,
    on_event: F,
) -> Result<EpisodeSummary, MissionError> {
    let ep = u32::try_from(index).unwrap_or(u32::MAX);
    let (world_seed, agent_seed) = episode_seeds(C::SEED, index);
    let mut world = SimWorld::new(&*p, world_seed, C::initial_state);
    let mut store = recovery_buf.map(RamSlots::new);
    let vehicle = Vehicle {
        platform: &mut world,
        storage: store.as_mut(),
        scratch: &mut [],
        watchdog,
    };
    run_episode(
        p,
        agent,
        &C::MISSION,
        ep,
        agent_seed,
        C::initial_state,
        vehicle,
        C::init_problem,
        ticks,
        on_event,
    )
}

/// Resumes the episode of configuration `C` that the recovery buffer's later valid record
/// (`found`, from [`shm_flight::recovery::find`]) names, after a reset ([`resume_episode`]):
/// the scenario `p` must have been built again first. The simulated world comes back from the
/// checkpoint. Returns the episode and its summary.
///
/// # Errors
/// [`ResumeError`].
pub fn resume<C: Configuration, T: Ticks, D: Watchdog, F: FnMut(&Event)>(
    p: &mut C::Scenario,
    agent: &mut C::Agent,
    buf: &mut [u8],
    found: &Found,
    watchdog: &mut D,
    ticks: &mut T,
    on_event: F,
) -> Result<(u32, EpisodeSummary), ResumeError> {
    let mut world = SimWorld::<C::Scenario>::new(&*p, 0, |_, _| ConstInit::INIT);
    resume_episode(
        p,
        agent,
        &C::MISSION,
        &mut world,
        &mut RamSlots::new(buf),
        &mut [],
        watchdog,
        found,
        C::init_problem,
        ticks,
        on_event,
    )
}

/// The checkpoint-and-restart check of episode [`RESTART_EPISODE`] at step [`RESTART_AT`]
/// ([`restart_check`]).
///
/// # Errors
/// [`RestartError`] if the episode could not start or the checkpoint was refused.
pub fn restart<C: Configuration, T: Ticks>(
    p: &mut C::Scenario,
    agent: &mut C::Agent,
    buf: &mut [u8],
    ticks: &mut T,
) -> Result<RestartReport, RestartError> {
    let (world_seed, agent_seed) = episode_seeds(C::SEED, RESTART_EPISODE);
    let mut world = SimWorld::new(&*p, world_seed, C::initial_state);
    restart_check(
        p,
        agent,
        &C::MISSION,
        agent_seed,
        C::initial_state,
        &mut world,
        RESTART_AT,
        buf,
        ticks,
    )
}

/// A configuration's resources, borrowed for a run, and the board's watchdog.
pub struct Job<'a, C: Configuration, D: Watchdog = NoWatchdog> {
    /// The scenario.
    pub problem: &'a mut C::Scenario,
    /// The agent.
    pub agent: &'a mut C::Agent,
    /// The recovery buffer: two checkpoint slots (at least `C::RECOVERY_BYTES`).
    pub buf: &'a mut [u8],
    /// Kicked once per step.
    pub watchdog: D,
}

impl<C: Configuration, D: Watchdog> core::fmt::Debug for Job<'_, C, D> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Job").field("config", &C::NAME).finish()
    }
}

impl<C: Configuration, D: Watchdog, T: Ticks> crate::trace::Runs<T> for Job<'_, C, D> {
    fn episode(
        &mut self,
        ep: u64,
        ticks: &mut T,
        on_event: &mut dyn FnMut(&Event),
    ) -> Result<EpisodeSummary, MissionError> {
        episode::<C, T, D, _>(
            self.problem,
            self.agent,
            ep,
            Some(&mut *self.buf),
            &mut self.watchdog,
            ticks,
            on_event,
        )
    }

    fn restart(&mut self, ticks: &mut T) -> Result<RestartReport, RestartError> {
        restart::<C, T>(self.problem, self.agent, self.buf, ticks)
    }

    fn resume(
        &mut self,
        found: &Found,
        ticks: &mut T,
        on_event: &mut dyn FnMut(&Event),
    ) -> Result<(u32, EpisodeSummary), ResumeError> {
        resume::<C, T, D, _>(
            self.problem,
            self.agent,
            self.buf,
            found,
            &mut self.watchdog,
            ticks,
            on_event,
        )
    }

    fn end_mission(&mut self) {
        // RAM slots refuse no erase of their own halves.
        let _ = shm_flight::recovery::clear(&mut RamSlots::new(self.buf));
    }
}

/// Largest recovery buffer (two checkpoint slots) [`run_on_host`] provides (a configuration
/// needing more is refused).
pub const HOST_CHECKPOINT_BYTES: usize = 128 * 1024;

/// Runs `episodes` episodes of `C` and its restart check with the agent and the checkpoint
/// buffer on the stack (a host convenience: call it from a thread with a few MiB of stack),
/// handing every trace line, without instruction counts, to `emit`. `None` if the scenario
/// could not be built or the configuration's recovery buffer exceeds [`HOST_CHECKPOINT_BYTES`];
/// otherwise whether every episode ran without error and the restart was identical.
pub fn run_on_host<C: Configuration>(episodes: u64, emit: &mut dyn FnMut(&Line)) -> Option<bool> {
    if C::RECOVERY_BYTES > HOST_CHECKPOINT_BYTES {
        return None;
    }
    let mut agent = C::EMPTY_AGENT;
    let mut buf = [0u8; HOST_CHECKPOINT_BYTES];
    let mut p = C::PLACEHOLDER;
    if let Err(e) = C::init_problem(&mut p) {
        let mut l = Line::new();
        crate::trace::init_error_line(&mut l, C::NAME, e);
        emit(&l);
        return None;
    }
    let mut job = Job::<C> {
        problem: &mut p,
        agent: &mut agent,
        buf: buf.get_mut(..C::RECOVERY_BYTES)?,
        watchdog: NoWatchdog,
    };
    let (ok, _) = crate::trace::run_all(C::NAME, episodes, &mut NoTicks, false, &mut job, emit);
    Some(ok)
}

/// `size_of` of a configuration's resources on the target this is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sizes {
    /// The agent (tree, belief, generator, configuration).
    pub agent: usize,
    /// The agent's tree.
    pub tree: usize,
    /// The agent's execution belief.
    pub belief: usize,
    /// One scenario state.
    pub state: usize,
    /// Tree capacities (nodes, edges) and belief capacity.
    pub capacities: [usize; 3],
    /// The per-step budget of the configuration's mission.
    pub budget: Budget,
}

/// [`Sizes`] of configuration `C`.
pub fn sizes<C: Configuration>() -> Sizes {
    Sizes {
        agent: core::mem::size_of::<C::Agent>(),
        tree: core::mem::size_of::<C::Tree>(),
        belief: core::mem::size_of::<C::Belief>(),
        state: core::mem::size_of::<<C::Scenario as Problem>::State>(),
        capacities: C::CAPACITIES,
        budget: C::MISSION.budget,
    }
}

/// Something done to every configuration in turn ([`crate::configs::for_each`]).
pub trait Visit {
    /// Called once per configuration.
    fn visit<C: Configuration>(&mut self);
}
