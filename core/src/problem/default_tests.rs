//! The default methods of [`Problem`] and [`all_actions`], against hand-computed answers.

#![allow(clippy::float_cmp)]

use super::*;
use crate::rng::rng_from_seed;
use core::cell::Cell;

/// One action that pays 2 per step, γ = ½, terminal from state 3 on; the rollout policy
/// proposes `pref` (out of range when it is 1 or more) and the inferred posterior is `post`.
struct Steady {
    pref: Action,
    post: Cell<[f32; 3]>,
}

impl Problem for Steady {
    type State = u8;
    type Obs = u8;
    fn num_actions(&self) -> usize {
        1
    }
    fn discount(&self) -> f32 {
        0.5
    }
    fn safe_action(&self, _s: &u8) -> Action {
        0
    }
    fn is_terminal(&self, s: &u8) -> bool {
        *s >= 3
    }
    fn step<R: RngCore>(&self, s: &u8, a: Action, _rng: &mut R) -> Step<u8> {
        Step {
            state: s + 1,
            reward: if a == 0 { 2.0 } else { f32::NAN },
        }
    }
    fn is_sensing(&self, _a: Action) -> bool {
        true
    }
    fn sample_observation<R: RngCore>(&self, _s: &u8, _a: Action, _rng: &mut R) -> u8 {
        0
    }
    fn observation_log_likelihood(&self, _o: &u8, _s: &u8, _a: Action) -> f32 {
        0.0
    }
    fn validate_observation(&self, _o: &u8, _a: Action) -> Result<(), ObservationError> {
        Ok(())
    }
    fn num_inferred(&self, _a: Action) -> usize {
        3
    }
    fn expected_observation(&self, _s: &u8, _a: Action) -> u8 {
        0
    }
    fn inferred_posterior(&self, _o: &u8, _s: &u8, _a: Action, out: &mut [f32; MAX_INFERRED]) {
        out[..3].copy_from_slice(&self.post.get());
    }
    fn inferred_prior(&self, _s: &u8, _a: Action, _y: usize) -> f32 {
        1.0 / 3.0
    }
    fn rollout_action<R: RngCore>(&self, _s: &u8, _rng: &mut R) -> Action {
        self.pref
    }
}

fn steady(pref: Action) -> Steady {
    Steady {
        pref,
        post: Cell::new([0.1, 0.6, 0.3]),
    }
}

#[test]
fn all_actions_sets_the_first_n_bits() {
    assert_eq!(all_actions(0), 0);
    assert_eq!(all_actions(1), 1);
    assert_eq!(all_actions(3), 0b111);
    assert_eq!(all_actions(31), u32::MAX >> 1);
    assert_eq!(all_actions(MAX_ACTIONS), u32::MAX);
    assert_eq!(all_actions(MAX_ACTIONS + 5), u32::MAX);
}

#[test]
fn the_default_rollout_is_the_discounted_sum_up_to_the_end_or_the_step_limit() {
    for pref in [0, 1, 200] {
        let p = steady(pref);
        let mut rng = rng_from_seed(1);
        // 2 + ½·2 + ¼·2, then the terminal state.
        assert_eq!(
            p.rollout(&0, 10, &mut rng),
            (3.5, 3),
            "policy action {pref}"
        );
        assert_eq!(p.rollout(&0, 2, &mut rng), (3.0, 2));
        assert_eq!(p.rollout(&2, 10, &mut rng), (2.0, 1));
        assert_eq!(p.rollout(&3, 10, &mut rng), (0.0, 0));
        assert_eq!(p.rollout(&0, 0, &mut rng), (0.0, 0));
    }
}

#[test]
fn the_default_observed_branch_is_the_most_probable_and_the_first_on_a_tie() {
    let p = steady(0);
    assert_eq!(p.observed_branch(&0, &0, 0), 1);
    p.post.set([0.2, 0.2, 0.6]);
    assert_eq!(p.observed_branch(&0, &0, 0), 2);
    p.post.set([0.4, 0.4, 0.2]);
    assert_eq!(p.observed_branch(&0, &0, 0), 0);
    p.post.set([0.1, 0.45, 0.45]);
    assert_eq!(p.observed_branch(&0, &0, 0), 1);
}

#[test]
fn the_default_observation_distance_is_zero_for_equal_observations_only() {
    let p = steady(0);
    assert_eq!(p.observation_distance(0, &4, &4), 0.0);
    assert_eq!(p.observation_distance(0, &4, &5), f32::INFINITY);
}

#[test]
fn the_default_legal_actions_are_all_actions() {
    let p = crate::test_problems::Coins::new();
    assert_eq!(p.legal_actions(&0), 0b111);
    assert_eq!(steady(0).legal_actions(&0), 0b1);
    assert_eq!(p.action_prior(&0), ActionPrior::NONE);
}
