//! The flight runtime (`shm_flight::runtime`) behind the C interface: a mission driven against a
//! platform the C caller implements with callbacks ([`ShmPlatform`]), checkpointed after every
//! step into two slots of storage the caller supplies ([`ShmStorage`]), restored on a failed
//! integrity check and resumed after a reset. The functions every exported agent has
//! (`shm_<agent>_mission_run`, `_mission_boot`, `_mission_resume`, `_slot_bytes`,
//! `_scratch_bytes`) call these.
//!
//! Everything from outside is checked before the mission starts: the callbacks, the storage's
//! kind, granule and sizes, overlaps with the block. During the mission, what the platform
//! returns is checked at every step: an executed action that does not exist is
//! `SHM_STATUS_BAD_ACTION`, a non-finite reward `SHM_STATUS_BAD_REWARD` (both stop the
//! mission with its committed steps in storage); an observation of the wrong length never
//! reaches the agent (it is handed a vector it must refuse, and the step's event says
//! `SHM_OBSERVATION_ERROR_WRONG_LENGTH`), and a NaN or out-of-range one is refused by the
//! agent with its typed error. Either way the belief stays as it was and the step is committed.
//!
//! Every slot of C storage starts with a configuration unit (the configuration's header of
//! [`crate::identity`], padded to `SHM_WRITE_UNIT`) in front of the runtime's record and frame,
//! so that `mission_boot` and `mission_resume` refuse the slots of another configuration with
//! `SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION` before they read its frame or rewrite its record
//! (`CStorage` below).

use core::cell::Cell;
use core::ffi::c_void;
use core::mem::size_of;
use core::ptr;

use shm_core::planner::Ticks;
use shm_core::problem::{Action, ObservationError, Problem};
use shm_flight::boot::{boot, Boot, Retention};
use shm_flight::platform::{Executed, Platform, PlatformError, Watchdog};
use shm_flight::recovery::find;
pub use shm_flight::recovery::Rebuild;
use shm_flight::runtime::{resume_episode, run_episode, Event, MissionError, ResumeError, Vehicle};
use shm_flight::storage::{
    record_area, round_up, slot_bytes_for, Slot, SlotStorage, StorageError, MAX_WRITE_GRANULE,
};
use shm_missions::config::Configuration;

use crate::block::{disjoint, ready, Block, Exported};
use crate::identity::{self, HEADER_BYTES};
use crate::mission_types::{
    ShmEvent, ShmExecuted, ShmFound, ShmOnEventFn, ShmPlatform, ShmResetCause, ShmStorage,
    ShmSummary,
};
use crate::status::ShmStatus;

type Obs<C> = <<C as Configuration>::Scenario as Problem>::Obs;

/// The write unit of every C storage: the largest granule the runtime supports, a multiple of
/// every smaller power of two, so one layout serves every device of at most this granule.
const C_GRANULE: usize = MAX_WRITE_GRANULE;
const _: () = assert!(crate::mission_types::SHM_WRITE_UNIT == C_GRANULE);

/// Bytes of one checkpoint slot of `C` in C storage: the configuration unit, a record and the
/// largest checkpoint frame, each padded to `SHM_WRITE_UNIT` (64).
pub const fn slot_bytes<C: Configuration>() -> usize {
    UNIT_BYTES + slot_bytes_for(C::CHECKPOINT_BYTES, C_GRANULE)
}

/// Bytes of the staging buffer driver storage needs: one frame padded to `SHM_WRITE_UNIT` (64).
pub const fn scratch_bytes<C: Configuration>() -> usize {
    round_up(C::CHECKPOINT_BYTES, C_GRANULE)
}

/// A rebuild for scenarios built from the caller's blob: the tables cannot be rebuilt from
/// anything the runtime holds, so a failed table check is reported as unrecovered (the step's
/// action is the safe action) and the caller inits the block again from its blob.
pub fn refuse_rebuild<P>(_: &mut P) -> Result<(), &'static str> {
    Err("scenario built from the caller's blob")
}

/// The caller's platform as a [`Platform`], checking what it returns.
struct CPlatform<'a> {
    api: ShmPlatform,
    /// The adapter's finding about the last observation's length (the agent never saw it).
    length: &'a Cell<Option<ObservationError>>,
    /// Why the last `execute` failed, if it did.
    failure: &'a Cell<Option<ShmStatus>>,
}

