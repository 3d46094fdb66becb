//! Every refusal of the C interface, through the exported functions (`vent`, `ext78`) and,
//! where a step must be planned, through the same generic code with a tiny-budget
//! configuration (`Tiny`: vent with 4 simulations and 8 particles), so that the whole file runs
//! under Miri in a couple of minutes: `cargo +nightly miri test -p shm-ffi --test errors`.
#![allow(
    clippy::undocumented_unsafe_blocks,
    clippy::expect_used,
    clippy::unwrap_used,
    clippy::panic
)] // tests: every call's contract is kept by construction

use core::ffi::c_void;
use std::ffi::CStr;

use shm_core::agent::{Agent as CoreAgent, ShmAgent};
use shm_core::belief::ParticleBelief;
use shm_core::planner::{Budget, SearchConfig, ShmBranching, ShmTree};
use shm_core::rng::Rng;
use shm_ffi::block;
use shm_ffi::*;
use shm_flight::runtime::Mission;
use shm_missions::config::Configuration;
use shm_scenarios::vent::{Vent as VentProblem, VentState};

// The vent example's interface, exported here as a user's crate exports its configuration
// (shm-ffi itself exports ext78 and cuprite; the vent crate, ffi/vent, exports vent).
shm_ffi::export_agent!(vent, shm_missions::configs::vent::Config, world);

/// `vent` with a budget small enough for Miri.
struct Tiny;

impl Configuration for Tiny {
    const NAME: &'static str = "tiny";
    type Scenario = VentProblem;
    type Agent = ShmAgent<VentProblem, 8, 64, 32>;
    type Tree = ShmTree<VentState, 64, 32>;
    type Belief = ParticleBelief<VentState, 8>;
    const CAPACITIES: [usize; 3] = [64, 32, 8];
    const MISSION: Mission = Mission {
        search: SearchConfig::DEFAULT,
        budget: Budget {
            max_simulations: 4,
            max_depth: 4,
            max_nodes: 64,
            max_transitions: u32::MAX,
            deadline: None,
        },
        particles: 8,
        max_steps: 6,
    };
    const SEED: u64 = 1;
    const EPISODES: u64 = 1;
    const CHECKPOINT_BYTES: usize = shm_core::checkpoint::max_len(VentState::MAX_ENCODED_LEN, 8);
    const PLACEHOLDER: VentProblem = VentProblem;
    const EMPTY_AGENT: Self::Agent = CoreAgent::new(ShmBranching);
    fn init_problem(_p: &mut VentProblem) -> Result<(), &'static str> {
        Ok(())
    }
    fn initial_state(p: &VentProblem, rng: &mut Rng) -> VentState {
        p.sample_initial(rng)
    }
}

/// `Tiny` whose scenario is always refused: the failed init.
struct Broken;
impl Configuration for Broken {
    const NAME: &'static str = "broken";
    type Scenario = VentProblem;
    type Agent = ShmAgent<VentProblem, 8, 64, 32>;
    type Tree = ShmTree<VentState, 64, 32>;
    type Belief = ParticleBelief<VentState, 8>;
    const CAPACITIES: [usize; 3] = [64, 32, 8];
    const MISSION: Mission = Tiny::MISSION;
    const SEED: u64 = 1;
    const EPISODES: u64 = 1;
    const CHECKPOINT_BYTES: usize = Tiny::CHECKPOINT_BYTES;
    const PLACEHOLDER: VentProblem = VentProblem;
    const EMPTY_AGENT: Self::Agent = CoreAgent::new(ShmBranching);
    fn init_problem(_p: &mut VentProblem) -> Result<(), &'static str> {
        Err("refused")
    }
    fn initial_state(p: &VentProblem, rng: &mut Rng) -> VentState {
        p.sample_initial(rng)
    }
}

/// Zeroed memory aligned to 64 bytes (more than any block asks).
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Chunk([u8; 64]);

struct Mem(Vec<Chunk>);
impl Mem {
    fn new(bytes: usize) -> Self {
        Self(vec![Chunk([0; 64]); bytes.div_ceil(64) + 1])
    }
    fn filled(bytes: usize, v: u8) -> Self {
        Self(vec![Chunk([v; 64]); bytes.div_ceil(64) + 1])
    }
    fn ptr(&mut self) -> *mut c_void {
        self.0.as_mut_ptr().cast()
    }
    fn len(&self) -> usize {
        self.0.len() * 64
    }
}

const OK: ShmStatus = ShmStatus::Ok;

fn vent_block() -> Mem {
    assert!(vent::block_align() <= 64);
    let mut m = Mem::new(vent::block_size());
    let len = m.len();
    assert_eq!(unsafe { vent::init(m.ptr(), len, 7) }, OK);
    m
}

fn tiny_block() -> Mem {
    let mut m = Mem::new(block::block_size::<Tiny>());
    let len = m.len();
    assert_eq!(unsafe { block::init::<Tiny>(m.ptr(), len, 7) }, OK);
    assert_eq!(unsafe { block::world_start::<Tiny>(m.ptr(), 9) }, OK);
    m
}

