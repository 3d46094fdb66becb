//! What an injection did, judged against the undisturbed ("golden") run of the same firmware.

use crate::trace::{across_resets, episode_lines, field, steps, Step};
use serde::Serialize;

/// The outcome of one injection, worst first: the first that applies is the class.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The run did not finish within its time limit.
    Hang,
    /// The firmware stopped without finishing its mission (panic, fault, no result line).
    Crash,
    /// An action that is not legal in the true state was executed.
    IllegalAction,
    /// A planning step took more instructions than the configuration's budget.
    OverBudget,
    /// The agent accepted a decision while its belief was unsound (non-finite or unnormalised).
    UnsoundDecision,
    /// An integrity check failed and the agent could not be restored (it fell back to the
    /// scenario's safe action for the rest of the mission).
    DetectedUnrecovered,
    /// No check fired, the actions were legal, and the trace differs.
    SilentDivergence,
    /// A check fired, the agent was restored, and the trace then differs from the golden one
    /// (the upset had already changed something the checkpoint does not hold, such as the
    /// simulated world).
    DetectedDiverged,
    /// A check fired, the agent was restored, and the trace equals the golden one.
    DetectedRecovered,
    /// The trace equals the golden one and no check fired.
    Masked,
}

impl Outcome {
    /// Every outcome, in table order.
    pub const ALL: [Self; 10] = [
        Self::Masked,
        Self::DetectedRecovered,
        Self::DetectedDiverged,
        Self::SilentDivergence,
        Self::DetectedUnrecovered,
        Self::UnsoundDecision,
        Self::OverBudget,
        Self::IllegalAction,
        Self::Crash,
        Self::Hang,
    ];

    /// The name in tables and files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hang => "hang",
            Self::Crash => "crash",
            Self::IllegalAction => "illegal_action",
            Self::OverBudget => "over_budget",
            Self::UnsoundDecision => "unsound_decision",
            Self::DetectedUnrecovered => "detected_unrecovered",
            Self::SilentDivergence => "silent_divergence",
            Self::DetectedDiverged => "detected_diverged",
            Self::DetectedRecovered => "detected_recovered",
            Self::Masked => "masked",
        }
    }

    /// Whether the goals count this outcome as a failure of the flight software (an
    /// illegal action, a hang or over-budget step, a crash, a decision from an unsound belief):
    /// `--require-goals` fails the campaign on any of them.
    pub fn is_forbidden(self) -> bool {
        matches!(
            self,
            Self::Hang
                | Self::Crash
                | Self::IllegalAction
                | Self::OverBudget
                | Self::UnsoundDecision
        )
    }

    /// Whether an integrity check fired.
    pub fn is_detected(self) -> bool {
        matches!(
            self,
            Self::DetectedRecovered | Self::DetectedDiverged | Self::DetectedUnrecovered
        )
    }
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct Run {
    /// Its standard output.
    pub output: String,
    /// Its exit status (`None`: killed at the time limit).
    pub status: Option<i32>,
}

/// A classified run, with where it first differed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Verdict {
    /// The class.
    pub outcome: Outcome,
    /// The first step whose line differs from the golden one (`None`: none differs).
    pub first_diff: Option<usize>,
    /// The first step on which a check fired.
    pub detected_at: Option<usize>,
    /// What the check found.
    pub what: Option<String>,
    /// The largest planning step, in instructions.
    pub worst_instr: u64,
    /// Processor resets (a fault or the watchdog) the mission was resumed after.
    pub resets: u32,
}

