//! Small numerical kernels shared by the models and the planners, in `f32` with `libm`.
//!
//! Everything here is total: no function panics, indexes out of bounds or allocates, whatever
//! it is given. The planners run these kernels millions of times per decision on an FPU that is
//! single precision only (Cortex-M4F), so the arithmetic is `f32` throughout and every
//! transcendental goes through `libm`, which gives bit-identical results on every target; the
//! same seed therefore gives the same decisions on the host and on the flight computer.
//!
//! Conventions:
//! - log-probabilities use `f32::NEG_INFINITY` for "impossible" and the helpers that combine
//!   them ([`log_sum_exp`], [`softmax_in_place`]) never turn a set of impossible terms into NaN;
//! - entropies are in nats;
//! - NaN given to a scalar function comes back as NaN (it is never silently turned into a
//!   plausible number), except where a function documents otherwise.

use core::fmt;

/// Why a numerical kernel refused its input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MathError {
    /// The working size `n` exceeds the capacity `R` of the matrix or vector.
    DimensionTooLarge,
    /// A pivot (Cholesky) or diagonal entry (substitution) was zero, negative or too small to
    /// divide by: the matrix is not (numerically) positive definite.
    NotPositiveDefinite,
    /// An input or intermediate value was NaN or infinite.
    NonFinite,
    /// A set of weights had no usable mass (empty, all zero or all −∞ in log space).
    NoMass,
}

impl fmt::Display for MathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Self::DimensionTooLarge => "working size exceeds the matrix capacity",
            Self::NotPositiveDefinite => "matrix is not numerically positive definite",
            Self::NonFinite => "non-finite value",
            Self::NoMass => "weights have no usable mass",
        };
        f.write_str(s)
    }
}

impl core::error::Error for MathError {}

/// ln(2π), used by every Gaussian normalising constant.
pub const LN_2PI: f32 = 1.837_877_1;

/// Dot product of the common prefix of `a` and `b` (the shorter length wins).
///
/// Written as a zip so that there is no index and no bounds check to fail; callers that need
/// equal lengths must check them first.
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// ln Σ exp(vᵢ), computed stably by shifting by the maximum.
///
/// Returns `f32::NEG_INFINITY` for an empty slice or when every term is −∞ (the "no mass"
/// case never produces NaN). NaN terms are ignored when choosing the shift but still propagate
/// into the sum, so a NaN input gives a NaN result: corrupted inputs are not hidden. A +∞ term
/// gives +∞.
pub fn log_sum_exp(v: &[f32]) -> f32 {
    let m = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    if m.is_infinite() {
        // Either nothing has mass, or something has infinite mass: the shift-and-sum below
        // would compute −∞ − (−∞) or ∞ − ∞ = NaN.
        if v.iter().any(|x| x.is_nan()) {
            return f32::NAN;
        }
        return m;
    }
    let s: f32 = v.iter().map(|&x| libm::expf(x - m)).sum();
    m + libm::logf(s)
}

/// Turns log-weights into probabilities in place: vᵢ ← exp(vᵢ − max) / Σ exp(vⱼ − max).
///
/// NaN entries are treated as −∞ (no mass) and +∞ entries as `f32::MAX` (so several +∞ share
/// the mass equally), because in the planners a NaN log-likelihood means "this hypothesis
/// produced garbage" and must not poison the others. Returns the log normaliser (the
/// log-sum-exp of the sanitised inputs).
///
/// # Errors
/// [`MathError::NoMass`] if the slice is empty or every entry is −∞ or NaN; the slice is then
/// left unchanged so that the caller can substitute a fallback (typically the prior).
pub fn softmax_in_place(v: &mut [f32]) -> Result<f32, MathError> {
    let m = v
        .iter()
        .copied()
        .map(sanitize_log)
        .fold(f32::NEG_INFINITY, f32::max);
    if m == f32::NEG_INFINITY {
        return Err(MathError::NoMass);
    }
    let mut s = 0.0f32;
    for x in v.iter_mut() {
        let e = libm::expf(sanitize_log(*x) - m);
        *x = e;
        s += e;
    }
    // s ≥ 1 because the maximal term contributes exp(0) = 1, so this never divides by zero.
    let inv = 1.0 / s;
    for x in v.iter_mut() {
        *x *= inv;
    }
    Ok(m + libm::logf(s))
}

/// Maps a log-weight into the range [`softmax_in_place`] can combine safely: NaN → −∞,
/// +∞ → `f32::MAX`, everything else unchanged.
pub fn sanitize_log(x: f32) -> f32 {
    if x.is_nan() {
        f32::NEG_INFINITY
    } else if x == f32::INFINITY {
        f32::MAX
    } else {
        x
    }
}

