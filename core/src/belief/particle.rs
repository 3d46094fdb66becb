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

mod sealed;

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::float_cmp)]
mod behaviour_tests;

use super::{Belief, BeliefError, UpdateEvent};
use crate::integrity::{Corruption, Seal};
use crate::problem::{Action, ConstInit, Problem, Validated};
use crate::rng::uniform01;
use rand_core::RngCore;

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

    /// Validates particles offered from outside: as many weights as states, at least one and at
    /// most `N`, every weight finite and non-negative, a finite positive total (returned).
    fn check_offered(states: &[S], weights: &[f32]) -> Result<f32, BeliefError> {
        if states.len() != weights.len() {
            return Err(BeliefError::LengthMismatch);
        }
        if states.is_empty() {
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
        Ok(total)
    }

    /// Replaces the belief by the given weighted particles (validated: finite, non-negative,
    /// positive total); the weights are normalised.
    pub fn set_weighted(&mut self, states: &[S], weights: &[f32]) -> Result<(), BeliefError> {
        let total = Self::check_offered(states, weights)?;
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
        Self::check_offered(states, weights)?;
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
    /// Crate-private: the public way in is [`Self::update`], which validates the observation
    /// first, or the agent's `observe`.
    pub(crate) fn predict<P, R>(&mut self, problem: &P, a: Action, rng: &mut R)
    where
        P: Problem<State = S>,
        R: RngCore,
    {
        let len = self.len.min(N);
        for s in self.states.iter_mut().take(len) {
            *s = problem.step(s, a, rng).state;
        }
    }

    /// Reweights by the full observation likelihood P(o | s', a) of a validated observation.
    /// Returns [`UpdateEvent::Deprived`] (and leaves the weights as they were) when every
    /// particle finds `o` impossible.
    ///
    /// No scratch array: the log-weights are written over the weights themselves. An equally
    /// weighted belief (the usual case: every update ends with a resampling) is restored from
    /// its one weight on a deprivation; a weighted one is first scanned for its largest
    /// log-weight without writing, so that a deprivation finds its weights untouched.
    pub(crate) fn reweight<P>(&mut self, problem: &P, o: &Validated<'_, P::Obs>) -> UpdateEvent
    where
        P: Problem<State = S>,
    {
        let len = self.len.min(N);
        if len == 0 {
            return UpdateEvent::Deprived;
        }
        let (obs, a) = (o.observation(), o.action());
        let log_weight = |s: &S, w: f32| {
            let ll = problem.observation_log_likelihood(obs, s, a);
            if w > 0.0 && ll.is_finite() {
                libm::logf(w) + ll
            } else {
                f32::NEG_INFINITY
            }
        };
        // Log-space with the max trick: 50-dimensional likelihoods underflow f32 otherwise.
        let mut max_lw = f32::NEG_INFINITY;
        if self.weighted {
            for (s, w) in self.states.iter().zip(self.weights.iter()).take(len) {
                max_lw = max_lw.max(log_weight(s, *w));
            }
            if !max_lw.is_finite() {
                return UpdateEvent::Deprived;
            }
            for (s, w) in self.states.iter().zip(self.weights.iter_mut()).take(len) {
                *w = log_weight(s, *w);
            }
        } else {
            let w0 = self.weights[0];
            for (s, w) in self.states.iter().zip(self.weights.iter_mut()).take(len) {
                *w = log_weight(s, w0);
                if *w > max_lw {
                    max_lw = *w;
                }
            }
            if !max_lw.is_finite() {
                for w in self.weights.iter_mut().take(len) {
                    *w = w0;
                }
                return UpdateEvent::Deprived;
            }
        }
        let mut total = 0.0f32;
        for w in self.weights.iter_mut().take(len) {
            *w = libm::expf(*w - max_lw);
            total += *w;
        }
        // total ≥ 1 because the max particle contributes exp(0).
        for w in self.weights.iter_mut().take(len) {
            *w /= total;
        }
        self.weighted = true;
        UpdateEvent::Normal
    }

    /// Systematic resampling: one uniform draw, `len` evenly spaced pointers. O(N), low
    /// variance, and in place: no second array of states.
    ///
    /// Slot k of the result is particle j(k), with j non-decreasing in k (particle i fills the
    /// block of slots after the copies of particles 0..i). Pass 1 counts each particle's copies
    /// cᵢ, storing them over the weights it has already summed. Then the slots whose source lies
    /// to their left (j(k) < k) are filled in descending order, and those whose source lies at
    /// or to their right (j(k) ≥ k) in ascending order: because j is non-decreasing, neither
    /// pass overwrites a source that it or the other pass still has to read. The result is the
    /// same array, bit for bit, that copying into a separate buffer gives.
    pub fn resample<R: RngCore>(&mut self, rng: &mut R) {
        let n = self.len.min(N);
        if n == 0 {
            return;
        }
        // Indexing goes through `get`/`get_mut` (every index is below n ≤ N, but the compiler
        // cannot prove it for indices read back from the counts, and a bounds check would leave
        // a panic path in the firmware).
        let step = 1.0 / n as f32;
        let mut u = uniform01(rng) * step;
        let mut acc = self.weights.first().copied().unwrap_or(0.0);
        let mut j = 0usize;
        let mut count = 0u32;
        for _ in 0..n {
            while u >= acc && j + 1 < n {
                // weights[j] has been summed: it now holds particle j's copy count.
                if let Some(w) = self.weights.get_mut(j) {
                    *w = f32::from_bits(count);
                }
                count = 0;
                j += 1;
                acc += self.weights.get(j).copied().unwrap_or(0.0);
            }
            count += 1;
            u += step;
        }
        if let Some(w) = self.weights.get_mut(j) {
            *w = f32::from_bits(count);
        }
        for w in self.weights.iter_mut().take(n).skip(j + 1) {
            *w = f32::from_bits(0);
        }
        let copies = |w: &[f32], i: usize| w.get(i).map_or(0, |c| c.to_bits() as usize);
        // Slots with their source to the left, from the right end.
        let mut hi = n;
        for i in (0..n).rev() {
            let lo = hi.saturating_sub(copies(&self.weights, i));
            if let Some(&src) = self.states.get(i) {
                for k in (lo.max(i + 1)..hi).rev() {
                    if let Some(d) = self.states.get_mut(k) {
                        *d = src;
                    }
                }
            }
            hi = lo;
        }
        // Slots with their source at or to the right, from the left end.
        let mut lo = 0usize;
        for i in 0..n {
            let end = lo.saturating_add(copies(&self.weights, i)).min(n);
            if let Some(&src) = self.states.get(i) {
                for k in lo..end.min(i) {
                    if let Some(d) = self.states.get_mut(k) {
                        *d = src;
                    }
                }
            }
            lo = end;
        }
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
        let o = Validated::check(problem, a, o)?;
        if self.len == 0 {
            return Err(BeliefError::Empty);
        }
        Ok(self.update_validated(problem, &o, rng))
    }

    /// [`Self::update`] for an observation that has been validated.
    pub(crate) fn update_validated<P, R>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        rng: &mut R,
    ) -> UpdateEvent
    where
        P: Problem<State = S>,
        R: RngCore,
    {
        let a = o.action();
        self.predict(problem, a, rng);
        if !problem.is_sensing(a) {
            return UpdateEvent::Normal;
        }
        let ev = self.reweight(problem, o);
        let (obs, len) = (o.observation(), self.len.min(N));
        for s in self.states.iter_mut().take(len) {
            problem.observe_into_state(s, a, obs);
        }
        self.resample(rng);
        ev
    }
}

impl<P: Problem, const N: usize> Belief<P> for ParticleBelief<P::State, N> {
    const EMPTY: Self = Self::new();

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn draw<R: RngCore>(&self, _problem: &P, rng: &mut R) -> Option<P::State> {
        self.sample(rng)
    }

    fn representative(&self) -> Option<&P::State> {
        self.states().first()
    }

    fn update_with<R: RngCore>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        rng: &mut R,
    ) -> UpdateEvent {
        self.update_validated(problem, o, rng)
    }

    fn update_sealed<R: RngCore>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        rng: &mut R,
        sealed: u64,
    ) -> Result<(UpdateEvent, u64), Corruption> {
        self.update_checked(problem, o, rng, sealed)
    }

    fn seal(&self, problem: &P, seal: &mut Seal) -> Result<(), Corruption> {
        seal.u32(self.len as u32);
        seal.u32(u32::from(self.weighted));
        let n = self.len.min(N);
        let mut sound = self.len == n && n > 0;
        let mut total = 0.0f32;
        for (s, &w) in self.states[..n].iter().zip(&self.weights[..n]) {
            seal.f32(w);
            sound &= w.is_finite() && w >= 0.0;
            total += w;
            problem.seal_state(s, seal);
        }
        if sound && total > 0.0 && total.is_finite() {
            Ok(())
        } else {
            Err(Corruption::NonFinite)
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::problem::ObservationError;
    use crate::rng::{rng_from_seed, uniform01};

    #[test]
    fn a_filled_belief_weighs_every_particle_one_nth() {
        for n in [1usize, 3, 7, 8] {
            let mut b = ParticleBelief::<u8, 8>::new();
            let mut next = 0u8;
            b.fill_with(n, &mut rng_from_seed(1), |_| {
                next += 1;
                next
            })
            .unwrap();
            assert_eq!(b.len(), n);
            assert!(b.is_uniform());
            let want = (1.0 / n as f32).to_bits();
            assert!(
                b.weights().iter().all(|w| w.to_bits() == want),
                "n {n}: {:?}",
                b.weights()
            );
            let total: f32 = b.weights().iter().sum();
            assert!((total - 1.0).abs() < 1e-6, "n {n}: total {total}");
        }
    }

    #[test]
    fn the_seal_refuses_a_non_finite_or_negative_weight_and_sees_every_weight_bit() {
        let mut b = ParticleBelief::<u8, 4>::new();
        b.fill_with(4, &mut rng_from_seed(1), |_| 0).unwrap();
        let seal = |b: &ParticleBelief<u8, 4>| {
            let mut s = Seal::new();
            <ParticleBelief<u8, 4> as Belief<Blind>>::seal(b, &Blind, &mut s).map(|()| s.value())
        };
        let clean = seal(&b).unwrap();
        for bit in 0..32 {
            let mut c = b.clone();
            c.weights[2] = f32::from_bits(c.weights[2].to_bits() ^ (1 << bit));
            assert_ne!(seal(&c), Ok(clean), "bit {bit}");
        }
        for bad in [f32::NAN, f32::INFINITY, -0.25] {
            let mut c = b.clone();
            c.weights[1] = bad;
            assert_eq!(seal(&c), Err(Corruption::NonFinite), "{bad}");
        }
    }

    const N: usize = 200;

    /// Systematic resampling into a separate buffer: the algorithm before it worked in place.
    fn reference_resample(states: &[u8], weights: &[f32], u0: f32) -> [u8; N] {
        let n = states.len();
        let mut out = [0u8; N];
        let step = 1.0 / n as f32;
        let mut u = u0 * step;
        let mut acc = weights[0];
        let mut j = 0usize;
        for slot in out.iter_mut().take(n) {
            while u >= acc && j + 1 < n {
                j += 1;
                acc += weights[j];
            }
            *slot = states[j];
            u += step;
        }
        out
    }

    #[test]
    fn in_place_resampling_equals_the_copying_reference() {
        let mut rng = rng_from_seed(5);
        for case in 0..2000u32 {
            let n = 1 + (case as usize * 7919) % N;
            let states: [u8; N] = core::array::from_fn(|i| i as u8);
            let mut w = [0.0f32; N];
            for (i, wi) in w.iter_mut().enumerate().take(n) {
                // A mix of shapes: near-uniform, a few heavy particles, many exact zeros.
                let u = uniform01(&mut rng);
                *wi = match case % 4 {
                    0 => u,
                    1 => u * u * u * u * u * u,
                    2 if i % 5 != 0 => 0.0,
                    _ if i == n / 2 => 1.0,
                    _ => u * 1e-3,
                };
            }
            if w.iter().take(n).all(|x| *x == 0.0) {
                w[0] = 1.0;
            }
            let mut b = ParticleBelief::<u8, N>::new();
            b.set_weighted(&states[..n], &w[..n]).unwrap();
            let normalised: [f32; N] =
                core::array::from_fn(|i| b.weights().get(i).copied().unwrap_or(0.0));
            let mut g1 = rng_from_seed(u64::from(case));
            let mut g2 = g1.clone();
            let want = reference_resample(b.states(), &normalised[..n], uniform01(&mut g2));
            b.resample(&mut g1);
            assert_eq!(b.states(), &want[..n], "case {case}, n {n}");
            assert!(b.is_uniform());
            assert!(b
                .weights()
                .iter()
                .all(|x| x.to_bits() == (1.0 / n as f32).to_bits()));
        }
    }

    /// A scenario whose one sensing action finds every observation impossible.
    struct Blind;

    impl Problem for Blind {
        type State = u8;
        type Obs = u8;
        fn num_actions(&self) -> usize {
            1
        }
        fn safe_action(&self, _s: &u8) -> Action {
            0
        }
        fn discount(&self) -> f32 {
            0.9
        }
        fn is_terminal(&self, _s: &u8) -> bool {
            false
        }
        fn step<R: RngCore>(&self, s: &u8, _a: Action, _rng: &mut R) -> crate::problem::Step<u8> {
            crate::problem::Step {
                state: *s,
                reward: 0.0,
            }
        }
        fn is_sensing(&self, _a: Action) -> bool {
            true
        }
        fn sample_observation<R: RngCore>(&self, _s: &u8, _a: Action, _rng: &mut R) -> u8 {
            0
        }
        fn observation_log_likelihood(&self, _o: &u8, _s: &u8, _a: Action) -> f32 {
            f32::NEG_INFINITY
        }
        fn validate_observation(&self, _o: &u8, _a: Action) -> Result<(), ObservationError> {
            Ok(())
        }
        fn num_inferred(&self, _a: Action) -> usize {
            1
        }
        fn expected_observation(&self, _s: &u8, _a: Action) -> u8 {
            0
        }
        fn inferred_posterior(
            &self,
            _o: &u8,
            _s: &u8,
            _a: Action,
            out: &mut [f32; crate::problem::MAX_INFERRED],
        ) {
            out[0] = 1.0;
        }
        fn inferred_prior(&self, _s: &u8, _a: Action, _y: usize) -> f32 {
            1.0
        }
    }

    #[test]
    fn a_deprived_reweighting_leaves_uniform_and_weighted_beliefs_as_they_were() {
        let o = Validated::check(&Blind, 0, &0u8).unwrap();
        let mut b = ParticleBelief::<u8, 8>::new();
        b.fill_with(7, &mut rng_from_seed(1), |_| 3).unwrap();
        let before: [f32; 7] = core::array::from_fn(|i| b.weights()[i]);
        assert_eq!(b.reweight(&Blind, &o), UpdateEvent::Deprived);
        assert_eq!(b.weights(), &before);
        assert!(b.is_uniform());
        b.set_weighted(&[1, 2, 3], &[0.5, 0.25, 0.25]).unwrap();
        assert_eq!(b.reweight(&Blind, &o), UpdateEvent::Deprived);
        assert_eq!(b.weights(), &[0.5, 0.25, 0.25]);
        assert!(!b.is_uniform());
    }

    #[test]
    fn set_weighted_says_what_is_wrong() {
        let mut b = ParticleBelief::<u8, 4>::new();
        assert_eq!(
            b.set_weighted(&[1, 2], &[1.0]),
            Err(BeliefError::LengthMismatch)
        );
        assert_eq!(b.set_weighted(&[], &[]), Err(BeliefError::Empty));
        assert_eq!(
            b.set_weighted(&[1; 5], &[1.0; 5]),
            Err(BeliefError::Capacity)
        );
    }
}
