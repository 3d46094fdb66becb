#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::needless_range_loop
)]

use super::*;
use crate::belief::{FactoredBelief, FactoredProblem};
use crate::problem::Validated;
use crate::test_problems::Coins;
use proptest::prelude::*;

/// P(h | readings) and P(yᵢ = k | readings) by enumerating the joint
/// P(h) Πᵢ P(yᵢ | h) Πₜ ℓₜ(y_{iₜ}) over every (h, y) in f64: the reference the belief must equal.
fn enumerate<const H: usize, const F: usize, const K: usize>(
    map: &HypothesisMap<H, K>,
    readings: &[(usize, [f32; K])],
) -> Option<([f64; H], [[f64; K]; F])> {
    let mut post = [0.0f64; H];
    let mut marg = [[0.0f64; K]; F];
    let mut total = 0.0f64;
    let joint_states = K.pow(F as u32);
    for h in 0..H {
        for code in 0..joint_states {
            let mut y = [0usize; F];
            let mut c = code;
            for v in y.iter_mut() {
                *v = c % K;
                c /= K;
            }
            let mut p = f64::from(map.prior()[h]);
            for &v in &y {
                p *= f64::from(map.conditional()[h][v]);
            }
            for (i, ll) in readings {
                p *= f64::from(ll[y[*i]]).exp();
            }
            post[h] += p;
            for (i, &v) in y.iter().enumerate() {
                marg[i][v] += p;
            }
            total += p;
        }
    }
    if total <= 0.0 {
        return None;
    }
    for x in post.iter_mut() {
        *x /= total;
    }
    for row in marg.iter_mut() {
        for x in row.iter_mut() {
            *x /= total;
        }
    }
    Some((post, marg))
}

/// A belief started from `map` with no scenario (the observable part is a plain `u8`).
fn started<const H: usize, const F: usize, const K: usize>(
    map: &HypothesisMap<H, K>,
) -> HierarchicalBelief<u8, H, F, K> {
    let mut b = HierarchicalBelief::<u8, H, F, K>::new();
    let rows = [*map.conditional(); F];
    let mut marginals = [[[0.0f32; K]; F]; H];
    for (h, m) in marginals.iter_mut().enumerate() {
        for (i, r) in m.iter_mut().enumerate() {
            *r = rows[i][h];
        }
    }
    b.restore(0, *map.prior(), marginals).unwrap();
    b
}

fn assert_matches_enumeration<const H: usize, const F: usize, const K: usize>(
    map: &HypothesisMap<H, K>,
    readings: &[(usize, [f32; K])],
) {
    let mut b = started::<H, F, K>(map);
    let mut applied: heapless::Vec<(usize, [f32; K]), 16> = heapless::Vec::new();
    for r in readings {
        // A deprived reading is ignored by the belief; the reference skips it too.
        let mut with = applied.clone();
        with.push(*r).unwrap();
        if enumerate::<H, F, K>(map, &with).is_none() {
            assert_eq!(b.condition(r.0, &r.1), UpdateEvent::Deprived);
            continue;
        }
        assert_eq!(b.condition(r.0, &r.1), UpdateEvent::Normal);
        applied = with;
        let (post, marg) = enumerate::<H, F, K>(map, &applied).unwrap();
        for h in 0..H {
            let got = f64::from(b.posterior()[h]);
            assert!(
                (got - post[h]).abs() <= 1e-6,
                "P(h = {h}): {got} against {} after {applied:?}",
                post[h]
            );
        }
        for i in 0..F {
            for k in 0..K {
                let got = f64::from(b.probability(i, k));
                assert!(
                    (got - marg[i][k]).abs() <= 1e-6,
                    "P(y{i} = {k}): {got} against {} after {applied:?}",
                    marg[i][k]
                );
            }
        }
    }
}

#[test]
fn a_reading_at_one_factor_moves_the_others_through_h_as_enumeration_says() {
    // Altered (h = 0) makes class 0 likely, unaltered (h = 1) class 2.
    let map = HypothesisMap::new([0.5, 0.5], [[0.6, 0.3, 0.1], [0.1, 0.3, 0.6]]).unwrap();
    let mut b = started::<2, 3, 3>(&map);
    let before = b.probability(2, 0);
    // A confident reading of class 0 at factor 0.
    let ll = [libm::logf(0.9), libm::logf(0.05), libm::logf(0.05)];
    assert_eq!(b.condition(0, &ll), UpdateEvent::Normal);
    assert!(b.posterior()[0] > 0.8, "{:?}", b.posterior());
    assert!(
        b.probability(2, 0) > before + 0.1,
        "factor 2 moved through h: {before} → {}",
        b.probability(2, 0)
    );
    assert_matches_enumeration::<2, 3, 3>(
        &map,
        &[
            (0, ll),
            (1, [libm::logf(0.2), libm::logf(0.2), libm::logf(0.6)]),
            (0, ll),
            (2, [f32::NEG_INFINITY, libm::logf(0.5), libm::logf(0.5)]),
        ],
    );
}

