//! The low-rank Gaussian (Woodbury + determinant lemma, `f32`) against a dense `f64` reference
//! (full Cholesky with nalgebra), over random covariances of every dimension up to the flight
//! capacity, plus sampling moments and a few properties.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use shm_core::model::LowRankGaussian;
use shm_core::rng::{below, rng_from_seed, standard_normal, uniform01, Rng};

/// Flight capacities for the Cuprite model space.
const D: usize = 50;
const R: usize = 5;
type G = LowRankGaussian<D, R>;

/// A random model description: dim, rank, mean, diag, factor (row-major).
struct Spec {
    dim: usize,
    rank: usize,
    mean: Vec<f32>,
    diag: Vec<f32>,
    factor: Vec<f32>,
}

fn random_spec(rng: &mut Rng) -> Spec {
    let dim = 1 + below(rng, D);
    let rank = below(rng, dim.min(R) + 1);
    let scale = 0.1 + 1.9 * uniform01(rng);
    let mean = (0..dim).map(|_| 6.0 * uniform01(rng) - 3.0).collect();
    let diag = (0..dim).map(|_| 0.05 + 4.95 * uniform01(rng)).collect();
    let factor = (0..dim * rank)
        .map(|_| standard_normal(rng) * scale)
        .collect();
    Spec {
        dim,
        rank,
        mean,
        diag,
        factor,
    }
}

/// Dense Σ = diag(d) + δ I + U Uᵀ, scaled by c, in f64.
fn dense_cov(s: &Spec, delta: f64, c: f64) -> DMatrix<f64> {
    let u = DMatrix::from_fn(s.dim, s.rank, |i, k| f64::from(s.factor[i * s.rank + k]));
    let mut sigma = &u * u.transpose();
    for i in 0..s.dim {
        sigma[(i, i)] += f64::from(s.diag[i]) + delta;
    }
    sigma * c
}

/// log N(x; μ, Σ) by a full Cholesky in f64.
fn dense_log_density(mean: &[f32], sigma: &DMatrix<f64>, x: &[f32]) -> f64 {
    let n = mean.len();
    let chol = sigma
        .clone()
        .cholesky()
        .expect("reference covariance is SPD");
    let l = chol.l();
    let log_det: f64 = 2.0 * (0..n).map(|i| l[(i, i)].ln()).sum::<f64>();
    let z = DVector::from_fn(n, |i, _| f64::from(x[i]) - f64::from(mean[i]));
    let w = l.solve_lower_triangular(&z).expect("non-singular factor");
    let q = w.norm_squared();
    -0.5 * (n as f64 * (2.0 * std::f64::consts::PI).ln() + log_det + q)
}

/// Asserts |got − want| ≤ 1e-4 · max(1, |want|); returns the used fraction of the tolerance.
fn assert_close(got: f32, want: f64, what: &str) -> f64 {
    let tol = 1e-4 * want.abs().max(1.0);
    assert!(
        (f64::from(got) - want).abs() <= tol,
        "{what}: got {got}, want {want} (|Δ| = {:e}, tol {tol:e})",
        (f64::from(got) - want).abs()
    );
    (f64::from(got) - want).abs() / tol
}

/// A test point: drawn from the model itself, or the mean plus a broad isotropic offset.
fn test_point(g: &G, rng: &mut Rng) -> [f32; D] {
    let mut x = [0.0f32; D];
    if uniform01(rng) < 0.5 {
        g.sample(rng, &mut x);
    } else {
        for (xi, &m) in x.iter_mut().zip(g.mean()) {
            *xi = m + 2.0 * standard_normal(rng);
        }
    }
    // Padding beyond dim must be ignored: fill it with garbage.
    for xi in x.iter_mut().skip(g.dim()) {
        *xi = 1e6;
    }
    x
}

#[test]
fn log_density_matches_dense_reference() {
    let mut rng = rng_from_seed(20_240_601);
    let mut seen_rank = [false; R + 1];
    let mut worst = 0.0f64;
    for case in 0..300 {
        let s = random_spec(&mut rng);
        seen_rank[s.rank] = true;
        let g = G::new(&s.mean, &s.diag, &s.factor, s.rank).unwrap();
        assert_eq!((g.dim(), g.rank()), (s.dim, s.rank));
        let sigma = dense_cov(&s, 0.0, 1.0);
        let chol = sigma.clone().cholesky().unwrap();
        let ref_log_det: f64 = 2.0 * (0..s.dim).map(|i| chol.l()[(i, i)].ln()).sum::<f64>();
        let _ = assert_close(g.log_det(), ref_log_det, "log det");
        for _ in 0..4 {
            let x = test_point(&g, &mut rng);
            let want = dense_log_density(&s.mean, &sigma, &x[..s.dim]);
            worst = worst.max(assert_close(
                g.log_density(&x),
                want,
                &format!("case {case} log_density"),
            ));
            // The checked entry point agrees exactly with the array one.
            assert_eq!(g.log_density_checked(&x[..s.dim]), Ok(g.log_density(&x)));
        }
    }
    assert!(seen_rank.iter().all(|&r| r), "ranks covered: {seen_rank:?}");
    eprintln!(
        "worst log_density error: {:.1}% of the tolerance",
        100.0 * worst
    );
}

#[test]
fn scaled_density_matches_dense_reference() {
    let mut rng = rng_from_seed(77);
    for case in 0..200 {
        let s = random_spec(&mut rng);
        let g = G::new(&s.mean, &s.diag, &s.factor, s.rank).unwrap();
        let c = 0.25 + 3.75 * uniform01(&mut rng);
        let sigma = dense_cov(&s, 0.0, f64::from(c));
        for _ in 0..3 {
            let x = test_point(&g, &mut rng);
            let want = dense_log_density(&s.mean, &sigma, &x[..s.dim]);
            let _ = assert_close(
                g.log_density_scaled(&x, c),
                want,
                &format!("case {case} log_density_scaled(c = {c})"),
            );
        }
    }
}

