//! Cuprite geologic exploration: a rover maps chlorite on a 10 × 10 km grid of 100 m cells from
//! hyperspectral reflectance, with an observation model learned from USGS library spectra.
//!
//! ## The problem
//! * **Grid**: [`GRID`] × [`GRID`] cells of 100 m; x grows to the east, y to the north. The rover
//!   starts at the north-west corner [`START`] = (0, 9) and must reach the south-east corner
//!   [`GOAL`] = (9, 0).
//! * **Rocks**: [`NUM_ROCKS`] rocks at distinct cells drawn from a seed (never on the start or
//!   the goal). Each rock's mineral is one of the five classes of [`CLASS_NAMES`] with
//!   P(chlorite) = 0.2 and the other four sharing 0.8 equally (so the prior is uniform over the
//!   five classes). Minerals never change.
//! * **Actions**: `0` North, `1` South, `2` East, `3` West, `4 + i` sense rock i (from wherever
//!   the rover is: the quality of the spectrum falls with the distance, see below). A move off
//!   the grid is blocked (the rover stays).
//! * **Budget**: every action takes one step; the mission has [`BUDGET`] = 2 × Manhattan(start,
//!   goal) = 36 steps. The *budget shield* ([`Cuprite::shield`]) makes the goal reachable from
//!   every state: an action after which the remaining steps would not cover the Manhattan
//!   distance to the goal is replaced by a move towards the goal (south first, then east). So
//!   every policy, however random, reaches the goal within the budget. A sensing action that the
//!   shield replaces senses nothing (the state records it in [`CupriteState::forced`] and the
//!   observation is the null vector).
//!
//! ## Rewards
//! A per-step penalty [`CupriteRewards::step`] on every action, a terminal reward
//! [`CupriteRewards::goal`] on reaching the goal, and a *detection* reward for sensing chlorite:
//!
//! R(s, sense i) = R_det · w(yᵢ) · (1 − rᵢ) · κ(ℓ),  w(chlorite) = 1, w(other) = w₀
//!
//! where ℓ is the distance level of this measurement, κ(ℓ) ∈ [0, 1] the *information quality*
//! of a level (the mutual information between the chlorite indicator and the classified label
//! at that level under the prior, divided by the prior entropy H(0.2); computed from the
//! confusion table of the model, made non-increasing in ℓ), and rᵢ ∈ [0, 1] how much of rock
//! i's chlorite question the readings so far resolved ([`CupriteState::resolved`], stored in
//! 1/255 steps; the reward pays the stored increase, [`Cuprite::resolve`]). A reading then
//! resolves the fraction κ(ℓ) of what is still open: rᵢ ← rᵢ + (1 − rᵢ) κ(ℓ), so n readings
//! resolve 1 − Π (1 − κ(ℓⱼ)). This is exact for an erasure channel with the same information
//! per reading, and it is the simplest law under which every reading, an independent draw, is
//! worth something, closer ones more, and no rock pays more than once in total. (The first
//! design paid a rock once per distance level, κ(ℓ) − κ(best level so far): a second reading
//! from the same range was worth nothing, which cost SHM information at weak sensors; see
//! docs/cuprite.md, "Sensitivity: sensor quality sweep".) w₀ = [`CupriteRewards::other`] < 1
//! values learning that a rock is *not* chlorite less than finding chlorite. The reward depends
//! on the hidden mineral, as RockSample's Sample does: that is what gives information its value
//! in a state-based reward. The planner therefore senses from afar to learn which rocks are
//! likely chlorite, then detours to confirm those up close, which is the adaptive behaviour the
//! study measures. The study's metric is not this reward but the information gain computed
//! from the belief.
//!
//! ## Observation model P_θ(o | y, s')
//! A spectrum is a vector in the (whitened) PCA space of the trained model, `dim ≤` [`OBS_DIM`].
//! Class y has the trained low-rank Gaussian N(μ_y, Σ_y), Σ_y = diag(d_y) + U_y U_yᵀ. Sensing
//! rock i from the rover's cell adds isotropic distance noise:
//!
//! o ~ N(μ_y, Σ_y + δ(ℓ) I),  δ(ℓ) = η · ℓ²,  ℓ = min(round(‖rover − rockᵢ‖₂ / 1 cell), L − 1)
//!
//! with η ([`CupriteModel::noise_per_cell2`]) stored in the model blob and L = [`NUM_LEVELS`]
//! levels (distances 0 … 13 cells; the grid diagonal is 12.7). Noise standard deviation growing
//! linearly with range is what a passive spectrometer with a fixed aperture sees as its footprint
//! mixes in more of the surroundings and the signal-to-noise ratio falls. The L × 5 inflated
//! Gaussians are built once at construction, so a likelihood in the hot path is one O(d·r)
//! Woodbury evaluation.
//!
//! ## Inferred properties (SHM branching)
//! Ỹ = the five classes. P(ỹ | s', a) is the confusion table of the model: the probability that
//! the maximum-likelihood classifier (uniform class prior) labels a spectrum of class y sensed at
//! level ℓ as ỹ, estimated offline by Monte Carlo and stored in the blob (a table lookup here).
//! The expected observation o_exp of a state is the class mean μ_y, so
//! P(ỹ | o_exp, s', a) ∝ N(μ_y; μ_ỹ, Σ_ỹ + δ(ℓ) I) · P(ỹ | y, ℓ) depends only on (ℓ, y) and is
//! tabulated at construction. The target of the study is y ∈ {chlorite, not chlorite}; the
//! planner branches on the five ỹ with the paper's ε = 10⁻⁶ ([`EPSILON`]).
//!
//! ## Rollout policy
//! Looks only at the fully observable part of the state (rover, step count, how resolved each
//! rock is), never at minerals: sense a rock at the current or a neighbouring cell that is less
//! resolved than one reading from there would leave it (that is, not yet sensed that closely);
//! otherwise move towards the nearest rock less resolved than one reading from a neighbouring
//! cell leaves it (half the time) or make a random move; the shield brings it home.

use serde::{Deserialize, Serialize};

use crate::grid::{apply_move, Cell, LayoutError, Move, MoveOutcome, RockLayout};
use rand_core::RngCore;
use shm_core::belief::{FactoredProblem, HypothesisMap};
use shm_core::codec::{self, BlobKind, ClassModelWire, CodecError};
use shm_core::integrity::Seal;
use shm_core::math::binary_entropy;
use shm_core::model::pca::check_orthonormal_rows;
use shm_core::model::{
    within_magnitude, ClassConditional, LowRankGaussian, ModelError, Pca, MAX_VARIANCE,
};
use shm_core::problem::{Action, ConstInit, ObservationError, Problem, Step, MAX_INFERRED};
use shm_core::rng::{below, bernoulli};

