//! Standard RockSample(n, k) (Smith & Simmons 2004), the benchmark the search is validated on.
//!
//! * Actions: `0` North, `1` South, `2` East, `3` West, `4` Sample, `5 + i` Check rock i.
//! * Rewards: sampling a good rock +10 (the rock then turns bad), a bad rock −10, leaving the
//!   grid to the east +10 and the episode ends. Every other action yields 0, including a move
//!   blocked by the north, south or west edge (the rover stays) and Sample on a cell without a
//!   rock (a no-op).
//! * Check i returns `GOOD` or `BAD`, correct with probability η(d) = ½(1 + 2^(−d/20)), d the
//!   Euclidean distance to rock i. γ = 0.95. Rock qualities are independent fair coins.
//!
//! The check outcome is itself the inferred property: Ỹ = {good, bad}, P(ỹ | s', a) = η or 1 − η,
//! and the expected observation carries no further signature, so P(ỹ | o_exp, s', a) =
//! P(ỹ | s', a) and the SHM planner applies directly.
//!
//! ## The rover's record, and the rollout policy
//! The state also carries what the rover *knows*: for each rock, the log-odds that it is good
//! given every check made so far (quantised to 1/8 nat, saturating), or "sampled". It is a
//! function of the action–observation history, so it is fully observable and identical in every
//! particle; the belief update and both planners fold observations into it
//! ([`Problem::observe_into_state`], [`Problem::infer_into_state`]). A check at distance 0 is
//! exact, so its outcome is folded in by the transition itself.
//!
//! The rollout policy is POMCP's "preferred actions" idea on that record, never on the hidden
//! qualities: sample the rock under the rover if its log-odds are positive; check it if it is
//! still unknown; otherwise walk (Manhattan) to the nearest rock not believed bad; when none is
//! left, walk east to the exit. Every other action (probability ½) is a uniformly random move, for diversity (measured best of ¼, ⅓, ½, ⅛ and 0 on RS(7,8) at 1000 simulations: 18.5, 18.8, 19.1, 17.9, 17.1 over 100 episodes).
//! The tree also tries the policy's action first among untried actions.

use crate::grid::{
    apply_move, grid_action, sample_rock, Cell, GridAction, LayoutError, Move, MoveOutcome,
    RockLayout, MAX_ROCKS,
};
use rand_core::RngCore;
use shm_core::problem::{
    Action, ActionPrior, ConstInit, ObservationError, Problem, Step, MAX_INFERRED,
};
use shm_core::rng::{below, bernoulli};

#[cfg(feature = "rollout-leaf")]
mod leaf;
#[cfg(feature = "rollout-leaf")]
pub use leaf::ROLLOUT_LEAF_OFF;

/// Observation of a non-check action.
pub const NONE: u8 = 0;
/// Check outcome: good.
pub const GOOD: u8 = 1;
/// Check outcome: bad.
pub const BAD: u8 = 2;

/// First check action index.
pub const CHECK_BASE: u8 = 5;
/// The Sample action.
pub const SAMPLE: u8 = 4;

/// A RockSample state: rover cell, rock qualities (bit i set = rock i good), exited flag, and the
/// rover's record of the evidence about each rock.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct RsState {
    /// The rover.
    pub rover: Cell,
    /// Rock qualities, bit i = rock i is good.
    pub rocks: u32,
    /// The rover has left the grid (terminal).
    pub exited: bool,
    /// Log-odds that rock i is good from the checks so far, in units of 1/8 nat;
    /// [`SAMPLED`] once the rover has sampled it.
    pub evidence: [i8; MAX_ROCKS],
}

/// Evidence value of a rock the rover has sampled (it is bad from then on).
pub const SAMPLED: i8 = i8::MIN;

/// The rollout's "no move" (a sample or a check), after the four moves in action order.
const NO_MOVE: usize = 4;
/// Change of x of each move in action order, then of [`NO_MOVE`] (padded to 8 entries so that
/// an index masked with 7 needs no bounds check).
const MOVE_DX: [i16; 8] = [0, 0, 1, -1, 0, 0, 0, 0];
/// Change of y, as [`MOVE_DX`].
const MOVE_DY: [i16; 8] = [1, -1, 0, 0, 0, 0, 0, 0];

/// Evidence units per nat.
const EVIDENCE_SCALE: f32 = 8.0;

impl ConstInit for RsState {
    const INIT: Self = Self {
        rover: Cell::new(0, 0),
        rocks: 0,
        exited: false,
        evidence: [0; MAX_ROCKS],
    };
}

impl RsState {
    /// Largest postcard encoding of a state, in bytes (sizes checkpoint buffers:
    /// [`shm_core::checkpoint::max_len`]). Cell 2 + rocks ≤ 5 (varint) + exited 1 + 16 evidence bytes.
    pub const MAX_ENCODED_LEN: usize = 2 + 5 + 1 + MAX_ROCKS;

    /// Whether rock `i` is good.
    pub fn is_good(&self, i: usize) -> bool {
        i < 32 && self.rocks & (1 << i) != 0
    }

    /// The rover's evidence about rock `i`.
    pub fn evidence(&self, i: usize) -> i8 {
        self.evidence.get(i).copied().unwrap_or(0)
    }

    fn add_evidence(&mut self, i: usize, nats: f32) {
        if let Some(e) = self.evidence.get_mut(i) {
            if *e != SAMPLED {
                let v = f32::from(*e) + libm::roundf(nats * EVIDENCE_SCALE);
                *e = v.clamp(-127.0, 127.0) as i8;
            }
        }
    }
}

/// A RockSample instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RockSample {
    size: u8,
    start: Cell,
    layout: RockLayout,
    half_efficiency: f32,
    /// η(d) and the evidence of one check, ln(η / (1 − η)), by squared distance d², on grids
    /// up to [`TABLE_SIDE`]: the search evaluates them at every simulated check, and a table
    /// lookup replaces a square root, an `exp2f` and a `logf` there (the entries are the very
    /// values those would give, so decisions are unchanged). Larger grids compute them.
    accuracy: AccuracyTable,
    /// For each cell of a grid up to [`TABLE_SIDE`], the rocks by Manhattan distance from it
    /// (ties by index), each with the policy's move toward it: the rollout's nearest open rock
    /// is the first open one in the rover's cell's list, which replaces a distance scan over
    /// every rock at every policy step.
    nearest: NearestTable,
    /// For each cell and each set of open rocks of a layout of at most [`FIRST_OPEN_ROCKS`]
    /// rocks, the entry of `nearest`'s row the rollout policy acts on: one load instead of a
    /// scan of the row, whose exit (which rock is the first open one) no branch predictor
    /// learns. 64 KB, so behind the `rollout-table` feature: the host has it, the firmware
    /// scans the row.
    #[cfg(feature = "rollout-table")]
    first_open: FirstOpenTable,
    /// Percent of rollout steps that move at random instead of following the rollout policy
    /// ([`Self::set_rollout_random`]); 50 unless set.
    rollout_random: u8,
    /// Evidence (1/8 nat) a rock's record must pass before the rollout policy acts on it
    /// without checking it at distance 0 ([`Self::set_rollout_confidence`]); 0 unless set.
    rollout_confidence: i8,
    /// The tree's preferred actions ([`Self::set_tree_prior`]); off unless set.
    tree_prior: Option<TreePrior>,
    /// Steps of the rollout policy before the leaf's value estimate replaces the rest of the
    /// rollout ([`Self::set_rollout_leaf`]); [`leaf::ROLLOUT_LEAF_OFF`] (the full rollout)
    /// unless set. Behind the host's `rollout-leaf` feature, so the firmware's rollout is
    /// the one it always ran.
    #[cfg(feature = "rollout-leaf")]
    rollout_leaf: u8,
}

/// RockSample's preferred actions for the tree ([`Problem::action_prior`]), after POMCP's:
/// on a rock believed good (evidence at least `sure`), sample it; when no rock is left that is
/// not believed bad, head east for the exit; otherwise the moves that bring the rover nearer a
/// rock not believed bad, and the checks of the rocks whose evidence is still within ±`sure`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TreePrior {
    /// Pseudo-visits of a preferred action.
    pub visits: f32,
    /// Their mean return.
    pub value: f32,
    /// Only preferred actions are tried.
    pub exclusive: bool,
    /// With `exclusive`, a node visited this many times tries the other actions too
    /// ([`ActionPrior::unprune_at`]); `u32::MAX`: never.
    pub unprune_at: u32,
    /// Evidence (1/8 nat) beyond which a rock counts as known.
    pub sure: i8,
}

