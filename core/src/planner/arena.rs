//! Fixed-capacity storage for a search tree: belief nodes, action edges and weighted particles,
//! linked by `u32` index handles.
//!
//! The caller owns a [`Tree`] (a `static` on firmware, a `Box` on the host) and lends it to a
//! planner for one step; the planner clears it at the start of every step. Nothing here
//! allocates, and running out of any pool is an `Err(ArenaError)` that the search turns into a rollout
//! (it is counted in [`super::SearchStats`]).
//!
//! * A **node** is a belief node: the root, or the child reached through (action, branch key).
//!   Its belief is the linked list of weighted particles that simulations deposited there.
//! * An **edge** is an action tried at a node, with its visit count and value.
//! * A **particle** is a state with a log-weight; log-space keeps 50-dimensional likelihoods
//!   from underflowing.
//! * The per-node **payload** `X` holds what a branching rule needs to remember about a child: the
//!   raw observation for POMCPOW, nothing (`()`) for the SHM planner.

use crate::problem::{Action, ConstInit};

mod reroot;
mod reroot_into;
pub use reroot::Reroot;

/// The "no index" marker of the linked lists.
pub const NIL: u32 = u32::MAX;

/// A handle to a node of a [`Tree`]: opaque, made only by the tree, valid until it is cleared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeId(pub(crate) u32);

impl NodeId {
    /// The root of every search: slot 0.
    pub const ROOT: Self = Self(0);

    /// The node's slot index (for inspection and traces).
    pub const fn index(self) -> u32 {
        self.0
    }
}

/// A handle to an edge of a [`Tree`]: opaque, made only by the tree, valid until it is cleared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EdgeId(pub(crate) u32);

impl EdgeId {
    /// The edge's slot index (for inspection and traces).
    pub const fn index(self) -> u32 {
        self.0
    }
}

/// Why the tree refused to grow.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ArenaError {
    /// No node slot left (or the budget's node limit reached).
    Nodes,
    /// No edge slot left.
    Edges,
    /// No particle slot left.
    Particles,
    /// The handle names no live node (stale after a clear, or from another tree).
    StaleHandle,
}

/// A belief node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Simulations that passed through this node.
    pub visits: u32,
    /// Sum of the discounted returns observed from this node (its value is the mean).
    pub value_sum: f32,
    /// First edge of this node's edge list.
    pub first_edge: u32,
    /// Bit `a` is set when action `a` has an edge here.
    pub tried: u32,
    /// Number of edges.
    pub num_edges: u8,
    /// Branch key under the parent edge (ỹ index for SHM, child ordinal for POMCPOW).
    pub key: u16,
    /// Next child of the same parent edge.
    pub next_sibling: u32,
    /// Accumulated branch weight Σ P(ỹ | o_exp, s', a) over simulations through the parent edge
    /// (SHM), or the number of times this observation was selected (POMCPOW).
    pub branch_weight: f32,
    /// Head of the particle list.
    pub particles: u32,
    /// Number of particles in the list.
    pub num_particles: u32,
    /// Log-weight of the node's first particle: stored weights are exp(log_w − log_w_ref).
    pub log_w_ref: f32,
    /// Σ of the stored (linear, relative) particle weights.
    pub weight_sum: f32,
}

impl Node {
    /// The content of a slot that was never allocated: all zero bytes, so that a `static` tree
    /// lands in `.bss` (no flash image, no copy at boot). Nothing reads it: [`Tree::node`]
    /// answers [`Self::EMPTY`] for every unallocated handle, and an allocation writes a whole
    /// `EMPTY` record.
    const UNUSED: Self = Self {
        visits: 0,
        value_sum: 0.0,
        first_edge: 0,
        tried: 0,
        num_edges: 0,
        key: 0,
        next_sibling: 0,
        branch_weight: 0.0,
        particles: 0,
        num_particles: 0,
        log_w_ref: 0.0,
        weight_sum: 0.0,
    };

    /// A freshly allocated node: no edges, children or particles yet.
    const EMPTY: Self = Self {
        first_edge: NIL,
        next_sibling: NIL,
        particles: NIL,
        ..Self::UNUSED
    };

