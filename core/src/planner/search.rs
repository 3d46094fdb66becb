//! The search loop both planners share.
//!
//! One simulation (TreeSearch of Algorithm 1, unrolled into a loop so the stack use is fixed):
//!
//! 1. sample s from the root belief;
//! 2. at a node: stop if the depth budget is spent or s is terminal; otherwise select an action
//!    (UCB1 over the node's edges, trying a new action when action widening allows);
//! 3. (s', r) ~ G(s, a); the [`Branching`] rule picks the child of (node, a) for this
//!    transition, creating children and depositing s' in their particle beliefs;
//! 4. if the child is new (or the arena is full) the simulation ends with a rollout from s';
//!    otherwise the descent continues from the state the branching rule gives (the transitioned
//!    state for SHM, a draw from the child's weighted particles for POMCPOW);
//! 5. back up: returns G = r + γ·G along the path, and each edge's Q is updated by the branching
//!    rule (a running mean for POMCPOW, R̄ + γ Σᵢ p̄ᵢ V(childᵢ) for SHM).
//!
//! Algorithm 1 recurses into *every* branch ỹᵢ with P > ε at each step. That makes the work of a
//! simulation exponential in depth. Here a simulation descends into one branch drawn with
//! probability P(ỹᵢ | o_exp, s', a), while the backup keeps the paper's weighted sum over all
//! branches (see [`super::shm`]); this is the same estimator in expectation and keeps the work of
//! a simulation linear in depth, which is what lets the per-step work have a declared bound.

use super::arena::{ArenaError, Edge, EdgeId, NodeId, Tree};
use super::budget::{Budget, StopReason, Ticks};
use super::config::{widening_limit, ConfigError, SearchConfig};
use crate::belief::Belief;
use crate::problem::{all_actions, Action, ConstInit, Problem, MAX_ACTIONS, MAX_INFERRED};
use crate::rng::below;
use rand_core::RngCore;

/// Deepest path the search records (the depth budget is clamped to it).
pub const MAX_SEARCH_DEPTH: usize = 128;

/// How a planner turns an (action, observation) step into a child node: the one place where the
/// SHM planner and POMCPOW differ.
pub trait Branching<P: Problem> {
    /// What each node remembers for this rule (the observation for POMCPOW, nothing for SHM).
    type Payload: ConstInit;

    /// Picks (creating if needed) the child of `edge` for the transition to the state `s`
    /// holds, and deposits it into the children's beliefs. Returns the child and whether it is
    /// new, and leaves in `s` the state as deposited in that child (with the observation folded
    /// in, see [`Problem::observe_into_state`]), from which a rollout starts. On an error `s` is
    /// unchanged.
    ///
    /// In place rather than returned: the search loop runs this once per simulation step, and
    /// a state moved through the `Result` costs copies (and on x86 a stalled store) that the
    /// loop's profile showed.
    #[allow(clippy::too_many_arguments)]
    fn branch<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, Self::Payload, N, E, PT>,
        problem: &P,
        cfg: &SearchConfig,
        edge: EdgeId,
        s: &mut P::State,
        a: Action,
        rng: &mut R,
    ) -> Result<(NodeId, bool), ArenaError>;

    /// The state the descent continues from at an existing `child`, given the state `deposited`
    /// that the transition brought there.
    fn next_state<R: RngCore, const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &Tree<P::State, Self::Payload, N, E, PT>,
        child: NodeId,
        deposited: P::State,
        rng: &mut R,
    ) -> P::State;

    /// The child of `edge` (the real action `a`) that the real observation `o` leads to, for
    /// tree reuse: the branch of the inferred ỹ of `o` for SHM, the nearest observation node for
    /// POMCPOW. `s_next` is a state of the updated belief. `None` when no child matches.
    #[allow(clippy::too_many_arguments)]
    fn observed_child<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &Tree<P::State, Self::Payload, N, E, PT>,
        problem: &P,
        edge: EdgeId,
        a: Action,
        o: &P::Obs,
        s_next: &P::State,
    ) -> Option<NodeId>;

    /// Recomputes Q(b, a) of `edge` after a backup that carried return `g` through it.
    fn update_q<const N: usize, const E: usize, const PT: usize>(
        &self,
        tree: &mut Tree<P::State, Self::Payload, N, E, PT>,
        edge: EdgeId,
        g: f32,
        gamma: f32,
    );
}

/// What one search found: the best root action with its Q value, if any simulation reached
/// an action, and what the search cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SearchOutcome {
    /// argmax_a Q(b, a) at the root and its Q, or `None` when no simulation reached an action
    /// (zero budget, zero depth, a passed deadline or a terminal root).
    pub(crate) best: Option<(Action, f32)>,
    /// Statistics of the search.
    pub(crate) stats: SearchStats,
}

