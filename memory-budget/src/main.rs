//! # memory-budget: the firmware's resource figures, checked against `budget.toml`
//!
//! For every firmware configuration in `memory-budget/budget.toml` and every target it lists:
//!
//! * the `size_of` of its planner resources (tree, belief), on the host and, from the trace
//!   header, on the target;
//! * the ELF's sections grouped as `.text` (with the vector table), `.rodata`, `.data`, `.bss`
//!   (riscv-rt's NOLOAD `.stack` reservation left out), hence flash = text + rodata + data and
//!   static RAM = data + bss;
//! * the stack high-water mark the firmware measured by painting its stack;
//! * the instructions per planning step, median and worst, over all steps of all episodes,
//!   counted exactly under QEMU `-icount shift=0` (see docs/firmware.md);
//! * the worst-case bound per decision (`bound.rs`): the most instructions outside the search
//!   loop plus the budget's simulations times the longest simulation. Every step of the run,
//!   and every committed fault-campaign injection on the Cortex-M4F (`--campaigns`), is held to
//!   the blessed bound (`BOUND BROKEN:` otherwise).
//!
//! Each figure is checked against its limit; any excess is reported as
//! `OVER BUDGET: <config> on <target>: <figure> = <value> > <limit>` and the tool exits 1.
//! The figures are then compared with the committed baseline (`memory-budget/baseline.toml`),
//! the way RTIC's CI compares against expected size files: a gated figure (RAM, static RAM,
//! flash, stack, median and worst instructions per step) that grows by more than
//! `baseline_tolerance_percent` of `budget.toml` (5 % unless set) over its baseline value fails
//! the run as `GREW: <config> on <target>: <figure> <old> -> <new> (+x% > 5%)`, even when it is
//! still within its budget. A deliberate change is accepted by re-blessing the baseline
//! explicitly: `--bless` rewrites it (and does not gate).
//!
//! The firmware is built first (`cargo build --release -p fw-example --target <triple> --bins`
//! for every target `budget.toml` lists; `--no-build` skips it, and so does `--traces`). The
//! traces come from running each binary under QEMU (the command is in `budget.toml`; one
//! progress line per run), or from `--traces DIR` holding `DIR/<target>/<binary>.txt` (what
//! tests/tests/cross_target.rs writes). Default paths are the workspace's, wherever the tool
//! runs from; paths given on the command line are relative to the current directory.

mod bound;
mod elf;
mod trace;

use clap::{Parser, Subcommand};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

