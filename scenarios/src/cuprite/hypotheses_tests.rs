//! Unit tests of the hypothesis level (they see the scenario's private items).
#![allow(clippy::unwrap_used)]

use super::*;
use shm_core::belief::{Belief, HierarchicalBelief, HierarchicalProblem};
use shm_core::rng::rng_from_seed;

fn identity() -> LevelTable {
    let mut t = [[0.0f32; NUM_CLASSES]; NUM_CLASSES];
    for (y, row) in t.iter_mut().enumerate() {
        row[y] = 1.0;
    }
    t
}

fn cuprite() -> Cuprite {
    Cuprite::new(&super::tests::synthetic_model(), 3).unwrap()
}

#[test]
fn the_map_keeps_every_rocks_marginal_the_flat_prior() {
    let m = HYPOTHESIS_MAP.marginal();
    for (k, (&a, &b)) in m.iter().zip(PRIOR.iter()).enumerate() {
        assert!((a - b).abs() < 1e-6, "class {k}: {a} against {b}");
    }
}

#[test]
fn a_perfect_reading_pays_the_entropy_drop_by_hand_and_moves_the_hypothesis() {
    let p = cuprite();
    let half = quantise_hypothesis(0.5);
    let h = |x: f32| binary_entropy(x);
    // Chlorite: P(h = altered | chlorite) = 0.15 / (0.15 + 0.05) = 0.75.
    let (g, b) = p.hypothesis_gain(half, CHLORITE, &identity(), 1.0);
    assert!((g - (h(0.5) - h(0.75))).abs() < 1e-4, "{g}");
    assert!((hypothesis_probability(b) - 0.75).abs() < 1e-4);
    // Almandine: 0.025 / (0.025 + 0.175) = 0.125.
    let (g, b) = p.hypothesis_gain(half, 2, &identity(), 1.0);
    assert!((g - (h(0.5) - h(0.125))).abs() < 1e-4, "{g}");
    assert!((hypothesis_probability(b) - 0.125).abs() < 1e-4);
    // Half resolved: half the drop and half the log-odds step.
    let (g2, b2) = p.hypothesis_gain(half, 2, &identity(), 0.5);
    assert!((g2 - 0.5 * (h(0.5) - h(0.125))).abs() < 1e-4);
    let expect = 1.0 / (1.0 + 7.0f32.sqrt());
    assert!((hypothesis_probability(b2) - expect).abs() < 1e-4);
    // A settled question pays nothing, nor does a fully resolved rock.
    assert_eq!(
        p.hypothesis_gain(HYPOTHESIS_ONE, 2, &identity(), 1.0),
        (0.0, HYPOTHESIS_ONE)
    );
    assert_eq!(p.hypothesis_gain(half, 2, &identity(), 0.0), (0.0, half));
}

#[test]
fn a_useless_sensor_teaches_nothing_about_h() {
    let p = cuprite();
    let useless = [[1.0 / NUM_CLASSES as f32; NUM_CLASSES]; NUM_CLASSES];
    let half = quantise_hypothesis(0.5);
    let (g, b) = p.hypothesis_gain(half, CHLORITE, &useless, 1.0);
    assert!(g.abs() < 1e-6, "{g}");
    assert_eq!(b, half);
}

#[test]
fn the_objective_selects_what_sensing_pays() {
    let minerals = cuprite();
    let hyp = cuprite().with_rewards(CupriteRewards {
        objective: Objective::Hypotheses,
        ..CupriteRewards::DEFAULT
    });
    let mut s = minerals.initial_state(&[CHLORITE; NUM_ROCKS]);
    s.rover = minerals.rock(0);
    s.hypothesis = quantise_hypothesis(0.5);
    let mut rng = rng_from_seed(1);
    let a = SENSE_BASE;
    let m = minerals.step(&s, a, &mut rng);
    let h = hyp.step(&s, a, &mut rng);
    assert_eq!(
        m.state.hypothesis, s.hypothesis,
        "the minerals objective leaves it"
    );
    assert!(hypothesis_probability(h.state.hypothesis) > 0.7);
    assert_eq!(m.state.resolved, h.state.resolved);
    let table = hyp.confusion(0);
    let (g, _) = hyp.hypothesis_gain(s.hypothesis, CHLORITE, table, 1.0);
    assert!(
        (h.reward - (CupriteRewards::DEFAULT.step + CupriteRewards::DEFAULT.hypothesis * g)).abs()
            < 1e-4
    );
    assert!(
        (m.reward - h.reward).abs() > 1e-3,
        "the two pay differently"
    );
}

#[test]
fn worlds_from_the_map_follow_it_and_the_belief_carries_its_posterior_into_draws() {
    let p = cuprite();
    let mut rng = rng_from_seed(5);
    let mut altered = 0u32;
    let mut chlorite_group = [0u32; 2];
    let n = 4000;
    for _ in 0..n {
        let (h, s) = p.sample_from_hypotheses(&mut rng);
        altered += u32::from(h == ALTERED);
        let c = (0..NUM_ROCKS)
            .filter(|&i| matches!(s.mineral(i), 0 | 1 | 3))
            .count();
        chlorite_group[h] += c as u32;
    }
    assert!((1850..2150).contains(&altered), "{altered}");
    // 9 of 10 rocks are alteration products under h = 0, 3 of 10 under h = 1.
    let per_world = |c: u32, w: u32| f64::from(c) / f64::from(w);
    assert!((per_world(chlorite_group[0], altered) - 9.0).abs() < 0.15);
    assert!((per_world(chlorite_group[1], n - altered) - 3.0).abs() < 0.15);
    let mut b = HierarchicalBelief::<CupriteState, NUM_HYPOTHESES, NUM_ROCKS, NUM_CLASSES>::new();
    b.start(&p, p.initial_state(&[0; NUM_ROCKS]));
    let drawn = b.draw(&p, &mut rng).unwrap();
    assert_eq!(drawn.hypothesis, quantise_hypothesis(0.5));
    assert_eq!(
        HierarchicalProblem::<NUM_HYPOTHESES, NUM_ROCKS, NUM_CLASSES>::hypotheses(&p),
        &HYPOTHESIS_MAP
    );
}
