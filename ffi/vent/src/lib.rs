//! # shm-ffi-vent: the vent worked example behind the C interface, from a crate of its own
//!
//! What a team with its own problem writes to reach C: a `staticlib` crate that depends on
//! `shm-ffi` without its benchmark agents and exports its configuration with one
//! [`shm_ffi::export_agent!`] line (and, once per library, [`shm_ffi::export_common!`]: the
//! status messages and the episode seeds). The configuration here is the project's worked example
//! (`shm_missions::configs::vent`, the hydrothermal vent problem of `shm_scenarios::vent`); a
//! user's own is any type implementing `shm_missions::config::Configuration`.
//!
//! The C functions are `shm_vent_*` and the common `shm_status_message` and
//! `shm_episode_seeds`, declared in `include/shm_ffi_vent.h` (cbindgen with macro expansion,
//! `cbindgen.toml`). With the `sim-world` feature the simulated world is exported too
//! (`shm_vent_world_*`), for the test programs; the flight build has no world symbol.
//!
//! The C program is `ffi/tests/c/host.c` built with `-DSHM_VENT_ONLY`: on the host by
//! `tests/c_host.rs`, on the Cortex-M4F and RV32 under QEMU by `ffi/tests/c/m4f/run.sh` and
//! `ffi/tests/c/rv32/run.sh`, each equal to `fw-example/golden/vent.txt`.
#![no_std]
#![forbid(unsafe_code)]

// The expansion's unsafe code (exported symbols, the caller's pointers) is shm-ffi's, each block
// with its safety argument there; the lint sees none here, and this crate has none of its own.
shm_ffi::export_common!();
#[cfg(feature = "sim-world")]
shm_ffi::export_agent!(vent, shm_missions::configs::vent::Config, world);
#[cfg(not(feature = "sim-world"))]
shm_ffi::export_agent!(vent, shm_missions::configs::vent::Config);
