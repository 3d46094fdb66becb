//! Every integration test of host-sim in one test binary: each file of this folder is a
//! module here (its own `#[path]`, so the files stay where they are), beside the helpers in
//! `support/`. One binary instead of one per file: each links its crates again under the
//! release profile's LTO, and the long replays of the reproduction files share the two
//! test threads instead of each binary ending on one. Run one file's tests with a filter on
//! its module: `cargo test --release -p host-sim --test integration reproduce_anytime::`.

mod support;

#[path = "cli_refusals.rs"]
mod cli_refusals;
#[path = "cuprite_sweep.rs"]
mod cuprite_sweep;
#[path = "frontier_shards.rs"]
mod frontier_shards;
#[path = "reproduce.rs"]
mod reproduce;
#[path = "reproduce_anytime.rs"]
mod reproduce_anytime;
#[path = "reproduce_hypotheses.rs"]
mod reproduce_hypotheses;
#[path = "reproduce_side_studies.rs"]
mod reproduce_side_studies;
#[path = "threads.rs"]
mod threads;
