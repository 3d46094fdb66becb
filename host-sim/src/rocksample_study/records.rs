//! The records a run writes: its settings, one record per episode, the run metadata and the raw file.

use super::*;

/// Everything that determines the episodes (shards must agree on it).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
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

    pub(crate) fn episode(&self, planner: PlannerKind) -> EpisodeConfig {
        EpisodeConfig {
            planner,
            search: self.search(),
            budget: Budget::new(self.sims, self.depth),
            particles: self.particles,
            max_steps: self.max_steps,
            reuse: false,
        }
    }
}

/// One episode.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// from the thread CPU clock (`CLOCK_THREAD_CPUTIME_ID`; the committed Table I files were
    /// taken from `/proc/thread-self/schedstat`, the same kernel counter read at scheduler-tick
    /// resolution, which is exact enough for an episode's sum): unlike wall-clock time it does
    /// not grow when other processes share the cores. Absent where the kernel does not
    /// provide it.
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

    pub(crate) fn key(&self) -> (usize, usize, u64, String) {
        (
            map_order(&self.map),
            self.dim,
            self.trial,
            self.planner.clone(),
        )
    }
}

pub(crate) fn map_order(name: &str) -> usize {
    MapId::ALL
        .iter()
        .position(|m| m.name() == name)
        .unwrap_or(usize::MAX)
}

/// The machine and the command a raw file came from.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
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
#[serde(deny_unknown_fields)]
pub struct RawFile {
    /// The settings every episode used.
    pub settings: Settings,
    /// Provenance (one entry per merged input).
    pub runs: Vec<RunMeta>,
    /// The episodes, sorted by (map, dim, trial, planner).
    pub records: Vec<Record>,
}
