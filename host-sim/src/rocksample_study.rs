//! `shm-sim rocksample`: the extended RockSample study (Table I of the paper).
//!
//! Runs every configuration (map × observation dimension) for `--trials` paired seeds with both
//! planners, the SHM planner and the continuous-observation POMCPOW baseline ("CONT"). The two
//! planners of a pair see the same true rock qualities, the same world random stream
//! (transitions and observations) and the same agent stream, the same budget, depth, particle
//! counts, search constants and rollout policy: they differ only in observation branching.
//!
//! ## Outputs (in `--out`, default `results/rocksample/`)
//! * `raw.json`: every episode (the input of `rocksample-merge` and `rocksample-plot`), with the
//!   settings, the command line and the machine;
//! * `table.md`, `table.csv`, `summary.json`: the Table I layout, one row per configuration;
//! * `plot.svg`: time per step and reward against dimension, per map (when ≥ 2 dimensions ran).
//!
//! ## Sharding
//! `--shard i/n` (1 ≤ i ≤ n) runs the trials t with t mod n = i − 1 of every configuration and
//! writes `raw-shard-i-of-n.json` only. `shm-sim rocksample-merge FILES… --out DIR` checks that
//! the shards share their settings, merges their episodes and writes the same outputs as an
//! unsharded run: every column except the timings is identical, because each trial's random
//! streams depend only on the run seed and the trial index (never on the shard, the thread or
//! the order), and the table is computed from the episodes sorted by (map, dim, trial, planner).
//!
//! ## Timing
//! Time per step is the planner's wall-clock time for one decision (the belief update is not
//! included), averaged over every step of every episode: Σ seconds / Σ steps. Each worker thread
//! runs one episode at a time on its own planner storage, so with `--threads 2` on two cores
//! every planning step has one core to itself (other load on the machine aside).

use crate::episode::{pool, run_episode, trial_seeds, EpisodeConfig, PlannerKind, Workspace};
use crate::stats::{mean_ci, paired_t_p, MeanCi};
use indicatif::{ProgressBar, ProgressStyle};
use shm_core::planner::{Budget, SearchConfig};
use shm_core::rng::rng_from_seed;
use shm_core::scenario::ext_rocksample::{ExtRockSample, MapId, SensorParams};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

pub mod plot;

/// Observation dimensions the study can run (each is a separate instantiation of the scenario).
pub const SUPPORTED_DIMS: [usize; 6] = [5, 10, 20, 30, 40, 50];

/// The maps, as command-line values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MapArg {
    /// 5 × 5, 4 rocks.
    #[value(name = "5x5")]
    M5x5,
    /// 7 × 7, 8 rocks.
    #[value(name = "7x7")]
    M7x7,
    /// 15 × 15, 15 rocks.
    #[value(name = "15x15")]
    M15x15,
}

impl MapArg {
    fn id(self) -> MapId {
        match self {
            MapArg::M5x5 => MapId::M5x5,
            MapArg::M7x7 => MapId::M7x7,
            MapArg::M15x15 => MapId::M15x15,
        }
    }
}

/// Arguments of `rocksample`.
#[derive(Clone, Debug, clap::Args)]
pub struct StudyArgs {
    /// Paired seeds (episodes per planner and configuration).
    #[arg(long, default_value_t = 100)]
    pub trials: u64,
    /// Maps to run.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "5x5,7x7,15x15"
    )]
    pub maps: Vec<MapArg>,
    /// Observation dimensions to run (from 5, 10, 20, 30, 40, 50).
    #[arg(long, value_delimiter = ',', default_value = "5,10,30,50")]
    pub dims: Vec<usize>,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulations per planning step (both planners).
    #[arg(long, default_value_t = 1000)]
    pub sims: u32,
    /// Search horizon: tree depth plus rollout steps (both planners).
    #[arg(long, default_value_t = 40)]
    pub depth: u16,
    /// Particles in the execution belief (both planners).
    #[arg(long, default_value_t = 2000)]
    pub particles: usize,
    /// Most particles a POMCPOW observation node keeps (the SHM tree keeps none).
    #[arg(long, default_value_t = SearchConfig::DEFAULT.max_node_particles)]
    pub node_particles: u32,
    /// UCB1 exploration constant.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.ucb_c)]
    pub ucb_c: f32,
    /// SHM branching threshold ε.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.epsilon)]
    pub epsilon: f32,
    /// POMCPOW observation widening k_o.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.k_o)]
    pub k_o: f32,
    /// POMCPOW observation widening exponent α_o.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.alpha_o)]
    pub alpha_o: f32,
    /// Episode step limit.
    #[arg(long, default_value_t = 100)]
    pub max_steps: usize,
    /// Worker threads (default: all cores). Only the timings depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run shard i of n (1-based), e.g. `--shard 2/4`; writes `raw-shard-i-of-n.json` only.
    #[arg(long)]
    pub shard: Option<String>,
    /// A small smoke run: 3 trials, 200 simulations, 30 steps, dimensions 5 and 50, into
    /// `<out>/quick` (explicit flags for those settings are overridden).
    #[arg(long)]
    pub quick: bool,
    /// Output directory.
    #[arg(long, default_value = "results/rocksample")]
    pub out: PathBuf,
}

