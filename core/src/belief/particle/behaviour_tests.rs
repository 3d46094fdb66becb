//! The particle belief's arithmetic against hand-computed figures: normalisation, the
//! effective sample size, weighted sampling, expectations, far-out likelihoods, the update's
//! phases and the seal's soundness test.

extern crate std;

use super::ParticleBelief;
use crate::belief::{Belief, UpdateEvent};
use crate::integrity::{Corruption, Seal};
use crate::problem::{Action, ObservationError, Problem, Step, Validated, MAX_INFERRED};
use crate::rng::rng_from_seed;
use crate::test_problems::{Coins, Fixed};
use rand_core::RngCore;

type B = ParticleBelief<u8, 8>;

fn weighted(states: &[u8], weights: &[f32]) -> B {
    let mut b = B::new();
    b.set_weighted(states, weights).unwrap();
    b
}

#[test]
fn offered_weights_are_normalised() {
    let b = weighted(&[1, 2], &[1.0, 3.0]);
    assert_eq!(b.weights(), &[0.25, 0.75]);
    assert!(!b.is_uniform());
}

#[test]
fn the_effective_sample_size_is_one_over_the_sum_of_squares() {
    assert_eq!(
        weighted(&[1, 2, 3, 4], &[1.0; 4]).effective_sample_size(),
        4.0
    );
    let ess = weighted(&[1, 2], &[1.0, 3.0]).effective_sample_size();
    assert!((ess - 1.0 / (0.0625 + 0.5625)).abs() < 1e-6, "{ess}");
    assert_eq!(B::new().effective_sample_size(), 0.0);
}

#[test]
fn weighted_draws_follow_the_weights_and_skip_zero_weights() {
    let b = weighted(&[1, 2], &[1.0, 3.0]);
    let mut rng = rng_from_seed(3);
    let ones = (0..8000).filter(|_| b.sample(&mut rng) == Some(1)).count();
    assert!(
        (1700..2300).contains(&ones),
        "{ones} of 8000 draws of the 0.25 particle"
    );
    // A draw of exactly 0 must not pick a particle of weight 0.
    let z = weighted(&[7, 9], &[0.0, 1.0]);
    assert_eq!(z.sample(&mut Fixed(0)), Some(9));
    assert_eq!(B::new().sample(&mut rng), None);
}

#[test]
fn the_expectation_weighs_each_value() {
    let b = weighted(&[1, 2], &[1.0, 3.0]);
    assert_eq!(b.expectation(|s| f32::from(*s)), 1.75);
}

/// One sensing action whose log-likelihood of every observation is `ll(state)`; states do not
/// move.
struct Sensor(fn(u8) -> f32);

/// Log-likelihoods far below anything `expf` can represent (−200 − 10·s): only the max trick
/// keeps the weights finite.
const FAINT: Sensor = Sensor(|s| -200.0 - 10.0 * f32::from(s));

/// State 0 finds every observation NaN-likely (a scenario bug): the particle must count as
/// impossible, not poison the weights.
const NANNY: Sensor = Sensor(|s| if s == 0 { f32::NAN } else { -1.0 });

impl Problem for Sensor {
    type State = u8;
    type Obs = u8;
    fn num_actions(&self) -> usize {
        1
    }
    fn discount(&self) -> f32 {
        0.9
    }
    fn safe_action(&self, _s: &u8) -> Action {
        0
    }
    fn is_terminal(&self, _s: &u8) -> bool {
        false
    }
    fn step<R: RngCore>(&self, s: &u8, _a: Action, _rng: &mut R) -> Step<u8> {
        Step {
            state: *s,
            reward: 0.0,
        }
    }
    fn is_sensing(&self, _a: Action) -> bool {
        true
    }
    fn sample_observation<R: RngCore>(&self, _s: &u8, _a: Action, _rng: &mut R) -> u8 {
        0
    }
    fn observation_log_likelihood(&self, _o: &u8, s: &u8, _a: Action) -> f32 {
        (self.0)(*s)
    }
    fn validate_observation(&self, _o: &u8, _a: Action) -> Result<(), ObservationError> {
        Ok(())
    }
    fn num_inferred(&self, _a: Action) -> usize {
        1
    }
    fn expected_observation(&self, _s: &u8, _a: Action) -> u8 {
        0
    }
    fn inferred_posterior(&self, _o: &u8, _s: &u8, _a: Action, out: &mut [f32; MAX_INFERRED]) {
        out[0] = 1.0;
    }
    fn inferred_prior(&self, _s: &u8, _a: Action, _y: usize) -> f32 {
        1.0
    }
}

