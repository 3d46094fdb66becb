//! The vent crate's C program against the golden trace: `ffi/tests/c/host.c` built with
//! `-DSHM_VENT_ONLY` against this crate's header and static library alone
//! (`libshm_ffi_vent-<hash>.a`), 20 episodes and the checkpoint-and-restart check, line by line
//! equal to the Rust host run (`ffi/tests/support/c_program.rs`), and, in a release build, to
//! the committed `fw-example/golden/vent.txt`; and the same program's `refusals` mode: each
//! kind of bad observation with the detail `shm_vent_last_observation_error` gives, from C.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic
use std::path::Path;

#[path = "../../tests/support/c_program.rs"]
mod c_program;

#[test]
fn vent_crate_c_program_prints_the_golden_trace() {
    let krate = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ffi = krate.parent().expect("ffi/");
    let program = c_program::build_c_program(
        ffi,
        "host.c",
        "shm_ffi_vent",
        "shm_vent_world_start",
        &krate.join("include"),
        &["-DSHM_VENT_ONLY"],
        "shm-ffi-vent-host-c",
    );
    let lines = c_program::compare(&program, "vent", Path::new("unused"));
    if c_program::EPISODES == 20 {
        let golden = std::fs::read_to_string(ffi.join("../fw-example/golden/vent.txt"))
            .expect("fw-example/golden/vent.txt");
        let golden: Vec<&str> = golden.lines().collect();
        assert_eq!(
            lines, golden,
            "the vent crate's C program differs from the golden trace"
        );
    }
}

#[test]
fn vent_crate_c_program_sees_why_each_observation_was_refused() {
    let krate = Path::new(env!("CARGO_MANIFEST_DIR"));
    let program = c_program::build_c_program(
        krate.parent().expect("ffi/"),
        "host.c",
        "shm_ffi_vent",
        "shm_vent_world_start",
        &krate.join("include"),
        &["-DSHM_VENT_ONLY"],
        "shm-ffi-vent-host-c-refusals",
    );
    let got = c_program::run(&program, &["refusals", "vent"]);
    assert_eq!(got, c_program::expected_refusals("vent"));
}
