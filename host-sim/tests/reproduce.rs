//! The reproduction check: re-runs a small deterministic slice of every committed study with
//! the committed settings, through the real `shm-sim` binary, and requires the per-episode
//! records to be bit-identical to the committed raw files (timings excluded: they depend on the
//! machine and its load).
//!
//! * Table I (`results/rocksample/raw.json`) and its companion `results/rocksample/dims-20-40/`:
//!   the first trials of every configuration, with the file's own `settings` block.
//! * Standard RockSample (`results/rocksample-classic/`): every `.json` there must be written by
//!   a line of `run.sh`; that line is re-run for each of the file's rows (simulation counts) on
//!   the first episodes, whose discounted returns must equal the file's `returns`.
//! * The branching × descent ablation (`results/rocksample/ablation/`, with its tuning sweep in
//!   `tuning/*/`, and `cont-tuned/`): the first trials of every configuration and column, from each file's
//!   `settings` block.
//! * Cuprite Table II (`results/cuprite/`, `mixed/` and every level of `snr-sweep/`): the
//!   command recorded in each `table.json` is re-run on the first trials, whose per-trial
//!   records must equal the committed ones.
//!
//! A trial's random streams depend only on the run seed and the trial index, so `--trials k`
//! runs exactly trials 0..k of the committed run. Everything is written to a temporary
//! directory, never into `results/`. A change that moves any committed result fails here until
//! the results are regenerated and committed.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::support::{read_json, root, shm_sim, tmp};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// `v` without the fields that are timings.
fn strip(v: &Value, timing: &[&str]) -> Value {
    let mut v = v.clone();
    if let Some(o) = v.as_object_mut() {
        for k in timing {
            o.remove(*k);
        }
    }
    v
}

/// Asserts two lists of records are identical, naming the first difference.
fn same_records(what: &str, committed: &[Value], rerun: &[Value]) {
    assert_eq!(
        committed.len(),
        rerun.len(),
        "{what}: {} committed records against {} re-run",
        committed.len(),
        rerun.len()
    );
    for (c, r) in committed.iter().zip(rerun) {
        assert_eq!(
            c, r,
            "{what}: a re-run record differs from the committed one; regenerate and commit the \
             results if the change is intended"
        );
    }
}

/// Trials of each extended-RockSample configuration re-run.
const TABLE_TRIALS: u64 = 2;
const ROCKSAMPLE_TIMING: [&str; 3] = ["plan_seconds", "max_step_seconds", "cpu_seconds"];

fn check_rocksample_raw(rel: &str) {
    check_raw(rel, "rocksample");
}

/// The `--columns` value of an ablation planner name.
fn column(planner: &str) -> &'static str {
    match planner {
        "SHM" => "shm",
        "SHM-P" => "shm-p",
        "CONT-C" => "cont-c",
        "CONT" => "cont",
        p => panic!("unknown planner {p}"),
    }
}

