//! `shm-sim paired`: paired differences of the returns of `rocksample-classic` runs.
//!
//! Trial i of a `rocksample-classic` run draws its rock qualities from the run seed and i
//! alone, so two runs of one seed, one instance and one number of episodes play the same
//! worlds episode by episode, whatever their settings or budgets. The difference of two such
//! runs is then best measured on the pairs: its 95 % CI is that of the per-episode
//! differences, which the episodes' own spread (a RockSample world with many good rocks is
//! worth more to every planner) does not widen. Each input is a `--json` file of
//! `rocksample-classic`, or `FILE@SIMS` for its summary at SIMS simulations; every other
//! input is compared with `--base`, and the p-values are adjusted for the number of
//! comparisons (Holm).

use crate::classic::ClassicSettings;
use crate::stats::{holm, mean_ci, p_text, paired_t_p, MeanCi};
use std::path::PathBuf;

/// Arguments of `paired`.
#[derive(Clone, Debug, clap::Args)]
pub struct PairedArgs {
    /// The baseline: a `rocksample-classic --json` file, or `FILE@SIMS` for its summary at
    /// SIMS simulations (needed when the file has several).
    #[arg(long)]
    pub base: String,
    /// The runs compared with the baseline, each `FILE` or `FILE@SIMS` as for `--base`: same
    /// instance, seed and number of episodes.
    #[arg(required = true)]
    pub runs: Vec<String>,
    /// Also write the comparisons as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// The fields of a `rocksample-classic` summary a comparison reads.
#[derive(Clone, Debug, serde::Deserialize)]
struct Summary {
    instance: String,
    planner: String,
    sims: u32,
    trials: usize,
    median_cpu_ms: f64,
    seed: u64,
    settings: ClassicSettings,
    returns: Vec<f64>,
}

/// One input, resolved to one summary.
#[derive(Clone, Debug)]
struct Run {
    name: String,
    summary: Summary,
}

/// One run against the baseline.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    /// The input as given.
    pub run: String,
    /// Its planner, budget and the settings in which it differs from the baseline.
    pub label: String,
    /// Simulations per step.
    pub sims: u32,
    /// Its median thread-CPU time per planning step, ms.
    pub median_cpu_ms: f64,
    /// Its discounted return.
    pub discounted_return: MeanCi,
    /// The run's return minus the baseline's, episode by episode.
    pub paired_difference: MeanCi,
    /// Two-sided paired t-test.
    pub p: f64,
    /// Holm's adjustment over the comparisons of this call.
    pub p_holm: f64,
}

/// What `paired` writes with `--json`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PairedReport {
    /// The baseline as given.
    pub base: String,
    /// Instance.
    pub instance: String,
    /// Run seed.
    pub seed: u64,
    /// Episodes.
    pub trials: usize,
    /// The baseline's simulations per step.
    pub base_sims: u32,
    /// The baseline's settings.
    pub base_settings: ClassicSettings,
    /// The baseline's median thread-CPU time per planning step, ms.
    pub base_median_cpu_ms: f64,
    /// The baseline's discounted return.
    pub base_return: MeanCi,
    /// Each run against it.
    pub comparisons: Vec<Comparison>,
}

