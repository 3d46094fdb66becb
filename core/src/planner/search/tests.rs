//! The search loop against a scenario small enough to know every figure it must produce: the
//! backed-up sums, the transition count, the stop reason, the root choice and UCB1's pick.

#![allow(clippy::unwrap_used, clippy::panic, clippy::float_cmp)]

use super::*;
use crate::belief::ParticleBelief;
use crate::planner::{NoTicks, ShmBranching, ShmTree};
use crate::problem::{ActionPrior, ObservationError, Step};
use crate::rng::rng_from_seed;

/// A walk along a line: every action moves one step on and pays `reward[a]`; states at or
/// past `end` are terminal. Sensing actions (the bits of `sensing`) branch on two inferred
/// properties with P = [0.75, 0.25]; the rollout policy always proposes `pref`.
#[derive(Clone, Copy)]
struct Line {
    na: usize,
    reward: [f32; 4],
    end: u8,
    sensing: u32,
    legal: u32,
    prior: ActionPrior,
    pref: Action,
    gamma: f32,
}

impl Line {
    const fn new(na: usize, end: u8) -> Self {
        Self {
            na,
            reward: [1.0, 4.0, 2.0, 0.0],
            end,
            sensing: 0,
            legal: 0,
            prior: ActionPrior::NONE,
            pref: 0,
            gamma: 0.5,
        }
    }
}