/// Number of mineral classes |Y| = |Ỹ|.
pub const NUM_CLASSES: usize = 5;
/// The classes in index order.
pub const CLASS_NAMES: [&str; NUM_CLASSES] = [
    "chlorite",
    "montmorillonite",
    "almandine",
    "clinochlore",
    "hypersthene",
];
/// Index of chlorite, the target class.
pub const CHLORITE: usize = 0;
/// Capacity of the model space (PCA output dimension).
pub const OBS_DIM: usize = 8;
/// Capacity of the rank of the class covariance factors.
pub const RANK: usize = 4;
/// Capacity of the raw spectrum (AVIRIS channels).
pub const RAW_BANDS: usize = 224;
/// Number of distance levels (0 … 13 cells).
pub const NUM_LEVELS: usize = 14;
/// Grid side.
pub const GRID: u8 = 10;
/// Number of rocks.
pub const NUM_ROCKS: usize = 10;
/// Start cell (north-west corner).
pub const START: Cell = Cell::new(0, GRID - 1);
/// Goal cell (south-east corner).
pub const GOAL: Cell = Cell::new(GRID - 1, 0);
/// Step budget: twice the start–goal Manhattan distance.
pub const BUDGET: u8 = 2 * (2 * (GRID - 1));
/// First sensing action.
pub const SENSE_BASE: u8 = 4;
/// The paper's SHM branching threshold for this scenario.
pub const EPSILON: f32 = 1e-6;
/// Largest magnitude of an observation component accepted from outside.
pub const OBS_RANGE: f32 = 1.0e4;
/// [`CupriteState::resolved`] of a rock whose chlorite question is fully resolved.
pub const RESOLVED: u8 = u8::MAX;
/// Discount factor.
pub const GAMMA: f32 = 0.98;
/// Prior probability of each class (P(chlorite) = 0.2, the other four share 0.8).
pub const PRIOR: [f32; NUM_CLASSES] = [0.2; NUM_CLASSES];

/// The class model type of this scenario.
pub type ClassModel = ClassConditional<NUM_CLASSES, 1, OBS_DIM, RANK>;
/// The PCA type of this scenario.
pub type CupritePca = Pca<RAW_BANDS, OBS_DIM>;
/// A confusion (or posterior) table of one level: `t[y][ỹ]`.
pub type LevelTable = [[f32; NUM_CLASSES]; NUM_CLASSES];
/// An observation: a spectrum in model space (entries beyond the model dimension are zero).
pub type Spectrum = [f32; OBS_DIM];

/// The wire form of a trained Cuprite model ([`BlobKind::Scenario`] frame): the PCA and class
/// Gaussians, the distance-noise coefficient η and the per-level confusion tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CupriteModelWire {
    /// The PCA from raw spectra and one low-rank Gaussian per class.
    pub model: ClassModelWire<NUM_CLASSES, RAW_BANDS, OBS_DIM, RANK>,
    /// η of the distance noise δ(ℓ) = η ℓ².
    pub noise_per_cell2: f32,
    /// P(ỹ | y, ℓ) for ℓ = 0 … L − 1, each row a probability vector.
    pub confusion: heapless::Vec<LevelTable, NUM_LEVELS>,
}

/// A validated trained model: what `shm-sim train` writes and the scenario loads.
#[derive(Debug, Clone, PartialEq)]
pub struct CupriteModel {
    pca: CupritePca,
    classes: ClassModel,
    noise_per_cell2: f32,
    confusion: [LevelTable; NUM_LEVELS],
}

impl CupriteModel {
    /// Builds and validates a model.
    ///
    /// # Errors
    /// [`ModelError::LengthMismatch`] unless there are exactly [`NUM_CLASSES`] classes and
    /// [`NUM_LEVELS`] tables; [`ModelError::DimensionMismatch`] if the class dimension differs
    /// from the PCA's; [`ModelError::InvalidScale`] for a negative or non-finite η;
    /// [`ModelError::BadProbabilities`] for a confusion row that is not a probability vector;
    /// [`ModelError::OutOfRange`] for a class mean entry beyond [`OBS_RANGE`] (its expected
    /// spectrum could never be observed) or a class variance that the largest distance noise
    /// δ(L − 1) = η (L − 1)² takes beyond [`shm_core::model::MAX_VARIANCE`] (so that
    /// [`Cuprite::new`] cannot fail on a validated model for that reason). The parts themselves
    /// were validated by their constructors (non-finite, out-of-range and non-positive values,
    /// a projection that is not orthonormal).
    pub fn new(
        pca: CupritePca,
        classes: ClassModel,
        noise_per_cell2: f32,
        confusion: &[LevelTable],
    ) -> Result<Self, ModelError> {
        if classes.num_classes() != NUM_CLASSES || confusion.len() != NUM_LEVELS {
            return Err(ModelError::LengthMismatch);
        }
        if classes.dim() != pca.dim() {
            return Err(ModelError::DimensionMismatch);
        }
        let tables = checked_tables(&classes, noise_per_cell2, confusion)?;
        Ok(Self {
            pca,
            classes,
            noise_per_cell2,
            confusion: tables,
        })
    }

    /// Decodes and validates a [`BlobKind::Scenario`] frame written by `shm-sim train`.
    /// Allocation-free; the frame is checked completely first (see [`shm_core::codec`]).
    ///
    /// # Errors
    /// The frame errors of [`codec::decode`], and [`CodecError::Invalid`] for a well-formed but
    /// invalid model.
    pub fn from_blob(buf: &[u8]) -> Result<Self, CodecError> {
        let wire: CupriteModelWire = codec::decode(BlobKind::Scenario, buf)?;
        Self::from_wire(&wire)
    }

    /// Rebuilds the model from its wire form through the checked constructors.
    ///
    /// # Errors
    /// As for [`CupriteModel::from_blob`] after the frame.
    pub fn from_wire(wire: &CupriteModelWire) -> Result<Self, CodecError> {
        let (pca, classes) = wire.model.into_models()?;
        Ok(Self::new(
            pca,
            classes,
            wire.noise_per_cell2,
            &wire.confusion,
        )?)
    }

