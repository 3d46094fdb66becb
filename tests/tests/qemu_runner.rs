//! `.cargo/qemu-run`, the firmware targets' runner: its output is QEMU's byte for byte when
//! stdout is not a terminal (what the tests, `cargo budget` and the defmt log read), and on a
//! terminal it ends with one summary line in words. The "QEMU" here is `printf` printing a
//! trace's last lines, so the test needs no firmware.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn runner() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../.cargo/qemu-run")
}

const TRACE: &str = "EPISODE cfg=x ep=0 steps=3\nEPISODE cfg=x ep=1 steps=4\nRESTART cfg=x ep=0 at=1 identical=1\nRESULT cfg=x ok=1 worst_instr=6838200\n";

#[test]
fn piped_output_is_the_emulators_byte_for_byte() {
    let o = Command::new(runner())
        .args(["printf", &format!("{TRACE}%.0s"), "fw-x.elf"])
        .output()
        .unwrap();
    assert!(o.status.success());
    // `%.0s` takes the ELF path cargo appends and prints nothing of it.
    assert_eq!(String::from_utf8_lossy(&o.stdout), TRACE);
}

#[test]
fn the_exit_status_is_the_emulators() {
    let o = Command::new(runner())
        .args(["false", "fw-x.elf"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn a_terminal_gets_one_summary_line_at_the_end() {
    // `script` gives the runner a pseudo-terminal (util-linux); without it there is nothing
    // to test against, and the piped case above still holds.
    let cmd = format!("{} printf '{TRACE}%.0s' target/fw-x", runner().display());
    let log = std::env::temp_dir().join(format!("shm-qemu-run-{}.typescript", std::process::id()));
    let r = Command::new("script")
        .args(["-qec", &cmd])
        .arg(&log)
        .output();
    let _ = std::fs::remove_file(&log);
    let Ok(o) = r else {
        eprintln!("skipped: no `script`");
        return;
    };
    let text = String::from_utf8_lossy(&o.stdout).replace('\r', "");
    let last = text.lines().rfind(|l| !l.is_empty()).unwrap_or("");
    assert_eq!(
        last,
        "== fw-x: OK: 2 episodes; the checkpoint-and-restart check repeated the run exactly; worst planning step 6838200 instructions (RESULT ok=1)",
        "{text}"
    );
    assert!(text.starts_with("EPISODE cfg=x ep=0"), "{text}");
}
