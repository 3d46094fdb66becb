//! The low-rank-plus-diagonal Gaussian N(μ, Σ), Σ = diag(d) + U Uᵀ.
//!
//! Reflectance spectra of one mineral class vary mostly along a few directions (illumination,
//! grain size, mixing) plus independent per-band noise. A full d × d covariance would cost
//! O(d²) memory and O(d³) to factor, both out of reach for d = 50 on a microcontroller; the
//! low-rank form costs O(d·r) memory and evaluates a density in O(d·r + r²) through the
//! Woodbury identity and the matrix-determinant lemma:
//!
//! - Σ⁻¹ = D⁻¹ − D⁻¹ U C⁻¹ Uᵀ D⁻¹ with the r × r *capacitance* C = I + Uᵀ D⁻¹ U;
//! - det Σ = det D · det C.
//!
//! C is factored once at construction (C = L Lᵀ), so a density evaluation is one pass over the
//! d bands plus an r × r triangular solve.
//!
//! Storage is fixed: capacities `D` (dimension) and `R` (rank) are const generics, the active
//! `dim ≤ D` and `rank ≤ R` are runtime values, and every entry beyond them is zero and ignored.

use rand_core::RngCore;

use super::{prefix, within_magnitude, ModelError, MAX_VARIANCE, MIN_VARIANCE};
use crate::math::{self, LN_2PI};
use crate::rng::standard_normal;

/// A Gaussian with covariance Σ = diag(d) + U Uᵀ, U of size dim × rank.
///
/// Built only through checked constructors ([`LowRankGaussian::new`],
/// [`LowRankGaussian::from_arrays`], [`LowRankGaussian::diagonal`]); once built, every method is
/// total. Everything a density needs besides the input is precomputed: 1/dᵢ, the Cholesky
/// factor of the capacitance, log det Σ and the normalising constant.
///
/// Entries of input vectors beyond `dim` are ignored by every method, and output vectors are
/// written with zeros there, so a `[f32; D]` buffer can be reused across models of different
/// active dimension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowRankGaussian<const D: usize, const R: usize> {
    /// μ; zero beyond `dim`.
    mean: [f32; D],
    /// The diagonal d of Σ (variances of the independent part); zero beyond `dim`.
    diag: [f32; D],
    /// 1/dᵢ, so the inner loop multiplies instead of divides (division is ~14 cycles on M4F).
    inv_diag: [f32; D],
    /// U, row i = U[i, :]; zero outside `dim × rank`.
    factor: [[f32; R]; D],
    /// Lower-triangular Cholesky factor L of C = I + Uᵀ D⁻¹ U; zero outside `rank × rank`.
    chol: [[f32; R]; R],
    /// log det Σ = Σ log dᵢ + 2 Σ log Lₖₖ.
    log_det: f32,
    /// −½ (dim · ln 2π + log det Σ): the log density at the mean.
    log_norm: f32,
    /// Active dimension (u32 so the layout is the same on 32- and 64-bit targets).
    dim: u32,
    /// Active rank.
    rank: u32,
}

impl<const D: usize, const R: usize> LowRankGaussian<D, R> {
    /// Folds every parameter into an integrity seal ([`crate::integrity`]).
    pub fn seal(&self, s: &mut crate::integrity::Seal) {
        s.f32s(&self.mean);
        s.f32s(&self.diag);
        s.f32s(&self.inv_diag);
        for row in &self.factor {
            s.f32s(row);
        }
        for row in &self.chol {
            s.f32s(row);
        }
        s.f32(self.log_det);
        s.f32(self.log_norm);
        s.u32(self.dim);
        s.u32(self.rank);
    }

    /// The one-dimensional standard normal N(0, 1): a valid placeholder for `const` storage
    /// (e.g. a scenario `static`) that a checked constructor then overwrites.
    pub const PLACEHOLDER: Self = {
        let mut diag = [0.0f32; D];
        let mut inv_diag = [0.0f32; D];
        diag[0] = 1.0;
        inv_diag[0] = 1.0;
        Self {
            mean: [0.0; D],
            diag,
            inv_diag,
            factor: [[0.0; R]; D],
            chol: [[0.0; R]; R],
            log_det: 0.0,
            log_norm: -0.5 * crate::math::LN_2PI,
            dim: 1,
            rank: 0,
        }
    };

