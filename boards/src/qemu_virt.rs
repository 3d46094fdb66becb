//! The RV32IMAC board, QEMU `virt`: the instruction counter, and reset instead of hang (a trap
//! or a watchdog expiry resets the machine, and the mission resumes from its recovery buffer,
//! as on the Cortex-M4F, `mps2_an386.rs`).
//!
//! * The counter: `minstret` (64-bit through `minstreth`), which QEMU derives from the icount
//!   clock: exact to the instruction under `-icount shift=0` (without it QEMU returns the
//!   host's TSC here).
//!
//! * A trap the firmware does not expect (an illegal instruction, a misaligned or faulting
//!   access, a jump into unmapped memory after an upset of a return address) enters
//!   riscv-rt's `ExceptionHandler`, and any interrupt but the machine timer its
//!   `DefaultHandler`; riscv-rt's defaults spin for ever, these reset.
//! * The watchdog is the CLINT's machine timer (`mtimecmp` of hart 0 at `0x0200_4000`, `mtime`
//!   at `0x0200_BFF8`, 10 MHz: 100 instructions a tick under `-icount shift=0`). QEMU `virt`
//!   has no watchdog device; a kick moves the compare value [`WATCHDOG_INSTRUCTIONS`] ahead,
//!   and the timer interrupt resets. Its period is twice the per-step deadline: RV32IMAC has
//!   no FPU, its largest bound per decision is 35 M instructions (Cuprite, `cargo budget`), and
//!   a step that finds damage decides again.
//! * The reset is QEMU `virt`'s SiFive test device at `0x0010_0000` (`FINISHER_RESET`): the
//!   machine resets, QEMU loads the image again and riscv-rt starts it, and the recovery buffer
//!   in `.uninit` (NOLOAD) keeps the mission's checkpoints.
//! * In a fault-campaign build the same timer also times the injection (`inject_after`): one
//!   compare register serves two deadlines, the earlier one programmed.
//!
//! The CLINT's and the test device's registers are written through raw pointers, and the
//! handlers are exported by name for riscv-rt: the one use of `unsafe` here.
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU32, Ordering};
use shm_core::planner::Ticks;

/// The target triple, printed in the trace header.
#[cfg(target_arch = "riscv32")]
pub const TARGET: &str = "riscv32imac-unknown-none-elf";
/// The target triple, printed in the trace header.
#[cfg(target_arch = "riscv64")]
pub const TARGET: &str = "riscv64gc-unknown-none-elf";
/// The name of the counting method, printed in the trace header.
pub const COUNTER_METHOD: &str = "minstret-icount0";

/// A running instruction counter; [`Ticks::now`] returns instructions since reset.
#[derive(Debug)]
pub struct Counter {
    _private: (),
}

impl Counter {
    /// `minstret` runs from reset; nothing to start.
    pub fn take() -> Option<Self> {
        Some(Self { _private: () })
    }
}

impl Ticks for Counter {
    fn now(&mut self) -> u64 {
        riscv::register::minstret::read64()
    }
}

/// Instructions after the last kick at which the watchdog resets.
pub const WATCHDOG_INSTRUCTIONS: u64 = 2 * shm_flight::runtime::STEP_DEADLINE;
/// Instructions per `mtime` tick: 10 MHz against 1 ns per instruction (`-icount shift=0`).
pub const INSTRUCTIONS_PER_MTIME_TICK: u64 = 100;

const MTIMECMP: usize = 0x0200_4000;
const MTIME: usize = 0x0200_BFF8;
const TEST_DEVICE: usize = 0x0010_0000;
/// The SiFive test device's command for a machine reset (QEMU `hw/misc/sifive_test.c`).
const FINISHER_RESET: u32 = 0x7777;

/// A deadline in `mtime` ticks as two words (RV32IMAC has no 64-bit atomics); `u64::MAX` is
/// none. Written with interrupts off, read in the timer handler.
struct Deadline {
    lo: AtomicU32,
    hi: AtomicU32,
}

impl Deadline {
    const fn none() -> Self {
        Self {
            lo: AtomicU32::new(u32::MAX),
            hi: AtomicU32::new(u32::MAX),
        }
    }
    fn get(&self) -> u64 {
        (u64::from(self.hi.load(Ordering::Relaxed)) << 32)
            | u64::from(self.lo.load(Ordering::Relaxed))
    }
    fn set(&self, t: u64) {
        self.lo.store(t as u32, Ordering::Relaxed);
        self.hi.store((t >> 32) as u32, Ordering::Relaxed);
    }
}