/// One decide/world/observe cycle of `Tiny`; returns the action.
fn tiny_step(m: &mut Mem) -> u8 {
    let mut a = 0u8;
    assert_eq!(unsafe { block::decide::<Tiny>(m.ptr(), &mut a) }, OK);
    let mut obs = [0f32; 16];
    let (mut n, mut r, mut t) = (0usize, 0f32, 0u8);
    let s = unsafe {
        block::world_step::<Tiny>(m.ptr(), a, obs.as_mut_ptr(), 16, &mut n, &mut r, &mut t)
    };
    assert_eq!(s, OK);
    let s = unsafe { block::observe::<Tiny>(m.ptr(), a, obs.as_ptr(), n, core::ptr::null_mut()) };
    assert_eq!(s, OK);
    a
}

fn digest(m: &mut Mem) -> u32 {
    let mut d = 0;
    assert_eq!(
        unsafe { block::query::<Tiny, _>(m.ptr(), &mut d, |b| Ok(b.digest())) },
        OK
    );
    d
}

#[test]
fn null_pointers_are_refused_by_every_function() {
    let null = core::ptr::null_mut::<c_void>();
    let mut a = 0u8;
    let mut d = 0u32;
    let mut f = 0f32;
    let mut n = 0usize;
    let mut dec = core::mem::MaybeUninit::<ShmDecision>::uninit();
    let buf = [0u8; 8];
    unsafe {
        assert_eq!(vent::init(null, 1 << 20, 1), ShmStatus::NullPointer);
        assert_eq!(vent::decide(null, &mut a), ShmStatus::NullPointer);
        assert_eq!(
            vent::last_decision(null, dec.as_mut_ptr()),
            ShmStatus::NullPointer
        );
        assert_eq!(
            vent::observe(null, 0, core::ptr::null(), 0, &mut a),
            ShmStatus::NullPointer
        );
        assert_eq!(
            vent::save(null, a_ptr(&mut a), 1, &mut n),
            ShmStatus::NullPointer
        );
        assert_eq!(vent::load(null, buf.as_ptr(), 8), ShmStatus::NullPointer);
        assert_eq!(vent::belief_digest(null, &mut d), ShmStatus::NullPointer);
        assert_eq!(vent::steps(null, &mut d), ShmStatus::NullPointer);
        assert_eq!(vent::discount(null, &mut f), ShmStatus::NullPointer);
        assert_eq!(vent::world_start(null, 1), ShmStatus::NullPointer);
        assert_eq!(vent::world_terminal(null, &mut a), ShmStatus::NullPointer);
        assert_eq!(ext78::init(null, 1 << 20, 1), ShmStatus::NullPointer);
        assert_eq!(ext78::decide(null, &mut a), ShmStatus::NullPointer);
        assert_eq!(
            common::episode_seeds(1, 2, core::ptr::null_mut(), &mut 0),
            ShmStatus::NullPointer
        );
    }
    // Null output arguments of a ready block.
    let mut m = vent_block();
    let p = m.ptr();
    unsafe {
        assert_eq!(
            vent::decide(p, core::ptr::null_mut()),
            ShmStatus::NullPointer
        );
        assert_eq!(
            vent::belief_digest(p, core::ptr::null_mut()),
            ShmStatus::NullPointer
        );
        assert_eq!(
            vent::save(p, core::ptr::null_mut(), 64, &mut n),
            ShmStatus::NullPointer
        );
        assert_eq!(
            vent::save(p, a_ptr(&mut a), 1, core::ptr::null_mut()),
            ShmStatus::NullPointer
        );
        assert_eq!(vent::load(p, core::ptr::null(), 8), ShmStatus::NullPointer);
        assert_eq!(vent::world_start(p, 3), OK);
        assert_eq!(
            vent::world_step(
                p,
                0,
                core::ptr::null_mut(),
                0,
                &mut n,
                core::ptr::null_mut(),
                &mut a
            ),
            ShmStatus::NullPointer
        );
    }
}

fn a_ptr(a: &mut u8) -> *mut u8 {
    a
}

#[test]
fn misaligned_blocks_are_refused() {
    let mut m = Mem::new(vent::block_size() + 64);
    let len = m.len() - 1;
    let p = m.ptr().cast::<u8>().wrapping_add(1).cast::<c_void>();
    let mut a = 0u8;
    unsafe {
        assert_eq!(vent::init(p, len, 1), ShmStatus::Misaligned);
        assert_eq!(vent::decide(p, &mut a), ShmStatus::Misaligned);
        assert_eq!(vent::world_start(p, 1), ShmStatus::Misaligned);
    }
    // Nothing was written.
    assert!(m.0.iter().all(|c| c.0 == [0; 64]));
}

#[test]
fn short_block_fails_the_init_and_marks_the_block() {
    let mut m = vent_block();
    let p = m.ptr();
    let mut a = 0u8;
    // A block that was ready, re-initialised with too short a length: refused and marked.
    assert_eq!(
        unsafe { vent::init(p, vent::block_size() - 1, 1) },
        ShmStatus::ShortBuffer
    );
    assert_eq!(unsafe { vent::decide(p, &mut a) }, ShmStatus::InitFailed);
    // Shorter than the magic word: refused, nothing written.
    let mut small = Mem::new(64);
    assert_eq!(
        unsafe { vent::init(small.ptr(), 7, 1) },
        ShmStatus::ShortBuffer
    );
    assert!(small.0.iter().all(|c| c.0 == [0; 64]));
    assert_eq!(
        unsafe { vent::decide(small.ptr(), &mut a) },
        ShmStatus::NotInitialised
    );
    // A good init makes it usable again.
    let len = m.len();
    assert_eq!(unsafe { vent::init(p, len, 1) }, OK);
    assert_eq!(unsafe { vent::belief_digest(p, &mut 0) }, OK);
}

