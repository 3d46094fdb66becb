//! `shm-sim frontier`: planning quality per unit of compute. For each problem, planner and
//! simulation budget it runs the same episodes and reports the discounted return (± 95 % CI)
//! against the median thread-CPU time of a planning step, and writes the points as JSON and
//! CSV with an SVG of the frontier.
//!
//! Time is the planning step's own thread CPU time (`CLOCK_THREAD_CPUTIME_ID`), so that a
//! run on a loaded machine, or on both cores at once, still measures the work of one core.
//! Raw search speed is each point's simulations over its total planning CPU time.

use crate::cli::values::{count_u32, count_usize, threads, tree_prior, PriorArg};
use crate::episode::{pool, Workspace};
use crate::episode::{run_episode, trial_seeds, EpisodeConfig, EpisodeResult, PlannerKind};
use crate::figure::{
    err, error_bars, font, legend, markers, padded, render, tick_label, title, LegendItem, Marker,
    CAPTION_SIZE, LABEL_SIZE, TICK_SIZE,
};
use crate::stats::{mean_ci, median, MeanCi};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor;
use rayon::prelude::*;
use shm_core::planner::{Budget, SearchConfig};
use shm_core::problem::Problem;
use shm_core::rng::rng_from_seed;
use shm_scenarios::ext_rocksample::{ExtRockSample, MapId, SensorParams};
use shm_scenarios::rocksample::RockSample;
use std::path::PathBuf;

/// A problem of the frontier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum FrontierProblem {
    /// Standard RockSample(7, 8).
    #[value(name = "rs78")]
    Rs78,
    /// Standard RockSample(11, 11).
    #[value(name = "rs1111")]
    Rs1111,
    /// Extended RockSample 15 × 15, 15 rocks, 50-dimensional spectra (Table I's settings).
    #[value(name = "ext1515-50d")]
    Ext1515,
}

impl FrontierProblem {
    fn name(self) -> &'static str {
        match self {
            Self::Rs78 => "RS(7,8)",
            Self::Rs1111 => "RS(11,11)",
            Self::Ext1515 => "extended RS 15x15/50D",
        }
    }
}

/// Arguments of `frontier`.
#[derive(Clone, Debug, clap::Args)]
pub struct FrontierArgs {
    /// Problems. Each value at most once (a repeat is refused).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "rs78,rs1111,ext1515-50d"
    )]
    pub problems: Vec<FrontierProblem>,
    /// Planners. Each value at most once (a repeat is refused).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "shm,pomcpow")]
    pub planners: Vec<PlannerKind>,
    /// Simulation budgets per step (the sweep). Each value at most once (a repeat is refused).
    #[arg(long, value_delimiter = ',', default_value = "250,1000,4000", value_parser = count_u32())]
    pub sims: Vec<u32>,
    /// Episodes per point on the standard RockSamples.
    #[arg(long, default_value_t = 200, value_parser = count_usize())]
    pub trials: usize,
    /// Episodes per point on extended RockSample (a 50D step costs far more).
    #[arg(long, default_value_t = 40, value_parser = count_usize())]
    pub ext_trials: usize,
    /// Keep the subtree of the real action and observation across steps.
    #[arg(long)]
    pub reuse: bool,
    /// The tree's preferred actions on the standard RockSamples (`rocksample-classic
    /// --tree-prior`); given twice, `none` and one prior, each planner runs with and without
    /// it (the prior's points are labelled "… + prior").
    #[arg(long, default_value = "none", value_parser = tree_prior)]
    pub tree_prior: Vec<PriorArg>,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores). Returns do not depend on it; CPU time per step is
    /// per thread.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// Output directory (relative to the current directory): frontier.json, frontier.csv,
    /// frontier.svg.
    #[arg(long, default_value = "results/frontier/latest")]
    pub out: PathBuf,
    /// Run shard i of n (1-based) of the sweep's points (problem × planner × prior × budget, in
    /// that nesting order): the points k with k mod n = i − 1, into `--out` as
    /// `shard-i-of-n.shard` (the points without their timings, for `frontier-merge`) and
    /// `frontier-shard-i-of-n.json` (with them). n may not exceed the number of points. Without
    /// the flag, a Slurm array task (`SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`) picks the
    /// shard; the flag wins when both are given.
    #[arg(long, value_parser = shm_shard::spec::parse, conflicts_with = "replot")]
    pub shard: Option<shm_shard::Shard>,
    /// Run nothing: redraw frontier.svg and frontier.csv from the frontier.json in `--out`.
    /// (The run's flags cannot be given with it: they would be ignored.)
    #[arg(long, conflicts_with_all = ["problems", "planners", "sims", "trials", "ext_trials", "reuse", "tree_prior", "seed", "threads"])]
    pub replot: bool,
}

