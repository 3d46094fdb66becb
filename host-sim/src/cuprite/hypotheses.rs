//! `shm-sim hypotheses`: the Cuprite study with the Science Hypothesis Map's top level.
//! Writes `report.md` (the tables), `report.json` (the same, machine-readable), `report.csv`
//! (one row per planner and trial: the raw data) and `posterior.svg`.
//!
//! Two world generators, on the same trial seeds as Table II:
//! * **SHM worlds** (the model is the truth): h from P(h), then every rock's class from
//!   P(y | h) ([`Cuprite::sample_from_hypotheses`]);
//! * **independent worlds** (mis-specified for the hierarchy): every class from the flat prior,
//!   as Table II draws them (the same worlds as Table II, seed for seed). Their "true" h is the
//!   one the full mineral map supports, argmaxₕ P(h) Πᵢ P(yᵢ | h).
//!
//! Six planners run on every world: SHM with the flat belief and the minerals (Y) objective
//! (Table II's agent), SHM with the hierarchical belief and the Y objective, SHM with the
//! hierarchical belief and the H objective, and Greedy, pSPIEL and Random. Every planner is
//! scored on H from the data it collected: its actions and observations are replayed into the
//! exact [`HierarchicalBelief`] (for the hierarchical agents that is their own belief).
//!
//! Metrics: IG on Y (Σᵢ H(pᵢ(chlorite)) at the start − at the end, over every rock, from the
//! planner's own belief: Table II's measure, which for a flat belief equals its sum over
//! readings; the hierarchy also moves rocks never sensed); the log-score gain against the true
//! minerals; the final entropy of P(h) and P(true h); the sensing actions until some P(h) ≥
//! [`CONFIDENT`], and whether that h was wrong. Paired t-tests on the same trials, Holm-adjusted
//! within each world generator.

use super::baselines::{self, Baseline};
use super::study::truth_score_gain;
use crate::cli::values::{count_u32, count_usize, depth, f32_of, non_negative, threads};
use crate::cli::Outputs;
use crate::episode::{pool, trial_seeds, HOST_EDGES, HOST_NODES};
use crate::stats::{holm, mean_ci, median, p_text, paired_t_p, MeanCi};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use shm_core::agent::Agent;
use shm_core::belief::{Belief, FactoredBelief, HierarchicalBelief};
use shm_core::math::binary_entropy;
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::{Action, Problem, Validated};
use shm_core::rng::{rng_from_seed, stream_seed};
use shm_scenarios::cuprite::{
    Cuprite, CupriteModel, CupriteRewards, CupriteState, Objective, Reread, Spectrum, BUDGET,
    CHLORITE, EPSILON, HYPOTHESIS_NAMES, NUM_CLASSES, NUM_HYPOTHESES, NUM_ROCKS, PRIOR,
};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// The confidence a hypothesis must reach to count as settled.
pub const CONFIDENT: f64 = 0.95;

/// Arguments of `hypotheses`.
#[derive(Clone, Debug, clap::Args)]
pub struct HypothesesArgs {
    /// Trials per world generator (every planner runs on every trial).
    #[arg(long, default_value_t = 300, value_parser = count_usize())]
    pub trials: usize,
    /// Run seed (trial t uses the same seeds as Table II's trial t).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// SHM simulations per planning step.
    #[arg(long, default_value_t = 1000, value_parser = count_u32())]
    pub sims: u32,
    /// SHM search horizon.
    #[arg(long, default_value_t = 36, value_parser = depth())]
    pub depth: u16,
    /// UCB1 exploration constant (Table II's).
    #[arg(long, default_value_t = 5.0, value_parser = f32_of(non_negative), allow_negative_numbers = true)]
    pub ucb_c: f32,
    /// R_H: reward per nat of expected entropy drop of P(h), for the H-objective agent.
    #[arg(long, default_value_t = CupriteRewards::DEFAULT.hypothesis, value_parser = f32_of(non_negative), allow_negative_numbers = true)]
    pub h_reward: f32,
    /// What a second reading of a rock earns on H, for the H-objective agent: `first` (only a
    /// rock's first reading pays), `tempered` (by the part of the rock still open) or `squared`.
    #[arg(long, default_value = "first", value_parser = parse_reread)]
    pub h_reread: Reread,
    /// Greedy detour weight λ (nats per detour step; Table II's).
    #[arg(long, default_value_t = 0.1, value_parser = non_negative, allow_negative_numbers = true)]
    pub lambda: f64,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// Model blob (default data/cuprite/model.bin).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Output directory (the committed study is in results/hypotheses; the default never
    /// replaces it).
    #[arg(long, default_value = "results/hypotheses/latest")]
    pub results: PathBuf,
}