/// Normalises non-negative weights in place so they sum to one.
///
/// Negative and NaN weights count as zero (and are written back as zero).
///
/// # Errors
/// [`MathError::NoMass`] if the slice is empty or the clamped weights do not have a positive,
/// finite sum; the slice is then left with its negative/NaN entries zeroed but not rescaled.
pub fn normalize_in_place(p: &mut [f32]) -> Result<(), MathError> {
    let mut s = 0.0f32;
    for x in p.iter_mut() {
        // Also catches NaN.
        if !is_positive(*x) {
            *x = 0.0;
        }
        s += *x;
    }
    if !(s > 0.0 && s.is_finite()) {
        return Err(MathError::NoMass);
    }
    let inv = 1.0 / s;
    for x in p.iter_mut() {
        *x *= inv;
    }
    Ok(())
}

/// Fills `p` with the uniform distribution (does nothing for an empty slice).
///
/// The last-resort fallback when neither evidence nor prior carries any mass.
pub fn fill_uniform(p: &mut [f32]) {
    if p.is_empty() {
        return;
    }
    let u = 1.0 / p.len() as f32;
    for x in p.iter_mut() {
        *x = u;
    }
}

/// The logistic function 1 / (1 + e⁻ˣ), evaluated without overflow for any `x`.
///
/// Returns exactly 0 or 1 only where the true value rounds there in `f32`; NaN gives NaN.
pub fn sigmoid(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + libm::expf(-x))
    } else {
        // For very negative x, e^x underflows gracefully to 0 instead of 1/(1+∞).
        let e = libm::expf(x);
        e / (1.0 + e)
    }
}

/// The log-odds ln(p / (1 − p)), the inverse of [`sigmoid`].
///
/// `p` is clamped into `[0, 1]` first, so `logit(0) = −∞`, `logit(1) = +∞` and out-of-range
/// probabilities (e.g. 1 + 1e-7 from rounding) map to the nearest end instead of NaN. NaN gives
/// NaN.
pub fn logit(p: f32) -> f32 {
    if p.is_nan() {
        return f32::NAN;
    }
    let p = p.clamp(0.0, 1.0);
    // ln(1 − p) via log1p keeps precision for small p.
    libm::logf(p) - libm::log1pf(-p)
}

/// Entropy of a Bernoulli(p) in nats: −p ln p − (1 − p) ln(1 − p).
///
/// `p` is clamped into `[0, 1]`; the result is exactly 0 at p ∈ {0, 1} (using 0 ln 0 = 0) and
/// at most ln 2. NaN gives NaN.
pub fn binary_entropy(p: f32) -> f32 {
    if p.is_nan() {
        return f32::NAN;
    }
    let p = p.clamp(0.0, 1.0);
    let q = 1.0 - p;
    let mut h = 0.0f32;
    if p > 0.0 {
        h -= p * libm::logf(p);
    }
    if q > 0.0 {
        h -= q * libm::log1pf(-p);
    }
    h.max(0.0)
}

/// Entropy −Σ pᵢ ln pᵢ of a categorical distribution, in nats.
///
/// Terms with pᵢ ≤ 0 contribute nothing (0 ln 0 = 0), so padding entries beyond the active
/// count may be passed as zeros. The weights are not renormalised: pass a distribution. A NaN
/// weight gives NaN.
pub fn categorical_entropy(p: &[f32]) -> f32 {
    let mut h = 0.0f32;
    for &x in p {
        if x.is_nan() {
            return f32::NAN;
        }
        if x > 0.0 {
            h -= x * libm::logf(x);
        }
    }
    h
}

/// Standard normal CDF Φ(x) = ½ (1 + erf(x / √2)).
///
/// For negative `x` the complementary form ½ erfc(−x / √2) is used so the lower tail keeps its
/// relative precision instead of cancelling against 1. Both go through `libm`.
pub fn normal_cdf(x: f32) -> f32 {
    let t = x * core::f32::consts::FRAC_1_SQRT_2;
    if x < 0.0 {
        0.5 * libm::erfcf(-t)
    } else {
        0.5 * (1.0 + libm::erff(t))
    }
}