    /// Builds N(μ, diag(d) + U Uᵀ) from slices, validating everything.
    ///
    /// `dim = mean.len()`; `diag` must have length `dim`; `factor_row_major` holds U row by row
    /// (entry (i, k) at `i * rank + k`) and must have length `dim * rank`. `rank = 0` gives a
    /// diagonal Gaussian.
    ///
    /// # Errors
    /// - [`ModelError::Empty`] if `dim == 0`;
    /// - [`ModelError::DimensionTooLarge`] if `dim > D`;
    /// - [`ModelError::RankTooLarge`] if `rank > R` or `rank > dim`;
    /// - [`ModelError::LengthMismatch`] for a `diag` or `factor_row_major` of the wrong length;
    /// - [`ModelError::NonFinite`] for any NaN/∞ entry;
    /// - [`ModelError::NonPositiveVariance`] if some dᵢ is ≤ 0 or subnormal;
    /// - [`ModelError::OutOfRange`] for a mean or factor entry of magnitude above
    ///   [`super::MAX_PARAMETER_MAGNITUDE`] or a variance outside
    ///   [[`MIN_VARIANCE`], [`MAX_VARIANCE`]];
    /// - [`ModelError::SingularFactor`] if the capacitance cannot be factored in `f32` (within
    ///   the bounds above this takes a numerically rank-deficient U, e.g. two nearly parallel
    ///   columns large against d).
    pub fn new(
        mean: &[f32],
        diag: &[f32],
        factor_row_major: &[f32],
        rank: usize,
    ) -> Result<Self, ModelError> {
        const {
            assert!(
                D > 0 && R <= D && D <= u32::MAX as usize,
                "LowRankGaussian needs 0 < D and R <= D"
            )
        };
        let dim = mean.len();
        Self::check_sizes(dim, rank)?;
        if diag.len() != dim {
            return Err(ModelError::LengthMismatch);
        }
        if dim.checked_mul(rank) != Some(factor_row_major.len()) {
            return Err(ModelError::LengthMismatch);
        }
        let mut m = [0.0f32; D];
        let mut d = [0.0f32; D];
        let mut u = [[0.0f32; R]; D];
        for (dst, &src) in m.iter_mut().zip(mean) {
            *dst = src;
        }
        for (dst, &src) in d.iter_mut().zip(diag) {
            *dst = src;
        }
        if rank > 0 {
            for (row, chunk) in u.iter_mut().zip(factor_row_major.chunks_exact(rank)) {
                for (dst, &src) in row.iter_mut().zip(chunk) {
                    *dst = src;
                }
            }
        }
        Self::build(m, d, u, dim, rank)
    }

    /// Builds the model from fixed-size arrays with explicit active sizes.
    ///
    /// Only the leading `dim` entries of `mean` and `diag` and the leading `dim × rank` block
    /// of `factor` are read; the rest is ignored (and stored as zero). This is the constructor
    /// the codec uses, since a `[[f32; R]; D]` cannot be flattened without a `D * R` const.
    ///
    /// # Errors
    /// As for [`LowRankGaussian::new`], except that there are no lengths to mismatch.
    pub fn from_arrays(
        mean: &[f32; D],
        diag: &[f32; D],
        factor: &[[f32; R]; D],
        dim: usize,
        rank: usize,
    ) -> Result<Self, ModelError> {
        const {
            assert!(
                D > 0 && R <= D && D <= u32::MAX as usize,
                "LowRankGaussian needs 0 < D and R <= D"
            )
        };
        Self::check_sizes(dim, rank)?;
        let mut m = [0.0f32; D];
        let mut d = [0.0f32; D];
        let mut u = [[0.0f32; R]; D];
        for (dst, &src) in m.iter_mut().zip(mean).take(dim) {
            *dst = src;
        }
        for (dst, &src) in d.iter_mut().zip(diag).take(dim) {
            *dst = src;
        }
        for (dst_row, src_row) in u.iter_mut().zip(factor).take(dim) {
            for (dst, &src) in dst_row.iter_mut().zip(src_row).take(rank) {
                *dst = src;
            }
        }
        Self::build(m, d, u, dim, rank)
    }

