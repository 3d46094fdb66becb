//! Fuzz target `model_blob`: see `shm_fuzz::model_blob` for the input layout and the checked properties.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| shm_fuzz::model_blob(data));