/// Re-runs `shm-sim SUBCOMMAND` on the first trials of the raw file in `rel` with its settings
/// block and its maps, dimensions (and, for the ablation, columns).
fn check_raw(rel: &str, subcommand: &str) {
    let file = root().join(rel);
    let raw = read_json(&file.join("raw.json"));
    let s = &raw["settings"];
    let records = raw["records"].as_array().unwrap();
    let mut maps: Vec<String> = Vec::new();
    let mut dims: Vec<u64> = Vec::new();
    for r in records {
        let m = r["map"].as_str().unwrap().to_string();
        if !maps.contains(&m) {
            maps.push(m);
        }
        let d = r["dim"].as_u64().unwrap();
        if !dims.contains(&d) {
            dims.push(d);
        }
    }
    let k = TABLE_TRIALS.min(s["trials"].as_u64().unwrap());
    let out = tmp(&rel.replace('/', "-"));
    let flag = |name: &str, key: &str| [format!("--{name}"), s[key].to_string()];
    let mut args = vec![subcommand.to_string(), "--trials".into(), k.to_string()];
    if subcommand == "rocksample-ablation" {
        let mut cols: Vec<&str> = Vec::new();
        for r in records {
            let c = column(r["planner"].as_str().unwrap());
            if !cols.contains(&c) {
                cols.push(c);
            }
        }
        args.extend(["--columns".into(), cols.join(",")]);
    }
    for (name, key) in [
        ("seed", "seed"),
        ("sims", "sims"),
        ("depth", "depth"),
        ("particles", "particles"),
        ("node-particles", "node_particles"),
        ("ucb-c", "ucb_c"),
        ("epsilon", "epsilon"),
        ("k-o", "k_o"),
        ("alpha-o", "alpha_o"),
        ("max-steps", "max_steps"),
    ] {
        args.extend(flag(name, key));
    }
    let list = |v: Vec<String>| v.join(",");
    args.extend([
        "--maps".into(),
        list(maps),
        "--dims".into(),
        list(dims.iter().map(u64::to_string).collect()),
        "--threads".into(),
        "1".into(),
        "--out".into(),
        out.display().to_string(),
    ]);
    shm_sim(&args);
    let rerun = read_json(&out.join("raw.json"));
    let mut expect_settings = s.clone();
    expect_settings["trials"] = Value::from(k);
    assert_eq!(rerun["settings"], expect_settings, "{rel}: settings");
    let committed: Vec<Value> = records
        .iter()
        .filter(|r| r["trial"].as_u64().unwrap() < k)
        .map(|r| strip(r, &ROCKSAMPLE_TIMING))
        .collect();
    let again: Vec<Value> = rerun["records"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| strip(r, &ROCKSAMPLE_TIMING))
        .collect();
    same_records(rel, &committed, &again);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn table_one_reproduces() {
    check_rocksample_raw("results/rocksample");
}

#[test]
fn table_one_dims_20_40_reproduce() {
    check_rocksample_raw("results/rocksample/dims-20-40");
}

#[test]
fn ablation_and_its_tuning_reproduce() {
    let base = "results/rocksample/ablation";
    check_raw(base, "rocksample-ablation");
    let mut tuning: Vec<String> = std::fs::read_dir(root().join(base).join("tuning"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("raw.json").exists())
        .map(|p| format!("{base}/tuning/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    tuning.sort();
    assert!(!tuning.is_empty(), "no tuning raw file");
    let tuned = format!("{base}/cont-tuned");
    if root().join(&tuned).join("raw.json").exists() {
        tuning.push(tuned);
    }
    for t in &tuning {
        check_raw(t, "rocksample-ablation");
    }
}

/// Episodes re-run for a row of the classic sweep: more for cheap rows.
fn classic_trials(sims: u64) -> usize {
    (10_000 / sims.max(1)).clamp(1, 3) as usize
}

#[test]
fn classic_sweep_reproduces() {
    let dir = root().join("results/rocksample-classic");
    let script = std::fs::read_to_string(dir.join("run.sh")).unwrap();
    // Each `shm-sim rocksample-classic ... --json $out/NAME.json` line, by NAME.
    let mut lines: Vec<(String, Vec<String>)> = Vec::new();
    for line in script.lines() {
        let cmd = line.split('|').next().unwrap_or("");
        let toks: Vec<String> = cmd.split_whitespace().map(str::to_string).collect();
        if toks.first().map(String::as_str) != Some("$sim") {
            continue;
        }
        let i = toks.iter().position(|t| t == "--json").unwrap();
        let name = toks[i + 1].trim_start_matches("$out/").to_string();
        lines.push((name, toks[1..].to_vec()));
    }
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    let out = tmp("classic");
    let mut stale: Vec<String> = Vec::new();
    for f in &files {
        let (_, cmd) = lines.iter().find(|(n, _)| n == f).unwrap_or_else(|| {
            panic!("results/rocksample-classic/{f}: no line of run.sh writes it")
        });
        let value = |flag: &str| {
            cmd.iter()
                .position(|t| t == flag)
                .map(|i| cmd[i + 1].clone())
        };
        let rows = read_json(&dir.join(f));
        let rows = rows.as_array().unwrap();
        let sims_in_script: Vec<u64> = value("--sims")
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        let rows_sims: Vec<u64> = rows.iter().map(|r| r["sims"].as_u64().unwrap()).collect();
        assert_eq!(rows_sims, sims_in_script, "{f}: rows against run.sh --sims");
        for row in rows {
            let sims = row["sims"].as_u64().unwrap();
            let returns: Vec<f64> = row["returns"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let trials: usize = value("--trials").unwrap().parse().unwrap();
            assert_eq!(
                returns.len(),
                trials,
                "{f} at {sims}: episodes against run.sh --trials"
            );
            assert_eq!(row["trials"].as_u64(), Some(trials as u64));
            let mean = returns.iter().sum::<f64>() / returns.len() as f64;
            assert!(
                (mean - row["discounted_return"]["mean"].as_f64().unwrap()).abs() < 1e-9,
                "{f} at {sims}: the mean is not the mean of the returns"
            );
            let k = classic_trials(sims).min(trials);
            // `rs1111.json` at 5000 simulations re-runs into `rs1111-5000.json` (an output must end
            // in .json).
            let stem = f.strip_suffix(".json").unwrap_or(f);
            let json = out.join(format!("{stem}-{sims}.json"));
            let mut args: Vec<String> = Vec::new();
            let mut it = cmd.iter();
            while let Some(t) = it.next() {
                match t.as_str() {
                    "--trials" | "--sims" | "--json" | "--threads" => {
                        it.next();
                    }
                    _ => args.push(t.clone()),
                }
            }
            args.extend([
                "--trials".into(),
                k.to_string(),
                "--sims".into(),
                sims.to_string(),
                "--threads".into(),
                "1".into(),
                "--json".into(),
                json.display().to_string(),
            ]);
            shm_sim(&args);
            let again = read_json(&json);
            let again: Vec<f64> = again[0]["returns"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            if again != returns[..k] {
                stale.push(format!(
                    "results/rocksample-classic/{f} at {sims} simulations: the first {k} returns \
                     are {again:?}, committed {:?}",
                    &returns[..k]
                ));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(
        stale.is_empty(),
        "re-runs differ from the committed files (regenerate and commit the results if the \
         change is intended):\n{}",
        stale.join("\n")
    );
}

/// Trials of each Cuprite study re-run.
const CUPRITE_TRIALS: u64 = 2;

fn check_cuprite(table: &Path) {
    let committed = read_json(table);
    let cmd: Vec<String> = committed["command"]
        .as_str()
        .unwrap()
        .split_whitespace()
        .map(str::to_string)
        .collect();
    assert_eq!(
        cmd.get(1).map(String::as_str),
        Some("cuprite"),
        "{}",
        table.display()
    );
    let k = CUPRITE_TRIALS.min(committed["trials"].as_u64().unwrap());
    let out = tmp(&format!(
        "cuprite-{}",
        table
            .parent()
            .unwrap()
            .file_name()
            .unwrap()
            .to_string_lossy()
    ));
    let mut args: Vec<String> = Vec::new();
    let mut it = cmd[1..].iter();
    while let Some(t) = it.next() {
        match t.as_str() {
            "--trials" | "--results" | "--threads" => {
                it.next();
            }
            _ => args.push(t.clone()),
        }
    }
    args.extend([
        "--trials".into(),
        k.to_string(),
        "--threads".into(),
        "1".into(),
        "--results".into(),
        out.display().to_string(),
    ]);
    shm_sim(&args);
    let again = read_json(&out.join("table.json"));
    let pick = |v: &Value| -> Vec<Value> {
        let mut v: Vec<Value> = v["per_trial"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["trial"].as_u64().unwrap() < k)
            .map(|r| strip(r, &["step_ms"]))
            .collect();
        v.sort_by_key(|r| (r["trial"].as_u64(), r["planner"].to_string()));
        v
    };
    same_records(
        &table.display().to_string(),
        &pick(&committed),
        &pick(&again),
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn cuprite_tables_reproduce() {
    let base = root().join("results/cuprite");
    let mut tables = vec![base.join("table.json"), base.join("mixed/table.json")];
    let mut levels: Vec<PathBuf> = std::fs::read_dir(base.join("snr-sweep"))
        .unwrap()
        .map(|e| e.unwrap().path().join("table.json"))
        .filter(|p| p.exists())
        .collect();
    levels.sort();
    assert!(!levels.is_empty(), "no snr-sweep level has a table.json");
    tables.extend(levels);
    for t in &tables {
        check_cuprite(t);
    }
}

/// The frontier (`results/frontier/*/frontier.json`): every file's command in `run.sh` is
/// re-run on its first episodes, and their returns must equal the first of each point's
/// committed `returns`, bit for bit.
#[test]
fn frontier_reproduces() {
    const EPISODES: usize = 3;
    let dir = root().join("results/frontier");
    let script = std::fs::read_to_string(dir.join("run.sh")).unwrap();
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let sub = entry.unwrap().path();
        let json = sub.join("frontier.json");
        if !json.exists() {
            continue;
        }
        let name = sub.file_name().unwrap().to_string_lossy().to_string();
        let line = script
            .lines()
            .find(|l| l.ends_with(&format!("--out results/frontier/{name}")))
            .unwrap_or_else(|| panic!("run.sh has no command for results/frontier/{name}"));
        // The committed command on its first episodes, into a temporary directory.
        let mut args: Vec<String> = Vec::new();
        let mut words = line.split_whitespace().skip_while(|w| *w != "frontier");
        while let Some(w) = words.next() {
            match w {
                "--trials" | "--ext-trials" | "--out" => {
                    words.next();
                }
                _ => args.push(w.to_string()),
            }
        }
        let out = tmp(&format!("frontier-{name}"));
        for flag in ["--trials", "--ext-trials"] {
            args.extend([flag.into(), EPISODES.to_string()]);
        }
        args.extend(["--out".into(), out.to_string_lossy().to_string()]);
        shm_sim(&args);
        let committed = read_json(&json);
        let rerun = read_json(&out.join("frontier.json"));
        let (want, got) = (committed.as_array().unwrap(), rerun.as_array().unwrap());
        assert_eq!(got.len(), want.len(), "{name}: points");
        for (g, w) in got.iter().zip(want) {
            for k in ["problem", "planner", "sims", "reuse"] {
                assert_eq!(g[k], w[k], "{name}: {k}");
            }
            let w_returns = w["returns"].as_array().unwrap();
            assert_eq!(
                g["returns"].as_array().unwrap()[..],
                w_returns[..EPISODES],
                "{name}: {} {} at {} simulations",
                w["problem"],
                w["planner"],
                w["sims"]
            );
        }
        checked += 1;
    }
    assert!(checked >= 4, "only {checked} frontier files found");
}
