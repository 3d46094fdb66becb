//! Merging shards, re-plotting, and writing the outputs of a run or a merge.

use super::*;

/// Runs `shm-sim rocksample-merge`.
pub fn merge(args: &MergeArgs) -> Result<(), String> {
    let raws: Vec<RawFile> = args
        .inputs
        .iter()
        .map(|p| read_raw(p))
        .collect::<Result<_, _>>()?;
    let names: Vec<String> = args
        .inputs
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let missing = missing_shards(&raws);
    if !missing.is_empty() && !args.allow_missing {
        return Err(format!(
            "shards missing: {} (of the runs in {}); pass them too, or --allow-missing to merge a partial table",
            missing.join(", "),
            names.join(", ")
        ));
    }
    for m in &missing {
        eprintln!("shm-sim: warning: shard {m} missing; the table covers only the trials given");
    }
    let merged = merge_raw_named(raws, &names)?;
    write_outputs(&merged, &args.out)
}

/// The shards `i/n` absent from `raws`, for every n that some input names.
pub fn missing_shards(raws: &[RawFile]) -> Vec<String> {
    let mut seen: BTreeMap<u64, Vec<u64>> = BTreeMap::new();
    for r in raws {
        for m in &r.runs {
            if let Some((i, n)) = m.shard.as_deref().and_then(|s| parse_shard(s).ok()) {
                seen.entry(n).or_default().push(i);
            }
        }
    }
    let mut missing = Vec::new();
    for (n, have) in seen {
        for i in 1..=n {
            if !have.contains(&i) {
                missing.push(format!("{i}/{n}"));
            }
        }
    }
    missing
}

/// The settings fields in which `a` and `b` differ, as `name: a vs b`.
fn settings_diff(a: &Settings, b: &Settings) -> Vec<String> {
    let (Ok(serde_json::Value::Object(x)), Ok(serde_json::Value::Object(y))) =
        (serde_json::to_value(a), serde_json::to_value(b))
    else {
        return vec!["settings".into()];
    };
    x.iter()
        .filter(|(k, v)| y.get(*k) != Some(*v))
        .map(|(k, v)| {
            format!(
                "{k}: {v} vs {}",
                y.get(k).unwrap_or(&serde_json::Value::Null)
            )
        })
        .collect()
}

/// Merges raw files that share their settings; duplicate episodes must agree (timings aside).
#[cfg(test)]
pub fn merge_raw(raws: Vec<RawFile>) -> Result<RawFile, String> {
    let names: Vec<String> = (1..=raws.len()).map(|k| format!("input {k}")).collect();
    merge_raw_named(raws, &names)
}

/// Merges raw files that share their settings, naming the inputs `names` in its errors;
/// duplicate episodes must agree (timings aside).
fn merge_raw_named(raws: Vec<RawFile>, names: &[String]) -> Result<RawFile, String> {
    let mut it = raws.into_iter().zip(names);
    let Some((mut acc, first)) = it.next() else {
        return Err("no input".into());
    };
    for (r, name) in it {
        if r.settings != acc.settings {
            return Err(format!(
                "{name} was run with other settings than {first} ({})",
                settings_diff(&r.settings, &acc.settings).join("; ")
            ));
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
    let mut files = Outputs::new();
    files.add(&args.out, plot::svg(&rows));
    files.commit()?;
    println!("wrote {}", args.out.display());
    Ok(())
}

pub(crate) fn read_raw(path: &Path) -> Result<RawFile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

pub(crate) fn write_outputs(raw: &RawFile, out: &Path) -> Result<(), String> {
    let rows = summarise(&raw.records);
    let md = markdown(raw, &rows);
    print!("{}", table_text(&rows));
    let mut files = Outputs::new();
    files.add_json(out.join("raw.json"), raw)?;
    files.add_json(out.join("summary.json"), &rows)?;
    files.add(out.join("table.md"), md);
    files.add(out.join("table.csv"), csv(&rows));
    let dims: std::collections::BTreeSet<usize> = rows.iter().map(|r| r.dim).collect();
    if dims.len() >= 2 {
        files.add(out.join("plot.svg"), plot::svg(&rows));
    }
    let written = files.commit()?;
    let names: Vec<String> = written
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    println!("wrote {}/{{{}}}", out.display(), names.join(","));
    Ok(())
}
