//! The trace lines, formatted identically by the firmware and by the host test.
//!
//! ```text
//! INIT cfg=rs78 ep=0 digest=0x1234abcd
//! STEP cfg=rs78 ep=0 t=0 a=5 r=0 digest=0x89abcdef sims=500 nodes=812 edges=901 parts=1290 depth=9 full=0 [instr=1234560]
//! EPISODE cfg=rs78 ep=0 steps=23 ret=12345 ret_bits=0x4145851f total=20000 terminated=1 deprived=0 plan_failed=0
//! ```
//!
//! Rewards and returns print in thousandths (`r`, `ret`, `total`) and, for the return, as the
//! exact f32 bit pattern. Only the firmware appends ` instr=N upd=M ckpt=K sim=S search=L`
//! (the instructions of the planning step, of the belief update, of saving the recovery
//! checkpoint, of the planning step's longest simulation and of its search loop: the last two
//! feed the worst-case bound of `memory-budget`);
//! everything else must match between targets. A step on which an integrity check failed
//! carries ` recovered=<what>` (and ` unrecovered` if the checkpoint could not be restored);
//! ` unsound` and ` illegal` mark a decision taken from an unsound belief and an executed action
//! that was not legal, and ` blocked` a decided action the executor refused as illegal (it ran
//! the safe action instead): none of these appear in an undisturbed run.
//!
//! After the episodes, a checkpoint-and-restart check prints one line (identical on every
//! target: the checkpoint format is byte-exact):
//!
//! ```text
//! RESTART cfg=ext78 ep=0 at=10 bytes=7214 checkpoint_crc=0x… remaining=41/41 trajectory_crc=0x…/0x… identical=1
//! ```
#![forbid(unsafe_code)]

use crate::line::Line;
use shm_core::agent::{AgentError, Fallback};
use shm_core::checkpoint::CheckpointError;
use shm_core::codec::CodecError;
use shm_core::integrity::Corruption;
use shm_core::planner::{PlanError, Ticks};
use shm_flight::platform::PlatformError;
use shm_flight::record::Record;
use shm_flight::recovery::{Found, LoadError, SaveError};
use shm_flight::runtime::{
    EpisodeSummary, Event, MissionError, RestartError, RestartReport, ResumeError,
};
use shm_flight::storage::StorageError;
use shm_scenarios::cuprite::CupriteError;

/// Formats an [`Event`] (without the instruction count).
pub fn event_line(line: &mut Line, cfg: &str, ep: u64, ev: &Event) {
    line.clear();
    match ev {
        Event::Start { digest } => {
            line.str("INIT")
                .key("cfg")
                .str(cfg)
                .key("ep")
                .u64(ep)
                .key("digest")
                .hex32(*digest);
        }
        Event::Step(r) => {
            line.str("STEP")
                .key("cfg")
                .str(cfg)
                .key("ep")
                .u64(ep)
                .key("t")
                .u64(u64::from(r.t));
            line.key("a")
                .u64(u64::from(r.action))
                .key("r")
                .milli(r.reward);
            line.key("digest").hex32(r.digest);
            // P(h | data) of a belief with hypotheses, to the thousandth, h = 0, 1, …
            for (h, &p) in r.hypotheses.as_slice().iter().enumerate() {
                if h == 0 {
                    line.key("ph");
                } else {
                    line.byte(b',');
                }
                line.milli(p);
            }
            let s = &r.stats;
            line.key("sims")
                .u64(u64::from(s.simulations))
                .key("nodes")
                .u64(u64::from(s.nodes));
            line.key("edges")
                .u64(u64::from(s.edges))
                .key("parts")
                .u64(u64::from(s.particles));
            line.key("depth")
                .u64(u64::from(s.max_depth))
                .key("full")
                .u64(u64::from(s.arena_full));
            if let Some(f) = r.fallback {
                line.key("fallback").str(fallback_name(&f));
            }
            if r.deprived {
                line.str(" deprived");
            }
            if let Some(e) = r.refused {
                line.key("refused").str(agent_error_name(&e));
            }
            if let Some(e) = r.unsaved {
                line.key("unsaved").str(save_error_name(&e));
            }
            if let Some(c) = r.recovered {
                line.key("recovered").str(corruption_name(&c));
            }
            if r.unrecovered {
                line.str(" unrecovered");
            }
            if r.unsound {
                line.str(" unsound");
            }
            if r.blocked {
                line.str(" blocked");
            }
            if r.illegal {
                line.str(" illegal");
            }
        }
    }
}

