//! Integrity seals: how the agent notices that its memory changed behind its back.
//!
//! Flight RAM takes single-event upsets. Between two of its operations the agent's belief,
//! generator and configuration, and the scenario's tables the agent plans with, must not change;
//! the agent therefore *seals* them at the end of every operation that changes them and checks
//! the seal at the start of the next one ([`crate::agent::Agent::decide`] and
//! [`crate::agent::Agent::observe`]), at the end of the search and of the update (what they read
//! must not have changed while they ran; they work on copies of the generator, the configuration
//! and the budget), inside the update, whose passes check the belief as they read it
//! ([`crate::belief::Belief::update_sealed`]), and before and after a checkpoint is written
//! ([`crate::agent::Agent::save_checked`]). A mismatch is reported as
//! [`crate::agent::AgentError::Corrupted`] before any of the damaged data is used; the caller
//! then restores its last checkpoint (and rebuilds the scenario's tables from their source when
//! those were hit) and repeats the step, which gives exactly the decision the undamaged agent
//! would have made (see `docs/integration.md`).
//!
//! A [`Seal`] is a Fletcher-style pair of 32-bit running sums over 32-bit words: a flip of any
//! single bit changes the first sum, so every single-bit upset of the sealed data is detected,
//! at about three instructions per word (a CRC-32 costs several times that on a Cortex-M4F
//! without a CRC unit). It is a detector of accidental change, not of deliberate tampering.
//!
//! What is sealed: the belief's weights (or marginals) and, through
//! [`crate::problem::Problem::seal_state`], its states; the generator; the search
//! configuration, the budget and the step count; and, through
//! [`crate::problem::Problem::seal_tables`], the scenario's tables. The search tree is not: it
//! is rebuilt at every decision, so an upset in it between decisions is overwritten before it is
//! read; one during a decision can change only that decision, whose action is checked against
//! the scenario's legal actions before it is returned.

/// A running Fletcher-style checksum over 32-bit words.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Seal {
    sum: u32,
    sum_of_sums: u32,
}

impl Seal {
    /// An empty seal.
    pub const fn new() -> Self {
        Self {
            sum: 0,
            sum_of_sums: 0,
        }
    }

    /// Folds in one word.
    #[inline]
    pub fn u32(&mut self, w: u32) {
        self.sum = self.sum.wrapping_add(w);
        self.sum_of_sums = self.sum_of_sums.wrapping_add(self.sum);
    }

    /// Folds in a 64-bit value as two words.
    #[inline]
    pub fn u64(&mut self, w: u64) {
        self.u32(w as u32);
        self.u32((w >> 32) as u32);
    }

    /// Folds in the bit pattern of a float (so that a NaN is sealed like any other value).
    #[inline]
    pub fn f32(&mut self, x: f32) {
        self.u32(x.to_bits());
    }

    /// Folds in a slice of floats.
    #[inline]
    pub fn f32s(&mut self, xs: &[f32]) {
        for &x in xs {
            self.f32(x);
        }
    }

    /// Folds in a slice of words.
    #[inline]
    pub fn u32s(&mut self, ws: &[u32]) {
        for &w in ws {
            self.u32(w);
        }
    }

    /// Folds in bytes, four to a word (the last word zero-padded), and their count.
    pub fn bytes(&mut self, bs: &[u8]) {
        let mut chunks = bs.chunks_exact(4);
        for c in &mut chunks {
            if let &[a, b, c, d] = c {
                self.u32(u32::from_le_bytes([a, b, c, d]));
            }
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut w = [0u8; 4];
            for (d, s) in w.iter_mut().zip(rest) {
                *d = *s;
            }
            self.u32(u32::from_le_bytes(w));
        }
        self.u32(bs.len() as u32);
    }

    /// The seal's value.
    pub const fn value(&self) -> u64 {
        ((self.sum_of_sums as u64) << 32) | self.sum as u64
    }
}

