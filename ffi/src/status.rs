//! Status codes, their messages, and the decision record, as C sees them.

use core::ffi::c_char;

use shm_core::agent::{AgentError, Decision, Fallback};
use shm_core::checkpoint::CheckpointError;
use shm_core::codec::CodecError;
use shm_core::integrity::Corruption;
use shm_core::planner::PlanError;
use shm_core::problem::ObservationError;

/// The outcome of every call. `SHM_STATUS_OK` is 0; every other value is a refusal that left
/// the block as it was (except where a function's documentation says otherwise).
#[repr(C)]
#[must_use]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShmStatus {
    /// Success.
    Ok = 0,
    /// A required pointer argument is null.
    NullPointer = 1,
    /// The block is not aligned to `shm_<agent>_block_align()`.
    Misaligned = 2,
    /// A buffer (the block at init, a checkpoint or observation buffer) is too short.
    ShortBuffer = 3,
    /// A buffer or output argument overlaps the agent's block.
    Aliased = 4,
    /// The block was never initialised by this agent's init (or belongs to another agent).
    NotInitialised = 5,
    /// The block's last init failed; init it again before any other call.
    InitFailed = 6,
    /// Calls out of order: observe before decide, decide twice without observe, the last
    /// decision before any decision.
    OutOfOrder = 7,
    /// The action does not exist in this scenario.
    BadAction = 8,
    /// The observation was refused (wrong length, non-finite, out of range, subnormal, or an
    /// observation for an action that does not sense / none for one that does).
    BadObservation = 9,
    /// The scenario's data (map, model blob) were refused at init.
    ScenarioRefused = 10,
    /// The search configuration was refused.
    BadConfig = 11,
    /// The belief could not be filled.
    BeliefRefused = 12,
    /// The scenario's action count or safe action is out of range.
    BadProblem = 13,
    /// Checkpoint: the frame is damaged or of another kind, or its payload does not decode.
    CheckpointFrame = 14,
    /// Checkpoint: another mission's tag.
    CheckpointTag = 15,
    /// Checkpoint: it holds no particle.
    CheckpointEmpty = 16,
    /// Checkpoint: more particles than the belief's capacity.
    CheckpointCapacity = 17,
    /// Checkpoint: bad weights.
    CheckpointWeights = 18,
    /// Checkpoint: a state that is not this scenario's.
    CheckpointState = 19,
    /// Checkpoint: an all-zero generator state.
    CheckpointRng = 20,
    /// Checkpoint: another kind of belief.
    CheckpointBeliefKind = 21,
    /// No simulated world was started in this block.
    NoWorld = 22,
    /// An integrity check found the belief changed since it was sealed (a memory upset):
    /// load the last checkpoint, then repeat the step.
    CorruptedBelief = 23,
    /// An integrity check found a non-finite or unnormalised belief: load the last checkpoint,
    /// then repeat the step.
    CorruptedNonFinite = 24,
    /// An integrity check found the generator, configuration or step count changed: load the
    /// last checkpoint, then repeat the step.
    CorruptedControl = 25,
    /// An integrity check found the scenario's tables changed: init the block again from the
    /// scenario blob, load the last checkpoint, then repeat the step.
    CorruptedTables = 26,
    /// Mission: the platform's `execute` callback reported a failure; the steps before are
    /// committed in storage.
    PlatformFailed = 27,
    /// Mission: storage holds no committed record to resume.
    NoCheckpoint = 28,
    /// Mission: the record has been resumed `SHM_MAX_RESUMES` times (the reset repeats at the
    /// same point); start a new mission.
    ResetLoop = 29,
    /// Mission: storage refused a read, write or erase.
    StorageFailed = 30,
    /// An argument is outside its declared range (a storage granule that is not a power of two
    /// of at most 64, a missing callback, a reset cause that is no `shm_reset_cause`).
    BadArgument = 31,
    /// Mission: the platform returned a non-finite reward; the steps before are committed.
    BadReward = 32,
    /// Checkpoint: saved by another configuration (another agent, or the same scenario with
    /// other settings): a checkpoint's header, or a mission slot's configuration unit, names
    /// another configuration. Checked before anything else of the checkpoint.
    CheckpointOtherConfiguration = 33,
}