/// `--h-reread`'s values.
fn parse_reread(s: &str) -> Result<Reread, String> {
    match s {
        "first" => Ok(Reread::First),
        "tempered" => Ok(Reread::Tempered),
        "squared" => Ok(Reread::Squared),
        _ => Err(format!("`{s}` is not one of first, tempered, squared")),
    }
}

/// The name `--h-reread` takes for `r`.
pub fn reread_name(r: Reread) -> &'static str {
    match r {
        Reread::First => "first",
        Reread::Tempered => "tempered",
        Reread::Squared => "squared",
    }
}

impl HypothesesArgs {
    /// The checks that need the file system or more than one value, before any work.
    pub fn check(&self) -> Result<(), String> {
        crate::cli::ceiling::check_memory(
            "--trials",
            self.trials as u64,
            (2 * PLANNERS.len()) as u64,
            crate::cli::ceiling::RECORD_BYTES,
            "records per trial (one per planner and world generator)",
        )?;
        let steps = u128::from(BUDGET) + 1;
        crate::cli::ceiling::check_work(
            self.trials as u128 * 6 * u128::from(self.sims) * steps,
            &format!(
                "--trials {} × 2 world generators × 3 SHM agents × --sims {} × {steps} steps",
                self.trials, self.sims
            ),
        )?;
        super::load_model(self.model.as_deref()).map_err(|e| format!("--model {e}"))?;
        crate::cli::prepare_dir(&self.results, "--results", false)?;
        Ok(())
    }
}

/// Which world generator a trial uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Worlds {
    /// h, then each rock's class given h.
    Shm,
    /// Each rock's class from the flat prior (Table II's worlds).
    Independent,
}

impl Worlds {
    /// Both, in report order.
    pub const ALL: [Worlds; 2] = [Worlds::Shm, Worlds::Independent];

    fn title(self) -> &'static str {
        match self {
            Worlds::Shm => "Worlds drawn from the SHM (h, then each rock's class given h)",
            Worlds::Independent => {
                "Mis-specified: worlds drawn independently (Table II's worlds), planned with the hierarchy"
            }
        }
    }
}

/// A planner of the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Planner {
    /// SHM-POMDP with the hierarchical belief or the flat one, and an objective.
    Shm {
        /// The hierarchical belief (else the flat factored one).
        hierarchical: bool,
        /// What sensing pays.
        objective: Objective,
    },
    /// A baseline of Table II (flat prior, ML-collapsed belief).
    Baseline(Baseline),
}

/// The planners, in row order.
pub const PLANNERS: [(&str, Planner); 6] = [
    (
        "SHM flat, Y objective",
        Planner::Shm {
            hierarchical: false,
            objective: Objective::Minerals,
        },
    ),
    (
        "SHM hierarchical, Y objective",
        Planner::Shm {
            hierarchical: true,
            objective: Objective::Minerals,
        },
    ),
    (
        "SHM hierarchical, H objective",
        Planner::Shm {
            hierarchical: true,
            objective: Objective::Hypotheses,
        },
    ),
    ("Greedy", Planner::Baseline(Baseline::Greedy)),
    ("pSPIEL", Planner::Baseline(Baseline::Pspiel)),
    ("Random", Planner::Baseline(Baseline::Random)),
];

const FLAT_Y: &str = PLANNERS[0].0;
const HIER_Y: &str = PLANNERS[1].0;
const HIER_H: &str = PLANNERS[2].0;

