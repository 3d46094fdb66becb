//! `shm-sim rocksample-ablation`: the 2 × 2 of branching rule × descent rule on Table I's
//! configurations.
//!
//! Table I's two planners differ in two things, both carried by their `Branching` rule: how a
//! sensing step branches (SHM: on the inferred ỹ; POMCPOW: on raw observations with progressive
//! widening) and how the descent continues below an existing child (SHM: with the state that
//! generated the branch; POMCPOW: with a state drawn from the node's stored, likelihood-weighted
//! particles). The core's descent wrappers ([`shm_core::planner::descent`]) swap only the descent,
//! so the four columns are
//!
//! | column | branching | descent |
//! |---|---|---|
//! | `SHM` | inferred ỹ | continue from the generating state (Table I's SHM) |
//! | `SHM-P` | inferred ỹ | draw from the node's particles (`ParticleDescent<ShmBranching>`) |
//! | `CONT-C` | raw observation, widening | continue (`ContinueDescent<ContinuousBranching>`) |
//! | `CONT` | raw observation, widening | draw from the node's particles (Table I's CONT) |
//!
//! Every column plays the same paired trials as Table I (`trial_seeds(seed, trial)`; the truth
//! of a trial is drawn from its world seed), with the same budget, depth, belief, search
//! constants and rollout policy. `SHM` and `CONT` with Table I's settings are Table I's records
//! exactly, so `--reuse results/rocksample/raw.json` takes them from that file (the settings
//! must match) instead of re-running them.
//!
//! ## Why the truths are shared across dimensions
//! As in Table I, trial t of every dimension of a map starts from the same true rock qualities
//! (the observation noise, and so the episodes, differ with the dimension). The ablation keeps
//! this so that its `SHM` and `CONT` columns are Table I's records bit for bit (checked by the
//! reproduction test through `--reuse`'s settings check). The cost is that the four dimensions
//! of a map are not independent replications; the Holm adjustment over a comparison's 12 tests
//! is valid under any dependence between them.
//!
//! ## Outputs (`--out`, default `results/rocksample/ablation/`)
//! `raw.json` (the `rocksample` raw format, planners named by column) and `table.md`: the
//! columns per configuration and, for each comparison, the paired difference, the two-sided
//! paired t-test p-value and its Holm-adjusted value over the comparison's configurations.

use super::*;
use crate::cli::values::{
    count_u32, count_u64, count_usize, depth, f32_of, non_negative, positive, threads, unit_closed,
    unit_half_open, usize_in,
};
use crate::episode::{run_with, HOST_BELIEF, HOST_EDGES, HOST_NODES, HOST_TREE_PARTICLES};
use crate::stats::holm;
use shm_core::agent::Agent;
use shm_core::belief::ParticleBelief;
use shm_core::planner::{ContinueDescent, ContinuousBranching, ParticleDescent, ShmBranching};
use shm_core::problem::Problem;
use std::fmt::Write as _;

/// A column of the ablation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum Column {
    /// Inferred ỹ, continue (Table I's SHM).
    Shm,
    /// Inferred ỹ, draw from the node's particles.
    ShmP,
    /// Raw observations, continue.
    ContC,
    /// Raw observations, draw from the node's particles (Table I's CONT).
    Cont,
}

impl Column {
    /// The planner name in the records.
    pub fn name(self) -> &'static str {
        match self {
            Column::Shm => "SHM",
            Column::ShmP => "SHM-P",
            Column::ContC => "CONT-C",
            Column::Cont => "CONT",
        }
    }
}