impl FrontierArgs {
    /// The checks that need more than one value: the output directory, before any work.
    pub fn check(&self) -> Result<(), String> {
        crate::cli::values::distinct("--problems", &self.problems)?;
        crate::cli::values::distinct("--planners", &self.planners)?;
        crate::cli::values::distinct("--sims", &self.sims)?;
        let series = (self.planners.len() * self.tree_prior.len() * self.problems.len()) as u64;
        let points = series * self.sims.len() as u64;
        let episodes = self.trials.max(self.ext_trials);
        crate::cli::ceiling::check_memory(
            if self.trials >= self.ext_trials {
                "--trials"
            } else {
                "--ext-trials"
            },
            episodes as u64,
            points,
            crate::cli::ceiling::RECORD_BYTES,
            "episode records per count (one per point of the sweep)",
        )?;
        let sims: u128 = self.sims.iter().map(|&s| u128::from(s)).sum();
        crate::cli::ceiling::check_work(
            episodes as u128 * u128::from(series) * sims * 200,
            &format!(
                "--trials {episodes} × {series} series × the --sims values (sum {sims}) × up to 200 steps"
            ),
        )?;
        if self.planners.contains(&PlannerKind::Random) {
            return Err("--planners: random is not a planner with a budget".into());
        }
        let priors = self.tree_prior.iter().filter(|p| p.0.is_some()).count();
        let nones = self.tree_prior.len() - priors;
        if priors > 1 || nones > 1 {
            return Err(
                "--tree-prior: at most one prior and one none (their points would share a label)"
                    .into(),
            );
        }
        if priors > 0 && self.problems.contains(&FrontierProblem::Ext1515) {
            return Err("--tree-prior: RockSample's prior does not apply to ext1515-50d".into());
        }
        if self.replot {
            let json = self.out.join("frontier.json");
            read_points(&json).map_err(|e| format!("--out {e}"))?;
        }
        if let Some(s) = self.resolved_shard(false)? {
            let points = self.point_count();
            if s.count as usize > points {
                return Err(format!(
                    "--shard {}: {} shards of {points} points would leave shards without points (use n ≤ {points})",
                    s.label(),
                    s.count
                ));
            }
        }
        crate::cli::prepare_dir(&self.out, "--out", false).map(|_| ())
    }

    /// Points of the sweep.
    fn point_count(&self) -> usize {
        self.problems.len() * self.planners.len() * self.tree_prior.len() * self.sims.len()
    }

    /// The shard of this process: `--shard`, else a Slurm array task, else none.
    pub fn resolved_shard(&self, note: bool) -> Result<Option<shm_shard::Shard>, String> {
        let env = |k: &str| std::env::var(k).ok();
        if note && self.shard.is_some() && env("SLURM_ARRAY_TASK_ID").is_some() {
            eprintln!("shm-sim: note: --shard given; the Slurm array task is ignored");
        }
        Ok(shm_shard::resolve(self.shard, &env)?.map(|(s, _)| s))
    }

    /// What determines the points: a shard file's settings.
    fn shard_settings(&self) -> serde_json::Value {
        serde_json::json!({
            "problems": self.problems,
            "planners": self.planners.iter().map(ToString::to_string).collect::<Vec<_>>(),
            "tree_prior": self.tree_prior.iter().map(ToString::to_string).collect::<Vec<_>>(),
            "sims": self.sims,
            "trials": self.trials,
            "ext_trials": self.ext_trials,
            "reuse": self.reuse,
            "seed": self.seed,
        })
    }
}

