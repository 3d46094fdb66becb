//! # fault-campaign: radiation-style single-bit upsets of the firmware's RAM under QEMU
//!
//! Builds a configuration's Cortex-M4F firmware with the `fault-campaign` feature, runs it once
//! undisturbed (the golden run), then runs it once per injection with one bit of RAM flipped at
//! an exact instruction count, and classifies each run against the golden one (see
//! [`classify::Outcome`]). Every injection is reproducible from its (address, bit, ticks): the
//! firmware arms a timer for `ticks` ticks of 40 instructions under `-icount shift=0`, and the
//! timer's interrupt flips the bit (`boards/src/campaign.rs`).
//!
//! Targets are drawn in equal numbers from seven regions: the belief, the search tree, the
//! generator, the rest of the agent (configuration, budget, seals, step count), the scenario's
//! tables, the recovery checkpoint buffer and the used part of the stack; the address, the bit
//! and the time are uniform within them. See `docs/fault-injection.md`.

mod board;
mod check;
mod classify;
mod run;
mod trace;

use std::process::ExitCode;

use clap::Parser;

/// Flips single bits of a firmware's RAM while its mission runs under QEMU, and classifies
/// what each upset did against the undisturbed run.
#[derive(Parser, Debug)]
#[command(name = "fault-campaign")]
struct Args {
    /// Firmware configuration (a `fw-example` configuration name).
    #[arg(long, default_value = "ext78", value_parser = clap::builder::PossibleValuesParser::new(fw_configs()))]
    config: String,
    /// The board: the Cortex-M4F (QEMU `mps2-an386`) or RV32IMAC (QEMU `virt`).
    #[arg(long, value_enum, default_value = "m4f")]
    board: board::Board,
    /// Number of injections (1 to 1 000 000).
    #[arg(long, default_value_t = 2000, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    injections: u32,
    /// Seed of the draw of targets and times.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// QEMU runs at a time (1 to 64).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=64))]
    jobs: u32,
    /// Output folder, relative to the current directory (default
    /// `results/fault-campaign/<config>` on the M4F, `results/fault-campaign/rv32/<config>` on
    /// RV32).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Use the firmware already built under `target/fault-campaign` instead of building it.
    #[arg(long)]
    no_build: bool,
    /// Skip measuring what the integrity checks cost (a second build without them).
    #[arg(long)]
    skip_cost: bool,
    /// Instead of a new campaign, re-run part of the committed one in this folder (its
    /// `summary.json` names the configuration, seed and size) and exit non-zero unless the golden
    /// run and every re-run row of `injections.csv` are the committed ones, `ticks` included.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "board", "injections", "seed", "out", "skip_cost", "require_goals"])]
    check: Option<std::path::PathBuf>,
    /// With `--check`: the rows to re-run, `N` (rows 0 to N−1) or `START..END`.
    #[arg(long, default_value = "40", requires = "check", value_parser = check::parse_rows)]
    rows: std::ops::Range<usize>,
    /// Exit non-zero if any injection ended in an illegal action, a hang, an over-budget step, a
    /// crash or a decision from an unsound belief.
    #[arg(long)]
    require_goals: bool,
}

/// The configurations a campaign can run (the two and every other firmware one).
fn fw_configs() -> Vec<&'static str> {
    vec![
        "ext78",
        "cuprite",
        "ext1515",
        "ext78fx",
        "ext1515fx",
        "rs78",
        "vent",
    ]
}

fn main() -> ExitCode {
    let args = Args::parse();
    let done = match &args.check {
        Some(dir) => check::check(
            &check::CheckSettings {
                dir: dir.clone(),
                rows: args.rows.clone(),
                jobs: args.jobs,
                build: !args.no_build,
            },
            &fw_configs(),
        ),
        None => run::campaign(&args.into()),
    };
    match done {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("fault-campaign: {e}");
            ExitCode::from(2)
        }
    }
}

impl From<Args> for run::Settings {
    fn from(a: Args) -> Self {
        let out = a.out.unwrap_or_else(|| a.board.results(&a.config));
        Self {
            config: a.config,
            board: a.board,
            injections: a.injections,
            seed: a.seed,
            jobs: a.jobs,
            out,
            build: !a.no_build,
            cost: !a.skip_cost,
            require_goals: a.require_goals,
        }
    }
}
