//! A simulated slot device that can lose power after any byte it programs: NOR flash or FRAM,
//! in a caller's buffer, for testing a storage protocol against power loss (the crate's own
//! power-cut test uses it; an integrator can run a mission on it the same way).
//!
//! The device is [`SimStorage`]: the two halves of the caller's buffer are the two slots (as
//! in [`crate::storage::RamSlots`]), written in units of the const `G` bytes (its
//! [`SlotStorage::WRITE_GRANULE`]). No allocation, no `unsafe`, `no_std`.
//!
//! # The two kinds of cell
//!
//! * **NOR flash** ([`SimStorage::nor`]): an erased byte reads `0xFF`; [`SlotStorage::erase`]
//!   erases the slot sector by sector, in address order (the sector that holds the record
//!   first); a program is only accepted into granules that are erased (every byte `0xFF`). A
//!   program into a granule that is not is refused with [`StorageError::Device`], changes
//!   nothing, and is counted ([`SimStorage::refused`]): the model is the flash of
//!   microcontrollers with ECC, which refuse a second program of a granule (STM32's `PROGERR`),
//!   rather than the bitwise AND of bare NOR, because a protocol that programs a granule twice is
//!   wrong on either, and a refusal shows it at once. (A granule whose bytes all read `0xFF`
//!   counts as erased: programming `0xFF` changes no cell here.)
//! * **FRAM** ([`SimStorage::fram`], [`SimStorage::fram_mapped`]): bytes overwrite, no erase is
//!   needed; [`SlotStorage::erase`] writes zeros over the record's magic word (the first
//!   `round_up(4, G)` bytes), as [`crate::storage::RamSlots`] does, and those bytes count as
//!   programmed. A mapped FRAM also hands out the slots in place
//!   ([`SlotStorage::view_mut`]), the runtime's fast path: it then needs a second buffer of one
//!   slot in which it keeps the bytes as they were, so that the stores the caller made through
//!   the mapping can be counted, and cut, like writes (see [`SimStorage::settle`]).
//!
//! # Power loss
//!
//! Every byte programmed and every sector erased is one *unit*; the device counts them
//! ([`SimStorage::units`], [`SimStorage::bytes_programmed`], [`SimStorage::sectors_erased`]),
//! so a test can run once uncut, read the count, and then cut at every unit in turn.
//! [`SimStorage::with_power_cut`]`(n)` loses power at unit `n` (counted from 0 since the device
//! was built): units `0..n` complete, unit `n` is torn, and nothing after it happens.
//!
//! * A torn byte of a program is left partially programmed: on NOR a random subset of the bits
//!   the program would have cleared is cleared (bits only go from 1 to 0); on FRAM each bit is
//!   the old one or the new one at random.
//! * A torn sector of an erase is left partially erased: a random subset of its 0 bits reads 1.
//! * Then the device is dead: the operation that was cut and every later one return
//!   [`StorageError::Device`] (views return `None`) and change nothing.
//!
//! The random bits come from a generator seeded with [`SimStorage::with_seed`], so a cut is
//! reproducible. [`SimStorage::reboot`] is the power coming back: a new, powered device over
//! the bytes that survived, with its counters at zero; [`SimStorage::into_bytes`] gives the
//! bytes back to the caller.
//!
//! Stores through a mapping are counted, and cut, in address order: the simulator sees the bytes
//! that changed, not the order of the stores (the checkpoint codec writes a frame's payload,
//! then goes back for its header, then its trailer). That order does not matter to a protocol
//! that makes a frame valid by a record written after it, which is what a test of one checks.
//! A store that leaves a byte as it was is not counted (it changes nothing a cut could tear).
#![forbid(unsafe_code)]

use crate::storage::{round_up, Slot, SlotStorage, StorageError};

/// Which memory a [`SimStorage`] models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cells {
    /// NOR flash erased in sectors of `sector` bytes (a multiple of the granule that divides
    /// the slot): erased bytes read `0xFF`, a granule is programmed once between erases.
    Nor {
        /// Bytes of an erase sector.
        sector: usize,
    },
    /// FRAM: bytes overwrite, nothing to erase.
    Fram,
}

