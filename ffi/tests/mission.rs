//! The flight runtime behind the C interface (`shm_<agent>_mission_*`), every refusal and every
//! bad thing a platform or a storage can do, through the exported functions with platforms and
//! storage written here as a C caller writes them (`extern "C"` callbacks, raw pointers):
//!
//! * arguments refused before any work (nothing planned, storage untouched);
//! * a platform that returns an observation of the wrong length, one on a move, a NaN, an action
//!   that does not exist, a non-finite reward, or fails: a typed refusal per step, or a typed
//!   stop, and no committed step lost;
//! * storage whose writes fail, whose reads return garbage, and slots of another configuration;
//! * the start rule (`mission_boot`) for each reset cause, and the reset-loop limit.
#![allow(
    clippy::undocumented_unsafe_blocks,
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic
)] // tests: every call's contract is kept by construction

use core::ffi::c_void;
use core::ptr;

use shm_ffi::mission_types::ShmOnEventFn;
use shm_ffi::*;
use shm_scenarios::vent::Vent;

// The vent example, exported here as a user's crate exports its configuration.
shm_ffi::export_agent!(vent, shm_missions::configs::vent::Config, world);

/// Another configuration of the same scenario: vent's agent and mission under another name
/// (what a second team's, or a later release's, vent configuration would be). Its frames and
/// vent's decode alike; only the configuration unit of a slot tells them apart.
struct OtherVent;

impl shm_missions::config::Configuration for OtherVent {
    const NAME: &'static str = "vent-other";
    type Scenario = Vent;
    type Agent = shm_missions::configs::vent::Agent;
    type Tree = shm_missions::configs::vent::Tree;
    type Belief = shm_missions::configs::vent::Belief;
    const CAPACITIES: [usize; 3] =
        <shm_missions::configs::vent::Config as shm_missions::config::Configuration>::CAPACITIES;
    const MISSION: shm_flight::runtime::Mission = shm_missions::configs::vent::MISSION;
    const SEED: u64 = shm_missions::configs::vent::SEED;
    const EPISODES: u64 = 1;
    const CHECKPOINT_BYTES: usize = shm_missions::configs::vent::CHECKPOINT_BYTES;
    const PLACEHOLDER: Vent = Vent;
    const EMPTY_AGENT: Self::Agent = shm_core::agent::Agent::new(shm_core::planner::ShmBranching);
    fn init_problem(_p: &mut Vent) -> Result<(), &'static str> {
        Ok(())
    }
    fn initial_state(p: &Vent, rng: &mut shm_core::rng::Rng) -> shm_scenarios::vent::VentState {
        p.sample_initial(rng)
    }
}

shm_ffi::export_agent!(vent_other, OtherVent);

/// Memory for one block, aligned to 64 bytes (more than any agent asks).
#[repr(C, align(64))]
#[derive(Clone, Copy)]
struct Line64([u8; 64]);

struct Block(Vec<Line64>);

impl Block {
    fn new(size: usize) -> Self {
        Self(vec![Line64([0; 64]); size.div_ceil(64)])
    }
    fn ptr(&mut self) -> *mut c_void {
        self.0.as_mut_ptr().cast()
    }
}

/// What the test platform does wrong, at its `at`-th step (or at the first sensing step or move
/// from there, for the faults that need one).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    None,
    ShortObservation,
    ObservationOnAMove,
    NanObservation,
    NoSuchAction,
    NanReward,
    Fails,
}

struct Vehicle {
    world: Block,
    executed: u32,
    fault: Fault,
    at: u32,
    /// The step the fault struck (u32::MAX: not yet).
    struck: u32,
}

impl Vehicle {
    fn new(world_seed: u64, fault: Fault, at: u32) -> Self {
        let mut world = Block::new(vent::block_size());
        unsafe {
            assert_eq!(
                vent::init(world.ptr(), vent::block_size(), 0),
                ShmStatus::Ok
            );
            assert_eq!(vent::world_start(world.ptr(), world_seed), ShmStatus::Ok);
        }
        Self {
            world,
            executed: 0,
            fault,
            at,
            struck: u32::MAX,
        }
    }
}

