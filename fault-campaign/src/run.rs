//! Building the firmware, the golden run, drawing and running the injections, and writing the
//! results.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde::Serialize;
use shm_core::rng::{below, rng_from_seed};

use crate::board::Board;
use crate::classify::{classify, Outcome, Run, Verdict};
use crate::trace::{field, regions, steps, Region};

/// The per-step instruction budget of the Cortex-M4F configurations (`memory-budget/budget.toml`).
pub const STEP_BUDGET: u64 = 50_000_000;
const TARGET_DIR: &str = "target/fault-campaign";

/// A campaign's settings, validated by the command line.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Firmware configuration.
    pub config: String,
    /// The board.
    pub board: Board,
    /// Injections.
    pub injections: u32,
    /// Seed of the draw.
    pub seed: u64,
    /// Parallel QEMU runs.
    pub jobs: u32,
    /// Output folder.
    pub out: PathBuf,
    /// Build the firmware first.
    pub build: bool,
    /// Measure the checks' cost.
    pub cost: bool,
    /// Fail on forbidden outcomes.
    pub require_goals: bool,
}

/// One injection: where, which bit, when.
#[derive(Clone, Debug, Serialize)]
pub struct Injection {
    /// Index in the draw.
    pub index: usize,
    /// Region name.
    pub region: String,
    /// Byte address.
    pub addr: u32,
    /// Bit 0–7.
    pub bit: u32,
    /// Timer ticks after arming (× 40 instructions).
    pub ticks: u32,
}

/// An injection and what it did: one row of `injections.csv`.
#[derive(Clone, Debug, Serialize)]
pub struct Record {
    #[serde(flatten)]
    injection: Injection,
    outcome: &'static str,
    first_diff: Option<usize>,
    detected_at: Option<usize>,
    what: Option<String>,
    worst_instr: u64,
    resets: u32,
}

/// The header line of `injections.csv`.
pub const CSV_HEADER: &str =
    "index,region,addr,bit,ticks,outcome,first_diff,detected_at,what,worst_instr,resets";

impl Record {
    /// The record of `inj` classified as `v`.
    pub fn of(inj: &Injection, v: &Verdict) -> Self {
        Self {
            injection: inj.clone(),
            outcome: v.outcome.name(),
            first_diff: v.first_diff,
            detected_at: v.detected_at,
            what: v.what.clone(),
            worst_instr: v.worst_instr,
            resets: v.resets,
        }
    }

    /// Parses a line of `injections.csv` (what [`Record::csv_row`] wrote).
    ///
    /// # Errors
    /// A message naming the field that does not parse.
    pub fn parse_row(row: &str) -> Result<Self, String> {
        let f: Vec<&str> = row.split(',').collect();
        if f.len() != 11 {
            return Err(format!("{} fields, not 11: {row}", f.len()));
        }
        let num = |k: usize, name: &str| -> Result<u64, String> {
            f[k].parse()
                .map_err(|_| format!("{name} '{}' is not a number: {row}", f[k]))
        };
        let opt = |k: usize, name: &str| -> Result<Option<usize>, String> {
            if f[k].is_empty() {
                Ok(None)
            } else {
                num(k, name).map(|v| Some(v as usize))
            }
        };
        let addr = f[2]
            .strip_prefix("0x")
            .and_then(|h| u32::from_str_radix(h, 16).ok())
            .ok_or_else(|| format!("addr '{}' is not 0x…: {row}", f[2]))?;
        let outcome = Outcome::ALL
            .iter()
            .find(|o| o.name() == f[5])
            .map(|o| o.name())
            .ok_or_else(|| format!("outcome '{}' is not one of the classes: {row}", f[5]))?;
        Ok(Self {
            injection: Injection {
                index: num(0, "index")? as usize,
                region: f[1].to_string(),
                addr,
                bit: num(3, "bit")? as u32,
                ticks: num(4, "ticks")? as u32,
            },
            outcome,
            first_diff: opt(6, "first_diff")?,
            detected_at: opt(7, "detected_at")?,
            what: (!f[8].is_empty()).then(|| f[8].to_string()),
            worst_instr: num(9, "worst_instr")?,
            resets: num(10, "resets")? as u32,
        })
    }

