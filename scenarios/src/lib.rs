//! # shm-scenarios: the benchmark scenarios of the SHM-POMDP project
//!
//! Kept apart from the library (`shm-core`), so that the core holds only what a user's own
//! problem needs; each scenario here implements [`shm_core::Problem`] the way a user's would.
//! `no_std`, no `alloc`, `forbid(unsafe_code)`, like the core.
//!
//! * [`rocksample`]: standard RockSample (Smith & Simmons 2004), to check the search against
//!   published numbers; its discrete check outcome is the inferred property.
//! * [`cuprite`]: Cuprite geologic exploration with a trained hyperspectral observation model.
//! * [`ext_rocksample`]: the paper's extended RockSample with 5–50-dimensional multi-modal
//!   observations and the inferred property ỹ ∈ {good, bad, uncertain}.
//! * [`ext_fixed`]: extended RockSample's fixed-point likelihood path, for targets without an FPU.
//! * [`grid`]: the grid geometry the RockSample variants share.
//! * [`vent`]: hydrothermal vent prospecting, the worked example of a user's own problem.
//!
//! Features: `defmt` derives `defmt::Format` on the error enums; `rollout-table` (default)
//! gives each [`rocksample::RockSample`] a 64 KB table that makes its rollout's policy step one
//! load (layouts of up to [`rocksample::FIRST_OPEN_ROCKS`] rocks; the same decisions, bit for
//! bit). A firmware turns default features off and keeps the instance at 7.6 KB, as this
//! project's does.

#![cfg_attr(docsrs, feature(doc_cfg))]
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod cuprite;
pub mod ext_fixed;
pub mod ext_rocksample;
pub mod grid;
pub mod rocksample;
pub mod vent;
