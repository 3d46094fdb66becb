//! The information-theoretic baselines: Random, Greedy and pSPIEL, and the oracle variants.
//!
//! All of them run in the same [`Cuprite`] dynamics (so the budget shield guarantees the goal)
//! and receive the same noisy spectra as the SHM planner. As the paper describes, each
//! **collapses a measurement to its maximum-likelihood label** ỹ = argmaxₖ N(o; μₖ, Σₖ + δ(ℓ)I)
//! and updates its belief with the label likelihood P(ỹ | y, ℓ) (the model's confusion table)
//! instead of the full spectral likelihood. The belief is a product of per-rock categoricals,
//! which is exact here (independent rocks, per-rock observations) and equals what a particle
//! filter over these labels would converge to; the information gain of a trial is computed from
//! it exactly as for SHM: Σ over sensing steps of H(p(chlorite)) before − after, in nats.
//!
//! Expected information of sensing rock i at level ℓ (what the planners maximise):
//! EIG = H(pᵢ(chl)) − Σₖ P(ỹ = k) H(pᵢ(chl | ỹ = k)) with P(ỹ = k) = Σ_y pᵢ(y) P(k | y, ℓ).
//! The oracle variants know the true class yᵢ and use the expected *realised* gain
//! Σₖ P(k | yᵢ, ℓ) [H(pᵢ(chl)) − H(pᵢ(chl | k))]; they still observe noisy spectra.
//!
//! * **Random**: a uniformly random action among the legal ones (moves that change the cell and
//!   sensing actions) that the budget shield leaves alone.
//! * **Greedy**: senses the best rock within one cell if its EIG exceeds [`SENSE_THRESHOLD`];
//!   otherwise moves to the neighbouring cell maximising max_i EIG_i(ℓ(c', i)) − λ · detour(c'),
//!   detour = 1 for a move that increases the Manhattan distance to the goal. Its belief is
//!   updated online (ML-collapsed), but it looks one cell ahead only.
//! * **pSPIEL** (after Krause et al. 2006): rocks are the sensing locations with value EIGᵢ(0)
//!   under the prior (or the truth for the oracle). A padded decomposition (random centres in a
//!   seeded order, radius [`CLUSTER_RADIUS`] in Manhattan cells) groups the rocks into clusters;
//!   within a cluster the rocks are chained greedily (nearest neighbour, highest value first);
//!   clusters are inserted into the start → goal tour by best value per added cost (cheapest
//!   insertion of the cluster's chain), then single rocks the same way, while the tour length
//!   plus one step per sensing fits the budget. The tour is computed once, before the mission,
//!   and followed regardless of the observations.

use super::train::ml_label;
use shm_core::math::binary_entropy;
use shm_core::problem::{Action, Problem};
use shm_core::rng::{below, Rng};
use shm_scenarios::cuprite::{
    Cuprite, CupriteState, LevelTable, BUDGET, CHLORITE, GOAL, NUM_CLASSES, NUM_ROCKS, PRIOR,
    SENSE_BASE, START,
};
use shm_scenarios::grid::Cell;

/// Greedy senses a rock only if the expected information exceeds this (nats).
pub const SENSE_THRESHOLD: f64 = 0.02;
/// Radius of the pSPIEL padded decomposition (Manhattan cells).
pub const CLUSTER_RADIUS: u32 = 2;

/// Per-rock categorical beliefs over the five classes.
#[derive(Clone, Debug)]
pub struct RockBelief {
    /// pᵢ(y).
    pub p: [[f64; NUM_CLASSES]; NUM_ROCKS],
}

impl Default for RockBelief {
    fn default() -> Self {
        Self {
            p: [PRIOR.map(f64::from); NUM_ROCKS],
        }
    }
}

fn h(p: f64) -> f64 {
    f64::from(binary_entropy(p as f32))
}

impl RockBelief {
    /// pᵢ(chlorite).
    pub fn chlorite(&self, i: usize) -> f64 {
        self.p[i][CHLORITE]
    }

    /// Bayes update of rock i with label `k` at the confusion table `t`.
    pub fn update(&mut self, i: usize, t: &LevelTable, k: usize) {
        let mut s = 0.0;
        for (y, p) in self.p[i].iter_mut().enumerate() {
            *p *= f64::from(t[y][k]);
            s += *p;
        }
        if s > 0.0 {
            self.p[i].iter_mut().for_each(|p| *p /= s);
        }
    }

    fn posterior_chl(&self, i: usize, t: &LevelTable, k: usize) -> (f64, f64) {
        let pk: f64 = (0..NUM_CLASSES)
            .map(|y| self.p[i][y] * f64::from(t[y][k]))
            .sum();
        let pc = if pk > 0.0 {
            self.p[i][CHLORITE] * f64::from(t[CHLORITE][k]) / pk
        } else {
            0.0
        };
        (pk, pc)
    }