/// Arguments of `rocksample-merge`.
#[derive(Clone, Debug, clap::Args)]
pub struct MergeArgs {
    /// Raw files written by sharded (or unsharded) runs.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "results/rocksample")]
    pub out: PathBuf,
}

/// Arguments of `rocksample-plot`.
#[derive(Clone, Debug, clap::Args)]
pub struct PlotArgs {
    /// Raw files (any dimensions; episodes of the same configuration are pooled).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The SVG to write.
    #[arg(long, default_value = "results/rocksample/plot.svg")]
    pub out: PathBuf,
}

/// Everything that determines the episodes (shards must agree on it).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// Run seed.
    pub seed: u64,
    /// Trials per configuration.
    pub trials: u64,
    /// Simulations per step.
    pub sims: u32,
    /// Search horizon.
    pub depth: u16,
    /// Execution-belief particles.
    pub particles: usize,
    /// Tree-node particle cap.
    pub node_particles: u32,
    /// UCB1 constant.
    pub ucb_c: f32,
    /// SHM ε.
    pub epsilon: f32,
    /// POMCPOW k_o.
    pub k_o: f32,
    /// POMCPOW α_o.
    pub alpha_o: f32,
    /// Episode step limit.
    pub max_steps: usize,
}

impl Settings {
    /// The search configuration both planners use.
    pub fn search(&self) -> SearchConfig {
        SearchConfig {
            ucb_c: self.ucb_c,
            epsilon: self.epsilon,
            k_o: self.k_o,
            alpha_o: self.alpha_o,
            max_node_particles: self.node_particles,
            ..SearchConfig::DEFAULT
        }
    }

    fn episode(&self, planner: PlannerKind) -> EpisodeConfig {
        EpisodeConfig {
            planner,
            search: self.search(),
            budget: Budget::new(self.sims, self.depth),
            particles: self.particles,
            max_steps: self.max_steps,
        }
    }
}

/// One episode.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Record {
    /// Map name ("5x5", "7x7", "15x15").
    pub map: String,
    /// Rocks on the map.
    pub rocks: usize,
    /// Observation dimension.
    pub dim: usize,
    /// "SHM" or "CONT".
    pub planner: String,
    /// Trial index (the paired seed).
    pub trial: u64,
    /// Σ γᵗ rₜ.
    pub discounted_return: f64,
    /// Σ rₜ.
    pub total_reward: f64,
    /// Steps executed.
    pub steps: usize,
    /// Planning seconds summed over the steps.
    pub plan_seconds: f64,
    /// Slowest planning step, seconds.
    pub max_step_seconds: f64,
    /// CPU seconds of the worker thread over the whole episode (planning and belief updates),
    /// from `/proc/thread-self/schedstat`: unlike wall-clock time it does not grow when other
    /// processes share the cores. Absent where the kernel does not provide it.
    #[serde(default)]
    pub cpu_seconds: Option<f64>,
    /// Simulations summed over the steps.
    pub simulations: u64,
    /// Mean children per visited sensing edge (over the steps that had one).
    pub branches_per_sensing_node: f64,
    /// Mean over steps of the deepest tree depth reached.
    pub mean_depth: f64,
    /// Belief updates that found the observation impossible under every particle.
    pub deprivations: usize,
    /// Times a tree pool was full.
    pub arena_full: u64,
    /// Whether the rover exited.
    pub terminated: bool,
    /// The actions executed.
    pub actions: Vec<u8>,
}

