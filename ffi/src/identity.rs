//! The configuration header: what the C interface puts in front of the bytes it hands out, so
//! that a checkpoint or a mission slot of one configuration is refused by another with its own
//! status (`SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION`) before any other check of the
//! checkpoint, rather than with whatever the other configuration's decoder trips over first.
//!
//! The core's checkpoint frame (`shm_core::checkpoint`, inside a `shm_core::codec` frame) names
//! the mission (its tag) but not the configuration: two configurations of one scenario read
//! each other's frames, and a frame of another scenario fails on its particle count, a state or
//! its payload. The header is the C interface's own, so the core and the flight runtime (and
//! their firmware images) are untouched by it.
//!
//! ```text
//! offset  size  field
//! 0       4     magic "SHMC"
//! 4       2     header version, u16 little-endian (HEADER_VERSION, 1)
//! 6       2     reserved, 0
//! 8       8     configuration identity, u64 little-endian: the 64-bit FNV-1a hash of the
//!               configuration's name (`Configuration::NAME`, e.g. "ext78"), the block's magic
//!               word (`block::magic_of`)
//! 16      4     CRC-32 (IEEE 802.3, `shm_core::codec::crc32`) of bytes 0 .. 16, u32 little-endian
//! ```
//!
//! * A checkpoint (`shm_<agent>_save` / `_load`) is the header followed by the core's
//!   checkpoint frame: `SHM_CHECKPOINT_HEADER_BYTES` (20) + the frame, at most
//!   `shm_<agent>_checkpoint_capacity()` bytes in all.
//! * A mission slot (`shm_<agent>_mission_run` and the others) starts with a configuration unit:
//!   the header padded with zeros to `SHM_WRITE_UNIT` (64) bytes; the flight runtime's slot
//!   (its record, then its frame) follows it ([`crate::mission`]).
//!
//! [`check`] tests, in this order: the bytes hold a header, the magic, the CRC, the version and
//! the reserved field (each a damaged or foreign header: `SHM_STATUS_CHECKPOINT_FRAME`), then
//! the identity (`SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION`). The CRC comes before the
//! identity so that a bit flip in the identity reads as damage, not as another configuration.

use shm_core::codec::crc32;

use crate::status::ShmStatus;

/// Bytes of the configuration header. (C sees it as `SHM_CHECKPOINT_HEADER_BYTES`, from
/// `export_common!`.)
///
/// cbindgen:ignore
pub const HEADER_BYTES: usize = 20;

/// The header's first four bytes.
///
/// cbindgen:ignore
pub const HEADER_MAGIC: [u8; 4] = *b"SHMC";

/// The only header version this build reads and writes.
///
/// cbindgen:ignore
pub const HEADER_VERSION: u16 = 1;

/// The header of the configuration whose identity is `id`.
#[must_use]
pub fn encode(id: u64) -> [u8; HEADER_BYTES] {
    let mut h = [0u8; HEADER_BYTES];
    h[0..4].copy_from_slice(&HEADER_MAGIC);
    h[4..6].copy_from_slice(&HEADER_VERSION.to_le_bytes());
    h[8..16].copy_from_slice(&id.to_le_bytes());
    let crc = crc32(&h[..16]);
    h[16..20].copy_from_slice(&crc.to_le_bytes());
    h
}

/// The identity in the header at the start of `bytes`.
///
/// # Errors
/// [`ShmStatus::CheckpointFrame`] if `bytes` does not start with a header of this version
/// whose CRC checks.
pub fn read(bytes: &[u8]) -> Result<u64, ShmStatus> {
    let h = bytes
        .get(..HEADER_BYTES)
        .ok_or(ShmStatus::CheckpointFrame)?;
    let word = |at: usize, n: usize| h.get(at..at + n).ok_or(ShmStatus::CheckpointFrame);
    if word(0, 4)? != HEADER_MAGIC {
        return Err(ShmStatus::CheckpointFrame);
    }
    let mut crc = [0u8; 4];
    crc.copy_from_slice(word(16, 4)?);
    if u32::from_le_bytes(crc) != crc32(word(0, 16)?) {
        return Err(ShmStatus::CheckpointFrame);
    }
    if word(4, 2)? != HEADER_VERSION.to_le_bytes() || word(6, 2)? != [0, 0] {
        return Err(ShmStatus::CheckpointFrame);
    }
    let mut id = [0u8; 8];
    id.copy_from_slice(word(8, 8)?);
    Ok(u64::from_le_bytes(id))
}

/// Checks that `bytes` start with the header of the configuration `id`.
///
/// # Errors
/// [`ShmStatus::CheckpointFrame`] as [`read`]; [`ShmStatus::CheckpointOtherConfiguration`] for
/// a valid header of another configuration.
pub fn check(bytes: &[u8], id: u64) -> Result<(), ShmStatus> {
    if read(bytes)? == id {
        Ok(())
    } else {
        Err(ShmStatus::CheckpointOtherConfiguration)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_header_reads_back_and_names_its_configuration() {
        let h = encode(0x0123_4567_89ab_cdef);
        assert_eq!(&h[..4], b"SHMC");
        assert_eq!(read(&h), Ok(0x0123_4567_89ab_cdef));
        assert_eq!(check(&h, 0x0123_4567_89ab_cdef), Ok(()));
        assert_eq!(check(&h, 7), Err(ShmStatus::CheckpointOtherConfiguration));
    }

    #[test]
    fn every_damaged_header_is_a_frame_error_not_another_configuration() {
        let id = 42;
        let h = encode(id);
        for n in 0..HEADER_BYTES {
            assert_eq!(read(&h[..n]), Err(ShmStatus::CheckpointFrame), "cut at {n}");
        }
        for bit in 0..HEADER_BYTES * 8 {
            let mut bad = h;
            bad[bit / 8] ^= 1 << (bit % 8);
            assert_eq!(
                check(&bad, id),
                Err(ShmStatus::CheckpointFrame),
                "bit {bit}"
            );
        }
        // Another version or a reserved field set, under a valid CRC.
        for (at, v) in [(4, 2u8), (6, 1)] {
            let mut other = h;
            other[at] = v;
            let crc = crc32(&other[..16]);
            other[16..20].copy_from_slice(&crc.to_le_bytes());
            assert_eq!(read(&other), Err(ShmStatus::CheckpointFrame), "byte {at}");
        }
    }
}