/// Arguments of `rocksample-ablation` (defaults: Table I's settings).
#[derive(Clone, Debug, clap::Args)]
pub struct AblationArgs {
    /// Paired seeds per configuration.
    #[arg(long, default_value_t = 100, value_parser = count_u64())]
    pub trials: u64,
    /// Columns to run. Each value at most once (a repeat is refused).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "shm,shm-p,cont-c,cont"
    )]
    pub columns: Vec<Column>,
    /// Maps to run. Each value at most once (a repeat is refused).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "5x5,7x7,15x15"
    )]
    pub maps: Vec<MapArg>,
    /// Observation dimensions (from 5, 10, 20, 30, 40, 50). Each value at most once (a repeat is refused).
    #[arg(long, value_delimiter = ',', default_value = "5,10,30,50", value_parser = supported_dim)]
    pub dims: Vec<usize>,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulations per planning step.
    #[arg(long, default_value_t = 1000, value_parser = count_u32())]
    pub sims: u32,
    /// Search horizon.
    #[arg(long, default_value_t = 40, value_parser = depth())]
    pub depth: u16,
    /// Execution-belief particles.
    #[arg(long, default_value_t = 2000, value_parser = usize_in(1, HOST_BELIEF))]
    pub particles: usize,
    /// Most particles an observation node keeps (CONT, CONT-C and SHM-P).
    #[arg(long, default_value_t = SearchConfig::DEFAULT.max_node_particles, value_parser = count_u32())]
    pub node_particles: u32,
    /// UCB1 exploration constant.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.ucb_c, value_parser = f32_of(non_negative), allow_negative_numbers = true)]
    pub ucb_c: f32,
    /// SHM branching threshold ε.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.epsilon, value_parser = f32_of(unit_half_open), allow_negative_numbers = true)]
    pub epsilon: f32,
    /// Observation widening k_o.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.k_o, value_parser = f32_of(positive), allow_negative_numbers = true)]
    pub k_o: f32,
    /// Observation widening exponent α_o.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.alpha_o, value_parser = f32_of(unit_closed), allow_negative_numbers = true)]
    pub alpha_o: f32,
    /// Episode step limit.
    #[arg(long, default_value_t = 100, value_parser = count_usize())]
    pub max_steps: usize,
    /// Worker threads (default: all cores). Only the timings depend on it.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// A `rocksample` raw file with the same settings: its SHM and CONT records are taken for
    /// those columns instead of re-running them.
    #[arg(long)]
    pub reuse: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "results/rocksample/ablation/latest")]
    pub out: PathBuf,
}

type HostAgent<P, B> = Agent<
    P,
    B,
    ParticleBelief<<P as Problem>::State, HOST_BELIEF>,
    HOST_NODES,
    HOST_EDGES,
    HOST_TREE_PARTICLES,
>;

/// The agents one worker reuses.
struct Agents<P: Problem> {
    base: Workspace<P>,
    shm_p: Box<HostAgent<P, ParticleDescent<ShmBranching>>>,
    cont_c: Box<HostAgent<P, ContinueDescent<ContinuousBranching>>>,
}

impl<P: Problem> Agents<P> {
    fn new() -> Self {
        Self {
            base: Workspace::new(),
            shm_p: Box::new(Agent::new(ParticleDescent(ShmBranching))),
            cont_c: Box::new(Agent::new(ContinueDescent(ContinuousBranching))),
        }
    }
}

fn settings_of(a: &AblationArgs) -> Result<Settings, String> {
    let s = Settings {
        seed: a.seed,
        trials: a.trials,
        sims: a.sims,
        depth: a.depth,
        particles: a.particles,
        node_particles: a.node_particles,
        ucb_c: a.ucb_c,
        epsilon: a.epsilon,
        k_o: a.k_o,
        alpha_o: a.alpha_o,
        max_steps: a.max_steps,
    };
    s.search()
        .validate()
        .map_err(|e| format!("search settings: {e}"))?;
    if s.trials == 0 {
        return Err("nothing to run".into());
    }
    Ok(s)
}