impl Record {
    /// The record with its timings zeroed: what must not depend on threads, shards or load.
    pub fn without_timing(&self) -> Record {
        Record {
            plan_seconds: 0.0,
            max_step_seconds: 0.0,
            cpu_seconds: None,
            ..self.clone()
        }
    }

    fn key(&self) -> (usize, usize, u64, String) {
        (
            map_order(&self.map),
            self.dim,
            self.trial,
            self.planner.clone(),
        )
    }
}

fn map_order(name: &str) -> usize {
    MapId::ALL
        .iter()
        .position(|m| m.name() == name)
        .unwrap_or(usize::MAX)
}

/// The machine and the command a raw file came from.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunMeta {
    /// The command line.
    pub command: String,
    /// CPU model and logical core count.
    pub machine: String,
    /// Worker threads.
    pub threads: usize,
    /// Shard "i/n" (absent for an unsharded run or a merge).
    pub shard: Option<String>,
    /// Wall-clock seconds of the run (summed over shards for a merge).
    pub wall_seconds: f64,
}

/// A raw file: settings, provenance and episodes.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RawFile {
    /// The settings every episode used.
    pub settings: Settings,
    /// Provenance (one entry per merged input).
    pub runs: Vec<RunMeta>,
    /// The episodes, sorted by (map, dim, trial, planner).
    pub records: Vec<Record>,
}

/// Per-planner aggregates of one configuration.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlannerSummary {
    /// Discounted return, mean ± 95 % CI.
    pub reward: MeanCi,
    /// Undiscounted total reward, mean ± 95 % CI.
    pub total_reward: MeanCi,
    /// Mean planning time per step, milliseconds.
    pub ms_per_step: f64,
    /// Slowest planning step seen, milliseconds.
    pub max_step_ms: f64,
    /// Thread CPU time per step (planning and belief update), milliseconds; 0 if unavailable.
    pub cpu_ms_per_step: f64,
    /// Mean steps per episode.
    pub steps: f64,
    /// Mean branches per sensing node.
    pub branches: f64,
    /// Mean tree depth reached.
    pub depth: f64,
    /// Episodes that exited.
    pub exited: usize,
    /// Belief deprivations, summed.
    pub deprivations: usize,
}

/// One row of Table I.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Row {
    /// Map name.
    pub map: String,
    /// Rocks.
    pub rocks: usize,
    /// Observation dimension.
    pub dim: usize,
    /// Paired trials.
    pub trials: usize,
    /// The POMCPOW baseline.
    pub cont: PlannerSummary,
    /// The SHM planner.
    pub shm: PlannerSummary,
    /// Two-sided paired t-test p-value, SHM against CONT discounted returns.
    pub p_value: f64,
    /// SHM time per step / CONT time per step.
    pub time_ratio: f64,
}

fn summarise_planner(recs: &[&Record]) -> PlannerSummary {
    let n = recs.len().max(1) as f64;
    let returns: Vec<f64> = recs.iter().map(|r| r.discounted_return).collect();
    let totals: Vec<f64> = recs.iter().map(|r| r.total_reward).collect();
    let steps: usize = recs.iter().map(|r| r.steps).sum();
    let secs: f64 = recs.iter().map(|r| r.plan_seconds).sum();
    PlannerSummary {
        reward: mean_ci(&returns),
        total_reward: mean_ci(&totals),
        ms_per_step: if steps > 0 {
            1e3 * secs / steps as f64
        } else {
            0.0
        },
        max_step_ms: 1e3 * recs.iter().map(|r| r.max_step_seconds).fold(0.0, f64::max),
        cpu_ms_per_step: if steps > 0 {
            1e3 * recs.iter().filter_map(|r| r.cpu_seconds).sum::<f64>() / steps as f64
        } else {
            0.0
        },
        steps: steps as f64 / n,
        branches: recs
            .iter()
            .map(|r| r.branches_per_sensing_node)
            .sum::<f64>()
            / n,
        depth: recs.iter().map(|r| r.mean_depth).sum::<f64>() / n,
        exited: recs.iter().filter(|r| r.terminated).count(),
        deprivations: recs.iter().map(|r| r.deprivations).sum(),
    }
}

/// The (CONT, SHM) episodes of one configuration, by trial.
type Pairs<'a> = BTreeMap<u64, [Option<&'a Record>; 2]>;

