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
mod shard;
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
    /// `results/fault-campaign/latest/<config>` on the M4F,
    /// `results/fault-campaign/latest/rv32/<config>` on RV32; the committed campaigns, which
    /// `cargo budget` reads, are replaced only when `--out` names them).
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
    /// Run shard i of n (1-based) of the campaign: the injections k of the same draw with
    /// k mod n = i − 1, into `--out` (required) as `shard-i-of-n.shard`. Without the flag, a
    /// Slurm array task (`SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`) picks the shard; the
    /// flag wins when both are given. A sharded campaign does not measure the checks' cost.
    #[arg(long, value_parser = shm_shard::spec::parse, conflicts_with_all = ["check", "merge"])]
    shard: Option<shm_shard::Shard>,
    /// Merge the shard files of one campaign (files, or folders of `*.shard`) into `--out`
    /// (required): the unsharded campaign's outputs, as a `--skip-cost` run writes them.
    #[arg(long, num_args = 1.., value_name = "SHARDS", conflicts_with_all = ["check", "config", "board", "injections", "seed", "skip_cost", "require_goals", "no_build"])]
    merge: Vec<std::path::PathBuf>,
    /// With `--merge`: instead of merging, say how far the sharded campaign in each folder is,
    /// shard by shard.
    #[arg(long, requires = "merge", conflicts_with = "out")]
    status: bool,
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

/// The shard of this process: `--shard`, else a Slurm array task, else none.
fn shard_of(args: &Args) -> Result<Option<shm_shard::Shard>, String> {
    let env = |k: &str| std::env::var(k).ok();
    if args.shard.is_some() && env("SLURM_ARRAY_TASK_ID").is_some() {
        eprintln!("fault-campaign: note: --shard given; the Slurm array task is ignored");
    }
    // The environment's shard applies to new campaigns only.
    if args.check.is_some() || !args.merge.is_empty() {
        return Ok(None);
    }
    Ok(shm_shard::resolve(args.shard, &env)?.map(|(s, _)| s))
}

fn main() -> ExitCode {
    let args = Args::parse();
    let shard = match shard_of(&args) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("fault-campaign: {e}");
            return ExitCode::from(2);
        }
    };
    if (shard.is_some() || (!args.merge.is_empty() && !args.status)) && args.out.is_none() {
        eprintln!(
            "fault-campaign: {} needs --out: a shard or a merge never writes into the committed results",
            if shard.is_some() { "a sharded campaign" } else { "--merge" }
        );
        return ExitCode::from(2);
    }
    if let Some(s) = shard {
        if u64::from(args.injections) < s.count {
            eprintln!(
                "fault-campaign: --shard {}: {} shards of {} injections would leave shards empty",
                s.label(),
                s.count,
                args.injections
            );
            return ExitCode::from(2);
        }
    }
    if !args.merge.is_empty() {
        let done = if args.status {
            args.merge
                .iter()
                .try_for_each(|d| shm_shard::status::report(d).map(|t| print!("{t}")))
        } else {
            shard::merge(&args.merge, args.out.clone().unwrap_or_default())
        };
        return match done {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("fault-campaign: {e}");
                ExitCode::from(2)
            }
        };
    }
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
        None => match shard {
            Some(sh) => shard::run(&args.into(), sh),
            None => run::campaign(&args.into()),
        },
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
        let out = a.out.unwrap_or_else(|| a.board.default_out(&a.config));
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
