//! The top level of the Science Hypothesis Map: investigation hypotheses H above the factors.
//!
//! The SHM is H → Y → O with P(h, y, o) = P(h) · Πᵢ P(yᵢ | h) · P(o | y). A [`HypothesisMap`]
//! holds P(h) and the conditional P(y | h) of one factor (the same for every factor: "this
//! region is hydrothermally altered" makes every rock more likely to be an alteration mineral).
//! Given h the factors are independent, so the exact posterior is a mixture over h of factored
//! posteriors, weighted by P(h | data):
//!
//! P(h, y | data) = P(h | data) · Πᵢ P(yᵢ | h, data)
//!
//! [`HierarchicalBelief`] keeps exactly that: `H` weights and `H × F` marginals of `K` values.
//! A reading of factor i with likelihoods ℓₖ = P(o | yᵢ = k) moves
//!
//! * the weights by the evidence of each hypothesis, P(h) ← P(h) · Σₖ P(yᵢ = k | h, data) ℓₖ / Z,
//! * and, under every hypothesis, factor i's marginal by Bayes' rule,
//!
//! so a reading at one rock moves every other rock's marginal P(yⱼ) = Σₕ P(h) P(yⱼ | h) through
//! the weights. With one hypothesis it is the [`super::FactoredBelief`] update exactly.
//!
//! ## Deprivation
//! A reading that every hypothesis finds impossible (every term −∞) leaves the belief as it was
//! and reports [`UpdateEvent::Deprived`]. A hypothesis that finds it impossible while another
//! does not gets weight 0 and keeps its marginals (they no longer matter).

use super::factored::{bayes, categorical};
use super::{Belief, BeliefError, FactoredProblem, UpdateEvent, MARGINAL_SUM_TOLERANCE};
use crate::integrity::{Corruption, Seal};
use crate::problem::{ConstInit, Validated};
use crate::rng::uniform01;
use rand_core::RngCore;

/// Most hypotheses a map may declare: the posterior is reported per step, in the trace and
/// through the C interface, so it is meant to be read by people ("altered or not").
pub const MAX_HYPOTHESES: usize = 8;

/// A posterior over at most [`MAX_HYPOTHESES`] hypotheses by value: what a step report, a trace
/// line or a C caller carries (empty for a belief without hypotheses).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HypothesisPosterior {
    len: u8,
    p: [f32; MAX_HYPOTHESES],
}

impl HypothesisPosterior {
    /// No hypotheses (a flat belief).
    pub const NONE: Self = Self {
        len: 0,
        p: [0.0; MAX_HYPOTHESES],
    };

    /// The first [`MAX_HYPOTHESES`] entries of `p`.
    pub fn new(p: &[f32]) -> Self {
        let mut out = Self::NONE;
        for (d, &s) in out.p.iter_mut().zip(p.iter()) {
            *d = s;
            out.len += 1;
        }
        out
    }

    /// P(h | data), h = 0 … len − 1.
    pub fn as_slice(&self) -> &[f32] {
        &self.p[..usize::from(self.len).min(MAX_HYPOTHESES)]
    }

    /// Whether there are no hypotheses.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// What is wrong with one row (the prior or one conditional) of a hypothesis map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum RowFault {
    /// The entry in this column is NaN or infinite.
    NonFinite {
        /// Column of the entry.
        column: u16,
    },
    /// The entry in this column is negative.
    Negative {
        /// Column of the entry.
        column: u16,
    },
    /// The row does not sum to one within [`MARGINAL_SUM_TOLERANCE`].
    Sum,
}

/// Why a hypothesis map was refused. Nothing is built and nothing is changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum HypothesisError {
    /// The prior P(h) is not a distribution.
    Prior(RowFault),
    /// The conditional P(y | h) of hypothesis `row` is not a distribution.
    Conditional {
        /// The hypothesis whose row is at fault.
        row: u8,
        /// What is wrong with it.
        fault: RowFault,
    },
}

impl core::fmt::Display for RowFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NonFinite { column } => write!(f, "entry {column} is not finite"),
            Self::Negative { column } => write!(f, "entry {column} is negative"),
            Self::Sum => write!(f, "does not sum to 1 within {MARGINAL_SUM_TOLERANCE}"),
        }
    }
}

impl core::fmt::Display for HypothesisError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Prior(e) => write!(f, "hypothesis prior P(h): {e}"),
            Self::Conditional { row, fault } => write!(f, "P(y | h = {row}): {fault}"),
        }
    }
}

