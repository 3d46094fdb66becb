//! What a board does with its storage at start, from its [`ResetCause`]: resume the mission the
//! later valid slot names, or start fresh.
//!
//! The rule, one function for every board:
//! * **Power-on on storage that does not survive power loss** (plain RAM, `.uninit`): the slots'
//!   bytes are whatever the cells settled to, and SRAM can keep its old contents through a short
//!   dip; a record that checks there may be a mission from before the power loss that the ground
//!   has since ended. Nothing is resumed: both slots are cleared and the mission starts fresh.
//! * **Every other start** (watchdog, fault handler, software reset, a cause the board cannot
//!   tell, or power-on on FRAM, MRAM or flash): the later valid slot, if any, is resumed
//!   ([`crate::recovery::find`]); the resume limit ([`crate::recovery::MAX_RESUMES`]) stops a
//!   reset that repeats at the same point.
#![forbid(unsafe_code)]

use crate::platform::ResetCause;
use crate::recovery::{clear, find, Found};
use crate::storage::{SlotStorage, StorageError};

/// Whether the board's slot storage keeps its contents through a power loss.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Retention {
    /// RAM kept across a reset but not a power loss (`.uninit` SRAM).
    ResetOnly,
    /// FRAM, MRAM, flash: contents survive power loss.
    PowerLoss,
}

/// What to do at start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Boot {
    /// Resume the mission this slot names ([`crate::runtime::resume_episode`]).
    Resume(Found),
    /// Start a new mission: storage holds none to resume (and was cleared if it could not be
    /// trusted).
    Fresh,
}

/// Applies the start rule (see the module documentation) to `store` after a start for `cause`.
///
/// # Errors
/// [`StorageError`] if the slots had to be cleared and storage refused; the caller must then
/// not resume from them either.
pub fn boot<S: SlotStorage>(
    store: &mut S,
    cause: ResetCause,
    retention: Retention,
) -> Result<Boot, StorageError> {
    if cause == ResetCause::PowerOn && retention == Retention::ResetOnly {
        clear(store)?;
        return Ok(Boot::Fresh);
    }
    Ok(find(store).map_or(Boot::Fresh, Boot::Resume))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]
mod tests {
    use super::*;
    use crate::record::{encode, Record};
    use crate::runtime::EpisodeSummary;
    use crate::storage::RamSlots;

    /// Two slots whose slot 1 holds a valid record of step 7.
    fn with_record(buf: &mut [u8]) {
        let r = Record {
            episode: 2,
            t: 7,
            resumes: 0,
            disc: 0.5,
            sum: EpisodeSummary::default(),
        };
        let half = buf.len() / 2;
        buf[half..half + crate::record::RECORD_BYTES].copy_from_slice(&encode(&r, 9, 16));
    }

    #[test]
    fn power_on_on_ram_clears_a_valid_record_and_starts_fresh() {
        let mut buf = [0u8; 256];
        with_record(&mut buf);
        let mut s = RamSlots::new(&mut buf);
        assert_eq!(
            boot(&mut s, ResetCause::PowerOn, Retention::ResetOnly),
            Ok(Boot::Fresh)
        );
        assert_eq!(find(&mut s), None, "the stale record is gone");
    }

    #[test]
    fn every_other_start_resumes_the_later_valid_slot() {
        for (cause, retention) in [
            (ResetCause::Watchdog, Retention::ResetOnly),
            (ResetCause::Fault, Retention::ResetOnly),
            (ResetCause::Software, Retention::ResetOnly),
            (ResetCause::Unknown, Retention::ResetOnly),
            (ResetCause::PowerOn, Retention::PowerLoss),
        ] {
            let mut buf = [0u8; 256];
            with_record(&mut buf);
            let mut s = RamSlots::new(&mut buf);
            match boot(&mut s, cause, retention) {
                Ok(Boot::Resume(f)) => {
                    assert_eq!(
                        (f.slot, f.record.t, f.record.episode),
                        (1, 7, 2),
                        "{cause:?}"
                    );
                }
                other => panic!("{cause:?} {retention:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn garbage_storage_starts_fresh() {
        let mut buf = [0xA5u8; 256];
        let mut s = RamSlots::new(&mut buf);
        assert_eq!(
            boot(&mut s, ResetCause::Watchdog, Retention::ResetOnly),
            Ok(Boot::Fresh)
        );
    }
}
