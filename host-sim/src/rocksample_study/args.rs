//! The command-line arguments of `rocksample`, `rocksample-merge` and `rocksample-plot`.

use super::*;
use crate::cli::values::{
    count_u32, count_u64, count_usize, depth, f32_of, non_negative, positive, threads, unit_closed,
    unit_half_open, usize_in,
};
use crate::episode::HOST_BELIEF;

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
    pub(crate) fn id(self) -> MapId {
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
    #[arg(long, default_value_t = 100, value_parser = count_u64(), conflicts_with = "quick")]
    pub trials: u64,
    /// Maps to run. Each value at most once (a repeat is refused).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "5x5,7x7,15x15"
    )]
    pub maps: Vec<MapArg>,
    /// Observation dimensions to run (from 5, 10, 20, 30, 40, 50). Each value at most once (a repeat is refused).
    #[arg(long, value_delimiter = ',', default_value = "5,10,30,50", value_parser = supported_dim, conflicts_with = "quick")]
    pub dims: Vec<usize>,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulations per planning step (both planners).
    #[arg(long, default_value_t = 1000, value_parser = count_u32(), conflicts_with = "quick")]
    pub sims: u32,
    /// Search horizon: tree depth plus rollout steps (both planners).
    #[arg(long, default_value_t = 40, value_parser = depth())]
    pub depth: u16,
    /// Particles in the execution belief (both planners).
    #[arg(long, default_value_t = 2000, value_parser = usize_in(1, HOST_BELIEF))]
    pub particles: usize,
    /// Most particles a POMCPOW observation node keeps (the SHM tree keeps none).
    #[arg(long, default_value_t = SearchConfig::DEFAULT.max_node_particles, value_parser = count_u32())]
    pub node_particles: u32,
    /// UCB1 exploration constant.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.ucb_c, value_parser = f32_of(non_negative), allow_negative_numbers = true)]
    pub ucb_c: f32,
    /// SHM branching threshold ε.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.epsilon, value_parser = f32_of(unit_half_open), allow_negative_numbers = true)]
    pub epsilon: f32,
    /// POMCPOW observation widening k_o.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.k_o, value_parser = f32_of(positive), allow_negative_numbers = true)]
    pub k_o: f32,
    /// POMCPOW observation widening exponent α_o.
    #[arg(long, default_value_t = SearchConfig::DEFAULT.alpha_o, value_parser = f32_of(unit_closed), allow_negative_numbers = true)]
    pub alpha_o: f32,
    /// Episode step limit.
    #[arg(long, default_value_t = 100, value_parser = count_usize(), conflicts_with = "quick")]
    pub max_steps: usize,
    /// Worker threads (default: all cores). Only the timings depend on it.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// Run shard i of n (1-based), e.g. `--shard 2/4`: the trials t with t mod n = i − 1; writes
    /// `shard-i-of-n.shard` (the episodes, for `rocksample-merge`) and `raw-shard-i-of-n.json`
    /// (with their timings) only. n may not exceed `--trials`. Without the flag, a Slurm
    /// array task (`SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`) picks the shard; the
    /// flag wins when both are given.
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(u64, u64)>,
    /// A small smoke run: 3 trials, 200 simulations, 30 steps, dimensions 5 and 50, into
    /// `<out>/quick` (`--trials`, `--sims`, `--max-steps` and `--dims` cannot be combined
    /// with it).
    #[arg(long)]
    pub quick: bool,
    /// Output directory.
    #[arg(long, default_value = "results/rocksample/latest")]
    pub out: PathBuf,
}

/// Arguments of `rocksample-merge`.
#[derive(Clone, Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard files (`shard-i-of-n.shard`) of one sharded run, or folders holding them. Every
    /// shard must be there exactly once, complete, from the same settings and commit. Each value at most once (a repeat is refused).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory.
    #[arg(
        long,
        default_value = "results/rocksample/merged",
        conflicts_with = "status"
    )]
    pub out: PathBuf,
    /// Instead of merging, say how far the sharded run in each input folder is, shard by shard.
    #[arg(long, conflicts_with = "out")]
    pub status: bool,
}

