//! The committed header `include/shm_ffi_vent.h` is what cbindgen generates from this crate
//! now (`ffi/tests/support/cbindgen_header.rs`). To update it:
//! `cd ffi/vent && RUSTC_BOOTSTRAP=1 cbindgen --config cbindgen.toml --crate shm-ffi-vent --output include/shm_ffi_vent.h`.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic

#[path = "../../tests/support/cbindgen_header.rs"]
mod cbindgen_header;

#[test]
fn committed_header_is_up_to_date() {
    cbindgen_header::check(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")),
        "shm-ffi-vent",
        "include/shm_ffi_vent.h",
    );
}