impl Problem for Line {
    type State = u8;
    type Obs = u8;
    fn num_actions(&self) -> usize {
        self.na
    }
    fn discount(&self) -> f32 {
        self.gamma
    }
    fn safe_action(&self, _s: &u8) -> Action {
        0
    }
    fn is_terminal(&self, s: &u8) -> bool {
        *s >= self.end
    }
    fn step<R: RngCore>(&self, s: &u8, a: Action, _rng: &mut R) -> Step<u8> {
        Step {
            state: s.saturating_add(1),
            reward: self.reward.get(usize::from(a)).copied().unwrap_or(0.0),
        }
    }
    fn is_sensing(&self, a: Action) -> bool {
        a < 32 && (self.sensing >> a) & 1 == 1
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
    fn num_inferred(&self, a: Action) -> usize {
        if self.is_sensing(a) {
            2
        } else {
            1
        }
    }
    fn expected_observation(&self, _s: &u8, _a: Action) -> u8 {
        0
    }
    fn inferred_posterior(&self, _o: &u8, _s: &u8, _a: Action, out: &mut [f32; MAX_INFERRED]) {
        out[0] = 0.75;
        out[1] = 0.25;
    }
    fn inferred_prior(&self, _s: &u8, _a: Action, _y: usize) -> f32 {
        0.5
    }
    fn legal_actions(&self, _s: &u8) -> u32 {
        if self.legal == 0 {
            all_actions(self.na)
        } else {
            self.legal
        }
    }
    fn action_prior(&self, _s: &u8) -> ActionPrior {
        self.prior
    }
    fn rollout_action<R: RngCore>(&self, _s: &u8, _rng: &mut R) -> Action {
        self.pref
    }
}

type T = ShmTree<u8, 256, 256>;

fn at_start() -> ParticleBelief<u8, 4> {
    let mut b = ParticleBelief::new();
    b.set_weighted(&[0], &[1.0]).unwrap();
    b
}

fn run<const N: usize, const E: usize>(
    p: &Line,
    tree: &mut ShmTree<u8, N, E>,
    budget: &Budget,
    keep: bool,
) -> SearchOutcome {
    let cfg = SearchConfig::DEFAULT;
    let mut rng = rng_from_seed(7);
    plan(
        p,
        &ShmBranching,
        tree,
        &at_start(),
        &cfg,
        budget,
        &mut rng,
        &mut NoTicks,
        keep,
    )
    .unwrap()
}

/// Every node's value sum is the returns that passed it: for an inner node, the rewards of its
/// edges plus γ times its children's value sums, plus the leaf values it received itself.
#[test]
fn the_backup_sums_rewards_and_discounted_child_values_exactly() {
    // Two steps to the end: the root's child is first a leaf (its rollout pays reward[0] = 1),
    // then an inner node whose children are terminal (value 0).
    let p = Line::new(3, 2);
    let mut tree = T::new();
    let out = run(&p, &mut tree, &Budget::new(60, 10), false);
    assert_eq!(out.stats.simulations, 60);
    assert_eq!(out.stats.stop, StopReason::Simulations);
    assert_eq!(
        out.stats.transitions, 120,
        "one tree step and one more (tree or rollout) each"
    );
    assert_eq!(out.stats.max_depth, 2);
    let root = NodeId(0);
    assert_eq!(tree.node(root).visits, 60);
    let mut root_sum = 0.0f32;
    let mut edge_visits = 0;
    for (eid, e) in tree.edges_of(root) {
        edge_visits += e.visits;
        assert_eq!(
            e.reward_sum,
            e.visits as f32 * p.reward[usize::from(e.action)]
        );
        let mut below = 0.0f32;
        for (child, c) in tree.children_of(eid) {
            // The child's own return: its one rollout (1) and its edges' rewards.
            let own: f32 = tree.edges_of(child).map(|(_, ce)| ce.reward_sum).sum();
            assert_eq!(c.value_sum, 1.0 + own, "child of action {}", e.action);
            below += c.value_sum;
        }
        root_sum += e.reward_sum + p.gamma * below;
    }
    assert_eq!(edge_visits, 60);
    assert_eq!(tree.node(root).value_sum, root_sum);
    // Action 1 pays 4, the others 1 and 2, and what follows is the same for all.
    assert_eq!(out.best.map(|(a, _)| a), Some(1));
}

/// With no terminal state, every simulation spends exactly the horizon: tree steps plus the
/// rollout's remaining `depth − len`, also when the arena is full and also at the depth limit.
#[test]
fn every_simulation_spends_exactly_the_horizon() {
    let p = Line::new(1, u8::MAX);
    let mut tree = T::new();
    let out = run(&p, &mut tree, &Budget::new(12, 6), false);
    assert_eq!(out.stats.transitions, 12 * 6);
    assert_eq!(
        out.stats.max_depth, 6,
        "a single action grows one chain to the depth limit"
    );
    assert_eq!(out.stats.arena_full, 0);

    // Room for the root and two nodes: from the third simulation on the deposit fails and
    // the simulation ends with a rollout of the remaining steps.
    let mut small = ShmTree::<u8, 3, 8>::new();
    let out = run(&p, &mut small, &Budget::new(10, 6), false);
    assert_eq!(out.stats.transitions, 10 * 6);
    assert_eq!(out.stats.arena_full, 8);
    assert_eq!(out.stats.nodes, 3);
}

#[test]
fn the_transition_cap_stops_before_a_simulation_could_overrun_it() {
    let p = Line::new(2, u8::MAX);
    let mut tree = T::new();
    let budget = Budget {
        max_transitions: 5 * 6,
        ..Budget::new(100, 6)
    };
    let out = run(&p, &mut tree, &budget, false);
    assert_eq!(out.stats.simulations, 5);
    assert_eq!(out.stats.transitions, 30);
    assert_eq!(out.stats.stop, StopReason::Transitions);
}

/// A tick source that advances by one at every reading.
struct Counter(u64);

impl Ticks for Counter {
    fn now(&mut self) -> u64 {
        let t = self.0;
        self.0 += 1;
        t
    }
}

#[test]
fn the_deadline_is_read_once_per_simulation() {
    let p = Line::new(2, u8::MAX);
    let mut tree = T::new();
    let budget = Budget {
        deadline: Some(4),
        ..Budget::new(100, 6)
    };
    let mut ticks = Counter(0);
    let out = plan(
        &p,
        &ShmBranching,
        &mut tree,
        &at_start(),
        &SearchConfig::DEFAULT,
        &budget,
        &mut rng_from_seed(1),
        &mut ticks,
        false,
    )
    .unwrap();
    // Start at 0; simulations at 1, 2, 3; the reading 4 stops; the end reads 5.
    assert_eq!(out.stats.simulations, 3);
    assert_eq!(out.stats.stop, StopReason::Deadline);
    assert_eq!(out.stats.sim_ticks_max, 1);
    assert_eq!(out.stats.search_ticks, 5);
}

#[test]
fn a_terminal_root_reports_terminal_and_no_action() {
    let p = Line::new(2, 0);
    let mut tree = T::new();
    let out = run(&p, &mut tree, &Budget::new(9, 6), false);
    assert_eq!(out.stats.simulations, 9);
    assert_eq!(out.stats.stop, StopReason::Terminal);
    assert_eq!(out.stats.transitions, 0);
    assert_eq!(out.best, None);
}

#[test]
fn action_counts_outside_one_to_max_actions_are_refused() {
    let mut tree = T::new();
    let cfg = SearchConfig::DEFAULT;
    for na in [0, MAX_ACTIONS + 1] {
        let p = Line::new(na, 2);
        let r = plan(
            &p,
            &ShmBranching,
            &mut tree,
            &at_start(),
            &cfg,
            &Budget::new(5, 5),
            &mut rng_from_seed(1),
            &mut NoTicks,
            false,
        );
        assert_eq!(r, Err(PlanError::BadProblem), "{na} actions");
    }
    let p = Line::new(MAX_ACTIONS, 2);
    let out = run(&p, &mut tree, &Budget::new(5, 5), false);
    assert_eq!(out.stats.simulations, 5);
}

#[test]
fn keep_extends_the_previous_tree_and_counts_its_visits() {
    let p = Line::new(3, 4);
    let mut tree = T::new();
    run(&p, &mut tree, &Budget::new(20, 6), false);
    let out = run(&p, &mut tree, &Budget::new(10, 6), true);
    assert_eq!(out.stats.reused, 20);
    assert_eq!(tree.node(NodeId(0)).visits, 30);
    let out = run(&p, &mut tree, &Budget::new(10, 6), false);
    assert_eq!(out.stats.reused, 0);
    assert_eq!(tree.node(NodeId(0)).visits, 10);
}

#[test]
fn only_visited_sensing_edges_and_their_children_are_counted() {
    let mut p = Line::new(3, 3);
    p.sensing = 1 << 2;
    let mut tree = T::new();
    let out = run(&p, &mut tree, &Budget::new(200, 6), false);
    let (mut edges, mut children) = (0, 0);
    for i in 0..tree.edges_used() {
        let e = tree.edge(EdgeId(i));
        if e.visits > 0 && e.action == 2 {
            edges += 1;
            children += u32::from(e.num_children);
        }
    }
    assert!(
        edges >= 2,
        "sensing edges at the root and below it: {edges}"
    );
    assert_eq!(out.stats.sensing_edges, edges);
    assert_eq!(out.stats.sensing_children, children);
    assert!(
        children > edges,
        "both branches of some sensing edge were drawn"
    );
}

/// The root's choice: the highest Q among visited edges, then the most visited, then the first.
#[test]
fn the_root_choice_is_highest_q_then_most_visits_then_first() {
    let p = Line::new(5, 3);
    let mut tree = T::new();
    tree.clear(u32::MAX);
    let root = tree.add_node(0, ()).unwrap();
    // Edges are prepended: add them backwards so that they iterate as 0, 1, 2, 3, 4.
    let rows = [
        (0u8, 1.0f32, 5u32),
        (1, 2.0, 3),
        (2, 2.0, 7),
        (3, 2.0, 7),
        (4, 3.0, 0),
    ];
    for &(a, q, v) in rows.iter().rev() {
        let e = tree.add_edge(root, a).unwrap();
        let e = tree.edge_mut(e).unwrap();
        e.q = q;
        e.visits = v;
    }
    tree.node_mut(root).unwrap().visits = 22;
    let order: heapless::Vec<Action, 5> = tree.edges_of(root).map(|(_, e)| e.action).collect();
    assert_eq!(order.as_slice(), &[0, 1, 2, 3, 4]);
    let out = run(&p, &mut tree, &Budget::new(0, 5), true);
    assert_eq!(out.stats.simulations, 0);
    assert_eq!(out.stats.reused, 22);
    assert_eq!(out.best, Some((2, 2.0)));
}

/// UCB1's score, written out independently: the oracle for `select_action`.
fn oracle_pick(tree: &T, node: NodeId, c: f32, prior: &ActionPrior) -> Option<EdgeId> {
    let log_n = libm::logf(tree.node(node).visits.max(1) as f32);
    let steered = if prior.visits > 0.0 { prior.mask } else { 0 };
    let mut best: Option<(EdgeId, f32)> = None;
    for (id, e) in tree.edges_of(node) {
        let s = if steered & (1 << e.action) != 0 {
            let n = e.visits as f32 + prior.visits;
            (e.q * e.visits as f32 + prior.value * prior.visits) / n + c * libm::sqrtf(log_n / n)
        } else if e.visits == 0 {
            f32::INFINITY
        } else {
            e.q + c * libm::sqrtf(log_n / e.visits as f32)
        };
        match best {
            Some((_, b)) if b >= s => {}
            _ => best = Some((id, s)),
        }
    }
    best.map(|(id, _)| id)
}

#[test]
fn ucb1_picks_the_edge_the_formula_ranks_first() {
    let mut rng = rng_from_seed(99);
    let mut checked = 0;
    for case in 0..400u32 {
        let na = 2 + crate::rng::below(&mut rng, 5);
        let mut p = Line::new(na, 9);
        if case % 2 == 1 {
            p.prior = ActionPrior {
                mask: (rng.next_u32() & all_actions(na)) | 1,
                visits: [0.0, 0.5, 3.0][case as usize % 3],
                value: crate::rng::uniform01(&mut rng) * 8.0 - 2.0,
                exclusive: false,
                unprune_at: u32::MAX,
            };
        }
        let c = [0.0f32, 0.1, 1.0, 10.0][crate::rng::below(&mut rng, 4)];
        let cfg = SearchConfig {
            ucb_c: c,
            ..SearchConfig::DEFAULT
        };
        let mut tree = T::new();
        tree.clear(u32::MAX);
        let node = tree.add_node(0, ()).unwrap();
        let mut total = 0;
        for a in 0..na as u8 {
            let e = tree.add_edge(node, a).unwrap();
            let e = tree.edge_mut(e).unwrap();
            e.visits = if crate::rng::below(&mut rng, 6) == 0 {
                0
            } else {
                1 + crate::rng::below(&mut rng, 40) as u32
            };
            e.q = crate::rng::uniform01(&mut rng) * 10.0 - 5.0;
            total += e.visits;
        }
        tree.node_mut(node).unwrap().visits = total + crate::rng::below(&mut rng, 3) as u32;
        let mut stats = SearchStats::default();
        let got = select_action(&mut tree, &p, &cfg, node, &0, &mut rng, &mut stats);
        assert_eq!(got, oracle_pick(&tree, node, c, &p.prior), "case {case}");
        assert_eq!(
            tree.edges_used(),
            na as u32,
            "no widening once every action has an edge"
        );
        checked += 1;
    }
    assert_eq!(checked, 400);
}

/// Drives `select_action` at one node as simulations would (a visit to the node and to the
/// chosen edge each time) and returns the actions that got an edge, in the order they did.
fn widen(p: &Line, rounds: usize) -> heapless::Vec<Action, 32> {
    let mut tree = T::new();
    tree.clear(u32::MAX);
    let node = tree.add_node(0, ()).unwrap();
    let mut rng = rng_from_seed(3);
    let mut stats = SearchStats::default();
    let mut order = heapless::Vec::new();
    for _ in 0..rounds {
        let before = tree.edges_used();
        let e = select_action(
            &mut tree,
            p,
            &SearchConfig::DEFAULT,
            node,
            &0,
            &mut rng,
            &mut stats,
        )
        .unwrap();
        if tree.edges_used() > before {
            order.push(tree.edge(e).action).unwrap();
        }
        tree.edge_mut(e).unwrap().visits += 1;
        tree.node_mut(node).unwrap().visits += 1;
    }
    order
}

#[test]
fn new_actions_come_from_the_preferred_set_then_the_rollout_action() {
    // No prior: the rollout policy's action comes first.
    let mut p = Line::new(4, 9);
    p.pref = 2;
    assert_eq!(widen(&p, 1).as_slice(), &[2]);
    // A preferred set without pseudo-visits: its action first even though the rollout policy
    // proposes another, then the rest.
    p.pref = 0;
    p.prior = ActionPrior {
        mask: 1 << 3,
        ..ActionPrior::NONE
    };
    let order = widen(&p, 8);
    assert_eq!(order[0], 3);
    assert_eq!(order.len(), 4);
    // Exclusive: only the legal preferred actions ever get an edge.
    p.legal = 0b0111;
    p.prior = ActionPrior {
        mask: 0b1010,
        visits: 1.0,
        value: 0.0,
        exclusive: true,
        unprune_at: u32::MAX,
    };
    assert_eq!(widen(&p, 8).as_slice(), &[1]);
    // Un-pruned at 3 visits: the node's fourth visit (3 before it) adds the first of the
    // others (the rollout policy's action 0), the fifth the last legal one.
    p.prior.unprune_at = 3;
    assert_eq!(widen(&p, 3).as_slice(), &[1]);
    assert_eq!(widen(&p, 4).as_slice(), &[1, 0]);
    assert_eq!(widen(&p, 8).as_slice(), &[1, 0, 2]);
    // At 0 the set never binds: the preferred action still comes first.
    p.prior.unprune_at = 0;
    assert_eq!(widen(&p, 8).as_slice(), &[1, 0, 2]);
    p.prior.unprune_at = u32::MAX;
    // A prior with a non-finite value is no prior: every legal action is tried.
    p.prior.value = f32::NAN;
    assert_eq!(widen(&p, 8).len(), 3);
    p.prior.value = 0.0;
    p.prior.visits = -1.0;
    assert_eq!(widen(&p, 8).len(), 3);
}

#[test]
fn a_rollout_action_past_the_last_action_is_not_a_candidate() {
    // 32 actions and a policy that proposes action 32: the mask test must not shift by 32.
    let mut p = Line::new(MAX_ACTIONS, 9);
    p.pref = MAX_ACTIONS as Action;
    let order = widen(&p, 40);
    assert_eq!(order.len(), MAX_ACTIONS);
}

#[test]
fn nth_set_bit_counts_from_the_lowest_bit() {
    assert_eq!(nth_set_bit(0b1011_0100, 0), 2);
    assert_eq!(nth_set_bit(0b1011_0100, 1), 4);
    assert_eq!(nth_set_bit(0b1011_0100, 2), 5);
    assert_eq!(nth_set_bit(0b1011_0100, 3), 7);
    assert_eq!(nth_set_bit(1 << 31, 0), 31);
}

#[test]
fn rollout_returns_the_discounted_sum_and_counts_its_steps() {
    let p = Line::new(1, u8::MAX);
    let mut stats = SearchStats {
        transitions: 5,
        ..SearchStats::default()
    };
    let g = rollout(&p, &0, 3, &mut rng_from_seed(1), &mut stats);
    assert_eq!(g, 1.0 + 0.5 + 0.25);
    assert_eq!(stats.transitions, 8);
}

#[test]
fn clean_probs_zeroes_bad_entries_normalises_and_falls_back_to_branch_zero() {
    let mut p = [0.0f32; MAX_INFERRED];
    p[..3].copy_from_slice(&[1.0, f32::NAN, 3.0]);
    assert_eq!(clean_probs(&mut p, 3), 3);
    assert_eq!(&p[..3], &[0.25, 0.0, 0.75]);
    let mut z = [0.0f32; MAX_INFERRED];
    z[1] = -2.0;
    assert_eq!(clean_probs(&mut z, 2), 2);
    assert_eq!(&z[..2], &[1.0, 0.0]);
    assert_eq!(clean_probs(&mut [0.5; MAX_INFERRED], 0), 1);
    assert_eq!(clean_probs(&mut [0.5; MAX_INFERRED], 99), MAX_INFERRED);
}

#[test]
fn the_root_choice_prefers_a_higher_q_whatever_the_visits() {
    let p = Line::new(3, 3);
    let mut tree = T::new();
    tree.clear(u32::MAX);
    let root = tree.add_node(0, ()).unwrap();
    for &(a, q, v) in [(0u8, 1.0f32, 9u32), (1, 2.0, 3)].iter().rev() {
        let e = tree.add_edge(root, a).unwrap();
        let e = tree.edge_mut(e).unwrap();
        e.q = q;
        e.visits = v;
    }
    tree.node_mut(root).unwrap().visits = 12;
    let out = run(&p, &mut tree, &Budget::new(0, 5), true);
    assert_eq!(out.best, Some((1, 2.0)));
}

#[test]
fn keep_with_an_empty_tree_starts_a_new_one() {
    let p = Line::new(3, 4);
    let mut tree = T::new();
    tree.clear(u32::MAX);
    let out = run(&p, &mut tree, &Budget::new(20, 6), true);
    assert_eq!(out.stats.reused, 0);
    assert_eq!(tree.node(NodeId(0)).visits, 20);
    assert!(out.best.is_some());
}

#[test]
fn action_widening_stops_at_its_limit_and_a_full_edge_pool_is_counted() {
    let p = Line::new(4, 9);
    let cfg = SearchConfig {
        k_a: 2.0,
        alpha_a: 0.0,
        ..SearchConfig::DEFAULT
    };
    let mut tree = T::new();
    tree.clear(u32::MAX);
    let node = tree.add_node(0, ()).unwrap();
    let mut rng = rng_from_seed(3);
    let mut stats = SearchStats::default();
    for _ in 0..20 {
        let e = select_action(&mut tree, &p, &cfg, node, &0, &mut rng, &mut stats).unwrap();
        tree.edge_mut(e).unwrap().visits += 1;
        tree.node_mut(node).unwrap().visits += 1;
    }
    assert_eq!(tree.edges_used(), 2, "k_a = 2 and α_a = 0: two actions");
    assert_eq!(stats.arena_full, 0);
    // An edge pool with room for one edge: the second action cannot be stored.
    let mut small = ShmTree::<u8, 4, 1>::new();
    small.clear(u32::MAX);
    let node = small.add_node(0, ()).unwrap();
    let mut stats = SearchStats::default();
    let first = select_action(&mut small, &p, &cfg, node, &0, &mut rng, &mut stats).unwrap();
    small.edge_mut(first).unwrap().visits += 1;
    small.node_mut(node).unwrap().visits += 1;
    let again = select_action(&mut small, &p, &cfg, node, &0, &mut rng, &mut stats);
    assert_eq!(again, Some(first));
    assert_eq!(stats.arena_full, 1);
}