/// Counters of one planning step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SearchStats {
    /// Simulations run.
    pub simulations: u32,
    /// Generative steps taken (tree plus rollouts): the unit of per-step work.
    pub transitions: u32,
    /// Nodes in the tree at the end.
    pub nodes: u32,
    /// Edges in the tree at the end.
    pub edges: u32,
    /// Particles deposited in the tree.
    pub particles: u32,
    /// Simulations inherited from the previous step's tree (the visits of the reused root);
    /// not counted in `simulations`, which are this step's own.
    pub reused: u32,
    /// Deepest tree depth a simulation reached.
    pub max_depth: u16,
    /// Times a pool was full and the search fell back to a rollout (or skipped a deposit).
    pub arena_full: u32,
    /// Sensing edges visited at least once.
    pub sensing_edges: u32,
    /// Children under those sensing edges (mean branches = this / `sensing_edges`).
    pub sensing_children: u32,
    /// Why the search stopped.
    pub stop: StopReason,
    /// The most ticks of the caller's counter one simulation took (instructions on the
    /// firmware; 0 with [`super::NoTicks`]): the per-simulation maximum of the worst-case
    /// bound in `docs/firmware.md`.
    pub sim_ticks_max: u64,
    /// Ticks from the first simulation's start to the last one's end; the rest of a
    /// decision's ticks are its per-step overhead (seals, clearing the tree, choosing).
    pub search_ticks: u64,
}

/// Why a planning step was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum PlanError {
    /// The search configuration is invalid.
    Config(ConfigError),
    /// The belief is empty.
    EmptyBelief,
    /// The scenario declares more actions or inferred properties than the planner supports,
    /// or none.
    BadProblem,
    /// The arena cannot even hold the root.
    NoRoom,
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Config(e) => write!(f, "bad search configuration: {e}"),
            Self::EmptyBelief => f.write_str("belief is empty"),
            Self::BadProblem => f.write_str("scenario action or property count out of range"),
            Self::NoRoom => f.write_str("arena cannot hold the root node"),
        }
    }
}

impl core::error::Error for PlanError {}

#[derive(Clone, Copy)]
struct PathStep {
    node: NodeId,
    edge: EdgeId,
    reward: f32,
}