/// Largest grid side whose accuracies are tabulated (RS(15, 15) fits).
pub const TABLE_SIDE: u8 = 16;

/// Entries of the accuracy table: every squared distance on a [`TABLE_SIDE`] grid.
const TABLE_LEN: usize = 2 * (TABLE_SIDE as usize - 1) * (TABLE_SIDE as usize - 1) + 1;

/// η and the check evidence by squared distance.
#[derive(Clone, Copy, Debug, PartialEq)]
struct AccuracyTable {
    eta: [f32; TABLE_LEN],
    llr: [f32; TABLE_LEN],
}

impl AccuracyTable {
    /// All zero; [`RockSample::PLACEHOLDER`] has no rocks and never reads it.
    const ZERO: Self = Self {
        eta: [0.0; TABLE_LEN],
        llr: [0.0; TABLE_LEN],
    };

    /// Fills the table in place (a firmware's scenario is a `static`: building a table on
    /// the stack and moving it would put its 3.6 KB there).
    fn fill(&mut self, half_efficiency: f32) {
        for (d2, (eta, llr)) in self.eta.iter_mut().zip(self.llr.iter_mut()).enumerate() {
            *eta = eta_of_d2(d2 as u32, half_efficiency);
            *llr = llr_of_eta(*eta);
        }
    }
}

/// The rocks of a layout by distance from each cell of a [`TABLE_SIDE`] grid (see
/// [`RockSample`]'s `nearest`): row `y · TABLE_SIDE + x` lists the rocks by (Manhattan distance,
/// index), each entry the rock's index in its low four bits and, above them, the rollout
/// policy's move toward it from that cell ([`NO_MOVE`] on the rock itself). Entries past the
/// layout's rock count are unused. With the move in the entry, a policy step is one load of the
/// row and a scan of it, with no further load on the chain from one rover cell to the next.
#[derive(Clone, Copy, Debug, PartialEq)]
struct NearestTable {
    order: [[u8; MAX_ROCKS]; TABLE_CELLS],
}

/// Cells of a [`TABLE_SIDE`] grid.
const TABLE_CELLS: usize = TABLE_SIDE as usize * TABLE_SIDE as usize;

/// A rock index fits an entry's low four bits.
const _: () = assert!(MAX_ROCKS <= 16);
/// [`NearestTable::row`]'s index is `y · 16 + x`, masked to the table.
const _: () = assert!(TABLE_SIDE == 16 && TABLE_CELLS == 256);

impl NearestTable {
    const ZERO: Self = Self {
        order: [[0; MAX_ROCKS]; TABLE_CELLS],
    };

    fn fill(&mut self, layout: &RockLayout) {
        let cells = layout.cells();
        for (c, row) in self.order.iter_mut().enumerate() {
            let here = Cell::new(
                (c % TABLE_SIDE as usize) as u8,
                (c / TABLE_SIDE as usize) as u8,
            );
            let key = |i: u8| {
                let d = cells
                    .get(usize::from(i))
                    .map_or(u32::MAX >> 5, |r| here.manhattan(r));
                (d << 5) | u32::from(i)
            };
            let mut ranked = [0u8; MAX_ROCKS];
            for (i, slot) in ranked.iter_mut().enumerate() {
                *slot = i as u8;
            }
            // Insertion sort by key: at most MAX_ROCKS entries, once per layout.
            for j in 1..ranked.len() {
                let mut k = j;
                while k > 0 && key(ranked[k - 1]) > key(ranked[k]) {
                    ranked.swap(k - 1, k);
                    k -= 1;
                }
            }
            for (slot, &i) in row.iter_mut().zip(&ranked) {
                let mv = cells
                    .get(usize::from(i))
                    .map_or(NO_MOVE, |&r| move_toward(here, r));
                *slot = i | (mv as u8) << 4;
            }
        }
    }

    /// The ranked entries of cell (x, y), for 0 ≤ x, y < [`TABLE_SIDE`] (the rollout's rover,
    /// on a grid that fits the table). The row index is masked to the table, so it needs no
    /// bounds test (the policy step's cost, per step of most rollouts).
    #[inline(always)]
    fn row(&self, x: i16, y: i16) -> &[u8; MAX_ROCKS] {
        &self.order[((y as usize) << 4 | x as usize) & (TABLE_CELLS - 1)]
    }
}

/// The first entry of `row` whose rock is in `open`: the nearest open rock and the move toward
/// it, as the rollout policy acts on it.
#[inline(always)]
fn first_open_in(row: &[u8; MAX_ROCKS], open: u32) -> Option<u8> {
    row.iter().find(|&&b| open >> (b & 15) & 1 != 0).copied()
}

/// A [`FirstOpenTable`] entry for a mask without an open rock: rock 0 with the move east (not
/// [`NO_MOVE`], so the rock is not read), what the policy does when no rock is left. The
/// rollout never reads it (it tests for an empty mask first).
#[cfg(feature = "rollout-table")]
const EAST_ENTRY: u8 = 2 << 4;

/// With the `rollout-table` feature, the rollout of a layout of at most this many rocks finds
/// the nearest open rock in a table indexed by the cell and the mask of open rocks (2^8 entries
/// per cell); larger layouts scan the cell's rocks by distance, as without the feature.
pub const FIRST_OPEN_ROCKS: usize = 8;

/// Open-rock masks per cell of a [`FirstOpenTable`].
#[cfg(feature = "rollout-table")]
const FIRST_OPEN_MASKS: usize = 1 << FIRST_OPEN_ROCKS;

/// A mask of open rocks indexes a row, and an entry's rock is one of the layout's.
#[cfg(feature = "rollout-table")]
const _: () = assert!(FIRST_OPEN_ROCKS <= MAX_ROCKS && FIRST_OPEN_MASKS == 256);

/// [`first_open_in`] tabulated: for each cell of a [`TABLE_SIDE`] grid (row `y · 16 + x`, as
/// in [`NearestTable`]) and each mask of open rocks, the entry it returns. The rollout reads it
/// only on grids up to [`TABLE_SIDE`] with at most [`FIRST_OPEN_ROCKS`] rocks, at the grid's
/// cells and the masks of its rocks: that part is filled (and sealed), the rest is
/// [`EAST_ENTRY`].
#[cfg(feature = "rollout-table")]
#[derive(Clone, Copy, Debug, PartialEq)]
struct FirstOpenTable {
    entry: [[u8; FIRST_OPEN_MASKS]; TABLE_CELLS],
}

#[cfg(feature = "rollout-table")]
impl FirstOpenTable {
    const ZERO: Self = Self {
        entry: [[EAST_ENTRY; FIRST_OPEN_MASKS]; TABLE_CELLS],
    };

    /// Fills the part the rollout reads, the rest [`EAST_ENTRY`]. The first open entry of a
    /// mask is the lowest-ranked of its rocks in the row, so each mask's entry comes from its
    /// lowest set bit and the mask without it (one comparison per mask, not a scan: an
    /// instance is built per episode, and RS(7,8) has 12 544 entries).
    fn fill(&mut self, nearest: &NearestTable, size: u8, rocks: usize) {
        for out in &mut self.entry {
            out.fill(EAST_ENTRY);
        }
        for c in Self::cells(size, rocks) {
            let (Some(out), Some(row)) = (self.entry.get_mut(c), nearest.order.get(c)) else {
                continue;
            };
            // The rank of each rock in the row (every rock index is in it once).
            let mut rank = [u8::MAX; MAX_ROCKS];
            for (j, &e) in row.iter().enumerate() {
                if let Some(r) = rank.get_mut(usize::from(e & 15)) {
                    *r = j as u8;
                }
            }
            let rank_of = |rock: u8| rank.get(usize::from(rock & 15)).copied().unwrap_or(u8::MAX);
            for m in 1..(1usize << rocks).min(FIRST_OPEN_MASKS) {
                let rest = m & (m - 1);
                let low = rank_of(m.trailing_zeros() as u8);
                let best = match out.get(rest) {
                    Some(&e) if rest != 0 => low.min(rank_of(e)),
                    _ => low,
                };
                let entry = row.get(usize::from(best)).copied();
                if let Some(e) = out.get_mut(m) {
                    *e = entry.unwrap_or(EAST_ENTRY);
                }
            }
        }
    }

