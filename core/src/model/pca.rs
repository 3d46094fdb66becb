//! The fixed PCA projection from raw spectra to the model space.
//!
//! The class models live in a d-dimensional PCA space (d ≈ 10 for Cuprite) rather than on the
//! raw spectrum (hundreds of bands): the projection y = W (x − m) is learned on the ground and
//! shipped as a model blob; on board it is one pass of d dot products. `Pca<RAW, D>` stores the
//! mean `m` (`RAW` capacity) and the `dim` component rows of W (`D` capacity).

use super::{prefix, within_magnitude, ModelError, ORTHONORMALITY_TOLERANCE};

/// A linear projection y = W (x − m), W of size dim × raw_dim with rows the principal axes
/// (mutually orthogonal, each of any positive length: a whitened PCA scales axis j by 1/√λⱼ).
///
/// Built only through checked constructors; [`Pca::project`] is then total. Entries beyond
/// `raw_dim` in inputs are ignored and entries beyond `dim` in outputs are written as zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pca<const RAW: usize, const D: usize> {
    /// m; zero beyond `raw_dim`.
    mean: [f32; RAW],
    /// W, row j = j-th component; zero outside `dim × raw_dim`.
    components: [[f32; RAW]; D],
    /// Active input dimension.
    raw_dim: u32,
    /// Active output dimension.
    dim: u32,
}

impl<const RAW: usize, const D: usize> Pca<RAW, D> {
    /// Builds the projection from slices: `raw_dim = mean.len()`, `components_row_major` holds
    /// the `dim` rows of W one after the other (length `dim * raw_dim`).
    ///
    /// # Errors
    /// - [`ModelError::Empty`] if `raw_dim` or `dim` is zero;
    /// - [`ModelError::DimensionTooLarge`] if `raw_dim > RAW`, `dim > D` or `dim > raw_dim`;
    /// - [`ModelError::LengthMismatch`] if the components have the wrong length;
    /// - [`ModelError::NonFinite`] for any NaN/∞ entry;
    /// - [`ModelError::OutOfRange`] for an entry of magnitude above
    ///   [`super::MAX_PARAMETER_MAGNITUDE`];
    /// - [`ModelError::NotOrthonormal`] unless the rows of W are orthonormal directions (any
    ///   positive lengths, so a whitened PCA is accepted; see [`ORTHONORMALITY_TOLERANCE`]).
    pub fn new(mean: &[f32], components_row_major: &[f32], dim: usize) -> Result<Self, ModelError> {
        const {
            assert!(
                RAW > 0 && D > 0 && D <= RAW && RAW <= u32::MAX as usize,
                "Pca needs 0 < D <= RAW"
            )
        };
        let raw_dim = mean.len();
        Self::check_sizes(raw_dim, dim)?;
        if dim.checked_mul(raw_dim) != Some(components_row_major.len()) {
            return Err(ModelError::LengthMismatch);
        }
        let mut m = [0.0f32; RAW];
        for (dst, &src) in m.iter_mut().zip(mean) {
            *dst = src;
        }
        let mut w = [[0.0f32; RAW]; D];
        for (row, chunk) in w.iter_mut().zip(components_row_major.chunks_exact(raw_dim)) {
            for (dst, &src) in row.iter_mut().zip(chunk) {
                *dst = src;
            }
        }
        Self::build(m, w, raw_dim, dim)
    }

    /// Builds the projection from fixed-size arrays with explicit active sizes; only the
    /// leading `raw_dim` entries of `mean` and the leading `dim × raw_dim` block of
    /// `components` are read (the rest is stored as zero). Used by the codec.
    ///
    /// # Errors
    /// As for [`Pca::new`], except that there are no lengths to mismatch.
    pub fn from_arrays(
        mean: &[f32; RAW],
        components: &[[f32; RAW]; D],
        raw_dim: usize,
        dim: usize,
    ) -> Result<Self, ModelError> {
        const {
            assert!(
                RAW > 0 && D > 0 && D <= RAW && RAW <= u32::MAX as usize,
                "Pca needs 0 < D <= RAW"
            )
        };
        Self::check_sizes(raw_dim, dim)?;
        let mut m = [0.0f32; RAW];
        for (dst, &src) in m.iter_mut().zip(mean).take(raw_dim) {
            *dst = src;
        }
        let mut w = [[0.0f32; RAW]; D];
        for (dst_row, src_row) in w.iter_mut().zip(components).take(dim) {
            for (dst, &src) in dst_row.iter_mut().zip(src_row).take(raw_dim) {
                *dst = src;
            }
        }
        Self::build(m, w, raw_dim, dim)
    }

