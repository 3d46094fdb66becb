//! Fuzz target `checkpoint`: see `shm_fuzz::checkpoint_blob` for the input layout and the checked properties.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| shm_fuzz::checkpoint_blob(data));
