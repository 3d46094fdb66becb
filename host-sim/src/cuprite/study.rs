//! `shm-sim cuprite`: the Cuprite exploration study (the paper's Table II).
//!
//! Every trial draws an instance from its world seed (rock layout and minerals from the prior)
//! and runs every planner on it: SHM (Algorithm 1 on the flight core, starting from the uniform
//! prior p(chlorite) = 0.2, replanning after every step), Random, Greedy and pSPIEL with the
//! uniform prior, and Greedy and pSPIEL planning on the true mineral map (oracles). The metric is
//! the realised information gain Σ over sensing steps of H(pᵢ(chlorite)) before − after, in
//! nats, from each planner's own belief (SHM: its particle belief, updated with the full
//! spectral likelihood; baselines: their ML-collapsed belief, see [`super::baselines`]).
//! A *chlorite detection* is a chlorite rock whose final belief has p(chlorite) > 0.5; a false
//! detection is a non-chlorite rock above 0.5.
//!
//! Trials run in parallel; each uses only its own seeds ([`crate::episode::trial_seeds`]), so the
//! table does not depend on the number of threads.

use super::baselines::{self, Baseline};
use super::svg::{self, PathTrace};
use crate::cli::values::{count_u32, count_usize, depth, f32_of, non_negative, threads};
use crate::cli::Outputs;
use crate::episode::{pool, trial_seeds, EpisodeConfig, PlannerKind, HOST_EDGES, HOST_NODES};
use crate::stats::{mean_ci, median, paired_t_p, MeanCi};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use shm_core::agent::{Agent, FactoredShmAgent};
use shm_core::belief::{FactoredBelief, FactoredProblem};
use shm_core::math::binary_entropy;
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::Problem;
use shm_core::rng::{rng_from_seed, stream_seed};
use shm_scenarios::cuprite::{
    Cuprite, CupriteModel, CupriteRewards, CupriteState, BUDGET, CHLORITE, EPSILON, NUM_CLASSES,
    NUM_ROCKS, PRIOR,
};
use shm_scenarios::grid::Cell;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `cuprite`.
#[derive(Clone, Debug, clap::Args)]
pub struct StudyArgs {
    /// Trials per planner.
    #[arg(long, default_value_t = 100, value_parser = count_usize(), conflicts_with = "quick")]
    pub trials: usize,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A quick run: 10 trials and 300 simulations per step, into `table_quick.*` (cannot be
    /// combined with `--trials` or `--sims`; 10 trials cannot rank the planners).
    #[arg(long)]
    pub quick: bool,
    /// SHM simulations per planning step.
    #[arg(long, default_value_t = 1000, value_parser = count_u32(), conflicts_with = "quick")]
    pub sims: u32,
    /// SHM search horizon.
    #[arg(long, default_value_t = 36, value_parser = depth())]
    pub depth: u16,
    /// Cap on SHM's transitions per planning step (`Budget::max_transitions`; the firmware
    /// plans with 10800 and at most 600 simulations). Default: no cap.
    #[arg(long, value_parser = count_u32())]
    pub max_transitions: Option<u32>,
    /// UCB1 exploration constant.
    #[arg(long, default_value_t = 5.0, value_parser = f32_of(non_negative), allow_negative_numbers = true)]
    pub ucb_c: f32,
    /// Weight of a non-chlorite rock's information in the SHM reward (see the scenario docs).
    #[arg(long, default_value_t = shm_scenarios::cuprite::CupriteRewards::DEFAULT.other, value_parser = f32_of(non_negative), allow_negative_numbers = true)]
    pub other_weight: f32,
    /// Greedy detour weight λ (nats per detour step).
    #[arg(long, default_value_t = 0.1, value_parser = non_negative, allow_negative_numbers = true)]
    pub lambda: f64,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// Model blob (default data/cuprite/model.bin).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Output directory (the committed Table II is in results/cuprite; the default never
    /// replaces it).
    #[arg(long, default_value = "results/cuprite/latest")]
    pub results: PathBuf,
    /// Trial drawn in the path figure, below the number of trials. Default 3 (or the last
    /// trial of a shorter run), chosen from the table's run: SHM senses next to rocks of four
    /// classes, detects three of the four chlorite rocks, and every planner takes a different
    /// path.
    #[arg(long)]
    pub figure_trial: Option<usize>,
}

/// The path figure's trial when `--figure-trial` is not given.
pub const DEFAULT_FIGURE_TRIAL: usize = 3;

/// Trials and simulations of a `--quick` run.
pub const QUICK: (usize, u32) = (10, 300);

impl StudyArgs {
    /// Trials and SHM simulations per step this run uses (after `--quick`).
    pub fn trials_and_sims(&self) -> (usize, u32) {
        if self.quick {
            QUICK
        } else {
            (self.trials, self.sims)
        }
    }

