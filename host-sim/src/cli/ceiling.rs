//! Ceilings for the count flags, checked before any work.
//!
//! A count flag passes its parser when it is a positive 32-bit number, but the run it asks for
//! may not fit the machine: 4 × 10⁹ trials would abort on a failed allocation, and 10⁹ trials
//! of 10⁴ simulations would run for years without a word. So each command derives, from the
//! flags together, what the run would hold in memory (its records, and the outputs staged
//! for [`super::Outputs`]) and how many planner simulations it would run, and refuses a run
//! over [`MEMORY_CEILING`] or [`WORK_CEILING`] with a message that gives the ceiling for the
//! flag and what it stands for. The bytes per record are named constants pinned by tests
//! against the committed raw files (each at least twice the measured size).

/// What a study may plan to hold: 4 GiB of records and staged outputs.
pub const MEMORY_CEILING: u64 = 4 << 30;
/// Planner simulations a run may plan, counted as if every episode ran to its step limit:
/// 10¹³ (about 116 days of one core at the measured 1 M simulations per second,
/// `docs/frontier.md`; the studies' episodes mostly end well before their limit).
pub const WORK_CEILING: u128 = 10_000_000_000_000;

/// Bytes a record (one planner on one trial: its result and, for the path figures, its
/// path) may take in memory and as staged JSON, for the studies on RockSample and Cuprite.
pub const RECORD_BYTES: u64 = 4096;
/// Bytes a drawn Cuprite pixel takes (224 channels of `f64`, and its copy in the split).
pub const PIXEL_BYTES: u64 = 224 * 8 * 2;

/// Refuses `count` (given by `flag`) when `count × per_count` records of `record_bytes` each
/// exceed [`MEMORY_CEILING`]; `per` says what a count holds ("records per trial").
pub fn check_memory(
    flag: &str,
    count: u64,
    per_count: u64,
    record_bytes: u64,
    per: &str,
) -> Result<(), String> {
    let each = per_count.max(1).saturating_mul(record_bytes);
    let need = u128::from(count) * u128::from(each);
    if need <= u128::from(MEMORY_CEILING) {
        return Ok(());
    }
    Err(format!(
        "{flag} {count}: {count} × {per_count} {per} × {record_bytes} bytes = {} of records; the ceiling is {flag} {} ({} of records and staged outputs)",
        bytes(need),
        MEMORY_CEILING / each,
        bytes(u128::from(MEMORY_CEILING)),
    ))
}

/// Refuses a run of `sims` planner simulations in all (`what` says how they add up, naming
/// the flags) over [`WORK_CEILING`].
pub fn check_work(sims: u128, what: &str) -> Result<(), String> {
    if sims <= WORK_CEILING {
        return Ok(());
    }
    Err(format!(
        "{what}: up to {sims:.3e} planner simulations; the ceiling is {WORK_CEILING:.0e} (about 116 days of one core at 1 M simulations per second, every episode at its step limit): shard the run (--shard) or lower a count",
        sims = sims as f64,
        WORK_CEILING = WORK_CEILING as f64,
    ))
}

/// `n` bytes as GiB or TiB.
fn bytes(n: u128) -> String {
    let gib = n as f64 / f64::from(1u32 << 30);
    if gib >= 1024.0 {
        format!("{:.1} TiB", gib / 1024.0)
    } else {
        format!("{gib:.1} GiB")
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    fn committed(rel: &str) -> serde_json::Value {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(rel);
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    }

    #[test]
    fn the_record_size_is_at_least_twice_what_the_committed_records_take() {
        // Cuprite's Table II (per planner and trial, its path included) and Table I's raw
        // records (per configuration, planner and trial), as pretty JSON.
        for (rel, key) in [
            ("results/cuprite/table.json", "per_trial"),
            ("results/rocksample/raw.json", "records"),
            ("results/rocksample/ablation/raw.json", "records"),
        ] {
            let v = committed(rel);
            let n = v[key].as_array().unwrap().len() as u64;
            let text = serde_json::to_string_pretty(&v).unwrap().len() as u64;
            assert!(
                2 * text / n <= RECORD_BYTES,
                "{rel}: {} bytes per record",
                text / n
            );
        }
    }

    #[test]
    fn a_count_over_the_ceiling_is_refused_with_the_ceiling() {
        assert!(check_memory("--trials", 1000, 6, RECORD_BYTES, "records per trial").is_ok());
        let e = check_memory(
            "--trials",
            4_000_000_000,
            6,
            RECORD_BYTES,
            "records per trial",
        )
        .unwrap_err();
        assert!(e.contains("the ceiling is --trials 174762 (4.0 GiB"), "{e}");
        assert!(e.contains("89.4 TiB"), "{e}");
        // The ceiling itself passes, one more does not.
        assert!(check_memory("--trials", 174_762, 6, RECORD_BYTES, "r").is_ok());
        assert!(check_memory("--trials", 174_763, 6, RECORD_BYTES, "r").is_err());
        assert!(check_work(WORK_CEILING, "x").is_ok());
        let e = check_work(WORK_CEILING + 1, "--trials × --sims").unwrap_err();
        assert!(e.starts_with("--trials × --sims: up to 1.000e13"), "{e}");
    }
}