    /// The wire form.
    pub fn to_wire(&self) -> CupriteModelWire {
        let mut confusion = heapless::Vec::new();
        for t in &self.confusion {
            // NUM_LEVELS tables into a vector of capacity NUM_LEVELS: never full.
            if confusion.push(*t).is_err() {
                break;
            }
        }
        CupriteModelWire {
            model: ClassModelWire::from_models(&self.pca, &self.classes),
            noise_per_cell2: self.noise_per_cell2,
            confusion,
        }
    }

    /// Encodes the model as a [`BlobKind::Scenario`] frame into `buf`; returns its length.
    ///
    /// # Errors
    /// As for [`codec::encode`].
    pub fn encode(&self, buf: &mut [u8]) -> Result<usize, CodecError> {
        codec::encode(BlobKind::Scenario, &self.to_wire(), buf)
    }

    /// The projection from raw spectra to the model space.
    pub fn pca(&self) -> &CupritePca {
        &self.pca
    }

    /// The class Gaussians (without distance noise).
    pub fn classes(&self) -> &ClassModel {
        &self.classes
    }

    /// η of δ(ℓ) = η ℓ².
    pub fn noise_per_cell2(&self) -> f32 {
        self.noise_per_cell2
    }

    /// δ(ℓ) = η ℓ², the variance added to every model-space dimension at level ℓ.
    pub fn noise_variance(&self, level: usize) -> f32 {
        noise_at(self.noise_per_cell2, level)
    }

    /// P(ỹ | y, ℓ) of level `level` (the last level beyond the range).
    pub fn confusion(&self, level: usize) -> &LevelTable {
        let l = level.min(NUM_LEVELS - 1);
        &self.confusion[l]
    }
}

/// The checks of [`CupriteModel::new`] on the noise scale, the confusion tables and the class
/// models against the scenario's ranges (shared by both decoders, so that they refuse alike);
/// the tables as an array.
fn checked_tables(
    classes: &ClassModel,
    noise_per_cell2: f32,
    confusion: &[LevelTable],
) -> Result<[LevelTable; NUM_LEVELS], ModelError> {
    if confusion.len() != NUM_LEVELS {
        return Err(ModelError::LengthMismatch);
    }
    if !(noise_per_cell2.is_finite() && noise_per_cell2 >= 0.0) {
        return Err(ModelError::InvalidScale);
    }
    let mut tables = [[[0.0f32; NUM_CLASSES]; NUM_CLASSES]; NUM_LEVELS];
    for (dst, src) in tables.iter_mut().zip(confusion) {
        for row in src {
            shm_core::model::check_probabilities(row)?;
        }
        *dst = *src;
    }
    // The variance of the farthest level, computed as `with_added_diagonal` will compute it
    // (d + δ is monotone in δ, so the other levels are within it too).
    let delta_max = noise_at(noise_per_cell2, NUM_LEVELS - 1);
    for g in classes.classes().iter().filter_map(|m| m.component(0)) {
        if g.mean().iter().any(|x| x.abs() > OBS_RANGE) {
            return Err(ModelError::OutOfRange);
        }
        // δ = +∞ (η near f32::MAX) is refused too; NaN cannot occur (d and η are finite).
        if g.diag().iter().any(|&d| d + delta_max > MAX_VARIANCE) {
            return Err(ModelError::OutOfRange);
        }
    }
    Ok(tables)
}

/// The `f32` entries of one `heapless::Vec<f32, _>` as postcard wrote it (a varint length, then
/// each entry), read straight from the payload: the streaming decoder checks the projection's
/// orthonormality without holding its rows.
#[derive(Debug)]
struct WireRow<'a> {
    rest: &'a [u8],
    left: usize,
}

impl<'a> WireRow<'a> {
    /// The row starting at `bytes` (an already validated row: a bad one reads as empty).
    fn new(bytes: &'a [u8]) -> Self {
        match postcard::take_from_bytes::<u32>(bytes) {
            Ok((n, rest)) => Self {
                rest,
                left: n as usize,
            },
            Err(_) => Self { rest: &[], left: 0 },
        }
    }
}

impl Iterator for WireRow<'_> {
    type Item = f32;

    fn next(&mut self) -> Option<f32> {
        if self.left == 0 {
            return None;
        }
        let (x, rest) = postcard::take_from_bytes::<f32>(self.rest).ok()?;
        self.rest = rest;
        self.left -= 1;
        Some(x)
    }
}

/// Decodes a [`CupriteModelWire`] payload field by field, in postcard's order (the
/// projection's mean, its component rows one at a time, the classes, η, the confusion
/// tables), checking what [`CupriteModel::from_wire`] checks but holding at most one 224-float
/// row of the projection at a time: decoding the whole wire form (11 KB) by value kept several
/// copies of it on the stack (49 KB on RV32). The orthonormality check of the projection
/// ([`check_orthonormal_rows`], the same function `Pca`'s constructor uses, so the same bits
/// decide) reads the rows a second time straight from the payload bytes. `init_from_blob` against the two-step path is
/// tested on the shipped blob and fuzzed (`model_blob`).
fn decode_model_streaming(
    payload: &[u8],
) -> Result<(ClassModel, f32, [LevelTable; NUM_LEVELS]), CupriteError> {
    fn take<'a, T: serde::Deserialize<'a>>(b: &'a [u8]) -> Result<(T, &'a [u8]), CupriteError> {
        postcard::take_from_bytes::<T>(b).map_err(|_| CupriteError::Blob(CodecError::Malformed))
    }
    let invalid = |e: ModelError| CupriteError::Blob(CodecError::Invalid(e));
    let (mean, rest) = take::<heapless::Vec<f32, RAW_BANDS>>(payload)?;
    let raw_dim = mean.len();
    let mut finite = mean.iter().all(|x| x.is_finite());
    let mut in_range = mean.iter().all(|&x| within_magnitude(x));
    // The component count: a heapless::Vec<_, OBS_DIM> length, a varint.
    let (rows, mut rest) = take::<u32>(rest)?;
    let rows = rows as usize;
    if rows > OBS_DIM {
        return Err(CupriteError::Blob(CodecError::Malformed));
    }
    let mut lengths_ok = true;
    // Where each row starts in the payload, for the orthonormality check after this pass.
    let mut row_bytes: [&[u8]; OBS_DIM] = [&[]; OBS_DIM];
    for start in row_bytes.iter_mut().take(rows) {
        *start = rest;
        let (row, r) = take::<heapless::Vec<f32, RAW_BANDS>>(rest)?;
        lengths_ok &= row.len() == raw_dim;
        finite &= row.iter().all(|x| x.is_finite());
        in_range &= row.iter().all(|&x| within_magnitude(x));
        rest = r;
    }
    let (gaussians, rest) =
        take::<heapless::Vec<shm_core::codec::GaussianWire<OBS_DIM, RANK>, NUM_CLASSES>>(rest)?;
    let (noise_per_cell2, rest) = take::<f32>(rest)?;
    let (confusion, rest) = take::<heapless::Vec<LevelTable, NUM_LEVELS>>(rest)?;
    if !rest.is_empty() {
        return Err(CupriteError::Blob(CodecError::Malformed));
    }
    // The checks of PcaWire::into_model (on the rows as they were read),
    // ClassModelWire::into_models and CupriteModel::new, in their order.
    if !lengths_ok {
        return Err(invalid(ModelError::LengthMismatch));
    }
    Pca::<RAW_BANDS, OBS_DIM>::check_sizes(raw_dim, rows).map_err(invalid)?;
    if !finite {
        return Err(invalid(ModelError::NonFinite));
    }
    if !in_range {
        return Err(invalid(ModelError::OutOfRange));
    }
    check_orthonormal_rows::<OBS_DIM, _>(rows, |i| {
        WireRow::new(row_bytes.get(i).copied().unwrap_or(&[]))
    })
    .map_err(invalid)?;
    let classes: ClassModel =
        shm_core::codec::class_model_from_wires(&gaussians, rows).map_err(invalid)?;
    if classes.num_classes() != NUM_CLASSES {
        return Err(invalid(ModelError::LengthMismatch));
    }
    let confusion = checked_tables(&classes, noise_per_cell2, &confusion).map_err(invalid)?;
    Ok((classes, noise_per_cell2, confusion))
}

