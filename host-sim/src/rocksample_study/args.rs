//! The command-line arguments of `rocksample`, `rocksample-merge` and `rocksample-plot`.

use super::*;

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

pub(crate) fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let err = || format!("--shard {s}: expected i/n with 1 <= i <= n");
    let (i, n) = s.split_once('/').ok_or_else(err)?;
    let i: u64 = i.trim().parse().map_err(|_| err())?;
    let n: u64 = n.trim().parse().map_err(|_| err())?;
    if n == 0 || i == 0 || i > n {
        return Err(err());
    }
    Ok((i, n))
}
