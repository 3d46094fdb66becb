//! Merging shard files: every shard exactly once, all from the same command, settings and
//! commit, each complete; anything else is refused with a message naming the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::file::{read, Header};
use crate::spec::{parse, Shard};

/// The shards' common header (its `shard` empty, its `records` the total) and their records,
/// in shard order (1 to n), each shard's in its file's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    /// The header every shard shares.
    pub header: Header,
    /// The records.
    pub records: Vec<String>,
    /// The shard count.
    pub shards: u64,
}

/// Reads and checks `paths` (shard files of one run) and concatenates their records.
///
/// # Errors
/// A message naming the file: unreadable, truncated, edited; from another command, other
/// settings or another commit than the first; of another shard count; a shard given twice; a
/// shard missing (named `i/n`).
pub fn merge(paths: &[PathBuf]) -> Result<Merged, String> {
    let Some(first_path) = paths.first() else {
        return Err("no shard file given".into());
    };
    let mut by_index: BTreeMap<u64, (PathBuf, Vec<String>)> = BTreeMap::new();
    let mut first: Option<(Header, Shard)> = None;
    for p in paths {
        let (h, records) = read(p)?;
        let shard = parse(&h.shard).map_err(|e| format!("{}: {e}", p.display()))?;
        if let Some((f, fs)) = &first {
            let differs = |what: &str, a: &str, b: &str| {
                format!(
                    "{}: shard {} is from {what} {a}, {} (shard {}) from {b}: not one run",
                    p.display(),
                    h.shard,
                    first_path.display(),
                    f.shard
                )
            };
            if h.command != f.command {
                return Err(differs("command", &h.command, &f.command));
            }
            if h.commit != f.commit {
                return Err(differs("commit", &h.commit, &f.commit));
            }
            if h.settings != f.settings {
                return Err(format!(
                    "{}: shard {} was run with other settings than {} ({})",
                    p.display(),
                    h.shard,
                    first_path.display(),
                    settings_diff(&h.settings, &f.settings).join("; ")
                ));
            }
            if shard.count != fs.count {
                return Err(format!(
                    "{}: shard {} is one of {}, {} is one of {}: not one run",
                    p.display(),
                    h.shard,
                    shard.count,
                    first_path.display(),
                    fs.count
                ));
            }
        } else {
            first = Some((h.clone(), shard));
        }
        if let Some((other, _)) = by_index.get(&shard.index) {
            return Err(format!(
                "shard {} given twice: {} and {}",
                h.shard,
                other.display(),
                p.display()
            ));
        }
        by_index.insert(shard.index, (p.clone(), records));
    }
    let Some((header, shard)) = first else {
        return Err("no shard file given".into());
    };
    let missing: Vec<String> = (1..=shard.count)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| format!("{i}/{}", shard.count))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "shard{} {} missing (given: {})",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            paths
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let records: Vec<String> = by_index.into_values().flat_map(|(_, r)| r).collect();
    Ok(Merged {
        header: Header {
            shard: String::new(),
            records: records.len() as u64,
            ..header
        },
        records,
        shards: shard.count,
    })
}

/// The fields in which two settings objects differ, as `name: a vs b` (nested objects as
/// dotted names: `study.sims: 6 vs 5`).
fn settings_diff(a: &serde_json::Value, b: &serde_json::Value) -> Vec<String> {
    let mut out = Vec::new();
    diff_into("", a, b, &mut out);
    out
}

fn diff_into(at: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let name = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                match (x.get(k), y.get(k)) {
                    (Some(p), Some(q)) => diff_into(&name, p, q, out),
                    (p, q) => {
                        let show =
                            |v: Option<&Value>| v.map_or("absent".to_string(), ToString::to_string);
                        out.push(format!("{name}: {} vs {}", show(p), show(q)));
                    }
                }
            }
        }
        _ if a != b => out.push(format!(
            "{}: {a} vs {b}",
            if at.is_empty() { "settings" } else { at }
        )),
        _ => {}
    }
}

/// The shard files `inputs` names: files as given, folders as the `*.shard` files in them.
///
/// # Errors
/// A folder that cannot be read or holds no shard file, named.
pub fn shard_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut paths = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let found = shard_files(p)?;
            if found.is_empty() {
                return Err(format!(
                    "{}: no shard files (*.shard) in this folder",
                    p.display()
                ));
            }
            paths.extend(found);
        } else {
            paths.push(p.clone());
        }
    }
    Ok(paths)
}

/// The shard files (`*.shard`) in `dir`, sorted by name.
///
/// # Errors
/// The folder cannot be read.
pub fn shard_files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let rd = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "shard"))
        .collect();
    v.sort();
    Ok(v)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use crate::file::{render, FORMAT};

    fn write(
        dir: &Path,
        name: &str,
        shard: &str,
        commit: &str,
        seed: u64,
        recs: &[&str],
    ) -> PathBuf {
        let h = Header {
            shm_shard: FORMAT,
            command: "test".into(),
            settings: serde_json::json!({"seed": seed, "trials": 4}),
            commit: commit.into(),
            shard: shard.into(),
            records: recs.len() as u64,
        };
        let r: Vec<String> = recs.iter().map(|s| (*s).to_string()).collect();
        let p = dir.join(name);
        std::fs::write(&p, render(&h, &r).unwrap()).unwrap();
        p
    }

    #[test]
    fn every_bad_set_of_shards_is_refused_naming_the_shard() {
        let d = std::env::temp_dir().join(format!("shm-shard-merge-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let a = write(&d, "a.shard", "1/2", "c1", 1, &["x0", "x2"]);
        let b = write(&d, "b.shard", "2/2", "c1", 1, &["x1"]);
        let m = merge(&[b.clone(), a.clone()]).unwrap();
        assert_eq!(m.records, ["x0", "x2", "x1"]);
        assert_eq!((m.shards, m.header.records), (2, 3));
        let other_commit = write(&d, "c.shard", "2/2", "c2", 1, &["x1"]);
        let other_settings = write(&d, "s.shard", "2/2", "c1", 9, &["x1"]);
        let other_count = write(&d, "n.shard", "2/3", "c1", 1, &["x1"]);
        let dup = write(&d, "dup.shard", "1/2", "c1", 1, &["x0", "x2"]);
        let cut = d.join("cut.shard");
        let good = std::fs::read_to_string(&b).unwrap();
        std::fs::write(&cut, &good[..good.len() - 5]).unwrap();
        let cases: [(&str, Vec<PathBuf>, &[&str]); 6] = [
            ("missing", vec![a.clone()], &["2/2 missing"]),
            (
                "duplicate",
                vec![a.clone(), dup, b.clone()],
                &["1/2 given twice", "dup.shard"],
            ),
            (
                "commit",
                vec![a.clone(), other_commit],
                &["c.shard", "commit c2"],
            ),
            (
                "settings",
                vec![a.clone(), other_settings],
                &["s.shard", "seed: 9 vs 1"],
            ),
            (
                "count",
                vec![a.clone(), other_count],
                &["n.shard", "one of 3"],
            ),
            ("truncated", vec![a, cut], &["cut.shard", "truncated"]),
        ];
        for (what, files, want) in cases {
            let e = merge(&files).unwrap_err();
            for w in want {
                assert!(e.contains(w), "{what}: {e}");
            }
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
