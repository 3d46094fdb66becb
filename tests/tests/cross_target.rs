//! The same seeds on the host, on Cortex-M4F (QEMU mps2-an386), on RV32IMAC and on RV64GC (QEMU
//! virt) give the same actions and the same belief digests, step by step.
//!
//! The host side runs `shm_missions::configs::run_by_name`, the very episode loop, digest and trace
//! formatting the firmware runs; the firmware side is `cargo run --release -p fw-example
//! --target <triple> --bin fw-<config>`, i.e. through the QEMU runners of `.cargo/config.toml`.
//! Every INIT, STEP, EPISODE and RESTART line must match exactly once the firmware's ` instr=N`
//! and ` upd=M` fields are removed, and the checkpoint-and-restart check must report the
//! restored run identical to the uninterrupted one. The firmware traces are kept in `<target dir>/fw-traces/<triple>/fw-<config>.txt`
//! for `memory-budget --traces`.
//!
//! The firmware half (21 release builds and 21 QEMU runs, about 8 minutes here) runs only with
//! `FW_REQUIRE_QEMU=1`, as `.ci/firmware` (its own CI step) and `cargo budget`'s instructions
//! ask; there a missing QEMU fails. Without it the README's test command checks the host half
//! (the trace shape and the restored run) and says that the firmware half was not run.
//! `FW_CONFIGS=rs78,ext78` restricts the configurations, `FW_TARGETS=riscv64gc-unknown-none-elf`
//! the targets.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use shm_tests::{cargo, target_dir, workspace};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

const TARGETS: [(&str, &str); 3] = [
    ("thumbv7em-none-eabihf", "qemu-system-arm"),
    ("riscv32imac-unknown-none-elf", "qemu-system-riscv32"),
    ("riscv64gc-unknown-none-elf", "qemu-system-riscv64"),
];

/// The targets to run: all of [`TARGETS`], or those `FW_TARGETS` (comma-separated triples)
/// names.
fn targets() -> Vec<(&'static str, &'static str)> {
    let chosen = std::env::var("FW_TARGETS").ok();
    TARGETS
        .iter()
        .filter(|(t, _)| {
            chosen
                .as_deref()
                .is_none_or(|list| list.split(',').any(|c| c.trim() == *t))
        })
        .copied()
        .collect()
}

fn have(prog: &str) -> bool {
    Command::new(prog)
        .arg("--version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

fn require_qemu() -> bool {
    std::env::var("FW_REQUIRE_QEMU").is_ok_and(|v| v == "1")
}

fn selected(cfg: &str) -> bool {
    match std::env::var("FW_CONFIGS") {
        Ok(list) => list.split(',').any(|c| c.trim() == cfg),
        Err(_) => true,
    }
}

/// Builds every firmware binary for `triple` once per test process.
fn build(triple: &str) -> Result<(), String> {
    type Builds = Vec<(String, Result<(), String>)>;
    static BUILT: OnceLock<Mutex<Builds>> = OnceLock::new();
    let cell = BUILT.get_or_init(|| Mutex::new(Vec::new()));
    let mut done = cell.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, r)) = done.iter().find(|(t, _)| t == triple) {
        return r.clone();
    }
    let out = Command::new(cargo())
        .current_dir(workspace())
        .args([
            "build",
            "--release",
            "-p",
            "fw-example",
            "--bins",
            "--target",
            triple,
        ])
        .output();
    let r = match out {
        Ok(o) if o.status.success() => Ok(()),
        Ok(o) => Err(format!(
            "firmware build for {triple} failed:\n{}",
            String::from_utf8_lossy(&o.stderr)
        )),
        Err(e) => Err(format!("cannot run cargo: {e}")),
    };
    done.push((triple.to_string(), r.clone()));
    r
}

fn host_trace(cfg: &'static str) -> Vec<String> {
    let h = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let mut lines = Vec::new();
            let ok = shm_missions::configs::run_by_name(cfg, 20, &mut |l| {
                lines.push(l.as_str().to_string())
            });
            (ok, lines)
        })
        .expect("spawn host run");
    let (ok, lines) = h.join().expect("host run panicked");
    assert_eq!(
        ok,
        Some(true),
        "host run of {cfg} failed or unknown configuration"
    );
    lines
}

/// The firmware-only fields: instructions of the planning step, of the belief update, of
/// saving the recovery checkpoint, of the longest simulation and of the search loop.
const FIRMWARE_ONLY: [&str; 5] = [" instr=", " upd=", " ckpt=", " sim=", " search="];

fn comparable(text: &str) -> Vec<String> {
    text.lines()
        .map(str::trim)
        .filter(|l| {
            ["INIT ", "STEP ", "EPISODE ", "RESTART "]
                .iter()
                .any(|p| l.starts_with(p))
        })
        .map(|l| {
            let mut l = l.to_string();
            for key in FIRMWARE_ONLY {
                if let Some(i) = l.find(key) {
                    let rest = &l[i + key.len()..];
                    let end = rest.find(' ').map(|j| i + key.len() + j).unwrap_or(l.len());
                    l = format!("{}{}", &l[..i], &l[end..]);
                }
            }
            l
        })
        .collect()
}