    /// Seals the part the rollout reads: the grid's rows, each over the masks of its rocks.
    fn seal(&self, size: u8, rocks: usize, s: &mut shm_core::integrity::Seal) {
        for c in Self::cells(size, rocks) {
            if let Some(row) = self.entry.get(c) {
                s.bytes(row.get(..1 << rocks).unwrap_or(row));
            }
        }
    }

    /// The rows the rollout reads on a grid of side `size` with `rocks` rocks: every cell's,
    /// or none when the rollout does not read the table.
    fn cells(size: u8, rocks: usize) -> impl Iterator<Item = usize> {
        let side = if size <= TABLE_SIDE && rocks <= FIRST_OPEN_ROCKS {
            usize::from(size)
        } else {
            0
        };
        (0..side * side).map(move |i| ((i / side) << 4) | (i % side))
    }

    /// [`first_open_in`] of cell (x, y)'s row ([`EAST_ENTRY`] for none), for
    /// 0 ≤ x, y < [`TABLE_SIDE`] and `open` a mask of rocks below [`FIRST_OPEN_ROCKS`]; both
    /// indices are masked to the table.
    #[inline(always)]
    fn get(&self, x: i16, y: i16, open: u32) -> u8 {
        self.entry[((y as usize) << 4 | x as usize) & (TABLE_CELLS - 1)]
            [open as usize & (FIRST_OPEN_MASKS - 1)]
    }
}

/// The rollout policy's move from `from` toward `to` (east or west first, then north or south;
/// [`NO_MOVE`] when they are the same cell), as the general rollout loop chooses it.
fn move_toward(from: Cell, to: Cell) -> usize {
    if to.x > from.x {
        2
    } else if to.x < from.x {
        3
    } else if to.y > from.y {
        0
    } else if to.y < from.y {
        1
    } else {
        NO_MOVE
    }
}

/// η(d) = ½(1 + 2^(−d/d₀)) at d = √d².
fn eta_of_d2(d2: u32, half_efficiency: f32) -> f32 {
    0.5 * (1.0 + libm::exp2f(-libm::sqrtf(d2 as f32) / half_efficiency))
}

/// The log-odds one check at accuracy η adds (η clamped so that an exact check stays finite).
fn llr_of_eta(eta: f32) -> f32 {
    let eta = eta.clamp(0.5, 1.0 - 1e-6);
    libm::logf(eta / (1.0 - eta))
}

/// Squared Euclidean distance between two cells.
fn d2(a: Cell, b: Cell) -> u32 {
    let dx = u32::from(a.x.abs_diff(b.x));
    let dy = u32::from(a.y.abs_diff(b.y));
    dx * dx + dy * dy
}

/// Discount factor.
pub const GAMMA: f32 = 0.95;

/// Percent of rollout steps that move at random by default.
pub const DEFAULT_ROLLOUT_RANDOM: u8 = 50;

/// The rollout policy's default confidence threshold, in evidence units (1/8 nat).
pub const DEFAULT_ROLLOUT_CONFIDENCE: i8 = 0;

impl RockSample {
    /// A placeholder (a 1 × 1 grid without rocks) for `static` storage that is then assigned a
    /// real instance; valid but useless.
    pub const PLACEHOLDER: Self = Self {
        size: 1,
        start: Cell::new(0, 0),
        layout: RockLayout::EMPTY,
        half_efficiency: 20.0,
        accuracy: AccuracyTable::ZERO,
        nearest: NearestTable::ZERO,
        #[cfg(feature = "rollout-table")]
        first_open: FirstOpenTable::ZERO,
        rollout_random: DEFAULT_ROLLOUT_RANDOM,
        rollout_confidence: DEFAULT_ROLLOUT_CONFIDENCE,
        tree_prior: None,
        #[cfg(feature = "rollout-leaf")]
        rollout_leaf: leaf::ROLLOUT_LEAF_OFF,
    };

    /// A validated instance on an n × n grid.
    pub fn new(size: u8, start: Cell, rocks: &[Cell]) -> Result<Self, LayoutError> {
        let layout = RockLayout::new(rocks, size, size)?;
        if start.x >= size || start.y >= size {
            return Err(LayoutError::OutOfGrid);
        }
        Ok(Self::with_layout(size, start, layout))
    }

    /// RS(7, 8) with its canonical layout.
    pub fn rs_7_8() -> Self {
        let mut p = Self::PLACEHOLDER;
        p.set_rs_7_8();
        p
    }

    fn rs_7_8_layout() -> RockLayout {
        const R: [Cell; 8] = [
            Cell::new(2, 0),
            Cell::new(0, 1),
            Cell::new(3, 1),
            Cell::new(6, 3),
            Cell::new(2, 4),
            Cell::new(3, 4),
            Cell::new(5, 5),
            Cell::new(1, 6),
        ];
        RockLayout::new(&R, 7, 7).unwrap_or(RockLayout::EMPTY)
    }

    /// RS(11, 11) with its canonical layout.
    pub fn rs_11_11() -> Self {
        const R: [Cell; 11] = [
            Cell::new(0, 3),
            Cell::new(0, 7),
            Cell::new(1, 8),
            Cell::new(2, 4),
            Cell::new(3, 3),
            Cell::new(3, 8),
            Cell::new(4, 3),
            Cell::new(5, 8),
            Cell::new(6, 1),
            Cell::new(9, 3),
            Cell::new(9, 9),
        ];
        Self::from_const(11, Cell::new(0, 5), &R)
    }

    /// RS(15, 15): 15 rocks at a layout drawn from `seed`, start (0, 7).
    pub fn rs_15_15(seed: u64) -> Self {
        let mut rng = shm_core::rng::rng_from_seed(seed);
        let start = Cell::new(0, 7);
        match RockLayout::random(15, 15, 15, start, &mut rng) {
            Ok(layout) => Self::with_layout(15, start, layout),
            Err(_) => Self::rs_7_8(),
        }
    }

    fn from_const(size: u8, start: Cell, rocks: &[Cell]) -> Self {
        match Self::new(size, start, rocks) {
            Ok(p) => p,
            // The canonical layouts are valid; this arm is never taken.
            Err(_) => Self::with_layout(size, start, RockLayout::EMPTY),
        }
    }

    fn with_layout(size: u8, start: Cell, layout: RockLayout) -> Self {
        let mut p = Self::PLACEHOLDER;
        p.set_layout(size, start, layout);
        p
    }

    /// Makes `self` the instance with this grid, start and layout, in place.
    fn set_layout(&mut self, size: u8, start: Cell, layout: RockLayout) {
        const HALF_EFFICIENCY: f32 = 20.0;
        self.size = size;
        self.start = start;
        self.layout = layout;
        self.half_efficiency = HALF_EFFICIENCY;
        self.accuracy.fill(HALF_EFFICIENCY);
        self.nearest.fill(&self.layout);
        #[cfg(feature = "rollout-table")]
        {
            let rocks = self.num_rocks();
            self.first_open.fill(&self.nearest, self.size, rocks);
        }
    }

    /// Makes `self` RS(7, 8) in place: [`Self::rs_7_8`] without a copy of the instance on
    /// the stack (for a firmware's `static` scenario).
    pub fn set_rs_7_8(&mut self) {
        let layout = Self::rs_7_8_layout();
        self.set_layout(7, Cell::new(0, 3), layout);
    }

    /// Sets the percent (0 to 100) of rollout steps that take a random move instead of the
    /// rollout policy's action. At the default 50 a rollout step draws one bit for the choice,
    /// as it always did; any other value draws a percentile. Returns whether `pct` was taken
    /// (values above 100 are refused and change nothing).
    pub fn set_rollout_random(&mut self, pct: u8) -> bool {
        if pct > 100 {
            return false;
        }
        self.rollout_random = pct;
        true
    }

    /// Percent of rollout steps that move at random.
    pub fn rollout_random(&self) -> u8 {
        self.rollout_random
    }

