//! # shm-ffi: the agents of shm-pomdp behind a C interface
//!
//! Flight software is mostly C. This crate exports concrete agents, each exactly the
//! `shm_core::agent::Agent` of a configuration of `shm-missions` (`ext78`: extended
//! RockSample 7×7, 8 rocks, D = 10; `vent`: the worked example of a user's own problem), with
//! the configuration's search parameters, budget and particle count, through functions named
//! `shm_<agent>_<operation>`. The header `include/shm_ffi.h` is generated from this source by
//! cbindgen (`cbindgen.toml`); a test fails when the committed header is out of date.
//!
//! ## Memory and life cycle
//!
//! The caller owns the memory: one block of `shm_<agent>_block_size()` bytes aligned to
//! `shm_<agent>_block_align()` (a C `static`, a pool, a partition), holding the scenario, the
//! agent's tree and belief, and optionally a simulated world. Nothing is allocated.
//!
//! * `init(block, len, seed)` builds the scenario and the agent in the block and starts the
//!   mission from `seed` (the agent's generator stream). It can be called again to restart.
//! * `decide(block, &action)` plans; `observe(block, action, obs, obs_len, &deprived)` folds in
//!   what the executed action observed (`obs_len` 0 for an action that does not sense). Decide
//!   and observe alternate; after a refused observation the caller may observe again or decide.
//! * `save(block, buf, cap, &written)` writes a checkpoint (CRC-protected frame),
//!   `load(block, buf, len)` validates one completely and resumes from it.
//! * `world_start` / `world_step` / `world_terminal` simulate the scenario's world in the block
//!   (the true state and its generator, part of the checkpoint when it runs): what the test
//!   programs use in place of a rover.
//!
//! Every function returns a `shm_status`; `shm_status_message` names it. A null pointer, a
//! short buffer, a misaligned block, an output overlapping the block, calls out of order, a
//! block never initialised (or initialised for another agent) and a block whose init failed
//! are refused with a code, never undefined behaviour, provided the caller keeps the contract
//! every function states: pointers are null or valid for the stated bytes, the block's first
//! 8 bytes are initialised memory (any value), one call at a time per block.
//!
//! ## Where the unsafe code is
//!
//! Only in this crate: reading and writing through the caller's pointers ([`block`]), each
//! block with its `// SAFETY:` argument. The core stays `forbid(unsafe_code)`.
#![no_std]
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(missing_docs)]

// On the host (and with the `std` feature) std supplies the panic handler the staticlib needs;
// on the firmware targets the crate brings its own (below).
#[cfg(any(feature = "std", not(target_os = "none")))]
extern crate std;

/// The panic handler of a firmware build: the C runtime's `abort`. The core is panic-free on
/// every input (validated at the boundary), so this is a last line, not a path the interface
/// takes; the C program's `abort` decides what the board does (newlib and picolibc stop with a
/// failure status under semihosting).
#[cfg(all(target_os = "none", not(feature = "std")))]
#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    unsafe extern "C" {
        fn abort() -> !;
    }
    // SAFETY: `abort` is the C runtime's, takes no arguments, touches no Rust object and does
    // not return; every C program that links this static library has one.
    unsafe { abort() }
}

pub mod block;
pub mod status;

use core::ffi::{c_char, c_void};

use shm_missions::config::Configuration;
pub use status::{ShmDecision, ShmFallback, ShmStatus};

/// The ext78 configuration (`shm_missions::configs::ext78`).
pub type Ext78 = shm_missions::configs::ext78::Config;
/// The cuprite configuration (`shm_missions::configs::cuprite`), its model blob from the caller.
pub type Cuprite = shm_missions::configs::cuprite::Config;
/// The vent configuration (`shm_missions::configs::vent`).
pub type Vent = shm_missions::configs::vent::Config;

/// The message of a status code (a static NUL-terminated string; "unknown status" for a value
/// that is no `shm_status`). Takes the code as an integer, so that any value is safe to pass.
#[no_mangle]
pub extern "C" fn shm_status_message(status: i32) -> *const c_char {
    status::message_ptr(status)
}

