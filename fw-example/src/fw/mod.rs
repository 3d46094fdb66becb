//! The example firmware's main (firmware targets only): a configuration's mission on the board
//! it is built for, with the trace, the recovery buffer and the checkpoint-and-restart check.
//! Everything the board does (counter, watchdog, reset handlers, output, stack measurement) is
//! `shm_boards`; everything the mission is, `shm_missions` and `shm_flight`.
#![forbid(unsafe_code)]

use shm_boards::board;
use shm_boards::stack;
use shm_missions::line::Line;

/// Writes a trace line (and kicks the watchdog: see `shm_boards::output`).
pub fn emit(line: &Line) {
    shm_boards::output::line(line.as_bytes());
}

/// Ends the QEMU run: exit status 0 on success, 1 on failure.
pub fn exit(ok: bool) -> ! {
    shm_boards::output::exit(ok)
}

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
pub fn main<C: shm_missions::config::Configuration>(
    agent: Option<&'static mut C::Agent>,
    buf: Option<&'static mut [u8]>,
    scenario: Option<&'static mut C::Scenario>,
) -> ! {
    stack::paint();
    board::arm();
    let Some(mut counter) = board::Counter::take() else {
        exit(false)
    };
    exit(mission::<C, _>(
        &mut counter,
        agent,
        buf,
        scenario,
        |_, _| {},
    ))
}

/// The mission of [`main`] after the stack is painted and the watchdog armed, with a running
/// `counter`: builds the scenario, resumes or runs the episodes and the restart check, and
/// returns whether all went well. `observe` sees every event of every episode (with its
/// index) as the trace does: a real-time application publishes the last decision with it.
pub fn mission<C, F>(
    counter: &mut board::Counter,
    agent: Option<&'static mut C::Agent>,
    buf: Option<&'static mut [u8]>,
    scenario: Option<&'static mut C::Scenario>,
    observe: F,
) -> bool
where
    C: shm_missions::config::Configuration,
    F: FnMut(u64, &shm_flight::runtime::Event),
{
    let (Some(agent), Some(buf), Some(p)) = (agent, buf, scenario) else {
        return false;
    };
    if let Err(e) = C::init_problem(p) {
        let mut l = Line::new();
        shm_missions::trace::init_error_line(&mut l, C::NAME, e);
        emit(&l);
        return false;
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
        if let Some((t, addr, bit)) = shm_boards::campaign::arm() {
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
    let watchdog = board::BoardWatchdog;
    let job = shm_missions::config::Job::<C, _> {
        problem: p,
        agent,
        buf,
        watchdog,
    };
    let mut job = crate::realtime::Observed { job, observe };
    run(C::NAME, C::EPISODES, res, counter, &mut job, resume)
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
    J: shm_missions::trace::Runs<T>,
{
    let mut l = Line::new();
    l.str("FW")
        .key("cfg")
        .str(cfg)
        .key("target")
        .str(board::TARGET);
    l.key("counter")
        .str(board::COUNTER_METHOD)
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
        shm_missions::trace::resume_line(&mut l, cfg, &found.record, None);
        emit(&l);
        let ep = u64::from(found.record.episode);
        let mut on_event = |ev: &shm_flight::runtime::Event| {
            shm_missions::trace::full_event_line(&mut l, cfg, ep, ev, true);
            if let shm_flight::runtime::Event::Step(r) = ev {
                worst = worst.max(r.plan_ticks);
            }
            emit(&l);
        };
        match job.resume(&found, counter, &mut on_event) {
            Ok((ep, s)) => {
                shm_missions::trace::summary_line(&mut l, cfg, u64::from(ep), &s);
                emit(&l);
                ok &= s.plan_failures == 0;
                first = u64::from(ep) + 1;
            }
            Err(e) => {
                shm_missions::trace::resume_line(&mut l, cfg, &found.record, Some(e));
                emit(&l);
                job.end_mission();
                return false;
            }
        }
    }
    let (ran_ok, ran_worst) = shm_missions::trace::run_episodes(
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
        board::stop();
        let r = job.restart(counter);
        shm_missions::trace::restart_line(&mut l, cfg, shm_flight::runtime::RESTART_EPISODE, &r);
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