/// Arguments of `frontier-merge`.
#[derive(Clone, Debug, clap::Args)]
pub struct FrontierMergeArgs {
    /// Shard files (`shard-i-of-n.shard`) of one sharded `frontier` run, or folders holding them. Each value at most once (a repeat is refused).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory.
    #[arg(
        long,
        default_value = "results/frontier/merged",
        conflicts_with = "status"
    )]
    pub out: PathBuf,
    /// Instead of merging, say how far the sharded run in each input folder is, shard by shard.
    #[arg(long, conflicts_with = "out")]
    pub status: bool,
}

impl FrontierMergeArgs {
    /// Checks the output directory before any work.
    pub fn check(&self) -> Result<(), String> {
        crate::cli::values::distinct_paths("the inputs", &self.inputs)?;
        if self.status {
            return Ok(());
        }
        crate::cli::prepare_dir(&self.out, "--out", false).map(|_| ())
    }
}

/// A point as its line of a shard file and of `points.jsonl`: its place `k` in the sweep and
/// the point without its timings (measurements, not part of the reproducible result).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct PointLine {
    k: usize,
    point: Point,
}

impl Point {
    /// The point with its timings zeroed.
    fn without_timing(&self) -> Point {
        Point {
            median_cpu_ms: 0.0,
            median_wall_ms: 0.0,
            sims_per_cpu_second: 0.0,
            ..self.clone()
        }
    }
}

fn point_line(k: usize, p: &Point) -> Result<String, String> {
    serde_json::to_string(&PointLine {
        k,
        point: p.without_timing(),
    })
    .map_err(|e| e.to_string())
}

/// `points.jsonl`: every point without its timings, in sweep order.
fn points_jsonl(points: &[Point]) -> Result<String, String> {
    let mut out = String::new();
    for (k, p) in points.iter().enumerate() {
        out.push_str(&point_line(k, p)?);
        out.push('\n');
    }
    Ok(out)
}

/// Runs `shm-sim frontier-merge`: the strict merge of a sharded sweep's shard files, with
/// each shard's timings from the `frontier-shard-i-of-n.json` beside it; or its `--status`.
pub fn merge(args: &FrontierMergeArgs) -> Result<(), String> {
    if args.status {
        for d in &args.inputs {
            print!("{}", shm_shard::status::report(d)?);
        }
        return Ok(());
    }
    let paths = crate::rocksample_study::shard_paths(&args.inputs)?;
    let m = shm_shard::merge(&paths)?;
    if m.header.command != "frontier" {
        return Err(format!(
            "shards of `{}`, not of `frontier`",
            m.header.command
        ));
    }
    let mut lines: Vec<PointLine> = m
        .records
        .iter()
        .enumerate()
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| format!("shard record {}: {e}", i + 1)))
        .collect::<Result<_, _>>()?;
    lines.sort_by_key(|l| l.k);
    if lines.iter().enumerate().any(|(i, l)| l.k != i) {
        return Err("the shards' points are not the sweep's points 0 to n-1".into());
    }
    let mut points: Vec<Point> = lines.into_iter().map(|l| l.point).collect();
    for p in &paths {
        let (h, recs) = shm_shard::file::read(p)?;
        let s = shm_shard::spec::parse(&h.shard)?;
        let side = p.with_file_name(format!("frontier-shard-{}-of-{}.json", s.index, s.count));
        if !side.is_file() {
            eprintln!(
                "shm-sim: warning: no {} beside shard {}: its points' timings are 0",
                side.display(),
                h.shard
            );
            continue;
        }
        let timed: Vec<PointLine> = {
            let text = crate::cli::input::read_text(&side, crate::cli::input::RAW_CAP)?;
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", side.display()))?
        };
        let mine: Vec<String> = timed
            .iter()
            .map(|l| point_line(l.k, &l.point))
            .collect::<Result<_, _>>()?;
        if mine != recs {
            return Err(format!(
                "{}: its points are not those of shard {} ({})",
                side.display(),
                h.shard,
                p.display()
            ));
        }
        for l in timed {
            if let Some(slot) = points.get_mut(l.k) {
                *slot = l.point;
            }
        }
    }
    println!(
        "merged {} shards of frontier ({} points, commit {})",
        m.shards,
        points.len(),
        m.header.commit
    );
    write_points(&args.out, &points)
}

