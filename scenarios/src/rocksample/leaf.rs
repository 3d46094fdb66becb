//! A value estimate at the rollout's leaf instead of one long rollout (the anytime-planning
//! study's horizon suspect, `docs/frontier.md`, "Large budgets").
//!
//! With a leaf of L steps, a rollout follows the rollout policy (random moves included) for at
//! most L steps and then, if the rover is still on the grid and the search's depth budget
//! leaves room, adds the discounted value of driving straight east to the exit from where it
//! stopped: `10 · γ^(L + m − 1)` for the m moves to the exit. That is the return of a policy
//! the rover can always follow, so the estimate never promises what no policy delivers; it
//! counts no rock that the rollout did not sample. The full rollout (the default) is what every
//! committed run but the leaf study's used.

use super::{RockSample, RsState, GAMMA};
use rand_core::RngCore;

/// The leaf setting that means "no leaf": the rollout runs for the whole depth budget.
pub const ROLLOUT_LEAF_OFF: u8 = u8::MAX;

impl RockSample {
    /// Sets the leaf: the rollout policy runs for at most `steps` steps (0 to 254; 0 values
    /// the leaf at once), then the straight-east exit value stands for the rest (module docs);
    /// [`ROLLOUT_LEAF_OFF`] restores the full rollout.
    pub fn set_rollout_leaf(&mut self, steps: u8) {
        self.rollout_leaf = steps;
    }

    /// The leaf's steps, [`ROLLOUT_LEAF_OFF`] when the rollout runs in full.
    pub fn rollout_leaf(&self) -> u8 {
        self.rollout_leaf
    }

    /// The rollout with the leaf value: the policy for `min(steps, leaf)` steps, then the
    /// exit value within the depth that remains.
    pub(super) fn rollout_to_leaf<R: RngCore>(
        &self,
        s: &RsState,
        steps: usize,
        rng: &mut R,
    ) -> (f32, u32) {
        let (g, taken, disc, st) =
            self.policy_rollout(s, steps.min(usize::from(self.rollout_leaf)), rng);
        let rest = steps.saturating_sub(taken as usize);
        (g + disc * self.exit_value(&st, rest), taken)
    }

    /// 10 · γ^(m − 1) for the m moves east that take the rover off the grid, if m is within
    /// `steps`; 0 when it has exited already or the exit is out of reach.
    pub(super) fn exit_value(&self, st: &RsState, steps: usize) -> f32 {
        let moves = usize::from(self.size.saturating_sub(st.rover.x));
        if st.exited || moves == 0 || moves > steps {
            return 0.0;
        }
        10.0 * (1..moves).fold(1.0f32, |d, _| d * GAMMA)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::grid::Cell;
    use shm_core::problem::Problem;
    use shm_core::rng::rng_from_seed;

    fn rs78() -> RockSample {
        RockSample::rs_7_8()
    }

    #[test]
    fn the_exit_value_is_the_discounted_drive_east_within_the_steps_left() {
        let p = rs78();
        let mut r = rng_from_seed(3);
        let mut s = p.sample_initial(&mut r);
        s.rover = Cell::new(4, 2);
        // Three moves east: the reward of the third, discounted twice.
        let want = 10.0 * GAMMA * GAMMA;
        assert!((p.exit_value(&s, 3) - want).abs() < 1e-6);
        assert!((p.exit_value(&s, 60) - want).abs() < 1e-6);
        assert_eq!(p.exit_value(&s, 2), 0.0, "the exit beyond the depth left");
        s.rover = Cell::new(6, 2);
        assert!((p.exit_value(&s, 1) - 10.0).abs() < 1e-6);
        s.exited = true;
        assert_eq!(p.exit_value(&s, 60), 0.0);
    }

    #[test]
    fn a_leaf_of_zero_steps_is_the_exit_value_alone_and_draws_nothing() {
        let mut p = rs78();
        p.set_rollout_leaf(0);
        let mut r = rng_from_seed(5);
        let s = p.sample_initial(&mut r);
        let before = r.clone();
        let (g, taken) = p.rollout(&s, 60, &mut r);
        assert_eq!(taken, 0);
        assert_eq!(r, before, "no random draw without a rollout step");
        // The start cell is x = 0: seven moves to the exit.
        let want = 10.0 * GAMMA.powi(6);
        assert!((g - want).abs() < 1e-5, "{g} {want}");
    }

    #[test]
    fn a_leaf_beyond_the_depth_is_the_full_rollout_bit_for_bit() {
        let full = rs78();
        let mut leaf = rs78();
        leaf.set_rollout_leaf(200);
        let mut r = rng_from_seed(11);
        for k in 0..200 {
            let s = full.sample_initial(&mut r);
            let (mut a, mut b) = (rng_from_seed(k), rng_from_seed(k));
            // The depth left is below the leaf: the policy runs it out, the exit value adds
            // nothing (taken already, or out of reach with no step left), and the general
            // loop draws what the default one does.
            let got = leaf.rollout(&s, 60, &mut a);
            let want = full.rollout(&s, 60, &mut b);
            assert_eq!(got.1, want.1);
            assert_eq!(got.0.to_bits(), want.0.to_bits(), "trial {k}");
            assert_eq!(a, b);
        }
    }

    #[test]
    fn a_short_leaf_runs_the_policy_then_adds_the_exit_value_from_where_it_stopped() {
        let mut p = rs78();
        p.set_rollout_leaf(5);
        let mut r = rng_from_seed(21);
        let mut exits_valued = 0;
        for k in 0..200 {
            let s = p.sample_initial(&mut r);
            let (g, taken) = p.rollout(&s, 60, &mut rng_from_seed(k));
            let (g5, t5, d5, st) = p.policy_rollout(&s, 5, &mut rng_from_seed(k));
            assert_eq!(taken, t5);
            assert!(taken <= 5);
            assert!((d5 - GAMMA.powi(taken as i32)).abs() < 1e-6);
            let tail = d5 * p.exit_value(&st, 60 - taken as usize);
            if tail > 0.0 {
                exits_valued += 1;
            }
            assert!((g - (g5 + tail)).abs() < 1e-5, "trial {k}: {g} {g5} {tail}");
        }
        assert!(exits_valued > 100, "{exits_valued}");
    }
}
