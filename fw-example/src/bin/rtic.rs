//! Firmware: the planner as the lowest-priority work of a real-time application (RTIC 2 on the
//! Cortex-M4F, QEMU `mps2-an386`), beside a hard-real-time control loop at 1 kHz and a
//! telemetry task at 10 Hz. Tasks, by priority:
//!
//! * `control` (3, CMSDK timer 0 every [`CONTROL_PERIOD`] instructions): reads the simulated
//!   sensor, runs the PI law, writes the simulated actuator, and records its latency from the
//!   release (the timer reaching zero) to completion against [`CONTROL_DEADLINE`];
//! * `telemetry` (2, timer 1 every [`TELEMETRY_PERIOD`]): one `TELEM` line with the planner's
//!   last decision, belief digest and seal status, and the plant;
//! * `idle` (0): first [`IDLE_PERIODS`] control periods with the planner idle (asleep in
//!   `wfi`), then the extended RockSample 7×7 mission of `fw-ext78` (20 fixed-seed episodes,
//!   the flight runtime around the planner, the restart check), preempted freely, then one
//!   `RT` line per phase and the `RESULT` line.
//!
//! The planner shares only its snapshot with telemetry (ceiling 2), so no lock of the planner
//! masks the control task; what can delay it is a global critical section (the instruction
//! counter's read, `RTCS`) and the SysTick wrap exception. docs/firmware.md has the figures.
#![cfg_attr(target_os = "none", no_std, no_main)]
// RTIC's expansion defines the interrupt handlers by name and accesses its resources through
// `unsafe` blocks it generates; this file writes none of its own.
#![cfg_attr(target_os = "none", allow(unsafe_code))]

#[cfg(target_os = "none")]
mod statics {
    use shm_missions::config::Configuration;
    use static_cell::ConstStaticCell;

    pub type Cfg = shm_missions::configs::ext78::Config;
    const RECOVERY_BYTES: usize = <Cfg as Configuration>::RECOVERY_BYTES;
    pub static AGENT: ConstStaticCell<<Cfg as Configuration>::Agent> =
        ConstStaticCell::new(<Cfg as Configuration>::EMPTY_AGENT);
    pub static SCENARIO: ConstStaticCell<<Cfg as Configuration>::Scenario> =
        ConstStaticCell::new(<Cfg as Configuration>::PLACEHOLDER);
    shm_boards::uninit_buffer!(fn recovery_buffer() -> [u8; RECOVERY_BYTES]);

    /// The recovery buffer (two checkpoint slots), the first time only.
    pub fn recovery() -> Option<&'static mut [u8]> {
        recovery_buffer()
    }
}

#[cfg(target_os = "none")]
#[rtic::app(device = shm_boards::mps2_an386_device, peripherals = false)]
mod app {
    use core::sync::atomic::{AtomicU32, AtomicU8, Ordering};
    use fw_example::fw;
    use fw_example::realtime::{
        ControlLoop, Latency, Snapshot, CLOCK_HZ, CONTROL_DEADLINE, CONTROL_PERIOD, IDLE_PERIODS,
        TELEMETRY_PERIOD,
    };
    // As a module path: the handlers RTIC defines take the interrupt lines' names.
    use crate::statics::{recovery, Cfg, AGENT, SCENARIO};
    use shm_boards::cmsdk_timer as timers;
    use shm_boards::{board, stack};
    use shm_core::planner::Ticks;
    use shm_missions::line::Line;

    /// Phases: 0 planner idle, 1 planning, 2 over (the control task stops recording).
    static PHASE: AtomicU8 = AtomicU8::new(0);
    /// Releases the control task has handled, over both phases.
    static RELEASES: AtomicU32 = AtomicU32::new(0);
    /// Handler entries without a pending release (control in the low half, telemetry in the
    /// high): none is expected.
    static SPURIOUS: AtomicU32 = AtomicU32::new(0);

    #[shared]
    struct Shared {
        /// The control task's latency record per phase (idle reads it once the timers stop).
        latency: [Latency; 2],
        /// The planner's last decision, for telemetry.
        snapshot: Snapshot,
        /// The plant's last state and command, for telemetry.
        plant: (f32, f32),
    }

    #[local]
    struct Local {
        control: ControlLoop,
        counter: Option<board::Counter>,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        let counter = board::Counter::from_syst(cx.core.SYST);
        (
            Shared {
                latency: [Latency::new(); 2],
                snapshot: Snapshot::default(),
                plant: (0.0, 0.0),
            },
            Local {
                control: ControlLoop::new(),
                counter: Some(counter),
            },
        )
    }

    #[task(binds = TIMER0, priority = 3, local = [control], shared = [latency, plant])]
    fn control(mut cx: control::Context) {
        if !timers::TIMER0.pending() {
            SPURIOUS.fetch_add(1, Ordering::Relaxed);
            return;
        }
        timers::TIMER0.clear();
        let c = cx.local.control;
        let y = c.sense();
        let u = c.control(y);
        c.actuate(u);
        // Completion: the actuator is written. Ticks since the release, and whether the next
        // release already came (then the count started again and a period was lost).
        let since = timers::TIMER0.since_release();
        let overrun = timers::TIMER0.pending();
        let phase = PHASE.load(Ordering::Relaxed);
        if let Some(i) = [0usize, 1].get(usize::from(phase)) {
            let i = *i;
            cx.shared.latency.lock(|l| {
                l[i].record(since.saturating_mul(timers::INSTRUCTIONS_PER_TICK), overrun)
            });
        }
        let x = c.state();
        cx.shared.plant.lock(|p| *p = (x, u));
        RELEASES.fetch_add(1, Ordering::Relaxed);
    }