/// Writes `frontier.json`, `frontier.csv`, `frontier.svg` and `points.jsonl`.
fn write_points(dir: &std::path::Path, points: &[Point]) -> Result<(), String> {
    let mut files = crate::cli::Outputs::new();
    files.add_json(dir.join("frontier.json"), &points)?;
    files.add(dir.join("frontier.csv"), csv(points));
    files.add(dir.join("frontier.svg"), svg(points));
    files.add(dir.join("points.jsonl"), points_jsonl(points)?);
    for f in files.commit()? {
        println!("wrote {}", f.display());
    }
    Ok(())
}

fn no_prior() -> String {
    "none".into()
}

fn read_points(json: &std::path::Path) -> Result<Vec<Point>, String> {
    let text = crate::cli::input::read_text(json, crate::cli::input::RAW_CAP)?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", json.display()))
}

/// One point of the frontier.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    /// Problem.
    pub problem: String,
    /// Planner.
    pub planner: String,
    /// Simulations per step.
    pub sims: u32,
    /// Tree reuse across steps.
    pub reuse: bool,
    /// The tree's preferred actions (`--tree-prior`), `none` for the plain UCB1.
    #[serde(default = "no_prior")]
    pub tree_prior: String,
    /// Episodes.
    pub trials: usize,
    /// Discounted return, mean ± 95 % CI.
    pub discounted_return: MeanCi,
    /// Median thread-CPU time of a planning step, ms.
    pub median_cpu_ms: f64,
    /// Median wall-clock time of a planning step, ms.
    pub median_wall_ms: f64,
    /// Simulations per second of planning CPU time.
    pub sims_per_cpu_second: f64,
    /// Mean steps per episode.
    pub mean_steps: f64,
    /// Mean simulations per step inherited from the previous step's tree.
    pub reused_per_step: f64,
    /// Per-episode discounted returns, in trial order (a run of the first k trials must give
    /// the first k of them).
    pub returns: Vec<f64>,
}