impl core::error::Error for HypothesisError {}

/// Checks one row: every entry finite and non-negative, the sum one within the tolerance.
/// `const`, so that a scenario's map of constants is checked when it compiles.
const fn check_row(row: &[f32]) -> Result<(), RowFault> {
    let mut total = 0.0f32;
    let mut c = 0;
    while c < row.len() {
        let p = row[c];
        let column = if c > u16::MAX as usize {
            u16::MAX
        } else {
            c as u16
        };
        if !p.is_finite() {
            return Err(RowFault::NonFinite { column });
        }
        if p < 0.0 {
            return Err(RowFault::Negative { column });
        }
        total += p;
        c += 1;
    }
    // The terms are finite, so the total is finite or +∞ (never NaN), and +∞ is refused.
    if (total - 1.0).abs() > MARGINAL_SUM_TOLERANCE {
        return Err(RowFault::Sum);
    }
    Ok(())
}

/// P(h) and P(y | h) for `H` hypotheses over factors of `K` values, validated on construction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HypothesisMap<const H: usize, const K: usize> {
    prior: [f32; H],
    conditional: [[f32; K]; H],
}

impl<const H: usize, const K: usize> HypothesisMap<H, K> {
    const CHECK: () = assert!(
        H > 0 && H <= MAX_HYPOTHESES && K > 0 && K <= 256,
        "a hypothesis map needs 1..=MAX_HYPOTHESES hypotheses and 1..=256 values per factor"
    );

    /// The map P(h) = `prior[h]`, P(y = k | h) = `conditional[h][k]`.
    ///
    /// # Errors
    /// [`HypothesisError`] naming the first row that is not a distribution: every entry must
    /// be finite and non-negative and every row sum to one within [`MARGINAL_SUM_TOLERANCE`].
    ///
    /// `const`: a scenario's map of constants is checked when it compiles (see
    /// [`Self::new`] in a `const` item).
    pub const fn new(prior: [f32; H], conditional: [[f32; K]; H]) -> Result<Self, HypothesisError> {
        let () = Self::CHECK;
        if let Err(e) = check_row(&prior) {
            return Err(HypothesisError::Prior(e));
        }
        let mut h = 0;
        while h < H {
            if let Err(fault) = check_row(&conditional[h]) {
                // H ≤ MAX_HYPOTHESES, so h fits.
                return Err(HypothesisError::Conditional {
                    row: h as u8,
                    fault,
                });
            }
            h += 1;
        }
        Ok(Self { prior, conditional })
    }

    /// P(h).
    pub fn prior(&self) -> &[f32; H] {
        &self.prior
    }

    /// P(y | h), row h.
    pub fn conditional(&self) -> &[[f32; K]; H] {
        &self.conditional
    }

    /// The prior marginal of one factor, P(y = k) = Σₕ P(h) P(y = k | h).
    pub fn marginal(&self) -> [f32; K] {
        let mut m = [0.0f32; K];
        for (w, row) in self.prior.iter().zip(self.conditional.iter()) {
            for (x, &p) in m.iter_mut().zip(row.iter()) {
                *x += w * p;
            }
        }
        m
    }

    /// Folds the map into `seal` (part of a scenario's tables).
    pub fn seal(&self, seal: &mut Seal) {
        seal.f32s(&self.prior);
        for row in &self.conditional {
            seal.f32s(row);
        }
    }
}

/// A factored scenario with hypotheses above its factors.
pub trait HierarchicalProblem<const H: usize, const F: usize, const K: usize>:
    FactoredProblem<F, K>
{
    /// The scenario's hypothesis map (validated when the scenario was built).
    fn hypotheses(&self) -> &HypothesisMap<H, K>;

    /// The state the planner simulates from, given the hypothesis posterior of the belief it
    /// was drawn from: a scenario whose reward is information about H keeps the posterior in
    /// the state (Cuprite's H objective does). The default keeps `s` as it is.
    fn with_hypothesis_posterior(&self, s: Self::State, posterior: &[f32; H]) -> Self::State {
        let _ = posterior;
        s
    }
}

/// The exact belief of a [`HierarchicalProblem`]: P(h | data) and, per hypothesis, the `F`
/// marginals P(yᵢ | h, data). A new belief is all zero bytes (when `S::INIT` is) and empty
/// until [`Self::start`].
#[derive(Clone, Debug)]
pub struct HierarchicalBelief<S, const H: usize, const F: usize, const K: usize> {
    observable: S,
    pub(crate) posterior: [f32; H],
    marginals: [[[f32; K]; F]; H],
    started: bool,
}