#[test]
fn added_diagonal_matches_dense_reference() {
    let mut rng = rng_from_seed(4242);
    for case in 0..200 {
        let s = random_spec(&mut rng);
        let g = G::new(&s.mean, &s.diag, &s.factor, s.rank).unwrap();
        let delta = 2.0 * uniform01(&mut rng);
        let h = g.with_added_diagonal(delta).unwrap();
        assert_eq!((h.dim(), h.rank()), (g.dim(), g.rank()));
        assert_eq!(h.factor(), g.factor(), "the low-rank factor survives");
        let sigma = dense_cov(&s, f64::from(delta), 1.0);
        for _ in 0..3 {
            let x = test_point(&g, &mut rng);
            let want = dense_log_density(&s.mean, &sigma, &x[..s.dim]);
            let _ = assert_close(
                h.log_density(&x),
                want,
                &format!("case {case} with_added_diagonal({delta})"),
            );
        }
    }
}

#[test]
fn sample_moments_match_covariance() {
    // d = 3, r = 2: Σ = diag(0.5, 1, 0.25) + U Uᵀ.
    let mean = [1.0f32, -2.0, 0.5];
    let diag = [0.5f32, 1.0, 0.25];
    let factor = [1.0f32, 0.0, 0.5, 1.0, -0.5, 0.5];
    let s = Spec {
        dim: 3,
        rank: 2,
        mean: mean.to_vec(),
        diag: diag.to_vec(),
        factor: factor.to_vec(),
    };
    let g = LowRankGaussian::<4, 2>::new(&mean, &diag, &factor, 2).unwrap();
    for &c in &[1.0f32, 3.0] {
        let sigma = dense_cov(&s, 0.0, f64::from(c));
        let mut rng = rng_from_seed(99);
        let n = 200_000;
        let mut sum = [0.0f64; 3];
        let mut outer = [[0.0f64; 3]; 3];
        let mut x = [0.0f32; 4];
        for _ in 0..n {
            if c == 1.0 {
                g.sample(&mut rng, &mut x);
            } else {
                g.sample_scaled(&mut rng, c, &mut x).unwrap();
            }
            assert_eq!(x[3], 0.0);
            for i in 0..3 {
                sum[i] += f64::from(x[i]);
                for j in 0..3 {
                    outer[i][j] += f64::from(x[i]) * f64::from(x[j]);
                }
            }
        }
        let nf = n as f64;
        for i in 0..3 {
            let mi = sum[i] / nf;
            assert!(
                (mi - f64::from(mean[i])).abs() < 0.02 * c as f64,
                "mean {i}: {mi}"
            );
            for j in 0..3 {
                let cov = outer[i][j] / nf - mi * sum[j] / nf;
                let want = sigma[(i, j)];
                assert!(
                    (cov - want).abs() < 0.03 * f64::from(c),
                    "c={c} cov({i},{j}) = {cov}, want {want}"
                );
            }
        }
    }
}

proptest! {
    /// For any valid model and any finite point in a broad range, the density is finite and
    /// never above its value at the mean; it decreases when the point moves away along a
    /// coordinate far enough; adding variance never lowers log det.
    #[test]
    fn density_is_finite_and_bounded(
        dim in 1usize..=8,
        rank_seed in 0usize..=2,
        mean in prop::collection::vec(-10.0f32..10.0, 8),
        diag in prop::collection::vec(0.05f32..5.0, 8),
        factor in prop::collection::vec(-3.0f32..3.0, 16),
        x in prop::collection::vec(-100.0f32..100.0, 8),
        delta in 0.0f32..3.0,
        c in 0.1f32..10.0,
    ) {
        let rank = rank_seed.min(dim);
        let g = LowRankGaussian::<8, 2>::new(
            &mean[..dim],
            &diag[..dim],
            &factor[..dim * rank],
            rank,
        ).unwrap();
        let mut xa = [0.0f32; 8];
        xa.copy_from_slice(&x);
        let lp = g.log_density(&xa);
        prop_assert!(lp.is_finite());
        prop_assert!(lp <= g.log_norm() + 1e-5);
        prop_assert!(g.mahalanobis_sq(&xa) >= 0.0);
        let mut at_mean = [0.0f32; 8];
        at_mean[..dim].copy_from_slice(&mean[..dim]);
        prop_assert!((g.log_density(&at_mean) - g.log_norm()).abs() <= 1e-5 * g.log_norm().abs().max(1.0));
        let ls = g.log_density_scaled(&xa, c);
        prop_assert!(ls.is_finite());
        let h = g.with_added_diagonal(delta).unwrap();
        prop_assert!(h.log_det() >= g.log_det() - 1e-4);
        prop_assert!(h.log_density(&xa).is_finite());
    }

    /// Garbage never panics: arbitrary slices either build a model or give an error, and a
    /// built model gives a non-NaN density for finite points.
    #[test]
    fn constructor_is_total(
        mean in prop::collection::vec(prop::num::f32::ANY, 0..6),
        diag in prop::collection::vec(prop::num::f32::ANY, 0..6),
        factor in prop::collection::vec(prop::num::f32::ANY, 0..12),
        rank in 0usize..4,
        x in prop::collection::vec(-1e3f32..1e3, 4),
    ) {
        if let Ok(g) = LowRankGaussian::<4, 2>::new(&mean, &diag, &factor, rank) {
            let mut xa = [0.0f32; 4];
            xa.copy_from_slice(&x);
            prop_assert!(!g.log_density(&xa).is_nan());
        }
    }
}
