//! The side studies that back the project's settings are re-run and must match their
//! committed raw files, so that a change to the rollout, the search or the classifier cannot
//! leave them stale without a sound (reproduce.rs covers the headline tables):
//!
//! * Cuprite's training and LDA reports (`results/cuprite/train.json`, `lda.json` and the
//!   mixed variant's): every `$sim train` and `$sim lda` line of `results/cuprite/run.sh`,
//!   re-run into a temporary folder; the JSON must equal the committed one but for the
//!   `command` it records.
//! * The search settings on RS(7,8) (`results/frontier/knobs.txt`, `horizon.txt`, written by
//!   `results/frontier/knobs.sh`): every block re-run in full (200 episodes each, the
//!   committed figures are means over all of them); the return's mean and 95 % half-width and
//!   the mean step count must equal the committed columns as printed. Timing columns are not
//!   compared.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod support;

use serde_json::Value;
use support::{read_json, root, shm_sim, tmp};

/// The value after `flag` in `words`.
fn value<'a>(words: &'a [String], flag: &str) -> Option<&'a str> {
    let i = words.iter().position(|w| w == flag)?;
    words.get(i + 1).map(String::as_str)
}

#[test]
fn cuprite_training_and_lda_reports_reproduce() {
    let base = root().join("results/cuprite");
    let script = std::fs::read_to_string(base.join("run.sh")).unwrap();
    let mut checked = 0;
    for line in script.lines() {
        let words: Vec<String> = line
            .split_whitespace()
            .map(|w| w.replace("$out", "results/cuprite"))
            .collect();
        let Some(kind) = (match words.as_slice() {
            [sim, k, ..] if sim == "$sim" && (k == "train" || k == "lda") => Some(k.clone()),
            _ => None,
        }) else {
            continue;
        };
        let results = value(&words, "--results")
            .unwrap_or_else(|| panic!("results/cuprite/run.sh: `{line}` names no --results"));
        let committed = root().join(results).join(format!("{kind}.json"));
        let out = tmp(&format!("{kind}-{checked}"));
        // The committed line with its outputs moved into the temporary folder.
        let mut args: Vec<String> = Vec::new();
        let mut it = words.iter().skip(1);
        while let Some(w) = it.next() {
            match w.as_str() {
                "--results" | "--out" => {
                    it.next();
                }
                _ => args.push(w.clone()),
            }
        }
        args.extend(["--results".into(), out.to_string_lossy().into_owned()]);
        if kind == "train" {
            args.extend([
                "--out".into(),
                out.join("model.bin").to_string_lossy().into(),
            ]);
        }
        shm_sim(&args);
        let strip = |mut v: Value| {
            if let Some(o) = v.as_object_mut() {
                o.remove("command");
            }
            v
        };
        let want = strip(read_json(&committed));
        let got = strip(read_json(&out.join(format!("{kind}.json"))));
        assert!(
            want == got,
            "{}: `{line}` re-run writes another report; regenerate it (results/cuprite/run.sh) \
             if the change is intended",
            committed.display()
        );
        let _ = std::fs::remove_dir_all(&out);
        checked += 1;
    }
    assert!(
        checked >= 4,
        "results/cuprite/run.sh: {checked} train/lda lines"
    );
}

/// One block of a knobs-style file: the flags in its `# ` header and its rows' (sims, mean,
/// half-width, steps) as printed.
struct Block {
    flags: Vec<String>,
    rows: Vec<(u64, String, String, String)>,
}

fn blocks(text: &str) -> Vec<Block> {
    let mut out: Vec<Block> = Vec::new();
    for line in text.lines() {
        if let Some(h) = line.strip_prefix("# ") {
            out.push(Block {
                flags: h.split_whitespace().map(String::from).collect(),
                rows: Vec::new(),
            });
        } else if line.starts_with("RS(") {
            // RS(7,8)  SHM  1000  19.22 ± 0.83  27.4  ...
            let w: Vec<&str> = line.split_whitespace().collect();
            let b = out.last_mut().expect("a row before any header");
            b.rows.push((
                w[2].parse().unwrap(),
                w[3].to_string(),
                w[5].to_string(),
                w[6].to_string(),
            ));
        }
    }
    out
}

/// The base command of `knobs.sh` (its `sim=` line, without the binary).
fn knobs_base() -> Vec<String> {
    let script = std::fs::read_to_string(root().join("results/frontier/knobs.sh")).unwrap();
    let line = script
        .lines()
        .find_map(|l| l.strip_prefix("sim=\""))
        .expect("knobs.sh has a sim= line");
    line.trim_end_matches('"')
        .split_whitespace()
        .skip(1)
        .map(String::from)
        .collect()
}

fn check_knobs_file(name: &str) {
    let path = root().join("results/frontier").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let blocks = blocks(&text);
    assert!(!blocks.is_empty(), "{name}: no block");
    let base = knobs_base();
    let out = tmp(name);
    let mut stale = Vec::new();
    for (i, b) in blocks.iter().enumerate() {
        assert!(
            !b.rows.is_empty(),
            "{name}: `# {}` has no row",
            b.flags.join(" ")
        );
        let sims: Vec<String> = b.rows.iter().map(|r| r.0.to_string()).collect();
        let json = out.join(format!("{i}.json"));
        let mut args = base.clone();
        args.extend(["--sims".into(), sims.join(",")]);
        args.extend(b.flags.iter().cloned());
        args.extend(["--json".into(), json.to_string_lossy().into_owned()]);
        shm_sim(&args);
        let rows = read_json(&json);
        let rows = rows.as_array().unwrap();
        assert_eq!(
            rows.len(),
            b.rows.len(),
            "{name}: `# {}`",
            b.flags.join(" ")
        );
        for (r, (sims, mean, ci, steps)) in rows.iter().zip(&b.rows) {
            let got = (
                format!("{:.2}", r["discounted_return"]["mean"].as_f64().unwrap()),
                format!("{:.2}", r["discounted_return"]["ci95"].as_f64().unwrap()),
                format!("{:.1}", r["mean_steps"].as_f64().unwrap()),
            );
            if got != (mean.clone(), ci.clone(), steps.clone()) {
                stale.push(format!(
                    "`# {}` at {sims} simulations: committed {mean} ± {ci}, {steps} steps; \
                     re-run {} ± {}, {} steps",
                    b.flags.join(" "),
                    got.0,
                    got.1,
                    got.2
                ));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        stale.is_empty(),
        "results/frontier/{name} is stale (regenerate with results/frontier/knobs.sh):\n{}",
        stale.join("\n")
    );
}

#[test]
fn the_search_settings_study_reproduces() {
    check_knobs_file("knobs.txt");
}

#[test]
fn the_horizon_study_reproduces() {
    check_knobs_file("horizon.txt");
}
