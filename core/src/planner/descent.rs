//! The descent rule, separated from the branching rule: for the 2 × 2 ablation (branching on
//! inferred ỹ or on raw observations × continuing from the generating state or drawing it from
//! the node's stored particles).
//!
//! Each [`Branching`] rule carries its own descent rule in [`Branching::next_state`]:
//! [`ShmBranching`](super::ShmBranching) continues with the state s' that generated the branch
//! (POMCP-style) and stores no particles; [`ContinuousBranching`](super::ContinuousBranching)
//! deposits s' into the chosen observation node with its likelihood weight and continues from a
//! state drawn from that node's belief (POMCPOW). The two wrappers here keep a rule's branching
//! and backup and replace only its descent:
//!
//! * [`ContinueDescent<B>`]: descends with the deposited state (s' with the branch folded in),
//!   whatever `B` does. Wrapping `ContinuousBranching` gives POMCPOW's observation widening with
//!   SHM's descent. `B`'s deposits still happen (they are then unused).
//! * [`ParticleDescent<B>`]: descends with a state drawn from the child's stored particles.
//!   It is for a rule that stores no particles itself (SHM): the wrapper deposits the returned
//!   state into the chosen child with weight 1 (log-weight 0), up to `max_node_particles` (around
//!   `ContinuousBranching`, which deposits already, it would deposit every state twice; that
//!   rule needs no wrapper to draw from its particles): s' reaches child i
//!   of an SHM edge with probability pᵢ(s'), so unweighted arrivals are already distributed as
//!   b_child ∝ pᵢ · b' and a likelihood weight on top would count pᵢ twice. The tree needs a
//!   particle pool (PT > 0) for this; with none, the draw falls back to the deposited state.
//!
//! Neither wrapper is used by the firmware agents, whose types (and so code size and traces)
//! are unchanged: `ShmBranching` and `ContinuousBranching` are what they were.

use super::arena::{ArenaError, EdgeId, NodeId, Tree};
use super::config::SearchConfig;
use super::search::Branching;
use crate::problem::{Action, Problem};
use crate::rng::uniform01;
use rand_core::RngCore;

/// `B`'s branching and backup, descending with the generating state (see the module docs).
#[derive(Clone, Copy, Debug, Default)]
pub struct ContinueDescent<B>(pub B);

/// `B`'s branching and backup, descending with a state drawn from the child's stored particles,
/// where the wrapper deposits the generating state (for a `B` that stores none; module docs).
#[derive(Clone, Copy, Debug, Default)]
pub struct ParticleDescent<B>(pub B);

impl<P: Problem, B: Branching<P>> Branching<P> for ContinueDescent<B> {
    type Payload = B::Payload;

    fn branch<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, Self::Payload, N, E, PT>,
        problem: &P,
        cfg: &SearchConfig,
        edge: EdgeId,
        s: &mut P::State,
        a: Action,
        rng: &mut R,
    ) -> Result<(NodeId, bool), ArenaError> {
        self.0.branch(tree, problem, cfg, edge, s, a, rng)
    }

    fn next_state<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        _tree: &Tree<P::State, Self::Payload, N, E, PT>,
        _child: NodeId,
        deposited: P::State,
        _rng: &mut R,
    ) -> P::State {
        deposited
    }

    fn observed_child<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &Tree<P::State, Self::Payload, N, E, PT>,
        problem: &P,
        edge: EdgeId,
        a: Action,
        o: &P::Obs,
        s_next: &P::State,
    ) -> Option<NodeId> {
        self.0.observed_child(tree, problem, edge, a, o, s_next)
    }

    fn update_q<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, Self::Payload, N, E, PT>,
        edge: EdgeId,
        g: f32,
        gamma: f32,
    ) {
        self.0.update_q(tree, edge, g, gamma);
    }
}

impl<P: Problem, B: Branching<P>> Branching<P> for ParticleDescent<B> {
    type Payload = B::Payload;