/// One planner on one trial.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Record {
    /// Planner name.
    pub planner: String,
    /// World generator.
    pub worlds: Worlds,
    /// Trial index.
    pub trial: usize,
    /// The true hypothesis (independent worlds: the one the full mineral map supports).
    pub true_h: usize,
    /// IG on Y, nats (module docs).
    pub ig_y: f64,
    /// Log-score gain against the true minerals, nats.
    pub truth_gain: f64,
    /// Entropy of the final P(h), nats.
    pub final_entropy_h: f64,
    /// Final P(true h).
    pub p_true_h: f64,
    /// Sensing actions that sensed.
    pub senses: usize,
    /// Sensing actions until some P(h) ≥ [`CONFIDENT`] (`None`: never).
    pub senses_to_confident: Option<usize>,
    /// That hypothesis was not the true one.
    pub wrong_confident: Option<bool>,
    /// Mean distance level (cells, capped at 13) of the readings until then, or of all
    /// readings when it was never reached: how close the evidence was taken.
    pub mean_level_to_confident: f64,
    /// Distinct rocks read until then (or in all, when it was never reached).
    pub rocks_to_confident: usize,
    /// P(true h) before the first step and after every step (in the report only through
    /// [`Section::mean_p_true_path`]).
    #[serde(skip)]
    pub p_true_path: Vec<f64>,
    /// Median planning step, ms (SHM only; 0 for the baselines).
    pub median_step_ms: f64,
}

/// The flat agent of the study: Table II's.
type FlatAgent = super::study::CupriteAgent;
/// The hierarchical agent: the same capacities.
type HierAgent = Agent<
    Cuprite,
    ShmBranching,
    HierarchicalBelief<CupriteState, NUM_HYPOTHESES, NUM_ROCKS, NUM_CLASSES>,
    HOST_NODES,
    HOST_EDGES,
    0,
>;
type HierBelief = HierarchicalBelief<CupriteState, NUM_HYPOTHESES, NUM_ROCKS, NUM_CLASSES>;

/// The instance of a trial: Table II's layout and, for independent worlds, Table II's minerals.
fn instance(
    model: &CupriteModel,
    world_seed: u64,
    worlds: Worlds,
    rewards: CupriteRewards,
) -> Result<(Cuprite, CupriteState, usize), String> {
    let mut r = rng_from_seed(stream_seed(world_seed, 99));
    let layout_seed = rand_core::RngCore::next_u64(&mut r);
    let p = Cuprite::new(model, layout_seed)
        .map_err(|e| e.to_string())?
        .with_rewards(rewards);
    Ok(match worlds {
        Worlds::Shm => {
            let (h, s) = p.sample_from_hypotheses(&mut r);
            (p, s, h)
        }
        Worlds::Independent => {
            let s = p.sample_initial(&mut r);
            let h = supported_hypothesis(&p, &s);
            (p, s, h)
        }
    })
}

/// argmaxₕ P(h) Πᵢ P(yᵢ | h) for the true minerals of `s` (the first of equals).
pub fn supported_hypothesis(p: &Cuprite, s: &CupriteState) -> usize {
    let map = p.hypotheses();
    let score = |h: usize| {
        let mut l = f64::from(map.prior()[h]).ln();
        for i in 0..NUM_ROCKS {
            l += f64::from(map.conditional()[h][s.mineral(i)]).ln();
        }
        l
    };
    (0..NUM_HYPOTHESES).fold(0, |best, h| if score(h) > score(best) { h } else { best })
}

/// What an episode produced: every action with its observation, and the planning times.
struct Episode {
    steps: Vec<(Action, Spectrum)>,
    step_ms: Vec<f64>,
}

/// One SHM episode of a started agent: decide, step the world, sample the spectrum, observe.
fn shm_episode<L: Belief<Cuprite>>(
    p: &Cuprite,
    truth: CupriteState,
    agent: &mut Agent<Cuprite, ShmBranching, L, HOST_NODES, HOST_EDGES, 0>,
    world_seed: u64,
) -> Episode {
    let mut world = rng_from_seed(world_seed);
    let mut s = truth;
    let mut out = Episode {
        steps: Vec::new(),
        step_ms: Vec::new(),
    };
    while !p.is_terminal(&s) && out.steps.len() <= usize::from(BUDGET) {
        let t0 = Instant::now();
        let a = match agent.decide(p, &mut NoTicks) {
            Ok(d) => d.action,
            Err(_) => p.safe_action(&s),
        };
        out.step_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        let senses = p.senses(&s, a);
        let st = p.step(&s, a, &mut world);
        let obs = match p.sensed_rock(a).filter(|_| senses) {
            Some(_) => p.sample_observation(&st.state, a, &mut world),
            None => p.null_observation(),
        };
        // A refused observation leaves the belief as it was (the replay refuses it too).
        let _ = agent.observe(p, a, &obs);
        out.steps.push((a, obs));
        s = st.state;
    }
    out
}

