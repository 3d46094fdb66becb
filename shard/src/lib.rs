//! # shm-shard: one long run as many shards, merged back byte for byte
//!
//! The studies (`shm-sim rocksample`), the frontier (`shm-sim frontier`) and the fault campaign
//! (`fault-campaign`) split their work the same way, so a cluster scheduler can run the shards
//! anywhere and in any order:
//!
//! * [`mod@spec`]: which shard a process runs, from `--shard i/n` or, when the flag is absent,
//!   from Slurm's job array (`SLURM_ARRAY_TASK_ID` and its siblings). The flag wins.
//! * [`mod@file`]: a shard file: a header line (the command, its settings, the commit, the shard and
//!   the number of records), the records one per line in a deterministic order, and an end line
//!   with the count and a CRC-32 of the records. It is written to a `.partial` file as the
//!   records come (what [`status`] counts) and renamed into place once complete, so a file that
//!   exists is whole, and a requeued shard writes the same bytes.
//! * [`merge`](mod@merge): reads every shard file, refuses a missing, duplicate, truncated or
//!   edited shard and any that disagrees on the command, the settings or the commit, naming the
//!   file, and hands back the records in shard order for the command to write its outputs.
//! * [`mod@status`]: how far a sharded run is, shard by shard, from the files in its folder.
//!
//! A shard's records are the deterministic part of a run (what does not depend on the machine,
//! the threads or the load): timings are measurements, and a command keeps them beside its
//! shard files, not in them.
#![forbid(unsafe_code)]

pub mod file;
pub mod merge;
pub mod spec;
pub mod status;

pub use file::{commit, Header, ShardWriter};
pub use merge::{merge, Merged};
pub use spec::{resolve, Shard};
