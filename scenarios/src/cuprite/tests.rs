//! Unit tests of the scenario (they see its private items).

use super::*;
use shm_core::rng::rng_from_seed;

/// A synthetic model: five classes at distance 4 along the axes of a 3-d space, unit
/// variance, η = 0.5, confusion decaying from 0.98 on the diagonal to uniform.
pub(super) fn synthetic_model() -> CupriteModel {
    let pca =
        CupritePca::new(&[0.0; 3], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], 3).unwrap();
    let means: [[f32; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [4.0, 0.0, 0.0],
        [0.0, 4.0, 0.0],
        [0.0, 0.0, 4.0],
        [4.0, 4.0, 4.0],
    ];
    let gs: [LowRankGaussian<OBS_DIM, RANK>; 5] = core::array::from_fn(|k| {
        LowRankGaussian::new(&means[k], &[1.0; 3], &[0.5, 0.5, 0.5], 1).unwrap()
    });
    let classes = ClassModel::from_gaussians(&gs).unwrap();
    let mut conf = [[[0.0; 5]; 5]; NUM_LEVELS];
    for (l, t) in conf.iter_mut().enumerate() {
        let diag = 0.2 + 0.78 * libm::expf(-(l as f32) / 3.0);
        for (y, row) in t.iter_mut().enumerate() {
            for (k, p) in row.iter_mut().enumerate() {
                *p = if k == y { diag } else { (1.0 - diag) / 4.0 };
            }
        }
    }
    CupriteModel::new(pca, classes, 0.5, &conf).unwrap()
}

#[test]
fn blob_roundtrip_and_validation() {
    let m = synthetic_model();
    let mut buf = [0u8; 16384];
    let n = m.encode(&mut buf).unwrap();
    assert_eq!(CupriteModel::from_blob(&buf[..n]).unwrap(), m);
    buf[20] ^= 1;
    assert_eq!(
        CupriteModel::from_blob(&buf[..n]),
        Err(CodecError::BadChecksum)
    );
    let mut w = m.to_wire();
    w.confusion[3][1][1] += 0.5;
    assert!(matches!(
        CupriteModel::from_wire(&w),
        Err(CodecError::Invalid(_))
    ));
    let mut w = m.to_wire();
    w.noise_per_cell2 = f32::NAN;
    assert!(matches!(
        CupriteModel::from_wire(&w),
        Err(CodecError::Invalid(_))
    ));
}

#[test]
fn distributions_are_proper() {
    let p = Cuprite::new(&synthetic_model(), 7).unwrap();
    assert_eq!(p.layout().len(), NUM_ROCKS);
    assert!(!p.layout().cells().contains(&START) && !p.layout().cells().contains(&GOAL));
    let mut prev = 1.0;
    for l in 0..NUM_LEVELS {
        for y in 0..NUM_CLASSES {
            let c: f32 = p.confusion(l)[y].iter().sum();
            let b: f32 = p.branch_table(l)[y].iter().sum();
            assert!((c - 1.0).abs() < 1e-4 && (b - 1.0).abs() < 1e-4);
            assert!(p.branch_table(l)[y]
                .iter()
                .all(|x| x.is_finite() && *x >= 0.0));
        }
        let q = p.quality(l);
        assert!((0.0..=1.0).contains(&q) && q <= prev);
        prev = q;
    }
    assert_eq!(p.quality(usize::from(u8::MAX)), 0.0);
    let mut rng = rng_from_seed(1);
    let s = p.sample_initial(&mut rng);
    for a in 0..p.num_actions() as u8 {
        let mut out = [0.0; MAX_INFERRED];
        p.inferred_posterior(&[0.0; OBS_DIM], &s, a, &mut out);
        let sum: f32 = out.iter().sum();
        assert!((sum - 1.0).abs() < 1e-4);
        let prior: f32 = (0..p.num_inferred(a))
            .map(|k| p.inferred_prior(&s, a, k))
            .sum();
        assert!((prior - 1.0).abs() < 1e-4);
    }
}

#[test]
fn factor_likelihoods_agree_with_the_joint_likelihood() {
    let p = Cuprite::new(&synthetic_model(), 3).unwrap();
    let mut rng = shm_core::rng::rng_from_seed(4);
    for rock in 0..NUM_ROCKS {
        let a = SENSE_BASE + rock as u8;
        let mut s = p.initial_state(&[1; NUM_ROCKS]);
        s.rover = p.rock((rock + 3) % NUM_ROCKS);
        let o = p.sample_observation(&s, a, &mut rng);
        let mut ll = [0.0f32; NUM_CLASSES];
        assert_eq!(p.factor_log_likelihoods(&o, &s, a, &mut ll), Some(rock));
        for (k, &l) in ll.iter().enumerate() {
            let mut m = [1usize; NUM_ROCKS];
            m[rock] = k;
            let joint = p.with_factors(&s, &m.map(|x| x as u8));
            assert_eq!(joint.mineral(rock), k);
            assert_eq!(
                l.to_bits(),
                p.observation_log_likelihood(&o, &joint, a).to_bits()
            );
        }
    }
    let s = p.initial_state(&[0; NUM_ROCKS]);
    let mut ll = [0.0f32; NUM_CLASSES];
    assert_eq!(
        p.factor_log_likelihoods(&[0.0; OBS_DIM], &s, 0, &mut ll),
        None
    );
}