/// Formats the outcome of a checkpoint-and-restart check of episode `ep`.
pub fn restart_line(line: &mut Line, cfg: &str, ep: u64, r: &Result<RestartReport, RestartError>) {
    line.clear();
    line.str("RESTART").key("cfg").str(cfg).key("ep").u64(ep);
    match r {
        Ok(r) => {
            line.key("at")
                .u64(u64::from(r.at))
                .key("bytes")
                .u64(u64::from(r.bytes));
            line.key("checkpoint_crc").hex32(r.checkpoint_crc);
            line.key("remaining")
                .u64(u64::from(r.remaining[0]))
                .byte(b'/')
                .u64(u64::from(r.remaining[1]));
            line.key("trajectory_crc")
                .hex32(r.trajectory_crc[0])
                .byte(b'/')
                .hex32(r.trajectory_crc[1]);
            line.key("identical").u64(u64::from(r.identical()));
        }
        Err(e) => {
            let name = match e {
                RestartError::Mission(MissionError::Agent(a)) | RestartError::Checkpoint(a) => {
                    agent_error_name(a)
                }
                RestartError::Mission(MissionError::Platform(p)) | RestartError::Platform(p) => {
                    platform_error_name(p)
                }
            };
            line.key("error").str(name).key("identical").u64(0);
        }
    }
}

/// The trace name of a platform's failure.
pub fn platform_error_name(e: &PlatformError) -> &'static str {
    match e {
        PlatformError::Unavailable => "platform_unavailable",
        PlatformError::BadWorld => "bad_world",
    }
}

/// The trace name of a storage failure.
pub fn storage_error_name(e: &StorageError) -> &'static str {
    match e {
        StorageError::OutOfRange => "storage_out_of_range",
        StorageError::Unaligned => "storage_unaligned",
        StorageError::Device => "storage_device",
        StorageError::TooSmall => "storage_too_small",
    }
}

/// The trace name of a checkpoint that could not be saved (`unsaved=` on a STEP line).
pub fn save_error_name(e: &SaveError) -> &'static str {
    match e {
        SaveError::Corrupted(c) => corruption_name(c),
        SaveError::Agent(a) => agent_error_name(a),
        SaveError::Storage(s) => storage_error_name(s),
    }
}

/// The trace name of a decision's fallback reason (`fallback=` on a STEP line).
pub fn fallback_name(f: &Fallback) -> &'static str {
    match f {
        Fallback::NoSimulation => "no_simulation",
        Fallback::IllegalAction => "illegal_action",
        Fallback::Search(PlanError::Config(_)) => "config",
        Fallback::Search(PlanError::EmptyBelief) => "empty_belief",
        Fallback::Search(PlanError::BadProblem) => "bad_problem",
        Fallback::Search(PlanError::NoRoom) => "no_room",
    }
}

/// The trace name of an agent error (`error=` on an ERROR or RESTART line).
pub fn agent_error_name(e: &AgentError) -> &'static str {
    match e {
        AgentError::NotConfigured => "not_configured",
        AgentError::NotStarted => "not_started",
        AgentError::Config(_) => "config",
        AgentError::Belief(_) => "belief",
        AgentError::Observation(_) => "observation",
        AgentError::Checkpoint(CheckpointError::Codec(_)) => "checkpoint_frame",
        AgentError::Checkpoint(CheckpointError::WrongTag) => "checkpoint_tag",
        AgentError::Checkpoint(CheckpointError::Empty) => "checkpoint_empty",
        AgentError::Checkpoint(CheckpointError::Capacity) => "checkpoint_capacity",
        AgentError::Checkpoint(CheckpointError::BadWeights) => "checkpoint_weights",
        AgentError::Checkpoint(CheckpointError::InvalidState) => "checkpoint_state",
        AgentError::Checkpoint(CheckpointError::BadRng) => "checkpoint_rng",
        AgentError::Checkpoint(CheckpointError::OtherBelief) => "checkpoint_belief_kind",
        AgentError::BadProblem => "bad_problem",
        AgentError::Corrupted(c) => corruption_name(c),
    }
}

