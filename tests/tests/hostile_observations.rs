//! Bad observations (docs/hostile-inputs.md, table "Observations"): every row is a test here.
//! A refused observation must leave the belief byte-identical (its full `Debug` output and the
//! bits of every weight) and must not draw from the generator; a valid observation impossible
//! under every particle is recovered by the deprivation rule and reported as
//! `UpdateEvent::Deprived`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::belief::{BeliefError, ParticleBelief, UpdateEvent};
use shm_core::model::{LowRankGaussian, ModelError, Pca};
use shm_core::problem::{ObservationError, Problem};
use shm_core::rng::{rng_from_seed, Rng};
use shm_scenarios::cuprite::{
    Cuprite, CupriteModel, CupriteState, Spectrum, BUDGET, GOAL, OBS_DIM, OBS_RANGE, SENSE_BASE,
    START,
};
use shm_scenarios::rocksample::{RockSample, RsState, BAD, CHECK_BASE, GOOD, NONE};

fn snapshot<S: shm_core::problem::ConstInit + core::fmt::Debug, const N: usize>(
    b: &ParticleBelief<S, N>,
) -> (String, Vec<u32>) {
    (
        format!("{b:?}"),
        b.weights().iter().map(|w| w.to_bits()).collect(),
    )
}

/// Asserts that `update` refuses `o` with `want` and changes nothing.
fn refused<P: Problem, const N: usize>(
    p: &P,
    b: &mut ParticleBelief<P::State, N>,
    a: u8,
    o: &P::Obs,
    want: BeliefError,
) where
    P::State: core::fmt::Debug,
{
    let before = snapshot(b);
    let mut rng = rng_from_seed(99);
    let rng_before = rng.clone();
    assert_eq!(b.update(p, a, o, &mut rng), Err(want));
    assert_eq!(snapshot(b), before, "belief changed by a refused update");
    assert_eq!(rng, rng_before, "a refused update drew random numbers");
}

fn proper<S: shm_core::problem::ConstInit, const N: usize>(b: &ParticleBelief<S, N>) {
    let total: f32 = b.weights().iter().sum();
    assert!((total - 1.0).abs() < 1e-4, "total {total}");
    assert!(b.weights().iter().all(|w| w.is_finite() && *w >= 0.0));
}

// ---------------------------------------------------------------------------------------------
// Classic RockSample, u8 observations

fn rs_belief(p: &RockSample) -> ParticleBelief<RsState, 32> {
    let mut b = ParticleBelief::new();
    let mut rng = rng_from_seed(1);
    b.fill_with(32, &mut rng, |r| p.sample_initial(r)).unwrap();
    b
}

#[test]
fn rs_check_outcome_out_of_range() {
    let p = RockSample::rs_7_8();
    let mut b = rs_belief(&p);
    for o in [3u8, 7, 0x80, 0xFF] {
        refused(
            &p,
            &mut b,
            CHECK_BASE,
            &o,
            BeliefError::Observation(ObservationError::OutOfRange),
        );
    }
    // NONE for a check is also out of range: a check always answers.
    refused(
        &p,
        &mut b,
        CHECK_BASE + 2,
        &NONE,
        BeliefError::Observation(ObservationError::OutOfRange),
    );
}

#[test]
fn rs_observation_for_a_move() {
    let p = RockSample::rs_7_8();
    let mut b = rs_belief(&p);
    for a in 0..=4u8 {
        refused(
            &p,
            &mut b,
            a,
            &GOOD,
            BeliefError::Observation(ObservationError::UnexpectedObservation),
        );
    }
}

#[test]
fn rs_check_of_a_rock_that_does_not_exist() {
    let p = RockSample::rs_7_8();
    let mut b = rs_belief(&p);
    // RS(7,8): actions 0..13; 13 would be "check rock 8", which does not exist.
    for a in [13u8, 14, 31, 32, 200, 255] {
        refused(
            &p,
            &mut b,
            a,
            &GOOD,
            BeliefError::Observation(ObservationError::NoSuchAction),
        );
        refused(
            &p,
            &mut b,
            a,
            &NONE,
            BeliefError::Observation(ObservationError::NoSuchAction),
        );
    }
}