/// The (world, agent) seeds of episode `index` of a run seeded with `seed`: the streams the
/// firmware's episodes use (`shm_core::rng::trial_seeds`).
///
/// # Safety
/// `out_world` and `out_agent` are null or valid for writing one `uint64_t` each.
#[no_mangle]
pub unsafe extern "C" fn shm_episode_seeds(
    seed: u64,
    index: u64,
    out_world: *mut u64,
    out_agent: *mut u64,
) -> ShmStatus {
    if out_world.is_null() || out_agent.is_null() {
        return ShmStatus::NullPointer;
    }
    let (w, a) = shm_core::rng::trial_seeds(seed, index);
    // SAFETY: both non-null and valid for one write each (caller); unaligned writes.
    unsafe {
        core::ptr::write_unaligned(out_world, w);
        core::ptr::write_unaligned(out_agent, a);
    }
    ShmStatus::Ok
}

// ---------------------------------------------------------------------------------------------
// ext78: extended RockSample 7x7, 8 rocks, D = 10 (fw-example's ext78)
// ---------------------------------------------------------------------------------------------

/// Bytes of a ext78 block.
#[no_mangle]
pub extern "C" fn shm_ext78_block_size() -> usize {
    block::block_size::<Ext78>()
}

/// Alignment of a ext78 block, in bytes.
#[no_mangle]
pub extern "C" fn shm_ext78_block_align() -> usize {
    block::block_align::<Ext78>()
}

/// Components of a ext78 observation vector (`float`).
#[no_mangle]
pub extern "C" fn shm_ext78_observation_len() -> usize {
    block::observation_len::<Ext78>()
}

/// Bytes that hold the largest ext78 checkpoint.
#[no_mangle]
pub extern "C" fn shm_ext78_checkpoint_capacity() -> usize {
    <Ext78 as Configuration>::CHECKPOINT_BYTES
}

/// The firmware configuration's episode length limit.
#[no_mangle]
pub extern "C" fn shm_ext78_max_steps() -> u32 {
    u32::from(<Ext78 as Configuration>::MISSION.max_steps)
}

/// The firmware configuration's run seed (episode `i` uses `shm_episode_seeds(seed, i, ..)`).
#[no_mangle]
pub extern "C" fn shm_ext78_run_seed() -> u64 {
    <Ext78 as Configuration>::SEED
}

/// Builds the ext78 scenario and agent in `block` (`len` bytes) and starts the mission from the
/// agent seed `seed`. On failure the block is marked so that every other call returns
/// `SHM_STATUS_INIT_FAILED` (or `SHM_STATUS_SHORT_BUFFER` was returned and, if `len` ≥ 8, the
/// block marked the same way).
///
/// # Safety
/// `block` is null or valid for reading and writing `len` bytes, used by no other call at the
/// same time.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_init(block: *mut c_void, len: usize, seed: u64) -> ShmStatus {
    // SAFETY: the caller's contract is `block::init`'s.
    unsafe { block::init::<Ext78>(block, len, seed) }
}

/// Plans from the current belief with the configuration's budget; the action goes to
/// `*out_action`. `SHM_STATUS_OUT_OF_ORDER` if the last decision was not observed yet.
///
/// # Safety
/// `block` is null or a block of at least `shm_ext78_block_size()` bytes whose first 8 bytes are
/// initialised (a block passed to init, or cleared memory); `out_action` is null or valid for
/// one write.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_decide(block: *mut c_void, out_action: *mut u8) -> ShmStatus {
    // SAFETY: the caller's contract is `block::decide`'s.
    unsafe { block::decide::<Ext78>(block, out_action) }
}

/// The last decision's action, Q value, search counters and fallback reason.
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `out` is null or valid for writing one `shm_decision`.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_last_decision(
    block: *mut c_void,
    out: *mut ShmDecision,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::last_decision`'s.
    unsafe { block::last_decision::<Ext78>(block, out) }
}

/// Folds the observation of the executed `action` into the belief: `obs_len` floats at `obs`
/// (`shm_ext78_observation_len()` of them for a sensing action; 0, `obs` may be null, for an
/// action that does not sense). `*out_deprived` (if not null) becomes 1 if every particle
/// found the observation impossible (the update was a prediction only).
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `obs` is null or valid for reading `obs_len` floats;
/// `out_deprived` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_observe(
    block: *mut c_void,
    action: u8,
    obs: *const f32,
    obs_len: usize,
    out_deprived: *mut u8,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::observe`'s.
    unsafe { block::observe::<Ext78>(block, action, obs, obs_len, out_deprived) }
}

