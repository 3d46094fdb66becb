//! A particle belief in fixed arrays.
//!
//! The belief b(s) is `len ≤ N` weighted states. Execution (the `Execute` procedure of
//! Algorithm 1) is [`ParticleBelief::update`]: predict every particle through the transition
//! model, reweight with the *full* observation likelihood P_θ(o | y', s', a), then resample
//! systematically. Planning never changes the belief; it only samples from it.
//!
//! ## Particle deprivation
//! When the observation is valid but impossible under every particle (every log-weight is −∞ or
//! the weights underflow to zero), the observation carries no usable evidence for this particle
//! set. The rule is: keep the predicted particles with their prior weights (the update degrades
//! to a prediction), and report [`UpdateEvent::Deprived`]. The belief stays a proper distribution
//! and the caller learns that the sensor and the model disagree.

use crate::problem::{Action, ConstInit, ObservationError, Problem};
use crate::rng::uniform01;
use rand_core::RngCore;

/// What a belief update did besides the normal path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum UpdateEvent {
    /// Predicted, reweighted and resampled normally.
    Normal,
    /// Every particle gave the observation zero likelihood: the observation was ignored (the
    /// update is a prediction only) and the belief kept its prior weights.
    Deprived,
}

/// Why a belief operation was refused. The belief is left byte-identical.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum BeliefError {
    /// The observation failed the scenario's validation.
    Observation(ObservationError),
    /// The belief holds no particles.
    Empty,
    /// More particles were offered than the capacity `N`.
    Capacity,
    /// A weight was negative, NaN or infinite, or all weights were zero.
    BadWeights,
}

impl core::fmt::Display for BeliefError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Observation(e) => write!(f, "observation rejected: {e}"),
            Self::Empty => f.write_str("belief has no particles"),
            Self::Capacity => f.write_str("more particles than the belief capacity"),
            Self::BadWeights => f.write_str("weights are not a proper distribution"),
        }
    }
}

impl core::error::Error for BeliefError {}

impl From<ObservationError> for BeliefError {
    fn from(e: ObservationError) -> Self {
        Self::Observation(e)
    }
}

/// A weighted particle set with at most `N` particles of state `S`.
#[derive(Clone, Debug)]
pub struct ParticleBelief<S, const N: usize> {
    states: [S; N],
    weights: [f32; N],
    len: usize,
    /// False when all weights are equal (after resampling), so sampling is O(1). Stored as
    /// the negation of "uniform" so that a new belief is all zero bytes when `S::INIT` is, and a
    /// `static` belief then costs no flash.
    weighted: bool,
}

impl<S: ConstInit, const N: usize> Default for ParticleBelief<S, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S: ConstInit, const N: usize> ParticleBelief<S, N> {
    const CHECK: () = assert!(
        N > 0 && N < (u32::MAX as usize),
        "belief capacity out of range"
    );

    /// An empty belief; usable in a `static` initialiser.
    pub const fn new() -> Self {
        let () = Self::CHECK;
        Self {
            states: [S::INIT; N],
            weights: [0.0; N],
            len: 0,
            weighted: false,
        }
    }

