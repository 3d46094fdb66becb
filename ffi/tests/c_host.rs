//! The host C program (`tests/c/host.c`) against the Rust host run, for this package's agents
//! (ext78 and cuprite; vent is the vent crate's, `vent/tests/c_host.rs`): linked with this
//! package's static library (`libshm_ffi-<hash>.a`, built by cargo next to the test binary),
//! 20 firmware episodes per agent and the checkpoint-and-restart check, line by line
//! (`support/c_program.rs`). The host traces carry no instruction counts, so the lines must be
//! equal in full. The 20-episode comparison is `cargo test --release -p shm-ffi --test c_host`.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic
use std::path::Path;

#[path = "support/c_program.rs"]
mod c_program;

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler and a native program")]
fn c_program_prints_the_rust_host_trace_for_ext78_and_cuprite() {
    let ffi = Path::new(env!("CARGO_MANIFEST_DIR"));
    let program = c_program::build_c_program(
        ffi,
        "host.c",
        "shm_ffi",
        "shm_cuprite_world_start",
        &ffi.join("include"),
        &[],
        "shm-ffi-host-c",
    );
    let blob = ffi.join("../data/cuprite/model.bin");
    let _ = c_program::compare(&program, "ext78", &blob);
    let _ = c_program::compare(&program, "cuprite", &blob);
}
