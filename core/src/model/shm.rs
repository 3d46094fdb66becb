//! The Science Hypothesis Map: the hierarchy H → Y → O of the paper.
//!
//! A scientific hypothesis h (e.g. "this region is hydrothermally altered") induces a
//! distribution over the surface class y at a sampled location (e.g. "alunite"), which in turn
//! generates the observation o (a spectrum) through the learned class model P_θ(o | y)
//! ([`super::ClassConditional`]):
//!
//! P(h, y, o) = P(h) · P(y | h) · P_θ(o | y).
//!
//! [`Hierarchy`] holds the two discrete layers P(h) and P(y | h) and performs the inference the
//! planner needs once the per-class likelihoods P_θ(o | y) of an observation are known:
//!
//! - P(h | o) ∝ P(h) Σ_y P(y | h) P_θ(o | y)  ([`Hierarchy::posterior_h`],
//!   [`Hierarchy::posterior_h_log`], and [`Hierarchy::update_h_log`] for a current belief in
//!   place of P(h));
//! - P(y | o) ∝ P(y) P_θ(o | y) with P(y) = Σ_h P(h) P(y | h)  ([`Hierarchy::posterior_y`]).
//!
//! All inference is done in log space with a max shift, so likelihoods of e⁻¹⁰⁰⁰ (common for a
//! 50-dimensional spectrum far from a class) neither underflow nor overflow.

use rand_core::RngCore;

use super::{
    bayes_update, check_probabilities, prefix, sample_categorical, ModelError, PosteriorStatus,
};
use crate::math;

/// P(h) and P(y | h) for up to `H` hypotheses and `Y` classes.
///
/// Built through checked constructors that validate every probability vector (finite, ≥ 0,
/// summing to one within [`super::PROBABILITY_SUM_TOLERANCE`]); log tables and the class
/// marginal are precomputed. Vectors passed in are read over the active counts only, and the
/// entries of outputs beyond them are written as zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hierarchy<const H: usize, const Y: usize> {
    /// P(h); zero beyond `n_h`.
    prior_h: [f32; H],
    /// ln P(h); −∞ beyond `n_h` and where P(h) = 0.
    log_prior_h: [f32; H],
    /// Row h = P(y | h); zero outside `n_h × n_y`.
    cond: [[f32; Y]; H],
    /// ln P(y | h).
    log_cond: [[f32; Y]; H],
    /// P(y) = Σ_h P(h) P(y | h); zero beyond `n_y`.
    marginal_y: [f32; Y],
    /// Number of active hypotheses.
    n_h: u32,
    /// Number of active classes.
    n_y: u32,
}

impl<const H: usize, const Y: usize> Hierarchy<H, Y> {
    /// Builds the hierarchy: `n_h = prior_h.len()`, `cond_row_major` holds the rows P(· | h)
    /// one after the other (length `n_h * n_y`).
    ///
    /// # Errors
    /// - [`ModelError::Empty`] if `n_h` or `n_y` is zero, [`ModelError::TooMany`] if above
    ///   capacity;
    /// - [`ModelError::LengthMismatch`] for a `cond_row_major` of the wrong length;
    /// - [`ModelError::BadProbabilities`] if P(h) or a row P(· | h) is not a distribution.
    pub fn new(prior_h: &[f32], cond_row_major: &[f32], n_y: usize) -> Result<Self, ModelError> {
        const {
            assert!(
                H > 0 && Y > 0 && H <= u32::MAX as usize && Y <= u32::MAX as usize,
                "Hierarchy needs H > 0 and Y > 0"
            )
        };
        let n_h = prior_h.len();
        Self::check_sizes(n_h, n_y)?;
        if n_h.checked_mul(n_y) != Some(cond_row_major.len()) {
            return Err(ModelError::LengthMismatch);
        }
        let mut p = [0.0f32; H];
        for (dst, &src) in p.iter_mut().zip(prior_h) {
            *dst = src;
        }
        let mut c = [[0.0f32; Y]; H];
        for (row, chunk) in c.iter_mut().zip(cond_row_major.chunks_exact(n_y)) {
            for (dst, &src) in row.iter_mut().zip(chunk) {
                *dst = src;
            }
        }
        Self::build(p, c, n_h, n_y)
    }