unsafe extern "C" fn execute(
    ctx: *mut c_void,
    action: u8,
    obs: *mut f32,
    cap: usize,
    out: *mut ShmExecuted,
) -> i32 {
    let v = unsafe { &mut *ctx.cast::<Vehicle>() };
    let due = v.struck == u32::MAX && v.executed >= v.at;
    let sensing = shm_core::problem::Problem::is_sensing(&Vent, action);
    if due && v.fault == Fault::Fails {
        v.struck = v.executed;
        return -7;
    }
    let (mut n, mut reward, mut terminal) = (0usize, 0f32, 0u8);
    let s = unsafe {
        vent::world_step(
            v.world.ptr(),
            action,
            obs,
            cap,
            &mut n,
            &mut reward,
            &mut terminal,
        )
    };
    assert_eq!(s, ShmStatus::Ok);
    let out = unsafe { &mut *out };
    let strike = match v.fault {
        Fault::ShortObservation | Fault::NanObservation => due && sensing,
        Fault::ObservationOnAMove => due && !sensing,
        Fault::NoSuchAction | Fault::NanReward => due,
        Fault::None | Fault::Fails => false,
    };
    if strike {
        v.struck = v.executed;
        match v.fault {
            Fault::ShortObservation => n -= 1,
            Fault::ObservationOnAMove => {
                unsafe { *obs = 1.0 };
                n = 1;
            }
            Fault::NanObservation => unsafe { *obs.add(1) = f32::NAN },
            Fault::NoSuchAction => {
                out.action = 200;
                out.blocked = 1;
            }
            Fault::NanReward => reward = f32::NAN,
            Fault::None | Fault::Fails => {}
        }
    }
    v.executed += 1;
    out.obs_len = n;
    out.reward = reward;
    out.go_on = u8::from(terminal == 0);
    0
}

unsafe extern "C" fn safe_action(_: *mut c_void) -> u8 {
    0
}

fn platform(v: &mut Vehicle) -> ShmPlatform {
    ShmPlatform {
        ctx: ptr::from_mut(v).cast(),
        execute: Some(execute),
        safe_action: Some(safe_action),
        kick: None,
        ticks: None,
    }
}

unsafe extern "C" fn record(ctx: *mut c_void, e: *const ShmEvent) {
    unsafe { (*ctx.cast::<Vec<ShmEvent>>()).push(*e) };
}

/// Memory-mapped slots for `slot_bytes` per slot.
fn mapped(buf: &mut [u8]) -> ShmStorage {
    ShmStorage {
        mapped: buf.as_mut_ptr(),
        mapped_len: buf.len(),
        granule: 1,
        persistent: 0,
        ctx: ptr::null_mut(),
        slot_len: 0,
        read: None,
        write: None,
        erase: None,
        scratch: ptr::null_mut(),
        scratch_len: 0,
    }
}

/// A driver device: two slots, writes that fail from the `fail_from`-th on, reads that return
/// garbage when `garbage` is set.
struct Device {
    cells: Vec<u8>,
    slot_len: usize,
    writes: u32,
    fail_from: u32,
    garbage: bool,
}

unsafe extern "C" fn dev_read(
    ctx: *mut c_void,
    slot: u32,
    off: usize,
    out: *mut u8,
    len: usize,
) -> i32 {
    let d = unsafe { &mut *ctx.cast::<Device>() };
    let at = slot as usize * d.slot_len + off;
    let out = unsafe { core::slice::from_raw_parts_mut(out, len) };
    if d.garbage {
        for (i, b) in out.iter_mut().enumerate() {
            *b = (i as u8).wrapping_mul(151) ^ 0x5A;
        }
        // The configuration unit and the record keep their bytes: the frame behind them is what
        // comes back damaged.
        if off < shm_ffi::mission::UNIT_BYTES + 64 {
            out.copy_from_slice(&d.cells[at..at + len]);
        }
        return 0;
    }
    out.copy_from_slice(&d.cells[at..at + len]);
    0
}

