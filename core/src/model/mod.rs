//! Observation and hypothesis models of the SHM-POMDP.
//!
//! - [`gaussian`]: the low-rank-plus-diagonal Gaussian Σ = diag(d) + U Uᵀ that models a
//!   spectrum (after PCA) given its class, with O(d·r + r²) densities via Woodbury.
//! - [`pca`]: the fixed linear projection from raw spectra to the model space.
//! - [`gmm`]: weighted mixtures of low-rank Gaussians and one mixture per class, giving the
//!   per-class likelihoods P_θ(o | y) and class posteriors.
//!
//! Every model has a checked constructor that validates its inputs once (finiteness, sizes,
//! positivity, and the documented bounds [`MAX_PARAMETER_MAGNITUDE`], [`MIN_VARIANCE`],
//! [`MAX_VARIANCE`] and [`ORTHONORMALITY_TOLERANCE`]); after that, the
//! evaluation methods are total (no panics, no errors) on anything their types admit, because
//! the flight planner evaluates them in its inner loop and must not stop there. Capacities are
//! const generics with compile-time checks; the active sizes (`dim`, `rank`, counts) are runtime
//! values validated against them at construction, and array entries beyond the active sizes are
//! kept at zero and ignored.

use core::fmt;

use rand_core::RngCore;

pub mod gaussian;
pub mod gmm;
pub mod pca;

pub use gaussian::LowRankGaussian;
pub use gmm::{ClassConditional, Mixture};
pub use pca::Pca;

/// Tolerance on |Σ p − 1| accepted for probability vectors and mixture weights.
///
/// Loose enough for weights written out in decimal by the training tools, tight enough that a
/// missing or duplicated entry is caught.
pub const PROBABILITY_SUM_TOLERANCE: f32 = 1e-4;

/// Largest magnitude accepted for an entry of a Gaussian mean, of a low-rank factor U, of a PCA
/// mean or of a PCA projection W.
///
/// The class models live in a whitened space of unit variance per component (the shipped
/// Cuprite model's largest class mean is 1.7, its largest factor entry 1.5, its largest
/// projection entry 3.0 and its raw mean at most 0.56), and Cuprite refuses observations
/// beyond 10⁴; 10⁶ is two orders of magnitude above anything a sane model needs, so only
/// absurd values (a unit error, garbage, a diverged fit) are refused. It is also what keeps
/// every density finite together with [`MIN_VARIANCE`]: for an input x with every active
/// |xᵢ| ≤ 10⁶, one band contributes at most (2·10⁶)² / 10⁻¹² = 4·10²⁴ to the Mahalanobis term,
/// 14 orders of magnitude below `f32::MAX`, so an accepted model has a finite log-density at
/// every such x (the `model_blob` fuzz target asserts this).
pub const MAX_PARAMETER_MAGNITUDE: f32 = 1.0e6;

/// Smallest variance (diagonal entry dᵢ of Σ) accepted.
///
/// Twelve orders of magnitude below the unit variance of the whitened model space (the shipped
/// model's smallest is 3.6·10⁻³): a smaller variance is a degenerate fit, not a measurement.
/// The bound keeps 1/dᵢ ≤ 10¹² and, with [`MAX_PARAMETER_MAGNITUDE`], the Mahalanobis term and
/// the capacitance I + Uᵀ D⁻¹ U finite (see there). Zero, negative and subnormal variances are
/// [`ModelError::NonPositiveVariance`]; positive normal ones below this bound are
/// [`ModelError::OutOfRange`].
pub const MIN_VARIANCE: f32 = 1.0e-12;

/// Largest variance (diagonal entry dᵢ of Σ) accepted, also after a scenario adds its noise
/// (Cuprite's δ(ℓ) = η ℓ²).
///
/// [`MAX_PARAMETER_MAGNITUDE`]²: a standard deviation larger than the largest parameter the
/// model may hold says nothing about the data (the shipped model's largest is 0.11, 45 with the
/// largest distance noise). log det Σ stays within d · ln 10¹² ≈ 27.6 d.
pub const MAX_VARIANCE: f32 = 1.0e12;