/// Writes a checkpoint to `buf[0..cap]` (at most `shm_ext78_checkpoint_capacity()` bytes);
/// its length goes to `*written` (0 on refusal).
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `buf` is null or valid for writing `cap` bytes;
/// `written` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_save(
    block: *mut c_void,
    buf: *mut u8,
    cap: usize,
    written: *mut usize,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::save`'s.
    unsafe { block::save::<Ext78>(block, buf, cap, written) }
}

/// Resumes from the checkpoint in `buf[0..len]` (validated completely first: frame, CRC,
/// tag, weights, states; on refusal the block is unchanged).
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `buf` is null or valid for reading `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_load(
    block: *mut c_void,
    buf: *const u8,
    len: usize,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::load`'s.
    unsafe { block::load::<Ext78>(block, buf, len) }
}

/// The CRC-32 digest of the belief (the `digest=` of the trace lines).
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_belief_digest(block: *mut c_void, out: *mut u32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Ext78, _>(block, out, |b| Ok(b.digest())) }
}

/// Steps since the mission started (restored by load).
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_steps(block: *mut c_void, out: *mut u32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Ext78, _>(block, out, |b| Ok(b.steps())) }
}

/// The scenario's discount factor γ.
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_discount(block: *mut c_void, out: *mut f32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Ext78, _>(block, out, |b| Ok(b.discount())) }
}

/// Starts a simulated world in the block: the true state drawn from the world seed `seed`.
///
/// # Safety
/// As `shm_ext78_decide` for `block`.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_world_start(block: *mut c_void, seed: u64) -> ShmStatus {
    // SAFETY: the caller's contract is `block::world_start`'s.
    unsafe { block::world_start::<Ext78>(block, seed) }
}

/// Executes `action` in the simulated world: the observation (`*out_obs_len` floats written to
/// `out_obs`, 0 for an action that does not sense), the reward, and whether the new true state
/// is terminal.
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `out_obs` is valid for writing `obs_cap` floats (or null
/// with `obs_cap` 0); the other outputs are null or valid for one write each.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_world_step(
    block: *mut c_void,
    action: u8,
    out_obs: *mut f32,
    obs_cap: usize,
    out_obs_len: *mut usize,
    out_reward: *mut f32,
    out_terminal: *mut u8,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::world_step`'s.
    unsafe {
        block::world_step::<Ext78>(
            block,
            action,
            out_obs,
            obs_cap,
            out_obs_len,
            out_reward,
            out_terminal,
        )
    }
}

/// Whether the simulated world's true state is terminal.
///
/// # Safety
/// As `shm_ext78_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_ext78_world_terminal(block: *mut c_void, out: *mut u8) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Ext78, _>(block, out, |b| b.world_terminal()) }
}

// ---------------------------------------------------------------------------------------------
// vent: hydrothermal vent prospecting, the worked example (fw-example's vent)
// ---------------------------------------------------------------------------------------------

/// Bytes of a vent block.
#[no_mangle]
pub extern "C" fn shm_vent_block_size() -> usize {
    block::block_size::<Vent>()
}

/// Alignment of a vent block, in bytes.
#[no_mangle]
pub extern "C" fn shm_vent_block_align() -> usize {
    block::block_align::<Vent>()
}

/// Components of a vent observation vector (`float`).
#[no_mangle]
pub extern "C" fn shm_vent_observation_len() -> usize {
    block::observation_len::<Vent>()
}

/// Bytes that hold the largest vent checkpoint.
#[no_mangle]
pub extern "C" fn shm_vent_checkpoint_capacity() -> usize {
    <Vent as Configuration>::CHECKPOINT_BYTES
}

/// The firmware configuration's episode length limit.
#[no_mangle]
pub extern "C" fn shm_vent_max_steps() -> u32 {
    u32::from(<Vent as Configuration>::MISSION.max_steps)
}

/// The firmware configuration's run seed (episode `i` uses `shm_episode_seeds(seed, i, ..)`).
#[no_mangle]
pub extern "C" fn shm_vent_run_seed() -> u64 {
    <Vent as Configuration>::SEED
}