unsafe extern "C" fn dev_write(
    ctx: *mut c_void,
    slot: u32,
    off: usize,
    data: *const u8,
    len: usize,
) -> i32 {
    let d = unsafe { &mut *ctx.cast::<Device>() };
    d.writes += 1;
    if d.writes >= d.fail_from {
        return -1;
    }
    let at = slot as usize * d.slot_len + off;
    d.cells[at..at + len].copy_from_slice(unsafe { core::slice::from_raw_parts(data, len) });
    0
}

unsafe extern "C" fn dev_erase(ctx: *mut c_void, slot: u32) -> i32 {
    let d = unsafe { &mut *ctx.cast::<Device>() };
    let at = slot as usize * d.slot_len;
    d.cells[at..at + d.slot_len].fill(0xFF);
    0
}

fn driver(d: &mut Device, scratch: &mut [u8]) -> ShmStorage {
    ShmStorage {
        mapped: ptr::null_mut(),
        mapped_len: 0,
        granule: 16,
        persistent: 1,
        ctx: ptr::from_mut(d).cast(),
        slot_len: d.slot_len,
        read: Some(dev_read),
        write: Some(dev_write),
        erase: Some(dev_erase),
        scratch: scratch.as_mut_ptr(),
        scratch_len: scratch.len(),
    }
}

fn device(fail_from: u32) -> Device {
    device_of(fail_from, vent::slot_bytes())
}

fn device_of(fail_from: u32, slot_len: usize) -> Device {
    Device {
        cells: vec![0xFF; 2 * slot_len],
        slot_len,
        writes: 0,
        fail_from,
        garbage: false,
    }
}

/// An agent block of episode 0, initialised.
fn agent() -> (Block, u64, u64) {
    let (mut ws, mut a) = (0, 0);
    unsafe {
        assert_eq!(
            episode_seeds(vent::run_seed(), 0, &mut ws, &mut a),
            ShmStatus::Ok
        );
    }
    let mut b = Block::new(vent::block_size());
    unsafe { assert_eq!(vent::init(b.ptr(), vent::block_size(), a), ShmStatus::Ok) };
    (b, ws, a)
}

/// Runs episode 0 with `fault` at step `at` on `storage`; the status, the events and the
/// vehicle.
fn run(fault: Fault, at: u32, storage: &ShmStorage) -> (ShmStatus, Vec<ShmEvent>, Vehicle) {
    let (mut b, ws, a) = agent();
    let mut v = Vehicle::new(ws, fault, at);
    let p = platform(&mut v);
    let mut events: Vec<ShmEvent> = Vec::new();
    let mut sum = ShmSummary::default();
    let s = unsafe {
        vent::mission_run(
            b.ptr(),
            0,
            a,
            &p,
            storage,
            Some(record),
            ptr::from_mut(&mut events).cast(),
            &mut sum,
        )
    };
    (s, events, v)
}

fn steps(events: &[ShmEvent]) -> Vec<ShmEvent> {
    events
        .iter()
        .filter(|e| e.kind == ShmEventKind::Step)
        .copied()
        .collect()
}

fn boot(storage: &ShmStorage, cause: i32) -> (ShmStatus, ShmFound) {
    let mut f = ShmFound::default();
    let s = unsafe { vent::mission_boot(storage, cause, &mut f) };
    (s, f)
}

