//! Stack high-water mark by painting.
//!
//! At start-up [`paint`] fills the free stack (from the end of the statics up to a little below
//! the current stack pointer) with a pattern; [`high_water`] later finds the lowest word that no
//! longer holds it. The stack region is the runtime's: cortex-m-rt's `_stack_end`..`_stack_start`,
//! riscv-rt's `.stack` section `__estack`..`_stack_start`. The measurement is a lower bound on
//! the true peak only if a frame skipped over words without writing them; the planner's frames
//! are written densely enough that this is within a few words.
//!
//! This is the one place (with the defmt sink) where the firmware needs `unsafe`: reading and
//! writing memory that no Rust object owns.
#![allow(unsafe_code)]

const PAINT: u32 = 0xC0DE_5EED;
/// Bytes left unpainted below the painting function's own frame.
const GUARD: usize = 256;

unsafe extern "C" {
    #[cfg(target_arch = "arm")]
    #[link_name = "_stack_end"]
    static STACK_BOTTOM: u32;
    #[cfg(any(target_arch = "riscv32", target_arch = "riscv64"))]
    #[link_name = "__estack"]
    static STACK_BOTTOM: u32;
    #[link_name = "_stack_start"]
    static STACK_TOP: u32;
}

fn bottom() -> usize {
    (&raw const STACK_BOTTOM as usize + 3) & !3
}

fn top() -> usize {
    &raw const STACK_TOP as usize & !3
}

/// Paints the unused stack. Call once, early, from a shallow frame.
#[inline(never)]
pub fn paint() {
    let marker = 0u32;
    let here = core::hint::black_box(&marker) as *const u32 as usize;
    let end = here.saturating_sub(GUARD) & !3;
    let mut p = bottom();
    while p < end {
        // SAFETY: [bottom, end) lies between the end of the statics and the current stack
        // pointer minus a guard: memory that no object occupies and no live frame uses.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// The stack region's (lowest address, one past the highest).
pub fn bounds() -> (usize, usize) {
    (bottom(), top())
}

/// (bytes of stack used at the deepest point so far, bytes of stack region).
pub fn high_water() -> (usize, usize) {
    let (b, t) = (bottom(), top());
    let mut p = b;
    while p < t {
        // SAFETY: p is a word-aligned address inside the stack region, which is RAM.
        let v = unsafe { core::ptr::read_volatile(p as *const u32) };
        if v != PAINT {
            break;
        }
        p += 4;
    }
    (t - p, t - b)
}