#[test]
fn sensing_at_the_rock_collapses_branches() {
    let p = Cuprite::new(&synthetic_model(), 3).unwrap();
    let mut s = p.initial_state(&[1; NUM_ROCKS]);
    let a = SENSE_BASE + 2;
    s.rover = p.rock(2);
    let mut out = [0.0; MAX_INFERRED];
    p.inferred_posterior(&[0.0; OBS_DIM], &s, a, &mut out);
    assert!(out[1] > 0.999, "{out:?}");
    let far = out.iter().filter(|&&x| x > 1e-3).count();
    assert_eq!(far, 1);
    // From the far corner the branches spread out.
    s.rover = if p.rock(2).x < 5 {
        Cell::new(9, 9)
    } else {
        Cell::new(0, 0)
    };
    if s.rover == GOAL || s.rover == START {
        s.rover = Cell::new(5, 5);
    }
    p.inferred_posterior(&[0.0; OBS_DIM], &s, a, &mut out);
    assert!(out.iter().filter(|&&x| x > EPSILON).count() > 1, "{out:?}");
}

#[test]
fn likelihood_is_finite_and_peaks_at_the_truth() {
    let p = Cuprite::new(&synthetic_model(), 5).unwrap();
    let mut rng = rng_from_seed(2);
    let truth = p.initial_state(&[0, 1, 2, 3, 4, 0, 1, 2, 3, 4]);
    for i in 0..NUM_ROCKS {
        let a = SENSE_BASE + i as u8;
        let mut s = truth;
        s.rover = p.rock(i);
        let o = p.sample_observation(&s, a, &mut rng);
        assert_eq!(p.validate_observation(&o, a), Ok(()));
        let ll = p.observation_log_likelihood(&o, &s, a);
        assert!(ll.is_finite());
        let e = p.expected_observation(&s, a);
        let lt = p.observation_log_likelihood(&e, &s, a);
        assert!(lt >= ll);
    }
    let nan = [f32::NAN; OBS_DIM];
    assert_eq!(
        p.validate_observation(&nan, SENSE_BASE),
        Err(ObservationError::NonFinite)
    );
    let mut o = [0.0; OBS_DIM];
    o[0] = 1.0;
    assert_eq!(
        p.validate_observation(&o, 0),
        Err(ObservationError::UnexpectedObservation)
    );
    o[0] = 1e9;
    assert_eq!(
        p.validate_observation(&o, SENSE_BASE),
        Err(ObservationError::OutOfRange)
    );
    let mut o = [0.0; OBS_DIM];
    o[5] = 1.0;
    assert_eq!(
        p.validate_observation(&o, SENSE_BASE),
        Err(ObservationError::WrongLength)
    );
    assert_eq!(
        p.validate_observation(&[0.0; OBS_DIM], 99),
        Err(ObservationError::NoSuchAction)
    );
}

#[test]
fn every_policy_reaches_the_goal_within_budget() {
    let p = Cuprite::new(&synthetic_model(), 11).unwrap();
    for seed in 0..200 {
        let mut rng = rng_from_seed(seed);
        let mut s = p.sample_initial(&mut rng);
        let mut total = 0.0;
        while !p.is_terminal(&s) {
            let a = below(&mut rng, p.num_actions()) as Action;
            let st = p.step(&s, a, &mut rng);
            total += st.reward;
            s = st.state;
        }
        assert!(s.done && s.rover == GOAL && s.t <= BUDGET, "{s:?}");
        assert!(total.is_finite());
    }
}

