//! Fault-campaign support (feature `fault-campaign`): a single-bit upset of RAM at a chosen
//! instruction count.
//!
//! The campaign (`fault-campaign/`, see `docs/fault-injection.md`) runs this firmware under QEMU
//! with three semihosting arguments, `<ticks> <address> <bit>`. [`arm`] reads them and programs
//! a timer to interrupt after `ticks` ticks (under `-icount shift=0` the time is exact and every
//! run repeats): on the Cortex-M4F the `mps2-an386` CMSDK timer 0 (40 instructions a tick),
//! taken through the default handler; on RV32 and RV64 QEMU `virt`'s CLINT machine timer (100
//! instructions a tick), which it shares with the watchdog (`qemu_virt.rs`). The interrupt flips bit
//! `bit` of the byte at `address` ([`flip`]), once. Without arguments nothing is armed and the
//! build runs the flight mission unchanged.
//!
//! (A debugger cannot do this from outside without disturbing the measurement: QEMU's debug
//! writes reach RAM only, so it cannot program the timer, and halting the CPU at a breakpoint
//! lets the `-icount` clock jump to its next deadline, which corrupts the instruction count of
//! the step being hit.)
//!
//! This is test equipment, not flight code: the timer's registers and the target byte are
//! written through raw pointers, the one use of `unsafe` here, each with its argument.
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicU32, Ordering};

/// The byte address and the bit of the injection [`arm`] accepted.
static FAULT_ADDR: AtomicU32 = AtomicU32::new(0);
static FAULT_BIT: AtomicU32 = AtomicU32::new(0);

/// Set to [`INJECTED_MAGIC`] when the bit has been flipped, in RAM a reset leaves alone
/// (`.uninit`): after the reset the upset caused, [`arm`] must not inject again, or the run
/// would fault and reset for ever. Zero at power-up under QEMU.
#[link_section = ".uninit.shm_campaign"]
static mut INJECTED: core::mem::MaybeUninit<u32> = core::mem::MaybeUninit::uninit();
const INJECTED_MAGIC: u32 = 0x1A1E_C7ED;

fn injected() -> bool {
    // SAFETY: a word-aligned static read by value: no reference to it exists. Its bits are the
    // RAM's (zero at power-up under QEMU, what the injection wrote before a reset); every
    // pattern is a valid `u32`.
    unsafe { core::ptr::read_volatile((&raw const INJECTED).cast::<u32>()) == INJECTED_MAGIC }
}

/// RAM the firmware declares (`memory-cortex-m.x`: 256 KiB at 0x2000_0000): the only addresses a fault
/// may target.
#[cfg(target_arch = "arm")]
const RAM: core::ops::Range<u32> = 0x2000_0000..0x2004_0000;
/// RAM the firmware declares (`memory-riscv.x`: 256 KiB at 0x8010_0000, on RV32 and RV64): the
/// only addresses a fault may target.
#[cfg(any(target_arch = "riscv32", target_arch = "riscv64"))]
const RAM: core::ops::Range<u32> = 0x8010_0000..0x8014_0000;

#[cfg(target_arch = "arm")]
mod timer {
    use core::sync::atomic::{AtomicU32, Ordering};
    use cortex_m_rt::exception;

    /// CMSDK APB timer 0 of `mps2-an386` (QEMU `hw/timer/cmsdk-apb-timer.c`), interrupt line 8.
    const TIMER0: usize = 0x4000_0000;
    const CTRL: usize = TIMER0;
    const VALUE: usize = TIMER0 + 0x4;
    const RELOAD: usize = TIMER0 + 0x8;
    const INTCLEAR: usize = TIMER0 + 0xC;
    /// CTRL: enable (bit 0) and interrupt enable (bit 3).
    const ENABLE_WITH_IRQ: u32 = 0b1001;
    const TIMER0_IRQ: u32 = 8;
    /// NVIC interrupt set-enable register 0.
    const NVIC_ISER0: usize = 0xE000_E100;

