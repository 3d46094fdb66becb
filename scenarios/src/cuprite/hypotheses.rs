//! Cuprite's investigation hypotheses: the top level of its Science Hypothesis Map.
//!
//! Two hypotheses about the patch the rover crosses, h = 0 "hydrothermally altered" and
//! h = 1 "unaltered igneous or metamorphic rock", with P(yᵢ | h) the same for every rock
//! ([`HYPOTHESIS_CONDITIONAL`]; sources and reasoning in docs/cuprite.md, "Hypotheses"). Under
//! the prior P(h) = (½, ½) every rock's marginal is the uniform prior of the flat study
//! ([`super::PRIOR`]), so the hierarchy adds exactly one thing: rocks are correlated through h.
//!
//! ## The H objective
//! With [`Objective::Hypotheses`] a sensing action pays, instead of the chlorite detection
//! reward, R_H times the expected drop of the entropy of P(h) that the reading brings:
//!
//! R(s, sense i) = R_H · uᵢ · [H(b) − Σ_ỹ P(ỹ | yᵢ, ℓ) H(b ⊙ P(ỹ | ·, ℓ))]
//!
//! where b = P(h | readings so far) is carried in the simulated state
//! ([`super::CupriteState::hypothesis`], set from the belief's posterior when the planner draws
//! a state), P(ỹ | h, ℓ) = Σ_y P(y | h) P(ỹ | y, ℓ) is the classified label's law under h, and
//! uᵢ what a reading of rock i still has to tell about h ([`Reread`]: by default 1 for a rock
//! never read and 0 after, since a rock's evidence about h is its class, which the first
//! reading mostly settles). After the reading b moves by the expected log-likelihood ratio of
//! the label, tempered by uᵢ:
//! logit b ← logit b + uᵢ Σ_ỹ P(ỹ | yᵢ, ℓ) ln [P(ỹ | h=0, ℓ) / P(ỹ | h=1, ℓ)]. Both are
//! deterministic in the state, so the generative step stays a function of (s, a). The study
//! scores the agents on the exact posterior of [`shm_core::belief::HierarchicalBelief`], not on
//! this planning surrogate.

use super::{Cuprite, CupriteState, LevelTable, NUM_CLASSES};
use shm_core::belief::HypothesisMap;
use shm_core::math::binary_entropy;

/// Number of investigation hypotheses.
pub const NUM_HYPOTHESES: usize = 2;
/// The hypotheses in index order.
pub const HYPOTHESIS_NAMES: [&str; NUM_HYPOTHESES] =
    ["hydrothermally altered", "unaltered igneous or metamorphic"];
/// Index of the altered hypothesis.
pub const ALTERED: usize = 0;
/// P(h): no preference.
pub const HYPOTHESIS_PRIOR: [f32; NUM_HYPOTHESES] = [0.5, 0.5];
/// P(y | h) over chlorite, montmorillonite, almandine, clinochlore, hypersthene: alteration
/// products (the two chlorites, the smectite) three times as likely under alteration, the
/// primary minerals (garnet, orthopyroxene) seven times as likely without it. Each class has
/// marginal 0.2 under [`HYPOTHESIS_PRIOR`].
pub const HYPOTHESIS_CONDITIONAL: [[f32; NUM_CLASSES]; NUM_HYPOTHESES] = [
    [0.30, 0.30, 0.05, 0.30, 0.05],
    [0.10, 0.10, 0.35, 0.10, 0.35],
];
/// [`CupriteState::hypothesis`] of P(h = 0) = 1.
pub const HYPOTHESIS_ONE: u16 = u16::MAX;

/// The reward a sensing action pays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Objective {
    /// Chlorite detection weighted by information quality (the paper's Table II reward).
    Minerals,
    /// The expected drop of the entropy of P(h) (see the module docs).
    Hypotheses,
}

/// What a reading of an already-read rock earns on H: the part uᵢ of the module docs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
pub enum Reread {
    /// Only a rock's first reading pays (uᵢ = 1 for a rock never read, else 0): its class
    /// is the evidence about h, and the first reading carries most of it. The default: on the
    /// selection seed it reached P(h) ≥ 0.95 with the fewest sensing actions.
    First = 0,
    /// uᵢ = 1 − rᵢ, the part of the rock's chlorite question still open.
    Tempered = 1,
    /// uᵢ = (1 − rᵢ)²: re-reads discounted more.
    Squared = 2,
}

impl Reread {
    /// uᵢ for a rock resolved `resolved` / [`super::RESOLVED`].
    pub fn open(self, resolved: u8) -> f32 {
        let o = 1.0 - f32::from(resolved) / f32::from(super::RESOLVED);
        match self {
            Reread::First => {
                if resolved == 0 {
                    1.0
                } else {
                    0.0
                }
            }
            Reread::Tempered => o,
            Reread::Squared => o * o,
        }
    }
}