    /// Whether its outcome is one the campaign's goals forbid.
    pub fn forbidden(&self) -> bool {
        Outcome::ALL
            .iter()
            .any(|o| o.name() == self.outcome && o.is_forbidden())
    }

    /// The injection's index in the draw (its row in `injections.csv`).
    pub fn index(&self) -> usize {
        self.injection.index
    }

    /// The record as its line of `injections.csv` (without the line end).
    pub fn csv_row(&self) -> String {
        let i = &self.injection;
        let opt = |v: Option<usize>| v.map_or(String::new(), |v| v.to_string());
        format!(
            "{},{},{:#010x},{},{},{},{},{},{},{},{}",
            i.index,
            i.region,
            i.addr,
            i.bit,
            i.ticks,
            self.outcome,
            opt(self.first_diff),
            opt(self.detected_at),
            self.what.clone().unwrap_or_default(),
            self.worst_instr,
            self.resets
        )
    }
}

/// The workspace root (this crate's parent folder).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

fn elf(board: Board, config: &str, checks: bool) -> PathBuf {
    let dir = if checks {
        TARGET_DIR.to_string()
    } else {
        format!("{TARGET_DIR}-nochecks")
    };
    root()
        .join(dir)
        .join(board.triple())
        .join("release")
        .join(format!("fw-{config}"))
}

/// Builds the campaign firmware of `config`, with or without the integrity checks.
pub fn build(board: Board, config: &str, checks: bool) -> Result<(), String> {
    let features = if checks {
        "fault-campaign"
    } else {
        "fault-campaign,no-integrity-checks"
    };
    let dir = if checks {
        TARGET_DIR.to_string()
    } else {
        format!("{TARGET_DIR}-nochecks")
    };
    eprintln!(
        "building fw-{config} ({features}) for {} into {dir}",
        board.triple()
    );
    let st = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(root())
        .args([
            "build",
            "--release",
            "-q",
            "-p",
            "fw-example",
            "--target",
            board.triple(),
        ])
        .args([
            "--bin",
            &format!("fw-{config}"),
            "--features",
            features,
            "--target-dir",
            &dir,
        ])
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if st.success() {
        Ok(())
    } else {
        Err(format!("building fw-{config} failed ({st})"))
    }
}

/// QEMU's `-semihosting-config` value: the command line `fw` and then `args` (see [`qemu`]).
fn semihosting_config(args: &[String]) -> String {
    let mut semi = String::from("enable=on,target=native,arg=fw");
    for a in args {
        semi.push_str(",arg=");
        semi.push_str(a);
    }
    semi
}

/// The least wall time after which a run that has not exited is a hang. The firmware's watchdog
/// resets it within 50 M instructions of its last report, but QEMU runs code it has not seen
/// before far slower than the mission's: a return into zeroed memory executes 50 M
/// instructions of `movs r0, r0`, each block translated afresh, in about 170 s here (Cuprite,
/// injection 1112). The limit leaves that room, so a hang is a run the watchdog did not end.
const HANG_LIMIT: Duration = Duration::from_secs(600);

