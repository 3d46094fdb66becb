//! Running the study: the configurations, the paired episodes on the worker pool, the raw file.

use super::*;

/// A description of this machine: CPU model and logical cores.
pub fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!("{model}, {cores} logical cores")
}

pub(crate) fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!("shm-sim {}", args.join(" "))
}

/// The settings and the configurations `args` asks for (after `--quick`).
pub(crate) fn plan_run(
    args: &StudyArgs,
) -> Result<(Settings, Vec<MapId>, Vec<usize>, PathBuf), String> {
    let mut s = Settings {
        seed: args.seed,
        trials: args.trials,
        sims: args.sims,
        depth: args.depth,
        particles: args.particles,
        node_particles: args.node_particles,
        ucb_c: args.ucb_c,
        epsilon: args.epsilon,
        k_o: args.k_o,
        alpha_o: args.alpha_o,
        max_steps: args.max_steps,
    };
    let mut dims = args.dims.clone();
    let mut out = args.out.clone();
    if args.quick {
        s.trials = QUICK_TRIALS;
        s.sims = 200;
        s.max_steps = 30;
        dims = vec![5, 50];
        out = out.join("quick");
    }
    s.search()
        .validate()
        .map_err(|e| format!("search settings: {e}"))?;
    if let Some(d) = dims.iter().find(|d| !SUPPORTED_DIMS.contains(d)) {
        return Err(format!("dimension {d} is not one of {SUPPORTED_DIMS:?}"));
    }
    dims.sort_unstable();
    dims.dedup();
    let mut maps: Vec<MapId> = args.maps.iter().map(|m| m.id()).collect();
    maps.sort_by_key(|m| map_order(m.name()));
    maps.dedup();
    if maps.is_empty() || dims.is_empty() || s.trials == 0 {
        return Err("nothing to run".into());
    }
    Ok((s, maps, dims, out))
}

/// Runs the episodes of the given configurations and trials; the records come back sorted.
#[cfg(test)]
pub fn run_records(
    settings: &Settings,
    maps: &[MapId],
    dims: &[usize],
    trials: &[u64],
    threads: Option<usize>,
    bar: &ProgressBar,
) -> Result<Vec<Record>, String> {
    run_records_with(settings, maps, dims, trials, threads, bar, &|_| {})
}

/// Runs the episodes of the given configurations and trials, handing every record to `sink` as
/// its episode finishes (in completion order: a shard's progress file); the records come back
/// sorted.
pub fn run_records_with(
    settings: &Settings,
    maps: &[MapId],
    dims: &[usize],
    trials: &[u64],
    threads: Option<usize>,
    bar: &ProgressBar,
    sink: &(dyn Fn(&Record) + Sync),
) -> Result<Vec<Record>, String> {
    let pool = pool(threads);
    let mut records = Vec::new();
    for &map in maps {
        for &dim in dims {
            let mut cell = match dim {
                5 => run_cell::<5>(map, settings, trials, &pool, bar, sink)?,
                10 => run_cell::<10>(map, settings, trials, &pool, bar, sink)?,
                20 => run_cell::<20>(map, settings, trials, &pool, bar, sink)?,
                30 => run_cell::<30>(map, settings, trials, &pool, bar, sink)?,
                40 => run_cell::<40>(map, settings, trials, &pool, bar, sink)?,
                50 => run_cell::<50>(map, settings, trials, &pool, bar, sink)?,
                d => return Err(format!("dimension {d} is not one of {SUPPORTED_DIMS:?}")),
            };
            records.append(&mut cell);
        }
    }
    records.sort_by_key(Record::key);
    Ok(records)
}

/// One configuration: every (trial, planner) job, spread over the pool's threads, each thread
/// with one planner workspace that it reuses.
pub(crate) fn run_cell<const D: usize>(
    map: MapId,
    settings: &Settings,
    trials: &[u64],
    pool: &rayon::ThreadPool,
    bar: &ProgressBar,
    sink: &(dyn Fn(&Record) + Sync),
) -> Result<Vec<Record>, String> {
    let problem = ExtRockSample::<D>::map(map, SensorParams::DEFAULT).map_err(|e| e.to_string())?;
    let jobs: Vec<(u64, PlannerKind)> = trials
        .iter()
        .flat_map(|&t| [(t, PlannerKind::Shm), (t, PlannerKind::Pomcpow)])
        .collect();
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Record>> = Mutex::new(Vec::with_capacity(jobs.len()));
    pool.broadcast(|_| {
        let mut ws: Option<Workspace<ExtRockSample<D>>> = None;
        loop {
            let j = next.fetch_add(1, Ordering::Relaxed);
            let Some(&(trial, planner)) = jobs.get(j) else {
                break;
            };
            let ws = ws.get_or_insert_with(Workspace::new);
            let rec = run_one(&problem, map, ws, settings, trial, planner);
            sink(&rec);
            bar.inc(1);
            if let Ok(mut v) = out.lock() {
                v.push(rec);
            }
        }
    });
    out.into_inner()
        .map_err(|_| "a worker thread panicked".to_string())
}