/// Runs one planning step from `belief` and returns the best root action.
///
/// `tree` is the caller's storage; it is cleared first, unless `keep` is set and it holds a
/// root (node 0) for `belief`: the tree re-rooted after the last step
/// ([`Tree::reroot`]), which the search then extends. The work is bounded by `budget`
/// (see [`super::budget`]). Crate-private: the one caller outside the planner's own tests is
/// [`crate::agent::Agent::decide`], which owns every argument.
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan<P, B, L, R, T, const N: usize, const E: usize, const PT: usize>(
    problem: &P,
    branching: &B,
    tree: &mut Tree<P::State, B::Payload, N, E, PT>,
    belief: &L,
    cfg: &SearchConfig,
    budget: &Budget,
    rng: &mut R,
    ticks: &mut T,
    keep: bool,
) -> Result<SearchOutcome, PlanError>
where
    P: Problem,
    B: Branching<P>,
    L: Belief<P>,
    R: RngCore,
    T: Ticks,
{
    cfg.validate().map_err(PlanError::Config)?;
    let na = problem.num_actions();
    if na == 0 || na > MAX_ACTIONS {
        return Err(PlanError::BadProblem);
    }
    if Belief::is_empty(belief) {
        return Err(PlanError::EmptyBelief);
    }
    let mut stats = SearchStats::default();
    let root = if keep && tree.nodes_used() > 0 {
        tree.set_node_limit(budget.max_nodes);
        stats.reused = tree.node(NodeId(0)).visits;
        NodeId(0)
    } else {
        tree.clear(budget.max_nodes);
        tree.add_node(0, B::Payload::INIT)
            .map_err(|_| PlanError::NoRoom)?
    };
    let gamma = problem.discount();
    let max_depth = usize::from(budget.max_depth).min(MAX_SEARCH_DEPTH);
    let mut path = [PathStep {
        node: root,
        edge: EdgeId(0),
        reward: 0.0,
    }; MAX_SEARCH_DEPTH];

    let mut all_terminal = true;
    // One tick reading per simulation: the deadline check and the per-simulation cost.
    let t_start = ticks.now();
    let mut t_prev = t_start;
    for _ in 0..budget.max_simulations {
        let now = ticks.now();
        stats.sim_ticks_max = stats.sim_ticks_max.max(now.saturating_sub(t_prev));
        t_prev = now;
        if stats.transitions.saturating_add(max_depth as u32) > budget.max_transitions {
            stats.stop = StopReason::Transitions;
            break;
        }
        if let Some(deadline) = budget.deadline {
            if now >= deadline {
                stats.stop = StopReason::Deadline;
                break;
            }
        }
        let Some(mut s) = belief.draw(problem, rng) else {
            return Err(PlanError::EmptyBelief);
        };
        if problem.is_terminal(&s) {
            stats.simulations += 1;
            continue;
        }
        all_terminal = false;
        let mut node = root;
        let mut len = 0usize;
        let mut leaf_node: Option<NodeId> = None;
        let mut leaf_value = 0.0f32;
        loop {
            if len >= max_depth || problem.is_terminal(&s) {
                leaf_node = Some(node);
                break;
            }
            let Some(edge) = select_action(tree, problem, cfg, node, &s, rng, &mut stats) else {
                // No edge could be stored: finish with a rollout from here.
                leaf_value = rollout(problem, &s, max_depth - len, rng, &mut stats);
                leaf_node = Some(node);
                break;
            };
            let a = tree.edge(edge).action;
            let mut step = problem.step(&s, a, rng);
            stats.transitions += 1;
            if let Some(p) = path.get_mut(len) {
                *p = PathStep {
                    node,
                    edge,
                    reward: step.reward,
                };
            }
            len += 1;
            // On success `step.state` is the state as deposited in the child.
            match branching.branch(tree, problem, cfg, edge, &mut step.state, a, rng) {
                Ok((child, is_new)) => {
                    if is_new {
                        leaf_value =
                            rollout(problem, &step.state, max_depth - len, rng, &mut stats);
                        leaf_node = Some(child);
                        break;
                    }
                    s = branching.next_state(tree, child, step.state, rng);
                    node = child;
                }
                Err(_) => {
                    stats.arena_full += 1;
                    leaf_value = rollout(problem, &step.state, max_depth - len, rng, &mut stats);
                    break;
                }
            }
        }
        stats.max_depth = stats.max_depth.max(len as u16);
        // Backup.
        let mut g = leaf_value;
        if let Some(leaf) = leaf_node {
            if let Some(n) = tree.node_mut(leaf) {
                n.visits += 1;
                n.value_sum += g;
            }
        }
        for p in path.iter().take(len).rev() {
            g = p.reward + gamma * g;
            if let Some(e) = tree.edge_mut(p.edge) {
                e.visits += 1;
                e.reward_sum += p.reward;
            }
            if let Some(n) = tree.node_mut(p.node) {
                n.visits += 1;
                n.value_sum += g;
            }
            branching.update_q(tree, p.edge, g, gamma);
        }
        stats.simulations += 1;
    }
    let t_end = ticks.now();
    stats.sim_ticks_max = stats.sim_ticks_max.max(t_end.saturating_sub(t_prev));
    stats.search_ticks = t_end.saturating_sub(t_start);
    if all_terminal && stats.simulations > 0 {
        stats.stop = StopReason::Terminal;
    }

    stats.nodes = tree.nodes_used();
    stats.edges = tree.edges_used();
    stats.particles = tree.particles_used();
    for i in 0..tree.edges_used() {
        let e = tree.edge(EdgeId(i));
        if e.visits > 0 && problem.is_sensing(e.action) {
            stats.sensing_edges += 1;
            stats.sensing_children += u32::from(e.num_children);
        }
    }

    let best = tree.edges_of(root).filter(|(_, e)| e.visits > 0).fold(
        None::<(Action, f32, u32)>,
        |acc, (_, e)| match acc {
            Some((_, q, v)) if q > e.q || (q == e.q && v >= e.visits) => acc,
            _ => Some((e.action, e.q, e.visits)),
        },
    );
    Ok(SearchOutcome {
        best: best.map(|(a, q, _)| (a, q)),
        stats,
    })
}

