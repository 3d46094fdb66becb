//! Firmware: `ext1515` with the fixed-point likelihood path (the soft-float comparison).
#![cfg_attr(target_os = "none", no_std, no_main)]
#![forbid(unsafe_code)]

fw_example::firmware_main!(fw_example::configs::ext1515fx::Config);