/// Runs the command and writes its outputs.
pub fn run(args: &FrontierArgs) -> Result<Vec<Point>, String> {
    if args.replot {
        let points = read_points(&args.out.join("frontier.json"))?;
        let mut files = crate::cli::Outputs::new();
        files.add(args.out.join("frontier.csv"), csv(&points));
        files.add(args.out.join("frontier.svg"), svg(&points));
        for f in files.commit()? {
            println!("wrote {}", f.display());
        }
        return Ok(points);
    }
    let pool = pool(args.threads);
    let shard = args.resolved_shard(true)?;
    let mut writer = match shard {
        Some(sh) => {
            let owned = (0..args.point_count())
                .filter(|&k| sh.owns(k as u64))
                .count();
            Some(shm_shard::ShardWriter::start(
                &args.out,
                sh,
                shm_shard::Header {
                    shm_shard: shm_shard::file::FORMAT,
                    command: "frontier".into(),
                    settings: args.shard_settings(),
                    commit: shm_shard::commit(),
                    shard: String::new(),
                    records: owned as u64,
                },
            )?)
        }
        None => None,
    };
    let mut points = Vec::new();
    let mut mine: Vec<PointLine> = Vec::new();
    println!(
        "{:<22} {:<8} {:>7} {:>16} {:>10} {:>10} {:>12}",
        "problem", "planner", "sims", "disc. return", "cpu ms", "wall ms", "sims/cpu-s"
    );
    let mut k = 0usize;
    for &problem in &args.problems {
        for &planner in &args.planners {
            for &prior in &args.tree_prior {
                for &sims in &args.sims {
                    let index = k;
                    k += 1;
                    if shard.is_some_and(|sh| !sh.owns(index as u64)) {
                        continue;
                    }
                    // A progress bar per point on a terminal (hidden when stderr is not one);
                    // the point's line follows it.
                    let n = if problem == FrontierProblem::Ext1515 {
                        args.ext_trials
                    } else {
                        args.trials
                    };
                    let bar = indicatif::ProgressBar::new(n as u64);
                    bar.set_style(
                        indicatif::ProgressStyle::with_template(
                            "{msg} [{bar:30}] {pos}/{len} episodes, eta {eta}",
                        )
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                    );
                    bar.set_message(format!(
                        "point {}/{}: {problem:?} {planner} {sims} sims",
                        index + 1,
                        args.point_count()
                    ));
                    let results =
                        pool.install(|| episodes(problem, planner, prior, sims, args, &bar));
                    bar.finish_and_clear();
                    let p = point(problem, planner, prior, sims, args.reuse, &results);
                    println!(
                        "{:<22} {:<8} {:>7} {:>16} {:>10.3} {:>10.3} {:>12.0}",
                        p.problem,
                        p.planner,
                        p.sims,
                        p.discounted_return.to_string(),
                        p.median_cpu_ms,
                        p.median_wall_ms,
                        p.sims_per_cpu_second
                    );
                    if let Some(w) = writer.as_mut() {
                        w.progress(&point_line(index, &p)?)?;
                        mine.push(PointLine {
                            k: index,
                            point: p.clone(),
                        });
                    }
                    points.push(p);
                }
            }
        }
    }
    if let (Some(sh), Some(w)) = (shard, writer) {
        let side = args
            .out
            .join(format!("frontier-shard-{}-of-{}.json", sh.index, sh.count));
        let mut files = crate::cli::Outputs::new();
        files.add_json(&side, &mine)?;
        files.commit()?;
        let lines: Vec<String> = mine
            .iter()
            .map(|l| point_line(l.k, &l.point))
            .collect::<Result<_, _>>()?;
        let path = w.finish(&lines)?;
        println!(
            "shard {}: {} points written to {} (timings: {})",
            sh.label(),
            lines.len(),
            path.display(),
            side.display()
        );
        return Ok(points);
    }
    write_points(&args.out, &points)?;
    Ok(points)
}

/// The episodes of one point, in trial order.
fn episodes(
    problem: FrontierProblem,
    planner: PlannerKind,
    prior: PriorArg,
    sims: u32,
    args: &FrontierArgs,
    bar: &indicatif::ProgressBar,
) -> Vec<EpisodeResult> {
    match problem {
        FrontierProblem::Rs78 | FrontierProblem::Rs1111 => {
            let mut p = if problem == FrontierProblem::Rs78 {
                RockSample::rs_7_8()
            } else {
                RockSample::rs_11_11()
            };
            p.set_tree_prior(prior.0);
            // The settings of `rocksample-classic`.
            let cfg = EpisodeConfig {
                planner,
                search: SearchConfig::DEFAULT,
                budget: Budget::new(sims, 60),
                particles: 1000,
                max_steps: 200,
                reuse: args.reuse,
            };
            run_all(&p, &cfg, args.seed, args.trials, bar, |p, r| {
                p.sample_initial(r)
            })
        }
        FrontierProblem::Ext1515 => {
            match ExtRockSample::<50>::map(MapId::M15x15, SensorParams::DEFAULT) {
                Ok(p) => {
                    // Table I's settings (`shm-sim rocksample` defaults).
                    let cfg = EpisodeConfig {
                        planner,
                        search: SearchConfig::DEFAULT,
                        budget: Budget::new(sims, 40),
                        particles: 2000,
                        max_steps: 100,
                        reuse: args.reuse,
                    };
                    run_all(&p, &cfg, args.seed, args.ext_trials, bar, |p, r| {
                        p.sample_initial(r)
                    })
                }
                Err(_) => Vec::new(),
            }
        }
    }
}

/// Runs `trials` episodes of `problem` in parallel; the truth and the agent's streams of
/// trial i come from the run seed and i alone.
fn run_all<P, F>(
    problem: &P,
    cfg: &EpisodeConfig,
    seed: u64,
    trials: usize,
    bar: &indicatif::ProgressBar,
    draw: F,
) -> Vec<EpisodeResult>
where
    P: Problem + Sync,
    P::State: Send,
    F: Fn(&P, &mut shm_core::rng::Rng) -> P::State + Sync,
{
    (0..trials)
        .into_par_iter()
        .map_init(Workspace::<P>::new, |ws, i| {
            let seeds = trial_seeds(seed, i as u64);
            let mut r = rng_from_seed(seeds.0 ^ 0x5EED);
            let truth = draw(problem, &mut r);
            let r = run_episode(problem, ws, cfg, truth, seeds, |g| draw(problem, g));
            bar.inc(1);
            r
        })
        .collect()
}

