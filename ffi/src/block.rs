//! The agent block: what lives in the caller's memory, and the generic operations on it that
//! the exported C functions of every agent call.
//!
//! A block holds a magic word (at offset 0), the call-order phase, the scenario, the agent
//! (`shm_core::agent::Agent`, exactly the type of the firmware configuration), an optional
//! simulated world (the true state and its generator, for test harnesses and the C example
//! programs) and the last decision. [`init`] writes the whole block with one `ptr::write` of a
//! constant value, so no field is ever read before it was written; every other operation first
//! reads the magic word alone and touches the rest only if it says "initialised by this agent's
//! successful init".
//!
//! # The block contract
//!
//! Every operation but [`init`] takes a `block` that is null, or points to [`block_size`]
//! bytes valid for reads and writes, not accessed through any other pointer during the call
//! (one call at a time per block), whose first 8 bytes are initialised memory of any value:
//! a block this agent's [`init`] wrote, or memory the caller cleared or filled (a C `static`,
//! `calloc`, `memset`), never freshly `malloc`ed bytes. Null, misaligned, never-initialised,
//! other agents' and failed-init blocks are then refused with a status code.

use core::ffi::c_void;
use core::fmt;
use core::mem::{align_of, size_of};
use core::ptr;

use shm_core::agent::{AgentError, Decision};
use shm_core::belief::UpdateEvent;
use shm_core::problem::{Action, Problem};
use shm_core::rng::{rng_from_seed, Rng};
use shm_flight::agent::MissionAgent;
use shm_flight::runtime::{NoTicks, CHECKPOINT_TAG};
use shm_missions::config::Configuration;

use crate::identity::{self, HEADER_BYTES};
use crate::mission_types::ShmObservationError;
use crate::status::{ShmDecision, ShmStatus};

/// A configuration exported through the C interface: every [`Configuration`] whose
/// observations are float vectors is one (a blanket implementation, so that a user's crate
/// exports its own configuration with [`export_agent!`](crate::export_agent) and implements
/// nothing of this crate's).
pub trait Exported: Configuration
where
    <Self::Scenario as Problem>::Obs: AsRef<[f32]> + AsMut<[f32]>,
{
    /// The block's magic word once [`init`] has succeeded; its complement marks a failed init.
    /// From the configuration's name ([`magic_of`]), so that a block of one agent is refused by
    /// another's functions.
    const MAGIC: u64;
}

impl<C: Configuration> Exported for C
where
    <C::Scenario as Problem>::Obs: AsRef<[f32]> + AsMut<[f32]>,
{
    const MAGIC: u64 = magic_of(C::NAME);
}

/// An agent's magic word from its configuration's name (64-bit FNV-1a).
#[must_use]
pub const fn magic_of(name: &str) -> u64 {
    let bytes = name.as_bytes();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < bytes.len() {
        h ^= bytes[i] as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
        i += 1;
    }
    h
}

/// Where the caller is in the decide/observe cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// After init, load or an accepted observation: the next call is decide.
    Idle,
    /// After decide: the next call is observe.
    Decided,
    /// After a refused observation (belief unchanged): observe again, or decide.
    Refused,
}

type State<C> = <<C as Configuration>::Scenario as Problem>::State;
type Obs<C> = <<C as Configuration>::Scenario as Problem>::Obs;

/// The contents of an agent's memory block.
#[repr(C)]
pub struct Block<C: Exported>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    /// `C::MAGIC` when ready, `!C::MAGIC` after a failed init; first, at offset 0.
    magic: u64,
    phase: Phase,
    pub(crate) problem: C::Scenario,
    pub(crate) agent: C::Agent,
    world: Option<(State<C>, Rng)>,
    last: Option<Decision>,
    /// Why the last observe refused its observation (`None` after init, load, a mission call
    /// and every observe that was not refused for its observation).
    refused: ShmObservationError,
}

impl<C: Exported> fmt::Debug for Block<C>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Block")
            .field("config", &C::NAME)
            .field("ready", &(self.magic == C::MAGIC))
            .field("phase", &self.phase)
            .finish_non_exhaustive()
    }
}

