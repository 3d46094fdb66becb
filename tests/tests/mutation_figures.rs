//! The mutation-testing figures quoted in the README and `docs/testing.md` are those of the
//! committed run (`results/mutants/`, written by `bash results/mutants/run.sh`): the summary's
//! rows are the counts of each shard's outcome lists (every shard directory, at least one of
//! the four), its total row is their sum, the score is caught and timed-out over viable, the
//! exclusions it names are those of `.cargo/mutants.toml`, and the pages quote the total row as
//! it stands.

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
    let mut rows = summary.lines().skip(2).peekable();
    let mut sum = [0usize; 5];
    let mut shards = 0;
    while let Some(line) = rows.next_if(|l| !l.starts_with("all ")) {
        let k: usize = line.split('/').next().unwrap().parse().unwrap();
        assert!(line.starts_with(&format!("{k}/4 ")), "{line:?}");
        shards += 1;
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
    // At least a quarter of the mutants: one shard of four, and every shard directory counted.
    assert!(shards >= 1);
    let dirs = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("shard")
        })
        .count();
    assert_eq!(
        dirs, shards,
        "a shard directory the summary does not list, or the reverse"
    );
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
            .contains(&format!("mutants.toml's {excluded} entries exclude ")),
        "the summary's count of exclusions is not .cargo/mutants.toml's {excluded}"
    );

    // The pages quote the total as it stands.
    let quoted = format!("{} of {}", grouped(c + t), grouped(viable));
    let pct = format!("{score:.1} %");
    for (page, score_as) in [
        ("README.md", format!("({pct}")),
        ("docs/testing.md", format!("**{pct}**")),
    ] {
        let text = std::fs::read_to_string(workspace().join(page)).unwrap();
        let flat = text.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(flat.contains(&quoted), "{page} does not quote {quoted:?}");
        assert!(
            flat.contains(&score_as),
            "{page} does not quote {score_as:?}"
        );
        // Every "A of B viable" of the page is the total, not a stale figure.
        for (i, _) in flat.match_indices(" viable") {
            // Words with their opening brackets and emphasis dropped ("(1 234" reads as 1 234).
            let words: Vec<&str> = flat[..i]
                .split(' ')
                .map(|w| w.trim_start_matches(['(', '*', '[']))
                .collect();
            let number = |ws: &[&str]| -> String {
                ws.iter()
                    .rev()
                    .take_while(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_digit()))
                    .collect::<Vec<_>>()
                    .into_iter()
                    .rev()
                    .copied()
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let b = number(&words);
            let rest = &words[..words.len() - b.split(' ').count()];
            if b.is_empty() || rest.last() != Some(&"of") {
                continue;
            }
            let a = number(&rest[..rest.len() - 1]);
            if a.is_empty() {
                continue;
            }
            assert_eq!(format!("{a} of {b}"), quoted, "{page} quotes another count");
        }
    }
}
