//! [`export_agent!`](crate::export_agent): one line gives a configuration the full C interface.
//!
//! The functions it defines are the ones every exported agent has (`shm_ext78_*` and
//! `shm_cuprite_*` are two invocations in this crate, `shm_vent_*` one in the vent crate,
//! `ffi/vent`), named `shm_<name>_<operation>` through `export_name`, so that a user's
//! `staticlib` crate exports its own configuration with the same contracts, status codes and
//! checkpoint frames; [`export_common!`](crate::export_common) adds, once per library, the
//! functions that belong to no agent. The header comes from cbindgen with
//! macro expansion (`[parse.expand]`; see `docs/porting.md`, "Your language").

/// Exports the functions a C library of agents has once, whatever its agents:
/// `shm_status_message` and `shm_episode_seeds`, and the constants `SHM_MAX_RESUMES`,
/// `SHM_WRITE_UNIT`, `SHM_CHECKPOINT_HEADER_BYTES` and `SHM_MAX_HYPOTHESES`, in a module
/// `common`. One invocation per
/// static library (shm-ffi's own, with its benchmark agents; a user's crate, beside its
/// `export_agent!` lines).
#[macro_export]
macro_rules! export_common {
    () => {
        /// The functions every C library of agents has once.
        pub mod common {
            /// Resumes from one mission record after which `mission_resume` refuses
            /// (`SHM_STATUS_RESET_LOOP`).
            pub const SHM_MAX_RESUMES: u32 = 3;
            const _: () = assert!(SHM_MAX_RESUMES == $crate::mission_types::SHM_MAX_RESUMES);

            /// Bytes every storage write of the mission runtime is a multiple of (offset and
            /// length): a device whose program unit divides it is served.
            pub const SHM_WRITE_UNIT: usize = 64;
            const _: () = assert!(SHM_WRITE_UNIT == $crate::mission_types::SHM_WRITE_UNIT);

            /// Bytes of the configuration header every checkpoint of `shm_<agent>_save` starts
            /// with (magic "SHMC", version, the configuration's identity, CRC-32; see
            /// `docs/integration.md`); the core's checkpoint frame follows it.
            pub const SHM_CHECKPOINT_HEADER_BYTES: usize = 20;
            const _: () = assert!(SHM_CHECKPOINT_HEADER_BYTES == $crate::identity::HEADER_BYTES);

            /// Capacity of `shm_hypotheses.p`: the most investigation hypotheses an agent
            /// reports (`shm_<agent>_hypotheses`).
            pub const SHM_MAX_HYPOTHESES: usize = 8;
            const _: () = assert!(SHM_MAX_HYPOTHESES == $crate::status::REPORTED_HYPOTHESES);

            /// The message of a status code (a static NUL-terminated string; "unknown status"
            /// for a value that is no `shm_status`). Takes the code as an integer, so that any
            /// value is safe to pass.
            #[export_name = "shm_status_message"]
            pub extern "C" fn status_message(status: i32) -> *const ::core::ffi::c_char {
                $crate::status::message_ptr(status)
            }

            /// The (world, agent) seeds of episode `index` of a run seeded with `seed`: the
            /// streams the firmware's episodes use (`shm_core::rng::trial_seeds`).
            ///
            /// # Safety
            /// `out_world` and `out_agent` are null or valid for writing one `uint64_t` each.
            #[export_name = "shm_episode_seeds"]
            pub unsafe extern "C" fn episode_seeds(
                seed: u64,
                index: u64,
                out_world: *mut u64,
                out_agent: *mut u64,
            ) -> $crate::ShmStatus {
                // SAFETY: the caller's contract is `episode_seeds`'s.
                unsafe { $crate::episode_seeds(seed, index, out_world, out_agent) }
            }
        }
    };
}