/// The rock cells drawn from `layout_seed`: distinct, never the start or the goal.
fn layout_cells(layout_seed: u64) -> [Cell; NUM_ROCKS] {
    let mut rng = shm_core::rng::rng_from_seed(layout_seed);
    let mut cells = [Cell::new(0, 0); NUM_ROCKS];
    let mut n = 0usize;
    while n < NUM_ROCKS {
        let c = Cell::new(
            below(&mut rng, usize::from(GRID)) as u8,
            below(&mut rng, usize::from(GRID)) as u8,
        );
        if c != START && c != GOAL && !cells[..n].contains(&c) {
            cells[n] = c;
            n += 1;
        }
    }
    cells
}

/// δ(ℓ) = η ℓ².
fn noise_at(noise_per_cell2: f32, level: usize) -> f32 {
    let l = level as f32;
    noise_per_cell2 * l * l
}

/// The distance level of a measurement from `rover` of a rock at `rock`.
///
/// round(√(dx² + dy²)) capped at L − 1, in integers: the smallest k with k² + k ≥ n = dx² + dy²
/// (round(√n) = k exactly when k² − k < n ≤ k² + k, and no integer n is a tie). It equals
/// `roundf(sqrtf(n))` for every cell pair (tested); the float form cost 78 % of a planning
/// step on the soft-float RV32IMAC, since every rollout step asks it for every rock.
pub fn distance_level(rover: Cell, rock: Cell) -> usize {
    let dx = u32::from(rover.x.abs_diff(rock.x));
    let dy = u32::from(rover.y.abs_diff(rock.y));
    let n = dx * dx + dy * dy;
    let mut k = 0u32;
    while (k as usize) < NUM_LEVELS - 1 && k * k + k < n {
        k += 1;
    }
    k as usize
}

/// A Cuprite state: the rover, the step count, the minerals and what was sensed how closely.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CupriteState {
    /// The rover's cell.
    pub rover: Cell,
    /// Steps taken.
    pub t: u8,
    /// Mineral class of rock i in bits 3i … 3i + 2.
    pub minerals: u32,
    /// How much of each rock's chlorite question the readings so far resolved, in units of
    /// 1/[`RESOLVED`] (0: never sensed). See the module docs, "Rewards".
    pub resolved: [u8; NUM_ROCKS],
    /// The last action was replaced by the budget shield (a forced sensing action sensed nothing).
    pub forced: bool,
    /// The rover reached the goal (terminal).
    pub done: bool,
    /// P(h = [`ALTERED`] | the readings so far), in units of 1/[`HYPOTHESIS_ONE`], as the H
    /// objective's planning surrogate carries it through a simulation (set from the belief's
    /// posterior when the planner draws a state; meaningless, and 0, elsewhere). See
    /// [`Objective::Hypotheses`].
    pub hypothesis: u16,
}

impl ConstInit for CupriteState {
    /// The placeholder of unused slots: all zero bytes (rover at (0, 0)), so that statics full
    /// of it, such as the firmware's particle belief, are zero-initialised (`.bss`, no flash
    /// image). The mission's start state is [`Cuprite::initial_state`].
    const INIT: Self = Self {
        rover: Cell::new(0, 0),
        t: 0,
        minerals: 0,
        resolved: [0; NUM_ROCKS],
        forced: false,
        done: false,
        hypothesis: 0,
    };
}

impl CupriteState {
    /// Largest postcard encoding of a state, in bytes (sizes checkpoint buffers:
    /// [`shm_core::checkpoint::max_len`]). Cell 2 + t 1 + minerals ≤ 5 (varint) + one byte per
    /// rock + forced 1 + done 1 + hypothesis ≤ 3 (varint).
    pub const MAX_ENCODED_LEN: usize = 2 + 1 + 5 + NUM_ROCKS + 1 + 1 + 3;

    /// The mineral class of rock `i` (0 for an index out of range).
    pub fn mineral(&self, i: usize) -> usize {
        if i >= NUM_ROCKS {
            return 0;
        }
        ((self.minerals >> (3 * i)) & 7) as usize
    }

    /// Whether rock `i` is chlorite.
    pub fn is_chlorite(&self, i: usize) -> bool {
        i < NUM_ROCKS && self.mineral(i) == CHLORITE
    }

    /// Packs mineral classes (each `< NUM_CLASSES`, clamped) into the `minerals` word.
    pub fn pack(minerals: &[usize; NUM_ROCKS]) -> u32 {
        minerals.iter().enumerate().fold(0u32, |w, (i, &m)| {
            w | ((m.min(NUM_CLASSES - 1) as u32) << (3 * i))
        })
    }
}