/// UCB1 with action progressive widening. Returns `None` only when a new edge was needed and
/// the edge pool is full and the node has no edge at all.
fn select_action<P, X, R, const N: usize, const E: usize, const PT: usize>(
    tree: &mut Tree<P::State, X, N, E, PT>,
    problem: &P,
    cfg: &SearchConfig,
    node: NodeId,
    s: &P::State,
    rng: &mut R,
    stats: &mut SearchStats,
) -> Option<EdgeId>
where
    P: Problem,
    X: ConstInit,
    R: RngCore,
{
    let na = problem.num_actions().min(MAX_ACTIONS);
    let n = tree.node(node);
    let allowed = widening_limit(cfg.k_a, cfg.alpha_a, n.visits.saturating_add(1)).min(na as u32);
    let all_mask = all_actions(na);
    let legal = match problem.legal_actions(s) & all_mask {
        0 => all_mask,
        m => m,
    };
    // The scenario's preferred actions, if any is legal (none: the plain UCB1, unchanged).
    let prior = problem.action_prior(s);
    let preferred = if prior.visits.is_finite() && prior.visits >= 0.0 && prior.value.is_finite() {
        prior.mask & legal
    } else {
        0
    };
    // An exclusive prior binds until the node has `unprune_at` visits (progressive
    // un-pruning); from then on every legal action is a candidate.
    let candidates = if preferred != 0 && prior.exclusive && n.visits < prior.unprune_at {
        preferred
    } else {
        legal
    };
    let allowed = allowed.min(candidates.count_ones());
    let untried = candidates & !n.tried;
    if u32::from(n.num_edges) < allowed && untried != 0 {
        // Preferred actions first; among them the rollout policy's action (domain knowledge),
        // else a random untried one.
        let pool = match untried & preferred {
            0 => untried,
            p => p,
        };
        let pref = problem.rollout_action(s, rng);
        let a = if usize::from(pref) < na && pool & (1u32 << pref) != 0 {
            pref
        } else {
            let k = below(rng, pool.count_ones() as usize);
            nth_set_bit(pool, k)
        };
        match tree.add_edge(node, a) {
            Ok(e) => return Some(e),
            Err(_) => stats.arena_full += 1,
        }
    }
    let parent_visits = tree.node(node).visits.max(1) as f32;
    let log_n = libm::logf(parent_visits);
    let ucb = |e: &Edge| {
        if e.visits == 0 {
            f32::INFINITY
        } else {
            e.q + cfg.ucb_c * libm::sqrtf(log_n / e.visits as f32)
        }
    };
    // The actions whose pseudo-visits join the UCB1 score. With none (no prior, or a prior
    // without pseudo-visits) the loop is the plain UCB1's, without a per-edge test.
    let steered = if prior.visits > 0.0 { preferred } else { 0 };
    if steered == 0 {
        return best_edge(tree, node, ucb);
    }
    best_edge(tree, node, |e| {
        if steered & (1u32 << (e.action & 31)) != 0 {
            // A preferred action: its pseudo-visits join its own in the mean and the bonus.
            let n = e.visits as f32 + prior.visits;
            (e.q * e.visits as f32 + prior.value * prior.visits) / n
                + cfg.ucb_c * libm::sqrtf(log_n / n)
        } else {
            ucb(e)
        }
    })
}

/// The edge of `node` with the highest `score`, the first on a tie.
// `!(best >= s)` is meant: unlike `best < s` it is true for a NaN on either side.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
#[inline(always)]
fn best_edge<S, X, F, const N: usize, const E: usize, const PT: usize>(
    tree: &Tree<S, X, N, E, PT>,
    node: NodeId,
    score: F,
) -> Option<EdgeId>
where
    S: ConstInit,
    X: ConstInit,
    F: Fn(&Edge) -> f32,
{
    // The first edge seeds the best; a later one replaces it unless the best is at least as
    // high (so a NaN score replaces and is replaced, as an `Option` fold would have it), in
    // a loop without a per-edge `Option` test.
    let mut edges = tree.edges_of(node);
    let (mut best_id, first) = edges.next()?;
    let mut best = score(first);
    for (id, e) in edges {
        let s = score(e);
        if !(best >= s) {
            best = s;
            best_id = id;
        }
    }
    Some(best_id)
}

fn nth_set_bit(mask: u32, k: usize) -> Action {
    let mut m = mask;
    for _ in 0..k {
        m &= m.wrapping_sub(1);
    }
    m.trailing_zeros().min(31) as Action
}

/// Rollout value from `s` for at most `steps` steps with the scenario's rollout policy
/// ([`Problem::rollout`]); its steps are counted in `stats.transitions`.
pub fn rollout<P: Problem, R: RngCore>(
    problem: &P,
    s: &P::State,
    steps: usize,
    rng: &mut R,
    stats: &mut SearchStats,
) -> f32 {
    let (g, taken) = problem.rollout(s, steps, rng);
    stats.transitions = stats.transitions.saturating_add(taken);
    g
}

/// Sanitised branch probabilities for `a` at `s_next`: writes P(ỹ | o_exp, s', a) to `out` and
/// returns how many entries are meaningful. Non-finite or negative entries become 0; an all-zero
/// vector becomes a single certain branch 0.
pub(crate) fn clean_probs(out: &mut [f32; MAX_INFERRED], k: usize) -> usize {
    let k = k.clamp(1, MAX_INFERRED);
    let mut total = 0.0;
    for p in out.iter_mut().take(k) {
        if !p.is_finite() || *p < 0.0 {
            *p = 0.0;
        }
        total += *p;
    }
    if total > 0.0 {
        for p in out.iter_mut().take(k) {
            *p /= total;
        }
    } else {
        out[0] = 1.0;
    }
    k
}

#[cfg(test)]
mod tests;
