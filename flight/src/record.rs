//! A slot's mission record: where in the mission its checkpoint frame was taken, and the
//! sequence number that orders the two slots.
//!
//! ```text
//! record = magic "SHMR" | seq | episode | t | resumes | discount | summary | frame length | CRC-32
//! ```
//!
//! Little-endian, fixed layout, [`RECORD_BYTES`] bytes, the same on every target. A record is
//! written once, after its frame, into a slot erased before it, and never rewritten (a resume
//! counts itself in a record of a copy of the slot, [`crate::recovery::Recovery::resume`]). A
//! write cut short leaves a record whose CRC-32 does not check (what it tore, its new bytes
//! followed by whatever the slot held before, passes with probability 2⁻³², and only if it is
//! the whole new record), so the other slot's record is the one found.
#![forbid(unsafe_code)]

use crate::runtime::EpisodeSummary;
use shm_core::codec::crc32;

/// Bytes of a slot's mission record.
pub const RECORD_BYTES: usize = 52;
/// The record's first word ("SHMR").
const MAGIC: u32 = 0x5348_4D52;
/// Where in the mission a checkpoint was taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Record {
    /// The episode.
    pub episode: u32,
    /// Steps executed in it.
    pub t: u16,
    /// Resumes from this record so far.
    pub resumes: u16,
    /// γᵗ.
    pub disc: f32,
    /// The episode's running summary.
    pub sum: EpisodeSummary,
}

fn put(buf: &mut [u8; RECORD_BYTES], at: usize, bytes: &[u8]) {
    if let Some(d) = buf.get_mut(at..at + bytes.len()) {
        d.copy_from_slice(bytes);
    }
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    let mut w = [0u8; 2];
    if let Some(s) = b.get(at..at + 2) {
        w.copy_from_slice(s);
    }
    u16::from_le_bytes(w)
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    let mut w = [0u8; 4];
    if let Some(s) = b.get(at..at + 4) {
        w.copy_from_slice(s);
    }
    u32::from_le_bytes(w)
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from(u32_at(b, at)) | (u64::from(u32_at(b, at + 4)) << 32)
}

/// The record's bytes, with its CRC-32.
pub(crate) fn encode(r: &Record, seq: u32, len: usize) -> [u8; RECORD_BYTES] {
    let mut b = [0u8; RECORD_BYTES];
    put(&mut b, 0, &MAGIC.to_le_bytes());
    put(&mut b, 4, &seq.to_le_bytes());
    put(&mut b, 8, &r.episode.to_le_bytes());
    put(&mut b, 12, &r.t.to_le_bytes());
    put(&mut b, 14, &r.resumes.to_le_bytes());
    put(&mut b, 16, &r.disc.to_bits().to_le_bytes());
    let s = &r.sum;
    put(&mut b, 20, &s.steps.to_le_bytes());
    put(&mut b, 22, &s.deprivations.to_le_bytes());
    put(&mut b, 24, &s.plan_failures.to_le_bytes());
    put(&mut b, 26, &u16::from(s.terminated).to_le_bytes());
    put(&mut b, 28, &s.discounted_return.to_bits().to_le_bytes());
    put(&mut b, 32, &s.total_reward.to_bits().to_le_bytes());
    put(&mut b, 36, &s.worst_plan_ticks.to_le_bytes());
    put(
        &mut b,
        44,
        &u32::try_from(len).unwrap_or(u32::MAX).to_le_bytes(),
    );
    let crc = crc32(b.get(..RECORD_BYTES - 4).unwrap_or_default());
    put(&mut b, RECORD_BYTES - 4, &crc.to_le_bytes());
    b
}

/// The record in `b` (its first [`RECORD_BYTES`]), if its magic and CRC-32 check and its frame
/// length fits `capacity` bytes.
pub(crate) fn decode(b: &[u8], capacity: usize) -> Option<(Record, u32, usize)> {
    let b = b.get(..RECORD_BYTES)?;
    let body = b.get(..RECORD_BYTES - 4)?;
    if u32_at(b, 0) != MAGIC || u32_at(b, RECORD_BYTES - 4) != crc32(body) {
        return None;
    }
    let len = usize::try_from(u32_at(b, 44)).ok()?;
    if len == 0 || len > capacity {
        return None;
    }
    let sum = EpisodeSummary {
        steps: u16_at(b, 20),
        discounted_return: f32::from_bits(u32_at(b, 28)),
        total_reward: f32::from_bits(u32_at(b, 32)),
        terminated: u16_at(b, 26) != 0,
        deprivations: u16_at(b, 22),
        plan_failures: u16_at(b, 24),
        worst_plan_ticks: u64_at(b, 36),
    };
    let record = Record {
        episode: u32_at(b, 8),
        t: u16_at(b, 12),
        resumes: u16_at(b, 14),
        disc: f32::from_bits(u32_at(b, 16)),
        sum,
    };
    Some((record, u32_at(b, 4), len))
}
