//! `shm-sim cuprite-sweep` end to end on a tiny sweep: every level trains a valid model blob,
//! runs the study, and the summary applies the pre-registered paper-matched rule.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use shm_scenarios::cuprite::CupriteModel;
use std::process::Command;

fn sweep(dir: &std::path::Path, divisors: &str, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_shm-sim"))
        .args(["cuprite-sweep", "--snr-divisors", divisors])
        .args(["--trials", "2", "--sims", "40", "--mc-samples", "400"])
        .args(["--results", dir.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn tiny_sweep_writes_every_level_and_picks_the_nearest_pspiel() {
    let dir = std::env::temp_dir().join(format!("shm-sweep-{}", std::process::id()));
    let out = sweep(&dir, "1,2000", &["--no-extend", "--threads", "2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("sweep.json")).unwrap()).unwrap();
    let levels = v["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2, "--no-extend runs exactly the given levels");
    let pspiel: Vec<f64> = levels
        .iter()
        .map(|l| {
            l["planners"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p["planner"] == "pSPIEL")
                .unwrap()["ig"]["mean"]
                .as_f64()
                .unwrap()
        })
        .collect();
    let nearest = if (pspiel[0] - 0.305).abs() <= (pspiel[1] - 0.305).abs() {
        0
    } else {
        1
    };
    assert_eq!(v["paper_matched"].as_u64(), Some(nearest));
    // A far weaker sensor classifies worse at the rock.
    let correct = |i: usize| levels[i]["chlorite_correct_at_rock"].as_f64().unwrap();
    assert!(correct(1) < correct(0), "{} !< {}", correct(1), correct(0));
    for f in ["f1", "f2000"] {
        let blob = std::fs::read(dir.join(f).join("model.bin")).unwrap();
        CupriteModel::from_blob(&blob).unwrap();
        assert!(dir.join(f).join("table.json").exists());
        assert!(dir.join(f).join("train.md").exists());
    }
    let svg = std::fs::read_to_string(dir.join("sweep.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(std::fs::read_to_string(dir.join("sweep.md"))
        .unwrap()
        .contains("paper-matched level"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn refuses_a_non_positive_divisor() {
    let dir = std::env::temp_dir().join(format!("shm-sweep-bad-{}", std::process::id()));
    let out = sweep(&dir, "1,0", &[]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("positive"));
}
