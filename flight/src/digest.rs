//! A deterministic digest of a belief.
//!
//! For a particle belief the bytes are, in order: the particle count as `u32` little-endian,
//! then for every particle its state in postcard encoding followed by its weight as the IEEE-754
//! bit pattern, `u32` little-endian. For a factored belief: the tag `FACT` (`u32` 0x5443_4146
//! little-endian), the observable state in postcard encoding, then every marginal probability,
//! factor by factor, as its bit pattern, `u32` little-endian. For a hierarchical belief: the tag `HIER` (`u32` 0x5245_4948 little-endian),
//! the observable state, then P(h | data) hypothesis by hypothesis and every conditional
//! marginal, hypothesis by hypothesis and factor by factor, each as its bit pattern. Postcard fixes the byte order and the integer encoding (varints), so the byte
//! string, and hence its CRC-32 (the IEEE polynomial of [`shm_core::codec::crc32`]), is the same
//! on every target whenever the belief is bit-identical.
#![forbid(unsafe_code)]

use postcard::ser_flavors::Flavor;
use serde::Serialize;
use shm_core::belief::{FactoredBelief, HierarchicalBelief, ParticleBelief};
pub use shm_core::codec::Crc32;
use shm_core::problem::ConstInit;

/// A postcard flavor that feeds the serialised bytes straight into a [`Crc32`]: no buffer.
struct CrcFlavor<'a>(&'a mut Crc32);

impl Flavor for CrcFlavor<'_> {
    type Output = ();

    fn try_push(&mut self, data: u8) -> postcard::Result<()> {
        self.0.push(data);
        Ok(())
    }

    fn try_extend(&mut self, data: &[u8]) -> postcard::Result<()> {
        self.0.extend(data);
        Ok(())
    }

    fn finalize(self) -> postcard::Result<()> {
        Ok(())
    }
}

/// Feeds the postcard encoding of `value` into `crc`. Returns `false` if serde refused the value
/// (never for the plain-data scenario states).
pub fn feed_postcard<T: Serialize + ?Sized>(crc: &mut Crc32, value: &T) -> bool {
    postcard::serialize_with_flavor::<T, _, ()>(value, CrcFlavor(crc)).is_ok()
}

/// A belief whose canonical bytes have a CRC-32 (see the module documentation).
pub trait BeliefDigest {
    /// CRC-32 of the belief's canonical bytes.
    fn digest(&self) -> u32;
}

impl<S: Serialize + ConstInit, const N: usize> BeliefDigest for ParticleBelief<S, N> {
    fn digest(&self) -> u32 {
        belief_digest(self)
    }
}

impl<S: Serialize + ConstInit, const F: usize, const K: usize> BeliefDigest
    for FactoredBelief<S, F, K>
{
    fn digest(&self) -> u32 {
        let mut crc = Crc32::new();
        crc.extend(&0x5443_4146u32.to_le_bytes());
        if !feed_postcard(&mut crc, self.observable()) {
            crc.extend(&[0xFF; 4]);
        }
        for row in self.marginals() {
            for p in row {
                crc.extend(&p.to_bits().to_le_bytes());
            }
        }
        crc.finish()
    }
}

impl<S: Serialize + ConstInit, const H: usize, const F: usize, const K: usize> BeliefDigest
    for HierarchicalBelief<S, H, F, K>
{
    fn digest(&self) -> u32 {
        let mut crc = Crc32::new();
        crc.extend(&0x5245_4948u32.to_le_bytes());
        if !feed_postcard(&mut crc, self.observable()) {
            crc.extend(&[0xFF; 4]);
        }
        for p in self.posterior() {
            crc.extend(&p.to_bits().to_le_bytes());
        }
        for rows in self.conditional_marginals() {
            for row in rows {
                for p in row {
                    crc.extend(&p.to_bits().to_le_bytes());
                }
            }
        }
        crc.finish()
    }
}

/// CRC-32 of a particle belief's canonical bytes (see the module documentation).
pub fn belief_digest<S: Serialize + ConstInit, const N: usize>(
    belief: &ParticleBelief<S, N>,
) -> u32 {
    let mut crc = Crc32::new();
    crc.extend(&(belief.len() as u32).to_le_bytes());
    for (s, w) in belief.iter() {
        if !feed_postcard(&mut crc, s) {
            // Mark a refused state so the digest still differs from any normal one.
            crc.extend(&[0xFF; 4]);
        }
        crc.extend(&w.to_bits().to_le_bytes());
    }
    crc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaming_crc_matches_the_codec_crc() {
        let data: [u8; 300] = core::array::from_fn(|i| (i * 7 + 3) as u8);
        let mut c = Crc32::new();
        c.extend(&data[..100]);
        c.extend(&data[100..]);
        assert_eq!(c.finish(), shm_core::codec::crc32(&data));
        let mut d = Crc32::new();
        d.extend(b"123456789");
        assert_eq!(d.finish(), 0xCBF4_3926);
    }

    #[test]
    fn digest_sees_states_and_weights() {
        let mut b: ParticleBelief<u8, 4> = ParticleBelief::new();
        assert!(b.set_weighted(&[1, 2], &[1.0, 1.0]).is_ok());
        let d0 = belief_digest(&b);
        assert!(b.set_weighted(&[1, 2], &[1.0, 3.0]).is_ok());
        let d1 = belief_digest(&b);
        assert!(b.set_weighted(&[1, 3], &[1.0, 3.0]).is_ok());
        let d2 = belief_digest(&b);
        assert!(d0 != d1 && d1 != d2 && d0 != d2);
    }

    #[test]
    fn factored_digest_sees_the_observable_part_and_every_marginal() {
        let mut b: FactoredBelief<u8, 2, 2> = FactoredBelief::new();
        assert!(b.restore(1, [[0.5, 0.5], [0.25, 0.75]]).is_ok());
        let d0 = b.digest();
        assert!(b.restore(2, [[0.5, 0.5], [0.25, 0.75]]).is_ok());
        let d1 = b.digest();
        assert!(b.restore(2, [[0.5, 0.5], [0.75, 0.25]]).is_ok());
        let d2 = b.digest();
        assert!(d0 != d1 && d1 != d2 && d0 != d2);
    }

    #[test]
    fn hierarchical_digest_sees_the_posterior_and_every_conditional_marginal() {
        let mut b: HierarchicalBelief<u8, 2, 1, 2> = HierarchicalBelief::new();
        let m = [[[0.5, 0.5]], [[0.25, 0.75]]];
        assert!(b.restore(1, [0.5, 0.5], m).is_ok());
        let d0 = b.digest();
        assert!(b.restore(1, [0.25, 0.75], m).is_ok());
        let d1 = b.digest();
        assert!(b
            .restore(1, [0.25, 0.75], [[[0.5, 0.5]], [[0.75, 0.25]]])
            .is_ok());
        let d2 = b.digest();
        assert!(b
            .restore(2, [0.25, 0.75], [[[0.5, 0.5]], [[0.75, 0.25]]])
            .is_ok());
        let d3 = b.digest();
        let all = [d0, d1, d2, d3];
        for i in 0..4 {
            for j in 0..i {
                assert_ne!(all[i], all[j], "{i} {j}");
            }
        }
    }
}