    /// Checks a raw dimension and a reduced dimension against the capacities `RAW` and `D`
    /// (both at least 1, `dim ≤ raw_dim`), as every constructor does.
    pub fn check_sizes(raw_dim: usize, dim: usize) -> Result<(), ModelError> {
        if raw_dim == 0 || dim == 0 {
            return Err(ModelError::Empty);
        }
        if raw_dim > RAW || dim > D || dim > raw_dim {
            return Err(ModelError::DimensionTooLarge);
        }
        Ok(())
    }

    fn build(
        mean: [f32; RAW],
        components: [[f32; RAW]; D],
        raw_dim: usize,
        dim: usize,
    ) -> Result<Self, ModelError> {
        let finite = mean.iter().all(|x| x.is_finite())
            && components.iter().flatten().all(|x| x.is_finite());
        if !finite {
            return Err(ModelError::NonFinite);
        }
        let in_range = mean.iter().all(|&x| within_magnitude(x))
            && components.iter().flatten().all(|&x| within_magnitude(x));
        if !in_range {
            return Err(ModelError::OutOfRange);
        }
        check_orthonormal_rows::<D, _>(dim, |i| {
            components
                .get(i)
                .into_iter()
                .flat_map(move |row| row.iter().take(raw_dim))
                .copied()
        })?;
        Ok(Self {
            mean,
            components,
            raw_dim: raw_dim as u32,
            dim: dim as u32,
        })
    }

    /// Active input (raw spectrum) dimension.
    pub fn raw_dim(&self) -> usize {
        self.raw_dim as usize
    }

    /// Active output (model space) dimension.
    pub fn dim(&self) -> usize {
        self.dim as usize
    }

    /// The mean m, first `raw_dim` entries.
    pub fn mean(&self) -> &[f32] {
        prefix(&self.mean, self.raw_dim())
    }

    /// The full component storage; only the leading `dim × raw_dim` block is meaningful.
    pub fn components(&self) -> &[[f32; RAW]; D] {
        &self.components
    }

    /// y = W (x − m) over the active sizes; `out[dim..]` is set to zero and `x[raw_dim..]` is
    /// ignored. O(dim · raw_dim). NaN in `x` propagates into `out`.
    pub fn project(&self, x: &[f32; RAW], out: &mut [f32; D]) {
        self.project_prefix(x, out);
    }

    /// The projection over `x[..raw_dim]`; callers pass at least `raw_dim` entries.
    fn project_prefix(&self, x: &[f32], out: &mut [f32; D]) {
        let raw_dim = self.raw_dim();
        *out = [0.0; D];
        for (o, row) in out.iter_mut().zip(&self.components).take(self.dim()) {
            // Centre inside the loop: no RAW-sized scratch on the stack, and no cancellation
            // from expanding W x − W m.
            *o = row
                .iter()
                .zip(x)
                .zip(&self.mean)
                .take(raw_dim)
                .map(|((&w, &xi), &mi)| w * (xi - mi))
                .sum();
        }
    }

    /// [`Pca::project`] for data from outside: `x` must have length exactly `raw_dim` and be
    /// finite, and the projection must be finite (huge inputs can overflow).
    ///
    /// # Errors
    /// [`ModelError::LengthMismatch`] or [`ModelError::NonFinite`].
    pub fn project_checked(&self, x: &[f32]) -> Result<[f32; D], ModelError> {
        if x.len() != self.raw_dim() {
            return Err(ModelError::LengthMismatch);
        }
        if !x.iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite);
        }
        let mut out = [0.0f32; D];
        self.project_prefix(x, &mut out);
        if !out.iter().all(|v| v.is_finite()) {
            return Err(ModelError::NonFinite);
        }
        Ok(out)
    }
}

