//! The Table I summary of the records: per-configuration rows, the console table, Markdown and CSV.

use super::*;

/// The (CONT, SHM) episodes of one configuration, by trial.
type Pairs<'a> = BTreeMap<u64, [Option<&'a Record>; 2]>;

/// Per-planner aggregates of one configuration.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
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
#[serde(deny_unknown_fields)]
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

pub(crate) fn summarise_planner(recs: &[&Record]) -> PlannerSummary {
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
            crate::stats::p_text(r.p_value),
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
            crate::stats::p_text(r.p_value),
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