    /// Mean return from this node (0 before any visit).
    pub fn value(&self) -> f32 {
        if self.visits == 0 {
            0.0
        } else {
            self.value_sum / self.visits as f32
        }
    }
}

/// An action edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// The action.
    pub action: Action,
    /// Simulations through this edge.
    pub visits: u32,
    /// Q(b, a).
    pub q: f32,
    /// Sum of immediate rewards (their mean is R̄(b, a)).
    pub reward_sum: f32,
    /// Head of the child list.
    pub first_child: u32,
    /// Number of children.
    pub num_children: u16,
    /// Next edge of the same node.
    pub next: u32,
}

impl Edge {
    /// A never-allocated slot: all zero bytes (see [`Node::UNUSED`]).
    const UNUSED: Self = Self {
        action: 0,
        visits: 0,
        q: 0.0,
        reward_sum: 0.0,
        first_child: 0,
        num_children: 0,
        next: 0,
    };

    /// A freshly allocated edge: no children, end of its node's list.
    const EMPTY: Self = Self {
        first_child: NIL,
        next: NIL,
        ..Self::UNUSED
    };
}

/// A weighted particle in a node's list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Particle<S> {
    /// The state.
    pub state: S,
    /// Its weight relative to the node's first particle, exp(log_w − log_w_ref), clamped.
    pub w: f32,
    /// Next particle of the same node.
    pub next: u32,
}

/// Storage for one search tree. `NODES`, `EDGES` and `PARTICLES` are the pool capacities; `X` is
/// the per-node payload of the branching rule.
#[derive(Clone, Debug)]
pub struct Tree<S, X, const NODES: usize, const EDGES: usize, const PARTICLES: usize> {
    nodes: [Node; NODES],
    payload: [X; NODES],
    edges: [Edge; EDGES],
    particles: [Particle<S>; PARTICLES],
    num_nodes: u32,
    num_edges: u32,
    num_particles: u32,
    /// `NODES` − the node limit of this search: stored as the complement so that a new tree is
    /// all zero bytes (see [`Node::UNUSED`]) and still allows every node.
    nodes_withheld: u32,
}