/// Builds the vent scenario and agent in `block` (`len` bytes) and starts the mission from the
/// agent seed `seed`. On failure the block is marked so that every other call returns
/// `SHM_STATUS_INIT_FAILED` (or `SHM_STATUS_SHORT_BUFFER` was returned and, if `len` ≥ 8, the
/// block marked the same way).
///
/// # Safety
/// `block` is null or valid for reading and writing `len` bytes, used by no other call at the
/// same time.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_init(block: *mut c_void, len: usize, seed: u64) -> ShmStatus {
    // SAFETY: the caller's contract is `block::init`'s.
    unsafe { block::init::<Vent>(block, len, seed) }
}

/// Plans from the current belief with the configuration's budget; the action goes to
/// `*out_action`. `SHM_STATUS_OUT_OF_ORDER` if the last decision was not observed yet.
///
/// # Safety
/// `block` is null or a block of at least `shm_vent_block_size()` bytes whose first 8 bytes are
/// initialised (a block passed to init, or cleared memory); `out_action` is null or valid for
/// one write.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_decide(block: *mut c_void, out_action: *mut u8) -> ShmStatus {
    // SAFETY: the caller's contract is `block::decide`'s.
    unsafe { block::decide::<Vent>(block, out_action) }
}

/// The last decision's action, Q value, search counters and fallback reason.
///
/// # Safety
/// As `shm_vent_decide` for `block`; `out` is null or valid for writing one `shm_decision`.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_last_decision(
    block: *mut c_void,
    out: *mut ShmDecision,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::last_decision`'s.
    unsafe { block::last_decision::<Vent>(block, out) }
}

/// Folds the observation of the executed `action` into the belief: `obs_len` floats at `obs`
/// (`shm_vent_observation_len()` of them for a sensing action; 0, `obs` may be null, for an
/// action that does not sense). `*out_deprived` (if not null) becomes 1 if every particle
/// found the observation impossible (the update was a prediction only).
///
/// # Safety
/// As `shm_vent_decide` for `block`; `obs` is null or valid for reading `obs_len` floats;
/// `out_deprived` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_observe(
    block: *mut c_void,
    action: u8,
    obs: *const f32,
    obs_len: usize,
    out_deprived: *mut u8,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::observe`'s.
    unsafe { block::observe::<Vent>(block, action, obs, obs_len, out_deprived) }
}

/// Writes a checkpoint to `buf[0..cap]` (at most `shm_vent_checkpoint_capacity()` bytes);
/// its length goes to `*written` (0 on refusal).
///
/// # Safety
/// As `shm_vent_decide` for `block`; `buf` is null or valid for writing `cap` bytes;
/// `written` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_save(
    block: *mut c_void,
    buf: *mut u8,
    cap: usize,
    written: *mut usize,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::save`'s.
    unsafe { block::save::<Vent>(block, buf, cap, written) }
}

/// Resumes from the checkpoint in `buf[0..len]` (validated completely first: frame, CRC,
/// tag, weights, states; on refusal the block is unchanged).
///
/// # Safety
/// As `shm_vent_decide` for `block`; `buf` is null or valid for reading `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_load(
    block: *mut c_void,
    buf: *const u8,
    len: usize,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::load`'s.
    unsafe { block::load::<Vent>(block, buf, len) }
}

/// The CRC-32 digest of the belief (the `digest=` of the trace lines).
///
/// # Safety
/// As `shm_vent_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_belief_digest(block: *mut c_void, out: *mut u32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Vent, _>(block, out, |b| Ok(b.digest())) }
}

/// Steps since the mission started (restored by load).
///
/// # Safety
/// As `shm_vent_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_steps(block: *mut c_void, out: *mut u32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Vent, _>(block, out, |b| Ok(b.steps())) }
}

/// The scenario's discount factor γ.
///
/// # Safety
/// As `shm_vent_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_discount(block: *mut c_void, out: *mut f32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Vent, _>(block, out, |b| Ok(b.discount())) }
}

/// Starts a simulated world in the block: the true state drawn from the world seed `seed`.
///
/// # Safety
/// As `shm_vent_decide` for `block`.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_world_start(block: *mut c_void, seed: u64) -> ShmStatus {
    // SAFETY: the caller's contract is `block::world_start`'s.
    unsafe { block::world_start::<Vent>(block, seed) }
}

