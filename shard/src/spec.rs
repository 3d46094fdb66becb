//! Which shard a process runs: `--shard i/n`, or Slurm's job array.
//!
//! The rule, for every sharded command:
//! * `--shard i/n` (1 ≤ i ≤ n) given: that shard, whatever the environment says (the commands
//!   print a note when a Slurm array task is also present).
//! * Otherwise, inside a Slurm job array (`SLURM_ARRAY_TASK_ID` set): shard
//!   `TASK_ID − TASK_MIN + 1` of `TASK_COUNT`. The array must be contiguous with step 1
//!   (`--array=1-8`, `--array=0-7`); any other is refused, since its tasks would not cover the
//!   shards exactly once.
//! * Otherwise: no shard, the whole run.

/// Shard `index` of `count`, 1-based: it runs the work items `k` with `k mod count = index − 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Shard {
    /// 1 ≤ index ≤ count.
    pub index: u64,
    /// Shards in the run.
    pub count: u64,
}

impl Shard {
    /// Whether work item `k` (0-based) belongs to this shard.
    pub fn owns(&self, k: u64) -> bool {
        k % self.count == self.index - 1
    }

    /// `i/n`.
    pub fn label(&self) -> String {
        format!("{}/{}", self.index, self.count)
    }

    /// The shard's file name: `shard-i-of-n.shard`.
    pub fn file_name(&self) -> String {
        format!("shard-{}-of-{}.shard", self.index, self.count)
    }
}

/// Parses `i/n` with 1 ≤ i ≤ n.
///
/// # Errors
/// A message naming the value and the rule.
pub fn parse(s: &str) -> Result<Shard, String> {
    let err = || format!("'{s}': expected i/n with 1 <= i <= n");
    let (i, n) = s.split_once('/').ok_or_else(err)?;
    let index: u64 = i.trim().parse().map_err(|_| err())?;
    let count: u64 = n.trim().parse().map_err(|_| err())?;
    if count == 0 || index == 0 || index > count {
        return Err(err());
    }
    Ok(Shard { index, count })
}

/// Where a shard came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// `--shard`.
    Flag,
    /// Slurm's job array.
    Slurm,
}

/// The shard of this process (see the module documentation), reading the environment through
/// `env`; `None` for the whole run.
///
/// # Errors
/// A Slurm array that does not map onto shards, or a variable that does not parse, named.
pub fn resolve(
    flag: Option<Shard>,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Option<(Shard, Source)>, String> {
    let task = env("SLURM_ARRAY_TASK_ID");
    if let Some(s) = flag {
        return Ok(Some((s, Source::Flag)));
    }
    let Some(task) = task else {
        return Ok(None);
    };
    let num = |name: &str| -> Result<u64, String> {
        let v = env(name).ok_or_else(|| {
            format!("SLURM_ARRAY_TASK_ID is set but {name} is not: not a Slurm array task?")
        })?;
        v.trim()
            .parse()
            .map_err(|_| format!("{name}='{v}' is not a non-negative integer"))
    };
    let id: u64 = task
        .trim()
        .parse()
        .map_err(|_| format!("SLURM_ARRAY_TASK_ID='{task}' is not a non-negative integer"))?;
    let (count, min, max) = (
        num("SLURM_ARRAY_TASK_COUNT")?,
        num("SLURM_ARRAY_TASK_MIN")?,
        num("SLURM_ARRAY_TASK_MAX")?,
    );
    let step = env("SLURM_ARRAY_TASK_STEP").map_or(Ok(1), |_| num("SLURM_ARRAY_TASK_STEP"))?;
    if step != 1 || max < min || max - min + 1 != count || id < min || id > max {
        return Err(format!(
            "the Slurm array (tasks {min}-{max}, step {step}, count {count}) is not contiguous: \
             submit it as --array=1-N (or pass --shard i/n)"
        ));
    }
    Ok(Some((
        Shard {
            index: id - min + 1,
            count,
        },
        Source::Slurm,
    )))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn env(vars: &'static [(&'static str, &'static str)]) -> impl Fn(&str) -> Option<String> {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn the_flag_wins_over_the_slurm_array() {
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "8"),
        ]);
        let flag = Some(Shard { index: 2, count: 4 });
        assert_eq!(
            resolve(flag, &e).unwrap(),
            Some((Shard { index: 2, count: 4 }, Source::Flag))
        );
        assert_eq!(
            resolve(None, &e).unwrap(),
            Some((Shard { index: 3, count: 8 }, Source::Slurm))
        );
    }

    #[test]
    fn zero_based_arrays_map_onto_shards() {
        let e = env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
        ]);
        assert_eq!(
            resolve(None, &e).unwrap(),
            Some((Shard { index: 1, count: 4 }, Source::Slurm))
        );
    }

    #[test]
    fn arrays_with_gaps_or_steps_are_refused() {
        let gap = env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "5"),
        ]);
        assert!(resolve(None, &gap).unwrap_err().contains("not contiguous"));
        let step = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]);
        assert!(resolve(None, &step).is_err());
        let half = env(&[("SLURM_ARRAY_TASK_ID", "3")]);
        assert!(resolve(None, &half)
            .unwrap_err()
            .contains("SLURM_ARRAY_TASK_COUNT"));
        assert_eq!(resolve(None, &env(&[])).unwrap(), None);
    }

    #[test]
    fn shard_syntax_and_ownership() {
        assert_eq!(parse("2/4"), Ok(Shard { index: 2, count: 4 }));
        for bad in ["0/4", "5/4", "x", "1/0", "-1/3"] {
            assert!(parse(bad).is_err(), "{bad}");
        }
        let s = Shard { index: 2, count: 3 };
        let owned: Vec<u64> = (0..9).filter(|&k| s.owns(k)).collect();
        assert_eq!(owned, [1, 4, 7]);
    }
}