    /// A diagonal Gaussian N(μ, diag(d)) (rank 0).
    ///
    /// # Errors
    /// As for [`LowRankGaussian::new`].
    pub fn diagonal(mean: &[f32], diag: &[f32]) -> Result<Self, ModelError> {
        Self::new(mean, diag, &[], 0)
    }

    fn check_sizes(dim: usize, rank: usize) -> Result<(), ModelError> {
        if dim == 0 {
            return Err(ModelError::Empty);
        }
        if dim > D {
            return Err(ModelError::DimensionTooLarge);
        }
        if rank > R || rank > dim {
            return Err(ModelError::RankTooLarge);
        }
        Ok(())
    }

    /// Validates values and precomputes everything; arrays must already be zero beyond
    /// `dim`/`rank`, and `dim ≤ D`, `rank ≤ min(R, dim)`.
    fn build(
        mean: [f32; D],
        diag: [f32; D],
        factor: [[f32; R]; D],
        dim: usize,
        rank: usize,
    ) -> Result<Self, ModelError> {
        let finite = mean.iter().all(|x| x.is_finite())
            && diag.iter().all(|x| x.is_finite())
            && factor.iter().flatten().all(|x| x.is_finite());
        if !finite {
            return Err(ModelError::NonFinite);
        }
        let mut inv_diag = [0.0f32; D];
        let mut log_det_d = 0.0f32;
        for (inv, &d) in inv_diag.iter_mut().zip(&diag).take(dim) {
            // Subnormal variances are refused: their reciprocals overflow or lose all precision.
            if !(d > 0.0 && d.is_normal()) {
                return Err(ModelError::NonPositiveVariance);
            }
            *inv = 1.0 / d;
            log_det_d += libm::logf(d);
        }
        // The bounds that keep every density finite (see MAX_PARAMETER_MAGNITUDE); padding is
        // zero, so checking whole arrays is checking the active block.
        let in_range = mean.iter().all(|&x| within_magnitude(x))
            && factor.iter().flatten().all(|&x| within_magnitude(x))
            && diag
                .iter()
                .take(dim)
                .all(|&d| (MIN_VARIANCE..=MAX_VARIANCE).contains(&d));
        if !in_range {
            return Err(ModelError::OutOfRange);
        }
        // C = I + Uᵀ D⁻¹ U, only the lower triangle is needed by the factorisation.
        let mut c = [[0.0f32; R]; R];
        for (row, &inv) in factor.iter().zip(&inv_diag).take(dim) {
            for (a, c_row) in c.iter_mut().enumerate().take(rank) {
                let ua = row.get(a).copied().unwrap_or(0.0) * inv;
                for (cab, &ub) in c_row.iter_mut().zip(row).take(a + 1) {
                    *cab += ua * ub;
                }
            }
        }
        for (a, c_row) in c.iter_mut().enumerate().take(rank) {
            if let Some(caa) = c_row.get_mut(a) {
                *caa += 1.0;
            }
        }
        math::cholesky_in_place(&mut c, rank).map_err(|_| ModelError::SingularFactor)?;
        let mut log_det_c = 0.0f32;
        for (a, c_row) in c.iter().enumerate().take(rank) {
            log_det_c += libm::logf(c_row.get(a).copied().unwrap_or(1.0));
        }
        let log_det = log_det_d + 2.0 * log_det_c;
        let log_norm = -0.5 * (dim as f32 * LN_2PI + log_det);
        if !log_det.is_finite() || !log_norm.is_finite() {
            return Err(ModelError::SingularFactor);
        }
        Ok(Self {
            mean,
            diag,
            inv_diag,
            factor,
            chol: c,
            log_det,
            log_norm,
            dim: dim as u32,
            rank: rank as u32,
        })
    }

    /// Active dimension d (≤ `D`).
    pub fn dim(&self) -> usize {
        self.dim as usize
    }

    /// Active rank r of U (≤ `R`, ≤ d).
    pub fn rank(&self) -> usize {
        self.rank as usize
    }

    /// μ, the first `dim` entries.
    pub fn mean(&self) -> &[f32] {
        prefix(&self.mean, self.dim())
    }