    /// The checks that need more than one value or the file system, before any work: the
    /// figure trial below the trials, the model blob readable and valid, the output directory
    /// writable.
    pub fn check(&self) -> Result<(), String> {
        let (trials, sims) = self.trials_and_sims();
        crate::cli::ceiling::check_memory(
            "--trials",
            trials as u64,
            PLANNERS.len() as u64,
            crate::cli::ceiling::RECORD_BYTES,
            "records per trial (one per planner)",
        )?;
        let steps = u128::from(BUDGET) + 1;
        crate::cli::ceiling::check_work(
            trials as u128 * u128::from(sims) * steps,
            &format!("--trials {trials} × --sims {sims} × {steps} steps per episode"),
        )?;
        if let Some(ft) = self.figure_trial.filter(|&ft| ft >= trials) {
            return Err(format!(
                "--figure-trial {ft}: the run has {trials} trials (0 … {})",
                trials - 1
            ));
        }
        super::load_model(self.model.as_deref()).map_err(|e| format!("--model {e}"))?;
        crate::cli::prepare_dir(&self.results, "--results", false)?;
        Ok(())
    }
}

/// The planners of the table, in row order.
pub const PLANNERS: [(&str, Option<Baseline>, bool); 6] = [
    ("Greedy", Some(Baseline::Greedy), false),
    ("Random", Some(Baseline::Random), false),
    ("pSPIEL", Some(Baseline::Pspiel), false),
    ("SHM-POMDP", None, false),
    ("Greedy (oracle)", Some(Baseline::Greedy), true),
    ("pSPIEL (oracle)", Some(Baseline::Pspiel), true),
];

/// The non-oracle baselines, whose best IG is the reference of the 2.5× target.
pub const NON_ORACLE_BASELINES: [&str; 3] = ["Greedy", "Random", "pSPIEL"];
/// The oracle baselines.
pub const ORACLE_BASELINES: [&str; 2] = ["Greedy (oracle)", "pSPIEL (oracle)"];

/// One planner on one trial.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TrialResult {
    /// Planner name.
    pub planner: String,
    /// Trial index.
    pub trial: usize,
    /// Realised information gain, nats.
    pub ig: f64,
    /// Log-score gain against the truth, nats ([`truth_score_gain`]).
    pub truth_gain: f64,
    /// Cells traversed.
    pub path_length: usize,
    /// Sensing actions that sensed.
    pub senses: usize,
    /// Chlorite rocks on the map.
    pub chlorite_present: usize,
    /// Chlorite rocks with final p(chlorite) > 0.5.
    pub detections: usize,
    /// Non-chlorite rocks with final p(chlorite) > 0.5.
    pub false_detections: usize,
    /// Reached the goal within the budget.
    pub reached_goal: bool,
    /// Steps taken.
    pub steps: usize,
    /// Planning time per step, ms (SHM only).
    pub step_ms: Vec<f64>,
    #[serde(skip)]
    cells: Vec<Cell>,
    #[serde(skip)]
    sense_cells: Vec<Cell>,
}

