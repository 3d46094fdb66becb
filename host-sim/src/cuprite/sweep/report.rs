//! The sweep's report: its records and their Markdown and CSV forms.

use crate::stats::MeanCi;
use std::fmt::Write as _;

/// One planner's IG at one level.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerIg {
    /// Planner name.
    pub planner: String,
    /// Realised IG, mean ± 95 % CI.
    pub ig: MeanCi,
}

/// One sensor level of the sweep.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Level {
    /// SNR divisor f.
    pub divisor: f64,
    /// SNR at and below 1.0 µm.
    pub snr_vnir: f64,
    /// SNR at 2.45 µm.
    pub snr_swir: f64,
    /// PCA dimension chosen by `train`'s rule.
    pub dims: usize,
    /// Held-out accuracy of the ML classifier, no distance noise.
    pub heldout_accuracy: f64,
    /// P(label = chlorite | chlorite) at the rock (level 0), from the model's tables.
    pub chlorite_correct_at_rock: f64,
    /// Mean over classes of P(label = y | y) at the rock.
    pub mean_correct_at_rock: f64,
    /// Every planner's IG, in table order.
    pub planners: Vec<PlannerIg>,
    /// The best non-oracle baseline.
    pub best_baseline: String,
    /// SHM IG / best non-oracle baseline IG.
    pub ratio_to_best_baseline: f64,
    /// SHM IG / best oracle IG.
    pub ratio_to_best_oracle: f64,
    /// Two-sided paired t-test p-value of SHM against the best baseline (same trials).
    pub p_shm_vs_best_baseline: f64,
    /// Median SHM planning step, ms.
    pub shm_median_step_ms: f64,
}

impl Level {
    /// The mean IG of `planner` (0 when absent).
    pub fn ig(&self, planner: &str) -> f64 {
        self.planners
            .iter()
            .find(|p| p.planner == planner)
            .map_or(0.0, |p| p.ig.mean)
    }
}

/// The sweep's summary.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepReport {
    /// Command line.
    pub command: String,
    /// Trials per planner and level.
    pub trials: usize,
    /// Seed of the studies.
    pub seed: u64,
    /// SHM simulations per step.
    pub sims: u32,
    /// The levels, in increasing f.
    pub levels: Vec<Level>,
    /// Index into `levels` of the paper-matched level.
    pub paper_matched: Option<usize>,
    /// The calibration target, nats.
    pub paper_pspiel_ig: f64,
}

/// The summary table in Markdown.
pub fn markdown(r: &SweepReport) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# Cuprite: sensor quality sweep\n");
    let _ = writeln!(m, "Command: `{}`  ", r.command);
    let _ = writeln!(
        m,
        "{} trials per planner and level, seed {}, SHM {} simulations per step. Each level's \
         model, Table II and path figure are in `f<f>/`.\n",
        r.trials, r.seed, r.sims
    );
    let names: Vec<&str> = r
        .levels
        .first()
        .map(|l| l.planners.iter().map(|p| p.planner.as_str()).collect())
        .unwrap_or_default();
    let _ = write!(
        m,
        "| f | SNR VNIR / SWIR | k | ML acc. | chl. correct at rock |"
    );
    for n in &names {
        let _ = write!(m, " {n} |");
    }
    let _ = writeln!(m, " SHM ÷ best baseline | p | SHM ÷ best oracle |");
    let _ = write!(m, "|---|---|---|---|---|");
    for _ in &names {
        let _ = write!(m, "---|");
    }
    let _ = writeln!(m, "---|---|---|");
    for (i, l) in r.levels.iter().enumerate() {
        let mark = if r.paper_matched == Some(i) {
            " †"
        } else {
            ""
        };
        let _ = write!(
            m,
            "| {}{mark} | {:.3} / {:.3} | {} | {:.1} % | {:.3} |",
            l.divisor,
            l.snr_vnir,
            l.snr_swir,
            l.dims,
            l.heldout_accuracy * 100.0,
            l.chlorite_correct_at_rock
        );
        for p in &l.planners {
            let _ = write!(m, " {:.3} ± {:.3} |", p.ig.mean, p.ig.ci95);
        }
        let _ = writeln!(
            m,
            " {:.2}× ({}) | {} | {:.0} % |",
            l.ratio_to_best_baseline,
            l.best_baseline,
            fmt_p(l.p_shm_vs_best_baseline),
            l.ratio_to_best_oracle * 100.0
        );
    }
    match r.paper_matched.and_then(|i| r.levels.get(i)) {
        Some(l) => {
            let _ = writeln!(
                m,
                "\n† paper-matched level (pSPIEL IG nearest the paper's {:.3} nats): f = {}, \
                 pSPIEL {:.3} nats; SHM ÷ best baseline {:.2}× (paper 2.5×), SHM ÷ best oracle \
                 {:.0} % (paper 80 %).",
                r.paper_pspiel_ig,
                l.divisor,
                l.ig("pSPIEL"),
                l.ratio_to_best_baseline,
                l.ratio_to_best_oracle * 100.0
            );
        }
        None => {
            let _ = writeln!(m, "\nNo levels ran.");
        }
    }
    m
}

fn fmt_p(p: f64) -> String {
    if p < 0.001 {
        "< 0.001".into()
    } else {
        format!("{p:.3}")
    }
}

/// The summary table as CSV, one row per level and planner.
pub fn csv(r: &SweepReport) -> String {
    let mut c = String::from(
        "divisor,snr_vnir,snr_swir,dims,heldout_accuracy,chlorite_correct_at_rock,planner,ig_mean,ig_ci95,ratio_to_best_baseline,ratio_to_best_oracle,paper_matched\n",
    );
    for (i, l) in r.levels.iter().enumerate() {
        for p in &l.planners {
            let _ = writeln!(
                c,
                "{},{:.4},{:.4},{},{:.4},{:.4},{},{:.4},{:.4},{:.4},{:.4},{}",
                l.divisor,
                l.snr_vnir,
                l.snr_swir,
                l.dims,
                l.heldout_accuracy,
                l.chlorite_correct_at_rock,
                p.planner,
                p.ig.mean,
                p.ig.ci95,
                l.ratio_to_best_baseline,
                l.ratio_to_best_oracle,
                r.paper_matched == Some(i)
            );
        }
    }
    c
}
