//! The C types of the mission runtime: the platform and storage a C caller supplies, and the
//! step records and summary the runtime hands back.

use core::ffi::c_void;

use shm_core::agent::AgentError;
use shm_core::problem::ObservationError;
use shm_flight::platform::ResetCause;
use shm_flight::recovery::{Found, SaveError};
use shm_flight::runtime::{EpisodeSummary, StepRecord};

use crate::status::{fallback_of, ShmFallback, ShmStatus};

/// Resumes from one mission record after which `mission_resume` refuses
/// (`SHM_STATUS_RESET_LOOP`): a reset that repeats at the same point is a fault of its own.
/// (C sees it from `export_common!`, once per library.)
///
/// cbindgen:ignore
pub const SHM_MAX_RESUMES: u32 = 3;
const _: () = assert!(SHM_MAX_RESUMES == shm_flight::recovery::MAX_RESUMES as u32);

/// Bytes of the unit every storage write of the mission runtime is a multiple of (offset and
/// length): a device whose program unit divides it is served. (C sees it from
/// `export_common!`.)
///
/// cbindgen:ignore
pub const SHM_WRITE_UNIT: usize = 64;

/// What the platform's `execute` callback did with an action.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShmExecuted {
    /// The action executed: the one asked for, or the vehicle's safe action when its interlock
    /// refused that one (then `blocked` is 1).
    pub action: u8,
    /// 1 if the mission goes on after this step, 0 if it ends (the goal is reached).
    pub go_on: u8,
    /// 1 if the interlock refused the action asked for and executed `action` instead.
    pub blocked: u8,
    /// Floats written to the observation buffer: the agent's observation length after a sensing
    /// action, 0 after one that does not sense. Any other value is refused as a wrong length.
    pub obs_len: usize,
    /// The step's reward (finite).
    pub reward: f32,
}

/// Executes `action` on the vehicle: writes what it observed to `obs[0..obs_cap]` and the rest
/// to `*out` (prefilled with the action asked for, `go_on` 1, `blocked` 0, `obs_len` 0,
/// `reward` 0). Returns 0 on success; any other value means nothing was executed and stops the
/// mission (`SHM_STATUS_PLATFORM_FAILED`) with its committed steps in storage.
pub type ShmExecuteFn = Option<
    unsafe extern "C" fn(
        ctx: *mut c_void,
        action: u8,
        obs: *mut f32,
        obs_cap: usize,
        out: *mut ShmExecuted,
    ) -> i32,
>;

/// The vehicle's safe action (its safe mode), executed when the agent has no decision to give.
pub type ShmSafeActionFn = Option<unsafe extern "C" fn(ctx: *mut c_void) -> u8>;

/// Kicks the watchdog (called once per step, before the decision).
pub type ShmKickFn = Option<unsafe extern "C" fn(ctx: *mut c_void)>;

/// The tick source the per-step deadline is counted on (an instruction or cycle counter).
pub type ShmTicksFn = Option<unsafe extern "C" fn(ctx: *mut c_void) -> u64>;

/// The vehicle a mission runs on. `execute` and `safe_action` are required; `kick` and `ticks`
/// may be null (no watchdog; no deadline).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ShmPlatform {
    /// Passed to every callback.
    pub ctx: *mut c_void,
    /// Executes an action.
    pub execute: ShmExecuteFn,
    /// The safe action.
    pub safe_action: ShmSafeActionFn,
    /// The watchdog kick, or null.
    pub kick: ShmKickFn,
    /// The tick source, or null.
    pub ticks: ShmTicksFn,
}

/// Reads `len` bytes of slot `slot` (0 or 1) from `offset` into `out`; 0 on success.
pub type ShmReadFn = Option<
    unsafe extern "C" fn(
        ctx: *mut c_void,
        slot: u32,
        offset: usize,
        out: *mut u8,
        len: usize,
    ) -> i32,
>;
/// Writes `len` bytes from `data` to slot `slot` at `offset`; 0 on success.
pub type ShmWriteFn = Option<
    unsafe extern "C" fn(
        ctx: *mut c_void,
        slot: u32,
        offset: usize,
        data: *const u8,
        len: usize,
    ) -> i32,
>;
/// Erases slot `slot` (afterwards its first bytes hold no valid record); 0 on success.
pub type ShmEraseFn = Option<unsafe extern "C" fn(ctx: *mut c_void, slot: u32) -> i32>;