    /// Builds the hierarchy from fixed-size arrays with explicit active counts; entries beyond
    /// them are ignored (stored as zero).
    ///
    /// # Errors
    /// As for [`Hierarchy::new`], except that there are no lengths to mismatch.
    pub fn from_arrays(
        prior_h: &[f32; H],
        cond: &[[f32; Y]; H],
        n_h: usize,
        n_y: usize,
    ) -> Result<Self, ModelError> {
        const {
            assert!(
                H > 0 && Y > 0 && H <= u32::MAX as usize && Y <= u32::MAX as usize,
                "Hierarchy needs H > 0 and Y > 0"
            )
        };
        Self::check_sizes(n_h, n_y)?;
        let mut p = [0.0f32; H];
        for (dst, &src) in p.iter_mut().zip(prior_h).take(n_h) {
            *dst = src;
        }
        let mut c = [[0.0f32; Y]; H];
        for (dst_row, src_row) in c.iter_mut().zip(cond).take(n_h) {
            for (dst, &src) in dst_row.iter_mut().zip(src_row).take(n_y) {
                *dst = src;
            }
        }
        Self::build(p, c, n_h, n_y)
    }

    fn check_sizes(n_h: usize, n_y: usize) -> Result<(), ModelError> {
        if n_h == 0 || n_y == 0 {
            return Err(ModelError::Empty);
        }
        if n_h > H || n_y > Y {
            return Err(ModelError::TooMany);
        }
        Ok(())
    }

    fn build(
        prior_h: [f32; H],
        cond: [[f32; Y]; H],
        n_h: usize,
        n_y: usize,
    ) -> Result<Self, ModelError> {
        check_probabilities(prefix(&prior_h, n_h))?;
        for row in cond.iter().take(n_h) {
            check_probabilities(prefix(row, n_y))?;
        }
        let log_prior_h = prior_h.map(ln_or_neg_inf);
        let log_cond = cond.map(|row| row.map(ln_or_neg_inf));
        let mut marginal_y = [0.0f32; Y];
        for (&ph, row) in prior_h.iter().zip(&cond).take(n_h) {
            for (m, &pyh) in marginal_y.iter_mut().zip(row).take(n_y) {
                *m += ph * pyh;
            }
        }
        // The sum is within the tolerance of one; make it exact. It is ≥ ~1 − 2e-4 > 0.
        math::normalize_in_place(&mut marginal_y).map_err(|_| ModelError::BadProbabilities)?;
        Ok(Self {
            prior_h,
            log_prior_h,
            cond,
            log_cond,
            marginal_y,
            n_h: n_h as u32,
            n_y: n_y as u32,
        })
    }

    /// Number of active hypotheses.
    pub fn n_h(&self) -> usize {
        self.n_h as usize
    }

    /// Number of active classes.
    pub fn n_y(&self) -> usize {
        self.n_y as usize
    }

    /// P(h) over the active hypotheses.
    pub fn prior_h(&self) -> &[f32] {
        prefix(&self.prior_h, self.n_h())
    }

    /// P(· | h) over the active classes, if `h` is active.
    pub fn cond(&self, h: usize) -> Option<&[f32]> {
        self.cond
            .get(..self.n_h())
            .and_then(|rows| rows.get(h))
            .map(|row| prefix(row, self.n_y()))
    }

    /// The class marginal P(y) = Σ_h P(h) P(y | h) into `out` (zero beyond `n_y`).
    pub fn marginal_y(&self, out: &mut [f32; Y]) {
        *out = self.marginal_y;
    }

