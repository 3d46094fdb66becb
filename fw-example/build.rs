//! Passes the runtime's linker scripts to the firmware binaries (the board's memory map comes
//! from `shm-boards`' build script, on the same search path).
//!
//! Only firmware targets (`target_os = "none"`) get linker arguments; the host build of the
//! library and of the binary stubs is left alone.
use std::env;

fn main() {
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if os != "none" {
        return;
    }
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    if env::var_os("CARGO_FEATURE_DEFMT").is_some() {
        println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
    }
}