/// Runs the firmware under QEMU with the semihosting arguments `args`, killed after `limit`.
///
/// The command line the firmware reads is `fw` and the arguments, never the kernel's path (what
/// QEMU passes without `arg=`): reading it costs instructions per character, which on the M4F's
/// 40-instruction counter shifts every later reading, so a campaign re-run from a clone at
/// another path would measure another golden run.
fn qemu(board: Board, elf: &Path, args: &[String], limit: Duration) -> Result<Run, String> {
    let semi = semihosting_config(args);
    let (program, machine) = board.qemu();
    let mut child = Command::new(program)
        .args(machine)
        .args(["-semihosting-config", &semi])
        .args(["-icount", "shift=0,align=off,sleep=off", "-kernel"])
        .arg(elf)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot run {program}: {e}"))?;
    let mut stdout = child.stdout.take().ok_or("no stdout")?;
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().map_err(|e| e.to_string())? {
            break st.code();
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let output = reader.join().unwrap_or_default();
    // A killed run reports no status; keep that apart from a run that exited by itself.
    Ok(Run {
        output,
        status: status.or(if start.elapsed() > limit {
            None
        } else {
            Some(-1)
        }),
    })
}

impl Settings {
    /// The campaign's command: what determines its results (not `--jobs`, `--out` or the
    /// build flags), the same for a run and for the merge of its shards.
    pub fn command(&self) -> String {
        format!(
            "fault-campaign --config {} --board {} --injections {} --seed {}",
            self.config,
            self.board.name(),
            self.injections,
            self.seed
        )
    }
}

/// Draws `n` injections, equally many per region name, uniform within.
pub fn draw(regions: &[Region], n: u32, seed: u64, max_ticks: u32) -> Vec<Injection> {
    let mut names: Vec<&str> = regions.iter().map(|r| r.name.as_str()).collect();
    names.dedup();
    let mut rng = rng_from_seed(seed);
    (0..n as usize)
        .map(|i| {
            let name = names[i % names.len()];
            let parts: Vec<&Region> = regions.iter().filter(|r| r.name == name).collect();
            let total: usize = parts.iter().map(|r| r.len as usize).sum();
            let mut at = below(&mut rng, total.max(1));
            let mut addr = parts[0].addr;
            for r in &parts {
                if at < r.len as usize {
                    addr = r.addr + at as u32;
                    break;
                }
                at -= r.len as usize;
            }
            let bit = below(&mut rng, 8) as u32;
            let ticks = 1 + below(&mut rng, max_ticks.max(2) as usize - 1) as u32;
            Injection {
                index: i,
                region: name.into(),
                addr,
                bit,
                ticks,
            }
        })
        .collect()
}

/// Median of the per-step instructions of planning plus update (plus the checkpoint, with
/// `ckpt`) of an output.
fn median_step(output: &str, ckpt: bool) -> u64 {
    let mut v: Vec<u64> = output
        .lines()
        .filter(|l| l.starts_with("STEP "))
        .map(|l| {
            let n = |k| field(l, k).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
            n("instr") + n("upd") + if ckpt { n("ckpt") } else { 0 }
        })
        .collect();
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or(0)
}

/// Runs a campaign; returns whether the goals held (always true without `require_goals`).
pub fn campaign(s: &Settings) -> Result<bool, String> {
    // Check the output folder before any work.
    std::fs::create_dir_all(&s.out).map_err(|e| format!("{}: {e}", s.out.display()))?;
    let probe = s.out.join(".write-probe");
    std::fs::write(&probe, b"").map_err(|e| format!("{}: {e}", probe.display()))?;
    let _ = std::fs::remove_file(&probe);
    if s.build {
        build(s.board, &s.config, true)?;
        if s.cost {
            build(s.board, &s.config, false)?;
        }
    }
    let g = golden_run(s.board, &s.config)?;
    let injections = draw(&g.regions, s.injections, s.seed, g.max_ticks());
    eprintln!(
        "fw-{}: golden run {:.2} s, {} steps, {} instructions in steps; {} injections on {} jobs",
        s.config,
        g.wall.as_secs_f64(),
        steps(&g.output).len(),
        g.mission,
        injections.len(),
        s.jobs
    );
    let records = run_injections(&g, &injections, s.jobs)?;
    let cost = if s.cost {
        Some(measure_cost(s, &g.output)?)
    } else {
        None
    };
    let summary = summarise(
        s,
        &records,
        &g.regions,
        steps(&g.output).len(),
        g.mission,
        cost,
    );
    write_results(s, &records, &summary)?;
    print!("{}", summary.table);
    let gated: usize = records
        .iter()
        .filter(|r| {
            Outcome::ALL
                .iter()
                .any(|o| o.name() == r.outcome && o.is_forbidden())
        })
        .count();
    if gated > 0 {
        eprintln!(
            "{gated} injections ended in an illegal action, a hang, an over-budget step, a crash \
             or an unsound decision"
        );
    }
    Ok(!s.require_goals || gated == 0)
}

/// The undisturbed run of a configuration's campaign firmware, and what the draw needs of it.
pub struct Golden {
    /// The board.
    pub board: Board,
    /// The firmware.
    pub elf: PathBuf,
    /// What it printed.
    pub output: String,
    /// Its wall time.
    pub wall: Duration,
    /// The RAM regions the draw aims at.
    pub regions: Vec<Region>,
    /// Instructions in its steps (planning, update and checkpoint).
    pub mission: u64,
}

impl Golden {
    /// The latest injection time, in timer ticks: the end of the mission's steps.
    pub fn max_ticks(&self) -> u32 {
        u32::try_from(self.mission / self.board.instructions_per_tick()).unwrap_or(u32::MAX)
    }
}

/// Runs the built campaign firmware of `config` undisturbed.
pub fn golden_run(board: Board, config: &str) -> Result<Golden, String> {
    let elf_path = elf(board, config, true);
    if !elf_path.exists() {
        return Err(format!(
            "{}: not built (run without --no-build)",
            elf_path.display()
        ));
    }
    let t0 = Instant::now();
    let golden = qemu(board, &elf_path, &[], Duration::from_secs(600))?;
    let wall = t0.elapsed();
    if golden.status != Some(0) {
        return Err(format!(
            "the golden run of fw-{config} failed: {:?}",
            golden.status
        ));
    }
    let used: u32 = golden
        .output
        .lines()
        .find(|l| l.starts_with("STACK "))
        .and_then(|l| field(l, "used")?.parse().ok())
        .ok_or("the golden run printed no STACK line")?;
    let regions = regions(&golden.output, used.next_multiple_of(4)).ok_or("no LAYOUT line")?;
    let mission: u64 = golden
        .output
        .lines()
        .filter(|l| l.starts_with("STEP "))
        .map(|l| {
            ["instr", "upd", "ckpt"]
                .iter()
                .map(|k| field(l, k).and_then(|v| v.parse::<u64>().ok()).unwrap_or(0))
                .sum::<u64>()
        })
        .sum();
    Ok(Golden {
        board,
        elf: elf_path,
        output: golden.output,
        wall,
        regions,
        mission,
    })
}

/// Runs `injections` on `jobs` QEMU processes at a time and classifies each against `g`.
pub fn run_injections(
    g: &Golden,
    injections: &[Injection],
    jobs: u32,
) -> Result<Vec<Record>, String> {
    run_injections_with(g, injections, jobs, &|_| {})
}

/// [`run_injections`], handing each record to `sink` as its run is classified (in completion
/// order: a shard's progress file).
pub fn run_injections_with(
    g: &Golden,
    injections: &[Injection],
    jobs: u32,
    sink: &(dyn Fn(&Record) + Sync),
) -> Result<Vec<Record>, String> {
    let limit = (g.wall * 10).max(HANG_LIMIT);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Verdict, String>>>> =
        Mutex::new(vec![None; injections.len()]);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(inj) = injections.get(i) else { break };
                let args = [
                    inj.ticks.to_string(),
                    inj.addr.to_string(),
                    inj.bit.to_string(),
                ];
                let v = qemu(g.board, &g.elf, &args, limit)
                    .map(|r| classify(&g.output, &r, STEP_BUDGET));
                if let Ok(v) = &v {
                    sink(&Record::of(inj, v));
                }
                if let Ok(mut g) = results.lock() {
                    g[i] = Some(v);
                }
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                if d.is_multiple_of(100) || d == injections.len() {
                    eprintln!("[{d}/{}] injections run", injections.len());
                }
            });
        }
    });
    let results = results.into_inner().map_err(|_| "a worker panicked")?;
    let mut records = vec![];
    for (inj, v) in injections.iter().zip(results) {
        let v = v.ok_or("an injection was not run")??;
        records.push(Record::of(inj, &v));
    }
    Ok(records)
}