impl<C: Exported> Block<C>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    /// The block before the scenario is built: marked as a failed init until init succeeds.
    const EMPTY: Self = Self {
        magic: !C::MAGIC,
        phase: Phase::Idle,
        problem: C::PLACEHOLDER,
        agent: C::EMPTY_AGENT,
        world: None,
        last: None,
        refused: ShmObservationError::None,
    };
}

/// Bytes of `C`'s block.
pub const fn block_size<C: Exported>() -> usize
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    size_of::<Block<C>>()
}

/// Alignment of `C`'s block.
pub const fn block_align<C: Exported>() -> usize
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    align_of::<Block<C>>()
}

/// Bytes of `C`'s largest checkpoint through the C interface: the configuration header
/// ([`crate::identity`]) and the core's largest frame (`Configuration::CHECKPOINT_BYTES`).
pub const fn checkpoint_capacity<C: Configuration>() -> usize {
    HEADER_BYTES + C::CHECKPOINT_BYTES
}

/// Components of `C`'s observation vector.
pub fn observation_len<C: Exported>() -> usize
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    Obs::<C>::INIT.as_ref().len()
}

use shm_core::problem::ConstInit;

/// `Err(Aliased)` if `bytes` bytes at `p` overlap the block at `block`.
pub(crate) fn disjoint<C: Exported>(
    block: *const c_void,
    p: *const c_void,
    bytes: usize,
) -> Result<(), ShmStatus>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    let (b0, p0) = (block as usize, p as usize);
    let b1 = b0.saturating_add(block_size::<C>());
    let p1 = p0.saturating_add(bytes);
    if p0 < b1 && b0 < p1 {
        Err(ShmStatus::Aliased)
    } else {
        Ok(())
    }
}

/// Checks an output pointer for `n` values of `T`: not null, outside the block.
fn out_ptr<C: Exported, T>(block: *const c_void, p: *mut T, n: usize) -> Result<(), ShmStatus>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    if p.is_null() {
        return Err(ShmStatus::NullPointer);
    }
    disjoint::<C>(
        block,
        p.cast_const().cast(),
        n.saturating_mul(size_of::<T>()),
    )
}

/// The initialised block at `block`, as a raw pointer: null, misaligned, never-initialised,
/// other agents' and failed-init blocks refused.
///
/// # Safety
/// `block` is null, or points to [`block_size`] bytes that are valid for reads, whose first 8
/// bytes are initialised memory (any value): either a block this agent's [`init`] wrote, or
/// memory the caller cleared or filled (a C `static`, `calloc`, `memset`), never freshly
/// `malloc`ed bytes.
unsafe fn checked<C: Exported>(block: *const c_void) -> Result<*const Block<C>, ShmStatus>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    if block.is_null() {
        return Err(ShmStatus::NullPointer);
    }
    let p = block.cast::<Block<C>>();
    if !p.is_aligned() {
        return Err(ShmStatus::Misaligned);
    }
    // SAFETY: `p` is non-null and aligned for `Block<C>`, hence for the `u64` at its offset 0
    // (`repr(C)`); the caller guarantees those 8 bytes are readable and initialised.
    let magic = unsafe { ptr::read(p.cast::<u64>()) };
    if magic == !C::MAGIC {
        return Err(ShmStatus::InitFailed);
    }
    if magic != C::MAGIC {
        return Err(ShmStatus::NotInitialised);
    }
    Ok(p)
}

/// The initialised block at `block`.
///
/// # Safety
/// `block` is null, or points to [`block_size`] bytes that are valid for reads and writes, not
/// accessed through any other pointer during the call, and whose first 8 bytes are initialised
/// memory (any value): either a block this agent's [`init`] wrote, or memory the caller cleared
/// or filled (a C `static`, `calloc`, `memset`), never freshly `malloc`ed bytes.
pub(crate) unsafe fn ready<'a, C: Exported>(
    block: *mut c_void,
) -> Result<&'a mut Block<C>, ShmStatus>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller (valid for reads and writes implies valid for reads).
    let p = unsafe { checked::<C>(block)? }.cast_mut();
    // SAFETY: the magic word is `C::MAGIC` only after `init` wrote a complete `Block<C>` here
    // with `ptr::write` and the scenario and agent were built (the caller guarantees the memory
    // is this agent's block, not bytes that happen to equal the magic word); the block is
    // aligned, `block_size` bytes long, and exclusively ours for the call. The reference does
    // not outlive the exported function that asked for it.
    Ok(unsafe { &mut *p })
}

