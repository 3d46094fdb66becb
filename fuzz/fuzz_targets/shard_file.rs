//! Fuzz target `shard_file`: see `shm_fuzz::shard_file` for the checked properties.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| shm_fuzz::shard_file(data));
