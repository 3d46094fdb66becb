//! `shm-sim rocksample-classic`: standard RockSample, to validate the search against published
//! numbers (POMCP 20.71 on RS(7,8), 20.01 on RS(11,11), 15.32 on RS(15,15)).
//!
//! ## `--instances FILE.json`
//! A JSON array of maps to replay instead of random rock qualities:
//! ```json
//! [{"size": 7, "start": [0, 3], "rocks": [[2, 0], [0, 1]], "good": [true, false]}]
//! ```
//! `size` is the grid side n, `start` and `rocks` are 0-indexed (x, y) cells (x east, y north),
//! and `good[i]` is the true quality of rock i. Trial i replays map i mod (number of maps).

use crate::cli::values::{
    count_u32, count_usize, depth, f32_of, non_negative, threads, tree_prior, usize_in, PriorArg,
};
use crate::episode::HOST_BELIEF;
use crate::episode::{
    run_episode, trial_seeds, EpisodeConfig, EpisodeResult, PlannerKind, Workspace,
};
use crate::stats::{max, mean_ci, median, MeanCi};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use shm_core::planner::{Budget, SearchConfig};
use shm_scenarios::grid::Cell;
use shm_scenarios::rocksample::{RockSample, ROLLOUT_LEAF_OFF};
use std::path::PathBuf;

/// The canonical instances.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum Instance {
    /// RS(7, 8).
    #[value(name = "7x8")]
    Rs7x8,
    /// RS(11, 11).
    #[value(name = "11x11")]
    Rs11x11,
    /// RS(15, 15), layout from seed 15.
    #[value(name = "15x15")]
    Rs15x15,
}

/// Arguments of `rocksample-classic`.
#[derive(Clone, Debug, clap::Args)]
pub struct ClassicArgs {
    /// Instance.
    #[arg(long, value_enum, default_value = "7x8")]
    pub instance: Instance,
    /// Episodes.
    #[arg(long, default_value_t = 200, value_parser = count_usize())]
    pub trials: usize,
    /// Simulations per planning step; several values give a sweep. Each value at most once (a repeat is refused).
    #[arg(long, value_delimiter = ',', default_value = "1000", value_parser = count_u32())]
    pub sims: Vec<u32>,
    /// Planner.
    #[arg(long, value_enum, default_value = "shm")]
    pub planner: PlannerKind,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Search horizon.
    #[arg(long, default_value_t = 60, value_parser = depth())]
    pub depth: u16,
    /// Particles in the execution belief.
    #[arg(long, default_value_t = 1000, value_parser = usize_in(1, HOST_BELIEF))]
    pub particles: usize,
    /// UCB1 exploration constant.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.ucb_c, value_parser = f32_of(non_negative), allow_negative_numbers = true)]
    pub ucb_c: f32,
    /// Percent of rollout steps that move at random instead of following the rollout policy
    /// (0 to 100).
    #[arg(long, default_value_t = shm_scenarios::rocksample::DEFAULT_ROLLOUT_RANDOM, value_parser = clap::value_parser!(u8).range(0..=100))]
    pub rollout_random: u8,
    /// Evidence, in 1/8 nat of log-odds (0 to 127), the rollout policy needs before it samples
    /// or passes by a rock without checking it at distance 0 first.
    #[arg(long, default_value_t = shm_scenarios::rocksample::DEFAULT_ROLLOUT_CONFIDENCE, value_parser = clap::value_parser!(i8).range(0..=127))]
    pub rollout_confidence: i8,
    /// A value estimate at the rollout's leaf: the rollout policy runs for at most this many
    /// steps (0 to 254), then the discounted value of driving straight east to the exit stands
    /// for the rest of the rollout. Off (the full rollout) unless given.
    #[arg(long, value_parser = clap::value_parser!(u8).range(0..=254))]
    pub rollout_leaf: Option<u8>,
    /// The tree's preferred actions (POMCP's "smart" knowledge, `TreePrior` in the scenario):
    /// `visits,value,sure`, `visits,value,sure,x` (x: the tree tries only preferred actions)
    /// or `visits,value,sure,xN` (only them at a node visited fewer than N times: progressive
    /// un-pruning), for example `0,0,16,x`; `none` (the default) for the plain UCB1.
    #[arg(long, default_value = "none", value_parser = tree_prior)]
    pub tree_prior: PriorArg,
    /// Episode step limit.
    #[arg(long, default_value_t = 200, value_parser = count_usize())]
    pub max_steps: usize,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// Keep the subtree of the real action and observation from one step to the next
    /// (tree reuse) instead of starting every step from an empty tree.
    #[arg(long)]
    pub reuse: bool,
    /// Replay maps from a JSON file (format in the module docs).
    #[arg(long)]
    pub instances: Option<PathBuf>,
    /// Print the action sequence of the first five trials: N, S, E, W move one cell (y grows
    /// northwards), X samples the rock under the rover, Ci checks rock i (0-based); moving east
    /// off the map exits.
    #[arg(long)]
    pub trace: bool,
    /// Also write the summary as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// A map to replay.
#[derive(Clone, Debug, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// Grid side.
    pub size: u8,
    /// Start cell (x, y).
    pub start: (u8, u8),
    /// Rock cells (x, y).
    pub rocks: Vec<(u8, u8)>,
    /// True quality of each rock.
    pub good: Vec<bool>,
}

