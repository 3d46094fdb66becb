//! Extended RockSample: the paper's scalability benchmark (Section "Extended RockSample",
//! Table I) with continuous multi-modal observations o ∈ ℝᴰ.
//!
//! ## World
//! * An n × n grid with k rocks at distinct seeded cells ([`MapId`]); the rover starts at the
//!   west edge, cell (0, ⌊n/2⌋), and the exit is the east edge (moving east from column n − 1).
//! * Actions: `0` North, `1` South, `2` East, `3` West, `4` Sample, `5 + i` Sense rock i.
//! * Rewards: every move costs [`MOVE_COST`] (0.1, including a move blocked by the north, south
//!   or west edge, as in information-search RockSample where travel is what the budget pays
//!   for); the move off the east edge instead earns [`EXIT_REWARD`] (+10) and ends the episode;
//!   sampling a good rock earns +10 and turns it bad, sampling a bad rock −10; Sample off a rock
//!   and every Sense are free (they cost time only, through γ = 0.95).
//! * Rock qualities are independent fair coins, static except that sampling spoils a good rock.
//!
//! ## Sensing
//! Sense_i returns o ∈ ℝᴰ from five modalities of c = D/5 channels each (D ∈ {5, 10, …}); every
//! other action observes the null vector (all zeros). With μ̄ the class midpoint and δ the
//! difference of the class means (both fixed signatures, see [`ExtRockSample::new`]):
//!
//! * o | good ~ N(μ̄ + δ/2, Σ(dist)), o | bad ~ N(μ̄ − δ/2, Σ(dist));
//! * δ is positive in every channel of every modality: all five sensors respond in proportion to
//!   the same rock property (the inter-modal correlation);
//! * Σ(dist) = blockdiag(Σ₁, …, Σ₅), Σ_m = s_m²(dist) · ((1 − ρ_m) I_c + ρ_m 11ᵀ), with
//!   s_m(dist) = σ_m · (1 + dist / r_m): each block is exactly diagonal plus rank one, so Σ is
//!   diagonal plus rank 5 (U = [s_m √ρ_m 1_block m]). The code exploits the block structure
//!   directly (Sherman–Morrison per block) instead of a general
//!   [`shm_core::model::gaussian::LowRankGaussian`]`<D, 5>`: a density costs one pass over the D
//!   channels and no r × r solve; a unit test checks both agree.
//! * dist is the Euclidean rover-to-rock distance; r_m is the modality's range, so far sensing
//!   is ambiguous and each modality fades at its own rate.
//! * The signature amplitude is normalised so that the class separation
//!   Δ²(dist) = δᵀ Σ(dist)⁻¹ δ = Σ_m κ_m / (1 + dist/r_m)² is the same for every D: the
//!   dimension changes what sensing costs to plan with, not how informative it is, so the reward
//!   columns of the study compare like with like. With the defaults ([`SensorParams::DEFAULT`])
//!   Δ(0) = 8, Δ(1) ≈ 4.3, Δ(2) ≈ 3.1, Δ(4) ≈ 2.1, Δ(8) ≈ 1.3.
//!
//! ## The inferred property ỹ ∈ {good, bad, uncertain}
//! Good and bad share Σ, so the log-likelihood ratio is linear in o,
//! λ(o) = log N(o; μ_good, Σ) − log N(o; μ_bad, Σ) = δᵀ Σ⁻¹ (o − μ̄),
//! and λ | good ~ N(Δ²/2, Δ²), λ | bad ~ N(−Δ²/2, Δ²). With a uniform prior the posterior is
//! P(good | o) = σ(λ). With the threshold τ ([`SensorParams::tau`], default 0.1) and
//! L = ln((1 − τ)/τ):
//!
//! * ỹ(o) = good if σ(λ) > 1 − τ (λ > L), bad if σ(λ) < τ (λ < −L), uncertain otherwise.
//! * **P(ỹ | s', a)** (the branch prior, [`Problem::inferred_prior`]) is the probability of that
//!   label when the observation is drawn from s': for a good rock
//!   P(good) = Φ((Δ²/2 − L)/Δ), P(bad) = Φ((−Δ²/2 − L)/Δ),
//!   P(uncertain) = Φ((L − Δ²/2)/Δ) − Φ((−Δ²/2 − L)/Δ); mirrored for a bad rock.
//! * **P_θ(o | ỹ, s', a)** is the class Gaussian N(μ_good, Σ) or N(μ_bad, Σ) for good and bad,
//!   and for uncertain the same-covariance Gaussian centred at the midpoint, N(μ̄, Σ). Relative
//!   to uncertain, their log densities are ±λ(o)/2 − Δ²/8.
//! * **P(ỹ | o, s', a)** ∝ P_θ(o | ỹ, s', a) · P(ỹ | s', a) ([`Problem::inferred_posterior`]);
//!   the SHM planner evaluates it at o_exp = the class mean of the true rock in s'
//!   ([`Problem::expected_observation`]), and branches on the labels with probability > ε.
//!   At the rock (Δ = 8) the two wrong labels get < 10⁻⁷: one branch.
//!
//! ## The rover's record, and the rollout policy
//! The state carries what the rover knows: for each rock the log-odds that it is good given the
//! sensing so far (in 1/64 nat, saturating), and which rocks it has sampled. It is a function of
//! the action–observation history, identical in every particle, and folded in by
//! [`Problem::observe_into_state`] (adds λ(o), the exact Bayesian update) and
//! [`Problem::infer_into_state`] (adds the log-likelihood ratio of the label itself,
//! ± ln(P(good | good)/P(good | bad)) for good/bad, 0 for uncertain, which is symmetric).
//!
//! The rollout policy (the same for both planners) reads only that record, never the hidden
//! qualities: with probability 1/8 a uniformly random move (diversity); otherwise sample the rock
//! under the rover if its log-odds are positive and it is unsampled; else walk (Manhattan) to the
//! nearest unsampled rock with positive log-odds; when there is none, walk east to the exit.
//! A rollout never senses: it cannot observe, so the value of sensing is for the tree to find.

