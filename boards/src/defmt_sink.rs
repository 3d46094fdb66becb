//! A defmt global logger whose byte sink is the semihosting console, so that `defmt-print -e
//! <elf>` decodes what QEMU prints. Frames are rzcobs-encoded by `defmt::Encoder`; the firmware
//! is single-threaded and logs from no interrupt, so one encoder and a taken-flag suffice.
#![allow(unsafe_code)]

use core::sync::atomic::{AtomicBool, Ordering};

static TAKEN: AtomicBool = AtomicBool::new(false);
static mut ENCODER: defmt::Encoder = defmt::Encoder::new();

fn sink(bytes: &[u8]) {
    use semihosting::io::Write;
    if let Ok(mut out) = semihosting::io::stdout() {
        let _ = out.write_all(bytes);
    }
}

#[defmt::global_logger]
struct Logger;

// SAFETY: `acquire`/`release` bracket every frame and the firmware logs from one context only;
// `TAKEN` turns a nested frame into a dropped one instead of interleaved bytes.
unsafe impl defmt::Logger for Logger {
    fn acquire() {
        if TAKEN.swap(true, Ordering::Acquire) {
            return;
        }
        // SAFETY: exclusive while TAKEN is held.
        let enc = &raw mut ENCODER;
        unsafe { (*enc).start_frame(sink) }
    }

    unsafe fn flush() {}

    unsafe fn release() {
        // SAFETY: called after `acquire` by the same context.
        let enc = &raw mut ENCODER;
        unsafe { (*enc).end_frame(sink) }
        TAKEN.store(false, Ordering::Release);
    }

    unsafe fn write(bytes: &[u8]) {
        // SAFETY: called between `acquire` and `release`.
        let enc = &raw mut ENCODER;
        unsafe { (*enc).write(bytes, sink) }
    }
}
