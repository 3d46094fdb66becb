//! The flight runtime from C: `ffi/tests/c/mission.c` built against this crate's header and
//! static library alone. The C program is the platform (callbacks) and owns the checkpoint
//! storage; `shm_vent_mission_run` runs the episodes, `shm_vent_mission_boot` and
//! `shm_vent_mission_resume` go on after a "reset". Required:
//! * 20 episodes with memory-mapped slots, and again with driver storage (a simulated
//!   16-byte-page device behind read/write/erase callbacks), each line by line equal to the
//!   committed `fw-example/golden/vent.txt` (its episodes: the golden trace's last line is the
//!   restart check, which the runtime's checkpoint slots replace);
//! * episode 0 cut by a platform failure at steps 1, 7 and 10, then boot and resume: its lines
//!   equal to the golden episode 0, so no committed step was lost or repeated.
//!
//! A debug build runs 3 episodes (planning is tens of times slower there); the golden
//! comparison of all 20 is the release build's. The same program built with `-DSHM_FIRMWARE`
//! runs on the Cortex-M4F and RV32 under QEMU (`ffi/tests/c/m4f/run.sh`,
//! `ffi/tests/c/rv32/run.sh`, from `.ci/ffi`), its output the golden episodes and then the
//! golden episode 0 again after a cut at step 10 and a resume from driver storage.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic
use std::path::{Path, PathBuf};

#[path = "../../tests/support/c_program.rs"]
#[allow(dead_code)] // the trace comparison with the Rust host run is c_host's
mod c_program;

/// The C program, built once for both tests (they run in parallel).
fn program() -> PathBuf {
    static PROGRAM: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    PROGRAM.get_or_init(build).clone()
}

fn build() -> PathBuf {
    let krate = Path::new(env!("CARGO_MANIFEST_DIR"));
    c_program::build_c_program(
        krate.parent().expect("ffi/"),
        "mission.c",
        "shm_ffi_vent",
        "shm_vent_mission_resume",
        &krate.join("include"),
        &[],
        "shm-ffi-vent-mission-c",
    )
}

fn golden() -> Vec<String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fw-example/golden/vent.txt");
    std::fs::read_to_string(path)
        .expect("fw-example/golden/vent.txt")
        .lines()
        .filter(|l| !l.starts_with("RESTART "))
        .map(str::to_string)
        .collect()
}

/// The golden lines of episodes `0..n`.
fn golden_episodes(n: u64) -> Vec<String> {
    let mut out = Vec::new();
    for l in golden() {
        let ep: u64 = l
            .split(" ep=")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|e| e.parse().ok())
            .expect("ep= on every golden line");
        if ep < n {
            out.push(l);
        }
    }
    out
}

fn assert_lines(got: &[String], want: &[String], what: &str) {
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g, w, "{what}: line {} differs", i + 1);
    }
    assert_eq!(got.len(), want.len(), "{what}: line count");
}

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler and a native program")]
fn c_missions_with_the_flight_runtime_print_the_golden_trace() {
    let program = program();
    let episodes = c_program::EPISODES;
    let want = golden_episodes(episodes);
    for storage in ["ram", "eeprom"] {
        let got = c_program::run(&program, &["run", storage, &episodes.to_string()]);
        assert_lines(&got, &want, &format!("{storage}, {episodes} episodes"));
        eprintln!("{storage}: {} lines equal to the golden trace", got.len());
    }
}

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler and a native program")]
fn a_c_mission_cut_by_a_reset_resumes_without_losing_a_committed_step() {
    let program = program();
    let want = golden_episodes(1);
    for storage in ["ram", "eeprom"] {
        for at in ["1", "7", "10"] {
            let got = c_program::run(&program, &["resume", storage, at]);
            assert_lines(&got, &want, &format!("{storage}, cut at step {at}"));
        }
    }
}
