//! The power-loss figures quoted in `docs/firmware.md` ("Power loss") and the README are the
//! committed `results/power-loss/cuts.txt`, which `flight/src/power_loss_tests.rs` holds every
//! line of its output to: the cut points per device (one cut, two cuts, all) and their sum.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::Path;

fn read(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel))
        .unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// `12345` as the docs write it: `12 345`.
fn spaced(n: u64) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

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
            spaced(single),
            spaced(all - single),
            spaced(all)
        );
        assert!(
            doc.contains(&row),
            "docs/firmware.md has no row ending `{row}` ({line})"
        );
        sum += all;
        devices += 1;
    }
    assert_eq!(devices, 4, "four devices in results/power-loss/cuts.txt");
    let total = format!("{} cut points", spaced(sum));
    assert!(
        doc.contains(&total),
        "docs/firmware.md does not say {total}"
    );
    assert!(readme.contains(&total), "the README does not say {total}");
}

#[test]
fn numbers_are_spaced_as_the_docs_write_them() {
    assert_eq!(spaced(794), "794");
    assert_eq!(spaced(1827), "1 827");
    assert_eq!(spaced(77940), "77 940");
}
