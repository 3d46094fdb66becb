//! Value parsers for the command-line flags: every number is checked when clap parses it, so a
//! bad value is refused (with the flag, the value and the allowed range in the message, exit
//! code 2) before any work starts.
//!
//! Integer counts use clap's own ranged parsers ([`count_u32`], [`count_usize`], …); clap has
//! none for floats, so the float rules are the small functions below, each the rule its name
//! says. A rule that depends on two flags (`--rank` below `--dims`, say) cannot live in a value
//! parser and is checked by the command's `check` method, also before any work.

use clap::builder::{RangedU64ValueParser, TypedValueParser};

/// A count of at least one, as `u32` (simulations, trials).
pub fn count_u32() -> RangedU64ValueParser<u32> {
    RangedU64ValueParser::<u32>::new().range(1..=u64::from(u32::MAX))
}

/// A count of at least one, as `u64` (at most 2³² − 1: no study runs more).
pub fn count_u64() -> RangedU64ValueParser<u64> {
    RangedU64ValueParser::<u64>::new().range(1..=u64::from(u32::MAX))
}

/// A count of at least one, as `usize` (at most 2³² − 1).
pub fn count_usize() -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(1..=u64::from(u32::MAX))
}

/// An integer in `lo..=hi`, as `usize`.
pub fn usize_in(lo: usize, hi: usize) -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(lo as u64..=hi as u64)
}

/// A search horizon of at least one step, as `u16`.
pub fn depth() -> RangedU64ValueParser<u16> {
    RangedU64ValueParser::<u16>::new().range(1..=u64::from(u16::MAX))
}

/// A worker-thread count: 1 to 1024 (rayon would take 0 as "all cores"; we refuse it so that
/// `--threads 0` is not silently something else).
pub fn threads() -> RangedU64ValueParser<usize> {
    RangedU64ValueParser::<usize>::new().range(1..=1024)
}

fn real(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{s} is not finite (NaN and ±inf are refused)"));
    }
    Ok(v)
}

/// A finite real ≥ 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if v < 0.0 {
        return Err(format!("{s} is negative (allowed: a finite real ≥ 0)"));
    }
    Ok(v)
}

/// A finite real > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if v <= 0.0 {
        return Err(format!("{s} is not positive (allowed: a finite real > 0)"));
    }
    Ok(v)
}

/// A finite real in [0, 1].
pub fn unit_closed(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if !(0.0..=1.0).contains(&v) {
        return Err(format!("{s} is outside [0, 1]"));
    }
    Ok(v)
}

/// A finite real in [0, 1).
pub fn unit_half_open(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if !(0.0..1.0).contains(&v) {
        return Err(format!("{s} is outside [0, 1)"));
    }
    Ok(v)
}

/// An `f64` rule as an `f32` flag. A value that is finite as `f64` but not as `f32` (above
/// 3.4e38) is refused too.
pub fn f32_of(rule: fn(&str) -> Result<f64, String>) -> impl TypedValueParser<Value = f32> {
    move |s: &str| -> Result<f32, String> {
        let v = rule(s)? as f32;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{s} does not fit a 32-bit float"))
        }
    }
}

/// `--tree-prior`: RockSample's preferred actions for the tree, or none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PriorArg(pub Option<shm_scenarios::rocksample::TreePrior>);

impl std::fmt::Display for PriorArg {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            None => f.write_str("none"),
            Some(p) => {
                write!(f, "{},{},{}", p.visits, p.value, p.sure)?;
                if p.exclusive {
                    f.write_str(",x")?;
                    if p.unprune_at != u32::MAX {
                        write!(f, "{}", p.unprune_at)?;
                    }
                }
                Ok(())
            }
        }
    }
}

/// Parses `none`, `visits,value,sure`, `visits,value,sure,x` or `visits,value,sure,xN`:
/// pseudo-visits (finite, ≥ 0), their mean return (finite), the evidence in 1/8 nat beyond
/// which a rock counts as known (0 to 127), `x` to try only preferred actions, and `xN` to
/// try only them at a node visited fewer than N times (progressive un-pruning; N from 1 to
/// 4294967294).
pub fn tree_prior(v: &str) -> Result<PriorArg, String> {
    if v == "none" {
        return Ok(PriorArg(None));
    }
    let parts: Vec<&str> = v.split(',').map(str::trim).collect();
    let bad = || {
        format!(
            "'{v}': expected none, visits,value,sure, visits,value,sure,x or visits,value,sure,xN"
        )
    };
    if !(3..=4).contains(&parts.len()) || parts.get(3).is_some_and(|x| !x.starts_with('x')) {
        return Err(bad());
    }
    let unprune_at = match parts.get(3).map(|x| &x[1..]) {
        None | Some("") => u32::MAX,
        Some(n) => match n.parse::<u32>() {
            Ok(k) if n.bytes().all(|b| b.is_ascii_digit()) && (1..u32::MAX).contains(&k) => k,
            _ => {
                return Err(format!(
                    "'{v}': the un-pruning count after x must be an integer from 1 to 4294967294"
                ))
            }
        },
    };
    let visits = real(parts[0])?;
    let value = real(parts[1])?;
    if visits < 0.0 || !(visits as f32).is_finite() || !(value as f32).is_finite() {
        return Err(format!(
            "'{v}': visits must be ≥ 0, and both must fit a 32-bit float"
        ));
    }
    let sure: i8 = parts[2]
        .parse()
        .ok()
        .filter(|s: &i8| *s >= 0)
        .ok_or_else(|| format!("'{v}': sure must be an integer from 0 to 127"))?;
    Ok(PriorArg(Some(shm_scenarios::rocksample::TreePrior {
        visits: visits as f32,
        value: value as f32,
        exclusive: parts.len() == 4,
        unprune_at,
        sure,
    })))
}