/// Exports a configuration (a type implementing `shm_missions::config::Configuration`) to C
/// as `shm_<name>_*`.
///
/// ```ignore
/// shm_ffi::export_agent!(rover, my_crate::RoverConfig);
/// ```
///
/// defines `shm_rover_block_size`, `_block_align`, `_observation_len`,
/// `_checkpoint_capacity`, `_max_steps`, `_run_seed`, `_init`, `_decide`, `_last_decision`,
/// `_observe`, `_last_observation_error`, `_save`, `_load`, `_belief_digest`, `_steps`,
/// `_discount`, and the flight
/// runtime's `_slot_bytes`, `_scratch_bytes`, `_mission_run`, `_mission_boot` and
/// `_mission_resume` (the caller's platform and storage, see [`crate::mission`]) in a module
/// `name` (so that Rust code calls them as `name::decide`).
///
/// Two optional parts follow the type, in this order:
/// * `blob = |problem, bytes| ...` replaces `init(block, len, seed)` with
///   `init(block, len, seed, blob, blob_len)`: the closure builds the scenario from the caller's
///   bytes (copied into the block, so the caller may free them) and returns
///   `Result<(), ShmStatus>`;
/// * `world` adds `_world_start`, `_world_step` and `_world_terminal`: the configuration's
///   simulated world inside the block, for test programs that stand in for a rover. A flight
///   build leaves it out and has no `world` symbol to call by mistake.
#[macro_export]
macro_rules! export_agent {
    (@agent $name:ident, $cfg:ty, [$($init:tt)*], [$($world:tt)*]) => {
        #[doc = concat!(" The C interface of `", stringify!($name), "`: the functions `shm_", stringify!($name), "_*`.")]
        pub mod $name {
            // The caller's names: the type and the blob closure are written in its scope.
            #[allow(unused_imports)]
            use super::*;
            use ::core::ffi::c_void;
            use $crate::{ShmDecision, ShmStatus};

            type Cfg = $cfg;

            #[doc = concat!(" Bytes of a ", stringify!($name), " block.")]
            #[export_name = concat!("shm_", stringify!($name), "_block_size")]
            pub extern "C" fn block_size() -> usize {
                $crate::block::block_size::<Cfg>()
            }

            #[doc = concat!(" Alignment of a ", stringify!($name), " block, in bytes.")]
            #[export_name = concat!("shm_", stringify!($name), "_block_align")]
            pub extern "C" fn block_align() -> usize {
                $crate::block::block_align::<Cfg>()
            }

            #[doc = concat!(" Components of a ", stringify!($name), " observation vector (`float`).")]
            #[export_name = concat!("shm_", stringify!($name), "_observation_len")]
            pub extern "C" fn observation_len() -> usize {
                $crate::block::observation_len::<Cfg>()
            }

            #[doc = concat!(" Bytes that hold the largest ", stringify!($name), " checkpoint (its header included).")]
            #[export_name = concat!("shm_", stringify!($name), "_checkpoint_capacity")]
            pub extern "C" fn checkpoint_capacity() -> usize {
                $crate::block::checkpoint_capacity::<Cfg>()
            }

            /// The configuration's episode length limit.
            #[export_name = concat!("shm_", stringify!($name), "_max_steps")]
            pub extern "C" fn max_steps() -> u32 {
                u32::from(<Cfg as $crate::Configuration>::MISSION.max_steps)
            }

            /// The configuration's run seed (episode `i` uses `shm_episode_seeds(seed, i, ..)`).
            #[export_name = concat!("shm_", stringify!($name), "_run_seed")]
            pub extern "C" fn run_seed() -> u64 {
                <Cfg as $crate::Configuration>::SEED
            }

            $crate::export_agent!($($init)*);

            /// Plans from the current belief with the configuration's budget; the action goes
            /// to `*out_action`. `SHM_STATUS_OUT_OF_ORDER` if the last decision was not
            /// observed yet.
            ///
            /// # Safety
            #[doc = concat!(" ", "`block` is null or a block of at least ", "`shm_", stringify!($name), "_block_size()`", " bytes whose first 8 bytes")]
            /// are initialised (a block passed to init, or cleared memory); `out_action` is
            /// null or valid for one write.
            #[export_name = concat!("shm_", stringify!($name), "_decide")]
            pub unsafe extern "C" fn decide(block: *mut c_void, out_action: *mut u8) -> ShmStatus {
                // SAFETY: the caller's contract is `block::decide`'s.
                unsafe { $crate::block::decide::<Cfg>(block, out_action) }
            }

            /// The last decision's action, Q value, search counters and fallback reason.
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `out` is null or valid for writing one `shm_decision`.")]
            #[export_name = concat!("shm_", stringify!($name), "_last_decision")]
            pub unsafe extern "C" fn last_decision(
                block: *mut c_void,
                out: *mut ShmDecision,
            ) -> ShmStatus {
                // SAFETY: the caller's contract is `block::last_decision`'s.
                unsafe { $crate::block::last_decision::<Cfg>(block, out) }
            }

            /// Folds the observation of the executed `action` into the belief: `obs_len` floats
            #[doc = concat!(" at `obs` (", "`shm_", stringify!($name), "_observation_len()`", " of them for a sensing action; 0, `obs` may be")]
            /// null, for an action that does not sense). `*out_deprived` (if not null) becomes
            /// 1 if every particle found the observation impossible (the update was a
            /// prediction only).
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `obs` is null or valid for reading `obs_len` floats;")]
            /// `out_deprived` is null or valid for one write.
            #[export_name = concat!("shm_", stringify!($name), "_observe")]
            pub unsafe extern "C" fn observe(
                block: *mut c_void,
                action: u8,
                obs: *const f32,
                obs_len: usize,
                out_deprived: *mut u8,
            ) -> ShmStatus {
                // SAFETY: the caller's contract is `block::observe`'s.
                unsafe { $crate::block::observe::<Cfg>(block, action, obs, obs_len, out_deprived) }
            }

            /// Why the last observe on `block` refused its observation
            /// (`SHM_STATUS_BAD_OBSERVATION`, or `SHM_STATUS_BAD_ACTION` for an action that does
            /// not exist): non-finite, out of range, subnormal, wrong length, no such action, an
            /// observation for an action that does not sense. `SHM_OBSERVATION_ERROR_NONE` if
            /// it was accepted or refused for another reason (null pointer, aliased buffer, out
            /// of order, integrity check), and after init, load and the mission functions.
            ///
            /// # Safety
            #[doc = concat!(" `block` as for ", "`shm_", stringify!($name), "_decide`", " (only read); `out` is null or valid for one write.")]
            #[export_name = concat!("shm_", stringify!($name), "_last_observation_error")]
            pub unsafe extern "C" fn last_observation_error(
                block: *const c_void,
                out: *mut $crate::ShmObservationError,
            ) -> ShmStatus {
                // SAFETY: the caller's contract is `block::last_observation_error`'s.
                unsafe { $crate::block::last_observation_error::<Cfg>(block, out) }
            }

            #[doc = concat!(" Writes a checkpoint to `buf[0..cap]` (at most ", "`shm_", stringify!($name), "_checkpoint_capacity()`", " bytes:")]
            /// the configuration header, `SHM_CHECKPOINT_HEADER_BYTES`, then the core's frame);
            /// its length goes to `*written` (0 on refusal).
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `buf` is null or valid for writing `cap` bytes;")]
            /// `written` is null or valid for one write.
            #[export_name = concat!("shm_", stringify!($name), "_save")]
            pub unsafe extern "C" fn save(
                block: *mut c_void,
                buf: *mut u8,
                cap: usize,
                written: *mut usize,
            ) -> ShmStatus {
                // SAFETY: the caller's contract is `block::save`'s.
                unsafe { $crate::block::save::<Cfg>(block, buf, cap, written) }
            }

            /// Resumes from the checkpoint in `buf[0..len]` (validated completely first: the
            /// configuration header, a checkpoint of another configuration being
            /// `SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION` before any other check, then frame,
            /// CRC, tag, weights, states; on refusal the block is unchanged).
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `buf` is null or valid for reading `len` bytes.")]
            #[export_name = concat!("shm_", stringify!($name), "_load")]
            pub unsafe extern "C" fn load(block: *mut c_void, buf: *const u8, len: usize) -> ShmStatus {
                // SAFETY: the caller's contract is `block::load`'s.
                unsafe { $crate::block::load::<Cfg>(block, buf, len) }
            }

            /// The CRC-32 digest of the belief (the `digest=` of the trace lines).
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `out` is null or valid for one write.")]
            #[export_name = concat!("shm_", stringify!($name), "_belief_digest")]
            pub unsafe extern "C" fn belief_digest(block: *mut c_void, out: *mut u32) -> ShmStatus {
                // SAFETY: the caller's contract is `block::query`'s.
                unsafe { $crate::block::query::<Cfg, _>(block, out, |b| Ok(b.digest())) }
            }

            /// P(h | data) over the agent's investigation hypotheses (`count` 0 for an agent
            /// whose belief has none): which hypothesis the data support, and how strongly.
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `out` is null or valid for writing one `shm_hypotheses`.")]
            #[export_name = concat!("shm_", stringify!($name), "_hypotheses")]
            pub unsafe extern "C" fn hypotheses(
                block: *mut c_void,
                out: *mut $crate::status::ShmHypotheses,
            ) -> ShmStatus {
                // SAFETY: the caller's contract is `block::query`'s.
                unsafe { $crate::block::query::<Cfg, _>(block, out, |b| Ok(b.hypotheses())) }
            }

            /// Steps since the mission started (restored by load).
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `out` is null or valid for one write.")]
            #[export_name = concat!("shm_", stringify!($name), "_steps")]
            pub unsafe extern "C" fn steps(block: *mut c_void, out: *mut u32) -> ShmStatus {
                // SAFETY: the caller's contract is `block::query`'s.
                unsafe { $crate::block::query::<Cfg, _>(block, out, |b| Ok(b.steps())) }
            }

            /// The scenario's discount factor γ.
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `out` is null or valid for one write.")]
            #[export_name = concat!("shm_", stringify!($name), "_discount")]
            pub unsafe extern "C" fn discount(block: *mut c_void, out: *mut f32) -> ShmStatus {
                // SAFETY: the caller's contract is `block::query`'s.
                unsafe { $crate::block::query::<Cfg, _>(block, out, |b| Ok(b.discount())) }
            }

            #[doc = concat!(" Bytes of one checkpoint slot of ", stringify!($name), " in mission storage (a memory-mapped")]
            /// storage needs twice this; a driver's slots this each).
            #[export_name = concat!("shm_", stringify!($name), "_slot_bytes")]
            pub extern "C" fn slot_bytes() -> usize {
                $crate::mission::slot_bytes::<Cfg>()
            }

            /// Bytes of the scratch buffer a driver storage needs (one frame, padded).
            #[export_name = concat!("shm_", stringify!($name), "_scratch_bytes")]
            pub extern "C" fn scratch_bytes() -> usize {
                $crate::mission::scratch_bytes::<Cfg>()
            }

            /// Runs episode `episode` of the mission with the flight runtime: the agent starts
            /// from the agent seed `seed`, decides every step under the per-step deadline, the
            /// platform executes and observes, and with `storage` (null: none) the agent is
            /// checkpointed after every step into the slot that does not hold the last
            /// checkpoint, restored when an integrity check fails, and the step committed after
            /// `on_event` (null: none) saw it. The summary goes to `*out` (null: not wanted).
            /// Everything is checked before the first step; see `shm_ffi::mission`.
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`, and no callback calls any function on")]
            /// `block` during the mission; `platform` is null or valid for reading one
            /// `shm_platform` whose callbacks are valid to call with its `ctx`; `storage` is null
            /// or valid for reading one `shm_storage` whose buffers are valid for the bytes it
            /// states and used by nothing else during the mission; `on_event` is null or valid to
            /// call with `event_ctx`; `out` is null or valid for one write.
            #[export_name = concat!("shm_", stringify!($name), "_mission_run")]
            #[allow(clippy::too_many_arguments)]
            pub unsafe extern "C" fn mission_run(
                block: *mut c_void,
                episode: u32,
                seed: u64,
                platform: *const $crate::ShmPlatform,
                storage: *const $crate::ShmStorage,
                on_event: $crate::mission_types::ShmOnEventFn,
                event_ctx: *mut c_void,
                out: *mut $crate::ShmSummary,
            ) -> ShmStatus {
                // SAFETY: the caller's contract is `mission::run`'s.
                unsafe {
                    $crate::mission::run::<Cfg>(
                        block, episode, seed, platform, storage, on_event, event_ctx, out, REBUILD,
                    )
                }
            }

            /// At start, after a start for `cause` (an `shm_reset_cause`): whether `storage`
            /// holds a mission to resume. `SHM_STATUS_OK` with its record in `*out` (null: not
            /// wanted), or `SHM_STATUS_NO_CHECKPOINT`, or
            /// `SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION` when the record to resume is another
            /// configuration's. After a power-on on storage that is not persistent the slots are
            /// cleared and nothing is resumed.
            ///
            /// # Safety
            #[doc = concat!(" `storage` as for ", "`shm_", stringify!($name), "_mission_run`", "; `out` is null or valid for one write.")]
            #[export_name = concat!("shm_", stringify!($name), "_mission_boot")]
            pub unsafe extern "C" fn mission_boot(
                storage: *const $crate::ShmStorage,
                cause: i32,
                out: *mut $crate::ShmFound,
            ) -> ShmStatus {
                // SAFETY: the caller's contract is `mission::boot_storage`'s.
                unsafe { $crate::mission::boot_storage::<Cfg>(storage, cause, out) }
            }

            /// Resumes the mission whose later valid record `storage` holds (after a reset): the
            /// agent from its checkpoint (validated completely; slots of another configuration
            /// are `SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION`, storage untouched), the steps
            /// after it against the platform as in
            #[doc = concat!(" ", "`shm_", stringify!($name), "_mission_run`", ". At most `SHM_MAX_RESUMES` resumes from one record")]
            /// (`SHM_STATUS_RESET_LOOP`). The episode goes to `*out_episode`, the summary to
            /// `*out` (each null: not wanted).
            ///
            /// # Safety
            #[doc = concat!(" As ", "`shm_", stringify!($name), "_mission_run`", "; `out_episode` is null or valid for one write.")]
            #[export_name = concat!("shm_", stringify!($name), "_mission_resume")]
            #[allow(clippy::too_many_arguments)]
            pub unsafe extern "C" fn mission_resume(
                block: *mut c_void,
                platform: *const $crate::ShmPlatform,
                storage: *const $crate::ShmStorage,
                on_event: $crate::mission_types::ShmOnEventFn,
                event_ctx: *mut c_void,
                out_episode: *mut u32,
                out: *mut $crate::ShmSummary,
            ) -> ShmStatus {
                // SAFETY: the caller's contract is `mission::resume`'s.
                unsafe {
                    $crate::mission::resume::<Cfg>(
                        block, platform, storage, on_event, event_ctx, out_episode, out, REBUILD,
                    )
                }
            }

            $crate::export_agent!($($world)*);
        }
    };

    (@none $name:ident) => {};

    (@init $name:ident) => {
        /// How the mission runtime rebuilds the scenario's tables after a failed table check:
        /// the configuration's own construction.
        const REBUILD: $crate::mission::Rebuild<<Cfg as $crate::Configuration>::Scenario> =
            <Cfg as $crate::Configuration>::init_problem;

        #[doc = concat!(" Builds the ", stringify!($name), " scenario and agent in `block` (`len` bytes) and")]
        /// starts the mission from the agent seed `seed`. On failure the block is marked so
        /// that every other call returns `SHM_STATUS_INIT_FAILED` (or `SHM_STATUS_SHORT_BUFFER`
        /// was returned and, if `len` ≥ 8, the block marked the same way).
        ///
        /// # Safety
        /// `block` is null or valid for reading and writing `len` bytes, used by no other call
        /// at the same time.
        #[export_name = concat!("shm_", stringify!($name), "_init")]
        pub unsafe extern "C" fn init(block: *mut c_void, len: usize, seed: u64) -> ShmStatus {
            // SAFETY: the caller's contract is `block::init`'s.
            unsafe { $crate::block::init::<Cfg>(block, len, seed) }
        }
    };

    (@init $name:ident, $build:expr) => {
        /// How the mission runtime rebuilds the scenario's tables after a failed table check:
        /// it cannot (they came from the caller's blob), so the step is unrecovered and the
        /// caller inits the block again.
        const REBUILD: $crate::mission::Rebuild<<Cfg as $crate::Configuration>::Scenario> =
            $crate::mission::refuse_rebuild;

        #[doc = concat!(" Builds the ", stringify!($name), " scenario from the model blob `blob[0..blob_len]`")]
        /// (validated completely, then copied into the block, so the blob may be freed
        /// afterwards), then the agent, and starts the mission from the agent seed `seed`. A
        /// refused blob is `SHM_STATUS_SCENARIO_REFUSED` and marks the block as a failed init.
        ///
        /// # Safety
        /// `block` is null or valid for reading and writing `len` bytes, used by no other call
        /// at the same time; `blob` is null or valid for reading `blob_len` bytes.
        #[export_name = concat!("shm_", stringify!($name), "_init")]
        pub unsafe extern "C" fn init(
            block: *mut c_void,
            len: usize,
            seed: u64,
            blob: *const u8,
            blob_len: usize,
        ) -> ShmStatus {
            // The user's closure, outside the unsafe block (its code is not unsafe code).
            let build = $build;
            // SAFETY: the caller's contract is `block::init_from_blob`'s.
            unsafe { $crate::block::init_from_blob::<Cfg>(block, len, seed, blob, blob_len, build) }
        }
    };

    (@world $name:ident) => {
        /// Starts a simulated world in the block: the true state drawn from the world seed
        /// `seed`.
        ///
        /// # Safety
        #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`.")]
        #[export_name = concat!("shm_", stringify!($name), "_world_start")]
        pub unsafe extern "C" fn world_start(block: *mut c_void, seed: u64) -> ShmStatus {
            // SAFETY: the caller's contract is `block::world_start`'s.
            unsafe { $crate::block::world_start::<Cfg>(block, seed) }
        }

        /// Executes `action` in the simulated world: the observation (`*out_obs_len` floats
        /// written to `out_obs`, 0 for an action that does not sense), the reward, and whether
        /// the new true state is terminal.
        ///
        /// # Safety
        #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `out_obs` is valid for writing `obs_cap` floats (or null")]
        /// with `obs_cap` 0); the other outputs are null or valid for one write each.
        #[export_name = concat!("shm_", stringify!($name), "_world_step")]
        pub unsafe extern "C" fn world_step(
            block: *mut c_void,
            action: u8,
            out_obs: *mut f32,
            obs_cap: usize,
            out_obs_len: *mut usize,
            out_reward: *mut f32,
            out_terminal: *mut u8,
        ) -> ShmStatus {
            // SAFETY: the caller's contract is `block::world_step`'s.
            unsafe {
                $crate::block::world_step::<Cfg>(
                    block,
                    action,
                    out_obs,
                    obs_cap,
                    out_obs_len,
                    out_reward,
                    out_terminal,
                )
            }
        }

        /// Whether the simulated world's true state is terminal.
        ///
        /// # Safety
        #[doc = concat!(" As ", "`shm_", stringify!($name), "_decide`", " for `block`; `out` is null or valid for one write.")]
        #[export_name = concat!("shm_", stringify!($name), "_world_terminal")]
        pub unsafe extern "C" fn world_terminal(block: *mut c_void, out: *mut u8) -> ShmStatus {
            // SAFETY: the caller's contract is `block::query`'s.
            unsafe { $crate::block::query::<Cfg, _>(block, out, |b| b.world_terminal()) }
        }
    };

    ($name:ident, $cfg:ty, blob = $build:expr, world $(,)?) => {
        $crate::export_agent!(@agent $name, $cfg, [@init $name, $build], [@world $name]);
    };
    ($name:ident, $cfg:ty, blob = $build:expr $(,)?) => {
        $crate::export_agent!(@agent $name, $cfg, [@init $name, $build], [@none $name]);
    };
    ($name:ident, $cfg:ty, world $(,)?) => {
        $crate::export_agent!(@agent $name, $cfg, [@init $name], [@world $name]);
    };
    ($name:ident, $cfg:ty $(,)?) => {
        $crate::export_agent!(@agent $name, $cfg, [@init $name], [@none $name]);
    };
}