use crate::ext_fixed::FixedSignature;
pub use crate::ext_fixed::{Arithmetic, FixedError};
use crate::grid::{grid_action, sample_rock, Cell, GridAction, LayoutError, RockLayout, MAX_ROCKS};
use rand_core::RngCore;
use shm_core::integrity::Seal;
use shm_core::math::{normal_cdf, LN_2PI};
use shm_core::problem::{Action, ConstInit, ObservationError, Problem, Step, MAX_INFERRED};
use shm_core::rng::{below, standard_normal};

mod maps;
pub use maps::MapId;

/// Number of sensing modalities.
pub const MODALITIES: usize = 5;
/// Largest observation dimension an instance may declare (50 channels per modality).
pub const MAX_DIM: usize = 250;
/// The Sample action.
pub const SAMPLE: Action = 4;
/// First Sense action: Sense rock i is `SENSE_BASE + i`.
pub const SENSE_BASE: Action = 5;
/// Inferred property index: good.
pub const Y_GOOD: usize = 0;
/// Inferred property index: bad.
pub const Y_BAD: usize = 1;
/// Inferred property index: uncertain.
pub const Y_UNCERTAIN: usize = 2;
/// |Ỹ| for a sensing action.
pub const NUM_INFERRED: usize = 3;
/// Discount factor.
pub const GAMMA: f32 = 0.95;
/// Cost of every move (the east exit excepted).
pub const MOVE_COST: f32 = 0.1;
/// Reward for sampling a good rock (and penalty for a bad one).
pub const ROCK_REWARD: f32 = 10.0;
/// Reward for leaving the grid to the east.
pub const EXIT_REWARD: f32 = 10.0;
/// Largest magnitude of a valid observation component.
pub const SENSOR_RANGE: f32 = 1.0e3;
/// Evidence record units per nat.
pub const EVIDENCE_SCALE: f32 = 64.0;
/// Probability that a rollout step is a uniformly random move, as 1 / `ROLLOUT_RANDOM`.
pub const ROLLOUT_RANDOM: usize = 8;

/// An extended RockSample state: rover, hidden rock qualities, exit flag, and the rover's record.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ExtRsState {
    /// The rover's cell.
    pub rover: Cell,
    /// Hidden rock qualities: bit i set = rock i is good.
    pub rocks: u32,
    /// The rover has left the grid (terminal).
    pub exited: bool,
    /// Record: bit i set = the rover has sampled rock i (it is bad from then on).
    pub sampled: u32,
    /// Record: log-odds that rock i is good given the sensing so far, in 1/[`EVIDENCE_SCALE`]
    /// nat, saturating at ±32767.
    pub evidence: [i16; MAX_ROCKS],
}

impl ConstInit for ExtRsState {
    const INIT: Self = Self {
        rover: Cell::new(0, 0),
        rocks: 0,
        exited: false,
        sampled: 0,
        evidence: [0; MAX_ROCKS],
    };
}

impl ExtRsState {
    /// Largest postcard encoding of a state, in bytes (sizes checkpoint buffers:
    /// [`shm_core::checkpoint::max_len`]). Cell 2 + rocks ≤ 5 (varint) + exited 1 + sampled ≤ 5 + 16 evidence values ≤ 3 each (zigzag varint).
    pub const MAX_ENCODED_LEN: usize = 2 + 5 + 1 + 5 + 3 * MAX_ROCKS;

    /// Whether rock `i` is good (hidden).
    pub fn is_good(&self, i: usize) -> bool {
        i < 32 && self.rocks & (1 << i) != 0
    }

    /// Whether the rover has sampled rock `i` (record).
    pub fn is_sampled(&self, i: usize) -> bool {
        i < 32 && self.sampled & (1 << i) != 0
    }

    /// The recorded log-odds that rock `i` is good, in nats.
    pub fn log_odds(&self, i: usize) -> f32 {
        f32::from(self.evidence.get(i).copied().unwrap_or(0)) / EVIDENCE_SCALE
    }

    /// Adds `nats` to the record of rock `i` (rounded to the record's unit, saturating; NaN is
    /// ignored).
    pub fn add_evidence(&mut self, i: usize, nats: f32) {
        if nats.is_nan() {
            return;
        }
        if let Some(e) = self.evidence.get_mut(i) {
            let v = f32::from(*e) + libm::roundf(nats.clamp(-1e6, 1e6) * EVIDENCE_SCALE);
            *e = v.clamp(-32767.0, 32767.0) as i16;
        }
    }
}

/// The sensor: five modalities, each with a base noise, an intra-modal correlation, a range and
/// a share of the separation at distance 0.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SensorParams {
    /// σ_m: noise standard deviation of modality m at distance 0.
    pub sigma0: [f32; MODALITIES],
    /// ρ_m ∈ [0, 1): correlation between two channels of modality m.
    pub rho: [f32; MODALITIES],
    /// r_m > 0 (cells): distance at which modality m's noise standard deviation has doubled.
    pub range: [f32; MODALITIES],
    /// Share of Δ²(0) carried by modality m (non-negative, normalised internally).
    pub share: [f32; MODALITIES],
    /// Δ²(0): the squared Mahalanobis distance between the class means at the rock.
    pub delta0_sq: f32,
    /// τ ∈ (0, ½): ỹ is good when P(good | o) > 1 − τ, bad when < τ.
    pub tau: f32,
}