/// The one rule for lists: every value of a list flag at most once. A repeat would run the
/// same configuration twice (or be merged silently), so it is refused, naming the flag and
/// the value; `--help` says so on every list flag.
pub fn distinct<T: PartialEq + std::fmt::Debug>(flag: &str, values: &[T]) -> Result<(), String> {
    for (i, v) in values.iter().enumerate() {
        if values[..i].contains(v) {
            return Err(format!(
                "{flag}: {v:?} is given twice; each value at most once"
            ));
        }
    }
    Ok(())
}

/// [`distinct`] for paths, compared after resolving `.`, `..` and links (so `a/x` and
/// `./a/../a/x` are the same input); a path that does not resolve is compared as given.
pub fn distinct_paths(flag: &str, paths: &[std::path::PathBuf]) -> Result<(), String> {
    let canon: Vec<std::path::PathBuf> = paths
        .iter()
        .map(|p| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone()))
        .collect();
    for (i, c) in canon.iter().enumerate() {
        if let Some(j) = canon[..i].iter().position(|d| d == c) {
            return Err(format!(
                "{flag}: {} and {} are the same file; each input at most once",
                paths[j].display(),
                paths[i].display()
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn float_rules_refuse_what_their_names_exclude() {
        for bad in ["NaN", "nan", "inf", "-inf", "x", ""] {
            assert!(non_negative(bad).is_err(), "{bad}");
            assert!(positive(bad).is_err(), "{bad}");
            assert!(unit_closed(bad).is_err(), "{bad}");
        }
        assert_eq!(non_negative("0"), Ok(0.0));
        assert!(non_negative("-0.1").is_err());
        assert!(positive("0").is_err());
        assert_eq!(positive("2.5"), Ok(2.5));
        assert!(unit_closed("1.01").is_err());
        assert_eq!(unit_closed("1"), Ok(1.0));
        assert!(unit_half_open("1").is_err());
        assert_eq!(unit_half_open("0"), Ok(0.0));
    }

    #[test]
    fn tree_prior_takes_its_three_forms_and_refuses_the_rest() {
        assert_eq!(tree_prior("none"), Ok(PriorArg(None)));
        let p = tree_prior("0,0,16,x").unwrap();
        assert_eq!(p.to_string(), "0,0,16,x");
        assert!(p.0.unwrap().exclusive);
        let q = tree_prior("10, 2.5, 8").unwrap();
        assert_eq!(q.to_string(), "10,2.5,8");
        assert!(!q.0.unwrap().exclusive);
        let u = tree_prior("0,0,16,x4000").unwrap();
        assert_eq!(u.to_string(), "0,0,16,x4000");
        assert_eq!(u.0.unwrap().unprune_at, 4000);
        assert_eq!(p.0.unwrap().unprune_at, u32::MAX);
        for bad in [
            "",
            "x",
            "1,2",
            "1,2,3,y",
            "0,0,16,x0",
            "0,0,16,x-3",
            "0,0,16,x+3",
            "0,0,16,x4294967295",
            "0,0,16,xy",
            "0,0,16,x 5",
            "1,2,3,x,5",
            "-1,0,16",
            "0,0,-1",
            "0,0,128",
            "NaN,0,16",
            "0,inf,16",
            "1e39,0,16",
            "0,0,1.5",
        ] {
            assert!(tree_prior(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn integer_parsers_refuse_zero_and_overflow() {
        let cmd = clap::Command::new("t")
            .arg(clap::Arg::new("n").long("n").value_parser(count_u32()))
            .arg(clap::Arg::new("d").long("d").value_parser(depth()));
        assert!(cmd.clone().try_get_matches_from(["t", "--n", "0"]).is_err());
        assert!(cmd
            .clone()
            .try_get_matches_from(["t", "--n", "4294967296"])
            .is_err());
        assert!(cmd.clone().try_get_matches_from(["t", "--d", "0"]).is_err());
        let m = cmd.try_get_matches_from(["t", "--n", "7"]).unwrap();
        assert_eq!(m.get_one::<u32>("n"), Some(&7));
    }

    #[test]
    fn f32_flags_refuse_values_beyond_f32() {
        let cmd = clap::Command::new("t").arg(
            clap::Arg::new("c")
                .long("c")
                .value_parser(f32_of(non_negative)),
        );
        assert!(cmd
            .clone()
            .try_get_matches_from(["t", "--c", "1e39"])
            .is_err());
        let m = cmd.try_get_matches_from(["t", "--c", "5"]).unwrap();
        assert_eq!(m.get_one::<f32>("c"), Some(&5.0));
    }
}