#[test]
fn observations_the_platform_gets_wrong_are_refused_per_step_and_the_mission_goes_on() {
    let mut gbuf = vec![0u8; 2 * vent::slot_bytes()];
    let (s, golden, _) = run(Fault::None, 0, &mapped(&mut gbuf));
    assert_eq!(s, ShmStatus::Ok);
    let golden = steps(&golden);
    let cases = [
        (Fault::ShortObservation, ShmObservationError::WrongLength),
        (
            Fault::ObservationOnAMove,
            ShmObservationError::UnexpectedObservation,
        ),
        (Fault::NanObservation, ShmObservationError::NonFinite),
    ];
    for (fault, detail) in cases {
        let mut buf = vec![0u8; 2 * vent::slot_bytes()];
        let storage = mapped(&mut buf);
        let (s, events, v) = run(fault, 2, &storage);
        assert_eq!(s, ShmStatus::Ok, "{fault:?}");
        let ev = steps(&events);
        let at = v.struck as usize;
        assert!(at < ev.len(), "{fault:?} struck");
        let e = &ev[at];
        assert_eq!(
            (e.refused, e.refused_detail),
            (ShmStatus::BadObservation, detail),
            "{fault:?}"
        );
        assert_eq!(e.deprived, 1, "{fault:?}");
        // The belief is the one before the step; every step before is the undisturbed one.
        assert_eq!(e.digest, ev[at - 1].digest, "{fault:?}: the belief moved");
        for (a, g) in ev.iter().zip(&golden).take(at) {
            assert_eq!((a.action, a.digest), (g.action, g.digest), "{fault:?}");
        }
        // The last step is committed.
        let (s, found) = boot(&storage, ShmResetCause::Watchdog as i32);
        assert_eq!(s, ShmStatus::Ok);
        assert_eq!(found.t as usize, ev.len(), "{fault:?}");
    }
}

#[test]
fn a_platform_that_misbehaves_stops_the_mission_typed_with_its_steps_committed() {
    for (fault, status) in [
        (Fault::NoSuchAction, ShmStatus::BadAction),
        (Fault::NanReward, ShmStatus::BadReward),
        (Fault::Fails, ShmStatus::PlatformFailed),
    ] {
        let mut buf = vec![0u8; 2 * vent::slot_bytes()];
        let storage = mapped(&mut buf);
        let (s, events, v) = run(fault, 3, &storage);
        assert_eq!(s, status, "{fault:?}");
        assert_eq!(v.struck, 3, "{fault:?}");
        assert_eq!(steps(&events).len(), 3, "{fault:?}: steps reported");
        let (s, found) = boot(&storage, ShmResetCause::Fault as i32);
        assert_eq!(
            (s, found.t),
            (ShmStatus::Ok, 3),
            "{fault:?}: steps committed"
        );
    }
}

