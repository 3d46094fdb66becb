//! Fuzz target `plan_step`: see `shm_fuzz::plan_step` for the input layout and the checked properties.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| shm_fuzz::plan_step(data));