impl SensorParams {
    /// The study's sensor: a sharp short-range modality (r = 0.5 cell) down to a soft long-range
    /// one (r = 4 cells), correlations 0.2–0.8, Δ(0) = 8, τ = 0.1.
    pub const DEFAULT: Self = Self {
        sigma0: [0.02, 0.05, 0.10, 0.05, 0.08],
        rho: [0.2, 0.5, 0.8, 0.3, 0.6],
        range: [0.5, 1.0, 1.5, 2.5, 4.0],
        share: [0.35, 0.25, 0.20, 0.12, 0.08],
        delta0_sq: 64.0,
        tau: 0.1,
    };

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SensorError> {
        let all = self
            .sigma0
            .iter()
            .chain(&self.rho)
            .chain(&self.range)
            .chain(&self.share)
            .chain([&self.delta0_sq, &self.tau]);
        if all.clone().any(|v| !v.is_finite()) {
            return Err(SensorError::NonFinite);
        }
        let share_sum: f32 = self.share.iter().sum();
        let ok = self.sigma0.iter().all(|&s| s > 0.0 && s.is_normal())
            && self.rho.iter().all(|&r| (0.0..0.99).contains(&r))
            && self.range.iter().all(|&r| r > 0.0 && r.is_normal())
            && self.share.iter().all(|&s| s >= 0.0)
            && share_sum > 0.0
            && self.delta0_sq > 0.0
            && self.delta0_sq <= 1.0e4
            && self.tau > 0.0
            && self.tau < 0.5;
        if ok {
            Ok(())
        } else {
            Err(SensorError::OutOfRange)
        }
    }
}

impl Default for SensorParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A sensor description was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SensorError {
    /// A parameter is NaN or infinite.
    NonFinite,
    /// A parameter is outside its range.
    OutOfRange,
}

impl core::fmt::Display for SensorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "sensor parameter is not finite",
            Self::OutOfRange => "sensor parameter out of range",
        })
    }
}

impl core::error::Error for SensorError {}

/// Why an extended RockSample instance was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ExtError {
    /// The map.
    Layout(LayoutError),
    /// The sensor.
    Sensor(SensorError),
}

impl core::fmt::Display for ExtError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Layout(e) => write!(f, "bad map: {e}"),
            Self::Sensor(e) => write!(f, "bad sensor: {e}"),
        }
    }
}

impl core::error::Error for ExtError {}

/// Per-modality constants precomputed at construction.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Modality {
    /// σ_m².
    sigma0_sq: f32,
    /// 1 / r_m.
    inv_range: f32,
    /// √ρ_m and √(1 − ρ_m), for sampling.
    sqrt_rho: f32,
    sqrt_1m_rho: f32,
    /// 1 / (1 − ρ_m).
    inv_1m_rho: f32,
    /// ρ_m / (1 − ρ_m + c ρ_m): the Sherman–Morrison coefficient of the correlation block.
    sm: f32,
    /// κ_m = δ_mᵀ C_m⁻¹ δ_m / σ_m²: modality m's share of Δ²(0).
    kappa: f32,
}

impl Modality {
    const ZERO: Self = Self {
        sigma0_sq: 1.0,
        inv_range: 1.0,
        sqrt_rho: 0.0,
        sqrt_1m_rho: 1.0,
        inv_1m_rho: 1.0,
        sm: 0.0,
        kappa: 0.0,
    };

    /// The distance growth factor g = (1 + dist/r)² of the variance.
    fn growth(&self, dist: f32) -> f32 {
        let f = 1.0 + dist * self.inv_range;
        f * f
    }
}

/// Extended RockSample with `D`-dimensional observations (`D` a multiple of 5, 5 ≤ D ≤ 250).
///
/// `T` is the capacity of the geometry table, indexed by the squared rover–rock cell distance
/// dx² + dy²: sensing from a squared distance below `T` reads the table, farther sensing computes
/// the same values directly (a few `logf` and `erfcf`). The table costs 68·`T` bytes; a firmware
/// build on a small map can pick `T` = 2(n − 1)² + 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtRockSample<const D: usize, const T: usize = DEFAULT_TABLE> {
    size: u8,
    start: Cell,
    layout: RockLayout,
    params: SensorParams,
    /// μ̄: the midpoint of the two class means.
    mid: [f32; D],
    /// δ = μ_good − μ_bad.
    delta: [f32; D],
    /// v = C⁻¹ δ block by block (C_m the unit-scale correlation block), so that
    /// Σ⁻¹ δ = v_m / s_m² on block m.
    v: [f32; D],
    modality: [Modality; MODALITIES],
    /// −½ (D ln 2π + Σ_m (c ln σ_m² + ln det C_m)): the log density at the mean at distance 0.
    log_norm0: f32,
    /// L = ln((1 − τ)/τ).
    threshold: f32,
    /// [`SenseGeometry`] at squared cell distance 0, 1, …, T − 1.
    table: [SenseGeometry; T],
    /// Which arithmetic evaluates observation likelihoods.
    arithmetic: Arithmetic,
    /// The quantised signatures (`None` if they do not fit the fixed-point formats).
    fixed: Option<FixedSignature<D>>,
}

/// Everything about sensing from one distance that does not depend on the observation: the
/// per-modality noise, the separation Δ², the label probabilities P(ỹ | s', a) and the label's
/// log-likelihood ratio. Tabulated by squared cell distance at construction (see
/// [`ExtRockSample`]), so a planning step never recomputes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SenseGeometry {
    /// 1 / s_m² for each modality.
    pub inv_var: [f32; MODALITIES],
    /// Σ_m ln g_m, g_m = (1 + dist/r_m)².
    pub sum_log_growth: f32,
    /// Δ² = δᵀ Σ⁻¹ δ at this distance.
    pub delta_sq: f32,
    /// P(ỹ = the rock's true class | s', a).
    pub p_same: f32,
    /// P(ỹ = the other class | s', a).
    pub p_opp: f32,
    /// P(ỹ = uncertain | s', a).
    pub p_unc: f32,
    /// ln(P(good | good) / P(good | bad)): what inferring ỹ = good tells about the rock.
    pub label_llr: f32,
    /// P(ỹ | o_exp, s', a) at the class mean o_exp of a bad (`[0]`) and a good (`[1]`) rock:
    /// what the SHM branch rule evaluates, computed with exactly the arithmetic of
    /// [`Problem::inferred_posterior`] so that reading it is bit-identical to evaluating it.
    pub expected_posterior: [[f32; NUM_INFERRED]; 2],
}

impl SenseGeometry {
    const ZERO: Self = Self {
        inv_var: [0.0; MODALITIES],
        sum_log_growth: 0.0,
        delta_sq: 0.0,
        p_same: 0.0,
        p_opp: 0.0,
        p_unc: 1.0,
        label_llr: 0.0,
        expected_posterior: [[0.0, 0.0, 1.0]; 2],
    };

