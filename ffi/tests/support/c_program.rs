//! The C test program's driver, shared by `tests/c_host.rs` (shm-ffi: ext78, cuprite) and
//! `vent/tests/c_host.rs` (the vent crate): compile `tests/c/host.c` with the system C compiler
//! (`$CC`, default `cc`) against a package's static library, run an agent's episodes and its
//! checkpoint-and-restart check, and compare the output line by line with
//! `shm_missions::configs::run_by_name` (what `memory-budget host-trace <config>` prints).
//!
//! A debug build compares 3 episodes per agent only; the 20-episode comparison is the
//! release build's.
use std::path::{Path, PathBuf};
use std::process::Command;

/// Episodes per agent: the firmware's 20 in a release build (what `.ci/ffi` and `.ci/run` run);
/// 3 in a debug build, where planning is tens of times slower.
pub const EPISODES: u64 = if cfg!(debug_assertions) { 3 } else { 20 };

/// `target/<profile>`: the test binary lives in its `deps/`.
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps/<test>")
        .to_path_buf()
}

/// The static library cargo built for this test run: as a dependency of the tests it stays in
/// `deps/` under a hashed name (`lib<crate>-<hash>.a`). The same crate built with other
/// features (shm-ffi without its benchmark agents, as the vent crate's dependency) sits beside
/// it under another hash, so the library is the newest one whose symbol table names `symbol`.
fn static_lib(dir: &Path, krate: &str, symbol: &str) -> PathBuf {
    let prefix = format!("lib{krate}-");
    let deps = std::fs::read_dir(dir.join("deps")).expect("target/<profile>/deps");
    deps.filter_map(Result::ok)
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with(&prefix) && n.ends_with(".a")
        })
        .filter(|e| {
            std::fs::read(e.path())
                .is_ok_and(|b| b.windows(symbol.len()).any(|w| w == symbol.as_bytes()))
        })
        .max_by_key(|e| e.metadata().and_then(|m| m.modified()).ok())
        .map(|e| e.path())
        .unwrap_or_else(|| panic!("{prefix}*.a exporting {symbol} in deps/ (crate-type staticlib)"))
}

/// Compiles `<ffi>/tests/c/<source>` with `defines` and the headers of `include`, linked with
/// the static library of `krate` (this test's package) that exports `symbol`, into
/// `target/<profile>/<name>`.
pub fn build_c_program(
    ffi: &Path,
    source: &str,
    krate: &str,
    symbol: &str,
    include: &Path,
    defines: &[&str],
    name: &str,
) -> PathBuf {
    let host_c = ffi.join("tests/c").join(source);
    let dir = profile_dir();
    let lib = static_lib(&dir, krate, symbol);
    let out = dir.join(name);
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
        .args(defines)
        .arg("-I")
        .arg(include)
        .arg(host_c)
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
    assert!(status.success(), "{cc} failed on {source}");
    out
}

/// The Rust host run of a configuration: the lines the C program must print.
pub fn rust_trace(name: &'static str) -> Vec<String> {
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

/// Runs the C program for agent `name` and requires its lines equal to the Rust host run;
/// returns them.
/// `blob` is the cuprite model blob's path (the program ignores it for the other agents).
pub fn compare(program: &Path, name: &'static str, blob: &Path) -> Vec<String> {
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
    c.iter().map(|l| (*l).to_string()).collect()
}

/// Runs `program` with `args`, requires it to succeed, and returns its lines.
#[allow(dead_code)] // not every test file that includes this module runs the refusal modes
pub fn run(program: &Path, args: &[&str]) -> Vec<String> {
    let out = Command::new(program)
        .args(args)
        .output()
        .expect("run the C program");
    assert!(
        out.status.success(),
        "C program {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .expect("UTF-8")
        .lines()
        .map(str::to_string)
        .collect()
}

/// What `host refusals <agent>` must print: each bad observation of a sensing action with
/// its status and the detail `shm_<agent>_last_observation_error` gives, then the accessor's
/// own refusals (null, misaligned, null output, a cleared block).
#[allow(dead_code)] // not every test file that includes this module runs the refusal modes
pub fn expected_refusals(agent: &str) -> Vec<String> {
    use shm_ffi::ShmStatus as S;
    let bad = S::BadObservation as i32;
    let cases = [
        ("none", bad, "wrong_length"),
        ("nan", bad, "non_finite"),
        ("huge", bad, "out_of_range"),
        ("subnormal", bad, "subnormal"),
        ("short", bad, "wrong_length"),
        ("long", bad, "wrong_length"),
        ("no_such_action", S::BadAction as i32, "no_such_action"),
        ("move_with_observation", bad, "unexpected_observation"),
        ("valid", S::Ok as i32, "none"),
        ("again", S::OutOfOrder as i32, "none"),
    ];
    let mut lines: Vec<String> = cases
        .iter()
        .map(|(case, status, detail)| {
            format!("REFUSED cfg={agent} case={case} status={status} detail={detail}")
        })
        .collect();
    for (what, status) in [
        ("block=null", S::NullPointer),
        ("block=misaligned", S::Misaligned),
        ("out=null", S::NullPointer),
        ("block=cleared", S::NotInitialised),
    ] {
        lines.push(format!(
            "ACCESSOR cfg={agent} {what} status={}",
            status as i32
        ));
    }
    lines
}