/// Tolerance on |⟨uᵢ, uⱼ⟩ − δᵢⱼ| for the row directions uᵢ = wᵢ / ‖wᵢ‖ of a PCA projection W.
///
/// Only the directions are checked, not the lengths: a whitened PCA divides each principal axis
/// by the square root of its variance (the shipped rows have lengths 0.41 … 11.8), which is a
/// valid projection; so the test is |⟨wᵢ, wⱼ⟩| ≤ tol · ‖wᵢ‖ ‖wⱼ‖ for i ≠ j and ‖wᵢ‖² positive
/// and normal. Rounding unit vectors of 224 entries to `f32` leaves cosines of order
/// √224 · 2⁻²⁴ ≈ 10⁻⁶ (the shipped model's largest is 1.2·10⁻⁷ in `f32` arithmetic); 10⁻³ leaves
/// three orders of margin for a training tool that works in `f32`, and still refuses a
/// projection in which one component leaks into another by 0.1 %.
pub const ORTHONORMALITY_TOLERANCE: f32 = 1.0e-3;

/// Why a model could not be built (or why outside data was refused).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ModelError {
    /// A dimension or a count that must be at least one was zero.
    Empty,
    /// The dimension exceeds the compile-time capacity of the model type.
    DimensionTooLarge,
    /// The rank exceeds the capacity `R`, or exceeds the dimension.
    RankTooLarge,
    /// More components, classes or categories than the capacity of the model type.
    TooMany,
    /// A slice does not have the length implied by the other arguments.
    LengthMismatch,
    /// Parts that must share a dimension (mixture components, classes, PCA output) do not.
    DimensionMismatch,
    /// A NaN or infinite value in the input or in a derived quantity.
    NonFinite,
    /// A variance (diagonal entry) is zero, negative or subnormal.
    NonPositiveVariance,
    /// The capacitance I + Uᵀ D⁻¹ U could not be factored in `f32` (the factor is numerically
    /// degenerate relative to the diagonal).
    SingularFactor,
    /// Mixture weights are not all positive and finite, or do not sum to one within
    /// [`PROBABILITY_SUM_TOLERANCE`].
    BadWeights,
    /// A probability vector has a negative or non-finite entry or does not sum to one within
    /// [`PROBABILITY_SUM_TOLERANCE`].
    BadProbabilities,
    /// A class, component or category index is beyond the active count.
    IndexOutOfRange,
    /// A covariance scale factor is not positive, finite and normal.
    InvalidScale,
    /// A finite parameter is beyond its documented bound: a mean, factor or projection entry
    /// of magnitude above [`MAX_PARAMETER_MAGNITUDE`], a positive variance outside
    /// [[`MIN_VARIANCE`], [`MAX_VARIANCE`]] (also once a scenario's noise is added), or a
    /// scenario's own bound (Cuprite: a class mean beyond the observation range).
    OutOfRange,
    /// The rows of a PCA projection are not orthonormal directions: a row of zero (or
    /// subnormal) length, or two rows whose normalised inner product exceeds
    /// [`ORTHONORMALITY_TOLERANCE`] in magnitude.
    NotOrthonormal,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Self::Empty => "empty dimension or count",
            Self::DimensionTooLarge => "dimension exceeds capacity",
            Self::RankTooLarge => "rank exceeds capacity or dimension",
            Self::TooMany => "count exceeds capacity",
            Self::LengthMismatch => "slice length does not match",
            Self::DimensionMismatch => "parts have different dimensions",
            Self::NonFinite => "non-finite value",
            Self::NonPositiveVariance => "variance is not positive and normal",
            Self::SingularFactor => "low-rank capacitance is not positive definite",
            Self::BadWeights => "mixture weights are invalid",
            Self::BadProbabilities => "probability vector is invalid",
            Self::IndexOutOfRange => "index out of range",
            Self::InvalidScale => "covariance scale is not positive and finite",
            Self::OutOfRange => "parameter outside its accepted range",
            Self::NotOrthonormal => "projection rows are not orthonormal directions",
        };
        f.write_str(s)
    }
}

