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
        s_next: &P::State,
        a: Action,
        rng: &mut R,
    ) -> Result<(NodeId, bool, P::State), ArenaError> {
        let mut p = [0.0f32; MAX_INFERRED];
        let k = if problem.is_sensing(a) {
            problem.expected_inferred_posterior(s_next, a, &mut p);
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
        let mut chosen: Option<(NodeId, bool, P::State)> = None;
        let mut last_kept: Option<(NodeId, bool, P::State)> = None;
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
            let mut deposited = *s_next;
            if problem.is_sensing(a) {
                problem.infer_into_state(&mut deposited, a, i);
            }
            acc += p[i];
            if chosen.is_none() && u < acc {
                chosen = Some((child, is_new, deposited));
            }
            last_kept = Some((child, is_new, deposited));
        }
        chosen.or(last_kept).ok_or(ArenaError::Nodes)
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
