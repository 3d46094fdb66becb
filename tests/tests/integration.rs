//! Every host-side integration test of shm-tests in one test binary: each file of this
//! folder is a module here (its own `#[path]`, so the files and what they include stay where
//! they are). One binary instead of one per file: each test binary links the crates again
//! under the release profile's LTO, about 20 CPU seconds apiece, which the CI paid
//! 24 times. Run one file's tests with a filter on its module:
//! `cargo test --release -p shm-tests --test integration markdown::`.
//!
//! `cross_target.rs` and `realtime.rs` stay binaries of their own: CI runs them alone, under
//! QEMU (`.ci/firmware`).

#[path = "action_prior.rs"]
mod action_prior;
#[path = "agent_boundary.rs"]
mod agent_boundary;
#[path = "anytime_figures.rs"]
mod anytime_figures;
#[path = "belief_props.rs"]
mod belief_props;
#[path = "checkpoint_corruption.rs"]
mod checkpoint_corruption;
#[path = "checkpoint_restart.rs"]
mod checkpoint_restart;
#[path = "cuprite_model.rs"]
mod cuprite_model;
#[path = "ext_rocksample_episode.rs"]
mod ext_rocksample_episode;
#[path = "factored_agent.rs"]
mod factored_agent;
#[path = "golden_trace.rs"]
mod golden_trace;
#[path = "hierarchical_agent.rs"]
mod hierarchical_agent;
#[path = "hostile_budgets.rs"]
mod hostile_budgets;
#[path = "hostile_model_values.rs"]
mod hostile_model_values;
#[path = "hostile_models.rs"]
mod hostile_models;
#[path = "hostile_observations.rs"]
mod hostile_observations;
#[path = "hypotheses_figures.rs"]
mod hypotheses_figures;
#[path = "markdown.rs"]
mod markdown;
#[path = "mutation_figures.rs"]
mod mutation_figures;
#[path = "planner_rocksample.rs"]
mod planner_rocksample;
#[path = "power_loss_figures.rs"]
mod power_loss_figures;
#[path = "qemu_runner.rs"]
mod qemu_runner;
#[path = "realtime_figures.rs"]
mod realtime_figures;
#[path = "tree_reuse.rs"]
mod tree_reuse;
#[path = "vent_hypotheses.rs"]
mod vent_hypotheses;