/// Arguments of `rocksample-plot`.
#[derive(Clone, Debug, clap::Args)]
pub struct PlotArgs {
    /// Raw files (any dimensions; episodes of the same configuration are pooled). Each value at most once (a repeat is refused).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The SVG to write.
    #[arg(long, default_value = "results/rocksample/latest/plot.svg")]
    pub out: PathBuf,
}

/// `--dims` values: one of [`SUPPORTED_DIMS`].
pub(crate) fn supported_dim(s: &str) -> Result<usize, String> {
    let d: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a dimension (one of {SUPPORTED_DIMS:?})"))?;
    if SUPPORTED_DIMS.contains(&d) {
        Ok(d)
    } else {
        Err(format!("{d} is not one of {SUPPORTED_DIMS:?}"))
    }
}

impl StudyArgs {
    /// The shard this process runs: `--shard`, else a Slurm array task, else none (the flag
    /// wins; with `note`, a note says so when both are given).
    pub fn resolved_shard(&self, note: bool) -> Result<Option<shm_shard::Shard>, String> {
        let flag = self
            .shard
            .map(|(index, count)| shm_shard::Shard { index, count });
        let env = |k: &str| std::env::var(k).ok();
        let r = shm_shard::resolve(flag, &env)?;
        if note && flag.is_some() && env("SLURM_ARRAY_TASK_ID").is_some() {
            eprintln!("shm-sim: note: --shard given; the Slurm array task is ignored");
        }
        Ok(r.map(|(s, _)| s))
    }

    /// The rules between flags, checked before any work (the value rules are in the parsers).
    pub fn check(&self) -> Result<(), String> {
        crate::cli::values::distinct("--maps", &self.maps)?;
        crate::cli::values::distinct("--dims", &self.dims)?;
        if let Some(s) = self.resolved_shard(false)? {
            let (i, n) = (s.index, s.count);
            let trials = if self.quick {
                QUICK_TRIALS
            } else {
                self.trials
            };
            if n > trials {
                return Err(format!(
                    "--shard {i}/{n}: {n} shards of {trials} trials would leave shards without episodes (use n ≤ --trials)"
                ));
            }
        }
        let (s, maps, dims, _) = super::run::plan_run(self)?;
        let configs = (maps.len() * dims.len()) as u64;
        crate::cli::ceiling::check_memory(
            "--trials",
            s.trials,
            2 * configs,
            crate::cli::ceiling::RECORD_BYTES,
            "records per trial (2 planners × the maps × the dimensions)",
        )?;
        crate::cli::ceiling::check_work(
            u128::from(s.trials)
                * u128::from(2 * configs)
                * s.max_steps as u128
                * u128::from(s.sims),
            &format!(
                "--trials {} × 2 planners × {configs} configurations × --max-steps {} × --sims {}",
                s.trials, s.max_steps, s.sims
            ),
        )?;
        crate::cli::prepare_dir(&self.out, "--out", false)?;
        Ok(())
    }
}

impl MergeArgs {
    /// Checks the output directory before any work.
    pub fn check(&self) -> Result<(), String> {
        crate::cli::values::distinct_paths("the inputs", &self.inputs)?;
        if self.status {
            return Ok(());
        }
        crate::cli::prepare_dir(&self.out, "--out", false).map(|_| ())
    }
}

impl PlotArgs {
    /// Checks the output file before any work.
    pub fn check(&self) -> Result<(), String> {
        crate::cli::values::distinct_paths("the inputs", &self.inputs)?;
        crate::cli::prepare_file(&self.out, "--out", false, "svg").map(|_| ())
    }
}

/// Trials of a `--quick` run.
pub const QUICK_TRIALS: u64 = 3;

pub(crate) fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let err = || format!("'{s}': expected i/n with 1 <= i <= n");
    let (i, n) = s.split_once('/').ok_or_else(err)?;
    let i: u64 = i.trim().parse().map_err(|_| err())?;
    let n: u64 = n.trim().parse().map_err(|_| err())?;
    if n == 0 || i == 0 || i > n {
        return Err(err());
    }
    Ok((i, n))
}
