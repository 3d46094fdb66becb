//! Random numbers for the planners and the scenarios.
//!
//! The core never owns a global generator: every function that needs randomness takes a
//! `&mut R where R: RngCore` from the caller, so the same seed gives the same result on every
//! target. [`Rng`] is the generator the project uses everywhere (xoshiro128++, 32-bit state words,
//! fast on Cortex-M4F and RISC-V), and the helpers below turn raw `u32`s into the few
//! distributions the planners need, with the same arithmetic on every target.

use rand_core::{RngCore, SeedableRng};

/// The project's random-number generator: xoshiro128++ (Blackman and Vigna), 128-bit state.
///
/// The project's own implementation rather than `rand_xoshiro`'s, for two reasons a flight core
/// has: its state is read and written through a documented accessor ([`Rng::to_bytes`],
/// [`Rng::from_bytes`]) for checkpoints, and it has a `const` all-zero placeholder
/// ([`Rng::UNSEEDED`]) so that an agent holding it can live in a zero-initialised `static`.
/// `rand_xoshiro` has neither: its state is reachable only through its `serde` feature, whose
/// `serde` dependency keeps serde's default `std` feature, so that with it the crate does not
/// build for `thumbv7em-none-eabihf` at all (measured for 0.7.0 and 0.8.2; CI re-checks the
/// locked version with `.ci/xoshiro-probe`), and none of its constructors is `const`. Its
/// output stream, its `seed_from_u64` (SplitMix64 expansion) and its `from_seed` are identical,
/// bit for bit, to `rand_xoshiro::Xoshiro128PlusPlus` 0.7 (a test pins this).
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct Rng {
    s: [u32; 4],
}

impl Rng {
    /// The all-zero placeholder of an agent that has not been seeded yet. xoshiro128++ never
    /// leaves the zero state (it would emit zeros forever), so every constructor from outside
    /// data refuses it; the agent replaces it before drawing.
    pub const UNSEEDED: Self = Self { s: [0; 4] };

    /// The 16 state bytes: the four state words, little-endian. Exactly what
    /// [`Rng::from_bytes`] takes back.
    pub const fn to_bytes(&self) -> [u8; 16] {
        let mut out = [0u8; 16];
        let mut i = 0;
        while i < 4 {
            let w = self.s[i].to_le_bytes();
            out[4 * i] = w[0];
            out[4 * i + 1] = w[1];
            out[4 * i + 2] = w[2];
            out[4 * i + 3] = w[3];
            i += 1;
        }
        out
    }

    /// The generator with the given state bytes, or `None` for the all-zero state (which
    /// xoshiro128++ cannot leave, and which `from_seed` would silently replace).
    pub const fn from_bytes(bytes: [u8; 16]) -> Option<Self> {
        let mut s = [0u32; 4];
        let mut i = 0;
        while i < 4 {
            s[i] = u32::from_le_bytes([
                bytes[4 * i],
                bytes[4 * i + 1],
                bytes[4 * i + 2],
                bytes[4 * i + 3],
            ]);
            i += 1;
        }
        if s[0] == 0 && s[1] == 0 && s[2] == 0 && s[3] == 0 {
            None
        } else {
            Some(Self { s })
        }
    }

    /// Whether this is the unseeded placeholder.
    pub const fn is_unseeded(&self) -> bool {
        self.s[0] == 0 && self.s[1] == 0 && self.s[2] == 0 && self.s[3] == 0
    }
}

impl RngCore for Rng {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(7).wrapping_add(s[0]);
        let t = s[1] << 9;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(11);
        result
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        rand_core::impls::next_u64_via_u32(self)
    }

    fn fill_bytes(&mut self, dst: &mut [u8]) {
        rand_core::impls::fill_bytes_via_next(self, dst);
    }
}

impl SeedableRng for Rng {
    type Seed = [u8; 16];

    /// The state words from `seed` (little-endian); the all-zero seed, which xoshiro128++ cannot
    /// use, is replaced by `seed_from_u64(0)`, as `rand_xoshiro` does.
    fn from_seed(seed: [u8; 16]) -> Self {
        match Self::from_bytes(seed) {
            Some(r) => r,
            None => Self::seed_from_u64(0),
        }
    }

    /// SplitMix64 expansion of `state` into the 16 seed bytes, as `rand_xoshiro` does.
    fn seed_from_u64(mut state: u64) -> Self {
        let mut seed = [0u8; 16];
        for chunk in seed.chunks_exact_mut(8) {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            chunk.copy_from_slice(&(z ^ (z >> 31)).to_le_bytes());
        }
        // SplitMix64 never yields two zero words in a row from consecutive states, but fall back
        // the way `from_seed` does rather than rely on it.
        Self::from_bytes(seed).unwrap_or(Self {
            s: [0x9E37_79B9, 0x7F4A_7C15, 0xBF58_476D, 0x1CE4_E5B9],
        })
    }
}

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