/// What the checks cost: the golden run with and without them.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Cost {
    /// Median instructions per step (plan + update), checks on and off.
    median_with: u64,
    median_without: u64,
    /// (with − without) / without.
    relative: f64,
    /// Median instructions per step of saving the recovery checkpoint.
    checkpoint_median: u64,
    /// Whether the two runs took the same decisions.
    same_decisions: bool,
}

fn measure_cost(s: &Settings, golden: &str) -> Result<Cost, String> {
    let off = elf(s.board, &s.config, false);
    let r = qemu(s.board, &off, &[], Duration::from_secs(600))?;
    if r.status != Some(0) {
        return Err(format!("the run without checks failed: {:?}", r.status));
    }
    let (with, without) = (median_step(golden, false), median_step(&r.output, false));
    let keys = |o: &str| steps(o).into_iter().map(|s| s.key).collect::<Vec<_>>();
    let ck: Vec<u64> = {
        let mut v: Vec<u64> = golden
            .lines()
            .filter(|l| l.starts_with("STEP "))
            .filter_map(|l| field(l, "ckpt")?.parse().ok())
            .collect();
        v.sort_unstable();
        v
    };
    Ok(Cost {
        median_with: with,
        median_without: without,
        relative: (with as f64 - without as f64) / without.max(1) as f64,
        checkpoint_median: ck.get(ck.len() / 2).copied().unwrap_or(0),
        same_decisions: keys(golden) == keys(&r.output),
    })
}