/// What [`replay`] returns: P(h) before the first step and after each, the final belief, and
/// for each step the rock it read and from which distance level (`None`: it read nothing).
type Replayed = (
    Vec<[f32; NUM_HYPOTHESES]>,
    HierBelief,
    Vec<Option<(usize, usize)>>,
);

/// The exact hierarchical belief replayed on `steps` from the prior: the posterior after
/// every step (the prior first), the final belief, and the sensing actions that sensed.
fn replay(p: &Cuprite, observable: CupriteState, steps: &[(Action, Spectrum)]) -> Replayed {
    let mut b = HierBelief::new();
    b.start(p, observable);
    let mut rng = rng_from_seed(0);
    let mut path = vec![*b.posterior()];
    let mut sensed = Vec::new();
    for (a, o) in steps {
        let here = *b.observable();
        sensed.push(
            p.sensed_rock(*a)
                .filter(|_| p.senses(&here, *a))
                .map(|i| (i, p.level(here.rover, i))),
        );
        if let Ok(v) = Validated::check(p, *a, o) {
            b.update_with(p, &v, &mut rng);
        }
        path.push(*b.posterior());
    }
    (path, b, sensed)
}

fn entropy(post: &[f32; NUM_HYPOTHESES]) -> f64 {
    post.iter()
        .map(|&x| f64::from(x))
        .filter(|&x| x > 0.0)
        .map(|x| -x * x.ln())
        .sum()
}

/// Every rock's P(chlorite), from `p(i)`.
fn chlorite(p: impl Fn(usize) -> f32) -> Vec<f64> {
    (0..NUM_ROCKS).map(|i| f64::from(p(i))).collect()
}

/// Σᵢ H(pᵢ(chlorite)) from the flat prior minus at `pchl`.
fn ig_from_prior(pchl: &[f64]) -> f64 {
    let h0 = f64::from(binary_entropy(PRIOR[CHLORITE]));
    pchl.iter()
        .map(|&p| h0 - f64::from(binary_entropy(p as f32)))
        .sum()
}

#[allow(clippy::too_many_arguments)]
fn record(
    name: &str,
    worlds: Worlds,
    trial: usize,
    p: &Cuprite,
    truth: CupriteState,
    true_h: usize,
    steps: &[(Action, Spectrum)],
    ig_y: f64,
    pchl: &[f64],
    step_ms: &[f64],
) -> Record {
    let observable = shm_core::belief::FactoredProblem::with_factors(p, &truth, &[0; NUM_ROCKS]);
    let (path, fin, sensed) = replay(p, observable, steps);
    let mut senses = 0;
    let mut reached = None;
    let mut levels = Vec::new();
    let mut levels_to = None;
    let mut rocks = [false; NUM_ROCKS];
    let mut rocks_to = None;
    for (k, post) in path.iter().enumerate().skip(1) {
        if let Some((i, l)) = sensed[k - 1] {
            senses += 1;
            levels.push(l as f64);
            rocks[i] = true;
        }
        let (h, ph) = post
            .iter()
            .enumerate()
            .fold((0, 0.0f32), |b, (h, &x)| if x > b.1 { (h, x) } else { b });
        if reached.is_none() && f64::from(ph) >= CONFIDENT {
            reached = Some((senses, h));
            levels_to = Some(levels.clone());
            rocks_to = Some(rocks.iter().filter(|&&x| x).count());
        }
    }
    let rocks_to = rocks_to.unwrap_or_else(|| rocks.iter().filter(|&&x| x).count());
    let levels_to = levels_to.unwrap_or(levels);
    let mean_level = levels_to.iter().sum::<f64>() / levels_to.len().max(1) as f64;
    Record {
        planner: name.into(),
        worlds,
        trial,
        true_h,
        ig_y,
        truth_gain: truth_score_gain(&truth, pchl),
        final_entropy_h: entropy(fin.posterior()),
        p_true_h: f64::from(fin.posterior()[true_h]),
        senses,
        senses_to_confident: reached.map(|r| r.0),
        wrong_confident: reached.map(|r| r.1 != true_h),
        mean_level_to_confident: mean_level,
        rocks_to_confident: rocks_to,
        p_true_path: path.iter().map(|x| f64::from(x[true_h])).collect(),
        median_step_ms: median(step_ms),
    }
}