/// The (world, agent) seeds of trial `index` of a run seeded with `seed`: the simulated world
/// (truth, transitions, observations) and the agent (planning and filtering) draw from two
/// independent streams, so that a trial's trajectory does not depend on which thread ran it,
/// and the host studies and the firmware derive them the same way.
pub fn trial_seeds(seed: u64, index: u64) -> (u64, u64) {
    let base = stream_seed(seed, index);
    (stream_seed(base, 1), stream_seed(base, 2))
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
#[allow(clippy::unwrap_used)]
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
    fn the_stream_is_rand_xoshiro_s_bit_for_bit() {
        use rand_xoshiro::Xoshiro128PlusPlus as Reference;
        for seed in [0u64, 1, 7, 42, u64::MAX, 0x5348_4D43] {
            let mut ours = rng_from_seed(seed);
            let mut theirs = Reference::seed_from_u64(seed);
            for _ in 0..1000 {
                assert_eq!(ours.next_u32(), theirs.next_u32());
            }
            assert_eq!(ours.next_u64(), theirs.next_u64());
            let (mut a, mut b) = ([0u8; 13], [0u8; 13]);
            ours.fill_bytes(&mut a);
            theirs.fill_bytes(&mut b);
            assert_eq!(a, b);
        }
        let seed = [3u8; 16];
        let (mut ours, mut theirs) = (Rng::from_seed(seed), Reference::from_seed(seed));
        assert_eq!(ours.next_u32(), theirs.next_u32());
        let (mut ours, mut theirs) = (Rng::from_seed([0; 16]), Reference::from_seed([0; 16]));
        assert_eq!(ours.next_u64(), theirs.next_u64());
    }

    #[test]
    fn state_bytes_roundtrip_and_continue_the_stream() {
        for seed in 0..200u64 {
            let mut g = rng_from_seed(seed);
            for _ in 0..seed {
                g.next_u32();
            }
            let mut h = Rng::from_bytes(g.to_bytes()).unwrap();
            assert_eq!(h, g);
            for _ in 0..16 {
                assert_eq!(h.next_u32(), g.next_u32());
            }
        }
        assert_eq!(Rng::from_bytes([0; 16]), None);
        assert!(Rng::UNSEEDED.is_unseeded());
        assert!(!rng_from_seed(0).is_unseeded());
    }

    #[test]
    fn streams_differ_and_repeat() {
        assert_eq!(stream_seed(1, 2), stream_seed(1, 2));
        assert_ne!(stream_seed(1, 2), stream_seed(1, 3));
        assert_ne!(stream_seed(1, 2), stream_seed(2, 2));
    }

    #[test]
    fn the_stream_seed_is_splitmix64_s_output() {
        // stream_seed(seed, i) = SplitMix64's output from the state (seed ^ i·φ) − φ, which
        // rand_xoshiro's SplitMix64 computes independently.
        use rand_xoshiro::SplitMix64;
        const PHI: u64 = 0x9E37_79B9_7F4A_7C15;
        for (seed, index) in [
            (0u64, 0u64),
            (1, 2),
            (7, 1),
            (u64::MAX, 3),
            (0x5348_4D43, 99),
        ] {
            let state = (seed ^ index.wrapping_mul(PHI)).wrapping_sub(PHI);
            let mut reference = SplitMix64::from_seed(state.to_le_bytes());
            assert_eq!(
                stream_seed(seed, index),
                reference.next_u64(),
                "{seed}, {index}"
            );
        }
    }

    #[test]
    fn trial_seeds_are_two_streams_of_the_trials_own_stream() {
        for (seed, index) in [(1u64, 0u64), (1, 1), (9, 200)] {
            let base = stream_seed(seed, index);
            let (world, agent) = trial_seeds(seed, index);
            assert_eq!(world, stream_seed(base, 1));
            assert_eq!(agent, stream_seed(base, 2));
            assert_ne!(world, agent);
        }
    }

    #[test]
    fn a_state_with_some_zero_words_is_a_state() {
        let mut bytes = [0u8; 16];
        bytes[12] = 1;
        let g = Rng::from_bytes(bytes).unwrap();
        assert_eq!(g.to_bytes(), bytes);
        assert!(!g.is_unseeded());
    }

    #[test]
    fn bernoulli_is_true_with_probability_p() {
        let mut rng = rng_from_seed(5);
        let hits = (0..10_000).filter(|_| bernoulli(&mut rng, 0.1)).count();
        assert!((850..1150).contains(&hits), "{hits}");
        assert!(!(0..100).any(|_| bernoulli(&mut rng, 0.0)));
        assert!((0..100).all(|_| bernoulli(&mut rng, 1.0)));
    }

    #[test]
    fn the_open_uniform_is_in_zero_one_closed_at_one() {
        use crate::test_problems::Fixed;
        assert_eq!(uniform01_open(&mut Fixed(0)), 1.0 / 16_777_216.0);
        assert_eq!(uniform01_open(&mut Fixed(u32::MAX)), 1.0);
        assert_eq!(uniform01(&mut Fixed(0)), 0.0);
        assert_eq!(uniform01(&mut Fixed(u32::MAX)), 1.0 - 1.0 / 16_777_216.0);
    }
}
