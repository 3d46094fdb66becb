//! Integration tests live in `tests/tests/`; this library holds what several of them share.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

/// Stack of the threads the tests build agents on: an agent's constructor produces the whole
/// value (trees of tens of MB on the host) before it is boxed.
pub const BIG_STACK: usize = 256 << 20;

/// Runs `f` on a thread with a [`BIG_STACK`] stack and returns its result; a panic in `f`
/// fails the calling test.
pub fn on_big_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(BIG_STACK)
        .spawn(f)
        .expect("spawn a test thread")
        .join()
        .expect("the test thread panicked")
}

/// The workspace's root (the parent of this crate).
pub fn workspace() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Cargo's target directory: `$CARGO_TARGET_DIR`, or the workspace's `target/`.
pub fn target_dir() -> std::path::PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| workspace().join("target"))
}

/// The cargo that runs the tests (`$CARGO`), for the tests that build firmware.
pub fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// A file of the workspace, by its path from the root; a missing file fails the test.
pub fn read_workspace_file(rel: &str) -> String {
    std::fs::read_to_string(workspace().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// A decimal number as the docs write it, with a space between groups of three: `12 345`.
pub fn spaced(digits: &str) -> String {
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn numbers_are_spaced_as_the_docs_write_them() {
        assert_eq!(super::spaced("794"), "794");
        assert_eq!(super::spaced("1827"), "1 827");
        assert_eq!(super::spaced("77940"), "77 940");
    }
}
