//! Fuzz target `belief_rocksample`: see `shm_fuzz::belief_rocksample` for the input layout and the checked properties.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| shm_fuzz::belief_rocksample(data));