    /// The diagonal d of Σ, the first `dim` entries.
    pub fn diag(&self) -> &[f32] {
        prefix(&self.diag, self.dim())
    }

    /// The full factor storage; only the leading `dim × rank` block is meaningful (the rest is
    /// zero).
    pub fn factor(&self) -> &[[f32; R]; D] {
        &self.factor
    }

    /// log det Σ, from the matrix-determinant lemma.
    pub fn log_det(&self) -> f32 {
        self.log_det
    }

    /// The log density at the mean, −½ (d ln 2π + log det Σ).
    pub fn log_norm(&self) -> f32 {
        self.log_norm
    }

    /// (x − μ)ᵀ Σ⁻¹ (x − μ) via Woodbury, O(d·r + r²).
    ///
    /// q = Σ zᵢ²/dᵢ − ‖L⁻¹ Uᵀ D⁻¹ z‖², z = x − μ. The subtraction is clamped at zero against
    /// rounding. NaN in the active range of `x` gives NaN; an `x` so far away that q overflows
    /// gives +∞ (so the density is −∞, never NaN).
    pub fn mahalanobis_sq(&self, x: &[f32; D]) -> f32 {
        let rank = self.rank();
        let mut t = [0.0f32; R];
        let mut q = 0.0f32;
        for (((&xi, &mi), &inv), row) in x
            .iter()
            .zip(&self.mean)
            .zip(&self.inv_diag)
            .zip(&self.factor)
            .take(self.dim())
        {
            let z = xi - mi;
            let s = z * inv;
            q += z * s;
            for (tk, &uik) in t.iter_mut().zip(row).take(rank) {
                *tk += uik * s;
            }
        }
        if !q.is_finite() {
            // +∞ from overflow (far outside the model: density 0) or NaN from NaN input; the
            // correction below would turn the overflow into ∞ − ∞ = NaN.
            return q;
        }
        // The factor is positive definite by construction, so the solve cannot fail. The
        // correction satisfies 0 ≤ ‖w‖² ≤ Σ zᵢ²/dᵢ exactly; if it overflows in f32 anyway, the
        // diagonal-only term (an upper bound on q) is returned instead of NaN.
        if math::forward_substitute(&self.chol, rank, &mut t).is_ok() {
            let w2 = math::dot(prefix(&t, rank), prefix(&t, rank));
            if w2.is_finite() {
                q -= w2;
            }
        }
        q.max(0.0)
    }

    /// log N(x; μ, Σ). Entries of `x` beyond `dim` are ignored.
    ///
    /// Always ≤ [`LowRankGaussian::log_norm`]; −∞ if the Mahalanobis term overflows; NaN if `x`
    /// contains NaN in the active range.
    pub fn log_density(&self, x: &[f32; D]) -> f32 {
        self.log_norm - 0.5 * self.mahalanobis_sq(x)
    }

    /// log N(x; μ, c Σ): the density with the whole covariance scaled by `c`.
    ///
    /// This is the cheap form of distance noise that scales a whole block (log det grows by
    /// d ln c, the quadratic form shrinks by 1/c), with no refactorisation. Noise that adds to
    /// the diagonal only needs [`LowRankGaussian::with_added_diagonal`].
    ///
    /// Returns −∞ if `c` is not positive, finite and normal (an invalid scale is treated as
    /// "this observation is impossible", which the posteriors report as a prior fallback,
    /// rather than as NaN that would poison a belief).
    pub fn log_density_scaled(&self, x: &[f32; D], c: f32) -> f32 {
        if !valid_scale(c) {
            return f32::NEG_INFINITY;
        }
        self.log_norm - 0.5 * (self.dim as f32 * libm::logf(c) + self.mahalanobis_sq(x) / c)
    }