#[test]
fn block_used_after_a_failed_init_is_refused_everywhere() {
    let mut m = Mem::new(block::block_size::<Broken>());
    let len = m.len();
    let p = m.ptr();
    let mut a = 0u8;
    let mut n = 0usize;
    let mut buf = [0u8; 64];
    unsafe {
        assert_eq!(block::init::<Broken>(p, len, 1), ShmStatus::ScenarioRefused);
        assert_eq!(block::decide::<Broken>(p, &mut a), ShmStatus::InitFailed);
        assert_eq!(
            block::observe::<Broken>(p, 0, core::ptr::null(), 0, &mut a),
            ShmStatus::InitFailed
        );
        assert_eq!(
            block::save::<Broken>(p, buf.as_mut_ptr(), 64, &mut n),
            ShmStatus::InitFailed
        );
        assert_eq!(
            block::load::<Broken>(p, buf.as_ptr(), 64),
            ShmStatus::InitFailed
        );
        assert_eq!(block::world_start::<Broken>(p, 1), ShmStatus::InitFailed);
    }
}

#[test]
fn uninitialised_or_foreign_blocks_are_refused() {
    let mut a = 0u8;
    let mut zero = Mem::new(vent::block_size());
    let mut junk = Mem::filled(vent::block_size(), 0xA5);
    unsafe {
        assert_eq!(vent::decide(zero.ptr(), &mut a), ShmStatus::NotInitialised);
        assert_eq!(vent::decide(junk.ptr(), &mut a), ShmStatus::NotInitialised);
        assert_eq!(vent::world_start(junk.ptr(), 1), ShmStatus::NotInitialised);
    }
    // A ready vent block is not an ext78 block (nor a Tiny one).
    let mut m = vent_block();
    unsafe {
        assert_eq!(ext78::world_start(m.ptr(), 1), ShmStatus::NotInitialised);
        assert_eq!(
            block::world_start::<Tiny>(m.ptr(), 1),
            ShmStatus::NotInitialised
        );
    }
}

#[test]
fn ext78_block_initialises_and_refuses_out_of_order_calls() {
    assert!(ext78::block_align() <= 64);
    let mut m = Mem::new(ext78::block_size());
    let len = m.len();
    let p = m.ptr();
    let mut a = 0u8;
    let mut d = 0u32;
    unsafe {
        assert_eq!(ext78::init(p, len, 11), OK);
        assert_eq!(ext78::belief_digest(p, &mut d), OK);
        assert_eq!(
            ext78::observe(p, 0, core::ptr::null(), 0, &mut a),
            ShmStatus::OutOfOrder
        );
        let mut dec = core::mem::MaybeUninit::<ShmDecision>::uninit();
        assert_eq!(
            ext78::last_decision(p, dec.as_mut_ptr()),
            ShmStatus::OutOfOrder
        );
        assert_eq!(ext78::world_terminal(p, &mut a), ShmStatus::NoWorld);
        let mut f = [0f32; 10];
        let (mut n, mut r) = (0usize, 0f32);
        assert_eq!(
            ext78::world_step(p, 0, f.as_mut_ptr(), 10, &mut n, &mut r, &mut a),
            ShmStatus::NoWorld
        );
        assert_eq!(vent::world_start(p, 1), ShmStatus::NotInitialised);
    }
    assert_eq!(ext78::observation_len(), 10);
}

#[test]
fn decide_and_observe_alternate() {
    let mut m = tiny_block();
    let p = m.ptr();
    let mut a = 0u8;
    unsafe {
        // Observe before any decision.
        assert_eq!(
            block::observe::<Tiny>(p, 0, core::ptr::null(), 0, core::ptr::null_mut()),
            ShmStatus::OutOfOrder
        );
        assert_eq!(block::decide::<Tiny>(p, &mut a), OK);
        // Decide twice.
        assert_eq!(block::decide::<Tiny>(p, &mut 0), ShmStatus::OutOfOrder);
        let mut dec = core::mem::MaybeUninit::<ShmDecision>::uninit();
        assert_eq!(block::last_decision::<Tiny>(p, dec.as_mut_ptr()), OK);
        let dec = dec.assume_init();
        assert_eq!(dec.action, a);
        assert!(dec.simulations <= 4);
    }
    // The cycle continues normally.
    let mut obs = [0f32; 16];
    let (mut n, mut r, mut t) = (0usize, 0f32, 0u8);
    unsafe {
        assert_eq!(
            block::world_step::<Tiny>(p, a, obs.as_mut_ptr(), 16, &mut n, &mut r, &mut t),
            OK
        );
        assert_eq!(block::observe::<Tiny>(p, a, obs.as_ptr(), n, &mut t), OK);
        assert_eq!(
            block::observe::<Tiny>(p, a, obs.as_ptr(), n, &mut t),
            ShmStatus::OutOfOrder
        );
    }
}