/// Executes `action` in the simulated world: the observation (`*out_obs_len` floats written to
/// `out_obs`, 0 for an action that does not sense), the reward, and whether the new true state
/// is terminal.
///
/// # Safety
/// As `shm_vent_decide` for `block`; `out_obs` is valid for writing `obs_cap` floats (or null
/// with `obs_cap` 0); the other outputs are null or valid for one write each.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_world_step(
    block: *mut c_void,
    action: u8,
    out_obs: *mut f32,
    obs_cap: usize,
    out_obs_len: *mut usize,
    out_reward: *mut f32,
    out_terminal: *mut u8,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::world_step`'s.
    unsafe {
        block::world_step::<Vent>(
            block,
            action,
            out_obs,
            obs_cap,
            out_obs_len,
            out_reward,
            out_terminal,
        )
    }
}

/// Whether the simulated world's true state is terminal.
///
/// # Safety
/// As `shm_vent_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_vent_world_terminal(block: *mut c_void, out: *mut u8) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Vent, _>(block, out, |b| b.world_terminal()) }
}
// ---------------------------------------------------------------------------------------------
// cuprite: geologic exploration with a trained model blob (fw-example's cuprite)
// ---------------------------------------------------------------------------------------------

/// Bytes of a cuprite block.
#[no_mangle]
pub extern "C" fn shm_cuprite_block_size() -> usize {
    block::block_size::<Cuprite>()
}

/// Alignment of a cuprite block, in bytes.
#[no_mangle]
pub extern "C" fn shm_cuprite_block_align() -> usize {
    block::block_align::<Cuprite>()
}

/// Components of a cuprite observation vector (`float`).
#[no_mangle]
pub extern "C" fn shm_cuprite_observation_len() -> usize {
    block::observation_len::<Cuprite>()
}

/// Bytes that hold the largest cuprite checkpoint.
#[no_mangle]
pub extern "C" fn shm_cuprite_checkpoint_capacity() -> usize {
    <Cuprite as Configuration>::CHECKPOINT_BYTES
}

/// The firmware configuration's episode length limit.
#[no_mangle]
pub extern "C" fn shm_cuprite_max_steps() -> u32 {
    u32::from(<Cuprite as Configuration>::MISSION.max_steps)
}

/// The firmware configuration's run seed (episode `i` uses `shm_episode_seeds(seed, i, ..)`).
#[no_mangle]
pub extern "C" fn shm_cuprite_run_seed() -> u64 {
    <Cuprite as Configuration>::SEED
}

/// Builds the cuprite scenario from the model blob `blob[0..blob_len]` (the frame `shm-sim
/// train` writes, `data/cuprite/model.bin`: validated completely, frame, CRC-32, every class
/// model, noise scale, confusion tables; copied into the block, so the blob may be freed
/// afterwards) with the firmware's rock layout, then the agent, and starts the mission from
/// the agent seed `seed`. A refused blob is `SHM_STATUS_SCENARIO_REFUSED` and marks the block
/// as a failed init.
///
/// # Safety
/// `block` is null or valid for reading and writing `len` bytes, used by no other call at the
/// same time; `blob` is null or valid for reading `blob_len` bytes.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_init(
    block: *mut c_void,
    len: usize,
    seed: u64,
    blob: *const u8,
    blob_len: usize,
) -> ShmStatus {
    if blob.is_null() {
        return ShmStatus::NullPointer;
    }
    if let Err(e) = block::disjoint::<Cuprite>(block, blob.cast(), blob_len) {
        return e;
    }
    // SAFETY: non-null, `blob_len` readable bytes (caller), outside the block (checked), so
    // the block's initialisation does not touch them.
    let bytes = unsafe { core::slice::from_raw_parts(blob, blob_len.min(isize::MAX as usize)) };
    let layout = shm_missions::configs::cuprite::LAYOUT_SEED;
    // SAFETY: the caller's contract is `block::init_with`'s; `build` reads only `bytes`.
    unsafe {
        block::init_with::<Cuprite>(block, len, seed, |p| {
            p.init_from_blob(bytes, layout)
                .map_err(|_| ShmStatus::ScenarioRefused)
        })
    }
}

/// Plans from the current belief with the configuration's budget; the action goes to
/// `*out_action`. `SHM_STATUS_OUT_OF_ORDER` if the last decision was not observed yet.
///
/// # Safety
/// `block` is null or a block of at least `shm_cuprite_block_size()` bytes whose first 8 bytes are
/// initialised (a block passed to init, or cleared memory); `out_action` is null or valid for
/// one write.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_decide(block: *mut c_void, out_action: *mut u8) -> ShmStatus {
    // SAFETY: the caller's contract is `block::decide`'s.
    unsafe { block::decide::<Cuprite>(block, out_action) }
}

