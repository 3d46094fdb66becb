//! # shm-core: the flight core of the Science Hypothesis Map POMDP planner
//!
//! Everything here runs without an operating system and without a heap: `#![no_std]`, no `alloc`,
//! `#![forbid(unsafe_code)]`. Storage is owned by the caller and lent to the planner, capacities
//! are const generics checked at compile time, randomness and budgets are arguments, and every
//! fallible operation returns a small `Copy` error enum instead of panicking.
//!
//! ## Layout
//! - [`math`]: dot products, small Cholesky, log-sum-exp, entropies (`f32` + `libm`).
//! - [`model`]: the low-rank Gaussian, PCA, per-class mixtures and the SHM hierarchy H → Y → O.
//! - [`belief`]: a fixed-size particle belief with systematic resampling and deprivation recovery.
//! - [`problem`]: the trait every scenario implements.
//! - [`agent`]: the agent a mission embeds (belief, tree, generator, configuration, budget):
//!   `decide`, `observe`, checkpoint `save` and `load`.
//! - [`planner`]: the SHM planner (Algorithm 1 of the paper) and the POMCPOW baseline, sharing one
//!   arena, one budget and one action-selection rule.
//! - [`scenario`]: standard RockSample, extended multi-modal RockSample, Cuprite exploration.
//! - [`codec`]: framed postcard blobs (magic, version, length, CRC-32) for models and checkpoints.
//!
//! ## Guarantees
//! - No function in this crate panics on any input that its types admit; inputs from outside
//!   (observations, blobs, configurations) are validated at the boundary.
//! - The work of one planning step is bounded by its [`planner::Budget`].
//! - The same seed gives the same decisions on every target.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod agent;
pub mod belief;
pub mod checkpoint;
pub mod codec;
pub mod math;
pub mod model;
pub mod planner;
pub mod problem;
pub mod rng;
pub mod scenario;

pub use agent::{Agent, AgentError, Decision, Fallback, PomcpowAgent, ShmAgent};
pub use belief::{ParticleBelief, UpdateEvent};
pub use planner::arena::Tree;
pub use planner::search::Branching;
pub use planner::{Budget, NoTicks, SearchConfig, Ticks};
pub use problem::{Action, ObservationError, Problem};
