//! The mission's recovery buffer: two checkpoint slots, each a small mission record followed by
//! the agent's checkpoint frame, from which the mission is restored after a failed integrity
//! check and resumed after a processor reset.
//!
//! ```text
//! slot = record (RECORD_BYTES) | checkpoint frame (at most the agent's largest checkpoint)
//! record = magic "SHMR" | seq | episode | t | resumes | discount | summary | frame length | CRC-32
//! ```
//!
//! * Two slots, because a save can be refused after it has written: an upset of the belief
//!   while the frame is being written may be in the frame ([`shm_core::agent::Agent::save_checked`]
//!   checks the seals after the save too). The last good checkpoint must then still be there to
//!   restore, so a save never goes over it.
//! * The record says where in the mission the checkpoint was taken (episode, step, discount,
//!   running summary) and carries the sequence number that orders the two slots. It is written
//!   after the frame, so a reset while a save is writing leaves a slot whose record does not
//!   check, and the other slot is the one resumed. The frame holds the agent and the world (true
//!   state and generator), which on a real vehicle is the environment and on the firmware is the
//!   simulation: a resumed mission goes on from the world it left.
//! * On the firmware the buffer is in RAM the runtime does not clear at reset (`.uninit`), so a
//!   reset by the fault handler or the watchdog finds it as it was ([`find`]).
#![forbid(unsafe_code)]

use crate::mission::EpisodeSummary;
use shm_core::agent::AgentError;
use shm_core::codec::crc32;
use shm_core::integrity::Corruption;

/// Bytes of a slot's mission record.
pub const RECORD_BYTES: usize = 52;
/// The record's first word ("SHMR").
const MAGIC: u32 = 0x5348_4D52;
/// Resumes from one record after which the mission stops resuming: a reset that repeats at the
/// same point is not an upset but a fault of its own, and resuming again would loop.
pub const MAX_RESUMES: u16 = 3;

/// Bytes of one slot of an agent whose largest checkpoint is `checkpoint_bytes`.
pub const fn slot_bytes(checkpoint_bytes: usize) -> usize {
    RECORD_BYTES + checkpoint_bytes
}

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

