//! # fw-example: shm-core on a flight-class processor
//!
//! The same fixed-seed SHM episodes run on the host, on a Cortex-M4F (QEMU `mps2-an386`) and on
//! an RV32IMAC without FPU (QEMU `virt`), and print the same trace: per step the action, a
//! CRC-32 digest of the particle belief and, on firmware, the instructions the planning step took.
//!
//! * [`mission`]: the episode loop (plan, act in the simulated world, update the belief), shared
//!   by the firmware and the host test so that both run one code path.
//! * [`digest`]: a deterministic serialisation of a particle belief and its CRC-32.
//! * [`mod@line`]: panic-free text formatting of the trace lines (no `core::fmt`).
//! * [`configs`]: the firmware configurations (scenario, capacities, budget), whose types the
//!   memory-budget tool measures.
//! * `fw` (firmware targets only): runtime glue: semihosting output and exit, the instruction
//!   counter, stack painting, the panic handler.
//!
//! Planner storage lives in `static`s initialised at compile time (`Tree::new` and
//! `ParticleBelief::new` are `const fn`), taken once through `static_cell::ConstStaticCell`.
#![no_std]
#![warn(missing_docs)]

pub mod configs;
pub mod digest;
pub mod line;
pub mod mission;
pub mod trace;

#[cfg(target_os = "none")]
pub mod fw;

/// The complete firmware of one configuration module of [`configs`]: its planner resources,
/// the checkpoint buffer and the scenario as `static`s, and an entry point that paints the
/// stack, builds the scenario in place, runs the episodes and the restart check, and exits
/// through semihosting. On the host the binary is a stub that says what it is. Every
/// `src/bin/*.rs` is this macro applied to one configuration, so the binaries cannot drift.
#[macro_export]
macro_rules! firmware_main {
    ($cfg:path) => {
        #[cfg(target_os = "none")]
        mod firmware {
            use static_cell::ConstStaticCell;
            use $cfg as cfg;
            use $crate::fw::{self, counter::Counter, stack, Resources};

            static AGENT: ConstStaticCell<cfg::Agent> =
                ConstStaticCell::new(cfg::Agent::new(shm_core::planner::ShmBranching));
            static CHECKPOINT: ConstStaticCell<[u8; cfg::CHECKPOINT_BYTES]> =
                ConstStaticCell::new([0; cfg::CHECKPOINT_BYTES]);
            static SCENARIO: ConstStaticCell<cfg::Scenario> =
                ConstStaticCell::new(cfg::PLACEHOLDER);

            #[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
            #[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
            fn main() -> ! {
                stack::paint();
                let Some(mut counter) = Counter::take() else {
                    fw::exit(false)
                };
                // `try_take`: `take` would carry a panic path for the second call.
                let (Some(agent), Some(buf), Some(p)) =
                    (AGENT.try_take(), CHECKPOINT.try_take(), SCENARIO.try_take())
                else {
                    fw::exit(false)
                };
                // Built in place in its static: no copy of the scenario on the stack.
                if !cfg::init_problem(p) {
                    fw::exit(false)
                }
                let res = Resources {
                    tree: size_of::<cfg::Tree>(),
                    belief: size_of::<cfg::Belief>(),
                };
                let mut job = cfg::Job {
                    problem: p,
                    agent,
                    buf,
                };
                let ok = fw::run(cfg::NAME, cfg::EPISODES, res, &mut counter, &mut job);
                fw::exit(ok)
            }
        }

        #[cfg(not(target_os = "none"))]
        fn main() {
            println!("{}", $crate::HOST_STUB_MESSAGE);
        }
    };
}

/// What a firmware binary prints when it is run on the host by mistake.
#[cfg(not(target_os = "none"))]
pub const HOST_STUB_MESSAGE: &str = "this is a firmware binary: build it with --target \
thumbv7em-none-eabihf or --target riscv32imac-unknown-none-elf (see docs/firmware.md)";