    /// Sets how sure the rollout policy must be of a rock before it acts on the rover's
    /// record alone, in evidence units (1/8 nat of log-odds, 0 to 127): it samples a rock
    /// whose evidence is above `t` without checking it, passes by a rock whose evidence is
    /// below −`t`, and walks to every other rock to check it at distance 0 (an exact check)
    /// first. At 0 one noisy check from afar decides (sample if it said good, never visit if
    /// it said bad). Returns whether `t` was taken (negative values are refused).
    pub fn set_rollout_confidence(&mut self, t: i8) -> bool {
        if t < 0 {
            return false;
        }
        self.rollout_confidence = t;
        true
    }

    /// Sets (or with `None` removes) the tree's preferred actions. Returns whether the prior
    /// was taken: its visits must be finite and non-negative, its value finite and `sure`
    /// non-negative.
    pub fn set_tree_prior(&mut self, prior: Option<TreePrior>) -> bool {
        if let Some(p) = prior {
            if !(p.visits.is_finite() && p.visits >= 0.0 && p.value.is_finite() && p.sure >= 0) {
                return false;
            }
        }
        self.tree_prior = prior;
        true
    }

    /// The tree's preferred actions, if set.
    pub fn tree_prior(&self) -> Option<TreePrior> {
        self.tree_prior
    }

    /// The preferred actions of [`TreePrior`] in `s`.
    fn preferred_actions(&self, s: &RsState, sure: i8) -> u32 {
        if let Some(i) = self.rock_under(s.rover) {
            if s.evidence(i) != SAMPLED && s.evidence(i) >= sure {
                return 1 << SAMPLE;
            }
        }
        let (mut m, mut open) = (0u32, false);
        for (i, (c, &e)) in self.layout.cells().iter().zip(&s.evidence).enumerate() {
            if e == SAMPLED {
                continue;
            }
            if e >= 0 {
                open = true;
                m |= u32::from(c.y > s.rover.y)
                    | u32::from(c.y < s.rover.y) << 1
                    | u32::from(c.x > s.rover.x) << 2
                    | u32::from(c.x < s.rover.x) << 3;
            }
            if e > -sure && e < sure {
                m |= 1 << (usize::from(CHECK_BASE) + i);
            }
        }
        if !open {
            return 1 << 2;
        }
        m
    }

    /// The rollout policy's confidence threshold (evidence units).
    pub fn rollout_confidence(&self) -> i8 {
        self.rollout_confidence
    }

    /// Whether this rollout step moves at random (see [`Self::set_rollout_random`]).
    #[inline]
    fn random_rollout_step<R: RngCore>(&self, rng: &mut R) -> bool {
        match self.rollout_random {
            DEFAULT_ROLLOUT_RANDOM => below(rng, 2) == 0,
            0 => false,
            100 => true,
            p => below(rng, 100) < usize::from(p),
        }
    }

    /// Grid side n.
    pub fn size(&self) -> u8 {
        self.size
    }

    /// Start cell.
    pub fn start(&self) -> Cell {
        self.start
    }

    /// The rock layout.
    pub fn layout(&self) -> &RockLayout {
        &self.layout
    }

    /// Number of rocks k.
    pub fn num_rocks(&self) -> usize {
        self.layout.len()
    }

    /// The start state with the given rock qualities.
    pub fn initial_state(&self, rocks: u32) -> RsState {
        RsState {
            rover: self.start,
            rocks: rocks & self.rock_mask(),
            ..RsState::INIT
        }
    }

    /// A start state with uniformly random qualities (a draw from the initial belief).
    pub fn sample_initial<R: RngCore>(&self, rng: &mut R) -> RsState {
        self.initial_state(rng.next_u32())
    }

    /// The rock at cell `c`, if any: on a grid that fits [`NearestTable`], the first entry of
    /// the cell's row, the one rock at distance 0 if there is one (no scan of the layout).
    fn rock_under(&self, c: Cell) -> Option<usize> {
        if self.size <= TABLE_SIDE && c.x < self.size && c.y < self.size {
            let first = self.nearest.row(i16::from(c.x), i16::from(c.y))[0];
            let i = usize::from(first & 15);
            return (usize::from(first >> 4) == NO_MOVE && i < self.num_rocks()).then_some(i);
        }
        self.layout.rock_at(c)
    }

    fn rock_mask(&self) -> u32 {
        let k = self.num_rocks().min(31);
        (1u32 << k) - 1
    }

    /// Check accuracy η(d) = ½(1 + 2^(−d/d₀)), d₀ = 20.
    pub fn check_accuracy(&self, rover: Cell, rock: usize) -> f32 {
        match self.layout.cell(rock) {
            Some(c) => {
                let d2 = d2(rover, c);
                match self.accuracy.eta.get(d2 as usize) {
                    Some(&eta) if self.size <= TABLE_SIDE => eta,
                    _ => eta_of_d2(d2, self.half_efficiency),
                }
            }
            None => 0.5,
        }
    }

    /// The log-odds a check of `rock` from `rover` adds: ln(η / (1 − η)), η clamped below 1.
    fn check_evidence(&self, rover: Cell, rock: usize) -> f32 {
        match self.layout.cell(rock) {
            Some(c) => {
                let d2 = d2(rover, c);
                match self.accuracy.llr.get(d2 as usize) {
                    Some(&llr) if self.size <= TABLE_SIDE => llr,
                    _ => llr_of_eta(eta_of_d2(d2, self.half_efficiency)),
                }
            }
            None => llr_of_eta(0.5),
        }
    }

    /// The nearest rock not believed bad (evidence ≥ 0, never sampled) by Manhattan distance,
    /// the lowest index on a tie, with its distance. Rock cells are distinct, so at most one
    /// rock is at distance 0: the one under the rover. The scan is branch-free over the
    /// rocks (key = distance · 32 + index, closed rocks `u32::MAX`). The rollout at the
    /// default ½ random moves reads [`NearestTable`] instead; this scan serves the tree's
    /// [`Problem::rollout_action`] and the general rollout loop. (Scanning all [`MAX_ROCKS`] slots instead vectorises on the
    /// host but costs the Cortex-M4F 11 % more instructions per step on RS(7, 8).)
    /// (At the default confidence of 0 the test is the sign of the evidence: a scan with a
    /// threshold in a register costs the Cortex-M4F 4 % more instructions per step.)
    fn nearest_open_rock(&self, s: &RsState) -> Option<(usize, u32)> {
        match self.rollout_confidence {
            0 => self.nearest_rock_where(s, |e| e >= 0),
            t => self.nearest_rock_where(s, |e| e >= -t),
        }
    }

    #[inline(always)]
    fn nearest_rock_where(&self, s: &RsState, open: impl Fn(i8) -> bool) -> Option<(usize, u32)> {
        let mut best = u32::MAX;
        for (i, (c, &e)) in self.layout.cells().iter().zip(&s.evidence).enumerate() {
            let key = (s.rover.manhattan(c) << 5) | i as u32;
            best = best.min(if open(e) { key } else { u32::MAX });
        }
        (best != u32::MAX).then_some(((best & 31) as usize, best >> 5))
    }

    /// [`Problem::rollout`] at the default ½ random moves, the loop every search runs, on a
    /// grid up to [`TABLE_SIDE`]: the same draws and the same arithmetic as the general loop
    /// (a test compares them), but the nearest open rock is the first open one in the rover's
    /// cell's list of [`NearestTable`], with the open rocks kept as a bit mask that changes only
    /// when the policy checks or samples, and a move is applied by table and comparison instead
    /// of a branch on its direction (half the moves have a random direction, which no branch
    /// predictor learns). Returns `None` off the table (the caller runs the general loop).
    #[inline(always)]
    fn rollout_half_random<R: RngCore>(
        &self,
        s: &RsState,
        steps: usize,
        rng: &mut R,
    ) -> Option<(f32, u32)> {
        if self.size > TABLE_SIDE || s.rover.x >= self.size || s.rover.y >= self.size {
            return None;
        }
        #[cfg(feature = "rollout-table")]
        if self.num_rocks() <= FIRST_OPEN_ROCKS {
            let table = &self.first_open;
            return Some(
                self.half_random_loop(s, steps, rng, |x, y, open| Some(table.get(x, y, open))),
            );
        }
        Some(self.half_random_loop(s, steps, rng, |x, y, open| {
            first_open_in(self.nearest.row(x, y), open)
        }))
    }