#[test]
fn arguments_are_refused_before_any_work_and_leave_storage_untouched() {
    let (mut b, ws, a) = agent();
    let mut v = Vehicle::new(ws, Fault::None, 0);
    let good = platform(&mut v);
    let slot = vent::slot_bytes();
    let mut buf = vec![0x33u8; 2 * slot];
    let mut scratch = vec![0u8; vent::scratch_bytes()];
    let mut dev = device(u32::MAX);
    let mut cases: Vec<(&str, ShmPlatform, ShmStorage, ShmStatus)> = Vec::new();
    let ok_store = mapped(&mut buf);
    let mut p = good;
    p.execute = None;
    cases.push(("no execute", p, ok_store, ShmStatus::BadArgument));
    let mut p = good;
    p.safe_action = None;
    cases.push(("no safe action", p, ok_store, ShmStatus::BadArgument));
    for (what, granule) in [("granule 3", 3), ("granule 128", 128), ("granule 0", 0)] {
        let mut s = ok_store;
        s.granule = granule;
        cases.push((what, good, s, ShmStatus::BadArgument));
    }
    let mut s = ok_store;
    s.persistent = 2;
    cases.push(("persistent 2", good, s, ShmStatus::BadArgument));
    let mut s = ok_store;
    s.mapped_len = 2 * slot - 1;
    cases.push(("mapped slots short", good, s, ShmStatus::ShortBuffer));
    let mut s = ok_store;
    s.mapped = b.ptr().cast();
    s.mapped_len = 2 * slot;
    cases.push(("mapped slots in the block", good, s, ShmStatus::Aliased));
    let d = driver(&mut dev, &mut scratch);
    let mut s = d;
    s.scratch = ptr::null_mut();
    cases.push(("driver without scratch", good, s, ShmStatus::NullPointer));
    let mut s = d;
    s.scratch_len -= 1;
    cases.push(("driver scratch short", good, s, ShmStatus::ShortBuffer));
    let mut s = d;
    s.slot_len -= 1;
    cases.push(("driver slot short", good, s, ShmStatus::ShortBuffer));
    let mut s = d;
    s.erase = None;
    cases.push(("driver without erase", good, s, ShmStatus::BadArgument));
    for (what, p, s, want) in cases {
        let got = unsafe {
            vent::mission_run(
                b.ptr(),
                0,
                a,
                &p,
                &s,
                None,
                ptr::null_mut(),
                ptr::null_mut(),
            )
        };
        assert_eq!(got, want, "{what}");
    }
    let null = unsafe {
        vent::mission_run(
            b.ptr(),
            0,
            a,
            ptr::null(),
            &ok_store,
            None,
            ptr::null_mut(),
            ptr::null_mut(),
        )
    };
    assert_eq!(null, ShmStatus::NullPointer, "null platform");
    let resume_null = unsafe {
        vent::mission_resume(
            b.ptr(),
            &good,
            ptr::null(),
            None,
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
        )
    };
    assert_eq!(
        resume_null,
        ShmStatus::NullPointer,
        "resume without storage"
    );
    // Nothing was planned, nothing written.
    let mut steps = 7u32;
    unsafe { assert_eq!(vent::steps(b.ptr(), &mut steps), ShmStatus::Ok) };
    assert_eq!(steps, 0);
    assert!(
        buf.iter().all(|&x| x == 0x33),
        "the mapped slots were written"
    );
    assert_eq!(dev.writes, 0, "the driver was written");
    assert!(v.executed == 0, "the platform was asked to act");
    let (s, _) = boot(&mapped(&mut buf), 5);
    assert_eq!(s, ShmStatus::BadArgument, "reset cause 5");
    let (s, _) = boot(&mapped(&mut buf), -1);
    assert_eq!(s, ShmStatus::BadArgument, "reset cause -1");
}

#[test]
fn the_start_rule_follows_the_reset_cause_and_the_storage_kind() {
    let mut buf = vec![0u8; 2 * vent::slot_bytes()];
    let (s, events, _) = run(Fault::Fails, 4, &mapped(&mut buf));
    assert_eq!((s, steps(&events).len()), (ShmStatus::PlatformFailed, 4));
    for cause in [
        ShmResetCause::Watchdog,
        ShmResetCause::Fault,
        ShmResetCause::Software,
        ShmResetCause::Unknown,
    ] {
        assert_eq!(
            boot(&mapped(&mut buf), cause as i32).0,
            ShmStatus::Ok,
            "{cause:?}"
        );
    }
    let mut fram = mapped(&mut buf);
    fram.persistent = 1;
    assert_eq!(
        boot(&fram, ShmResetCause::PowerOn as i32).0,
        ShmStatus::Ok,
        "power-on, FRAM"
    );
    // Power-on on RAM: the record is not trusted, and is gone afterwards.
    let ram = mapped(&mut buf);
    assert_eq!(
        boot(&ram, ShmResetCause::PowerOn as i32).0,
        ShmStatus::NoCheckpoint
    );
    assert_eq!(
        boot(&ram, ShmResetCause::Watchdog as i32).0,
        ShmStatus::NoCheckpoint
    );
    // Garbage slots hold nothing to resume.
    let mut junk: Vec<u8> = (0..2 * vent::slot_bytes())
        .map(|i| (i * 37 + 11) as u8)
        .collect();
    assert_eq!(
        boot(&mapped(&mut junk), ShmResetCause::Watchdog as i32).0,
        ShmStatus::NoCheckpoint
    );
    let (mut b, _, _) = agent();
    let mut v = Vehicle::new(1, Fault::None, 0);
    let p = platform(&mut v);
    let r = unsafe {
        vent::mission_resume(
            b.ptr(),
            &p,
            &mapped(&mut junk),
            None,
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
        )
    };
    assert_eq!(r, ShmStatus::NoCheckpoint);
}

