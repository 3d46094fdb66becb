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

/// What a firmware binary prints when it is run on the host by mistake.
#[cfg(not(target_os = "none"))]
pub const HOST_STUB_MESSAGE: &str = "this is a firmware binary: build it with --target \
thumbv7em-none-eabihf or --target riscv32imac-unknown-none-elf (see docs/firmware.md)";