/// A valid slot found in a recovery buffer: its record, sequence number, slot index and the
/// length of its frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Found {
    /// The record.
    pub record: Record,
    /// Its sequence number (the later of two valid slots is resumed).
    pub seq: u32,
    /// The slot (0 or 1).
    pub slot: usize,
    /// Bytes of its checkpoint frame.
    pub len: usize,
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
fn encode(r: &Record, seq: u32, len: usize) -> [u8; RECORD_BYTES] {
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

/// The record at the start of `slot`, if its magic and CRC-32 check and its frame fits the slot.
fn decode(slot: &[u8]) -> Option<(Record, u32, usize)> {
    let b = slot.get(..RECORD_BYTES)?;
    let body = b.get(..RECORD_BYTES - 4)?;
    if u32_at(b, 0) != MAGIC || u32_at(b, RECORD_BYTES - 4) != crc32(body) {
        return None;
    }
    let len = usize::try_from(u32_at(b, 44)).ok()?;
    if len == 0 || len > slot.len() - RECORD_BYTES {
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

/// The two slots of `buf` (its halves).
fn halves(buf: &[u8]) -> [&[u8]; 2] {
    let (a, b) = buf.split_at(buf.len() / 2);
    [a, b]
}

/// The later valid slot of a recovery buffer, if either is valid: what a reset resumes from.
pub fn find(buf: &[u8]) -> Option<Found> {
    let mut best: Option<Found> = None;
    for (slot, s) in halves(buf).into_iter().enumerate() {
        if let Some((record, seq, len)) = decode(s) {
            // Sequence numbers wrap: the later of two is ahead by less than half the range.
            let later = best.is_none_or(|b| {
                let ahead = seq.wrapping_sub(b.seq);
                ahead != 0 && ahead < 1 << 31
            });
            if later {
                best = Some(Found {
                    record,
                    seq,
                    slot,
                    len,
                });
            }
        }
    }
    best
}

/// Makes both slots' records invalid (the mission is over: nothing is to be resumed).
pub fn clear(buf: &mut [u8]) {
    let (a, b) = buf.split_at_mut(buf.len() / 2);
    for s in [a, b] {
        if let Some(m) = s.get_mut(..4) {
            m.fill(0);
        }
    }
}

/// Rebuilds a scenario's tables in place from their source (flash, a blob).
pub type Rebuild<P> = fn(&mut P) -> Result<(), &'static str>;

/// What an episode needs to recover from a failed integrity check and to be resumed after a
/// reset: the two checkpoint slots, which holds the last good checkpoint, and how to rebuild
/// the scenario.
pub struct Recovery<'a, P> {
    slots: [&'a mut [u8]; 2],
    /// Bytes of the last checkpoint frame (0: none yet).
    len: usize,
    /// The slot that holds it.
    last: usize,
    /// Its sequence number.
    seq: u32,
    /// The episode the records name.
    episode: u32,
    /// A frame written but not yet committed: its slot, length and record.
    pending: Option<(usize, usize, Record)>,
    rebuild: Rebuild<P>,
}

impl<'a, P> Recovery<'a, P> {
    /// Recovery for episode `episode` with the two halves of `buf` as the slots (each must hold
    /// [`RECORD_BYTES`] and the agent's largest checkpoint) and `rebuild` for the tables. It
    /// has no checkpoint to restore until its first save. A valid record already in the buffer
    /// (the previous episode's last) stays until that save goes into the other slot, so a reset
    /// in between still finds it; the sequence goes on from it.
    pub fn new(buf: &'a mut [u8], episode: u32, rebuild: Rebuild<P>) -> Self {
        let before = find(buf);
        let (a, b) = buf.split_at_mut(buf.len() / 2);
        Self {
            slots: [a, b],
            len: 0,
            last: before.map_or(1, |f| f.slot),
            seq: before.map_or(0, |f| f.seq),
            episode,
            pending: None,
            rebuild,
        }
    }

    /// Recovery that goes on from the slot `found` names (see [`find`]), counting this resume
    /// in its record. `None` if the record has been resumed [`MAX_RESUMES`] times.
    pub fn resume(buf: &'a mut [u8], found: &Found, rebuild: Rebuild<P>) -> Option<Self> {
        if found.record.resumes >= MAX_RESUMES {
            return None;
        }
        let mut rec = Self::new(buf, found.record.episode, rebuild);
        rec.last = found.slot;
        rec.len = found.len;
        rec.seq = found.seq;
        // `new` found the same slot (it is the later valid one); set from `found` all the same.
        let record = Record {
            resumes: found.record.resumes + 1,
            ..found.record
        };
        let bytes = encode(&record, found.seq, found.len);
        rec.slots
            .get_mut(found.slot)?
            .get_mut(..RECORD_BYTES)?
            .copy_from_slice(&bytes);
        Some(rec)
    }

    /// The episode the records name.
    pub fn episode(&self) -> u32 {
        self.episode
    }

    /// How the scenario's tables are rebuilt.
    pub fn rebuild(&self) -> Rebuild<P> {
        self.rebuild
    }

    /// Writes a checkpoint frame with `save` into the slot that does not hold the last one; its
    /// record (`t`, `disc`, `sum`) is written by [`Recovery::commit`], which makes it the last.
    /// Returns what a refused save found damaged (the last checkpoint is then still the one to
    /// restore); a save refused for another reason (a slot too small) leaves no checkpoint.
    pub fn save_with<F>(
        &mut self,
        t: u16,
        disc: f32,
        sum: &EpisodeSummary,
        save: F,
    ) -> Option<Corruption>
    where
        F: FnOnce(&mut [u8]) -> Result<usize, AgentError>,
    {
        self.pending = None;
        let next = self.last ^ 1;
        let slot = self.slots.get_mut(next)?;
        // The old record goes first: until the new one is complete the slot holds none.
        if let Some(m) = slot.get_mut(..4) {
            m.fill(0);
        }
        let Some(frame) = slot.get_mut(RECORD_BYTES..) else {
            self.len = 0;
            return None;
        };
        match save(frame) {
            Ok(n) => {
                let record = Record {
                    episode: self.episode,
                    t,
                    resumes: 0,
                    disc,
                    sum: *sum,
                };
                self.pending = Some((next, n, record));
                None
            }
            Err(AgentError::Corrupted(c)) => Some(c),
            Err(_) => {
                self.len = 0;
                None
            }
        }
    }

    /// Writes the record of the last frame [`Recovery::save_with`] wrote, which becomes the
    /// last checkpoint: the one a restore loads and a reset resumes from. The mission commits
    /// after it has reported the step, so that a reset before the commit repeats the step and
    /// reports it again rather than losing its report.
    pub fn commit(&mut self) {
        let Some((slot, n, record)) = self.pending.take() else {
            return;
        };
        let seq = self.seq.wrapping_add(1);
        if let Some(h) = self
            .slots
            .get_mut(slot)
            .and_then(|s| s.get_mut(..RECORD_BYTES))
        {
            h.copy_from_slice(&encode(&record, seq, n));
        }
        self.last = slot;
        self.len = n;
        self.seq = seq;
    }

    /// The last checkpoint frame (empty if there is none).
    pub fn last_checkpoint(&self) -> &[u8] {
        self.slots
            .get(self.last)
            .and_then(|s| s.get(RECORD_BYTES..RECORD_BYTES + self.len))
            .unwrap_or_default()
    }
}

impl<P> core::fmt::Debug for Recovery<'_, P> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Recovery")
            .field("len", &self.len)
            .field("last", &self.last)
            .field("seq", &self.seq)
            .field("episode", &self.episode)
            .finish()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    fn nothing(_: &mut ()) -> Result<(), &'static str> {
        Ok(())
    }

    fn sum(steps: u16) -> EpisodeSummary {
        EpisodeSummary {
            steps,
            discounted_return: 1.5,
            total_reward: -2.25,
            deprivations: 1,
            worst_plan_ticks: 1 << 40,
            ..EpisodeSummary::default()
        }
    }

    fn write(
        frame: &'static [u8],
        result: Result<usize, AgentError>,
    ) -> impl FnOnce(&mut [u8]) -> Result<usize, AgentError> {
        move |slot: &mut [u8]| {
            slot[..frame.len()].copy_from_slice(frame);
            result
        }
    }

    /// Saves and commits.
    fn save(
        rec: &mut Recovery<'_, ()>,
        t: u16,
        disc: f32,
        frame: &'static [u8],
        result: Result<usize, AgentError>,
    ) -> Option<Corruption> {
        let r = rec.save_with(t, disc, &sum(t), write(frame, result));
        rec.commit();
        r
    }

    const HALF: usize = RECORD_BYTES + 8;

    #[test]
    fn a_save_refused_after_it_wrote_leaves_the_last_checkpoint_to_restore() {
        let mut buf = [0u8; 2 * HALF];
        let mut rec = Recovery::new(&mut buf[..], 0, nothing);
        assert_eq!(save(&mut rec, 0, 1.0, b"one", Ok(3)), None);
        assert_eq!(rec.last_checkpoint(), b"one");
        // A save whose check after writing failed: its slot is not the last checkpoint's.
        let refused = Err(AgentError::Corrupted(Corruption::Belief));
        assert_eq!(
            save(&mut rec, 1, 0.9, b"bad", refused),
            Some(Corruption::Belief)
        );
        assert_eq!(rec.last_checkpoint(), b"one");
        assert_eq!(save(&mut rec, 1, 0.9, b"two", Ok(3)), None);
        assert_eq!(rec.last_checkpoint(), b"two");
        assert_eq!(save(&mut rec, 2, 0.81, b"six", Ok(3)), None);
        assert_eq!(rec.last_checkpoint(), b"six");
        // The saves alternate between the halves.
        let (a, b) = buf.split_at(HALF);
        assert_eq!(
            (&a[RECORD_BYTES..][..3], &b[RECORD_BYTES..][..3]),
            (&b"six"[..], &b"two"[..])
        );
    }

    #[test]
    fn the_later_valid_record_is_found_with_what_it_said() {
        let mut buf = [0u8; 2 * HALF];
        assert_eq!(find(&buf), None);
        let mut rec = Recovery::new(&mut buf[..], 7, nothing);
        save(&mut rec, 4, 0.5, b"four", Ok(4));
        save(&mut rec, 5, 0.25, b"five!", Ok(5));
        let f = find(&buf).unwrap();
        assert_eq!((f.slot, f.len, f.seq), (1, 5, 2));
        assert_eq!(
            f.record,
            Record {
                episode: 7,
                t: 5,
                resumes: 0,
                disc: 0.25,
                sum: sum(5)
            }
        );
        // A reset while the next save was writing: that slot's record is gone, the other
        // is found.
        buf[HALF + RECORD_BYTES] ^= 1;
        buf[HALF] = 0;
        assert_eq!(find(&buf).map(|f| (f.slot, f.record.t)), Some((0, 4)));
        clear(&mut buf);
        assert_eq!(find(&buf), None);
    }

    #[test]
    fn a_frame_is_not_the_last_checkpoint_until_it_is_committed() {
        let mut buf = [0u8; 2 * HALF];
        let mut rec = Recovery::new(&mut buf[..], 0, nothing);
        save(&mut rec, 0, 1.0, b"one", Ok(3));
        rec.save_with(1, 0.5, &sum(1), write(b"two", Ok(3)));
        assert_eq!(rec.last_checkpoint(), b"one");
        rec.commit();
        assert_eq!(rec.last_checkpoint(), b"two");
        // A reset between the save and the commit finds the earlier record.
        rec.save_with(2, 0.25, &sum(2), write(b"six", Ok(3)));
        assert_eq!(find(&buf).map(|f| f.record.t), Some(1));
    }

    #[test]
    fn a_damaged_record_is_not_found() {
        let mut buf = [0u8; 2 * HALF];
        let mut rec = Recovery::new(&mut buf[..], 0, nothing);
        save(&mut rec, 0, 1.0, b"x", Ok(1));
        assert!(find(&buf).is_some());
        for bit in 0..RECORD_BYTES * 8 {
            let mut b = buf;
            b[bit / 8] ^= 1 << (bit % 8);
            assert_eq!(find(&b), None, "bit {bit}");
        }
    }

    #[test]
    fn a_record_is_resumed_at_most_max_resumes_times() {
        let mut buf = [0u8; 2 * HALF];
        let mut rec = Recovery::new(&mut buf[..], 2, nothing);
        save(&mut rec, 3, 0.5, b"x", Ok(1));
        for n in 0..MAX_RESUMES {
            let f = find(&buf).unwrap();
            assert_eq!(f.record.resumes, n);
            let r = Recovery::resume(&mut buf[..], &f, nothing).unwrap();
            assert_eq!((r.episode(), r.last_checkpoint()), (2, &b"x"[..]));
        }
        let f = find(&buf).unwrap();
        assert!(Recovery::resume(&mut buf[..], &f, nothing).is_none());
        // A save after a resume starts the count again, in the other slot.
        let mut r = Recovery::new(&mut buf[..], 2, nothing);
        assert_eq!(r.last_checkpoint(), b"");
        save(&mut r, 4, 0.25, b"y", Ok(1));
        let g = find(&buf).unwrap();
        assert_eq!(
            (g.record.t, g.record.resumes, g.slot, g.seq),
            (4, 0, f.slot ^ 1, f.seq + 1)
        );
    }
}
