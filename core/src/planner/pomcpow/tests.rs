//! POMCPOW's branching on raw observations: observation widening, the choice among existing
//! observation nodes in proportion to their counts, and the running-mean backup.

#![allow(clippy::unwrap_used, clippy::float_cmp)]

use super::*;
use crate::rng::rng_from_seed;
use crate::test_problems::Coins;

type T = PomcpowTree<u8, u8, 16, 8, 64>;

fn sensing_edge() -> (T, EdgeId) {
    let mut t = T::new();
    t.clear(u32::MAX);
    let root = t.add_node(0, 0).unwrap();
    let e = t.add_edge(root, 1).unwrap();
    (t, e)
}

#[test]
fn observation_nodes_are_drawn_in_proportion_to_their_counts_once_widening_stops() {
    // Two observation nodes at most (k_o = 2, α_o = 0); coin 0 reads 0 or 1.
    let cfg = SearchConfig {
        k_o: 2.0,
        alpha_o: 0.0,
        ..SearchConfig::DEFAULT
    };
    let (mut t, e) = sensing_edge();
    let mut rng = rng_from_seed(8);
    while t.edge(e).num_children < 2 {
        ContinuousBranching
            .branch(&mut t, &Coins::new(), &cfg, e, &mut 0b01, 1, &mut rng)
            .unwrap();
        t.edge_mut(e).unwrap().visits += 1;
    }
    // Counts 1 (reading 0) and 3 (reading 1), restored after every draw.
    let ids: heapless::Vec<(NodeId, u8), 2> = t
        .children_of(e)
        .map(|(id, _)| (id, *t.payload(id).unwrap()))
        .collect();
    let set = |t: &mut T| {
        for &(id, o) in &ids {
            t.node_mut(id).unwrap().branch_weight = if o == 0 { 1.0 } else { 3.0 };
        }
    };
    let mut picks = [0u32; 2];
    for _ in 0..4000 {
        set(&mut t);
        let (c, new) = ContinuousBranching
            .branch(&mut t, &Coins::new(), &cfg, e, &mut 0b01, 1, &mut rng)
            .unwrap();
        assert!(!new);
        let o = *t.payload(c).unwrap();
        picks[usize::from(o)] += 1;
        assert_eq!(
            t.node(c).branch_weight,
            if o == 0 { 2.0 } else { 4.0 },
            "counted once"
        );
    }
    assert_eq!(t.edge(e).num_children, 2);
    assert!((850..1150).contains(&picks[0]), "{picks:?}");
}

#[test]
fn the_first_visit_of_an_observation_node_counts_one() {
    let (mut t, e) = sensing_edge();
    let (c, new) = ContinuousBranching
        .branch(
            &mut t,
            &Coins::new(),
            &SearchConfig::DEFAULT,
            e,
            &mut 0,
            0,
            &mut rng_from_seed(1),
        )
        .unwrap();
    assert!(new);
    assert_eq!(t.node(c).branch_weight, 1.0);
    // A non-sensing action has one observation node, revisited.
    let (d, new) = ContinuousBranching
        .branch(
            &mut t,
            &Coins::new(),
            &SearchConfig::DEFAULT,
            e,
            &mut 0,
            0,
            &mut rng_from_seed(2),
        )
        .unwrap();
    assert_eq!((d, new), (c, false));
    assert_eq!(t.node(c).branch_weight, 2.0);
}

#[test]
fn q_is_the_running_mean_of_the_returns() {
    let (mut t, e) = sensing_edge();
    let b = ContinuousBranching;
    // Not yet visited: Q stays.
    <ContinuousBranching as Branching<Coins>>::update_q(&b, &mut t, e, 5.0, 0.9);
    assert_eq!(t.edge(e).q, 0.0);
    for (g, mean) in [(4.0f32, 4.0f32), (2.0, 3.0), (9.0, 5.0), (1.0, 4.0)] {
        t.edge_mut(e).unwrap().visits += 1;
        <ContinuousBranching as Branching<Coins>>::update_q(&b, &mut t, e, g, 0.9);
        assert_eq!(t.edge(e).q, mean);
    }
}

#[test]
fn a_deposit_is_weighted_by_its_likelihood_of_the_nodes_observation() {
    // One observation node (k_o = 1): every arrival joins it, weighted by how likely its
    // state makes the node's reading, relative to the first arrival.
    let cfg = SearchConfig {
        k_o: 1.0,
        alpha_o: 0.0,
        ..SearchConfig::DEFAULT
    };
    let p = Coins::new();
    let (mut t, e) = sensing_edge();
    let mut rng = rng_from_seed(6);
    let (c, _) = ContinuousBranching
        .branch(&mut t, &p, &cfg, e, &mut 0b01, 1, &mut rng)
        .unwrap();
    let o = *t.payload(c).unwrap();
    ContinuousBranching
        .branch(&mut t, &p, &cfg, e, &mut 0b00, 1, &mut rng)
        .unwrap();
    let ll = |s: u8| p.observation_log_likelihood(&o, &s, 1);
    let want = 1.0 + libm::expf(ll(0b00) - ll(0b01));
    assert!(
        (t.node(c).weight_sum - want).abs() < 1e-6,
        "{} against {want}",
        t.node(c).weight_sum
    );
    assert_ne!(want, 2.0);
    assert_eq!(t.node(c).num_particles, 2);
}

#[test]
fn the_observed_child_is_the_nearest_at_a_finite_distance() {
    let p = Coins::new();
    let (mut t, e) = sensing_edge();
    let c = t.add_node(0, 1).unwrap();
    t.link_child(e, c);
    let b = ContinuousBranching;
    assert_eq!(b.observed_child(&t, &p, e, 1, &1, &0), Some(c));
    // Another reading is infinitely far from every node (the default distance): no child.
    assert_eq!(b.observed_child(&t, &p, e, 1, &0, &0), None);
}