impl<P: Problem> Platform<P> for CPlatform<'_>
where
    P::Obs: AsRef<[f32]> + AsMut<[f32]>,
{
    fn execute(&mut self, problem: &P, action: Action) -> Result<Executed<P::Obs>, PlatformError> {
        let fail = |s: ShmStatus| {
            self.failure.set(Some(s));
            PlatformError::Unavailable
        };
        self.length.set(None);
        let Some(execute) = self.api.execute else {
            return Err(fail(ShmStatus::BadArgument));
        };
        let mut obs = problem.null_observation();
        let mut ex = ShmExecuted {
            action,
            go_on: 1,
            blocked: 0,
            obs_len: 0,
            reward: 0.0,
        };
        let buf = obs.as_mut();
        let cap = buf.len();
        // SAFETY: the caller's contract for `ShmPlatform::execute`: a function valid to call with
        // its context, a buffer of `cap` writable floats (ours, on the stack) and one writable
        // `ShmExecuted` (ours), neither retained after the call.
        let rc = unsafe { execute(self.api.ctx, action, buf.as_mut_ptr(), cap, &mut ex) };
        if rc != 0 {
            return Err(fail(ShmStatus::PlatformFailed));
        }
        let legal_index = usize::from(ex.action) < problem.num_actions();
        if !legal_index || (ex.blocked == 0 && ex.action != action) {
            return Err(fail(ShmStatus::BadAction));
        }
        if !ex.reward.is_finite() {
            return Err(fail(ShmStatus::BadReward));
        }
        let sensing = problem.is_sensing(ex.action);
        let expected = if sensing { cap } else { 0 };
        if ex.obs_len != expected {
            // A vector of another length cannot be the agent's observation type: hand it one it
            // must refuse (non-finite), and report the length as the cause.
            self.length.set(Some(if sensing {
                ObservationError::WrongLength
            } else {
                ObservationError::UnexpectedObservation
            }));
            obs.as_mut().fill(f32::NAN);
        }
        Ok(Executed {
            action: ex.action,
            reward: ex.reward,
            observation: obs,
            go_on: ex.go_on != 0,
            blocked: ex.blocked != 0,
            illegal: false,
        })
    }

    fn safe_action(&self, _: &P) -> Action {
        // Required (checked before the mission starts); an out-of-range answer is refused when
        // the platform reports it executed (`BadAction` stops the mission).
        let Some(f) = self.api.safe_action else {
            return 0;
        };
        // SAFETY: the caller's contract for `ShmPlatform::safe_action`: valid to call with its
        // context.
        unsafe { f(self.api.ctx) }
    }
}

/// The caller's watchdog kick.
struct CWatchdog(ShmPlatform);

impl Watchdog for CWatchdog {
    fn kick(&mut self) {
        if let Some(f) = self.0.kick {
            // SAFETY: the caller's contract for `ShmPlatform::kick`: valid to call with its context.
            unsafe { f(self.0.ctx) }
        }
    }
}

/// The caller's tick source (none: every reading is 0 and the deadline never fires).
struct CTicks(ShmPlatform);

impl Ticks for CTicks {
    fn now(&mut self) -> u64 {
        match self.0.ticks {
            // SAFETY: the caller's contract for `ShmPlatform::ticks`: valid to call with its
            // context.
            Some(f) => unsafe { f(self.0.ctx) },
            None => 0,
        }
    }
}