/// The scenario's map: [`HYPOTHESIS_PRIOR`] and [`HYPOTHESIS_CONDITIONAL`], checked when the
/// crate compiles.
pub const HYPOTHESIS_MAP: HypothesisMap<NUM_HYPOTHESES, NUM_CLASSES> =
    match HypothesisMap::new(HYPOTHESIS_PRIOR, HYPOTHESIS_CONDITIONAL) {
        Ok(m) => m,
        Err(_) => panic!("HYPOTHESIS_PRIOR and HYPOTHESIS_CONDITIONAL must be distributions"),
    };

/// P(h = 0) of a quantised [`CupriteState::hypothesis`].
pub fn hypothesis_probability(q: u16) -> f32 {
    f32::from(q) / f32::from(HYPOTHESIS_ONE)
}

/// The quantised form of P(h = 0) = `p` (clamped to [0, 1]; NaN is ½).
pub fn quantise_hypothesis(p: f32) -> u16 {
    let p = if p.is_nan() { 0.5 } else { p.clamp(0.0, 1.0) };
    libm::roundf(p * f32::from(HYPOTHESIS_ONE)) as u16
}

/// P(ỹ | h, ℓ) = Σ_y P(y | h) P(ỹ | y, ℓ) for one level's confusion table.
pub fn label_given_hypothesis(
    map: &HypothesisMap<NUM_HYPOTHESES, NUM_CLASSES>,
    confusion: &LevelTable,
) -> [[f32; NUM_CLASSES]; NUM_HYPOTHESES] {
    let mut q = [[0.0f32; NUM_CLASSES]; NUM_HYPOTHESES];
    for (qh, cond) in q.iter_mut().zip(map.conditional().iter()) {
        for (y, &py) in cond.iter().enumerate() {
            for (x, &c) in qh.iter_mut().zip(confusion[y].iter()) {
                *x += py * c;
            }
        }
    }
    q
}

impl Cuprite {
    /// The H objective's expected entropy drop (nats, before R_H) and the next quantised
    /// P(h = 0), for a reading of a rock of class `y` at a level with `confusion`, from
    /// P(h = 0) = `b0`, with `unresolved` ∈ [0, 1] of the rock still open.
    pub fn hypothesis_gain(
        &self,
        b0: u16,
        y: usize,
        confusion: &LevelTable,
        unresolved: f32,
    ) -> (f32, u16) {
        let p0 = hypothesis_probability(b0);
        if b0 == 0 || b0 == HYPOTHESIS_ONE || unresolved <= 0.0 {
            return (0.0, b0);
        }
        let q = label_given_hypothesis(self.hypotheses(), confusion);
        let row = &confusion[y.min(NUM_CLASSES - 1)];
        let mut after = 0.0f32;
        let mut shift = 0.0f32;
        for ((&c, &q0), &q1) in row.iter().zip(q[0].iter()).zip(q[1].iter()) {
            let (a, b) = (p0 * q0, (1.0 - p0) * q1);
            if c <= 0.0 || a + b <= 0.0 {
                continue;
            }
            after += c * binary_entropy(a / (a + b));
            if q0 > 0.0 && q1 > 0.0 {
                shift += c * (libm::logf(q0) - libm::logf(q1));
            }
        }
        let gain = (binary_entropy(p0) - after).max(0.0) * unresolved;
        let logit = libm::logf(p0) - libm::logf(1.0 - p0) + unresolved * shift;
        let next = 1.0 / (1.0 + libm::expf(-logit));
        (gain, quantise_hypothesis(next))
    }

    /// The instance with another hypothesis map (the vent example's guide shows one).
    pub fn with_hypotheses(mut self, map: HypothesisMap<NUM_HYPOTHESES, NUM_CLASSES>) -> Self {
        self.hypotheses = map;
        self
    }

    /// The hypothesis map.
    pub fn hypotheses(&self) -> &HypothesisMap<NUM_HYPOTHESES, NUM_CLASSES> {
        &self.hypotheses
    }

    /// A world drawn from the Science Hypothesis Map itself: h from P(h), then every rock's
    /// class from P(y | h). Returns h and the start state.
    pub fn sample_from_hypotheses<R: rand_core::RngCore>(
        &self,
        rng: &mut R,
    ) -> (usize, CupriteState) {
        let h = shm_core::model::sample_categorical(rng, self.hypotheses.prior());
        let h = h.min(NUM_HYPOTHESES - 1);
        let mut m = [0usize; super::NUM_ROCKS];
        for x in m.iter_mut() {
            *x = shm_core::model::sample_categorical(rng, &self.hypotheses.conditional()[h]);
        }
        (h, self.initial_state(&m))
    }
}

impl shm_core::belief::HierarchicalProblem<NUM_HYPOTHESES, { super::NUM_ROCKS }, NUM_CLASSES>
    for Cuprite
{
    fn hypotheses(&self) -> &HypothesisMap<NUM_HYPOTHESES, NUM_CLASSES> {
        &self.hypotheses
    }

    fn with_hypothesis_posterior(
        &self,
        mut s: CupriteState,
        posterior: &[f32; NUM_HYPOTHESES],
    ) -> CupriteState {
        s.hypothesis = quantise_hypothesis(posterior[ALTERED]);
        s
    }
}
