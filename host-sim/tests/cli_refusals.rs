//! Every bad command line of `docs/hostile-inputs.md` ("The command line") against the real
//! binary: the exit code, the message, and that nothing was written. The cases are read from
//! the doc's table, so a row without a passing test cannot exist.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_shm-sim");

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shm-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every path under `d`, relative to it.
fn tree(d: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let mut stack = vec![d.to_path_buf()];
    while let Some(p) = stack.pop() {
        for e in std::fs::read_dir(&p).unwrap() {
            let path = e.unwrap().path();
            out.insert(path.strip_prefix(d).unwrap().to_path_buf());
            if path.is_dir() {
                stack.push(path);
            }
        }
    }
    out
}

fn run(cwd: &Path, args: &[String]) -> Output {
    run_env(cwd, args, &[])
}

/// `run` with extra environment variables (and none of Slurm's from the caller's environment).
fn run_env(cwd: &Path, args: &[String], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(BIN);
    c.args(args).current_dir(cwd);
    for v in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "SLURM_ARRAY_TASK_STEP",
        "SHM_COMMIT",
    ] {
        c.env_remove(v);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

/// The tiny sharded study the merge rows use: shard `shard` (or none: "") with `sims`
/// simulations into `out`, with `env`.
fn tiny_study(d: &Path, shard: &str, sims: &str, out: &str, env: &[(&str, &str)]) {
    let mut args: Vec<String> = [
        "rocksample",
        "--trials",
        "2",
        "--maps",
        "5x5",
        "--dims",
        "5",
        "--max-steps",
        "2",
        "--particles",
        "50",
        "--sims",
        sims,
        "--out",
        out,
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    if !shard.is_empty() {
        args.extend(["--shard".to_string(), shard.to_string()]);
    }
    let o = run_env(d, &args, env);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

struct Case {
    command: String,
    exit: i32,
    message: String,
}

/// The rows between the `cli-cases` markers of the doc.
fn cases() -> Vec<Case> {
    let doc = std::fs::read_to_string(workspace().join("docs/hostile-inputs.md")).unwrap();
    let start = doc.find("<!-- cli-cases: begin -->").expect("begin marker");
    let end = doc.find("<!-- cli-cases: end -->").expect("end marker");
    let tick = |cell: &str| cell.trim().trim_matches('`').to_string();
    doc[start..end]
        .lines()
        .filter(|l| l.starts_with("| `shm-sim"))
        .map(|l| {
            let cells: Vec<&str> = l.trim().trim_matches('|').split(" | ").collect();
            assert_eq!(cells.len(), 3, "row {l}");
            Case {
                command: tick(cells[0]),
                exit: cells[1].trim().parse().unwrap(),
                message: tick(cells[2]),
            }
        })
        .collect()
}

/// The fixtures the rows name, made in `d`: `{file}`, `{dir}`, `{shipped}`, and the shard
/// files `{shard1}` (1/2), `{shard2x}` (2/2, other settings), `{shard2c}` (2/2, another commit),
/// `{shard1dup}` (a copy of `{shard1}`), `{shardcut}` (`{shard1}` cut in half), `{empty}`,
/// `{dangling}` (a link to nothing), `{socket}` (a Unix socket), `{long}` (a 240-byte name),
/// `{big}` (2 MiB of zeros), `{bom}` / `{extra}` (a map file with a byte-order mark / an
/// unknown field).
fn fixtures(d: &Path) -> Vec<(&'static str, String)> {
    std::fs::write(d.join("garbage.bin"), b"not a model, not JSON").unwrap();
    std::fs::create_dir_all(d.join("adir")).unwrap();
    tiny_study(d, "1/2", "5", "s1", &[]);
    tiny_study(d, "2/2", "6", "s2x", &[]);
    tiny_study(d, "2/2", "5", "s2c", &[("SHM_COMMIT", "0ther")]);
    std::fs::create_dir_all(d.join("dup")).unwrap();
    std::fs::copy(
        d.join("s1/shard-1-of-2.shard"),
        d.join("dup/shard-1-of-2.shard"),
    )
    .unwrap();
    let whole = std::fs::read(d.join("s1/shard-1-of-2.shard")).unwrap();
    std::fs::create_dir_all(d.join("cut")).unwrap();
    std::fs::write(d.join("cut/shard-1-of-2.shard"), &whole[..whole.len() / 2]).unwrap();
    std::fs::write(d.join("empty.shard"), b"").unwrap();
    std::os::unix::fs::symlink("nowhere/x.json", d.join("dangling.json")).unwrap();
    std::fs::File::create(d.join("big.bin"))
        .unwrap()
        .set_len(2 << 20)
        .unwrap();
    let map = r#"[{"size": 7, "start": [0, 3], "rocks": [[2, 0]], "good": [true]}]"#;
    std::fs::write(d.join("bom.json"), format!("\u{feff}{map}")).unwrap();
    std::fs::write(
        d.join("extra.json"),
        map.replace("\"good\"", "\"colour\": 1, \"good\""),
    )
    .unwrap();
    // Three tiny `rocksample-classic --json` files for `paired`: 2 episodes at 5 and 6
    // simulations; another seed; another number of episodes.
    for (name, extra) in [
        ("classic.json", ["--sims", "5,6"]),
        ("classic2.json", ["--seed", "2"]),
        ("classic3.json", ["--trials", "3"]),
    ] {
        let mut args: Vec<String> = ["rocksample-classic", "--trials", "2", "--sims", "5"]
            .iter()
            .chain(["--max-steps", "2", "--threads", "1", "--json", name].iter())
            .map(|s| s.to_string())
            .collect();
        for pair in extra.chunks(2) {
            let i = args.iter().position(|a| a == pair[0]);
            match i {
                Some(i) => args[i + 1] = pair[1].into(),
                None => args.extend(pair.iter().map(|s| s.to_string())),
            }
        }
        let o = run(d, &args);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let socket = d.join("socket.json");
    drop(std::os::unix::net::UnixListener::bind(&socket).unwrap());
    let shipped = workspace().join("data/cuprite/model.bin");
    vec![
        ("{file}", "garbage.bin".into()),
        ("{dir}", "adir".into()),
        ("{shipped}", shipped.display().to_string()),
        ("{shard1}", "s1/shard-1-of-2.shard".into()),
        ("{shard2x}", "s2x/shard-2-of-2.shard".into()),
        ("{shard2c}", "s2c/shard-2-of-2.shard".into()),
        ("{shard1dup}", "dup/shard-1-of-2.shard".into()),
        ("{shardcut}", "cut/shard-1-of-2.shard".into()),
        ("{empty}", "empty.shard".into()),
        ("{dangling}", "dangling.json".into()),
        ("{socket}", "socket.json".into()),
        ("{long}", "l".repeat(240)),
        ("{big}", "big.bin".into()),
        ("{bom}", "bom.json".into()),
        ("{extra}", "extra.json".into()),
        ("{classic}", "classic.json".into()),
        ("{classic2}", "classic2.json".into()),
        ("{classic3}", "classic3.json".into()),
    ]
}

#[test]
fn every_bad_command_line_of_the_doc_is_refused_with_its_message_and_writes_nothing() {
    let d = scratch("refusals");
    let subs = fixtures(&d);
    let fill = |s: &str| {
        subs.iter()
            .fold(s.to_string(), |acc, (k, v)| acc.replace(k, v))
    };
    let before = tree(&d);
    let cases = cases();
    assert!(cases.len() >= 40, "only {} rows found", cases.len());
    let mut failures = Vec::new();
    for c in &cases {
        let line = fill(&c.command);
        let args: Vec<String> = line.split_whitespace().skip(1).map(String::from).collect();
        let o = run(&d, &args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let want = fill(&c.message);
        if o.status.code() != Some(c.exit) {
            failures.push(format!(
                "{line}: exit {:?}, want {}: {stderr}",
                o.status.code(),
                c.exit
            ));
        } else if !stderr.contains(&want) {
            failures.push(format!("{line}: message lacks `{want}`: {stderr}"));
        } else if stderr.contains("panicked") {
            failures.push(format!("{line}: panicked: {stderr}"));
        }
        let after = tree(&d);
        if after != before {
            let new: Vec<_> = after.difference(&before).collect();
            failures.push(format!("{line}: wrote {new:?}"));
            for p in new {
                let _ =
                    std::fs::remove_file(d.join(p)).or_else(|_| std::fs::remove_dir_all(d.join(p)));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_count_of_refused_command_lines_quoted_in_the_readme_and_results_is_the_tables() {
    // The pages quote "N bad command lines"; N must be the number of rows the test above runs.
    let n = cases().len();
    for page in ["README.md", "docs/results.md"] {
        let text = std::fs::read_to_string(workspace().join(page)).unwrap();
        let quoted: Vec<usize> = text
            .match_indices(" bad command lines")
            .filter_map(|(i, _)| {
                let head = &text[..i];
                let digits: String = head
                    .chars()
                    .rev()
                    .take_while(char::is_ascii_digit)
                    .collect::<Vec<_>>()
                    .into_iter()
                    .rev()
                    .collect();
                digits.parse().ok()
            })
            .collect();
        assert!(!quoted.is_empty(), "{page} quotes no count");
        assert!(
            quoted.iter().all(|&q| q == n),
            "{page} quotes {quoted:?} bad command lines; the table has {n}"
        );
    }
}

#[test]
fn a_good_command_line_writes_its_outputs_relative_to_the_current_directory() {
    // The control of the test above: the same binary, fixtures and scratch directory accept a
    // valid run and write where the rule says, so the refusals are not a broken binary.
    let d = scratch("accepts");
    let subs = fixtures(&d);
    let shard1 = &subs.iter().find(|(k, _)| *k == "{shard1}").unwrap().1;
    let args: Vec<String> = ["cuprite", "--trials", "2", "--sims", "20"]
        .iter()
        .map(|s| (*s).to_string())
        .collect();
    let o = run(&d, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["table.md", "table.csv", "table.json", "paths.svg"] {
        assert!(d.join("results/cuprite/latest").join(f).is_file(), "{f}");
    }
    let md = std::fs::read_to_string(d.join("results/cuprite/latest/table.md")).unwrap();
    assert!(
        md.contains("Command: `shm-sim cuprite --trials 2 --sims 20`"),
        "{md}"
    );
    assert!(md.contains("paired t-test over the 2 trials"), "{md}");
    assert!(md.contains("take the full table (100 trials)"), "{md}");
    // The merge of both shards writes the unsharded run's episodes, byte for byte.
    tiny_study(&d, "2/2", "5", "s2", &[]);
    tiny_study(&d, "", "5", "whole", &[]);
    let args: Vec<String> = ["rocksample-merge", shard1, "s2", "--out", "m"]
        .iter()
        .map(|s| (*s).to_string())
        .collect();
    let o = run(&d, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join("m/raw.json").is_file() && d.join("m/table.md").is_file());
    let merged = std::fs::read(d.join("m/episodes.jsonl")).unwrap();
    assert!(!merged.is_empty());
    assert_eq!(
        merged,
        std::fs::read(d.join("whole/episodes.jsonl")).unwrap()
    );
    // --status says how far each shard is.
    let args: Vec<String> = ["rocksample-merge", "--status", "s1"]
        .iter()
        .map(|s| (*s).to_string())
        .collect();
    let o = run(&d, &args);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success()
            && text.contains("shard 1/2: done, 2 records")
            && text.contains("shard 2/2: not started"),
        "{text}"
    );
    // A Slurm array task picks the shard when --shard is absent: the same bytes as the flag.
    let slurm = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "2"),
    ];
    tiny_study(&d, "", "5", "slurm2", &slurm);
    assert_eq!(
        std::fs::read(d.join("slurm2/shard-2-of-2.shard")).unwrap(),
        std::fs::read(d.join("s2/shard-2-of-2.shard")).unwrap(),
        "the Slurm task's shard differs from --shard 2/2's"
    );
    let _ = std::fs::remove_dir_all(&d);
}