impl From<AgentError> for ShmStatus {
    fn from(e: AgentError) -> Self {
        match e {
            AgentError::NotConfigured | AgentError::NotStarted => Self::NotInitialised,
            AgentError::Config(_) => Self::BadConfig,
            AgentError::Belief(_) => Self::BeliefRefused,
            AgentError::Observation(ObservationError::NoSuchAction) => Self::BadAction,
            AgentError::Observation(_) => Self::BadObservation,
            AgentError::Checkpoint(c) => match c {
                CheckpointError::Codec(CodecError::BufferTooSmall) => Self::ShortBuffer,
                CheckpointError::Codec(_) => Self::CheckpointFrame,
                CheckpointError::WrongTag => Self::CheckpointTag,
                CheckpointError::Empty => Self::CheckpointEmpty,
                CheckpointError::Capacity => Self::CheckpointCapacity,
                CheckpointError::BadWeights => Self::CheckpointWeights,
                CheckpointError::InvalidState => Self::CheckpointState,
                CheckpointError::BadRng => Self::CheckpointRng,
                CheckpointError::OtherBelief => Self::CheckpointBeliefKind,
            },
            AgentError::BadProblem => Self::BadProblem,
            AgentError::Corrupted(c) => match c {
                Corruption::Belief => Self::CorruptedBelief,
                Corruption::NonFinite => Self::CorruptedNonFinite,
                Corruption::Control => Self::CorruptedControl,
                Corruption::Tables => Self::CorruptedTables,
            },
        }
    }
}

/// Every status, in code order (for the message table and the tests).
pub const ALL_STATUSES: [ShmStatus; 34] = [
    ShmStatus::Ok,
    ShmStatus::NullPointer,
    ShmStatus::Misaligned,
    ShmStatus::ShortBuffer,
    ShmStatus::Aliased,
    ShmStatus::NotInitialised,
    ShmStatus::InitFailed,
    ShmStatus::OutOfOrder,
    ShmStatus::BadAction,
    ShmStatus::BadObservation,
    ShmStatus::ScenarioRefused,
    ShmStatus::BadConfig,
    ShmStatus::BeliefRefused,
    ShmStatus::BadProblem,
    ShmStatus::CheckpointFrame,
    ShmStatus::CheckpointTag,
    ShmStatus::CheckpointEmpty,
    ShmStatus::CheckpointCapacity,
    ShmStatus::CheckpointWeights,
    ShmStatus::CheckpointState,
    ShmStatus::CheckpointRng,
    ShmStatus::CheckpointBeliefKind,
    ShmStatus::NoWorld,
    ShmStatus::CorruptedBelief,
    ShmStatus::CorruptedNonFinite,
    ShmStatus::CorruptedControl,
    ShmStatus::CorruptedTables,
    ShmStatus::PlatformFailed,
    ShmStatus::NoCheckpoint,
    ShmStatus::ResetLoop,
    ShmStatus::StorageFailed,
    ShmStatus::BadArgument,
    ShmStatus::BadReward,
    ShmStatus::CheckpointOtherConfiguration,
];

/// The message of a status code; `None` for a value that is no status.
pub fn message(code: i32) -> Option<&'static core::ffi::CStr> {
    let s = ALL_STATUSES.get(usize::try_from(code).ok()?)?;
    Some(match s {
        ShmStatus::Ok => c"ok",
        ShmStatus::NullPointer => c"a required pointer argument is null",
        ShmStatus::Misaligned => c"the block is not aligned to the agent's block alignment",
        ShmStatus::ShortBuffer => c"a buffer is too short",
        ShmStatus::Aliased => c"a buffer or output argument overlaps the agent's block",
        ShmStatus::NotInitialised => c"the block was not initialised by this agent's init",
        ShmStatus::InitFailed => c"the block's last init failed",
        ShmStatus::OutOfOrder => c"calls out of order (decide and observe alternate)",
        ShmStatus::BadAction => c"no such action in this scenario",
        ShmStatus::BadObservation => c"observation refused",
        ShmStatus::ScenarioRefused => c"scenario data refused at init",
        ShmStatus::BadConfig => c"search configuration refused",
        ShmStatus::BeliefRefused => c"belief could not be filled",
        ShmStatus::BadProblem => c"scenario action count or safe action out of range",
        ShmStatus::CheckpointFrame => c"checkpoint frame damaged or of another kind",
        ShmStatus::CheckpointTag => c"checkpoint of another mission",
        ShmStatus::CheckpointEmpty => c"checkpoint holds no particle",
        ShmStatus::CheckpointCapacity => c"checkpoint holds more particles than the capacity",
        ShmStatus::CheckpointWeights => c"checkpoint weights invalid",
        ShmStatus::CheckpointState => c"checkpoint holds a state that is not this scenario's",
        ShmStatus::CheckpointRng => c"checkpoint generator state invalid",
        ShmStatus::CheckpointBeliefKind => c"checkpoint holds another kind of belief",
        ShmStatus::NoWorld => c"no simulated world was started in this block",
        ShmStatus::CorruptedBelief => c"integrity check: the belief changed since it was sealed",
        ShmStatus::CorruptedNonFinite => c"integrity check: the belief is non-finite",
        ShmStatus::CorruptedControl => c"integrity check: generator or configuration changed",
        ShmStatus::CorruptedTables => c"integrity check: the scenario's tables changed",
        ShmStatus::PlatformFailed => c"the platform's execute callback reported a failure",
        ShmStatus::NoCheckpoint => c"storage holds no committed mission record to resume",
        ShmStatus::ResetLoop => c"the mission record was resumed too often: the reset repeats",
        ShmStatus::StorageFailed => c"storage refused a read, write or erase",
        ShmStatus::BadArgument => c"an argument is outside its declared range",
        ShmStatus::BadReward => c"the platform returned a non-finite reward",
        ShmStatus::CheckpointOtherConfiguration => c"checkpoint of another configuration",
    })
}