    /// P(ỹ | s', a) as [good, bad, uncertain] for a rock of quality `good`.
    pub fn label_probabilities(&self, good: bool) -> [f32; NUM_INFERRED] {
        if good {
            [self.p_same, self.p_opp, self.p_unc]
        } else {
            [self.p_opp, self.p_same, self.p_unc]
        }
    }
}

/// Default capacity of the geometry table: squared distances 0..512, i.e. every rover–rock pair
/// on grids up to 16 × 16 (15 × 15 needs 393). 68 bytes per entry.
pub const DEFAULT_TABLE: usize = 512;

impl<const D: usize, const T: usize> ExtRockSample<D, T> {
    const CHECK: () = {
        assert!(
            D >= MODALITIES && D.is_multiple_of(MODALITIES) && D <= MAX_DIM,
            "D must be a multiple of 5 between 5 and 250"
        );
        assert!(
            T >= 1 && T <= 8192,
            "the geometry table holds 1 to 8192 entries"
        );
    };

    /// Channels per modality, c = D / 5.
    pub const CHANNELS: usize = D / MODALITIES;

    /// A validated instance on an n × n grid with the rover starting at `start`.
    ///
    /// The class signatures are fixed functions of (modality m, channel j): midpoint
    /// μ̄ = 0.2 + 0.1 m + 0.05 cos(0.7 j + m), shape w = 1 + ½ cos(π (j + ½)(m + 1)/c), and
    /// δ_m = α_m w_m with α_m chosen so that δ_mᵀ Σ_m(0)⁻¹ δ_m = share_m · Δ²(0).
    pub fn new(
        size: u8,
        start: Cell,
        rocks: &[Cell],
        params: SensorParams,
    ) -> Result<Self, ExtError> {
        let () = Self::CHECK;
        let layout = RockLayout::new(rocks, size, size).map_err(ExtError::Layout)?;
        if start.x >= size || start.y >= size {
            return Err(ExtError::Layout(LayoutError::OutOfGrid));
        }
        Self::with_layout(size, start, layout, params)
    }

    /// One of the three study maps.
    pub fn map(id: MapId, params: SensorParams) -> Result<Self, ExtError> {
        let mut p = Self::PLACEHOLDER;
        p.init_map(id, params)?;
        Ok(p)
    }

    fn with_layout(
        size: u8,
        start: Cell,
        layout: RockLayout,
        params: SensorParams,
    ) -> Result<Self, ExtError> {
        let mut p = Self::PLACEHOLDER;
        p.init_with_layout(size, start, layout, params)?;
        Ok(p)
    }

    /// A placeholder (a 1 × 1 grid without rocks, all tables zero) for `static` storage that
    /// [`Self::init_map`] then fills in place. It is a valid but useless instance.
    pub const PLACEHOLDER: Self = Self {
        size: 1,
        start: Cell::new(0, 0),
        layout: RockLayout::EMPTY,
        params: SensorParams::DEFAULT,
        mid: [0.0; D],
        delta: [0.0; D],
        v: [0.0; D],
        modality: [Modality::ZERO; MODALITIES],
        log_norm0: 0.0,
        threshold: 0.0,
        table: [SenseGeometry::ZERO; T],
        arithmetic: Arithmetic::Float,
        fixed: None,
    };

    /// [`Self::map`] into `self`, in place: no copy of the instance (whose geometry table is
    /// 68·`T` bytes) is ever made, so a microcontroller can keep it in a `static` initialised
    /// with [`Self::PLACEHOLDER`] without a transient of several tables on the stack.
    ///
    /// # Errors
    /// As for [`Self::map`]; on an error `self` is unchanged.
    pub fn init_map(&mut self, id: MapId, params: SensorParams) -> Result<(), ExtError> {
        let () = Self::CHECK;
        let (n, k, seed) = id.spec();
        let start = Cell::new(0, n / 2);
        let mut rng = shm_core::rng::rng_from_seed(seed);
        let layout = RockLayout::random(k, n, n, start, &mut rng).map_err(ExtError::Layout)?;
        self.init_with_layout(n, start, layout, params)
    }

