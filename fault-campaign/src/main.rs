//! # fault-campaign: radiation-style single-bit upsets of the firmware's RAM under QEMU
//!
//! Builds a configuration's Cortex-M4F firmware with the `fault-campaign` feature, runs it once
//! undisturbed (the golden run), then runs it once per injection with one bit of RAM flipped at
//! an exact instruction count, and classifies each run against the golden one (see
//! [`classify::Outcome`]). Every injection is reproducible from its (address, bit, ticks): the
//! firmware arms a timer for `ticks` ticks of 40 instructions under `-icount shift=0`, and the
//! timer's interrupt flips the bit (`fw-example/src/fw/campaign.rs`).
//!
//! Targets are drawn in equal numbers from seven regions: the belief, the search tree, the
//! generator, the rest of the agent (configuration, budget, seals, step count), the scenario's
//! tables, the recovery checkpoint buffer and the used part of the stack; the address, the bit
//! and the time are uniform within them. See `docs/fault-injection.md`.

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
    /// `results/fault-campaign/<config>`).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// Use the firmware already built under `target/fault-campaign` instead of building it.
    #[arg(long)]
    no_build: bool,
    /// Skip measuring what the integrity checks cost (a second build without them).
    #[arg(long)]
    skip_cost: bool,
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
    match run::campaign(&args.into()) {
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
        let out = a
            .out
            .unwrap_or_else(|| std::path::PathBuf::from("results/fault-campaign").join(&a.config));
        Self {
            config: a.config,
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