/// The caller's two slots as the caller described them; offsets are the caller's.
enum Raw<'a> {
    /// The two halves of the caller's memory.
    Mapped([&'a mut [u8]; 2]),
    /// The caller's driver.
    Driver(ShmStorage),
}

impl Raw<'_> {
    fn len(&self) -> usize {
        match self {
            Self::Mapped(s) => s[0].len(),
            Self::Driver(d) => d.slot_len,
        }
    }

    fn range(&self, slot: Slot, offset: usize, len: usize) -> Result<(usize, u32), StorageError> {
        let end = offset.checked_add(len).ok_or(StorageError::OutOfRange)?;
        let s32 = u32::try_from(slot)
            .ok()
            .filter(|&s| s <= 1)
            .ok_or(StorageError::OutOfRange)?;
        if end > self.len() {
            return Err(StorageError::OutOfRange);
        }
        Ok((end, s32))
    }

    fn read(&mut self, slot: Slot, offset: usize, out: &mut [u8]) -> Result<(), StorageError> {
        let (end, s32) = self.range(slot, offset, out.len())?;
        match self {
            Self::Mapped(s) => {
                let src = s
                    .get(slot)
                    .and_then(|s| s.get(offset..end))
                    .ok_or(StorageError::OutOfRange)?;
                out.copy_from_slice(src);
                Ok(())
            }
            Self::Driver(d) => {
                let f = d.read.ok_or(StorageError::Device)?;
                // SAFETY: the caller's contract for `ShmStorage::read`: valid to call with its
                // context and `out.len()` writable bytes at `out` (ours), not retained.
                device(unsafe { f(d.ctx, s32, offset, out.as_mut_ptr(), out.len()) })
            }
        }
    }

    fn write(&mut self, slot: Slot, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        let (end, s32) = self.range(slot, offset, data.len())?;
        match self {
            Self::Mapped(s) => {
                let dst = s
                    .get_mut(slot)
                    .and_then(|s| s.get_mut(offset..end))
                    .ok_or(StorageError::OutOfRange)?;
                dst.copy_from_slice(data);
                Ok(())
            }
            Self::Driver(d) => {
                let f = d.write.ok_or(StorageError::Device)?;
                // SAFETY: the caller's contract for `ShmStorage::write`: valid to call with its
                // context and `data.len()` readable bytes at `data` (ours), not retained.
                device(unsafe { f(d.ctx, s32, offset, data.as_ptr(), data.len()) })
            }
        }
    }

    /// The driver's erase; nothing on memory-mapped storage (whose records the caller of this
    /// overwrites).
    fn erase(&mut self, slot: Slot) -> Result<(), StorageError> {
        let (_, s32) = self.range(slot, 0, 0)?;
        match self {
            Self::Mapped(_) => Ok(()),
            Self::Driver(d) => {
                let f = d.erase.ok_or(StorageError::Device)?;
                // SAFETY: the caller's contract for `ShmStorage::erase`: valid to call with its
                // context.
                device(unsafe { f(d.ctx, s32) })
            }
        }
    }
}

/// Bytes of the configuration unit at the start of every slot of C storage: the
/// configuration's header ([`crate::identity`]) padded with zeros to the write unit.
///
/// cbindgen:ignore
pub const UNIT_BYTES: usize = C_GRANULE;
const _: () = assert!(HEADER_BYTES <= UNIT_BYTES);

/// Bytes at the start of the runtime's slot taken by its record (the frame follows).
const RECORD_AREA: usize = record_area(C_GRANULE);

/// The caller's storage as the flight runtime's [`SlotStorage`]. Every slot of C storage is
///
/// ```text
/// configuration unit (UNIT_BYTES: the configuration's header, zero-padded) | the runtime's slot
/// ```
///
/// and the runtime's slot is its record (`RECORD_AREA` bytes) and its frame
/// (`shm_flight::recovery`). The unit is what tells a slot of another configuration apart
/// ([`CStorage::configuration`]); the runtime never sees it:
///
/// * `erase` erases the slot (the caller's driver), writes zeros over the record, then, if the
///   unit is not this configuration's, writes it: at every point in between the slot holds no
///   record (or the old, complete one), so a reset finds nothing half written;
/// * a slot whose unit does not check (erased, torn, damaged) reads as holding no record, as a
///   record that does not check would, so the other slot is the one resumed.
struct CStorage<'a> {
    raw: Raw<'a>,
    /// This configuration's unit.
    unit: [u8; UNIT_BYTES],
}