/// One row of the table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    /// Planner name.
    pub planner: String,
    /// Realised IG.
    pub ig: MeanCi,
    /// Log-score gain against the truth.
    pub truth_gain: MeanCi,
    /// Path length.
    pub path_length: MeanCi,
    /// Sensing actions.
    pub senses: MeanCi,
    /// Chlorite detections.
    pub detections: MeanCi,
    /// False detections.
    pub false_detections: MeanCi,
    /// Mean chlorite rocks present.
    pub chlorite_present: f64,
    /// Fraction of trials that reached the goal within budget.
    pub reached_goal: f64,
}

/// The study output.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    /// Command line.
    pub command: String,
    /// Machine description.
    pub machine: String,
    /// Trials.
    pub trials: usize,
    /// Seed.
    pub seed: u64,
    /// SHM budget.
    pub sims: u32,
    /// SHM horizon.
    pub depth: u16,
    /// SHM transition cap per step, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_transitions: Option<u32>,
    /// SHM's execution belief.
    pub belief: String,
    /// Rows.
    pub rows: Vec<Row>,
    /// Median SHM planning step, ms.
    pub shm_median_step_ms: f64,
    /// SHM IG / best non-oracle baseline IG.
    pub ratio_to_best_baseline: f64,
    /// SHM IG / best oracle IG.
    pub ratio_to_best_oracle: f64,
    /// The non-oracle baseline with the highest mean IG.
    pub best_baseline: String,
    /// Two-sided paired t-test p of SHM's IG against [`Summary::best_baseline`]'s.
    pub p_vs_best_baseline: f64,
    /// Per-trial results.
    pub per_trial: Vec<TrialResult>,
}

fn instance(
    model: &CupriteModel,
    world_seed: u64,
    other: f32,
) -> Result<(Cuprite, CupriteState), String> {
    let mut r = rng_from_seed(stream_seed(world_seed, 99));
    let layout_seed = rand_core::RngCore::next_u64(&mut r);
    let p = Cuprite::new(model, layout_seed).map_err(|e| e.to_string())?;
    let p = p.with_rewards(CupriteRewards {
        other,
        ..CupriteRewards::DEFAULT
    });
    let truth = p.sample_initial(&mut r);
    Ok((p, truth))
}

/// The log-score gain of a final belief against the truth, in nats:
/// Σᵢ ln pᵢ(yᵢ) − ln p₀(yᵢ), with yᵢ rock i's true chlorite indicator, pᵢ the final belief
/// and p₀ the prior 0.2 (pᵢ clamped to [10⁻⁶, 1 − 10⁻⁶]). A secondary metric, not the issue's:
/// unlike the realised IG it is a proper scoring rule, so a belief gains only by moving
/// towards the truth, and confident wrong beliefs cost.
pub fn truth_score_gain(truth: &CupriteState, pchl: &[f64]) -> f64 {
    let prior = f64::from(PRIOR[CHLORITE]);
    pchl.iter()
        .enumerate()
        .take(NUM_ROCKS)
        .map(|(i, &p)| {
            let p = p.clamp(1e-6, 1.0 - 1e-6);
            if truth.is_chlorite(i) {
                p.ln() - prior.ln()
            } else {
                (1.0 - p).ln() - (1.0 - prior).ln()
            }
        })
        .sum()
}

fn count_detections(truth: &CupriteState, pchl: &[f64]) -> (usize, usize, usize) {
    let mut present = 0;
    let mut det = 0;
    let mut fals = 0;
    for (i, &p) in pchl.iter().enumerate().take(NUM_ROCKS) {
        let c = truth.is_chlorite(i);
        present += usize::from(c);
        det += usize::from(c && p > 0.5);
        fals += usize::from(!c && p > 0.5);
    }
    (present, det, fals)
}

/// The agent of the host study: the firmware's Cuprite agent type (SHM branching, the exact
/// factored belief over the ten rocks' minerals) with host tree capacities.
pub type CupriteAgent = FactoredShmAgent<Cuprite, NUM_ROCKS, NUM_CLASSES, HOST_NODES, HOST_EDGES>;

/// How the report names SHM's execution belief.
const BELIEF_NAME: &str = "exact factored (per-rock marginals)";