    /// The class distribution predicted by a belief over hypotheses:
    /// `out[y] = Σ_h belief[h] P(y | h)`. The belief is used as given over the active
    /// hypotheses (negative/NaN entries count as zero) and the result is normalised; if the
    /// belief has no mass the marginal P(y) is returned instead.
    pub fn predict_y(&self, belief_h: &[f32; H], out: &mut [f32; Y]) {
        *out = [0.0; Y];
        for (&b, row) in belief_h.iter().zip(&self.cond).take(self.n_h()) {
            if b > 0.0 {
                for (o, &p) in out.iter_mut().zip(row).take(self.n_y()) {
                    *o += b * p;
                }
            }
        }
        if math::normalize_in_place(out).is_err() {
            *out = self.marginal_y;
        }
    }

    /// P(h | o) from per-class likelihoods `lik_y[y] = P_θ(o | y)` (linear scale).
    ///
    /// Converted to logs and handed to [`Hierarchy::posterior_h_log`], so huge or tiny
    /// likelihoods are safe; negative and NaN likelihoods count as zero.
    pub fn posterior_h(&self, lik_y: &[f32; Y], out: &mut [f32; H]) -> PosteriorStatus {
        let log_lik = lik_y.map(ln_or_neg_inf);
        self.posterior_h_log(&log_lik, out)
    }

    /// P(h | o) ∝ P(h) Σ_y P(y | h) P_θ(o | y) from log-likelihoods `loglik_y[y]`.
    ///
    /// Returns [`PosteriorStatus::PriorFallback`] with `out` = P(h) when the observation has no
    /// mass under any hypothesis (see [`super::bayes_update`] for the handling of NaN/∞).
    pub fn posterior_h_log(&self, loglik_y: &[f32; Y], out: &mut [f32; H]) -> PosteriorStatus {
        self.update_h_log(&self.prior_h, loglik_y, out)
    }

    /// The same Bayes step from a current belief over hypotheses instead of P(h), for
    /// sequential updates over several observations: `out[h] ∝ belief_h[h] Σ_y P(y | h)
    /// P_θ(o | y)`. `out` may not alias `belief_h` (Rust forbids it anyway); copy first to
    /// update in place.
    pub fn update_h_log(
        &self,
        belief_h: &[f32; H],
        loglik_y: &[f32; Y],
        out: &mut [f32; H],
    ) -> PosteriorStatus {
        let n_y = self.n_y();
        // ln Σ_y P(y | h) P_θ(o | y), per hypothesis.
        let mut evidence = [f32::NEG_INFINITY; H];
        for (e, log_row) in evidence.iter_mut().zip(&self.log_cond).take(self.n_h()) {
            let mut terms = [f32::NEG_INFINITY; Y];
            for ((t, &lc), &ll) in terms.iter_mut().zip(log_row).zip(loglik_y).take(n_y) {
                *t = lc + math::sanitize_log(ll);
            }
            *e = math::log_sum_exp(prefix(&terms, n_y));
        }
        *out = [0.0; H];
        let n_h = self.n_h();
        bayes_update(
            prefix(belief_h, n_h),
            prefix(&evidence, n_h),
            super::prefix_mut(out, n_h),
        )
    }

    /// P(y | o) ∝ P(y) P_θ(o | y), with the marginal P(y) as the prior.
    pub fn posterior_y(&self, loglik_y: &[f32; Y], out: &mut [f32; Y]) -> PosteriorStatus {
        *out = [0.0; Y];
        let n_y = self.n_y();
        bayes_update(
            prefix(&self.marginal_y, n_y),
            prefix(loglik_y, n_y),
            super::prefix_mut(out, n_y),
        )
    }

    /// Entropy (nats) of a distribution over the active hypotheses.
    pub fn entropy_h(&self, p_h: &[f32; H]) -> f32 {
        math::categorical_entropy(prefix(p_h, self.n_h()))
    }