/// The initialised block at `block`, read only (for the accessors that take a `const` block).
///
/// # Safety
/// `block` is null, or points to [`block_size`] bytes that are valid for reads and not written
/// through any other pointer during the call, whose first 8 bytes are initialised memory (as
/// for [`ready`]).
pub(crate) unsafe fn ready_ref<'a, C: Exported>(
    block: *const c_void,
) -> Result<&'a Block<C>, ShmStatus>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let p = unsafe { checked::<C>(block)? };
    // SAFETY: as in `ready`: the magic word says `init` wrote a complete `Block<C>` here; it is
    // aligned, `block_size` bytes long, and not written during the call (caller), so a shared
    // reference for the call is sound.
    Ok(unsafe { &*p })
}

/// Builds `C`'s scenario and agent in the block and starts the agent's mission from `seed`.
///
/// # Safety
/// `block` is null or points to `len` bytes valid for reads and writes and not accessed
/// through any other pointer during the call.
pub unsafe fn init<C: Exported>(block: *mut c_void, len: usize, seed: u64) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    unsafe {
        init_with::<C>(block, len, seed, |p| {
            C::init_problem(p).map_err(|_| ShmStatus::ScenarioRefused)
        })
    }
}

/// [`init`] with the scenario built by `build` (from a model blob the caller supplies, say)
/// instead of `C::init_problem`.
///
/// # Safety
/// As [`init`]; `build` must not access the block's memory other than through its argument.
pub unsafe fn init_with<C: Exported>(
    block: *mut c_void,
    len: usize,
    seed: u64,
    build: impl FnOnce(&mut C::Scenario) -> Result<(), ShmStatus>,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    if block.is_null() {
        return ShmStatus::NullPointer;
    }
    let p = block.cast::<Block<C>>();
    if !p.is_aligned() {
        return ShmStatus::Misaligned;
    }
    if len < block_size::<C>() {
        if len >= size_of::<u64>() {
            // SAFETY: `p` is aligned for `Block<C>` (so for `u64`), and the caller guarantees
            // `len` ≥ 8 writable bytes there: mark the block as a failed init, so that a block
            // that was ready before is not used with the wrong length.
            unsafe { ptr::write(p.cast::<u64>(), !C::MAGIC) };
        }
        return ShmStatus::ShortBuffer;
    }
    // SAFETY: non-null, aligned, and `len` ≥ `size_of::<Block<C>>()` writable bytes (checked
    // above, guaranteed by the caller); `ptr::write` neither reads nor drops the old bytes.
    unsafe { ptr::write(p, Block::<C>::EMPTY) };
    // SAFETY: the block was just written with a valid `Block<C>`; exclusive for the call.
    let b = unsafe { &mut *p };
    if let Err(e) = build(&mut b.problem) {
        return e;
    }
    let Block { problem, agent, .. } = b;
    let problem: &C::Scenario = problem;
    if let Err(e) = agent.begin(problem, &C::MISSION, seed, |r| C::initial_state(problem, r)) {
        return e.into();
    }
    b.magic = C::MAGIC;
    ShmStatus::Ok
}

/// [`init_with`] from a model blob the caller supplies: `build` makes the scenario from
/// `blob[0..blob_len]`, which must not overlap the block (refused with
/// `SHM_STATUS_ALIASED`), and is not read after the call.
///
/// # Safety
/// As [`init`]; `blob` is null or valid for reading `blob_len` bytes.
pub unsafe fn init_from_blob<C: Exported>(
    block: *mut c_void,
    len: usize,
    seed: u64,
    blob: *const u8,
    blob_len: usize,
    build: impl FnOnce(&mut C::Scenario, &[u8]) -> Result<(), ShmStatus>,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    if blob.is_null() {
        return ShmStatus::NullPointer;
    }
    if let Err(e) = disjoint::<C>(block, blob.cast(), blob_len) {
        return e;
    }
    // SAFETY: non-null, `blob_len` readable bytes (caller), outside the block (checked), so
    // the block's initialisation does not touch them.
    let bytes = unsafe { core::slice::from_raw_parts(blob, blob_len.min(isize::MAX as usize)) };
    // SAFETY: the caller's contract is `init_with`'s; `build` reads only `bytes`.
    unsafe { init_with::<C>(block, len, seed, |p| build(p, bytes)) }
}

