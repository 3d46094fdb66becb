//! `shm-sim frontier --shard i/n` and `frontier-merge` against the real binary: three shards of a
//! small sweep merge to the unsharded run's `points.jsonl`, byte for byte, and its returns; a
//! Slurm array task picks the same shard as the flag; more shards than points are refused.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_shm-sim");

fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("shm-frontier-shards-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(cwd: &Path, extra: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(BIN);
    c.current_dir(cwd);
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
    ] {
        c.env_remove(v);
    }
    c.envs(env.iter().copied());
    c.args(extra).output().unwrap()
}

const SWEEP: [&str; 9] = [
    "frontier",
    "--problems",
    "rs78",
    "--planners",
    "shm",
    "--sims",
    "20,40,60",
    "--trials",
    "3",
];

fn sweep(cwd: &Path, more: &[&str], env: &[(&str, &str)]) -> Output {
    let args: Vec<&str> = SWEEP.iter().chain(more).copied().collect();
    let o = run(cwd, &args, env);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

#[test]
fn shards_of_a_sweep_merge_to_the_unsharded_points() {
    let d = scratch();
    sweep(&d, &["--out", "whole"], &[]);
    for i in 1..=3 {
        let s = format!("{i}/3");
        sweep(&d, &["--shard", &s, "--out", "sh"], &[]);
    }
    let o = run(&d, &["frontier-merge", "sh", "--out", "merged"], &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |p: &str| std::fs::read(d.join(p)).unwrap();
    assert_eq!(read("merged/points.jsonl"), read("whole/points.jsonl"));
    let returns = |p: &str| -> Vec<serde_json::Value> {
        let v: Vec<serde_json::Value> = serde_json::from_slice(&read(p)).unwrap();
        v.into_iter().map(|x| x["returns"].clone()).collect()
    };
    assert_eq!(
        returns("merged/frontier.json"),
        returns("whole/frontier.json")
    );
    // The Slurm array's task 2 of 3 is shard 2/3.
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "3"),
    ];
    sweep(&d, &["--out", "slurm"], &slurm);
    assert_eq!(
        read("slurm/shard-2-of-3.shard"),
        read("sh/shard-2-of-3.shard")
    );
    // Four shards of three points: refused before any work.
    let args: Vec<&str> = SWEEP
        .iter()
        .copied()
        .chain(["--shard", "4/4", "--out", "four"])
        .collect();
    let o = run(&d, &args, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("4 shards of 3 points"));
    assert!(!d.join("four").exists());
    let _ = std::fs::remove_dir_all(&d);
}