impl<'a> CStorage<'a> {
    fn new<C: Exported>(raw: Raw<'a>) -> Self
    where
        Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
    {
        let mut unit = [0u8; UNIT_BYTES];
        unit[..HEADER_BYTES].copy_from_slice(&identity::encode(C::MAGIC));
        Self { raw, unit }
    }

    /// The identity of the configuration whose unit `slot` holds.
    ///
    /// # Errors
    /// `SHM_STATUS_STORAGE_FAILED` if the read fails, `SHM_STATUS_CHECKPOINT_FRAME` if the unit
    /// does not check.
    fn configuration(&mut self, slot: Slot) -> Result<u64, ShmStatus> {
        let mut h = [0u8; HEADER_BYTES];
        self.raw
            .read(slot, 0, &mut h)
            .map_err(|_| ShmStatus::StorageFailed)?;
        identity::read(&h)
    }

    /// `Ok` if `slot` (a slot [`find`] returned) is this configuration's, whose identity is
    /// `id`.
    ///
    /// # Errors
    /// As [`CStorage::configuration`]; `SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION` for a unit
    /// of another configuration.
    fn check_configuration(&mut self, slot: Slot, id: u64) -> Result<(), ShmStatus> {
        if self.configuration(slot)? == id {
            Ok(())
        } else {
            Err(ShmStatus::CheckpointOtherConfiguration)
        }
    }

    fn check(&self, slot: Slot, offset: usize, len: usize) -> Result<(), StorageError> {
        let end = offset.checked_add(len).ok_or(StorageError::OutOfRange)?;
        if slot > 1 || end > self.slot_len() {
            return Err(StorageError::OutOfRange);
        }
        if !offset.is_multiple_of(C_GRANULE) || !len.is_multiple_of(C_GRANULE) {
            return Err(StorageError::Unaligned);
        }
        Ok(())
    }
}

fn device(rc: i32) -> Result<(), StorageError> {
    if rc == 0 {
        Ok(())
    } else {
        Err(StorageError::Device)
    }
}

impl SlotStorage for CStorage<'_> {
    const WRITE_GRANULE: usize = C_GRANULE;

    fn slot_len(&self) -> usize {
        self.raw.len().saturating_sub(UNIT_BYTES)
    }

    fn read(&mut self, slot: Slot, offset: usize, out: &mut [u8]) -> Result<(), StorageError> {
        // Reads need not be granule multiples (the record is read whole).
        let end = offset
            .checked_add(out.len())
            .ok_or(StorageError::OutOfRange)?;
        if slot > 1 || end > self.slot_len() {
            return Err(StorageError::OutOfRange);
        }
        if offset < RECORD_AREA {
            let mut h = [0u8; HEADER_BYTES];
            self.raw.read(slot, 0, &mut h)?;
            if identity::read(&h).is_err() {
                // No valid unit: no record (zeros are none).
                out.fill(0);
                return Ok(());
            }
        }
        self.raw.read(slot, UNIT_BYTES + offset, out)
    }

    fn write(&mut self, slot: Slot, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        self.check(slot, offset, data.len())?;
        self.raw.write(slot, UNIT_BYTES + offset, data)
    }

    fn erase(&mut self, slot: Slot) -> Result<(), StorageError> {
        self.raw.erase(slot)?;
        self.raw.write(slot, UNIT_BYTES, &[0; RECORD_AREA])?;
        let mut unit = [0u8; UNIT_BYTES];
        self.raw.read(slot, 0, &mut unit)?;
        if unit != self.unit {
            let mine = self.unit;
            self.raw.write(slot, 0, &mine)?;
        }
        Ok(())
    }

    fn view(&self, slot: Slot) -> Option<&[u8]> {
        match &self.raw {
            Raw::Mapped(s) => s.get(slot).and_then(|s| s.get(UNIT_BYTES..)),
            Raw::Driver(_) => None,
        }
    }

    fn view_mut(&mut self, slot: Slot) -> Option<&mut [u8]> {
        match &mut self.raw {
            Raw::Mapped(s) => s.get_mut(slot).and_then(|s| s.get_mut(UNIT_BYTES..)),
            Raw::Driver(_) => None,
        }
    }
}

