//! `results/anytime/`, its 1 000-episode re-runs `results/anytime/e1000/`, its selections
//! on other episodes and its RS(11,11) runs (`docs/frontier.md`, "Large budgets"): every
//! committed run is what its own settings produce now (the first episodes of each re-run,
//! returns compared exactly), and every paired table is what `shm-sim paired` computes from
//! the committed runs.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::{read_json, root, shm_sim, tmp};
use serde_json::Value;

/// Episodes re-run of a committed run: fewer for the dearer budgets.
fn rerun_trials(sims: u64) -> usize {
    match sims {
        0..=8_000 => 4,
        8_001..=40_000 => 2,
        _ => 1,
    }
}

/// The directories of committed runs: the 500-episode study, its 1 000-episode re-runs, the
/// choices of the un-pruning count and of the rollout's leaf (seed 2), and the threshold 24
/// on RS(11,11).
const DIRS: [&str; 5] = [
    "",
    "e1000/",
    "unprune-selection/",
    "leaf-selection/",
    "rs1111/",
];

/// The committed files of `DIRS` whose names start (`paired`) or do not start with `paired`,
/// as paths below `results/anytime`, sorted.
fn files(paired: bool) -> Vec<String> {
    let mut files = Vec::new();
    for d in DIRS {
        let Ok(entries) = std::fs::read_dir(root().join("results/anytime").join(d)) else {
            continue;
        };
        for e in entries {
            let n = e.unwrap().file_name().to_string_lossy().into_owned();
            if n.ends_with(".json") && n.starts_with("paired") == paired {
                files.push(format!("{d}{n}"));
            }
        }
    }
    files.sort();
    files
}

/// The committed run files (`<name>-<sims>.json` and `rs1515-*.json`), sorted.
fn run_files() -> Vec<String> {
    files(false)
}

/// The `rocksample-classic` flags that replay `row` (one summary of a committed file) for its
/// first `k` episodes into `json`.
fn replay_args(row: &Value, k: usize, json: &std::path::Path) -> Vec<String> {
    let s = &row["settings"];
    let instance = row["instance"].as_str().unwrap();
    let mut args: Vec<String> = vec!["rocksample-classic".into()];
    match instance {
        "RS(7,8)" => args.extend(["--instance".into(), "7x8".into()]),
        "RS(11,11)" => args.extend(["--instance".into(), "11x11".into()]),
        "RS(15,15)" => args.extend(["--instance".into(), "15x15".into()]),
        path => args.extend(["--instances".into(), path.into()]),
    }
    let flag = |name: &str, v: &Value| {
        let text = match v {
            Value::String(t) => t.clone(),
            other => other.to_string(),
        };
        [format!("--{name}"), text]
    };
    for (name, key) in [
        ("depth", "depth"),
        ("particles", "particles"),
        ("ucb-c", "ucb_c"),
        ("rollout-random", "rollout_random"),
        ("rollout-confidence", "rollout_confidence"),
        ("tree-prior", "tree_prior"),
        ("max-steps", "max_steps"),
    ] {
        args.extend(flag(name, &s[key]));
    }
    // Absent from every run made before the option: the full rollout.
    if let Some(l) = s.get("rollout_leaf").filter(|v| !v.is_null()) {
        args.extend(flag("rollout-leaf", l));
    }
    args.extend(flag("seed", &row["seed"]));
    args.extend(flag("sims", &row["sims"]));
    args.extend([
        "--trials".into(),
        k.to_string(),
        "--threads".into(),
        "1".into(),
        "--json".into(),
        json.display().to_string(),
    ]);
    args
}

fn returns(v: &Value) -> Vec<f64> {
    v["returns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn every_committed_run_is_what_its_settings_produce() {
    let files = run_files();
    assert!(
        files.len() >= 20,
        "only {} runs in results/anytime",
        files.len()
    );
    let out = tmp("anytime");
    // Two replays at a time (the machine's two cores; each replay takes one thread), in
    // a fixed split of the sorted list, so a failure names the same files whatever the timing.
    let stale: Vec<String> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..2)
            .map(|w| {
                let (files, out) = (&files, &out);
                scope.spawn(move || {
                    files
                        .iter()
                        .skip(w)
                        .step_by(2)
                        .filter_map(|f| replay_stale(f, out))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut stale: Vec<String> = workers
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect();
        stale.sort();
        stale
    });
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        stale.is_empty(),
        "re-runs differ (regenerate with results/anytime/run.sh):\n{}",
        stale.join("\n")
    );
}

/// Re-runs the first episodes of the committed run `f` (below `results/anytime`) into `out`;
/// `Some` with what differs when they are not the committed returns.
fn replay_stale(f: &str, out: &std::path::Path) -> Option<String> {
    let rows = read_json(&root().join("results/anytime").join(f));
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 1, "{f}: one budget per file");
    let row = &rows[0];
    let committed = returns(row);
    assert_eq!(
        committed.len() as u64,
        row["trials"].as_u64().unwrap(),
        "{f}"
    );
    if let Some(stem) = f.strip_suffix(".json").and_then(|s| s.rsplit_once('-')) {
        if let Ok(sims) = stem.1.parse::<u64>() {
            assert_eq!(row["sims"].as_u64(), Some(sims), "{f}: the name's budget");
        }
    }
    let k = rerun_trials(row["sims"].as_u64().unwrap()).min(committed.len());
    let json = out.join(f.replace('/', "-"));
    shm_sim(&replay_args(row, k, &json));
    let again = returns(&read_json(&json)[0]);
    (again != committed[..k]).then(|| {
        format!(
            "results/anytime/{f}: the first {k} returns are {again:?}, committed {:?}",
            &committed[..k]
        )
    })
}

#[test]
fn every_paired_table_is_what_paired_computes_from_the_committed_runs() {
    let dir = root().join("results/anytime");
    let tables = files(true);
    assert!(tables.len() >= 4, "only {} paired tables", tables.len());
    let out = tmp("anytime-paired");
    for t in &tables {
        let committed = read_json(&dir.join(t));
        let mut args: Vec<String> = vec![
            "paired".into(),
            "--base".into(),
            committed["base"].as_str().unwrap().into(),
        ];
        for c in committed["comparisons"].as_array().unwrap() {
            args.push(c["run"].as_str().unwrap().into());
        }
        let json = out.join(t.replace('/', "-"));
        args.extend(["--json".into(), json.display().to_string()]);
        shm_sim(&args);
        assert_eq!(
            read_json(&json),
            committed,
            "results/anytime/{t} is not what `shm-sim paired` computes from the committed runs"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
