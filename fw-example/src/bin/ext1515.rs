//! Firmware: extended RockSample 15×15, 15 rocks, D = 50, 20 fixed-seed episodes with the SHM planner, then a checkpoint-and-restart check.
#![cfg_attr(target_os = "none", no_std, no_main)]
// `deny`, not `forbid`: the recovery buffer the macro declares lives in `.uninit` (see
// `fw_example::firmware_main!`), which takes one `unsafe` block there.
#![deny(unsafe_code)]

fw_example::firmware_main!(shm_missions::configs::ext1515::Config);