    /// Capacity `N`.
    pub const fn capacity(&self) -> usize {
        N
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Fills the belief with `n ≤ N` equally weighted particles drawn by `draw`.
    pub fn fill_with<R: RngCore, F: FnMut(&mut R) -> S>(
        &mut self,
        n: usize,
        rng: &mut R,
        mut draw: F,
    ) -> Result<(), BeliefError> {
        if n == 0 {
            return Err(BeliefError::Empty);
        }
        if n > N {
            return Err(BeliefError::Capacity);
        }
        let w = 1.0 / n as f32;
        for (s, wt) in self.states.iter_mut().zip(self.weights.iter_mut()).take(n) {
            *s = draw(rng);
            *wt = w;
        }
        self.len = n;
        self.weighted = false;
        Ok(())
    }

    /// Replaces the belief by the given weighted particles (validated: finite, non-negative,
    /// positive total); the weights are normalised.
    pub fn set_weighted(&mut self, states: &[S], weights: &[f32]) -> Result<(), BeliefError> {
        if states.is_empty() || states.len() != weights.len() {
            return Err(BeliefError::Empty);
        }
        if states.len() > N {
            return Err(BeliefError::Capacity);
        }
        let mut total = 0.0f32;
        for &w in weights {
            if !w.is_finite() || w < 0.0 {
                return Err(BeliefError::BadWeights);
            }
            total += w;
        }
        if !(total > 0.0 && total.is_finite()) {
            return Err(BeliefError::BadWeights);
        }
        for (i, (s, w)) in states.iter().zip(weights).enumerate() {
            self.states[i] = *s;
            self.weights[i] = *w / total;
        }
        self.len = states.len();
        self.weighted = true;
        Ok(())
    }

    /// Whether all weights are known to be equal (after `fill_with` or resampling), in which
    /// case sampling is O(1). Part of the exact state a checkpoint must restore.
    pub fn is_uniform(&self) -> bool {
        !self.weighted
    }

    /// Restores a belief exactly as saved: states, weights and the uniform flag, without
    /// renormalising (so a restored belief is bit-identical). Validated like
    /// [`Self::set_weighted`]: finite, non-negative weights with a positive total, and when
    /// `uniform` is claimed the weights must all be equal.
    pub fn restore(
        &mut self,
        states: &[S],
        weights: &[f32],
        uniform: bool,
    ) -> Result<(), BeliefError> {
        if states.is_empty() || states.len() != weights.len() {
            return Err(BeliefError::Empty);
        }
        if states.len() > N {
            return Err(BeliefError::Capacity);
        }
        let mut total = 0.0f32;
        for &w in weights {
            if !w.is_finite() || w < 0.0 {
                return Err(BeliefError::BadWeights);
            }
            total += w;
        }
        if !(total > 0.0 && total.is_finite()) {
            return Err(BeliefError::BadWeights);
        }
        if uniform && weights.iter().any(|w| w.to_bits() != weights[0].to_bits()) {
            return Err(BeliefError::BadWeights);
        }
        for (i, (s, w)) in states.iter().zip(weights).enumerate().take(N) {
            self.states[i] = *s;
            self.weights[i] = *w;
        }
        self.len = states.len();
        self.weighted = !uniform;
        Ok(())
    }

    /// Overwrites the belief in place with `len` particles produced by `next(i)` and the
    /// given uniform flag (no renormalisation), for a caller that has already validated what
    /// `next` yields (a checkpoint's second decoding pass). Returns false, leaving an empty
    /// belief, if `len` is 0 or above capacity or `next` fails, or if the weights are not
    /// finite, non-negative with a positive total.
    pub(crate) fn restore_with<F>(&mut self, len: usize, uniform: bool, mut next: F) -> bool
    where
        F: FnMut(usize) -> Option<(S, f32)>,
    {
        if len == 0 || len > N {
            return false;
        }
        let mut total = 0.0f32;
        for i in 0..len.min(N) {
            let Some((s, w)) = next(i) else {
                self.len = 0;
                return false;
            };
            self.states[i] = s;
            self.weights[i] = w;
            if !w.is_finite() || w < 0.0 {
                self.len = 0;
                return false;
            }
            total += w;
        }
        if !(total > 0.0 && total.is_finite()) {
            self.len = 0;
            return false;
        }
        self.len = len;
        self.weighted = !uniform;
        true
    }

    /// The particles' states.
    pub fn states(&self) -> &[S] {
        // `min(N)` lets the compiler drop the bounds check (len ≤ N is an invariant).
        &self.states[..self.len.min(N)]
    }

    /// The particles' normalised weights.
    pub fn weights(&self) -> &[f32] {
        &self.weights[..self.len.min(N)]
    }

    /// Iterates over `(state, weight)`.
    pub fn iter(&self) -> impl Iterator<Item = (&S, f32)> {
        self.states().iter().zip(self.weights().iter().copied())
    }

    /// Effective sample size 1 / Σ wᵢ² (weights are kept normalised).
    pub fn effective_sample_size(&self) -> f32 {
        let s2: f32 = self.weights().iter().map(|w| w * w).sum();
        if s2 > 0.0 {
            1.0 / s2
        } else {
            0.0
        }
    }

    /// Draws one state in proportion to the weights (`None` if empty).
    pub fn sample<R: RngCore>(&self, rng: &mut R) -> Option<S> {
        if self.len == 0 {
            return None;
        }
        if !self.weighted {
            let i = crate::rng::below(rng, self.len);
            return self.states().get(i).copied();
        }
        let u = uniform01(rng);
        let mut acc = 0.0;
        for (s, w) in self.iter() {
            acc += w;
            if u < acc {
                return Some(*s);
            }
        }
        self.states().last().copied()
    }

    /// Expected value of `f` under the belief.
    pub fn expectation<F: FnMut(&S) -> f32>(&self, mut f: F) -> f32 {
        self.iter().map(|(s, w)| w * f(s)).sum()
    }

    /// PredictBelief: moves every particle through the transition model; weights are unchanged.
    pub fn predict<P, R>(&mut self, problem: &P, a: Action, rng: &mut R)
    where
        P: Problem<State = S>,
        R: RngCore,
    {
        let len = self.len;
        for s in self.states.iter_mut().take(len) {
            *s = problem.step(s, a, rng).state;
        }
    }

    /// Reweights by the full observation likelihood P(o | s', a). The observation must have been
    /// validated. Returns [`UpdateEvent::Deprived`] (and leaves the weights as they were) when
    /// every particle finds `o` impossible.
    pub fn reweight<P>(&mut self, problem: &P, o: &P::Obs, a: Action) -> UpdateEvent
    where
        P: Problem<State = S>,
    {
        let len = self.len;
        // Log-space with the max trick: 50-dimensional likelihoods underflow f32 otherwise.
        let mut max_lw = f32::NEG_INFINITY;
        let mut log_w = [0.0f32; N];
        for ((lw, s), w) in log_w
            .iter_mut()
            .zip(self.states.iter())
            .zip(self.weights.iter())
            .take(len)
        {
            let ll = problem.observation_log_likelihood(o, s, a);
            let v = if *w > 0.0 && ll.is_finite() {
                libm::logf(*w) + ll
            } else {
                f32::NEG_INFINITY
            };
            *lw = v;
            if v > max_lw {
                max_lw = v;
            }
        }
        if !max_lw.is_finite() {
            return UpdateEvent::Deprived;
        }
        let mut total = 0.0f32;
        for (lw, w) in log_w.iter().zip(self.weights.iter_mut()).take(len) {
            *w = libm::expf(*lw - max_lw);
            total += *w;
        }
        // total ≥ 1 because the max particle contributes exp(0).
        for w in self.weights.iter_mut().take(len) {
            *w /= total;
        }
        self.weighted = true;
        UpdateEvent::Normal
    }

    /// Systematic resampling: one uniform draw, `len` evenly spaced pointers. O(N), low variance.
    pub fn resample<R: RngCore>(&mut self, rng: &mut R) {
        let n = self.len.min(N);
        if n == 0 {
            return;
        }
        let mut out = [S::INIT; N];
        let step = 1.0 / n as f32;
        let mut u = uniform01(rng) * step;
        let mut acc = self.weights[0];
        let mut j = 0usize;
        for slot in out.iter_mut().take(n) {
            while u >= acc && j + 1 < n {
                j += 1;
                acc += self.weights[j];
            }
            *slot = self.states[j];
            u += step;
        }
        self.states[..n].copy_from_slice(&out[..n]);
        for w in self.weights.iter_mut().take(n) {
            *w = step;
        }
        self.weighted = false;
    }

    /// Execute of Algorithm 1: validate `o`, predict, reweight with the full likelihood and
    /// resample. On a validation error the belief is left byte-identical.
    pub fn update<P, R>(
        &mut self,
        problem: &P,
        a: Action,
        o: &P::Obs,
        rng: &mut R,
    ) -> Result<UpdateEvent, BeliefError>
    where
        P: Problem<State = S>,
        R: RngCore,
    {
        if usize::from(a) >= problem.num_actions() {
            return Err(BeliefError::Observation(ObservationError::NoSuchAction));
        }
        problem.validate_observation(o, a)?;
        if self.len == 0 {
            return Err(BeliefError::Empty);
        }
        self.predict(problem, a, rng);
        if !problem.is_sensing(a) {
            return Ok(UpdateEvent::Normal);
        }
        let ev = self.reweight(problem, o, a);
        let len = self.len;
        for s in self.states.iter_mut().take(len) {
            problem.observe_into_state(s, a, o);
        }
        self.resample(rng);
        Ok(ev)
    }
}