    /// Expected information about chlorite of sensing rock i with table `t`; with `truth`, the
    /// expected realised gain given the true class.
    pub fn eig(&self, i: usize, t: &LevelTable, truth: Option<usize>) -> f64 {
        let h0 = h(self.chlorite(i));
        let mut v = 0.0;
        for k in 0..NUM_CLASSES {
            let (pk, pc) = self.posterior_chl(i, t, k);
            let w = match truth {
                Some(y) => f64::from(t[y][k]),
                None => pk,
            };
            v += w * (h0 - h(pc));
        }
        v
    }
}

/// The baseline planners.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Baseline {
    /// Uniformly random legal actions.
    Random,
    /// Myopic next-cell greedy.
    Greedy,
    /// Submodular orienteering.
    Pspiel,
}

/// What a baseline trial produced.
#[derive(Clone, Debug, Default)]
pub struct BaselineRun {
    /// Σ IG over sensing steps, nats.
    pub ig: f64,
    /// Cells visited (start first).
    pub cells: Vec<Cell>,
    /// Cells from which the rover sensed.
    pub sense_cells: Vec<Cell>,
    /// Sensing actions that sensed.
    pub senses: usize,
    /// Final pᵢ(chlorite).
    pub final_chlorite: Vec<f64>,
    /// The final state.
    pub final_state: Option<CupriteState>,
}

struct Ctx<'a> {
    p: &'a Cuprite,
    truth: &'a CupriteState,
    oracle: bool,
}

impl Ctx<'_> {
    fn eig(&self, b: &RockBelief, i: usize, level: usize) -> f64 {
        let t = self.p.confusion(level);
        b.eig(i, t, self.oracle.then(|| self.truth.mineral(i)))
    }
}

fn random_action(p: &Cuprite, s: &CupriteState, rng: &mut Rng) -> Action {
    let legal: Vec<Action> = (0..p.num_actions() as Action)
        .filter(|&a| (a >= SENSE_BASE || p.moved(s.rover, a) != s.rover) && p.shield(s, a) == a)
        .collect();
    if legal.is_empty() {
        Cuprite::homeward(s.rover)
    } else {
        legal[below(rng, legal.len())]
    }
}

fn greedy_action(c: &Ctx<'_>, s: &CupriteState, b: &RockBelief, lambda: f64) -> Action {
    let p = c.p;
    let mut best_sense: Option<(Action, f64)> = None;
    for i in 0..NUM_ROCKS {
        let l = p.level(s.rover, i);
        let a = SENSE_BASE + i as Action;
        if l <= 1 && p.shield(s, a) == a {
            let v = c.eig(b, i, l);
            if v > SENSE_THRESHOLD && best_sense.is_none_or(|(_, bv)| v > bv) {
                best_sense = Some((a, v));
            }
        }
    }
    if let Some((a, _)) = best_sense {
        return a;
    }
    let here = s.rover.manhattan(&GOAL);
    let mut best = (Cuprite::homeward(s.rover), f64::NEG_INFINITY);
    // Homeward moves first so that ties go home.
    let order: [Action; 4] = if s.rover.y > 0 {
        [1, 2, 0, 3]
    } else {
        [2, 1, 0, 3]
    };
    for a in order {
        let next = p.moved(s.rover, a);
        if next == s.rover || p.shield(s, a) != a {
            continue;
        }
        let value = (0..NUM_ROCKS)
            .map(|i| c.eig(b, i, p.level(next, i)))
            .fold(0.0, f64::max);
        let detour = if next.manhattan(&GOAL) > here {
            1.0
        } else {
            0.0
        };
        let score = value - lambda * detour;
        if score > best.1 + 1e-12 {
            best = (a, score);
        }
    }
    best.0
}

/// Moves from `from` to `to` along a Manhattan path (rows first, then columns).
fn moves_to(from: Cell, to: Cell, out: &mut Vec<Action>) {
    let mut c = from;
    while c.y != to.y {
        if to.y < c.y {
            out.push(1);
            c.y -= 1;
        } else {
            out.push(0);
            c.y += 1;
        }
    }
    while c.x != to.x {
        if to.x > c.x {
            out.push(2);
            c.x += 1;
        } else {
            out.push(3);
            c.x -= 1;
        }
    }
}

fn tour_cost(p: &Cuprite, tour: &[usize]) -> u32 {
    let mut c = START;
    let mut cost = 0;
    for &i in tour {
        cost += c.manhattan(&p.rock(i)) + 1;
        c = p.rock(i);
    }
    cost + c.manhattan(&GOAL)
}

/// Cheapest insertion of the chain `chain` into `tour`: (position, new cost).
fn best_insertion(p: &Cuprite, tour: &[usize], chain: &[usize]) -> (usize, u32) {
    let mut best = (0, u32::MAX);
    for pos in 0..=tour.len() {
        let mut t = tour.to_vec();
        for (k, &r) in chain.iter().enumerate() {
            t.insert(pos + k, r);
        }
        let c = tour_cost(p, &t);
        if c < best.1 {
            best = (pos, c);
        }
    }
    best
}