/// Plans from the current belief; the action goes to `*out_action`.
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract); `out_action` is null or valid for a one-byte write.
pub unsafe fn decide<C: Exported>(block: *mut c_void, out_action: *mut Action) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    if let Err(e) = out_ptr::<C, _>(block, out_action, 1) {
        return e;
    }
    if b.phase == Phase::Decided {
        return ShmStatus::OutOfOrder;
    }
    let Block {
        problem,
        agent,
        phase,
        last,
        ..
    } = b;
    match agent.decide(problem, &mut NoTicks) {
        Ok(d) => {
            *last = Some(d);
            *phase = Phase::Decided;
            // SAFETY: non-null, outside the block (checked), valid for a write (caller).
            unsafe { ptr::write(out_action, d.action) };
            ShmStatus::Ok
        }
        Err(e) => e.into(),
    }
}

/// The last decision's action, search statistics and fallback reason.
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract); `out` is null or valid for writing one [`ShmDecision`] (any
/// alignment).
pub unsafe fn last_decision<C: Exported>(block: *mut c_void, out: *mut ShmDecision) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    if let Err(e) = out_ptr::<C, _>(block, out, 1) {
        return e;
    }
    let Some(d) = b.last else {
        return ShmStatus::OutOfOrder;
    };
    // SAFETY: non-null, outside the block (checked), valid for the write (caller); unaligned
    // write, so any alignment is fine.
    unsafe { ptr::write_unaligned(out, ShmDecision::from(&d)) };
    ShmStatus::Ok
}

/// Folds the observation of the executed action into the belief.
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract); `obs` is null or valid for reading `obs_len` `f32` (any
/// alignment); `out_deprived` is null or valid for a one-byte write.
pub unsafe fn observe<C: Exported>(
    block: *mut c_void,
    action: Action,
    obs: *const f32,
    obs_len: usize,
    out_deprived: *mut u8,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    // Every observe on a ready block says why it refused its observation, if it did.
    b.refused = ShmObservationError::None;
    if !out_deprived.is_null() {
        if let Err(e) = out_ptr::<C, _>(block, out_deprived, 1) {
            return e;
        }
    }
    if b.phase == Phase::Idle {
        return ShmStatus::OutOfOrder;
    }
    let mut o = b.problem.null_observation();
    if obs_len == 0 {
        if b.problem.is_sensing(action) {
            b.refused = ShmObservationError::WrongLength;
            return ShmStatus::BadObservation;
        }
    } else {
        if obs.is_null() {
            return ShmStatus::NullPointer;
        }
        let dst = o.as_mut();
        if obs_len != dst.len() {
            b.refused = ShmObservationError::WrongLength;
            return ShmStatus::BadObservation;
        }
        if let Err(e) = disjoint::<C>(block, obs.cast(), obs_len.saturating_mul(4)) {
            return e;
        }
        for (i, slot) in dst.iter_mut().enumerate() {
            // SAFETY: `i < obs_len` and the caller guarantees `obs_len` readable `f32` at
            // `obs`; outside the block (checked); unaligned read, any alignment is fine.
            *slot = unsafe { ptr::read_unaligned(obs.add(i)) };
        }
    }
    match b.agent.observe(&b.problem, action, &o) {
        Ok(ev) => {
            b.phase = Phase::Idle;
            if !out_deprived.is_null() {
                // SAFETY: non-null, outside the block (checked), valid for a write (caller).
                unsafe { ptr::write(out_deprived, u8::from(ev != UpdateEvent::Normal)) };
            }
            ShmStatus::Ok
        }
        Err(e) => {
            b.phase = Phase::Refused;
            if let AgentError::Observation(o) = e {
                b.refused = o.into();
            }
            e.into()
        }
    }
}

/// Why the last observe on this block refused its observation (`SHM_STATUS_BAD_OBSERVATION`,
/// or `SHM_STATUS_BAD_ACTION` for an action that does not exist), written to `*out`:
/// `SHM_OBSERVATION_ERROR_NONE` if it did not (accepted, or refused for something else: a null
/// pointer, an aliased buffer, out of order, a failed integrity check), and after init, load
/// and the mission functions.
///
/// # Safety
/// `block` is null, or points to [`block_size`] bytes valid for reads, not written during the
/// call, whose first 8 bytes are initialised memory (as the
/// [block contract](crate::block#the-block-contract)); `out` is null or valid for writing one
/// [`ShmObservationError`] (any alignment).
pub unsafe fn last_observation_error<C: Exported>(
    block: *const c_void,
    out: *mut ShmObservationError,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready_ref::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    if let Err(e) = out_ptr::<C, _>(block, out, 1) {
        return e;
    }
    // SAFETY: non-null, outside the block (checked), valid for the write (caller); unaligned
    // write, so any alignment is fine.
    unsafe { ptr::write_unaligned(out, b.refused) };
    ShmStatus::Ok
}

/// Writes a checkpoint (belief, generator, step count, and the simulated world if one runs)
/// to `buf[..cap]`: the configuration header ([`crate::identity`]), then the core's checkpoint
/// frame; its length goes to `*written`.
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract); `buf` is null or valid for writing `cap` bytes; `written` is null
/// or valid for writing one `usize` (any alignment).
pub unsafe fn save<C: Exported>(
    block: *mut c_void,
    buf: *mut u8,
    cap: usize,
    written: *mut usize,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    if let Err(e) = out_ptr::<C, _>(block, written, 1) {
        return e;
    }
    if let Err(e) = out_ptr::<C, _>(block, buf, cap) {
        return e;
    }
    let cap = cap.min(isize::MAX as usize);
    // SAFETY: non-null, `cap` writable bytes (caller), at most `isize::MAX`, outside the block
    // (checked), so not aliased by `b`; `u8` has no alignment or validity requirement.
    let out = unsafe { core::slice::from_raw_parts_mut(buf, cap) };
    let world = b.world.as_ref().map(|(s, r)| (s, r));
    let (status, n) = match out.split_at_mut_checked(HEADER_BYTES) {
        None => (ShmStatus::ShortBuffer, 0),
        Some((header, frame)) => {
            header.copy_from_slice(&identity::encode(C::MAGIC));
            // A checkpoint never preserves an upset: the seals are checked before anything is
            // written and again after (a refusal then leaves a frame that must not be loaded:
            // `*written` is 0).
            match b
                .agent
                .save_checked(&b.problem, CHECKPOINT_TAG, world, frame)
            {
                Ok(n) => (ShmStatus::Ok, HEADER_BYTES + n),
                Err(e) => (e.into(), 0),
            }
        }
    };
    // SAFETY: non-null, outside the block (checked), valid for the write (caller).
    unsafe { ptr::write_unaligned(written, n) };
    status
}