/// The trace name of what an integrity check found damaged (`RECOVER … what=`).
pub fn corruption_name(c: &Corruption) -> &'static str {
    match c {
        Corruption::Belief => "belief",
        Corruption::NonFinite => "non_finite",
        Corruption::Control => "control",
        Corruption::Tables => "tables",
    }
}

/// The trace name of a refused Cuprite model blob or layout (`init=` on an ERROR line).
pub fn cuprite_error_name(e: &CupriteError) -> &'static str {
    match e {
        CupriteError::Model(_) => "model",
        CupriteError::Layout(_) => "layout",
        CupriteError::Blob(c) => match c {
            CodecError::BufferTooSmall => "blob_buffer_too_small",
            CodecError::Truncated => "blob_truncated",
            CodecError::BadMagic => "blob_magic",
            CodecError::UnsupportedVersion => "blob_version",
            CodecError::WrongKind => "blob_kind",
            CodecError::LengthMismatch => "blob_length",
            CodecError::BadChecksum => "blob_crc",
            CodecError::Malformed => "blob_malformed",
            CodecError::Invalid(_) => "blob_invalid_model",
        },
    }
}

/// The line a configuration prints when its scenario could not be built:
/// `ERROR cfg=<name> init=<error>`.
pub fn init_error_line(line: &mut Line, cfg: &str, error: &str) {
    line.clear();
    line.str("ERROR").key("cfg").str(cfg).key("init").str(error);
}

/// Formats an episode summary.
pub fn summary_line(line: &mut Line, cfg: &str, ep: u64, s: &EpisodeSummary) {
    line.clear();
    line.str("EPISODE")
        .key("cfg")
        .str(cfg)
        .key("ep")
        .u64(ep)
        .key("steps")
        .u64(u64::from(s.steps));
    line.key("ret")
        .milli(s.discounted_return)
        .key("ret_bits")
        .hex32(s.discounted_return.to_bits());
    line.key("total")
        .milli(s.total_reward)
        .key("terminated")
        .u64(u64::from(s.terminated));
    line.key("deprived").u64(u64::from(s.deprivations));
    line.key("plan_failed").u64(u64::from(s.plan_failures));
}

/// Runs the episodes `episodes` through `episode` and hands every trace line to `emit`; with
/// `with_instr` the STEP lines end with ` instr=N` (the planning step's ticks). Returns whether
/// every episode ran without error, and the largest per-step tick count.
pub fn run_episodes<T, E>(
    cfg: &str,
    episodes: core::ops::Range<u64>,
    counter: &mut T,
    with_instr: bool,
    mut episode: E,
    emit: &mut dyn FnMut(&Line),
) -> (bool, u64)
where
    T: Ticks,
    E: FnMut(u64, &mut T, &mut dyn FnMut(&Event)) -> Result<EpisodeSummary, MissionError>,
{
    let mut l = Line::new();
    let mut ok = true;
    let mut worst = 0u64;
    for ep in episodes {
        let mut on_event = |ev: &Event| {
            full_event_line(&mut l, cfg, ep, ev, with_instr);
            if let Event::Step(r) = ev {
                worst = worst.max(r.plan_ticks);
            }
            emit(&l);
        };
        match episode(ep, counter, &mut on_event) {
            Ok(s) => {
                summary_line(&mut l, cfg, ep, &s);
                emit(&l);
                ok &= s.plan_failures == 0;
            }
            Err(MissionError::Agent(e)) => {
                l.clear();
                l.str("ERROR")
                    .key("cfg")
                    .str(cfg)
                    .key("ep")
                    .u64(ep)
                    .key("error")
                    .str(agent_error_name(&e))
                    .str(" episode did not start");
                emit(&l);
                ok = false;
            }
            Err(MissionError::Platform(e)) => {
                l.clear();
                l.str("ERROR")
                    .key("cfg")
                    .str(cfg)
                    .key("ep")
                    .u64(ep)
                    .key("error")
                    .str(platform_error_name(&e))
                    .str(" episode stopped");
                emit(&l);
                ok = false;
            }
        }
    }
    (ok, worst)
}