#[test]
fn reweighting_far_out_likelihoods_keeps_the_ratio_of_likelihoods() {
    for mut b in [weighted(&[0, 1], &[1.0, 1.0]), {
        let mut u = B::new();
        u.fill_with(2, &mut rng_from_seed(1), |_| 0).unwrap();
        u.states[1] = 1;
        u
    }] {
        let v = Validated::check(&FAINT, 0, &0).unwrap();
        assert_eq!(b.reweight(&FAINT, &v), UpdateEvent::Normal);
        // 1 : e⁻¹⁰.
        let r = libm::expf(-10.0);
        assert!(
            (b.weights()[0] - 1.0 / (1.0 + r)).abs() < 1e-6,
            "{:?}",
            b.weights()
        );
        assert!(
            (b.weights()[1] - r / (1.0 + r)).abs() < 1e-6,
            "{:?}",
            b.weights()
        );
    }
}

#[test]
fn update_reweights_a_started_belief_and_refuses_an_empty_one() {
    let p = Coins::new();
    let mut b = weighted(&[0, 1], &[1.0, 1.0]);
    assert_eq!(
        b.update(&p, 1, &1, &mut rng_from_seed(2)),
        Ok(UpdateEvent::Normal)
    );
    assert_eq!(b.len(), 2);
    assert!(b.is_uniform(), "an update ends with a resampling");
    let mut e = B::new();
    assert_eq!(
        e.update(&p, 1, &1, &mut rng_from_seed(2)),
        Err(crate::belief::BeliefError::Empty)
    );
    assert_eq!(
        e.update(&p, 1, &5, &mut rng_from_seed(2)),
        Err(crate::belief::BeliefError::Observation(
            ObservationError::OutOfRange
        ))
    );
}

#[test]
fn as_a_belief_it_is_empty_only_without_particles() {
    assert!(<B as Belief<Coins>>::is_empty(&B::new()));
    assert!(!<B as Belief<Coins>>::is_empty(&weighted(&[1], &[1.0])));
}

#[test]
fn the_seal_refuses_weights_that_sum_to_zero() {
    let mut b = weighted(&[1, 2], &[1.0, 1.0]);
    let mut s = Seal::new();
    assert_eq!(
        <B as Belief<Coins>>::seal(&b, &Coins::new(), &mut s),
        Ok(())
    );
    b.weights[0] = 0.0;
    b.weights[1] = 0.0;
    let mut s = Seal::new();
    assert_eq!(
        <B as Belief<Coins>>::seal(&b, &Coins::new(), &mut s),
        Err(Corruption::NonFinite)
    );
}

/// Systematic resampling by copying, the same arithmetic as the in-place pass.
fn copied(states: &[[f32; 1]], weights: &[f32], u0: f32) -> std::vec::Vec<[f32; 1]> {
    let n = states.len();
    let step = 1.0 / n as f32;
    let (mut u, mut acc, mut j) = (u0 * step, weights[0], 0usize);
    let mut out = std::vec::Vec::with_capacity(n);
    for _ in 0..n {
        while u >= acc && j + 1 < n {
            j += 1;
            acc += weights[j];
        }
        out.push(states[j]);
        u += step;
    }
    out
}

/// A restored belief's weights may sum short of one by up to the checkpoint tolerance; with
/// 2 000 particles the last pointers then pass the total, and must all take the last particle.
#[test]
fn pointers_past_a_total_short_of_one_take_the_last_particle() {
    const M: usize = 2000;
    // Particle i is the state [i].
    let states: std::vec::Vec<[f32; 1]> = (0..M).map(|i| [i as f32]).collect();
    let weights = std::vec![0.9992 / M as f32; M];
    let mut b = std::boxed::Box::new(ParticleBelief::<[f32; 1], M>::new());
    b.restore(&states, &weights, false).unwrap();
    let mut rng = Fixed(u32::MAX);
    let u0 = crate::rng::uniform01(&mut Fixed(u32::MAX));
    let want = copied(&states, &weights, u0);
    let last = [(M - 1) as f32];
    let tail = want.iter().rev().take_while(|&&s| s == last).count();
    assert!(
        tail >= 2,
        "the case must put at least two pointers past the total: {tail}"
    );
    b.resample(&mut rng);
    assert_eq!(b.states(), &want[..]);
}

