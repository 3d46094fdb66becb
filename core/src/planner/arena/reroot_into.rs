//! Re-rooting into a second arena: the double-arena alternative to [`Tree::reroot`].
//!
//! [`Tree::reroot_into`] copies the subtree under a node of `self` into another tree of the same
//! capacities, breadth first (Cheney's algorithm, with the destination's own node pool as the
//! queue), and leaves `self` untouched. It needs no free tail and no slide, and never
//! truncates (the subtree is smaller than the source, which fits the same capacities); what it
//! costs is a second arena. It produces exactly the layout [`Tree::reroot`] leaves behind, so an
//! agent could switch between the two without a change in any decision; a test checks that on
//! random trees.
//!
//! The project's agents re-root in place: the second arena would cost as much RAM as the tree
//! itself, which the firmware budgets do not have (see `docs/design.md`, "Between real steps").
//! This variant is here to measure the trade (`reroot/in_place_*` and `reroot/into_*` in the
//! scenarios crate's `kernels` bench).

use super::{ArenaError, NodeId, Tree, NIL};
use crate::problem::ConstInit;

use super::Reroot;

impl<
        S: ConstInit,
        X: ConstInit,
        const NODES: usize,
        const EDGES: usize,
        const PARTICLES: usize,
    > Tree<S, X, NODES, EDGES, PARTICLES>
{
    /// Makes `dst` the subtree of `self` under `new_root`, with `new_root` at slot 0 and
    /// `self`'s node limit; `self` is not changed.
    ///
    /// # Errors
    /// [`ArenaError::StaleHandle`] if `new_root` names no live node of `self`; `dst` is then
    /// cleared.
    pub fn reroot_into(&self, new_root: NodeId, dst: &mut Self) -> Result<Reroot, ArenaError> {
        let (n0, e0, p0) = (self.num_nodes, self.num_edges, self.num_particles);
        dst.clear(self.node_limit());
        let Some(&root) = self
            .nodes
            .get(new_root.0 as usize)
            .filter(|_| new_root.0 < n0)
        else {
            return Err(ArenaError::StaleHandle);
        };
        // The new root has no parent and no siblings.
        let (mut free_n, mut free_e, mut free_p) = (1u32, 0u32, 0u32);
        dst.put_node(0, root, self.payload.get(new_root.0 as usize).copied());
        if let Some(r) = dst.nodes.get_mut(0) {
            r.next_sibling = NIL;
            r.key = 0;
            r.branch_weight = 0.0;
        }
        let mut scan = 0u32;
        while scan < free_n {
            // The copied node still holds its handles into `self`.
            let Some(&node) = dst.nodes.get(scan as usize) else {
                break;
            };
            let mut head = NIL;
            let mut prev: Option<u32> = None;
            let mut p = node.particles;
            while let Some(&part) = self.particles.get(p as usize).filter(|_| p < p0) {
                if let Some(slot) = dst.particles.get_mut(free_p as usize) {
                    *slot = part;
                    slot.next = NIL;
                }
                match prev.and_then(|q| dst.particles.get_mut(q as usize)) {
                    Some(q) => q.next = free_p,
                    None => head = free_p,
                }
                prev = Some(free_p);
                free_p += 1;
                p = part.next;
            }
            let mut first_edge = NIL;
            let mut prev_edge: Option<u32> = None;
            let mut e = node.first_edge;
            while let Some(&edge) = self.edges.get(e as usize).filter(|_| e < e0) {
                let new_e = free_e;
                free_e += 1;
                let mut first_child = NIL;
                let mut prev_child: Option<u32> = None;
                let mut c = edge.first_child;
                while let Some(&child) = self.nodes.get(c as usize).filter(|_| c < n0) {
                    let new_c = free_n;
                    free_n += 1;
                    dst.put_node(new_c, child, self.payload.get(c as usize).copied());
                    if let Some(n) = dst.nodes.get_mut(new_c as usize) {
                        n.next_sibling = NIL;
                    }
                    match prev_child.and_then(|q| dst.nodes.get_mut(q as usize)) {
                        Some(q) => q.next_sibling = new_c,
                        None => first_child = new_c,
                    }
                    prev_child = Some(new_c);
                    c = child.next_sibling;
                }
                if let Some(slot) = dst.edges.get_mut(new_e as usize) {
                    *slot = edge;
                    slot.first_child = first_child;
                    slot.next = NIL;
                }
                match prev_edge.and_then(|q| dst.edges.get_mut(q as usize)) {
                    Some(q) => q.next = new_e,
                    None => first_edge = new_e,
                }
                prev_edge = Some(new_e);
                e = edge.next;
            }
            if let Some(n) = dst.nodes.get_mut(scan as usize) {
                n.first_edge = first_edge;
                n.particles = head;
            }
            scan += 1;
        }
        dst.num_nodes = free_n;
        dst.num_edges = free_e;
        dst.num_particles = free_p;
        Ok(Reroot {
            nodes: free_n,
            edges: free_e,
            particles: free_p,
            truncated: false,
        })
    }

    /// Writes `node` and its payload to slot `to`, handles unchanged.
    #[inline]
    fn put_node(&mut self, to: u32, node: super::Node, payload: Option<X>) {
        if let Some(slot) = self.nodes.get_mut(to as usize) {
            *slot = node;
        }
        if let (Some(x), Some(slot)) = (payload, self.payload.get_mut(to as usize)) {
            *slot = x;
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::super::{NodeId, Tree};
    use crate::rng::{below, rng_from_seed};

    type T = Tree<u8, u8, 256, 256, 256>;

    /// A random tree of up to `n` nodes: each new node hangs under a random edge, each new
    /// edge under a random node; nodes carry distinct visits, payloads and particles.
    fn random_tree(seed: u64, n: u32) -> T {
        let mut rng = rng_from_seed(seed);
        let mut t = T::new();
        t.clear(256);
        let root = t.add_node(0, 1).unwrap();
        t.node_mut(root).unwrap().visits = 1000;
        let mut edges = std::vec::Vec::new();
        let e = t.add_edge(root, 0).unwrap();
        edges.push(e);
        for k in 1..n {
            if below(&mut rng, 3) == 0 {
                let parent = NodeId(below(&mut rng, t.nodes_used() as usize) as u32);
                if let Ok(e) = t.add_edge(parent, (k % 13) as u8) {
                    edges.push(e);
                }
            }
            let e = edges[below(&mut rng, edges.len())];
            let Ok(c) = t.add_node(k as u16, k as u8) else {
                break;
            };
            t.link_child(e, c);
            t.node_mut(c).unwrap().visits = k;
            t.edge_mut(e).unwrap().visits += 1;
            for _ in 0..below(&mut rng, 2) {
                let _ = t.add_particle(c, k as u8, k as f32, 8);
            }
        }
        t
    }

    extern crate std;

    #[test]
    fn the_double_arena_gives_the_layout_of_the_in_place_reroot() {
        for seed in 0..40u64 {
            // Up to 100 of 256 nodes: the in-place tail always holds the subtree, so neither
            // variant truncates and the two must agree slot for slot.
            let t0 = random_tree(seed, 100);
            let mut rng = rng_from_seed(seed ^ 0xABC);
            for _ in 0..8 {
                let at = NodeId(below(&mut rng, t0.nodes_used() as usize) as u32);
                let mut in_place = t0.clone();
                let a = in_place.reroot(at).unwrap();
                let mut dst = T::new();
                let b = t0.reroot_into(at, &mut dst).unwrap();
                assert!(!a.truncated);
                assert_eq!(a, b, "seed {seed} node {}", at.0);
                let (n, e, p) = (a.nodes as usize, a.edges as usize, a.particles as usize);
                assert_eq!(dst.nodes[..n], in_place.nodes[..n], "seed {seed}");
                assert_eq!(dst.payload[..n], in_place.payload[..n], "seed {seed}");
                assert_eq!(dst.edges[..e], in_place.edges[..e], "seed {seed}");
                assert_eq!(dst.particles[..p], in_place.particles[..p], "seed {seed}");
                assert_eq!(dst.node_limit(), t0.node_limit());
            }
        }
    }

    #[test]
    fn the_source_is_untouched_and_a_stale_handle_clears_the_destination() {
        let t0 = random_tree(7, 60);
        let t = t0.clone();
        let mut dst = random_tree(8, 30);
        assert!(t.reroot_into(NodeId(5), &mut dst).is_ok());
        assert_eq!(
            t.nodes[..t.nodes_used() as usize],
            t0.nodes[..t0.nodes_used() as usize]
        );
        assert!(t.reroot_into(NodeId(10_000), &mut dst).is_err());
        assert_eq!(dst.nodes_used(), 0);
    }

    #[test]
    fn a_handle_one_past_the_used_nodes_is_stale() {
        let mut t = Tree::<u8, u8, 8, 8, 8>::new();
        t.clear(8);
        t.add_node(0, 0).unwrap();
        t.add_node(0, 0).unwrap();
        let mut dst = Tree::<u8, u8, 8, 8, 8>::new();
        assert_eq!(
            t.reroot_into(NodeId(t.nodes_used()), &mut dst).map(|_| ()),
            Err(super::super::ArenaError::StaleHandle)
        );
        assert!(t.reroot_into(NodeId(1), &mut dst).is_ok());
    }
}