/// The caller's storage description, checked, with the scratch buffer for driver storage.
///
/// # Safety
/// `storage` is null or valid for reading one `ShmStorage`; its `mapped` (with `mapped_len`)
/// and `scratch` (with `scratch_len`) are null or valid for reads and writes of that many
/// bytes, used through no other pointer during the mission; its callbacks are null or valid
/// to call with its `ctx`.
unsafe fn storage_of<'a, C: Exported>(
    block: *const c_void,
    storage: *const ShmStorage,
) -> Result<(CStorage<'a>, &'a mut [u8], Retention), ShmStatus>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    if storage.is_null() {
        return Err(ShmStatus::NullPointer);
    }
    // SAFETY: non-null and valid for reading one `ShmStorage` (caller); unaligned read.
    let d = unsafe { ptr::read_unaligned(storage) };
    if !d.granule.is_power_of_two() || d.granule > C_GRANULE || d.persistent > 1 {
        return Err(ShmStatus::BadArgument);
    }
    let retention = if d.persistent == 1 {
        Retention::PowerLoss
    } else {
        Retention::ResetOnly
    };
    let need = slot_bytes::<C>();
    if !d.mapped.is_null() {
        if d.mapped_len / 2 < need {
            return Err(ShmStatus::ShortBuffer);
        }
        disjoint::<C>(block, d.mapped.cast_const().cast(), d.mapped_len)?;
        let len = d.mapped_len.min(isize::MAX as usize);
        // SAFETY: non-null, `mapped_len` bytes valid for reads and writes and used through no
        // other pointer during the mission (caller), at most `isize::MAX`, outside the block
        // (checked); `u8` has no validity requirement beyond initialisation, and the caller's
        // slots are initialised memory (a static, cleared RAM, FRAM).
        let bytes = unsafe { core::slice::from_raw_parts_mut(d.mapped, len) };
        let (a, rest) = bytes.split_at_mut(len / 2);
        let b = rest.get_mut(..len / 2).unwrap_or_default();
        let store = CStorage::new::<C>(Raw::Mapped([a, b]));
        return Ok((store, &mut [], retention));
    }
    if d.read.is_none() || d.write.is_none() || d.erase.is_none() || d.scratch.is_null() {
        return Err(if d.scratch.is_null() {
            ShmStatus::NullPointer
        } else {
            ShmStatus::BadArgument
        });
    }
    if d.slot_len < need || d.scratch_len < scratch_bytes::<C>() {
        return Err(ShmStatus::ShortBuffer);
    }
    disjoint::<C>(block, d.scratch.cast_const().cast(), d.scratch_len)?;
    let len = d.scratch_len.min(isize::MAX as usize);
    // SAFETY: non-null, `scratch_len` bytes valid for reads and writes, used through no other
    // pointer during the mission (caller), at most `isize::MAX`, outside the block (checked).
    let scratch = unsafe { core::slice::from_raw_parts_mut(d.scratch, len) };
    Ok((CStorage::new::<C>(Raw::Driver(d)), scratch, retention))
}

/// The caller's platform, checked.
///
/// # Safety
/// `platform` is null or valid for reading one `ShmPlatform`.
unsafe fn platform_of(platform: *const ShmPlatform) -> Result<ShmPlatform, ShmStatus> {
    if platform.is_null() {
        return Err(ShmStatus::NullPointer);
    }
    // SAFETY: non-null and valid for reading one `ShmPlatform` (caller); unaligned read.
    let p = unsafe { ptr::read_unaligned(platform) };
    if p.execute.is_none() || p.safe_action.is_none() {
        return Err(ShmStatus::BadArgument);
    }
    Ok(p)
}

/// Hands `event` to the caller's callback.
fn emit(on_event: ShmOnEventFn, ctx: *mut c_void, event: &ShmEvent) {
    if let Some(f) = on_event {
        // SAFETY: the caller's contract for the event callback: valid to call with its context
        // and a pointer to one `ShmEvent` valid for the call (ours).
        unsafe { f(ctx, event) }
    }
}

/// Writes `v` to the caller's output.
///
/// # Safety
/// `out` is null or valid for one write of `T` (any alignment).
unsafe fn put<T>(out: *mut T, v: T) {
    if !out.is_null() {
        // SAFETY: non-null and valid for one write (caller); unaligned write.
        unsafe { ptr::write_unaligned(out, v) };
    }
}

/// The arguments every mission function checks the same way.
struct Checked<'a> {
    platform: ShmPlatform,
    storage: Option<(CStorage<'a>, &'a mut [u8])>,
}

