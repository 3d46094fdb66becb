//! The stated worst-case bound on instructions per decision (see `docs/firmware.md`).
//!
//! A decision is its per-step overhead (checking the seals, clearing the tree, the final scan
//! of the edges and the choice, resealing) plus its search loop, and the loop runs at most
//! `Budget::max_simulations` simulations. The firmware reports, per step, the instructions of
//! its longest simulation (`sim=`) and of its search loop (`search=`). Taking the maxima of
//! both operations over every step of every seed, the bound of a configuration is
//!
//! ```text
//! bound = overhead_max + max_simulations × sim_max
//! ```
//!
//! The rest of the budget enters through the two maxima: `max_depth` caps the transitions of
//! one simulation (tree descent plus rollout), `max_transitions` ends the loop early and
//! `max_nodes` caps the tree the overhead scans. The per-step watchdog (`STEP_DEADLINE`) caps
//! the loop too, at the deadline plus one simulation; the bound does not rely on it.
//!
//! The bound is blessed into the baseline with the other figures. Every later run, and every
//! fault-injection campaign, is checked against the blessed bound: a step above it means a
//! simulation or the overhead got more expensive than ever measured, which is exactly what the
//! bound claims cannot happen.

use crate::trace::StepParts;

/// The per-operation maxima of a run and the bound they give.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bound {
    /// The most instructions one simulation took.
    pub sim_max: u64,
    /// The most instructions a step spent outside its search loop.
    pub overhead_max: u64,
    /// `overhead_max + max_simulations × sim_max`.
    pub instructions: u64,
}

/// The bound from the per-step parts of a run and the configuration's simulation budget;
/// `None` when the run reported no parts (a firmware without `sim=`/`search=`).
pub fn derive(parts: &[StepParts], max_simulations: u32) -> Option<Bound> {
    let sim_max = parts.iter().map(|p| p.sim_max).max()?;
    let overhead_max = parts.iter().map(|p| p.overhead).max()?;
    let instructions =
        overhead_max.saturating_add(sim_max.saturating_mul(u64::from(max_simulations)));
    Some(Bound {
        sim_max,
        overhead_max,
        instructions,
    })
}

/// The steps (index, instructions) above `bound`.
pub fn broken(steps: &[u64], bound: u64) -> Vec<(usize, u64)> {
    steps
        .iter()
        .copied()
        .enumerate()
        .filter(|&(_, i)| i > bound)
        .collect()
}

/// What a fault campaign's `injections.csv` says about the bound.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CampaignCheck {
    /// Injections whose worst step is held to the bound.
    pub checked: usize,
    /// Injections left out: upsets of the stack (which holds the working copy of the budget
    /// and the mission's own instruction measurement) and steps that were repeated after a
    /// detection (two decisions in one measured step).
    pub excluded: usize,
    /// The worst step of the checked injections.
    pub worst: u64,
    /// Checked injections above the bound: (index, region, worst step).
    pub over: Vec<(String, String, u64)>,
}

/// Checks the `worst_instr` column of a campaign's `injections.csv` against `bound`.
/// Outcomes whose measured step holds one decision (`masked`, `silent_divergence`,
/// `illegal_action`, `unsound_decision`, `over_budget`) are checked unless the upset hit the
/// stack; the others (detections, whose step repeats the decision, and runs that did not
/// finish) are excluded.
pub fn check_campaign(csv: &str, bound: u64) -> Result<CampaignCheck, String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or("empty file")?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("no `{name}` column"))
    };
    let (ci, cr, co, cw) = (
        col("index")?,
        col("region")?,
        col("outcome")?,
        col("worst_instr")?,
    );
    let mut c = CampaignCheck::default();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let get = |i: usize| {
            f.get(i)
                .copied()
                .ok_or(format!("row {}: too few fields", n + 2))
        };
        let region = get(cr)?;
        let outcome = get(co)?;
        let one_decision = matches!(
            outcome,
            "masked" | "silent_divergence" | "illegal_action" | "unsound_decision" | "over_budget"
        );
        if region == "stack" || !one_decision {
            c.excluded += 1;
            continue;
        }
        let worst: u64 = get(cw)?
            .parse()
            .map_err(|e| format!("row {}: worst_instr: {e}", n + 2))?;
        c.checked += 1;
        c.worst = c.worst.max(worst);
        if worst > bound {
            c.over
                .push((get(ci)?.to_string(), region.to_string(), worst));
        }
    }
    Ok(c)
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    fn parts(v: &[(u64, u64)]) -> Vec<StepParts> {
        v.iter()
            .map(|&(sim_max, overhead)| StepParts { sim_max, overhead })
            .collect()
    }

    #[test]
    fn the_bound_takes_each_maximum_from_its_own_step() {
        // The longest simulation and the largest overhead come from different steps.
        let b = derive(&parts(&[(10, 500), (30, 100), (20, 200)]), 100).expect("parts");
        assert_eq!(b.sim_max, 30);
        assert_eq!(b.overhead_max, 500);
        assert_eq!(b.instructions, 500 + 100 * 30);
        assert_eq!(derive(&[], 100), None);
        assert_eq!(
            derive(&parts(&[(u64::MAX, 1)]), 2)
                .expect("parts")
                .instructions,
            u64::MAX,
            "saturates"
        );
    }

    #[test]
    fn only_steps_above_the_bound_break_it() {
        assert_eq!(broken(&[10, 11, 9, 12], 11), vec![(3, 12)]);
        assert!(broken(&[], 0).is_empty());
    }

    #[test]
    fn the_campaign_check_holds_single_decision_steps_and_leaves_out_stack_and_repeats() {
        let csv = "index,region,addr,bit,ticks,outcome,first_diff,detected_at,what,worst_instr\n\
                   0,belief,0x1,4,5,detected_recovered,,28,belief,900\n\
                   1,tree,0x2,2,3,masked,,,,100\n\
                   2,tree,0x3,2,3,silent_divergence,4,,,150\n\
                   3,stack,0x4,1,1,masked,,,,99999\n";
        let c = check_campaign(csv, 120).expect("valid csv");
        assert_eq!((c.checked, c.excluded, c.worst), (2, 2, 150));
        assert_eq!(c.over, vec![("2".into(), "tree".into(), 150)]);
        assert!(check_campaign(csv, 150).expect("valid csv").over.is_empty());
        assert!(check_campaign("index,region\n", 1).is_err());
        assert!(check_campaign("", 1).is_err());
    }
}