// The message of an unknown status value.
const UNKNOWN: &core::ffi::CStr = c"unknown status";

/// The message pointer for C.
pub fn message_ptr(code: i32) -> *const c_char {
    message(code).unwrap_or(UNKNOWN).as_ptr()
}

/// Why a decision is the scenario's safe action rather than the search's.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShmFallback {
    /// The action came from the search.
    None = 0,
    /// The search ran but no simulation reached an action.
    NoSimulation = 1,
    /// The search configuration was refused.
    Config = 2,
    /// The belief was empty.
    EmptyBelief = 3,
    /// The scenario's action count or safe action is out of range.
    BadProblem = 4,
    /// The tree cannot hold the root.
    NoRoom = 5,
    /// The search returned an action that is not legal here (a memory upset in the tree).
    IllegalAction = 6,
}

/// A decision: the action, its value, the search's counters and the fallback reason.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShmDecision {
    /// The action to execute.
    pub action: u8,
    /// Why the action is the safe action, if it is.
    pub fallback: ShmFallback,
    /// Its Q value (0 for the safe action).
    pub q: f32,
    /// Simulations run.
    pub simulations: u32,
    /// Generative steps taken.
    pub transitions: u32,
    /// Nodes in the tree at the end.
    pub nodes: u32,
    /// Edges in the tree at the end.
    pub edges: u32,
    /// Particles deposited in the tree.
    pub particles: u32,
    /// Deepest tree depth a simulation reached.
    pub max_depth: u32,
    /// Times a pool was full.
    pub arena_full: u32,
}

/// The core's `MAX_HYPOTHESES`, for `export_common!`'s check of `SHM_MAX_HYPOTHESES` (the
/// 8 of [`ShmHypotheses::p`]); not part of the C header.
#[doc(hidden)]
pub const REPORTED_HYPOTHESES: usize = shm_core::belief::MAX_HYPOTHESES;
const _: () = assert!(REPORTED_HYPOTHESES == 8);

/// P(h | data) over an agent's investigation hypotheses (`count` of them, at most
/// `SHM_MAX_HYPOTHESES`; 0 for an agent whose belief has none): which hypothesis the data
/// support, and how strongly.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShmHypotheses {
    /// Number of hypotheses; `p[count..]` are 0.
    pub count: u8,
    /// P(h = i | data) for i below `count`.
    pub p: [f32; 8],
}

impl From<shm_core::belief::HypothesisPosterior> for ShmHypotheses {
    fn from(h: shm_core::belief::HypothesisPosterior) -> Self {
        let mut p = [0.0f32; 8];
        for (d, &s) in p.iter_mut().zip(h.as_slice()) {
            *d = s;
        }
        Self {
            count: u8::try_from(h.as_slice().len()).unwrap_or(u8::MAX),
            p,
        }
    }
}

/// The C fallback reason of a decision's.
pub fn fallback_of(f: Option<Fallback>) -> ShmFallback {
    match f {
        None => ShmFallback::None,
        Some(Fallback::NoSimulation) => ShmFallback::NoSimulation,
        Some(Fallback::Search(PlanError::Config(_))) => ShmFallback::Config,
        Some(Fallback::Search(PlanError::EmptyBelief)) => ShmFallback::EmptyBelief,
        Some(Fallback::Search(PlanError::BadProblem)) => ShmFallback::BadProblem,
        Some(Fallback::Search(PlanError::NoRoom)) => ShmFallback::NoRoom,
        Some(Fallback::IllegalAction) => ShmFallback::IllegalAction,
    }
}

impl From<&Decision> for ShmDecision {
    fn from(d: &Decision) -> Self {
        let s = &d.stats;
        Self {
            action: d.action,
            fallback: fallback_of(d.fallback),
            q: d.q,
            simulations: s.simulations,
            transitions: s.transitions,
            nodes: s.nodes,
            edges: s.edges,
            particles: s.particles,
            max_depth: u32::from(s.max_depth),
            arena_full: s.arena_full,
        }
    }
}
