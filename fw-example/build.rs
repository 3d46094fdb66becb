//! Picks the memory map for the firmware target and the linker scripts of its runtime.
//!
//! Only firmware targets (`target_os = "none"`) get linker arguments; the host build of the
//! library and of the binary stubs is left alone.
use std::{env, fs, path::PathBuf};

fn main() {
    println!("cargo:rerun-if-changed=memory-cortex-m.x");
    println!("cargo:rerun-if-changed=memory-riscv.x");
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    if os != "none" {
        return;
    }
    let src = match arch.as_str() {
        "arm" => "memory-cortex-m.x",
        "riscv32" => "memory-riscv.x",
        other => {
            println!("cargo:warning=fw-example: no memory map for target arch {other}");
            return;
        }
    };
    let out = PathBuf::from(env::var("OUT_DIR").unwrap_or_else(|_| ".".into()));
    let text = fs::read_to_string(src).unwrap_or_default();
    if fs::write(out.join("memory.x"), text).is_err() {
        println!("cargo:warning=fw-example: cannot write memory.x");
    }
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    if env::var_os("CARGO_FEATURE_DEFMT").is_some() {
        println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
    }
}