#[test]
fn resuming_the_same_record_stops_at_the_reset_loop_limit() {
    let mut buf = vec![0u8; 2 * vent::slot_bytes()];
    let (s, _, _) = run(Fault::Fails, 2, &mapped(&mut buf));
    assert_eq!(s, ShmStatus::PlatformFailed);
    for attempt in 0..=SHM_MAX_RESUMES_FOR_TEST {
        let (mut b, _, _) = agent();
        // The platform fails at once: the resume repeats at the same point, as a reset loop.
        let mut v = Vehicle::new(1, Fault::Fails, 0);
        let p = platform(&mut v);
        let r = unsafe {
            vent::mission_resume(
                b.ptr(),
                &p,
                &mapped(&mut buf),
                None,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
            )
        };
        let want = if attempt < SHM_MAX_RESUMES_FOR_TEST {
            ShmStatus::PlatformFailed
        } else {
            ShmStatus::ResetLoop
        };
        assert_eq!(r, want, "attempt {attempt}");
    }
}

const SHM_MAX_RESUMES_FOR_TEST: u32 = shm_ffi::common::SHM_MAX_RESUMES;

#[test]
fn storage_that_fails_is_reported_per_step_and_loses_no_committed_step() {
    // Writes fail from the 9th on: the steps after report unsaved, the last good record stays.
    let mut dev = device(9);
    let mut scratch = vec![0u8; vent::scratch_bytes()];
    let storage = driver(&mut dev, &mut scratch);
    let (s, events, _) = run(Fault::None, 0, &storage);
    assert_eq!(s, ShmStatus::Ok);
    let ev = steps(&events);
    let first_unsaved = ev
        .iter()
        .position(|e| e.unsaved != ShmStatus::Ok)
        .expect("an unsaved step");
    assert!(ev[first_unsaved..]
        .iter()
        .all(|e| e.unsaved == ShmStatus::StorageFailed));
    let (s, found) = boot(&storage, ShmResetCause::Watchdog as i32);
    assert_eq!(s, ShmStatus::Ok);
    assert!(
        (found.t as usize) <= first_unsaved,
        "a record after the failure: {found:?}, first unsaved step {first_unsaved}"
    );
    assert!(found.t >= 1, "the steps before the failure are committed");
}

