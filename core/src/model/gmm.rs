//! Mixtures of low-rank Gaussians and class-conditional observation models.
//!
//! A [`Mixture`] is p(x) = Σₘ wₘ N(x; μₘ, Σₘ) with up to `M` low-rank components, evaluated in
//! log space by log-sum-exp so that far-away observations give a very negative log density
//! instead of an underflowed zero. A [`ClassConditional`] holds one mixture per class y and is
//! the learned observation model P_θ(o | y) of the SHM: [`ClassConditional::log_likelihoods`]
//! gives the vector the beliefs and the scenarios' posteriors consume, and
//! [`ClassConditional::posterior`] turns it into P(y | o) for a given prior.

use rand_core::RngCore;

use super::{prefix, prefix_mut, sample_categorical, LowRankGaussian, ModelError, PosteriorStatus};
use crate::math;

/// A weighted mixture of up to `M` low-rank Gaussians sharing one dimension.
///
/// Weights are validated (positive, finite, summing to one within
/// [`super::PROBABILITY_SUM_TOLERANCE`]) and then renormalised exactly, so sampling and the
/// density agree. Unused component slots hold copies of the first component and are never
/// read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixture<const M: usize, const D: usize, const R: usize> {
    /// wₘ, renormalised; zero beyond `count`.
    weights: [f32; M],
    /// ln wₘ; −∞ beyond `count`.
    log_weights: [f32; M],
    /// The components; slots beyond `count` repeat component 0.
    components: [LowRankGaussian<D, R>; M],
    /// Number of active components, 1..=M.
    count: u32,
}

impl<const M: usize, const D: usize, const R: usize> Mixture<M, D, R> {
    /// Builds a mixture from weights and components (same length, 1..=M of them, all of the
    /// same dimension).
    ///
    /// # Errors
    /// - [`ModelError::Empty`] for no components, [`ModelError::TooMany`] for more than `M`;
    /// - [`ModelError::LengthMismatch`] if `weights.len() != components.len()`;
    /// - [`ModelError::DimensionMismatch`] if the components differ in dimension;
    /// - [`ModelError::BadWeights`] if a weight is not positive and finite or the sum is off.
    pub fn new(weights: &[f32], components: &[LowRankGaussian<D, R>]) -> Result<Self, ModelError> {
        const { assert!(M > 0 && M <= u32::MAX as usize, "Mixture needs M > 0") };
        let Some(first) = components.first() else {
            return Err(ModelError::Empty);
        };
        if components.len() > M {
            return Err(ModelError::TooMany);
        }
        if weights.len() != components.len() {
            return Err(ModelError::LengthMismatch);
        }
        if components.iter().any(|c| c.dim() != first.dim()) {
            return Err(ModelError::DimensionMismatch);
        }
        let mut sum = 0.0f32;
        for &w in weights {
            if !(w > 0.0 && w.is_finite()) {
                return Err(ModelError::BadWeights);
            }
            sum += w;
        }
        if (sum - 1.0).abs() > super::PROBABILITY_SUM_TOLERANCE {
            return Err(ModelError::BadWeights);
        }
        let mut w = [0.0f32; M];
        let mut lw = [f32::NEG_INFINITY; M];
        for ((dst, ldst), &src) in w.iter_mut().zip(lw.iter_mut()).zip(weights) {
            *dst = src / sum;
            *ldst = libm::logf(*dst);
        }
        Ok(Self {
            weights: w,
            log_weights: lw,
            components: core::array::from_fn(|i| *components.get(i).unwrap_or(first)),
            count: components.len() as u32,
        })
    }

    /// The one-component mixture (weight 1); infallible because a built Gaussian is valid.
    pub fn single(component: LowRankGaussian<D, R>) -> Self {
        const { assert!(M > 0 && M <= u32::MAX as usize, "Mixture needs M > 0") };
        let mut w = [0.0f32; M];
        let mut lw = [f32::NEG_INFINITY; M];
        if let (Some(w0), Some(lw0)) = (w.first_mut(), lw.first_mut()) {
            *w0 = 1.0;
            *lw0 = 0.0;
        }
        Self {
            weights: w,
            log_weights: lw,
            components: [component; M],
            count: 1,
        }
    }

    /// Number of active components.
    pub fn num_components(&self) -> usize {
        self.count as usize
    }

    /// The shared dimension of the components.
    pub fn dim(&self) -> usize {
        self.components.first().map_or(0, LowRankGaussian::dim)
    }