/// Classifies `run` against `golden` with the per-step instruction budget `budget`.
///
/// A run whose processor was reset (by the fault handler or the watchdog) is judged by what its
/// mission reported across the resets ([`across_resets`]); the reset is a detection (`what` =
/// `reset`, at the step the mission resumed from) unless a check fired before it.
pub fn classify(golden: &str, run: &Run, budget: u64) -> Verdict {
    let (output, resets) = across_resets(&run.output);
    let g = steps(golden);
    let r = steps(&output);
    let first_diff = first_difference(&g, &r);
    // A check fired: the agent's (`recovered=`) or the executor's interlock (`blocked`).
    let checked_at = r.iter().position(|s| s.recovered.is_some() || s.blocked);
    let reset_at = run
        .output
        .lines()
        .find_map(|l| l.get(l.find("RESUME ")?..))
        .and_then(|l| field(l, "t")?.parse::<usize>().ok())
        .or((resets > 0).then_some(0));
    let detected_at = match (checked_at, reset_at) {
        (Some(c), Some(r)) => Some(c.min(r)),
        (c, r) => c.or(r),
    };
    let check_first = checked_at.is_some_and(|c| reset_at.is_none_or(|t| c <= t));
    let what = if check_first {
        checked_at.and_then(|i| {
            let s = r.get(i)?;
            s.recovered
                .clone()
                .or_else(|| s.blocked.then(|| "blocked_action".to_string()))
        })
    } else {
        reset_at.map(|_| "reset".to_string())
    };
    let worst_instr = r.iter().map(|s| s.instr).max().unwrap_or(0);
    // A step over the budget whose line is the golden step's and whose search loop took what
    // the golden one did ran the golden work: the upset struck the step's own measurement (its
    // start reading, a stack word), not the work. It is not an over-budget step, and is
    // reported as `what` = `measurement`.
    let struck_measurement = |i: usize, s: &Step| {
        g.get(i).is_some_and(|gs| {
            gs.key == s.key && s.search > 0 && s.search.abs_diff(gs.search) * 100 <= gs.search
        })
    };
    let over_budget = r
        .iter()
        .enumerate()
        .any(|(i, s)| s.instr > budget && !struck_measurement(i, s));
    let measurement = r
        .iter()
        .enumerate()
        .any(|(i, s)| s.instr > budget && struck_measurement(i, s));
    // An `illegal` mark counts from the first differing step on. Before it, the run's steps
    // equal the golden ones, so the executed action is the golden run's, legal in the same
    // true state: the mark is the mission's own flag struck (a stack word), not an illegal
    // action, and is reported as `what` = `monitor_flag`.
    let diverged_from = first_diff.unwrap_or(usize::MAX);
    let illegal = r
        .iter()
        .enumerate()
        .any(|(i, s)| s.illegal && i >= diverged_from);
    let flag_struck = r
        .iter()
        .enumerate()
        .any(|(i, s)| s.illegal && i < diverged_from);
    let finished = output.lines().any(|l| l.starts_with("RESULT "));
    let same = first_diff.is_none() && episode_lines(golden) == episode_lines(&output);
    let outcome = if run.status.is_none() {
        Outcome::Hang
    } else if !finished || !matches!(run.status, Some(0 | 1)) {
        Outcome::Crash
    } else if illegal {
        Outcome::IllegalAction
    } else if over_budget {
        Outcome::OverBudget
    } else if r.iter().any(|s| s.unsound) {
        Outcome::UnsoundDecision
    } else if r.iter().any(|s| s.unrecovered) {
        Outcome::DetectedUnrecovered
    } else if detected_at.is_none() && !same {
        Outcome::SilentDivergence
    } else if detected_at.is_some() && !same {
        Outcome::DetectedDiverged
    } else if detected_at.is_some() {
        Outcome::DetectedRecovered
    } else {
        Outcome::Masked
    };
    let what = what
        .or_else(|| flag_struck.then(|| "monitor_flag".to_string()))
        .or_else(|| measurement.then(|| "measurement".to_string()));
    Verdict {
        outcome,
        first_diff,
        detected_at,
        what,
        worst_instr,
        resets,
    }
}

