//! Reproducing a committed campaign: the golden run and a slice of the injections re-run on the
//! current firmware, each row required bit-identical to the committed `injections.csv`, `ticks`
//! and `worst_instr` included (the campaign's counterpart of `host-sim/tests/reproduce.rs`).
//!
//! A committed campaign goes stale when the firmware changes: every instruction the mission runs
//! moves the instants of the draw, so a change of code that keeps every outcome still changes
//! rows. This check is what notices; re-running the campaign is what fixes it.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::board::Board;
use crate::run::{draw, golden_run, run_injections, CSV_HEADER};

/// What a check re-runs.
#[derive(Clone, Debug)]
pub struct CheckSettings {
    /// The committed campaign's folder (`summary.json` and `injections.csv`).
    pub dir: PathBuf,
    /// The rows (injection indices) to re-run.
    pub rows: Range<usize>,
    /// Parallel QEMU runs.
    pub jobs: u32,
    /// Build the firmware first.
    pub build: bool,
}

/// What a committed campaign declares of itself, read from its `summary.json`.
#[derive(Debug)]
struct Committed {
    config: String,
    board: Board,
    seed: u64,
    injections: usize,
    golden_steps: usize,
    golden_step_instructions: u64,
    regions: Vec<(String, u32, u32)>,
    rows: Vec<String>,
}

/// Parses a `--rows` value: `START..END` (end exclusive) or `N` for `0..N`.
pub fn parse_rows(s: &str) -> Result<Range<usize>, String> {
    let bad = || format!("--rows {s:?}: expected N or START..END with START < END");
    let r = match s.split_once("..") {
        Some((a, b)) => a.parse().map_err(|_| bad())?..b.parse().map_err(|_| bad())?,
        None => 0..s.parse().map_err(|_| bad())?,
    };
    if r.is_empty() {
        return Err(bad());
    }
    Ok(r)
}