#[test]
fn rs_update_of_an_empty_belief() {
    let p = RockSample::rs_7_8();
    let mut b: ParticleBelief<RsState, 8> = ParticleBelief::new();
    refused(&p, &mut b, CHECK_BASE, &GOOD, BeliefError::Empty);
}

#[test]
fn rs_valid_but_impossible_check_is_deprivation() {
    // Rover on rock 0 at (2, 0): the check is exact (η = 1). Every particle says rock 0 is
    // good, the sensor says bad: impossible under every particle.
    let p = RockSample::rs_7_8();
    let mut s = p.initial_state(0b1);
    s.rover = p.layout().cell(0).unwrap();
    let states = [s; 8];
    let mut b: ParticleBelief<RsState, 8> = ParticleBelief::new();
    b.set_weighted(&states, &[1.0; 8]).unwrap();
    let mut rng = rng_from_seed(3);
    assert_eq!(
        b.update(&p, CHECK_BASE, &BAD, &mut rng),
        Ok(UpdateEvent::Deprived)
    );
    proper(&b);
    assert_eq!(b.len(), 8);
    // Nothing is lost: the particles are the predicted ones (a check does not move the rover).
    assert!(b
        .states()
        .iter()
        .all(|x| x.rover == s.rover && x.rocks == s.rocks));
    // The consistent outcome is a normal update.
    let mut b2: ParticleBelief<RsState, 8> = ParticleBelief::new();
    b2.set_weighted(&states, &[1.0; 8]).unwrap();
    assert_eq!(
        b2.update(&p, CHECK_BASE, &GOOD, &mut rng),
        Ok(UpdateEvent::Normal)
    );
}

