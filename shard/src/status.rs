//! How far a sharded run is: from the shard files and `.partial` files in its folder, shard by
//! shard, done (and verified), running (records so far of the header's count), or not started.

use std::collections::BTreeMap;
use std::path::Path;

use crate::file::{partial_progress, read};
use crate::spec::parse;

/// One shard's state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum State {
    /// Its file is complete and verified: records.
    Done(u64),
    /// Its `.partial` file holds this many records of the header's count.
    Running(u64, u64),
    /// Its file is there but does not verify (the reason).
    Bad(String),
    /// Neither file is there.
    NotStarted,
}

/// The state of every shard of every run whose files are in `dir`, as a text table (one line
/// per shard, then a total per run).
///
/// # Errors
/// The folder cannot be read, or holds no shard file at all.
pub fn report(dir: &Path) -> Result<String, String> {
    let rd = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    // (command, count) -> index -> state
    let mut runs: BTreeMap<(String, u64), BTreeMap<u64, State>> = BTreeMap::new();
    let mut paths: Vec<_> = rd.filter_map(Result::ok).map(|e| e.path()).collect();
    paths.sort();
    for p in &paths {
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if name.ends_with(".shard") {
            match read(p) {
                Ok((h, r)) => {
                    if let Ok(s) = parse(&h.shard) {
                        runs.entry((h.command, s.count))
                            .or_default()
                            .insert(s.index, State::Done(r.len() as u64));
                    }
                }
                Err(e) => {
                    if let Some(s) = shard_of_name(&name) {
                        let key = runs
                            .keys()
                            .find(|(_, n)| *n == s.count)
                            .cloned()
                            .unwrap_or(("?".into(), s.count));
                        runs.entry(key).or_default().insert(s.index, State::Bad(e));
                    }
                }
            }
        } else if name.ends_with(".shard.partial") {
            if let Some((h, done)) = partial_progress(p) {
                if let Ok(s) = parse(&h.shard) {
                    let e = runs.entry((h.command, s.count)).or_default();
                    e.entry(s.index).or_insert(State::Running(done, h.records));
                }
            }
        }
    }
    if runs.is_empty() {
        return Err(format!(
            "{}: no shard files (*.shard, *.shard.partial)",
            dir.display()
        ));
    }
    let mut out = String::new();
    for ((command, n), shards) in &runs {
        out.push_str(&format!("{command}: {n} shards in {}\n", dir.display()));
        let (mut done, mut records) = (0u64, 0u64);
        for i in 1..=*n {
            let st = shards.get(&i).cloned().unwrap_or(State::NotStarted);
            let line = match &st {
                State::Done(r) => {
                    done += 1;
                    records += r;
                    format!("done, {r} records")
                }
                State::Running(k, of) => {
                    records += k;
                    format!("running, {k} of {of} records")
                }
                State::Bad(e) => format!("unusable: {e}"),
                State::NotStarted => "not started".to_string(),
            };
            out.push_str(&format!("  shard {i}/{n}: {line}\n"));
        }
        out.push_str(&format!(
            "  {done} of {n} shards done, {records} records so far\n"
        ));
    }
    Ok(out)
}

/// `shard-i-of-n.shard` → the shard.
fn shard_of_name(name: &str) -> Option<crate::spec::Shard> {
    let core = name.strip_prefix("shard-")?.strip_suffix(".shard")?;
    let (i, n) = core.split_once("-of-")?;
    parse(&format!("{i}/{n}")).ok()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::file::{Header, ShardWriter, FORMAT};
    use crate::spec::Shard;

    #[test]
    fn the_report_names_done_running_and_missing_shards() {
        let d = std::env::temp_dir().join(format!("shm-shard-status-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let h = |n| Header {
            shm_shard: FORMAT,
            command: "test".into(),
            settings: serde_json::json!({}),
            commit: "c".into(),
            shard: String::new(),
            records: n,
        };
        let w = ShardWriter::start(&d, Shard { index: 1, count: 3 }, h(2)).unwrap();
        w.finish(&["a".into(), "b".into()]).unwrap();
        let mut r = ShardWriter::start(&d, Shard { index: 2, count: 3 }, h(4)).unwrap();
        r.progress("c").unwrap();
        let t = report(&d).unwrap();
        assert!(t.contains("shard 1/3: done, 2 records"), "{t}");
        assert!(t.contains("shard 2/3: running, 1 of 4 records"), "{t}");
        assert!(t.contains("shard 3/3: not started"), "{t}");
        assert!(t.contains("1 of 3 shards done, 3 records so far"), "{t}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
