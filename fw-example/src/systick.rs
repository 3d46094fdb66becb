//! The Cortex-M4F instruction counter's arithmetic (`fw::counter`): SysTick's 24-bit down-counter
//! and its wrap count as one clock. Apart from the hardware access so that the host tests it.

/// SysTick ticks since the start, from the wraps the exception counted, the counter value `cur`
/// (counting down from `reload`) and whether the exception is pending (it cannot run inside the
/// caller's critical section); `reread` reads the counter again.
///
/// The exception becomes pending when the counter steps from 1 to 0, one tick before it
/// reloads. Pending with the counter (read again) at 0 is still the end of the period the
/// counted wraps are in, not a new one: counting a wrap there put the clock a whole period
/// (2²⁴ ticks, 671 M instructions) ahead for one reading, which tripped the step deadline
/// of a planning step that read it (the ext1515 restart check diverged on the M4F).
pub fn elapsed(reload: u32, wraps: u32, cur: u32, pending: bool, reread: impl Fn() -> u32) -> u64 {
    let (wraps, cur) = if !pending {
        (wraps, cur)
    } else {
        // Still at 0: the end of the counted period, not yet a new one.
        match reread() {
            0 => (wraps, 0),
            again => (wraps.wrapping_add(1), again),
        }
    };
    u64::from(wraps) * (u64::from(reload) + 1) + u64::from(reload - cur.min(reload))
}

#[cfg(test)]
mod tests {
    use super::elapsed;

    const RELOAD: u32 = 0x00FF_FFFF;
    const PERIOD: u64 = RELOAD as u64 + 1;

    #[test]
    fn the_clock_counts_down_through_a_wrap_without_a_jump() {
        // The counter's last values of period 3, the pending exception at 0 (not yet taken:
        // the reading runs with interrupts off), the reload, and the exception taken.
        let readings = [
            (3, 2, false, 2),
            (3, 1, false, 1),
            (3, 0, true, 0),
            (3, 0, true, RELOAD),
            (3, RELOAD, true, RELOAD),
            (3, RELOAD - 1, true, RELOAD - 1),
            (4, RELOAD - 2, false, RELOAD - 2),
        ];
        let mut ticks = [0u64; 7];
        for (t, &(w, c, p, again)) in ticks.iter_mut().zip(&readings) {
            *t = elapsed(RELOAD, w, c, p, || again);
        }
        let start = 3 * PERIOD + u64::from(RELOAD) - 2;
        assert_eq!(
            ticks,
            [
                start,
                start + 1,
                start + 2,
                4 * PERIOD,
                4 * PERIOD,
                4 * PERIOD + 1,
                4 * PERIOD + 2
            ]
        );
    }
}