    /// Validates and fills every field in place; on an error `self` is unchanged (everything
    /// that can fail is computed before the first field is written).
    fn init_with_layout(
        &mut self,
        size: u8,
        start: Cell,
        layout: RockLayout,
        params: SensorParams,
    ) -> Result<(), ExtError> {
        params.validate().map_err(ExtError::Sensor)?;
        let c = Self::CHANNELS;
        let cf = c as f32;
        let share_sum: f32 = params.share.iter().sum();
        let mut mid = [0.0f32; D];
        let mut delta = [0.0f32; D];
        let mut v = [0.0f32; D];
        let mut modality = [Modality::ZERO; MODALITIES];
        let mut log_det_total = 0.0f32;
        let blocks = mid
            .chunks_exact_mut(c)
            .zip(delta.chunks_exact_mut(c))
            .zip(v.chunks_exact_mut(c))
            .zip(modality.iter_mut())
            .enumerate();
        for (m, (((mid_b, delta_b), v_b), md)) in blocks {
            let (sigma0, rho, range, share) = (
                params.sigma0.get(m).copied().unwrap_or(1.0),
                params.rho.get(m).copied().unwrap_or(0.0),
                params.range.get(m).copied().unwrap_or(1.0),
                params.share.get(m).copied().unwrap_or(0.0),
            );
            let mf = m as f32;
            let inv_1m_rho = 1.0 / (1.0 - rho);
            let sm = rho / (1.0 - rho + cf * rho);
            // Shape w and its quadratic form wᵀ C⁻¹ w = (‖w‖² − sm (1ᵀw)²)/(1 − ρ).
            let (mut ww, mut sw) = (0.0f32, 0.0f32);
            for (j, (mu, d)) in mid_b.iter_mut().zip(delta_b.iter_mut()).enumerate() {
                let jf = j as f32;
                *mu = 0.2 + 0.1 * mf + 0.05 * libm::cosf(0.7 * jf + mf);
                *d = 1.0 + 0.5 * libm::cosf(core::f32::consts::PI * (jf + 0.5) * (mf + 1.0) / cf);
                ww += *d * *d;
                sw += *d;
            }
            let wcw = (ww - sm * sw * sw) * inv_1m_rho;
            let target = params.delta0_sq * share / share_sum;
            let sigma0_sq = sigma0 * sigma0;
            let alpha = if wcw > 0.0 {
                libm::sqrtf(target * sigma0_sq / wcw)
            } else {
                0.0
            };
            let mut sd = 0.0f32;
            for d in delta_b.iter_mut() {
                *d *= alpha;
                sd += *d;
            }
            let mut kappa = 0.0f32;
            for (vi, &d) in v_b.iter_mut().zip(delta_b.iter()) {
                *vi = (d - sm * sd) * inv_1m_rho;
                kappa += d * *vi;
            }
            // ln det C_m = (c − 1) ln(1 − ρ) + ln(1 − ρ + c ρ).
            let log_det_c = (cf - 1.0) * libm::logf(1.0 - rho) + libm::logf(1.0 - rho + cf * rho);
            log_det_total += cf * libm::logf(sigma0_sq) + log_det_c;
            *md = Modality {
                sigma0_sq,
                inv_range: 1.0 / range,
                sqrt_rho: libm::sqrtf(rho),
                sqrt_1m_rho: libm::sqrtf(1.0 - rho),
                inv_1m_rho,
                sm,
                kappa: kappa / sigma0_sq,
            };
        }
        let log_norm0 = -0.5 * (D as f32 * LN_2PI + log_det_total);
        let threshold = libm::logf((1.0 - params.tau) / params.tau);
        let finite = log_norm0.is_finite()
            && threshold.is_finite()
            && mid.iter().chain(&delta).chain(&v).all(|x| x.is_finite());
        if !finite {
            return Err(ExtError::Sensor(SensorError::OutOfRange));
        }
        let p = self;
        p.size = size;
        p.start = start;
        p.layout = layout;
        p.params = params;
        p.fixed = FixedSignature::new(&mid, &delta, &v).ok();
        p.mid = mid;
        p.delta = delta;
        p.v = v;
        p.modality = modality;
        p.log_norm0 = log_norm0;
        p.threshold = threshold;
        p.arithmetic = Arithmetic::Float;
        // Filled in place: a second table on the stack would cost 68·T bytes more of peak
        // stack, which on a microcontroller is the scarce resource.
        for d2 in 0..T {
            let g = p.geometry_at(libm::sqrtf(d2 as f32));
            if let Some(slot) = p.table.get_mut(d2) {
                *slot = g;
            }
        }
        Ok(())
    }

    /// Evaluates observation likelihoods (belief updates, the rover's record, labels of real
    /// observations) with `arithmetic` from now on. The planner's branch tables
    /// ([`SenseGeometry`]) are always computed in `f32` at construction: they are part of the
    /// model, not of an observation. In place (not a by-value builder): the instance holds the
    /// geometry table, and every by-value move of it is a copy on a microcontroller's stack.
    ///
    /// # Errors
    /// [`FixedError::OutOfRange`] (and no change) for [`Arithmetic::Fixed`] if the signatures do
    /// not fit the fixed-point formats.
    pub fn set_arithmetic(&mut self, arithmetic: Arithmetic) -> Result<(), FixedError> {
        if arithmetic == Arithmetic::Fixed && self.fixed.is_none() {
            return Err(FixedError::OutOfRange);
        }
        self.arithmetic = arithmetic;
        Ok(())
    }

    /// The arithmetic of observation likelihoods.
    pub fn arithmetic(&self) -> Arithmetic {
        self.arithmetic
    }

    /// Grid side n.
    pub fn size(&self) -> u8 {
        self.size
    }

    /// The start cell.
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

    /// The sensor parameters.
    pub fn params(&self) -> &SensorParams {
        &self.params
    }

    /// The classification threshold L = ln((1 − τ)/τ) on λ.
    pub fn threshold(&self) -> f32 {
        self.threshold
    }

    /// The start state with the given rock qualities (bit i = rock i good) and an empty record.
    pub fn initial_state(&self, rocks: u32) -> ExtRsState {
        ExtRsState {
            rover: self.start,
            rocks: rocks & self.rock_mask(),
            ..ExtRsState::INIT
        }
    }

    /// A draw from the initial belief: uniformly random qualities.
    pub fn sample_initial<R: RngCore>(&self, rng: &mut R) -> ExtRsState {
        self.initial_state(rng.next_u32())
    }

    fn rock_mask(&self) -> u32 {
        let k = self.num_rocks().min(31);
        (1u32 << k) - 1
    }

    /// The rock a Sense action targets.
    pub fn sensed_rock(&self, a: Action) -> Option<usize> {
        let i = usize::from(a.checked_sub(SENSE_BASE)?);
        (i < self.num_rocks()).then_some(i)
    }

    /// The class means: μ̄ + δ/2 for a good rock, μ̄ − δ/2 for a bad one.
    pub fn class_mean(&self, good: bool) -> [f32; D] {
        let t = if good { 0.5 } else { -0.5 };
        let mut out = [0.0f32; D];
        for ((o, &m), &d) in out.iter_mut().zip(&self.mid).zip(&self.delta) {
            *o = m + t * d;
        }
        out
    }

    /// The noise geometry of sensing `rock` from `rover` (`None` for a rock that does not exist).
    pub fn geometry(&self, rover: Cell, rock: usize) -> Option<SenseGeometry> {
        let cell = self.layout.cell(rock)?;
        let dx = u32::from(rover.x.abs_diff(cell.x));
        let dy = u32::from(rover.y.abs_diff(cell.y));
        let d2 = (dx * dx + dy * dy) as usize;
        Some(match self.table.get(d2) {
            Some(g) => *g,
            None => self.geometry_at(libm::sqrtf(d2 as f32)),
        })
    }

