//! `shm-sim cuprite-sweep`: the Cuprite study across sensor qualities (docs/cuprite.md,
//! "Sensitivity: sensor quality sweep").
//!
//! For every SNR divisor f the sensor's SNR becomes (150 / f, 50 / f) (VNIR, SWIR); a model is
//! trained with `train`'s own defaults and rules on that pixel model, and the full study runs on
//! it with `cuprite`'s defaults. Each level's outputs (model blob, training report, Table II,
//! path figure) go to `<results>/f<f>/`; the summary across levels goes to
//! `<results>/sweep.{md,csv,json,svg}`.
//!
//! Two rules were fixed before the first run and are implemented here, not judged by hand:
//! * **extension**: while the largest level's pSPIEL IG is above the paper's 0.305 nats, f
//!   doubles, up to [`MAX_DIVISOR`] ([`next_divisor`]);
//! * **paper-matched level**: the level whose pSPIEL IG is nearest 0.305 nats
//!   ([`paper_matched`]). It is chosen on a baseline's absolute value, never on SHM's result.

mod figure;
mod report;

pub use report::{csv, markdown, Level, PlannerIg, SweepReport};

use super::data::PixelModel;
use super::study::{self, StudyArgs};
use super::train::{self, TrainArgs};
use crate::cli::values::{count_u32, count_usize, positive, threads, usize_in};
use clap::Parser;
use std::path::{Path, PathBuf};

/// The paper's uniform-prior pSPIEL IG (Table II), nats: the calibration target.
pub const PAPER_PSPIEL_IG: f64 = 0.305;
/// The largest SNR divisor the extension rule may reach.
pub const MAX_DIVISOR: f64 = 1024.0;

/// Arguments of `cuprite-sweep`.
#[derive(Clone, Debug, clap::Args)]
pub struct SweepArgs {
    /// SNR divisors f (comma-separated): the sensor's SNR is 150/f (VNIR) and 50/f (SWIR). Each value at most once (a repeat is refused).
    #[arg(long, value_delimiter = ',', default_values_t = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0], value_parser = positive, allow_negative_numbers = true)]
    pub snr_divisors: Vec<f64>,
    /// Do not extend the sweep (by doubling f up to 1024) while pSPIEL's IG is above 0.305.
    #[arg(long)]
    pub no_extend: bool,
    /// Trials per planner and level.
    #[arg(long, default_value_t = 100, value_parser = count_usize())]
    pub trials: usize,
    /// Run seed of the studies.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// SHM simulations per planning step.
    #[arg(long, default_value_t = 1000, value_parser = count_u32())]
    pub sims: u32,
    /// Monte Carlo draws per class and level for each model's confusion tables.
    #[arg(long, default_value_t = 20000, value_parser = usize_in(100, 10_000_000))]
    pub mc_samples: usize,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = threads())]
    pub threads: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "results/cuprite/latest/snr-sweep")]
    pub results: PathBuf,
    /// Only redraw `sweep.svg` from the `sweep.json` already in the output directory (no
    /// training, no studies): the figure can change without re-running the sweep.
    /// (The run's flags cannot be given with it: they would be ignored.)
    #[arg(long, conflicts_with_all = ["snr_divisors", "no_extend", "trials", "seed", "sims", "mc_samples", "threads"])]
    pub redraw: bool,
}

impl SweepArgs {
    /// The checks before any work: the output directory (the divisors are checked by their
    /// parser), and for `--redraw` the `sweep.json` to draw from.
    pub fn check(&self) -> Result<(), String> {
        crate::cli::values::distinct("--snr-divisors", &self.snr_divisors)?;
        // At most one level per divisor up to MAX_DIVISOR (1, 2, 4, … 1024), each a Table II.
        let levels = MAX_DIVISOR.log2() as u64 + 1 + self.snr_divisors.len() as u64;
        let planners = crate::cuprite::study::PLANNERS.len() as u64;
        crate::cli::ceiling::check_memory(
            "--trials",
            self.trials as u64,
            levels * planners,
            crate::cli::ceiling::RECORD_BYTES,
            "records per trial (a planner at each level)",
        )?;
        let steps = u128::from(shm_scenarios::cuprite::BUDGET) + 1;
        crate::cli::ceiling::check_work(
            u128::from(levels) * self.trials as u128 * u128::from(self.sims) * steps,
            &format!(
                "up to {levels} levels × --trials {} × --sims {} × {steps} steps",
                self.trials, self.sims
            ),
        )?;
        if self.redraw && !self.results.join("sweep.json").is_file() {
            return Err(format!(
                "--redraw: no {} to redraw from",
                self.results.join("sweep.json").display()
            ));
        }
        crate::cli::prepare_dir(&self.results, "--results", false).map(|_| ())
    }
}