#[test]
fn every_belief_error_says_what_happened() {
    use crate::belief::BeliefError;
    use std::string::ToString;
    let all = [
        BeliefError::Observation(ObservationError::NonFinite),
        BeliefError::Empty,
        BeliefError::LengthMismatch,
        BeliefError::Capacity,
        BeliefError::BadWeights,
    ];
    let texts: std::vec::Vec<std::string::String> = all.iter().map(ToString::to_string).collect();
    for (i, t) in texts.iter().enumerate() {
        assert!(t.len() > 10, "{:?}: {t:?}", all[i]);
        assert!(!texts[..i].contains(t), "two errors read {t:?}");
    }
    assert!(texts[0].contains(&ObservationError::NonFinite.to_string()));
}

#[test]
fn the_checked_update_keeps_the_max_trick_for_far_out_likelihoods() {
    let mut b = weighted(&[0, 1, 0, 1], &[1.0; 4]);
    let mut s = Seal::new();
    <B as Belief<Sensor>>::seal(&b, &FAINT, &mut s).unwrap();
    let v = Validated::check(&FAINT, 0, &0).unwrap();
    let mut plain = b.clone();
    let mut rng = rng_from_seed(3);
    let (ev, _) = b
        .update_checked(&FAINT, &v, &mut rng.clone(), s.value())
        .unwrap();
    assert_eq!(ev, UpdateEvent::Normal);
    assert_eq!(
        plain.update_validated(&FAINT, &v, &mut rng),
        UpdateEvent::Normal
    );
    assert_eq!(b.states(), plain.states());
    assert!(b.weights().iter().all(|w| w.is_finite()));
}

#[test]
fn a_nan_likelihood_makes_its_particle_impossible_in_both_updates() {
    for checked in [false, true] {
        let mut b = weighted(&[0, 1, 0, 1], &[1.0, 2.0, 3.0, 4.0]);
        let v = Validated::check(&NANNY, 0, &0).unwrap();
        let mut rng = rng_from_seed(8);
        if checked {
            let mut s = Seal::new();
            <B as Belief<Sensor>>::seal(&b, &NANNY, &mut s).unwrap();
            b.update_checked(&NANNY, &v, &mut rng, s.value()).unwrap();
        } else {
            b.update_validated(&NANNY, &v, &mut rng);
        }
        assert_eq!(b.states(), &[1, 1, 1, 1], "checked {checked}");
    }
}

#[test]
fn offered_particles_are_refused_unless_every_weight_is_sound_and_the_total_finite() {
    use crate::belief::BeliefError;
    let mut b = B::new();
    assert_eq!(b.capacity(), 8);
    assert!(b.is_empty());
    for w in [
        [-0.5f32, 1.5],
        [f32::NAN, 1.0],
        [f32::MAX, f32::MAX],
        [0.0, 0.0],
    ] {
        assert_eq!(
            b.set_weighted(&[1, 2], &w),
            Err(BeliefError::BadWeights),
            "{w:?}"
        );
    }
    assert!(b.is_empty());
    b.set_weighted(&[1, 2], &[0.0, 2.0]).unwrap();
    assert!(!b.is_empty());
    assert_eq!(b.len(), 2);
}

#[test]
fn restoring_particle_by_particle_refuses_bad_counts_and_weights() {
    let mut b = B::new();
    let from = |ws: &'static [f32]| move |i: usize| ws.get(i).map(|&w| (i as u8, w));
    assert!(!b.restore_with(0, false, from(&[1.0])));
    assert!(!b.restore_with(9, false, from(&[0.125; 9])));
    assert!(!b.restore_with(2, false, from(&[0.0, 0.0])));
    assert!(!b.restore_with(2, false, from(&[0.5, f32::NAN])));
    assert!(b.is_empty());
    assert!(b.restore_with(2, false, from(&[0.25, 0.75])));
    assert_eq!(b.weights(), &[0.25, 0.75]);
}