    /// Entropy (nats) of a distribution over the active classes.
    pub fn entropy_y(&self, p_y: &[f32; Y]) -> f32 {
        math::categorical_entropy(prefix(p_y, self.n_y()))
    }

    /// Entropy (nats) of the prior P(h): the information the mission starts without.
    pub fn prior_entropy_h(&self) -> f32 {
        math::categorical_entropy(self.prior_h())
    }

    /// Draws (h, y) from P(h) P(y | h); two `next_u32` calls.
    pub fn sample<Rg: RngCore + ?Sized>(&self, rng: &mut Rg) -> (usize, usize) {
        let h = sample_categorical(rng, self.prior_h());
        let y = sample_categorical(rng, self.cond(h).unwrap_or(&[]));
        (h, y)
    }

    /// Draws y from P(y | h); one `next_u32`.
    ///
    /// # Errors
    /// [`ModelError::IndexOutOfRange`] if `h` is not active (no random numbers consumed).
    pub fn sample_y<Rg: RngCore + ?Sized>(
        &self,
        rng: &mut Rg,
        h: usize,
    ) -> Result<usize, ModelError> {
        let row = self.cond(h).ok_or(ModelError::IndexOutOfRange)?;
        Ok(sample_categorical(rng, row))
    }
}

/// ln p for p > 0, −∞ otherwise (including NaN and negative p).
fn ln_or_neg_inf(p: f32) -> f32 {
    if p > 0.0 {
        libm::logf(p)
    } else {
        f32::NEG_INFINITY
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;

    // Two hypotheses, three classes.
    fn hier() -> Hierarchy<3, 4> {
        Hierarchy::new(&[0.6, 0.4], &[0.7, 0.2, 0.1, 0.1, 0.3, 0.6], 3).unwrap()
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-5
    }

    #[test]
    fn marginal_and_posteriors_match_hand_computation() {
        let h = hier();
        let mut m = [9.0; 4];
        h.marginal_y(&mut m);
        assert!(close(m[0], 0.46) && close(m[1], 0.24) && close(m[2], 0.30));
        assert_eq!(m[3], 0.0);

        let lik = [0.5, 1.0, 2.0, 123.0];
        let mut post = [0.0; 3];
        assert_eq!(h.posterior_h(&lik, &mut post), PosteriorStatus::Updated);
        let a = 0.6 * (0.7 * 0.5 + 0.2 * 1.0 + 0.1 * 2.0);
        let b = 0.4 * (0.1 * 0.5 + 0.3 * 1.0 + 0.6 * 2.0);
        assert!(close(post[0], a / (a + b)) && close(post[1], b / (a + b)));
        assert_eq!(post[2], 0.0);

        // Same in log space, shifted by −1000: identical posterior, no underflow.
        let ll = lik.map(|l: f32| l.ln() - 1000.0);
        let mut post2 = [0.0; 3];
        assert!(h.posterior_h_log(&ll, &mut post2).is_updated());
        // ln(l) − 1000 carries only ~6e-5 absolute precision in f32, hence the looser check.
        let near = |a: f32, b: f32| (a - b).abs() < 2e-4;
        assert!(near(post2[0], post[0]) && near(post2[1], post[1]));

        let mut py = [0.0; 4];
        assert!(h.posterior_y(&ll, &mut py).is_updated());
        let z = 0.46 * 0.5 + 0.24 + 0.3 * 2.0;
        assert!(near(py[0], 0.23 / z) && near(py[2], 0.6 / z));
        assert_eq!(py[3], 0.0);
    }

    #[test]
    fn no_evidence_returns_prior() {
        let h = hier();
        let mut post = [0.0; 3];
        let st = h.posterior_h_log(
            &[f32::NEG_INFINITY, f32::NAN, f32::NEG_INFINITY, 0.0],
            &mut post,
        );
        assert_eq!(st, PosteriorStatus::PriorFallback);
        assert_eq!(post, [0.6, 0.4, 0.0]);
        let st = h.posterior_h(&[0.0; 4], &mut post);
        assert_eq!(st, PosteriorStatus::PriorFallback);
        let mut py = [0.0; 4];
        let st = h.posterior_y(&[f32::NEG_INFINITY; 4], &mut py);
        assert_eq!(st, PosteriorStatus::PriorFallback);
        assert!(close(py[0], 0.46));
    }

    #[test]
    fn sequential_update_and_prediction() {
        let h = hier();
        let ll = [0.0, 0.0, 5.0, 0.0];
        let mut b1 = [0.0; 3];
        let _ = h.posterior_h_log(&ll, &mut b1);
        let mut b2 = [0.0; 3];
        let _ = h.update_h_log(&b1, &ll, &mut b2);
        assert!(b2[1] > b1[1] && b1[1] > 0.4);
        let mut py = [0.0; 4];
        h.predict_y(&[0.0, 1.0, 0.0], &mut py);
        assert_eq!(py, [0.1, 0.3, 0.6, 0.0]);
        h.predict_y(&[0.0; 3], &mut py);
        assert!(close(py[0], 0.46));
    }

    #[test]
    fn entropies_and_sampling() {
        let h = hier();
        assert!(close(h.prior_entropy_h(), crate::math::binary_entropy(0.6)));
        assert!(close(
            h.entropy_y(&[0.5, 0.5, 0.0, 7.0]),
            core::f32::consts::LN_2
        ));
        assert!(close(h.entropy_h(&[1.0, 0.0, 0.5]), 0.0));
        let mut rng = rng_from_seed(2);
        let mut counts = [[0u32; 3]; 2];
        for _ in 0..20_000 {
            let (a, b) = h.sample(&mut rng);
            counts[a][b] += 1;
        }
        assert!((counts[0][0] as f32 / 20_000.0 - 0.42).abs() < 0.015);
        assert!((counts[1][2] as f32 / 20_000.0 - 0.24).abs() < 0.015);
        assert!(h.sample_y(&mut rng, 1).unwrap() < 3);
        assert_eq!(h.sample_y(&mut rng, 2), Err(ModelError::IndexOutOfRange));
        assert_eq!(h.cond(1), Some(&[0.1, 0.3, 0.6][..]));
        assert_eq!(h.cond(2), None);
    }

    #[test]
    fn validation() {
        type Hh = Hierarchy<2, 2>;
        assert_eq!(Hh::new(&[], &[], 1), Err(ModelError::Empty));
        assert_eq!(Hh::new(&[1.0], &[], 0), Err(ModelError::Empty));
        assert_eq!(Hh::new(&[0.3; 3], &[1.0; 3], 1), Err(ModelError::TooMany));
        assert_eq!(Hh::new(&[1.0], &[1.0; 3], 3), Err(ModelError::TooMany));
        assert_eq!(Hh::new(&[1.0], &[1.0], 2), Err(ModelError::LengthMismatch));
        assert_eq!(
            Hh::new(&[0.5, 0.6], &[1.0, 1.0], 1),
            Err(ModelError::BadProbabilities)
        );
        assert_eq!(
            Hh::new(&[0.5, 0.5], &[1.0, 0.9], 1),
            Err(ModelError::BadProbabilities)
        );
        assert_eq!(
            Hh::new(&[0.5, 0.5], &[1.5, -0.5, 0.5, 0.5], 2),
            Err(ModelError::BadProbabilities)
        );
        assert_eq!(
            Hh::new(&[0.5, 0.5], &[f32::NAN, 1.0, 0.5, 0.5], 2),
            Err(ModelError::BadProbabilities)
        );
        let a = Hh::from_arrays(&[1.0, 7.0], &[[0.25, 0.75], [7.0, 7.0]], 1, 2).unwrap();
        let b = Hh::new(&[1.0], &[0.25, 0.75], 2).unwrap();
        assert_eq!(a, b);
    }
}