/// Resumes from the checkpoint in `buf[..len]`, validated completely first: its configuration
/// header (a checkpoint of another configuration is
/// [`ShmStatus::CheckpointOtherConfiguration`], before any other check), then the core's frame.
/// On refusal the block is unchanged.
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract); `buf` is null or valid for reading `len` bytes.
pub unsafe fn load<C: Exported>(block: *mut c_void, buf: *const u8, len: usize) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    if buf.is_null() {
        return ShmStatus::NullPointer;
    }
    if let Err(e) = disjoint::<C>(block, buf.cast(), len) {
        return e;
    }
    let len = len.min(isize::MAX as usize);
    // SAFETY: non-null, `len` readable initialised bytes (caller), at most `isize::MAX`,
    // outside the block (checked).
    let bytes = unsafe { core::slice::from_raw_parts(buf, len) };
    if let Err(e) = identity::check(bytes, C::MAGIC) {
        return e;
    }
    let frame = bytes.get(HEADER_BYTES..).unwrap_or_default();
    match b.agent.load(&b.problem, CHECKPOINT_TAG, frame) {
        Ok(world) => {
            b.world = world;
            b.phase = Phase::Idle;
            b.last = None;
            b.refused = ShmObservationError::None;
            ShmStatus::Ok
        }
        Err(e) => e.into(),
    }
}

/// A value of the ready block, written to `*out`.
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract); `out` is null or valid for writing one `T` (any alignment).
pub unsafe fn query<C: Exported, T>(
    block: *mut c_void,
    out: *mut T,
    f: impl FnOnce(&Block<C>) -> Result<T, ShmStatus>,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    if let Err(e) = out_ptr::<C, _>(block, out, 1) {
        return e;
    }
    match f(b) {
        Ok(v) => {
            // SAFETY: non-null, outside the block (checked), valid for the write (caller).
            unsafe { ptr::write_unaligned(out, v) };
            ShmStatus::Ok
        }
        Err(e) => e,
    }
}

