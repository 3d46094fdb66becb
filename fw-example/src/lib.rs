//! # fw-example: shm-core on a flight-class processor, in a few lines per firmware
//!
//! The same fixed-seed SHM episodes run on the host, on a Cortex-M4F (QEMU `mps2-an386`) and on
//! an RV32IMAC without FPU (QEMU `virt`), and print the same trace: per step the action, a
//! CRC-32 digest of the particle belief and, on firmware, the instructions the planning step took.
//!
//! A firmware binary is a board, a configuration and a platform:
//!
//! * the board is `shm_boards::board` (counter, watchdog, reset handlers, output, stack
//!   measurement), picked by the target;
//! * the configuration is one of `shm_missions::configs` (or a user's own
//!   `shm_missions::config::Configuration`);
//! * the platform is the simulated world, `shm_missions::world::SimWorld`, driven by the flight
//!   runtime `shm_flight`.
//!
//! Each `src/bin/*.rs` is [`firmware_main!`] applied to one configuration. The agent lives in a
//! `static` initialised at compile time (`Agent::new` is a `const fn` of zero bytes, so it goes
//! to `.bss`), taken once through `static_cell::ConstStaticCell`.
#![no_std]
#![warn(missing_docs)]

#[cfg(target_os = "none")]
pub mod fw;
pub mod realtime;

/// The board crate, for [`firmware_main!`]'s expansion (the `.uninit` recovery buffer).
#[cfg(target_os = "none")]
pub use shm_boards;
/// The missions crate, for [`firmware_main!`]'s expansion in the binaries.
pub use shm_missions;

/// The complete firmware of one configuration type (a `shm_missions::config::Configuration`): its agent,
/// recovery buffer (two checkpoint slots, in `.uninit` so that it outlives a reset) and scenario as `static`s (Rust has no generic statics, hence this one
/// macro), and an entry point that hands them to the generic `fw::main` (firmware targets only). On the host the
/// binary is a stub that says what it is. Every `src/bin/*.rs` is this macro applied to one
/// configuration, so the binaries cannot drift.
#[macro_export]
macro_rules! firmware_main {
    ($cfg:ty) => {
        #[cfg(target_os = "none")]
        mod firmware {
            use static_cell::ConstStaticCell;
            use $crate::shm_missions::config::Configuration;

            type Cfg = $cfg;
            const RECOVERY_BYTES: usize = <Cfg as Configuration>::RECOVERY_BYTES;
            static AGENT: ConstStaticCell<<Cfg as Configuration>::Agent> =
                ConstStaticCell::new(<Cfg as Configuration>::EMPTY_AGENT);
            static SCENARIO: ConstStaticCell<<Cfg as Configuration>::Scenario> =
                ConstStaticCell::new(<Cfg as Configuration>::PLACEHOLDER);
            // The recovery buffer (two checkpoint slots with their mission records) in RAM the
            // runtime does not clear at reset: the board crate's.
            $crate::shm_boards::uninit_buffer!(fn recovery() -> [u8; RECOVERY_BYTES]);

            #[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
            #[cfg_attr(any(target_arch = "riscv32", target_arch = "riscv64"), riscv_rt::entry)]
            fn main() -> ! {
                // `try_take`: `take` would carry a panic path for the second call.
                $crate::fw::main::<Cfg>(AGENT.try_take(), recovery(), SCENARIO.try_take())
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
thumbv7em-none-eabihf, riscv32imac-unknown-none-elf or riscv64gc-unknown-none-elf (see docs/firmware.md)";
