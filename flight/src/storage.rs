//! Persistent storage for the two checkpoint slots.
//!
//! A slot holds a mission record (in its first [`record_area`] bytes) and the agent's
//! checkpoint frame after it. The runtime writes a slot in three steps: [`SlotStorage::erase`]
//! (which must leave the slot without a valid record), the frame, then the record; so a write
//! cut short at any point leaves a slot whose record does not check, and the other slot is the
//! one found. It only ever writes into the slot that does not hold the later valid record
//! (saves, and the copy a resume makes), and erases that one last when it clears both: see
//! [`crate::recovery`] for what this guarantees through a reset or a power loss.
//!
//! Two kinds of storage:
//! * memory-mapped (RAM kept across a reset, FRAM, MRAM): [`SlotStorage::view`] and
//!   [`SlotStorage::view_mut`] give the slot's bytes in place, and the agent saves straight into
//!   the slot and loads straight from it: no staging copy. [`RamSlots`] is this kind.
//! * written through a driver (NOR flash, EEPROM, FRAM or MRAM over a bus): the views are `None`
//!   (or [`SlotStorage::view`] only, for flash read in place), and the runtime stages the frame
//!   in a caller-supplied scratch buffer of one frame, writes it with [`SlotStorage::write`] and
//!   reads it back with [`SlotStorage::read`] (or in place).
//!
//! Every write's offset and length are multiples of [`SlotStorage::WRITE_GRANULE`] (the device's
//! program unit; the runtime pads with zero bytes); reads are of any length. Between two erases
//! of a slot the runtime writes each of its granules at most once: the frame, then the record
//! in front of it, which is never rewritten (a resume counts itself in a copy of the slot, not
//! in the record it resumes from). So NOR flash, which must be erased before a granule is
//! programmed again, is served as well as EEPROM, FRAM, MRAM and RAM. [`crate::sim_storage`] simulates NOR flash and FRAM that lose
//! power after any byte, to test a protocol (or a mission) against it.
#![forbid(unsafe_code)]

use crate::record::RECORD_BYTES;

/// One of the two checkpoint slots (0 or 1; any other index is refused by storage).
pub type Slot = usize;

/// Largest write granule the runtime supports: a record is padded to it on the stack.
pub const MAX_WRITE_GRANULE: usize = 64;

/// Why storage refused an operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum StorageError {
    /// The slot index is not 0 or 1, or the range is not inside the slot.
    OutOfRange,
    /// The offset or length is not a multiple of the write granule.
    Unaligned,
    /// The device reported a failure (a bus error, a program or erase that did not verify).
    Device,
    /// The storage's slots cannot hold the agent's checkpoint, or a non-mapped storage was
    /// given no scratch buffer of one frame.
    TooSmall,
}

/// Storage for two checkpoint slots of equal size.
pub trait SlotStorage {
    /// Bytes of the device's program unit (1 for RAM and FRAM): every write's offset and length
    /// are multiples of it. A power of two, at most [`MAX_WRITE_GRANULE`] (checked at compile
    /// time where the runtime uses the storage).
    const WRITE_GRANULE: usize;

    /// Bytes of one slot.
    fn slot_len(&self) -> usize;

    /// Reads `out.len()` bytes of `slot` from `offset`.
    ///
    /// # Errors
    /// [`StorageError`]; `out` may then hold anything, and the runtime trusts nothing it read
    /// before a CRC-32 has checked it.
    fn read(&mut self, slot: Slot, offset: usize, out: &mut [u8]) -> Result<(), StorageError>;

    /// Writes `data` to `slot` at `offset` (both multiples of the granule).
    ///
    /// # Errors
    /// [`StorageError`].
    fn write(&mut self, slot: Slot, offset: usize, data: &[u8]) -> Result<(), StorageError>;

    /// Prepares `slot` for a new frame and record and leaves it without a valid record (a paged
    /// device erases its sectors; RAM clears the record's first word). The record must be the
    /// first thing it changes (a paged device erases the record's sector first): an erase cut
    /// short by a power loss must leave either a record that does not check or the old record
    /// with its frame untouched. ([`crate::recovery::clear`] relies on it when it erases the
    /// later valid slot; every other erase is of the slot that does not hold it.)
    ///
    /// # Errors
    /// [`StorageError`].
    fn erase(&mut self, slot: Slot) -> Result<(), StorageError>;

    /// The slot's bytes in place, on memory-mapped storage (`None`: the storage is written
    /// through [`SlotStorage::write`]).
    fn view(&self, slot: Slot) -> Option<&[u8]> {
        let _ = slot;
        None
    }

    /// The slot's bytes in place, writable, on memory-mapped storage.
    fn view_mut(&mut self, slot: Slot) -> Option<&mut [u8]> {
        let _ = slot;
        None
    }
}

/// `n` rounded up to a multiple of `granule` (a power of two).
pub const fn round_up(n: usize, granule: usize) -> usize {
    (n + granule - 1) & !(granule - 1)
}

