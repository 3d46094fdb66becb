//! # shm-missions: the project's missions, the simulated world they fly in, and their trace
//!
//! The benchmark configurations as data beside the scenarios: each is a type implementing
//! [`config::Configuration`] whose constants are the mission (scenario, agent type, capacities,
//! search parameters, budget, particles, seeds, checkpoint size). Everything that runs a
//! configuration is generic over that trait, so the firmware binaries, the host test, the
//! memory-budget tool and the C interface run the same code on every target:
//!
//! * [`config`]: the [`config::Configuration`] trait, and the generic code that runs any
//!   configuration against the simulated world with the flight runtime (episodes, resume,
//!   the checkpoint-and-restart check, sizes).
//! * [`configs`]: the project's configurations (`ext78`, `ext1515`, `rs78`, the fixed-point
//!   variants, `cuprite`, `vent`).
//! * [`world`]: the simulated world, one `shm_flight::Platform` among others: it draws the true
//!   state, steps it with the scenario's own model and keeps the executor's interlock.
//! * [`trace`] and [`mod@line`]: the text trace every target prints, formatted without
//!   `core::fmt` (no panic paths, no flash for it).
//!
//! `no_std`, no `alloc`, `forbid(unsafe_code)`; nothing here knows a board.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod config;
pub mod configs;
pub mod line;
pub mod trace;
pub mod world;