#[derive(Serialize)]
pub(crate) struct Summary {
    config: String,
    board: &'static str,
    command: String,
    injections: usize,
    seed: u64,
    golden_steps: usize,
    golden_step_instructions: u64,
    regions: Vec<(String, u32, u32)>,
    outcomes: BTreeMap<String, usize>,
    by_region: BTreeMap<String, BTreeMap<String, usize>>,
    /// Per region: detected / (injections whose run was not masked).
    detection: BTreeMap<String, (usize, usize)>,
    forbidden: usize,
    cost: Option<Cost>,
    #[serde(skip)]
    table: String,
}

pub(crate) fn summarise(
    s: &Settings,
    records: &[Record],
    regs: &[Region],
    golden_steps: usize,
    mission: u64,
    cost: Option<Cost>,
) -> Summary {
    let mut outcomes = BTreeMap::new();
    let mut by_region: BTreeMap<String, BTreeMap<String, usize>> = BTreeMap::new();
    let mut detection: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    let mut forbidden = 0;
    for r in records {
        *outcomes.entry(r.outcome.to_string()).or_insert(0) += 1;
        *by_region
            .entry(r.injection.region.clone())
            .or_default()
            .entry(r.outcome.to_string())
            .or_insert(0) += 1;
        let o = Outcome::ALL.iter().copied().find(|o| o.name() == r.outcome);
        let d = detection
            .entry(r.injection.region.clone())
            .or_insert((0, 0));
        if o != Some(Outcome::Masked) {
            d.1 += 1;
            d.0 += usize::from(o.is_some_and(Outcome::is_detected));
        }
        forbidden += usize::from(o.is_some_and(Outcome::is_forbidden));
    }
    let mut names: Vec<String> = regs.iter().map(|r| r.name.clone()).collect();
    names.dedup();
    let mut t = String::new();
    t.push_str(&format!(
        "fw-{}: {} single-bit injections (seed {}), {} under QEMU -icount shift=0\n\n",
        s.config,
        records.len(),
        s.seed,
        match s.board {
            Board::M4f => "Cortex-M4F (mps2-an386)",
            Board::Rv32 => "RV32IMAC (virt)",
        }
    ));
    t.push_str("| region | bytes |");
    for o in Outcome::ALL {
        t.push_str(&format!(" {} |", o.name()));
    }
    t.push_str(" detected / not masked |\n|---|---:|");
    for _ in Outcome::ALL {
        t.push_str("---:|");
    }
    t.push_str("---:|\n");
    for n in names.iter().chain(std::iter::once(&"all".to_string())) {
        let bytes: u32 = regs
            .iter()
            .filter(|r| &r.name == n || n == "all")
            .map(|r| r.len)
            .sum();
        t.push_str(&format!("| {n} | {bytes} |"));
        for o in Outcome::ALL {
            let c: usize = if n == "all" {
                outcomes.get(o.name()).copied().unwrap_or(0)
            } else {
                by_region
                    .get(n)
                    .and_then(|m| m.get(o.name()))
                    .copied()
                    .unwrap_or(0)
            };
            t.push_str(&format!(" {c} |"));
        }
        let (d, e) = if n == "all" {
            detection
                .values()
                .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
        } else {
            detection.get(n).copied().unwrap_or((0, 0))
        };
        t.push_str(&format!(" {d} / {e} |\n"));
    }
    if let Some(c) = &cost {
        t.push_str(&format!(
            "\nIntegrity checks: median {} instructions per step (plan + update) with them, {} \
             without: {:+.2} %; same decisions: {}. Saving the recovery checkpoint: median {} \
             instructions per step.\n",
            c.median_with,
            c.median_without,
            100.0 * c.relative,
            c.same_decisions,
            c.checkpoint_median
        ));
    }
    Summary {
        config: s.config.clone(),
        board: s.board.name(),
        command: s.command(),
        injections: records.len(),
        seed: s.seed,
        golden_steps,
        golden_step_instructions: mission,
        regions: regs
            .iter()
            .map(|r| (r.name.clone(), r.addr, r.len))
            .collect(),
        outcomes,
        by_region,
        detection,
        forbidden,
        cost,
        table: t,
    }
}

