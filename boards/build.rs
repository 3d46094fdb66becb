//! Puts the board's memory map (`memory.x`) where the linker finds it.
//!
//! Only firmware targets (`target_os = "none"`) get a map; the host build of this crate is left
//! alone. The search path reaches the final link of every firmware that depends on this crate;
//! the firmware crate itself passes `-Tlink.x` (the runtime's script, which includes `memory.x`).
use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=memory-cortex-m.x");
    println!("cargo:rerun-if-changed=memory-riscv.x");
    println!("cargo:rerun-if-changed=device.x");
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    if os != "none" {
        return;
    }
    let src = match arch.as_str() {
        "arm" => "memory-cortex-m.x",
        "riscv32" | "riscv64" => "memory-riscv.x",
        other => {
            println!("cargo:warning=shm-boards: no memory map for target arch {other}");
            return;
        }
    };
    let out = PathBuf::from(env::var("OUT_DIR").unwrap_or_else(|_| ".".into()));
    let text = fs::read_to_string(src).unwrap_or_default();
    if fs::write(out.join("memory.x"), text).is_err() {
        println!("cargo:warning=shm-boards: cannot write memory.x");
    }
    // The interrupt handlers' defaults, which cortex-m-rt's `device` feature includes.
    if arch == "arm" && env::var_os("CARGO_FEATURE_DEVICE").is_some() {
        let text = fs::read_to_string("device.x").unwrap_or_default();
        if fs::write(out.join("device.x"), text).is_err() {
            println!("cargo:warning=shm-boards: cannot write device.x");
        }
    }
    println!("cargo:rustc-link-search={}", out.display());
}