/// One line of the summary.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ClassicSummary {
    /// Instance name.
    pub instance: String,
    /// Planner.
    pub planner: PlannerKind,
    /// Simulations per step.
    pub sims: u32,
    /// Episodes.
    pub trials: usize,
    /// Discounted return.
    pub discounted_return: MeanCi,
    /// Mean steps per episode.
    pub mean_steps: f64,
    /// Median planning time per step, wall clock (elapsed), ms.
    pub median_step_ms: f64,
    /// Largest planning time per step, wall clock (elapsed), ms.
    pub max_step_ms: f64,
    /// Simulations per second of wall-clock planning time (each step's own simulations).
    pub sims_per_second: f64,
    /// Median planning time per step, the step's thread CPU time, ms (0 where the kernel does
    /// not report it).
    pub median_cpu_ms: f64,
    /// Largest planning time per step, thread CPU time, ms.
    pub max_cpu_ms: f64,
    /// Simulations per second of thread CPU time.
    pub sims_per_cpu_second: f64,
    /// Whether the tree was reused across steps.
    pub reuse: bool,
    /// Mean simulations per step inherited from the previous step's tree.
    pub reused_per_step: f64,
    /// Run seed.
    pub seed: u64,
    /// Times a step's tree pool was full (its simulations then stop growing the tree), summed
    /// over the run's steps; written only when not zero (the host's pools,
    /// `episode::HOST_NODES` and `HOST_EDGES`, hold the largest budgets the studies use).
    #[serde(skip_serializing_if = "is_zero")]
    pub arena_full: u64,
    /// The search's settings (so that a file says what produced it, and `shm-sim paired`
    /// can name what two files differ in).
    pub settings: ClassicSettings,
    /// Per-episode discounted returns, in trial order (trial i's rock qualities depend only
    /// on the seed and i, so two runs of one seed are paired episode by episode).
    pub returns: Vec<f64>,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// The settings of a `rocksample-classic` run besides the budget.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassicSettings {
    /// Search horizon (`--depth`).
    pub depth: u16,
    /// Execution-belief particles (`--particles`).
    pub particles: usize,
    /// UCB1 constant (`--ucb-c`).
    pub ucb_c: f32,
    /// Percent of random rollout moves (`--rollout-random`).
    pub rollout_random: u8,
    /// The rollout's confidence threshold (`--rollout-confidence`).
    pub rollout_confidence: i8,
    /// The rollout's leaf (`--rollout-leaf`); absent, as in every file written before the
    /// option, for the full rollout.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rollout_leaf: Option<u8>,
    /// The tree's preferred actions (`--tree-prior`, as given).
    pub tree_prior: String,
    /// Episode step limit (`--max-steps`).
    pub max_steps: usize,
}

