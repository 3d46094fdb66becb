//! The campaign in shards: `--shard i/n` (or a Slurm array task) runs the injections whose
//! index k has k mod n = i − 1 of the same draw as the whole campaign, and writes them as one
//! shard file (`shm_shard`); `--merge` checks the shard files of one campaign and writes the
//! unsharded campaign's `injections.csv`, `summary.json` and `table.md`, byte for byte.
//!
//! A shard has its own golden run (the classification needs it); its header carries what the
//! golden run measured (steps, instructions, the RAM regions), so shards of firmware that ran
//! differently do not merge. The checks' cost is a measurement of its own (two builds), which a
//! sharded campaign does not take: compare a merge with an unsharded `--skip-cost` run.

use std::path::PathBuf;
use std::sync::Mutex;

use serde::{Deserialize, Serialize};
use shm_shard::{Header, Shard, ShardWriter};

use crate::board::Board;
use crate::run::{
    build, draw, golden_run, run_injections_with, summarise, write_results, Record, Settings,
};
use crate::trace::{steps, Region};

/// What a campaign shard's header says of its run: everything its rows depend on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShardSettings {
    config: String,
    board: String,
    injections: u32,
    seed: u64,
    golden_steps: usize,
    golden_step_instructions: u64,
    regions: Vec<(String, u32, u32)>,
}

/// Runs shard `shard` of the campaign `s` into `s.out`; whether the goals held for its rows.
///
/// # Errors
/// The build, the golden run or a QEMU run failed, or the folder cannot be written.
pub fn run(s: &Settings, shard: Shard) -> Result<bool, String> {
    if s.build {
        build(s.board, &s.config, true)?;
    }
    let g = golden_run(s.board, &s.config)?;
    let all = draw(&g.regions, s.injections, s.seed, g.max_ticks());
    let mine: Vec<_> = all
        .into_iter()
        .filter(|inj| shard.owns(inj.index as u64))
        .collect();
    let settings = ShardSettings {
        config: s.config.clone(),
        board: s.board.name().into(),
        injections: s.injections,
        seed: s.seed,
        golden_steps: steps(&g.output).len(),
        golden_step_instructions: g.mission,
        regions: g
            .regions
            .iter()
            .map(|r| (r.name.clone(), r.addr, r.len))
            .collect(),
    };
    let header = Header {
        shm_shard: shm_shard::file::FORMAT,
        command: "fault-campaign".into(),
        settings: serde_json::to_value(&settings).map_err(|e| e.to_string())?,
        commit: shm_shard::commit(),
        shard: String::new(),
        records: mine.len() as u64,
    };
    let writer = Mutex::new(ShardWriter::start(&s.out, shard, header)?);
    eprintln!(
        "fw-{} shard {}: golden run {:.2} s, {} of {} injections on {} jobs",
        s.config,
        shard.label(),
        g.wall.as_secs_f64(),
        mine.len(),
        s.injections,
        s.jobs
    );
    let sink = |r: &Record| {
        if let Ok(mut w) = writer.lock() {
            let _ = w.progress(&r.csv_row());
        }
    };
    let records = run_injections_with(&g, &mine, s.jobs, &sink)?;
    let rows: Vec<String> = records.iter().map(Record::csv_row).collect();
    let path = writer
        .into_inner()
        .map_err(|_| "a worker panicked".to_string())?
        .finish(&rows)?;
    println!(
        "shard {}: {} rows written to {}",
        shard.label(),
        rows.len(),
        path.display()
    );
    Ok(!s.require_goals || records.iter().all(|r| !r.forbidden()))
}

/// Merges the shard files `inputs` (files, or folders of `*.shard` files) of one campaign into
/// `out`: the outputs an unsharded `--skip-cost` run of the same campaign writes.
///
/// # Errors
/// A refused set of shards (named), rows that are not the campaign's, or an unwritable folder.
pub fn merge(inputs: &[PathBuf], out: PathBuf) -> Result<(), String> {
    let paths = shm_shard::merge::shard_inputs(inputs)?;
    let m = shm_shard::merge(&paths)?;
    if m.header.command != "fault-campaign" {
        return Err(format!(
            "shards of `{}`, not of a fault campaign",
            m.header.command
        ));
    }
    let st: ShardSettings = serde_json::from_value(m.header.settings.clone())
        .map_err(|e| format!("the shards' settings do not parse: {e}"))?;
    let board = match st.board.as_str() {
        "m4f" => Board::M4f,
        "rv32" => Board::Rv32,
        b => return Err(format!("the shards name an unknown board '{b}'")),
    };
    let mut records: Vec<Record> = m
        .records
        .iter()
        .map(|r| Record::parse_row(r))
        .collect::<Result<_, _>>()?;
    records.sort_by_key(Record::index);
    let indices_ok = records.len() == st.injections as usize
        && records.iter().enumerate().all(|(k, r)| r.index() == k);
    if !indices_ok {
        return Err(format!(
            "the shards hold {} rows, not the campaign's injections 0 to {}",
            records.len(),
            st.injections.saturating_sub(1)
        ));
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let s = Settings {
        config: st.config.clone(),
        board,
        injections: st.injections,
        seed: st.seed,
        jobs: 1,
        out,
        build: false,
        cost: false,
        require_goals: false,
    };
    let regions: Vec<Region> = st
        .regions
        .iter()
        .map(|(name, addr, len)| Region {
            name: name.clone(),
            addr: *addr,
            len: *len,
        })
        .collect();
    let summary = summarise(
        &s,
        &records,
        &regions,
        st.golden_steps,
        st.golden_step_instructions,
        None,
    );
    write_results(&s, &records, &summary)?;
    println!(
        "merged {} shards of fw-{} ({} injections, commit {}) into {}",
        m.shards,
        st.config,
        records.len(),
        m.header.commit,
        s.out.display()
    );
    Ok(())
}