#[test]
fn bad_observations_and_actions_are_refused_and_may_be_retried() {
    use shm_core::problem::Problem;
    let mut m = tiny_block();
    let p = m.ptr();
    let d = observation_len_tiny();
    let vent = VentProblem;
    // The executed action need not be the decided one (an override): take a sensing action.
    let a = (0..vent.num_actions() as u8)
        .find(|a| vent.is_sensing(*a))
        .expect("vent has a sensing action");
    assert_eq!(unsafe { block::decide::<Tiny>(p, &mut 0) }, OK);
    let mut obs = [0f32; 16];
    let (mut n, mut r, mut t) = (0usize, 0f32, 0u8);
    let s =
        unsafe { block::world_step::<Tiny>(p, a, obs.as_mut_ptr(), 16, &mut n, &mut r, &mut t) };
    assert_eq!(s, OK);
    assert_eq!(n, d);
    let before = digest(&mut m);
    let mut bad = obs;
    bad[0] = f32::NAN;
    let nul = core::ptr::null_mut();
    unsafe {
        assert_eq!(
            block::observe::<Tiny>(p, a, bad.as_ptr(), n, nul),
            ShmStatus::BadObservation
        );
        assert_eq!(
            block::observe::<Tiny>(p, a, obs.as_ptr(), n - 1, nul),
            ShmStatus::BadObservation
        );
        assert_eq!(
            block::observe::<Tiny>(p, a, core::ptr::null(), 0, nul),
            ShmStatus::BadObservation
        );
        assert_eq!(
            block::observe::<Tiny>(p, a, core::ptr::null(), n, nul),
            ShmStatus::NullPointer
        );
        assert_eq!(
            block::observe::<Tiny>(p, 200, core::ptr::null(), 0, nul),
            ShmStatus::BadAction
        );
    }
    // Refused: the belief is unchanged, and the observation can be given again.
    assert_eq!(digest(&mut m), before);
    let mut deprived = 9u8;
    let s = unsafe { block::observe::<Tiny>(p, a, obs.as_ptr(), n, &mut deprived) };
    assert_eq!(s, OK);
    assert!(deprived <= 1);
    assert_ne!(digest(&mut m), before);
}

fn observation_len_tiny() -> usize {
    block::observation_len::<Tiny>()
}

#[test]
fn world_step_refuses_bad_actions_and_short_observation_buffers() {
    let mut m = tiny_block();
    let p = m.ptr();
    let mut obs = [0f32; 16];
    let (mut n, mut r, mut t) = (0usize, 0f32, 0u8);
    unsafe {
        let s = block::world_step::<Tiny>(p, 200, obs.as_mut_ptr(), 16, &mut n, &mut r, &mut t);
        assert_eq!(s, ShmStatus::BadAction);
        // Every sensing action needs room for the observation.
        let vent = VentProblem;
        let sensing = (0..shm_core::problem::Problem::num_actions(&vent) as u8)
            .find(|a| shm_core::problem::Problem::is_sensing(&vent, *a));
        if let Some(a) = sensing {
            let s = block::world_step::<Tiny>(p, a, obs.as_mut_ptr(), 1, &mut n, &mut r, &mut t);
            assert_eq!(s, ShmStatus::ShortBuffer);
        }
    }
}

#[test]
fn checkpoints_refuse_short_aliased_and_damaged_buffers_and_restore_exactly() {
    let mut m = tiny_block();
    let p = m.ptr();
    tiny_step(&mut m);
    tiny_step(&mut m);
    let mut buf = vec![0u8; block::checkpoint_capacity::<Tiny>()];
    let mut n = usize::MAX;
    unsafe {
        assert_eq!(
            block::save::<Tiny>(p, buf.as_mut_ptr(), 4, &mut n),
            ShmStatus::ShortBuffer
        );
        assert_eq!(n, 0);
        // A buffer inside the block itself.
        let inside = p.cast::<u8>().wrapping_add(16);
        assert_eq!(
            block::save::<Tiny>(p, inside, 64, &mut n),
            ShmStatus::Aliased
        );
        assert_eq!(block::load::<Tiny>(p, inside, 64), ShmStatus::Aliased);
        let inside_out = p.cast::<u8>().wrapping_add(8).cast::<u32>();
        assert_eq!(
            block::query::<Tiny, u32>(p, inside_out, |b| Ok(b.digest())),
            ShmStatus::Aliased
        );
        assert_eq!(
            block::save::<Tiny>(p, buf.as_mut_ptr(), buf.len(), &mut n),
            OK
        );
    }
    let ck = buf[..n].to_vec();
    let d0 = digest(&mut m);
    let rest: Vec<u8> = (0..3).map(|_| tiny_step(&mut m)).collect();
    let d1 = digest(&mut m);
    // Damaged: one flipped bit anywhere is refused and leaves the block as it was.
    for i in [0, n / 2, n - 1] {
        let mut bad = ck.clone();
        bad[i] ^= 0x10;
        let s = unsafe { block::load::<Tiny>(p, bad.as_ptr(), n) };
        assert_ne!(s, OK, "flip at {i}");
        assert_eq!(digest(&mut m), d1);
    }
    let s = unsafe { block::load::<Tiny>(p, ck.as_ptr(), n - 1) };
    assert_eq!(s, ShmStatus::CheckpointFrame);
    // Restored: the same belief, steps, and the same continuation (world included).
    assert_eq!(unsafe { block::load::<Tiny>(p, ck.as_ptr(), n) }, OK);
    assert_eq!(digest(&mut m), d0);
    let mut steps = 0u32;
    assert_eq!(
        unsafe { block::query::<Tiny, u32>(p, &mut steps, |b| Ok(b.steps())) },
        OK
    );
    assert_eq!(steps, 2);
    let again: Vec<u8> = (0..3).map(|_| tiny_step(&mut m)).collect();
    assert_eq!(again, rest);
    assert_eq!(digest(&mut m), d1);
}

