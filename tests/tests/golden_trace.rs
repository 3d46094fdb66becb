//! The worked example's host trace equals its committed golden trace, line for line.
//!
//! `tests/tests/cross_target.rs` shows host == Cortex-M4F == RISC-V; this test pins the host to
//! a committed file, so that a change that moves all three targets at once is seen. Regenerate
//! the file (and say why in the commit) with
//! `cargo run --release -p fw-example --example vent > fw-example/golden/vent.txt`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;

#[test]
fn vent_host_trace_equals_the_golden_file() {
    let golden_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fw-example/golden/vent.txt");
    let golden = std::fs::read_to_string(&golden_path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", golden_path.display()));
    let lines = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(|| {
            let mut out = Vec::new();
            let ok = shm_missions::configs::run_by_name("vent", 20, &mut |l| {
                out.push(l.as_str().to_string());
            });
            (ok, out)
        })
        .expect("spawn")
        .join()
        .expect("join");
    assert_eq!(lines.0, Some(true), "the vent run failed");
    let got: Vec<&str> = lines.1.iter().map(String::as_str).collect();
    let want: Vec<&str> = golden.lines().collect();
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g, w, "line {} of {} differs", i + 1, golden_path.display());
    }
    assert_eq!(got.len(), want.len(), "line count differs");
}
