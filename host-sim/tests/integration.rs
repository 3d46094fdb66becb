//! Every integration test of host-sim in one test binary: each file of this folder is a
//! module here (the crate root finds `mod x;` in its own folder), beside the helpers in
//! `support/`. One binary instead of one per file: each links its crates again under the
//! release profile's LTO, and the long replays of the reproduction files share the two
//! test threads instead of each binary ending on one. Run one file's tests with a filter on
//! its module: `cargo test --release -p host-sim --test integration reproduce_anytime::`.

mod support;

mod cli_refusals;
mod cuprite_sweep;
mod frontier_shards;
mod reproduce;
mod reproduce_anytime;
mod reproduce_hypotheses;
mod reproduce_side_studies;
mod threads;