#[test]
fn rs_valid_observations_have_finite_likelihoods_off_the_rock() {
    let p = RockSample::rs_7_8();
    let b = rs_belief(&p);
    for a in CHECK_BASE..CHECK_BASE + 8 {
        for o in [GOOD, BAD] {
            assert_eq!(p.validate_observation(&o, a), Ok(()));
            for s in b.states() {
                let ll = p.observation_log_likelihood(&o, s, a);
                assert!(ll.is_finite() && ll <= 0.0);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Cuprite, [f32; 8] spectra with the shipped model

fn cuprite() -> Cuprite {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    let model = CupriteModel::from_blob(&std::fs::read(path).unwrap()).unwrap();
    Cuprite::new(&model, 7).unwrap()
}

fn cu_belief(p: &Cuprite) -> ParticleBelief<CupriteState, 64> {
    let mut b = ParticleBelief::new();
    let mut rng = rng_from_seed(2);
    b.fill_with(64, &mut rng, |r| p.sample_initial(r)).unwrap();
    b
}

/// A plausible spectrum of rock 0 from the start (every component normal, in range).
fn spectrum(p: &Cuprite, rng: &mut Rng) -> Spectrum {
    let s = p.step(&p.sample_initial(rng), SENSE_BASE, rng).state;
    p.sample_observation(&s, SENSE_BASE, rng)
}

fn with(mut o: Spectrum, k: usize, x: f32) -> Spectrum {
    o[k] = x;
    o
}

#[test]
fn cu_non_finite_components() {
    let p = cuprite();
    let mut b = cu_belief(&p);
    let o = spectrum(&p, &mut rng_from_seed(4));
    for x in [f32::NAN, -f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for k in [0, p.dim() - 1] {
            refused(
                &p,
                &mut b,
                SENSE_BASE,
                &with(o, k, x),
                BeliefError::Observation(ObservationError::NonFinite),
            );
        }
    }
    // Several faults: the first faulty component decides (NaN at 0 before a huge value at 1).
    let two = with(with(o, 0, f32::NAN), 1, 1e30);
    refused(
        &p,
        &mut b,
        SENSE_BASE,
        &two,
        BeliefError::Observation(ObservationError::NonFinite),
    );
}

#[test]
fn cu_subnormal_components() {
    let p = cuprite();
    let mut b = cu_belief(&p);
    let o = spectrum(&p, &mut rng_from_seed(5));
    for x in [1e-40f32, -1e-40, f32::from_bits(1), f32::MIN_POSITIVE / 2.0] {
        assert!(x.is_subnormal());
        refused(
            &p,
            &mut b,
            SENSE_BASE + 3,
            &with(o, 1, x),
            BeliefError::Observation(ObservationError::Subnormal),
        );
    }
}

#[test]
fn cu_huge_magnitudes() {
    let p = cuprite();
    let mut b = cu_belief(&p);
    let o = spectrum(&p, &mut rng_from_seed(6));
    let just_above = f32::from_bits(OBS_RANGE.to_bits() + 1);
    for x in [just_above, -just_above, 1e30, -1e30, f32::MAX, f32::MIN] {
        refused(
            &p,
            &mut b,
            SENSE_BASE,
            &with(o, 0, x),
            BeliefError::Observation(ObservationError::OutOfRange),
        );
    }
}

#[test]
fn cu_extreme_but_in_range_is_accepted_with_finite_likelihoods() {
    let p = cuprite();
    let mut b = cu_belief(&p);
    let mut o = [0.0f32; OBS_DIM];
    for (k, x) in o.iter_mut().enumerate().take(p.dim()) {
        *x = if k % 2 == 0 { OBS_RANGE } else { -OBS_RANGE };
    }
    assert_eq!(p.validate_observation(&o, SENSE_BASE), Ok(()));
    let mut rng = rng_from_seed(7);
    for s in b.states() {
        let s2 = p.step(s, SENSE_BASE, &mut rng).state;
        let ll = p.observation_log_likelihood(&o, &s2, SENSE_BASE);
        assert!(ll.is_finite(), "ll {ll}");
    }
    assert_eq!(
        b.update(&p, SENSE_BASE, &o, &mut rng),
        Ok(UpdateEvent::Normal)
    );
    proper(&b);
    // Smallest normal values are accepted too.
    let tiny = with(spectrum(&p, &mut rng), 0, f32::MIN_POSITIVE);
    assert_eq!(
        b.update(&p, SENSE_BASE, &tiny, &mut rng),
        Ok(UpdateEvent::Normal)
    );
}

#[test]
fn cu_wrong_length() {
    let p = cuprite();
    let mut b = cu_belief(&p);
    if p.dim() < OBS_DIM {
        // A component beyond the model's dimension: the spectrum is longer than the model.
        let o = with(spectrum(&p, &mut rng_from_seed(8)), p.dim(), 0.5);
        refused(
            &p,
            &mut b,
            SENSE_BASE,
            &o,
            BeliefError::Observation(ObservationError::WrongLength),
        );
    }
    // The slice-taking entry points refuse a wrong length with a typed error.
    let m = p.level_model(0, 0);
    assert_eq!(
        m.log_density_checked(&vec![0.0; m.dim() - 1]),
        Err(ModelError::LengthMismatch)
    );
    assert_eq!(
        m.log_density_checked(&vec![0.0; m.dim() + 1]),
        Err(ModelError::LengthMismatch)
    );
    assert_eq!(m.log_density_checked(&[]), Err(ModelError::LengthMismatch));
    let mut x = vec![0.0; m.dim()];
    assert!(m.log_density_checked(&x).unwrap().is_finite());
    x[0] = f32::NAN;
    assert_eq!(m.log_density_checked(&x), Err(ModelError::NonFinite));
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    let model = CupriteModel::from_blob(&std::fs::read(path).unwrap()).unwrap();
    let pca = model.pca();
    assert_eq!(
        pca.project_checked(&vec![0.1; 223]),
        Err(ModelError::LengthMismatch)
    );
    assert_eq!(
        pca.project_checked(&vec![0.1; 225]),
        Err(ModelError::LengthMismatch)
    );
    assert!(pca.project_checked(&vec![0.1; 224]).is_ok());
    let mut raw = vec![0.1; 224];
    raw[100] = f32::INFINITY;
    assert_eq!(pca.project_checked(&raw), Err(ModelError::NonFinite));
    // Finite raw values whose projection overflows.
    assert_eq!(
        pca.project_checked(&vec![f32::MAX; 224]),
        Err(ModelError::NonFinite)
    );
    let small: Pca<4, 2> = Pca::new(&[0.0; 3], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0], 2).unwrap();
    assert_eq!(
        small.project_checked(&[1.0; 4]),
        Err(ModelError::LengthMismatch)
    );
    let g: LowRankGaussian<4, 1> = LowRankGaussian::diagonal(&[0.0; 2], &[1.0; 2]).unwrap();
    assert_eq!(
        g.log_density_checked(&[0.0; 4]),
        Err(ModelError::LengthMismatch)
    );
}

#[test]
fn cu_sensing_a_rock_that_does_not_exist() {
    let p = cuprite();
    let mut b = cu_belief(&p);
    let o = spectrum(&p, &mut rng_from_seed(9));
    // 10 rocks: actions 4..14 sense; 14 would be rock 10.
    for a in [14u8, 15, 31, 32, 128, 255] {
        refused(
            &p,
            &mut b,
            a,
            &o,
            BeliefError::Observation(ObservationError::NoSuchAction),
        );
        refused(
            &p,
            &mut b,
            a,
            &[0.0; OBS_DIM],
            BeliefError::Observation(ObservationError::NoSuchAction),
        );
    }
}

#[test]
fn cu_spectrum_for_a_move() {
    let p = cuprite();
    let mut b = cu_belief(&p);
    let o = spectrum(&p, &mut rng_from_seed(10));
    for a in 0..4u8 {
        refused(
            &p,
            &mut b,
            a,
            &o,
            BeliefError::Observation(ObservationError::UnexpectedObservation),
        );
    }
    // −0.0 is the null observation.
    let mut rng = rng_from_seed(11);
    assert_eq!(
        b.update(&p, 1, &[-0.0; OBS_DIM], &mut rng),
        Ok(UpdateEvent::Normal)
    );
}

#[test]
fn cu_update_of_an_empty_belief() {
    let p = cuprite();
    let mut b: ParticleBelief<CupriteState, 4> = ParticleBelief::new();
    let o = spectrum(&p, &mut rng_from_seed(12));
    refused(&p, &mut b, SENSE_BASE, &o, BeliefError::Empty);
}

#[test]
fn cu_spectrum_for_a_shielded_sensing_is_deprivation() {
    // No step left to spare: the budget shield replaces the sensing action by a homeward move,
    // which senses nothing, so a non-null spectrum is impossible under every particle.
    let p = cuprite();
    let mut rng = rng_from_seed(13);
    let mut b: ParticleBelief<CupriteState, 16> = ParticleBelief::new();
    let t = BUDGET - START.manhattan(&GOAL) as u8;
    b.fill_with(16, &mut rng, |r| {
        let mut s = p.sample_initial(r);
        s.t = t;
        s
    })
    .unwrap();
    let o = spectrum(&p, &mut rng);
    assert_eq!(p.validate_observation(&o, SENSE_BASE), Ok(()));
    assert_eq!(
        b.update(&p, SENSE_BASE, &o, &mut rng),
        Ok(UpdateEvent::Deprived)
    );
    proper(&b);
    assert_eq!(b.len(), 16);
    // The prediction still happened: every particle moved home-ward and was marked forced.
    assert!(b.states().iter().all(|s| s.forced && s.t == t + 1));
}