fn read_committed(dir: &Path, known: &[&str]) -> Result<Committed, String> {
    let sp = dir.join("summary.json");
    let text = std::fs::read_to_string(&sp).map_err(|e| format!("{}: {e}", sp.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", sp.display()))?;
    let field = |k: &str| {
        v.get(k)
            .ok_or_else(|| format!("{}: no field {k:?}", sp.display()))
    };
    let num = |k: &str| {
        field(k)?
            .as_u64()
            .ok_or_else(|| format!("{}: {k:?} is not a whole number", sp.display()))
    };
    let config = field("config")?
        .as_str()
        .ok_or_else(|| format!("{}: \"config\" is not a string", sp.display()))?
        .to_string();
    if !known.contains(&config.as_str()) {
        return Err(format!(
            "{}: unknown configuration {config:?}",
            sp.display()
        ));
    }
    let board_name = field("board")?
        .as_str()
        .ok_or_else(|| format!("{}: \"board\" is not a string", sp.display()))?;
    let board = Board::from_name(board_name)
        .ok_or_else(|| format!("{}: unknown board {board_name:?}", sp.display()))?;
    let regions: Vec<(String, u32, u32)> = serde_json::from_value(field("regions")?.clone())
        .map_err(|e| format!("{}: \"regions\": {e}", sp.display()))?;
    let injections = usize::try_from(num("injections")?)
        .map_err(|_| format!("{}: \"injections\" too large", sp.display()))?;
    let seed = num("seed")?;
    let golden_steps = usize::try_from(num("golden_steps")?).unwrap_or(usize::MAX);
    let golden_step_instructions = num("golden_step_instructions")?;
    let cp = dir.join("injections.csv");
    let csv = std::fs::read_to_string(&cp).map_err(|e| format!("{}: {e}", cp.display()))?;
    let mut lines = csv.lines();
    if lines.next() != Some(CSV_HEADER) {
        return Err(format!(
            "{}: the header is not the campaign's ({CSV_HEADER})",
            cp.display()
        ));
    }
    let rows: Vec<String> = lines.map(str::to_string).collect();
    if rows.len() != injections {
        return Err(format!(
            "{}: {} rows, but summary.json says {injections} injections",
            cp.display(),
            rows.len()
        ));
    }
    Ok(Committed {
        config,
        board,
        seed,
        injections,
        golden_steps,
        golden_step_instructions,
        regions,
        rows,
    })
}

/// The fields of two CSV rows that differ, as `name: committed -> now`.
fn differing_fields(committed: &str, now: &str) -> String {
    let names: Vec<&str> = CSV_HEADER.split(',').collect();
    let (a, b): (Vec<&str>, Vec<&str>) = (committed.split(',').collect(), now.split(',').collect());
    let n = a.len().max(b.len());
    (0..n)
        .filter(|&i| a.get(i) != b.get(i))
        .map(|i| {
            format!(
                "{}: {} -> {}",
                names.get(i).unwrap_or(&"?"),
                a.get(i).unwrap_or(&""),
                b.get(i).unwrap_or(&"")
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Re-runs the slice; returns whether every checked figure equals the committed one.
pub fn check(s: &CheckSettings, known: &[&str]) -> Result<bool, String> {
    let c = read_committed(&s.dir, known)?;
    if s.rows.end > c.injections {
        return Err(format!(
            "--rows {}..{}: the campaign in {} has {} injections",
            s.rows.start,
            s.rows.end,
            s.dir.display(),
            c.injections
        ));
    }
    if s.build {
        crate::run::build(c.board, &c.config, true)?;
    }
    let g = golden_run(c.board, &c.config)?;
    let mut same = true;
    let mut differs = |what: &str, committed: String, now: String| {
        if committed != now {
            eprintln!("{what}: committed {committed}, now {now}");
            same = false;
        }
    };
    differs(
        "golden_steps",
        c.golden_steps.to_string(),
        crate::trace::steps(&g.output).len().to_string(),
    );
    differs(
        "golden_step_instructions",
        c.golden_step_instructions.to_string(),
        g.mission.to_string(),
    );
    let now_regions: Vec<(String, u32, u32)> = g
        .regions
        .iter()
        .map(|r| (r.name.clone(), r.addr, r.len))
        .collect();
    differs(
        "regions",
        format!("{:?}", c.regions),
        format!("{now_regions:?}"),
    );
    let all = draw(&g.regions, c.injections as u32, c.seed, g.max_ticks());
    let slice = &all[s.rows.clone()];
    eprintln!(
        "fw-{} ({}): re-running rows {}..{} of {} on {} jobs",
        c.config,
        c.board.name(),
        s.rows.start,
        s.rows.end,
        s.dir.join("injections.csv").display(),
        s.jobs
    );
    let records = run_injections(&g, slice, s.jobs)?;
    let mut bad = 0;
    for r in &records {
        let now = r.csv_row();
        let committed = &c.rows[r.index()];
        if &now != committed {
            bad += 1;
            eprintln!("row {}: {}", r.index(), differing_fields(committed, &now));
        }
    }
    if bad > 0 {
        eprintln!(
            "{bad} of {} rows differ from the committed campaign: re-run it on this firmware \
             (docs/fault-injection.md)",
            records.len()
        );
        same = false;
    } else {
        eprintln!(
            "{} rows, the golden run and the regions identical to {}",
            records.len(),
            s.dir.display()
        );
    }
    Ok(same)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn rows_parse_as_a_count_or_a_range_and_refuse_empty_ones() {
        assert_eq!(parse_rows("40").unwrap(), 0..40);
        assert_eq!(parse_rows("800..840").unwrap(), 800..840);
        for bad in ["0", "5..5", "9..3", "x", "1..", "..4", "-1"] {
            assert!(parse_rows(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_differing_row_names_the_fields_that_moved() {
        let a = "3,control,0x200015c9,2,1434321,detected_recovered,,12,control,7502120,0";
        let b = "3,control,0x200015c9,2,1434318,detected_recovered,,12,control,7502120,0";
        assert_eq!(differing_fields(a, b), "ticks: 1434321 -> 1434318");
        assert_eq!(differing_fields(a, a), "");
    }

    fn campaign_dir(summary: &str, csv: &str) -> tempdir::Dir {
        let d = tempdir::Dir::new();
        std::fs::write(d.path().join("summary.json"), summary).unwrap();
        std::fs::write(d.path().join("injections.csv"), csv).unwrap();
        d
    }

    const SUMMARY: &str = r#"{"config":"ext78","board":"m4f","seed":1,"injections":1,"golden_steps":3,
        "golden_step_instructions":10,"regions":[["belief",1,2]]}"#;

    #[test]
    fn a_committed_campaign_is_read_whole_or_refused_with_what_is_wrong() {
        let row = "0,belief,0x00000001,0,1,masked,,,,5,0";
        let ok = campaign_dir(SUMMARY, &format!("{CSV_HEADER}\n{row}\n"));
        let c = read_committed(ok.path(), &["ext78"]).unwrap();
        assert_eq!((c.config.as_str(), c.seed, c.rows.len()), ("ext78", 1, 1));
        assert_eq!(c.board, Board::M4f);
        let no_board = campaign_dir(&SUMMARY.replace("\"board\":\"m4f\",", ""), "");
        let e = read_committed(no_board.path(), &["ext78"]).unwrap_err();
        assert!(e.contains("board"), "{e}");
        let unknown = read_committed(ok.path(), &["cuprite"]).unwrap_err();
        assert!(unknown.contains("unknown configuration"), "{unknown}");
        let short = campaign_dir(SUMMARY, &format!("{CSV_HEADER}\n"));
        let e = read_committed(short.path(), &["ext78"]).unwrap_err();
        assert!(e.contains("0 rows"), "{e}");
        let header = campaign_dir(SUMMARY, &format!("index,region\n{row}\n"));
        let e = read_committed(header.path(), &["ext78"]).unwrap_err();
        assert!(e.contains("header"), "{e}");
        let no_seed = campaign_dir(&SUMMARY.replace("\"seed\":1,", ""), "");
        let e = read_committed(no_seed.path(), &["ext78"]).unwrap_err();
        assert!(e.contains("seed"), "{e}");
    }

    /// A scratch folder removed on drop (no tempfile crate in this workspace).
    mod tempdir {
        use std::path::{Path, PathBuf};
        use std::sync::atomic::{AtomicU32, Ordering};

        pub struct Dir(PathBuf);
        static N: AtomicU32 = AtomicU32::new(0);

        impl Dir {
            pub fn new() -> Self {
                let p = std::env::temp_dir().join(format!(
                    "fault-campaign-check-{}-{}",
                    std::process::id(),
                    N.fetch_add(1, Ordering::Relaxed)
                ));
                std::fs::create_dir_all(&p).unwrap();
                Self(p)
            }
            pub fn path(&self) -> &Path {
                &self.0
            }
        }
        impl Drop for Dir {
            fn drop(&mut self) {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }
}