/// One SHM episode, run by the agent the firmware flies ([`CupriteAgent`]: the same
/// `shm_core::agent::Agent` and `FactoredBelief`, with host capacities): the agent decides, the
/// world steps and samples the spectrum, the agent observes it (Bayes' rule on the sensed
/// rock's marginal with the full spectral likelihood). The information gain of a reading is the
/// drop in the binary entropy of the sensed rock's P(chlorite).
fn shm_trial(
    p: &Cuprite,
    truth: CupriteState,
    agent: &mut CupriteAgent,
    cfg: &EpisodeConfig,
    seeds: (u64, u64),
    trial: usize,
) -> TrialResult {
    let mut world = rng_from_seed(seeds.0);
    let mut s = truth;
    let mut out = TrialResult {
        planner: "SHM-POMDP".into(),
        trial,
        ig: 0.0,
        truth_gain: 0.0,
        path_length: 0,
        senses: 0,
        chlorite_present: 0,
        detections: 0,
        false_detections: 0,
        reached_goal: false,
        steps: 0,
        step_ms: Vec::new(),
        cells: vec![s.rover],
        sense_cells: Vec::new(),
    };
    let pchl = |b: &FactoredBelief<CupriteState, NUM_ROCKS, NUM_CLASSES>, i: usize| {
        f64::from(b.probability(i, CHLORITE))
    };
    // The belief starts from the prior marginals; of `truth` it takes only the observable part.
    let observable = p.with_factors(&truth, &[0; NUM_ROCKS]);
    let started = agent
        .configure(cfg.search, cfg.budget)
        .and_then(|()| agent.start(p, seeds.1, observable));
    if started.is_err() {
        return out;
    }
    while !p.is_terminal(&s) && out.steps <= usize::from(BUDGET) {
        let t0 = Instant::now();
        let a = match agent.decide(p, &mut NoTicks) {
            Ok(d) => d.action,
            Err(_) => p.safe_action(&s),
        };
        out.step_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        let senses = p.senses(&s, a);
        let st = p.step(&s, a, &mut world);
        let sensed = p.sensed_rock(a).filter(|_| senses);
        let obs = match sensed {
            Some(_) => p.sample_observation(&st.state, a, &mut world),
            None => p.null_observation(),
        };
        let before = sensed.map(|i| f64::from(binary_entropy(pchl(agent.belief(), i) as f32)));
        // A refused observation leaves the belief as it was: no information gained.
        let _ = agent.observe(p, a, &obs);
        if let (Some(i), Some(before)) = (sensed, before) {
            out.ig += before - f64::from(binary_entropy(pchl(agent.belief(), i) as f32));
            out.senses += 1;
            out.sense_cells.push(st.state.rover);
        }
        if st.state.rover != s.rover {
            out.cells.push(st.state.rover);
        }
        s = st.state;
        out.steps += 1;
    }
    let finals: Vec<f64> = (0..NUM_ROCKS).map(|i| pchl(agent.belief(), i)).collect();
    let (present, det, fals) = count_detections(&truth, &finals);
    out.truth_gain = truth_score_gain(&truth, &finals);
    out.chlorite_present = present;
    out.detections = det;
    out.false_detections = fals;
    out.path_length = out.cells.len() - 1;
    out.reached_goal = s.done && s.t <= BUDGET;
    out
}

#[allow(clippy::too_many_arguments)]
fn baseline_trial(
    p: &Cuprite,
    truth: CupriteState,
    name: &str,
    kind: Baseline,
    oracle: bool,
    lambda: f64,
    seeds: (u64, u64),
    trial: usize,
) -> TrialResult {
    let mut world = rng_from_seed(seeds.0);
    let mut agent = rng_from_seed(seeds.1);
    let r = baselines::run(p, kind, oracle, truth, lambda, &mut world, &mut agent);
    let (present, det, fals) = count_detections(&truth, &r.final_chlorite);
    let fin = r.final_state.unwrap_or(truth);
    TrialResult {
        planner: name.into(),
        trial,
        ig: r.ig,
        truth_gain: truth_score_gain(&truth, &r.final_chlorite),
        path_length: r.cells.len() - 1,
        senses: r.senses,
        chlorite_present: present,
        detections: det,
        false_detections: fals,
        reached_goal: fin.done && fin.t <= BUDGET,
        steps: usize::from(fin.t),
        step_ms: Vec::new(),
        cells: r.cells,
        sense_cells: r.sense_cells,
    }
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!(
        "{cpu}, {threads} hardware threads, {}",
        std::env::consts::OS
    )
}

