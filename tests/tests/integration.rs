//! Every host-side integration test of shm-tests in one test binary: each file of this
//! folder is a module here (a crate root finds `mod x;` in its own folder, so the files and
//! what they include stay where they are). One binary instead of one per file: each test
//! binary links the crates again under the release profile's LTO, about 20 CPU seconds
//! apiece, which the CI paid 24 times. Run one file's tests with a filter on its module:
//! `cargo test --release -p shm-tests --test integration markdown::`.
//!
//! `cross_target.rs` and `realtime.rs` stay binaries of their own: CI runs them alone, under
//! QEMU (`.ci/firmware`).

mod action_prior;
mod agent_boundary;
mod anytime_figures;
mod belief_props;
mod checkpoint_corruption;
mod checkpoint_restart;
mod cuprite_model;
mod ext_rocksample_episode;
mod factored_agent;
mod golden_trace;
mod hierarchical_agent;
mod hostile_budgets;
mod hostile_model_values;
mod hostile_models;
mod hostile_observations;
mod hypotheses_figures;
mod markdown;
mod mutation_figures;
mod planner_rocksample;
mod power_loss_figures;
mod qemu_runner;
mod realtime_figures;
mod tree_reuse;
mod vent_hypotheses;