/// The table rows from a set of episodes (configurations in (map, dim) order; only trials that
/// both planners ran are paired).
pub fn summarise(records: &[Record]) -> Vec<Row> {
    let mut cells: BTreeMap<(usize, usize), Pairs<'_>> = BTreeMap::new();
    for r in records {
        let slot = cells
            .entry((map_order(&r.map), r.dim))
            .or_default()
            .entry(r.trial)
            .or_default();
        let i = usize::from(r.planner == "SHM");
        slot[i] = Some(r);
    }
    let mut rows = Vec::new();
    for pairs in cells.values() {
        let (mut cont, mut shm) = (Vec::new(), Vec::new());
        for [c, s] in pairs.values() {
            if let (Some(c), Some(s)) = (c, s) {
                cont.push(*c);
                shm.push(*s);
            }
        }
        let Some(first) = cont.first() else { continue };
        let a: Vec<f64> = shm.iter().map(|r| r.discounted_return).collect();
        let b: Vec<f64> = cont.iter().map(|r| r.discounted_return).collect();
        let cs = summarise_planner(&cont);
        let ss = summarise_planner(&shm);
        rows.push(Row {
            map: first.map.clone(),
            rocks: first.rocks,
            dim: first.dim,
            trials: cont.len(),
            p_value: paired_t_p(&a, &b),
            time_ratio: if cs.ms_per_step > 0.0 {
                ss.ms_per_step / cs.ms_per_step
            } else {
                0.0
            },
            cont: cs,
            shm: ss,
        });
    }
    rows
}

fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let err = || format!("--shard {s}: expected i/n with 1 <= i <= n");
    let (i, n) = s.split_once('/').ok_or_else(err)?;
    let i: u64 = i.trim().parse().map_err(|_| err())?;
    let n: u64 = n.trim().parse().map_err(|_| err())?;
    if n == 0 || i == 0 || i > n {
        return Err(err());
    }
    Ok((i, n))
}

/// A description of this machine: CPU model and logical cores.
pub fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!("{model}, {cores} logical cores")
}

fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!("shm-sim {}", args.join(" "))
}

/// The settings and the configurations `args` asks for (after `--quick`).
fn plan_run(args: &StudyArgs) -> Result<(Settings, Vec<MapId>, Vec<usize>, PathBuf), String> {
    let mut s = Settings {
        seed: args.seed,
        trials: args.trials,
        sims: args.sims,
        depth: args.depth,
        particles: args.particles,
        node_particles: args.node_particles,
        ucb_c: args.ucb_c,
        epsilon: args.epsilon,
        k_o: args.k_o,
        alpha_o: args.alpha_o,
        max_steps: args.max_steps,
    };
    let mut dims = args.dims.clone();
    let mut out = args.out.clone();
    if args.quick {
        s.trials = 3;
        s.sims = 200;
        s.max_steps = 30;
        dims = vec![5, 50];
        out = out.join("quick");
    }
    s.search()
        .validate()
        .map_err(|e| format!("search settings: {e}"))?;
    if let Some(d) = dims.iter().find(|d| !SUPPORTED_DIMS.contains(d)) {
        return Err(format!("dimension {d} is not one of {SUPPORTED_DIMS:?}"));
    }
    dims.sort_unstable();
    dims.dedup();
    let mut maps: Vec<MapId> = args.maps.iter().map(|m| m.id()).collect();
    maps.sort_by_key(|m| map_order(m.name()));
    maps.dedup();
    if maps.is_empty() || dims.is_empty() || s.trials == 0 {
        return Err("nothing to run".into());
    }
    Ok((s, maps, dims, out))
}

/// Runs the episodes of the given configurations and trials; the records come back sorted.
pub fn run_records(
    settings: &Settings,
    maps: &[MapId],
    dims: &[usize],
    trials: &[u64],
    threads: Option<usize>,
    bar: &ProgressBar,
) -> Result<Vec<Record>, String> {
    let pool = pool(threads);
    let mut records = Vec::new();
    for &map in maps {
        for &dim in dims {
            let mut cell = match dim {
                5 => run_cell::<5>(map, settings, trials, &pool, bar)?,
                10 => run_cell::<10>(map, settings, trials, &pool, bar)?,
                20 => run_cell::<20>(map, settings, trials, &pool, bar)?,
                30 => run_cell::<30>(map, settings, trials, &pool, bar)?,
                40 => run_cell::<40>(map, settings, trials, &pool, bar)?,
                50 => run_cell::<50>(map, settings, trials, &pool, bar)?,
                d => return Err(format!("dimension {d} is not one of {SUPPORTED_DIMS:?}")),
            };
            records.append(&mut cell);
        }
    }
    records.sort_by_key(Record::key);
    Ok(records)
}