impl<C: Exported> Block<C>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    /// Forgets the decide/observe cycle: the mission runtime drives the agent from here on, and
    /// after it the next call is decide.
    pub(crate) fn reset_phase(&mut self) {
        self.phase = Phase::Idle;
        self.last = None;
        self.refused = ShmObservationError::None;
    }

    /// The belief digest the traces print.
    pub fn digest(&self) -> u32 {
        self.agent.digest()
    }

    /// P(h | data) of the belief (none for a belief without hypotheses).
    pub fn hypotheses(&self) -> crate::status::ShmHypotheses {
        self.agent.hypotheses().into()
    }

    /// Steps since the mission started (restored by load).
    pub fn steps(&self) -> u32 {
        self.agent.steps()
    }

    /// The scenario's discount factor.
    pub fn discount(&self) -> f32 {
        self.problem.discount()
    }

    /// Whether the simulated world's true state is terminal.
    ///
    /// # Errors
    /// [`ShmStatus::NoWorld`] if no world was started.
    pub fn world_terminal(&self) -> Result<u8, ShmStatus> {
        match &self.world {
            Some((s, _)) => Ok(u8::from(self.problem.is_terminal(s))),
            None => Err(ShmStatus::NoWorld),
        }
    }
}

/// Starts a simulated world in the block: draws the true state from the world stream `seed`
/// as the firmware's mission does.
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract).
pub unsafe fn world_start<C: Exported>(block: *mut c_void, seed: u64) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    let mut rng = rng_from_seed(seed);
    let s = C::initial_state(&b.problem, &mut rng);
    b.world = Some((s, rng));
    ShmStatus::Ok
}

/// Executes `action` in the simulated world: the true transition and, for a sensing action,
/// a sampled observation (`*out_obs_len` components written to `out_obs`, 0 for a
/// non-sensing action); the reward and whether the new true state is terminal.
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract); `out_obs` is null or valid for writing `obs_cap` `f32` (any
/// alignment; null only with `obs_cap` 0); the other outputs are null or valid for one write each (any alignment).
pub unsafe fn world_step<C: Exported>(
    block: *mut c_void,
    action: Action,
    out_obs: *mut f32,
    obs_cap: usize,
    out_obs_len: *mut usize,
    out_reward: *mut f32,
    out_terminal: *mut u8,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    let checks = [
        if out_obs.is_null() && obs_cap == 0 {
            Ok(())
        } else {
            out_ptr::<C, _>(block, out_obs, obs_cap)
        },
        out_ptr::<C, _>(block, out_obs_len, 1),
        out_ptr::<C, _>(block, out_reward, 1),
        out_ptr::<C, _>(block, out_terminal, 1),
    ];
    if let Some(Err(e)) = checks.into_iter().find(Result::is_err) {
        return e;
    }
    let Some((state, rng)) = b.world.as_mut() else {
        return ShmStatus::NoWorld;
    };
    let p = &b.problem;
    if usize::from(action) >= p.num_actions() {
        return ShmStatus::BadAction;
    }
    let sensing = p.is_sensing(action);
    let d = observation_len::<C>();
    if sensing && obs_cap < d {
        return ShmStatus::ShortBuffer;
    }
    let step = p.step(state, action, rng);
    let n = if sensing {
        let o = p.sample_observation(&step.state, action, rng);
        for (i, v) in o.as_ref().iter().enumerate() {
            // SAFETY: `i < d ≤ obs_cap` writable `f32` at `out_obs` (checked, caller), outside
            // the block (checked); unaligned write.
            unsafe { ptr::write_unaligned(out_obs.add(i), *v) };
        }
        d
    } else {
        0
    };
    *state = step.state;
    let terminal = u8::from(p.is_terminal(state));
    // SAFETY: each is non-null, outside the block (checked) and valid for one write (caller).
    unsafe {
        ptr::write_unaligned(out_obs_len, n);
        ptr::write_unaligned(out_reward, step.reward);
        ptr::write_unaligned(out_terminal, terminal);
    }
    ShmStatus::Ok
}