/// Checks the outputs, the platform and the storage of a mission call, before any work.
///
/// # Safety
/// As [`run`].
unsafe fn check_args<'a, C: Exported, T, U>(
    block: *const c_void,
    platform: *const ShmPlatform,
    storage: *const ShmStorage,
    storage_required: bool,
    out_a: *mut T,
    out_b: *mut U,
) -> Result<Checked<'a>, ShmStatus>
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    if !out_a.is_null() {
        disjoint::<C>(block, out_a.cast_const().cast(), size_of::<T>())?;
    }
    if !out_b.is_null() {
        disjoint::<C>(block, out_b.cast_const().cast(), size_of::<U>())?;
    }
    // SAFETY: forwarded from the caller.
    let platform = unsafe { platform_of(platform)? };
    let storage = if storage.is_null() && !storage_required {
        None
    } else {
        // SAFETY: forwarded from the caller.
        let (s, scratch, _) = unsafe { storage_of::<C>(block, storage)? };
        Some((s, scratch))
    };
    Ok(Checked { platform, storage })
}

/// Runs episode `episode` of `C`'s mission from the agent seed `seed` against the caller's
/// platform, with the caller's storage (null: no checkpoints, no recovery), handing every event
/// to `on_event` (null: none) and the summary to `*out` (null: not wanted).
///
/// # Safety
/// `block` keeps the [block contract](crate::block#the-block-contract), and no callback calls
/// any function on it during the mission; `platform` is null or valid for reading one
/// `ShmPlatform` whose callbacks are valid to call with its `ctx`; `storage` as
/// `storage_of`'s; `on_event` is null or valid to call with `event_ctx`; `out` is null or
/// valid for writing one `ShmSummary`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn run<C: Exported>(
    block: *mut c_void,
    episode: u32,
    seed: u64,
    platform: *const ShmPlatform,
    storage: *const ShmStorage,
    on_event: ShmOnEventFn,
    event_ctx: *mut c_void,
    out: *mut ShmSummary,
    rebuild: Rebuild<C::Scenario>,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    // SAFETY: forwarded from the caller.
    let checked = match unsafe {
        check_args::<C, ShmSummary, u8>(block, platform, storage, false, out, ptr::null_mut())
    } {
        Ok(c) => c,
        Err(e) => return e,
    };
    let (length, failure) = (Cell::new(None), Cell::new(None));
    let mut plat = CPlatform {
        api: checked.platform,
        length: &length,
        failure: &failure,
    };
    let mut watchdog = CWatchdog(checked.platform);
    let mut ticks = CTicks(checked.platform);
    let (mut store, scratch) = match checked.storage {
        Some((s, scratch)) => (Some(s), scratch),
        None => (None, &mut [][..]),
    };
    let vehicle = Vehicle {
        platform: &mut plat,
        storage: store.as_mut(),
        scratch,
        watchdog: &mut watchdog,
    };
    b.reset_phase();
    let Block { problem, agent, .. } = b;
    let r = run_episode(
        problem,
        agent,
        &C::MISSION,
        episode,
        seed,
        C::initial_state,
        vehicle,
        rebuild,
        &mut ticks,
        |ev: &Event| emit(on_event, event_ctx, &event_of(ev, &length)),
    );
    match r {
        Ok(s) => {
            // SAFETY: null or valid for one write (caller), outside the block (checked).
            unsafe { put(out, ShmSummary::from(&s)) };
            ShmStatus::Ok
        }
        Err(MissionError::Agent(e)) => e.into(),
        Err(MissionError::Platform(_)) => failure.get().unwrap_or(ShmStatus::PlatformFailed),
    }
}

/// The C event of a runtime event.
fn event_of(ev: &Event, length: &Cell<Option<ObservationError>>) -> ShmEvent {
    match ev {
        Event::Start { digest } => ShmEvent::start(*digest),
        Event::Step(r) => ShmEvent::step(r, length.take()),
    }
}

