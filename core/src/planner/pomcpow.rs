//! The continuous-observation baseline: POMCPOW (Sunberg & Kochenderfer, 2018).
//!
//! For a transition (s, a) → s' at a node b, with N(b, a) visits of the edge:
//! * if the edge has at most k_o · N(b, a)^α_o children, o ~ Z(· | s', a) is sampled and becomes
//!   a new child (or joins an existing child holding the identical observation, which is how
//!   discrete sensors merge);
//! * otherwise an existing child is chosen with probability proportional to how often it was
//!   chosen before;
//! * s' is deposited in the chosen child with weight Z(o_child | s', a), so each observation
//!   node holds a likelihood-weighted particle belief, and the descent continues from a state
//!   drawn from that belief.
//!
//! Q(b, a) is the running mean of the returns through the edge. Non-sensing actions return the
//! null observation and so always have one child. Everything else (action selection, budget,
//! rollout, arena) is the shared search loop: the two planners differ only here.
//!
//! Memory: every node stores its raw observation, so the POMCPOW tree is the arena with an
//! observation payload: [`PomcpowTree`].

use super::arena::{ArenaError, EdgeId, NodeId, Tree};
use super::config::{widening_limit, SearchConfig};
use super::search::Branching;
use crate::problem::{Action, Problem};
use crate::rng::uniform01;
use rand_core::RngCore;

/// The arena POMCPOW uses: each node stores its observation.
pub type PomcpowTree<S, O, const N: usize, const E: usize, const PT: usize> = Tree<S, O, N, E, PT>;

/// The POMCPOW observation branching rule. Widening parameters are in [`SearchConfig`].
#[derive(Clone, Copy, Debug, Default)]
pub struct ContinuousBranching;

impl<P: Problem> Branching<P> for ContinuousBranching {
    type Payload = P::Obs;

    fn branch<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, P::Obs, N, E, PT>,
        problem: &P,
        cfg: &SearchConfig,
        edge: EdgeId,
        s: &mut P::State,
        a: Action,
        rng: &mut R,
    ) -> Result<(NodeId, bool), ArenaError> {
        let e = *tree.edge(edge);
        let sensing = problem.is_sensing(a);
        let limit = if sensing {
            widening_limit(cfg.k_o, cfg.alpha_o, e.visits + 1)
        } else {
            1
        };
        let (child, is_new) = if u32::from(e.num_children) < limit {
            let o = if sensing {
                problem.sample_observation(s, a, rng)
            } else {
                problem.null_observation()
            };
            let existing = tree
                .children_of(edge)
                .find(|(id, _)| tree.payload(*id).is_some_and(|x| *x == o))
                .map(|(id, _)| id);
            match existing {
                Some(c) => (c, false),
                None => {
                    let c = tree.add_node(e.num_children, o)?;
                    tree.link_child(edge, c);
                    (c, true)
                }
            }
        } else {
            // Choose an existing observation in proportion to its selection count.
            let total: f32 = tree.children_of(edge).map(|(_, c)| c.branch_weight).sum();
            let u = uniform01(rng) * total;
            let mut acc = 0.0f32;
            let mut pick = None;
            for (id, c) in tree.children_of(edge) {
                acc += c.branch_weight;
                pick = Some(id);
                if u < acc {
                    break;
                }
            }
            (pick.ok_or(ArenaError::Nodes)?, false)
        };
        if let Some(n) = tree.node_mut(child) {
            n.branch_weight += 1.0;
        }
        // The likelihood of the transition's state, then the observation folded into it.
        let log_w = match (sensing, tree.payload(child)) {
            (true, Some(o)) => {
                let log_w = problem.observation_log_likelihood(o, s, a);
                problem.observe_into_state(s, a, o);
                log_w
            }
            _ => 0.0,
        };
        // A full particle pool only stops the child's belief from growing.
        let _ = tree.add_particle(child, *s, log_w, cfg.max_node_particles);
        Ok((child, is_new))
    }

    fn next_state<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &Tree<P::State, P::Obs, N, E, PT>,
        child: NodeId,
        deposited: P::State,
        rng: &mut R,
    ) -> P::State {
        // POMCPOW: s' is drawn from the observation node's likelihood-weighted belief.
        tree.sample_particle(child, uniform01(rng))
            .unwrap_or(deposited)
    }

    fn observed_child<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &Tree<P::State, P::Obs, N, E, PT>,
        problem: &P,
        edge: EdgeId,
        a: Action,
        o: &P::Obs,
        _s_next: &P::State,
    ) -> Option<NodeId> {
        let mut best: Option<(NodeId, f32)> = None;
        for (id, _) in tree.children_of(edge) {
            let Some(x) = tree.payload(id) else { continue };
            let d = problem.observation_distance(a, x, o);
            if d.is_finite() && best.is_none_or(|(_, b)| d < b) {
                best = Some((id, d));
            }
        }
        best.map(|(id, _)| id)
    }

    fn update_q<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, P::Obs, N, E, PT>,
        edge: EdgeId,
        g: f32,
        _gamma: f32,
    ) {
        if let Some(e) = tree.edge_mut(edge) {
            if e.visits > 0 {
                e.q += (g - e.q) / e.visits as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests;