#[test]
fn a_frame_read_back_as_garbage_or_from_another_configuration_is_refused_typed() {
    // Slots and scratch large enough for either agent: the refusal is the content's.
    let slot = vent::slot_bytes().max(shm_ffi::ext78::slot_bytes());
    let mut dev = device_of(u32::MAX, slot);
    let mut scratch = vec![0u8; vent::scratch_bytes().max(shm_ffi::ext78::scratch_bytes())];
    let storage = driver(&mut dev, &mut scratch);
    let (s, _, _) = run(Fault::Fails, 3, &storage);
    assert_eq!(s, ShmStatus::PlatformFailed);
    let resume = |blk: *mut c_void,
                  f: unsafe extern "C" fn(
        *mut c_void,
        *const ShmPlatform,
        *const ShmStorage,
        ShmOnEventFn,
        *mut c_void,
        *mut u32,
        *mut ShmSummary,
    ) -> ShmStatus,
                  st: &ShmStorage| {
        let mut v = Vehicle::new(1, Fault::None, 0);
        let p = platform(&mut v);
        unsafe {
            f(
                blk,
                &p,
                st,
                None,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
            )
        }
    };
    // Another configuration's agent (ext78) refuses vent's checkpoint, and keeps its own state.
    let mut other = Block::new(shm_ffi::ext78::block_size());
    unsafe {
        assert_eq!(
            shm_ffi::ext78::init(other.ptr(), shm_ffi::ext78::block_size(), 5),
            ShmStatus::Ok
        );
    }
    let mut before = 0u32;
    unsafe {
        assert_eq!(
            shm_ffi::ext78::belief_digest(other.ptr(), &mut before),
            ShmStatus::Ok
        )
    };
    let cells = dev.cells.clone();
    let r = resume(other.ptr(), shm_ffi::ext78::mission_resume, &storage);
    assert_eq!(
        r,
        ShmStatus::CheckpointOtherConfiguration,
        "ext78 resuming vent's slots"
    );
    let mut found = ShmFound::default();
    let b = unsafe {
        shm_ffi::ext78::mission_boot(&storage, ShmResetCause::Watchdog as i32, &mut found)
    };
    assert_eq!(
        b,
        ShmStatus::CheckpointOtherConfiguration,
        "ext78 booting on vent's slots"
    );
    assert!(dev.cells == cells, "the refusals wrote to vent's slots");
    let mut after = 0u32;
    unsafe {
        assert_eq!(
            shm_ffi::ext78::belief_digest(other.ptr(), &mut after),
            ShmStatus::Ok
        )
    };
    assert_eq!(before, after, "the refusing agent changed");
    // The frame comes back as garbage: refused by its CRC.
    dev.garbage = true;
    let (mut b, _, _) = agent();
    let r = resume(
        b.ptr(),
        vent::mission_resume,
        &driver(&mut dev, &mut scratch),
    );
    assert_eq!(r, ShmStatus::CheckpointFrame);
    // Read back intact, the same slots resume.
    dev.garbage = false;
    let r = resume(
        b.ptr(),
        vent::mission_resume,
        &driver(&mut dev, &mut scratch),
    );
    assert_eq!(r, ShmStatus::Ok);
}

/// Runs vent's episode 0 until its platform fails at step 3 (3 steps committed) on `storage`.
fn vent_mission_cut_at_3(storage: &ShmStorage) {
    let (s, events, _) = run(Fault::Fails, 3, storage);
    assert_eq!((s, steps(&events).len()), (ShmStatus::PlatformFailed, 3));
}

/// `vent_other`'s resume on `storage` with a vent platform (the same scenario).
fn resume_other(storage: &ShmStorage) -> ShmStatus {
    let mut b = Block::new(vent_other::block_size());
    unsafe {
        assert_eq!(
            vent_other::init(b.ptr(), vent_other::block_size(), 3),
            ShmStatus::Ok
        );
    }
    let mut v = Vehicle::new(1, Fault::None, 0);
    let p = platform(&mut v);
    let r = unsafe {
        vent_other::mission_resume(
            b.ptr(),
            &p,
            storage,
            None,
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
        )
    };
    assert_eq!(v.executed, 0, "the platform was asked to act");
    r
}

#[test]
fn slots_of_another_configuration_of_the_same_scenario_are_refused_and_left_untouched() {
    // Memory-mapped slots and driver slots, each holding 3 committed steps of vent.
    let mut buf = vec![0u8; 2 * vent::slot_bytes()];
    let mut dev = device(u32::MAX);
    let mut scratch = vec![0u8; vent::scratch_bytes()];
    assert_eq!(vent_other::slot_bytes(), vent::slot_bytes());
    for kind in ["mapped", "driver"] {
        let storage = if kind == "mapped" {
            mapped(&mut buf)
        } else {
            driver(&mut dev, &mut scratch)
        };
        vent_mission_cut_at_3(&storage);
        let before = (buf.clone(), dev.cells.clone());
        // Its frames would load into vent_other's agent (same scenario, same belief): the
        // configuration unit is what refuses them, before any byte of the frame is read.
        let mut found = ShmFound::default();
        let s = unsafe {
            vent_other::mission_boot(&storage, ShmResetCause::Watchdog as i32, &mut found)
        };
        assert_eq!(s, ShmStatus::CheckpointOtherConfiguration, "{kind}: boot");
        assert_eq!(
            resume_other(&storage),
            ShmStatus::CheckpointOtherConfiguration,
            "{kind}: resume"
        );
        assert!(
            (buf.clone(), dev.cells.clone()) == before,
            "{kind}: the refusals wrote to storage"
        );
        // vent's own boot still finds its 3 steps.
        let (s, found) = boot(&storage, ShmResetCause::Watchdog as i32);
        assert_eq!((s, found.t), (ShmStatus::Ok, 3), "{kind}");
    }
}