/// `FILE` or `FILE@SIMS`, read and resolved to one summary.
fn load(spec: &str, flag: &str) -> Result<Run, String> {
    let (path, sims) = match spec.rsplit_once('@') {
        Some((p, n)) if !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()) => {
            let n: u32 = n
                .parse()
                .map_err(|_| format!("{flag} '{spec}': {n} simulations do not fit 32 bits"))?;
            (p, Some(n))
        }
        _ => (spec, None),
    };
    let text = crate::cli::input::read_text(path.as_ref(), crate::cli::input::RAW_CAP)
        .map_err(|e| format!("{flag} {e}"))?;
    let all: Vec<Summary> = serde_json::from_str(&text).map_err(|e| {
        format!("{flag} {path}: not a rocksample-classic --json file (with its settings): {e}")
    })?;
    let mut hits: Vec<Summary> = all
        .into_iter()
        .filter(|s| sims.is_none_or(|n| s.sims == n))
        .collect();
    let summary = match (hits.len(), sims) {
        (1, _) => hits.remove(0),
        (0, Some(n)) => {
            return Err(format!(
                "{flag} '{spec}': {path} has no summary at {n} simulations"
            ))
        }
        (0, None) => return Err(format!("{flag} {path}: holds no summary")),
        (k, None) => {
            let list: Vec<String> = hits.iter().map(|s| s.sims.to_string()).collect();
            return Err(format!(
                "{flag} {path}: holds {k} summaries ({} simulations); pick one as {path}@SIMS",
                list.join(", ")
            ));
        }
        (k, Some(n)) => {
            return Err(format!(
                "{flag} '{spec}': {path} has {k} summaries at {n} simulations"
            ))
        }
    };
    if summary.returns.len() != summary.trials {
        return Err(format!(
            "{flag} '{spec}': {} returns for {} episodes",
            summary.returns.len(),
            summary.trials
        ));
    }
    if let Some(bad) = summary.returns.iter().find(|r| !r.is_finite()) {
        return Err(format!("{flag} '{spec}': a return is not finite ({bad})"));
    }
    Ok(Run {
        name: spec.to_string(),
        summary,
    })
}

/// Every input read and checked against the baseline: the same instance, seed and number of
/// episodes (so that the pairs are the same worlds).
fn load_all(args: &PairedArgs) -> Result<(Run, Vec<Run>), String> {
    let base = load(&args.base, "--base")?;
    let b = &base.summary;
    if b.trials < 2 {
        return Err(format!(
            "--base '{}': {} episode(s); a paired CI needs at least two",
            base.name, b.trials
        ));
    }
    let mut runs = Vec::with_capacity(args.runs.len());
    for spec in &args.runs {
        let r = load(spec, "run")?;
        let s = &r.summary;
        let clash = if s.instance != b.instance {
            Some(format!(
                "instance {} (the baseline's: {})",
                s.instance, b.instance
            ))
        } else if s.seed != b.seed {
            Some(format!("seed {} (the baseline's: {})", s.seed, b.seed))
        } else if s.trials != b.trials {
            Some(format!(
                "{} episodes (the baseline's: {})",
                s.trials, b.trials
            ))
        } else {
            None
        };
        if let Some(c) = clash {
            return Err(format!(
                "run '{spec}': {c}; only runs of the same instance, seed and episodes are paired"
            ));
        }
        runs.push(r);
    }
    Ok((base, runs))
}

impl PairedArgs {
    /// Every input read and checked, and the `--json` path, before any output.
    pub fn check(&self) -> Result<(), String> {
        if let Some(p) = &self.json {
            crate::cli::prepare_file(p, "--json", false, "json")?;
        }
        load_all(self).map(|_| ())
    }
}

/// The comparisons of `runs` with `base`.
fn compare(base: &Run, runs: &[Run]) -> Vec<Comparison> {
    let b = &base.summary;
    let ps: Vec<f64> = runs
        .iter()
        .map(|r| paired_t_p(&r.summary.returns, &b.returns))
        .collect();
    let adjusted = holm(&ps);
    runs.iter()
        .zip(ps.iter().zip(&adjusted))
        .map(|(r, (&p, &p_holm))| {
            let s = &r.summary;
            let diffs: Vec<f64> = s
                .returns
                .iter()
                .zip(&b.returns)
                .map(|(x, y)| x - y)
                .collect();
            let mut label = vec![format!("{} {}", s.planner, s.sims)];
            label.extend(s.settings.differences(&b.settings));
            Comparison {
                run: r.name.clone(),
                label: label.join(" "),
                sims: s.sims,
                median_cpu_ms: s.median_cpu_ms,
                discounted_return: mean_ci(&s.returns),
                paired_difference: mean_ci(&diffs),
                p,
                p_holm,
            }
        })
        .collect()
}