/// The last decision's action, Q value, search counters and fallback reason.
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `out` is null or valid for writing one `shm_decision`.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_last_decision(
    block: *mut c_void,
    out: *mut ShmDecision,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::last_decision`'s.
    unsafe { block::last_decision::<Cuprite>(block, out) }
}

/// Folds the observation of the executed `action` into the belief: `obs_len` floats at `obs`
/// (`shm_cuprite_observation_len()` of them for a sensing action; 0, `obs` may be null, for an
/// action that does not sense). `*out_deprived` (if not null) becomes 1 if every particle
/// found the observation impossible (the update was a prediction only).
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `obs` is null or valid for reading `obs_len` floats;
/// `out_deprived` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_observe(
    block: *mut c_void,
    action: u8,
    obs: *const f32,
    obs_len: usize,
    out_deprived: *mut u8,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::observe`'s.
    unsafe { block::observe::<Cuprite>(block, action, obs, obs_len, out_deprived) }
}

/// Writes a checkpoint to `buf[0..cap]` (at most `shm_cuprite_checkpoint_capacity()` bytes);
/// its length goes to `*written` (0 on refusal).
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `buf` is null or valid for writing `cap` bytes;
/// `written` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_save(
    block: *mut c_void,
    buf: *mut u8,
    cap: usize,
    written: *mut usize,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::save`'s.
    unsafe { block::save::<Cuprite>(block, buf, cap, written) }
}

/// Resumes from the checkpoint in `buf[0..len]` (validated completely first: frame, CRC,
/// tag, weights, states; on refusal the block is unchanged).
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `buf` is null or valid for reading `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_load(
    block: *mut c_void,
    buf: *const u8,
    len: usize,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::load`'s.
    unsafe { block::load::<Cuprite>(block, buf, len) }
}

/// The CRC-32 digest of the belief (the `digest=` of the trace lines).
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_belief_digest(block: *mut c_void, out: *mut u32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Cuprite, _>(block, out, |b| Ok(b.digest())) }
}

/// Steps since the mission started (restored by load).
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_steps(block: *mut c_void, out: *mut u32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Cuprite, _>(block, out, |b| Ok(b.steps())) }
}

/// The scenario's discount factor γ.
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_discount(block: *mut c_void, out: *mut f32) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Cuprite, _>(block, out, |b| Ok(b.discount())) }
}

/// Starts a simulated world in the block: the true state drawn from the world seed `seed`.
///
/// # Safety
/// As `shm_cuprite_decide` for `block`.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_world_start(block: *mut c_void, seed: u64) -> ShmStatus {
    // SAFETY: the caller's contract is `block::world_start`'s.
    unsafe { block::world_start::<Cuprite>(block, seed) }
}

/// Executes `action` in the simulated world: the observation (`*out_obs_len` floats written to
/// `out_obs`, 0 for an action that does not sense), the reward, and whether the new true state
/// is terminal.
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `out_obs` is valid for writing `obs_cap` floats (or null
/// with `obs_cap` 0); the other outputs are null or valid for one write each.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_world_step(
    block: *mut c_void,
    action: u8,
    out_obs: *mut f32,
    obs_cap: usize,
    out_obs_len: *mut usize,
    out_reward: *mut f32,
    out_terminal: *mut u8,
) -> ShmStatus {
    // SAFETY: the caller's contract is `block::world_step`'s.
    unsafe {
        block::world_step::<Cuprite>(
            block,
            action,
            out_obs,
            obs_cap,
            out_obs_len,
            out_reward,
            out_terminal,
        )
    }
}

/// Whether the simulated world's true state is terminal.
///
/// # Safety
/// As `shm_cuprite_decide` for `block`; `out` is null or valid for one write.
#[no_mangle]
pub unsafe extern "C" fn shm_cuprite_world_terminal(block: *mut c_void, out: *mut u8) -> ShmStatus {
    // SAFETY: the caller's contract is `block::query`'s.
    unsafe { block::query::<Cuprite, _>(block, out, |b| b.world_terminal()) }
}