#[test]
fn one_hypothesis_is_the_factored_belief() {
    let p = Coins::new();
    let map = HypothesisMap::new([1.0], [[0.4, 0.6]]).unwrap();
    let mut h = started::<1, 2, 2>(&map);
    let mut f = FactoredBelief::<u8, 2, 2>::new();
    f.restore(0, [[0.4, 0.6], [0.4, 0.6]]).unwrap();
    let mut rng = crate::rng::rng_from_seed(3);
    for (a, o) in [(1u8, 0u8), (2, 1), (1, 1), (1, 0), (2, 1)] {
        let v = Validated::check(&p, a, &o).unwrap();
        let mut ll = [0.0f32; 2];
        let i = <Coins as FactoredProblem<2, 2>>::factor_log_likelihoods(&p, &o, &0, a, &mut ll)
            .unwrap();
        h.condition(i, &ll);
        f.update_with(&p, &v, &mut rng);
    }
    assert_eq!(h.posterior(), &[1.0]);
    assert_eq!(&h.conditional_marginals()[0], f.marginals());
}

#[test]
fn hostile_maps_are_refused_naming_the_row() {
    type M = HypothesisMap<2, 3>;
    let good = [[0.5, 0.25, 0.25], [0.2, 0.3, 0.5]];
    assert!(M::new([0.5, 0.5], good).is_ok());
    assert_eq!(
        M::new([0.5, f32::NAN], good),
        Err(HypothesisError::Prior(RowFault::NonFinite { column: 1 }))
    );
    assert_eq!(
        M::new([1.5, -0.5], good),
        Err(HypothesisError::Prior(RowFault::Negative { column: 1 }))
    );
    assert_eq!(
        M::new([0.5, 0.6], good),
        Err(HypothesisError::Prior(RowFault::Sum))
    );
    assert_eq!(
        M::new([0.5, 0.5], [[0.5, 0.25, 0.25], [0.2, 0.3, f32::INFINITY]]),
        Err(HypothesisError::Conditional {
            row: 1,
            fault: RowFault::NonFinite { column: 2 }
        })
    );
    assert_eq!(
        M::new([0.5, 0.5], [[0.5, 0.25, 0.2], [0.2, 0.3, 0.5]]),
        Err(HypothesisError::Conditional {
            row: 0,
            fault: RowFault::Sum
        })
    );
    assert_eq!(
        M::new([0.5, 0.5], [[0.5, 0.25, 0.25], [-0.1, 0.6, 0.5]]),
        Err(HypothesisError::Conditional {
            row: 1,
            fault: RowFault::Negative { column: 0 }
        })
    );
    // Sums off by ∞ are refused too.
    assert_eq!(
        M::new([f32::MAX, f32::MAX], good),
        Err(HypothesisError::Prior(RowFault::Sum))
    );
}

#[test]
fn a_refused_restore_and_an_impossible_reading_leave_the_belief_unchanged() {
    let map = HypothesisMap::new([0.5, 0.5], [[0.9, 0.1], [0.1, 0.9]]).unwrap();
    let mut b = started::<2, 2, 2>(&map);
    b.condition(0, &[libm::logf(0.8), libm::logf(0.2)]);
    let (post, marg) = (*b.posterior(), *b.conditional_marginals());
    assert_eq!(b.restore(1, [0.5, 0.6], marg), Err(BeliefError::BadWeights));
    let mut bad = marg;
    bad[1][0][0] = f32::NAN;
    assert_eq!(b.restore(1, post, bad), Err(BeliefError::BadWeights));
    assert_eq!(
        b.condition(1, &[f32::NEG_INFINITY; 2]),
        UpdateEvent::Deprived
    );
    assert_eq!(b.condition(7, &[0.0; 2]), UpdateEvent::Deprived);
    assert_eq!((*b.posterior(), *b.conditional_marginals()), (post, marg));
    assert_eq!(*b.observable(), 0);
}

#[test]
fn a_hypothesis_that_finds_the_reading_impossible_loses_its_weight() {
    // h = 1 says factor values are never 0; a certain reading of 0 rules it out.
    let map = HypothesisMap::new([0.5, 0.5], [[0.5, 0.5], [0.0, 1.0]]).unwrap();
    let mut b = started::<2, 2, 2>(&map);
    assert_eq!(
        b.condition(0, &[0.0, f32::NEG_INFINITY]),
        UpdateEvent::Normal
    );
    assert_eq!(b.posterior(), &[1.0, 0.0]);
    assert_eq!(
        b.conditional_marginals()[1][0],
        [0.0, 1.0],
        "kept as it was"
    );
    assert_eq!(b.map_hypothesis(), (0, 1.0));
}