#[derive(Parser, Debug)]
#[command(
    name = "memory-budget",
    about = "firmware RAM, flash, stack and instructions per step against budget.toml"
)]
struct Cli {
    /// The budget file (default: the workspace's `memory-budget/budget.toml`).
    #[arg(long)]
    budget: Option<PathBuf>,
    /// The committed baseline (default: the workspace's `memory-budget/baseline.toml`).
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Cargo's target directory (where the firmware ELFs are); default $CARGO_TARGET_DIR or
    /// the workspace's `target/`.
    #[arg(long)]
    target_dir: Option<PathBuf>,
    /// Do not build the firmware first (use the ELFs already in the target directory).
    #[arg(long)]
    no_build: bool,
    /// Read traces from `DIR/<target>/<binary>.txt` instead of running QEMU.
    #[arg(long)]
    traces: Option<PathBuf>,
    /// Only this configuration.
    #[arg(long)]
    only: Option<String>,
    /// Rewrite the baseline with the measured figures.
    #[arg(long)]
    bless: bool,
    /// Fault-campaign results checked against the worst-case bound: `DIR/<config>/injections.csv`
    /// where present (default: the workspace's `results/fault-campaign`).
    #[arg(long)]
    campaigns: Option<PathBuf>,
    #[command(subcommand)]
    cmd: Option<Cmd>,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Check every configuration (the default).
    Check,
    /// Print the size_of of every configuration's planner resources (host layout).
    Sizes,
    /// Print a configuration's trace computed on the host (no instruction counts).
    HostTrace {
        /// Configuration name.
        config: String,
        /// Episodes (default: the configuration's own count).
        #[arg(long)]
        episodes: Option<u64>,
    },
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct BudgetFile {
    /// target triple → QEMU command line; the ELF path is appended.
    qemu: BTreeMap<String, Vec<String>>,
    /// Largest growth of a gated figure over the baseline, percent (default
    /// [`DEFAULT_TOLERANCE_PERCENT`]).
    baseline_tolerance_percent: Option<f64>,
    config: Vec<ConfigBudget>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ConfigBudget {
    name: String,
    binary: String,
    targets: Vec<String>,
    /// Static RAM + measured stack, bytes.
    ram: u64,
    /// text + rodata + data image, bytes.
    flash: u64,
    /// Measured stack high-water mark, bytes.
    stack: u64,
    /// Worst instructions of one planning step, on `instruction_targets`.
    instructions_per_step: u64,
    /// Targets on which the instruction limits apply (others are reported only).
    instruction_targets: Vec<String>,
    /// Worst over median instructions per planning step.
    worst_over_median: f64,
}

type Figures = BTreeMap<String, u64>;

/// Growth over the baseline that fails the run when `budget.toml` does not set one.
const DEFAULT_TOLERANCE_PERCENT: f64 = 5.0;

/// The figures whose growth over the baseline is gated.
const GATED: &[&str] = &[
    "ram",
    "static_ram",
    "flash",
    "stack",
    "instr_median",
    "instr_worst",
    "sim_instr_max",
    "step_overhead_max",
    "instr_bound",
];

/// The target the fault campaigns run on (`fault-campaign`: Cortex-M4F under QEMU).
const CAMPAIGN_TARGET: &str = "thumbv7em-none-eabihf";
type Baseline = BTreeMap<String, BTreeMap<String, Figures>>;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match &cli.cmd {
        Some(Cmd::Sizes) => sizes(),
        Some(Cmd::HostTrace { config, episodes }) => host_trace(config, *episodes),
        Some(Cmd::Check) | None => check(&cli),
    }
}

fn sizes() -> ExitCode {
    println!(
        "{:<10} {:>12} {:>12} {:>12} {:>8} {:>24}",
        "config", "agent B", "tree B", "belief B", "state B", "nodes/edges/belief"
    );
    for name in shm_missions::configs::ALL {
        if let Some(s) = shm_missions::configs::sizes(name) {
            let [n, e, b] = s.capacities;
            println!(
                "{:<10} {:>12} {:>12} {:>12} {:>8} {:>24}",
                name,
                s.agent,
                s.tree,
                s.belief,
                s.state,
                format!("{n}/{e}/{b}")
            );
        }
    }
    use shm_core::planner::arena::{Edge, Node};
    println!(
        "arena Node {} B, Edge {} B (host layout)",
        size_of::<Node>(),
        size_of::<Edge>()
    );
    ExitCode::SUCCESS
}

fn host_trace(config: &str, episodes: Option<u64>) -> ExitCode {
    let name = config.to_string();
    let handle = std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(move || {
            let eps = episodes.unwrap_or(20);
            shm_missions::configs::run_by_name(&name, eps, &mut |l| println!("{}", l.as_str()))
        });
    match handle.map(|h| h.join()) {
        Ok(Ok(Some(true))) => ExitCode::SUCCESS,
        Ok(Ok(None)) => {
            eprintln!(
                "unknown configuration {config}; known: {:?}",
                shm_missions::configs::ALL
            );
            ExitCode::from(2)
        }
        _ => ExitCode::FAILURE,
    }
}

/// The workspace root, wherever the tool runs from.
fn workspace_root() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    root.canonicalize().unwrap_or(root)
}

fn target_dir(cli: &Cli) -> PathBuf {
    cli.target_dir
        .clone()
        .or_else(|| std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from))
        .unwrap_or_else(|| workspace_root().join("target"))
}

fn budget_path(cli: &Cli) -> PathBuf {
    cli.budget
        .clone()
        .unwrap_or_else(|| workspace_root().join("memory-budget/budget.toml"))
}

fn baseline_path(cli: &Cli) -> PathBuf {
    cli.baseline
        .clone()
        .unwrap_or_else(|| workspace_root().join("memory-budget/baseline.toml"))
}

