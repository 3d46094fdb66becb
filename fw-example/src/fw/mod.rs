//! Firmware runtime glue (firmware targets only): output and exit through semihosting, the
//! instruction counter, stack painting, the panic handler, and reset on a fault or a watchdog
//! expiry with the mission resumed from its recovery buffer (Cortex-M4F: `reset`; RV32 QEMU
//! `virt`: `virt`).
//!
//! ## Counting instructions, exactly and deterministically
//! QEMU runs with `-icount shift=0` (see `.cargo/config.toml`): the virtual clock advances exactly
//! 1 ns per executed guest instruction, and devices and counters read that clock.
//! * RISC-V: `minstret` (64-bit through `minstreth`), which QEMU derives from the icount clock;
//!   exact to the instruction. Without `-icount` QEMU returns the host's TSC here.
//! * Cortex-M4F: QEMU does not model the DWT cycle counter, so SysTick, clocked from the
//!   25 MHz `mps2-an386` system clock, counts the virtual clock in 40 ns = 40-instruction ticks;
//!   wraps of its 24-bit counter are counted in the SysTick exception. Deterministic, with a
//!   quantum of 40 instructions (at most 40 per measurement).
#![deny(unsafe_code)]

#[cfg(feature = "fault-campaign")]
pub mod campaign;
pub mod counter;
#[cfg(target_arch = "arm")]
pub mod reset;
pub mod stack;
#[cfg(target_arch = "riscv32")]
pub mod virt;

#[cfg(feature = "defmt")]
mod defmt_sink;

use crate::line::Line;

/// Writes a line and a newline to the semihosting console, and kicks the watchdog.
#[cfg(not(feature = "defmt"))]
pub fn emit(line: &Line) {
    use semihosting::io::Write;
    #[cfg(target_arch = "arm")]
    reset::kick();
    #[cfg(target_arch = "riscv32")]
    virt::kick();
    if let Ok(mut out) = semihosting::io::stdout() {
        let _ = out.write_all(line.as_bytes());
        let _ = out.write_all(b"\n");
    }
}

/// Logs a line through defmt (the decoded output equals the text trace), and kicks the
/// watchdog.
#[cfg(feature = "defmt")]
pub fn emit(line: &Line) {
    #[cfg(target_arch = "arm")]
    reset::kick();
    #[cfg(target_arch = "riscv32")]
    virt::kick();
    defmt::println!("{=str}", line.as_str());
}

/// Ends the QEMU run: exit status 0 on success, 1 on failure (SYS_EXIT_EXTENDED).
pub fn exit(ok: bool) -> ! {
    semihosting::process::exit(if ok { 0 } else { 1 })
}

#[cfg(not(feature = "no-panic-check"))]
#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    let mut l = Line::new();
    l.str("PANIC");
    if let Some(loc) = info.location() {
        l.key("at")
            .str(loc.file())
            .byte(b':')
            .u64(u64::from(loc.line()));
    }
    emit(&l);
    semihosting::process::exit(101)
}

#[cfg(feature = "no-panic-check")]
#[allow(unsafe_code)]
mod no_panic {
    // Never defined anywhere: if any panic path survives optimisation, the reference to this
    // symbol survives with it and the link fails with
    // "undefined symbol: shm_fw_panic_path_survived_optimisation".
    unsafe extern "C" {
        safe fn shm_fw_panic_path_survived_optimisation() -> !;
    }

    #[panic_handler]
    fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
        shm_fw_panic_path_survived_optimisation()
    }
}

/// The target triple, printed in the trace header.
#[cfg(target_arch = "arm")]
pub const TARGET: &str = "thumbv7em-none-eabihf";
/// The target triple, printed in the trace header.
#[cfg(target_arch = "riscv32")]
pub const TARGET: &str = "riscv32imac-unknown-none-elf";

/// Sizes of a configuration's planner resources, printed in the trace header.
#[derive(Clone, Copy, Debug)]
pub struct Resources {
    /// `size_of` of the tree.
    pub tree: usize,
    /// `size_of` of the belief.
    pub belief: usize,
}