/// The extension rule: the next divisor to run after `last` whose pSPIEL IG was `pspiel_ig`,
/// or `None` when the sweep is done.
pub fn next_divisor(last: f64, pspiel_ig: f64) -> Option<f64> {
    let next = last * 2.0;
    (pspiel_ig > PAPER_PSPIEL_IG && next <= MAX_DIVISOR).then_some(next)
}

/// The paper-matched rule: the index of the pSPIEL IG nearest [`PAPER_PSPIEL_IG`] (the first
/// one on a tie; `None` for no levels).
pub fn paper_matched(pspiel_igs: &[f64]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &ig) in pspiel_igs.iter().enumerate() {
        let d = (ig - PAPER_PSPIEL_IG).abs();
        if best.is_none_or(|(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

/// Parses `cmd` (arguments after the subcommand name) as `T`, so that every value not given
/// keeps the command line's own default.
fn parse_args<T: clap::Args>(name: &str, cmd: &[String]) -> Result<T, String> {
    #[derive(Parser)]
    struct Wrap<A: clap::Args> {
        #[command(flatten)]
        a: A,
    }
    Wrap::<T>::try_parse_from(std::iter::once(name.to_string()).chain(cmd.iter().cloned()))
        .map(|w| w.a)
        .map_err(|e| e.to_string())
}

/// `p` as recorded in the reports: relative to the workspace when it lies inside it, so that
/// the commands read the same on every machine.
fn shown(p: &Path) -> String {
    let ws = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    p.strip_prefix(&ws).unwrap_or(p).display().to_string()
}

/// The arguments as recorded, with paths shown by [`shown`].
fn shown_cmd(args: &[String]) -> String {
    args.iter()
        .map(|a| {
            if a.starts_with('/') {
                shown(Path::new(a))
            } else {
                a.clone()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn level_dir(root: &Path, f: f64) -> PathBuf {
    root.join(format!("f{f}"))
}

/// `--flag value` pairs as an argument vector.
fn argv(pairs: &[(&str, String)]) -> Vec<String> {
    pairs
        .iter()
        .flat_map(|(k, v)| [format!("--{k}"), v.clone()])
        .collect()
}

/// Trains and studies one level.
fn run_level(args: &SweepArgs, root: &Path, f: f64) -> Result<Level, String> {
    let dir = level_dir(root, f);
    let blob = dir.join("model.bin");
    let (vnir, swir) = (
        PixelModel::DEFAULT.snr_vnir / f,
        PixelModel::DEFAULT.snr_swir / f,
    );
    let train_cmd = argv(&[
        ("snr-vnir", vnir.to_string()),
        ("snr-swir", swir.to_string()),
        ("mc-samples", args.mc_samples.to_string()),
        ("out", blob.display().to_string()),
        ("results", dir.display().to_string()),
    ]);
    let ta: TrainArgs = parse_args("train", &train_cmd)?;
    println!("== f = {f}: SNR {vnir} / {swir}");
    let tr = train::run(&ta, &format!("shm-sim train {}", shown_cmd(&train_cmd)))?;
    let mut study_cmd = argv(&[
        ("trials", args.trials.to_string()),
        ("seed", args.seed.to_string()),
        ("sims", args.sims.to_string()),
        ("model", blob.display().to_string()),
        ("results", dir.display().to_string()),
    ]);
    if let Some(t) = args.threads {
        study_cmd.extend(argv(&[("threads", t.to_string())]));
    }
    let sa: StudyArgs = parse_args("cuprite", &study_cmd)?;
    let sum = study::run_with_command(&sa, &format!("shm-sim cuprite {}", shown_cmd(&study_cmd)))?;
    let at_rock = tr.confusion.first().ok_or("model without levels")?;
    let n = at_rock.len().max(1);
    Ok(Level {
        divisor: f,
        snr_vnir: vnir,
        snr_swir: swir,
        dims: tr.dims,
        heldout_accuracy: tr.heldout_accuracy,
        chlorite_correct_at_rock: f64::from(at_rock[0][0]),
        mean_correct_at_rock: (0..n).map(|y| f64::from(at_rock[y][y])).sum::<f64>() / n as f64,
        planners: sum
            .rows
            .iter()
            .map(|r| PlannerIg {
                planner: r.planner.clone(),
                ig: r.ig,
            })
            .collect(),
        best_baseline: sum.best_baseline.clone(),
        ratio_to_best_baseline: sum.ratio_to_best_baseline,
        ratio_to_best_oracle: sum.ratio_to_best_oracle,
        p_shm_vs_best_baseline: sum.p_vs_best_baseline,
        shm_median_step_ms: sum.shm_median_step_ms,
    })
}

/// Runs the sweep.
pub fn run(args: &SweepArgs) -> Result<SweepReport, String> {
    let root = args.results.clone();
    if args.redraw {
        return redraw(&root);
    }
    let mut divisors: Vec<f64> = args.snr_divisors.clone();
    divisors.sort_by(f64::total_cmp);
    divisors.dedup();
    if divisors.iter().any(|f| !(f.is_finite() && *f > 0.0)) {
        return Err("every SNR divisor must be positive and finite".into());
    }
    let mut levels = Vec::new();
    let mut k = 0;
    while k < divisors.len() {
        let lv = run_level(args, &root, divisors[k])?;
        let ig = lv.ig("pSPIEL");
        levels.push(lv);
        if k + 1 == divisors.len() && !args.no_extend {
            if let Some(next) = next_divisor(divisors[k], ig) {
                divisors.push(next);
            }
        }
        k += 1;
    }
    let pspiel: Vec<f64> = levels.iter().map(|l| l.ig("pSPIEL")).collect();
    let report = SweepReport {
        command: super::command_line(),
        trials: args.trials,
        seed: args.seed,
        sims: args.sims,
        paper_matched: paper_matched(&pspiel),
        levels,
        paper_pspiel_ig: PAPER_PSPIEL_IG,
    };
    let md = markdown(&report);
    print!("{md}");
    let mut files = crate::cli::Outputs::new();
    files.add(root.join("sweep.md"), md.as_str());
    files.add(root.join("sweep.csv"), csv(&report));
    files.add_json(root.join("sweep.json"), &report)?;
    files.add(root.join("sweep.svg"), figure::svg(&report));
    files.commit()?;
    println!("wrote {}/sweep.{{md,csv,json,svg}}", root.display());
    Ok(report)
}

/// `--redraw`: reads `<root>/sweep.json` and writes `<root>/sweep.svg` from it.
fn redraw(root: &Path) -> Result<SweepReport, String> {
    let path = root.join("sweep.json");
    let text = crate::cli::input::read_text(&path, crate::cli::input::RAW_CAP)?;
    let report: SweepReport =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let out = root.join("sweep.svg");
    let mut files = crate::cli::Outputs::new();
    files.add(&out, figure::svg(&report));
    files.commit()?;
    println!("wrote {}", out.display());
    Ok(report)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn extension_doubles_only_while_pspiel_is_above_the_paper_and_within_the_cap() {
        assert_eq!(next_divisor(64.0, 1.2), Some(128.0));
        assert_eq!(next_divisor(64.0, 0.305), None);
        assert_eq!(next_divisor(64.0, 0.2), None);
        assert_eq!(next_divisor(512.0, 3.0), Some(1024.0));
        assert_eq!(next_divisor(1024.0, 3.0), None);
    }

    #[test]
    fn paper_matched_is_the_nearest_pspiel_value() {
        assert_eq!(paper_matched(&[]), None);
        assert_eq!(paper_matched(&[3.3, 1.0, 0.4, 0.1]), Some(2));
        assert_eq!(paper_matched(&[3.3, 0.205, 0.405]), Some(1));
        assert_eq!(paper_matched(&[0.0]), Some(0));
    }

    #[test]
    fn defaults_are_the_subcommands_own() {
        let t: TrainArgs = parse_args("train", &[]).unwrap();
        assert_eq!(t.pixels.snr_vnir, PixelModel::DEFAULT.snr_vnir);
        assert_eq!(t.mc_samples, 20000);
        let s: StudyArgs = parse_args("cuprite", &["--trials".into(), "3".into()]).unwrap();
        assert_eq!((s.trials, s.sims), (3, 1000));
        assert!(parse_args::<StudyArgs>("cuprite", &["--bogus".into()]).is_err());
    }
}
