//! Re-rooting a tree at one of its nodes, in place: what tree reuse across real steps needs.
//!
//! After the real action and observation, the subtree under the child that matches them holds
//! the simulations already spent on the belief the agent is now in. [`Tree::reroot`] keeps
//! exactly that subtree and discards the rest, without allocation and without a second arena:
//!
//! 1. **Copy into the free tail** (Cheney's breadth-first copying): the new root is copied to
//!    the first free slot after the live nodes, then a scan pointer walks the copied nodes and
//!    copies each one's edges, children and particles behind the others, rewriting their
//!    handles. A node is copied once (the tree has no sharing), lists keep their order, and the
//!    work is linear in the size of the subtree.
//! 2. **Slide to the front**: the copied block is moved to slot 0 of each pool and every
//!    handle in it is shifted by the block's offset.
//!
//! The tail must hold the subtree. When it cannot hold a node's edges, children or particles,
//! that node is kept as a leaf (its visit count and value stay, its edges go) and the re-root
//! reports itself [`Reroot::truncated`]; the search then grows the node again. Since the
//! subtree is at most the live part of the tree minus the old root, a pool less than half full
//! never truncates.

use super::{ArenaError, Node, NodeId, Tree, NIL};
use crate::problem::ConstInit;

/// What [`Tree::reroot`] kept.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reroot {
    /// Nodes kept (the new root included).
    pub nodes: u32,
    /// Edges kept.
    pub edges: u32,
    /// Particles kept.
    pub particles: u32,
    /// Some node lost its edges for want of free space in the tail.
    pub truncated: bool,
}

