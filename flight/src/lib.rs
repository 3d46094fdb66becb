//! # shm-flight: the mission runtime that makes an shm-core agent survivable
//!
//! A flight team brings a problem (a [`shm_core::problem::Problem`] and an agent type of the
//! core) and a board; this crate brings the runtime between them, board-agnostic, `no_std`,
//! without `alloc` and without `unsafe`:
//!
//! * [`runtime`]: the mission loop. Each step the agent decides under a per-step deadline, the
//!   [`platform::Platform`] executes and observes, the agent folds the observation in, and the
//!   agent (with the platform's world, if it keeps one) is checkpointed into the slot that does
//!   not hold the last checkpoint; the step is reported, then committed. An integrity check that
//!   fails restores the last checkpoint and repeats the step; a reset resumes the mission from
//!   the last committed step ([`runtime::resume_episode`]), at most
//!   [`recovery::MAX_RESUMES`] times from one record.
//! * [`platform`]: the traits a board implements: execute an action, kick a watchdog, report
//!   its reset cause. The log sink is the `on_event` callback of every runtime function.
//! * [`storage`]: the two checkpoint slots' storage, with its write granule; [`storage::RamSlots`]
//!   for memory-mapped storage (RAM kept across a reset, FRAM, MRAM).
//! * [`sim_storage`]: a simulated NOR flash or FRAM slot device that loses power after any byte
//!   it programs, for testing a mission against power loss.
//! * [`mod@boot`]: what a board does with its storage at start, from its reset cause.
//! * [`recovery`] and [`record`]: the slots' layout, the record that commits a frame, finding
//!   the later valid slot after a reset.
//! * [`agent`]: what the runtime needs of an agent, implemented for the core's SHM agents
//!   with either belief.
//! * [`digest`]: the belief digest the runtime reports per step, equal on every target.
//!
//! The project's simulated world (the true state drawn from the prior and stepped by the
//! scenario's own model), used by its tests, studies and QEMU demos, is one platform among
//! others and lives outside this crate (`shm_missions::world`).
#![cfg_attr(docsrs, feature(doc_cfg))]
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod agent;
pub mod boot;
pub mod digest;
pub mod platform;
pub mod record;
pub mod recovery;
pub mod runtime;
pub mod sim_storage;
pub mod storage;

#[cfg(test)]
#[allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]
#[path = "power_loss_tests.rs"]
mod power_loss_tests;

pub use agent::{MissionAgent, Region};
pub use boot::{boot, Boot, Retention};
pub use platform::{Executed, NoWatchdog, Platform, PlatformError, ResetCause, Watchdog};
pub use recovery::{find, Found, Recovery};
pub use runtime::{
    resume_episode, run_episode, EpisodeSummary, Event, Mission, MissionError, ResumeError,
    StepRecord, Vehicle,
};
pub use storage::{RamSlots, SlotStorage, StorageError};
