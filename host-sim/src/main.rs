//! `shm-sim`: the host simulator of shm-pomdp.
//!
//! Runs the paper's studies on the flight core, reproduces its tables, fits the observation
//! models offline and benchmarks the planners. Every study runs its trials in parallel with
//! results that do not depend on the number of threads.

use clap::{CommandFactory, Parser, Subcommand};

mod classic;
mod cli;
mod cuprite;
mod episode;
mod figure;
mod frontier;
mod paired;
mod rocksample_study;
mod stats;

#[derive(Parser, Debug)]
#[command(name = "shm-sim", version, about = "SHM-POMDP host simulator")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Standard RockSample (Smith & Simmons 2004): validates the search.
    RocksampleClassic(classic::ClassicArgs),
    /// Fit the Cuprite observation model (PCA + low-rank class Gaussians) and write its blob.
    Train(cuprite::train::TrainArgs),
    /// LDA on the Cuprite pixels: held-out 5 x 5 confusion matrix and accuracy.
    Lda(cuprite::lda::LdaArgs),
    /// The Cuprite exploration study (Table II): SHM against Random, Greedy, pSPIEL and oracles.
    Cuprite(cuprite::study::StudyArgs),
    /// The Cuprite study across sensor qualities (SNR divided by f): one model and Table II
    /// per level, and a summary.
    CupriteSweep(cuprite::sweep::SweepArgs),
    /// Cuprite with investigation hypotheses above the minerals: flat against hierarchical
    /// belief, the Y against the H objective, on worlds from the SHM and independent worlds.
    Hypotheses(cuprite::hypotheses::HypothesesArgs),
    /// Extended RockSample (Table I): SHM against continuous POMCPOW from 5D to 50D.
    Rocksample(rocksample_study::StudyArgs),
    /// Merge `rocksample --shard` files into the unsharded outputs (or `--status`: how far a
    /// sharded run is).
    RocksampleMerge(rocksample_study::MergeArgs),
    /// Extended RockSample, branching rule × descent rule: SHM, SHM-P, CONT-C, CONT.
    RocksampleAblation(rocksample_study::AblationArgs),
    /// Return (± 95 % CI) against CPU time per planning step over a sweep of budgets, for
    /// the standard and extended RockSamples, SHM and POMCPOW: JSON, CSV and an SVG.
    Frontier(frontier::FrontierArgs),
    /// Merge `frontier --shard` files into the unsharded outputs (or `--status`: how far a
    /// sharded sweep is).
    FrontierMerge(frontier::FrontierMergeArgs),
    /// Draw the extended RockSample SVG (time/step and reward against dimension) from raw files.
    RocksamplePlot(rocksample_study::PlotArgs),
    /// Paired differences of `rocksample-classic --json` runs of one seed against a baseline:
    /// the same worlds episode by episode, so budgets and settings compare on the pairs.
    Paired(paired::PairedArgs),
}

fn main() {
    let cli = Cli::parse();
    let command = cli.command.unwrap_or_else(main_job);
    // Every argument and output path is checked before any work: a refusal names the flag,
    // the value and the rule, exits with clap's usage code 2 and writes nothing.
    if let Err(e) = check(&command) {
        let mut cmd = Cli::command();
        let name = command.name();
        let sub = cmd.find_subcommand_mut(name).cloned();
        let mut sub = sub.unwrap_or(cmd).bin_name(format!("shm-sim {name}"));
        sub.error(clap::error::ErrorKind::ValueValidation, e).exit();
    }
    let result = match command {
        Command::RocksampleClassic(a) => classic::run(&a).map(|_| ()),
        Command::Train(a) => cuprite::train::run(&a, &cuprite::command_line()).map(|_| ()),
        Command::Lda(a) => cuprite::lda::run(&a, &cuprite::command_line()).map(|_| ()),
        Command::Cuprite(a) => {
            cuprite::study::run(&a).map(|s| cuprite::study::compare_with_committed(&s, &a))
        }
        Command::CupriteSweep(a) => cuprite::sweep::run(&a).map(|_| ()),
        Command::Hypotheses(a) => cuprite::hypotheses::run(&a).map(|_| ()),
        Command::Rocksample(a) => rocksample_study::run(&a),
        Command::RocksampleMerge(a) => rocksample_study::merge(&a),
        Command::RocksamplePlot(a) => rocksample_study::plot_cmd(&a),
        Command::RocksampleAblation(a) => rocksample_study::ablation(&a),
        Command::Frontier(a) => frontier::run(&a).map(|_| ()),
        Command::FrontierMerge(a) => frontier::merge(&a),
        Command::Paired(a) => paired::run(&a).map(|_| ()),
    };
    // A refusal found only once the work has started (a model the flags' pixels cannot fit)
    // names its flags first: it is bad input, exit 2 as at the check. Anything else (a file
    // that cannot be written, a raw file that does not merge) exits with 1.
    if let Err(e) = result {
        eprintln!("shm-sim: {e}");
        std::process::exit(if e.starts_with("--") { 2 } else { 1 });
    }
}

/// The main job, run when no subcommand is given: the full Cuprite study (Table II, 100
/// trials, a few seconds on two cores) on the shipped model, into `results/cuprite/latest/`
/// so that the committed table is not overwritten.
fn main_job() -> Command {
    match Cli::parse_from(["shm-sim", "cuprite", "--results", MAIN_JOB_RESULTS]).command {
        Some(c) => c,
        None => unreachable_command(),
    }
}

/// Where the main job writes (ignored by git).
const MAIN_JOB_RESULTS: &str = "results/cuprite/latest";

fn unreachable_command() -> ! {
    eprintln!("shm-sim: internal: the main job's arguments did not parse");
    std::process::exit(1)
}

impl Command {
    /// The subcommand's name on the command line.
    fn name(&self) -> &'static str {
        match self {
            Command::RocksampleClassic(_) => "rocksample-classic",
            Command::Train(_) => "train",
            Command::Lda(_) => "lda",
            Command::Cuprite(_) => "cuprite",
            Command::CupriteSweep(_) => "cuprite-sweep",
            Command::Hypotheses(_) => "hypotheses",
            Command::Rocksample(_) => "rocksample",
            Command::RocksampleMerge(_) => "rocksample-merge",
            Command::RocksamplePlot(_) => "rocksample-plot",
            Command::RocksampleAblation(_) => "rocksample-ablation",
            Command::Frontier(_) => "frontier",
            Command::FrontierMerge(_) => "frontier-merge",
            Command::Paired(_) => "paired",
        }
    }
}

fn check(c: &Command) -> Result<(), String> {
    match c {
        Command::RocksampleClassic(a) => a.check(),
        Command::Train(a) => a.check(),
        Command::Lda(a) => a.check(),
        Command::Cuprite(a) => a.check(),
        Command::CupriteSweep(a) => a.check(),
        Command::Hypotheses(a) => a.check(),
        Command::Rocksample(a) => a.check(),
        Command::RocksampleMerge(a) => a.check(),
        Command::RocksamplePlot(a) => a.check(),
        Command::RocksampleAblation(a) => a.check(),
        Command::Frontier(a) => a.check(),
        Command::FrontierMerge(a) => a.check(),
        Command::Paired(a) => a.check(),
    }
}
