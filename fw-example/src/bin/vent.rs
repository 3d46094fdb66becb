//! Firmware: hydrothermal vent prospecting (the worked example of a user's own problem), 20 fixed-seed episodes with the SHM planner, then a checkpoint-and-restart check.
#![cfg_attr(target_os = "none", no_std, no_main)]
// `deny`, not `forbid`: the recovery buffer in `.uninit` is declared by the board crate's
// `shm_boards::uninit_buffer!` (through `fw_example::firmware_main!`), whose expansion allows
// its one `unsafe` block; that block and its safety argument are in `boards/src/uninit.rs`.
#![deny(unsafe_code)]

fw_example::firmware_main!(shm_missions::configs::vent::Config);