/// Runs the study as typed on the command line.
pub fn run(args: &StudyArgs) -> Result<Summary, String> {
    run_with_command(args, &super::command_line())
}

/// Runs the study, recording `command` as the command that produced it, and writes its
/// outputs; returns the summary.
pub fn run_with_command(args: &StudyArgs, command: &str) -> Result<Summary, String> {
    let (trials, sims) = args.trials_and_sims();
    let model = super::load_model(args.model.as_deref())?;
    let cfg = EpisodeConfig {
        planner: PlannerKind::Shm,
        search: SearchConfig {
            ucb_c: args.ucb_c,
            epsilon: EPSILON,
            ..SearchConfig::DEFAULT
        },
        budget: Budget {
            max_transitions: args.max_transitions.unwrap_or(u32::MAX),
            ..Budget::new(sims, args.depth)
        },
        // Unused: the factored belief holds no particles.
        particles: 0,
        max_steps: usize::from(BUDGET) + 1,
        reuse: false,
    };
    let jobs: Vec<(usize, usize)> = (0..trials)
        .flat_map(|t| (0..PLANNERS.len()).map(move |k| (t, k)))
        .collect();
    let bar = ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("cuprite [{bar:30}] {pos}/{len} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let pool = pool(args.threads);
    let results: Vec<Result<TrialResult, String>> = pool.install(|| {
        jobs.par_iter()
            .map_init(
                || None::<Box<CupriteAgent>>,
                |ws, &(t, k)| {
                    let seeds = trial_seeds(args.seed, t as u64);
                    let (p, truth) = instance(&model, seeds.0, args.other_weight)?;
                    let (name, kind, oracle) = PLANNERS[k];
                    let r = match kind {
                        None => {
                            let w = ws.get_or_insert_with(|| Box::new(Agent::new(ShmBranching)));
                            shm_trial(&p, truth, w, &cfg, seeds, t)
                        }
                        Some(b) => {
                            baseline_trial(&p, truth, name, b, oracle, args.lambda, seeds, t)
                        }
                    };
                    bar.inc(1);
                    Ok(r)
                },
            )
            .collect()
    });
    bar.finish_and_clear();
    let results: Vec<TrialResult> = results.into_iter().collect::<Result<_, _>>()?;
    let rows: Vec<Row> = PLANNERS
        .iter()
        .map(|(name, _, _)| {
            let rs: Vec<&TrialResult> = results.iter().filter(|r| r.planner == *name).collect();
            let f = |g: &dyn Fn(&TrialResult) -> f64| {
                mean_ci(&rs.iter().map(|r| g(r)).collect::<Vec<_>>())
            };
            Row {
                planner: (*name).to_string(),
                ig: f(&|r| r.ig),
                truth_gain: f(&|r| r.truth_gain),
                path_length: f(&|r| r.path_length as f64),
                senses: f(&|r| r.senses as f64),
                detections: f(&|r| r.detections as f64),
                false_detections: f(&|r| r.false_detections as f64),
                chlorite_present: rs.iter().map(|r| r.chlorite_present as f64).sum::<f64>()
                    / rs.len().max(1) as f64,
                reached_goal: rs.iter().filter(|r| r.reached_goal).count() as f64
                    / rs.len().max(1) as f64,
            }
        })
        .collect();
    let ig_of = |n: &str| {
        rows.iter()
            .find(|r| r.planner == n)
            .map_or(0.0, |r| r.ig.mean)
    };
    let shm = ig_of("SHM-POMDP");
    let best_base = NON_ORACLE_BASELINES
        .iter()
        .map(|n| ig_of(n))
        .fold(0.0, f64::max);
    let best_oracle = ORACLE_BASELINES
        .iter()
        .map(|n| ig_of(n))
        .fold(0.0, f64::max);
    let times: Vec<f64> = results
        .iter()
        .flat_map(|r| r.step_ms.iter().copied())
        .collect();
    let summary = Summary {
        command: command.to_string(),
        machine: machine(),
        trials,
        seed: args.seed,
        sims,
        depth: args.depth,
        max_transitions: args.max_transitions,
        belief: BELIEF_NAME.to_string(),
        rows,
        shm_median_step_ms: median(&times),
        ratio_to_best_baseline: if best_base > 0.0 {
            shm / best_base
        } else {
            0.0
        },
        ratio_to_best_oracle: if best_oracle > 0.0 {
            shm / best_oracle
        } else {
            0.0
        },
        best_baseline: String::new(),
        p_vs_best_baseline: 1.0,
        per_trial: results.clone(),
    };
    let mut summary = summary;
    summary.best_baseline = best_baseline(&summary);
    summary.p_vs_best_baseline = paired_p(&summary.per_trial, &summary.best_baseline);
    let md = markdown(&summary);
    print!("{md}");
    let dir = &args.results;
    let stem = if args.quick { "table_quick" } else { "table" };
    let mut files = Outputs::new();
    files.add(dir.join(format!("{stem}.md")), md.as_str());
    files.add(dir.join(format!("{stem}.csv")), csv(&summary));
    files.add_json(dir.join(format!("{stem}.json")), &summary)?;
    // Path figure of one trial.
    let ft = args
        .figure_trial
        .unwrap_or(DEFAULT_FIGURE_TRIAL)
        .min(trials.saturating_sub(1));
    let seeds = trial_seeds(args.seed, ft as u64);
    let (p, truth) = instance(&model, seeds.0, args.other_weight)?;
    let rocks: Vec<(Cell, usize)> = (0..NUM_ROCKS)
        .map(|i| (p.rock(i), truth.mineral(i)))
        .collect();
    let traces: Vec<PathTrace> = PLANNERS
        .iter()
        .filter_map(|(n, _, _)| results.iter().find(|r| r.trial == ft && r.planner == *n))
        .map(|r| PathTrace {
            name: format!("{} (IG {:.2})", r.planner, r.ig),
            cells: r.cells.clone(),
            senses: r.sense_cells.clone(),
        })
        .collect();
    let fig = svg::paths(
        &rocks,
        &traces,
        &format!("Cuprite paths, trial {ft} (seed {})", args.seed),
    );
    let fig_name = if args.quick {
        "paths_quick.svg"
    } else {
        "paths.svg"
    };
    files.add(dir.join(fig_name), fig);
    files.commit()?;
    println!(
        "wrote {}/{stem}.{{md,csv,json}} and {fig_name}",
        dir.display()
    );
    Ok(summary)
}

/// The committed Table II that [`compare_with_committed`] checks a run against.
pub const COMMITTED_TABLE: &str = "results/cuprite/table.json";

/// Prints whether this run's per-trial results equal the committed Table II's
/// ([`COMMITTED_TABLE`], relative to the current directory), timings aside, when the run used
/// its settings and wrote somewhere else. Silent when there is nothing to compare.
pub fn compare_with_committed(s: &Summary, args: &StudyArgs) {
    let committed_dir = std::path::Path::new(COMMITTED_TABLE).parent();
    if committed_dir
        .is_some_and(|d| std::path::absolute(d).ok() == std::path::absolute(&args.results).ok())
    {
        return;
    }
    let Ok(text) = std::fs::read_to_string(COMMITTED_TABLE) else {
        return;
    };
    let Ok(committed) = serde_json::from_str::<serde_json::Value>(&text) else {
        println!("{COMMITTED_TABLE} does not parse; not compared");
        return;
    };
    let Ok(mine) = serde_json::to_value(s) else {
        return;
    };
    let setting = |v: &serde_json::Value| {
        [
            "trials",
            "seed",
            "sims",
            "depth",
            "max_transitions",
            "belief",
        ]
        .map(|k| v.get(k).cloned())
    };
    if setting(&committed) != setting(&mine) {
        println!("(settings differ from {COMMITTED_TABLE}'s; not compared)");
        return;
    }
    let trials = |v: &serde_json::Value| -> Vec<serde_json::Value> {
        v.get("per_trial")
            .and_then(|t| t.as_array())
            .map(|a| {
                a.iter()
                    .map(|t| {
                        let mut t = t.clone();
                        if let Some(o) = t.as_object_mut() {
                            o.remove("step_ms");
                        }
                        t
                    })
                    .collect()
            })
            .unwrap_or_default()
    };
    if trials(&committed) == trials(&mine) {
        println!("Every per-trial result equals the committed {COMMITTED_TABLE} (timings aside).");
    } else {
        println!(
            "The per-trial results DIFFER from the committed {COMMITTED_TABLE}: the code or the model changed since it was made."
        );
    }
}

/// The best non-oracle baseline of `s` by mean realised IG.
pub fn best_baseline(s: &Summary) -> String {
    s.rows
        .iter()
        .filter(|r| NON_ORACLE_BASELINES.contains(&r.planner.as_str()))
        .max_by(|a, b| a.ig.mean.total_cmp(&b.ig.mean))
        .map(|r| r.planner.clone())
        .unwrap_or_default()
}

/// Two-sided paired t-test p of SHM's per-trial IG against planner `other`'s, on the same
/// trials.
pub fn paired_p(per_trial: &[TrialResult], other: &str) -> f64 {
    let igs = |name: &str| {
        let mut v: Vec<(usize, f64)> = per_trial
            .iter()
            .filter(|t| t.planner == name)
            .map(|t| (t.trial, t.ig))
            .collect();
        v.sort_by_key(|x| x.0);
        v.into_iter().map(|x| x.1).collect::<Vec<_>>()
    };
    paired_t_p(&igs("SHM-POMDP"), &igs(other))
}

/// The sentence under the table that says whether it ranks SHM against its best baseline.
fn significance(s: &Summary) -> String {
    let verdict = if s.p_vs_best_baseline < 0.05 {
        format!(
            "significant at the 5 % level: SHM {} {}",
            if s.ratio_to_best_baseline >= 1.0 {
                "leads"
            } else {
                "trails"
            },
            s.best_baseline
        )
    } else {
        format!(
            "not significant: {} trials cannot rank SHM and {}{}",
            s.trials,
            s.best_baseline,
            if s.trials < 100 {
                "; the full table (`shm-sim cuprite`, 100 trials, a few seconds) can"
            } else {
                ""
            }
        )
    };
    let few = if s.trials < 30 {
        " With fewer than 30 trials the t-test leans on normality it cannot check: take the full table (100 trials) for a ranking."
    } else {
        ""
    };
    format!(
        "SHM against {} (paired t-test over the {} trials): p = {}, {verdict}.{few}",
        s.best_baseline,
        s.trials,
        crate::stats::p_text(s.p_vs_best_baseline)
    )
}

fn markdown(s: &Summary) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Cuprite exploration (Table II layout)\n");
    let _ = writeln!(m, "Command: `{}`  ", s.command);
    let _ = writeln!(m, "Machine: {}  ", s.machine);
    let cap = s
        .max_transitions
        .map(|c| format!(" (at most {c} transitions)"))
        .unwrap_or_default();
    let _ = writeln!(
        m,
        "{} trials, seed {}; SHM: {} simulations per step{cap}, horizon {}, {} belief, ε = 1e-6.\n",
        s.trials, s.seed, s.sims, s.depth, s.belief
    );
    let _ = writeln!(
        m,
        "| Planner | Realised IG (nats) | Path length (cells) | Chlorite detections | False detections | Sensing actions | Chlorite rocks | Goal reached | Log-score gain vs truth (nats) |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|");
    for (k, r) in s.rows.iter().enumerate() {
        if k == 0 {
            let _ = writeln!(m, "| *Uniform prior* | | | | | | | | |");
        }
        if k == 4 {
            let _ = writeln!(m, "| *Ground-truth prior* | | | | | | | | |");
        }
        let _ = writeln!(
            m,
            "| {} | {:.3} ± {:.3} | {:.1} ± {:.1} | {:.2} ± {:.2} | {:.2} ± {:.2} | {:.1} ± {:.1} | {:.2} | {:.0} % | {:.3} ± {:.3} |",
            r.planner,
            r.ig.mean,
            r.ig.ci95,
            r.path_length.mean,
            r.path_length.ci95,
            r.detections.mean,
            r.detections.ci95,
            r.false_detections.mean,
            r.false_detections.ci95,
            r.senses.mean,
            r.senses.ci95,
            r.chlorite_present,
            r.reached_goal * 100.0,
            r.truth_gain.mean,
            r.truth_gain.ci95
        );
    }
    let _ = writeln!(
        m,
        "\nSHM / best non-oracle baseline: {:.2}×; SHM / best oracle: {:.0} %. Median SHM planning step: {:.2} ms.",
        s.ratio_to_best_baseline,
        s.ratio_to_best_oracle * 100.0,
        s.shm_median_step_ms
    );
    let _ = writeln!(m, "\n{}", significance(s));
    let _ = writeln!(
        m,
        "\n± is the half-width of the 95 % confidence interval of the mean over the trials (Student t)."
    );
    m
}

