//! The SHM planner: Algorithm 1 of the paper, branching on inferred physical properties ỹ.
//!
//! For a transition (s, a) → s' at a node b:
//! 1. o_exp = ComputeExpectedObs(s') (the scenario's characteristic observation);
//! 2. pᵢ = P(ỹᵢ | o_exp, s', a) ∝ P_θ(o_exp | ỹᵢ, s', a) · P(ỹᵢ | s', a), from the scenario;
//! 3. the branch set is {ỹᵢ : pᵢ > ε} (the most probable ỹ if ε removes them all), renormalised;
//! 4. every child (a, ỹᵢ) in the set is created if missing and accumulates pᵢ in its branch
//!    weight;
//! 5. the simulation descends into one child drawn with probability pᵢ, **continuing with s'**
//!    (with ỹᵢ folded into its observable record, [`Problem::infer_into_state`]).
//!
//! ## The child's belief
//! UpdateBelief reweights the predicted belief by the inferred-property likelihood. Here the
//! child's belief is represented implicitly, as in POMCP, by the states that reach it: s' ~ b'
//! reaches child i with probability pᵢ(s'), so the states arriving there are distributed as
//! b_child(s') ∝ pᵢ(s') · b'(s'), the paper's branch weight times the predicted belief. For
//! scenarios whose sensor output *is* the inferred property (standard RockSample) pᵢ(s') =
//! P(ỹᵢ | s', a) and this is exactly UpdateBelief. Drawing s from a stored, capped particle list
//! instead (as POMCPOW must, because its continuous observations need likelihood weights) was
//! measured to lose about 1.6 return on RS(7,8) at 5000 simulations (18.75 against 20.34, 60
//! episodes): a node's first few dozen deposits are a poor, reused stand-in for its belief,
//! while continuing draws a fresh root state every simulation. It also means the SHM tree needs
//! no particle pool at all: [`ShmTree`] has none.
//!
//! The backup is the paper's Q(b, a) = R̄(b, a) + γ Σᵢ p̄ᵢ · V(b_child,i), where p̄ᵢ is the
//! branch weight averaged over the simulations through (b, a) (over children visited at least
//! once) and V is the child's mean return. Non-sensing actions have the single branch ỹ = 0.
//!
//! Memory: a node needs no observation storage, so the SHM tree is the arena with a `()`
//! payload: [`ShmTree`].

use super::arena::{ArenaError, EdgeId, NodeId, Tree};
use super::config::SearchConfig;
use super::search::{clean_probs, Branching};
use crate::problem::{Action, Problem, MAX_INFERRED};
use crate::rng::uniform01;
use rand_core::RngCore;

/// The arena the SHM planner uses: no per-node payload and no particle pool.
pub type ShmTree<S, const N: usize, const E: usize> = Tree<S, (), N, E, 0>;

/// The SHM branching rule (Algorithm 1). Stateless: the threshold ε is in [`SearchConfig`].
#[derive(Clone, Copy, Debug, Default)]
pub struct ShmBranching;

impl<P: Problem> Branching<P> for ShmBranching {
    type Payload = ();