/// The firmware of configuration `C`, given its statics (each `None` if already taken): paints
/// the stack, arms the watchdog, builds the scenario in place (no copy of it on the
/// stack), then either resumes the mission the recovery buffer holds (after a reset) or runs the
/// episodes and the restart check from the start, with the instruction counter, and exits
/// through semihosting.
pub fn main<C: crate::config::Configuration>(
    agent: Option<&'static mut C::Agent>,
    buf: Option<&'static mut [u8]>,
    scenario: Option<&'static mut C::Scenario>,
) -> ! {
    stack::paint();
    #[cfg(target_arch = "arm")]
    reset::arm();
    #[cfg(target_arch = "riscv32")]
    virt::arm();
    let Some(mut counter) = counter::Counter::take() else {
        exit(false)
    };
    let (Some(agent), Some(buf), Some(p)) = (agent, buf, scenario) else {
        exit(false)
    };
    if let Err(e) = C::init_problem(p) {
        let mut l = Line::new();
        crate::trace::init_error_line(&mut l, C::NAME, e);
        emit(&l);
        exit(false)
    }
    let res = Resources {
        tree: size_of::<C::Tree>(),
        belief: size_of::<C::Belief>(),
    };
    #[cfg(feature = "fault-campaign")]
    {
        use shm_flight::agent::MissionAgent;
        use shm_flight::agent::Region;
        let mut l = Line::new();
        l.str("LAYOUT").key("cfg").str(C::NAME);
        let (b, t, g) = agent.regions();
        let (lo, hi) = stack::bounds();
        let regions = [
            ("agent", Region::of(&*agent)),
            ("belief", b),
            ("tree", t),
            ("rng", g),
            ("scenario", Region::of(&*p)),
            ("checkpoint", Region::of(&*buf)),
            (
                "stack",
                Region {
                    addr: lo,
                    len: hi - lo,
                },
            ),
        ];
        for (name, r) in regions {
            l.key(name).u64(r.addr as u64).byte(b'+').u64(r.len as u64);
        }
        emit(&l);
        if let Some((t, addr, bit)) = campaign::arm() {
            l.clear();
            l.str("INJECT")
                .key("ticks")
                .u64(u64::from(t))
                .key("addr")
                .u64(u64::from(addr))
                .key("bit")
                .u64(u64::from(bit));
            emit(&l);
        }
    }
    let resume = shm_flight::recovery::find(&mut shm_flight::storage::RamSlots::new(buf));
    #[cfg(target_arch = "arm")]
    let watchdog = reset::CmsdkWatchdog;
    #[cfg(target_arch = "riscv32")]
    let watchdog = virt::ClintWatchdog;
    let mut job = crate::config::Job::<C, _> {
        problem: p,
        agent,
        buf,
        watchdog,
    };
    let ok = run(C::NAME, C::EPISODES, res, &mut counter, &mut job, resume);
    exit(ok)
}

/// Runs the episodes through `job`, printing the trace (with the instruction counts of every
/// planning step and belief update), then the checkpoint-and-restart check, then the stack
/// high-water mark; returns whether every episode ran without error and the restarted run was
/// identical. With `resume` (the recovery buffer's record after a reset) the episode it names
/// is resumed first, after a `RESUME` line, and the mission goes on from there; a record that
/// cannot be resumed ends the run (`RESUME … error=`).
pub fn run<T, J>(
    cfg: &str,
    episodes: u64,
    res: Resources,
    counter: &mut T,
    job: &mut J,
    resume: Option<shm_flight::recovery::Found>,
) -> bool
where
    T: shm_core::planner::Ticks,
    J: crate::trace::Runs<T>,
{
    let mut l = Line::new();
    l.str("FW").key("cfg").str(cfg).key("target").str(TARGET);
    l.key("counter")
        .str(counter::METHOD)
        .key("episodes")
        .u64(episodes);
    l.key("tree_bytes")
        .u64(res.tree as u64)
        .key("belief_bytes")
        .u64(res.belief as u64);
    emit(&l);
    // A fault-campaign build runs the first episode only, without the restart check: each
    // injection is one short mission compared with the undisturbed one.
    let campaign = cfg!(feature = "fault-campaign");
    let episodes = if campaign { 1 } else { episodes };
    let (mut ok, mut worst, mut first) = (true, 0u64, 0u64);
    if let Some(found) = resume {
        crate::trace::resume_line(&mut l, cfg, &found.record, None);
        emit(&l);
        let ep = u64::from(found.record.episode);
        let mut on_event = |ev: &shm_flight::runtime::Event| {
            crate::trace::full_event_line(&mut l, cfg, ep, ev, true);
            if let shm_flight::runtime::Event::Step(r) = ev {
                worst = worst.max(r.plan_ticks);
            }
            emit(&l);
        };
        match job.resume(&found, counter, &mut on_event) {
            Ok((ep, s)) => {
                crate::trace::summary_line(&mut l, cfg, u64::from(ep), &s);
                emit(&l);
                ok &= s.plan_failures == 0;
                first = u64::from(ep) + 1;
            }
            Err(e) => {
                crate::trace::resume_line(&mut l, cfg, &found.record, Some(e));
                emit(&l);
                job.end_mission();
                return false;
            }
        }
    }
    let (ran_ok, ran_worst) = crate::trace::run_episodes(
        cfg,
        first..episodes,
        counter,
        true,
        |ep, t: &mut T, f: &mut dyn FnMut(&shm_flight::runtime::Event)| job.episode(ep, t, f),
        &mut |l: &Line| emit(l),
    );
    ok &= ran_ok;
    worst = worst.max(ran_worst);
    job.end_mission();
    if !campaign {
        // The restart check prints nothing for whole episodes: a ground test, without the
        // watchdog (see `reset`).
        #[cfg(target_arch = "arm")]
        reset::stop();
        #[cfg(target_arch = "riscv32")]
        virt::stop();
        let r = job.restart(counter);
        crate::trace::restart_line(&mut l, cfg, shm_flight::runtime::RESTART_EPISODE, &r);
        emit(&l);
        ok &= r.is_ok_and(|r| r.identical());
    }
    let (used, region) = stack::high_water();
    l.clear();
    l.str("STACK")
        .key("cfg")
        .str(cfg)
        .key("used")
        .u64(used as u64)
        .key("region")
        .u64(region as u64);
    emit(&l);
    l.clear();
    l.str("RESULT")
        .key("cfg")
        .str(cfg)
        .key("ok")
        .u64(u64::from(ok))
        .key("worst_instr")
        .u64(worst);
    emit(&l);
    ok
}