/// `Tiny`'s checkpoint after two steps, and the block it came from.
fn tiny_checkpoint() -> (Mem, Vec<u8>) {
    let mut m = tiny_block();
    tiny_step(&mut m);
    tiny_step(&mut m);
    let mut buf = vec![0u8; block::checkpoint_capacity::<Tiny>()];
    let mut n = 0;
    let s = unsafe { block::save::<Tiny>(m.ptr(), buf.as_mut_ptr(), buf.len(), &mut n) };
    assert_eq!(s, OK);
    buf.truncate(n);
    (m, buf)
}

fn vent_digest(m: &mut Mem) -> u32 {
    let mut d = 0;
    assert_eq!(unsafe { vent::belief_digest(m.ptr(), &mut d) }, OK);
    d
}

#[test]
fn a_checkpoint_of_another_configuration_is_refused_as_such_before_any_other_check() {
    let (_, ck) = tiny_checkpoint();
    let mut v = vent_block();
    let before = vent_digest(&mut v);
    // The same scenario (vent) with other settings: its frame would decode, and was taken
    // before the configuration header.
    let s = unsafe { vent::load(v.ptr(), ck.as_ptr(), ck.len()) };
    assert_eq!(s, ShmStatus::CheckpointOtherConfiguration);
    // Before any other check: its frame damaged, cut short or of another tag, the header is
    // what is refused.
    let h = common::SHM_CHECKPOINT_HEADER_BYTES;
    let mut damaged = ck.clone();
    damaged[h + (ck.len() - h) / 2] ^= 0x04;
    for (what, bytes) in [
        ("damaged frame", &damaged[..]),
        ("cut frame", &ck[..h + 10]),
    ] {
        let s = unsafe { vent::load(v.ptr(), bytes.as_ptr(), bytes.len()) };
        assert_eq!(s, ShmStatus::CheckpointOtherConfiguration, "{what}");
    }
    // Another scenario (ext78, 256 particles where vent holds 128): refused as another
    // configuration, not as "more particles than the capacity".
    let mut e = Mem::new(ext78::block_size());
    let len = e.len();
    assert_eq!(unsafe { ext78::init(e.ptr(), len, 3) }, OK);
    let mut eck = vec![0u8; ext78::checkpoint_capacity()];
    let mut n = 0;
    let s = unsafe { ext78::save(e.ptr(), eck.as_mut_ptr(), eck.len(), &mut n) };
    assert_eq!(s, OK);
    let s = unsafe { vent::load(v.ptr(), eck.as_ptr(), n) };
    assert_eq!(s, ShmStatus::CheckpointOtherConfiguration);
    let mut t = tiny_block();
    let s = unsafe { block::load::<Tiny>(t.ptr(), eck.as_ptr(), n) };
    assert_eq!(s, ShmStatus::CheckpointOtherConfiguration);
    // Nothing changed, and the checkpoints load where they belong.
    assert_eq!(vent_digest(&mut v), before);
    assert_eq!(unsafe { ext78::load(e.ptr(), eck.as_ptr(), n) }, OK);
    assert_eq!(
        unsafe { block::load::<Tiny>(t.ptr(), ck.as_ptr(), ck.len()) },
        OK
    );
}

#[test]
fn a_damaged_or_missing_configuration_header_is_a_frame_error() {
    let (mut m, ck) = tiny_checkpoint();
    let p = m.ptr();
    let h = common::SHM_CHECKPOINT_HEADER_BYTES;
    assert_eq!(&ck[..4], b"SHMC");
    // The core's frame alone (a checkpoint without the C interface's header), the header cut
    // short, and every bit of the header flipped (the identity's bits included: damage is not
    // another configuration, the header's CRC says which it is).
    let cases: Vec<(String, Vec<u8>)> = [
        ("frame alone".to_string(), ck[h..].to_vec()),
        ("header cut".to_string(), ck[..h - 1].to_vec()),
        ("empty".to_string(), Vec::new()),
    ]
    .into_iter()
    .chain((0..h * 8).map(|bit| {
        let mut bad = ck.clone();
        bad[bit / 8] ^= 1 << (bit % 8);
        (format!("bit {bit}"), bad)
    }))
    .collect();
    let d0 = digest(&mut m);
    for (what, bytes) in &cases {
        let s = unsafe { block::load::<Tiny>(p, bytes.as_ptr(), bytes.len()) };
        assert_eq!(s, ShmStatus::CheckpointFrame, "{what}");
    }
    assert_eq!(digest(&mut m), d0);
    // A buffer too short for the header is refused at save, with nothing written.
    let mut small = [0u8; 19];
    let mut n = usize::MAX;
    let s = unsafe { block::save::<Tiny>(p, small.as_mut_ptr(), small.len(), &mut n) };
    assert_eq!((s, n), (ShmStatus::ShortBuffer, 0));
    assert_eq!(small, [0; 19]);
    // The capacity holds the largest checkpoint, header included.
    assert_eq!(
        block::checkpoint_capacity::<Tiny>(),
        h + Tiny::CHECKPOINT_BYTES
    );
    assert_eq!(
        vent::checkpoint_capacity(),
        h + shm_missions::configs::vent::CHECKPOINT_BYTES
    );
}