/// The two checkpoint slots, in storage the caller supplies. Either kind:
///
/// * **memory-mapped** (`mapped` not null): the slots are the two halves of
///   `mapped[0..mapped_len]` (RAM kept across a reset, FRAM, MRAM); the agent saves into them
///   in place. The callbacks and `scratch` are unused.
/// * **through a driver** (`mapped` null): `read`, `write` and `erase` reach slots of
///   `slot_len` bytes each (EEPROM, FRAM or MRAM over a bus); `scratch` stages one frame.
///
/// Every write's offset and length are multiples of `SHM_WRITE_UNIT` (64) bytes, so any device
/// program unit (`granule`, a power of two) of at most 64 bytes is served; a larger one is
/// refused. After the driver's erase this layer writes zeros over the slot's record (so that the
/// slot holds no record whatever the erased state of the device) and later the record itself,
/// a second program of the same bytes: the device must allow a programmed page to be
/// programmed again (EEPROM, FRAM, MRAM). NOR flash, which must be erased first, is served by
/// the Rust runtime's `SlotStorage` (its protocol writes each granule once between erases) but
/// not through this C layout.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ShmStorage {
    /// The memory-mapped slots, or null for driver storage.
    pub mapped: *mut u8,
    /// Bytes at `mapped` (at least 2 × `shm_<agent>_slot_bytes()`).
    pub mapped_len: usize,
    /// The device's program unit in bytes: a power of two of at most 64 (1 for RAM and FRAM).
    pub granule: usize,
    /// 1 if the storage keeps its contents through a power loss (FRAM, MRAM, flash), 0 if
    /// only through a reset (RAM): decides what `mission_boot` does after a power-on.
    pub persistent: u8,
    /// Passed to the driver callbacks.
    pub ctx: *mut c_void,
    /// Bytes of each driver slot (at least `shm_<agent>_slot_bytes()`).
    pub slot_len: usize,
    /// Driver read.
    pub read: ShmReadFn,
    /// Driver write.
    pub write: ShmWriteFn,
    /// Driver erase.
    pub erase: ShmEraseFn,
    /// Staging for one frame with driver storage (at least `shm_<agent>_scratch_bytes()`).
    pub scratch: *mut u8,
    /// Bytes at `scratch`.
    pub scratch_len: usize,
}

/// Why an observation was refused (`SHM_OBSERVATION_ERROR_NONE` when it was not).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShmObservationError {
    /// Not refused.
    None = 0,
    /// A component is NaN or infinite.
    NonFinite = 1,
    /// A component is outside the scenario's sensor range.
    OutOfRange = 2,
    /// A component is subnormal.
    Subnormal = 3,
    /// The observation has the wrong number of components (the platform's `obs_len`).
    WrongLength = 4,
    /// The action does not exist.
    NoSuchAction = 5,
    /// A non-sensing action came back with an observation.
    UnexpectedObservation = 6,
}

impl From<ObservationError> for ShmObservationError {
    fn from(e: ObservationError) -> Self {
        match e {
            ObservationError::NonFinite => Self::NonFinite,
            ObservationError::OutOfRange => Self::OutOfRange,
            ObservationError::Subnormal => Self::Subnormal,
            ObservationError::WrongLength => Self::WrongLength,
            ObservationError::NoSuchAction => Self::NoSuchAction,
            ObservationError::UnexpectedObservation => Self::UnexpectedObservation,
        }
    }
}

/// What an event is.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShmEventKind {
    /// The belief was filled from the prior (`digest` is its digest; the other fields are 0).
    Start = 0,
    /// A step was executed.
    Step = 1,
}

/// One event of a mission: its start, or an executed step.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShmEvent {
    /// Start or step.
    pub kind: ShmEventKind,
    /// Step index from 0.
    pub t: u32,
    /// The action executed.
    pub action: u8,
    /// 1 if the belief update was a deprivation or the observation was refused.
    pub deprived: u8,
    /// 1 if the interlock refused the decided action (`action` is the safe action).
    pub blocked: u8,
    /// 1 if a failed integrity check could not be recovered (the action is the safe action).
    pub unrecovered: u8,
    /// Why the action is the safe action rather than the search's, if it is.
    pub fallback: ShmFallback,
    /// The reward.
    pub reward: f32,
    /// The belief digest after the update.
    pub digest: u32,
    /// Simulations run.
    pub simulations: u32,
    /// Nodes in the tree.
    pub nodes: u32,
    /// Edges in the tree.
    pub edges: u32,
    /// Particles deposited in the tree.
    pub particles: u32,
    /// Deepest tree depth reached.
    pub max_depth: u32,
    /// Times a pool was full.
    pub arena_full: u32,
    /// Ticks in the decision (0 without a tick source).
    pub plan_ticks: u64,
    /// Ticks in the belief update.
    pub update_ticks: u64,
    /// Ticks saving the step's checkpoint.
    pub checkpoint_ticks: u64,
    /// `SHM_STATUS_OK`, or why the agent refused the platform's observation (the belief is
    /// then as it was; `refused_detail` says what was wrong with it).
    pub refused: ShmStatus,
    /// What was wrong with a refused observation.
    pub refused_detail: ShmObservationError,
    /// `SHM_STATUS_OK`, or why the step's checkpoint could not be saved (the last committed one
    /// stays in storage).
    pub unsaved: ShmStatus,
    /// `SHM_STATUS_OK`, or what an integrity check found damaged during the step (the agent
    /// was restored from the last checkpoint and the step repeated).
    pub recovered: ShmStatus,
}