    /// The noise geometry at Euclidean distance `dist` (computed, not tabulated).
    pub fn geometry_at(&self, dist: f32) -> SenseGeometry {
        let dist = if dist.is_finite() { dist.max(0.0) } else { 0.0 };
        let mut g = SenseGeometry::ZERO;
        for (iv, md) in g.inv_var.iter_mut().zip(&self.modality) {
            let growth = md.growth(dist);
            *iv = 1.0 / (md.sigma0_sq * growth);
            g.sum_log_growth += libm::logf(growth);
            g.delta_sq += md.kappa / growth;
        }
        let (same, opp, unc) = self.label_split(g.delta_sq);
        g.p_same = same;
        g.p_opp = opp;
        g.p_unc = unc;
        g.label_llr = self.label_llr(g.delta_sq);
        let post = |good| Self::posterior_from_llr(self.llr(&self.class_mean(good), &g), &g, good);
        g.expected_posterior = [post(false), post(true)];
        g
    }

    /// Δ²(dist) = δᵀ Σ(dist)⁻¹ δ.
    pub fn delta_sq_at(&self, dist: f32) -> f32 {
        self.geometry_at(dist).delta_sq
    }

    /// λ(o) = δᵀ Σ⁻¹ (o − μ̄): the log-likelihood ratio good : bad of `o`. One pass over D.
    pub fn llr(&self, o: &[f32; D], g: &SenseGeometry) -> f32 {
        if let (Arithmetic::Fixed, Some(f)) = (self.arithmetic, &self.fixed) {
            let mut s = [0.0f32; MODALITIES];
            f.llr_blocks(o, Self::CHANNELS, &mut s);
            let mut total = 0.0f32;
            for (&iv, &sb) in g.inv_var.iter().zip(&s) {
                total += iv * sb;
            }
            return total;
        }
        let c = Self::CHANNELS;
        let mut total = 0.0f32;
        let blocks = o
            .chunks_exact(c)
            .zip(self.mid.chunks_exact(c))
            .zip(self.v.chunks_exact(c))
            .zip(&g.inv_var);
        for (((ob, mb), vb), &iv) in blocks {
            let mut s = 0.0f32;
            for ((&x, &m), &vi) in ob.iter().zip(mb).zip(vb) {
                s += vi * (x - m);
            }
            total += iv * s;
        }
        total
    }

    /// log N(o; μ̄ + t δ/2, Σ) for the geometry `g` (t = 1 good, −1 bad, 0 the midpoint).
    /// One pass over D (Sherman–Morrison per block).
    pub fn log_density(&self, o: &[f32; D], t: f32, g: &SenseGeometry) -> f32 {
        let c = Self::CHANNELS;
        let cf = c as f32;
        if let (Arithmetic::Fixed, Some(f)) = (self.arithmetic, &self.fixed) {
            let mut st = [(0.0f32, 0.0f32); MODALITIES];
            f.density_blocks(o, t, c, &mut st);
            let mut quad = 0.0f32;
            for ((&(zz, sz), md), &iv) in st.iter().zip(&self.modality).zip(&g.inv_var) {
                quad += iv * (zz - md.sm * sz * sz) * md.inv_1m_rho;
            }
            let quad = quad.max(0.0);
            return self.log_norm0 - 0.5 * (cf * g.sum_log_growth + quad);
        }
        let half_t = 0.5 * t;
        let mut quad = 0.0f32;
        let blocks = o
            .chunks_exact(c)
            .zip(self.mid.chunks_exact(c))
            .zip(self.delta.chunks_exact(c))
            .zip(self.modality.iter().zip(&g.inv_var));
        for (((ob, mb), db), (md, &iv)) in blocks {
            let (mut zz, mut sz) = (0.0f32, 0.0f32);
            for ((&x, &m), &d) in ob.iter().zip(mb).zip(db) {
                let z = x - m - half_t * d;
                zz += z * z;
                sz += z;
            }
            quad += iv * (zz - md.sm * sz * sz) * md.inv_1m_rho;
        }
        let quad = quad.max(0.0);
        self.log_norm0 - 0.5 * (cf * g.sum_log_growth + quad)
    }

    /// P(ỹ | s', a) as [good, bad, uncertain] for a rock of quality `good` at separation Δ².
    pub fn label_probabilities(&self, delta_sq: f32, good: bool) -> [f32; NUM_INFERRED] {
        let (same, opp, unc) = self.label_split(delta_sq);
        if good {
            [same, opp, unc]
        } else {
            [opp, same, unc]
        }
    }

    /// (P(correct label), P(wrong label), P(uncertain)) at separation Δ².
    fn label_split(&self, delta_sq: f32) -> (f32, f32, f32) {
        if delta_sq.is_nan() || delta_sq <= 1e-10 || !delta_sq.is_finite() {
            return (0.0, 0.0, 1.0);
        }
        let d = libm::sqrtf(delta_sq);
        let m = 0.5 * delta_sq;
        let l = self.threshold;
        let same = normal_cdf((m - l) / d);
        let opp = normal_cdf((-m - l) / d);
        let unc = (normal_cdf((l - m) / d) - opp).max(0.0);
        (same, opp, unc)
    }

    /// The log-likelihood ratio of the label ỹ = good itself, ln(P(good | good)/P(good | bad)),
    /// at separation Δ²: what inferring good tells about the rock. It tends to L as Δ → 0 and is
    /// capped at 1000 nats when P(good | bad) underflows.
    pub fn label_llr(&self, delta_sq: f32) -> f32 {
        let (same, opp, _) = self.label_split(delta_sq);
        if same > 0.0 && opp > 0.0 {
            (libm::logf(same) - libm::logf(opp)).min(1000.0)
        } else if same > 0.0 {
            1000.0
        } else {
            // Both tails underflowed (Δ → 0): the asymptotic limit.
            self.threshold
        }
    }