fn point(
    problem: FrontierProblem,
    planner: PlannerKind,
    prior: PriorArg,
    sims: u32,
    reuse: bool,
    results: &[EpisodeResult],
) -> Point {
    let returns: Vec<f64> = results.iter().map(|r| r.discounted_return).collect();
    let cpu: Vec<f64> = results
        .iter()
        .flat_map(|r| r.step_cpu_seconds.iter().copied())
        .collect();
    let wall: Vec<f64> = results
        .iter()
        .flat_map(|r| r.step_seconds.iter().copied())
        .collect();
    let total_cpu: f64 = cpu.iter().sum();
    let total_sims: u64 = results.iter().map(|r| r.simulations).sum();
    let steps: usize = results.iter().map(|r| r.steps).sum();
    Point {
        problem: problem.name().into(),
        planner: match prior.0 {
            None => planner.to_string(),
            Some(_) => format!("{planner} + prior"),
        },
        sims,
        reuse,
        tree_prior: prior.to_string(),
        trials: results.len(),
        discounted_return: mean_ci(&returns),
        median_cpu_ms: median(&cpu) * 1e3,
        median_wall_ms: median(&wall) * 1e3,
        sims_per_cpu_second: if total_cpu > 0.0 {
            total_sims as f64 / total_cpu
        } else {
            0.0
        },
        mean_steps: steps as f64 / results.len().max(1) as f64,
        reused_per_step: results.iter().map(|r| r.reused as f64).sum::<f64>() / steps.max(1) as f64,
        returns,
    }
}

/// `s` as one CSV field (RFC 4180): quoted, with quotes doubled, when it holds a comma, a
/// quote or a line break; problem names such as `RS(7,8)` do.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The points as CSV, one row each.
pub fn csv(points: &[Point]) -> String {
    let mut s = String::from(
        "problem,planner,sims,reuse,trials,return_mean,return_ci95,median_cpu_ms,median_wall_ms,sims_per_cpu_second,mean_steps,reused_per_step\n",
    );
    for p in points {
        s.push_str(&format!(
            "{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.0},{:.2},{:.1}\n",
            csv_field(&p.problem),
            csv_field(&p.planner),
            p.sims,
            p.reuse,
            p.trials,
            p.discounted_return.mean,
            p.discounted_return.ci95,
            p.median_cpu_ms,
            p.median_wall_ms,
            p.sims_per_cpu_second,
            p.mean_steps,
            p.reused_per_step
        ));
    }
    s
}

/// `v` rounded to two significant digits (log-axis ticks fall between round values).
fn two_significant(v: f64) -> f64 {
    if v <= 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powf(v.log10().floor() - 1.0);
    (v / scale).round() * scale
}

const SHM_COLOR: RGBColor = RGBColor(0x1f, 0x77, 0xb4);
const POMCPOW_COLOR: RGBColor = RGBColor(0xd6, 0x27, 0x28);

/// The planners a frontier may hold, as they are drawn.
const SERIES: [(&str, RGBColor, Marker); 4] = [
    ("SHM", SHM_COLOR, Marker::Circle),
    ("POMCPOW", POMCPOW_COLOR, Marker::Triangle),
    ("SHM + prior", RGBColor(0x2c, 0xa0, 0x2c), Marker::Square),
    (
        "POMCPOW + prior",
        RGBColor(0xff, 0x7f, 0x0e),
        Marker::Triangle,
    ),
];

