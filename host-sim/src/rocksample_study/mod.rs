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

use crate::cli::Outputs;
use crate::episode::{pool, run_episode, trial_seeds, EpisodeConfig, PlannerKind, Workspace};
use crate::stats::{mean_ci, paired_t_p, MeanCi};
use indicatif::{ProgressBar, ProgressStyle};
use shm_core::planner::{Budget, SearchConfig};
use shm_core::rng::rng_from_seed;
use shm_scenarios::ext_rocksample::{ExtRockSample, MapId, SensorParams};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

mod ablation;
mod args;
mod merge;
pub mod plot;
mod records;
mod report;
mod run;

pub use ablation::*;
pub use args::*;
pub use merge::*;
pub use records::*;
pub use report::*;
pub use run::*;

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
