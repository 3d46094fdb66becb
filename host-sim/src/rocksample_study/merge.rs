//! Merging shards, re-plotting, and writing the outputs of a run or a merge.

use super::*;

/// Runs `shm-sim rocksample-merge`.
pub fn merge(args: &MergeArgs) -> Result<(), String> {
    let raws: Vec<RawFile> = args
        .inputs
        .iter()
        .map(|p| read_raw(p))
        .collect::<Result<_, _>>()?;
    let merged = merge_raw(raws)?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    write_outputs(&merged, &args.out)
}

/// Merges raw files that share their settings; duplicate episodes must agree (timings aside).
pub fn merge_raw(raws: Vec<RawFile>) -> Result<RawFile, String> {
    let mut it = raws.into_iter();
    let Some(mut acc) = it.next() else {
        return Err("no input".into());
    };
    for r in it {
        if r.settings != acc.settings {
            return Err("inputs were run with different settings".into());
        }
        acc.runs.extend(r.runs);
        acc.records.extend(r.records);
    }
    acc.records.sort_by_key(Record::key);
    let mut dedup: Vec<Record> = Vec::with_capacity(acc.records.len());
    for r in acc.records {
        match dedup.last() {
            Some(last) if last.key() == r.key() => {
                if last.without_timing() != r.without_timing() {
                    return Err(format!(
                        "episode {} {}D trial {} {} differs between inputs",
                        r.map, r.dim, r.trial, r.planner
                    ));
                }
            }
            _ => dedup.push(r),
        }
    }
    acc.records = dedup;
    Ok(acc)
}

/// Runs `shm-sim rocksample-plot`.
pub fn plot_cmd(args: &PlotArgs) -> Result<(), String> {
    let raws: Vec<RawFile> = args
        .inputs
        .iter()
        .map(|p| read_raw(p))
        .collect::<Result<_, _>>()?;
    let records: Vec<Record> = raws.into_iter().flat_map(|r| r.records).collect();
    let rows = summarise(&records);
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    std::fs::write(&args.out, plot::svg(&rows))
        .map_err(|e| format!("{}: {e}", args.out.display()))?;
    println!("wrote {}", args.out.display());
    Ok(())
}

pub(crate) fn read_raw(path: &Path) -> Result<RawFile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

pub(crate) fn write_json<T: serde::Serialize>(path: &Path, v: &T) -> Result<(), String> {
    let text = serde_json::to_string_pretty(v).map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

pub(crate) fn write_outputs(raw: &RawFile, out: &Path) -> Result<(), String> {
    let rows = summarise(&raw.records);
    let md = markdown(raw, &rows);
    print!("{}", table_text(&rows));
    write_json(&out.join("raw.json"), raw)?;
    write_json(&out.join("summary.json"), &rows)?;
    std::fs::write(out.join("table.md"), md).map_err(|e| e.to_string())?;
    std::fs::write(out.join("table.csv"), csv(&rows)).map_err(|e| e.to_string())?;
    let dims: std::collections::BTreeSet<usize> = rows.iter().map(|r| r.dim).collect();
    if dims.len() >= 2 {
        std::fs::write(out.join("plot.svg"), plot::svg(&rows)).map_err(|e| e.to_string())?;
    }
    println!(
        "wrote {}/{{raw.json,summary.json,table.md,table.csv}}",
        out.display()
    );
    Ok(())
}