/// In-place Cholesky factorisation A = L Lᵀ of the leading `n × n` block of `a`.
///
/// On success the lower triangle of the block holds L and its strict upper triangle is zeroed,
/// so the block *is* L. Only the lower triangle of the input is read (A is assumed symmetric).
/// Entries outside the leading block are left untouched. Used for the r × r capacitance of the
/// low-rank Gaussian, with r ≤ 5 or so: a plain O(n³/3) loop is the right tool.
///
/// # Errors
/// - [`MathError::DimensionTooLarge`] if `n > R` (nothing is modified);
/// - [`MathError::NonFinite`] if an input entry or an intermediate is NaN or infinite;
/// - [`MathError::NotPositiveDefinite`] if a pivot is not strictly positive and normal.
///
/// On error the block is partially overwritten and must not be used.
pub fn cholesky_in_place<const R: usize>(a: &mut [[f32; R]; R], n: usize) -> Result<(), MathError> {
    if n > R {
        return Err(MathError::DimensionTooLarge);
    }
    // All indices below are < n ≤ R, so every access is in bounds.
    for j in 0..n {
        // Row j of L so far (columns < j are final); a copy so rows below can be updated.
        let row_j = a[j];
        let d = row_j[j] - dot(prefix(&row_j, j), prefix(&row_j, j));
        if !d.is_finite() {
            return Err(MathError::NonFinite);
        }
        if !is_positive_normal(d) {
            return Err(MathError::NotPositiveDefinite);
        }
        let ljj = libm::sqrtf(d);
        let inv = 1.0 / ljj;
        for row_i in a.iter_mut().take(n).skip(j + 1) {
            let v = (row_i[j] - dot(prefix(row_i, j), prefix(&row_j, j))) * inv;
            if !v.is_finite() {
                return Err(MathError::NonFinite);
            }
            row_i[j] = v;
        }
        let row = &mut a[j];
        row[j] = ljj;
        for v in row.iter_mut().take(n).skip(j + 1) {
            *v = 0.0;
        }
    }
    Ok(())
}

/// True for strictly positive, finite, normal `x` (false for NaN).
fn is_positive_normal(x: f32) -> bool {
    x > 0.0 && x.is_normal()
}

/// True for `x > 0` (false for NaN); named so that NaN handling reads explicitly.
fn is_positive(x: f32) -> bool {
    x > 0.0
}

/// The first `n` entries of `a` (all of `a` if shorter), without a panicking slice.
fn prefix(a: &[f32], n: usize) -> &[f32] {
    a.get(..n).unwrap_or(a)
}

/// Solves L y = b in place (forward substitution) for the lower-triangular leading `n × n`
/// block of `l`; on return `b[..n]` holds y.
///
/// # Errors
/// [`MathError::DimensionTooLarge`] if `n > R`; [`MathError::NotPositiveDefinite`] if a
/// diagonal entry of L is not strictly positive (a factor from [`cholesky_in_place`] never
/// triggers this). `b` is unchanged on the dimension error and partially solved on the other.
pub fn forward_substitute<const R: usize>(
    l: &[[f32; R]; R],
    n: usize,
    b: &mut [f32; R],
) -> Result<(), MathError> {
    if n > R {
        return Err(MathError::DimensionTooLarge);
    }
    for (i, row) in l.iter().enumerate().take(n) {
        let d = row[i];
        if !is_positive(d) {
            return Err(MathError::NotPositiveDefinite);
        }
        // b[..i] already holds y[..i].
        let s = b[i] - dot(prefix(row, i), prefix(b, i));
        b[i] = s / d;
    }
    Ok(())
}