/// Reward parameters (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CupriteRewards {
    /// Terminal reward on reaching the goal.
    pub goal: f32,
    /// Reward of every action (a penalty: negative).
    pub step: f32,
    /// R_det: reward for the full information quality on a chlorite rock.
    pub detection: f32,
    /// Weight w of a non-chlorite rock's information relative to a chlorite rock's (0 ≤ w ≤ 1).
    pub other: f32,
    /// What a sensing action pays: chlorite detection (Table II) or information about H.
    pub objective: Objective,
    /// R_H: reward per nat of expected entropy drop of P(h) ([`Objective::Hypotheses`]).
    pub hypothesis: f32,
    /// What a second reading of a rock earns on H ([`Objective::Hypotheses`]).
    pub reread: Reread,
}

impl CupriteRewards {
    /// The defaults: goal +10, step −0.1, detection +10, non-chlorite weight 0.25, the
    /// minerals objective (R_H = 50 per nat and first readings only when the hypotheses
    /// objective is chosen: the best on a selection seed, see docs/cuprite.md, "Hypotheses").
    pub const DEFAULT: Self = Self {
        goal: 10.0,
        step: -0.1,
        detection: 10.0,
        other: 0.25,
        objective: Objective::Minerals,
        hypothesis: 50.0,
        reread: Reread::First,
    };
}

impl Default for CupriteRewards {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Why a scenario could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CupriteError {
    /// The model could not be inflated with the distance noise.
    Model(ModelError),
    /// The rock layout is invalid (or covers the start or the goal).
    Layout(LayoutError),
    /// The model blob was refused ([`Cuprite::init_from_blob`]).
    Blob(CodecError),
}

impl core::fmt::Display for CupriteError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Model(e) => write!(f, "cuprite model: {e}"),
            Self::Layout(e) => write!(f, "cuprite layout: {e}"),
            Self::Blob(e) => write!(f, "cuprite model blob: {e}"),
        }
    }
}

impl core::error::Error for CupriteError {}

/// A Cuprite instance: the layout, the per-level observation models and the SHM tables.
#[derive(Clone, Debug, PartialEq)]
pub struct Cuprite {
    layout: RockLayout,
    dim: usize,
    rewards: CupriteRewards,
    /// N(μ_y, Σ_y + δ(ℓ) I) for every level and class.
    level_models: [[LowRankGaussian<OBS_DIM, RANK>; NUM_CLASSES]; NUM_LEVELS],
    /// P(ỹ | y, ℓ).
    confusion: [LevelTable; NUM_LEVELS],
    /// P(ỹ | o_exp = μ_y, y, ℓ).
    posterior: [LevelTable; NUM_LEVELS],
    /// κ(ℓ), non-increasing.
    quality: [f32; NUM_LEVELS],
    /// κ(ℓ) in 1/[`RESOLVED`] steps, rounded: what [`Cuprite::resolve`] computes with.
    quality_steps: [u8; NUM_LEVELS],
    /// The investigation hypotheses above the minerals ([`HYPOTHESIS_MAP`] unless replaced).
    hypotheses: HypothesisMap<NUM_HYPOTHESES, NUM_CLASSES>,
}

impl Cuprite {
    /// An instance with rocks at distinct cells drawn from `layout_seed` (never the start or the
    /// goal) and the default rewards.
    ///
    /// # Errors
    /// [`CupriteError::Model`] if the distance noise cannot be added to a class model.
    pub fn new(model: &CupriteModel, layout_seed: u64) -> Result<Self, CupriteError> {
        Self::with_layout(model, &layout_cells(layout_seed), CupriteRewards::DEFAULT)
    }

    /// A placeholder (no rocks, standard-normal models, zero tables) for `static` storage that
    /// [`Self::init_from_blob`] then fills in place; valid but useless.
    pub const PLACEHOLDER: Self = Self {
        layout: RockLayout::EMPTY,
        dim: 1,
        rewards: CupriteRewards::DEFAULT,
        level_models: [[LowRankGaussian::PLACEHOLDER; NUM_CLASSES]; NUM_LEVELS],
        confusion: [[[0.0; NUM_CLASSES]; NUM_CLASSES]; NUM_LEVELS],
        posterior: [[[0.0; NUM_CLASSES]; NUM_CLASSES]; NUM_LEVELS],
        quality: [0.0; NUM_LEVELS],
        quality_steps: [0; NUM_LEVELS],
        hypotheses: HYPOTHESIS_MAP,
    };

    /// [`Cuprite::new`]`(&`[`CupriteModel::from_blob`]`(blob)?, layout_seed)` built in place,
    /// for a microcontroller: the blob is checked completely (frame, CRC-32, the projection's
    /// sizes, finiteness, magnitudes and orthonormality, every class model through its checked
    /// constructor, the noise scale, the confusion tables and the scenario's ranges), but the projection is never materialised (the planner works
    /// in model space) and no copy of the 24 KB instance is made, so it can live in a `static`
    /// initialised with [`Self::PLACEHOLDER`]. The result equals the two-step construction
    /// (tested).
    ///
    /// # Errors
    /// [`CupriteError::Blob`] for a refused frame or model, else as for [`Cuprite::new`]; on
    /// an error `self` is left as [`Self::PLACEHOLDER`].
    pub fn init_from_blob(&mut self, blob: &[u8], layout_seed: u64) -> Result<(), CupriteError> {
        let payload = codec::check_frame(BlobKind::Scenario, blob).map_err(CupriteError::Blob)?;
        let (classes, noise_per_cell2, confusion) = decode_model_streaming(payload)?;
        let r = self.init_with_layout(
            &classes,
            noise_per_cell2,
            &confusion,
            &layout_cells(layout_seed),
            CupriteRewards::DEFAULT,
        );
        if r.is_err() {
            *self = Self::PLACEHOLDER;
        }
        r
    }

    /// An instance with the given rock cells (exactly [`NUM_ROCKS`], distinct, not the start or
    /// goal) and rewards.
    ///
    /// # Errors
    /// [`CupriteError::Layout`] for a bad layout; [`CupriteError::Model`] as for [`Cuprite::new`].
    pub fn with_layout(
        model: &CupriteModel,
        rocks: &[Cell],
        rewards: CupriteRewards,
    ) -> Result<Self, CupriteError> {
        let mut c = Self::PLACEHOLDER;
        c.init_with_layout(
            model.classes(),
            model.noise_per_cell2,
            &model.confusion,
            rocks,
            rewards,
        )?;
        Ok(c)
    }

