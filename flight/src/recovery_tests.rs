//! The recovery slots on memory-mapped RAM and on a written-through device with a 16-byte
//! program unit, and what storage that fails or returns garbage does to them.

use super::*;
use crate::storage::RamSlots;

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
fn save<S: SlotStorage>(
    rec: &mut Recovery<'_, (), S>,
    t: u16,
    disc: f32,
    frame: &'static [u8],
    result: Result<usize, AgentError>,
) -> Result<(), SaveError> {
    let r = rec.save_with(t, disc, &sum(t), write(frame, result));
    rec.commit().unwrap();
    r
}

const HALF: usize = RECORD_BYTES + 8;

/// A device written through a driver, with a 16-byte program unit, that can be told to fail
/// its next operations or to return flipped bytes.
struct Device {
    bytes: [[u8; 128]; 2],
    fail_writes: bool,
    fail_reads: bool,
    flip_reads: bool,
    writes: usize,
}

impl Device {
    fn new() -> Self {
        Self {
            bytes: [[0xFF; 128]; 2],
            fail_writes: false,
            fail_reads: false,
            flip_reads: false,
            writes: 0,
        }
    }
}

impl SlotStorage for Device {
    const WRITE_GRANULE: usize = 16;

    fn slot_len(&self) -> usize {
        128
    }

    fn read(&mut self, slot: Slot, offset: usize, out: &mut [u8]) -> Result<(), StorageError> {
        if self.fail_reads {
            return Err(StorageError::Device);
        }
        let src = self
            .bytes
            .get(slot)
            .and_then(|s| s.get(offset..offset + out.len()))
            .ok_or(StorageError::OutOfRange)?;
        out.copy_from_slice(src);
        if self.flip_reads {
            out[out.len() / 2] ^= 0x10;
        }
        Ok(())
    }

    fn write(&mut self, slot: Slot, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        if !offset.is_multiple_of(16) || !data.len().is_multiple_of(16) {
            return Err(StorageError::Unaligned);
        }
        if self.fail_writes {
            return Err(StorageError::Device);
        }
        self.writes += 1;
        let dst = self
            .bytes
            .get_mut(slot)
            .and_then(|s| s.get_mut(offset..offset + data.len()))
            .ok_or(StorageError::OutOfRange)?;
        dst.copy_from_slice(data);
        Ok(())
    }

    fn erase(&mut self, slot: Slot) -> Result<(), StorageError> {
        if self.fail_writes {
            return Err(StorageError::Device);
        }
        *self.bytes.get_mut(slot).ok_or(StorageError::OutOfRange)? = [0xFF; 128];
        Ok(())
    }
}

#[test]
fn a_save_refused_after_it_wrote_leaves_the_last_checkpoint_to_restore() {
    let mut buf = [0u8; 2 * HALF];
    let mut store = RamSlots::new(&mut buf[..]);
    let mut rec = Recovery::new(&mut store, &mut [], 0, nothing);
    assert_eq!(save(&mut rec, 0, 1.0, b"one", Ok(3)), Ok(()));
    assert_eq!(rec.last_checkpoint(), Ok(&b"one"[..]));
    // A save whose check after writing failed: its slot is not the last checkpoint's.
    let refused = Err(AgentError::Corrupted(Corruption::Belief));
    assert_eq!(
        save(&mut rec, 1, 0.9, b"bad", refused),
        Err(SaveError::Corrupted(Corruption::Belief))
    );
    assert_eq!(rec.last_checkpoint(), Ok(&b"one"[..]));
    assert_eq!(save(&mut rec, 1, 0.9, b"two", Ok(3)), Ok(()));
    assert_eq!(rec.last_checkpoint(), Ok(&b"two"[..]));
    assert_eq!(save(&mut rec, 2, 0.81, b"six", Ok(3)), Ok(()));
    assert_eq!(rec.last_checkpoint(), Ok(&b"six"[..]));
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
    assert_eq!(find(&mut RamSlots::new(&mut buf[..])), None);
    {
        let mut store = RamSlots::new(&mut buf[..]);
        let mut rec = Recovery::new(&mut store, &mut [], 7, nothing);
        save(&mut rec, 4, 0.5, b"four", Ok(4)).unwrap();
        save(&mut rec, 5, 0.25, b"five!", Ok(5)).unwrap();
    }
    let f = find(&mut RamSlots::new(&mut buf[..])).unwrap();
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
    // A reset while the next save was writing: that slot's record is gone, the other is found.
    buf[HALF + RECORD_BYTES] ^= 1;
    buf[HALF] = 0;
    let mut store = RamSlots::new(&mut buf[..]);
    assert_eq!(find(&mut store).map(|f| (f.slot, f.record.t)), Some((0, 4)));
    clear(&mut store).unwrap();
    assert_eq!(find(&mut store), None);
}

