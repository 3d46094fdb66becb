//! The `mps2-an386` CMSDK APB timers (QEMU `hw/timer/cmsdk-apb-timer.c`): 32-bit down-counters
//! clocked at the 25 MHz system clock (40 instructions a tick under `-icount shift=0`, as
//! SysTick), each raising its interrupt line when it reaches zero and reloading. (While the
//! processor sleeps in `wfi` QEMU's icount clock advances in jumps, and timer 0's releases
//! were seen to come at half the rate against SysTick: the real-time example waits by
//! spinning, not sleeping.) A real-time application
//! releases a periodic task with one ([`Timer::start_periodic`]) and reads how long ago the
//! release was ([`Timer::since_release`]) to measure the task's latency.
//!
//! The registers are read and written through raw pointers, the one use of `unsafe` here.
#![allow(unsafe_code)]

/// Instructions per timer tick: 25 MHz against 1 ns per instruction (`-icount shift=0`).
/// Instructions per tick: 25 MHz against 1 ns per instruction (`-icount shift=0`).
pub const INSTRUCTIONS_PER_TICK: u32 = 40;

const CTRL: usize = 0x0;
const VALUE: usize = 0x4;
const RELOAD: usize = 0x8;
const INTSTATUS: usize = 0xC;
/// CTRL: enable (bit 0) and interrupt enable (bit 3).
const ENABLE_WITH_IRQ: u32 = 0b1001;

/// One of the two CMSDK APB timers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timer {
    base: usize,
}

/// Timer 0 (`0x4000_0000`, interrupt line 8).
pub const TIMER0: Timer = Timer { base: 0x4000_0000 };
/// Timer 1 (`0x4000_1000`, interrupt line 9).
pub const TIMER1: Timer = Timer { base: 0x4000_1000 };

impl Timer {
    fn read(self, reg: usize) -> u32 {
        // SAFETY: `base + reg` is one of this timer's 32-bit registers (the two bases above and
        // the offsets of the CMSDK APB timer): device memory no Rust object occupies; reading
        // it has no side effect.
        unsafe { core::ptr::read_volatile((self.base + reg) as *const u32) }
    }

    fn write(self, reg: usize, v: u32) {
        // SAFETY: as in `read`; the writes affect only this timer.
        unsafe { core::ptr::write_volatile((self.base + reg) as *mut u32, v) }
    }

    /// Interrupts every `period` ticks (at least 2), the first `period` ticks from now.
    pub fn start_periodic(self, period: u32) {
        let reload = period.max(2) - 1;
        self.write(CTRL, 0);
        self.write(RELOAD, reload);
        self.write(VALUE, reload);
        self.write(INTSTATUS, 1);
        self.write(CTRL, ENABLE_WITH_IRQ);
    }

    /// Stops the timer and clears its interrupt.
    pub fn stop(self) {
        self.write(CTRL, 0);
        self.write(INTSTATUS, 1);
    }

    /// Whole ticks since the last release (the counter reaching zero): `k` means between `k`
    /// and `k + 1` ticks. The counter stays at zero for the tick of the release and reloads
    /// at the next (QEMU's model: `PTIMER_POLICY_WRAP_AFTER_ONE_PERIOD`, as the CMSDK timer
    /// does), so a zero count is tick 0, and a count `v` after the reload is tick
    /// `reload - v + 1`. Exact while less than one period has passed; a release since then
    /// shows in [`Timer::pending`].
    pub fn since_release(self) -> u32 {
        let v = self.read(VALUE);
        if v == 0 {
            return 0;
        }
        self.read(RELOAD).wrapping_sub(v).wrapping_add(1)
    }

    /// Whether a release is pending (its interrupt not yet cleared).
    pub fn pending(self) -> bool {
        self.read(INTSTATUS) & 1 != 0
    }

    /// Clears the pending release (the interrupt handler's first act).
    pub fn clear(self) {
        self.write(INTSTATUS, 1);
    }
}