/// What a start does with the caller's storage after a start for `cause` (an
/// `shm_reset_cause` value): `SHM_STATUS_OK` with the record to resume in `*out`, or
/// `SHM_STATUS_NO_CHECKPOINT` (on RAM after a power-on the slots are cleared first; see
/// `shm_flight::boot`), or `SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION` if the record to resume
/// is another configuration's (storage untouched).
///
/// # Safety
/// `storage` as `storage_of`'s; `out` is null or valid for writing one `ShmFound`.
pub unsafe fn boot_storage<C: Exported>(
    storage: *const ShmStorage,
    cause: i32,
    out: *mut ShmFound,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    let Some(cause) = ShmResetCause::of(cause) else {
        return ShmStatus::BadArgument;
    };
    // No block: nothing the storage could overlap.
    // SAFETY: forwarded from the caller.
    let (mut store, _, retention) = match unsafe { storage_of::<C>(ptr::null(), storage) } {
        Ok(s) => s,
        Err(e) => return e,
    };
    match boot(&mut store, cause, retention) {
        Ok(Boot::Resume(f)) => {
            // The record to resume is another configuration's: say so now, not at resume.
            if let Err(e) = store.check_configuration(f.slot, C::MAGIC) {
                return e;
            }
            // SAFETY: null or valid for one write (caller).
            unsafe { put(out, ShmFound::from(&f)) };
            ShmStatus::Ok
        }
        Ok(Boot::Fresh) => ShmStatus::NoCheckpoint,
        Err(_) => ShmStatus::StorageFailed,
    }
}

/// Resumes, after a reset, the mission whose later valid record the caller's storage holds:
/// the agent comes back from its checkpoint, the steps after it run against the platform as in
/// [`run`]; the episode goes to `*out_episode` and the summary to `*out`.
///
/// # Safety
/// As [`run`]; `storage` must not be null; `out_episode` is null or valid for one write.
#[allow(clippy::too_many_arguments)]
pub unsafe fn resume<C: Exported>(
    block: *mut c_void,
    platform: *const ShmPlatform,
    storage: *const ShmStorage,
    on_event: ShmOnEventFn,
    event_ctx: *mut c_void,
    out_episode: *mut u32,
    out: *mut ShmSummary,
    rebuild: Rebuild<C::Scenario>,
) -> ShmStatus
where
    Obs<C>: AsRef<[f32]> + AsMut<[f32]>,
{
    // SAFETY: forwarded from the caller.
    let b = match unsafe { ready::<C>(block) } {
        Ok(b) => b,
        Err(e) => return e,
    };
    // SAFETY: forwarded from the caller.
    let checked = match unsafe {
        check_args::<C, ShmSummary, u32>(block, platform, storage, true, out, out_episode)
    } {
        Ok(c) => c,
        Err(e) => return e,
    };
    let Some((mut store, scratch)) = checked.storage else {
        return ShmStatus::NullPointer;
    };
    let Some(found) = find(&mut store) else {
        return ShmStatus::NoCheckpoint;
    };
    // Before anything of the slot is read or rewritten (its resume count): whose it is.
    if let Err(e) = store.check_configuration(found.slot, C::MAGIC) {
        return e;
    }
    let (length, failure) = (Cell::new(None), Cell::new(None));
    let mut plat = CPlatform {
        api: checked.platform,
        length: &length,
        failure: &failure,
    };
    let mut watchdog = CWatchdog(checked.platform);
    let mut ticks = CTicks(checked.platform);
    b.reset_phase();
    let Block { problem, agent, .. } = b;
    let r = resume_episode(
        problem,
        agent,
        &C::MISSION,
        &mut plat,
        &mut store,
        scratch,
        &mut watchdog,
        &found,
        rebuild,
        &mut ticks,
        |ev: &Event| emit(on_event, event_ctx, &event_of(ev, &length)),
    );
    match r {
        Ok((ep, s)) => {
            // SAFETY: each null or valid for one write (caller), outside the block (checked).
            unsafe {
                put(out_episode, ep);
                put(out, ShmSummary::from(&s));
            }
            ShmStatus::Ok
        }
        Err(ResumeError::ResetLoop) => ShmStatus::ResetLoop,
        Err(ResumeError::Agent(e)) => e.into(),
        Err(ResumeError::Platform(_)) => failure.get().unwrap_or(ShmStatus::PlatformFailed),
        Err(ResumeError::Load(shm_flight::recovery::LoadError::Empty)) => ShmStatus::NoCheckpoint,
        Err(ResumeError::Load(_)) => ShmStatus::StorageFailed,
    }
}
