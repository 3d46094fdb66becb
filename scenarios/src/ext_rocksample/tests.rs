//! Unit tests of the scenario (they see its private items).

use super::*;
use shm_core::model::gaussian::LowRankGaussian;
use shm_core::rng::rng_from_seed;

fn map<const D: usize>(id: MapId) -> ExtRockSample<D> {
    ExtRockSample::<D>::map(id, SensorParams::DEFAULT).unwrap()
}

#[test]
fn maps_are_valid_and_distinct() {
    for id in MapId::ALL {
        let p = map::<10>(id);
        let (n, k, _) = id.spec();
        assert_eq!(p.size(), n);
        assert_eq!(p.num_rocks(), k);
        assert_eq!(p.num_actions(), 5 + k);
        assert_eq!(p.start(), Cell::new(0, n / 2));
        assert!(!p.layout().cells().contains(&p.start()));
        for (i, c) in p.layout().cells().iter().enumerate() {
            assert!(c.x < n && c.y < n);
            assert!(!p.layout().cells()[..i].contains(c));
        }
        // The layout does not depend on the dimension.
        assert_eq!(p.layout(), map::<50>(id).layout());
    }
}

#[test]
fn separation_is_dimension_free_and_decays() {
    let p5 = map::<5>(MapId::M7x7);
    let p50 = map::<50>(MapId::M7x7);
    for dist in [0.0, 1.0, 2.0, 4.0, 8.0] {
        let a = p5.delta_sq_at(dist);
        let b = p50.delta_sq_at(dist);
        assert!((a - b).abs() < 1e-3 * a.max(1.0), "{dist}: {a} vs {b}");
    }
    assert!((p50.delta_sq_at(0.0) - 64.0).abs() < 1e-2);
    let mut last = f32::INFINITY;
    for k in 0..20 {
        let d = p50.delta_sq_at(k as f32);
        assert!(d < last);
        last = d;
    }
    // Δ(8) is about 1.25: far sensing is ambiguous.
    let d8 = libm::sqrtf(p50.delta_sq_at(8.0));
    assert!(d8 > 1.0 && d8 < 1.5, "{d8}");
}

#[test]
fn rewards_follow_the_rules() {
    let p = map::<5>(MapId::M5x5);
    let mut rng = rng_from_seed(0);
    let rock0 = p.layout().cell(0).unwrap();
    let mut s = p.initial_state(0b1);
    s.rover = rock0;
    let r = p.step(&s, SAMPLE, &mut rng);
    assert_eq!(r.reward, ROCK_REWARD);
    assert!(!r.state.is_good(0) && r.state.is_sampled(0));
    assert_eq!(p.step(&r.state, SAMPLE, &mut rng).reward, -ROCK_REWARD);
    // A move costs, the exit pays and ends the episode.
    let s0 = p.initial_state(0);
    let west = p.step(&s0, 3, &mut rng);
    assert_eq!(west.reward, -MOVE_COST);
    assert_eq!(west.state.rover, s0.rover);
    let mut e = s0;
    e.rover = Cell::new(4, 2);
    let out = p.step(&e, 2, &mut rng);
    assert!(out.state.exited && out.reward == EXIT_REWARD);
    assert!(p.is_terminal(&out.state));
    assert_eq!(p.step(&out.state, 0, &mut rng).reward, 0.0);
    // Sensing is free and changes nothing.
    let sense = p.step(&s0, SENSE_BASE, &mut rng);
    assert_eq!(sense.reward, 0.0);
    assert_eq!(sense.state, s0);
    // Sample off a rock: a no-op.
    let mut off = s0;
    off.rover = Cell::new(0, 0);
    if p.layout().rock_at(off.rover).is_none() {
        assert_eq!(p.step(&off, SAMPLE, &mut rng).reward, 0.0);
    }
}

