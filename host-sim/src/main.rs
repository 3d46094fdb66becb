//! `shm-sim`: the host simulator of shm-pomdp.
//!
//! Runs the paper's studies on the flight core, reproduces its tables, fits the observation
//! models offline and benchmarks the planners. Every study runs its trials in parallel with
//! results that do not depend on the number of threads.

use clap::{Parser, Subcommand};

mod classic;
mod cuprite;
mod episode;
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
    /// Extended RockSample (Table I): SHM against continuous POMCPOW from 5D to 50D.
    Rocksample(rocksample_study::StudyArgs),
    /// Merge `rocksample --shard` raw files into the unsharded outputs.
    RocksampleMerge(rocksample_study::MergeArgs),
    /// Extended RockSample, branching rule × descent rule: SHM, SHM-P, CONT-C, CONT.
    RocksampleAblation(rocksample_study::AblationArgs),
    /// Draw the extended RockSample SVG (time/step and reward against dimension) from raw files.
    RocksamplePlot(rocksample_study::PlotArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::RocksampleClassic(a)) => classic::run(&a).map(|_| ()),
        Some(Command::Train(a)) => cuprite::train::run(&a, &cuprite::command_line()).map(|_| ()),
        Some(Command::Lda(a)) => cuprite::lda::run(&a, &cuprite::command_line()).map(|_| ()),
        Some(Command::Cuprite(a)) => cuprite::study::run(&a).map(|_| ()),
        Some(Command::CupriteSweep(a)) => cuprite::sweep::run(&a).map(|_| ()),
        Some(Command::Rocksample(a)) => rocksample_study::run(&a),
        Some(Command::RocksampleMerge(a)) => rocksample_study::merge(&a),
        Some(Command::RocksamplePlot(a)) => rocksample_study::plot_cmd(&a),
        Some(Command::RocksampleAblation(a)) => rocksample_study::ablation(&a),
        None => {
            // The main job: the quick Cuprite study on the shipped model.
            match Cli::parse_from(["shm-sim", "cuprite", "--quick"]).command {
                Some(Command::Cuprite(a)) => cuprite::study::run(&a).map(|_| ()),
                Some(Command::CupriteSweep(a)) => cuprite::sweep::run(&a).map(|_| ()),
                _ => Err("internal: default command did not parse".into()),
            }
        }
    };
    if let Err(e) = result {
        eprintln!("shm-sim: {e}");
        std::process::exit(1);
    }
}