impl core::error::Error for ModelError {}

/// What a posterior computation did with its evidence.
///
/// The posteriors never fail: when the evidence carries no usable mass (every hypothesis has
/// likelihood zero, i.e. log-likelihood −∞ or NaN, which happens with an out-of-model
/// observation or an observation corrupted in flight) they return the prior unchanged and say
/// so, so that the caller can count or report the event instead of silently collapsing its
/// belief.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[must_use]
pub enum PosteriorStatus {
    /// The output is the normalised posterior.
    Updated,
    /// The evidence had no mass; the output is the (normalised) prior, or the uniform
    /// distribution if the prior itself had no mass.
    PriorFallback,
}

impl PosteriorStatus {
    /// True if the evidence was used.
    pub fn is_updated(self) -> bool {
        matches!(self, Self::Updated)
    }
}

/// Checks that `p` is a probability vector: every entry finite and ≥ 0, sum within
/// [`PROBABILITY_SUM_TOLERANCE`] of one.
pub fn check_probabilities(p: &[f32]) -> Result<(), ModelError> {
    let mut s = 0.0f32;
    for &x in p {
        if !x.is_finite() || x < 0.0 {
            return Err(ModelError::BadProbabilities);
        }
        s += x;
    }
    if (s - 1.0).abs() > PROBABILITY_SUM_TOLERANCE {
        return Err(ModelError::BadProbabilities);
    }
    Ok(())
}

/// True if `x` is within [`MAX_PARAMETER_MAGNITUDE`] in magnitude (false for NaN).
pub fn within_magnitude(x: f32) -> bool {
    x.abs() <= MAX_PARAMETER_MAGNITUDE
}

/// Writes the fallback of a posterior into `out`: the prior normalised, or uniform if the prior
/// has no mass.
pub(crate) fn write_prior_fallback(prior: &[f32], out: &mut [f32]) {
    for (o, &p) in out.iter_mut().zip(prior) {
        *o = p;
    }
    if crate::math::normalize_in_place(out).is_err() {
        crate::math::fill_uniform(out);
    }
}

/// One Bayes step in log space: `out[i] ∝ prior[i] · exp(log_lik[i])`, normalised.
///
/// Works on the common length n of the three slices; `out[n..]` is left untouched. Negative or
/// NaN prior entries count as zero; NaN log-likelihoods count as −∞ and +∞ as `f32::MAX` (see
/// [`crate::math::softmax_in_place`]). The computation shifts by the maximum log-weight, so
/// log-likelihoods of −10⁶ are handled as well as those near 0.
///
/// If no entry has mass, `out` receives the normalised prior (uniform if the prior has no mass
/// either) and [`PosteriorStatus::PriorFallback`] is returned.
pub fn bayes_update(prior: &[f32], log_lik: &[f32], out: &mut [f32]) -> PosteriorStatus {
    let n = out.len().min(prior.len()).min(log_lik.len());
    let out = prefix_mut(out, n);
    for ((o, &p), &ll) in out.iter_mut().zip(prior).zip(log_lik) {
        let lp = if p > 0.0 {
            libm::logf(p)
        } else {
            f32::NEG_INFINITY
        };
        *o = lp + crate::math::sanitize_log(ll);
    }
    if crate::math::softmax_in_place(out).is_ok() {
        PosteriorStatus::Updated
    } else {
        write_prior_fallback(prefix(prior, n), out);
        PosteriorStatus::PriorFallback
    }
}