/// [`event_line`], and with `with_instr` the instruction counts of a step.
pub fn full_event_line(line: &mut Line, cfg: &str, ep: u64, ev: &Event, with_instr: bool) {
    event_line(line, cfg, ep, ev);
    if let (Event::Step(r), true) = (ev, with_instr) {
        line.key("instr")
            .u64(r.plan_ticks)
            .key("upd")
            .u64(r.update_ticks)
            .key("ckpt")
            .u64(r.checkpoint_ticks)
            .key("sim")
            .u64(r.stats.sim_ticks_max)
            .key("search")
            .u64(r.stats.search_ticks);
    }
}

/// The line a firmware prints when it resumes a mission after a reset:
/// `RESUME cfg=<name> ep=<episode> t=<step> resumes=<n>` (the record's step and its resumes
/// before this one), and ` error=<why>` if it cannot.
pub fn resume_line(line: &mut Line, cfg: &str, r: &Record, error: Option<ResumeError>) {
    line.clear();
    line.str("RESUME")
        .key("cfg")
        .str(cfg)
        .key("ep")
        .u64(u64::from(r.episode))
        .key("t")
        .u64(u64::from(r.t))
        .key("resumes")
        .u64(u64::from(r.resumes));
    if let Some(e) = error {
        let name = match e {
            ResumeError::ResetLoop => "reset_loop",
            ResumeError::Agent(a) => agent_error_name(&a),
            ResumeError::Platform(p) => platform_error_name(&p),
            ResumeError::Load(LoadError::Empty) => "no_checkpoint",
            ResumeError::Load(LoadError::Storage(e)) => storage_error_name(&e),
        };
        line.key("error").str(name);
    }
}

/// What a configuration can run: its episodes and its checkpoint-and-restart check (one value
/// borrowing the planner storage for both, so the firmware's statics are taken once).
pub trait Runs<T: Ticks> {
    /// Episode `ep`, reporting each step to `on_event`.
    fn episode(
        &mut self,
        ep: u64,
        ticks: &mut T,
        on_event: &mut dyn FnMut(&Event),
    ) -> Result<EpisodeSummary, MissionError>;
    /// The checkpoint-and-restart check.
    fn restart(&mut self, ticks: &mut T) -> Result<RestartReport, RestartError>;
    /// The episode the recovery buffer's record `found` names, resumed after a reset to its
    /// end; its index and summary.
    ///
    /// # Errors
    /// [`ResumeError`].
    fn resume(
        &mut self,
        found: &Found,
        ticks: &mut T,
        on_event: &mut dyn FnMut(&Event),
    ) -> Result<(u32, EpisodeSummary), ResumeError>;
    /// Makes the recovery buffer's records invalid: the mission is over.
    fn end_mission(&mut self);
}

/// [`run_episodes`], then the checkpoint-and-restart check, whose line follows the episodes'.
/// Returns whether everything ran and the restart was identical, and the largest per-step
/// planning tick count.
pub fn run_all<T: Ticks, J: Runs<T>>(
    cfg: &str,
    episodes: u64,
    counter: &mut T,
    with_instr: bool,
    job: &mut J,
    emit: &mut dyn FnMut(&Line),
) -> (bool, u64) {
    let (ok, worst) = run_episodes(
        cfg,
        0..episodes,
        counter,
        with_instr,
        |ep, t: &mut T, f: &mut dyn FnMut(&Event)| job.episode(ep, t, f),
        emit,
    );
    job.end_mission();
    let r = job.restart(counter);
    let mut l = Line::new();
    restart_line(&mut l, cfg, shm_flight::runtime::RESTART_EPISODE, &r);
    emit(&l);
    (ok && r.is_ok_and(|r| r.identical()), worst)
}