/// Reusable agents of one worker thread.
#[derive(Default)]
struct Workspace {
    flat: Option<Box<FlatAgent>>,
    hier: Option<Box<HierAgent>>,
}

fn run_job(
    args: &HypothesesArgs,
    model: &CupriteModel,
    ws: &mut Workspace,
    (worlds, t, k): (Worlds, usize, usize),
) -> Result<Record, String> {
    let seeds = trial_seeds(args.seed, t as u64);
    let (name, planner) = PLANNERS[k];
    let objective = match planner {
        Planner::Shm { objective, .. } => objective,
        Planner::Baseline(_) => Objective::Minerals,
    };
    let rewards = CupriteRewards {
        objective,
        hypothesis: args.h_reward,
        reread: args.h_reread,
        ..CupriteRewards::DEFAULT
    };
    let (p, truth, true_h) = instance(model, seeds.0, worlds, rewards)?;
    let search = SearchConfig {
        ucb_c: args.ucb_c,
        epsilon: EPSILON,
        ..SearchConfig::DEFAULT
    };
    let budget = Budget::new(args.sims, args.depth);
    let observable = shm_core::belief::FactoredProblem::with_factors(&p, &truth, &[0; NUM_ROCKS]);
    match planner {
        Planner::Shm { hierarchical, .. } => {
            // The episode and each rock's final P(chlorite) from the agent's own belief.
            let (ep, pchl) = if hierarchical {
                let agent = ws
                    .hier
                    .get_or_insert_with(|| Box::new(Agent::new(ShmBranching)));
                agent
                    .configure(search, budget)
                    .and_then(|()| agent.start(&p, seeds.1, observable))
                    .map_err(|e| format!("trial {t}: {e}"))?;
                let ep = shm_episode(&p, truth, agent, seeds.0);
                let b = agent.belief();
                (ep, chlorite(|i| b.probability(i, CHLORITE)))
            } else {
                let agent = ws
                    .flat
                    .get_or_insert_with(|| Box::new(Agent::new(ShmBranching)));
                agent
                    .configure(search, budget)
                    .and_then(|()| agent.start(&p, seeds.1, observable))
                    .map_err(|e| format!("trial {t}: {e}"))?;
                let ep = shm_episode(&p, truth, agent, seeds.0);
                let b: &FactoredBelief<CupriteState, NUM_ROCKS, NUM_CLASSES> = agent.belief();
                (ep, chlorite(|i| b.probability(i, CHLORITE)))
            };
            let ig = ig_from_prior(&pchl);
            Ok(record(
                name,
                worlds,
                t,
                &p,
                truth,
                true_h,
                &ep.steps,
                ig,
                &pchl,
                &ep.step_ms,
            ))
        }
        Planner::Baseline(kind) => {
            let mut world = rng_from_seed(seeds.0);
            let mut rng = rng_from_seed(seeds.1);
            let r = baselines::run(&p, kind, false, truth, args.lambda, &mut world, &mut rng);
            Ok(record(
                name,
                worlds,
                t,
                &p,
                truth,
                true_h,
                &r.steps,
                r.ig,
                &r.final_chlorite,
                &[],
            ))
        }
    }
}

/// One row of a world generator's table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    /// Planner name.
    pub planner: String,
    /// IG on Y.
    pub ig_y: MeanCi,
    /// Log-score gain against the true minerals.
    pub truth_gain: MeanCi,
    /// Final entropy of P(h).
    pub final_entropy_h: MeanCi,
    /// Final P(true h).
    pub p_true_h: MeanCi,
    /// Sensing actions.
    pub senses: MeanCi,
    /// Trials that reached P(h) ≥ [`CONFIDENT`].
    pub reached: usize,
    /// Sensing actions to that point, over the trials that reached it.
    pub senses_to_confident: MeanCi,
    /// Of those, how many settled on the wrong h.
    pub wrong_confident: usize,
    /// Mean distance level of the readings until P(h) ≥ [`CONFIDENT`].
    pub mean_level_to_confident: MeanCi,
    /// Distinct rocks read until P(h) ≥ [`CONFIDENT`], over the trials that reached it.
    pub rocks_to_confident: MeanCi,
    /// Median SHM planning step, ms (0 for the baselines).
    pub median_step_ms: f64,
}