/// Draws an index from the categorical distribution `probs` by inversion of one uniform.
///
/// The weights need not be normalised (negative and NaN weights count as zero). Uses exactly
/// one `next_u32`. Returns the last index with positive weight if rounding leaves the draw past
/// the total, and 0 for an empty slice or one without positive mass, so the result is always a
/// valid index when `probs` is non-empty.
pub fn sample_categorical<Rg: RngCore + ?Sized>(rng: &mut Rg, probs: &[f32]) -> usize {
    let total: f32 = probs.iter().filter(|&&p| p > 0.0).sum();
    let u = crate::rng::uniform01(rng);
    if !(total > 0.0 && total.is_finite()) {
        return 0;
    }
    let target = u * total;
    let mut acc = 0.0f32;
    let mut last_positive = 0;
    for (i, &p) in probs.iter().enumerate() {
        if p > 0.0 {
            acc += p;
            last_positive = i;
            if target < acc {
                return i;
            }
        }
    }
    last_positive
}

/// The first `n` entries of `a` (all of `a` if `n` is larger), without a panicking slice.
pub(crate) fn prefix(a: &[f32], n: usize) -> &[f32] {
    a.get(..n).unwrap_or(a)
}

/// Mutable counterpart of [`prefix`].
pub(crate) fn prefix_mut(a: &mut [f32], n: usize) -> &mut [f32] {
    let len = a.len();
    a.get_mut(..n.min(len)).unwrap_or_default()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;
    use crate::test_problems::Fixed;

    #[test]
    fn categorical_sampling_frequencies() {
        let mut rng = rng_from_seed(3);
        let p = [0.2, 0.0, 0.5, -1.0, 0.3];
        let mut counts = [0usize; 5];
        let n = 40_000;
        for _ in 0..n {
            counts[sample_categorical(&mut rng, &p)] += 1;
        }
        assert_eq!(counts[1], 0);
        assert_eq!(counts[3], 0);
        for (i, &pi) in p.iter().enumerate() {
            if pi > 0.0 {
                let f = counts[i] as f32 / n as f32;
                assert!((f - pi).abs() < 0.01, "{i}: {f}");
            }
        }
        assert_eq!(sample_categorical(&mut rng, &[]), 0);
        assert_eq!(sample_categorical(&mut rng, &[0.0, f32::NAN]), 0);
    }

    #[test]
    fn probability_checks() {
        assert!(check_probabilities(&[0.5, 0.5]).is_ok());
        assert!(check_probabilities(&[0.5, 0.50005]).is_ok());
        assert!(
            check_probabilities(&[0.0, 1.0]).is_ok(),
            "a zero entry is a probability"
        );
        assert!(check_probabilities(&[0.5, 0.6]).is_err());
        assert!(check_probabilities(&[1.5, -0.5]).is_err());
        assert!(check_probabilities(&[f32::NAN, 1.0]).is_err());
        assert!(check_probabilities(&[]).is_err());
    }

    #[test]
    fn prefixes_never_panic() {
        let a = [1.0, 2.0, 3.0];
        assert_eq!(prefix(&a, 2), &[1.0, 2.0]);
        assert_eq!(prefix(&a, 9), &a);
        let mut b = [1.0, 2.0];
        assert_eq!(prefix_mut(&mut b, 5).len(), 2);
        assert_eq!(prefix_mut(&mut b, 1).len(), 1);
    }

    #[test]
    fn categorical_weights_need_not_sum_to_one_and_a_boundary_draw_goes_up() {
        let mut rng = rng_from_seed(4);
        let n = 20_000;
        let zeros = (0..n)
            .filter(|_| sample_categorical(&mut rng, &[1.0, 3.0]) == 0)
            .count();
        let f = zeros as f32 / n as f32;
        assert!((f - 0.25).abs() < 0.015, "{f}");
        // u = ½ exactly: the draw 1.0 is the end of the first weight's share, not inside it.
        assert_eq!(sample_categorical(&mut Fixed(1 << 31), &[1.0, 1.0]), 1);
        assert_eq!(sample_categorical(&mut Fixed(0), &[1.0, 1.0]), 0);
        // An infinite total is no distribution.
        assert_eq!(sample_categorical(&mut rng, &[f32::MAX, f32::MAX]), 0);
    }
}