impl<S: ConstInit, const H: usize, const F: usize, const K: usize> Default
    for HierarchicalBelief<S, H, F, K>
{
    fn default() -> Self {
        Self::new()
    }
}

impl<S: ConstInit, const H: usize, const F: usize, const K: usize> HierarchicalBelief<S, H, F, K> {
    const CHECK: () = assert!(
        H > 0 && H <= MAX_HYPOTHESES && F > 0 && K > 0 && K <= 256,
        "a hierarchical belief needs 1..=MAX_HYPOTHESES hypotheses, a factor and 1..=256 values"
    );

    /// An empty belief; usable in a `static` initialiser.
    pub const fn new() -> Self {
        let () = Self::CHECK;
        Self {
            observable: S::INIT,
            posterior: [0.0; H],
            marginals: [[[0.0; K]; F]; H],
            started: false,
        }
    }

    /// Starts from the scenario's hypothesis map (P(h), and P(y | h) for every factor), with
    /// the observable part of `initial`. Cannot fail: the map was validated when it was built.
    pub fn start<P>(&mut self, problem: &P, initial: S)
    where
        P: HierarchicalProblem<H, F, K, State = S>,
    {
        let map = problem.hypotheses();
        self.observable = initial;
        self.posterior = *map.prior();
        for (rows, cond) in self.marginals.iter_mut().zip(map.conditional().iter()) {
            for row in rows.iter_mut() {
                *row = *cond;
            }
        }
        self.started = true;
    }

    /// Replaces the belief exactly (no renormalisation, so that a restored belief is
    /// bit-identical).
    ///
    /// # Errors
    /// [`BeliefError::BadWeights`] unless the posterior and every marginal are distributions
    /// (finite, non-negative, summing to one within [`MARGINAL_SUM_TOLERANCE`]); the belief is
    /// then unchanged.
    pub fn restore(
        &mut self,
        observable: S,
        posterior: [f32; H],
        marginals: [[[f32; K]; F]; H],
    ) -> Result<(), BeliefError> {
        check_all(&posterior, &marginals)?;
        self.observable = observable;
        self.posterior = posterior;
        self.marginals = marginals;
        self.started = true;
        Ok(())
    }

    /// P(h | data).
    pub fn posterior(&self) -> &[f32; H] {
        &self.posterior
    }

    /// P(yᵢ = k | h, data): `[h][i][k]`.
    pub fn conditional_marginals(&self) -> &[[[f32; K]; F]; H] {
        &self.marginals
    }

    /// P(factor `i` = `k` | data) = Σₕ P(h | data) P(yᵢ = k | h, data); 0 outside the ranges.
    pub fn probability(&self, i: usize, k: usize) -> f32 {
        let mut p = 0.0f32;
        for (w, rows) in self.posterior.iter().zip(self.marginals.iter()) {
            p += w * rows.get(i).and_then(|r| r.get(k)).copied().unwrap_or(0.0);
        }
        p
    }

    /// The hypothesis with the largest posterior (the first of equals) and its probability.
    pub fn map_hypothesis(&self) -> (usize, f32) {
        let mut best = (0, self.posterior[0]);
        for (h, &p) in self.posterior.iter().enumerate() {
            if p > best.1 {
                best = (h, p);
            }
        }
        best
    }

    /// The state that carries the observable part (its factor values mean nothing).
    pub fn observable(&self) -> &S {
        &self.observable
    }