/// A simulated two-slot device over a caller's buffer, with write granule `G`, that loses
/// power at a chosen unit of work (see the module documentation).
#[derive(Debug)]
pub struct SimStorage<'a, const G: usize> {
    /// Both slots: slot `s` is `mem[s * slot_len..][..slot_len]`.
    mem: &'a mut [u8],
    slot_len: usize,
    cells: Cells,
    /// On mapped FRAM: the bytes of the slot handed out by `view_mut` as they were before.
    before: Option<&'a mut [u8]>,
    /// The slot handed out by `view_mut` whose stores are not yet counted.
    pending: Option<Slot>,
    /// Reads in place ([`SlotStorage::view`]).
    mapped_reads: bool,
    /// The unit at which power is lost.
    cut: Option<u64>,
    /// Units done: bytes programmed and sectors erased.
    units: u64,
    bytes: u64,
    sectors: u64,
    refused: u64,
    powered: bool,
    lost_at: Option<u64>,
    seed: u64,
    rng: u64,
}

impl<'a, const G: usize> SimStorage<'a, G> {
    /// The device over `mem` (its two halves are the slots, an odd last byte is unused); the
    /// bytes are taken as they are (fill a new NOR part with `0xFF`).
    fn build(mem: &'a mut [u8], cells: Cells) -> Result<Self, StorageError> {
        let slot_len = mem.len() / 2;
        if !G.is_power_of_two() || !slot_len.is_multiple_of(G) {
            return Err(StorageError::Unaligned);
        }
        if let Cells::Nor { sector } = cells {
            if sector == 0 || !sector.is_multiple_of(G) || !slot_len.is_multiple_of(sector) {
                return Err(StorageError::Unaligned);
            }
        }
        Ok(Self {
            mem,
            slot_len,
            cells,
            before: None,
            pending: None,
            mapped_reads: false,
            cut: None,
            units: 0,
            bytes: 0,
            sectors: 0,
            refused: 0,
            powered: true,
            lost_at: None,
            seed: 1,
            rng: splitmix(1),
        })
    }

    /// NOR flash over `mem`, erased in sectors of `sector` bytes, written through the driver
    /// (no views; see [`SimStorage::with_mapped_reads`]).
    ///
    /// # Errors
    /// [`StorageError::Unaligned`] if `G` is not a power of two, or the slot (half of `mem`)
    /// is not a whole number of sectors, or a sector not of granules.
    pub fn nor(mem: &'a mut [u8], sector: usize) -> Result<Self, StorageError> {
        Self::build(mem, Cells::Nor { sector })
    }

    /// FRAM over `mem`, written through the driver (no views).
    ///
    /// # Errors
    /// [`StorageError::Unaligned`] if `G` is not a power of two or the slot is not a whole
    /// number of granules.
    pub fn fram(mem: &'a mut [u8]) -> Result<Self, StorageError> {
        Self::build(mem, Cells::Fram)
    }

    /// Memory-mapped FRAM over `mem`: the slots are also read and written in place, with
    /// `before` (at least one slot) keeping a slot's bytes as they were while the caller writes
    /// it through [`SlotStorage::view_mut`].
    ///
    /// # Errors
    /// As [`SimStorage::fram`]; [`StorageError::TooSmall`] if `before` is shorter than a slot.
    pub fn fram_mapped(mem: &'a mut [u8], before: &'a mut [u8]) -> Result<Self, StorageError> {
        let mut s = Self::build(mem, Cells::Fram)?;
        let before = before.get_mut(..s.slot_len).ok_or(StorageError::TooSmall)?;
        s.before = Some(before);
        s.mapped_reads = true;
        Ok(s)
    }

    /// The same device with its slots also readable in place ([`SlotStorage::view`]), as a
    /// NOR part mapped for execute-in-place is; writes still go through the driver.
    #[must_use]
    pub fn with_mapped_reads(mut self) -> Self {
        self.mapped_reads = true;
        self
    }

    /// The same device set to lose power at unit `n` (from 0, counted since it was built):
    /// units before it complete, unit `n` is torn, nothing after it happens.
    #[must_use]
    pub fn with_power_cut(mut self, n: u64) -> Self {
        self.cut = Some(n);
        self
    }