    /// P(ỹ | o, s', a) as [good, bad, uncertain] from λ(o) at geometry `g` for a rock of
    /// quality `good`: the label prior times P_θ(o | ỹ) relative to the midpoint Gaussian
    /// (±λ/2 − Δ²/8, and 0 for uncertain), normalised in log space.
    fn posterior_from_llr(lam: f32, g: &SenseGeometry, good: bool) -> [f32; NUM_INFERRED] {
        let prior = g.label_probabilities(good);
        let q = g.delta_sq * 0.125;
        let rel = [0.5 * lam - q, -0.5 * lam - q, 0.0];
        let mut logw = [f32::NEG_INFINITY; NUM_INFERRED];
        let mut max = f32::NEG_INFINITY;
        for ((lw, &p), &r) in logw.iter_mut().zip(&prior).zip(&rel) {
            if p > 0.0 && r.is_finite() {
                *lw = libm::logf(p) + r;
                max = max.max(*lw);
            }
        }
        if !max.is_finite() {
            // Only an observation at infinity can get here; fall back to the prior.
            return prior;
        }
        let mut out = [0.0f32; NUM_INFERRED];
        let mut total = 0.0f32;
        for (dst, &lw) in out.iter_mut().zip(&logw) {
            *dst = libm::expf(lw - max);
            total += *dst;
        }
        for dst in out.iter_mut() {
            *dst /= total;
        }
        out
    }

    /// ỹ(o): the label of an observation (good if λ > L, bad if λ < −L, else uncertain).
    pub fn label_of(&self, o: &[f32; D], g: &SenseGeometry) -> usize {
        let lam = self.llr(o, g);
        if lam > self.threshold {
            Y_GOOD
        } else if lam < -self.threshold {
            Y_BAD
        } else {
            Y_UNCERTAIN
        }
    }

    fn sense_geometry(&self, s: &ExtRsState, a: Action) -> Option<(usize, SenseGeometry)> {
        let i = self.sensed_rock(a)?;
        Some((i, self.geometry(s.rover, i)?))
    }
}

impl<const D: usize, const T: usize> Problem for ExtRockSample<D, T> {
    type State = ExtRsState;
    type Obs = [f32; D];

    fn seal_tables(&self, s: &mut Seal) {
        s.u32(u32::from(self.size));
        s.u32(self.start.word());
        self.layout.seal(s);
        let p = &self.params;
        for xs in [&p.sigma0, &p.rho, &p.range, &p.share] {
            s.f32s(xs);
        }
        s.f32(p.delta0_sq);
        s.f32(p.tau);
        s.f32s(&self.mid);
        s.f32s(&self.delta);
        s.f32s(&self.v);
        for m in &self.modality {
            s.f32s(&[
                m.sigma0_sq,
                m.inv_range,
                m.sqrt_rho,
                m.sqrt_1m_rho,
                m.inv_1m_rho,
                m.sm,
                m.kappa,
            ]);
        }
        s.f32(self.log_norm0);
        s.f32(self.threshold);
        for g in &self.table {
            s.f32s(&g.inv_var);
            s.f32s(&[
                g.sum_log_growth,
                g.delta_sq,
                g.p_same,
                g.p_opp,
                g.p_unc,
                g.label_llr,
            ]);
            s.f32s(&g.expected_posterior[0]);
            s.f32s(&g.expected_posterior[1]);
        }
        s.u32(self.arithmetic as u32);
        match &self.fixed {
            Some(f) => {
                s.u32(1);
                f.seal(s);
            }
            None => s.u32(0),
        }
    }

    fn seal_state(&self, st: &ExtRsState, s: &mut Seal) {
        s.u32(st.rover.word() | u32::from(st.exited) << 16);
        s.u32(st.rocks);
        s.u32(st.sampled);
        for pair in st.evidence.chunks(2) {
            let lo = pair.first().copied().unwrap_or(0) as u16;
            let hi = pair.get(1).copied().unwrap_or(0) as u16;
            s.u32(u32::from(lo) | u32::from(hi) << 16);
        }
    }

    fn num_actions(&self) -> usize {
        usize::from(SENSE_BASE) + self.num_rocks().min(MAX_ROCKS)
    }

    /// East: every step east brings the rover nearer the exit, which ends the episode with
    /// the exit reward; it is legal everywhere.
    fn safe_action(&self, _s: &ExtRsState) -> Action {
        2
    }

    fn discount(&self) -> f32 {
        GAMMA
    }

    fn is_terminal(&self, s: &ExtRsState) -> bool {
        s.exited
    }