    /// Whether [`Self::start`] or [`Self::restore`] has filled the belief.
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Conditions on a reading of factor `i` with log-likelihoods `ll[k]` = ln P(o | yᵢ = k):
    /// the exact update of the module docs. Returns [`UpdateEvent::Deprived`] (belief
    /// unchanged) when every hypothesis finds the reading impossible or `i` is out of range.
    pub fn condition(&mut self, i: usize, ll: &[f32; K]) -> UpdateEvent {
        if i >= F {
            return UpdateEvent::Deprived;
        }
        // ln of each hypothesis' evidence ln Σₖ P(yᵢ = k | h) ℓₖ, by the max trick.
        let mut evidence = [f32::NEG_INFINITY; H];
        for (e, (&w, rows)) in evidence
            .iter_mut()
            .zip(self.posterior.iter().zip(self.marginals.iter()))
        {
            if w > 0.0 {
                *e = libm::logf(w) + log_evidence(&rows[i], ll);
            }
        }
        let max = evidence.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        if !max.is_finite() {
            return UpdateEvent::Deprived;
        }
        let mut total = 0.0f32;
        for (w, &e) in self.posterior.iter_mut().zip(evidence.iter()) {
            *w = if e.is_finite() {
                libm::expf(e - max)
            } else {
                0.0
            };
            total += *w;
        }
        // total ≥ 1: the largest term is exp(0).
        for w in self.posterior.iter_mut() {
            *w /= total;
        }
        for (rows, &e) in self.marginals.iter_mut().zip(evidence.iter()) {
            if e.is_finite() {
                // Cannot be deprived: this hypothesis gives the reading positive evidence.
                let _ = bayes(&mut rows[i], ll);
            }
        }
        UpdateEvent::Normal
    }
}

/// ln Σₖ pₖ exp(ℓₖ) over the entries with mass and a finite likelihood (−∞ if none).
fn log_evidence<const K: usize>(row: &[f32; K], ll: &[f32; K]) -> f32 {
    let mut max = f32::NEG_INFINITY;
    for (&p, &l) in row.iter().zip(ll.iter()) {
        if p > 0.0 && l.is_finite() {
            max = max.max(l);
        }
    }
    if !max.is_finite() {
        return f32::NEG_INFINITY;
    }
    let mut s = 0.0f32;
    for (&p, &l) in row.iter().zip(ll.iter()) {
        if p > 0.0 && l.is_finite() {
            s += p * libm::expf(l - max);
        }
    }
    max + libm::logf(s)
}

/// The posterior and every marginal a distribution.
pub(crate) fn check_all<const H: usize, const F: usize, const K: usize>(
    posterior: &[f32; H],
    marginals: &[[[f32; K]; F]; H],
) -> Result<(), BeliefError> {
    check_row(posterior).map_err(|_| BeliefError::BadWeights)?;
    for rows in marginals {
        for row in rows {
            check_row(row).map_err(|_| BeliefError::BadWeights)?;
        }
    }
    Ok(())
}

impl<P, const H: usize, const F: usize, const K: usize> Belief<P>
    for HierarchicalBelief<P::State, H, F, K>
where
    P: HierarchicalProblem<H, F, K>,
{
    const EMPTY: Self = Self::new();

    fn is_empty(&self) -> bool {
        !self.started
    }

    /// h from P(h | data), then every factor from its marginal under h.
    fn draw<R: RngCore>(&self, problem: &P, rng: &mut R) -> Option<P::State> {
        if !self.started {
            return None;
        }
        let h = usize::from(categorical(&self.posterior, uniform01(rng)));
        let rows = self.marginals.get(h)?;
        let mut values = [0u8; F];
        for (v, row) in values.iter_mut().zip(rows.iter()) {
            *v = categorical(row, uniform01(rng));
        }
        let s = problem.with_factors(&self.observable, &values);
        Some(problem.with_hypothesis_posterior(s, &self.posterior))
    }

    fn representative(&self) -> Option<&P::State> {
        self.started.then_some(&self.observable)
    }

    fn update_with<R: RngCore>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        rng: &mut R,
    ) -> UpdateEvent {
        let (obs, a) = (o.observation(), o.action());
        // As in the factored belief: the observable part moves without the factors.
        self.observable = problem.step(&self.observable, a, rng).state;
        if !problem.is_sensing(a) {
            return UpdateEvent::Normal;
        }
        let mut ll = [0.0f32; K];
        let ev = match problem.factor_log_likelihoods(obs, &self.observable, a, &mut ll) {
            None => UpdateEvent::Normal,
            Some(i) => self.condition(i, &ll),
        };
        problem.observe_into_state(&mut self.observable, a, obs);
        ev
    }

    fn seal(&self, problem: &P, seal: &mut Seal) -> Result<(), Corruption> {
        seal.u32(u32::from(self.started));
        seal.f32s(&self.posterior);
        for rows in &self.marginals {
            for row in rows {
                seal.f32s(row);
            }
        }
        problem.seal_state(&self.observable, seal);
        if self.started && check_all(&self.posterior, &self.marginals).is_ok() {
            Ok(())
        } else {
            Err(Corruption::NonFinite)
        }
    }
}

#[cfg(test)]
mod tests;