    /// The same device with the generator of its torn bits seeded with `seed`.
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self.rng = splitmix(seed);
        self
    }

    /// The kind of cell.
    pub fn cells(&self) -> Cells {
        self.cells
    }

    /// Units done since the device was built: bytes programmed and sectors erased.
    pub fn units(&self) -> u64 {
        self.units
    }

    /// Bytes programmed since the device was built (the torn byte not included).
    pub fn bytes_programmed(&self) -> u64 {
        self.bytes
    }

    /// Sectors erased since the device was built (the torn sector not included).
    pub fn sectors_erased(&self) -> u64 {
        self.sectors
    }

    /// Programs refused because a granule they would write was not erased (NOR).
    pub fn refused(&self) -> u64 {
        self.refused
    }

    /// Whether the device still has power.
    pub fn powered(&self) -> bool {
        self.powered
    }

    /// The unit at which power was lost (the torn one), if it was.
    pub fn lost_at(&self) -> Option<u64> {
        self.lost_at
    }

    /// Both slots' bytes as they are now (slot 0, then slot 1).
    pub fn bytes(&self) -> &[u8] {
        self.mem
    }

    /// Loses power now (after counting the stores made through a mapping).
    pub fn power_off(&mut self) {
        let _ = self.settle();
        if self.powered {
            self.powered = false;
            self.lost_at = Some(self.units);
        }
    }

    /// The power comes back: a new, powered device of the same kind over the bytes that
    /// survived, with its counters at zero and no cut set (stores made through a mapping before
    /// are counted first, against the old device's cut).
    #[must_use]
    pub fn reboot(mut self) -> Self {
        let _ = self.settle();
        Self {
            mem: self.mem,
            slot_len: self.slot_len,
            cells: self.cells,
            before: self.before,
            pending: None,
            mapped_reads: self.mapped_reads,
            cut: None,
            units: 0,
            bytes: 0,
            sectors: 0,
            refused: 0,
            powered: true,
            lost_at: None,
            seed: self.seed,
            rng: splitmix(self.seed),
        }
    }

    /// The bytes that survived (after counting the stores made through a mapping).
    pub fn into_bytes(mut self) -> &'a mut [u8] {
        let _ = self.settle();
        self.mem
    }

    /// Counts the stores the caller made through the last [`SlotStorage::view_mut`] as
    /// programmed bytes, in address order, against the cut: the bytes after a cut are put back
    /// as they were. Every other operation does this first; a test calls it to tell the stores
    /// apart from the operation that follows them.
    ///
    /// # Errors
    /// [`StorageError::Device`] if the device has no power (or lost it here).
    pub fn settle(&mut self) -> Result<(), StorageError> {
        if let Some(slot) = self.pending.take() {
            let base = slot.saturating_mul(self.slot_len);
            for i in 0..self.slot_len {
                let old = self.before.as_ref().and_then(|b| b.get(i)).copied();
                let at = base.saturating_add(i);
                let (Some(old), Some(&new)) = (old, self.mem.get(at)) else {
                    break;
                };
                if old == new {
                    continue;
                }
                if let Some(cell) = self.mem.get_mut(at) {
                    *cell = old;
                }
                if self.powered {
                    self.program(at, new);
                }
            }
        }
        if self.powered {
            Ok(())
        } else {
            Err(StorageError::Device)
        }
    }

    /// The next 64 random bits (xorshift64*).
    fn random(&mut self) -> u64 {
        let mut x = self.rng;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.rng = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Random bits of one byte.
    fn random_byte(&mut self) -> u8 {
        self.random().to_le_bytes()[7]
    }

    /// Whether the next unit is the one at which power is lost; if it is, the power is lost.
    fn cut_here(&mut self) -> bool {
        if self.cut == Some(self.units) {
            self.powered = false;
            self.lost_at = Some(self.units);
            true
        } else {
            false
        }
    }

    /// Programs `new` into the byte at `at` (one unit); false if power was lost there (the byte
    /// is then torn).
    fn program(&mut self, at: usize, new: u8) -> bool {
        let torn = self.cut_here();
        let mask = if torn { self.random_byte() } else { 0xFF };
        let nor = matches!(self.cells, Cells::Nor { .. });
        let Some(cell) = self.mem.get_mut(at) else {
            return false;
        };
        let old = *cell;
        *cell = if nor {
            // Only the bits in `mask` of those the program clears are cleared.
            old & (new | !mask)
        } else {
            (old & !mask) | (new & mask)
        };
        if torn {
            return false;
        }
        self.units += 1;
        self.bytes += 1;
        true
    }

    /// Erases the sector of `len` bytes at `at` (one unit); false if power was lost there (the
    /// sector is then partially erased).
    fn erase_sector(&mut self, at: usize, len: usize) -> bool {
        let torn = self.cut_here();
        for i in 0..len {
            let mask = if torn { self.random_byte() } else { 0xFF };
            if let Some(cell) = self.mem.get_mut(at.saturating_add(i)) {
                *cell |= mask;
            }
        }
        if torn {
            return false;
        }
        self.units += 1;
        self.sectors += 1;
        true
    }

    /// The first byte of `len` bytes of `slot` at `offset` in `mem`.
    fn at(&self, slot: Slot, offset: usize, len: usize) -> Result<usize, StorageError> {
        let end = offset.checked_add(len).ok_or(StorageError::OutOfRange)?;
        if slot > 1 || end > self.slot_len {
            return Err(StorageError::OutOfRange);
        }
        Ok(slot * self.slot_len + offset)
    }
}

