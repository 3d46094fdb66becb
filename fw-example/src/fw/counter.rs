//! The instruction counter behind [`shm_core::planner::Ticks`] (see the parent module for why it
//! is exact under `-icount shift=0`).
#![deny(unsafe_code)]

use shm_core::planner::Ticks;

/// Instructions per counter tick.
#[cfg(target_arch = "arm")]
pub const INSTRUCTIONS_PER_TICK: u64 = 40;
/// Instructions per counter tick.
#[cfg(target_arch = "riscv32")]
pub const INSTRUCTIONS_PER_TICK: u64 = 1;

/// The name of the counting method, printed in the trace header.
#[cfg(target_arch = "arm")]
pub const METHOD: &str = "systick-25MHz-icount0";
/// The name of the counting method, printed in the trace header.
#[cfg(target_arch = "riscv32")]
pub const METHOD: &str = "minstret-icount0";

/// A running instruction counter; [`Ticks::now`] returns instructions since it started.
#[derive(Debug)]
pub struct Counter {
    _private: (),
}

#[cfg(target_arch = "arm")]
mod imp {
    use core::sync::atomic::{AtomicU32, Ordering};
    use cortex_m::peripheral::syst::SystClkSource;
    use cortex_m::peripheral::{SCB, SYST};
    use cortex_m_rt::exception;

    const RELOAD: u32 = 0x00FF_FFFF;
    static WRAPS: AtomicU32 = AtomicU32::new(0);

    #[exception]
    fn SysTick() {
        WRAPS.fetch_add(1, Ordering::Relaxed);
    }

    pub fn start(mut syst: SYST) {
        syst.disable_counter();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
    }

    pub fn ticks() -> u64 {
        cortex_m::interrupt::free(|_| {
            let wraps = WRAPS.load(Ordering::Relaxed);
            let cur = SYST::get_current();
            crate::systick::elapsed(
                RELOAD,
                wraps,
                cur,
                SCB::is_pendst_pending(),
                SYST::get_current,
            )
        })
    }
}

#[cfg(target_arch = "arm")]
impl Counter {
    /// Takes the core peripherals and starts SysTick from the core clock with the longest
    /// period; `None` if the peripherals were already taken.
    pub fn take() -> Option<Self> {
        let p = cortex_m::Peripherals::take()?;
        imp::start(p.SYST);
        Some(Self { _private: () })
    }
}

#[cfg(target_arch = "arm")]
impl Ticks for Counter {
    fn now(&mut self) -> u64 {
        imp::ticks() * INSTRUCTIONS_PER_TICK
    }
}

#[cfg(target_arch = "riscv32")]
impl Counter {
    /// `minstret` runs from reset; nothing to start.
    pub fn take() -> Option<Self> {
        Some(Self { _private: () })
    }
}

#[cfg(target_arch = "riscv32")]
impl Ticks for Counter {
    fn now(&mut self) -> u64 {
        riscv::register::minstret::read64()
    }
}