/// Solves Lᵀ x = y in place (back substitution with the transpose of the lower-triangular
/// leading `n × n` block of `l`); on return `y[..n]` holds x.
///
/// Together with [`forward_substitute`] this solves A x = b for A = L Lᵀ.
///
/// # Errors
/// As for [`forward_substitute`].
pub fn back_substitute_transpose<const R: usize>(
    l: &[[f32; R]; R],
    n: usize,
    y: &mut [f32; R],
) -> Result<(), MathError> {
    if n > R {
        return Err(MathError::DimensionTooLarge);
    }
    for i in (0..n).rev() {
        let d = l[i][i];
        if !is_positive(d) {
            return Err(MathError::NotPositiveDefinite);
        }
        // (Lᵀ)[i][k] = L[k][i] for k > i; y[i+1..n] already holds x.
        let s: f32 = l
            .iter()
            .zip(y.iter())
            .take(n)
            .skip(i + 1)
            .map(|(row_k, &yk)| row_k[i] * yk)
            .sum();
        y[i] = (y[i] - s) / d;
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn dot_uses_common_prefix() {
        assert_eq!(dot(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]), 32.0);
        assert_eq!(dot(&[1.0, 2.0, 3.0], &[4.0]), 4.0);
        assert_eq!(dot(&[], &[1.0]), 0.0);
    }

    #[test]
    fn log_sum_exp_edges() {
        assert_eq!(log_sum_exp(&[]), f32::NEG_INFINITY);
        assert_eq!(
            log_sum_exp(&[f32::NEG_INFINITY, f32::NEG_INFINITY]),
            f32::NEG_INFINITY
        );
        assert_eq!(log_sum_exp(&[f32::NEG_INFINITY, 0.0]), 0.0);
        assert!(close(
            log_sum_exp(&[0.0, 0.0]),
            core::f32::consts::LN_2,
            1e-6
        ));
        // Large magnitudes that would overflow a naive exp.
        assert!(close(
            log_sum_exp(&[1000.0, 1000.0]),
            1000.0 + core::f32::consts::LN_2,
            1e-6
        ));
        assert!(close(
            log_sum_exp(&[-1000.0, -1000.0]),
            -1000.0 + core::f32::consts::LN_2,
            1e-6
        ));
        assert_eq!(log_sum_exp(&[f32::INFINITY, 1.0]), f32::INFINITY);
        assert!(log_sum_exp(&[f32::NAN, 1.0]).is_nan());
        assert!(log_sum_exp(&[f32::NAN, f32::NEG_INFINITY]).is_nan());
    }

    #[test]
    fn softmax_normalises_and_reports_no_mass() {
        let mut v = [0.0, core::f32::consts::LN_2, f32::NEG_INFINITY, f32::NAN];
        let lz = softmax_in_place(&mut v).unwrap();
        assert!(close(lz, 3.0f32.ln(), 1e-6));
        assert!(close(v[0], 1.0 / 3.0, 1e-6));
        assert!(close(v[1], 2.0 / 3.0, 1e-6));
        assert_eq!(v[2], 0.0);
        assert_eq!(v[3], 0.0);

        let mut w = [f32::NEG_INFINITY, f32::NAN];
        assert_eq!(softmax_in_place(&mut w), Err(MathError::NoMass));
        assert_eq!(w[0], f32::NEG_INFINITY);
        assert_eq!(softmax_in_place(&mut []), Err(MathError::NoMass));

        let mut inf = [f32::INFINITY, f32::INFINITY, 0.0];
        softmax_in_place(&mut inf).unwrap();
        assert_eq!(inf, [0.5, 0.5, 0.0]);
    }

    #[test]
    fn normalize_and_uniform() {
        let mut p = [1.0, 3.0, -2.0, f32::NAN];
        normalize_in_place(&mut p).unwrap();
        assert_eq!(p, [0.25, 0.75, 0.0, 0.0]);
        let mut z = [0.0, -1.0];
        assert_eq!(normalize_in_place(&mut z), Err(MathError::NoMass));
        let mut u = [9.0; 4];
        fill_uniform(&mut u);
        assert_eq!(u, [0.25; 4]);
        fill_uniform(&mut []);
    }

    #[test]
    fn sigmoid_logit_roundtrip_and_extremes() {
        for &x in &[-20.0f32, -3.0, -0.5, 0.0, 0.5, 3.0, 12.0] {
            let p = sigmoid(x);
            assert!((0.0..=1.0).contains(&p));
            assert!((logit(p) - x).abs() < 1e-3 * x.abs().max(1.0), "x={x}");
        }
        assert_eq!(sigmoid(0.0), 0.5);
        assert_eq!(sigmoid(-1e6), 0.0);
        assert_eq!(sigmoid(1e6), 1.0);
        assert_eq!(logit(0.0), f32::NEG_INFINITY);
        assert_eq!(logit(1.0), f32::INFINITY);
        assert_eq!(logit(-0.5), f32::NEG_INFINITY);
        assert_eq!(logit(1.5), f32::INFINITY);
        assert!(logit(f32::NAN).is_nan());
        assert!(sigmoid(f32::NAN).is_nan());
    }

    #[test]
    fn entropies() {
        assert_eq!(binary_entropy(0.0), 0.0);
        assert_eq!(binary_entropy(1.0), 0.0);
        assert_eq!(binary_entropy(-1.0), 0.0);
        assert_eq!(binary_entropy(2.0), 0.0);
        assert!(close(binary_entropy(0.5), core::f32::consts::LN_2, 1e-6));
        assert!(binary_entropy(1e-30) >= 0.0);
        assert!(binary_entropy(f32::NAN).is_nan());
        assert!(close(categorical_entropy(&[0.25; 4]), 4.0f32.ln(), 1e-6));
        assert_eq!(categorical_entropy(&[1.0, 0.0, 0.0]), 0.0);
        assert_eq!(categorical_entropy(&[]), 0.0);
        assert!(close(
            categorical_entropy(&[0.3, 0.7]),
            binary_entropy(0.3),
            1e-6
        ));
    }

    #[test]
    fn normal_cdf_values() {
        assert!(close(normal_cdf(0.0), 0.5, 1e-6));
        assert!(close(normal_cdf(1.0), 0.841_344_7, 1e-5));
        assert!(close(normal_cdf(-1.96), 0.024_997_9, 1e-4));
        // Lower tail keeps relative precision.
        let t = normal_cdf(-8.0);
        assert!((t / 6.220_96e-16 - 1.0).abs() < 1e-3, "{t}");
        assert_eq!(normal_cdf(f32::INFINITY), 1.0);
        assert_eq!(normal_cdf(f32::NEG_INFINITY), 0.0);
    }

    #[test]
    fn cholesky_solves_spd_system() {
        // A = [[4, 2, 0.4], [2, 5, 1], [0.4, 1, 3]], padded into a 4×4 capacity.
        let a0 = [
            [4.0, 2.0, 0.4, 9.0],
            [2.0, 5.0, 1.0, 9.0],
            [0.4, 1.0, 3.0, 9.0],
            [9.0, 9.0, 9.0, 9.0],
        ];
        let mut l = a0;
        cholesky_in_place(&mut l, 3).unwrap();
        // L Lᵀ reproduces A on the leading block; upper triangle zeroed; padding untouched.
        for i in 0..3 {
            for j in 0..3 {
                let s: f32 = (0..3).map(|k| l[i][k] * l[j][k]).sum();
                assert!(close(s, a0[i][j], 1e-6), "({i},{j})");
                if j > i {
                    assert_eq!(l[i][j], 0.0);
                }
            }
            assert_eq!(l[i][3], 9.0);
        }
        assert_eq!(l[3], [9.0; 4]);
        // Solve A x = b.
        let mut x = [1.0, -2.0, 0.5, 7.0];
        forward_substitute(&l, 3, &mut x).unwrap();
        back_substitute_transpose(&l, 3, &mut x).unwrap();
        for (i, row) in a0.iter().enumerate().take(3) {
            let s: f32 = (0..3).map(|k| row[k] * x[k]).sum();
            let b = [1.0, -2.0, 0.5][i];
            assert!(close(s, b, 1e-5));
        }
        assert_eq!(x[3], 7.0);
    }

    #[test]
    fn cholesky_rejects_bad_input() {
        let mut a = [[1.0, 2.0], [2.0, 1.0]];
        assert_eq!(
            cholesky_in_place(&mut a, 2),
            Err(MathError::NotPositiveDefinite)
        );
        let mut b = [[f32::NAN, 0.0], [0.0, 1.0]];
        assert_eq!(cholesky_in_place(&mut b, 2), Err(MathError::NonFinite));
        let mut c = [[1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            cholesky_in_place(&mut c, 3),
            Err(MathError::DimensionTooLarge)
        );
        let mut z = [[0.0f32; 2]; 2];
        assert_eq!(
            cholesky_in_place(&mut z, 2),
            Err(MathError::NotPositiveDefinite)
        );
        // n = 0 is the empty factorisation.
        let mut e = [[0.0f32; 1]; 1];
        assert_eq!(cholesky_in_place(&mut e, 0), Ok(()));
        let mut y = [0.0f32; 2];
        assert_eq!(
            forward_substitute(&z, 2, &mut y),
            Err(MathError::NotPositiveDefinite)
        );
        assert_eq!(
            back_substitute_transpose(&z, 3, &mut y),
            Err(MathError::DimensionTooLarge)
        );
    }

    #[test]
    fn every_math_error_says_what_happened() {
        extern crate std;
        use std::string::ToString;
        let all = [
            MathError::DimensionTooLarge,
            MathError::NotPositiveDefinite,
            MathError::NonFinite,
            MathError::NoMass,
        ];
        let texts: std::vec::Vec<std::string::String> =
            all.iter().map(ToString::to_string).collect();
        for (i, t) in texts.iter().enumerate() {
            assert!(t.len() > 10, "{:?}: {t:?}", all[i]);
            assert!(!texts[..i].contains(t), "two errors read {t:?}");
        }
    }
}
