//! Firmware: `ext1515` with the fixed-point likelihood path (the soft-float comparison).
#![cfg_attr(target_os = "none", no_std, no_main)]
// `deny`, not `forbid`: the recovery buffer the macro declares lives in `.uninit` (see
// `fw_example::firmware_main!`), which takes one `unsafe` block there.
#![deny(unsafe_code)]

fw_example::firmware_main!(shm_missions::configs::ext1515fx::Config);
