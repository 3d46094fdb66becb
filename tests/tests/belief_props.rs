//! Property tests of the particle belief: normalisation, resampling, effective sample size and
//! deprivation recovery, on the standard RockSample model.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use shm_core::belief::{ParticleBelief, UpdateEvent};
use shm_core::problem::Problem;
use shm_core::rng::rng_from_seed;
use shm_scenarios::rocksample::{RockSample, RsState, BAD, CHECK_BASE, GOOD};

fn belief(n: usize, seed: u64) -> ParticleBelief<RsState, 256> {
    let p = RockSample::rs_7_8();
    let mut b = ParticleBelief::new();
    let mut rng = rng_from_seed(seed);
    b.fill_with(n, &mut rng, |r| p.sample_initial(r)).unwrap();
    b
}

proptest! {
    #[test]
    fn weights_stay_normalised_through_updates(
        n in 1usize..=256,
        seed in any::<u64>(),
        checks in proptest::collection::vec((0u8..8, any::<bool>()), 1..12),
    ) {
        let p = RockSample::rs_7_8();
        let mut b = belief(n, seed);
        let mut rng = rng_from_seed(seed ^ 1);
        for (rock, good) in checks {
            let o = if good { GOOD } else { BAD };
            let a = CHECK_BASE + rock;
            // Deprived exactly when no particle can explain the reading (a check does not move
            // the rover, so each particle's post-step state is itself).
            let explained = b
                .states()
                .iter()
                .any(|s| p.observation_log_likelihood(&o, s, a).is_finite());
            let ev = b.update(&p, a, &o, &mut rng).unwrap();
            let want = if explained { UpdateEvent::Normal } else { UpdateEvent::Deprived };
            prop_assert_eq!(ev, want);
            let total: f32 = b.weights().iter().sum();
            prop_assert!((total - 1.0).abs() < 1e-3, "total {}", total);
            prop_assert!(b.weights().iter().all(|w| w.is_finite() && *w >= 0.0));
            prop_assert_eq!(b.len(), n);
            let ess = b.effective_sample_size();
            prop_assert!(ess >= 1.0 - 1e-3 && ess <= n as f32 + 1e-2, "ess {}", ess);
        }
    }

    #[test]
    fn resampling_only_keeps_states_with_weight(
        weights in proptest::collection::vec(0.0f32..10.0, 2..64),
        seed in any::<u64>(),
    ) {
        prop_assume!(weights.iter().sum::<f32>() > 1e-3);
        let p = RockSample::rs_7_8();
        let states: Vec<RsState> = (0..weights.len()).map(|i| p.initial_state(i as u32)).collect();
        let mut b: ParticleBelief<RsState, 64> = ParticleBelief::new();
        b.set_weighted(&states, &weights).unwrap();
        let mut rng = rng_from_seed(seed);
        b.resample(&mut rng);
        prop_assert_eq!(b.len(), weights.len());
        for s in b.states() {
            let i = states.iter().position(|x| x == s).unwrap();
            prop_assert!(weights[i] > 0.0, "resampled a zero-weight particle");
        }
        let w0 = 1.0 / weights.len() as f32;
        prop_assert!(b.weights().iter().all(|w| (w - w0).abs() < 1e-6));
    }
}

#[test]
fn systematic_resampling_matches_weights_in_expectation() {
    let p = RockSample::rs_7_8();
    let states = [p.initial_state(0), p.initial_state(1), p.initial_state(2)];
    let mut counts = [0usize; 3];
    let mut rng = rng_from_seed(3);
    for _ in 0..2000 {
        let mut b: ParticleBelief<RsState, 3> = ParticleBelief::new();
        b.set_weighted(&states, &[0.2, 0.3, 0.5]).unwrap();
        b.resample(&mut rng);
        for s in b.states() {
            counts[states.iter().position(|x| x == s).unwrap()] += 1;
        }
    }
    let total = 6000.0;
    for (c, w) in counts.iter().zip([0.2, 0.3, 0.5]) {
        assert!((*c as f64 / total - w).abs() < 0.02, "{counts:?}");
    }
}

#[test]
fn impossible_observation_is_recovered_and_reported() {
    let p = RockSample::rs_7_8();
    // Every particle has rock 0 good; standing on rock 0 the check is exact, so BAD is impossible.
    let s = RsState {
        rover: p.layout().cell(0).unwrap(),
        ..p.initial_state(1)
    };
    let mut b: ParticleBelief<RsState, 8> = ParticleBelief::new();
    b.set_weighted(&[s; 8], &[1.0; 8]).unwrap();
    let before = b.weights().to_vec();
    let mut rng = rng_from_seed(5);
    let ev = b.update(&p, CHECK_BASE, &BAD, &mut rng).unwrap();
    assert_eq!(ev, UpdateEvent::Deprived);
    assert_eq!(b.len(), 8);
    let total: f32 = b.weights().iter().sum();
    assert!((total - 1.0).abs() < 1e-5);
    assert_eq!(before.len(), b.weights().len());
}

#[test]
fn rejected_observation_leaves_the_belief_untouched() {
    let p = RockSample::rs_7_8();
    let mut b = belief(64, 9);
    let snapshot = b.clone();
    let mut rng = rng_from_seed(1);
    assert!(b.update(&p, 0, &GOOD, &mut rng).is_err()); // a move cannot observe GOOD
    assert!(b.update(&p, 200, &GOOD, &mut rng).is_err()); // no such action
    assert!(b.update(&p, CHECK_BASE, &9, &mut rng).is_err()); // not an outcome
    assert_eq!(b.states(), snapshot.states());
    assert_eq!(b.weights(), snapshot.weights());
    assert_eq!(p.num_actions(), 13);
}
