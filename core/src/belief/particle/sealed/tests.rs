//! The checked update against the unchecked one (bit for bit), and against upsets struck
//! between its passes.

extern crate std;

use super::super::ParticleBelief;
use crate::belief::{Belief, UpdateEvent};
use crate::integrity::{Corruption, Seal};
use crate::problem::{Action, ConstInit, ObservationError, Problem, Step, Validated, MAX_INFERRED};
use crate::rng::{rng_from_seed, standard_normal, uniform01, Rng};
use rand_core::RngCore;

/// A position on a line and a count of readings taken.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pos {
    x: i32,
    seen: u32,
}

impl ConstInit for Pos {
    const INIT: Self = Self { x: 0, seen: 0 };
}

/// Move (0) steps ±1 at random; sense (1) reads N(x, 1), impossible farther than 4 away, and
/// counts the reading in the state.
struct Walk;

const MOVE: Action = 0;
const SENSE: Action = 1;

impl Problem for Walk {
    type State = Pos;
    type Obs = [f32; 1];
    fn num_actions(&self) -> usize {
        2
    }
    fn safe_action(&self, _s: &Pos) -> Action {
        MOVE
    }
    fn discount(&self) -> f32 {
        0.95
    }
    fn is_terminal(&self, _s: &Pos) -> bool {
        false
    }
    fn step<R: RngCore>(&self, s: &Pos, a: Action, rng: &mut R) -> Step<Pos> {
        let dx = if a == MOVE && rng.next_u32() & 1 == 1 {
            1
        } else if a == MOVE {
            -1
        } else {
            0
        };
        Step {
            state: Pos { x: s.x + dx, ..*s },
            reward: 0.0,
        }
    }
    fn is_sensing(&self, a: Action) -> bool {
        a == SENSE
    }
    fn sample_observation<R: RngCore>(&self, s: &Pos, _a: Action, rng: &mut R) -> [f32; 1] {
        [s.x as f32 + standard_normal(rng)]
    }
    fn observation_log_likelihood(&self, o: &[f32; 1], s: &Pos, _a: Action) -> f32 {
        let d = o[0] - s.x as f32;
        if d.abs() < 4.0 {
            -0.5 * d * d
        } else {
            f32::NEG_INFINITY
        }
    }
    fn validate_observation(&self, o: &[f32; 1], _a: Action) -> Result<(), ObservationError> {
        if o[0].is_finite() {
            Ok(())
        } else {
            Err(ObservationError::NonFinite)
        }
    }
    fn num_inferred(&self, _a: Action) -> usize {
        1
    }
    fn expected_observation(&self, s: &Pos, _a: Action) -> [f32; 1] {
        [s.x as f32]
    }
    fn inferred_posterior(
        &self,
        _o: &[f32; 1],
        _s: &Pos,
        _a: Action,
        out: &mut [f32; MAX_INFERRED],
    ) {
        out[0] = 1.0;
    }
    fn inferred_prior(&self, _s: &Pos, _a: Action, _y: usize) -> f32 {
        1.0
    }
    fn observe_into_state(&self, s: &mut Pos, _a: Action, _o: &[f32; 1]) {
        s.seen = s.seen.wrapping_add(1);
    }
    fn seal_tables(&self, _s: &mut Seal) {}
    fn seal_state(&self, st: &Pos, s: &mut Seal) {
        s.u32(st.x as u32);
        s.u32(st.seen);
    }
}

const N: usize = 64;
type B = ParticleBelief<Pos, N>;

/// A belief of 48 particles spread over −6..6, weighted at random or uniform.
fn belief(seed: u64, weighted: bool) -> B {
    let mut rng = rng_from_seed(seed);
    let mut b = B::new();
    b.fill_with(48, &mut rng, |r| Pos {
        x: (r.next_u32() % 13) as i32 - 6,
        seen: r.next_u32() % 3,
    })
    .unwrap();
    if weighted {
        let states: std::vec::Vec<Pos> = b.states().to_vec();
        let weights: std::vec::Vec<f32> = states.iter().map(|_| uniform01(&mut rng)).collect();
        b.set_weighted(&states, &weights).unwrap();
    }
    b
}

fn seal_of(b: &B) -> u64 {
    let mut s = Seal::new();
    <B as Belief<Walk>>::seal(b, &Walk, &mut s).unwrap();
    s.value()
}

fn same(a: &B, b: &B) -> bool {
    a.states() == b.states()
        && a.weights()
            .iter()
            .map(|w| w.to_bits())
            .eq(b.weights().iter().map(|w| w.to_bits()))
        && a.is_uniform() == b.is_uniform()
}

/// Flips `bit` of particle `i`'s position.
fn flip_state(b: &mut B, i: usize, bit: u32) {
    b.states[i].x ^= 1 << bit;
}

#[test]
fn the_checked_update_is_the_update_bit_for_bit_and_returns_the_results_seal() {
    let cases: [(Action, f32); 4] = [(MOVE, 0.0), (SENSE, 1.5), (SENSE, -3.2), (SENSE, 40.0)];
    let mut deprived = 0;
    for seed in 0..100 {
        for weighted in [false, true] {
            for (a, o) in cases {
                let start = belief(seed, weighted);
                let obs = [o];
                let v = Validated::check(&Walk, a, &obs).unwrap();
                let (mut plain, mut checked) = (start.clone(), start.clone());
                let (mut r1, mut r2): (Rng, Rng) = (rng_from_seed(seed), rng_from_seed(seed));
                let ev = plain.update_validated(&Walk, &v, &mut r1);
                let (got, seal) = checked
                    .update_checked(&Walk, &v, &mut r2, seal_of(&start))
                    .unwrap();
                assert_eq!(got, ev, "seed {seed} a {a} o {o}");
                assert!(same(&plain, &checked), "seed {seed} a {a} o {o}");
                assert_eq!(seal, seal_of(&plain), "seed {seed} a {a} o {o}");
                assert_eq!(r1.next_u64(), r2.next_u64());
                deprived += usize::from(ev == UpdateEvent::Deprived);
            }
        }
    }
    assert!(
        deprived >= 200,
        "the impossible reading must deprive: {deprived}"
    );
}

