//! RAM that outlives a reset: a byte buffer in `.uninit`, which neither runtime (cortex-m-rt,
//! riscv-rt) clears at start, so a reset by a fault handler or the watchdog finds it as it was.
//! The firmware's two checkpoint slots live there (`shm_flight::storage::RamSlots`).
//!
//! [`uninit_buffer!`](crate::uninit_buffer) declares one: Rust has no generic statics, so the
//! buffer of a configuration's size is a macro expansion in the firmware binary, and its one
//! `unsafe` block, with its safety argument, is this crate's.

/// Declares a `static` byte buffer of `$bytes` in `.uninit.shm_recovery` and `fn $take() ->
/// Option<&'static mut [u8]>`, which hands it out the first time only (a flag in `.bss`,
/// cleared at every reset).
///
/// ```ignore
/// shm_boards::uninit_buffer!(fn recovery() -> [u8; RECOVERY_BYTES]);
/// ```
#[macro_export]
macro_rules! uninit_buffer {
    (fn $take:ident() -> [u8; $bytes:expr]) => {
        /// The buffer, in RAM the runtime does not clear at reset, so that a reset finds the
        /// mission's last checkpoints (`shm_flight::recovery`).
        #[allow(unsafe_code)]
        #[link_section = ".uninit.shm_recovery"]
        static mut RECOVERY: core::mem::MaybeUninit<[u8; $bytes]> =
            core::mem::MaybeUninit::uninit();
        static RECOVERY_TAKEN: core::sync::atomic::AtomicBool =
            core::sync::atomic::AtomicBool::new(false);

        /// The buffer, the first time only.
        fn $take() -> Option<&'static mut [u8]> {
            if RECOVERY_TAKEN.swap(true, core::sync::atomic::Ordering::Relaxed) {
                return None;
            }
            // SAFETY: the flag (in `.bss`, cleared at every reset) hands the buffer out
            // once, so this is the only reference to it. Every bit pattern is a valid
            // `[u8; N]`, and the bytes are what the RAM holds: zero at power-up under QEMU,
            // the last run's after a reset (`.uninit` is NOLOAD and the runtime leaves it
            // alone). Rust's abstract machine has no memory that outlives a reset; to the
            // compiler the static is an opaque object reached only through this reference,
            // which is the pattern cortex-m-rt documents `.uninit` for. Nothing trusts the
            // bytes before `shm_flight::recovery::find` has checked a record's CRC-32, and the
            // checkpoint's own frame check.
            #[allow(unsafe_code)]
            let buf = unsafe { &mut *(&raw mut RECOVERY).cast::<[u8; $bytes]>() };
            Some(buf.as_mut_slice())
        }
    };
}
