//! Firmware: Cuprite exploration with the trained model blob embedded (validated at start), 20 fixed-seed episodes, then a checkpoint-and-restart check.
#![cfg_attr(target_os = "none", no_std, no_main)]
// `deny`, not `forbid`: the recovery buffer the macro declares lives in `.uninit` (see
// `fw_example::firmware_main!`), which takes one `unsafe` block there.
#![deny(unsafe_code)]

fw_example::firmware_main!(shm_missions::configs::cuprite::Config);