/// The block form equals the diagonal-plus-rank-5 Gaussian of the module docs.
fn check_against_low_rank<const D: usize>() {
    let p = map::<D>(MapId::M7x7);
    let c = ExtRockSample::<D>::CHANNELS;
    let mut rng = rng_from_seed(3);
    for dist in [0.0f32, 1.5, 6.0] {
        let g = p.geometry_at(dist);
        let mut diag = [0.0f32; D];
        let mut factor = [[0.0f32; MODALITIES]; D];
        for (m, md) in p.modality.iter().enumerate() {
            let var = md.sigma0_sq * md.growth(dist);
            for j in 0..c {
                diag[m * c + j] = var * (1.0 - md.sqrt_rho * md.sqrt_rho);
                factor[m * c + j][m] = libm::sqrtf(var) * md.sqrt_rho;
            }
        }
        let mean = p.class_mean(true);
        let lr =
            LowRankGaussian::<D, MODALITIES>::from_arrays(&mean, &diag, &factor, D, MODALITIES)
                .unwrap();
        for _ in 0..5 {
            let mut o = [0.0f32; D];
            lr.sample(&mut rng, &mut o);
            let a = p.log_density(&o, 1.0, &g);
            let b = lr.log_density(&o);
            assert!(
                (a - b).abs() < 2e-3 * b.abs().max(1.0),
                "D={D} dist={dist}: {a} vs {b}"
            );
            // λ is the log-likelihood ratio.
            let lam = p.llr(&o, &g);
            let diff = p.log_density(&o, 1.0, &g) - p.log_density(&o, -1.0, &g);
            assert!((lam - diff).abs() < 2e-3 * diff.abs().max(1.0));
        }
    }
}

#[test]
fn block_density_matches_low_rank_gaussian() {
    check_against_low_rank::<5>();
    check_against_low_rank::<10>();
    check_against_low_rank::<50>();
}

#[test]
fn sampled_observations_have_the_documented_llr_law() {
    let p = map::<30>(MapId::M7x7);
    let rock = p.layout().cell(2).unwrap();
    let mut s = p.initial_state(0b100);
    s.rover = Cell::new(rock.x.saturating_sub(2), rock.y);
    let dist = s.rover.distance(&rock);
    let g = p.geometry(s.rover, 2).unwrap();
    let a = SENSE_BASE + 2;
    let mut rng = rng_from_seed(9);
    let n = 20_000;
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    let mut labels = [0usize; 3];
    for _ in 0..n {
        let o = p.sample_observation(&s, a, &mut rng);
        let lam = f64::from(p.llr(&o, &g));
        sum += lam;
        sum2 += lam * lam;
        labels[p.label_of(&o, &g)] += 1;
    }
    let mean = sum / n as f64;
    let var = sum2 / n as f64 - mean * mean;
    let d2 = f64::from(p.delta_sq_at(dist));
    assert!(
        (mean - d2 / 2.0).abs() < 0.05 * d2,
        "mean {mean} vs {}",
        d2 / 2.0
    );
    assert!((var - d2).abs() < 0.05 * d2, "var {var} vs {d2}");
    // Label frequencies match the closed form P(ỹ | s', a).
    for (y, &count) in labels.iter().enumerate() {
        let freq = count as f32 / n as f32;
        let p_y = p.inferred_prior(&s, a, y);
        assert!((freq - p_y).abs() < 0.01, "label {y}: {freq} vs {p_y}");
    }
}

#[test]
fn branch_distributions_are_proper() {
    let p = map::<50>(MapId::M15x15);
    let mut rng = rng_from_seed(4);
    for rover_x in 0..15u8 {
        for good in [false, true] {
            let mut s = p.initial_state(if good { u32::MAX } else { 0 });
            s.rover = Cell::new(rover_x, 3);
            for i in 0..p.num_rocks() {
                let a = SENSE_BASE + i as u8;
                let prior_sum: f32 = (0..3).map(|y| p.inferred_prior(&s, a, y)).sum();
                assert!((prior_sum - 1.0).abs() < 1e-5, "prior sums to {prior_sum}");
                assert!((0..3).all(|y| p.inferred_prior(&s, a, y) >= 0.0));
                assert_eq!(p.inferred_prior(&s, a, 3), 0.0);
                let mut out = [0.0; MAX_INFERRED];
                let o_exp = p.expected_observation(&s, a);
                p.inferred_posterior(&o_exp, &s, a, &mut out);
                let post: f32 = out.iter().sum();
                assert!((post - 1.0).abs() < 1e-5);
                assert!(out.iter().all(|x| *x >= 0.0 && x.is_finite()));
                assert!(out[3..].iter().all(|x| *x == 0.0));
                // Also for an arbitrary observation.
                let o = p.sample_observation(&s, a, &mut rng);
                p.inferred_posterior(&o, &s, a, &mut out);
                assert!((out.iter().sum::<f32>() - 1.0).abs() < 1e-5);
            }
        }
    }
    // Non-sensing actions have the single certain branch.
    let s = p.initial_state(0);
    let mut out = [0.5; MAX_INFERRED];
    p.inferred_posterior(&[0.0; 50], &s, 0, &mut out);
    assert_eq!(out[0], 1.0);
    assert_eq!(p.num_inferred(0), 1);
    assert_eq!(p.inferred_prior(&s, SAMPLE, 0), 1.0);
}

