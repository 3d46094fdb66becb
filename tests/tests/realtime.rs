//! The planner beside hard real-time work (`fw-example/src/bin/rtic.rs`, RTIC 2 on the
//! Cortex-M4F under QEMU `mps2-an386`): the 1 kHz control task meets its deadline in every
//! period, with the planner idle and while it plans; planning beside it delays it by no more
//! than the one global critical section on the planner's side; preemption changes no decision
//! (the planner's trace equals the host's, step for step, over the 20 seeds of ext78); and the
//! figures equal the committed `results/realtime/summary.txt`.
//!
//! Like the firmware half of `cross_target.rs`, this runs only with `FW_REQUIRE_QEMU=1` (as
//! `.ci/firmware` sets it); `REALTIME_BLESS=1` rewrites the committed summary.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use shm_tests::{cargo, target_dir, workspace};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// The longest stretch with interrupts off on the planner's side: the instruction counter's
/// read on its slowest path (eight looks at SysTick, `shm_boards::systick::MAX_LOOKS`), about
/// 90 instructions in the disassembly, rounded up to whole timer ticks.
const CRITICAL_SECTION_TICKS: u64 = 3;

/// Runs a firmware binary under QEMU (the runner of `.cargo/config.toml`) and returns its
/// output; `features` and its own target directory for the RTIC build, whose features differ.
fn run_firmware(bin: &str, features: Option<&str>, tdir: &Path) -> String {
    let mut c = Command::new(cargo());
    c.current_dir(workspace())
        .env("CARGO_TARGET_DIR", tdir)
        .args(["run", "--release", "-q", "-p", "fw-example"])
        .args(["--target", "thumbv7em-none-eabihf", "--bin", bin])
        .stdin(std::process::Stdio::null());
    if let Some(f) = features {
        c.args(["--features", f]);
    }
    let out = c.output().expect("cannot run cargo");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{bin} failed ({}): {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr),
        text.lines().rev().take(5).collect::<Vec<_>>().join("\n")
    );
    text
}

/// A trace's INIT, STEP, EPISODE and RESTART lines without the firmware-only fields.
fn comparable(text: &str) -> Vec<String> {
    const FIRMWARE_ONLY: [&str; 5] = [" instr=", " upd=", " ckpt=", " sim=", " search="];
    text.lines()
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
                    let end = rest.find(' ').map_or(l.len(), |j| i + key.len() + j);
                    l = format!("{}{}", &l[..i], &l[end..]);
                }
            }
            l
        })
        .collect()
}

