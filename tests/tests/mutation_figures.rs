//! The mutation-testing figures quoted in the README and `docs/testing.md` are those of the
//! committed run (`results/mutants/`, written by `bash results/mutants/run.sh`): the summary's
//! rows are the counts of each shard's outcome lists, its total row is their sum, the score is
//! caught and timed-out over viable, the exclusions it names are those of
//! `.cargo/mutants.toml`, and the pages quote the total row as it stands.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn lines(p: &Path) -> usize {
    std::fs::read_to_string(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .lines()
        .filter(|l| !l.trim().is_empty())
        .count()
}

/// `n` with its thousands set apart by a space, as the pages write them (1 512).
fn grouped(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, ch) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(ch);
    }
    out
}

/// (mutants, caught, timeout, missed, unviable, score) of a summary row.
fn row(line: &str) -> (usize, usize, usize, usize, usize, f64) {
    let w: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(w.len(), 7, "summary row {line:?}");
    let n = |i: usize| w[i].parse::<usize>().unwrap();
    let score = w[6].trim_end_matches('%').parse::<f64>().unwrap();
    (n(1), n(2), n(3), n(4), n(5), score)
}

#[test]
fn the_quoted_mutation_figures_are_the_committed_runs() {
    let dir = workspace().join("results/mutants");
    let summary = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
    let mut rows = summary.lines().skip(2);
    let mut sum = [0usize; 5];
    for k in 0..4 {
        let line = rows.next().unwrap();
        assert!(line.starts_with(&format!("{k}/4 ")), "{line:?}");
        let (m, c, t, x, u, score) = row(line);
        let shard = dir.join(format!("shard{k}"));
        let counted = [
            lines(&shard.join("caught.txt")),
            lines(&shard.join("timeout.txt")),
            lines(&shard.join("missed.txt")),
            lines(&shard.join("unviable.txt")),
        ];
        assert_eq!(
            [c, t, x, u],
            counted,
            "shard {k}: the summary and the lists differ"
        );
        assert_eq!(m, c + t + x + u);
        assert!((score - 100.0 * (c + t) as f64 / (c + t + x) as f64).abs() < 0.05);
        for (s, v) in sum.iter_mut().zip([m, c, t, x, u]) {
            *s += v;
        }
    }
    let total = rows.next().unwrap();
    assert!(total.starts_with("all "), "{total:?}");
    let (m, c, t, x, u, score) = row(total);
    assert_eq!([m, c, t, x, u], sum, "the total row is not the shards' sum");
    let viable = c + t + x;
    assert!((score - 100.0 * (c + t) as f64 / viable as f64).abs() < 0.05);

    // The exclusions the summary names are .cargo/mutants.toml's.
    let config = std::fs::read_to_string(workspace().join(".cargo/mutants.toml")).unwrap();
    let excluded = config
        .lines()
        .filter(|l| l.starts_with("  '") || l.starts_with("  \""))
        .count();
    assert!(
        summary
            .lines()
            .next()
            .unwrap()
            .contains(&format!("excludes {excluded} equivalent")),
        "the summary's exclusion count is not .cargo/mutants.toml's {excluded}"
    );

    // The pages quote the total as it stands.
    let quoted = format!("{} of {}", grouped(c + t), grouped(viable));
    let pct = format!("{score:.1} %");
    for page in ["README.md", "docs/testing.md"] {
        let text = std::fs::read_to_string(workspace().join(page)).unwrap();
        let flat = text.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(flat.contains(&quoted), "{page} does not quote {quoted:?}");
        assert!(flat.contains(&pct), "{page} does not quote {pct:?}");
    }
}