fn one<const D: usize>(
    problem: &ExtRockSample<D>,
    map: MapId,
    ws: &mut Agents<ExtRockSample<D>>,
    s: &Settings,
    trial: u64,
    col: Column,
) -> Record {
    let planner = match col {
        Column::Shm | Column::ShmP => PlannerKind::Shm,
        Column::Cont | Column::ContC => PlannerKind::Pomcpow,
    };
    if matches!(col, Column::Shm | Column::Cont) {
        let mut r = run_one(problem, map, &mut ws.base, s, trial, planner);
        r.planner = col.name().into();
        return r;
    }
    // As `run_one`, on the wrapped agents.
    let seeds = trial_seeds(s.seed, trial);
    let mut truth_rng = rng_from_seed(seeds.0 ^ 0x5EED);
    let truth = problem.sample_initial(&mut truth_rng);
    let cfg = s.episode(planner);
    let cpu0 = thread_cpu_seconds();
    let prior = |g: &mut shm_core::rng::Rng| problem.sample_initial(g);
    let res = match col {
        Column::ShmP => run_with(problem, &mut *ws.shm_p, &cfg, false, truth, seeds, prior),
        _ => run_with(problem, &mut *ws.cont_c, &cfg, false, truth, seeds, prior),
    };
    Record {
        map: map.name().into(),
        rocks: problem.num_rocks(),
        dim: D,
        planner: col.name().into(),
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

fn cell<const D: usize>(
    map: MapId,
    s: &Settings,
    jobs: &[(u64, Column)],
    pool: &rayon::ThreadPool,
    bar: &ProgressBar,
) -> Result<Vec<Record>, String> {
    let problem = ExtRockSample::<D>::map(map, SensorParams::DEFAULT).map_err(|e| e.to_string())?;
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Record>> = Mutex::new(Vec::with_capacity(jobs.len()));
    pool.broadcast(|_| {
        let mut ws: Option<Agents<ExtRockSample<D>>> = None;
        loop {
            let j = next.fetch_add(1, Ordering::Relaxed);
            let Some(&(trial, col)) = jobs.get(j) else {
                break;
            };
            let ws = ws.get_or_insert_with(Agents::new);
            let rec = one(&problem, map, ws, s, trial, col);
            bar.inc(1);
            if let Ok(mut v) = out.lock() {
                v.push(rec);
            }
        }
    });
    out.into_inner()
        .map_err(|_| "a worker thread panicked".to_string())
}

/// The comparisons: (label, better-by-hypothesis column, other column).
pub const COMPARISONS: [(&str, Column, Column); 5] = [
    (
        "branching, both continuing: SHM − CONT-C",
        Column::Shm,
        Column::ContC,
    ),
    (
        "branching, both drawing from particles: SHM-P − CONT",
        Column::ShmP,
        Column::Cont,
    ),
    (
        "descent under SHM branching: SHM − SHM-P",
        Column::Shm,
        Column::ShmP,
    ),
    (
        "descent under POMCPOW branching: CONT-C − CONT",
        Column::ContC,
        Column::Cont,
    ),
    ("Table I: SHM − CONT", Column::Shm, Column::Cont),
];

type Configs = Vec<(String, usize)>;

/// One configuration's jobs: (map, dimension, (trial, column) pairs).
type Jobs = (MapId, usize, Vec<(u64, Column)>);

fn returns(records: &[Record], map: &str, dim: usize, col: Column) -> Vec<f64> {
    let mut v: Vec<(u64, f64)> = records
        .iter()
        .filter(|r| r.map == map && r.dim == dim && r.planner == col.name())
        .map(|r| (r.trial, r.discounted_return))
        .collect();
    v.sort_by_key(|x| x.0);
    v.into_iter().map(|x| x.1).collect()
}

/// The table of a raw file.
pub fn ablation_markdown(raw: &RawFile, cols: &[Column]) -> String {
    let mut configs: Configs = Vec::new();
    for r in &raw.records {
        let c = (r.map.clone(), r.dim);
        if !configs.contains(&c) {
            configs.push(c);
        }
    }
    configs.sort_by_key(|(m, d)| (map_order(m), *d));
    let s = &raw.settings;
    let mut m = String::new();
    let _ = writeln!(m, "# Extended RockSample: branching rule × descent rule\n");
    let _ = writeln!(
        m,
        "Discounted return (mean ± 95 % CI over {} paired trials per configuration). SHM and CONT \
         are Table I's planners; SHM-P is SHM's branching with POMCPOW's descent (the next state \
         drawn from the node's stored particles), CONT-C is POMCPOW's branching with SHM's \
         descent (continuing with the state that generated the branch). Module docs: \
         `host-sim/src/rocksample_study/ablation.rs`.\n",
        s.trials
    );
    let _ = write!(m, "| Map | Dim |");
    for c in cols {
        let _ = write!(m, " {} |", c.name());
    }
    let _ = writeln!(m);
    let _ = writeln!(m, "|---|---|{}", "---|".repeat(cols.len()));
    for (map, dim) in &configs {
        let _ = write!(m, "| {map} | {dim}D |");
        for c in cols {
            let _ = write!(m, " {} |", mean_ci(&returns(&raw.records, map, *dim, *c)));
        }
        let _ = writeln!(m);
    }
    for (label, a, b) in COMPARISONS {
        if !cols.contains(&a) || !cols.contains(&b) {
            continue;
        }
        let mut diffs = Vec::new();
        let mut ps = Vec::new();
        for (map, dim) in &configs {
            let x = returns(&raw.records, map, *dim, a);
            let y = returns(&raw.records, map, *dim, b);
            let d: Vec<f64> = x.iter().zip(&y).map(|(p, q)| p - q).collect();
            diffs.push(mean_ci(&d));
            ps.push(paired_t_p(&x, &y));
        }
        let adj = holm(&ps);
        let pooled = diffs.iter().map(|d| d.mean).sum::<f64>() / diffs.len().max(1) as f64;
        let _ = writeln!(
            m,
            "\n## {label}\n\nMean over the {} configurations: {pooled:+.2}. p: two-sided paired \
             t-test; Holm: adjusted over the {} tests of this comparison.\n",
            configs.len(),
            configs.len()
        );
        let _ = writeln!(
            m,
            "| Map | Dim | difference | p | p (Holm) |\n|---|---|---|---|---|"
        );
        for (i, (map, dim)) in configs.iter().enumerate() {
            let _ = writeln!(
                m,
                "| {map} | {dim}D | {:+.2} ± {:.2} | {} | {} |",
                diffs[i].mean,
                diffs[i].ci95,
                crate::stats::p_text(ps[i]),
                crate::stats::p_text(adj[i])
            );
        }
    }
    let _ = writeln!(m, "\n## Settings\n");
    let _ = writeln!(
        m,
        "seed {}, {} paired trials, {} simulations per step, horizon {}, {} belief particles, \
         ≤ {} particles per node, UCB c = {}, ε = {}, k_o = {}, α_o = {}, ≤ {} steps.\n",
        s.seed,
        s.trials,
        s.sims,
        s.depth,
        s.particles,
        s.node_particles,
        s.ucb_c,
        s.epsilon,
        s.k_o,
        s.alpha_o,
        s.max_steps
    );
    let _ = writeln!(m, "## Provenance\n");
    for r in &raw.runs {
        let _ = writeln!(
            m,
            "- `{}` on {} with {} threads: {:.0} s wall-clock",
            r.command, r.machine, r.threads, r.wall_seconds
        );
    }
    m
}

/// Runs `shm-sim rocksample-ablation`.
pub fn ablation(args: &AblationArgs) -> Result<(), String> {
    let s = settings_of(args)?;
    let mut cols = args.columns.clone();
    cols.sort();
    cols.dedup();
    let mut dims = args.dims.clone();
    if let Some(d) = dims.iter().find(|d| !SUPPORTED_DIMS.contains(d)) {
        return Err(format!("dimension {d} is not one of {SUPPORTED_DIMS:?}"));
    }
    dims.sort_unstable();
    dims.dedup();
    let mut maps: Vec<MapId> = args.maps.iter().map(|m| m.id()).collect();
    maps.sort_by_key(|m| map_order(m.name()));
    maps.dedup();
    // Records taken from a Table I raw file.
    let mut reused: Vec<Record> = Vec::new();
    if let Some(p) = &args.reuse {
        let text = crate::cli::input::read_text(p, crate::cli::input::RAW_CAP)?;
        let raw: RawFile =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))?;
        let mut theirs = raw.settings.clone();
        theirs.trials = s.trials;
        if theirs != s {
            return Err(format!(
                "{}: its settings differ from this run's",
                p.display()
            ));
        }
        reused = raw
            .records
            .into_iter()
            .filter(|r| {
                r.trial < s.trials
                    && dims.contains(&r.dim)
                    && maps.iter().any(|m| m.name() == r.map)
                    && ((r.planner == "SHM" && cols.contains(&Column::Shm))
                        || (r.planner == "CONT" && cols.contains(&Column::Cont)))
            })
            .collect();
    }
    let threads = args
        .threads
        .unwrap_or_else(|| rayon::current_num_threads().max(1));
    let pool = pool(Some(threads));
    let start = Instant::now();
    let mut records = reused.clone();
    let mut todo: Vec<Jobs> = Vec::new();
    for &map in &maps {
        for &dim in &dims {
            let jobs: Vec<(u64, Column)> = (0..s.trials)
                .flat_map(|t| cols.iter().map(move |&c| (t, c)))
                .filter(|(t, c)| {
                    !reused.iter().any(|r| {
                        r.map == map.name()
                            && r.dim == dim
                            && r.trial == *t
                            && r.planner == c.name()
                    })
                })
                .collect();
            todo.push((map, dim, jobs));
        }
    }
    let total: usize = todo.iter().map(|x| x.2.len()).sum();
    let bar = progress(total as u64);
    bar.set_message("ablation");
    for (map, dim, jobs) in &todo {
        let mut c = match dim {
            5 => cell::<5>(*map, &s, jobs, &pool, &bar)?,
            10 => cell::<10>(*map, &s, jobs, &pool, &bar)?,
            20 => cell::<20>(*map, &s, jobs, &pool, &bar)?,
            30 => cell::<30>(*map, &s, jobs, &pool, &bar)?,
            40 => cell::<40>(*map, &s, jobs, &pool, &bar)?,
            50 => cell::<50>(*map, &s, jobs, &pool, &bar)?,
            d => return Err(format!("dimension {d} is not one of {SUPPORTED_DIMS:?}")),
        };
        records.append(&mut c);
    }
    bar.finish_and_clear();
    records.sort_by_key(Record::key);
    let raw = RawFile {
        settings: s,
        runs: vec![RunMeta {
            command: command_line(),
            machine: machine(),
            threads,
            shard: None,
            wall_seconds: start.elapsed().as_secs_f64(),
        }],
        records,
    };
    let md = ablation_markdown(&raw, &cols);
    print!("{md}");
    let mut files = Outputs::new();
    files.add_json(args.out.join("raw.json"), &raw)?;
    files.add(args.out.join("table.md"), md);
    files.commit()?;
    Ok(())
}

