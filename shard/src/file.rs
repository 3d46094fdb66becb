//! A shard file: header, records, end line.
//!
//! ```text
//! {"shm_shard":1,"command":"rocksample","settings":{…},"commit":"…","shard":"2/8","records":N}
//! <record 1>
//! …
//! <record N>
//! {"end":N,"crc32":"xxxxxxxx"}
//! ```
//!
//! The records are lines the command chose (JSON objects, CSV rows) without line breaks, in the
//! order the command sorts them. The CRC-32 covers the record lines with their line ends, so a
//! file cut short (no end line, or fewer lines) or edited is refused by [`read`], which names
//! the file. While the shard runs, its records go to `<file>.partial` as they complete, in any
//! order; [`ShardWriter::finish`] then writes the sorted file to a temporary name, syncs it and
//! renames it into place, so a shard file that exists is complete, and running the shard again
//! writes the same bytes.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::spec::Shard;

/// The format version of the header's `shm_shard` field.
pub const FORMAT: u32 = 1;

/// Largest shard file [`read`] takes (a shard's records are summaries, not raw data).
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// What a shard file says of itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// [`FORMAT`].
    pub shm_shard: u32,
    /// The command (`rocksample`, `frontier`, `fault-campaign`).
    pub command: String,
    /// Everything that determines the records; shards merge only with equal settings.
    pub settings: serde_json::Value,
    /// The commit the records were computed at ([`commit`]).
    pub commit: String,
    /// `i/n`.
    pub shard: String,
    /// Records the shard writes.
    pub records: u64,
}

/// The end line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct End {
    end: u64,
    crc32: String,
}

/// The commit a run computes at: `SHM_COMMIT` if set (a build outside a git clone; the tests),
/// else `git rev-parse HEAD` of the current folder, with `-dirty` when tracked files differ
/// from it; `unknown` without git.
pub fn commit() -> String {
    if let Ok(c) = std::env::var("SHM_COMMIT") {
        return c;
    }
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(h) if !h.is_empty() => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{h}-dirty")
            } else {
                h
            }
        }
        _ => "unknown".into(),
    }
}

fn crc_hex(lines: &[String]) -> String {
    let mut c = shm_core::codec::Crc32::new();
    for l in lines {
        c.extend(l.as_bytes());
        c.extend(b"\n");
    }
    format!("{:08x}", c.finish())
}

/// The bytes of a complete shard file.
///
/// # Errors
/// A record holding a line break, or a header that does not serialise.
pub fn render(header: &Header, records: &[String]) -> Result<String, String> {
    let mut out = serde_json::to_string(header).map_err(|e| e.to_string())?;
    out.push('\n');
    for r in records {
        if r.contains('\n') || r.contains('\r') {
            return Err(format!("a record holds a line break: {r:?}"));
        }
        out.push_str(r);
        out.push('\n');
    }
    let end = End {
        end: records.len() as u64,
        crc32: crc_hex(records),
    };
    out.push_str(&serde_json::to_string(&end).map_err(|e| e.to_string())?);
    out.push('\n');
    Ok(out)
}