#[test]
fn through_the_belief_trait_draws_follow_the_mixture_and_updates_step_the_observable() {
    let p = Coins::new();
    let mut b = HierarchicalBelief::<u8, 2, 2, 2>::new();
    assert!(<HierarchicalBelief<u8, 2, 2, 2> as Belief<Coins>>::is_empty(&b));
    let mut rng = crate::rng::rng_from_seed(9);
    assert_eq!(b.draw(&p, &mut rng), None);
    b.start(&p, 0);
    // Under the mixture the coins are correlated: P(both 1) = 0.3·0.81 + 0.7·0.04 = 0.271,
    // while independent marginals (0.41 each) would give 0.168.
    let n = 20_000;
    let mut both = 0u32;
    for _ in 0..n {
        let s = b.draw(&p, &mut rng).unwrap();
        both += u32::from(Coins::coin(s, 0) & Coins::coin(s, 1));
    }
    let f = f64::from(both) / f64::from(n);
    assert!((f - 0.271).abs() < 0.015, "P(both heads) {f}");
    let v = Validated::check(&p, 1, &1).unwrap();
    assert_eq!(b.update_with(&p, &v, &mut rng), UpdateEvent::Normal);
    assert_eq!(Coins::steps(*b.observable()), 1);
    // Enumeration: P(h = 0 | coin 0 read as 1) ∝ 0.3 (0.9·0.8 + 0.1·0.2) against
    // 0.7 (0.2·0.8 + 0.8·0.2).
    let a = 0.3 * (0.9 * 0.8 + 0.1 * 0.2);
    let c = 0.7 * (0.2 * 0.8 + 0.8 * 0.2);
    assert!((f64::from(b.posterior()[0]) - a / (a + c)).abs() < 1e-6);
}

#[test]
fn the_seal_covers_the_posterior_and_refuses_a_damaged_one() {
    let p = Coins::new();
    let mut b = HierarchicalBelief::<u8, 2, 2, 2>::new();
    let seal = |b: &HierarchicalBelief<u8, 2, 2, 2>| {
        let mut s = Seal::new();
        <HierarchicalBelief<u8, 2, 2, 2> as Belief<Coins>>::seal(b, &p, &mut s).map(|()| s.value())
    };
    assert_eq!(seal(&b), Err(Corruption::NonFinite));
    b.start(&p, 0);
    let before = seal(&b).unwrap();
    let mut moved = b.clone();
    moved.posterior = [0.31, 0.69];
    assert_ne!(seal(&moved).unwrap(), before);
    moved.posterior[0] = f32::NAN;
    assert_eq!(seal(&moved), Err(Corruption::NonFinite));
}

fn distribution<const K: usize>(raw: [f32; K]) -> [f32; K] {
    let t: f32 = raw.iter().sum();
    raw.map(|x| x / t)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// On every random map of three hypotheses over three factors of three values, and every
    /// sequence of up to eight readings (some with impossible values), the belief equals
    /// enumeration of the joint to 1e-6.
    #[test]
    fn the_posterior_equals_enumeration_of_the_joint(
        prior in proptest::array::uniform3(0.01f32..1.0),
        cond in proptest::array::uniform3(proptest::array::uniform3(0.0f32..1.0)),
        readings in proptest::collection::vec(
            (0usize..3, proptest::array::uniform3(prop_oneof![
                9 => -6.0f32..0.0,
                1 => Just(f32::NEG_INFINITY),
            ])),
            0..8,
        ),
    ) {
        let cond = cond.map(|r| distribution(r.map(|x| x + 0.001)));
        let Ok(map) = HypothesisMap::new(distribution(prior), cond) else {
            return Err(TestCaseError::reject("rounding left a row off by more than the tolerance"));
        };
        assert_matches_enumeration::<3, 3, 3>(&map, &readings);
    }

    /// The same with two hypotheses over four binary factors.
    #[test]
    fn the_posterior_equals_enumeration_for_binary_factors(
        p0 in 0.0f32..1.0,
        c in proptest::array::uniform2(0.0f32..1.0),
        readings in proptest::collection::vec((0usize..4, proptest::array::uniform2(-8.0f32..0.0)), 0..10),
    ) {
        let map = HypothesisMap::new([p0, 1.0 - p0], [[c[0], 1.0 - c[0]], [c[1], 1.0 - c[1]]]).unwrap();
        assert_matches_enumeration::<2, 4, 2>(&map, &readings);
    }
}