    fn step<R: RngCore>(&self, s: &ExtRsState, a: Action, _rng: &mut R) -> Step<ExtRsState> {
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
                -MOVE_COST
            }
            GridAction::Exited => {
                next.exited = true;
                EXIT_REWARD
            }
            GridAction::Blocked => -MOVE_COST,
            GridAction::Sample(Some(i)) if i < 32 => {
                next.sampled |= 1 << i;
                let (rocks, r) = sample_rock(s.rocks, i, ROCK_REWARD);
                next.rocks = rocks;
                r
            }
            GridAction::Sample(_) | GridAction::Other => 0.0,
        };
        Step {
            state: next,
            reward,
        }
    }

    fn is_sensing(&self, a: Action) -> bool {
        self.sensed_rock(a).is_some()
    }

    fn sample_observation<R: RngCore>(&self, s: &ExtRsState, a: Action, rng: &mut R) -> [f32; D] {
        let Some((i, _)) = self.sense_geometry(s, a) else {
            return [0.0; D];
        };
        let Some(cell) = self.layout.cell(i) else {
            return [0.0; D];
        };
        let dist = s.rover.distance(&cell);
        let mut out = self.class_mean(s.is_good(i));
        let c = Self::CHANNELS;
        for (ob, md) in out.chunks_exact_mut(c).zip(&self.modality) {
            let sd = libm::sqrtf(md.sigma0_sq) * (1.0 + dist * md.inv_range);
            let shared = md.sqrt_rho * standard_normal(rng);
            for x in ob.iter_mut() {
                *x += sd * (md.sqrt_1m_rho * standard_normal(rng) + shared);
            }
        }
        out
    }

    fn observation_log_likelihood(&self, o: &[f32; D], s: &ExtRsState, a: Action) -> f32 {
        let Some((i, g)) = self.sense_geometry(s, a) else {
            return if o.iter().all(|&x| x == 0.0) {
                0.0
            } else {
                f32::NEG_INFINITY
            };
        };
        let t = if s.is_good(i) { 1.0 } else { -1.0 };
        let ll = self.log_density(o, t, &g);
        if ll.is_nan() {
            f32::NEG_INFINITY
        } else {
            ll
        }
    }

    fn validate_observation(&self, o: &[f32; D], a: Action) -> Result<(), ObservationError> {
        if usize::from(a) >= self.num_actions() {
            return Err(ObservationError::NoSuchAction);
        }
        if !self.is_sensing(a) {
            return if o.iter().all(|&x| x == 0.0) {
                Ok(())
            } else {
                Err(ObservationError::UnexpectedObservation)
            };
        }
        for &x in o {
            if !x.is_finite() {
                return Err(ObservationError::NonFinite);
            }
            if x.is_subnormal() {
                return Err(ObservationError::Subnormal);
            }
            if x.abs() > SENSOR_RANGE {
                return Err(ObservationError::OutOfRange);
            }
        }
        Ok(())
    }

    fn num_inferred(&self, a: Action) -> usize {
        if self.is_sensing(a) {
            NUM_INFERRED
        } else {
            1
        }
    }

    fn expected_observation(&self, s: &ExtRsState, a: Action) -> [f32; D] {
        match self.sensed_rock(a) {
            Some(i) => self.class_mean(s.is_good(i)),
            None => [0.0; D],
        }
    }

    fn inferred_posterior(
        &self,
        o: &[f32; D],
        s: &ExtRsState,
        a: Action,
        out: &mut [f32; MAX_INFERRED],
    ) {
        *out = [0.0; MAX_INFERRED];
        let Some((i, g)) = self.sense_geometry(s, a) else {
            out[0] = 1.0;
            return;
        };
        let p = Self::posterior_from_llr(self.llr(o, &g), &g, s.is_good(i));
        out[..NUM_INFERRED].copy_from_slice(&p);
    }

    fn expected_inferred_posterior(
        &self,
        s: &ExtRsState,
        a: Action,
        out: &mut [f32; MAX_INFERRED],
    ) {
        *out = [0.0; MAX_INFERRED];
        let Some((i, g)) = self.sense_geometry(s, a) else {
            out[0] = 1.0;
            return;
        };
        let p = g.expected_posterior[usize::from(s.is_good(i))];
        out[..NUM_INFERRED].copy_from_slice(&p);
    }

    fn inferred_prior(&self, s: &ExtRsState, a: Action, y_tilde: usize) -> f32 {
        let Some((i, g)) = self.sense_geometry(s, a) else {
            return if y_tilde == 0 { 1.0 } else { 0.0 };
        };
        g.label_probabilities(s.is_good(i))
            .get(y_tilde)
            .copied()
            .unwrap_or(0.0)
    }

    /// Moves that stay on the grid (East is always legal: it may exit), Sample on an unsampled
    /// rock under the rover, and Sense for every unsampled rock. All of it is the observable part
    /// of the state, so every particle of a belief agrees.
    fn legal_actions(&self, s: &ExtRsState) -> u32 {
        let mut m = 1u32 << 2;
        if s.rover.y + 1 < self.size {
            m |= 1 << 0;
        }
        if s.rover.y > 0 {
            m |= 1 << 1;
        }
        if s.rover.x > 0 {
            m |= 1 << 3;
        }
        if let Some(i) = self.layout.rock_at(s.rover) {
            if !s.is_sampled(i) {
                m |= 1 << SAMPLE;
            }
        }
        m | ((self.rock_mask() & !s.sampled) << SENSE_BASE)
    }

    /// The rover on the grid, qualities and sampled marks only for existing rocks, no evidence
    /// for rocks that do not exist, and no sampled rock still good.
    fn is_valid_state(&self, s: &ExtRsState) -> bool {
        let k = self.num_rocks();
        s.rover.x < self.size
            && s.rover.y < self.size
            && s.rocks & !self.rock_mask() == 0
            && s.sampled & !self.rock_mask() == 0
            && s.rocks & s.sampled == 0
            && s.evidence.iter().skip(k).all(|&e| e == 0)
    }

    fn observe_into_state(&self, s: &mut ExtRsState, a: Action, o: &[f32; D]) {
        if let Some((i, g)) = self.sense_geometry(s, a) {
            let lam = self.llr(o, &g);
            s.add_evidence(i, lam);
        }
    }

    fn infer_into_state(&self, s: &mut ExtRsState, a: Action, y_tilde: usize) {
        if let Some((i, g)) = self.sense_geometry(s, a) {
            match y_tilde {
                Y_GOOD => s.add_evidence(i, g.label_llr),
                Y_BAD => s.add_evidence(i, -g.label_llr),
                _ => {}
            }
        }
    }

    fn rollout_action<R: RngCore>(&self, s: &ExtRsState, rng: &mut R) -> Action {
        if below(rng, ROLLOUT_RANDOM) == 0 {
            return below(rng, 4) as Action;
        }
        // The unsampled rocks believed good (a branch-free pass), then the nearest of them
        // (ties: lowest index). Most rollout steps find none and head for the exit.
        let mut wanted = 0u32;
        for (i, &e) in s.evidence.iter().enumerate() {
            wanted |= u32::from(e > 0) << i;
        }
        wanted &= !s.sampled & self.rock_mask();
        let mut target: Option<(u32, Cell)> = None;
        while wanted != 0 {
            let i = wanted.trailing_zeros() as usize;
            wanted &= wanted - 1;
            let Some(c) = self.layout.cell(i) else { break };
            if c == s.rover {
                return SAMPLE;
            }
            let d = s.rover.manhattan(&c);
            if target.is_none_or(|(best, _)| d < best) {
                target = Some((d, c));
            }
        }
        match target.map(|(_, c)| c) {
            Some(c) if c.x > s.rover.x => 2,
            Some(c) if c.x < s.rover.x => 3,
            Some(c) if c.y > s.rover.y => 0,
            Some(c) if c.y < s.rover.y => 1,
            _ => 2,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests;