impl<
        S: ConstInit,
        X: ConstInit,
        const NODES: usize,
        const EDGES: usize,
        const PARTICLES: usize,
    > Default for Tree<S, X, NODES, EDGES, PARTICLES>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<
        S: ConstInit,
        X: ConstInit,
        const NODES: usize,
        const EDGES: usize,
        const PARTICLES: usize,
    > Tree<S, X, NODES, EDGES, PARTICLES>
{
    const CHECK: () = {
        assert!(NODES >= 1 && NODES < NIL as usize, "NODES out of range");
        assert!(EDGES >= 1 && EDGES < NIL as usize, "EDGES out of range");
        assert!(PARTICLES < NIL as usize, "PARTICLES out of range");
    };

    /// An empty tree; `const`, so it can initialise a `static`. Apart from the payloads and
    /// particle states (`X::INIT`, `S::INIT`) it is all zero bytes, so a `static` tree whose
    /// payload and state placeholders are zero too costs no flash.
    pub const fn new() -> Self {
        let () = Self::CHECK;
        Self {
            nodes: [Node::UNUSED; NODES],
            payload: [X::INIT; NODES],
            edges: [Edge::UNUSED; EDGES],
            particles: [Particle {
                state: S::INIT,
                w: 0.0,
                next: 0,
            }; PARTICLES],
            num_nodes: 0,
            num_edges: 0,
            num_particles: 0,
            nodes_withheld: 0,
        }
    }

    /// Empties the tree and sets the node limit (at most `NODES`) for the coming search.
    pub fn clear(&mut self, node_limit: u32) {
        self.num_nodes = 0;
        self.num_edges = 0;
        self.num_particles = 0;
        self.nodes_withheld = NODES as u32 - node_limit.min(NODES as u32);
    }

    /// Sets the node limit (at most `NODES`) for the coming search and keeps the tree: the
    /// start of a search that reuses the tree of the last step (see [`Self::reroot`]).
    pub fn set_node_limit(&mut self, node_limit: u32) {
        self.nodes_withheld = NODES as u32 - node_limit.min(NODES as u32);
    }

    /// The node limit of the current search (at most `NODES`).
    pub fn node_limit(&self) -> u32 {
        (NODES as u32).saturating_sub(self.nodes_withheld)
    }

    /// Nodes in use.
    pub fn nodes_used(&self) -> u32 {
        self.num_nodes
    }

    /// Edges in use.
    pub fn edges_used(&self) -> u32 {
        self.num_edges
    }

    /// Particles in use.
    pub fn particles_used(&self) -> u32 {
        self.num_particles
    }

    /// Adds a fresh node with the given branch key and payload.
    pub fn add_node(&mut self, key: u16, payload: X) -> Result<NodeId, ArenaError> {
        let id = self.num_nodes;
        if id >= self.node_limit() {
            return Err(ArenaError::Nodes);
        }
        let (Some(n), Some(p)) = (
            self.nodes.get_mut(id as usize),
            self.payload.get_mut(id as usize),
        ) else {
            return Err(ArenaError::Nodes);
        };
        *n = Node { key, ..Node::EMPTY };
        *p = payload;
        self.num_nodes += 1;
        Ok(NodeId(id))
    }

    /// The node behind a handle (a fresh placeholder for a stale handle, never a panic).
    pub fn node(&self, id: NodeId) -> &Node {
        if id.0 < self.num_nodes {
            self.nodes.get(id.0 as usize).unwrap_or(&Node::EMPTY)
        } else {
            &Node::EMPTY
        }
    }

    /// Mutable access to a node; `None` for a stale handle.
    pub fn node_mut(&mut self, id: NodeId) -> Option<&mut Node> {
        if id.0 < self.num_nodes {
            self.nodes.get_mut(id.0 as usize)
        } else {
            None
        }
    }

    /// A node's payload.
    pub fn payload(&self, id: NodeId) -> Option<&X> {
        if id.0 < self.num_nodes {
            self.payload.get(id.0 as usize)
        } else {
            None
        }
    }

    /// The edge behind a handle (a fresh placeholder for a stale handle).
    pub fn edge(&self, id: EdgeId) -> &Edge {
        if id.0 < self.num_edges {
            self.edges.get(id.0 as usize).unwrap_or(&Edge::EMPTY)
        } else {
            &Edge::EMPTY
        }
    }

    /// Mutable access to an edge; `None` for a stale handle.
    pub fn edge_mut(&mut self, id: EdgeId) -> Option<&mut Edge> {
        if id.0 < self.num_edges {
            self.edges.get_mut(id.0 as usize)
        } else {
            None
        }
    }

    /// Adds an edge for action `a` at `node` (prepended to the node's list).
    pub fn add_edge(&mut self, node: NodeId, a: Action) -> Result<EdgeId, ArenaError> {
        let id = self.num_edges;
        if id as usize >= EDGES {
            return Err(ArenaError::Edges);
        }
        let Some(n) = self.node_mut(node) else {
            return Err(ArenaError::StaleHandle);
        };
        let next = n.first_edge;
        n.first_edge = id;
        n.num_edges = n.num_edges.saturating_add(1);
        n.tried |= 1u32.checked_shl(u32::from(a)).unwrap_or(0);
        if let Some(e) = self.edges.get_mut(id as usize) {
            *e = Edge {
                action: a,
                next,
                ..Edge::EMPTY
            };
        }
        self.num_edges += 1;
        Ok(EdgeId(id))
    }

    /// Iterates over a node's edges.
    pub fn edges_of(&self, node: NodeId) -> EdgeIter<'_> {
        EdgeIter {
            edges: &self.edges[..(self.num_edges as usize).min(EDGES)],
            cur: self.node(node).first_edge,
        }
    }

    /// Links `child` as a child of `edge`.
    pub fn link_child(&mut self, edge: EdgeId, child: NodeId) {
        let head = self.edge(edge).first_child;
        if let Some(c) = self.node_mut(child) {
            c.next_sibling = head;
        }
        if let Some(e) = self.edge_mut(edge) {
            e.first_child = child.0;
            e.num_children = e.num_children.saturating_add(1);
        }
    }

    /// Iterates over an edge's children.
    pub fn children_of(&self, edge: EdgeId) -> ChildIter<'_> {
        ChildIter {
            nodes: &self.nodes[..(self.num_nodes as usize).min(NODES)],
            cur: self.edge(edge).first_child,
        }
    }

    /// The child of `edge` with branch key `key`, if any.
    pub fn find_child(&self, edge: EdgeId, key: u16) -> Option<NodeId> {
        self.children_of(edge)
            .find(|(_, n)| n.key == key)
            .map(|(id, _)| id)
    }

    /// Deposits a particle with log-weight `log_w` in a node's belief, unless the node already
    /// holds `cap` particles (a bound on the per-visit sampling work; the node's belief is then
    /// the first `cap` deposits).
    ///
    /// Weights are stored linearly relative to the node's first particle, so sampling needs no
    /// `exp`: the first deposit is the state that generated the node's observation and is a
    /// typical member, so later weights rarely leave f32 range; a weight that would overflow is
    /// clamped to [`MAX_REL_WEIGHT`] (it still dominates), one that underflows becomes 0.
    pub fn add_particle(
        &mut self,
        node: NodeId,
        state: S,
        log_w: f32,
        cap: u32,
    ) -> Result<(), ArenaError> {
        let id = self.num_particles;
        let Some(n) = self
            .nodes
            .get_mut(node.0 as usize)
            .filter(|_| node.0 < self.num_nodes)
        else {
            return Err(ArenaError::StaleHandle);
        };
        if !log_w.is_finite() || n.num_particles >= cap {
            // A zero-weight particle changes nothing; a full node stops growing.
            return Ok(());
        }
        if id as usize >= PARTICLES {
            return Err(ArenaError::Particles);
        }
        if n.num_particles == 0 {
            n.log_w_ref = log_w;
        }
        let w = libm::expf(log_w - n.log_w_ref).min(MAX_REL_WEIGHT);
        let next = n.particles;
        n.particles = id;
        n.num_particles += 1;
        n.weight_sum += w;
        if let Some(p) = self.particles.get_mut(id as usize) {
            *p = Particle { state, w, next };
        }
        self.num_particles += 1;
        Ok(())
    }

    /// Draws a state from a node's weighted particles, given a uniform `u ∈ [0, 1)`.
    /// `None` when the node holds no particle.
    pub fn sample_particle(&self, node: NodeId, u: f32) -> Option<S> {
        let n = self.node(node);
        if n.num_particles == 0
            || n.weight_sum.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater)
        {
            return None;
        }
        let target = u * n.weight_sum;
        let mut acc = 0.0f32;
        let mut cur = n.particles;
        let mut last = None;
        while let Some(p) = self.particles.get(cur as usize) {
            acc += p.w;
            last = Some(p.state);
            if target < acc {
                return last;
            }
            cur = p.next;
        }
        last
    }
}