    fn branch<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, Self::Payload, N, E, PT>,
        problem: &P,
        cfg: &SearchConfig,
        edge: EdgeId,
        s: &mut P::State,
        a: Action,
        rng: &mut R,
    ) -> Result<(NodeId, bool), ArenaError> {
        let (child, is_new) = self.0.branch(tree, problem, cfg, edge, s, a, rng)?;
        // A full pool or node only stops the child's belief from growing.
        let _ = tree.add_particle(child, *s, 0.0, cfg.max_node_particles);
        Ok((child, is_new))
    }

    fn next_state<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &Tree<P::State, Self::Payload, N, E, PT>,
        child: NodeId,
        deposited: P::State,
        rng: &mut R,
    ) -> P::State {
        tree.sample_particle(child, uniform01(rng))
            .unwrap_or(deposited)
    }

    fn observed_child<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &Tree<P::State, Self::Payload, N, E, PT>,
        problem: &P,
        edge: EdgeId,
        a: Action,
        o: &P::Obs,
        s_next: &P::State,
    ) -> Option<NodeId> {
        self.0.observed_child(tree, problem, edge, a, o, s_next)
    }

    fn update_q<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, Self::Payload, N, E, PT>,
        edge: EdgeId,
        g: f32,
        gamma: f32,
    ) {
        self.0.update_q(tree, edge, g, gamma);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::planner::{ContinuousBranching, ShmBranching};
    use crate::problem::{ConstInit, ObservationError, Step, MAX_INFERRED};
    use crate::rng::rng_from_seed;

    /// Action 1 senses: three inferred properties of probabilities [0.6, 0.3, 0.1], and the
    /// observation is the state itself. Action 0 moves. States are plain numbers, so a
    /// descended state shows where it came from.
    struct Three;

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
        fn sample_observation<R: RngCore>(&self, s: &u8, _a: Action, _rng: &mut R) -> u8 {
            *s
        }
        fn observation_log_likelihood(&self, o: &u8, s: &u8, _a: Action) -> f32 {
            if o == s {
                0.0
            } else {
                f32::NEG_INFINITY
            }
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
        fn expected_observation(&self, s: &u8, _a: Action) -> u8 {
            *s
        }
        fn inferred_posterior(&self, _o: &u8, _s: &u8, _a: Action, out: &mut [f32; MAX_INFERRED]) {
            out[..3].copy_from_slice(&[0.6, 0.3, 0.1]);
        }
        fn inferred_prior(&self, _s: &u8, _a: Action, _y: usize) -> f32 {
            1.0 / 3.0
        }
    }

    type T<X> = Tree<u8, X, 16, 8, 64>;

    fn cfg(cap: u32) -> SearchConfig {
        SearchConfig {
            epsilon: 0.0,
            max_node_particles: cap,
            ..SearchConfig::DEFAULT
        }
    }

    fn tree<X: ConstInit + Copy>(root: X) -> (T<X>, EdgeId) {
        let mut t = T::<X>::new();
        t.clear(u32::MAX);
        let r = t.add_node(0, root).unwrap();
        let e = t.add_edge(r, 1).unwrap();
        (t, e)
    }

    #[test]
    fn particle_descent_around_shm_deposits_the_arrival_and_draws_from_the_node() {
        let b = ParticleDescent(ShmBranching);
        let (mut t, e) = tree(());
        let c = cfg(3);
        let mut rng = rng_from_seed(5);
        // Twenty arrivals with states 10..30 at the same edge; the draw of ỹ is SHM's own, so
        // the children and their branch weights are those of the unwrapped rule on the same
        // stream.
        let (mut plain, pe) = tree(());
        let mut prng = rng_from_seed(5);
        let mut first: Option<NodeId> = None;
        let mut arrivals = [0u32; 16];
        for s in 10u8..30 {
            let (mut dep, mut pdep) = (s, s);
            let (child, _) = b
                .branch(&mut t, &Three, &c, e, &mut dep, 1, &mut rng)
                .unwrap();
            let (pchild, _) = ShmBranching
                .branch(&mut plain, &Three, &c, pe, &mut pdep, 1, &mut prng)
                .unwrap();
            assert_eq!((child, dep), (pchild, pdep));
            arrivals[child.0 as usize] += 1;
            first.get_or_insert(child);
        }
        let weights = |t: &T<()>, e| t.children_of(e).map(|(_, n)| n.branch_weight).sum::<f32>();
        assert!((weights(&t, e) - weights(&plain, pe)).abs() < 1e-6);
        assert_eq!(plain.particles_used(), 0, "SHM alone stores nothing");
        // Each arrival sits in exactly the child it descended into, unweighted, up to the cap.
        for (id, n) in t.children_of(e) {
            assert_eq!(
                n.num_particles,
                arrivals[id.0 as usize].min(3),
                "{arrivals:?}"
            );
            assert!((n.weight_sum - n.num_particles as f32).abs() < 1e-6);
        }
        let stored: u32 = t.children_of(e).map(|(_, n)| n.num_particles).sum();
        assert_eq!(stored, t.particles_used());
        assert!(arrivals.iter().any(|&a| a > 3), "the cap is exercised");
        // The descent returns a stored arrival, never the deposited state it is handed.
        let child = first.unwrap();
        for _ in 0..50 {
            let s = Branching::<Three>::next_state(&b, &t, child, 99, &mut rng);
            assert!((10..30).contains(&s), "{s}");
        }
        // A node with no particle (no pool) falls back to the deposited state.
        let (empty, _) = tree(());
        let s = Branching::<Three>::next_state(&b, &empty, NodeId(0), 42, &mut rng);
        assert_eq!(s, 42);
    }

    #[test]
    fn continue_descent_around_pomcpow_keeps_its_branching_and_descends_with_the_arrival() {
        let b = ContinueDescent(ContinuousBranching);
        let (mut t, e) = tree(0u8);
        let (mut plain, pe) = tree(0u8);
        let c = cfg(256);
        let (mut rng, mut prng) = (rng_from_seed(9), rng_from_seed(9));
        for s in [3u8, 3, 4, 3, 4, 5] {
            let (mut got_s, mut want_s) = (s, s);
            let got = b
                .branch(&mut t, &Three, &c, e, &mut got_s, 1, &mut rng)
                .unwrap();
            let want = ContinuousBranching
                .branch(&mut plain, &Three, &c, pe, &mut want_s, 1, &mut prng)
                .unwrap();
            assert_eq!((got, got_s), (want, want_s));
        }
        assert_eq!(t.particles_used(), plain.particles_used());
        // POMCPOW draws from the node; the wrapper hands back what it was given.
        let (child, _) = t.children_of(e).next().unwrap();
        for d in [0u8, 7, 200] {
            assert_eq!(
                Branching::<Three>::next_state(&b, &t, child, d, &mut rng),
                d
            );
        }
        let drawn = Branching::<Three>::next_state(&ContinuousBranching, &t, child, 200, &mut rng);
        assert_ne!(drawn, 200, "the unwrapped rule draws a stored particle");
    }

    #[test]
    fn both_wrappers_leave_the_backup_and_the_observed_child_to_the_rule_they_wrap() {
        let c = cfg(8);
        // SHM inside both wrappers: three children under the sensing edge.
        let (mut t, e) = tree(());
        let mut rng = rng_from_seed(2);
        for s in 0..40u8 {
            ShmBranching
                .branch(&mut t, &Three, &c, e, &mut s.clone(), 1, &mut rng)
                .unwrap();
        }
        let ids: heapless::Vec<NodeId, 3> = t.children_of(e).map(|(id, _)| id).collect();
        assert_eq!(ids.len(), 3);
        for (i, &id) in ids.iter().enumerate() {
            let n = t.node_mut(id).unwrap();
            n.visits = 3 + i as u32;
            n.value_sum = 2.0 * (i as f32 + 1.0);
        }
        t.edge_mut(e).unwrap().visits = 4;
        t.edge_mut(e).unwrap().reward_sum = 6.0;
        let want = {
            let mut u = t.clone();
            Branching::<Three>::update_q(&ShmBranching, &mut u, e, 5.0, 0.5);
            u.edge(e).q
        };
        for got in [
            {
                let mut u = t.clone();
                Branching::<Three>::update_q(&ContinueDescent(ShmBranching), &mut u, e, 5.0, 0.5);
                u.edge(e).q
            },
            {
                let mut u = t.clone();
                Branching::<Three>::update_q(&ParticleDescent(ShmBranching), &mut u, e, 5.0, 0.5);
                u.edge(e).q
            },
        ] {
            assert_eq!(got, want);
        }
        assert_ne!(want, 0.0);
        let inner = ShmBranching.observed_child(&t, &Three, e, 1, &0, &0);
        assert!(inner.is_some());
        assert_eq!(
            ContinueDescent(ShmBranching).observed_child(&t, &Three, e, 1, &0, &0),
            inner
        );
        assert_eq!(
            ParticleDescent(ShmBranching).observed_child(&t, &Three, e, 1, &0, &0),
            inner
        );
    }
}
