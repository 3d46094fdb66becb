//! The host C program (`tests/c/host.c`) against the Rust host run, for this package's agents
//! (ext78 and cuprite; vent is the vent crate's, `vent/tests/c_host.rs`): linked with this
//! package's static library (`libshm_ffi-<hash>.a`, built by cargo next to the test binary),
//! 20 firmware episodes per agent and the checkpoint-and-restart check, line by line
//! (`support/c_program.rs`). The host traces carry no instruction counts, so the lines must be
//! equal in full. The 20-episode comparison is `cargo test --release -p shm-ffi --test c_host`.
//!
//! The same program, from C, also shows what a caller is told about refused calls: each kind
//! of bad observation with the detail `shm_<agent>_last_observation_error` gives
//! (`host refusals`), and a checkpoint and mission slots of another configuration
//! (`host other-configuration`).
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic
use std::path::{Path, PathBuf};

use shm_ffi::ShmStatus;

#[path = "support/c_program.rs"]
mod c_program;

/// The C program, built once for the tests of this file (they run in parallel).
fn program() -> PathBuf {
    static PROGRAM: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PROGRAM
        .get_or_init(|| {
            let ffi = Path::new(env!("CARGO_MANIFEST_DIR"));
            c_program::build_c_program(
                ffi,
                "host.c",
                "shm_ffi",
                "shm_cuprite_world_start",
                &ffi.join("include"),
                &[],
                "shm-ffi-host-c",
            )
        })
        .clone()
}

fn blob() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/cuprite/model.bin")
}

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler and a native program")]
fn c_program_prints_the_rust_host_trace_for_ext78_and_cuprite() {
    let program = program();
    let _ = c_program::compare(&program, "ext78", &blob());
    let _ = c_program::compare(&program, "cuprite", &blob());
}

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler and a native program")]
fn c_sees_why_each_observation_was_refused() {
    let program = program();
    for agent in ["ext78", "cuprite"] {
        let got = c_program::run(&program, &["refusals", agent, blob().to_str().unwrap()]);
        assert_eq!(got, c_program::expected_refusals(agent), "{agent}");
    }
}

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler and a native program")]
fn c_sees_a_checkpoint_and_mission_slots_of_another_configuration_refused_as_such() {
    let program = program();
    let other = ShmStatus::CheckpointOtherConfiguration as i32;
    assert_eq!(other, 33);
    let ok = ShmStatus::Ok as i32;
    for (saver, loader) in [("ext78", "cuprite"), ("cuprite", "ext78")] {
        let got = c_program::run(
            &program,
            &[
                "other-configuration",
                saver,
                loader,
                blob().to_str().unwrap(),
            ],
        );
        let want = [
            format!("OTHER cfg={loader} from={saver} call=load status={other} unchanged=1"),
            format!("OTHER cfg={saver} from={saver} call=load status={ok}"),
            format!("OTHER cfg={loader} from={saver} call=mission_boot status={other}"),
            format!("OTHER cfg={loader} from={saver} call=mission_resume status={other}"),
            format!("OTHER cfg={saver} from={saver} call=mission_boot status={ok} t=2"),
        ];
        assert_eq!(got, want, "{saver}'s given to {loader}");
    }
}