    /// The (renormalised) weights of the active components.
    pub fn weights(&self) -> &[f32] {
        prefix(&self.weights, self.num_components())
    }

    /// The active components.
    pub fn components(&self) -> &[LowRankGaussian<D, R>] {
        self.components
            .get(..self.num_components())
            .unwrap_or(&self.components)
    }

    /// Component `m`, if active.
    pub fn component(&self, m: usize) -> Option<&LowRankGaussian<D, R>> {
        self.components().get(m)
    }

    /// ln Σₘ wₘ N(x; μₘ, Σₘ), by log-sum-exp over the components. Entries of `x` beyond `dim`
    /// are ignored. −∞ if every component underflows; NaN if `x` has NaN in the active range.
    pub fn log_density(&self, x: &[f32; D]) -> f32 {
        self.log_density_with(|g| g.log_density(x))
    }

    /// The mixture density with every component covariance scaled by `c` (see
    /// [`LowRankGaussian::log_density_scaled`]; −∞ for an invalid `c`).
    pub fn log_density_scaled(&self, x: &[f32; D], c: f32) -> f32 {
        self.log_density_with(|g| g.log_density_scaled(x, c))
    }

    fn log_density_with(&self, f: impl Fn(&LowRankGaussian<D, R>) -> f32) -> f32 {
        let mut terms = [f32::NEG_INFINITY; M];
        for ((t, &lw), g) in terms
            .iter_mut()
            .zip(&self.log_weights)
            .zip(self.components())
        {
            *t = lw + f(g);
        }
        math::log_sum_exp(prefix(&terms, self.num_components()))
    }

    /// The mixture with δ added to the diagonal of every component
    /// ([`LowRankGaussian::with_added_diagonal`]).
    ///
    /// # Errors
    /// The first component error.
    pub fn with_added_diagonal(&self, delta: f32) -> Result<Self, ModelError> {
        let mut out = *self;
        for (dst, src) in out.components.iter_mut().zip(&self.components) {
            *dst = src.with_added_diagonal(delta)?;
        }
        Ok(out)
    }

    /// Draws a component by weight (one `next_u32`) and then a sample from it; returns the
    /// component index.
    pub fn sample<Rg: RngCore + ?Sized>(&self, rng: &mut Rg, out: &mut [f32; D]) -> usize {
        let m = sample_categorical(rng, self.weights());
        if let Some(g) = self.component(m) {
            g.sample(rng, out);
        }
        m
    }

    /// As [`Mixture::sample`] with the covariances scaled by `c`.
    ///
    /// # Errors
    /// [`ModelError::InvalidScale`] if `c` is not positive, finite and normal (no random numbers
    /// are consumed; `out` holds the mean of component 0).
    pub fn sample_scaled<Rg: RngCore + ?Sized>(
        &self,
        rng: &mut Rg,
        c: f32,
        out: &mut [f32; D],
    ) -> Result<usize, ModelError> {
        if !super::gaussian::valid_scale(c) {
            // Component 0 writes its mean into `out` and reports the error.
            if let Some(g) = self.components.first() {
                g.sample_scaled(rng, c, out)?;
            }
            return Err(ModelError::InvalidScale);
        }
        let m = sample_categorical(rng, self.weights());
        if let Some(g) = self.component(m) {
            g.sample_scaled(rng, c, out)?;
        }
        Ok(m)
    }
}

/// One mixture per class: the observation model P_θ(o | y) for up to `K` classes, each a
/// mixture of up to `M` low-rank Gaussians of capacity `D` × `R`.
///
/// All classes share one dimension. Unused class slots hold copies of class 0 and are never
/// read; output vectors get −∞ (log-likelihoods) or 0 (probabilities) there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassConditional<const K: usize, const M: usize, const D: usize, const R: usize> {
    /// The class models; slots beyond `count` repeat class 0.
    classes: [Mixture<M, D, R>; K],
    /// Number of active classes, 1..=K.
    count: u32,
}

