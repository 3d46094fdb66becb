//! The real-time figures quoted in `docs/firmware.md` ("Beside hard real-time work") and the
//! README are those of the committed `results/realtime/summary.txt`, which
//! `tests/tests/realtime.rs` regenerates under QEMU and compares byte for byte. This half runs
//! on the host, in the README's test command.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use shm_tests::{read_workspace_file as read, spaced};
use std::collections::BTreeMap;

/// The `key=value` fields of the summary line that starts with `prefix`.
fn fields(summary: &str, prefix: &str) -> BTreeMap<String, String> {
    summary
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` line in results/realtime/summary.txt"))
        .split(' ')
        .filter_map(|f| f.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn the_quoted_real_time_figures_are_the_committed_ones() {
    let summary = read("results/realtime/summary.txt");
    let doc = read("docs/firmware.md");
    let readme = read("README.md");
    let (idle, plan) = (
        fields(&summary, "RT phase=idle "),
        fields(&summary, "RT phase=plan "),
    );
    let rate = fields(&summary, "decisions_per_s ");
    let work = fields(&summary, "work_instr ");
    let planner = fields(&summary, "planner ");
    let rows = [
        format!(
            "| control periods | {} | {} |",
            spaced(&idle["periods"]),
            spaced(&plan["periods"])
        ),
        format!(
            "| decisions per second (168 MHz) | {} (`fw-ext78`, no control load) | {} |",
            rate["unloaded"], rate["loaded"]
        ),
        format!(
            "{} instructions against {}",
            spaced(&work["loaded"]),
            spaced(&work["unloaded"])
        ),
        format!("planner's {} steps", planner["steps"]),
    ];
    for row in &rows {
        assert!(doc.contains(row.as_str()), "docs/firmware.md lacks `{row}`");
    }
    for (phase, f) in [("idle", &idle), ("plan", &plan)] {
        assert_eq!(f["misses"], "0", "{phase}: the docs say 0 misses");
        assert_eq!(f["overruns"], "0", "{phase}: the docs say 0 lost periods");
    }
    let worst = |f: &BTreeMap<String, String>| f["worst"].parse::<u32>().unwrap();
    assert_eq!(
        (worst(&idle), worst(&plan)),
        (40, 80),
        "the docs' latency row (40-79 idle, 80-119 planning) is of worst=40 and worst=80"
    );
    let readme_row = format!(
        "0 deadline misses over {} periods idle and {} planning",
        spaced(&idle["periods"]),
        spaced(&plan["periods"])
    );
    assert!(
        readme.contains(&readme_row),
        "the README lacks `{readme_row}`"
    );
    let readme_rate = format!(
        "the same {} decisions as the host, {} decisions/s at 168 MHz against {}",
        planner["steps"], rate["loaded"], rate["unloaded"]
    );
    assert!(
        readme.contains(&readme_rate),
        "the README lacks `{readme_rate}`"
    );
}