    /// Fills every field in place from the model's parts. On an error some tables may have been
    /// written; the callers reset or discard `self`.
    fn init_with_layout(
        &mut self,
        base: &ClassModel,
        noise_per_cell2: f32,
        confusion: &[LevelTable; NUM_LEVELS],
        rocks: &[Cell],
        rewards: CupriteRewards,
    ) -> Result<(), CupriteError> {
        if rocks.len() != NUM_ROCKS {
            return Err(CupriteError::Layout(LayoutError::WrongRockCount));
        }
        if rocks.contains(&START) || rocks.contains(&GOAL) {
            return Err(CupriteError::Layout(LayoutError::Duplicate));
        }
        let layout = RockLayout::new(rocks, GRID, GRID).map_err(CupriteError::Layout)?;
        for (l, row) in self.level_models.iter_mut().enumerate() {
            let delta = noise_at(noise_per_cell2, l);
            for (k, g) in row.iter_mut().enumerate() {
                let c = base
                    .class(k)
                    .and_then(|m| m.component(0))
                    .ok_or(ModelError::Empty);
                let c = c.map_err(CupriteError::Model)?;
                *g = c.with_added_diagonal(delta).map_err(CupriteError::Model)?;
            }
        }
        let level_models = &self.level_models;
        for (l, table) in self.posterior.iter_mut().enumerate() {
            for (y, row) in table.iter_mut().enumerate() {
                let mut mu = [0.0f32; OBS_DIM];
                for (m, &v) in mu.iter_mut().zip(level_models[l][y].mean()) {
                    *m = v;
                }
                let mut logits = [0.0f32; NUM_CLASSES];
                for (k, lg) in logits.iter_mut().enumerate() {
                    let p = confusion[l][y][k];
                    let lp = if p > 0.0 {
                        libm::logf(p)
                    } else {
                        f32::NEG_INFINITY
                    };
                    *lg = level_models[l][k].log_density(&mu) + lp;
                }
                if shm_core::math::softmax_in_place(&mut logits).is_err() {
                    logits = [0.0; NUM_CLASSES];
                    logits[y] = 1.0;
                }
                *row = logits;
            }
        }
        let h0 = binary_entropy(PRIOR[CHLORITE]);
        let mut running = 1.0f32;
        for (l, q) in self.quality.iter_mut().enumerate() {
            let mi = label_information(&confusion[l]);
            let k = if h0 > 0.0 {
                (mi / h0).clamp(0.0, 1.0)
            } else {
                0.0
            };
            running = running.min(k);
            *q = running;
        }
        for (qs, &q) in self.quality_steps.iter_mut().zip(&self.quality) {
            *qs = libm::roundf(q * f32::from(RESOLVED)).clamp(0.0, f32::from(RESOLVED)) as u8;
        }
        self.layout = layout;
        self.dim = base.dim();
        self.rewards = rewards;
        self.confusion = *confusion;
        Ok(())
    }

    /// The rock layout.
    pub fn layout(&self) -> &RockLayout {
        &self.layout
    }

    /// Cell of rock `i` (the start cell for an index out of range).
    pub fn rock(&self, i: usize) -> Cell {
        self.layout.cell(i).unwrap_or(START)
    }

    /// Model-space dimension of the observations.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The same instance with other rewards.
    pub fn with_rewards(mut self, rewards: CupriteRewards) -> Self {
        self.rewards = rewards;
        self
    }

    /// The rewards.
    pub fn rewards(&self) -> &CupriteRewards {
        &self.rewards
    }

    /// κ(ℓ), the information quality of a measurement at level ℓ (0 beyond the levels).
    pub fn quality(&self, level: usize) -> f32 {
        self.quality.get(level).copied().unwrap_or(0.0)
    }

    /// A reading at level `level` of a rock resolved to `resolved` / [`RESOLVED`]: the rock's
    /// new resolved value and the reward's gain. The unresolved part shrinks by the factor
    /// 1 − κ(ℓ) (see the module docs), in integer steps of 1/[`RESOLVED`] with κ rounded to
    /// one step (exact and cheap on soft-float targets, where this runs in every rollout); the
    /// gain is the *stored* increase, so a reading too weak to change the stored value pays
    /// nothing and no information is paid twice. Beyond the levels, κ is 0.
    pub fn resolve(&self, resolved: u8, level: usize) -> (u8, f32) {
        let k = u32::from(self.quality_steps.get(level).copied().unwrap_or(0));
        let full = u32::from(RESOLVED);
        let left = full - u32::from(resolved).min(full);
        // left · k / full, rounded; ≤ left because k ≤ full.
        let inc = (left * k + full / 2) / full;
        let after = resolved.saturating_add(u8::try_from(inc).unwrap_or(u8::MAX));
        (after, f32::from(after - resolved) / f32::from(RESOLVED))
    }

    /// What one reading at `level` resolves of a never-sensed rock, in 1/[`RESOLVED`] steps.
    fn first_reading(&self, level: usize) -> u8 {
        self.quality_steps.get(level).copied().unwrap_or(0)
    }

    /// P(ỹ | y, ℓ).
    pub fn confusion(&self, level: usize) -> &LevelTable {
        &self.confusion[level.min(NUM_LEVELS - 1)]
    }

    /// P(ỹ | o_exp = μ_y, y, ℓ), the SHM branch weights.
    pub fn branch_table(&self, level: usize) -> &LevelTable {
        &self.posterior[level.min(NUM_LEVELS - 1)]
    }

    /// The observation model N(μ_y, Σ_y + δ(ℓ) I) of class `y` at level ℓ.
    pub fn level_model(&self, level: usize, y: usize) -> &LowRankGaussian<OBS_DIM, RANK> {
        &self.level_models[level.min(NUM_LEVELS - 1)][y.min(NUM_CLASSES - 1)]
    }

    /// The start state with the given minerals.
    pub fn initial_state(&self, minerals: &[usize; NUM_ROCKS]) -> CupriteState {
        CupriteState {
            rover: START,
            minerals: CupriteState::pack(minerals),
            ..CupriteState::INIT
        }
    }