/// A paired comparison on the same trials.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    /// What is compared.
    pub label: String,
    /// Mean of the paired differences, with its 95 % CI.
    pub difference: MeanCi,
    /// Two-sided paired t-test p.
    pub p: f64,
    /// Holm-adjusted over this world generator's comparisons.
    pub p_holm: f64,
}

/// One world generator's results.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Section {
    /// The generator.
    pub worlds: Worlds,
    /// Trials whose true h is each hypothesis.
    pub true_h_counts: Vec<usize>,
    /// Rows, in [`PLANNERS`] order.
    pub rows: Vec<Row>,
    /// Paired comparisons.
    pub comparisons: Vec<Comparison>,
    /// Mean P(true h) after each step (carried past the end of a mission), per planner.
    pub mean_p_true_path: Vec<(String, Vec<f64>)>,
}

/// The study output.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {
    /// Command line.
    pub command: String,
    /// Trials per generator.
    pub trials: usize,
    /// Seed.
    pub seed: u64,
    /// SHM simulations per step.
    pub sims: u32,
    /// R_H.
    pub h_reward: f32,
    /// `--h-reread`.
    pub h_reread: String,
    /// The hypotheses.
    pub hypotheses: Vec<String>,
    /// Both generators.
    pub sections: Vec<Section>,
    /// Every record (written to `report.csv`, one row each, not to the JSON summary).
    #[serde(skip)]
    pub per_trial: Vec<Record>,
}

fn rows_of(recs: &[&Record]) -> Vec<Row> {
    PLANNERS
        .iter()
        .map(|(name, _)| {
            let rs: Vec<&&Record> = recs.iter().filter(|r| r.planner == *name).collect();
            let f =
                |g: &dyn Fn(&Record) -> f64| mean_ci(&rs.iter().map(|r| g(r)).collect::<Vec<_>>());
            let reached: Vec<f64> = rs
                .iter()
                .filter_map(|r| r.senses_to_confident.map(|x| x as f64))
                .collect();
            let times: Vec<f64> = rs.iter().map(|r| r.median_step_ms).collect();
            Row {
                planner: (*name).to_string(),
                ig_y: f(&|r| r.ig_y),
                truth_gain: f(&|r| r.truth_gain),
                final_entropy_h: f(&|r| r.final_entropy_h),
                p_true_h: f(&|r| r.p_true_h),
                senses: f(&|r| r.senses as f64),
                reached: reached.len(),
                senses_to_confident: mean_ci(&reached),
                wrong_confident: rs
                    .iter()
                    .filter(|r| r.wrong_confident == Some(true))
                    .count(),
                mean_level_to_confident: f(&|r| r.mean_level_to_confident),
                rocks_to_confident: mean_ci(
                    &rs.iter()
                        .filter(|r| r.senses_to_confident.is_some())
                        .map(|r| r.rocks_to_confident as f64)
                        .collect::<Vec<_>>(),
                ),
                median_step_ms: median(&times),
            }
        })
        .collect()
}

/// Per-trial values of `planner` (trial order), `None` where `g` has none.
fn series(recs: &[&Record], planner: &str, g: &dyn Fn(&Record) -> Option<f64>) -> Vec<Option<f64>> {
    let mut rs: Vec<&&Record> = recs.iter().filter(|r| r.planner == planner).collect();
    rs.sort_by_key(|r| r.trial);
    rs.iter().map(|r| g(r)).collect()
}

fn compare(
    recs: &[&Record],
    label: &str,
    a: &str,
    b: &str,
    g: &dyn Fn(&Record) -> Option<f64>,
) -> Comparison {
    let (xa, xb) = (series(recs, a, g), series(recs, b, g));
    let (mut va, mut vb) = (Vec::new(), Vec::new());
    for (x, y) in xa.iter().zip(&xb) {
        if let (Some(x), Some(y)) = (x, y) {
            va.push(*x);
            vb.push(*y);
        }
    }
    let d: Vec<f64> = va.iter().zip(&vb).map(|(x, y)| x - y).collect();
    Comparison {
        label: format!("{label}: {a} − {b}"),
        difference: mean_ci(&d),
        p: paired_t_p(&va, &vb),
        p_holm: 1.0,
    }
}