impl ClassicSettings {
    /// The settings of `args`.
    pub fn of(args: &ClassicArgs) -> Self {
        Self {
            depth: args.depth,
            particles: args.particles,
            ucb_c: args.ucb_c,
            rollout_random: args.rollout_random,
            rollout_confidence: args.rollout_confidence,
            rollout_leaf: args.rollout_leaf,
            tree_prior: args.tree_prior.to_string(),
            max_steps: args.max_steps,
        }
    }

    /// The settings in which `self` differs from `other`, as flags (`--ucb-c 30`), in a
    /// fixed order; empty when they are the same.
    pub fn differences(&self, other: &Self) -> Vec<String> {
        let mut d = Vec::new();
        if self.depth != other.depth {
            d.push(format!("--depth {}", self.depth));
        }
        if self.particles != other.particles {
            d.push(format!("--particles {}", self.particles));
        }
        if self.ucb_c.to_bits() != other.ucb_c.to_bits() {
            d.push(format!("--ucb-c {}", self.ucb_c));
        }
        if self.rollout_random != other.rollout_random {
            d.push(format!("--rollout-random {}", self.rollout_random));
        }
        if self.rollout_confidence != other.rollout_confidence {
            d.push(format!("--rollout-confidence {}", self.rollout_confidence));
        }
        if self.rollout_leaf != other.rollout_leaf {
            d.push(match self.rollout_leaf {
                Some(l) => format!("--rollout-leaf {l}"),
                None => "(full rollout)".into(),
            });
        }
        if self.tree_prior != other.tree_prior {
            d.push(format!("--tree-prior {}", self.tree_prior));
        }
        if self.max_steps != other.max_steps {
            d.push(format!("--max-steps {}", self.max_steps));
        }
        d
    }
}

/// A validated `--instances` map: its layout and the bits of its rocks' qualities. The
/// problem (with its 64 KB rollout table) is built by the trial that replays it
/// ([`ReplayMap::problem`]), so a file of many maps costs no table per map up front.
#[derive(Clone, Debug)]
struct ReplayMap {
    size: u8,
    start: Cell,
    rocks: Vec<Cell>,
    bits: u32,
}

impl ReplayMap {
    /// The map's RockSample (validated by [`load_maps`], so it builds).
    fn problem(&self) -> Result<RockSample, String> {
        RockSample::new(self.size, self.start, &self.rocks).map_err(|e| format!("{e}"))
    }
}

fn load_maps(path: &std::path::Path) -> Result<Vec<ReplayMap>, String> {
    let text = crate::cli::input::read_text(path, crate::cli::input::MAPS_CAP)?;
    let specs: Vec<MapSpec> =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if specs.is_empty() {
        return Err(format!("{}: no maps", path.display()));
    }
    specs
        .iter()
        .enumerate()
        .map(|(i, m)| {
            if m.good.len() != m.rocks.len() {
                return Err(format!(
                    "{}: map {i}: {} rocks but {} qualities",
                    path.display(),
                    m.rocks.len(),
                    m.good.len()
                ));
            }
            let map = ReplayMap {
                size: m.size,
                start: Cell::new(m.start.0, m.start.1),
                rocks: m.rocks.iter().map(|&(x, y)| Cell::new(x, y)).collect(),
                bits: m
                    .good
                    .iter()
                    .enumerate()
                    .fold(0u32, |b, (j, g)| b | (u32::from(*g) << j)),
            };
            // Built once to validate, then dropped: one table at a time.
            map.problem()
                .map_err(|e| format!("{}: map {i}: {e}", path.display()))?;
            Ok(map)
        })
        .collect()
}

/// A map that [`load_maps`] validated failed to build: cannot happen (the same constructor
/// on the same values); reported rather than a panic.
fn unreachable_invalid_map() -> ! {
    eprintln!("shm-sim: internal: a validated --instances map did not build");
    std::process::exit(1)
}

