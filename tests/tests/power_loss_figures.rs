//! The power-loss figures quoted in `docs/firmware.md` ("Power loss") and the README are the
//! committed `results/power-loss/cuts.txt`, which `flight/src/power_loss_tests.rs` holds every
//! line of its output to: the cut points per device (one cut, two cuts, all) and their sum.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use shm_tests::{read_workspace_file as read, spaced};

#[test]
fn the_quoted_cut_counts_are_the_committed_ones() {
    let cuts = read("results/power-loss/cuts.txt");
    let doc = read("docs/firmware.md");
    let readme = read("README.md");
    let mut sum = 0;
    let mut devices = 0;
    for line in cuts.lines().filter(|l| l.contains(" cut points in all (")) {
        // "<device>: <all> cut points in all (<single> single, 18 double-cut series)"
        let (_, rest) = line.rsplit_once(": ").unwrap();
        let all: u64 = rest.split(' ').next().unwrap().parse().unwrap();
        let single: u64 = rest
            .split('(')
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .unwrap()
            .parse()
            .unwrap();
        let row = format!(
            "| {} | {} | {} |",
            spaced(&single.to_string()),
            spaced(&(all - single).to_string()),
            spaced(&all.to_string())
        );
        assert!(
            doc.contains(&row),
            "docs/firmware.md has no row ending `{row}` ({line})"
        );
        sum += all;
        devices += 1;
    }
    assert_eq!(devices, 4, "four devices in results/power-loss/cuts.txt");
    let total = format!("{} cut points", spaced(&sum.to_string()));
    assert!(
        doc.contains(&total),
        "docs/firmware.md does not say {total}"
    );
    assert!(readme.contains(&total), "the README does not say {total}");
}