#[test]
fn detection_reward_pays_the_information_left() {
    let p = Cuprite::new(&synthetic_model(), 13).unwrap();
    let mut rng = rng_from_seed(0);
    let mut s = p.initial_state(&[0; NUM_ROCKS]);
    s.rover = p.rock(0);
    let a = SENSE_BASE;
    let r1 = p.step(&s, a, &mut rng);
    let first = f32::from(r1.state.resolved[0]) / f32::from(RESOLVED);
    assert!((first - p.quality(0)).abs() <= 0.5 / 255.0);
    let det = |r: f32| (r - p.rewards().step) / p.rewards().detection;
    assert!((det(r1.reward) - first).abs() < 1e-5);
    // Re-sensing pays κ of what is left, and the rewards add up to what is resolved.
    let mut total = det(r1.reward);
    let mut state = r1.state;
    for _ in 0..40 {
        state.t = 0; // stay clear of the budget shield
        let before = state.resolved[0];
        let r = p.step(&state, a, &mut rng);
        let g = det(r.reward);
        assert!(g >= -1e-6 && g <= (1.0 - f32::from(before) / 255.0) * p.quality(0) + 1e-2);
        total += g;
        state = r.state;
    }
    assert!((total - f32::from(state.resolved[0]) / 255.0).abs() < 1e-4);
    state.t = 0;
    let r = p.step(&state, a, &mut rng);
    assert!(
        (r.reward - p.rewards().step).abs() < 1e-6,
        "a resolved rock pays nothing"
    );
    // A distant reading, then a close one: together never more than the whole rock.
    let (r_far, g_far) = p.resolve(0, 6);
    let (r_close, g_close) = p.resolve(r_far, 0);
    assert!(g_far <= p.quality(6) + 0.5 / 255.0 && g_far + g_close <= 1.0 + 1e-6);
    assert!(r_close >= p.resolve(0, 0).0);
    let mut n = p.initial_state(&[1; NUM_ROCKS]);
    n.rover = p.rock(0);
    let other = p.rewards().step + p.rewards().other * p.rewards().detection * p.resolve(0, 0).1;
    assert!((p.step(&n, a, &mut rng).reward - other).abs() < 1e-5);
}

#[test]
fn forced_sensing_senses_nothing() {
    let p = Cuprite::new(&synthetic_model(), 17).unwrap();
    let mut rng = rng_from_seed(0);
    let mut s = p.initial_state(&[0; NUM_ROCKS]);
    s.t = BUDGET - START.manhattan(&GOAL) as u8;
    let st = p.step(&s, SENSE_BASE, &mut rng).state;
    assert!(st.forced);
    assert_eq!(st.rover, Cell::new(0, GRID - 2));
    assert_eq!(
        p.sample_observation(&st, SENSE_BASE, &mut rng),
        [0.0; OBS_DIM]
    );
    assert_eq!(
        p.observation_log_likelihood(&[0.0; OBS_DIM], &st, SENSE_BASE),
        0.0
    );
    assert_eq!(p.inferred_prior(&st, SENSE_BASE, 0), 1.0);
}

#[test]
fn placeholder_is_all_zero_and_the_mission_starts_at_the_corner() {
    let z = CupriteState::INIT;
    assert_eq!((z.rover, z.t, z.minerals), (Cell::new(0, 0), 0, 0));
    assert!(z.resolved.iter().all(|&r| r == 0) && !z.forced && !z.done);
    let p = Cuprite::new(&synthetic_model(), 3).unwrap();
    let s = p.initial_state(&[2; NUM_ROCKS]);
    assert_eq!(s.rover, START);
    assert_eq!(s.mineral(9), 2);
    let mut rng = rng_from_seed(4);
    assert_eq!(p.sample_initial(&mut rng).rover, START);
}

#[test]
#[allow(clippy::unwrap_used)]
fn max_encoded_len_is_exact() {
    let s = CupriteState {
        rover: Cell::new(255, 255),
        t: u8::MAX,
        minerals: u32::MAX,
        resolved: [u8::MAX; NUM_ROCKS],
        forced: true,
        done: true,
        hypothesis: u16::MAX,
    };
    let mut buf = [0u8; 128];
    let n = postcard::to_slice(&s, &mut buf).unwrap().len();
    assert_eq!(n, CupriteState::MAX_ENCODED_LEN);
}

#[test]
fn integer_distance_level_equals_the_rounded_float_distance() {
    for x0 in (0..=255u8).step_by(5) {
        for y0 in (0..=255u8).step_by(7) {
            for (x1, y1) in [(0u8, 0u8), (9, 9), (3, 7), (255, 0), (128, 200)] {
                let (a, b) = (Cell::new(x0, y0), Cell::new(x1, y1));
                let float = (libm::roundf(a.distance(&b)) as usize).min(NUM_LEVELS - 1);
                assert_eq!(distance_level(a, b), float, "{a:?} {b:?}");
            }
        }
    }
    for x in 0..GRID {
        for y in 0..GRID {
            for (u, v) in [(0u8, 0u8), (9, 9), (4, 5)] {
                let (a, b) = (Cell::new(x, y), Cell::new(u, v));
                let float = (libm::roundf(a.distance(&b)) as usize).min(NUM_LEVELS - 1);
                assert_eq!(distance_level(a, b), float);
            }
        }
    }
}