    /// The loop of [`Self::rollout_half_random`], on a grid that fits the tables, with
    /// `first_open(x, y, open)` the entry of cell (x, y)'s [`NearestTable`] row the policy acts
    /// on when `open` is not empty ([`first_open_in`], scanned or tabulated).
    #[inline(always)]
    fn half_random_loop<R: RngCore>(
        &self,
        s: &RsState,
        steps: usize,
        rng: &mut R,
        first_open: impl Fn(i16, i16, u32) -> Option<u8>,
    ) -> (f32, u32) {
        let k = self.num_rocks();
        let lo = self.rollout_confidence.saturating_neg();
        let mut open = 0u32;
        for (i, &e) in s.evidence.iter().take(k).enumerate() {
            open |= u32::from(e >= lo) << i;
        }
        // The record and the qualities stay in `st`; the rover, which every step reads and
        // writes, stays in registers as two coordinates.
        let mut st = *s;
        let (mut rx, mut ry) = (i16::from(st.rover.x), i16::from(st.rover.y));
        let (mut g, mut disc, mut taken) = (0.0f32, 1.0f32, 0u32);
        let size = i16::from(self.size);
        if !st.exited {
            for _ in 0..steps {
                taken += 1;
                let mut reward = 0.0f32;
                // `below(rng, 2) == 0`, then `below(rng, 4)`, as `random_rollout_step` draws
                // them.
                let m = if rng.next_u32() >> 31 == 0 {
                    (rng.next_u32() >> 30) as usize
                } else {
                    self.policy_step(
                        &mut st,
                        |open| first_open(rx, ry, open),
                        &mut open,
                        lo,
                        &mut reward,
                    )
                };
                let (x, y) = (rx + MOVE_DX[m & 7], ry + MOVE_DY[m & 7]);
                // `apply_move`. The rover is on the grid, so a move leaves it only across the
                // edge it moves toward: a coordinate off [0, size) is that edge, and x = size
                // is east off the grid, the exit. Bitwise, not short-circuit: the short-circuit
                // form compiles to a branch per test, on a direction that half the moves draw
                // at random, which no predictor learns.
                let inside = ((x as u16) < size as u16) & ((y as u16) < size as u16);
                let exit = x >= size;
                rx = if inside { x } else { rx };
                ry = if inside { y } else { ry };
                if exit {
                    reward = 10.0;
                }
                g += disc * reward;
                disc *= GAMMA;
                if exit {
                    break;
                }
            }
        }
        (g, taken)
    }

    /// One step of the rollout policy (not a random move) on `st` in place, `open` the mask of
    /// rocks whose evidence is at least `lo` and `first_open(open)` the [`NearestTable`] entry of
    /// the nearest of them: samples or checks the rock under the rover (writing the reward,
    /// updating `open`) and returns [`NO_MOVE`], or returns the move toward the nearest open
    /// rock (east when none is left).
    #[inline(always)]
    fn policy_step(
        &self,
        st: &mut RsState,
        first_open: impl Fn(u32) -> Option<u8>,
        open: &mut u32,
        lo: i8,
        reward: &mut f32,
    ) -> usize {
        if *open == 0 {
            return 2;
        }
        let Some(entry) = first_open(*open) else {
            return 2;
        };
        let (i, mv) = (usize::from(entry & 15), usize::from(entry >> 4));
        if mv == NO_MOVE {
            let e = st.evidence(i);
            if e > self.rollout_confidence {
                if let Some(x) = st.evidence.get_mut(i) {
                    *x = SAMPLED;
                }
                let (rocks, r) = sample_rock(st.rocks, i, 10.0);
                st.rocks = rocks;
                *reward = r;
                *open &= !(1 << i);
            } else {
                // A check at distance 0: the outcome is the truth, with the evidence of
                // `check_evidence` at squared distance 0 (the table's first entry: no call,
                // which would cost the loop its registers).
                let llr = self.accuracy.llr[0];
                st.add_evidence(i, if st.is_good(i) { llr } else { -llr });
                if st.evidence(i) < lo {
                    *open &= !(1 << i);
                }
            }
        }
        mv
    }

    /// The general rollout loop (any share of random moves), on one state in place: its
    /// return, the steps it took, and the discount after them with the state it ended in
    /// (which [`Self::rollout_to_leaf`] values).
    #[inline(always)]
    fn policy_rollout<R: RngCore>(
        &self,
        s: &RsState,
        steps: usize,
        rng: &mut R,
    ) -> (f32, u32, f32, RsState) {
        let mut st = *s;
        let (mut g, mut disc, mut taken) = (0.0f32, 1.0f32, 0u32);
        let cells = self.layout.cells();
        for _ in 0..steps {
            if st.exited {
                break;
            }
            taken += 1;
            let mut reward = 0.0f32;
            let mv = if self.random_rollout_step(rng) {
                Move::from_action(below(rng, 4) as u8)
            } else {
                let (target, here) = match self.nearest_open_rock(&st) {
                    Some((i, 0)) => (None, st.evidence.get(i).map(|&e| (i, e))),
                    Some((i, _)) => (cells.get(i).copied(), None),
                    None => (None, None),
                };
                match here {
                    Some((i, e)) if e > self.rollout_confidence => {
                        // Sample the rock under the rover.
                        if let Some(x) = st.evidence.get_mut(i) {
                            *x = SAMPLED;
                        }
                        let (rocks, r) = sample_rock(st.rocks, i, 10.0);
                        st.rocks = rocks;
                        reward = r;
                        None
                    }
                    Some((i, _)) => {
                        // Check it, at distance 0: the outcome is the truth.
                        let llr = self.check_evidence(st.rover, i);
                        st.add_evidence(i, if st.is_good(i) { llr } else { -llr });
                        None
                    }
                    None => Move::from_action(match target {
                        Some(c) if c.x > st.rover.x => 2,
                        Some(c) if c.x < st.rover.x => 3,
                        Some(c) if c.y > st.rover.y => 0,
                        Some(c) if c.y < st.rover.y => 1,
                        _ => 2,
                    }),
                }
            };
            if let Some(m) = mv {
                match apply_move(st.rover, m, self.size, self.size) {
                    MoveOutcome::To(c) => st.rover = c,
                    MoveOutcome::Exit => {
                        st.exited = true;
                        reward = 10.0;
                    }
                    MoveOutcome::Blocked => {}
                }
            }
            g += disc * reward;
            disc *= GAMMA;
        }
        (g, taken, disc, st)
    }

    fn check_rock(&self, a: Action) -> Option<usize> {
        let i = usize::from(a.checked_sub(CHECK_BASE)?);
        (i < self.num_rocks()).then_some(i)
    }
}

impl Problem for RockSample {
    type State = RsState;
    type Obs = u8;

    fn seal_tables(&self, s: &mut shm_core::integrity::Seal) {
        s.u32(u32::from(self.size) | self.start.word() << 8);
        self.layout.seal(s);
        s.f32(self.half_efficiency);
        // The rollout's and the tree's settings steer every decision too.
        s.u32(u32::from(self.rollout_random) | (self.rollout_confidence as u8 as u32) << 8);
        // Sealed only when set, so that every other configuration seals as it did before.
        #[cfg(feature = "rollout-leaf")]
        if self.rollout_leaf != leaf::ROLLOUT_LEAF_OFF {
            s.u32(0x1eaf_0000 | u32::from(self.rollout_leaf));
        }
        match self.tree_prior {
            None => s.u32(0),
            Some(p) => {
                // The un-pruning count is sealed only when set, so that a prior without
                // it seals as it did before the count existed.
                let unpruned = p.unprune_at != u32::MAX;
                s.u32(
                    1 | u32::from(p.exclusive) << 1
                        | u32::from(unpruned) << 2
                        | (p.sure as u8 as u32) << 8,
                );
                s.f32(p.visits);
                s.f32(p.value);
                if unpruned {
                    s.u32(p.unprune_at);
                }
            }
        }
        for (e, l) in self.accuracy.eta.iter().zip(&self.accuracy.llr) {
            s.f32(*e);
            s.f32(*l);
        }
        for row in &self.nearest.order {
            s.bytes(row);
        }
        #[cfg(feature = "rollout-table")]
        self.first_open.seal(self.size, self.num_rocks(), s);
    }