    fn write(addr: usize, v: u32) {
        // SAFETY: `addr` is one of the timer's or the NVIC's 32-bit registers above: device
        // memory that no Rust object occupies; the writes have no effect on memory the program
        // uses.
        unsafe { core::ptr::write_volatile(addr as *mut u32, v) }
    }

    /// Whether the timer is armed (an interrupt when it is not is spurious).
    static ARMED: AtomicU32 = AtomicU32::new(0);

    /// Interrupts after `t` ticks of 40 instructions.
    pub fn start(t: u32) {
        ARMED.store(1, Ordering::Relaxed);
        write(CTRL, 0);
        write(RELOAD, t);
        write(VALUE, t);
        write(INTCLEAR, 1);
        write(NVIC_ISER0, 1 << TIMER0_IRQ);
        write(CTRL, ENABLE_WITH_IRQ);
    }

    // cortex-m-rt requires the default handler to be declared `unsafe fn` (it is entered from
    // the vector table).
    #[exception]
    unsafe fn DefaultHandler(_irqn: i16) {
        // One injection per run: stop the timer and clear its interrupt, then flip the bit.
        write(CTRL, 0);
        write(INTCLEAR, 1);
        if ARMED.swap(0, Ordering::Relaxed) == 1 {
            super::flip();
        }
    }
}

/// Reads the injection from the semihosting arguments `<ticks> <address> <bit>` and arms the
/// timer (nothing without them, for an address outside RAM or a bit above 7, or after a reset
/// once the injection has been made). Returns the
/// injection, for the trace header.
pub fn arm() -> Option<(u32, u32, u32)> {
    let args = semihosting::experimental::env::args::<128>().ok()?;
    let mut it = (&args).filter_map(Result::ok);
    let mut num = || -> Option<u32> {
        let a = it.next()?;
        match a.strip_prefix("0x") {
            Some(h) => u32::from_str_radix(h, 16).ok(),
            None => a.parse().ok(),
        }
    };
    // QEMU passes the kernel's name first when `arg=` values are given.
    let (mut t, mut addr, mut bit) = (num(), num(), num());
    if t.is_none() {
        (t, addr, bit) = (addr, bit, num());
    }
    let (t, addr, bit) = (t?, addr?, bit?);
    if t == 0 || !RAM.contains(&addr) || bit > 7 || injected() {
        return None;
    }
    FAULT_ADDR.store(addr, Ordering::Relaxed);
    FAULT_BIT.store(bit, Ordering::Relaxed);
    #[cfg(target_arch = "arm")]
    timer::start(t);
    #[cfg(any(target_arch = "riscv32", target_arch = "riscv64"))]
    crate::qemu_virt::inject_after(t);
    Some((t, addr, bit))
}

/// Flips the armed bit, once per run (called from the timer's interrupt handler).
pub fn flip() {
    let addr = FAULT_ADDR.load(Ordering::Relaxed) as usize;
    if addr == 0 {
        return;
    }
    FAULT_ADDR.store(0, Ordering::Relaxed);
    let mask = 1u8 << (FAULT_BIT.load(Ordering::Relaxed) & 7);
    // SAFETY (as far as a deliberate upset can have one): `arm` accepted only an address in
    // the firmware's RAM, so the access is to mapped memory, and a byte access is aligned.
    // Changing memory that live Rust objects occupy is the point of the campaign: it stands
    // for the radiation upset, which the program cannot prevent either.
    unsafe {
        let p = addr as *mut u8;
        core::ptr::write_volatile(p, core::ptr::read_volatile(p) ^ mask);
    }
    // SAFETY: the static's own word, written by value (no reference to it exists); this is its
    // only writer, and it runs once.
    unsafe { core::ptr::write_volatile((&raw mut INJECTED).cast::<u32>(), INJECTED_MAGIC) };
}
