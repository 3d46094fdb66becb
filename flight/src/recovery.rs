//! The mission's recovery slots: two checkpoint slots in [`SlotStorage`], each a mission record
//! ([`crate::record`]) followed by the agent's checkpoint frame, from which the mission is
//! restored after a failed integrity check and resumed after a processor reset.
//!
//! ```text
//! slot = record (record_area(WRITE_GRANULE)) | checkpoint frame (at most the agent's largest)
//! ```
//!
//! * Two slots, because a save can be refused after it has written: an upset of the belief
//!   while the frame is being written may be in the frame ([`shm_core::agent::Agent::save_checked`]
//!   checks the seals after the save too). The last good checkpoint must then still be there to
//!   restore, so a save never goes over it.
//! * The record says where in the mission the checkpoint was taken (episode, step, discount,
//!   running summary) and carries the sequence number that orders the two slots. It is written
//!   after the frame ([`Recovery::commit`]), so a reset while a save is writing leaves a slot
//!   whose record does not check, and the other slot is the one resumed. The frame holds the
//!   agent and, when the platform keeps one, its world (a simulation's true state and
//!   generator): a resumed mission goes on from the world it left.
//!
//! # Resets and power loss
//!
//! Wherever a reset or a power loss cuts the runtime short (any byte of any write, any sector
//! of any erase, a byte or a sector left half programmed), the later valid slot [`find`]
//! returns afterwards is the last one whose [`Recovery::commit`] returned `Ok`, or the one
//! whose commit was cut short if its record was written whole; its frame is the one committed
//! with it. So no committed step is lost, and no record is found whose frame is torn. Why:
//!
//! * **The later valid record is never written over.** Every erase and write goes into the
//!   other slot: a save ([`Recovery::save_with`]), and a resume, which does not rewrite the
//!   record it resumes from to count itself, but copies that slot's frame into the other slot
//!   under a record of one more resume and the next sequence number
//!   ([`Recovery::resume`], [`crate::runtime::resume_episode`]). Until that record is whole the
//!   slot resumed from is found as it was; after, the copy.
//! * **A slot is valid only once its record is whole.** Erase, frame, record, in that order;
//!   a record cut short fails its CRC-32 ([`crate::record`]).
//! * **The older slot goes first.** [`clear`] erases the older slot before the later one (whose
//!   erase invalidates its record first, [`SlotStorage::erase`]), so a clear cut short leaves
//!   the later record or none, never the older one alone. [`Recovery::new`] saves first into the
//!   slot that does not hold the previous episode's record, and erases that record's slot only
//!   for its second save, once the first has committed with a later sequence number.
//!
//! A record is written once between two erases of its slot, so this holds on NOR flash
//! (erase before program) as on EEPROM, FRAM, MRAM and RAM kept across a reset. The crate's
//! power-cut test runs a mission on [`crate::sim_storage`] NOR flash and FRAM and cuts it at
//! every byte and sector of storage work, once and then again in the resumed mission.
//!
//! A resume is counted (towards [`MAX_RESUMES`]) once its copy is committed, which
//! [`crate::runtime::resume_episode`] does after the agent has loaded the copy and before the
//! first step: a reset in the steps after counts, a refused checkpoint does not (the record
//! stays as it was, and a damaged read of the frame never replaces the frame it was read from),
//! and neither does a reset in the resume's own bounded work before the commit (the copy and
//! the load).
#![forbid(unsafe_code)]

use crate::record::{decode, encode, Record, RECORD_BYTES};
use crate::runtime::{EpisodeSummary, ResumeError};
use crate::storage::{
    record_area, round_up, GranuleCheck, Slot, SlotStorage, StorageError, MAX_WRITE_GRANULE,
};
use shm_core::agent::AgentError;
use shm_core::integrity::Corruption;

/// Resumes from one record after which the mission stops resuming: a reset that repeats at the
/// same point is not an upset but a fault of its own, and resuming again would loop.
pub const MAX_RESUMES: u16 = 3;