    fn seal_state(&self, st: &RsState, s: &mut shm_core::integrity::Seal) {
        s.u32(st.rover.word() | u32::from(st.exited) << 16);
        s.u32(st.rocks);
        s.bytes(&st.evidence.map(|e| e as u8));
    }

    fn num_actions(&self) -> usize {
        usize::from(CHECK_BASE) + self.num_rocks().min(MAX_ROCKS)
    }

    /// East: every step east brings the rover nearer the exit, which ends the episode with
    /// the exit reward; it is legal everywhere.
    fn safe_action(&self, _s: &RsState) -> Action {
        2
    }

    fn discount(&self) -> f32 {
        GAMMA
    }

    #[inline]
    fn is_terminal(&self, s: &RsState) -> bool {
        s.exited
    }

    #[inline]
    fn step<R: RngCore>(&self, s: &RsState, a: Action, _rng: &mut R) -> Step<RsState> {
        let mut next = *s;
        if s.exited {
            return Step {
                state: next,
                reward: 0.0,
            };
        }
        let reward = match grid_action(&self.layout, s.rover, a, self.size) {
            GridAction::Moved(c) => {
                next.rover = c;
                0.0
            }
            GridAction::Exited => {
                next.exited = true;
                10.0
            }
            GridAction::Blocked | GridAction::Sample(None) => 0.0,
            GridAction::Sample(Some(i)) => {
                if let Some(e) = next.evidence.get_mut(i) {
                    *e = SAMPLED;
                }
                let (rocks, r) = sample_rock(s.rocks, i, 10.0);
                next.rocks = rocks;
                r
            }
            GridAction::Other => {
                if let Some(i) = self.check_rock(a) {
                    if self.layout.cell(i) == Some(s.rover) {
                        // An exact check: its only possible outcome is the truth.
                        let o = if s.is_good(i) { GOOD } else { BAD };
                        self.observe_into_state(&mut next, a, &o);
                    }
                }
                0.0
            }
        };
        Step {
            state: next,
            reward,
        }
    }

    fn is_sensing(&self, a: Action) -> bool {
        self.check_rock(a).is_some()
    }

    fn sample_observation<R: RngCore>(&self, s: &RsState, a: Action, rng: &mut R) -> u8 {
        let Some(i) = self.check_rock(a) else {
            return NONE;
        };
        let truth = s.is_good(i);
        let correct = bernoulli(rng, self.check_accuracy(s.rover, i));
        if truth == correct {
            GOOD
        } else {
            BAD
        }
    }

    fn observation_log_likelihood(&self, o: &u8, s: &RsState, a: Action) -> f32 {
        let Some(i) = self.check_rock(a) else {
            return if *o == NONE { 0.0 } else { f32::NEG_INFINITY };
        };
        let eta = self.check_accuracy(s.rover, i);
        let says_good = match *o {
            GOOD => true,
            BAD => false,
            _ => return f32::NEG_INFINITY,
        };
        let p = if says_good == s.is_good(i) {
            eta
        } else {
            1.0 - eta
        };
        if p > 0.0 {
            libm::logf(p)
        } else {
            f32::NEG_INFINITY
        }
    }

    fn validate_observation(&self, o: &u8, a: Action) -> Result<(), ObservationError> {
        if usize::from(a) >= self.num_actions() {
            return Err(ObservationError::NoSuchAction);
        }
        match (self.is_sensing(a), *o) {
            (true, GOOD | BAD) | (false, NONE) => Ok(()),
            (false, _) => Err(ObservationError::UnexpectedObservation),
            (true, _) => Err(ObservationError::OutOfRange),
        }
    }

    fn num_inferred(&self, a: Action) -> usize {
        if self.is_sensing(a) {
            2
        } else {
            1
        }
    }

    fn expected_observation(&self, s: &RsState, a: Action) -> u8 {
        match self.check_rock(a) {
            Some(i) if s.is_good(i) => GOOD,
            Some(_) => BAD,
            None => NONE,
        }
    }

    fn inferred_posterior(&self, _o: &u8, s: &RsState, a: Action, out: &mut [f32; MAX_INFERRED]) {
        out[0] = self.inferred_prior(s, a, 0);
        out[1] = self.inferred_prior(s, a, 1);
    }

    /// The sensor reports the inferred property itself: good is ỹ = 0, bad ỹ = 1.
    fn observed_branch(&self, o: &u8, _s_next: &RsState, _a: Action) -> usize {
        inferred_of(*o).unwrap_or(0)
    }

    fn inferred_prior(&self, s: &RsState, a: Action, y_tilde: usize) -> f32 {
        let Some(i) = self.check_rock(a) else {
            return if y_tilde == 0 { 1.0 } else { 0.0 };
        };
        let eta = self.check_accuracy(s.rover, i);
        // ỹ = 0 is "good", ỹ = 1 is "bad".
        let p_good = if s.is_good(i) { eta } else { 1.0 - eta };
        match y_tilde {
            0 => p_good,
            1 => 1.0 - p_good,
            _ => 0.0,
        }
    }

    fn legal_actions(&self, s: &RsState) -> u32 {
        let mut m = 1u32 << 2; // East is always possible (it may exit).
        if s.rover.y + 1 < self.size {
            m |= 1 << 0;
        }
        if s.rover.y > 0 {
            m |= 1 << 1;
        }
        if s.rover.x > 0 {
            m |= 1 << 3;
        }
        // The rocks never sampled, over the whole record and then masked to the layout: a
        // fixed-length loop, which compiles to a vector compare (the search asks at every
        // node it visits).
        let mut sampled = 0u32;
        for (i, &e) in s.evidence.iter().enumerate() {
            sampled |= u32::from(e == SAMPLED) << i;
        }
        let unsampled = !sampled & self.rock_mask();
        if let Some(i) = self.rock_under(s.rover) {
            if unsampled >> i & 1 != 0 {
                m |= 1 << SAMPLE;
            }
        }
        m | unsampled << CHECK_BASE
    }

    fn action_prior(&self, s: &RsState) -> ActionPrior {
        match self.tree_prior {
            Some(p) => ActionPrior {
                mask: self.preferred_actions(s, p.sure),
                visits: p.visits,
                value: p.value,
                exclusive: p.exclusive,
                unprune_at: p.unprune_at,
            },
            None => ActionPrior::NONE,
        }
    }

    fn is_valid_state(&self, s: &RsState) -> bool {
        let k = self.num_rocks();
        s.rover.x < self.size
            && s.rover.y < self.size
            && s.rocks & !self.rock_mask() == 0
            && s.evidence.iter().skip(k).all(|&e| e == 0)
            && (0..k).all(|i| s.evidence(i) != SAMPLED || !s.is_good(i))
    }

    fn observe_into_state(&self, s: &mut RsState, a: Action, o: &u8) {
        if let (Some(_), Some(y)) = (self.check_rock(a), inferred_of(*o)) {
            self.infer_into_state(s, a, y);
        }
    }

    fn infer_into_state(&self, s: &mut RsState, a: Action, y_tilde: usize) {
        let Some(i) = self.check_rock(a) else {
            return;
        };
        let llr = self.check_evidence(s.rover, i);
        s.add_evidence(i, if y_tilde == 0 { llr } else { -llr });
    }

    /// The default rollout loop specialised to RockSample: the policy's choice and its
    /// transition in one pass over the rocks, on one state in place (no `Step` per step). It
    /// draws and computes exactly what the default loop over [`Self::rollout_action`] and
    /// [`Self::step`] does (a test compares the two on random states).
    fn rollout<R: RngCore>(&self, s: &RsState, steps: usize, rng: &mut R) -> (f32, u32) {
        #[cfg(feature = "rollout-leaf")]
        if self.rollout_leaf != leaf::ROLLOUT_LEAF_OFF {
            return self.rollout_to_leaf(s, steps, rng);
        }
        if self.rollout_random == DEFAULT_ROLLOUT_RANDOM {
            if let Some(done) = self.rollout_half_random(s, steps, rng) {
                return done;
            }
        }
        let (g, taken, _, _) = self.policy_rollout(s, steps, rng);
        (g, taken)
    }

