//! The host C program (`tests/c/host.c`) against the Rust host run: compiles it with the
//! system C compiler (`$CC`, default `cc`), links it with this package's static library
//! (`libshm_ffi-<hash>.a`, built by cargo next to the test binary), runs every exported agent's 20
//! firmware episodes and its checkpoint-and-restart check, and compares the output line by
//! line with `shm_missions::configs::run_by_name` (what `memory-budget host-trace <config>`
//! prints). The host traces carry no instruction counts, so the lines must be equal in full.
//!
//! A debug build compares 3 episodes per agent only; the 20-episode comparison is
//! `cargo test --release -p shm-ffi --test c_host` (about 5 s of test time).
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic
use std::path::{Path, PathBuf};
use std::process::Command;

/// Episodes per agent: the firmware's 20 in a release build (what `.ci/ffi` and `.ci/run` run);
/// 3 in a debug build, where planning is tens of times slower.
const EPISODES: u64 = if cfg!(debug_assertions) { 3 } else { 20 };

/// `target/<profile>`: the test binary lives in its `deps/`.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps/<test>")
        .to_path_buf()
}

/// The static library cargo built for this test run: as a dependency of the tests it stays in
/// `deps/` under a hashed name (`libshm_ffi-<hash>.a`); the newest one is this build's.
fn static_lib(dir: &Path) -> PathBuf {
    let deps = std::fs::read_dir(dir.join("deps")).expect("target/<profile>/deps");
    deps.filter_map(Result::ok)
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with("libshm_ffi-") && n.ends_with(".a")
        })
        .max_by_key(|e| e.metadata().and_then(|m| m.modified()).ok())
        .map(|e| e.path())
        .expect("libshm_ffi-*.a in deps/ (crate-type staticlib)")
}

fn build_c_program() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = profile_dir();
    let lib = static_lib(&dir);
    let out = dir.join("shm-ffi-host-c");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args([
            "-std=c11",
            "-O2",
            "-ffp-contract=off",
            "-Wall",
            "-Wextra",
            "-Werror",
        ])
        .arg("-I")
        .arg(manifest.join("include"))
        .arg(manifest.join("tests/c/host.c"))
        .arg(&lib)
        .args([
            "-lgcc_s",
            "-lutil",
            "-lrt",
            "-lpthread",
            "-lm",
            "-ldl",
            "-lc",
            "-o",
        ])
        .arg(&out)
        .status()
        .unwrap_or_else(|e| panic!("cannot run {cc}: {e}"));
    assert!(status.success(), "{cc} failed on host.c");
    out
}

fn rust_trace(name: &'static str) -> Vec<String> {
    std::thread::Builder::new()
        .stack_size(64 << 20)
        .spawn(move || {
            let mut lines = Vec::new();
            let ok = shm_missions::configs::run_by_name(name, EPISODES, &mut |l| {
                lines.push(l.as_str().to_string());
            });
            assert_eq!(ok, Some(true), "the Rust host run of {name}");
            lines
        })
        .expect("thread")
        .join()
        .expect("Rust host run")
}

fn compare(program: &Path, name: &'static str) {
    let blob = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/cuprite/model.bin");
    let out = Command::new(program)
        .args([name, &EPISODES.to_string()])
        .arg(blob)
        .output()
        .expect("run the C program");
    assert!(
        out.status.success(),
        "C program failed for {name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c = String::from_utf8(out.stdout).expect("UTF-8");
    let c: Vec<&str> = c.lines().collect();
    let rust = rust_trace(name);
    for (i, (r, c)) in rust.iter().zip(&c).enumerate() {
        assert_eq!(c, r, "{name}: line {} differs", i + 1);
    }
    assert_eq!(c.len(), rust.len(), "{name}: line count");
    let episodes = c.iter().filter(|l| l.starts_with("EPISODE ")).count();
    assert_eq!(episodes as u64, EPISODES);
    assert!(c
        .last()
        .is_some_and(|l| l.starts_with("RESTART ") && l.ends_with(" identical=1")));
    eprintln!(
        "{name}: {} lines, {episodes} episodes identical to the Rust host run",
        c.len()
    );
}

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler and a native program")]
fn c_program_prints_the_rust_host_trace_for_ext78_vent_and_cuprite() {
    let program = build_c_program();
    compare(&program, "vent");
    compare(&program, "ext78");
    compare(&program, "cuprite");
}