/// One configuration: every (trial, planner) job, spread over the pool's threads, each thread
/// with one planner workspace that it reuses.
fn run_cell<const D: usize>(
    map: MapId,
    settings: &Settings,
    trials: &[u64],
    pool: &rayon::ThreadPool,
    bar: &ProgressBar,
) -> Result<Vec<Record>, String> {
    let problem = ExtRockSample::<D>::map(map, SensorParams::DEFAULT).map_err(|e| e.to_string())?;
    let jobs: Vec<(u64, PlannerKind)> = trials
        .iter()
        .flat_map(|&t| [(t, PlannerKind::Shm), (t, PlannerKind::Pomcpow)])
        .collect();
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Record>> = Mutex::new(Vec::with_capacity(jobs.len()));
    pool.broadcast(|_| {
        let mut ws: Option<Workspace<ExtRockSample<D>>> = None;
        loop {
            let j = next.fetch_add(1, Ordering::Relaxed);
            let Some(&(trial, planner)) = jobs.get(j) else {
                break;
            };
            let ws = ws.get_or_insert_with(Workspace::new);
            let rec = run_one(&problem, map, ws, settings, trial, planner);
            bar.inc(1);
            if let Ok(mut v) = out.lock() {
                v.push(rec);
            }
        }
    });
    out.into_inner()
        .map_err(|_| "a worker thread panicked".to_string())
}

/// One episode of one planner on one trial.
pub fn run_one<const D: usize>(
    problem: &ExtRockSample<D>,
    map: MapId,
    ws: &mut Workspace<ExtRockSample<D>>,
    settings: &Settings,
    trial: u64,
    planner: PlannerKind,
) -> Record {
    let seeds = trial_seeds(settings.seed, trial);
    let mut truth_rng = rng_from_seed(seeds.0 ^ 0x5EED);
    let truth = problem.sample_initial(&mut truth_rng);
    let cfg = settings.episode(planner);
    let cpu0 = thread_cpu_seconds();
    let res = run_episode(problem, ws, &cfg, truth, seeds, |g| {
        problem.sample_initial(g)
    });
    Record {
        map: map.name().into(),
        rocks: problem.num_rocks(),
        dim: D,
        planner: if planner == PlannerKind::Shm {
            "SHM".into()
        } else {
            "CONT".into()
        },
        trial,
        discounted_return: res.discounted_return,
        total_reward: res.total_reward,
        steps: res.steps,
        plan_seconds: res.step_seconds.iter().sum(),
        max_step_seconds: res.step_seconds.iter().copied().fold(0.0, f64::max),
        cpu_seconds: thread_cpu_seconds().zip(cpu0).map(|(b, a)| b - a),
        simulations: res.simulations,
        branches_per_sensing_node: res.branches_per_sensing_node,
        mean_depth: res.mean_depth,
        deprivations: res.deprivations,
        arena_full: res.arena_full,
        terminated: res.terminated,
        actions: res.actions,
    }
}

/// CPU time of the calling thread, seconds (Linux: first field of `/proc/thread-self/schedstat`,
/// nanoseconds on the CPU).
pub fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn progress(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} elapsed {elapsed} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("extended RockSample");
    bar
}