/// The `key=value` fields of a line.
fn fields(line: &str) -> BTreeMap<String, String> {
    line.split(' ')
        .filter_map(|f| f.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn num(f: &BTreeMap<String, String>, k: &str) -> u64 {
    f.get(k)
        .unwrap_or_else(|| panic!("no {k}= in {f:?}"))
        .parse()
        .unwrap_or_else(|e| panic!("{k}= is not a number: {e}"))
}

/// Steps and their instructions (planning, belief update, checkpoint) in a firmware trace.
fn work(text: &str) -> (u64, u64) {
    text.lines()
        .filter(|l| l.starts_with("STEP "))
        .map(fields)
        .fold((0, 0), |(n, w), f| {
            (
                n + 1,
                w + num(&f, "instr") + num(&f, "upd") + num(&f, "ckpt"),
            )
        })
}

fn host_trace() -> Vec<String> {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(|| {
            let mut lines = Vec::new();
            let ok = shm_missions::configs::run_by_name("ext78", 20, &mut |l| {
                lines.push(l.as_str().to_string())
            });
            assert_eq!(ok, Some(true), "host run of ext78 failed");
            lines
        })
        .expect("spawn")
        .join()
        .expect("host run panicked")
}

#[test]
fn the_control_task_meets_every_deadline_beside_the_planner_and_changes_no_decision() {
    if std::env::var("FW_REQUIRE_QEMU").map_or(true, |v| v != "1") {
        eprintln!("realtime: runs with FW_REQUIRE_QEMU=1 (bash .ci/firmware)");
        return;
    }
    let rt = run_firmware("fw-rtic", Some("rtic"), &target_dir().join("fw-rtic"));
    let dir = target_dir().join("fw-traces").join("thumbv7em-none-eabihf");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("fw-rtic.txt"), &rt).unwrap();
    assert!(
        rt.lines()
            .any(|l| l.starts_with("RESULT ") && l.contains(" ok=1")),
        "fw-rtic did not report RESULT ok=1"
    );

    // The application's periods, as it states them (its `RTCFG` line).
    let cfg = fields(
        rt.lines()
            .find(|l| l.starts_with("RTCFG "))
            .expect("no RTCFG line"),
    );
    let [clock_hz, period, deadline, tick, idle_periods] = [
        "clock_hz",
        "period_instr",
        "deadline_instr",
        "timer_tick_instr",
        "idle_periods",
    ]
    .map(|k| num(&cfg, k));

    // Preemption changes no decision: every planner line equals the host's.
    let host = host_trace();
    let fw = comparable(&rt);
    assert_eq!(
        fw.len(),
        host.len(),
        "fw-rtic and the host differ in length"
    );
    for (i, (h, f)) in host.iter().zip(&fw).enumerate() {
        assert_eq!(h, f, "fw-rtic and the host differ at planner line {i}");
    }
    let episodes = host.iter().filter(|l| l.starts_with("EPISODE ")).count();

    // The control task's record, per phase.
    let phase = |name: &str| {
        let line = rt
            .lines()
            .find(|l| l.starts_with(&format!("RT phase={name} ")))
            .unwrap_or_else(|| panic!("no RT line for phase {name}"));
        fields(line)
    };
    let (idle, plan) = (phase("idle"), phase("plan"));
    for (name, f) in [("idle", &idle), ("plan", &plan)] {
        let periods = num(f, "periods");
        assert!(
            periods >= idle_periods.max(10_000),
            "{name}: only {periods} periods"
        );
        assert_eq!(num(f, "misses"), 0, "{name}: deadline misses");
        assert_eq!(num(f, "overruns"), 0, "{name}: lost periods");
        // Every release was handled: the phase's time over its releases is the period.
        let elapsed = num(f, "elapsed_instr");
        let expected = periods * period;
        assert!(
            elapsed.abs_diff(expected) <= period,
            "{name}: {periods} releases in {elapsed} instructions"
        );
        assert!(num(f, "worst") <= deadline);
    }
    assert_eq!(
        num(&plan, "spurious"),
        0,
        "handler entries without a release"
    );
    let (idle_worst, plan_worst) = (num(&idle, "worst"), num(&plan, "worst"));
    assert!(
        plan_worst <= idle_worst + (CRITICAL_SECTION_TICKS + 1) * tick,
        "planning delays the control task by more than the critical section: {plan_worst} vs {idle_worst}"
    );

    // Decisions per second of the stated clock, beside the control load and without it (the
    // flight firmware fw-ext78, the same decisions).
    let plain = run_firmware("fw-ext78", None, &target_dir());
    assert_eq!(
        comparable(&plain),
        fw,
        "fw-ext78 and fw-rtic decided differently"
    );
    let (steps, loaded) = work(&rt);
    let (_, unloaded) = work(&plain);
    let rate = |w: u64| steps as f64 * clock_hz as f64 / w as f64;
    let rtcs = fields(
        rt.lines()
            .find(|l| l.starts_with("RTCS "))
            .expect("no RTCS line"),
    );
    let summary = format!(
        "# cargo run --release -p fw-example --features rtic --target thumbv7em-none-eabihf --bin fw-rtic\n\
         # (tests/tests/realtime.rs with FW_REQUIRE_QEMU=1; REALTIME_BLESS=1 rewrites this file)\n\
         {}\n{}\n{}\n{}\n\
         planner episodes={episodes} steps={steps} identical_to_host=1\n\
         work_instr loaded={loaded} unloaded={unloaded} ratio_milli={}\n\
         decisions_per_s loaded={:.2} unloaded={:.2}\n\
         counter_read_instr={} critical_section_bound_ticks={CRITICAL_SECTION_TICKS}\n",
        rt.lines().find(|l| l.starts_with("RTCFG ")).unwrap(),
        rt.lines().find(|l| l.starts_with("RT phase=idle ")).unwrap(),
        rt.lines().find(|l| l.starts_with("RT phase=plan ")).unwrap(),
        rt.lines().find(|l| l.starts_with("RTCS ")).unwrap(),
        loaded * 1000 / unloaded,
        rate(loaded),
        rate(unloaded),
        num(&rtcs, "counter_read_instr"),
    );
    let committed = workspace().join("results/realtime/summary.txt");
    if std::env::var("REALTIME_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&committed, &summary).unwrap();
    }
    let old = std::fs::read_to_string(&committed).unwrap_or_default();
    assert_eq!(
        old, summary,
        "results/realtime/summary.txt differs from this run (REALTIME_BLESS=1 rewrites it)"
    );
    eprint!("{summary}");
}