#[test]
fn a_frame_is_not_the_last_checkpoint_until_it_is_committed() {
    let mut buf = [0u8; 2 * HALF];
    let mut store = RamSlots::new(&mut buf[..]);
    let mut rec = Recovery::new(&mut store, &mut [], 0, nothing);
    save(&mut rec, 0, 1.0, b"one", Ok(3)).unwrap();
    rec.save_with(1, 0.5, &sum(1), write(b"two", Ok(3)))
        .unwrap();
    assert_eq!(rec.last_checkpoint(), Ok(&b"one"[..]));
    rec.commit().unwrap();
    assert_eq!(rec.last_checkpoint(), Ok(&b"two"[..]));
    // A reset between the save and the commit finds the earlier record.
    rec.save_with(2, 0.25, &sum(2), write(b"six", Ok(3)))
        .unwrap();
    assert_eq!(find(&mut store).map(|f| f.record.t), Some(1));
}

#[test]
fn a_damaged_record_is_not_found() {
    let mut buf = [0u8; 2 * HALF];
    {
        let mut store = RamSlots::new(&mut buf[..]);
        let mut rec = Recovery::new(&mut store, &mut [], 0, nothing);
        save(&mut rec, 0, 1.0, b"x", Ok(1)).unwrap();
        assert!(find(&mut store).is_some());
    }
    for bit in 0..RECORD_BYTES * 8 {
        let mut b = buf;
        b[bit / 8] ^= 1 << (bit % 8);
        assert_eq!(find(&mut RamSlots::new(&mut b[..])), None, "bit {bit}");
    }
}

#[test]
fn a_record_is_resumed_at_most_max_resumes_times() {
    let mut buf = [0u8; 2 * HALF];
    let mut store = RamSlots::new(&mut buf[..]);
    {
        let mut rec = Recovery::new(&mut store, &mut [], 2, nothing);
        save(&mut rec, 3, 0.5, b"x", Ok(1)).unwrap();
    }
    for n in 0..MAX_RESUMES {
        let f = find(&mut store).unwrap();
        assert_eq!(f.record.resumes, n);
        let mut r = Recovery::resume(&mut store, &mut [], &f, nothing).unwrap();
        assert_eq!(r.episode(), 2);
        assert_eq!(r.last_checkpoint(), Ok(&b"x"[..]));
    }
    let f = find(&mut store).unwrap();
    assert!(Recovery::resume(&mut store, &mut [], &f, nothing).is_none());
    // A save after a resume starts the count again, in the other slot.
    let mut r = Recovery::new(&mut store, &mut [], 2, nothing);
    assert_eq!(r.last_checkpoint(), Err(LoadError::Empty));
    save(&mut r, 4, 0.25, b"y", Ok(1)).unwrap();
    let g = find(&mut store).unwrap();
    assert_eq!(
        (g.record.t, g.record.resumes, g.slot, g.seq),
        (4, 0, f.slot ^ 1, f.seq + 1)
    );
}

#[test]
fn a_written_through_device_stages_the_frame_and_writes_whole_granules() {
    let mut dev = Device::new();
    let mut scratch = [0u8; 64];
    let mut rec = Recovery::new(&mut dev, &mut scratch, 1, nothing);
    save(&mut rec, 0, 1.0, b"seventeen bytes!!", Ok(17)).unwrap();
    save(&mut rec, 1, 0.5, b"two", Ok(3)).unwrap();
    assert_eq!(rec.last_checkpoint(), Ok(&b"two"[..]));
    let f = find(&mut dev).unwrap();
    assert_eq!((f.slot, f.len, f.record.t), (1, 3, 1));
    // The frame starts after the record padded to the granule.
    assert_eq!(&dev.bytes[0][64..81], b"seventeen bytes!!");
    assert_eq!(&dev.bytes[1][64..67], b"two");
    // A resume reads the frame back through the driver.
    let mut scratch = [0u8; 64];
    let mut rec = Recovery::resume(&mut dev, &mut scratch, &f, nothing).unwrap();
    assert_eq!(rec.last_checkpoint(), Ok(&b"two"[..]));
}

#[test]
fn a_device_without_scratch_or_room_is_refused_with_a_typed_error() {
    let mut dev = Device::new();
    let mut rec = Recovery::new(&mut dev, &mut [], 0, nothing);
    assert_eq!(
        rec.save_with(0, 1.0, &sum(0), write(b"x", Ok(1))),
        Err(SaveError::Storage(StorageError::TooSmall))
    );
    // A frame larger than the slot: the agent is handed the room there is, and refuses.
    let mut scratch = [0u8; 256];
    let mut rec = Recovery::new(&mut dev, &mut scratch, 0, nothing);
    let too_big = |s: &mut [u8]| {
        assert_eq!(s.len(), 128 - 64);
        Err(AgentError::Checkpoint(
            shm_core::checkpoint::CheckpointError::Capacity,
        ))
    };
    assert!(matches!(
        rec.save_with(0, 1.0, &sum(0), too_big),
        Err(SaveError::Agent(_))
    ));
}