#[test]
fn a_posterior_by_value_holds_at_most_the_declared_hypotheses() {
    assert!(HypothesisPosterior::NONE.is_empty());
    assert_eq!(HypothesisPosterior::NONE.as_slice(), &[] as &[f32]);
    let two = HypothesisPosterior::new(&[0.25, 0.75]);
    assert!(!two.is_empty());
    assert_eq!(two.as_slice(), &[0.25, 0.75]);
    let many = HypothesisPosterior::new(&[0.1; 12]);
    assert_eq!(many.as_slice().len(), MAX_HYPOTHESES);
}

#[test]
fn the_errors_say_which_row_and_column() {
    let mut s: heapless::String<96> = heapless::String::new();
    use core::fmt::Write;
    write!(
        s,
        "{}",
        HypothesisError::Conditional {
            row: 3,
            fault: RowFault::Negative { column: 2 }
        }
    )
    .unwrap();
    assert_eq!(s.as_str(), "P(y | h = 3): entry 2 is negative");
    s.clear();
    write!(
        s,
        "{}",
        HypothesisError::Prior(RowFault::NonFinite { column: 1 })
    )
    .unwrap();
    assert_eq!(s.as_str(), "hypothesis prior P(h): entry 1 is not finite");
    s.clear();
    write!(s, "{}", HypothesisError::Prior(RowFault::Sum)).unwrap();
    assert_eq!(
        s.as_str(),
        "hypothesis prior P(h): does not sum to 1 within 0.001"
    );
}

#[test]
fn the_marginal_is_the_prior_mixture_and_the_seal_sees_every_entry() {
    let map = HypothesisMap::new([0.25, 0.75], [[0.2, 0.8], [0.6, 0.4]]).unwrap();
    let m = map.marginal();
    assert!((m[0] - (0.25 * 0.2 + 0.75 * 0.6)).abs() < 1e-7, "{m:?}");
    assert!((m[1] - (0.25 * 0.8 + 0.75 * 0.4)).abs() < 1e-7, "{m:?}");
    let seal = |m: &HypothesisMap<2, 2>| {
        let mut s = Seal::new();
        m.seal(&mut s);
        s.value()
    };
    let other_prior = HypothesisMap::new([0.5, 0.5], *map.conditional()).unwrap();
    let other_row = HypothesisMap::new(*map.prior(), [[0.2, 0.8], [0.5, 0.5]]).unwrap();
    assert_ne!(seal(&map), Seal::new().value());
    assert_ne!(seal(&map), seal(&other_prior));
    assert_ne!(seal(&map), seal(&other_row));
}

#[test]
fn the_map_hypothesis_is_the_first_of_the_largest() {
    let map = HypothesisMap::new([0.5, 0.5], [[0.5, 0.5], [0.5, 0.5]]).unwrap();
    let mut b = started::<2, 1, 2>(&map);
    assert_eq!(b.map_hypothesis(), (0, 0.5), "a tie is the first");
    b.restore(0, [0.3, 0.7], [[[0.5, 0.5]], [[0.5, 0.5]]])
        .unwrap();
    assert_eq!(b.map_hypothesis(), (1, 0.7));
    b.restore(0, [0.7, 0.3], [[[0.5, 0.5]], [[0.5, 0.5]]])
        .unwrap();
    assert_eq!(b.map_hypothesis(), (0, 0.7));
}

#[test]
fn tiny_likelihoods_and_zero_mass_values_keep_the_update_exact() {
    // Evidence far below f32's range for exp(): the shift by the largest keeps it finite.
    let map = HypothesisMap::new([0.5, 0.5], [[0.9, 0.1], [0.2, 0.8]]).unwrap();
    assert_matches_enumeration::<2, 1, 2>(&map, &[(0, [-90.0, -91.0]), (0, [-120.0, -119.0])]);
    // A value without mass whose likelihood is far above the others' must not enter the
    // shift (its exp would underflow the rest) nor the sum (0 · ∞).
    let one = HypothesisMap::new([1.0], [[1.0, 0.0]]).unwrap();
    let mut b = started::<1, 1, 2>(&one);
    assert_eq!(b.condition(0, &[-200.0, 0.0]), UpdateEvent::Normal);
    assert_eq!(b.conditional_marginals()[0][0], [1.0, 0.0]);
    assert_eq!(b.posterior(), &[1.0]);
}

#[test]
fn a_started_belief_is_not_empty_and_shows_its_observable_part() {
    let p = Coins::new();
    let mut b = HierarchicalBelief::<u8, 2, 2, 2>::new();
    assert_eq!(
        <HierarchicalBelief<u8, 2, 2, 2> as Belief<Coins>>::representative(&b),
        None
    );
    b.start(&p, 0b1000);
    assert!(!<HierarchicalBelief<u8, 2, 2, 2> as Belief<Coins>>::is_empty(&b));
    assert_eq!(
        <HierarchicalBelief<u8, 2, 2, 2> as Belief<Coins>>::representative(&b),
        Some(&0b1000)
    );
}