#[test]
fn sensing_at_the_rock_collapses_to_one_branch() {
    let eps = 1e-4;
    for id in MapId::ALL {
        let p = map::<10>(id);
        for i in 0..p.num_rocks() {
            for good in [false, true] {
                let mut s = p.initial_state(if good { u32::MAX } else { 0 });
                s.rover = p.layout().cell(i).unwrap();
                let a = SENSE_BASE + i as u8;
                let mut out = [0.0; MAX_INFERRED];
                p.inferred_posterior(&p.expected_observation(&s, a), &s, a, &mut out);
                let truth = if good { Y_GOOD } else { Y_BAD };
                assert!(out[truth] > 1.0 - eps);
                for (y, &py) in out.iter().enumerate().take(3) {
                    if y != truth {
                        assert!(py <= eps, "{id:?} rock {i}: ỹ={y} has {py}");
                    }
                }
            }
        }
    }
    // Far away every label is possible and "uncertain" dominates.
    let p = map::<10>(MapId::M15x15);
    let g = p.geometry_at(6.0);
    let probs = p.label_probabilities(g.delta_sq, true);
    assert!(
        probs[Y_UNCERTAIN] > probs[Y_GOOD] && probs[Y_BAD] > 1e-3,
        "{probs:?}"
    );
    assert_eq!(p.label_probabilities(0.0, true), [0.0, 0.0, 1.0]);
}

#[test]
fn record_hooks_and_label_llr() {
    let p = map::<10>(MapId::M7x7);
    let a = SENSE_BASE + 1;
    let mut s = p.initial_state(0b10);
    p.infer_into_state(&mut s, a, Y_GOOD);
    assert!(s.log_odds(1) > p.threshold());
    let after_good = s.log_odds(1);
    p.infer_into_state(&mut s, a, Y_UNCERTAIN);
    assert_eq!(s.log_odds(1), after_good);
    p.infer_into_state(&mut s, a, Y_BAD);
    assert!(s.log_odds(1).abs() < 1e-6);
    // The label's LLR tends to L far away and grows near the rock.
    assert!((p.label_llr(1e-6) - p.threshold()).abs() < 0.05);
    assert!(p.label_llr(p.delta_sq_at(0.0)) > 10.0);
    // observe_into_state adds λ(o).
    let mut rng = rng_from_seed(5);
    let o = p.sample_observation(&s, a, &mut rng);
    let g = p.geometry(s.rover, 1).unwrap();
    let mut t = s;
    p.observe_into_state(&mut t, a, &o);
    assert!((t.log_odds(1) - s.log_odds(1) - p.llr(&o, &g)).abs() < 1.0 / EVIDENCE_SCALE);
    // Non-sensing actions leave the record alone.
    let mut u = s;
    p.observe_into_state(&mut u, 0, &[0.0; 10]);
    p.infer_into_state(&mut u, SAMPLE, Y_GOOD);
    assert_eq!(u, s);
    // Saturation.
    let mut v = s;
    v.add_evidence(0, 1e30);
    assert_eq!(v.evidence[0], 32767);
    v.add_evidence(0, f32::NAN);
    assert_eq!(v.evidence[0], 32767);
}

#[test]
fn rollout_reads_only_the_record() {
    let p = map::<5>(MapId::M7x7);
    // Two states that differ only in hidden qualities act identically.
    let mut a = p.initial_state(0);
    let mut b = p.initial_state(u32::MAX);
    for (ra, rb) in [(1u64, 1u64), (2, 2), (3, 3)] {
        let mut g1 = rng_from_seed(ra);
        let mut g2 = rng_from_seed(rb);
        for _ in 0..50 {
            let x = p.rollout_action(&a, &mut g1);
            let y = p.rollout_action(&b, &mut g2);
            assert_eq!(x, y);
            assert!(usize::from(x) < p.num_actions());
            a = p.step(&a, x, &mut g1).state;
            b = p.step(&b, y, &mut g2).state;
            assert_eq!(a.rover, b.rover);
        }
    }
    // With a rock believed good the policy walks to it and samples.
    let mut s = p.initial_state(0);
    s.add_evidence(3, 5.0);
    let target = p.layout().cell(3).unwrap();
    let mut rng = rng_from_seed(8);
    let mut sampled = false;
    for _ in 0..200 {
        let act = p.rollout_action(&s, &mut rng);
        if act == SAMPLE && s.rover == target {
            sampled = true;
            break;
        }
        s = p.step(&s, act, &mut rng).state;
    }
    assert!(sampled);
}