fn section(worlds: Worlds, recs: &[&Record], trials: usize) -> Section {
    let rows = rows_of(recs);
    let best_baseline = rows
        .iter()
        .filter(|r| {
            PLANNERS
                .iter()
                .any(|(n, k)| *n == r.planner && matches!(k, Planner::Baseline(_)))
        })
        .min_by(|x, y| x.final_entropy_h.mean.total_cmp(&y.final_entropy_h.mean))
        .map_or("Greedy".to_string(), |r| r.planner.clone());
    let mut comparisons = vec![
        compare(recs, "IG on Y", HIER_Y, FLAT_Y, &|r| Some(r.ig_y)),
        compare(recs, "log-score gain", HIER_Y, FLAT_Y, &|r| {
            Some(r.truth_gain)
        }),
        compare(
            recs,
            "sensing actions to P(h) ≥ 0.95 (trials where both reach it)",
            HIER_H,
            HIER_Y,
            &|r| r.senses_to_confident.map(|x| x as f64),
        ),
        compare(recs, "final entropy of P(h)", HIER_H, HIER_Y, &|r| {
            Some(r.final_entropy_h)
        }),
        compare(recs, "IG on Y", HIER_H, HIER_Y, &|r| Some(r.ig_y)),
        compare(
            recs,
            "final entropy of P(h)",
            HIER_H,
            &best_baseline,
            &|r| Some(r.final_entropy_h),
        ),
    ];
    let adj = holm(&comparisons.iter().map(|c| c.p).collect::<Vec<_>>());
    for (c, a) in comparisons.iter_mut().zip(adj) {
        c.p_holm = a;
    }
    let len = usize::from(BUDGET) + 2;
    let mean_p_true_path = PLANNERS
        .iter()
        .map(|(name, _)| {
            let rs: Vec<&&Record> = recs.iter().filter(|r| r.planner == *name).collect();
            let mut m = vec![0.0; len];
            for r in &rs {
                for (k, x) in m.iter_mut().enumerate() {
                    *x += r
                        .p_true_path
                        .get(k)
                        .or(r.p_true_path.last())
                        .copied()
                        .unwrap_or(0.5);
                }
            }
            let n = rs.len().max(1) as f64;
            ((*name).to_string(), m.iter().map(|x| x / n).collect())
        })
        .collect();
    let mut true_h_counts = vec![0; NUM_HYPOTHESES];
    for r in recs.iter().filter(|r| r.planner == FLAT_Y) {
        true_h_counts[r.true_h] += 1;
    }
    debug_assert_eq!(true_h_counts.iter().sum::<usize>(), trials);
    Section {
        worlds,
        true_h_counts,
        rows,
        comparisons,
        mean_p_true_path,
    }
}

