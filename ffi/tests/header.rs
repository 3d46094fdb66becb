//! The committed header `include/shm_ffi.h` is what cbindgen generates from the source now
//! (`support/cbindgen_header.rs`). To update it after changing the interface:
//! `cd ffi && RUSTC_BOOTSTRAP=1 cbindgen --config cbindgen.toml --crate shm-ffi --output include/shm_ffi.h`.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic

#[path = "support/cbindgen_header.rs"]
mod cbindgen_header;

#[test]
#[cfg_attr(miri, ignore = "runs cbindgen")]
fn committed_header_is_up_to_date() {
    cbindgen_header::check(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")),
        "shm-ffi",
        "include/shm_ffi.h",
    );
}
