//! Output and exit through semihosting, and the panic handler.
//!
//! A trace line goes to the semihosting console (or, with the `defmt` feature, through the
//! defmt logger, whose decoded output is the same text); the exit status goes back to QEMU
//! (`SYS_EXIT_EXTENDED`). Every line written kicks the board's watchdog too: a mission that
//! still reports is alive.
#![deny(unsafe_code)]

/// Writes a line and a newline to the semihosting console, and kicks the watchdog.
#[cfg(not(feature = "defmt"))]
pub fn line(text: &[u8]) {
    crate::board::kick();
    raw_line(text);
}

/// Bytes of the longest line written in one console write; a longer one is written in pieces.
#[cfg(not(feature = "defmt"))]
const ONE_WRITE: usize = 256;

/// Writes a line and a newline to the semihosting console without kicking the watchdog (for
/// work that must not keep a hung mission alive, such as a telemetry task). A line of up to
/// `ONE_WRITE` bytes with its newline is one console write (one semihosting call, which an
/// interrupt cannot split), so that lines written at two priorities never interleave.
#[cfg(not(feature = "defmt"))]
pub fn raw_line(text: &[u8]) {
    use semihosting::io::Write;
    let Ok(mut out) = semihosting::io::stdout() else {
        return;
    };
    let mut buf = [0u8; ONE_WRITE];
    if let Some(line) = buf.get_mut(..=text.len()) {
        let (head, nl) = line.split_at_mut(text.len());
        head.copy_from_slice(text);
        nl.fill(b'\n');
        let _ = out.write_all(line);
    } else {
        let _ = out.write_all(text);
        let _ = out.write_all(b"\n");
    }
}

/// Logs a line through defmt (the decoded output equals the text trace), and kicks the
/// watchdog. A line that is not UTF-8 (the trace is ASCII) is logged as its bytes.
#[cfg(feature = "defmt")]
pub fn line(text: &[u8]) {
    crate::board::kick();
    raw_line(text);
}

/// Logs a line through defmt without kicking the watchdog.
#[cfg(feature = "defmt")]
pub fn raw_line(text: &[u8]) {
    match core::str::from_utf8(text) {
        Ok(s) => defmt::println!("{=str}", s),
        Err(_) => defmt::println!("{=[u8]}", text),
    }
}

/// Ends the QEMU run: exit status 0 on success, 1 on failure (SYS_EXIT_EXTENDED).
pub fn exit(ok: bool) -> ! {
    semihosting::process::exit(if ok { 0 } else { 1 })
}

#[cfg(not(feature = "no-panic-check"))]
#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    // `PANIC at file:line`, built without `core::fmt` (its panic paths and flash).
    let mut text = [0u8; 160];
    let mut n = 0;
    let mut put = |b: &[u8]| {
        for &c in b {
            if let Some(slot) = text.get_mut(n) {
                *slot = c;
                n += 1;
            }
        }
    };
    put(b"PANIC");
    if let Some(loc) = info.location() {
        let mut digits = [0u8; 10];
        put(b" at=");
        put(loc.file().as_bytes());
        put(b":");
        put(crate::digits::decimal(loc.line(), &mut digits));
    }
    line(text.get(..n).unwrap_or(&[]));
    semihosting::process::exit(101)
}

#[cfg(feature = "no-panic-check")]
#[allow(unsafe_code)]
mod no_panic {
    // Never defined anywhere: if any panic path survives optimisation, the reference to this
    // symbol survives with it and the link fails with
    // "undefined symbol: shm_fw_panic_path_survived_optimisation".
    unsafe extern "C" {
        safe fn shm_fw_panic_path_survived_optimisation() -> !;
    }

    #[panic_handler]
    fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
        shm_fw_panic_path_survived_optimisation()
    }
}