/// Bytes at the start of a slot taken by the record on storage of write granule `granule`:
/// the record padded to the granule. The frame starts there.
pub const fn record_area(granule: usize) -> usize {
    round_up(RECORD_BYTES, granule)
}

/// Bytes of one slot that holds a record and a frame of `frame_bytes` on storage of write
/// granule `granule`.
pub const fn slot_bytes_for(frame_bytes: usize, granule: usize) -> usize {
    record_area(granule) + round_up(frame_bytes, granule)
}

/// Compile-time check of a storage type's granule: a power of two in 1..=[`MAX_WRITE_GRANULE`].
pub(crate) struct GranuleCheck<S>(core::marker::PhantomData<S>);

impl<S: SlotStorage> GranuleCheck<S> {
    pub(crate) const OK: () = assert!(
        S::WRITE_GRANULE.is_power_of_two() && S::WRITE_GRANULE <= MAX_WRITE_GRANULE,
        "a storage's WRITE_GRANULE must be a power of two of at most MAX_WRITE_GRANULE bytes"
    );
}

/// Two slots in memory-mapped storage: the two halves of one byte buffer. On the firmware the
/// buffer is RAM the runtime does not clear at reset (`.uninit`), so a reset by the fault
/// handler or the watchdog finds it as it was; on FRAM or MRAM it also survives power loss.
#[derive(Debug)]
pub struct RamSlots<'a> {
    slots: [&'a mut [u8]; 2],
}

impl<'a> RamSlots<'a> {
    /// The two halves of `buf` as the slots (an odd last byte is left unused).
    pub fn new(buf: &'a mut [u8]) -> Self {
        let half = buf.len() / 2;
        let (a, rest) = buf.split_at_mut(half);
        let b = rest.get_mut(..half).unwrap_or_default();
        Self { slots: [a, b] }
    }

    fn range(&self, slot: Slot, offset: usize, len: usize) -> Result<(), StorageError> {
        let end = offset.checked_add(len).ok_or(StorageError::OutOfRange)?;
        if slot > 1 || end > self.slot_len() {
            return Err(StorageError::OutOfRange);
        }
        Ok(())
    }
}

impl SlotStorage for RamSlots<'_> {
    const WRITE_GRANULE: usize = 1;

    fn slot_len(&self) -> usize {
        self.slots[0].len()
    }

    fn read(&mut self, slot: Slot, offset: usize, out: &mut [u8]) -> Result<(), StorageError> {
        self.range(slot, offset, out.len())?;
        let src = self
            .slots
            .get(slot)
            .and_then(|s| s.get(offset..offset + out.len()))
            .ok_or(StorageError::OutOfRange)?;
        out.copy_from_slice(src);
        Ok(())
    }

    fn write(&mut self, slot: Slot, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        self.range(slot, offset, data.len())?;
        let dst = self
            .slots
            .get_mut(slot)
            .and_then(|s| s.get_mut(offset..offset + data.len()))
            .ok_or(StorageError::OutOfRange)?;
        dst.copy_from_slice(data);
        Ok(())
    }

    fn erase(&mut self, slot: Slot) -> Result<(), StorageError> {
        // The record's magic word alone: a record without it never checks.
        self.write(slot, 0, &[0; 4])
    }

    fn view(&self, slot: Slot) -> Option<&[u8]> {
        self.slots.get(slot).map(|s| &**s)
    }

    fn view_mut(&mut self, slot: Slot) -> Option<&mut [u8]> {
        self.slots.get_mut(slot).map(|s| &mut **s)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    #[test]
    fn ram_slots_refuse_ranges_outside_a_slot() {
        let mut buf = [0u8; 21];
        let mut s = RamSlots::new(&mut buf);
        assert_eq!(s.slot_len(), 10);
        assert_eq!(s.write(1, 6, &[7; 4]), Ok(()));
        assert_eq!(s.write(1, 7, &[7; 4]), Err(StorageError::OutOfRange));
        assert_eq!(s.write(2, 0, &[7; 1]), Err(StorageError::OutOfRange));
        assert_eq!(
            s.read(0, usize::MAX, &mut [0; 2]),
            Err(StorageError::OutOfRange)
        );
        let mut out = [0u8; 4];
        s.read(1, 6, &mut out).unwrap();
        assert_eq!(out, [7; 4]);
        assert_eq!(&buf[16..20], &[7; 4]);
        assert_eq!(buf[20], 0, "the odd byte is not a slot's");
    }

    #[test]
    fn the_record_area_is_padded_to_the_granule() {
        assert_eq!(record_area(1), RECORD_BYTES);
        assert_eq!(record_area(16), 64);
        assert_eq!(slot_bytes_for(100, 1), RECORD_BYTES + 100);
        assert_eq!(slot_bytes_for(100, 64), 64 + 128);
    }
}