/// Observes `obs[..n]` for `a` on the Tiny block; the status and the detail the accessor gives.
fn observed(m: &mut Mem, a: u8, obs: *const f32, n: usize) -> (ShmStatus, ShmObservationError) {
    let s = unsafe { block::observe::<Tiny>(m.ptr(), a, obs, n, core::ptr::null_mut()) };
    let mut why = ShmObservationError::UnexpectedObservation;
    let q = unsafe { block::last_observation_error::<Tiny>(m.ptr(), &mut why) };
    assert_eq!(q, OK);
    (s, why)
}

#[test]
fn the_last_observation_error_says_why_each_observation_was_refused() {
    use shm_core::problem::Problem;
    use ShmObservationError as E;
    let mut m = tiny_block();
    let p = m.ptr();
    let vent = VentProblem;
    let a = (0..vent.num_actions() as u8)
        .find(|a| vent.is_sensing(*a))
        .expect("vent has a sensing action");
    let a_move = (0..vent.num_actions() as u8)
        .find(|a| !vent.is_sensing(*a))
        .expect("vent has a move");
    // Nothing refused yet.
    let mut why = E::NonFinite;
    assert_eq!(
        unsafe { block::last_observation_error::<Tiny>(p, &mut why) },
        OK
    );
    assert_eq!(why, E::None);
    assert_eq!(unsafe { block::decide::<Tiny>(p, &mut 0) }, OK);
    let mut obs = [0f32; 16];
    let (mut n, mut r, mut t) = (0usize, 0f32, 0u8);
    let s =
        unsafe { block::world_step::<Tiny>(p, a, obs.as_mut_ptr(), 16, &mut n, &mut r, &mut t) };
    assert_eq!(s, OK);
    let with = |i: usize, v: f32| {
        let mut b = obs;
        b[i] = v;
        b
    };
    let nan = with(0, f32::NAN);
    let inf = with(n - 1, f32::NEG_INFINITY);
    let huge = with(1, 1e30);
    let tiny = with(0, 1e-40);
    let null = core::ptr::null();
    let bad = ShmStatus::BadObservation;
    let cases: [(&str, u8, *const f32, usize, ShmStatus, E); 9] = [
        ("NaN", a, nan.as_ptr(), n, bad, E::NonFinite),
        ("-inf", a, inf.as_ptr(), n, bad, E::NonFinite),
        ("out of range", a, huge.as_ptr(), n, bad, E::OutOfRange),
        ("subnormal", a, tiny.as_ptr(), n, bad, E::Subnormal),
        ("short", a, obs.as_ptr(), n - 1, bad, E::WrongLength),
        ("long", a, obs.as_ptr(), n + 1, bad, E::WrongLength),
        ("none for a sensing action", a, null, 0, bad, E::WrongLength),
        (
            "no such action",
            200,
            obs.as_ptr(),
            n,
            ShmStatus::BadAction,
            E::NoSuchAction,
        ),
        (
            "an observation for a move",
            a_move,
            obs.as_ptr(),
            n,
            bad,
            E::UnexpectedObservation,
        ),
    ];
    let before = digest(&mut m);
    for (what, act, o, len, status, detail) in cases {
        assert_eq!(observed(&mut m, act, o, len), (status, detail), "{what}");
    }
    // A refusal for another reason than the observation says NONE: a null observation.
    assert_eq!(
        observed(&mut m, a, null, n),
        (ShmStatus::NullPointer, E::None)
    );
    assert_eq!(
        digest(&mut m),
        before,
        "a refused observation changed the belief"
    );
    // Accepted: NONE; observed again: out of order, NONE.
    assert_eq!(observed(&mut m, a, obs.as_ptr(), n), (OK, E::None));
    assert_eq!(
        observed(&mut m, a, obs.as_ptr(), n),
        (ShmStatus::OutOfOrder, E::None)
    );
    // A refusal is forgotten by load and init.
    assert_eq!(unsafe { block::decide::<Tiny>(p, &mut 0) }, OK);
    assert_eq!(observed(&mut m, a, nan.as_ptr(), n), (bad, E::NonFinite));
    let mut ck = vec![0u8; block::checkpoint_capacity::<Tiny>()];
    let mut len = 0;
    assert_eq!(
        unsafe { block::save::<Tiny>(p, ck.as_mut_ptr(), ck.len(), &mut len) },
        OK
    );
    assert_eq!(unsafe { block::load::<Tiny>(p, ck.as_ptr(), len) }, OK);
    let mut why = E::NonFinite;
    assert_eq!(
        unsafe { block::last_observation_error::<Tiny>(p, &mut why) },
        OK
    );
    assert_eq!(why, E::None, "after load");
    assert_eq!(unsafe { block::decide::<Tiny>(p, &mut 0) }, OK);
    assert_eq!(observed(&mut m, a, huge.as_ptr(), n), (bad, E::OutOfRange));
    let size = m.len();
    assert_eq!(unsafe { block::init::<Tiny>(p, size, 7) }, OK);
    let mut why = E::NonFinite;
    assert_eq!(
        unsafe { block::last_observation_error::<Tiny>(p, &mut why) },
        OK
    );
    assert_eq!(why, E::None, "after init");
}

