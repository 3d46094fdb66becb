//! Random numbers for the planners and the scenarios.
//!
//! The core never owns a global generator: every function that needs randomness takes a
//! `&mut R where R: RngCore` from the caller, so the same seed gives the same result on every
//! target. [`Rng`] is the generator the project uses everywhere (xoshiro128++, 32-bit state words,
//! fast on Cortex-M4F and RISC-V), and the helpers below turn raw `u32`s into the few
//! distributions the planners need, with the same arithmetic on every target.

use rand_core::{RngCore, SeedableRng};

/// The project's random-number generator: xoshiro128++ (128-bit state, 16 bytes).
pub type Rng = rand_xoshiro::Xoshiro128PlusPlus;

/// Builds the project generator from a 64-bit seed (SplitMix64 expansion, as `rand` does).
pub fn rng_from_seed(seed: u64) -> Rng {
    Rng::seed_from_u64(seed)
}

/// Derives an independent stream for trial `index` of a run seeded with `seed`.
///
/// Used by the host so that trial `i` sees the same numbers whatever thread runs it.
pub fn stream_seed(seed: u64, index: u64) -> u64 {
    // SplitMix64 finaliser over (seed, index): well mixed and cheap.
    let mut z = seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform `f32` in `[0, 1)` with 24 random bits.
pub fn uniform01<R: RngCore + ?Sized>(rng: &mut R) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A uniform `f32` in `(0, 1]`, safe to pass to `ln`.
pub fn uniform01_open<R: RngCore + ?Sized>(rng: &mut R) -> f32 {
    ((rng.next_u32() >> 8) as f32 + 1.0) * (1.0 / 16_777_216.0)
}

/// A uniform integer in `0..n` (returns 0 when `n == 0`).
///
/// Lemire's multiply-shift without rejection: the bias is below 2⁻³² · n, far under anything a
/// planner with a few dozen actions can notice, and the cost is one multiply on every target.
pub fn below<R: RngCore + ?Sized>(rng: &mut R, n: usize) -> usize {
    if n == 0 {
        return 0;
    }
    ((u64::from(rng.next_u32()) * n as u64) >> 32) as usize
}

/// A standard normal deviate (Box–Muller, one of the pair; `libm` math, identical on every target).
pub fn standard_normal<R: RngCore + ?Sized>(rng: &mut R) -> f32 {
    let u1 = uniform01_open(rng);
    let u2 = uniform01(rng);
    let r = libm::sqrtf(-2.0 * libm::logf(u1));
    r * libm::cosf(2.0 * core::f32::consts::PI * u2)
}

/// Bernoulli draw with probability `p` (clamped to `[0, 1]`).
pub fn bernoulli<R: RngCore + ?Sized>(rng: &mut R, p: f32) -> bool {
    uniform01(rng) < p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_is_in_range_and_below_is_bounded() {
        let mut rng = rng_from_seed(7);
        for _ in 0..10_000 {
            let u = uniform01(&mut rng);
            assert!((0.0..1.0).contains(&u));
            let v = uniform01_open(&mut rng);
            assert!(v > 0.0 && v <= 1.0);
            assert!(below(&mut rng, 13) < 13);
        }
        assert_eq!(below(&mut rng, 0), 0);
    }

    #[test]
    fn normal_has_unit_moments() {
        let mut rng = rng_from_seed(11);
        let n = 50_000;
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let x = f64::from(standard_normal(&mut rng));
            s += x;
            s2 += x * x;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.02, "mean {mean}");
        assert!((var - 1.0).abs() < 0.03, "var {var}");
    }

    #[test]
    fn streams_differ_and_repeat() {
        assert_eq!(stream_seed(1, 2), stream_seed(1, 2));
        assert_ne!(stream_seed(1, 2), stream_seed(1, 3));
        assert_ne!(stream_seed(1, 2), stream_seed(2, 2));
    }
}
