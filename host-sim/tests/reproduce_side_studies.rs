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
//! * The re-rooting measurement (`results/frontier/reroot.txt`, written by
//!   `results/frontier/reroot.sh` from the kernels bench): the tree sizes it reports (one
//!   RS(7,8) step's tree at 1 000 and 10 000 simulations, and what re-rooting it at the most
//!   visited grandchild keeps) are rebuilt exactly as the bench builds them; its criterion
//!   medians are measurements and are only checked to be there, one per variant and budget.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::{read_json, root, shm_sim, tmp};
use serde_json::Value;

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

/// The deterministic half of `results/frontier/reroot.txt`: the same agent, step and child as
/// `reroot` in `scenarios/benches/kernels.rs`, and the line it prints.
#[test]
fn the_reroot_tree_sizes_reproduce() {
    // The agent and the trees are built in place on the stack before they are boxed, as in
    // the bench (whose main thread has the room): a thread with a stack of that size.
    std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(check_reroot)
        .unwrap()
        .join()
        .unwrap();
}

fn check_reroot() {
    use shm_core::agent::{Agent, ShmAgent};
    use shm_core::planner::arena::NodeId;
    use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
    use shm_scenarios::rocksample::RockSample;

    let committed = std::fs::read_to_string(root().join("results/frontier/reroot.txt")).unwrap();
    let p = RockSample::rs_7_8();
    let mut lines = Vec::new();
    for sims in [1000u32, 10_000] {
        let mut agent: Box<ShmAgent<RockSample, 1000, 16384, 65536>> =
            Box::new(Agent::new(ShmBranching));
        agent
            .configure(SearchConfig::DEFAULT, Budget::new(sims, 60))
            .unwrap();
        agent.start(1, 1000, |r| p.sample_initial(r)).unwrap();
        let d = agent.decide(&p, &mut NoTicks).unwrap();
        assert_eq!(d.stats.arena_full, 0);
        let tree = agent.tree();
        let edge = tree
            .edges_of(NodeId::ROOT)
            .max_by_key(|(_, e)| e.visits)
            .unwrap()
            .0;
        let child = tree
            .children_of(edge)
            .max_by_key(|(_, n)| n.visits)
            .unwrap()
            .0;
        let mut dst = Box::new(tree.clone());
        let kept = tree.reroot_into(child, &mut dst).unwrap();
        // The in-place re-root keeps the same subtree while the free tail holds it: at 1 000
        // simulations; at 10 000 the tree fills 14 855 of the 16 384 nodes, the tail holds
        // 1 529, and the copy is cut to leaves there (docs/design.md).
        let mut in_place = Box::new(tree.clone());
        let r = in_place.reroot(child).unwrap();
        let tail = 16384 - tree.nodes_used();
        if kept.nodes <= tail {
            assert_eq!(
                (r.nodes, r.edges, r.truncated),
                (kept.nodes, kept.edges, false)
            );
        } else {
            assert!(r.truncated && r.nodes <= tail, "{r:?}, tail {tail}");
        }
        lines.push(format!(
            "reroot after {sims} simulations: tree {} nodes, kept {} nodes, {} edges",
            tree.nodes_used(),
            kept.nodes,
            kept.edges
        ));
    }
    let head: Vec<&str> = committed.lines().take(2).collect();
    assert_eq!(
        head, lines,
        "results/frontier/reroot.txt is stale: bash results/frontier/reroot.sh"
    );
    for sims in [1000, 10000] {
        for v in ["in_place", "into"] {
            let prefix = format!("{v:<9} {sims:>6} simulations: median ");
            let line = committed
                .lines()
                .find(|l| l.starts_with(&prefix))
                .unwrap_or_else(|| panic!("reroot.txt has no line for {v} at {sims}"));
            let us: f64 = line[prefix.len()..]
                .trim_end_matches(" us")
                .parse()
                .unwrap();
            assert!(us > 0.0, "{line}");
        }
    }
}