/// Runs `paired`: prints the table and, with `--json`, writes it.
pub fn run(args: &PairedArgs) -> Result<PairedReport, String> {
    let (base, runs) = load_all(args)?;
    let b = &base.summary;
    let report = PairedReport {
        base: base.name.clone(),
        instance: b.instance.clone(),
        seed: b.seed,
        trials: b.trials,
        base_sims: b.sims,
        base_settings: b.settings.clone(),
        base_median_cpu_ms: b.median_cpu_ms,
        base_return: mean_ci(&b.returns),
        comparisons: compare(&base, &runs),
    };
    println!(
        "{}, seed {}, {} paired episodes; baseline {} ({} {}): {} at {:.2} CPU ms per step",
        report.instance,
        report.seed,
        report.trials,
        report.base,
        b.planner,
        b.sims,
        report.base_return,
        b.median_cpu_ms
    );
    println!(
        "{:<44} {:>10} {:>16} {:>22} {:>10} {:>10}",
        "run (its differences from the baseline)",
        "cpu ms",
        "disc. return",
        "paired diff (95 % CI)",
        "p",
        "p (Holm)"
    );
    for c in &report.comparisons {
        println!(
            "{:<44} {:>10.2} {:>16} {:>22} {:>10} {:>10}",
            c.label,
            c.median_cpu_ms,
            c.discounted_return.to_string(),
            format!(
                "{:+.3} ± {:.3}",
                c.paired_difference.mean, c.paired_difference.ci95
            ),
            p_text(c.p),
            p_text(c.p_holm)
        );
    }
    if let Some(path) = &args.json {
        let mut files = crate::cli::Outputs::new();
        files.add_json(path, &report)?;
        files.commit()?;
        println!("wrote {}", path.display());
    }
    Ok(report)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn settings() -> ClassicSettings {
        ClassicSettings {
            depth: 60,
            particles: 1000,
            ucb_c: 10.0,
            rollout_random: 50,
            rollout_confidence: 0,
            rollout_leaf: None,
            tree_prior: "0,0,16,x".into(),
            max_steps: 200,
        }
    }

    fn run_of(sims: u32, returns: Vec<f64>, s: ClassicSettings) -> Run {
        Run {
            name: format!("x@{sims}"),
            summary: Summary {
                instance: "RS(7,8)".into(),
                planner: "SHM".into(),
                sims,
                trials: returns.len(),
                median_cpu_ms: 1.0,
                seed: 1,
                settings: s,
                returns,
            },
        }
    }

    #[test]
    fn the_difference_is_taken_pair_by_pair() {
        // Worlds of very different worth, and a run one better on every one of them: the
        // paired CI is 0 wide, where the unpaired one would span the worlds' spread.
        let base = run_of(8000, vec![5.0, 25.0, 12.0, 40.0], settings());
        let better = run_of(32000, vec![6.0, 26.0, 13.0, 41.0], settings());
        let c = compare(&base, &[better]);
        assert!((c[0].paired_difference.mean - 1.0).abs() < 1e-12);
        assert!(c[0].paired_difference.ci95 < 1e-9);
        assert!(c[0].p < 1e-9);
        assert_eq!(c[0].label, "SHM 32000");
    }

    #[test]
    fn a_label_names_the_settings_that_differ() {
        let base = run_of(8000, vec![1.0, 2.0, 3.0], settings());
        let mut s = settings();
        s.ucb_c = 30.0;
        s.particles = 4096;
        let c = compare(&base, &[run_of(8000, vec![1.0, 2.5, 3.0], s)]);
        assert_eq!(c[0].label, "SHM 8000 --particles 4096 --ucb-c 30");
    }

    #[test]
    fn holm_adjusts_over_the_runs_of_one_call() {
        let base = run_of(8000, vec![1.0, 2.0, 3.0, 4.0, 5.0], settings());
        let a = run_of(16000, vec![1.1, 2.3, 3.0, 4.4, 5.2], settings());
        let b = run_of(32000, vec![1.0, 2.1, 2.9, 4.0, 5.1], settings());
        let c = compare(&base, &[a, b]);
        assert!(c.iter().all(|x| x.p_holm >= x.p));
        let min = c.iter().map(|x| x.p).fold(1.0, f64::min);
        let lowest = c.iter().find(|x| x.p == min).unwrap();
        assert!((lowest.p_holm - (2.0 * min).min(1.0)).abs() < 1e-12);
    }
}