#[test]
fn a_new_mission_takes_over_the_slots_of_another_configuration() {
    let mut buf = vec![0u8; 2 * vent::slot_bytes()];
    let storage = mapped(&mut buf);
    vent_mission_cut_at_3(&storage);
    // vent_other runs a mission on vent's slots (vent's platform: the same scenario) and
    // commits one step before its platform fails.
    let (mut b, ws, a) = agent_of_other();
    let mut v = Vehicle::new(ws, Fault::Fails, 1);
    let p = platform(&mut v);
    let s = unsafe {
        vent_other::mission_run(
            b.ptr(),
            0,
            a,
            &p,
            &storage,
            None,
            ptr::null_mut(),
            ptr::null_mut(),
        )
    };
    assert_eq!(s, ShmStatus::PlatformFailed);
    let mut found = ShmFound::default();
    let s =
        unsafe { vent_other::mission_boot(&storage, ShmResetCause::Watchdog as i32, &mut found) };
    assert_eq!((s, found.t), (ShmStatus::Ok, 1), "vent_other's step");
    let (s, _) = boot(&storage, ShmResetCause::Watchdog as i32);
    assert_eq!(
        s,
        ShmStatus::CheckpointOtherConfiguration,
        "vent on vent_other's"
    );
}

fn agent_of_other() -> (Block, u64, u64) {
    let (mut ws, mut a) = (0, 0);
    unsafe {
        assert_eq!(
            episode_seeds(vent_other::run_seed(), 0, &mut ws, &mut a),
            ShmStatus::Ok
        );
    }
    let mut b = Block::new(vent_other::block_size());
    unsafe {
        assert_eq!(
            vent_other::init(b.ptr(), vent_other::block_size(), a),
            ShmStatus::Ok
        );
    }
    (b, ws, a)
}

#[test]
fn a_slot_whose_configuration_unit_is_damaged_holds_no_record() {
    let mut buf = vec![0u8; 2 * vent::slot_bytes()];
    let half = buf.len() / 2;
    vent_mission_cut_at_3(&mapped(&mut buf));
    // Each slot starts with vent's configuration unit: the header, then zeros to 64 bytes.
    for k in 0..2 {
        let unit = &buf[k * half..k * half + shm_ffi::mission::UNIT_BYTES];
        assert_eq!(&unit[..4], b"SHMC", "slot {k}");
        assert_eq!(
            shm_ffi::identity::read(unit),
            Ok(shm_ffi::block::magic_of("vent"))
        );
        assert!(unit[shm_ffi::identity::HEADER_BYTES..]
            .iter()
            .all(|&b| b == 0));
    }
    let (s, last) = boot(&mapped(&mut buf), ShmResetCause::Watchdog as i32);
    assert_eq!((s, last.t), (ShmStatus::Ok, 3));
    // The unit of the last slot damaged (its identity's bit, even): that slot holds no record,
    // and the one before is resumed, as after a record that does not check.
    let at = last.slot as usize * half + 9;
    buf[at] ^= 0x01;
    let (s, found) = boot(&mapped(&mut buf), ShmResetCause::Watchdog as i32);
    assert_eq!((s, found.t), (ShmStatus::Ok, 2), "the other slot");
    assert_ne!(found.slot, last.slot);
    // Both damaged: nothing to resume.
    buf[found.slot as usize * half] ^= 0x20;
    let (s, _) = boot(&mapped(&mut buf), ShmResetCause::Watchdog as i32);
    assert_eq!(s, ShmStatus::NoCheckpoint);
}