    #[inline]
    fn rollout_action<R: RngCore>(&self, s: &RsState, rng: &mut R) -> Action {
        if self.random_rollout_step(rng) {
            return below(rng, 4) as Action;
        }
        // The rock under the rover decides at once if it is believed good (sample) or
        // unknown (check); otherwise the target is the nearest rock not believed bad.
        let target = match self.nearest_open_rock(s) {
            Some((i, 0)) => {
                return if s.evidence(i) > self.rollout_confidence {
                    SAMPLE
                } else {
                    CHECK_BASE + i as u8
                };
            }
            Some((i, _)) => self.layout.cell(i),
            None => None,
        };
        match target {
            Some(c) if c.x > s.rover.x => 2,
            Some(c) if c.x < s.rover.x => 3,
            Some(c) if c.y > s.rover.y => 0,
            Some(c) if c.y < s.rover.y => 1,
            _ => 2,
        }
    }
}

/// Maps an observation to the inferred-property index used by the SHM tree (good 0, bad 1).
pub fn inferred_of(o: u8) -> Option<usize> {
    match o {
        GOOD => Some(0),
        BAD => Some(1),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shm_core::rng::rng_from_seed;

    /// The default rollout loop of `Problem::rollout`, written out.
    fn plain_rollout(p: &RockSample, s: &RsState, steps: usize, seed: u64) -> (f32, u32, u32) {
        let mut rng = rng_from_seed(seed);
        let (mut s, mut g, mut disc, mut n) = (*s, 0.0f32, 1.0f32, 0u32);
        for _ in 0..steps {
            if p.is_terminal(&s) {
                break;
            }
            let a = p.rollout_action(&s, &mut rng);
            let step = p.step(&s, a, &mut rng);
            n += 1;
            g += disc * step.reward;
            disc *= p.discount();
            s = step.state;
        }
        (g, n, rng.next_u32())
    }

    #[test]
    fn the_specialised_rollout_is_the_default_loop_bit_for_bit() {
        // The first three take the table-driven loop of the default ½ random moves (RS(7,8),
        // RS(11,11), and RS(7,8) with a confidence threshold), the others the general loop.
        // With the `rollout-table` feature the two RS(7,8) read the first-open table, and
        // RS(11,11) (11 rocks) scans its rows as the firmware does.
        let mut problems = [RockSample::rs_7_8(); 6];
        problems[1] = RockSample::rs_11_11();
        assert!(problems[2].set_rollout_confidence(16));
        for (p, pct) in problems.iter_mut().skip(3).zip([0u8, 25, 100]) {
            assert!(p.set_rollout_random(pct));
        }
        assert!(!RockSample::rs_7_8().set_rollout_random(101));
        for p in problems {
            let mut draw = rng_from_seed(41);
            for k in 0..400u64 {
                // Random start states with random records (unknown, believed good or bad,
                // sampled) so that every branch of the policy is taken.
                let mut s = p.sample_initial(&mut draw);
                s.rover = Cell::new(below(&mut draw, 7) as u8, below(&mut draw, 7) as u8);
                for i in 0..p.num_rocks() {
                    s.evidence[i] = match below(&mut draw, 6) {
                        0 => 0,
                        1 => 20,
                        2 => -20,
                        3 => 10,
                        4 => -10,
                        _ => {
                            s.rocks &= !(1 << i);
                            SAMPLED
                        }
                    };
                }
                let steps = 1 + below(&mut draw, 60);
                let want = plain_rollout(&p, &s, steps, k);
                let mut rng = rng_from_seed(k);
                let (g, n) = p.rollout(&s, steps, &mut rng);
                assert_eq!(
                    (g.to_bits(), n, rng.next_u32()),
                    (want.0.to_bits(), want.1, want.2)
                );
            }
        }
    }

    /// The first-open table is the row scan it replaces at every cell of the grid and every
    /// mask of its rocks, on layouts of up to 8 rocks (a layout change refills it), and every
    /// row it reads is sealed up to its last entry read.
    #[cfg(feature = "rollout-table")]
    #[test]
    #[allow(clippy::unwrap_used)]
    fn the_first_open_table_is_the_row_scan_and_sealed() {
        let mut p = RockSample::rs_7_8();
        for layout in 0..3 {
            if layout == 1 {
                p.set_layout(
                    5,
                    Cell::new(0, 2),
                    RockLayout::new(&[Cell::new(4, 4), Cell::new(1, 2)], 5, 5).unwrap(),
                );
            } else if layout == 2 {
                p = RockSample::new(16, Cell::new(0, 0), &[Cell::new(15, 15)]).unwrap();
            }
            let (size, k) = (i16::from(p.size), p.num_rocks());
            let seal = |p: &RockSample| {
                let mut s = shm_core::integrity::Seal::new();
                p.seal_tables(&mut s);
                s.value()
            };
            let sealed = seal(&p);
            for y in 0..size {
                for x in 0..size {
                    let row = p.nearest.row(x, y);
                    for open in 0..1u32 << k {
                        let want = first_open_in(row, open).unwrap_or(EAST_ENTRY);
                        assert_eq!(p.first_open.get(x, y, open), want, "({x}, {y}) {open:#b}");
                    }
                    let mut q = p;
                    let c = ((y as usize) << 4 | x as usize, (1usize << k) - 1);
                    q.first_open.entry[c.0][c.1] ^= 0x40;
                    assert_ne!(seal(&q), sealed, "({x}, {y}) unsealed");
                }
            }
        }
    }

    #[test]
    fn canonical_layouts_are_valid() {
        assert_eq!(RockSample::rs_7_8().num_rocks(), 8);
        assert_eq!(RockSample::rs_11_11().num_rocks(), 11);
        let p = RockSample::rs_15_15(1);
        assert_eq!(p.num_rocks(), 15);
        assert_eq!(p.num_actions(), 20);
        assert!(!p.layout().cells().contains(&p.start()));
    }

    #[test]
    fn rewards_follow_the_rules() {
        let p = RockSample::rs_7_8();
        let mut rng = rng_from_seed(0);
        // Rock 1 is at (0, 1); start is (0, 3). Walk south twice and sample.
        let mut s = p.initial_state(0b10);
        s = p.step(&s, 1, &mut rng).state;
        s = p.step(&s, 1, &mut rng).state;
        assert_eq!(s.rover, Cell::new(0, 1));
        let r = p.step(&s, SAMPLE, &mut rng);
        assert_eq!(r.reward, 10.0);
        assert!(!r.state.is_good(1));
        assert_eq!(p.step(&r.state, SAMPLE, &mut rng).reward, -10.0);
        // Exit east.
        let mut e = p.initial_state(0);
        e.rover = Cell::new(6, 3);
        let out = p.step(&e, 2, &mut rng);
        assert!(out.state.exited && out.reward == 10.0);
        assert!(p.is_terminal(&out.state));
        // Blocked west edge.
        let w = p.step(&p.initial_state(0), 3, &mut rng);
        assert_eq!(w.state.rover, Cell::new(0, 3));
    }

    #[test]
    fn check_accuracy_and_branch_probabilities() {
        let p = RockSample::rs_7_8();
        let at = Cell::new(2, 0);
        assert!((p.check_accuracy(at, 0) - 1.0).abs() < 1e-6);
        let s = RsState {
            rover: Cell::new(0, 3),
            rocks: 1,
            ..RsState::INIT
        };
        let mut out = [0.0; MAX_INFERRED];
        p.inferred_posterior(&GOOD, &s, CHECK_BASE, &mut out);
        assert!((out[0] + out[1] - 1.0).abs() < 1e-6);
        assert!(out[0] > 0.5);
        let ll_g = p.observation_log_likelihood(&GOOD, &s, CHECK_BASE);
        assert!((libm::expf(ll_g) - out[0]).abs() < 1e-6);
    }

    #[test]
    fn evidence_record_follows_checks_and_sampling() {
        let p = RockSample::rs_7_8();
        let mut rng = rng_from_seed(0);
        let mut s = p.initial_state(0b1);
        p.observe_into_state(&mut s, CHECK_BASE, &GOOD);
        assert!(s.evidence(0) > 0);
        p.observe_into_state(&mut s, CHECK_BASE, &BAD);
        assert_eq!(
            s.evidence(0),
            0,
            "one good and one bad check at the same distance cancel"
        );
        // Walk to rock 0 at (2, 0): an exact check there folds in the truth by itself.
        for a in [1, 1, 1, 2, 2] {
            s = p.step(&s, a, &mut rng).state;
        }
        assert_eq!(s.rover, Cell::new(2, 0));
        s = p.step(&s, CHECK_BASE, &mut rng).state;
        assert!(s.evidence(0) > 50);
        s = p.step(&s, SAMPLE, &mut rng).state;
        assert_eq!(s.evidence(0), SAMPLED);
        assert_eq!(
            p.legal_actions(&s) & (1 << SAMPLE),
            0,
            "a sampled rock cannot be sampled"
        );
        assert_eq!(p.legal_actions(&s) & (1 << CHECK_BASE), 0);
        assert_eq!(p.legal_actions(&s) & (1 << 1), 0, "south edge blocks");
    }

    #[test]
    fn observations_are_validated() {
        let p = RockSample::rs_7_8();
        assert_eq!(p.validate_observation(&GOOD, 5), Ok(()));
        assert_eq!(
            p.validate_observation(&GOOD, 0),
            Err(ObservationError::UnexpectedObservation)
        );
        assert_eq!(
            p.validate_observation(&7, 5),
            Err(ObservationError::OutOfRange)
        );
        assert_eq!(
            p.validate_observation(&GOOD, 99),
            Err(ObservationError::NoSuchAction)
        );
    }

    #[test]
    #[allow(clippy::unwrap_used)]
    fn max_encoded_len_is_exact() {
        let s = RsState {
            rover: Cell::new(255, 255),
            rocks: u32::MAX,
            exited: true,
            evidence: [i8::MIN; MAX_ROCKS],
        };
        let mut buf = [0u8; 128];
        let n = postcard::to_slice(&s, &mut buf).unwrap().len();
        assert_eq!(n, RsState::MAX_ENCODED_LEN);
    }

    const PRIOR: TreePrior = TreePrior {
        visits: 0.0,
        value: 0.0,
        exclusive: true,
        unprune_at: u32::MAX,
        sure: 16,
    };

    fn check_bit(i: usize) -> u32 {
        1 << (usize::from(CHECK_BASE) + i)
    }

    #[test]
    fn the_tree_prior_is_off_unless_set_and_refuses_nonsense() {
        let mut p = RockSample::rs_7_8();
        assert_eq!(p.action_prior(&p.initial_state(0)), ActionPrior::NONE);
        for bad in [
            TreePrior {
                visits: -1.0,
                ..PRIOR
            },
            TreePrior {
                visits: f32::NAN,
                ..PRIOR
            },
            TreePrior {
                value: f32::INFINITY,
                ..PRIOR
            },
            TreePrior { sure: -1, ..PRIOR },
        ] {
            assert!(!p.set_tree_prior(Some(bad)), "{bad:?}");
            assert_eq!(p.tree_prior(), None);
        }
        assert!(p.set_tree_prior(Some(PRIOR)));
        let a = p.action_prior(&p.initial_state(0));
        assert_eq!((a.visits, a.value, a.exclusive), (0.0, 0.0, true));
        assert_eq!(a.unprune_at, u32::MAX);
        let unpruned = TreePrior {
            unprune_at: 4000,
            ..PRIOR
        };
        assert!(p.set_tree_prior(Some(unpruned)));
        assert_eq!(p.action_prior(&p.initial_state(0)).unprune_at, 4000);
        assert!(p.set_tree_prior(None));
        assert_eq!(p.action_prior(&p.initial_state(0)), ActionPrior::NONE);
    }

    #[test]
    fn preferred_actions_follow_the_record() {
        let mut p = RockSample::rs_7_8();
        assert!(p.set_tree_prior(Some(PRIOR)));
        let mask = |s: &RsState| p.action_prior(s).mask;
        // The start (0, 3): every rock unknown, so every check; rocks lie north, south and
        // east, none west.
        let start = p.initial_state(0);
        let checks: u32 = (0..8).map(check_bit).sum();
        assert_eq!(mask(&start), checks | 1 << 0 | 1 << 1 | 1 << 2);
        // Known rocks are not checked again; a rock believed bad draws the rover nowhere.
        let mut s = start;
        s.evidence = [
            -40, -40, -40, -40, -40, -40, -40, 16, 0, 0, 0, 0, 0, 0, 0, 0,
        ];
        // Only rock 7 at (1, 6) is open: north and east; no check is uncertain.
        assert_eq!(mask(&s), 1 << 0 | 1 << 2);
        s.evidence[7] = 15;
        assert_eq!(mask(&s), 1 << 0 | 1 << 2 | check_bit(7));
        // On a rock believed good: sample, and nothing else.
        s.rover = Cell::new(1, 6);
        s.evidence[7] = 16;
        assert_eq!(mask(&s), 1 << SAMPLE);
        // On an uncertain rock: check it (no move is needed to reach it).
        s.evidence[7] = 3;
        assert_eq!(mask(&s), check_bit(7));
        // Every rock sampled or believed bad: the exit.
        s.evidence[7] = SAMPLED;
        assert_eq!(mask(&s), 1 << 2);
        // The mask reads only the record: the hidden qualities change nothing.
        let mut t = s;
        t.rocks = 0xFF;
        t.evidence[7] = 3;
        s.evidence[7] = 3;
        assert_eq!(mask(&s), mask(&t));
    }

    /// The legal actions are the moves off no edge, the sample on an unsampled rock under the
    /// rover and the checks of unsampled rocks: never an action the instance does not have,
    /// as a direct count over the record says.
    #[test]
    fn legal_actions_are_the_unsampled_rocks_checks_and_the_moves() {
        let mut draw = rng_from_seed(12);
        for p in [RockSample::rs_7_8(), RockSample::rs_11_11()] {
            for _ in 0..500 {
                let mut s = p.sample_initial(&mut draw);
                let side = usize::from(p.size);
                s.rover = Cell::new(below(&mut draw, side) as u8, below(&mut draw, side) as u8);
                if below(&mut draw, 3) == 0 {
                    s.rover = p.layout.cells()[below(&mut draw, p.num_rocks())];
                }
                for i in 0..p.num_rocks() {
                    if below(&mut draw, 3) == 0 {
                        s.evidence[i] = SAMPLED;
                        s.rocks &= !(1 << i);
                    }
                }
                let m = p.legal_actions(&s);
                assert_eq!(m >> p.num_actions(), 0, "{m:b}");
                let mut want = 1 << 2;
                want |= u32::from(s.rover.y + 1 < p.size) | u32::from(s.rover.y > 0) << 1;
                want |= u32::from(s.rover.x > 0) << 3;
                for (i, c) in p.layout.cells().iter().enumerate() {
                    if s.evidence[i] != SAMPLED {
                        want |= 1 << (usize::from(CHECK_BASE) + i);
                        if *c == s.rover {
                            want |= 1 << SAMPLE;
                        }
                    }
                }
                assert_eq!(m, want, "{s:?}");
            }
        }
    }

    /// `rock_under` reads the nearest-rock table on grids that fit it: it must name the
    /// layout's rock at every cell, and none where there is none.
    #[test]
    #[allow(clippy::unwrap_used)]
    fn the_rock_under_the_rover_is_the_layouts() {
        let problems = [
            RockSample::rs_7_8(),
            RockSample::rs_11_11(),
            RockSample::rs_15_15(1),
            RockSample::rs_15_15(7),
            RockSample::PLACEHOLDER,
            // No rocks, on a filled table: every row is padding.
            RockSample::new(5, Cell::new(0, 2), &[]).unwrap(),
        ];
        for p in &problems {
            let mut rocks = 0;
            for x in 0..p.size {
                for y in 0..p.size {
                    let c = Cell::new(x, y);
                    assert_eq!(p.rock_under(c), p.layout.rock_at(c), "{c:?}");
                    rocks += usize::from(p.rock_under(c).is_some());
                }
            }
            assert_eq!(rocks, p.num_rocks());
        }
    }

    /// The instance is a firmware `static` (the rs78 configuration): its size is part of the
    /// RAM budget. The accuracy table (2 × 451 f32) and the nearest-rock table (256 × 16
    /// bytes) are most of it; the host's first-open table (256 × 256 bytes) is the rest.
    #[test]
    fn the_instance_size_is_pinned() {
        #[cfg(not(feature = "rollout-table"))]
        assert_eq!(core::mem::size_of::<RockSample>(), 7764);
        #[cfg(feature = "rollout-table")]
        assert_eq!(core::mem::size_of::<RockSample>(), 7764 + 256 * 256);
    }
}