/// Largest stored relative particle weight: keeps a node's weight sum finite for any cap.
pub const MAX_REL_WEIGHT: f32 = 1.0e30;

/// Iterator over a node's edges.
#[derive(Debug)]
pub struct EdgeIter<'a> {
    edges: &'a [Edge],
    cur: u32,
}

impl<'a> Iterator for EdgeIter<'a> {
    type Item = (EdgeId, &'a Edge);
    fn next(&mut self) -> Option<Self::Item> {
        let id = self.cur;
        let e = self.edges.get(id as usize)?;
        self.cur = e.next;
        Some((EdgeId(id), e))
    }
}

/// Iterator over an edge's children.
#[derive(Debug)]
pub struct ChildIter<'a> {
    nodes: &'a [Node],
    cur: u32,
}

impl<'a> Iterator for ChildIter<'a> {
    type Item = (NodeId, &'a Node);
    fn next(&mut self) -> Option<Self::Item> {
        let id = self.cur;
        let n = self.nodes.get(id as usize)?;
        self.cur = n.next_sibling;
        Some((NodeId(id), n))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn node_and_edge_records_keep_their_size() {
        // The arena's RAM is NODES × Node + EDGES × Edge: a field added to either moves every
        // firmware configuration's RAM figure, so their sizes are pinned here.
        assert_eq!(core::mem::size_of::<Node>(), 44);
        assert_eq!(core::mem::size_of::<Edge>(), 24);
        assert_eq!(core::mem::size_of::<Particle<u32>>(), 12);
    }

    #[test]
    fn pools_report_full_instead_of_panicking() {
        let mut t: Tree<u8, (), 2, 1, 1> = Tree::new();
        t.clear(2);
        let a = t.add_node(0, ()).ok();
        let b = t.add_node(1, ()).ok();
        assert!(a.is_some() && b.is_some());
        assert_eq!(t.add_node(2, ()), Err(ArenaError::Nodes));
        let e = t.add_edge(NodeId(0), 3);
        assert!(e.is_ok());
        assert_eq!(t.add_edge(NodeId(0), 4), Err(ArenaError::Edges));
        assert_eq!(t.add_particle(NodeId(0), 1, 0.0, 8), Ok(()));
        assert_eq!(
            t.add_particle(NodeId(0), 2, 0.0, 8),
            Err(ArenaError::Particles)
        );
        assert_eq!(t.add_edge(NodeId(7), 1), Err(ArenaError::Edges));
        t.clear(u32::MAX);
        assert_eq!(t.add_edge(NodeId(0), 1), Err(ArenaError::StaleHandle));
        assert_eq!(
            t.add_particle(NodeId(3), 1, 0.0, 8),
            Err(ArenaError::StaleHandle)
        );
    }

    #[test]
    fn a_new_tree_allows_every_node_and_hides_unallocated_slots() {
        let mut t: Tree<u8, (), 4, 4, 4> = Tree::new();
        assert_eq!(t.node_limit(), 4);
        // Unallocated slots read as empty records, whatever their bytes.
        assert_eq!(t.node(NodeId(2)).first_edge, NIL);
        assert_eq!(t.edge(EdgeId(1)).first_child, NIL);
        assert_eq!(t.edges_of(NodeId(0)).count(), 0);
        for k in 0..4 {
            assert!(t.add_node(k, ()).is_ok());
        }
        assert_eq!(t.add_node(9, ()), Err(ArenaError::Nodes));
        // A slot freed by `clear` is hidden again, though it still holds the old record.
        let e = t.add_edge(NodeId(3), 2).ok();
        assert!(e.is_some());
        t.clear(u32::MAX);
        assert_eq!(t.node_limit(), 4);
        assert_eq!(t.node(NodeId(3)).num_edges, 0);
        assert_eq!(t.edge(EdgeId(0)).action, 0);
        t.clear(2);
        assert_eq!(t.node_limit(), 2);
    }

    #[test]
    fn node_limit_is_respected() {
        let mut t: Tree<u8, (), 8, 8, 8> = Tree::new();
        t.clear(3);
        for k in 0..3 {
            assert!(t.add_node(k, ()).is_ok());
        }
        assert_eq!(t.add_node(9, ()), Err(ArenaError::Nodes));
    }

    #[test]
    fn particle_sampling_follows_log_weights() {
        let mut t: Tree<u8, (), 1, 1, 4> = Tree::new();
        t.clear(1);
        let n = t.add_node(0, ()).ok().unwrap_or(NodeId(0));
        // weights 1 : 3 in log space, far from 0 to exercise the rescaling.
        assert!(t.add_particle(n, 1, -500.0, 8).is_ok());
        assert!(t.add_particle(n, 2, -500.0 + libm::logf(3.0), 8).is_ok());
        let mut ones = 0;
        for i in 0..1000 {
            if t.sample_particle(n, i as f32 / 1000.0) == Some(1) {
                ones += 1;
            }
        }
        assert!((240..=260).contains(&ones), "{ones}");
    }

    #[test]
    fn handles_index_their_slots_and_a_fresh_node_links_to_nothing() {
        let mut t = Tree::<u8, u8, 8, 8, 8>::new();
        t.clear(8);
        assert_eq!(NodeId::ROOT.index(), 0);
        let ids: [NodeId; 3] = core::array::from_fn(|_| t.add_node(0, 0).unwrap());
        assert_eq!(ids.map(NodeId::index), [0, 1, 2]);
        let n = t.node(ids[2]);
        assert_eq!((n.first_edge, n.next_sibling, n.particles), (NIL, NIL, NIL));
    }

    #[test]
    fn slots_past_the_used_ones_are_stale_even_when_they_hold_old_nodes() {
        let mut t = Tree::<u8, u8, 8, 8, 8>::new();
        t.clear(8);
        t.add_node(0, 0).unwrap();
        let old = t.add_node(0, 5).unwrap();
        t.node_mut(old).unwrap().visits = 9;
        t.clear(8);
        t.add_node(0, 0).unwrap();
        // Slot 1 still holds the old node's bytes, behind the used count.
        assert_eq!(t.node(old).visits, 0);
        assert!(t.node_mut(old).is_none());
        assert_eq!(t.payload(old), None);
        assert_eq!(t.add_particle(old, 1, 0.0, 4), Err(ArenaError::StaleHandle));
        assert_eq!(t.particles_used(), 0);
    }

    #[test]
    fn a_node_whose_weight_sum_is_upset_draws_nothing() {
        let mut t = Tree::<u8, u8, 8, 8, 8>::new();
        t.clear(8);
        let n = t.add_node(0, 0).unwrap();
        t.add_particle(n, 4, 0.0, 4).unwrap();
        assert_eq!(t.sample_particle(n, 0.5), Some(4));
        for bad in [f32::NAN, 0.0, -1.0] {
            t.node_mut(n).unwrap().weight_sum = bad;
            assert_eq!(t.sample_particle(n, 0.5), None, "weight sum {bad}");
        }
    }

    #[test]
    fn edge_handles_index_their_slots() {
        let mut t = Tree::<u8, u8, 8, 8, 8>::new();
        t.clear(8);
        let n = t.add_node(0, 0).unwrap();
        let ids: [EdgeId; 3] = core::array::from_fn(|a| t.add_edge(n, a as u8).unwrap());
        assert_eq!(ids.map(EdgeId::index), [0, 1, 2]);
    }

    #[test]
    fn a_stale_edge_handle_reads_as_an_edge_that_links_to_nothing() {
        let mut t = Tree::<u8, u8, 8, 8, 8>::new();
        t.clear(8);
        let n = t.add_node(0, 0).unwrap();
        t.add_edge(n, 1).unwrap();
        let e = t.edge(EdgeId(5));
        assert_eq!((e.first_child, e.next, e.visits), (NIL, NIL, 0));
        assert!(t.edge_mut(EdgeId(5)).is_none());
        assert_eq!(t.children_of(EdgeId(5)).count(), 0);
    }

    #[test]
    fn set_node_limit_keeps_the_tree_and_bounds_its_growth() {
        let mut t = Tree::<u8, u8, 8, 8, 8>::new();
        t.clear(8);
        for _ in 0..3 {
            t.add_node(0, 0).unwrap();
        }
        t.set_node_limit(4);
        assert_eq!((t.node_limit(), t.nodes_used()), (4, 3));
        t.add_node(0, 0).unwrap();
        assert_eq!(t.add_node(0, 0), Err(ArenaError::Nodes));
        t.set_node_limit(100);
        assert_eq!(t.node_limit(), 8);
        t.add_node(0, 0).unwrap();
    }

    #[test]
    fn a_draw_on_a_particle_boundary_takes_the_next_particle() {
        let mut t = Tree::<u8, u8, 8, 8, 8>::new();
        t.clear(8);
        let n = t.add_node(0, 0).unwrap();
        // Equal weights; the list is newest first: 2 covers [0, 1), 1 covers [1, 2).
        t.add_particle(n, 1, 0.0, 4).unwrap();
        t.add_particle(n, 2, 0.0, 4).unwrap();
        assert_eq!(t.node(n).weight_sum, 2.0);
        assert_eq!(t.sample_particle(n, 0.0), Some(2));
        assert_eq!(t.sample_particle(n, 0.5), Some(1));
        assert_eq!(t.sample_particle(n, 0.25), Some(2));
    }
}