impl ShmEvent {
    /// The start event.
    pub(crate) fn start(digest: u32) -> Self {
        Self {
            kind: ShmEventKind::Start,
            t: 0,
            action: 0,
            deprived: 0,
            blocked: 0,
            unrecovered: 0,
            fallback: ShmFallback::None,
            reward: 0.0,
            digest,
            simulations: 0,
            nodes: 0,
            edges: 0,
            particles: 0,
            max_depth: 0,
            arena_full: 0,
            plan_ticks: 0,
            update_ticks: 0,
            checkpoint_ticks: 0,
            refused: ShmStatus::Ok,
            refused_detail: ShmObservationError::None,
            unsaved: ShmStatus::Ok,
            recovered: ShmStatus::Ok,
        }
    }

    /// A step's event; `length` is the platform adapter's own finding about the observation's
    /// length, which the agent never saw (it was handed a vector it had to refuse).
    pub(crate) fn step(r: &StepRecord, length: Option<ObservationError>) -> Self {
        let s = &r.stats;
        let (refused, refused_detail) = match (length, r.refused) {
            (Some(e), _) => (ShmStatus::BadObservation, e.into()),
            (None, Some(AgentError::Observation(e))) => {
                (AgentError::Observation(e).into(), e.into())
            }
            (None, Some(e)) => (e.into(), ShmObservationError::None),
            (None, None) => (ShmStatus::Ok, ShmObservationError::None),
        };
        Self {
            kind: ShmEventKind::Step,
            t: u32::from(r.t),
            action: r.action,
            deprived: u8::from(r.deprived),
            blocked: u8::from(r.blocked),
            unrecovered: u8::from(r.unrecovered),
            fallback: fallback_of(r.fallback),
            reward: r.reward,
            digest: r.digest,
            simulations: s.simulations,
            nodes: s.nodes,
            edges: s.edges,
            particles: s.particles,
            max_depth: u32::from(s.max_depth),
            arena_full: s.arena_full,
            plan_ticks: r.plan_ticks,
            update_ticks: r.update_ticks,
            checkpoint_ticks: r.checkpoint_ticks,
            refused,
            refused_detail,
            unsaved: r.unsaved.map_or(ShmStatus::Ok, save_status),
            recovered: r
                .recovered
                .map_or(ShmStatus::Ok, |c| AgentError::Corrupted(c).into()),
        }
    }
}

/// The status of a checkpoint that could not be saved.
pub(crate) fn save_status(e: SaveError) -> ShmStatus {
    match e {
        SaveError::Corrupted(c) => AgentError::Corrupted(c).into(),
        SaveError::Agent(a) => a.into(),
        SaveError::Storage(_) => ShmStatus::StorageFailed,
    }
}

/// Called with every event of a mission, as it happens (`event` is valid for the call only).
pub type ShmOnEventFn = Option<unsafe extern "C" fn(ctx: *mut c_void, event: *const ShmEvent)>;

/// The outcome of an episode.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShmSummary {
    /// Steps executed.
    pub steps: u32,
    /// Steps whose update was a deprivation or was refused.
    pub deprivations: u32,
    /// Steps whose planning failed.
    pub plan_failures: u32,
    /// 1 if the platform ended the mission (`go_on` 0).
    pub terminated: u8,
    /// Σ γᵗ rₜ (float, summed in step order).
    pub discounted_return: f32,
    /// Σ rₜ.
    pub total_reward: f32,
    /// Largest per-step tick count of the decision.
    pub worst_plan_ticks: u64,
}

impl From<&EpisodeSummary> for ShmSummary {
    fn from(s: &EpisodeSummary) -> Self {
        Self {
            steps: u32::from(s.steps),
            deprivations: u32::from(s.deprivations),
            plan_failures: u32::from(s.plan_failures),
            terminated: u8::from(s.terminated),
            discounted_return: s.discounted_return,
            total_reward: s.total_reward,
            worst_plan_ticks: s.worst_plan_ticks,
        }
    }
}

/// The committed record a start found in storage: what `mission_resume` goes on from.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShmFound {
    /// The episode.
    pub episode: u32,
    /// Steps committed in it.
    pub t: u32,
    /// Resumes from this record so far (at most `SHM_MAX_RESUMES`).
    pub resumes: u32,
    /// The slot (0 or 1).
    pub slot: u32,
}

impl From<&Found> for ShmFound {
    fn from(f: &Found) -> Self {
        Self {
            episode: f.record.episode,
            t: u32::from(f.record.t),
            resumes: u32::from(f.record.resumes),
            slot: u32::try_from(f.slot).unwrap_or(u32::MAX),
        }
    }
}

/// Why the processor last started, as the board's reset controller says.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShmResetCause {
    /// Power came on.
    PowerOn = 0,
    /// The watchdog expired.
    Watchdog = 1,
    /// A fault handler reset the processor.
    Fault = 2,
    /// Software asked for a reset.
    Software = 3,
    /// The board cannot tell.
    Unknown = 4,
}

impl ShmResetCause {
    /// The cause of a raw C value (any integer is safe to pass); `None` for a value that is no
    /// `shm_reset_cause`.
    pub(crate) fn of(raw: i32) -> Option<ResetCause> {
        Some(match raw {
            0 => ResetCause::PowerOn,
            1 => ResetCause::Watchdog,
            2 => ResetCause::Fault,
            3 => ResetCause::Software,
            4 => ResetCause::Unknown,
            _ => return None,
        })
    }
}