static WATCHDOG: Deadline = Deadline::none();
static INJECTION: Deadline = Deadline::none();

fn read(addr: usize) -> u32 {
    // SAFETY: `addr` is one of the CLINT's 32-bit registers above: device memory that no Rust
    // object occupies; reading it has no side effect.
    unsafe { core::ptr::read_volatile(addr as *const u32) }
}

fn write(addr: usize, v: u32) {
    // SAFETY: `addr` is one of the CLINT's or the test device's 32-bit registers above: device
    // memory that no Rust object occupies; the writes affect only the timer or reset.
    unsafe { core::ptr::write_volatile(addr as *mut u32, v) }
}

/// `mtime`, read high, low, high again so that a carry between the halves is not torn.
fn now() -> u64 {
    loop {
        let hi = read(MTIME + 4);
        let lo = read(MTIME);
        if read(MTIME + 4) == hi {
            return (u64::from(hi) << 32) | u64::from(lo);
        }
    }
}

/// Programs `mtimecmp` with the earlier deadline (the high word first set to all ones, so that
/// no intermediate value is in the past).
fn program() {
    let t = WATCHDOG.get().min(INJECTION.get());
    write(MTIMECMP + 4, u32::MAX);
    write(MTIMECMP, t as u32);
    write(MTIMECMP + 4, (t >> 32) as u32);
}

/// Resets the machine through the test device.
pub fn reset() -> ! {
    write(TEST_DEVICE, FINISHER_RESET);
    // The write resets at once under QEMU; should it not, spin until the watchdog does.
    loop {
        core::hint::spin_loop();
    }
}

/// Starts the watchdog with the period [`WATCHDOG_INSTRUCTIONS`] and enables the timer
/// interrupt.
pub fn arm() {
    riscv::interrupt::machine::free(|| {
        WATCHDOG.set(now() + WATCHDOG_INSTRUCTIONS / INSTRUCTIONS_PER_MTIME_TICK);
        program();
    });
    // SAFETY: the firmware holds no critical section here, and the only interrupt enabled is
    // the machine timer, whose handler touches nothing but the deadlines and the devices.
    unsafe {
        riscv::interrupt::machine::enable_interrupt(riscv::interrupt::Interrupt::MachineTimer);
        riscv::interrupt::machine::enable();
    }
}

/// Restarts the watchdog's period.
pub fn kick() {
    riscv::interrupt::machine::free(|| {
        WATCHDOG.set(now() + WATCHDOG_INSTRUCTIONS / INSTRUCTIONS_PER_MTIME_TICK);
        program();
    });
}

/// Stops the watchdog (an injection still armed stays armed).
pub fn stop() {
    riscv::interrupt::machine::free(|| {
        WATCHDOG.set(u64::MAX);
        program();
    });
}

/// Arms the injection `ticks` `mtime` ticks from now (fault-campaign builds).
#[cfg(feature = "fault-campaign")]
pub fn inject_after(ticks: u32) {
    riscv::interrupt::machine::free(|| {
        INJECTION.set(now() + u64::from(ticks));
        program();
    });
}

/// The CLINT watchdog as the flight runtime's [`shm_flight::platform::Watchdog`]: the runtime
/// kicks it once per step.
#[derive(Clone, Copy, Debug, Default)]
pub struct BoardWatchdog;

impl shm_flight::platform::Watchdog for BoardWatchdog {
    fn kick(&mut self) {
        kick();
    }
}

/// The machine timer: the injection if its time has come (once), the reset if the watchdog's
/// has; otherwise the next deadline is programmed again.
#[riscv_rt::core_interrupt(riscv::interrupt::Interrupt::MachineTimer)]
fn machine_timer() {
    let t = now();
    if INJECTION.get() <= t {
        INJECTION.set(u64::MAX);
        #[cfg(feature = "fault-campaign")]
        crate::campaign::flip();
    }
    if WATCHDOG.get() <= t {
        reset();
    }
    program();
}

/// Any trap riscv-rt has no handler for: reset.
#[export_name = "ExceptionHandler"]
fn exception_handler(_frame: &riscv_rt::TrapFrame) -> ! {
    reset()
}

/// Any interrupt but the machine timer (none is enabled): reset.
#[export_name = "DefaultHandler"]
fn default_handler() -> ! {
    reset()
}
