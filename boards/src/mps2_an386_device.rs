//! The `mps2-an386` interrupt lines as a device description for RTIC (feature `device`):
//! the `Interrupt` enum and `NVIC_PRIO_BITS` an `#[rtic::app(device = ...)]` names, and the
//! vector table's interrupt part (`__INTERRUPTS`, which cortex-m-rt's `device` feature expects
//! from a device crate). No peripheral access crate for this board exists; this is the part of
//! one RTIC needs. Lines follow the AN386 application note (the same map as QEMU `mps2.c`);
//! every handler not defined elsewhere is cortex-m-rt's `DefaultHandler` (`device.x`).
//!
//! The vector table is a `#[no_mangle]` static of handler addresses, and implementing
//! `InterruptNumber` is an `unsafe impl`: the uses of `unsafe` here.
#![allow(unsafe_code)]

/// Priority bits the NVIC implements (QEMU's v7-M NVIC implements 8; 3 is what the AN386 FPGA
/// image of a Cortex-M4 has, and the fewer bits RTIC is told of, the coarser its levels only).
pub const NVIC_PRIO_BITS: u8 = 3;

/// The `mps2-an386` interrupt lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
#[allow(missing_docs, clippy::upper_case_acronyms)]
pub enum Interrupt {
    UART0RX = 0,
    UART0TX = 1,
    UART1RX = 2,
    UART1TX = 3,
    UART2RX = 4,
    UART2TX = 5,
    GPIO0 = 6,
    GPIO1 = 7,
    TIMER0 = 8,
    TIMER1 = 9,
    DUALTIMER = 10,
    SPI = 11,
    UARTOVF = 12,
    ETHERNET = 13,
}

/// The lines under the name RTIC's expansion checks a handler's line against (a peripheral
/// access crate's `rt` feature exports the same).
pub use self::Interrupt as interrupt;

// SAFETY: every variant is a line number of this board (below the 32 lines QEMU's `mps2-an386`
// NVIC has), which is what `InterruptNumber` requires.
unsafe impl cortex_m::interrupt::InterruptNumber for Interrupt {
    fn number(self) -> u16 {
        self as u16
    }
}

/// One entry of the vector table: a handler's address.
#[derive(Clone, Copy)]
#[repr(C)]
#[allow(missing_debug_implementations)]
pub struct Vector {
    handler: unsafe extern "C" fn(),
}

unsafe extern "C" {
    fn UART0RX();
    fn UART0TX();
    fn UART1RX();
    fn UART1TX();
    fn UART2RX();
    fn UART2TX();
    fn GPIO0();
    fn GPIO1();
    fn TIMER0();
    fn TIMER1();
    fn DUALTIMER();
    fn SPI();
    fn UARTOVF();
    fn ETHERNET();
    fn DefaultHandler();
}

/// Interrupt lines of QEMU's `mps2-an386` NVIC.
const LINES: usize = 32;
/// The interrupt part of the vector table: lines 0 to 13 by name, the rest of the 32 lines
/// cortex-m-rt's `DefaultHandler`.
#[link_section = ".vector_table.interrupts"]
#[no_mangle]
pub static __INTERRUPTS: [Vector; LINES] = {
    let named: [unsafe extern "C" fn(); 14] = [
        UART0RX, UART0TX, UART1RX, UART1TX, UART2RX, UART2TX, GPIO0, GPIO1, TIMER0, TIMER1,
        DUALTIMER, SPI, UARTOVF, ETHERNET,
    ];
    let mut table = [Vector {
        handler: DefaultHandler,
    }; LINES];
    let mut line = 0;
    while line < named.len() {
        table[line] = Vector {
            handler: named[line],
        };
        line += 1;
    }
    table
};