/// Bytes of the stack buffer a resume copies a frame through: whole granules of any storage.
const COPY_CHUNK: usize = 2 * MAX_WRITE_GRANULE;

/// Bytes of one slot in RAM (write granule 1) of an agent whose largest checkpoint is
/// `checkpoint_bytes`.
pub const fn slot_bytes(checkpoint_bytes: usize) -> usize {
    RECORD_BYTES + checkpoint_bytes
}

/// A valid slot found in storage: its record, sequence number, slot index and the length of
/// its frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Found {
    /// The record.
    pub record: Record,
    /// Its sequence number (the later of two valid slots is resumed).
    pub seq: u32,
    /// The slot (0 or 1).
    pub slot: Slot,
    /// Bytes of its checkpoint frame.
    pub len: usize,
}

/// Why a checkpoint could not be saved into a slot. The last committed checkpoint is never
/// touched by a save, so it stays in storage for a resume after a reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum SaveError {
    /// The agent's seals failed before or after the save: what they found damaged. The last
    /// checkpoint is the one to restore.
    Corrupted(Corruption),
    /// The agent refused the save for another reason (a slot too small for its checkpoint).
    Agent(AgentError),
    /// Storage refused an erase or a write.
    Storage(StorageError),
}

/// Why the last checkpoint could not be read back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum LoadError {
    /// No checkpoint has been committed (or the last save failed, see [`Recovery::save_with`]).
    Empty,
    /// Storage refused the read.
    Storage(StorageError),
}

/// The record of `slot`, if it reads and checks and its frame fits the slot.
fn record_of<S: SlotStorage>(store: &mut S, slot: Slot) -> Option<(Record, u32, usize)> {
    let capacity = store
        .slot_len()
        .checked_sub(record_area(S::WRITE_GRANULE))?;
    let mut b = [0u8; RECORD_BYTES];
    store.read(slot, 0, &mut b).ok()?;
    decode(&b, capacity)
}

