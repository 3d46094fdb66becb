//! The Cortex-M4F instruction counter's arithmetic (`mps2_an386::Counter`): SysTick's 24-bit down-counter
//! and its wrap count as one clock. Apart from the hardware access so that the host tests it.

/// One look at the counter: whether the SysTick exception was pending before the counter was
/// read, the counter's value, and whether it was pending after.
pub type Sample = (bool, u32, bool);

/// Looks taken before a reading gives up waiting for an unambiguous one (the counter leaves a
/// zero within one tick, 40 instructions; a look takes about 20).
pub const MAX_LOOKS: usize = 8;

/// SysTick ticks since the start, from the wraps the exception counted and looks at the
/// counter (`look`, called with interrupts off: the exception cannot run in between).
///
/// Two readings are ambiguous, and a look that gives one is taken again:
/// * a zero. QEMU's counter reads 0 both in the last tick of a period (before the wrap is
///   counted) and in the first tick of the next one, after its reload and even after the
///   exception has counted the wrap ("wrapped but not yet decremented"). Taking the second for
///   the first put the clock a whole period (2²⁴ ticks, 671 M instructions) ahead for one
///   reading, which tripped a planning step's deadline (Cuprite, episode 12, on the M4F);
///   taking a pending zero for a new period did the same earlier (ext1515's restart check).
/// * a pending flag that changed during the look: the wrap happened while the counter was
///   read, and the value may be either period's.
///
/// An unambiguous look is a nonzero value with the flag the same before and after: the wrap
/// that the pending flag says is uncounted is the one before the value (a value of the new
/// period exists only after the reload that raises the flag).
pub fn elapsed(reload: u32, wraps: u32, mut look: impl FnMut() -> Sample) -> u64 {
    let period = u64::from(reload) + 1;
    let mut last = (false, 0, false);
    for _ in 0..MAX_LOOKS {
        last = look();
        let (before, cur, after) = last;
        if cur != 0 && before == after {
            let w = u64::from(wraps) + u64::from(after);
            return w * period + u64::from(reload - cur.min(reload));
        }
    }
    // The counter stayed at zero (it is stopped): the end of the counted period.
    let (_, cur, _) = last;
    u64::from(wraps) * period + u64::from(reload - cur.min(reload))
}

#[cfg(test)]
mod tests {
    use super::{elapsed, Sample};

    const RELOAD: u32 = 0x00FF_FFFF;
    const PERIOD: u64 = RELOAD as u64 + 1;

    /// The reading of one sequence of looks.
    fn read(wraps: u32, looks: &[Sample]) -> u64 {
        let mut it = looks.iter().copied();
        elapsed(RELOAD, wraps, || it.next().unwrap_or((false, 0, false)))
    }

    #[test]
    fn the_clock_counts_through_a_wrap_without_a_jump() {
        // The counter's last values of period 3, its zero (pending or not, before the wrap is
        // counted), the reload, the exception taken, and the zero QEMU shows in the first tick
        // of the new period after the exception counted the wrap.
        let start = 3 * PERIOD + u64::from(RELOAD) - 2;
        assert_eq!(read(3, &[(false, 2, false)]), start);
        assert_eq!(read(3, &[(false, 1, false)]), start + 1);
        assert_eq!(
            read(3, &[(true, 0, true), (true, RELOAD, true)]),
            4 * PERIOD
        );
        assert_eq!(
            read(3, &[(false, 0, true), (true, RELOAD, true)]),
            4 * PERIOD
        );
        assert_eq!(read(3, &[(true, RELOAD - 1, true)]), 4 * PERIOD + 1);
        assert_eq!(
            read(4, &[(false, 0, false), (false, RELOAD - 1, false)]),
            4 * PERIOD + 1
        );
        assert_eq!(read(4, &[(false, RELOAD - 2, false)]), 4 * PERIOD + 2);
    }

    #[test]
    fn a_look_across_the_wrap_is_taken_again() {
        // The flag rose between the two reads of the flag: the value 1 may be the old period's.
        assert_eq!(
            read(3, &[(false, 1, true), (true, RELOAD - 1, true)]),
            4 * PERIOD + 1
        );
    }

    #[test]
    fn a_zero_after_the_counted_wrap_is_never_a_period_ahead() {
        // The failure this guards against: wraps already 4, the counter at 0 in the first tick
        // of period 4, no exception pending. The reading must be period 4's start, not its end.
        let r = read(4, &[(false, 0, false), (false, RELOAD, false)]);
        assert_eq!(r, 4 * PERIOD);
        assert!(r < 5 * PERIOD - 1);
    }

    #[test]
    fn a_stopped_counter_reads_the_end_of_the_counted_period() {
        assert_eq!(read(2, &[]), 2 * PERIOD + u64::from(RELOAD));
    }
}