/// Reads and verifies a complete shard file.
///
/// # Errors
/// A message naming `path`: unreadable, too large, empty, no header, truncated (no end line, or
/// a count that does not match), edited (the CRC-32 does not match).
pub fn read(path: &Path) -> Result<(Header, Vec<String>), String> {
    let name = path.display();
    let meta = std::fs::metadata(path).map_err(|e| format!("{name}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("{name}: not a regular file"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!(
            "{name}: {} bytes, more than a shard file's {MAX_FILE_BYTES}",
            meta.len()
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    parse(&name.to_string(), &text)
}

/// Parses and verifies the text of a shard file; `name` names it in the errors.
///
/// # Errors
/// As [`read`]'s.
pub fn parse(name: &str, text: &str) -> Result<(Header, Vec<String>), String> {
    let mut lines: Vec<&str> = text.split('\n').collect();
    if lines.last() == Some(&"") {
        lines.pop();
    } else {
        return Err(format!("{name}: truncated (the last line has no line end)"));
    }
    let Some((first, rest)) = lines.split_first() else {
        return Err(format!("{name}: empty, not a shard file"));
    };
    let header: Header = serde_json::from_str(first)
        .map_err(|e| format!("{name}: line 1 is not a shard header: {e}"))?;
    if header.shm_shard != FORMAT {
        return Err(format!(
            "{name}: shard format {} (this build reads {FORMAT})",
            header.shm_shard
        ));
    }
    crate::spec::parse(&header.shard).map_err(|e| format!("{name}: shard {e}"))?;
    let Some((last, body)) = rest.split_last() else {
        return Err(format!("{name}: truncated (no end line)"));
    };
    let end: End = serde_json::from_str(last).map_err(|_| {
        format!(
            "{name}: truncated (no end line after {} records)",
            rest.len()
        )
    })?;
    let records: Vec<String> = body.iter().map(|s| (*s).to_string()).collect();
    if let Some(k) = records.iter().position(|r| r.contains('\r')) {
        return Err(format!("{name}: record {} holds a carriage return", k + 1));
    }
    if end.end != records.len() as u64 || header.records != end.end {
        return Err(format!(
            "{name}: truncated or edited: the header says {} records, the end line {}, the file holds {}",
            header.records,
            end.end,
            records.len()
        ));
    }
    if crc_hex(&records) != end.crc32 {
        return Err(format!(
            "{name}: edited: the records' CRC-32 is not the end line's"
        ));
    }
    Ok((header, records))
}

/// Writes one shard's file: records as they complete into `<path>.partial`, then the sorted
/// file into place.
#[derive(Debug)]
pub struct ShardWriter {
    path: PathBuf,
    partial: PathBuf,
    file: File,
    header: Header,
}

impl ShardWriter {
    /// Starts `shard`'s file in `dir` (`shard-i-of-n.shard`; the folder is created) for
    /// `header` (whose `shard` is set here): truncates a `.partial` left by an earlier attempt and writes the header line.
    ///
    /// # Errors
    /// The folder cannot be written.
    pub fn start(dir: &Path, shard: Shard, mut header: Header) -> Result<Self, String> {
        header.shard = shard.label();
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let path = dir.join(shard.file_name());
        let partial = path.with_extension("shard.partial");
        let mut file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(&partial)
            .map_err(|e| format!("{}: {e}", partial.display()))?;
        let line = serde_json::to_string(&header).map_err(|e| e.to_string())?;
        writeln!(file, "{line}").map_err(|e| format!("{}: {e}", partial.display()))?;
        Ok(Self {
            path,
            partial,
            file,
            header,
        })
    }

    /// Appends one finished record to the `.partial` file (for [`crate::status`]).
    ///
    /// # Errors
    /// The write failed.
    pub fn progress(&mut self, record: &str) -> Result<(), String> {
        writeln!(self.file, "{record}")
            .and_then(|()| self.file.flush())
            .map_err(|e| format!("{}: {e}", self.partial.display()))
    }

    /// Writes the complete file with `records` (sorted by the command) through a temporary
    /// file, a sync and a rename, removes the `.partial` file, and returns the path.
    ///
    /// # Errors
    /// The record count is not the header's, or the write failed (no shard file is left).
    pub fn finish(self, records: &[String]) -> Result<PathBuf, String> {
        if records.len() as u64 != self.header.records {
            return Err(format!(
                "internal: shard {} has {} records, its header promised {}",
                self.header.shard,
                records.len(),
                self.header.records
            ));
        }
        let body = render(&self.header, records)?;
        let tmp = self.path.with_extension("shard.tmp");
        let write = || -> std::io::Result<()> {
            let mut f = File::create(&tmp)?;
            f.write_all(body.as_bytes())?;
            f.sync_all()?;
            std::fs::rename(&tmp, &self.path)
        };
        if let Err(e) = write() {
            let _ = std::fs::remove_file(&tmp);
            return Err(format!("{}: {e}", self.path.display()));
        }
        drop(self.file);
        let _ = std::fs::remove_file(&self.partial);
        Ok(self.path)
    }
}

/// Lines in a `.partial` file after its header (records finished so far), and its header.
pub(crate) fn partial_progress(path: &Path) -> Option<(Header, u64)> {
    let f = File::open(path).ok()?;
    let mut lines = BufReader::new(f).lines();
    let header: Header = serde_json::from_str(&lines.next()?.ok()?).ok()?;
    let done = lines.map_while(Result::ok).count() as u64;
    Some((header, done))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    pub(crate) fn header(n: u64) -> Header {
        Header {
            shm_shard: FORMAT,
            command: "test".into(),
            settings: serde_json::json!({"seed": 1}),
            commit: "abc".into(),
            shard: String::new(),
            records: n,
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("shm-shard-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_shard_written_twice_is_the_same_bytes_and_reads_back() {
        let d = scratch("twice");
        let s = Shard { index: 2, count: 3 };
        let recs: Vec<String> = (0..5).map(|k| format!("{{\"k\":{k}}}")).collect();
        let mut bytes = vec![];
        for _ in 0..2 {
            let mut w = ShardWriter::start(&d, s, header(5)).unwrap();
            for r in recs.iter().rev() {
                w.progress(r).unwrap();
            }
            let p = w.finish(&recs).unwrap();
            bytes.push(std::fs::read(&p).unwrap());
            assert!(!p.with_extension("shard.partial").exists());
        }
        assert_eq!(bytes[0], bytes[1]);
        let (h, r) = read(&d.join("shard-2-of-3.shard")).unwrap();
        assert_eq!((h.shard.as_str(), r), ("2/3", recs));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn floats_in_settings_and_records_survive_a_round_trip_exactly() {
        // The fuzz finding (fuzz/regressions/shard_file/float-roundtrip): without serde_json's
        // float_roundtrip, a number such as this one parsed 1 ULP off, and a file re-rendered
        // from what was read did not read back the same.
        let big = format!("3{}", "4".repeat(230));
        let text = format!(
            "{{\"shm_shard\":1,\"command\":\"t\",\"settings\":{{\"n\":{big},\"x\":12.774444444444442}},\"commit\":\"c\",\"shard\":\"1/1\",\"records\":0}}\n{{\"end\":0,\"crc32\":\"00000000\"}}\n"
        );
        let (h, r) = parse("t", &text).unwrap();
        let again = render(&h, &r).unwrap();
        assert_eq!(parse("t", &again).unwrap(), (h, r));
    }

    #[test]
    fn truncated_edited_and_empty_files_are_refused_by_name() {
        let d = scratch("bad");
        let recs: Vec<String> = (0..4).map(|k| format!("row,{k}")).collect();
        let good = render(
            &Header {
                shard: "1/1".into(),
                ..header(4)
            },
            &recs,
        )
        .unwrap();
        let cases = [
            ("empty", String::new(), "empty"),
            ("cut", good[..good.len() - 10].to_string(), "truncated"),
            (
                "no-end",
                good.lines().take(3).map(|l| format!("{l}\n")).collect(),
                "truncated",
            ),
            ("edited", good.replace("row,2", "row,9"), "edited"),
            (
                "dropped",
                good.replace("row,2\n", ""),
                "truncated or edited",
            ),
        ];
        for (name, body, want) in cases {
            let p = d.join(format!("{name}.shard"));
            std::fs::write(&p, body).unwrap();
            let e = read(&p).unwrap_err();
            assert!(e.contains(want) && e.contains(name), "{name}: {e}");
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