impl<
        S: ConstInit,
        X: ConstInit,
        const NODES: usize,
        const EDGES: usize,
        const PARTICLES: usize,
    > Tree<S, X, NODES, EDGES, PARTICLES>
{
    /// Keeps the subtree under `new_root` and makes it the whole tree, with `new_root` at
    /// slot 0 (see the module docs). The node limit is unchanged.
    ///
    /// # Errors
    /// [`ArenaError::StaleHandle`] if `new_root` names no live node, or
    /// [`ArenaError::Nodes`] if there is no free node slot to copy it into; the tree is then
    /// cleared (an empty tree is always a valid start for the next search).
    pub fn reroot(&mut self, new_root: NodeId) -> Result<Reroot, ArenaError> {
        let (n0, e0, p0) = (self.num_nodes, self.num_edges, self.num_particles);
        let limit = self.node_limit();
        if new_root.0 >= n0 {
            self.clear(limit);
            return Err(ArenaError::StaleHandle);
        }
        if n0 as usize >= NODES {
            self.clear(limit);
            return Err(ArenaError::Nodes);
        }
        let mut out = Reroot::default();
        // 1. The new root into the first free slot; it has no parent and no siblings.
        self.copy_node(new_root.0, n0);
        if let Some(r) = self.nodes.get_mut(n0 as usize) {
            r.next_sibling = NIL;
            r.key = 0;
            r.branch_weight = 0.0;
        }
        let (mut free_n, mut free_e, mut free_p) = (n0 + 1, e0, p0);
        let mut scan = n0;
        while scan < free_n {
            let node = self
                .nodes
                .get(scan as usize)
                .copied()
                .unwrap_or(Node::EMPTY);
            // What this node's edges, children and particles need, counted in the source.
            let (mut ne, mut nc) = (0u32, 0u32);
            let mut e = node.first_edge;
            while let Some(edge) = self.edges.get(e as usize).filter(|_| e < e0) {
                ne += 1;
                nc += u32::from(edge.num_children);
                e = edge.next;
            }
            let fits = (free_e + ne) as usize <= EDGES
                && (free_n + nc) as usize <= NODES
                && (free_p + node.num_particles) as usize <= PARTICLES;
            if !fits {
                out.truncated = true;
                if let Some(n) = self.nodes.get_mut(scan as usize) {
                    n.first_edge = NIL;
                    n.num_edges = 0;
                    n.tried = 0;
                    n.particles = NIL;
                    n.num_particles = 0;
                    n.weight_sum = 0.0;
                }
                scan += 1;
                continue;
            }
            // The particle list, in order.
            let mut prev: Option<u32> = None;
            let mut p = node.particles;
            let mut head = NIL;
            while let Some(&part) = self.particles.get(p as usize).filter(|_| p < p0) {
                if let Some(slot) = self.particles.get_mut(free_p as usize) {
                    *slot = part;
                    slot.next = NIL;
                }
                match prev {
                    Some(q) => {
                        if let Some(slot) = self.particles.get_mut(q as usize) {
                            slot.next = free_p;
                        }
                    }
                    None => head = free_p,
                }
                prev = Some(free_p);
                free_p += 1;
                p = part.next;
            }
            // The edge list, in order, each with its children, in order.
            let mut prev_edge: Option<u32> = None;
            let mut first_edge = NIL;
            let mut e = node.first_edge;
            while let Some(&edge) = self.edges.get(e as usize).filter(|_| e < e0) {
                let new_e = free_e;
                free_e += 1;
                let mut prev_child: Option<u32> = None;
                let mut first_child = NIL;
                let mut c = edge.first_child;
                while c < n0 {
                    let new_c = free_n;
                    free_n += 1;
                    let next = self.nodes.get(c as usize).map_or(NIL, |n| n.next_sibling);
                    self.copy_node(c, new_c);
                    if let Some(n) = self.nodes.get_mut(new_c as usize) {
                        n.next_sibling = NIL;
                    }
                    match prev_child {
                        Some(q) => {
                            if let Some(n) = self.nodes.get_mut(q as usize) {
                                n.next_sibling = new_c;
                            }
                        }
                        None => first_child = new_c,
                    }
                    prev_child = Some(new_c);
                    c = next;
                }
                if let Some(slot) = self.edges.get_mut(new_e as usize) {
                    *slot = edge;
                    slot.first_child = first_child;
                    slot.next = NIL;
                }
                match prev_edge {
                    Some(q) => {
                        if let Some(slot) = self.edges.get_mut(q as usize) {
                            slot.next = new_e;
                        }
                    }
                    None => first_edge = new_e,
                }
                prev_edge = Some(new_e);
                e = edge.next;
            }
            if let Some(n) = self.nodes.get_mut(scan as usize) {
                n.first_edge = first_edge;
                n.particles = head;
            }
            scan += 1;
        }
        // 2. Slide the block to the front and shift its handles.
        // Every handle in the block is at least its base; `wrapping_sub` keeps the firmware
        // free of panic paths.
        let shift = |h: u32, base: u32| if h == NIL { NIL } else { h.wrapping_sub(base) };
        let (kn, ke, kp) = (free_n - n0, free_e - e0, free_p - p0);
        // Element by element rather than `copy_within`, whose range check is a panic path;
        // the destination is below the source, so a forward copy is correct.
        slide(&mut self.nodes, n0, kn);
        slide(&mut self.payload, n0, kn);
        slide(&mut self.edges, e0, ke);
        slide(&mut self.particles, p0, kp);
        for n in self.nodes.iter_mut().take(kn as usize) {
            n.first_edge = shift(n.first_edge, e0);
            n.next_sibling = shift(n.next_sibling, n0);
            n.particles = shift(n.particles, p0);
        }
        for e in self.edges.iter_mut().take(ke as usize) {
            e.first_child = shift(e.first_child, n0);
            e.next = shift(e.next, e0);
        }
        for p in self.particles.iter_mut().take(kp as usize) {
            p.next = shift(p.next, p0);
        }
        self.num_nodes = kn;
        self.num_edges = ke;
        self.num_particles = kp;
        out.nodes = kn;
        out.edges = ke;
        out.particles = kp;
        Ok(out)
    }

    /// Copies node `from` (and its payload) to slot `to`, handles unchanged.
    #[inline]
    fn copy_node(&mut self, from: u32, to: u32) {
        if let Some(n) = self.nodes.get(from as usize).copied() {
            if let Some(slot) = self.nodes.get_mut(to as usize) {
                *slot = n;
            }
        }
        if let Some(x) = self.payload.get(from as usize).copied() {
            if let Some(slot) = self.payload.get_mut(to as usize) {
                *slot = x;
            }
        }
    }
}