    #[task(binds = TIMER1, priority = 2, shared = [snapshot, plant])]
    fn telemetry(mut cx: telemetry::Context) {
        if !timers::TIMER1.pending() {
            SPURIOUS.fetch_add(1 << 16, Ordering::Relaxed);
            return;
        }
        timers::TIMER1.clear();
        let s = cx.shared.snapshot.lock(|s| *s);
        let (x, u) = cx.shared.plant.lock(|p| *p);
        let mut l = Line::new();
        l.str("TELEM")
            .key("period")
            .u64(u64::from(RELEASES.load(Ordering::Relaxed)))
            .key("decisions")
            .u64(u64::from(s.decisions))
            .key("ep")
            .u64(u64::from(s.episode))
            .key("t")
            .u64(u64::from(s.t))
            .key("a")
            .u64(u64::from(s.action))
            .key("digest")
            .hex32(s.digest)
            .key("seal")
            .u64(u64::from(s.seal))
            .key("x_mK")
            .i64((x * 1000.0) as i64)
            .key("u_milli")
            .i64((u * 1000.0) as i64);
        // Not `fw::emit`: telemetry must not kick the watchdog for a hung planner.
        shm_boards::output::raw_line(l.as_bytes());
    }

    #[idle(local = [counter], shared = [latency, snapshot])]
    fn idle(mut cx: idle::Context) -> ! {
        // Painting before the timers start: no interrupt frame is live below the stack.
        stack::paint();
        let Some(mut counter) = cx.local.counter.take() else {
            fw::exit(false)
        };
        // The cost of the one global critical section on the planner's side: the instruction
        // counter's read, with interrupts off (mean over 10 000 reads).
        let reads = 10_000u64;
        let before = counter.now();
        for _ in 0..reads {
            core::hint::black_box(counter.now());
        }
        let read_cost = (counter.now() - before) / reads;
        let mut l = Line::new();
        l.str("RTCFG")
            .key("clock_hz")
            .u64(u64::from(CLOCK_HZ))
            .key("period_instr")
            .u64(u64::from(CONTROL_PERIOD))
            .key("deadline_instr")
            .u64(u64::from(CONTROL_DEADLINE))
            .key("telemetry_instr")
            .u64(u64::from(TELEMETRY_PERIOD))
            .key("timer_tick_instr")
            .u64(u64::from(timers::INSTRUCTIONS_PER_TICK))
            .key("idle_periods")
            .u64(u64::from(IDLE_PERIODS));
        fw::emit(&l);
        l.clear();
        l.str("RTCS")
            .key("counter_read_instr")
            .u64(read_cost)
            .key("looks_max")
            .u64(shm_boards::systick::MAX_LOOKS as u64);
        fw::emit(&l);
        let start = counter.now();
        timers::TIMER0.start_periodic(CONTROL_PERIOD / timers::INSTRUCTIONS_PER_TICK);
        timers::TIMER1.start_periodic(TELEMETRY_PERIOD / timers::INSTRUCTIONS_PER_TICK);
        // Spinning, not `wfi`: under icount a sleeping processor's clock jumps (see
        // `shm_boards::cmsdk_timer`), and the idle phase must count time as the planning one.
        while RELEASES.load(Ordering::Relaxed) < IDLE_PERIODS {
            core::hint::spin_loop();
        }
        let planning = counter.now();
        PHASE.store(1, Ordering::Relaxed);
        board::arm();
        let snapshot = &mut cx.shared.snapshot;
        let ok = fw::mission::<Cfg, _>(
            &mut counter,
            AGENT.try_take(),
            recovery(),
            SCENARIO.try_take(),
            |ep, ev| snapshot.lock(|s| s.publish(ep, ev)),
        );
        PHASE.store(2, Ordering::Relaxed);
        timers::TIMER0.stop();
        timers::TIMER1.stop();
        board::stop();
        let end = counter.now();
        let lat = cx.shared.latency.lock(|l| *l);
        let mut all_ok = ok;
        for (i, (name, from, to)) in [("idle", start, planning), ("plan", planning, end)]
            .into_iter()
            .enumerate()
        {
            let r = lat[i];
            l.clear();
            l.str("RT")
                .key("phase")
                .str(name)
                .key("periods")
                .u64(u64::from(r.periods))
                .key("elapsed_instr")
                .u64(to - from)
                .key("worst")
                .u64(u64::from(r.worst))
                .key("best")
                .u64(u64::from(r.best))
                .key("mean_milli")
                .u64(r.mean_milli())
                .key("misses")
                .u64(u64::from(r.misses))
                .key("overruns")
                .u64(u64::from(r.overruns));
            if i == 1 {
                l.key("spurious")
                    .u64(u64::from(SPURIOUS.load(Ordering::Relaxed)));
            }
            fw::emit(&l);
            all_ok &= r.misses == 0 && r.overruns == 0;
        }
        fw::exit(all_ok)
    }
}

#[cfg(not(target_os = "none"))]
fn main() {
    println!("{}", fw_example::HOST_STUB_MESSAGE);
}