#[test]
fn the_table_matches_direct_computation() {
    let p = map::<10>(MapId::M15x15);
    let rock = p.layout().cell(4).unwrap();
    for x in 0..15u8 {
        for y in 0..15u8 {
            let rover = Cell::new(x, y);
            let t = p.geometry(rover, 4).unwrap();
            let d = p.geometry_at(rover.distance(&rock));
            assert!((t.delta_sq - d.delta_sq).abs() < 1e-4 * d.delta_sq.max(1.0));
            assert!((t.p_same - d.p_same).abs() < 1e-6);
            assert!((t.p_unc - d.p_unc).abs() < 1e-6);
            assert!((t.label_llr - d.label_llr).abs() < 1e-3 * d.label_llr.abs().max(1.0));
        }
    }
    // Beyond the table (a small one), the same values are computed directly.
    let small = ExtRockSample::<10, 4>::map(MapId::M15x15, SensorParams::DEFAULT).unwrap();
    let far = Cell::new(14, 14);
    let a = small.geometry(far, 4).unwrap();
    let b = p.geometry(far, 4).unwrap();
    assert!((a.delta_sq - b.delta_sq).abs() < 1e-4 * b.delta_sq.max(1.0));
    assert!(p.geometry(far, 99).is_none());
}

/// The tabulated expected posterior is bit-identical to evaluating the posterior at the
/// expected observation, in the table and beyond it, on every map, for both qualities.
fn expected_posterior_is_exact<const D: usize, const T: usize>(p: &ExtRockSample<D, T>) {
    let n = p.size();
    let mut checked = 0;
    for x in 0..n {
        for y in 0..n {
            for rocks in [0u32, u32::MAX] {
                let mut s = p.initial_state(rocks);
                s.rover = Cell::new(x, y);
                for a in 0..p.num_actions() as Action {
                    let (mut want, mut got) = ([7.0f32; MAX_INFERRED], [9.0; MAX_INFERRED]);
                    p.inferred_posterior(&p.expected_observation(&s, a), &s, a, &mut want);
                    p.expected_inferred_posterior(&s, a, &mut got);
                    let bits = |v: &[f32; MAX_INFERRED]| v.map(f32::to_bits);
                    assert_eq!(bits(&got), bits(&want), "{s:?} a={a}");
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 0);
}

#[test]
fn tabulated_expected_posterior_is_bit_identical() {
    for id in MapId::ALL {
        expected_posterior_is_exact(&map::<10>(id));
        expected_posterior_is_exact(&map::<50>(id));
    }
    // A table smaller than the map: far sensing computes the geometry directly.
    expected_posterior_is_exact(
        &ExtRockSample::<15, 4>::map(MapId::M15x15, SensorParams::DEFAULT).unwrap(),
    );
}

#[test]
fn init_map_fills_a_placeholder_in_place() {
    for id in MapId::ALL {
        let mut p = ExtRockSample::<10, 64>::PLACEHOLDER;
        p.init_map(id, SensorParams::DEFAULT).unwrap();
        assert_eq!(
            p,
            ExtRockSample::<10, 64>::map(id, SensorParams::DEFAULT).unwrap()
        );
        // Re-initialising gives the same instance; a refused one leaves it unchanged.
        let before = p;
        let bad = SensorParams {
            tau: 0.9,
            ..SensorParams::DEFAULT
        };
        assert!(p.init_map(id, bad).is_err());
        assert_eq!(p, before);
    }
}

#[test]
fn legal_actions_follow_the_observable_state() {
    let p = map::<5>(MapId::M5x5);
    let s = p.initial_state(0);
    let m = p.legal_actions(&s);
    // At (0, 2): no West; North, South, East; no Sample off a rock; every Sense.
    assert_eq!(m & 0b1111, 0b0111);
    assert_eq!(m & (1 << SAMPLE), 0);
    assert_eq!(m >> SENSE_BASE, 0b1111);
    let mut at = s;
    at.rover = p.layout().cell(2).unwrap();
    assert!(p.legal_actions(&at) & (1 << SAMPLE) != 0);
    let mut rng = rng_from_seed(1);
    let done = p.step(&at, SAMPLE, &mut rng).state;
    let m2 = p.legal_actions(&done);
    assert_eq!(m2 & (1 << SAMPLE), 0);
    assert_eq!(m2 & (1 << (SENSE_BASE + 2)), 0);
    assert!(m2 & (1 << 2) != 0);
}

#[test]
fn states_are_vetted() {
    let p = map::<5>(MapId::M5x5);
    let mut rng = rng_from_seed(2);
    let mut s = p.sample_initial(&mut rng);
    assert!(p.is_valid_state(&s));
    s.rover = p.layout().cell(1).unwrap();
    s.rocks |= 0b10;
    let after = p.step(&s, SAMPLE, &mut rng).state;
    assert!(p.is_valid_state(&after));
    let mut bad = after;
    bad.rocks |= 0b10;
    assert!(!p.is_valid_state(&bad));
    let mut off = after;
    off.rover = Cell::new(5, 0);
    assert!(!p.is_valid_state(&off));
    let mut ghost = after;
    ghost.evidence[9] = 3;
    assert!(!p.is_valid_state(&ghost));
    let mut extra = after;
    extra.rocks |= 1 << 7;
    assert!(!p.is_valid_state(&extra));
}

#[test]
fn observations_are_validated() {
    let p = map::<5>(MapId::M5x5);
    let ok = p.class_mean(true);
    assert_eq!(p.validate_observation(&ok, SENSE_BASE), Ok(()));
    assert_eq!(p.validate_observation(&[0.0; 5], 0), Ok(()));
    assert_eq!(
        p.validate_observation(&ok, 0),
        Err(ObservationError::UnexpectedObservation)
    );
    let mut bad = ok;
    bad[2] = f32::NAN;
    assert_eq!(
        p.validate_observation(&bad, SENSE_BASE),
        Err(ObservationError::NonFinite)
    );
    bad[2] = 1e-40;
    assert_eq!(
        p.validate_observation(&bad, SENSE_BASE),
        Err(ObservationError::Subnormal)
    );
    bad[2] = 2e3;
    assert_eq!(
        p.validate_observation(&bad, SENSE_BASE),
        Err(ObservationError::OutOfRange)
    );
    assert_eq!(
        p.validate_observation(&ok, 99),
        Err(ObservationError::NoSuchAction)
    );
    // Likelihoods are finite for valid observations and −∞ for a non-null null observation.
    let s = p.initial_state(0b1);
    assert!(p
        .observation_log_likelihood(&ok, &s, SENSE_BASE)
        .is_finite());
    assert_eq!(p.observation_log_likelihood(&[0.0; 5], &s, 0), 0.0);
    assert_eq!(p.observation_log_likelihood(&ok, &s, 0), f32::NEG_INFINITY);
}

#[test]
fn sensor_and_map_errors() {
    let mut bad = SensorParams::DEFAULT;
    bad.rho[0] = 1.0;
    assert_eq!(bad.validate(), Err(SensorError::OutOfRange));
    bad = SensorParams::DEFAULT;
    bad.sigma0[1] = f32::NAN;
    assert_eq!(bad.validate(), Err(SensorError::NonFinite));
    assert!(ExtRockSample::<5>::new(5, Cell::new(0, 2), &[Cell::new(1, 1)], bad).is_err());
    assert_eq!(
        ExtRockSample::<5>::new(5, Cell::new(9, 2), &[], SensorParams::DEFAULT),
        Err(ExtError::Layout(LayoutError::OutOfGrid))
    );
    let dup = [Cell::new(1, 1), Cell::new(1, 1)];
    assert_eq!(
        ExtRockSample::<5>::new(5, Cell::new(0, 2), &dup, SensorParams::DEFAULT),
        Err(ExtError::Layout(LayoutError::Duplicate))
    );
}

#[test]
fn state_round_trips_through_postcard() {
    let p = map::<5>(MapId::M7x7);
    let mut s = p.initial_state(0b1011);
    s.add_evidence(2, -3.5);
    s.sampled = 0b100;
    let mut buf = [0u8; 128];
    let bytes = postcard::to_slice(&s, &mut buf).unwrap();
    let back: ExtRsState = postcard::from_bytes(bytes).unwrap();
    assert_eq!(back, s);
}

#[test]
#[allow(clippy::unwrap_used)]
fn max_encoded_len_is_exact() {
    let s = ExtRsState {
        rover: Cell::new(255, 255),
        rocks: u32::MAX,
        exited: true,
        sampled: u32::MAX,
        evidence: [i16::MIN; MAX_ROCKS],
    };
    let mut buf = [0u8; 128];
    let n = postcard::to_slice(&s, &mut buf).unwrap().len();
    assert_eq!(n, ExtRsState::MAX_ENCODED_LEN);
}