/// The later valid slot in `store`, if either is valid: what a reset resumes from. A slot whose
/// read fails counts as invalid.
pub fn find<S: SlotStorage>(store: &mut S) -> Option<Found> {
    let mut best: Option<Found> = None;
    for slot in 0..2 {
        if let Some((record, seq, len)) = record_of(store, slot) {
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

/// Makes both slots' records invalid (the mission is over: nothing is to be resumed). The
/// older slot is erased first and the later valid one ([`find`]) only after it: a reset or a
/// power loss in between leaves the later record, whole, and never the older one alone (which
/// would resume the mission from a step before the last committed one).
///
/// # Errors
/// The first [`StorageError`]. If the older slot could not be erased, the later one is not
/// touched (it stays the one found).
pub fn clear<S: SlotStorage>(store: &mut S) -> Result<(), StorageError> {
    let later = find(store).map_or(1, |f| f.slot);
    store.erase(later ^ 1)?;
    store.erase(later)
}

/// Rebuilds a scenario's tables in place from their source (flash, a blob).
pub type Rebuild<P> = fn(&mut P) -> Result<(), &'static str>;

/// What an episode needs to recover from a failed integrity check and to be resumed after a
/// reset: the two checkpoint slots in storage, which holds the last good checkpoint, a scratch
/// buffer of one frame for storage that is not memory-mapped, and how to rebuild the scenario.
pub struct Recovery<'a, P, S: SlotStorage> {
    store: &'a mut S,
    /// Staging for one frame on storage without views (empty on memory-mapped storage).
    scratch: &'a mut [u8],
    /// Bytes of the last checkpoint frame (0: none to restore).
    len: usize,
    /// The slot that holds it.
    last: Slot,
    /// Its sequence number.
    seq: u32,
    /// The episode the records name.
    episode: u32,
    /// A frame written but not yet committed: its slot, length and record.
    pending: Option<(Slot, usize, Record)>,
    /// The pending frame is a resume's copy of the last checkpoint: [`Recovery::last_checkpoint`]
    /// reads the copy, so that what the agent loads is what its commit makes the one resumed.
    copied: bool,
    /// Whether `scratch` holds the last checkpoint's frame (it was read back).
    staged: bool,
    rebuild: Rebuild<P>,
}

impl<'a, P, S: SlotStorage> Recovery<'a, P, S> {
    const GRANULE_OK: () = GranuleCheck::<S>::OK;

    /// Recovery for episode `episode` in `store` (each slot must hold a record and the agent's
    /// largest checkpoint) with `scratch` as the staging buffer (one frame, rounded up to the
    /// granule; empty for memory-mapped storage) and `rebuild` for the tables. It has no
    /// checkpoint to restore until its first save. A valid record already in storage (the
    /// previous episode's last) stays until that save goes into the other slot, so a reset in
    /// between still finds it; the sequence goes on from it. Its slot is erased by the second
    /// save only, after the first has committed with a later sequence number: at no point is
    /// there no record, or only an older one.
    pub fn new(store: &'a mut S, scratch: &'a mut [u8], episode: u32, rebuild: Rebuild<P>) -> Self {
        let before = find(store);
        Self::after(store, scratch, episode, rebuild, before)
    }

    /// [`Recovery::new`] with `before`, what [`find`] returned in `store`.
    fn after(
        store: &'a mut S,
        scratch: &'a mut [u8],
        episode: u32,
        rebuild: Rebuild<P>,
        before: Option<Found>,
    ) -> Self {
        let () = Self::GRANULE_OK;
        Self {
            store,
            scratch,
            len: 0,
            last: before.map_or(1, |f| f.slot),
            seq: before.map_or(0, |f| f.seq),
            episode,
            pending: None,
            copied: false,
            staged: false,
            rebuild,
        }
    }

    /// Recovery that goes on from the slot `found` names (see [`find`]), counting this resume:
    /// the slot's frame is copied into the other slot under a record of one more resume and the
    /// next sequence number, which makes the copy the later valid slot. The slot `found` names
    /// is not written (a record is never programmed twice, which NOR flash cannot do and which
    /// a power loss could tear): until the copy is committed a reset finds that slot as it was,
    /// and after, the copy. `None` if the record has been resumed [`MAX_RESUMES`] times,
    /// `found` is not the later valid slot in `store`, or the copy could not be written.
    ///
    /// The copy is committed here, before the caller has loaded it;
    /// [`crate::runtime::resume_episode`] commits it only after the agent has loaded it, so that
    /// a frame read back damaged never replaces the one it was copied from.
    pub fn resume(
        store: &'a mut S,
        scratch: &'a mut [u8],
        found: &Found,
        rebuild: Rebuild<P>,
    ) -> Option<Self> {
        let mut rec = Self::resume_uncommitted(store, scratch, found, rebuild).ok()?;
        rec.commit().ok()?;
        Some(rec)
    }

    /// [`Recovery::resume`] up to the commit: the frame of the slot `found` names is copied
    /// into the other slot, its record (one more resume, the next sequence number) is pending
    /// for [`Recovery::commit`], and [`Recovery::last_checkpoint`] reads the copy.
    ///
    /// # Errors
    /// [`ResumeError::ResetLoop`] after [`MAX_RESUMES`] resumes from the record;
    /// [`ResumeError::Load`] with [`LoadError::Empty`] if `found` is not the later valid slot
    /// in `store` (copying it would erase the later one), or with [`LoadError::Storage`] if the
    /// copy could not be written.
    pub(crate) fn resume_uncommitted(
        store: &'a mut S,
        scratch: &'a mut [u8],
        found: &Found,
        rebuild: Rebuild<P>,
    ) -> Result<Self, ResumeError> {
        if found.record.resumes >= MAX_RESUMES {
            return Err(ResumeError::ResetLoop);
        }
        let before = find(store);
        if before.map(|f| (f.slot, f.seq, f.len)) != Some((found.slot, found.seq, found.len)) {
            return Err(ResumeError::Load(LoadError::Empty));
        }
        let mut rec = Self::after(store, scratch, found.record.episode, rebuild, before);
        rec.len = found.len;
        rec.copy_last()
            .map_err(|e| ResumeError::Load(LoadError::Storage(e)))?;
        let record = Record {
            resumes: found.record.resumes + 1,
            ..found.record
        };
        rec.pending = Some((found.slot ^ 1, found.len, record));
        rec.copied = true;
        Ok(rec)
    }

    /// Copies the last checkpoint's frame into the other slot, after erasing it, through a
    /// buffer of whole granules on the stack (the frame area is whole granules: a save wrote it
    /// so). The record is not written.
    fn copy_last(&mut self) -> Result<(), StorageError> {
        let (from, to) = (self.last, self.last ^ 1);
        self.store.erase(to)?;
        let area = record_area(S::WRITE_GRANULE);
        let total = round_up(self.len, S::WRITE_GRANULE);
        let mut chunk = [0u8; COPY_CHUNK];
        let mut done = 0;
        while done < total {
            let n = (total - done).min(COPY_CHUNK);
            let buf = chunk.get_mut(..n).ok_or(StorageError::TooSmall)?;
            self.store.read(from, area + done, buf)?;
            self.store.write(to, area + done, buf)?;
            done += n;
        }
        Ok(())
    }

    /// The episode the records name.
    pub fn episode(&self) -> u32 {
        self.episode
    }

    /// How the scenario's tables are rebuilt.
    pub fn rebuild(&self) -> Rebuild<P> {
        self.rebuild
    }

    /// Writes a record, padded to the granule, at the start of `slot`.
    fn write_record(
        &mut self,
        slot: Slot,
        record: &Record,
        seq: u32,
        len: usize,
    ) -> Result<(), StorageError> {
        let mut padded = [0u8; round_up(RECORD_BYTES, MAX_WRITE_GRANULE)];
        padded
            .get_mut(..RECORD_BYTES)
            .ok_or(StorageError::TooSmall)?
            .copy_from_slice(&encode(record, seq, len));
        let area = padded
            .get(..record_area(S::WRITE_GRANULE))
            .ok_or(StorageError::TooSmall)?;
        self.store.write(slot, 0, area)
    }

    /// Writes a checkpoint frame with `save` into the slot that does not hold the last one; its
    /// record (`t`, `disc`, `sum`) is written by [`Recovery::commit`], which makes it the last.
    /// On memory-mapped storage `save` writes into the slot itself; otherwise into the scratch
    /// buffer, which is then written to the slot.
    ///
    /// # Errors
    /// [`SaveError`]. After [`SaveError::Corrupted`] the last checkpoint is still the one to
    /// restore. After any other error there is none to restore (the agent has moved on from
    /// it), though it stays in storage for a resume after a reset.
    pub fn save_with<F>(
        &mut self,
        t: u16,
        disc: f32,
        sum: &EpisodeSummary,
        save: F,
    ) -> Result<(), SaveError>
    where
        F: FnOnce(&mut [u8]) -> Result<usize, AgentError>,
    {
        self.pending = None;
        if self.copied {
            // The scratch may hold the copy's frame, which is not the last checkpoint's.
            self.copied = false;
            self.staged = false;
        }
        let next = self.last ^ 1;
        let r = self.write_frame(next, save);
        match r {
            Ok(n) => {
                let record = Record {
                    episode: self.episode,
                    t,
                    resumes: 0,
                    disc,
                    sum: *sum,
                };
                self.pending = Some((next, n, record));
                Ok(())
            }
            Err(SaveError::Corrupted(c)) => Err(SaveError::Corrupted(c)),
            Err(e) => {
                self.len = 0;
                Err(e)
            }
        }
    }

    /// Erases `slot` and writes a frame into it with `save`; the frame's length.
    fn write_frame<F>(&mut self, slot: Slot, save: F) -> Result<usize, SaveError>
    where
        F: FnOnce(&mut [u8]) -> Result<usize, AgentError>,
    {
        // The old record goes first: until the new one is complete the slot holds none.
        self.store.erase(slot).map_err(SaveError::Storage)?;
        let area = record_area(S::WRITE_GRANULE);
        let saved = |r: Result<usize, AgentError>| match r {
            Ok(n) => Ok(n),
            Err(AgentError::Corrupted(c)) => Err(SaveError::Corrupted(c)),
            Err(e) => Err(SaveError::Agent(e)),
        };
        if let Some(view) = self.store.view_mut(slot) {
            let frame = view
                .get_mut(area..)
                .ok_or(SaveError::Storage(StorageError::TooSmall))?;
            return saved(save(frame));
        }
        // The scratch no longer holds the last frame.
        self.staged = false;
        let room = self.store.slot_len().saturating_sub(area);
        let limit = self.scratch.len().min(room);
        let stage = self
            .scratch
            .get_mut(..limit)
            .ok_or(SaveError::Storage(StorageError::TooSmall))?;
        if stage.is_empty() {
            return Err(SaveError::Storage(StorageError::TooSmall));
        }
        let n = saved(save(stage))?;
        let padded = round_up(n, S::WRITE_GRANULE);
        let bytes = self
            .scratch
            .get_mut(..padded)
            .ok_or(SaveError::Storage(StorageError::TooSmall))?;
        if let Some(tail) = bytes.get_mut(n..) {
            tail.fill(0);
        }
        self.store
            .write(slot, area, bytes)
            .map_err(SaveError::Storage)?;
        Ok(n)
    }

    /// Writes the record of the last frame [`Recovery::save_with`] wrote, which becomes the
    /// last checkpoint: the one a restore loads and a reset resumes from. The mission commits
    /// after it has reported the step, so that a reset before the commit repeats the step and
    /// reports it again rather than losing its report.
    ///
    /// # Errors
    /// [`StorageError`] if the record could not be written: the frame is then not the last
    /// checkpoint, and there is none to restore (as after a failed save).
    pub fn commit(&mut self) -> Result<(), StorageError> {
        let Some((slot, n, record)) = self.pending.take() else {
            return Ok(());
        };
        let copied = core::mem::replace(&mut self.copied, false);
        let seq = self.seq.wrapping_add(1);
        if let Err(e) = self.write_record(slot, &record, seq, n) {
            self.len = 0;
            if copied {
                // The scratch holds the copy's frame, not the last checkpoint's.
                self.staged = false;
            }
            return Err(e);
        }
        self.last = slot;
        self.len = n;
        self.seq = seq;
        Ok(())
    }

    /// The last checkpoint frame: in place on memory-mapped storage, otherwise read back into
    /// the scratch buffer.
    ///
    /// # Errors
    /// [`LoadError`].
    pub fn last_checkpoint(&mut self) -> Result<&[u8], LoadError> {
        if self.len == 0 {
            return Err(LoadError::Empty);
        }
        let slot = match (self.copied, self.pending) {
            (true, Some((copy, _, _))) => copy,
            _ => self.last,
        };
        let (area, end) = (record_area(S::WRITE_GRANULE), self.len);
        if self.store.view(slot).is_some() {
            return self
                .store
                .view(slot)
                .and_then(|v| v.get(area..area + end))
                .ok_or(LoadError::Storage(StorageError::OutOfRange));
        }
        if !self.staged {
            let stage = self
                .scratch
                .get_mut(..end)
                .ok_or(LoadError::Storage(StorageError::TooSmall))?;
            self.store
                .read(slot, area, stage)
                .map_err(LoadError::Storage)?;
            self.staged = true;
        }
        self.scratch.get(..end).ok_or(LoadError::Empty)
    }
}

impl<P, S: SlotStorage> core::fmt::Debug for Recovery<'_, P, S> {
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
#[path = "recovery_tests.rs"]
mod tests;