/// Σ aₖ bₖ, accumulated in order in `f32` (so that every caller that feeds the same values gets
/// the same bits: the two Cuprite decoders must refuse exactly the same projections).
fn ordered_dot(a: impl Iterator<Item = f32>, b: impl Iterator<Item = f32>) -> f32 {
    let mut s = 0.0f32;
    for (x, y) in a.zip(b) {
        s += x * y;
    }
    s
}

/// Checks that the `dim ≤ D` rows produced by `row(i)` (each a finite iterator over one row of
/// W, entries already checked finite and within [`super::MAX_PARAMETER_MAGNITUDE`]) are
/// orthonormal directions: every ‖wᵢ‖² positive and normal, and
/// |⟨wᵢ, wⱼ⟩| ≤ [`ORTHONORMALITY_TOLERANCE`] · ‖wᵢ‖ ‖wⱼ‖ for i ≠ j.
///
/// Takes the rows as iterators so that the firmware's streaming decoder can feed them straight
/// from the payload bytes without holding the projection; O(dim² · raw_dim), once per model.
///
/// # Errors
/// [`ModelError::NotOrthonormal`].
pub fn check_orthonormal_rows<const D: usize, I: Iterator<Item = f32>>(
    dim: usize,
    row: impl Fn(usize) -> I,
) -> Result<(), ModelError> {
    let mut norms = [0.0f32; D];
    for (i, ni) in norms.iter_mut().enumerate().take(dim) {
        let n2 = ordered_dot(row(i), row(i));
        // Entries are at most 1e6, so n2 ≤ raw_dim · 1e12 cannot overflow; zero or subnormal
        // is a row with no usable direction.
        if !n2.is_normal() {
            return Err(ModelError::NotOrthonormal);
        }
        *ni = libm::sqrtf(n2);
    }
    for (i, &ni) in norms.iter().enumerate().take(dim) {
        for (j, &nj) in norms.iter().enumerate().take(i) {
            let d = ordered_dot(row(i), row(j));
            if d.is_nan() || d.abs() > ORTHONORMALITY_TOLERANCE * ni * nj {
                return Err(ModelError::NotOrthonormal);
            }
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn projects_onto_components() {
        // raw_dim 3, dim 2: W = [[1, 0, 0], [0, 0.6, 0.8]], m = (1, 1, 1).
        let p: Pca<4, 2> = Pca::new(&[1.0, 1.0, 1.0], &[1.0, 0.0, 0.0, 0.0, 0.6, 0.8], 2).unwrap();
        let mut out = [9.0; 2];
        p.project(&[3.0, 2.0, 3.0, 1e30], &mut out);
        assert_eq!(out[0], 2.0);
        assert!((out[1] - (0.6 + 1.6)).abs() < 1e-6);
        assert_eq!(p.project_checked(&[3.0, 2.0, 3.0]).unwrap(), out);
        assert_eq!(p.raw_dim(), 3);
        assert_eq!(p.dim(), 2);
        assert_eq!(p.mean(), &[1.0, 1.0, 1.0]);
    }

    #[test]
    fn dim_one_pads_output() {
        let p: Pca<3, 3> = Pca::new(&[0.0, 0.0], &[1.0, 1.0], 1).unwrap();
        let mut out = [9.0; 3];
        p.project(&[1.0, 2.0, 5.0], &mut out);
        assert_eq!(out, [3.0, 0.0, 0.0]);
    }

    #[test]
    fn rejects_bad_input() {
        type P = Pca<3, 2>;
        assert_eq!(P::new(&[], &[], 0), Err(ModelError::Empty));
        assert_eq!(P::new(&[0.0], &[], 0), Err(ModelError::Empty));
        assert_eq!(
            P::new(&[0.0; 4], &[0.0; 4], 1),
            Err(ModelError::DimensionTooLarge)
        );
        assert_eq!(
            P::new(&[0.0; 3], &[0.0; 9], 3),
            Err(ModelError::DimensionTooLarge)
        );
        assert_eq!(
            P::new(&[0.0], &[0.0; 2], 2),
            Err(ModelError::DimensionTooLarge)
        );
        assert_eq!(
            P::new(&[0.0; 2], &[0.0; 3], 1),
            Err(ModelError::LengthMismatch)
        );
        assert_eq!(
            P::new(&[0.0, f32::NAN], &[0.0; 2], 1),
            Err(ModelError::NonFinite)
        );
        let p = P::new(&[0.0; 2], &[1.0, 0.0], 1).unwrap();
        assert_eq!(p.project_checked(&[1.0]), Err(ModelError::LengthMismatch));
        assert_eq!(
            p.project_checked(&[1.0, f32::NAN]),
            Err(ModelError::NonFinite)
        );
        // Entries at the bound, a finite input far beyond it: the projection overflows.
        let big = P::new(&[0.0; 2], &[1e6, 1e6], 1).unwrap();
        assert_eq!(
            big.project_checked(&[3e38, 3e38]),
            Err(ModelError::NonFinite)
        );
    }

    #[test]
    fn rejects_out_of_range_and_non_orthonormal_projections() {
        type P = Pca<3, 2>;
        let eye = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        assert!(P::new(&[1e6, -1e6, 0.5], &eye, 2).is_ok());
        assert_eq!(
            P::new(&[0.0, 1.5e6, 0.0], &eye, 2),
            Err(ModelError::OutOfRange)
        );
        assert_eq!(
            P::new(&[0.0; 3], &[1.0, 0.0, -2e6, 0.0, 1.0, 0.0], 2),
            Err(ModelError::OutOfRange)
        );
        // Non-finite before out of range.
        assert_eq!(
            P::new(&[f32::INFINITY, 2e6, 0.0], &eye, 2),
            Err(ModelError::NonFinite)
        );
        // Orthogonal rows of any positive length (whitening) are accepted...
        assert!(P::new(&[0.0; 3], &[0.01, 0.0, 0.0, 0.0, 300.0, 0.0], 2).is_ok());
        assert!(P::new(&[0.0; 3], &[0.6, 0.8, 0.0, -8.0, 6.0, 0.0], 2).is_ok());
        // ...a zero row, parallel rows or a sheared row are not.
        for rows in [
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            [1e-30, 0.0, 0.0, 0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0, 2.0, 0.0, 0.0],
            [1.0, 0.0, 0.0, 0.5, 1.0, 0.0],
            [1.0, 0.0, 0.0, 0.002, 1.0, 0.0],
        ] {
            assert_eq!(
                P::new(&[0.0; 3], &rows, 2),
                Err(ModelError::NotOrthonormal),
                "{rows:?}"
            );
        }
        // Just inside the tolerance.
        assert!(P::new(&[0.0; 3], &[1.0, 0.0, 0.0, 0.0005, 1.0, 0.0], 2).is_ok());
        // A single row needs only a length.
        assert_eq!(
            Pca::<3, 1>::new(&[0.0; 3], &[0.0; 3], 1),
            Err(ModelError::NotOrthonormal)
        );
    }

    #[test]
    fn from_arrays_matches_new() {
        let a: Pca<3, 2> = Pca::new(&[1.0, 2.0], &[1.0, 0.0], 1).unwrap();
        let b = Pca::from_arrays(&[1.0, 2.0, 7.0], &[[1.0, 0.0, 7.0], [7.0; 3]], 2, 1).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn the_orthonormality_tolerance_scales_with_both_row_norms() {
        // Rows of norm 10 and 20 whose inner product is half the scaled tolerance: accepted;
        // twice it: refused.
        let tol = crate::model::ORTHONORMALITY_TOLERANCE;
        for (dot, ok) in [(0.5f32, true), (2.0, false)] {
            let off = dot * tol * 20.0;
            let rows = [[10.0f32, 0.0], [off, 20.0]];
            let got = check_orthonormal_rows::<2, _>(2, |i| rows[i].iter().copied());
            assert_eq!(got.is_ok(), ok, "inner product {dot} × the tolerance");
        }
    }
}