/// Gives `p` the rollout's and the tree's settings of `args` (the canonical instance and
/// every replayed map alike; clap has checked their ranges, so every setter takes them).
fn apply_settings(p: &mut RockSample, args: &ClassicArgs) {
    p.set_rollout_random(args.rollout_random);
    p.set_rollout_confidence(args.rollout_confidence);
    p.set_rollout_leaf(args.rollout_leaf.unwrap_or(ROLLOUT_LEAF_OFF));
    p.set_tree_prior(args.tree_prior.0);
}

/// Runs the command; prints the table and returns the summaries.
pub fn run(args: &ClassicArgs) -> Result<Vec<ClassicSummary>, String> {
    let maps = match &args.instances {
        Some(p) => Some(load_maps(p)?),
        None => None,
    };
    let mut problem = match args.instance {
        Instance::Rs7x8 => RockSample::rs_7_8(),
        Instance::Rs11x11 => RockSample::rs_11_11(),
        Instance::Rs15x15 => RockSample::rs_15_15(15),
    };
    apply_settings(&mut problem, args);
    let name = match (&args.instances, args.instance) {
        (Some(p), _) => p.display().to_string(),
        (None, Instance::Rs7x8) => "RS(7,8)".into(),
        (None, Instance::Rs11x11) => "RS(11,11)".into(),
        (None, Instance::Rs15x15) => "RS(15,15)".into(),
    };
    let pool = crate::episode::pool(args.threads);
    let mut out = Vec::new();
    let mut files = crate::cli::Outputs::new();
    println!(
        "{:<12} {:<8} {:>7} {:>16} {:>7} {:>12} {:>12} {:>12} {:>14}",
        "instance",
        "planner",
        "sims",
        "disc. return",
        "steps",
        "cpu ms (med)",
        "cpu ms (max)",
        "wall ms (med)",
        "sims/cpu-s"
    );
    println!(
        "(cpu: the planning step's own thread CPU time, CLOCK_THREAD_CPUTIME_ID, what a loaded \
         machine does not inflate; wall: elapsed time of the step)"
    );
    for &sims in &args.sims {
        let cfg = EpisodeConfig {
            planner: args.planner,
            search: SearchConfig {
                ucb_c: args.ucb_c,
                ..SearchConfig::DEFAULT
            },
            budget: Budget::new(sims, args.depth),
            particles: args.particles,
            max_steps: args.max_steps,
            reuse: args.reuse,
        };
        let bar = ProgressBar::new(args.trials as u64);
        bar.set_style(
            ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(format!("{name} {} {sims} sims", args.planner));
        let results: Vec<EpisodeResult> = pool.install(|| {
            (0..args.trials)
                .into_par_iter()
                .map_init(Workspace::<RockSample>::new, |ws, i| {
                    let seeds = trial_seeds(args.seed, i as u64);
                    let (p, truth) = match &maps {
                        Some(m) => {
                            let map = &m[i % m.len()];
                            let Ok(mut p) = map.problem() else {
                                unreachable_invalid_map()
                            };
                            let bits = &map.bits;
                            apply_settings(&mut p, args);
                            (p, p.initial_state(*bits))
                        }
                        None => {
                            let mut r = shm_core::rng::rng_from_seed(seeds.0 ^ 0x5EED);
                            (problem, problem.sample_initial(&mut r))
                        }
                    };
                    let r = run_episode(&p, ws, &cfg, truth, seeds, |g| p.sample_initial(g));
                    bar.inc(1);
                    r
                })
                .collect()
        });
        bar.finish_and_clear();
        if args.trace {
            for (i, r) in results.iter().take(5).enumerate() {
                let names: Vec<String> = r.actions.iter().map(|&a| action_name(a)).collect();
                println!(
                    "trial {i}: return {:.2}: {}",
                    r.discounted_return,
                    names.join(" ")
                );
            }
        }
        let returns: Vec<f64> = results.iter().map(|r| r.discounted_return).collect();
        let times: Vec<f64> = results
            .iter()
            .flat_map(|r| r.step_seconds.iter().copied())
            .collect();
        let total_time: f64 = times.iter().sum();
        let cpu: Vec<f64> = results
            .iter()
            .flat_map(|r| r.step_cpu_seconds.iter().copied())
            .collect();
        let total_cpu: f64 = cpu.iter().sum();
        let total_sims: u64 = results.iter().map(|r| r.simulations).sum();
        let s = ClassicSummary {
            instance: name.clone(),
            planner: args.planner,
            sims,
            trials: args.trials,
            discounted_return: mean_ci(&returns),
            mean_steps: results.iter().map(|r| r.steps as f64).sum::<f64>()
                / results.len().max(1) as f64,
            median_step_ms: median(&times) * 1e3,
            max_step_ms: max(&times) * 1e3,
            sims_per_second: if total_time > 0.0 {
                total_sims as f64 / total_time
            } else {
                0.0
            },
            median_cpu_ms: median(&cpu) * 1e3,
            max_cpu_ms: max(&cpu) * 1e3,
            sims_per_cpu_second: if total_cpu > 0.0 {
                total_sims as f64 / total_cpu
            } else {
                0.0
            },
            reuse: args.reuse,
            reused_per_step: results.iter().map(|r| r.reused as f64).sum::<f64>()
                / (results.iter().map(|r| r.steps).sum::<usize>().max(1)) as f64,
            seed: args.seed,
            arena_full: results.iter().map(|r| r.arena_full).sum(),
            settings: ClassicSettings::of(args),
            returns,
        };
        println!(
            "{:<12} {:<8} {:>7} {:>16} {:>7.1} {:>12.3} {:>12.3} {:>12.3} {:>14.0}",
            s.instance,
            s.planner.to_string(),
            s.sims,
            s.discounted_return.to_string(),
            s.mean_steps,
            s.median_cpu_ms,
            s.max_cpu_ms,
            s.median_step_ms,
            s.sims_per_cpu_second
        );
        if s.arena_full > 0 {
            println!(
                "   the tree pool was full {} times ({} nodes, {} edges): those simulations \
                 did not grow the tree",
                s.arena_full,
                crate::episode::HOST_NODES,
                crate::episode::HOST_EDGES
            );
        }
        out.push(s);
    }
    if let Some(path) = &args.json {
        files.add_json(path, &out)?;
        files.commit()?;
        println!("wrote {}", path.display());
    }
    Ok(out)
}

impl ClassicArgs {
    /// The checks that need more than one value, before any work: the `--json` path and the
    /// `--instances` file (read and validated here, so a bad map costs no episode).
    pub fn check(&self) -> Result<(), String> {
        crate::cli::values::distinct("--sims", &self.sims)?;
        crate::cli::ceiling::check_memory(
            "--trials",
            self.trials as u64,
            self.sims.len() as u64,
            crate::cli::ceiling::RECORD_BYTES,
            "records per trial (one per --sims value)",
        )?;
        let sims: u128 = self.sims.iter().map(|&s| u128::from(s)).sum();
        crate::cli::ceiling::check_work(
            self.trials as u128 * sims * self.max_steps as u128,
            &format!(
                "--trials {} × the --sims values (sum {sims}) × --max-steps {}",
                self.trials, self.max_steps
            ),
        )?;
        if let Some(p) = &self.json {
            crate::cli::prepare_file(p, "--json", false, "json")?;
        }
        if let Some(p) = &self.instances {
            load_maps(p).map_err(|e| format!("--instances {e}"))?;
        }
        Ok(())
    }
}

/// A short name for a RockSample action (N, S, E, W, X for sample, Ci for check i).
pub fn action_name(a: u8) -> String {
    match a {
        0 => "N".into(),
        1 => "S".into(),
        2 => "E".into(),
        3 => "W".into(),
        4 => "X".into(),
        _ => format!("C{}", a - 5),
    }
}