    /// The same Gaussian with covariance Σ + δ I = diag(d + δ) + U Uᵀ.
    ///
    /// This is how distance noise inflates the per-band variance while keeping the low-rank
    /// structure: the factor U is unchanged and only the r × r capacitance is refactored,
    /// O(d·r² + r³). δ may be negative as long as every dᵢ + δ stays positive and normal.
    ///
    /// # Errors
    /// [`ModelError::NonFinite`] if δ is not finite, otherwise as for the constructors
    /// (notably [`ModelError::NonPositiveVariance`] if some dᵢ + δ ≤ 0 and
    /// [`ModelError::OutOfRange`] if some dᵢ + δ leaves [[`MIN_VARIANCE`], [`MAX_VARIANCE`]]).
    pub fn with_added_diagonal(&self, delta: f32) -> Result<Self, ModelError> {
        if !delta.is_finite() {
            return Err(ModelError::NonFinite);
        }
        let mut d = self.diag;
        for x in d.iter_mut().take(self.dim()) {
            *x += delta;
        }
        Self::build(self.mean, d, self.factor, self.dim(), self.rank())
    }

    /// Draws x = μ + √d ∘ z₁ + U z₂ with z₁ ~ N(0, I_d), z₂ ~ N(0, I_r).
    ///
    /// Consumes `rank + dim` standard normals from `rng` (z₂ first, then z₁ band by band), so a
    /// given seed gives the same sample on every target. `out[dim..]` is set to zero.
    pub fn sample<Rg: RngCore + ?Sized>(&self, rng: &mut Rg, out: &mut [f32; D]) {
        self.sample_with_sd_scale(rng, 1.0, out);
    }

    /// Draws from N(μ, c Σ): x = μ + √c (√d ∘ z₁ + U z₂), the sampling counterpart of
    /// [`LowRankGaussian::log_density_scaled`]. Consumes the same random numbers as
    /// [`LowRankGaussian::sample`].
    ///
    /// # Errors
    /// [`ModelError::InvalidScale`] if `c` is not positive, finite and normal; then no random
    /// numbers are consumed and `out` is set to the mean (zero beyond `dim`).
    pub fn sample_scaled<Rg: RngCore + ?Sized>(
        &self,
        rng: &mut Rg,
        c: f32,
        out: &mut [f32; D],
    ) -> Result<(), ModelError> {
        if !valid_scale(c) {
            *out = self.mean;
            return Err(ModelError::InvalidScale);
        }
        self.sample_with_sd_scale(rng, libm::sqrtf(c), out);
        Ok(())
    }

    fn sample_with_sd_scale<Rg: RngCore + ?Sized>(&self, rng: &mut Rg, s: f32, out: &mut [f32; D]) {
        let rank = self.rank();
        let mut z2 = [0.0f32; R];
        for z in z2.iter_mut().take(rank) {
            *z = standard_normal(rng);
        }
        *out = [0.0; D];
        for (((o, &m), &d), row) in out
            .iter_mut()
            .zip(&self.mean)
            .zip(&self.diag)
            .zip(&self.factor)
            .take(self.dim())
        {
            let low_rank = math::dot(prefix(row, rank), prefix(&z2, rank));
            let z1 = standard_normal(rng);
            *o = m + s * (libm::sqrtf(d) * z1 + low_rank);
        }
    }

    /// [`LowRankGaussian::log_density`] for data from outside (a slice of length exactly `dim`,
    /// all finite).
    ///
    /// # Errors
    /// [`ModelError::LengthMismatch`] or [`ModelError::NonFinite`].
    pub fn log_density_checked(&self, x: &[f32]) -> Result<f32, ModelError> {
        if x.len() != self.dim() {
            return Err(ModelError::LengthMismatch);
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite);
        }
        let mut buf = [0.0f32; D];
        for (b, &v) in buf.iter_mut().zip(x) {
            *b = v;
        }
        Ok(self.log_density(&buf))
    }
}

