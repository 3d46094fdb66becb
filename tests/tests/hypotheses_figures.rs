//! The hypothesis study's figures quoted in `docs/cuprite.md` ("Hypotheses"), `docs/results.md`
//! and the README are those of the committed `results/hypotheses/report.json`, which
//! `host-sim/tests/reproduce_hypotheses.rs` regenerates and compares.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use serde_json::Value;
use shm_tests::read_workspace_file as read;

fn row<'a>(section: &'a Value, planner: &str) -> &'a Value {
    section["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["planner"] == planner)
        .unwrap_or_else(|| panic!("no row {planner}"))
}

fn comparison<'a>(section: &'a Value, starts: &str, planners: &str) -> &'a Value {
    section["comparisons"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| {
            let l = c["label"].as_str().unwrap();
            l.starts_with(starts) && l.ends_with(planners)
        })
        .unwrap_or_else(|| panic!("no comparison {starts} … {planners}"))
}

/// `s` with every run of whitespace one space (the docs wrap their lines).
fn norm(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn mean_ci(v: &Value, decimals: usize) -> String {
    format!(
        "{:.*} ± {:.*}",
        decimals,
        f(&v["mean"]),
        decimals,
        f(&v["ci95"])
    )
}

/// A paired difference as the docs print it, to `decimals` (a minus sign, not a hyphen).
fn diff(c: &Value, decimals: usize) -> String {
    format!(
        "{:+.*} ± {:.*}",
        decimals,
        f(&c["difference"]["mean"]),
        decimals,
        f(&c["difference"]["ci95"])
    )
    .replace('-', "−")
}

/// A p-value as the docs print it after `p`: "= 0.513", "= 6.5e-4" or "< 1e-15".
fn p(x: &Value) -> String {
    let x = f(x);
    if x < 1e-15 {
        "< 1e-15".into()
    } else if x < 1e-3 {
        format!("= {x:.1e}")
    } else {
        format!("= {x:.3}")
    }
}

/// The same after `Holm`, which the docs write without "=".
fn holm(x: &Value) -> String {
    p(x).trim_start_matches("= ").to_string()
}

fn rate(r: &Value) -> String {
    format!(
        "{:.1} %",
        100.0 * f(&r["wrong_confident"]) / f(&r["reached"])
    )
}

const HIER_Y: &str = "SHM hierarchical, Y objective";
const HIER_H: &str = "SHM hierarchical, H objective";
const FLAT_Y: &str = "SHM flat, Y objective";

fn assert_quotes(text: &str, name: &str, quotes: &[String]) {
    for q in quotes {
        assert!(text.contains(&norm(q)), "{name} lacks `{q}`");
    }
}

#[test]
fn the_quoted_hypothesis_figures_are_the_committed_ones() {
    let report: Value = serde_json::from_str(&read("results/hypotheses/report.json")).unwrap();
    let doc = norm(&read("docs/cuprite.md"));
    let results = norm(&read("docs/results.md"));
    let readme = norm(&read("README.md"));
    let shm = &report["sections"][0];
    let ind = &report["sections"][1];
    assert_eq!(shm["worlds"], "shm");
    assert_eq!(report["trials"], 300);
    // The doc's table of SHM worlds, row by row.
    let mut rows = Vec::new();
    for name in [FLAT_Y, HIER_Y, HIER_H, "Greedy", "pSPIEL", "Random"] {
        let r = row(shm, name);
        rows.push(format!(
            "| {name} | {} | {} | {} of 300 | {} | {} | {} of {} ({}) |",
            mean_ci(&r["ig_y"], 2),
            mean_ci(&r["final_entropy_h"], 3),
            r["reached"],
            mean_ci(&r["senses_to_confident"], 2),
            mean_ci(&r["rocks_to_confident"], 2),
            r["wrong_confident"],
            r["reached"],
            rate(r)
        ));
    }
    assert_quotes(&doc, "docs/cuprite.md", &rows);
    let ig = comparison(shm, "IG on Y", &format!("{HIER_Y} − {FLAT_Y}"));
    let senses = comparison(shm, "sensing actions", &format!("{HIER_H} − {HIER_Y}"));
    let entropy = comparison(shm, "final entropy", &format!("{HIER_H} − {HIER_Y}"));
    let (hy, hyy, fy) = (row(shm, HIER_H), row(shm, HIER_Y), row(shm, FLAT_Y));
    assert_quotes(
        &doc,
        "docs/cuprite.md",
        &[
            format!("IG on Y **{}** (p {})", diff(ig, 3), p(&ig["p"])),
            format!(
                "**{}** on the {} trials where both reach it (p {}, Holm {})",
                diff(senses, 3),
                senses["difference"]["n"],
                p(&senses["p"]),
                holm(&senses["p_holm"])
            ),
            format!(
                "Final H(h) {} (p {}, Holm {})",
                diff(entropy, 3),
                p(&entropy["p"]),
                holm(&entropy["p_holm"])
            ),
            format!(
                "({}, {} of {})",
                rate(hy),
                hy["wrong_confident"],
                hy["reached"]
            ),
        ],
    );
    assert_quotes(
        &readme,
        "the README",
        &[
            format!("({} nats)", diff(ig, 3)),
            format!(
                "after {:.2} sensing actions against {:.2} when planning for the minerals ({} paired)",
                f(&hy["senses_to_confident"]["mean"]),
                f(&hyy["senses_to_confident"]["mean"]),
                diff(senses, 2)
            ),
            format!("wrong when confident {}", rate(hy)),
        ],
    );
    assert_quotes(
        &results,
        "docs/results.md",
        &[
            format!(
                "IG on Y {} with the hierarchical belief against {} flat",
                mean_ci(&hyy["ig_y"], 2),
                mean_ci(&fy["ig_y"], 2)
            ),
            format!("(paired {}, p {})", diff(ig, 3), p(&ig["p"])),
            format!(
                "needs {} sensing actions to P(h) ≥ 0.95 against {}",
                mean_ci(&hy["senses_to_confident"], 2),
                mean_ci(&hyy["senses_to_confident"], 2)
            ),
            format!(
                "(paired {} on {} trials, Holm p {})",
                diff(senses, 3),
                senses["difference"]["n"],
                p(&senses["p_holm"])
            ),
            format!(
                "{} ({} of {})",
                rate(hy),
                hy["wrong_confident"],
                hy["reached"]
            ),
        ],
    );
    // Independent worlds: the range of wrong-when-confident rates over the planners but Random.
    let rates: Vec<f64> = [FLAT_Y, HIER_Y, HIER_H, "Greedy", "pSPIEL"]
        .iter()
        .map(|n| {
            let r = row(ind, n);
            100.0 * f(&r["wrong_confident"]) / f(&r["reached"])
        })
        .collect();
    let lo = rates.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = rates.iter().copied().fold(0.0, f64::max);
    let range = format!("{lo:.1}–{hi:.1} %");
    assert_quotes(&doc, "docs/cuprite.md", std::slice::from_ref(&range));
    assert_quotes(&results, "docs/results.md", &[range]);
}

#[test]
fn the_quoted_selection_figures_are_the_committed_ones() {
    let doc = norm(&read("docs/cuprite.md"));
    let run = |name: &str| -> Value {
        serde_json::from_str(&read(&format!(
            "results/hypotheses/selection/{name}/report.json"
        )))
        .unwrap()
    };
    let senses = |v: &Value, planner: &str| {
        mean_ci(&row(&v["sections"][0], planner)["senses_to_confident"], 2)
    };
    let first = run("reread-first");
    let mut quotes = vec![
        format!("(the Y-objective agent there: {})", senses(&first, HIER_Y)),
        format!(
            "only the first reading pays (`first`) {}",
            senses(&first, HIER_H)
        ),
        format!("(`tempered`) {}", senses(&run("reread-tempered"), HIER_H)),
        format!("(`squared`) {}", senses(&run("reread-squared"), HIER_H)),
        format!("100 gives {}", senses(&first, HIER_H)),
    ];
    let h = |v: &Value, field: &str, d: usize| {
        format!(
            "{:.*}",
            d,
            f(&row(&v["sections"][0], HIER_H)[field]["mean"])
        )
    };
    let tempered = run("reread-tempered");
    quotes.push(format!(
        "({} against {}) with half again as many readings ({} against {})",
        h(&tempered, "rocks_to_confident", 2),
        h(&first, "rocks_to_confident", 2),
        h(&tempered, "senses_to_confident", 2),
        h(&first, "senses_to_confident", 2)
    ));
    quotes.push(format!(
        "(final H(h) {} against {} nats)",
        h(&tempered, "final_entropy_h", 3),
        h(&first, "final_entropy_h", 3)
    ));
    for r in [20, 50, 200] {
        quotes.push(format!(
            "{r} gives {}",
            senses(&run(&format!("r{r}")), HIER_H)
        ));
    }
    assert_quotes(&doc, "docs/cuprite.md", &quotes);
}