/// The generator's state from a seed (splitmix64; never zero).
fn splitmix(seed: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) | 1
}

impl<const G: usize> SlotStorage for SimStorage<'_, G> {
    const WRITE_GRANULE: usize = G;

    fn slot_len(&self) -> usize {
        self.slot_len
    }

    fn read(&mut self, slot: Slot, offset: usize, out: &mut [u8]) -> Result<(), StorageError> {
        self.settle()?;
        let at = self.at(slot, offset, out.len())?;
        let src = self
            .mem
            .get(at..at + out.len())
            .ok_or(StorageError::OutOfRange)?;
        out.copy_from_slice(src);
        Ok(())
    }

    fn write(&mut self, slot: Slot, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        self.settle()?;
        let at = self.at(slot, offset, data.len())?;
        if !offset.is_multiple_of(G) || !data.len().is_multiple_of(G) {
            return Err(StorageError::Unaligned);
        }
        if matches!(self.cells, Cells::Nor { .. }) {
            let erased = self
                .mem
                .get(at..at + data.len())
                .is_some_and(|d| d.iter().all(|&b| b == 0xFF));
            if !erased {
                self.refused += 1;
                return Err(StorageError::Device);
            }
        }
        for (i, &b) in data.iter().enumerate() {
            if !self.program(at + i, b) {
                return Err(StorageError::Device);
            }
        }
        Ok(())
    }

    fn erase(&mut self, slot: Slot) -> Result<(), StorageError> {
        self.settle()?;
        let at = self.at(slot, 0, self.slot_len)?;
        match self.cells {
            Cells::Nor { sector } => {
                // The record's sector first: from the first unit on, the slot holds no record.
                for k in 0..self.slot_len / sector {
                    if !self.erase_sector(at + k * sector, sector) {
                        return Err(StorageError::Device);
                    }
                }
            }
            Cells::Fram => {
                let n = round_up(4, G).min(self.slot_len);
                for i in 0..n {
                    if !self.program(at + i, 0) {
                        return Err(StorageError::Device);
                    }
                }
            }
        }
        Ok(())
    }

    fn view(&self, slot: Slot) -> Option<&[u8]> {
        if !self.powered || !self.mapped_reads || slot > 1 {
            return None;
        }
        self.mem.get(slot * self.slot_len..)?.get(..self.slot_len)
    }

    fn view_mut(&mut self, slot: Slot) -> Option<&mut [u8]> {
        if self.before.is_none() || slot > 1 || self.settle().is_err() {
            return None;
        }
        let at = slot * self.slot_len;
        let bytes = self.mem.get(at..)?.get(..self.slot_len)?;
        self.before.as_mut()?.copy_from_slice(bytes);
        self.pending = Some(slot);
        self.mem.get_mut(at..)?.get_mut(..self.slot_len)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    #[test]
    fn nor_programs_only_erased_granules_and_erases_by_sectors() {
        let mut mem = [0xFFu8; 128];
        let mut s = SimStorage::<16>::nor(&mut mem, 32).unwrap();
        assert_eq!(s.slot_len(), 64);
        s.write(0, 16, &[0x0F; 16]).unwrap();
        assert_eq!(s.write(0, 16, &[0x0F; 16]), Err(StorageError::Device));
        assert_eq!(s.write(0, 8, &[0; 16]), Err(StorageError::Unaligned));
        assert_eq!(s.refused(), 1);
        assert_eq!((s.units(), s.bytes_programmed()), (16, 16));
        s.erase(0).unwrap();
        assert_eq!((s.units(), s.sectors_erased()), (18, 2));
        s.write(0, 16, &[1; 16]).unwrap();
        let mem = s.into_bytes();
        assert_eq!(&mem[16..32], &[1; 16]);
        assert!(mem[64..].iter().all(|&b| b == 0xFF), "slot 1 untouched");
    }

    #[test]
    fn a_cut_tears_one_byte_and_kills_the_device() {
        for cut in 0..8 {
            let mut mem = [0xFFu8; 32];
            let mut s = SimStorage::<4>::nor(&mut mem, 16)
                .unwrap()
                .with_power_cut(cut)
                .with_seed(cut);
            assert_eq!(s.write(1, 0, &[0x00; 8]), Err(StorageError::Device));
            assert_eq!((s.powered(), s.lost_at()), (false, Some(cut)));
            // Dead: nothing answers, nothing changes.
            assert_eq!(s.read(1, 0, &mut [0; 4]), Err(StorageError::Device));
            assert_eq!(s.erase(1), Err(StorageError::Device));
            assert_eq!(s.view(1), None);
            let s = s.reboot();
            assert_eq!(s.units(), 0);
            let mem = s.into_bytes();
            let cut = usize::try_from(cut).unwrap();
            assert!(mem[16..16 + cut].iter().all(|&b| b == 0), "programmed");
            assert!(mem[16 + cut + 1..].iter().all(|&b| b == 0xFF), "untouched");
        }
    }

    #[test]
    fn a_cut_erase_leaves_the_sectors_before_erased_and_raises_bits_of_the_torn_one() {
        let mut mem = [0u8; 64];
        let mut s = SimStorage::<1>::nor(&mut mem, 8)
            .unwrap()
            .with_power_cut(2)
            .with_seed(3);
        assert_eq!(s.erase(0), Err(StorageError::Device));
        assert_eq!(s.sectors_erased(), 2);
        let mem = s.into_bytes();
        assert!(mem[..16].iter().all(|&b| b == 0xFF));
        assert!(
            mem[16..24].iter().any(|&b| b != 0),
            "some bits of the torn sector rose"
        );
        assert!(mem[24..].iter().all(|&b| b == 0));
    }

    #[test]
    fn mapped_fram_counts_and_cuts_the_stores_made_in_place() {
        let mut mem = [0u8; 16];
        let mut before = [0u8; 8];
        let mut s = SimStorage::<1>::fram_mapped(&mut mem, &mut before)
            .unwrap()
            .with_power_cut(3)
            .with_seed(9);
        s.view_mut(1).unwrap()[..6].copy_from_slice(&[1, 0, 3, 4, 5, 6]);
        assert_eq!(
            s.view(1).map(|v| v[5]),
            Some(6),
            "the caller sees its stores"
        );
        // Byte 1 is unchanged and not counted: 1, 3, 4 complete, 5 is torn, 6 never lands.
        assert_eq!(s.settle(), Err(StorageError::Device));
        assert_eq!(s.bytes_programmed(), 3);
        let mem = s.into_bytes();
        assert_eq!(&mem[8..12], &[1, 0, 3, 4]);
        assert_eq!(mem[13], 0);
    }

    #[test]
    fn fram_erase_clears_the_magic_word_only() {
        let mut mem = [7u8; 16];
        let mut s = SimStorage::<1>::fram(&mut mem).unwrap();
        s.erase(1).unwrap();
        assert_eq!(s.bytes_programmed(), 4);
        assert_eq!(s.view(1), None, "not mapped");
        let mem = s.into_bytes();
        assert_eq!(&mem[8..], &[0, 0, 0, 0, 7, 7, 7, 7]);
    }

    #[test]
    fn nor_read_in_place_has_views_but_no_writable_ones() {
        let mut mem = [0xFFu8; 64];
        let mut s = SimStorage::<8>::nor(&mut mem, 16)
            .unwrap()
            .with_mapped_reads();
        s.write(1, 8, &[5; 8]).unwrap();
        assert_eq!(s.view(1).map(|v| v[8]), Some(5));
        assert!(s.view_mut(1).is_none());
        s.power_off();
        assert_eq!(s.view(1), None);
        assert_eq!(s.lost_at(), Some(8));
    }

    #[test]
    fn a_device_that_does_not_divide_is_refused() {
        assert!(SimStorage::<16>::nor(&mut [0; 96], 32).is_err());
        assert!(SimStorage::<3>::fram(&mut [0; 12]).is_err());
        assert_eq!(
            SimStorage::<1>::fram_mapped(&mut [0; 16], &mut [0; 7]).map(|_| ()),
            Err(StorageError::TooSmall)
        );
    }
}
