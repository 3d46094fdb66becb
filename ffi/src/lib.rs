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
//!   and observe alternate; after a refused observation the caller may observe again or decide,
//!   and `last_observation_error(block, &why)` says what was wrong with it.
//! * `save(block, buf, cap, &written)` writes a checkpoint (the configuration's header and a
//!   CRC-protected frame, [`identity`]), `load(block, buf, len)` validates one completely
//!   (another configuration's first) and resumes from it.
//! * `mission_run(block, episode, seed, &platform, &storage, on_event, ctx, &summary)` drives
//!   the agent with the flight runtime instead: the caller's platform callbacks execute, the
//!   caller's storage holds the two checkpoint slots, and `mission_boot` / `mission_resume` go
//!   on after a reset ([`mission`]).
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
pub mod export;
pub mod identity;
pub mod mission;
pub mod mission_types;
pub mod status;

pub use mission_types::{
    ShmEvent, ShmEventKind, ShmExecuted, ShmFound, ShmObservationError, ShmPlatform, ShmResetCause,
    ShmStorage, ShmSummary,
};
pub use shm_missions::config::Configuration;
pub use status::{ShmDecision, ShmFallback, ShmHypotheses, ShmStatus};

/// The ext78 configuration (`shm_missions::configs::ext78`).
#[cfg(feature = "benchmark-agents")]
pub type Ext78 = shm_missions::configs::ext78::Config;
/// The cuprite configuration (`shm_missions::configs::cuprite`), its model blob from the caller.
#[cfg(feature = "benchmark-agents")]
pub type Cuprite = shm_missions::configs::cuprite::Config;

/// The (world, agent) seeds of episode `index` of a run seeded with `seed`: the streams the
/// firmware's episodes use (`shm_core::rng::trial_seeds`). What `shm_episode_seeds` returns.
///
/// # Safety
/// `out_world` and `out_agent` are null or valid for writing one `u64` each.
pub unsafe fn episode_seeds(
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

// The functions every C library of agents has once (`shm_status_message`, `shm_episode_seeds`).
#[cfg(feature = "benchmark-agents")]
export_common!();

// ---------------------------------------------------------------------------------------------
// The benchmark agents (feature `benchmark-agents`, default): each one `export_agent!` line
// (src/export.rs), as a user's crate has it (the vent example's crate, ffi/vent, is one). They
// keep the simulated world (`world`): the C test programs stand in for a rover with it.
// ---------------------------------------------------------------------------------------------

// ext78: extended RockSample 7x7, 8 rocks, D = 10.
#[cfg(feature = "benchmark-agents")]
export_agent!(ext78, Ext78, world);
// cuprite: geologic exploration with a trained model blob (the frame `shm-sim train` writes,
// `data/cuprite/model.bin`: validated completely, frame, CRC-32, every class model, noise scale,
// confusion tables) and the firmware's rock layout.
#[cfg(feature = "benchmark-agents")]
export_agent!(
    cuprite,
    Cuprite,
    blob = |p: &mut <Cuprite as Configuration>::Scenario, bytes: &[u8]| {
        p.init_from_blob(bytes, shm_missions::configs::cuprite::LAYOUT_SEED)
            .map_err(|_| ShmStatus::ScenarioRefused)
    },
    world
);