/// Published returns of other planners, drawn on a problem's panel as labelled dashed lines:
/// (problem, label, discounted return). RS(7,8): POMCP (Silver and Veness 2010), DESPOT at 1 s
/// per step (Somani et al. 2013), the offline SARSOP policy (as reported there); RS(11,11):
/// POMCP. `docs/rocksample-classic.md` cites them.
pub const PUBLISHED: [(&str, &str, f64); 4] = [
    ("RS(7,8)", "POMCP 20.71", 20.71),
    ("RS(7,8)", "DESPOT (1 s) 20.93", 20.93),
    ("RS(7,8)", "SARSOP 21.39", 21.39),
    ("RS(11,11)", "POMCP 20.01", 20.01),
];

/// The colour of the published reference lines.
const PUBLISHED_COLOR: RGBColor = RGBColor(0x55, 0x55, 0x55);

/// One panel per problem: return (± 95 % CI) against median CPU ms per step, log-scaled, one
/// line per planner through its budgets, and the problem's published returns ([`PUBLISHED`])
/// as reference lines (the return axis always reaches them).
pub fn svg(points: &[Point]) -> String {
    let mut problems: Vec<&str> = Vec::new();
    for p in points {
        if !problems.contains(&p.problem.as_str()) {
            problems.push(&p.problem);
        }
    }
    let n = problems.len().max(1);
    let (w, head) = (560 * n as u32, 90u32);
    render(w, head + 420, |root| {
        title(root, "Return against planning CPU time per step")?;
        let (top, body) = root.split_vertically(head);
        let items: Vec<LegendItem> = SERIES
            .iter()
            .filter(|(name, _, _)| points.iter().any(|p| p.planner == *name))
            .map(|&(name, color, marker)| LegendItem::new(name, color, marker))
            .collect();
        legend(&top.margin(46, 4, 20, 20), &items, items.len().clamp(1, 2))?;
        for (area, name) in body.split_evenly((1, n)).iter().zip(&problems) {
            let here: Vec<&Point> = points.iter().filter(|p| p.problem == *name).collect();
            let xs: Vec<f64> = here
                .iter()
                .map(|p| p.median_cpu_ms.max(1e-3).log10())
                .collect();
            let (x0, x1) = padded(
                xs.iter().copied().fold(f64::INFINITY, f64::min),
                xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            let lo = here
                .iter()
                .map(|p| p.discounted_return.mean - p.discounted_return.ci95)
                .fold(f64::INFINITY, f64::min);
            let hi = here
                .iter()
                .map(|p| p.discounted_return.mean + p.discounted_return.ci95)
                .fold(f64::NEG_INFINITY, f64::max);
            let anchors: Vec<(&str, f64)> = PUBLISHED
                .iter()
                .filter(|(problem, _, _)| problem == name)
                .map(|&(_, label, v)| (label, v))
                .collect();
            let lo = anchors.iter().map(|a| a.1).fold(lo, f64::min);
            let hi = anchors.iter().map(|a| a.1).fold(hi, f64::max);
            let (y0, y1) = padded(lo, hi);
            let mut c = ChartBuilder::on(area)
                .caption(*name, font(CAPTION_SIZE))
                .margin(14)
                .x_label_area_size(50)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(err)?;
            c.configure_mesh()
                .x_desc("median CPU ms per step (log scale)")
                .y_desc("discounted return")
                .x_label_formatter(&|v| tick_label(two_significant(10f64.powf(*v))))
                .y_label_formatter(&|v| tick_label(*v))
                .label_style(font(TICK_SIZE))
                .axis_desc_style(font(LABEL_SIZE))
                .draw()
                .map_err(err)?;
            // The lowest label hangs below its line and the others stand on theirs, so that
            // two close anchors (POMCP 20.71, DESPOT 20.93) do not print over each other.
            let lowest = anchors.iter().map(|a| a.1).fold(f64::INFINITY, f64::min);
            for &(label, v) in &anchors {
                c.draw_series(std::iter::once(DashedPathElement::new(
                    vec![(x0, v), (x1, v)],
                    6,
                    4,
                    PUBLISHED_COLOR.stroke_width(1),
                )))
                .map_err(err)?;
                let side = if v == lowest && anchors.len() > 1 {
                    text_anchor::VPos::Top
                } else {
                    text_anchor::VPos::Bottom
                };
                let style = font(TICK_SIZE)
                    .color(&PUBLISHED_COLOR)
                    .pos(text_anchor::Pos::new(text_anchor::HPos::Left, side));
                c.draw_series(std::iter::once(Text::new(
                    label.to_string(),
                    (x0 + 0.02 * (x1 - x0), v),
                    style,
                )))
                .map_err(err)?;
            }
            for &(planner, color, marker) in &SERIES {
                let mut pts: Vec<(f64, f64, f64)> = here
                    .iter()
                    .filter(|p| p.planner == planner)
                    .map(|p| {
                        (
                            p.median_cpu_ms.max(1e-3).log10(),
                            p.discounted_return.mean,
                            p.discounted_return.ci95,
                        )
                    })
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let line: Vec<(f64, f64)> = pts.iter().map(|&(x, y, _)| (x, y)).collect();
                c.draw_series(LineSeries::new(line.clone(), color.stroke_width(2)))
                    .map_err(err)?;
                let bars: Vec<(f64, f64, f64)> =
                    pts.iter().map(|&(x, y, h)| (x, y - h, y + h)).collect();
                error_bars(&mut c, &bars, color)?;
                markers(&mut c, &line, marker, 5, color.filled())?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::figure::parse::elements;

    fn pt(planner: &str, sims: u32, ms: f64, mean: f64) -> Point {
        Point {
            problem: "RS(7,8)".into(),
            planner: planner.into(),
            sims,
            reuse: false,
            tree_prior: "none".into(),
            trials: 200,
            discounted_return: MeanCi {
                mean,
                ci95: 0.9,
                n: 200,
            },
            median_cpu_ms: ms,
            median_wall_ms: ms,
            sims_per_cpu_second: 5e5,
            mean_steps: 25.0,
            reused_per_step: 0.0,
            returns: vec![mean; 2],
        }
    }

    #[test]
    fn ticks_are_round_and_every_point_is_drawn() {
        assert_eq!(two_significant(3.16227), 3.2);
        assert_eq!(two_significant(31.6227), 32.0);
        assert_eq!(two_significant(0.316227), 0.32);
        let pts = [
            pt("SHM", 250, 0.4, 15.9),
            pt("SHM", 1000, 1.7, 19.2),
            pt("POMCPOW", 250, 0.41, 15.1),
            pt("POMCPOW", 1000, 2.0, 18.2),
        ];
        let svg = svg(&pts);
        let texts: Vec<String> = elements(&svg, "text")
            .iter()
            .map(|t| t.text.clone())
            .collect();
        assert!(texts.iter().any(|t| t == "RS(7,8)"));
        for (_, label, _) in PUBLISHED.iter().filter(|a| a.0 == "RS(7,8)") {
            assert!(
                texts.iter().any(|t| t == label),
                "{label} missing: {texts:?}"
            );
        }
        assert!(
            !texts.iter().any(|t| t.starts_with("POMCP 20.01")),
            "{texts:?}"
        );
        assert!(!texts.iter().any(|t| t.contains("3.162")), "{texts:?}");
        assert_eq!(csv(&pts).lines().count(), 5);
    }

    /// Splits one CSV line into its fields, honouring RFC 4180 quotes.
    fn fields(line: &str) -> Vec<String> {
        let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '"' if quoted && chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                '"' => quoted = !quoted,
                ',' if !quoted => out.push(std::mem::take(&mut cur)),
                c => cur.push(c),
            }
        }
        out.push(cur);
        out
    }

    #[test]
    fn every_csv_row_has_the_header_s_fields_though_the_problem_name_has_a_comma() {
        let pts = [
            pt("SHM", 250, 0.4, 15.9),
            pt("SHM + \"prior\"", 1000, 1.7, 19.2),
        ];
        let text = csv(&pts);
        let mut lines = text.lines();
        let header = fields(lines.next().unwrap_or_default());
        for line in lines {
            let f = fields(line);
            assert_eq!(f.len(), header.len(), "{line}");
            assert_eq!(f[0], "RS(7,8)");
        }
        assert_eq!(
            fields(text.lines().nth(2).unwrap_or_default())[1],
            "SHM + \"prior\""
        );
    }
}