/// Runs the study and writes `report.{md,json}` and `posterior.svg` into `--results`.
pub fn run(args: &HypothesesArgs) -> Result<Report, String> {
    let model = super::load_model(args.model.as_deref())?;
    let jobs: Vec<(Worlds, usize, usize)> = Worlds::ALL
        .iter()
        .flat_map(|&w| {
            (0..args.trials).flat_map(move |t| (0..PLANNERS.len()).map(move |k| (w, t, k)))
        })
        .collect();
    let bar = ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("hypotheses [{bar:30}] {pos}/{len} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let pool = pool(args.threads);
    let results: Vec<Result<Record, String>> = pool.install(|| {
        jobs.par_iter()
            .map_init(Workspace::default, |ws, &job| {
                let r = run_job(args, &model, ws, job);
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let per_trial: Vec<Record> = results.into_iter().collect::<Result<_, _>>()?;
    let sections = Worlds::ALL
        .iter()
        .map(|&w| {
            let recs: Vec<&Record> = per_trial.iter().filter(|r| r.worlds == w).collect();
            section(w, &recs, args.trials)
        })
        .collect();
    let report = Report {
        command: super::command_line(),
        trials: args.trials,
        seed: args.seed,
        sims: args.sims,
        h_reward: args.h_reward,
        h_reread: reread_name(args.h_reread).to_string(),
        hypotheses: HYPOTHESIS_NAMES.iter().map(|s| (*s).to_string()).collect(),
        sections,
        per_trial,
    };
    let md = markdown(&report);
    print!("{md}");
    let mut files = Outputs::new();
    files.add(args.results.join("report.md"), md.as_str());
    files.add_json(args.results.join("report.json"), &report)?;
    files.add(args.results.join("report.csv"), csv(&report.per_trial));
    files.add(
        args.results.join("posterior.svg"),
        super::hypotheses_figure::svg(&report),
    );
    files.commit()?;
    println!(
        "wrote {}/report.{{md,json,csv}} and posterior.svg",
        args.results.display()
    );
    Ok(report)
}

/// The header of `report.csv`.
pub const CSV_HEADER: &str = "worlds,trial,planner,true_h,ig_y,truth_gain,final_entropy_h,p_true_h,senses,senses_to_confident,wrong_confident,mean_level_to_confident,rocks_to_confident,median_step_ms";

/// Every record, one CSV row each (`senses_to_confident` and `wrong_confident` empty when the
/// trial never reached [`CONFIDENT`]); the numbers at full precision, so the file is the
/// study's raw data. Every column but the last (a timing) is a pure function of the seeds.
pub fn csv(recs: &[Record]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in recs {
        let worlds = match r.worlds {
            Worlds::Shm => "shm",
            Worlds::Independent => "independent",
        };
        let _ = writeln!(
            s,
            "{worlds},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.trial,
            r.planner,
            r.true_h,
            r.ig_y,
            r.truth_gain,
            r.final_entropy_h,
            r.p_true_h,
            r.senses,
            r.senses_to_confident
                .map_or(String::new(), |x| x.to_string()),
            r.wrong_confident.map_or(String::new(), |x| x.to_string()),
            r.mean_level_to_confident,
            r.rocks_to_confident,
            r.median_step_ms
        );
    }
    s
}

/// The report as markdown.
pub fn markdown(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Cuprite with hypotheses above the minerals\n");
    let _ = writeln!(s, "Command: `{}`\n", r.command);
    let _ = writeln!(
        s,
        "{} trials per world generator (seed {}), SHM at {} simulations per step, R_H = {}, \
         re-reads `{}`. Hypotheses: h = 0 {}, h = 1 {}. ± is the 95 % CI half-width.\n",
        r.trials, r.seed, r.sims, r.h_reward, r.h_reread, r.hypotheses[0], r.hypotheses[1]
    );
    for sec in &r.sections {
        let _ = writeln!(s, "## {}\n", sec.worlds.title());
        let _ = writeln!(
            s,
            "True h: {} trials h = 0, {} trials h = 1.\n",
            sec.true_h_counts[0], sec.true_h_counts[1]
        );
        let _ = writeln!(
            s,
            "| planner | IG on Y (nats) | log-score gain (nats) | final H(h) (nats) | final P(true h) | sensing actions | reached P(h) ≥ 0.95 | sensing actions to 0.95 | distinct rocks read to 0.95 | their mean distance (cells) | wrong when confident | median step (ms) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        for row in &sec.rows {
            let wrong = if row.reached > 0 {
                format!(
                    "{} of {} ({:.1} %)",
                    row.wrong_confident,
                    row.reached,
                    100.0 * row.wrong_confident as f64 / row.reached as f64
                )
            } else {
                "–".into()
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {:.3} ± {:.3} | {:.3} ± {:.3} | {} | {} of {} | {} | {} | {} | {} | {:.2} |",
                row.planner,
                row.ig_y,
                row.truth_gain,
                row.final_entropy_h.mean,
                row.final_entropy_h.ci95,
                row.p_true_h.mean,
                row.p_true_h.ci95,
                row.senses,
                row.reached,
                row.final_entropy_h.n,
                row.senses_to_confident,
                row.rocks_to_confident,
                row.mean_level_to_confident,
                wrong,
                row.median_step_ms
            );
        }
        let _ = writeln!(
            s,
            "\nPaired comparisons on the same trials (Holm over these {}):\n",
            sec.comparisons.len()
        );
        let _ = writeln!(s, "| comparison | mean difference | n | p | p (Holm) |");
        let _ = writeln!(s, "|---|---|---|---|---|");
        for c in &sec.comparisons {
            let _ = writeln!(
                s,
                "| {} | {:+.3} ± {:.3} | {} | {} | {} |",
                c.label,
                c.difference.mean,
                c.difference.ci95,
                c.difference.n,
                p_text(c.p),
                p_text(c.p_holm)
            );
        }
        let _ = writeln!(s);
    }
    s
}
