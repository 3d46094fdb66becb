//! Integration tests live in `tests/tests/`; this library holds what several of them share.
#![allow(clippy::unwrap_used, clippy::expect_used)]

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
