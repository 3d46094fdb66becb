//! Study results do not depend on the number of worker threads.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

fn returns(threads: usize, dir: &std::path::Path) -> Vec<f64> {
    let out = dir.join(format!("t{threads}.json"));
    let status = Command::new(env!("CARGO_BIN_EXE_shm-sim"))
        .args([
            "rocksample-classic",
            "--trials",
            "6",
            "--sims",
            "150",
            "--seed",
            "42",
        ])
        .args([
            "--threads",
            &threads.to_string(),
            "--json",
            out.to_str().unwrap(),
        ])
        .status()
        .unwrap();
    assert!(status.success());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    v[0]["returns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn same_results_with_one_or_two_threads() {
    let dir = std::env::temp_dir().join(format!("shm-threads-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let one = returns(1, &dir);
    let two = returns(2, &dir);
    assert_eq!(one.len(), 6);
    assert_eq!(one, two);
}