#[test]
fn a_belief_other_than_the_sealed_one_is_refused() {
    for a in [MOVE, SENSE] {
        let mut b = belief(3, true);
        let sealed = seal_of(&b);
        flip_state(&mut b, 17, 4);
        let v = Validated::check(&Walk, a, &[0.5]).unwrap();
        assert_eq!(
            b.update_checked(&Walk, &v, &mut rng_from_seed(1), sealed),
            Err(Corruption::Belief)
        );
    }
}

#[test]
fn an_upset_of_a_predicted_particle_or_weight_before_the_reweighting_is_refused() {
    let v = Validated::check(&Walk, SENSE, &[0.5]).unwrap();
    for bit in 0..32 {
        for weighted in [false, true] {
            let mut b = belief(5, weighted);
            let sealed = seal_of(&b);
            let mid = b
                .predict_checked(&Walk, SENSE, 48, &mut rng_from_seed(2), sealed)
                .unwrap();
            let mut w = b.clone();
            flip_state(&mut b, (bit as usize * 7) % 48, bit);
            assert_eq!(
                b.reweight_checked(&Walk, &v, 48, mid),
                Err(Corruption::Belief),
                "state bit {bit}"
            );
            w.weights[11] = f32::from_bits(w.weights[11].to_bits() ^ (1 << bit));
            assert_eq!(
                w.reweight_checked(&Walk, &v, 48, mid),
                Err(Corruption::Belief),
                "weight bit {bit}"
            );
        }
    }
}

#[test]
fn an_upset_of_a_particle_before_the_resampling_reads_it_is_refused() {
    let v = Validated::check(&Walk, SENSE, &[0.5]).unwrap();
    for bit in 0..32 {
        let mut b = belief(7, true);
        let sealed = seal_of(&b);
        let mut rng = rng_from_seed(4);
        let mid = b
            .predict_checked(&Walk, SENSE, 48, &mut rng, sealed)
            .unwrap();
        let (_, written) = b.reweight_checked(&Walk, &v, 48, mid).unwrap();
        // Every particle is checked, those the resampling drops as well as those it copies.
        flip_state(&mut b, (bit as usize * 5) % 48, bit);
        assert_eq!(
            b.resample_checked(&Walk, 48, &mut rng, written),
            Err(Corruption::Belief),
            "bit {bit}"
        );
    }
}

#[test]
fn an_upset_of_the_resampled_belief_before_it_is_sealed_is_refused() {
    let v = Validated::check(&Walk, SENSE, &[0.5]).unwrap();
    for bit in 0..32 {
        let mut b = belief(9, false);
        let sealed = seal_of(&b);
        let mut rng = rng_from_seed(6);
        let mid = b
            .predict_checked(&Walk, SENSE, 48, &mut rng, sealed)
            .unwrap();
        let (_, written) = b.reweight_checked(&Walk, &v, 48, mid).unwrap();
        let expected = b.resample_checked(&Walk, 48, &mut rng, written).unwrap();
        assert_eq!(b.seal_resampled(&Walk, 48, expected), Ok(seal_of(&b)));
        flip_state(&mut b, (bit as usize * 3) % 48, bit);
        assert_eq!(
            b.seal_resampled(&Walk, 48, expected),
            Err(Corruption::Belief),
            "bit {bit}"
        );
    }
}

/// The seal the way `Belief::seal` folds it, without its soundness test (which refuses the
/// unsound beliefs below before folding them into a value to compare).
fn fold_unchecked(b: &B) -> u64 {
    let mut s = Seal::new();
    s.u32(b.len() as u32);
    s.u32(u32::from(b.weighted));
    for (st, &w) in b.states().iter().zip(b.weights()) {
        s.f32(w);
        Walk.seal_state(st, &mut s);
    }
    s.value()
}

/// A negative weight is unsound even when the weights still sum to one: the checked update
/// refuses it before predicting, under a seal that matches it.
#[test]
fn a_negative_weight_is_refused_even_under_a_matching_seal() {
    let mut b = belief(4, true);
    let w0 = b.weights[0];
    b.weights[0] = -0.5;
    b.weights[1] += w0 + 0.5;
    let total: f32 = b.weights().iter().sum();
    assert!(total > 0.0 && total.is_finite());
    let v = Validated::check(&Walk, MOVE, &[0.0]).unwrap();
    assert_eq!(
        b.update_checked(&Walk, &v, &mut rng_from_seed(1), fold_unchecked(&b)),
        Err(Corruption::NonFinite)
    );
}

/// Weights that are all zero are no distribution: refused before predicting.
#[test]
fn weights_summing_to_zero_are_refused_even_under_a_matching_seal() {
    let mut b = belief(4, true);
    for w in b.weights.iter_mut() {
        *w = 0.0;
    }
    let v = Validated::check(&Walk, MOVE, &[0.0]).unwrap();
    assert_eq!(
        b.update_checked(&Walk, &v, &mut rng_from_seed(1), fold_unchecked(&b)),
        Err(Corruption::NonFinite)
    );
}