/// A covariance scale must be positive, finite and normal (so ln c and 1/c are finite).
pub(crate) fn valid_scale(c: f32) -> bool {
    c > 0.0 && c.is_normal()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;

    type G3 = LowRankGaussian<4, 2>;

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn sizes_are_pinned() {
        // 3 vectors of D, a D×R factor, an R×R Cholesky factor, two f32 and two u32.
        assert_eq!(core::mem::size_of::<LowRankGaussian<10, 2>>(), 232);
        assert_eq!(core::mem::size_of::<LowRankGaussian<50, 5>>(), 1716);
        assert_eq!(
            core::mem::size_of::<LowRankGaussian<50, 5>>(),
            4 * (3 * 50 + 50 * 5 + 5 * 5 + 4)
        );
    }

    #[test]
    fn diagonal_density_matches_closed_form() {
        let g = G3::diagonal(&[1.0, -2.0], &[0.5, 2.0]).unwrap();
        let x = [1.5, 0.0, 99.0, 99.0];
        let q = 0.25 / 0.5 + 4.0 / 2.0;
        let expect = -0.5 * (2.0 * LN_2PI + (0.5f32 * 2.0).ln() + q);
        assert!(close(g.log_density(&x), expect, 1e-6));
        assert!(close(g.mahalanobis_sq(&x), q, 1e-6));
        assert_eq!(g.dim(), 2);
        assert_eq!(g.rank(), 0);
        assert_eq!(g.mean(), &[1.0, -2.0]);
        assert_eq!(g.diag(), &[0.5, 2.0]);
    }

    #[test]
    fn rank_one_matches_dense_2x2() {
        // Σ = diag(1, 2) + u uᵀ, u = (1, 1) → [[2, 1], [1, 3]], det 5.
        let g = G3::new(&[0.0, 0.0], &[1.0, 2.0], &[1.0, 1.0], 1).unwrap();
        assert!(close(g.log_det(), 5.0f32.ln(), 1e-6));
        let x = [1.0, -1.0, 0.0, 0.0];
        // Σ⁻¹ = [[3, -1], [-1, 2]] / 5 → q = (3 + 2 + 2) / 5.
        assert!(close(g.mahalanobis_sq(&x), 7.0 / 5.0, 1e-6));
        let scaled = g.log_density_scaled(&x, 2.0);
        let expect = -0.5 * (2.0 * LN_2PI + (4.0f32 * 5.0).ln() + 7.0 / 10.0);
        assert!(close(scaled, expect, 1e-6));
        assert_eq!(g.log_density_scaled(&x, 1.0), g.log_density(&x));
        assert_eq!(g.log_density_scaled(&x, 0.0), f32::NEG_INFINITY);
        assert_eq!(g.log_density_scaled(&x, f32::NAN), f32::NEG_INFINITY);
        // Σ + I = [[3, 1], [1, 4]], det 11.
        let h = g.with_added_diagonal(1.0).unwrap();
        assert!(close(h.log_det(), 11.0f32.ln(), 1e-6));
        assert_eq!(h.diag(), &[2.0, 3.0]);
        assert_eq!(
            g.with_added_diagonal(-1.0),
            Err(ModelError::NonPositiveVariance)
        );
        assert_eq!(g.with_added_diagonal(f32::NAN), Err(ModelError::NonFinite));
    }

    #[test]
    fn constructor_rejects_bad_input() {
        let ok_mean = [0.0, 0.0];
        let ok_diag = [1.0, 1.0];
        assert_eq!(G3::new(&[], &[], &[], 0), Err(ModelError::Empty));
        assert_eq!(
            G3::new(&[0.0; 5], &[1.0; 5], &[], 0),
            Err(ModelError::DimensionTooLarge)
        );
        assert_eq!(
            G3::new(&ok_mean, &ok_diag, &[0.0; 6], 3),
            Err(ModelError::RankTooLarge)
        );
        assert_eq!(
            G3::new(&[0.0], &[1.0], &[0.0; 2], 2),
            Err(ModelError::RankTooLarge)
        );
        assert_eq!(
            G3::new(&ok_mean, &[1.0], &[], 0),
            Err(ModelError::LengthMismatch)
        );
        assert_eq!(
            G3::new(&ok_mean, &ok_diag, &[1.0], 1),
            Err(ModelError::LengthMismatch)
        );
        assert_eq!(
            G3::new(&[f32::NAN, 0.0], &ok_diag, &[], 0),
            Err(ModelError::NonFinite)
        );
        assert_eq!(
            G3::new(&ok_mean, &ok_diag, &[f32::INFINITY, 0.0], 1),
            Err(ModelError::NonFinite)
        );
        assert_eq!(
            G3::new(&ok_mean, &[1.0, 0.0], &[], 0),
            Err(ModelError::NonPositiveVariance)
        );
        assert_eq!(
            G3::new(&ok_mean, &[1.0, -1.0], &[], 0),
            Err(ModelError::NonPositiveVariance)
        );
        assert_eq!(
            G3::new(&ok_mean, &[1.0, 1e-40], &[], 0),
            Err(ModelError::NonPositiveVariance)
        );
        // A factor that would overflow Uᵀ D⁻¹ U is beyond the parameter bound first.
        assert_eq!(
            G3::new(&ok_mean, &ok_diag, &[1e30, 1e30], 1),
            Err(ModelError::OutOfRange)
        );
        // Within the bounds, two parallel columns huge against d lose the identity of
        // I + Uᵀ D⁻¹ U to rounding: numerically singular.
        assert_eq!(
            G3::new(&ok_mean, &[1e-12, 1e-12], &[1e6, 1e6, 1e6, 1e6], 2),
            Err(ModelError::SingularFactor)
        );
    }

    #[test]
    fn constructor_enforces_the_bounds() {
        use crate::model::{MAX_PARAMETER_MAGNITUDE, MAX_VARIANCE, MIN_VARIANCE};
        let m = MAX_PARAMETER_MAGNITUDE;
        let above = f32::from_bits(m.to_bits() + 1);
        for mean in [[above, 0.0], [0.0, -above], [1e30, 0.0], [0.0, -f32::MAX]] {
            assert_eq!(
                G3::new(&mean, &[1.0, 1.0], &[], 0),
                Err(ModelError::OutOfRange),
                "{mean:?}"
            );
        }
        assert_eq!(
            G3::new(&[0.0, 0.0], &[1.0, 1.0], &[0.0, -above], 1),
            Err(ModelError::OutOfRange)
        );
        let below_min = f32::from_bits(MIN_VARIANCE.to_bits() - 1);
        let above_max = f32::from_bits(MAX_VARIANCE.to_bits() + 1);
        for d in [
            below_min,
            1e-30,
            f32::MIN_POSITIVE,
            above_max,
            1e30,
            f32::MAX,
        ] {
            assert_eq!(
                G3::new(&[0.0, 0.0], &[1.0, d], &[], 0),
                Err(ModelError::OutOfRange),
                "{d}"
            );
        }
        // Non-positive before out of range.
        assert_eq!(
            G3::new(&[2e6, 0.0], &[1.0, -1.0], &[], 0),
            Err(ModelError::NonPositiveVariance)
        );
        // Adding noise past the largest variance is refused the same way.
        let g = G3::new(&[0.0, 0.0], &[1.0, 2.0], &[1.0, 1.0], 1).unwrap();
        assert_eq!(
            g.with_added_diagonal(2.0 * MAX_VARIANCE),
            Err(ModelError::OutOfRange)
        );
        // Every parameter at its bound: the log-density is finite at every input within the
        // magnitude bound, including the farthest corner.
        let e = G3::new(&[m, -m], &[MIN_VARIANCE, MIN_VARIANCE], &[m, 0.0], 1).unwrap();
        let f = G3::new(&[m, -m], &[MAX_VARIANCE, MIN_VARIANCE], &[m, -m], 1).unwrap();
        for g in [e, f] {
            for x in [[m, -m], [-m, m], [0.0, 0.0], [-m, -m], [m, m]] {
                let ld = g.log_density(&[x[0], x[1], 0.0, 0.0]);
                assert!(ld.is_finite(), "{g:?} at {x:?}: {ld}");
            }
        }
    }

    #[test]
    fn from_arrays_ignores_padding() {
        let mut mean = [7.0; 4];
        mean[0] = 1.0;
        mean[1] = 2.0;
        let diag = [1.0, 1.0, -5.0, f32::NAN];
        let factor = [[0.5, 9.0], [0.25, 9.0], [9.0; 2], [f32::NAN; 2]];
        let g = G3::from_arrays(&mean, &diag, &factor, 2, 1).unwrap();
        let h = G3::new(&[1.0, 2.0], &[1.0, 1.0], &[0.5, 0.25], 1).unwrap();
        assert_eq!(g, h);
        assert_eq!(g.factor()[0], [0.5, 0.0]);
        assert_eq!(g.factor()[2], [0.0, 0.0]);
    }

    #[test]
    fn checked_density_validates() {
        let g = G3::new(&[0.0, 0.0], &[1.0, 2.0], &[1.0, 1.0], 1).unwrap();
        let x = [0.3, -0.2, 0.0, 0.0];
        assert_eq!(g.log_density_checked(&[0.3, -0.2]), Ok(g.log_density(&x)));
        assert_eq!(
            g.log_density_checked(&[0.3]),
            Err(ModelError::LengthMismatch)
        );
        assert_eq!(
            g.log_density_checked(&[0.3, f32::NAN]),
            Err(ModelError::NonFinite)
        );
        assert!(g.log_density(&[1e30, 0.0, 0.0, 0.0]) == f32::NEG_INFINITY);
    }

    #[test]
    fn sampling_is_deterministic_and_pads_with_zero() {
        let g = G3::new(&[1.0, 2.0], &[0.5, 0.5], &[1.0, 0.0, 0.0, 1.0], 2).unwrap();
        let mut a = [5.0; 4];
        let mut b = [5.0; 4];
        g.sample(&mut rng_from_seed(1), &mut a);
        g.sample(&mut rng_from_seed(1), &mut b);
        assert_eq!(a, b);
        assert_eq!(&a[2..], &[0.0, 0.0]);
        let mut c = [0.0; 4];
        g.sample_scaled(&mut rng_from_seed(1), 4.0, &mut c).unwrap();
        for i in 0..2 {
            assert!(close(c[i] - g.mean()[i], 2.0 * (a[i] - g.mean()[i]), 1e-5));
        }
        assert_eq!(
            g.sample_scaled(&mut rng_from_seed(1), -1.0, &mut c),
            Err(ModelError::InvalidScale)
        );
        assert_eq!(c, [1.0, 2.0, 0.0, 0.0]);
    }

    #[test]
    fn the_placeholder_is_the_standard_normal_of_dimension_one() {
        let g = LowRankGaussian::<3, 1>::PLACEHOLDER;
        assert_eq!(g.log_norm(), -0.5 * crate::math::LN_2PI);
        let at_mean = g.log_density(&[0.0; 3]);
        assert!((at_mean + 0.918_938_5).abs() < 1e-6, "{at_mean}");
        let one_away = g.log_density(&[1.0, 0.0, 0.0]);
        assert!((one_away - (at_mean - 0.5)).abs() < 1e-6, "{one_away}");
    }

    #[test]
    fn a_sample_is_the_mean_plus_the_scaled_draws_in_their_documented_order() {
        // x = μ + √c (√d ∘ z₁ + U z₂), z₂ (rank) drawn first, then z₁ band by band: the order
        // and the signs are part of every trace, so they are pinned here.
        let g = G3::new(
            &[1.0, -2.0, 0.5],
            &[0.5, 2.0, 1.5],
            &[1.0, 0.5, -0.5, 1.0, 0.25, 0.75],
            2,
        )
        .unwrap();
        for c in [1.0f32, 4.0] {
            let mut rng = rng_from_seed(9);
            let mut out = [0.0; 4];
            g.sample_scaled(&mut rng, c, &mut out).unwrap();
            let mut r = rng_from_seed(9);
            let z2 = [standard_normal(&mut r), standard_normal(&mut r)];
            for (i, &got) in out.iter().enumerate().take(3) {
                let z1 = standard_normal(&mut r);
                let u = g.factor()[i];
                let want = g.mean()[i]
                    + libm::sqrtf(c)
                        * (libm::sqrtf(g.diag()[i]) * z1 + u[0] * z2[0] + u[1] * z2[1]);
                assert!(
                    close(got, want, 1e-5),
                    "c {c}, band {i}: {got} against {want}"
                );
            }
            assert_eq!(out[3], 0.0);
        }
    }

    #[test]
    fn the_seal_covers_the_parameters() {
        let seal = |g: &G3| {
            let mut s = crate::integrity::Seal::new();
            g.seal(&mut s);
            s.value()
        };
        let a = G3::new(&[0.0, 0.0], &[1.0, 2.0], &[1.0, 1.0], 1).unwrap();
        let b = G3::new(&[0.0, 0.0], &[1.0, 2.5], &[1.0, 1.0], 1).unwrap();
        assert_ne!(seal(&a), crate::integrity::Seal::new().value());
        assert_ne!(seal(&a), seal(&b));
        assert_eq!(seal(&a), seal(&a.clone()));
    }
}