/// What an integrity check found damaged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Corruption {
    /// The belief (weights, marginals or states) changed since it was sealed.
    Belief,
    /// The belief holds a non-finite or negative weight, or weights that do not sum to one:
    /// it was damaged during an update, before it could be sealed.
    NonFinite,
    /// The generator, the search configuration, the budget or the step count changed.
    Control,
    /// The scenario's tables changed since the mission started.
    Tables,
}

impl core::fmt::Display for Corruption {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Belief => "the belief changed since it was sealed",
            Self::NonFinite => "the belief holds non-finite or unnormalised weights",
            Self::Control => "the generator, configuration or step count changed",
            Self::Tables => "the scenario's tables changed",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_single_bit_flip_of_a_block_changes_the_seal() {
        let words: [u32; 37] = core::array::from_fn(|i| (i as u32).wrapping_mul(0x9E37_79B9));
        let seal = |ws: &[u32]| {
            let mut s = Seal::new();
            s.u32s(ws);
            s.value()
        };
        let clean = seal(&words);
        for i in 0..words.len() {
            for b in 0..32 {
                let mut w = words;
                w[i] ^= 1 << b;
                assert_ne!(seal(&w), clean, "flip of bit {b} of word {i} went unseen");
            }
        }
    }

    #[test]
    fn a_float_slice_seals_every_bit_of_every_element() {
        let xs = [0.25f32, -3.5, 1.0e-3, f32::NAN];
        let seal = |v: &[f32]| {
            let mut s = Seal::new();
            s.f32s(v);
            s.value()
        };
        // The same as folding each float's bit pattern as a word, in order.
        let mut by_words = Seal::new();
        for x in xs {
            by_words.u32(x.to_bits());
        }
        assert_eq!(seal(&xs), by_words.value());
        assert_ne!(
            seal(&xs),
            Seal::new().value(),
            "a slice left the seal unchanged"
        );
        for i in 0..xs.len() {
            for b in 0..32 {
                let mut v = xs;
                v[i] = f32::from_bits(v[i].to_bits() ^ (1 << b));
                assert_ne!(
                    seal(&v),
                    seal(&xs),
                    "flip of bit {b} of float {i} went unseen"
                );
            }
        }
    }

    #[test]
    fn swapping_two_words_changes_the_seal() {
        let mut a = Seal::new();
        a.u32s(&[1, 2, 3]);
        let mut b = Seal::new();
        b.u32s(&[2, 1, 3]);
        assert_ne!(a.value(), b.value());
    }

    #[test]
    fn bytes_seal_their_length_and_every_bit() {
        let data = [0x5Au8; 7];
        let seal = |d: &[u8]| {
            let mut s = Seal::new();
            s.bytes(d);
            s.value()
        };
        assert_ne!(
            seal(&data[..6]),
            seal(&[0x5A, 0x5A, 0x5A, 0x5A, 0x5A, 0x5A, 0])
        );
        for i in 0..7 {
            for b in 0..8 {
                let mut d = data;
                d[i] ^= 1 << b;
                assert_ne!(seal(&d), seal(&data));
            }
        }
    }

    #[test]
    fn a_u64_is_its_low_word_then_its_high_word() {
        let w = 0x0123_4567_89AB_CDEFu64;
        let (mut a, mut b) = (Seal::new(), Seal::new());
        a.u64(w);
        b.u32(0x89AB_CDEF);
        b.u32(0x0123_4567);
        assert_eq!(a.value(), b.value());
        let mut c = Seal::new();
        c.u64(w ^ (1 << 40));
        assert_ne!(c.value(), a.value());
        assert_ne!(a.value(), Seal::new().value());
    }

    #[test]
    fn every_corruption_says_what_was_damaged() {
        extern crate std;
        use std::string::ToString;
        let all = [
            Corruption::Belief,
            Corruption::NonFinite,
            Corruption::Control,
            Corruption::Tables,
        ];
        let texts: std::vec::Vec<std::string::String> =
            all.iter().map(ToString::to_string).collect();
        for (i, t) in texts.iter().enumerate() {
            assert!(t.len() > 10, "{:?}: {t:?}", all[i]);
            assert!(!texts[..i].contains(t), "two corruptions read {t:?}");
        }
    }
}