#[test]
fn the_last_observation_error_refuses_null_misaligned_foreign_and_aliased_arguments() {
    let mut why = ShmObservationError::None;
    let mut zero = Mem::new(vent::block_size());
    let mut v = vent_block();
    let p = v.ptr();
    let mis = p.cast::<u8>().wrapping_add(1).cast::<c_void>();
    let inside = p
        .cast::<u8>()
        .wrapping_add(16)
        .cast::<ShmObservationError>();
    let mut broken = Mem::new(block::block_size::<Broken>());
    let blen = broken.len();
    let s = unsafe { block::init::<Broken>(broken.ptr(), blen, 1) };
    assert_eq!(s, ShmStatus::ScenarioRefused);
    unsafe {
        assert_eq!(
            vent::last_observation_error(core::ptr::null(), &mut why),
            ShmStatus::NullPointer
        );
        assert_eq!(
            vent::last_observation_error(p, core::ptr::null_mut()),
            ShmStatus::NullPointer
        );
        assert_eq!(
            vent::last_observation_error(mis, &mut why),
            ShmStatus::Misaligned
        );
        assert_eq!(
            vent::last_observation_error(zero.ptr(), &mut why),
            ShmStatus::NotInitialised
        );
        assert_eq!(
            ext78::last_observation_error(p, &mut why),
            ShmStatus::NotInitialised
        );
        assert_eq!(
            block::last_observation_error::<Broken>(broken.ptr(), &mut why),
            ShmStatus::InitFailed
        );
        assert_eq!(vent::last_observation_error(p, inside), ShmStatus::Aliased);
        assert_eq!(vent::last_observation_error(p, &mut why), OK);
    }
    assert_eq!(why, ShmObservationError::None);
}

#[test]
fn every_status_has_its_own_message_and_unknown_values_are_safe() {
    let mut seen = std::collections::BTreeSet::new();
    for (i, s) in status::ALL_STATUSES.iter().enumerate() {
        assert_eq!(*s as i32, i as i32);
        let m = unsafe { CStr::from_ptr(common::status_message(*s as i32)) };
        assert!(!m.is_empty());
        assert!(seen.insert(m.to_owned()), "{m:?} twice");
    }
    let past = status::ALL_STATUSES.len() as i32;
    for v in [-1, past, 1000, i32::MIN, i32::MAX] {
        let m = unsafe { CStr::from_ptr(common::status_message(v)) };
        assert_eq!(m.to_str(), Ok("unknown status"));
    }
}

#[test]
fn agent_errors_map_to_their_codes() {
    use shm_core::agent::AgentError;
    use shm_core::checkpoint::CheckpointError;
    use shm_core::codec::CodecError;
    use shm_core::problem::ObservationError;
    let cases = [
        (AgentError::NotStarted, ShmStatus::NotInitialised),
        (AgentError::BadProblem, ShmStatus::BadProblem),
        (
            AgentError::Observation(ObservationError::NoSuchAction),
            ShmStatus::BadAction,
        ),
        (
            AgentError::Observation(ObservationError::NonFinite),
            ShmStatus::BadObservation,
        ),
        (
            AgentError::Checkpoint(CheckpointError::Codec(CodecError::BufferTooSmall)),
            ShmStatus::ShortBuffer,
        ),
        (
            AgentError::Checkpoint(CheckpointError::Codec(CodecError::BadChecksum)),
            ShmStatus::CheckpointFrame,
        ),
        (
            AgentError::Checkpoint(CheckpointError::WrongTag),
            ShmStatus::CheckpointTag,
        ),
        (
            AgentError::Checkpoint(CheckpointError::InvalidState),
            ShmStatus::CheckpointState,
        ),
        (
            AgentError::Checkpoint(CheckpointError::OtherBelief),
            ShmStatus::CheckpointBeliefKind,
        ),
    ];
    for (e, s) in cases {
        assert_eq!(ShmStatus::from(e), s, "{e:?}");
    }
}

#[test]
fn constants_and_seeds() {
    assert_eq!(vent::run_seed(), shm_missions::configs::vent::SEED);
    assert_eq!(ext78::max_steps(), 80);
    assert!(ext78::checkpoint_capacity() >= 1000);
    let (mut w, mut a) = (0u64, 0u64);
    assert_eq!(unsafe { common::episode_seeds(5, 3, &mut w, &mut a) }, OK);
    assert_eq!((w, a), shm_core::rng::trial_seeds(5, 3));
}

/// The trained Cuprite model blob the firmware embeds.
static MODEL: &[u8] = include_bytes!("../../data/cuprite/model.bin");

