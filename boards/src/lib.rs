//! # shm-boards: board support for the firmware, apart from any mission
//!
//! What a firmware needs of its processor and nothing of its mission, for the two boards the
//! project runs under QEMU. Each board is one module; the rest is shared:
//!
//! | module | board | what it has |
//! |---|---|---|
//! | `mps2_an386` (re-exported as `board` on `arm`) | Cortex-M4F, QEMU `mps2-an386` | the SysTick instruction counter, the CMSDK watchdog, the HardFault and NMI handlers that reset |
//! | `qemu_virt` (re-exported as `board` on `riscv32` and `riscv64`) | RV32IMAC and RV64GC, QEMU `virt` | the `minstret` instruction counter, the CLINT timer as watchdog, trap handlers that reset through the test device |
//! | `cmsdk_timer` | Cortex-M4F | the CMSDK APB timers: periodic releases and the time since one, for a real-time task |
//! | `mps2_an386_device` (feature `device`) | Cortex-M4F | the interrupt lines and vector table an RTIC application needs (`#[rtic::app(device = shm_boards::mps2_an386_device)]`) |
//! | `output` | all | trace lines and the exit status through semihosting (or defmt), the panic handler |
//! | `stack` | all | painting the stack and reading its high-water mark |
//! | [`mod@uninit`] | all | RAM that outlives a reset, for the checkpoint slots ([`uninit_buffer!`]) |
//! | `campaign` (feature `fault-campaign`) | all | the fault campaign's single-bit upset at an exact instruction count |
//! | [`systick`], [`digits`] | host-tested arithmetic | SysTick's wraps as one clock; decimal digits without `core::fmt` |
//!
//! On the host only the arithmetic modules build (the rest are `cfg(target_os = "none")`); `cargo doc --target thumbv7em-none-eabihf -p shm-boards` documents the rest.
//!
//! Every board module exports the same names (`TARGET`, `COUNTER_METHOD`, `Counter`,
//! `BoardWatchdog`, `arm`, `kick`, `stop`), so that a firmware names `shm_boards::board` and
//! builds for either. A board's memory map (`memory-cortex-m.x`, `memory-riscv.x`) is found by
//! the linker through this crate's build script; the firmware crate passes `-Tlink.x`.
//!
//! ## Counting instructions, exactly and deterministically
//! QEMU runs with `-icount shift=0` (see `.cargo/config.toml`): the virtual clock advances exactly
//! 1 ns per executed guest instruction, and devices and counters read that clock. The RV32
//! counter is exact to the instruction; the Cortex-M4F's has a quantum of 40 instructions (at
//! most 40 per measurement).
//!
//! This crate and the C interface are the only places with `unsafe` (device registers, memory
//! no Rust object owns, handlers exported by name), each block with its safety argument.
#![no_std]
#![deny(unsafe_code)]
#![deny(missing_docs)]

pub mod digits;
pub mod systick;
pub mod uninit;

#[cfg(all(target_os = "none", feature = "fault-campaign"))]
pub mod campaign;
#[cfg(all(target_os = "none", target_arch = "arm"))]
pub mod cmsdk_timer;
#[cfg(all(target_os = "none", feature = "defmt"))]
mod defmt_sink;
#[cfg(all(target_os = "none", target_arch = "arm"))]
pub mod mps2_an386;
#[cfg(all(target_os = "none", target_arch = "arm", feature = "device"))]
pub mod mps2_an386_device;
#[cfg(target_os = "none")]
pub mod output;
#[cfg(all(
    target_os = "none",
    any(target_arch = "riscv32", target_arch = "riscv64")
))]
pub mod qemu_virt;
#[cfg(target_os = "none")]
pub mod stack;

/// The board this firmware is built for.
#[cfg(all(target_os = "none", target_arch = "arm"))]
pub use mps2_an386 as board;
/// The board this firmware is built for.
#[cfg(all(
    target_os = "none",
    any(target_arch = "riscv32", target_arch = "riscv64")
))]
pub use qemu_virt as board;