    /// A start state with minerals drawn from the prior (P(chlorite) = 0.2, the rest uniform).
    pub fn sample_initial<R: RngCore>(&self, rng: &mut R) -> CupriteState {
        let mut m = [0usize; NUM_ROCKS];
        for x in m.iter_mut() {
            *x = shm_core::model::sample_categorical(rng, &PRIOR);
        }
        self.initial_state(&m)
    }

    /// The rock sensed by action `a`, if it is a sensing action.
    pub fn sensed_rock(&self, a: Action) -> Option<usize> {
        let i = usize::from(a.checked_sub(SENSE_BASE)?);
        (i < NUM_ROCKS).then_some(i)
    }

    /// The distance level of sensing rock `i` from `rover`.
    pub fn level(&self, rover: Cell, i: usize) -> usize {
        distance_level(rover, self.rock(i))
    }

    /// Steps left after `s`.
    pub fn remaining(&self, s: &CupriteState) -> u32 {
        u32::from(BUDGET.saturating_sub(s.t))
    }

    /// Where a move leads (a move off the grid is blocked).
    pub fn moved(&self, c: Cell, a: Action) -> Cell {
        let m = match a {
            0 => Move::North,
            1 => Move::South,
            2 => Move::East,
            3 => Move::West,
            _ => return c,
        };
        match apply_move(c, m, GRID, GRID) {
            MoveOutcome::To(n) => n,
            MoveOutcome::Exit | MoveOutcome::Blocked => c,
        }
    }

    /// The move towards the goal: south while north of it, then east.
    pub fn homeward(c: Cell) -> Action {
        if c.y > GOAL.y {
            1
        } else {
            2
        }
    }

    /// The budget shield: `a` if the goal stays reachable after it, otherwise the homeward move.
    pub fn shield(&self, s: &CupriteState, a: Action) -> Action {
        let next = self.moved(s.rover, a);
        let left = self.remaining(s).saturating_sub(1);
        if next.manhattan(&GOAL) > left {
            Self::homeward(s.rover)
        } else {
            a
        }
    }

    /// Whether action `a` in state `s` would sense (a sensing action the shield leaves alone).
    pub fn senses(&self, s: &CupriteState, a: Action) -> bool {
        self.sensed_rock(a).is_some() && self.shield(s, a) == a
    }

    /// The sensing that produced `s_next` through `a`: rock and level, or `None`.
    fn sensing(&self, s_next: &CupriteState, a: Action) -> Option<(usize, usize)> {
        if s_next.forced {
            return None;
        }
        let i = self.sensed_rock(a)?;
        Some((i, self.level(s_next.rover, i)))
    }
}

/// I(chlorite; label) under the prior, in nats, from one confusion table.
fn label_information(t: &LevelTable) -> f32 {
    let h0 = binary_entropy(PRIOR[CHLORITE]);
    let mut cond = 0.0f32;
    for (k, &chl) in t[CHLORITE].iter().enumerate() {
        let pk: f32 = t.iter().zip(PRIOR).map(|(row, py)| py * row[k]).sum();
        if pk > 0.0 {
            let pc = PRIOR[CHLORITE] * chl / pk;
            cond += pk * binary_entropy(pc);
        }
    }
    (h0 - cond).max(0.0)
}

/// The ten rocks' minerals are independent under the prior and every reading bears on one
/// rock given the rover's cell, so the posterior is a product of per-rock marginals: the
/// agent's [`shm_core::belief::FactoredBelief`] keeps it exactly.
impl FactoredProblem<NUM_ROCKS, NUM_CLASSES> for Cuprite {
    fn prior_marginals(&self) -> [[f32; NUM_CLASSES]; NUM_ROCKS] {
        [PRIOR; NUM_ROCKS]
    }

    fn with_factors(&self, s: &CupriteState, values: &[u8; NUM_ROCKS]) -> CupriteState {
        CupriteState {
            minerals: CupriteState::pack(&values.map(usize::from)),
            ..*s
        }
    }

    fn factor_log_likelihoods(
        &self,
        o: &Spectrum,
        s_next: &CupriteState,
        a: Action,
        out: &mut [f32; NUM_CLASSES],
    ) -> Option<usize> {
        let (i, l) = self.sensing(s_next, a)?;
        for (k, v) in out.iter_mut().enumerate() {
            let ll = self.level_model(l, k).log_density(o);
            *v = if ll.is_nan() { f32::NEG_INFINITY } else { ll };
        }
        Some(i)
    }
}

impl Problem for Cuprite {
    type State = CupriteState;
    type Obs = Spectrum;

    fn seal_tables(&self, s: &mut Seal) {
        self.layout.seal(s);
        s.u32(self.dim as u32);
        let r = &self.rewards;
        s.f32s(&[r.goal, r.step, r.detection, r.other, r.hypothesis]);
        s.u32(match r.objective {
            Objective::Minerals => 0,
            Objective::Hypotheses => 1,
        });
        s.u32(r.reread as u32);
        self.hypotheses.seal(s);
        for level in &self.level_models {
            for g in level {
                g.seal(s);
            }
        }
        for tables in [&self.confusion, &self.posterior] {
            for t in tables {
                for row in t {
                    s.f32s(row);
                }
            }
        }
        s.f32s(&self.quality);
        s.bytes(&self.quality_steps);
    }

    fn seal_state(&self, st: &CupriteState, s: &mut Seal) {
        s.u32(st.rover.word() | u32::from(st.t) << 16 | u32::from(st.forced) << 24);
        s.u32(st.minerals);
        s.u32(u32::from(st.done) | u32::from(st.hypothesis) << 16);
        s.bytes(&st.resolved);
    }

    fn num_actions(&self) -> usize {
        usize::from(SENSE_BASE) + NUM_ROCKS
    }

    /// The move towards the goal: it keeps the goal reachable within the step budget (it is
    /// what the budget shield falls back to).
    fn safe_action(&self, s: &CupriteState) -> Action {
        Self::homeward(s.rover)
    }

    fn discount(&self) -> f32 {
        GAMMA
    }

    fn is_terminal(&self, s: &CupriteState) -> bool {
        s.done || s.t >= BUDGET
    }