/// One episode of one planner on one trial.
pub fn run_one<const D: usize>(
    problem: &ExtRockSample<D>,
    map: MapId,
    ws: &mut Workspace<ExtRockSample<D>>,
    settings: &Settings,
    trial: u64,
    planner: PlannerKind,
) -> Record {
    let seeds = trial_seeds(settings.seed, trial);
    let mut truth_rng = rng_from_seed(seeds.0 ^ 0x5EED);
    let truth = problem.sample_initial(&mut truth_rng);
    let cfg = settings.episode(planner);
    let cpu0 = thread_cpu_seconds();
    let res = run_episode(problem, ws, &cfg, truth, seeds, |g| {
        problem.sample_initial(g)
    });
    Record {
        map: map.name().into(),
        rocks: problem.num_rocks(),
        dim: D,
        planner: if planner == PlannerKind::Shm {
            "SHM".into()
        } else {
            "CONT".into()
        },
        trial,
        discounted_return: res.discounted_return,
        total_reward: res.total_reward,
        steps: res.steps,
        plan_seconds: res.step_seconds.iter().sum(),
        max_step_seconds: res.step_seconds.iter().copied().fold(0.0, f64::max),
        cpu_seconds: thread_cpu_seconds().zip(cpu0).map(|(b, a)| b - a),
        simulations: res.simulations,
        branches_per_sensing_node: res.branches_per_sensing_node,
        mean_depth: res.mean_depth,
        deprivations: res.deprivations,
        arena_full: res.arena_full,
        terminated: res.terminated,
        actions: res.actions,
    }
}

pub use crate::episode::thread_cpu_seconds;

pub(crate) fn progress(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} elapsed {elapsed} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("extended RockSample");
    bar
}

/// The settings a shard file's header carries: everything that determines its records.
pub(crate) fn shard_settings(
    settings: &Settings,
    maps: &[MapId],
    dims: &[usize],
) -> serde_json::Value {
    serde_json::json!({
        "study": settings,
        "maps": maps.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "dims": dims,
    })
}

/// A record as its line of a shard file and of `episodes.jsonl`: without its timings, which
/// are measurements and not part of the reproducible result.
pub(crate) fn record_line(r: &Record) -> Result<String, String> {
    serde_json::to_string(&r.without_timing()).map_err(|e| e.to_string())
}

/// Runs `shm-sim rocksample`.
pub fn run(args: &StudyArgs) -> Result<(), String> {
    let (settings, maps, dims, out) = plan_run(args)?;
    let shard = args.resolved_shard(true)?;
    let trials: Vec<u64> = (0..settings.trials)
        .filter(|&t| shard.is_none_or(|s| s.owns(t)))
        .collect();
    let threads = args
        .threads
        .unwrap_or_else(|| rayon::current_num_threads().max(1));
    let total = (maps.len() * dims.len() * trials.len() * 2) as u64;
    let writer = match shard {
        Some(s) => Some(Mutex::new(shm_shard::ShardWriter::start(
            &out,
            s,
            shm_shard::Header {
                shm_shard: shm_shard::file::FORMAT,
                command: "rocksample".into(),
                settings: shard_settings(&settings, &maps, &dims),
                commit: shm_shard::commit(),
                shard: String::new(),
                records: total,
            },
        )?)),
        None => None,
    };
    let bar = progress(total);
    let start = Instant::now();
    let sink = |r: &Record| {
        if let (Some(w), Ok(line)) = (&writer, record_line(r)) {
            if let Ok(mut w) = w.lock() {
                let _ = w.progress(&line);
            }
        }
    };
    let records = run_records_with(&settings, &maps, &dims, &trials, Some(threads), &bar, &sink)?;
    bar.finish_and_clear();
    let meta = RunMeta {
        command: command_line(),
        machine: machine(),
        threads,
        shard: shard.map(|s| s.label()),
        wall_seconds: start.elapsed().as_secs_f64(),
    };
    let raw = RawFile {
        settings,
        runs: vec![meta],
        records,
    };
    match (shard, writer) {
        (Some(s), Some(w)) => {
            // The timings beside the shard file: a merge takes them back into raw.json.
            let timing = out.join(format!("raw-shard-{}-of-{}.json", s.index, s.count));
            let mut files = Outputs::new();
            files.add_json(&timing, &raw)?;
            files.commit()?;
            let lines: Vec<String> = raw
                .records
                .iter()
                .map(record_line)
                .collect::<Result<_, _>>()?;
            let w = w
                .into_inner()
                .map_err(|_| "a worker thread panicked".to_string())?;
            let path = w.finish(&lines)?;
            println!(
                "shard {}: {} episodes written to {} (timings: {})",
                s.label(),
                raw.records.len(),
                path.display(),
                timing.display()
            );
            Ok(())
        }
        _ => write_outputs(&raw, &out),
    }
}