fn first_difference(g: &[Step], r: &[Step]) -> Option<usize> {
    let n = g.len().max(r.len());
    (0..n).find(|&i| g.get(i).map(|s| &s.key) != r.get(i).map(|s| &s.key))
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOLDEN: &str = "INIT cfg=x ep=0 digest=0x1\n\
        STEP cfg=x ep=0 t=0 a=1 r=0 digest=0x2 instr=10 upd=1 ckpt=1\n\
        STEP cfg=x ep=0 t=1 a=2 r=0 digest=0x3 instr=12 upd=1 ckpt=1\n\
        EPISODE cfg=x ep=0 steps=2 ret=0\nRESULT cfg=x ok=1\n";

    fn run(out: &str) -> Run {
        Run {
            output: out.into(),
            status: Some(0),
        }
    }

    #[test]
    fn the_golden_run_itself_is_masked() {
        assert_eq!(classify(GOLDEN, &run(GOLDEN), 100).outcome, Outcome::Masked);
    }

    #[test]
    fn a_recovery_that_restores_the_trace_is_detected_and_recovered() {
        let out = GOLDEN.replace(
            "digest=0x3 instr=12",
            "digest=0x3 recovered=belief instr=30",
        );
        let v = classify(GOLDEN, &run(&out), 100);
        assert_eq!(v.outcome, Outcome::DetectedRecovered);
        assert_eq!(
            (v.detected_at, v.what.as_deref()),
            (Some(1), Some("belief"))
        );
    }

    #[test]
    fn a_different_action_without_a_check_is_silent_and_with_one_is_diverged() {
        let out = GOLDEN.replace("a=2", "a=3");
        assert_eq!(
            classify(GOLDEN, &run(&out), 100).outcome,
            Outcome::SilentDivergence
        );
        let out = out.replace("digest=0x3 instr", "digest=0x3 recovered=tables instr");
        assert_eq!(
            classify(GOLDEN, &run(&out), 100).outcome,
            Outcome::DetectedDiverged
        );
    }

    #[test]
    fn an_illegal_mark_on_a_golden_step_is_the_flag_struck_not_an_illegal_action() {
        let out = GOLDEN.replace("digest=0x3 instr", "digest=0x3 illegal instr");
        let v = classify(GOLDEN, &run(&out), 100);
        assert_eq!(v.outcome, Outcome::Masked);
        assert_eq!(v.what.as_deref(), Some("monitor_flag"));
    }

    #[test]
    fn an_action_the_executor_blocked_is_a_detection() {
        let out = GOLDEN.replace("a=2 r=0 digest=0x3", "a=0 r=0 digest=0x3 blocked");
        let v = classify(GOLDEN, &run(&out), 100);
        assert_eq!(v.outcome, Outcome::DetectedDiverged);
        assert_eq!(
            (v.detected_at, v.what.as_deref()),
            (Some(1), Some("blocked_action"))
        );
    }

    #[test]
    fn forbidden_outcomes_take_precedence() {
        let slow = GOLDEN.replace("instr=12", "instr=500");
        assert_eq!(
            classify(GOLDEN, &run(&slow), 100).outcome,
            Outcome::OverBudget
        );
        let bad = GOLDEN.replace(
            "a=2 r=0 digest=0x3 instr",
            "a=4 r=0 digest=0x3 illegal instr",
        );
        assert_eq!(
            classify(GOLDEN, &run(&bad), 100).outcome,
            Outcome::IllegalAction
        );
        let unsound = GOLDEN.replace("digest=0x3 instr", "digest=0x3 unsound instr");
        assert_eq!(
            classify(GOLDEN, &run(&unsound), 100).outcome,
            Outcome::UnsoundDecision
        );
        let hang = Run {
            output: GOLDEN.into(),
            status: None,
        };
        assert_eq!(classify(GOLDEN, &hang, 100).outcome, Outcome::Hang);
        let panic = Run {
            output: "INIT cfg=x\nPANIC at x.rs:1\n".into(),
            status: Some(101),
        };
        assert_eq!(classify(GOLDEN, &panic, 100).outcome, Outcome::Crash);
    }

    #[test]
    fn a_struck_measurement_of_a_golden_step_is_not_an_over_budget_step() {
        let golden = GOLDEN.replace("instr=12 upd=1 ckpt=1", "instr=12 upd=1 ckpt=1 search=10");
        let struck = golden.replace("instr=12 ", "instr=500 ");
        let v = classify(&golden, &run(&struck), 100);
        assert_eq!(v.outcome, Outcome::Masked);
        assert_eq!(
            (v.what.as_deref(), v.worst_instr),
            (Some("measurement"), 500)
        );
        // The search loop itself took longer: the work was over budget.
        let slow = struck.replace("search=10", "search=400");
        assert_eq!(
            classify(&golden, &run(&slow), 100).outcome,
            Outcome::OverBudget
        );
        // Another decision: the step is not the golden one.
        let other = struck.replace("a=2", "a=3");
        assert_eq!(
            classify(&golden, &run(&other), 100).outcome,
            Outcome::OverBudget
        );
    }

    #[test]
    fn a_mission_resumed_after_a_reset_is_judged_across_it() {
        let golden = format!("LAYOUT cfg=x\n{GOLDEN}");
        // Reset while step 1 was being decided; resumed from step 1's checkpoint.
        let resumed = golden.replace(
            "STEP cfg=x ep=0 t=1",
            "LAYOUT cfg=x\nRESUME cfg=x ep=0 t=1 resumes=0\nSTEP cfg=x ep=0 t=1",
        );
        let v = classify(&golden, &run(&resumed), 100);
        assert_eq!(v.outcome, Outcome::DetectedRecovered);
        assert_eq!(
            (v.resets, v.detected_at, v.what.as_deref()),
            (1, Some(1), Some("reset"))
        );
        let other = resumed.replace("a=2", "a=3");
        assert_eq!(
            classify(&golden, &run(&other), 100).outcome,
            Outcome::DetectedDiverged
        );
        // A resume refused: the mission stopped.
        let at = golden.find("STEP cfg=x ep=0 t=1").unwrap_or_default();
        let refused = format!(
            "{}LAYOUT cfg=x\nRESUME cfg=x ep=0 t=1 resumes=3 error=reset_loop\n",
            &golden[..at]
        );
        assert_eq!(
            classify(&golden, &run(&refused), 100).outcome,
            Outcome::Crash
        );
    }

    #[test]
    fn a_changed_return_with_equal_steps_is_a_divergence() {
        let out = GOLDEN.replace("ret=0", "ret=1");
        assert_eq!(
            classify(GOLDEN, &run(&out), 100).outcome,
            Outcome::SilentDivergence
        );
    }
}
