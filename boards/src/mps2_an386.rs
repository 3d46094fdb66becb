//! The Cortex-M4F board, QEMU `mps2-an386`: the instruction counter, and reset instead of hang
//! (a HardFault or a watchdog expiry resets the processor, and the mission resumes from its
//! recovery buffer, `shm_flight::recovery`).
//!
//! * The counter: QEMU does not model the DWT cycle counter, so SysTick, clocked from the
//!   25 MHz system clock, counts the virtual clock in 40 ns = 40-instruction ticks under
//!   `-icount shift=0`; wraps of its 24-bit counter are counted in the SysTick exception
//!   ([`crate::systick`] has the arithmetic). Deterministic, with a quantum of 40 instructions.
//!
//! * A fault (a return to an address an upset of the stack made, an undefined instruction, an
//!   unaligned access) enters HardFault, whose default handler spins for ever: here it resets.
//! * A loop that never ends, or a lockup (a fault inside the fault handler, where the CPU stops),
//!   is ended by the `mps2-an386` CMSDK APB watchdog at `0x4000_8000` (25 MHz, QEMU
//!   `hw/watchdog/cmsdk-apb-watchdog.c`): its first expiry raises the NMI, whose handler resets;
//!   if that cannot run, the second expiry resets the system by itself.
//! * The flight runtime kicks the watchdog once per step ([`BoardWatchdog`]), and the firmware
//!   with every other trace line it prints. Its period,
//!   [`WATCHDOG_INSTRUCTIONS`], is the per-step instruction budget (the mission's
//!   `STEP_DEADLINE`, 50 M), so no step can run past the budget: one whose working state an
//!   upset has damaged so that it would (a depth limit on the stack flipped, and a single
//!   simulation runs for 39 M instructions) is cut by the reset and repeated from the last
//!   checkpoint. An undisturbed step takes at most a third of it (the largest stated bound per
//!   decision is 15.8 M, `docs/firmware.md`), and a step that finds damage and decides again
//!   two thirds. The checkpoint-and-restart check after the episodes prints nothing for whole
//!   episodes; the watchdog is stopped for it ([`stop`]): it is a ground test, not part of the
//!   mission.
//!
//! The watchdog's registers are written through raw pointers, the one use of `unsafe` here.
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};
use cortex_m_rt::{exception, ExceptionFrame};
use shm_core::planner::Ticks;

/// The target triple, printed in the trace header.
pub const TARGET: &str = "thumbv7em-none-eabihf";
/// The name of the counting method, printed in the trace header.
pub const COUNTER_METHOD: &str = "systick-25MHz-icount0";
/// Instructions per counter tick.
pub const INSTRUCTIONS_PER_TICK: u64 = 40;

const RELOAD: u32 = 0x00FF_FFFF;
static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// A running instruction counter; [`Ticks::now`] returns instructions since it started.
#[derive(Debug)]
pub struct Counter {
    _private: (),
}

impl Counter {
    /// Takes the core peripherals and starts SysTick from the core clock with the longest
    /// period; `None` if the peripherals were already taken.
    pub fn take() -> Option<Self> {
        let p = cortex_m::Peripherals::take()?;
        Some(Self::from_syst(p.SYST))
    }

    /// Starts SysTick, handed over by whoever owns the core peripherals (an RTIC application's
    /// `init`), as [`Counter::take`] does.
    pub fn from_syst(mut syst: SYST) -> Self {
        syst.disable_counter();
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(RELOAD);
        syst.clear_current();
        syst.enable_interrupt();
        syst.enable_counter();
        Self { _private: () }
    }
}

impl Ticks for Counter {
    fn now(&mut self) -> u64 {
        let ticks = cortex_m::interrupt::free(|_| {
            let wraps = WRAPS.load(Ordering::Relaxed);
            crate::systick::elapsed(RELOAD, wraps, || {
                let before = SCB::is_pendst_pending();
                let cur = SYST::get_current();
                (before, cur, SCB::is_pendst_pending())
            })
        });
        ticks * INSTRUCTIONS_PER_TICK
    }
}

/// Instructions after the last kick at which the watchdog resets (first expiry: NMI): the
/// per-step budget.
pub const WATCHDOG_INSTRUCTIONS: u64 = shm_flight::runtime::STEP_DEADLINE;

const WATCHDOG: usize = 0x4000_8000;
const LOAD: usize = WATCHDOG;
const CONTROL: usize = WATCHDOG + 0x8;
const INTCLR: usize = WATCHDOG + 0xC;
const LOCK: usize = WATCHDOG + 0xC00;
/// LOCK: the value that opens the registers to writes.
const UNLOCK: u32 = 0x1ACC_E551;
/// CONTROL: INTEN (count, and raise the interrupt) | RESEN (reset on the second expiry).
const INTEN_RESEN: u32 = 0b11;

fn write(addr: usize, v: u32) {
    // SAFETY: `addr` is one of the watchdog's 32-bit registers above: device memory that no
    // Rust object occupies; the writes affect only the watchdog.
    unsafe { core::ptr::write_volatile(addr as *mut u32, v) }
}

fn unlocked(f: impl FnOnce()) {
    write(LOCK, UNLOCK);
    f();
    write(LOCK, 0);
}

/// Starts the watchdog with the period [`WATCHDOG_INSTRUCTIONS`].
pub fn arm() {
    let ticks = WATCHDOG_INSTRUCTIONS / INSTRUCTIONS_PER_TICK;
    unlocked(|| {
        write(LOAD, u32::try_from(ticks).unwrap_or(u32::MAX));
        write(INTCLR, 1);
        write(CONTROL, INTEN_RESEN);
    });
}

/// Restarts the watchdog's count (clears its interrupt and reloads it).
pub fn kick() {
    unlocked(|| write(INTCLR, 1));
}

/// The CMSDK watchdog as the flight runtime's [`shm_flight::platform::Watchdog`]: the
/// runtime kicks it once per step.
#[derive(Clone, Copy, Debug, Default)]
pub struct BoardWatchdog;

impl shm_flight::platform::Watchdog for BoardWatchdog {
    fn kick(&mut self) {
        kick();
    }
}

/// Stops the watchdog.
pub fn stop() {
    unlocked(|| write(CONTROL, 0));
}

// cortex-m-rt requires the NMI handler to be declared `unsafe fn` (an NMI can preempt a
// critical section); this one only resets.
#[exception]
unsafe fn NonMaskableInt() {
    SCB::sys_reset()
}

// cortex-m-rt requires the HardFault handler to be declared `unsafe fn`.
#[exception]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    SCB::sys_reset()
}
