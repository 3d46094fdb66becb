//! The large-budget figures quoted in `docs/frontier.md` ("Large budgets"), `docs/results.md`
//! and the README are those of the committed paired tables in `results/anytime/`, which
//! `host-sim/tests/reproduce_anytime.rs` recomputes from the committed runs (and re-runs the
//! first episodes of each).

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use serde_json::Value;
use shm_tests::{read_workspace_file as read, spaced};

/// `s` with every run of whitespace one space (the docs wrap their lines).
fn norm(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn json(rel: &str) -> Value {
    serde_json::from_str(&read(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn mean_ci(v: &Value) -> String {
    format!("{:.2} ± {:.2}", f(&v["mean"]), f(&v["ci95"]))
}

/// A paired difference as the tables print it (a minus sign, not a hyphen).
fn diff(v: &Value, decimals: usize) -> String {
    format!(
        "{:+.*} ± {:.*}",
        decimals,
        f(&v["mean"]),
        decimals,
        f(&v["ci95"])
    )
    .replace('-', "−")
}

/// A p-value as `shm-sim paired` prints it.
fn p(v: &Value) -> String {
    let p = f(v);
    if p < 1e-15 {
        "< 1e-15".into()
    } else if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

fn doc() -> String {
    let d = read("docs/frontier.md");
    let i = d
        .find("## Large budgets")
        .expect("the Large budgets section");
    let j = d[i..].find("\n## ").map_or(d.len(), |k| i + k);
    norm(&d[i..j])
}

#[test]
fn the_budget_table_is_the_committed_paired_tables() {
    let doc = doc();
    let budget = json("results/anytime/paired-budget.json");
    let mut rows = vec![(
        budget["base_sims"].as_u64().unwrap(),
        f(&budget["base_median_cpu_ms"]),
        mean_ci(&budget["base_return"]),
        "(baseline)".to_string(),
        "—".to_string(),
    )];
    for c in budget["comparisons"].as_array().unwrap() {
        rows.push((
            c["sims"].as_u64().unwrap(),
            f(&c["median_cpu_ms"]),
            mean_ci(&c["discounted_return"]),
            diff(&c["paired_difference"], 3),
            p(&c["p_holm"]),
        ));
    }
    rows.sort_by_key(|r| r.0);
    assert_eq!(rows.len(), 7, "seven budgets");
    for (i, (sims, ms, ret, d8, ph)) in rows.into_iter().enumerate() {
        // Each budget but the smallest against the one before it.
        let step = if i == 0 {
            "—".to_string()
        } else {
            let v = json(&format!("results/anytime/paired-step-{sims}.json"));
            diff(&v["comparisons"][0]["paired_difference"], 3)
        };
        let row = format!(
            "| {} | {ms:.2} | {ret} | {d8} | {ph} | {step} |",
            spaced(&sims.to_string())
        );
        assert!(
            doc.contains(&norm(&row)),
            "docs/frontier.md lacks the row {row}"
        );
    }
}

#[test]
fn the_suspect_tables_are_the_committed_paired_tables() {
    let doc = doc();
    for n in [8000, 32000, 128000] {
        let t = json(&format!("results/anytime/paired-{n}.json"));
        let head = format!(
            "baseline {} at {:.2} ms",
            mean_ci(&t["base_return"]),
            f(&t["base_median_cpu_ms"])
        );
        assert!(
            doc.contains(&head),
            "docs/frontier.md lacks `{head}` for {n}"
        );
        for c in t["comparisons"].as_array().unwrap() {
            let label = c["label"].as_str().unwrap();
            let flags = label.splitn(3, ' ').nth(2).unwrap();
            let row = format!(
                "| `{flags}` | {:.2} | {} | {} | {} | {} |",
                f(&c["median_cpu_ms"]),
                mean_ci(&c["discounted_return"]),
                diff(&c["paired_difference"], 3),
                p(&c["p"]),
                p(&c["p_holm"])
            );
            assert!(
                doc.contains(&norm(&row)),
                "docs/frontier.md lacks the row {row}"
            );
        }
    }
}

#[test]
fn the_headlines_are_the_committed_paired_tables() {
    let budget = json("results/anytime/paired-budget.json");
    let at = |sims: u64| {
        budget["comparisons"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["sims"] == sims)
            .unwrap_or_else(|| panic!("no comparison at {sims}"))
            .clone()
    };
    let d128 = diff(&at(128_000)["paired_difference"], 2);
    let d32 = diff(&at(32_000)["paired_difference"], 2);
    let best = json("results/anytime/paired-best.json");
    let best = diff(&best["comparisons"][0]["paired_difference"], 2);
    let base8 = format!("{:.2}", f(&budget["base_return"]["mean"]));
    let doc = doc();
    let readme = norm(&read("README.md"));
    let results = norm(&read("docs/results.md"));
    for (page, text) in [
        ("docs/frontier.md", &doc),
        ("README.md", &readme),
        ("docs/results.md", &results),
    ] {
        assert!(
            text.contains(&d128),
            "{page} lacks 128 000 − 8 000 = {d128}"
        );
        assert!(
            text.contains(&best),
            "{page} lacks the best configuration's {best}"
        );
        assert!(
            text.contains(&base8),
            "{page} lacks the 8 000 baseline's {base8}"
        );
    }
    assert!(
        doc.contains(&d32) && results.contains(&d32),
        "32 000 − 8 000 = {d32}"
    );
}

/// The threshold 24 at 128 000 simulations: against today's configuration at 8 000
/// (`paired-best-128000`) and, the budget alone, against itself at 8 000 (`paired-sure24`).
#[test]
fn the_threshold_24_at_128000_figures_are_the_committed_paired_tables() {
    let doc = doc();
    let readme = norm(&read("README.md"));
    let results = norm(&read("docs/results.md"));
    let best = json("results/anytime/paired-best-128000.json");
    let best = &best["comparisons"][0];
    let (best3, best2) = (
        diff(&best["paired_difference"], 3),
        diff(&best["paired_difference"], 2),
    );
    let whole = norm(&read("docs/frontier.md"));
    assert!(
        whole.contains(&format!("{best3} (p = {}", p(&best["p"]))),
        "docs/frontier.md's targets lack {best3}"
    );
    assert!(
        doc.contains(&format!(
            "(p = {}; `paired-best-128000.txt`)",
            p(&best["p"])
        )),
        "docs/frontier.md lacks the p of paired-best-128000"
    );
    for (page, text) in [
        ("docs/frontier.md", &doc),
        ("README.md", &readme),
        ("docs/results.md", &results),
    ] {
        assert!(text.contains(&best2), "{page} lacks {best2}");
    }
    let t = json("results/anytime/paired-sure24.json");
    let head = format!(
        "{} at {:.2} ms",
        mean_ci(&t["base_return"]),
        f(&t["base_median_cpu_ms"])
    );
    assert!(doc.contains(&head), "docs/frontier.md lacks `{head}`");
    let rows = t["comparisons"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "paired-sure24: 32 000 and 128 000");
    for c in rows {
        let d = diff(&c["paired_difference"], 3);
        assert!(doc.contains(&d), "docs/frontier.md lacks {d}");
        let holm = format!("Holm's p {}", p(&c["p_holm"]));
        assert!(doc.contains(&holm), "docs/frontier.md lacks {holm}");
    }
    let d128 = diff(&rows[1]["paired_difference"], 2);
    for (page, text) in [("README.md", &readme), ("docs/results.md", &results)] {
        assert!(text.contains(&d128), "{page} lacks {d128}");
    }
}

#[test]
fn the_rs1515_figures_are_the_committed_runs() {
    let doc = doc();
    for (layout, table) in [
        ("DESPOT's maps", "paired-rs1515"),
        ("the seeded layout", "paired-rs1515-seeded"),
    ] {
        let paired = json(&format!("results/anytime/{table}.json"));
        let c = &paired["comparisons"][0];
        for d in [
            diff(&c["paired_difference"], 2),
            format!("p = {}", p(&c["p"])),
        ] {
            assert!(
                doc.contains(&d),
                "docs/frontier.md lacks the prior's {d} on RS(15,15), {layout}"
            );
        }
    }
    for f in [
        "rs1515-despot-plain",
        "rs1515-despot-prior",
        "rs1515-seeded-plain",
        "rs1515-seeded-prior",
    ] {
        let run = json(&format!("results/anytime/{f}.json"));
        let r = &run[0];
        let cells = format!(
            "| 50 000 | 50 | {} | {:.1} | {:.1} |",
            mean_ci(&r["discounted_return"]),
            self::f(&r["mean_steps"]),
            self::f(&r["median_cpu_ms"])
        );
        assert!(doc.contains(&cells), "docs/frontier.md lacks {f}'s {cells}");
    }
}

/// The frontier's points past 8 000 simulations on 200 (RS(7,8)) and 100 or 300 (RS(11,11))
/// episodes, as `docs/frontier.md`'s tables of them print each point
/// (`results/frontier/<dir>/frontier.json`, which `host-sim/tests/reproduce.rs` re-runs).
#[test]
fn the_large_budget_frontier_tables_are_the_committed_points() {
    let doc = norm(&read("docs/frontier.md"));
    for (dir, n) in [
        ("rs1111-prior-300", 2),
        ("rs78-large", 3),
        ("rs1111-large", 2),
        ("rs1111-128k", 1),
    ] {
        let points = json(&format!("results/frontier/{dir}/frontier.json"));
        let points = points.as_array().unwrap();
        assert_eq!(points.len(), n, "{dir}: points");
        for pt in points {
            let row = format!(
                "| {} | `{dir}/` | {} | {} | {} | {:.2} |",
                pt["problem"].as_str().unwrap(),
                spaced(&pt["sims"].to_string()),
                pt["trials"],
                mean_ci(&pt["discounted_return"]),
                f(&pt["median_cpu_ms"])
            );
            assert!(
                doc.contains(&norm(&row)),
                "docs/frontier.md lacks the row {row}"
            );
        }
    }
}

/// The 1 000-episode figures (`results/anytime/e1000/paired-best.json`): both returns, their
/// CPU times and the paired difference in the section, the difference in the README and
/// `docs/results.md` too.
#[test]
fn the_1000_episode_figures_are_the_committed_paired_table() {
    let doc = doc();
    let t = json("results/anytime/e1000/paired-best.json");
    let c = &t["comparisons"][0];
    for want in [
        format!(
            "{} at {:.2} ms",
            mean_ci(&t["base_return"]),
            f(&t["base_median_cpu_ms"])
        ),
        format!(
            "{} at {:.2} ms",
            mean_ci(&c["discounted_return"]),
            f(&c["median_cpu_ms"])
        ),
        format!("{} (p = {})", diff(&c["paired_difference"], 3), p(&c["p"])),
    ] {
        assert!(doc.contains(&want), "docs/frontier.md lacks `{want}`");
    }
    assert_eq!(
        c["paired_difference"]["n"], 1000,
        "paired on 1 000 episodes"
    );
    let d = diff(&c["paired_difference"], 2);
    for page in ["README.md", "docs/results.md"] {
        assert!(
            norm(&read(page)).contains(&d),
            "{page} lacks the 1 000-episode difference {d}"
        );
    }
}

/// The threshold 24 on RS(11,11) near 20 ms per step (`results/anytime/rs1111/`), as
/// `docs/frontier.md`'s RS(11,11) section and its targets table quote it.
#[test]
fn the_rs1111_threshold_figures_are_the_committed_paired_tables() {
    let whole = norm(&read("docs/frontier.md"));
    for n in [12_000, 16_000] {
        let t = json(&format!("results/anytime/rs1111/paired-{n}.json"));
        let c = &t["comparisons"][0];
        let base = format!(
            "{} at {:.2} ms",
            mean_ci(&t["base_return"]),
            f(&t["base_median_cpu_ms"])
        );
        let run = format!(
            "{} at {:.2} ms",
            mean_ci(&c["discounted_return"]),
            f(&c["median_cpu_ms"])
        );
        let d = format!("{} (p = {})", diff(&c["paired_difference"], 3), p(&c["p"]));
        for want in [&base, &run, &d] {
            assert!(
                whole.contains(want.as_str()),
                "docs/frontier.md lacks {want} ({n})"
            );
        }
        // The targets table: `22.26 ± 0.77 at 14.76 ms (12 000; paired ...`.
        let cells = format!("{run} ({};", spaced(&n.to_string()));
        assert!(
            whole.contains(&cells),
            "docs/frontier.md's targets lack {cells}"
        );
    }
}

/// The rollout's leaf (`--rollout-leaf`): its choice on seed 2 (`leaf-selection/paired`) and
/// its paired tables on the study's episodes, as the "Large budgets" section quotes them.
#[test]
fn the_leaf_figures_are_the_committed_paired_tables() {
    let doc = doc();
    let sel = json("results/anytime/leaf-selection/paired.json");
    let base = mean_ci(&sel["base_return"]);
    assert!(
        doc.contains(&base),
        "docs/frontier.md lacks the selection's {base}"
    );
    let rows = sel["comparisons"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "L = 0, 10, 20 and 30");
    for c in rows {
        let d = diff(&c["paired_difference"], 3);
        assert!(
            doc.contains(&d),
            "docs/frontier.md lacks the selection's {d}"
        );
    }
    for t in [
        "paired-leaf-8000",
        "paired-leaf-32000",
        "paired-leaf-budget",
    ] {
        let v = json(&format!("results/anytime/{t}.json"));
        let c = &v["comparisons"][0];
        let d = format!("**{}**", diff(&c["paired_difference"], 3));
        let pv = format!("(p = {}; `{t}.txt`)", p(&c["p"]));
        for want in [&d, &pv] {
            assert!(
                doc.contains(want.as_str()),
                "docs/frontier.md lacks {t}'s {want}"
            );
        }
        let run = format!(
            "{} at {:.2} ms",
            mean_ci(&c["discounted_return"]),
            f(&c["median_cpu_ms"])
        );
        assert!(doc.contains(&run), "docs/frontier.md lacks {t}'s {run}");
    }
    // The README's clause: the gain at 8 000 and the budget's none under the leaf.
    let readme = norm(&read("README.md"));
    for t in ["paired-leaf-8000", "paired-leaf-budget"] {
        let v = json(&format!("results/anytime/{t}.json"));
        let d = diff(&v["comparisons"][0]["paired_difference"], 2);
        assert!(readme.contains(&d), "README.md lacks {t}'s {d}");
    }
}