/// Moves `len` elements starting at `from` to the start of `pool` (`from` ≥ 0, so every write
/// lands at or below the read it follows). Out-of-range slots are skipped, never a panic.
fn slide<T: Copy>(pool: &mut [T], from: u32, len: u32) {
    for k in 0..len as usize {
        if let Some(x) = pool.get(from as usize + k).copied() {
            if let Some(d) = pool.get_mut(k) {
                *d = x;
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::super::{EdgeId, NodeId, Tree};

    type T = Tree<u8, u8, 64, 64, 64>;

    /// A tree of depth 3: the root with actions 0..3, each with two children keyed 0 and 1,
    /// each of which has one action with one child; every node carries a distinct visit
    /// count, payload and particle so that a misplaced handle shows.
    fn build() -> T {
        let mut t = T::new();
        t.clear(64);
        let root = t.add_node(0, 90).unwrap();
        let mut tag = 1u32;
        for a in 0..3u8 {
            let e = t.add_edge(root, a).unwrap();
            t.edge_mut(e).unwrap().visits = tag;
            for k in 0..2u16 {
                let c = t.add_node(k, 10 * a + k as u8).unwrap();
                t.link_child(e, c);
                t.node_mut(c).unwrap().visits = tag;
                t.add_particle(c, tag as u8, 0.0, 8).unwrap();
                tag += 1;
                let e2 = t.add_edge(c, 7).unwrap();
                let g = t.add_node(0, (200 + tag) as u8).unwrap();
                t.link_child(e2, g);
                t.node_mut(g).unwrap().visits = tag;
                t.add_particle(g, tag as u8, 0.0, 8).unwrap();
                tag += 1;
            }
        }
        t
    }

    /// The subtree under `n` as a list of (depth, visits, payload, particle states, edge
    /// actions and visits), in list order: what a re-root must preserve exactly.
    fn shape<const M: usize>(
        t: &Tree<u8, u8, M, 64, 64>,
        n: NodeId,
        depth: u32,
        out: &mut std::vec::Vec<(u32, u32, u8, u32)>,
    ) {
        let node = *t.node(n);
        let mut parts = 0u32;
        let mut p = node.particles;
        while let Some(x) = t.particles.get(p as usize).filter(|_| p < t.num_particles) {
            parts = parts * 256 + u32::from(x.state);
            p = x.next;
        }
        out.push((depth, node.visits, *t.payload(n).unwrap(), parts));
        for (e, edge) in t.edges_of(n) {
            out.push((depth, edge.visits, edge.action, u32::MAX));
            for (c, _) in t.children_of(e) {
                shape(t, c, depth + 1, out);
            }
        }
    }

    /// The root with actions 0..3, each with two children keyed 0 and 1 (visits 5); each child
    /// has one action (7) with one child when `grandchildren`, and `particles` particles.
    fn fan<const N: usize, const E: usize, const P: usize>(
        grandchildren: bool,
        particles: u8,
    ) -> Tree<u8, u8, N, E, P> {
        let mut t = Tree::new();
        t.clear(N as u32);
        let root = t.add_node(0, 90).unwrap();
        for a in 0..3u8 {
            let e = t.add_edge(root, a).unwrap();
            for k in 0..2u16 {
                let c = t.add_node(k, 1).unwrap();
                t.link_child(e, c);
                t.node_mut(c).unwrap().visits = 5;
                for p in 1..=particles {
                    t.add_particle(c, p, 0.0, 8).unwrap();
                }
                if grandchildren {
                    let e2 = t.add_edge(c, 7).unwrap();
                    let g = t.add_node(0, 2).unwrap();
                    t.link_child(e2, g);
                }
            }
        }
        t
    }

    extern crate std;

    #[test]
    fn reroot_keeps_exactly_the_subtree_in_order() {
        let t0 = build();
        // The second child of the second root edge (edges are listed newest first).
        let e: EdgeId = t0.edges_of(NodeId::ROOT).nth(1).unwrap().0;
        let child = t0.children_of(e).nth(1).unwrap().0;
        let mut want = std::vec::Vec::new();
        shape(&t0, child, 0, &mut want);
        let mut t = t0.clone();
        let r = t.reroot(child).unwrap();
        assert!(!r.truncated);
        assert_eq!((r.nodes, r.edges, r.particles), (2, 1, 2));
        assert_eq!(
            (t.nodes_used(), t.edges_used(), t.particles_used()),
            (2, 1, 2)
        );
        let mut got = std::vec::Vec::new();
        shape(&t, NodeId::ROOT, 0, &mut got);
        // The new root has no parent: its key is reset, everything else is kept.
        assert_eq!(got, want);
        assert_eq!(t.node(NodeId::ROOT).next_sibling, super::NIL);
        // The tree grows on normally afterwards.
        let e = t.add_edge(NodeId::ROOT, 3).unwrap();
        let c = t.add_node(1, 77).unwrap();
        t.link_child(e, c);
        assert_eq!(t.edges_of(NodeId::ROOT).count(), 2);
    }

    #[test]
    fn reroot_at_the_root_is_the_identity() {
        let t0 = build();
        let mut want = std::vec::Vec::new();
        shape(&t0, NodeId::ROOT, 0, &mut want);
        let mut t = t0.clone();
        // The tree uses 19 of 64 nodes: the copy fits in the tail.
        let r = t.reroot(NodeId::ROOT).unwrap();
        assert!(!r.truncated);
        let mut got = std::vec::Vec::new();
        shape(&t, NodeId::ROOT, 0, &mut got);
        assert_eq!(got, want);
    }

    #[test]
    fn a_tail_too_small_truncates_to_leaves_and_keeps_a_valid_tree() {
        // 13 live nodes in a pool of 24: the tail holds the root's copy, its six children and
        // four of the six grandchildren.
        let mut t = fan::<24, 64, 64>(true, 0);
        let root = NodeId::ROOT;
        t.node_mut(root).unwrap().visits = 42;
        let r = t.reroot(root).unwrap();
        assert!(r.truncated);
        assert_eq!(r.nodes, 11);
        assert_eq!(t.node(NodeId::ROOT).visits, 42);
        assert_eq!(t.edges_of(NodeId::ROOT).count(), 3);
        // Every kept node is reachable, and the two children that did not fit their child
        // are leaves that kept their statistics.
        let mut reach = std::vec::Vec::new();
        shape(&t, NodeId::ROOT, 0, &mut reach);
        let nodes = reach.iter().filter(|x| x.3 != u32::MAX).count();
        assert_eq!(nodes as u32, t.nodes_used());
        let leaves: std::vec::Vec<_> = t
            .edges_of(NodeId::ROOT)
            .flat_map(|(e, _)| {
                t.children_of(e)
                    .map(|(c, n)| (c, *n))
                    .collect::<std::vec::Vec<_>>()
            })
            .filter(|(_, n)| n.num_edges == 0)
            .collect();
        assert_eq!(leaves.len(), 2);
        assert!(leaves.iter().all(|(_, n)| n.visits == 5 && n.tried == 0));
    }

    #[test]
    fn a_stale_handle_clears_the_tree() {
        let mut t = build();
        assert!(t.reroot(NodeId(1000)).is_err());
        assert_eq!(t.nodes_used(), 0);
    }

    #[test]
    fn an_edge_pool_too_small_truncates_to_leaves_too() {
        // Nine edges in a pool of 16: the tail holds the root's three and four of the six
        // children's one edge each.
        let mut t = fan::<64, 16, 64>(true, 0);
        assert_eq!(t.edges_used(), 9);
        let r = t.reroot(NodeId::ROOT).unwrap();
        assert!(r.truncated);
        assert_eq!(r.edges, 7);
        assert_eq!(t.edges_used(), 7);
        assert_eq!(r.nodes, 11);
        let mut with_edges = 0;
        for (e, _) in t.edges_of(NodeId::ROOT) {
            for (c, n) in t.children_of(e) {
                if n.num_edges > 0 {
                    with_edges += 1;
                    let (e2, edge) = t.edges_of(c).next().unwrap();
                    assert!(e2.0 < t.edges_used());
                    assert_eq!(edge.action, 7);
                    assert_eq!(t.children_of(e2).count(), 1);
                }
            }
        }
        assert_eq!(with_edges, 4);
    }

    #[test]
    fn a_particle_pool_too_small_truncates_to_leaves_without_particles() {
        // Twelve particles in a pool of 20: the tail holds the particles of four of the six
        // children.
        let mut t = fan::<64, 64, 20>(false, 2);
        assert_eq!(t.particles_used(), 12);
        let r = t.reroot(NodeId::ROOT).unwrap();
        assert!(r.truncated);
        assert_eq!((r.nodes, r.particles), (7, 8));
        let with: std::vec::Vec<u32> = t
            .edges_of(NodeId::ROOT)
            .flat_map(|(e, _)| {
                t.children_of(e)
                    .map(|(_, n)| n.num_particles)
                    .collect::<std::vec::Vec<_>>()
            })
            .collect();
        assert_eq!(with.iter().filter(|&&n| n == 2).count(), 4, "{with:?}");
        assert_eq!(with.iter().filter(|&&n| n == 0).count(), 2, "{with:?}");
    }

    /// A list link equal to its pool's used count (a stale handle, as an upset of a link
    /// would leave) ends the list in both re-roots, as the end marker does: the copy is that of
    /// the undamaged tree.
    #[test]
    fn a_link_to_the_first_free_slot_ends_its_list_in_both_reroots() {
        let clean = build();
        let mut want = std::vec::Vec::new();
        shape(&clean, NodeId::ROOT, 0, &mut want);
        let damages: [fn(&mut T); 3] = [
            // The root's last edge, its last child and that child's last particle.
            |t| {
                let e0 = t.num_edges;
                let last = t.edges_of(NodeId::ROOT).last().unwrap().0;
                t.edges[last.0 as usize].next = e0;
            },
            |t| {
                let n0 = t.num_nodes;
                let e = t.edges_of(NodeId::ROOT).next().unwrap().0;
                let last = t.children_of(e).last().unwrap().0;
                t.nodes[last.0 as usize].next_sibling = n0;
            },
            |t| {
                let p0 = t.num_particles;
                let e = t.edges_of(NodeId::ROOT).next().unwrap().0;
                let c = t.children_of(e).next().unwrap().0;
                let mut p = t.node(c).particles;
                while t.particles[p as usize].next != super::super::NIL {
                    p = t.particles[p as usize].next;
                }
                t.particles[p as usize].next = p0;
            },
        ];
        for (i, damage) in damages.iter().enumerate() {
            let mut t = clean.clone();
            damage(&mut t);
            let mut dst = T::new();
            let into = t.reroot_into(NodeId::ROOT, &mut dst).unwrap();
            let mut got = std::vec::Vec::new();
            shape(&dst, NodeId::ROOT, 0, &mut got);
            assert_eq!(got, want, "damage {i}, into a second arena");
            let r = t.reroot(NodeId::ROOT).unwrap();
            assert_eq!(
                (r.nodes, r.edges, r.particles),
                (into.nodes, into.edges, into.particles)
            );
            let mut got = std::vec::Vec::new();
            shape(&t, NodeId::ROOT, 0, &mut got);
            assert_eq!(got, want, "damage {i}, in place");
        }
    }
}