fn firmware_trace(triple: &str, cfg: &str) -> Result<String, String> {
    build(triple)?;
    let bin = format!("fw-{cfg}");
    let out = Command::new(cargo())
        .current_dir(workspace())
        .args([
            "run",
            "--release",
            "-q",
            "-p",
            "fw-example",
            "--target",
            triple,
            "--bin",
            &bin,
        ])
        .stdin(std::process::Stdio::null())
        .output()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let dir = target_dir().join("fw-traces").join(triple);
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(dir.join(format!("{bin}.txt")), &text);
    if !out.status.success() {
        return Err(format!(
            "{bin} on {triple} exited with {}; stderr:\n{}\nlast output:\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr),
            text.lines().rev().take(5).collect::<Vec<_>>().join("\n")
        ));
    }
    if !text
        .lines()
        .any(|l| l.starts_with("RESULT ") && l.contains(" ok=1"))
    {
        return Err(format!("{bin} on {triple} did not report RESULT ok=1"));
    }
    Ok(text)
}

fn check(cfg: &'static str) {
    if !selected(cfg) {
        eprintln!("cross_target {cfg}: not in FW_CONFIGS, skipped");
        return;
    }
    let host = host_trace(cfg);
    let steps = host.iter().filter(|l| l.starts_with("STEP ")).count();
    let episodes = host.iter().filter(|l| l.starts_with("EPISODE ")).count();
    assert_eq!(episodes, 20, "{cfg}: expected 20 episodes on the host");
    assert!(steps >= 20, "{cfg}: too few steps");
    let restart: Vec<&String> = host.iter().filter(|l| l.starts_with("RESTART ")).collect();
    assert!(
        restart.len() == 1 && restart[0].ends_with(" identical=1"),
        "{cfg}: the restored run must repeat the uninterrupted one: {restart:?}"
    );
    if !require_qemu() {
        eprintln!(
            "cross_target {cfg}: host half checked; the firmware half runs with FW_REQUIRE_QEMU=1 \
             (bash .ci/firmware)"
        );
        return;
    }
    let targets = targets();
    assert!(
        !targets.is_empty(),
        "FW_TARGETS names none of the targets {TARGETS:?}"
    );
    let missing: Vec<&str> = targets
        .iter()
        .filter(|(_, q)| !have(q))
        .map(|(_, q)| *q)
        .collect();
    if !missing.is_empty() {
        let msg = format!(
            "cross_target {cfg}: SKIPPED the firmware half: {missing:?} not found \
             (apt-get install -y --no-install-recommends qemu-system-arm qemu-system-misc)"
        );
        assert!(!require_qemu(), "{msg} (required with FW_REQUIRE_QEMU=1)");
        eprintln!("{msg}");
        return;
    }
    // The targets in parallel: each QEMU is single-threaded.
    let results: Vec<(&str, Result<String, String>)> = std::thread::scope(|s| {
        let hs: Vec<_> = targets
            .iter()
            .map(|(t, _)| (*t, s.spawn(move || firmware_trace(t, cfg))))
            .collect();
        hs.into_iter()
            .map(|(t, h)| {
                (
                    t,
                    h.join()
                        .unwrap_or_else(|_| Err("runner thread panicked".into())),
                )
            })
            .collect()
    });
    for (triple, r) in results {
        let text = r.unwrap_or_else(|e| panic!("{e}"));
        let fw = comparable(&text);
        for (i, (h, f)) in host.iter().zip(fw.iter()).enumerate() {
            assert_eq!(h, f, "{cfg}: host and {triple} differ at trace line {i}");
        }
        assert_eq!(
            host.len(),
            fw.len(),
            "{cfg}: host and {triple} traces differ in length"
        );
        eprintln!("cross_target {cfg}: host == {triple} over {episodes} episodes, {steps} steps");
    }
}

#[test]
fn rs78_identical_on_host_cortex_m4f_and_riscv() {
    check("rs78");
}

#[test]
fn ext78_identical_on_host_cortex_m4f_and_riscv() {
    check("ext78");
}

#[test]
fn ext1515_identical_on_host_cortex_m4f_and_riscv() {
    check("ext1515");
}

#[test]
fn cuprite_identical_on_host_cortex_m4f_and_riscv() {
    check("cuprite");
}

#[test]
fn ext78fx_identical_on_host_cortex_m4f_and_riscv() {
    check("ext78fx");
}

#[test]
fn ext1515fx_identical_on_host_cortex_m4f_and_riscv() {
    check("ext1515fx");
}

#[test]
fn vent_identical_on_host_cortex_m4f_and_riscv() {
    check("vent");
}

#[test]
fn instr_field_is_stripped() {
    let t = "STEP cfg=x ep=0 t=0 a=1 digest=0x1 full=0 instr=12345 upd=678\nEPISODE cfg=x\nFW x\n\
             RESTART cfg=x ep=0 at=10 identical=1\n";
    assert_eq!(
        comparable(t),
        vec![
            "STEP cfg=x ep=0 t=0 a=1 digest=0x1 full=0",
            "EPISODE cfg=x",
            "RESTART cfg=x ep=0 at=10 identical=1"
        ]
    );
}
