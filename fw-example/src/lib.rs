//! # fw-example: shm-core on a flight-class processor
//!
//! The same fixed-seed SHM episodes run on the host, on a Cortex-M4F (QEMU `mps2-an386`) and on
//! an RV32IMAC without FPU (QEMU `virt`), and print the same trace: per step the action, a
//! CRC-32 digest of the particle belief and, on firmware, the instructions the planning step took.
//!
//! * [`mission`]: the episode loop (the agent decides, the simulated world acts, the agent
//!   observes), shared by the firmware and the host test so that both run one code path.
//! * [`digest`]: a deterministic serialisation of a particle belief and its CRC-32.
//! * [`mod@line`]: panic-free text formatting of the trace lines (no `core::fmt`).
//! * [`config`]: the [`config::Configuration`] trait a firmware configuration implements, and
//!   the generic code that runs any configuration (episodes, restart check, sizes).
//! * [`configs`]: the project's firmware configurations (scenario, capacities, budget).
//! * `fw` (firmware targets only): runtime glue: semihosting output and exit, the instruction
//!   counter, stack painting, the panic handler.
//!
//! The agent lives in a `static` initialised at compile time (`Agent::new` is a `const fn` of
//! zero bytes, so it goes to `.bss`), taken once through `static_cell::ConstStaticCell`.
#![no_std]
#![warn(missing_docs)]

pub mod config;
pub mod configs;
pub mod digest;
pub mod line;
pub mod mission;
pub mod trace;

#[cfg(target_os = "none")]
pub mod fw;

/// The complete firmware of one configuration type (a [`config::Configuration`]): its agent,
/// recovery buffer (two checkpoint slots) and scenario as `static`s (Rust has no generic statics, hence this one
/// macro), and an entry point that hands them to the generic `fw::main` (firmware targets only). On the host the
/// binary is a stub that says what it is. Every `src/bin/*.rs` is this macro applied to one
/// configuration, so the binaries cannot drift.
#[macro_export]
macro_rules! firmware_main {
    ($cfg:ty) => {
        #[cfg(target_os = "none")]
        mod firmware {
            use static_cell::ConstStaticCell;
            use $crate::config::Configuration;

            type Cfg = $cfg;
            static AGENT: ConstStaticCell<<Cfg as Configuration>::Agent> =
                ConstStaticCell::new(<Cfg as Configuration>::EMPTY_AGENT);
            static CHECKPOINT: ConstStaticCell<[u8; <Cfg as Configuration>::RECOVERY_BYTES]> =
                ConstStaticCell::new([0; <Cfg as Configuration>::RECOVERY_BYTES]);
            static SCENARIO: ConstStaticCell<<Cfg as Configuration>::Scenario> =
                ConstStaticCell::new(<Cfg as Configuration>::PLACEHOLDER);

            #[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
            #[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
            fn main() -> ! {
                // `try_take`: `take` would carry a panic path for the second call.
                let buf = CHECKPOINT.try_take().map(|b| b.as_mut_slice());
                $crate::fw::main::<Cfg>(AGENT.try_take(), buf, SCENARIO.try_take())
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