fn csv(s: &Summary) -> String {
    let mut c = String::from(
        "planner,ig_mean,ig_ci95,path_mean,path_ci95,detections_mean,detections_ci95,false_detections_mean,senses_mean,chlorite_present,reached_goal,truth_gain_mean,truth_gain_ci95\n",
    );
    for r in &s.rows {
        let _ = writeln!(
            c,
            "{},{:.4},{:.4},{:.2},{:.2},{:.3},{:.3},{:.3},{:.2},{:.3},{:.3},{:.4},{:.4}",
            r.planner,
            r.ig.mean,
            r.ig.ci95,
            r.path_length.mean,
            r.path_length.ci95,
            r.detections.mean,
            r.detections.ci95,
            r.false_detections.mean,
            r.senses.mean,
            r.chlorite_present,
            r.reached_goal,
            r.truth_gain.mean,
            r.truth_gain.ci95
        );
    }
    c
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use shm_core::problem::ConstInit;

    fn truth() -> CupriteState {
        // Rocks 0 and 1 chlorite, the rest not.
        let mut m = [1usize; NUM_ROCKS];
        m[0] = CHLORITE;
        m[1] = CHLORITE;
        CupriteState {
            minerals: CupriteState::pack(&m),
            ..CupriteState::INIT
        }
    }

    #[test]
    fn truth_score_gain_is_zero_at_the_prior_and_rewards_only_the_truth() {
        let t = truth();
        let prior = f64::from(PRIOR[CHLORITE]);
        assert!(truth_score_gain(&t, &[prior; NUM_ROCKS]).abs() < 1e-12);
        let mut right = [0.0; NUM_ROCKS];
        right[0] = 1.0;
        right[1] = 1.0;
        let best = 2.0 * (1.0 / prior).ln() + 8.0 * (1.0 / (1.0 - prior)).ln();
        assert!((truth_score_gain(&t, &right) - best).abs() < 1e-4);
        // Confidently wrong about one rock costs far more than it gains elsewhere.
        let mut wrong = right;
        wrong[2] = 1.0;
        assert!(truth_score_gain(&t, &wrong) < 0.0);
        // Moving a chlorite rock's belief towards 1 always helps, towards 0 always hurts.
        let mut up = [prior; NUM_ROCKS];
        up[0] = 0.6;
        let mut down = [prior; NUM_ROCKS];
        down[0] = 0.05;
        assert!(truth_score_gain(&t, &up) > 0.0 && truth_score_gain(&t, &down) < 0.0);
    }
}