/// Builds the firmware binaries for `target` into `tdir`, printing what it runs.
fn build_firmware(target: &str, tdir: &Path) -> Result<(), String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    println!("-- building the firmware for {target} (cargo build --release -p fw-example --bins --target {target})");
    let status = Command::new(&cargo)
        .args([
            "build",
            "--release",
            "-p",
            "fw-example",
            "--bins",
            "--target",
            target,
        ])
        .env("CARGO_TARGET_DIR", tdir)
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "building the firmware for {target} failed ({status}); is the target installed? rustup target add {target}"
        ))
    }
}

fn run_qemu(argv: &[String], elf: &Path) -> Result<String, String> {
    let (prog, args) = argv.split_first().ok_or("empty QEMU command")?;
    let out = Command::new(prog)
        .args(args)
        .arg(elf)
        .stdin(std::process::Stdio::null())
        .output()
        .map_err(|e| format!("cannot run {prog}: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        return Err(format!(
            "{prog} {} exited with {}; last output:\n{}",
            elf.display(),
            out.status,
            text.lines().rev().take(5).collect::<Vec<_>>().join("\n")
        ));
    }
    Ok(text)
}

fn check(cli: &Cli) -> ExitCode {
    let budget_file = budget_path(cli);
    let baseline_file = baseline_path(cli);
    let text = match std::fs::read_to_string(&budget_file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("cannot read {}: {e}", budget_file.display());
            return ExitCode::from(2);
        }
    };
    let budget: BudgetFile = match basic_toml::from_str(&text) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{}: {e}", budget_file.display());
            return ExitCode::from(2);
        }
    };
    let tdir = target_dir(cli);
    if cli.traces.is_none() && !cli.no_build {
        let mut targets: Vec<&String> = budget.config.iter().flat_map(|c| &c.targets).collect();
        targets.sort();
        targets.dedup();
        for t in targets {
            if let Err(e) = build_firmware(t, &tdir) {
                eprintln!("ERROR: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let runs = budget
        .config
        .iter()
        .filter(|c| cli.only.as_ref().is_none_or(|o| o == &c.name))
        .map(|c| c.targets.len())
        .sum::<usize>();
    let mut run_no = 0usize;
    // QEMU time since the first run, for the progress lines' estimate of what is left.
    let started = std::time::Instant::now();
    // The blessed bounds every run is held to (a bless holds the run to its own).
    let blessed: Baseline = std::fs::read_to_string(&baseline_file)
        .ok()
        .and_then(|t| basic_toml::from_str(&t).ok())
        .unwrap_or_default();
    let campaigns = cli
        .campaigns
        .clone()
        .unwrap_or_else(|| workspace_root().join("results").join("fault-campaign"));
    let mut measured: Baseline = BTreeMap::new();
    let mut over: Vec<String> = Vec::new();
    let mut errors: Vec<String> = Vec::new();

    for cfg in &budget.config {
        if cli.only.as_ref().is_some_and(|o| o != &cfg.name) {
            continue;
        }
        let host = shm_missions::configs::sizes(&cfg.name);
        println!("== {} ({})", cfg.name, cfg.binary);
        if let Some(s) = host {
            println!(
                "   size_of (host): agent {} B (tree {} B, belief {} B), state {} B; capacities nodes/edges/belief {:?}",
                s.agent, s.tree, s.belief, s.state, s.capacities
            );
        } else {
            errors.push(format!(
                "{}: not a configuration of shm_missions::configs",
                cfg.name
            ));
        }
        for target in &cfg.targets {
            let elf_path = tdir.join(target).join("release").join(&cfg.binary);
            let bytes = match std::fs::read(&elf_path) {
                Ok(b) => b,
                Err(e) => {
                    errors.push(format!(
                        "{} on {target}: cannot read {}: {e} (build it: cargo build --release -p fw-example --target {target} --bins)",
                        cfg.name,
                        elf_path.display()
                    ));
                    continue;
                }
            };
            let groups = match elf::sections(&bytes) {
                Ok(s) => elf::group(&s),
                Err(e) => {
                    errors.push(format!("{}: {e}", elf_path.display()));
                    continue;
                }
            };
            let trace_text = match &cli.traces {
                Some(dir) => {
                    let p = dir.join(target).join(format!("{}.txt", cfg.binary));
                    std::fs::read_to_string(&p)
                        .map_err(|e| format!("cannot read {}: {e}", p.display()))
                }
                None => match budget.qemu.get(target) {
                    Some(argv) => {
                        run_no += 1;
                        print!(
                            "   [{run_no}/{runs}] running {} on {target} under QEMU …",
                            cfg.binary
                        );
                        let _ = std::io::Write::flush(&mut std::io::stdout());
                        let t0 = std::time::Instant::now();
                        let r = run_qemu(argv, &elf_path);
                        let so_far = started.elapsed().as_secs_f64();
                        let left = so_far / run_no as f64 * runs.saturating_sub(run_no) as f64;
                        println!(
                            " {:.0} s ({so_far:.0} s of QEMU so far; about {left:.0} s to go at this pace)",
                            t0.elapsed().as_secs_f64()
                        );
                        r
                    }
                    None => Err(format!("no [qemu] command for {target} in budget.toml")),
                },
            };
            let tr = match trace_text {
                Ok(t) => trace::parse(&t),
                Err(e) => {
                    errors.push(format!("{} on {target}: {e}", cfg.name));
                    continue;
                }
            };
            if !tr.ok {
                errors.push(format!(
                    "{} on {target}: the firmware did not report RESULT ok=1 {:?}",
                    cfg.name, tr.failures
                ));
            }
            let stack = tr.stack_used.unwrap_or(0);
            let (median, worst) = trace::median_and_worst(&tr.step_instructions).unwrap_or((0, 0));
            let ratio_milli = (worst * 1000).checked_div(median).unwrap_or(0);
            let mut f = Figures::new();
            f.insert("text".into(), groups.text);
            f.insert("rodata".into(), groups.rodata);
            f.insert("data".into(), groups.data);
            f.insert("bss".into(), groups.bss);
            f.insert("flash".into(), groups.flash());
            f.insert("static_ram".into(), groups.static_ram());
            f.insert("stack".into(), stack);
            f.insert("ram".into(), groups.static_ram() + stack);
            f.insert("instr_median".into(), median);
            f.insert("instr_worst".into(), worst);
            f.insert("worst_over_median_milli".into(), ratio_milli);
            f.insert("steps".into(), tr.step_instructions.len() as u64);
            f.insert("episodes".into(), tr.episodes);
            f.insert("steps_with_full_pool".into(), tr.steps_with_full_pool);
            if let Some(t) = tr.tree_bytes {
                f.insert("tree_bytes".into(), t);
            }
            if let Some(b) = tr.belief_bytes {
                f.insert("belief_bytes".into(), b);
            }
            println!("   {target}:");
            println!(
                "     .text {:>8}  .rodata {:>8}  .data {:>8}  .bss {:>8}   flash {:>8} / {:<8} static RAM {:>8}",
                groups.text, groups.rodata, groups.data, groups.bss, groups.flash(), cfg.flash, groups.static_ram()
            );
            println!(
                "     tree {} B, belief {} B (target size_of); stack used {} B (limit {} B; the linker gives the stack {} B); RAM static + stack {} B (limit {} B)",
                tr.tree_bytes.unwrap_or(0),
                tr.belief_bytes.unwrap_or(0),
                stack,
                cfg.stack,
                tr.stack_region.unwrap_or(0),
                groups.static_ram() + stack,
                cfg.ram
            );
            println!(
                "     instructions per planning step over {} steps of {} episodes: median {}, worst {} (limit {}), worst/median {:.3} (limit {})",
                tr.step_instructions.len(),
                tr.episodes,
                median,
                worst,
                if cfg.instruction_targets.contains(target) { cfg.instructions_per_step.to_string() } else { "report only".into() },
                ratio_milli as f64 / 1000.0,
                if cfg.instruction_targets.contains(target) { format!("{}", cfg.worst_over_median) } else { "report only".into() },
            );
            let mut limit = |what: &str, v: u64, lim: u64| {
                if v > lim {
                    over.push(format!(
                        "OVER BUDGET: {} on {target}: {what} = {v} > {lim}",
                        cfg.name
                    ));
                }
            };
            limit(
                "RAM (static + stack) bytes",
                groups.static_ram() + stack,
                cfg.ram,
            );
            limit("flash bytes", groups.flash(), cfg.flash);
            limit("stack high-water bytes", stack, cfg.stack);
            if cfg.instruction_targets.contains(target) {
                limit(
                    "worst instructions per planning step",
                    worst,
                    cfg.instructions_per_step,
                );
                let lim_milli = (cfg.worst_over_median * 1000.0).round() as u64;
                limit(
                    "worst/median instructions per step (x1000)",
                    ratio_milli,
                    lim_milli,
                );
            }
            if tr.step_instructions.is_empty() {
                errors.push(format!(
                    "{} on {target}: no STEP line with instr=",
                    cfg.name
                ));
            }
            let sims = host.map(|h| h.budget.max_simulations).unwrap_or(0);
            match bound::derive(&tr.step_parts, sims) {
                Some(b) => {
                    f.insert("sim_instr_max".into(), b.sim_max);
                    f.insert("step_overhead_max".into(), b.overhead_max);
                    f.insert("instr_bound".into(), b.instructions);
                    let held_to = if cli.bless {
                        Some(b.instructions)
                    } else {
                        blessed
                            .get(&cfg.name)
                            .and_then(|t| t.get(target))
                            .and_then(|f| f.get("instr_bound"))
                            .copied()
                    };
                    println!(
                        "     worst-case bound per decision: {} + {sims} simulations x {} = {} (limit {}); blessed bound {}",
                        b.overhead_max,
                        b.sim_max,
                        b.instructions,
                        if cfg.instruction_targets.contains(target) { cfg.instructions_per_step.to_string() } else { "report only".into() },
                        held_to.map_or("none yet".into(), |v| v.to_string()),
                    );
                    if cfg.instruction_targets.contains(target) {
                        limit(
                            "worst-case bound on instructions per decision",
                            b.instructions,
                            cfg.instructions_per_step,
                        );
                    }
                    if let Some(bound) = held_to {
                        check_bound(&cfg.name, target, &tr, bound, &campaigns, &mut over, &mut errors);
                    }
                }
                None => errors.push(format!(
                    "{} on {target}: no STEP line with sim= and search= (the worst-case bound's parts)",
                    cfg.name
                )),
            }
            measured
                .entry(cfg.name.clone())
                .or_default()
                .insert(target.clone(), f);
        }
    }

    let tolerance = budget
        .baseline_tolerance_percent
        .unwrap_or(DEFAULT_TOLERANCE_PERCENT);
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        errors.push(format!(
            "{}: baseline_tolerance_percent = {tolerance} is not a non-negative number",
            budget_file.display()
        ));
    }
    let grew = diff_baseline(&baseline_file, &measured, tolerance);
    if !cli.bless {
        over.extend(grew);
    }
    if cli.bless {
        match basic_toml::to_string(&measured) {
            Ok(s) => {
                let header = "# Measured by `cargo budget --bless` (memory-budget); compared on every run.\n\
                              # Instruction counts are exact under QEMU -icount shift=0 (Cortex-M: 40-instruction quantum).\n";
                if let Err(e) = std::fs::write(&baseline_file, format!("{header}{s}")) {
                    errors.push(format!("cannot write {}: {e}", baseline_file.display()));
                } else {
                    println!("wrote {}", baseline_file.display());
                }
            }
            Err(e) => errors.push(format!("cannot serialise the baseline: {e}")),
        }
    }
    for e in &errors {
        eprintln!("ERROR: {e}");
    }
    for o in &over {
        eprintln!("{o}");
    }
    if errors.is_empty() && over.is_empty() {
        println!(
            "memory-budget: every configuration within budget ({:.0} s for {run_no} QEMU runs)",
            started.elapsed().as_secs_f64()
        );
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// Holds the run's steps, and on the campaign target the committed campaign's injections, to
/// `bound`; a step above it is a `BOUND BROKEN:` line.
fn check_bound(
    cfg: &str,
    target: &str,
    tr: &trace::Trace,
    bound: u64,
    campaigns: &Path,
    over: &mut Vec<String>,
    errors: &mut Vec<String>,
) {
    let broken = bound::broken(&tr.step_instructions, bound);
    if let Some(&(k, v)) = broken.first() {
        over.push(format!(
            "BOUND BROKEN: {cfg} on {target}: {} of {} steps above the worst-case bound {bound}, first step {k} = {v}",
            broken.len(),
            tr.step_instructions.len()
        ));
    }
    if target != CAMPAIGN_TARGET {
        return;
    }
    let csv = campaigns.join(cfg).join("injections.csv");
    let Ok(text) = std::fs::read_to_string(&csv) else {
        return;
    };
    match bound::check_campaign(&text, bound) {
        Ok(c) => {
            println!(
                "     fault campaign {}: worst step {} over {} injections held to the bound ({} left out: stack upsets, repeated steps, unfinished runs)",
                csv.display(),
                c.worst,
                c.checked,
                c.excluded
            );
            if let Some((i, region, v)) = c.over.first() {
                over.push(format!(
                    "BOUND BROKEN: {cfg} on {target}: {} campaign injections above the worst-case bound {bound}, first injection {i} ({region}) = {v}",
                    c.over.len()
                ));
            }
        }
        Err(e) => errors.push(format!("{}: {e}", csv.display())),
    }
}

/// Prints every figure that differs from the baseline and returns a `GREW:` line for every
/// gated figure that grew by more than `tolerance` percent.
fn diff_baseline(path: &Path, measured: &Baseline, tolerance: f64) -> Vec<String> {
    let mut grew = Vec::new();
    let base: Baseline = match std::fs::read_to_string(path).map(|t| basic_toml::from_str(&t)) {
        Ok(Ok(b)) => b,
        Ok(Err(e)) => {
            println!("baseline {}: unreadable ({e})", path.display());
            grew.push(format!("GREW: baseline {} is unreadable", path.display()));
            return grew;
        }
        Err(_) => {
            println!(
                "baseline {}: none yet (write one with --bless)",
                path.display()
            );
            return grew;
        }
    };
    let mut changed = 0usize;
    println!("diff against {}:", path.display());
    for (cfg, targets) in measured {
        for (target, figs) in targets {
            let Some(old) = base.get(cfg).and_then(|t| t.get(target)) else {
                println!("   {cfg} on {target}: new (not in the baseline)");
                continue;
            };
            for (k, &v) in figs {
                match old.get(k) {
                    Some(&o) if o == v => {}
                    Some(&o) => {
                        changed += 1;
                        let pct = if o > 0 {
                            (v as f64 - o as f64) * 100.0 / o as f64
                        } else {
                            0.0
                        };
                        println!(
                            "   {cfg} on {target}: {k} {o} -> {v} ({:+}, {pct:+.2}%)",
                            v as i64 - o as i64
                        );
                        if GATED.contains(&k.as_str()) && grew_beyond(o, v, tolerance) {
                            grew.push(format!(
                                "GREW: {cfg} on {target}: {k} {o} -> {v} ({pct:+.2}% > {tolerance}%); \
                                 if intended, re-bless: cargo budget --bless"
                            ));
                        }
                    }
                    None => println!("   {cfg} on {target}: {k} = {v} (new figure)"),
                }
            }
        }
    }
    if changed == 0 {
        println!("   no change");
    }
    grew
}

/// Whether `new` exceeds `old` by more than `tolerance` percent of `old`.
fn grew_beyond(old: u64, new: u64, tolerance: f64) -> bool {
    new as f64 > old as f64 * (1.0 + tolerance / 100.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn growth_beyond_the_tolerance_fails_and_within_it_passes() {
        assert!(!grew_beyond(1000, 1050, 5.0));
        assert!(grew_beyond(1000, 1051, 5.0));
        assert!(!grew_beyond(1000, 900, 5.0));
        assert!(grew_beyond(0, 1, 5.0));
        assert!(!grew_beyond(1000, 1000, 0.0));
    }

    #[test]
    fn a_gated_figure_that_grew_is_reported_and_an_ungated_one_is_not() {
        let dir = std::env::temp_dir().join(format!("mb-gate-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_default();
        let path = dir.join("baseline.toml");
        std::fs::write(&path, "[a.t]\nram = 1000\nsteps = 10\nflash = 2000\n").unwrap_or_default();
        let mut figs = Figures::new();
        figs.insert("ram".into(), 1100);
        figs.insert("steps".into(), 20);
        figs.insert("flash".into(), 2050);
        let mut m = Baseline::new();
        m.entry("a".into()).or_default().insert("t".into(), figs);
        let grew = diff_baseline(&path, &m, 5.0);
        assert_eq!(grew.len(), 1, "{grew:?}");
        assert!(
            grew[0].starts_with("GREW: a on t: ram 1000 -> 1100"),
            "{}",
            grew[0]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