/// Writes `injections.csv`, `summary.json` and `table.md`, each through a temporary file and a
/// rename, so that a failure leaves the previous results whole.
pub(crate) fn write_results(
    s: &Settings,
    records: &[Record],
    summary: &Summary,
) -> Result<(), String> {
    let mut csv = format!("{CSV_HEADER}\n");
    for r in records {
        csv.push_str(&r.csv_row());
        csv.push('\n');
    }
    let json = serde_json::to_string_pretty(summary).map_err(|e| e.to_string())?;
    let md = format!(
        "# Fault campaign: fw-{}\n\nCommand: `{}`\n\n{}",
        s.config, summary.command, summary.table
    );
    let files = [
        ("injections.csv", csv),
        ("summary.json", json + "\n"),
        ("table.md", md),
    ];
    let mut staged = vec![];
    for (name, body) in &files {
        let tmp = s.out.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, body).map_err(|e| format!("{}: {e}", tmp.display()))?;
        staged.push((tmp, s.out.join(name)));
    }
    for (tmp, dst) in staged {
        std::fs::rename(&tmp, &dst).map_err(|e| format!("{}: {e}", dst.display()))?;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_firmware_command_line_never_holds_the_kernel_path() {
        // Without `arg=`, QEMU hands the kernel's path to the firmware, and the golden run's
        // M4F readings would depend on where the clone is.
        assert_eq!(semihosting_config(&[]), "enable=on,target=native,arg=fw");
        let args = ["40".to_string(), "0x20000000".to_string(), "3".to_string()];
        assert_eq!(
            semihosting_config(&args),
            "enable=on,target=native,arg=fw,arg=40,arg=0x20000000,arg=3"
        );
    }

    fn regs() -> Vec<Region> {
        let r = |n: &str, a, l| Region {
            name: n.into(),
            addr: a,
            len: l,
        };
        vec![
            r("belief", 100, 10),
            r("control", 200, 2),
            r("control", 300, 2),
            r("stack", 900, 50),
        ]
    }

    #[test]
    fn the_draw_is_stratified_in_range_and_repeatable() {
        let a = draw(&regs(), 300, 7, 1000);
        assert_eq!(a.len(), 300);
        for inj in &a {
            let inside = regs()
                .iter()
                .any(|r| r.name == inj.region && (r.addr..r.addr + r.len).contains(&inj.addr));
            assert!(inside, "{inj:?}");
            assert!(inj.bit < 8 && (1..1000).contains(&inj.ticks));
        }
        assert_eq!(a.iter().filter(|i| i.region == "control").count(), 100);
        let b = draw(&regs(), 300, 7, 1000);
        assert!(a
            .iter()
            .zip(&b)
            .all(|(x, y)| (x.addr, x.bit, x.ticks) == (y.addr, y.bit, y.ticks)));
    }
}
