//! `shm-sim`: the host simulator of shm-pomdp.
//!
//! Runs the paper's studies on the flight core, reproduces its tables, fits the observation
//! models offline and benchmarks the planners. Every study runs its trials in parallel with
//! results that do not depend on the number of threads.

use clap::{Parser, Subcommand};

mod classic;
mod episode;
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
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::RocksampleClassic(a)) => classic::run(&a).map(|_| ()),
        None => {
            let a = classic::ClassicArgs {
                instance: classic::Instance::Rs7x8,
                trials: 50,
                sims: vec![1000],
                planner: episode::PlannerKind::Shm,
                seed: 1,
                depth: 60,
                particles: 1000,
                ucb_c: shm_core::planner::SearchConfig::DEFAULT.ucb_c,
                max_steps: 200,
                threads: None,
                trace: false,
                instances: None,
                json: None,
            };
            classic::run(&a).map(|_| ())
        }
    };
    if let Err(e) = result {
        eprintln!("shm-sim: {e}");
        std::process::exit(1);
    }
}
