//! The worked example of a user's own problem on the host: hydrothermal vent prospecting
//! (`shm_scenarios::vent`), 20 fixed-seed episodes through the very mission loop, agent and
//! trace format the firmware runs, then the checkpoint-and-restart check.
//!
//! `cargo run --release -p fw-example --example vent` prints the trace; it must equal the
//! committed golden trace `fw-example/golden/vent.txt` and, without the instruction counts, the
//! output of `cargo fw-arm --bin fw-vent` and `cargo fw-riscv --bin fw-vent` (CI checks all
//! three; the trace format is explained in docs/firmware.md).

use shm_missions::config::{run_on_host, Configuration};
use shm_missions::configs::vent::Config;
use std::process::ExitCode;

fn main() -> ExitCode {
    // The agent and the checkpoint buffer live on this thread's stack.
    let run = std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(|| run_on_host::<Config>(Config::EPISODES, &mut |l| println!("{}", l.as_str())));
    match run.map(|h| h.join()) {
        Ok(Ok(Some(true))) => ExitCode::SUCCESS,
        _ => {
            eprintln!("vent: an episode failed or the restart differed");
            ExitCode::FAILURE
        }
    }
}