/// Runs `shm-sim rocksample`.
pub fn run(args: &StudyArgs) -> Result<(), String> {
    let (settings, maps, dims, out) = plan_run(args)?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let trials: Vec<u64> = (0..settings.trials)
        .filter(|t| shard.is_none_or(|(i, n)| t % n == i - 1))
        .collect();
    let threads = args
        .threads
        .unwrap_or_else(|| rayon::current_num_threads().max(1));
    let total = (maps.len() * dims.len() * trials.len() * 2) as u64;
    let bar = progress(total);
    let start = Instant::now();
    let records = run_records(&settings, &maps, &dims, &trials, Some(threads), &bar)?;
    bar.finish_and_clear();
    let meta = RunMeta {
        command: command_line(),
        machine: machine(),
        threads,
        shard: args.shard.clone(),
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    let raw = RawFile {
        settings,
        runs: vec![meta],
        records,
    };
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    match shard {
        Some((i, n)) => {
            let path = out.join(format!("raw-shard-{i}-of-{n}.json"));
            write_json(&path, &raw)?;
            println!(
                "shard {i}/{n}: {} episodes written to {}",
                raw.records.len(),
                path.display()
            );
            Ok(())
        }
        None => write_outputs(&raw, &out),
    }
}

/// Runs `shm-sim rocksample-merge`.
pub fn merge(args: &MergeArgs) -> Result<(), String> {
    let raws: Vec<RawFile> = args
        .inputs
        .iter()
        .map(|p| read_raw(p))
        .collect::<Result<_, _>>()?;
    let merged = merge_raw(raws)?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    write_outputs(&merged, &args.out)
}

/// Merges raw files that share their settings; duplicate episodes must agree (timings aside).
pub fn merge_raw(raws: Vec<RawFile>) -> Result<RawFile, String> {
    let mut it = raws.into_iter();
    let Some(mut acc) = it.next() else {
        return Err("no input".into());
    };
    for r in it {
        if r.settings != acc.settings {
            return Err("inputs were run with different settings".into());
        }
        acc.runs.extend(r.runs);
        acc.records.extend(r.records);
    }
    acc.records.sort_by_key(Record::key);
    let mut dedup: Vec<Record> = Vec::with_capacity(acc.records.len());
    for r in acc.records {
        match dedup.last() {
            Some(last) if last.key() == r.key() => {
                if last.without_timing() != r.without_timing() {
                    return Err(format!(
                        "episode {} {}D trial {} {} differs between inputs",
                        r.map, r.dim, r.trial, r.planner
                    ));
                }
            }
            _ => dedup.push(r),
        }
    }
    acc.records = dedup;
    Ok(acc)
}

/// Runs `shm-sim rocksample-plot`.
pub fn plot_cmd(args: &PlotArgs) -> Result<(), String> {
    let raws: Vec<RawFile> = args
        .inputs
        .iter()
        .map(|p| read_raw(p))
        .collect::<Result<_, _>>()?;
    let records: Vec<Record> = raws.into_iter().flat_map(|r| r.records).collect();
    let rows = summarise(&records);
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(&args.out, plot::svg(&rows))
        .map_err(|e| format!("{}: {e}", args.out.display()))?;
    println!("wrote {}", args.out.display());
    Ok(())
}

fn read_raw(path: &Path) -> Result<RawFile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn write_json<T: serde::Serialize>(path: &Path, v: &T) -> Result<(), String> {
    let text = serde_json::to_string_pretty(v).map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn write_outputs(raw: &RawFile, out: &Path) -> Result<(), String> {
    let rows = summarise(&raw.records);
    let md = markdown(raw, &rows);
    print!("{}", table_text(&rows));
    write_json(&out.join("raw.json"), raw)?;
    write_json(&out.join("summary.json"), &rows)?;
    std::fs::write(out.join("table.md"), md).map_err(|e| e.to_string())?;
    std::fs::write(out.join("table.csv"), csv(&rows)).map_err(|e| e.to_string())?;
    let dims: std::collections::BTreeSet<usize> = rows.iter().map(|r| r.dim).collect();
    if dims.len() >= 2 {
        std::fs::write(out.join("plot.svg"), plot::svg(&rows)).map_err(|e| e.to_string())?;
    }
    println!(
        "wrote {}/{{raw.json,summary.json,table.md,table.csv}}",
        out.display()
    );
    Ok(())
}

fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// The table as fixed-width text for the terminal.
pub fn table_text(rows: &[Row]) -> String {
    let mut s = format!(
        "{:<6} {:>5} {:>4} | {:>14} {:>14} {:>8} | {:>9} {:>9} {:>6} | {:>7} {:>7} | {:>5} {:>5} | {:>5} {:>5}\n",
        "map",
        "rocks",
        "dim",
        "reward CONT",
        "reward SHM",
        "p",
        "ms CONT",
        "ms SHM",
        "ratio",
        "cpuC",
        "cpuS",
        "brC",
        "brS",
        "dpC",
        "dpS"
    );
    for r in rows {
        s += &format!(
            "{:<6} {:>5} {:>4} | {:>14} {:>14} {:>8} | {:>9.2} {:>9.2} {:>6.2} | {:>7.2} {:>7.2} | {:>5.2} {:>5.2} | {:>5.1} {:>5.1}\n",
            r.map,
            r.rocks,
            format!("{}D", r.dim),
            r.cont.reward.to_string(),
            r.shm.reward.to_string(),
            fmt_p(r.p_value),
            r.cont.ms_per_step,
            r.shm.ms_per_step,
            r.time_ratio,
            r.cont.cpu_ms_per_step,
            r.shm.cpu_ms_per_step,
            r.cont.branches,
            r.shm.branches,
            r.cont.depth,
            r.shm.depth
        );
    }
    s
}

/// The Table I layout in Markdown, with the settings and provenance.
pub fn markdown(raw: &RawFile, rows: &[Row]) -> String {
    let s = &raw.settings;
    let mut t = String::from("# Extended RockSample: SHM against continuous POMCPOW (Table I)\n\n");
    t += "Reward is the discounted return Σ γᵗ rₜ (mean ± 95 % CI over the paired trials); p is the\n";
    t += "two-sided paired t-test of SHM against CONT; time is the planner's mean wall-clock time per\n";
    t += "decision; branches are the mean children per visited sensing node; depth is the mean\n";
    t += "deepest tree level reached per step.\n\n";
    t += "| Map | Rocks | Dim | Reward CONT | Reward SHM | p | ms/step CONT | ms/step SHM | SHM/CONT | Branches CONT | Branches SHM | Depth CONT | Depth SHM |\n";
    t += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        let (bc, bs) = if r.shm.reward.mean >= r.cont.reward.mean {
            ("", "**")
        } else {
            ("**", "")
        };
        t += &format!(
            "| {} | {} | {}D | {bc}{}{bc} | {bs}{}{bs} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} |\n",
            r.map,
            r.rocks,
            r.dim,
            r.cont.reward,
            r.shm.reward,
            fmt_p(r.p_value),
            r.cont.ms_per_step,
            r.shm.ms_per_step,
            r.time_ratio,
            r.cont.branches,
            r.shm.branches,
            r.cont.depth,
            r.shm.depth
        );
    }
    t += "\n## Settings\n\n";
    t += &format!(
        "seed {}, {} paired trials per configuration, {} simulations per step, horizon {}, {} belief particles, \
         ≤ {} particles per POMCPOW observation node (the SHM tree keeps none), UCB c = {}, ε = {}, k_o = {}, α_o = {}, ≤ {} steps per episode.\n\n",
        s.seed, s.trials, s.sims, s.depth, s.particles, s.node_particles, s.ucb_c, s.epsilon, s.k_o,
        s.alpha_o, s.max_steps
    );
    t += "## Provenance\n\n";
    for m in &raw.runs {
        t += &format!(
            "- `{}`{} on {} with {} threads: {:.0} s wall-clock\n",
            m.command,
            m.shard
                .as_ref()
                .map(|s| format!(" (shard {s})"))
                .unwrap_or_default(),
            m.machine,
            m.threads,
            m.wall_seconds
        );
    }
    t += "\n## Undiscounted reward, steps, exits\n\n";
    t += "Thread CPU ms/step counts the worker thread's CPU time over the episode (planning and\n";
    t += "belief update) per step; unlike wall-clock time it does not grow when other processes share\n";
    t += "the cores.\n\n";
    t += "| Map | Dim | Total CONT | Total SHM | Steps CONT | Steps SHM | Exited CONT | Exited SHM | Max ms CONT | Max ms SHM | CPU ms/step CONT | CPU ms/step SHM |\n";
    t += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        t += &format!(
            "| {} | {}D | {} | {} | {:.1} | {:.1} | {}/{} | {}/{} | {:.1} | {:.1} | {:.2} | {:.2} |\n",
            r.map,
            r.dim,
            r.cont.total_reward,
            r.shm.total_reward,
            r.cont.steps,
            r.shm.steps,
            r.cont.exited,
            r.trials,
            r.shm.exited,
            r.trials,
            r.cont.max_step_ms,
            r.shm.max_step_ms,
            r.cont.cpu_ms_per_step,
            r.shm.cpu_ms_per_step
        );
    }
    t
}

