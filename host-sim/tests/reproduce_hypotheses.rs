//! The hypothesis study (`results/hypotheses`, docs/cuprite.md "Hypotheses") is re-run in full
//! and must equal its committed raw files: `report.json` but for the command and the planning
//! times it records, and every row of `report.csv` but for its last column (a timing). The
//! selection runs under `results/hypotheses/selection` are checked for their headline (the
//! fewest sensing actions to confidence is at the default re-read rule and R_H) from their
//! committed JSON.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::{read_json, root, shm_sim, tmp};
use serde_json::Value;

/// `v` without the fields that are measurements or the command line.
fn strip(v: &mut Value) {
    match v {
        Value::Object(o) => {
            o.remove("command");
            o.remove("median_step_ms");
            for x in o.values_mut() {
                strip(x);
            }
        }
        Value::Array(a) => a.iter_mut().for_each(strip),
        _ => {}
    }
}

/// The CSV's rows without their last column.
fn rows(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(a, _)| a).to_string())
        .collect()
}

#[test]
fn the_hypothesis_study_reproduces_its_committed_raw_files() {
    let base = root().join("results/hypotheses");
    let out = tmp("hypotheses");
    shm_sim(&[
        "hypotheses".into(),
        "--results".into(),
        out.to_string_lossy().into_owned(),
    ]);
    let mut want = read_json(&base.join("report.json"));
    let mut got = read_json(&out.join("report.json"));
    strip(&mut want);
    strip(&mut got);
    assert!(
        want == got,
        "results/hypotheses/report.json is stale: rerun results/hypotheses/run.sh"
    );
    let want = rows(&std::fs::read_to_string(base.join("report.csv")).unwrap());
    let got = rows(&std::fs::read_to_string(out.join("report.csv")).unwrap());
    assert_eq!(want.len(), got.len(), "report.csv row count");
    for (k, (w, g)) in want.iter().zip(&got).enumerate() {
        assert_eq!(w, g, "results/hypotheses/report.csv row {k} is stale");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Sensing actions to P(h) ≥ 0.95 of the H-objective agent on SHM worlds in a selection run,
/// and the run's seed, R_H and re-read rule.
fn selection(name: &str) -> (f64, u64, f64, String) {
    let v = read_json(&root().join(format!("results/hypotheses/selection/{name}/report.json")));
    let rows = v["sections"][0]["rows"].as_array().unwrap();
    let h = rows
        .iter()
        .find(|x| x["planner"] == "SHM hierarchical, H objective")
        .unwrap();
    (
        h["senses_to_confident"]["mean"].as_f64().unwrap(),
        v["seed"].as_u64().unwrap(),
        v["h_reward"].as_f64().unwrap(),
        v["h_reread"].as_str().unwrap().to_string(),
    )
}

#[test]
fn the_defaults_are_the_selection_runs_best() {
    let best = |names: &[&str]| {
        let runs: Vec<_> = names.iter().map(|n| selection(n)).collect();
        for r in &runs {
            assert_eq!(r.1, 2, "the selection runs use seed 2, not the study's");
        }
        runs.into_iter().min_by(|a, b| a.0.total_cmp(&b.0)).unwrap()
    };
    let rule = best(&["reread-first", "reread-tempered", "reread-squared"]);
    assert_eq!(
        rule.3, "first",
        "the default re-read rule is the best: {rule:?}"
    );
    let r = best(&["reread-first", "r20", "r50", "r200"]);
    let default = shm_scenarios::cuprite::CupriteRewards::DEFAULT;
    assert!(
        (r.2 - f64::from(default.hypothesis)).abs() < 1e-9,
        "the default R_H is the best: {r:?}"
    );
    assert_eq!(default.reread, shm_scenarios::cuprite::Reread::First);
}