impl<const K: usize, const M: usize, const D: usize, const R: usize> ClassConditional<K, M, D, R> {
    /// Builds the model from 1..=K class mixtures of one dimension.
    ///
    /// # Errors
    /// [`ModelError::Empty`], [`ModelError::TooMany`] or [`ModelError::DimensionMismatch`].
    pub fn new(classes: &[Mixture<M, D, R>]) -> Result<Self, ModelError> {
        const {
            assert!(
                K > 0 && K <= u32::MAX as usize,
                "ClassConditional needs K > 0"
            )
        };
        let Some(first) = classes.first() else {
            return Err(ModelError::Empty);
        };
        if classes.len() > K {
            return Err(ModelError::TooMany);
        }
        if classes.iter().any(|c| c.dim() != first.dim()) {
            return Err(ModelError::DimensionMismatch);
        }
        Ok(Self {
            classes: core::array::from_fn(|i| *classes.get(i).unwrap_or(first)),
            count: classes.len() as u32,
        })
    }

    /// Builds a one-component-per-class model (the Cuprite form) from one Gaussian per class.
    ///
    /// # Errors
    /// As for [`ClassConditional::new`].
    pub fn from_gaussians(gaussians: &[LowRankGaussian<D, R>]) -> Result<Self, ModelError> {
        const {
            assert!(
                K > 0 && K <= u32::MAX as usize,
                "ClassConditional needs K > 0"
            )
        };
        let Some(first) = gaussians.first() else {
            return Err(ModelError::Empty);
        };
        if gaussians.len() > K {
            return Err(ModelError::TooMany);
        }
        if gaussians.iter().any(|g| g.dim() != first.dim()) {
            return Err(ModelError::DimensionMismatch);
        }
        Ok(Self {
            classes: core::array::from_fn(|i| Mixture::single(*gaussians.get(i).unwrap_or(first))),
            count: gaussians.len() as u32,
        })
    }

    /// Number of active classes.
    pub fn num_classes(&self) -> usize {
        self.count as usize
    }

    /// The shared observation dimension.
    pub fn dim(&self) -> usize {
        self.classes.first().map_or(0, Mixture::dim)
    }

    /// The active class mixtures.
    pub fn classes(&self) -> &[Mixture<M, D, R>] {
        self.classes
            .get(..self.num_classes())
            .unwrap_or(&self.classes)
    }

    /// The mixture of class `k`, if active.
    pub fn class(&self, k: usize) -> Option<&Mixture<M, D, R>> {
        self.classes().get(k)
    }

    /// ln P_θ(x | y = k) for every active class into `out[k]`; `out[count..]` is set to −∞.
    pub fn log_likelihoods(&self, x: &[f32; D], out: &mut [f32; K]) {
        *out = [f32::NEG_INFINITY; K];
        for (o, c) in out.iter_mut().zip(self.classes()) {
            *o = c.log_density(x);
        }
    }

    /// As [`ClassConditional::log_likelihoods`] with every covariance scaled by `c` (−∞ for an
    /// invalid `c`).
    pub fn log_likelihoods_scaled(&self, x: &[f32; D], c: f32, out: &mut [f32; K]) {
        *out = [f32::NEG_INFINITY; K];
        for (o, m) in out.iter_mut().zip(self.classes()) {
            *o = m.log_density_scaled(x, c);
        }
    }

    /// P(y = k | x) ∝ `prior[k]` · P_θ(x | k), normalised in log space.
    ///
    /// Never fails: if no class has mass (every log-likelihood −∞/NaN, or the prior is zero
    /// wherever the likelihood is not) `out` receives the prior (normalised; uniform if the
    /// prior has no mass) and [`PosteriorStatus::PriorFallback`] is returned. Negative or NaN
    /// prior entries count as zero. `out[count..]` is set to zero.
    pub fn posterior(&self, x: &[f32; D], prior: &[f32; K], out: &mut [f32; K]) -> PosteriorStatus {
        let mut ll = [f32::NEG_INFINITY; K];
        self.log_likelihoods(x, &mut ll);
        self.posterior_from_log_likelihoods(&ll, prior, out)
    }

    /// The Bayes step of [`ClassConditional::posterior`] for precomputed log-likelihoods (e.g.
    /// from [`ClassConditional::log_likelihoods_scaled`]).
    pub fn posterior_from_log_likelihoods(
        &self,
        log_lik: &[f32; K],
        prior: &[f32; K],
        out: &mut [f32; K],
    ) -> PosteriorStatus {
        *out = [0.0; K];
        let n = self.num_classes();
        super::bayes_update(prefix(prior, n), prefix(log_lik, n), prefix_mut(out, n))
    }