    fn branch<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, (), N, E, PT>,
        problem: &P,
        cfg: &SearchConfig,
        edge: EdgeId,
        s: &mut P::State,
        a: Action,
        rng: &mut R,
    ) -> Result<(NodeId, bool), ArenaError> {
        let mut p = [0.0f32; MAX_INFERRED];
        let k = if problem.is_sensing(a) {
            problem.expected_inferred_posterior(s, a, &mut p);
            clean_probs(&mut p, problem.num_inferred(a))
        } else {
            p[0] = 1.0;
            1
        };
        let k = k.min(MAX_INFERRED);
        // The ε-pruned branch set, renormalised; keep the argmax if ε removed everything.
        let mut keep = [false; MAX_INFERRED];
        let mut total = 0.0f32;
        let mut argmax = 0usize;
        let mut best = p[0];
        for i in 0..k {
            if p[i] > best {
                argmax = i;
                best = p[i];
            }
            if p[i] > cfg.epsilon {
                keep[i] = true;
                total += p[i];
            }
        }
        if total <= 0.0 {
            if let Some(kept) = keep.get_mut(argmax) {
                *kept = true;
            }
            total = best.max(f32::MIN_POSITIVE);
        }
        let u = uniform01(rng) * total;
        let mut acc = 0.0f32;
        // The drawn branch and the last kept one, by index: only the branch returned gets its
        // deposited state (no state copy per kept branch).
        let mut chosen: Option<(NodeId, bool, usize)> = None;
        let mut last_kept: Option<(NodeId, bool, usize)> = None;
        for i in 0..k {
            if !keep[i] {
                continue;
            }
            let pi = p[i] / total;
            let key = i as u16;
            let (child, is_new) = match tree.find_child(edge, key) {
                Some(c) => (c, false),
                None => match tree.add_node(key, ()) {
                    Ok(c) => {
                        tree.link_child(edge, c);
                        (c, true)
                    }
                    Err(full) => {
                        // Could not create this branch; if it is the one drawn, report it so
                        // the search rolls out instead.
                        acc += p[i];
                        if chosen.is_none() && u < acc {
                            return Err(full);
                        }
                        continue;
                    }
                },
            };
            if let Some(n) = tree.node_mut(child) {
                n.branch_weight += pi;
            }
            acc += p[i];
            if chosen.is_none() && u < acc {
                chosen = Some((child, is_new, i));
            }
            last_kept = Some((child, is_new, i));
        }
        let (child, is_new, i) = chosen.or(last_kept).ok_or(ArenaError::Nodes)?;
        if problem.is_sensing(a) {
            problem.infer_into_state(s, a, i);
        }
        Ok((child, is_new))
    }

    fn next_state<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        _tree: &Tree<P::State, (), N, E, PT>,
        _child: NodeId,
        deposited: P::State,
        _rng: &mut R,
    ) -> P::State {
        deposited
    }

    fn observed_child<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &Tree<P::State, (), N, E, PT>,
        problem: &P,
        edge: EdgeId,
        a: Action,
        o: &P::Obs,
        s_next: &P::State,
    ) -> Option<NodeId> {
        let key = if problem.is_sensing(a) {
            problem.observed_branch(o, s_next, a)
        } else {
            0
        };
        tree.find_child(edge, u16::try_from(key).ok()?)
    }

    fn update_q<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, (), N, E, PT>,
        edge: EdgeId,
        g: f32,
        gamma: f32,
    ) {
        let e = *tree.edge(edge);
        if e.visits == 0 {
            return;
        }
        let r_bar = e.reward_sum / e.visits as f32;
        let (mut w, mut wv) = (0.0f32, 0.0f32);
        for (_, c) in tree.children_of(edge) {
            if c.visits > 0 {
                w += c.branch_weight;
                wv += c.branch_weight * c.value();
            }
        }
        let q = if w > 0.0 {
            r_bar + gamma * wv / w
        } else {
            // No child has a value yet (the arena was full below): fall back to the running mean.
            e.q + (g - e.q) / e.visits as f32
        };
        if let Some(em) = tree.edge_mut(edge) {
            em.q = q;
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::problem::{ObservationError, Step};
    use crate::rng::rng_from_seed;
    use crate::test_problems::Fixed;

    /// One sensing action (1) with three inferred properties of fixed probabilities
    /// P(ỹ | o_exp, s', a) (the field), and one move (0).
    struct Three([f32; 3]);

    /// The probabilities [0.6, 0.3, 0.1].
    const THREE: Three = Three([0.6, 0.3, 0.1]);

    impl Problem for Three {
        type State = u8;
        type Obs = u8;
        fn num_actions(&self) -> usize {
            2
        }
        fn safe_action(&self, _s: &u8) -> Action {
            0
        }
        fn discount(&self) -> f32 {
            0.5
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
        fn is_sensing(&self, a: Action) -> bool {
            a == 1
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
            if a == 1 {
                3
            } else {
                1
            }
        }
        fn expected_observation(&self, _s: &u8, _a: Action) -> u8 {
            0
        }
        fn inferred_posterior(&self, _o: &u8, _s: &u8, _a: Action, out: &mut [f32; MAX_INFERRED]) {
            out[..3].copy_from_slice(&self.0);
        }
        fn inferred_prior(&self, _s: &u8, _a: Action, _y: usize) -> f32 {
            1.0 / 3.0
        }
    }

    type T = ShmTree<u8, 16, 8>;

    /// One branching call of the sensing edge under ε; returns the tree and the edge.
    fn branch_once(epsilon: f32, seed: u64) -> (T, EdgeId, NodeId) {
        let mut t = T::new();
        t.clear(u32::MAX);
        let root = t.add_node(0, ()).unwrap();
        let e = t.add_edge(root, 1).unwrap();
        let cfg = SearchConfig {
            epsilon,
            ..SearchConfig::DEFAULT
        };
        let (child, is_new) = ShmBranching
            .branch(&mut t, &THREE, &cfg, e, &mut 0, 1, &mut rng_from_seed(seed))
            .unwrap();
        assert!(is_new);
        (t, e, child)
    }

    /// (ỹ key, branch weight) of every child of `e`, sorted by key.
    fn children(t: &T, e: EdgeId) -> [(u16, f32); 3] {
        let mut out = [(u16::MAX, 0.0); 3];
        let mut n = 0;
        for (_, c) in t.children_of(e) {
            out[n] = (c.key, c.branch_weight);
            n += 1;
        }
        out[..n].sort_by_key(|x| x.0);
        out
    }

    #[test]
    fn epsilon_prunes_improbable_branches_and_renormalises_the_rest() {
        let (t, e, _) = branch_once(0.2, 1);
        let c = children(&t, e);
        // ỹ = 2 (p = 0.1 ≤ ε) gets no child; 0.6 and 0.3 renormalise to 2/3 and 1/3.
        assert_eq!((c[0].0, c[1].0, c[2].0), (0, 1, u16::MAX));
        assert!((c[0].1 - 0.6 / 0.9).abs() < 1e-6, "{c:?}");
        assert!((c[1].1 - 0.3 / 0.9).abs() < 1e-6, "{c:?}");
    }

    #[test]
    fn epsilon_zero_keeps_every_branch_with_its_probability() {
        let (t, e, _) = branch_once(0.0, 1);
        let c = children(&t, e);
        assert_eq!((c[0].0, c[1].0, c[2].0), (0, 1, 2));
        for (got, want) in c.iter().zip([0.6f32, 0.3, 0.1]) {
            assert!((got.1 - want).abs() < 1e-6, "{c:?}");
        }
    }

    #[test]
    fn an_epsilon_above_every_branch_keeps_the_most_probable_one_alone() {
        let (t, e, child) = branch_once(0.9, 1);
        let c = children(&t, e);
        assert_eq!((c[0].0, c[1].0), (0, u16::MAX), "{c:?}");
        assert!((c[0].1 - 1.0).abs() < 1e-6, "{c:?}");
        assert_eq!(t.node(child).key, 0);
    }

    #[test]
    fn the_descent_draws_branches_in_proportion_to_their_probability() {
        let mut counts = [0u32; 3];
        for seed in 0..3000 {
            let (t, _, child) = branch_once(0.0, seed);
            counts[usize::from(t.node(child).key)] += 1;
        }
        for (n, p) in counts.iter().zip([0.6f64, 0.3, 0.1]) {
            let f = f64::from(*n) / 3000.0;
            assert!((f - p).abs() < 0.03, "{counts:?}");
        }
    }

    #[test]
    fn the_descent_draws_from_the_renormalised_pruned_set() {
        // ε = 0.2 keeps 0.6 and 0.3 (total 0.9): the draw must pick them with 2/3 and 1/3. A
        // draw scaled by the wrong total (u / 0.9 instead of u · 0.9) picks the first 54 % of
        // the time; over 4000 draws the standard error is 0.75 %, so 3 points tell them apart.
        let mut counts = [0u32; 3];
        for seed in 0..4000 {
            let (t, _, child) = branch_once(0.2, seed);
            counts[usize::from(t.node(child).key)] += 1;
        }
        assert_eq!(counts[2], 0, "a pruned branch was drawn: {counts:?}");
        let f = f64::from(counts[0]) / 4000.0;
        assert!((f - 2.0 / 3.0).abs() < 0.03, "{counts:?}");
    }

    #[test]
    fn the_backup_is_mean_reward_plus_discounted_branch_weighted_child_values() {
        let (mut t, e, _) = branch_once(0.0, 1);
        // Edge: 4 visits, rewards summing to 2 (R̄ = 0.5). Children: ỹ0 weight 0.6, mean value
        // 10 (2 visits); ỹ1 weight 0.3, mean value 4 (1 visit); ỹ2 weight 0.1, never visited.
        {
            let em = t.edge_mut(e).unwrap();
            em.visits = 4;
            em.reward_sum = 2.0;
        }
        let ids: [NodeId; 3] = {
            let mut ids = [NodeId(0); 3];
            for (id, c) in t.children_of(e) {
                ids[usize::from(c.key)] = id;
            }
            ids
        };
        for (id, (visits, value_sum)) in ids.iter().zip([(2u32, 20.0f32), (1, 4.0), (0, 0.0)]) {
            let n = t.node_mut(*id).unwrap();
            n.visits = visits;
            n.value_sum = value_sum;
        }
        <ShmBranching as Branching<Three>>::update_q(&ShmBranching, &mut t, e, 99.0, 0.5);
        // Q = 0.5 + 0.5 · (0.6·10 + 0.3·4) / (0.6 + 0.3) = 0.5 + 0.5 · 8 = 4.5.
        let q = t.edge(e).q;
        assert!((q - 4.5).abs() < 1e-5, "{q}");
        // With no child visited, Q is the running mean of the returns g.
        for id in ids {
            t.node_mut(id).unwrap().visits = 0;
        }
        t.edge_mut(e).unwrap().q = 1.0;
        <ShmBranching as Branching<Three>>::update_q(&ShmBranching, &mut t, e, 9.0, 0.5);
        // 1 + (9 − 1) / 4 = 3.
        assert!((t.edge(e).q - 3.0).abs() < 1e-6);
    }

    /// The generator word whose uniform draw is exactly `u` (which must be a multiple of 2⁻²⁴
    /// in [0, 1)).
    fn word_for(u: f32) -> u32 {
        let k = u * 16_777_216.0;
        assert_eq!(k, libm::floorf(k), "{u} is not a multiple of 2^-24");
        (k as u32) << 8
    }

    /// The cleaned probabilities of `Three`'s sensing edge and their running sums, as the
    /// branch rule computes them with ε = 0 (which keeps every branch).
    fn cumulative() -> (f32, f32, f32) {
        let mut p = [0.0f32; MAX_INFERRED];
        p[..3].copy_from_slice(&[0.6, 0.3, 0.1]);
        clean_probs(&mut p, 3);
        let total = p[0] + p[1] + p[2];
        (p[0], p[0] + p[1], total)
    }

    fn branch_with<const N: usize>(
        t: &mut ShmTree<u8, N, 8>,
        e: EdgeId,
        word: u32,
    ) -> Result<(NodeId, bool), ArenaError> {
        let cfg = SearchConfig {
            epsilon: 0.0,
            ..SearchConfig::DEFAULT
        };
        ShmBranching.branch(t, &THREE, &cfg, e, &mut 0, 1, &mut Fixed(word))
    }

    #[test]
    fn a_draw_on_a_branch_boundary_takes_the_branch_above_it() {
        let (b0, _, total) = cumulative();
        assert_eq!(total, 1.0);
        let mut t = T::new();
        t.clear(u32::MAX);
        let root = t.add_node(0, ()).unwrap();
        let e = t.add_edge(root, 1).unwrap();
        let (child, _) = branch_with(&mut t, e, word_for(b0)).unwrap();
        assert_eq!(t.node(child).key, 1);
        let (child, _) = branch_with(&mut t, e, 0).unwrap();
        assert_eq!(t.node(child).key, 0);
    }

    #[test]
    fn a_drawn_branch_the_arena_cannot_hold_is_reported_and_the_others_are_not() {
        let (b0, b1, total) = cumulative();
        assert_eq!(total, 1.0);
        // Room for the root and one child: branch 0 takes it, then branches 1 and 2 fail.
        for (u, expect) in [
            (0.0, Ok(0)),
            (b0, Err(ArenaError::Nodes)),
            (0.95, Err(ArenaError::Nodes)),
        ] {
            let mut t = ShmTree::<u8, 2, 8>::new();
            t.clear(u32::MAX);
            let root = t.add_node(0, ()).unwrap();
            let e = t.add_edge(root, 1).unwrap();
            let got = branch_with(&mut t, e, word_for(u)).map(|(c, _)| t.node(c).key);
            assert_eq!(got, expect, "draw {u}");
        }
        // Branches 0 and 2 exist and 1 cannot be made: a draw at the end of branch 1's share
        // belongs to branch 2.
        let mut t = ShmTree::<u8, 3, 8>::new();
        t.clear(u32::MAX);
        let root = t.add_node(0, ()).unwrap();
        let e = t.add_edge(root, 1).unwrap();
        for key in [2u16, 0] {
            let c = t.add_node(key, ()).unwrap();
            t.link_child(e, c);
        }
        let got = branch_with(&mut t, e, word_for(b1)).map(|(c, new)| (t.node(c).key, new));
        assert_eq!(got, Ok((2, false)));
        let got = branch_with(&mut t, e, word_for(b0)).map(|(c, _)| t.node(c).key);
        assert_eq!(got, Err(ArenaError::Nodes));
    }

    /// `Three` with its probabilities in rising order: the most probable branch is the last.
    const RISING: Three = Three([0.1, 0.3, 0.6]);

    #[test]
    fn an_epsilon_above_every_branch_keeps_the_most_probable_even_when_it_is_last() {
        let mut t = T::new();
        t.clear(u32::MAX);
        let root = t.add_node(0, ()).unwrap();
        let e = t.add_edge(root, 1).unwrap();
        let cfg = SearchConfig {
            epsilon: 0.9,
            ..SearchConfig::DEFAULT
        };
        let (child, _) = ShmBranching
            .branch(&mut t, &RISING, &cfg, e, &mut 0, 1, &mut rng_from_seed(1))
            .unwrap();
        assert_eq!(t.node(child).key, 2);
        assert_eq!(t.edge(e).num_children, 1);
        assert!((t.node(child).branch_weight - 1.0).abs() < 1e-6);
    }
}