#[test]
fn failing_or_garbled_storage_loses_no_committed_step() {
    let mut dev = Device::new();
    let mut scratch = [0u8; 64];
    {
        let mut rec = Recovery::new(&mut dev, &mut scratch, 0, nothing);
        save(&mut rec, 0, 1.0, b"one", Ok(3)).unwrap();
        save(&mut rec, 1, 0.5, b"two", Ok(3)).unwrap();
    }
    let committed = find(&mut dev).unwrap();
    assert_eq!(committed.record.t, 1);
    // Writes fail: the save is refused with the device's error, nothing to restore in the
    // run, and the committed record is untouched for a resume.
    dev.fail_writes = true;
    {
        let mut scratch = [0u8; 64];
        let mut rec = Recovery::new(&mut dev, &mut scratch, 0, nothing);
        assert_eq!(
            rec.save_with(2, 0.25, &sum(2), write(b"six", Ok(3))),
            Err(SaveError::Storage(StorageError::Device))
        );
        assert_eq!(rec.last_checkpoint(), Err(LoadError::Empty));
    }
    dev.fail_writes = false;
    assert_eq!(find(&mut dev), Some(committed));
    // Reads fail: no record is found (nothing is resumed from bytes that were not read), and
    // a resumed recovery reports the failed read as a typed error.
    dev.fail_reads = true;
    assert_eq!(find(&mut dev), None);
    dev.fail_reads = false;
    let mut scratch = [0u8; 64];
    let mut rec = Recovery::resume(&mut dev, &mut scratch, &committed, nothing).unwrap();
    assert_eq!(rec.last_checkpoint(), Ok(&b"two"[..]));
    dev.fail_reads = true;
    let mut scratch = [0u8; 64];
    let mut rec = Recovery::new(&mut dev, &mut scratch, 0, nothing);
    rec.last = committed.slot;
    rec.len = committed.len;
    assert_eq!(
        rec.last_checkpoint(),
        Err(LoadError::Storage(StorageError::Device))
    );
    // Reads return garbage: every record fails its CRC-32 and none is found.
    dev.fail_reads = false;
    dev.flip_reads = true;
    assert_eq!(find(&mut dev), None);
    dev.flip_reads = false;
    assert_eq!(
        find(&mut dev).map(|f| (f.record.t, f.record.resumes)),
        Some((1, 1))
    );
}

#[test]
fn a_resume_copies_its_slot_and_leaves_the_one_it_resumes_from_as_it_was() {
    let mut dev = Device::new();
    let mut scratch = [0u8; 64];
    {
        let mut rec = Recovery::new(&mut dev, &mut scratch, 3, nothing);
        save(&mut rec, 0, 1.0, b"one", Ok(3)).unwrap();
        save(&mut rec, 1, 0.5, b"seventeen bytes!!", Ok(17)).unwrap();
    }
    let f = find(&mut dev).unwrap();
    let resumed_from = dev.bytes[f.slot];
    // Storage refuses the copy: no resume, and the slot found is the one it was.
    dev.fail_writes = true;
    assert!(Recovery::resume(&mut dev, &mut scratch, &f, nothing).is_none());
    dev.fail_writes = false;
    assert_eq!(find(&mut dev), Some(f));
    {
        let mut rec = Recovery::resume(&mut dev, &mut scratch, &f, nothing).unwrap();
        assert_eq!(rec.last_checkpoint(), Ok(&b"seventeen bytes!!"[..]));
    }
    // The copy, in whole granules, under a record of one more resume and the next sequence
    // number; the slot resumed from is not written.
    assert_eq!(dev.bytes[f.slot], resumed_from);
    let g = find(&mut dev).unwrap();
    let counted = Record {
        resumes: 1,
        ..f.record
    };
    assert_eq!(
        (g.slot, g.seq, g.len, g.record),
        (f.slot ^ 1, f.seq + 1, 17, counted)
    );
    assert_eq!(&dev.bytes[g.slot][64..81], b"seventeen bytes!!");
    // The copy is the last checkpoint: the next save goes over the slot resumed from.
    let mut rec = Recovery::resume(&mut dev, &mut scratch, &g, nothing).unwrap();
    save(&mut rec, 2, 0.25, b"six", Ok(3)).unwrap();
    let h = find(&mut dev).unwrap();
    assert_eq!((h.slot, h.seq, h.record.resumes), (g.slot, g.seq + 2, 0));
    // A slot that is no longer the later valid one is not resumed: its copy would go over it.
    assert!(Recovery::resume(&mut dev, &mut scratch, &g, nothing).is_none());
    assert_eq!(find(&mut dev), Some(h));
}