/// The pSPIEL tour: the rocks to visit, in order.
pub fn pspiel_tour(p: &Cuprite, values: &[f64; NUM_ROCKS], rng: &mut Rng) -> Vec<usize> {
    // Padded decomposition: random centres, radius CLUSTER_RADIUS.
    let mut order: Vec<usize> = (0..NUM_ROCKS).collect();
    for i in (1..NUM_ROCKS).rev() {
        order.swap(i, below(rng, i + 1));
    }
    let mut assigned = [false; NUM_ROCKS];
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    for &centre in &order {
        if assigned[centre] {
            continue;
        }
        let mut members: Vec<usize> = (0..NUM_ROCKS)
            .filter(|&j| !assigned[j] && p.rock(j).manhattan(&p.rock(centre)) <= CLUSTER_RADIUS)
            .collect();
        members.iter().for_each(|&j| assigned[j] = true);
        // Greedy chain: highest value first, then nearest neighbour.
        members.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
        let mut chain = vec![members.remove(0)];
        while !members.is_empty() {
            let last = p.rock(*chain.last().unwrap_or(&centre));
            let (k, _) = members
                .iter()
                .enumerate()
                .min_by_key(|(_, &j)| (p.rock(j).manhattan(&last), j))
                .unwrap_or((0, &0));
            chain.push(members.remove(k));
        }
        clusters.push(chain);
    }
    let budget = u32::from(BUDGET);
    let mut tour: Vec<usize> = Vec::new();
    let mut used = vec![false; clusters.len()];
    // Whole clusters by value per added cost.
    loop {
        let base = tour_cost(p, &tour);
        let mut best: Option<(usize, usize, f64)> = None;
        for (ci, chain) in clusters.iter().enumerate() {
            if used[ci] {
                continue;
            }
            let (pos, cost) = best_insertion(p, &tour, chain);
            if cost > budget {
                continue;
            }
            let value: f64 = chain.iter().map(|&r| values[r]).sum();
            let ratio = value / f64::from((cost - base).max(1));
            if best.is_none_or(|(_, _, b)| ratio > b) {
                best = Some((ci, pos, ratio));
            }
        }
        let Some((ci, pos, _)) = best else { break };
        used[ci] = true;
        for (k, &r) in clusters[ci].iter().enumerate() {
            tour.insert(pos + k, r);
        }
    }
    // Then single rocks of the clusters that did not fit whole.
    loop {
        let base = tour_cost(p, &tour);
        let mut best: Option<(usize, usize, f64)> = None;
        for (r, &value) in values.iter().enumerate() {
            if tour.contains(&r) {
                continue;
            }
            let (pos, cost) = best_insertion(p, &tour, &[r]);
            if cost > budget {
                continue;
            }
            let ratio = value / f64::from((cost - base).max(1));
            if best.is_none_or(|(_, _, b)| ratio > b) {
                best = Some((r, pos, ratio));
            }
        }
        let Some((r, pos, _)) = best else { break };
        tour.insert(pos, r);
    }
    tour
}

/// Runs one baseline trial on the true state `truth`.
#[allow(clippy::too_many_arguments)]
pub fn run(
    p: &Cuprite,
    kind: Baseline,
    oracle: bool,
    truth: CupriteState,
    lambda: f64,
    world: &mut Rng,
    agent: &mut Rng,
) -> BaselineRun {
    let ctx = Ctx {
        p,
        truth: &truth,
        oracle,
    };
    let mut belief = RockBelief::default();
    let mut plan: Vec<Action> = Vec::new();
    if kind == Baseline::Pspiel {
        let prior = RockBelief::default();
        let values: [f64; NUM_ROCKS] = std::array::from_fn(|i| ctx.eig(&prior, i, 0));
        let tour = pspiel_tour(p, &values, agent);
        let mut c = START;
        for &r in &tour {
            moves_to(c, p.rock(r), &mut plan);
            plan.push(SENSE_BASE + r as Action);
            c = p.rock(r);
        }
        moves_to(c, GOAL, &mut plan);
        plan.reverse();
    }
    let mut s = truth;
    let mut out = BaselineRun {
        cells: vec![s.rover],
        ..BaselineRun::default()
    };
    while !p.is_terminal(&s) {
        let a = match kind {
            Baseline::Random => random_action(p, &s, agent),
            Baseline::Greedy => greedy_action(&ctx, &s, &belief, lambda),
            Baseline::Pspiel => plan.pop().unwrap_or_else(|| Cuprite::homeward(s.rover)),
        };
        let senses = p.senses(&s, a);
        let st = p.step(&s, a, world);
        if let (true, Some(i)) = (senses, p.sensed_rock(a)) {
            let o = p.sample_observation(&st.state, a, world);
            let l = p.level(st.state.rover, i);
            let models: Vec<_> = (0..NUM_CLASSES).map(|k| *p.level_model(l, k)).collect();
            let label = ml_label(&models, &o);
            let before = h(belief.chlorite(i));
            belief.update(i, p.confusion(l), label);
            out.ig += before - h(belief.chlorite(i));
            out.senses += 1;
            out.sense_cells.push(st.state.rover);
        }
        if st.state.rover != s.rover {
            out.cells.push(st.state.rover);
        }
        s = st.state;
    }
    out.final_chlorite = (0..NUM_ROCKS).map(|i| belief.chlorite(i)).collect();
    out.final_state = Some(s);
    out
}