#[test]
fn cuprite_refuses_a_null_or_damaged_model_blob_and_the_block_stays_failed() {
    assert!(cuprite::block_align() <= 64);
    let mut m = Mem::new(cuprite::block_size());
    let len = m.len();
    let p = m.ptr();
    let mut a = 0u8;
    unsafe {
        assert_eq!(
            cuprite::init(p, len, 3, core::ptr::null(), 0),
            ShmStatus::NullPointer
        );
        let mut bad = MODEL.to_vec();
        let mid = bad.len() / 2;
        bad[mid] ^= 0x01;
        assert_eq!(
            cuprite::init(p, len, 3, bad.as_ptr(), bad.len()),
            ShmStatus::ScenarioRefused
        );
        assert_eq!(cuprite::decide(p, &mut a), ShmStatus::InitFailed);
        let inside = p.cast::<u8>().cast_const().wrapping_add(64);
        assert_eq!(cuprite::init(p, len, 3, inside, 64), ShmStatus::Aliased);
        assert_eq!(
            cuprite::init(p, len, 3, MODEL.as_ptr(), MODEL.len() - 1),
            ShmStatus::ScenarioRefused
        );
        // The real blob: ready, and a vent function refuses the cuprite block.
        assert_eq!(cuprite::init(p, len, 3, MODEL.as_ptr(), MODEL.len()), OK);
        assert_eq!(cuprite::belief_digest(p, &mut 0), OK);
        assert_eq!(vent::belief_digest(p, &mut 0), ShmStatus::NotInitialised);
        assert_eq!(
            cuprite::observe(p, 0, core::ptr::null(), 0, &mut a),
            ShmStatus::OutOfOrder
        );
    }
}

#[test]
fn cuprite_reports_its_hypothesis_prior_and_the_flat_agents_report_none() {
    let mut m = Mem::new(cuprite::block_size());
    let len = m.len();
    let p = m.ptr();
    let mut h = ShmHypotheses {
        count: 9,
        p: [9.0; 8],
    };
    unsafe {
        assert_eq!(cuprite::hypotheses(p, &mut h), ShmStatus::NotInitialised);
        assert_eq!(cuprite::init(p, len, 3, MODEL.as_ptr(), MODEL.len()), OK);
        assert_eq!(
            cuprite::hypotheses(p, core::ptr::null_mut()),
            ShmStatus::NullPointer
        );
        assert_eq!(cuprite::hypotheses(p, &mut h), OK);
    }
    // The prior: P(altered) = P(unaltered) = 1/2, nothing beyond the two.
    assert_eq!(h.count, 2);
    assert_eq!(&h.p[..2], &shm_scenarios::cuprite::HYPOTHESIS_PRIOR);
    assert!(h.p[2..].iter().all(|&x| x == 0.0));
    let mut e = vent_block();
    unsafe {
        assert_eq!(vent::hypotheses(e.ptr(), &mut h), OK);
    }
    assert_eq!((h.count, h.p), (0, [0.0; 8]));
}

/// Twelve Cuprite decisions at the configuration's budget: far too slow for Miri, which runs
/// the interface checks of the test above.
#[test]
#[cfg_attr(
    miri,
    ignore = "twelve Cuprite decisions at full budget: hours under Miri"
)]
fn cuprite_hypothesis_posterior_moves_with_the_readings_and_stays_a_distribution() {
    let mut m = Mem::new(cuprite::block_size());
    let len = m.len();
    let p = m.ptr();
    let mut h = ShmHypotheses {
        count: 0,
        p: [0.0; 8],
    };
    unsafe {
        assert_eq!(cuprite::init(p, len, 3, MODEL.as_ptr(), MODEL.len()), OK);
    }
    // After a reading it moves and stays a distribution; the digest moves with it.
    let mut before = 0u32;
    let mut after = 0u32;
    let mut a = 0u8;
    let mut deprived = 0u8;
    let n = cuprite::observation_len();
    let mut obs = vec![0.0f32; n];
    let mut moved = false;
    unsafe {
        assert_eq!(cuprite::world_start(p, 11), OK);
        for _ in 0..12 {
            assert_eq!(cuprite::belief_digest(p, &mut before), OK);
            assert_eq!(cuprite::decide(p, &mut a), OK);
            let mut got = 0usize;
            let mut terminal = 0u8;
            let mut reward = 0.0f32;
            assert_eq!(
                cuprite::world_step(
                    p,
                    a,
                    obs.as_mut_ptr(),
                    n,
                    &mut got,
                    &mut reward,
                    &mut terminal
                ),
                OK
            );
            assert_eq!(cuprite::observe(p, a, obs.as_ptr(), got, &mut deprived), OK);
            assert_eq!(cuprite::hypotheses(p, &mut h), OK);
            assert_eq!(cuprite::belief_digest(p, &mut after), OK);
            let total: f32 = h.p[..2].iter().sum();
            assert!((total - 1.0).abs() < 1e-5, "{:?}", h.p);
            moved |= (h.p[0] - 0.5).abs() > 1e-3;
            if got > 0 {
                assert_ne!(before, after);
            }
        }
    }
    assert!(moved, "twelve steps of Cuprite moved P(h): {:?}", h.p);
}