impl AblationArgs {
    /// The checks before any work: the `--reuse` file readable, the output directory.
    pub fn check(&self) -> Result<(), String> {
        crate::cli::values::distinct("--columns", &self.columns)?;
        crate::cli::values::distinct("--maps", &self.maps)?;
        crate::cli::values::distinct("--dims", &self.dims)?;
        let records = (self.columns.len() * self.maps.len() * self.dims.len()) as u64;
        crate::cli::ceiling::check_memory(
            "--trials",
            self.trials,
            records,
            crate::cli::ceiling::RECORD_BYTES,
            "records per trial (the columns × the maps × the dimensions)",
        )?;
        crate::cli::ceiling::check_work(
            u128::from(self.trials)
                * u128::from(records)
                * self.max_steps as u128
                * u128::from(self.sims),
            &format!(
                "--trials {} × {records} column-configurations × --max-steps {} × --sims {}",
                self.trials, self.max_steps, self.sims
            ),
        )?;
        if let Some(p) = &self.reuse {
            read_raw(p).map_err(|e| format!("--reuse {e}"))?;
        }
        crate::cli::prepare_dir(&self.out, "--out", false).map(|_| ())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn holm_matches_a_hand_worked_case() {
        // Sorted 0.01, 0.02, 0.04, 0.5 (m = 4): 0.04, 0.06, 0.08, 0.5, monotone.
        let adj = holm(&[0.04, 0.5, 0.01, 0.02]);
        let want = [0.08, 0.5, 0.04, 0.06];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-12, "{adj:?}");
        }
        // Monotonicity: a larger raw p after a smaller one cannot get a smaller adjusted p.
        let adj = holm(&[0.03, 0.031]);
        assert!(
            (adj[0] - 0.06).abs() < 1e-12 && (adj[1] - 0.06).abs() < 1e-12,
            "{adj:?}"
        );
        assert_eq!(holm(&[0.9, 0.8]), vec![1.0, 1.0]);
    }

    #[test]
    fn the_wrapped_columns_run_and_the_plain_ones_are_table_one() {
        let s = Settings {
            seed: 3,
            trials: 2,
            sims: 30,
            depth: 12,
            particles: 100,
            node_particles: 16,
            ucb_c: 10.0,
            epsilon: 1e-4,
            k_o: 4.0,
            alpha_o: 0.25,
            max_steps: 6,
        };
        let bar = ProgressBar::hidden();
        let pool = pool(Some(1));
        let jobs: Vec<(u64, Column)> = (0..2)
            .flat_map(|t| [Column::Shm, Column::ShmP, Column::ContC, Column::Cont].map(|c| (t, c)))
            .collect();
        let recs = cell::<5>(MapId::M5x5, &s, &jobs, &pool, &bar).unwrap();
        assert_eq!(recs.len(), 8);
        let table = run_records(&s, &[MapId::M5x5], &[5], &[0, 1], Some(1), &bar).unwrap();
        for r in &recs {
            if r.planner == "SHM" || r.planner == "CONT" {
                let t = table
                    .iter()
                    .find(|x| x.trial == r.trial && x.planner == r.planner)
                    .unwrap();
                assert_eq!(t.without_timing(), r.without_timing());
            } else {
                assert_eq!(r.steps, r.actions.len());
                assert!(r.simulations > 0);
            }
        }
    }
}