/// The rows as CSV.
pub fn csv(rows: &[Row]) -> String {
    let mut t = String::from(
        "map,rocks,dim,trials,reward_cont,ci_cont,reward_shm,ci_shm,p_value,ms_cont,ms_shm,time_ratio,\
         branches_cont,branches_shm,depth_cont,depth_shm,total_cont,total_shm,steps_cont,steps_shm,\
         exited_cont,exited_shm,deprivations_cont,deprivations_shm,cpu_ms_cont,cpu_ms_shm\n",
    );
    for r in rows {
        t += &format!(
            "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.6},{:.4},{:.4},{:.4},{:.4},{:.4},{:.3},{:.3},{:.4},{:.4},{:.2},{:.2},{},{},{},{},{:.4},{:.4}\n",
            r.map,
            r.rocks,
            r.dim,
            r.trials,
            r.cont.reward.mean,
            r.cont.reward.ci95,
            r.shm.reward.mean,
            r.shm.reward.ci95,
            r.p_value,
            r.cont.ms_per_step,
            r.shm.ms_per_step,
            r.time_ratio,
            r.cont.branches,
            r.shm.branches,
            r.cont.depth,
            r.shm.depth,
            r.cont.total_reward.mean,
            r.shm.total_reward.mean,
            r.cont.steps,
            r.shm.steps,
            r.cont.exited,
            r.shm.exited,
            r.cont.deprivations,
            r.shm.deprivations,
            r.cont.cpu_ms_per_step,
            r.shm.cpu_ms_per_step
        );
    }
    t
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn tiny() -> Settings {
        Settings {
            seed: 7,
            trials: 4,
            sims: 30,
            depth: 15,
            particles: 200,
            node_particles: 32,
            ucb_c: 10.0,
            epsilon: 1e-4,
            k_o: 4.0,
            alpha_o: 0.25,
            max_steps: 8,
        }
    }

    #[test]
    fn shards_merge_to_the_unsharded_result_for_any_thread_count() {
        let s = tiny();
        let maps = [MapId::M5x5];
        let dims = [5, 10];
        let bar = ProgressBar::hidden();
        let all: Vec<u64> = (0..s.trials).collect();
        let whole = run_records(&s, &maps, &dims, &all, Some(2), &bar).unwrap();
        assert_eq!(whole.len(), 16);
        let mut shards = Vec::new();
        for i in 1..=3u64 {
            let trials: Vec<u64> = all.iter().copied().filter(|t| t % 3 == i - 1).collect();
            let records = run_records(&s, &maps, &dims, &trials, Some(1), &bar).unwrap();
            shards.push(RawFile {
                settings: s.clone(),
                runs: vec![],
                records,
            });
        }
        // Through JSON, as `rocksample-merge` reads them: floats must survive exactly.
        let shards: Vec<RawFile> = shards
            .iter()
            .map(|r| serde_json::from_str(&serde_json::to_string(r).unwrap()).unwrap())
            .collect();
        let merged = merge_raw(shards).unwrap();
        let strip = |v: &[Record]| v.iter().map(Record::without_timing).collect::<Vec<_>>();
        assert_eq!(strip(&merged.records), strip(&whole));
        let a = summarise(&merged.records);
        let b = summarise(&whole);
        assert_eq!(a.len(), 2);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.shm.reward, y.shm.reward);
            assert_eq!(x.cont.reward, y.cont.reward);
            assert_eq!(x.p_value, y.p_value);
        }
        // Different settings do not merge.
        let mut other = tiny();
        other.sims = 31;
        let r1 = RawFile {
            settings: s,
            runs: vec![],
            records: vec![],
        };
        let r2 = RawFile {
            settings: other,
            runs: vec![],
            records: vec![],
        };
        assert!(merge_raw(vec![r1, r2]).is_err());
    }

    #[test]
    fn shard_syntax() {
        assert_eq!(parse_shard("2/4"), Ok((2, 4)));
        assert!(parse_shard("0/4").is_err());
        assert!(parse_shard("5/4").is_err());
        assert!(parse_shard("x").is_err());
    }

    #[test]
    fn outputs_render() {
        let s = tiny();
        let bar = ProgressBar::hidden();
        let records = run_records(&s, &[MapId::M5x5], &[5, 50], &[0, 1], Some(1), &bar).unwrap();
        let raw = RawFile {
            settings: s,
            runs: vec![],
            records,
        };
        let rows = summarise(&raw.records);
        assert_eq!(rows.len(), 2);
        assert!(markdown(&raw, &rows).contains("| 5x5 | 4 | 5D |"));
        assert_eq!(csv(&rows).lines().count(), 3);
        let svg = plot::svg(&rows);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    }
}