    fn step<R: RngCore>(&self, s: &CupriteState, a: Action, _rng: &mut R) -> Step<CupriteState> {
        let mut next = *s;
        if self.is_terminal(s) {
            return Step {
                state: next,
                reward: 0.0,
            };
        }
        let act = self.shield(s, a);
        next.forced = act != a;
        next.t = s.t.saturating_add(1);
        let mut reward = self.rewards.step;
        if let Some(i) = self.sensed_rock(act) {
            let l = self.level(s.rover, i);
            let (after, gain) = self.resolve(s.resolved[i], l);
            match self.rewards.objective {
                Objective::Minerals => {
                    let w = if s.is_chlorite(i) {
                        1.0
                    } else {
                        self.rewards.other
                    };
                    reward += w * self.rewards.detection * gain;
                }
                Objective::Hypotheses => {
                    let open = self.rewards.reread.open(s.resolved[i]);
                    let table = self.confusion(l);
                    let (h_gain, b) = self.hypothesis_gain(s.hypothesis, s.mineral(i), table, open);
                    reward += self.rewards.hypothesis * h_gain;
                    next.hypothesis = b;
                }
            }
            next.resolved[i] = after;
        } else {
            next.rover = self.moved(s.rover, act);
        }
        if next.rover == GOAL {
            next.done = true;
            reward += self.rewards.goal;
        }
        Step {
            state: next,
            reward,
        }
    }

    fn is_sensing(&self, a: Action) -> bool {
        self.sensed_rock(a).is_some()
    }

    fn sample_observation<R: RngCore>(&self, s: &CupriteState, a: Action, rng: &mut R) -> Spectrum {
        let mut o = [0.0f32; OBS_DIM];
        if let Some((i, l)) = self.sensing(s, a) {
            self.level_model(l, s.mineral(i)).sample(rng, &mut o);
        }
        o
    }

    fn observation_log_likelihood(&self, o: &Spectrum, s: &CupriteState, a: Action) -> f32 {
        match self.sensing(s, a) {
            Some((i, l)) => {
                let ll = self.level_model(l, s.mineral(i)).log_density(o);
                if ll.is_nan() {
                    f32::NEG_INFINITY
                } else {
                    ll
                }
            }
            None if o.iter().all(|&x| x == 0.0) => 0.0,
            None => f32::NEG_INFINITY,
        }
    }

    fn validate_observation(&self, o: &Spectrum, a: Action) -> Result<(), ObservationError> {
        if usize::from(a) >= self.num_actions() {
            return Err(ObservationError::NoSuchAction);
        }
        for &x in o {
            if !x.is_finite() {
                return Err(ObservationError::NonFinite);
            }
            if x != 0.0 && x.is_subnormal() {
                return Err(ObservationError::Subnormal);
            }
            if x.abs() > OBS_RANGE {
                return Err(ObservationError::OutOfRange);
            }
        }
        if o.iter().skip(self.dim).any(|&x| x != 0.0) {
            return Err(ObservationError::WrongLength);
        }
        if !self.is_sensing(a) && o.iter().any(|&x| x != 0.0) {
            return Err(ObservationError::UnexpectedObservation);
        }
        Ok(())
    }

    fn num_inferred(&self, a: Action) -> usize {
        if self.is_sensing(a) {
            NUM_CLASSES
        } else {
            1
        }
    }

    fn expected_observation(&self, s: &CupriteState, a: Action) -> Spectrum {
        let mut o = [0.0f32; OBS_DIM];
        if let Some((i, l)) = self.sensing(s, a) {
            for (x, &m) in o.iter_mut().zip(self.level_model(l, s.mineral(i)).mean()) {
                *x = m;
            }
        }
        o
    }

    fn inferred_posterior(
        &self,
        _o: &Spectrum,
        s: &CupriteState,
        a: Action,
        out: &mut [f32; MAX_INFERRED],
    ) {
        *out = [0.0; MAX_INFERRED];
        match self.sensing(s, a) {
            // A mineral code above the five classes (an invalid state, refused at the boundary)
            // falls back to "no information" rather than panicking.
            Some((i, l)) => match self.branch_table(l).get(s.mineral(i)) {
                Some(row) => {
                    for (o, &p) in out.iter_mut().zip(row) {
                        *o = p;
                    }
                }
                None => out[0] = 1.0,
            },
            None => out[0] = 1.0,
        }
    }

    fn inferred_prior(&self, s: &CupriteState, a: Action, y_tilde: usize) -> f32 {
        match self.sensing(s, a) {
            Some((i, l)) => self
                .confusion(l)
                .get(s.mineral(i))
                .and_then(|row| row.get(y_tilde))
                .copied()
                .unwrap_or(0.0),
            None => {
                if y_tilde == 0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    fn is_valid_state(&self, s: &CupriteState) -> bool {
        s.rover.x < GRID
            && s.rover.y < GRID
            && s.t <= BUDGET
            && s.minerals >> (3 * NUM_ROCKS) == 0
            && (0..NUM_ROCKS).all(|i| s.mineral(i) < NUM_CLASSES)
            && (!s.done || s.rover == GOAL)
    }

    fn rollout_action<R: RngCore>(&self, s: &CupriteState, rng: &mut R) -> Action {
        // Sense a rock here or next door that is less resolved than one reading from here
        // would leave it (so: not yet sensed this closely).
        let mut nearest: Option<(usize, u32)> = None;
        for i in 0..NUM_ROCKS {
            let l = self.level(s.rover, i);
            if l <= 1 && s.resolved[i] < self.first_reading(l) {
                return SENSE_BASE + i as u8;
            }
            if s.resolved[i] < self.first_reading(1) {
                let d = s.rover.manhattan(&self.rock(i));
                if nearest.is_none_or(|(_, b)| d < b) {
                    nearest = Some((i, d));
                }
            }
        }
        if let (Some((i, _)), true) = (nearest, bernoulli(rng, 0.5)) {
            let r = self.rock(i);
            let dx = i32::from(r.x) - i32::from(s.rover.x);
            let dy = i32::from(r.y) - i32::from(s.rover.y);
            return if dx.abs() >= dy.abs() {
                if dx > 0 {
                    2
                } else {
                    3
                }
            } else if dy > 0 {
                0
            } else {
                1
            };
        }
        below(rng, 4) as Action
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests;

mod hypotheses;
#[cfg(test)]
mod hypotheses_tests;
pub use hypotheses::{
    hypothesis_probability, label_given_hypothesis, quantise_hypothesis, Objective, Reread,
    ALTERED, HYPOTHESIS_CONDITIONAL, HYPOTHESIS_MAP, HYPOTHESIS_NAMES, HYPOTHESIS_ONE,
    HYPOTHESIS_PRIOR, NUM_HYPOTHESES,
};