    /// Draws an observation from class `k`; returns the mixture component used.
    ///
    /// # Errors
    /// [`ModelError::IndexOutOfRange`] if `k` is not an active class (no random numbers are
    /// consumed and `out` is untouched).
    pub fn sample<Rg: RngCore + ?Sized>(
        &self,
        rng: &mut Rg,
        k: usize,
        out: &mut [f32; D],
    ) -> Result<usize, ModelError> {
        let c = self.class(k).ok_or(ModelError::IndexOutOfRange)?;
        Ok(c.sample(rng, out))
    }

    /// The model with δ added to every component diagonal (see
    /// [`LowRankGaussian::with_added_diagonal`]).
    ///
    /// # Errors
    /// The first component error.
    pub fn with_added_diagonal(&self, delta: f32) -> Result<Self, ModelError> {
        let mut out = *self;
        for (dst, src) in out.classes.iter_mut().zip(&self.classes) {
            *dst = src.with_added_diagonal(delta)?;
        }
        Ok(out)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::math::LN_2PI;
    use crate::rng::rng_from_seed;

    type G = LowRankGaussian<2, 1>;

    fn g(mean: [f32; 2], var: f32) -> G {
        G::diagonal(&mean, &[var, var]).unwrap()
    }

    #[test]
    fn mixture_density_is_weighted_sum() {
        let a = g([0.0, 0.0], 1.0);
        let b = g([3.0, 0.0], 2.0);
        let m: Mixture<3, 2, 1> = Mixture::new(&[0.25, 0.75], &[a, b]).unwrap();
        let x = [1.0, 0.5];
        let expect = (0.25 * a.log_density(&x).exp() + 0.75 * b.log_density(&x).exp()).ln();
        assert!((m.log_density(&x) - expect).abs() < 1e-5);
        assert_eq!(m.num_components(), 2);
        assert_eq!(m.weights(), &[0.25, 0.75]);
        assert_eq!(m.dim(), 2);
        // Far away: log space keeps a finite, very negative value.
        let far = m.log_density(&[1e4, 0.0]);
        assert!(far.is_finite() && far < -1e6);
        let single: Mixture<3, 2, 1> = Mixture::single(a);
        assert_eq!(single.log_density(&x), a.log_density(&x));
        assert_eq!(
            single.log_density_scaled(&x, 2.0),
            a.log_density_scaled(&x, 2.0)
        );
    }

    #[test]
    fn mixture_rejects_bad_weights() {
        let a = g([0.0, 0.0], 1.0);
        let c = G::diagonal(&[0.0], &[1.0]).unwrap();
        type Mx = Mixture<2, 2, 1>;
        assert_eq!(Mx::new(&[], &[]), Err(ModelError::Empty));
        assert_eq!(Mx::new(&[0.3; 3], &[a; 3]), Err(ModelError::TooMany));
        assert_eq!(Mx::new(&[1.0], &[a, a]), Err(ModelError::LengthMismatch));
        assert_eq!(
            Mx::new(&[0.5, 0.5], &[a, c]),
            Err(ModelError::DimensionMismatch)
        );
        assert_eq!(Mx::new(&[0.5, 0.6], &[a, a]), Err(ModelError::BadWeights));
        assert_eq!(Mx::new(&[1.0, 0.0], &[a, a]), Err(ModelError::BadWeights));
        assert_eq!(
            Mx::new(&[f32::NAN, 1.0], &[a, a]),
            Err(ModelError::BadWeights)
        );
        assert_eq!(Mx::new(&[1.5, -0.5], &[a, a]), Err(ModelError::BadWeights));
        assert!(Mx::new(&[0.50004, 0.5], &[a, a]).is_ok());
    }

    #[test]
    fn mixture_sampling_follows_weights() {
        let m: Mixture<2, 2, 1> =
            Mixture::new(&[0.2, 0.8], &[g([-5.0, 0.0], 0.1), g([5.0, 0.0], 0.1)]).unwrap();
        let mut rng = rng_from_seed(9);
        let mut out = [0.0; 2];
        let mut right = 0;
        let n = 10_000;
        for _ in 0..n {
            let k = m.sample(&mut rng, &mut out);
            assert_eq!(k == 1, out[0] > 0.0);
            right += k;
        }
        assert!((right as f32 / n as f32 - 0.8).abs() < 0.02);
        assert_eq!(
            m.sample_scaled(&mut rng, 0.0, &mut out),
            Err(ModelError::InvalidScale)
        );
        assert!(m.sample_scaled(&mut rng, 2.0, &mut out).is_ok());
    }

    #[test]
    fn class_posterior_and_fallback() {
        let cc: ClassConditional<4, 1, 2, 1> =
            ClassConditional::from_gaussians(&[g([0.0, 0.0], 1.0), g([2.0, 0.0], 1.0)]).unwrap();
        assert_eq!(cc.num_classes(), 2);
        let x = [1.5, 0.0];
        let mut ll = [0.0; 4];
        cc.log_likelihoods(&x, &mut ll);
        assert_eq!(ll[2], f32::NEG_INFINITY);
        let expect0 = -(LN_2PI) - 0.5 * 1.5 * 1.5;
        assert!((ll[0] - expect0).abs() < 1e-5);
        let prior = [0.5, 0.5, 0.0, 0.0];
        let mut post = [0.0; 4];
        assert_eq!(
            cc.posterior(&x, &prior, &mut post),
            PosteriorStatus::Updated
        );
        // Ratio of likelihoods: exp(−½ (1.5² − 0.5²)) = e⁻¹.
        let r = (-1.0f32).exp();
        assert!((post[0] - r / (1.0 + r)).abs() < 1e-5);
        assert!((post[0] + post[1] - 1.0).abs() < 1e-6);
        assert_eq!(&post[2..], &[0.0, 0.0]);

        // No evidence: prior comes back, normalised.
        let none = [f32::NEG_INFINITY, f32::NAN, 0.0, 0.0];
        let p2 = [2.0, 6.0, 0.0, 0.0];
        let st = cc.posterior_from_log_likelihoods(&none, &p2, &mut post);
        assert_eq!(st, PosteriorStatus::PriorFallback);
        assert!(!st.is_updated());
        assert_eq!(post, [0.25, 0.75, 0.0, 0.0]);
        // Prior with no mass where the likelihood is: still a fallback; prior zero → uniform.
        let st = cc.posterior_from_log_likelihoods(&ll, &[0.0; 4], &mut post);
        assert_eq!(st, PosteriorStatus::PriorFallback);
        assert_eq!(post, [0.5, 0.5, 0.0, 0.0]);
        // A NaN observation falls back as well.
        let st = cc.posterior(&[f32::NAN, 0.0], &prior, &mut post);
        assert_eq!(st, PosteriorStatus::PriorFallback);
        assert_eq!(post, prior);
    }

    #[test]
    fn class_model_validation_and_sampling() {
        type C = ClassConditional<2, 1, 2, 1>;
        let a = g([0.0, 0.0], 1.0);
        let b = G::diagonal(&[0.0], &[1.0]).unwrap();
        assert_eq!(C::from_gaussians(&[]), Err(ModelError::Empty));
        assert_eq!(C::from_gaussians(&[a; 3]), Err(ModelError::TooMany));
        assert_eq!(
            C::from_gaussians(&[a, b]),
            Err(ModelError::DimensionMismatch)
        );
        assert_eq!(C::new(&[]), Err(ModelError::Empty));
        let c = C::new(&[Mixture::single(a), Mixture::single(g([4.0, 4.0], 0.01))]).unwrap();
        let mut out = [0.0; 2];
        let mut rng = rng_from_seed(5);
        assert_eq!(c.sample(&mut rng, 1, &mut out), Ok(0));
        assert!((out[0] - 4.0).abs() < 0.5);
        assert_eq!(
            c.sample(&mut rng, 2, &mut out),
            Err(ModelError::IndexOutOfRange)
        );
        let wide = c.with_added_diagonal(1.0).unwrap();
        assert_eq!(
            wide.class(0).unwrap().component(0).unwrap().diag(),
            &[2.0, 2.0]
        );
        assert!(c.class(2).is_none());
        let mut s1 = [0.0; 2];
        let mut s2 = [0.0; 2];
        c.log_likelihoods_scaled(&[0.5, 0.5], 1.0, &mut s1);
        c.log_likelihoods(&[0.5, 0.5], &mut s2);
        assert_eq!(s1, s2);
    }

    #[test]
    fn a_class_model_reports_its_classes_dimension() {
        type C = ClassConditional<2, 1, 2, 1>;
        let c = C::new(&[
            Mixture::single(g([0.0, 0.0], 1.0)),
            Mixture::single(g([4.0, 4.0], 1.0)),
        ])
        .unwrap();
        assert_eq!(c.dim(), 2);
        assert_eq!(c.num_classes(), 2);
    }
}
