//! Merging shards, re-plotting, and writing the outputs of a run or a merge.

use super::*;

/// The shard files `inputs` names (`shm_shard::merge::shard_inputs`).
pub(crate) fn shard_paths(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    shm_shard::merge::shard_inputs(inputs)
}

/// Runs `shm-sim rocksample-merge`: the strict merge of a sharded run's shard files (every
/// shard once, complete, one command, settings and commit), with each shard's timings from the
/// `raw-shard-i-of-n.json` beside it; or, with `--status`, how far the run is.
pub fn merge(args: &MergeArgs) -> Result<(), String> {
    if args.status {
        for d in &args.inputs {
            print!("{}", shm_shard::status::report(d)?);
        }
        return Ok(());
    }
    let paths = shard_paths(&args.inputs)?;
    let m = shm_shard::merge(&paths)?;
    if m.header.command != "rocksample" {
        return Err(format!(
            "{}: shards of `{}`, not of `rocksample`",
            paths
                .first()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            m.header.command
        ));
    }
    let settings: Settings = m
        .header
        .settings
        .get("study")
        .cloned()
        .ok_or("the shards' settings have no study settings")
        .and_then(|v| {
            serde_json::from_value(v).map_err(|_| "the shards' study settings do not parse")
        })?;
    let mut records: Vec<Record> = m
        .records
        .iter()
        .enumerate()
        .map(|(k, l)| serde_json::from_str(l).map_err(|e| format!("shard record {}: {e}", k + 1)))
        .collect::<Result<_, _>>()?;
    // The timings: each shard's raw file, whose episodes must be the shard's.
    let mut runs = Vec::new();
    let mut timing: BTreeMap<(usize, usize, u64, String), Record> = BTreeMap::new();
    for p in &paths {
        let (h, lines) = shm_shard::file::read(p)?;
        let s = shm_shard::spec::parse(&h.shard)?;
        let raw_path = p.with_file_name(format!("raw-shard-{}-of-{}.json", s.index, s.count));
        if !raw_path.is_file() {
            eprintln!(
                "shm-sim: warning: no {} beside shard {}: its episodes' timings are 0",
                raw_path.display(),
                h.shard
            );
            continue;
        }
        let raw = read_raw(&raw_path)?;
        let mine: Vec<String> = raw
            .records
            .iter()
            .map(record_line)
            .collect::<Result<_, _>>()?;
        if mine != lines {
            return Err(format!(
                "{}: its episodes are not those of shard {} ({})",
                raw_path.display(),
                h.shard,
                p.display()
            ));
        }
        runs.extend(raw.runs);
        for r in raw.records {
            timing.insert(r.key(), r);
        }
    }
    for r in &mut records {
        if let Some(t) = timing.remove(&r.key()) {
            *r = t;
        }
    }
    records.sort_by_key(Record::key);
    let merged = RawFile {
        settings,
        runs,
        records,
    };
    println!(
        "merged {} shards of {} ({} episodes, commit {})",
        m.shards,
        m.header.command,
        merged.records.len(),
        m.header.commit
    );
    write_outputs(&merged, &args.out)
}

/// The settings fields in which `a` and `b` differ, as `name: a vs b`.
#[cfg(test)]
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
#[cfg(test)]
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
    let text = crate::cli::input::read_text(path, crate::cli::input::RAW_CAP)?;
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
    // The reproducible part: every episode without its timings, one per line, sorted. A merge of
    // shards writes the same bytes as the unsharded run.
    let mut episodes = String::new();
    for r in &raw.records {
        episodes.push_str(&record_line(r)?);
        episodes.push('\n');
    }
    files.add(out.join("episodes.jsonl"), episodes);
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
