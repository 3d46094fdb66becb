//! The parts of the real-time example (`src/bin/rtic.rs`: the planner beside a 1 kHz control
//! loop under RTIC on the Cortex-M4F) that are not the board: its periods and deadline, the
//! simulated plant and controller of the control task, the latency record, the telemetry
//! snapshot, and [`Observed`], which lets the planner publish its decisions. All of it builds
//! and is tested on the host.
//!
//! Time is counted in instructions: under `-icount shift=0` QEMU's virtual clock advances 1 ns
//! per instruction, and the timers count that clock. The application states a clock,
//! [`CLOCK_HZ`] at one instruction a cycle, and sets its periods in instructions of it: the
//! 1 kHz control period is [`CONTROL_PERIOD`] instructions, as on a 168 MHz Cortex-M4F.
#![forbid(unsafe_code)]

use shm_core::planner::Ticks;
use shm_flight::recovery::Found;
use shm_flight::runtime::{
    EpisodeSummary, Event, MissionError, RestartError, RestartReport, ResumeError,
};
use shm_missions::trace::Runs;

/// The stated clock: instructions per second of the processor the periods stand for (a
/// 168 MHz Cortex-M4F at one instruction a cycle).
pub const CLOCK_HZ: u32 = 168_000_000;
/// Instructions per tick of the CMSDK timers (25 MHz) under `-icount shift=0`. The `RT` lines
/// check it: a phase's elapsed instructions (SysTick) over its periods (timer 0) must be
/// [`CONTROL_PERIOD`].
pub const TICK: u32 = 40;

#[cfg(all(target_os = "none", target_arch = "arm"))]
const _: () = assert!(
    TICK == shm_boards::cmsdk_timer::INSTRUCTIONS_PER_TICK,
    "the board's timer tick"
);
/// The control task's period: 1 kHz at [`CLOCK_HZ`].
pub const CONTROL_PERIOD: u32 = CLOCK_HZ / 1_000;
/// The control task's deadline, release to completion: 50 µs at [`CLOCK_HZ`].
pub const CONTROL_DEADLINE: u32 = CLOCK_HZ / 20_000;
/// The telemetry task's period: 10 Hz at [`CLOCK_HZ`].
pub const TELEMETRY_PERIOD: u32 = CLOCK_HZ / 10;
/// Control periods measured with the planner idle before the mission starts.
pub const IDLE_PERIODS: u32 = 10_000;

const _: () = assert!(
    CONTROL_PERIOD.is_multiple_of(TICK)
        && TELEMETRY_PERIOD.is_multiple_of(TICK)
        && CONTROL_DEADLINE.is_multiple_of(TICK),
    "the periods and the deadline must be whole timer ticks"
);
const _: () = assert!(
    CONTROL_DEADLINE < CONTROL_PERIOD,
    "the deadline must fall inside the period"
);

/// What the control task measured over one phase: its releases and the latency of each, from
/// release (the timer reaching zero) to completion (the actuator written), in instructions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Latency {
    /// Releases handled.
    pub periods: u32,
    /// Largest latency.
    pub worst: u32,
    /// Smallest latency.
    pub best: u32,
    /// Sum of the latencies (for the mean).
    pub sum: u64,
    /// Completions after [`CONTROL_DEADLINE`].
    pub misses: u32,
    /// Completions after the next release had already come (a period lost).
    pub overruns: u32,
}

impl Latency {
    /// No release yet.
    pub const fn new() -> Self {
        Self {
            periods: 0,
            worst: 0,
            best: u32::MAX,
            sum: 0,
            misses: 0,
            overruns: 0,
        }
    }

    /// Records one release completed `latency` instructions after it; `overrun` if the next
    /// release was already pending at completion (the latency then lost a whole period).
    pub fn record(&mut self, latency: u32, overrun: bool) {
        self.periods = self.periods.saturating_add(1);
        self.worst = self.worst.max(latency);
        self.best = self.best.min(latency);
        self.sum = self.sum.saturating_add(u64::from(latency));
        if overrun {
            self.overruns = self.overruns.saturating_add(1);
        }
        if overrun || latency > CONTROL_DEADLINE {
            self.misses = self.misses.saturating_add(1);
        }
    }

    /// Mean latency in thousandths of an instruction (0 before the first release).
    pub fn mean_milli(&self) -> u64 {
        if self.periods == 0 {
            return 0;
        }
        self.sum.saturating_mul(1000) / u64::from(self.periods)
    }
}

impl Default for Latency {
    fn default() -> Self {
        Self::new()
    }
}

/// The simulated plant and its controller: a first-order thermal stage (a heater holding a
/// detector at its set point against a drifting load) under a PI controller with output
/// limits and anti-windup. The sensor adds a small deterministic noise (xorshift32), so every
/// period does the same work on different numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlLoop {
    /// Plant state: the temperature above the set point's reference (K).
    x: f32,
    /// The integrator.
    integral: f32,
    /// The sensor noise generator.
    noise: u32,
    /// The last actuator command (heater power, 0..=1).
    pub u: f32,
    /// Periods run.
    pub n: u32,
}

/// The set point (K above the reference).
const SET_POINT: f32 = 5.0;
/// Proportional and integral gains, and the period in seconds.
const KP: f32 = 0.8;
const KI: f32 = 2.0;
const DT: f32 = 1.0e-3;

impl ControlLoop {
    /// The plant at its reference, the heater off.
    pub const fn new() -> Self {
        Self {
            x: 0.0,
            integral: 0.0,
            noise: 0x2545_F491,
            u: 0.0,
            n: 0,
        }
    }

    /// Reads the simulated sensor: the plant's state plus noise of at most ±0.01 K.
    pub fn sense(&mut self) -> f32 {
        self.noise ^= self.noise << 13;
        self.noise ^= self.noise >> 17;
        self.noise ^= self.noise << 5;
        let unit = (self.noise >> 8) as f32 / (1u32 << 24) as f32;
        self.x + (unit - 0.5) * 0.02
    }

    /// The PI law on a reading: the heater command, clamped to 0..=1; the integrator stops
    /// while the output is saturated.
    pub fn control(&mut self, y: f32) -> f32 {
        let e = SET_POINT - y;
        let raw = KP * e + KI * self.integral;
        let u = raw.clamp(0.0, 1.0);
        if u == raw {
            self.integral += e * DT;
        }
        u
    }

    /// Writes the actuator and advances the plant one period: heating of 20 K/s at full
    /// power against a loss of 1/s toward the reference and a slow load drift.
    pub fn actuate(&mut self, u: f32) {
        self.u = u;
        let load = if self.n % 2000 < 1000 { 0.0 } else { 0.5 };
        self.x += DT * (20.0 * u - self.x - load);
        self.n = self.n.wrapping_add(1);
    }

    /// The plant's state (for the telemetry and the tests).
    pub fn state(&self) -> f32 {
        self.x
    }
}

impl Default for ControlLoop {
    fn default() -> Self {
        Self::new()
    }
}

/// The last decision the planner published, as the telemetry task reports it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Snapshot {
    /// Decisions published.
    pub decisions: u32,
    /// The episode of the last one.
    pub episode: u32,
    /// Its step.
    pub t: u16,
    /// The action taken.
    pub action: u16,
    /// The belief digest after the step.
    pub digest: u32,
    /// The seal status of the step: 0 sound, 1 damage found and recovered, 2 damage not
    /// recovered (the step was safed).
    pub seal: u8,
}

impl Snapshot {
    /// Takes in an event of episode `ep`: a step becomes the last decision.
    pub fn publish(&mut self, ep: u64, ev: &Event) {
        if let Event::Step(r) = ev {
            self.decisions = self.decisions.wrapping_add(1);
            self.episode = u32::try_from(ep).unwrap_or(u32::MAX);
            self.t = r.t;
            self.action = u16::from(r.action);
            self.digest = r.digest;
            self.seal = if r.unrecovered || r.unsound {
                2
            } else if r.recovered.is_some() {
                1
            } else {
                0
            };
        }
    }
}

/// A mission's runs (`J`) with an observer that sees every event of every episode, resumed or
/// not, before the trace does. The episodes run exactly as `J` runs them.
#[derive(Debug)]
pub struct Observed<J, F> {
    /// The runs.
    pub job: J,
    /// The observer: the episode's index and the event.
    pub observe: F,
}

impl<T: Ticks, J: Runs<T>, F: FnMut(u64, &Event)> Runs<T> for Observed<J, F> {
    fn episode(
        &mut self,
        ep: u64,
        ticks: &mut T,
        on_event: &mut dyn FnMut(&Event),
    ) -> Result<EpisodeSummary, MissionError> {
        let observe = &mut self.observe;
        self.job.episode(ep, ticks, &mut |ev| {
            observe(ep, ev);
            on_event(ev);
        })
    }

    fn restart(&mut self, ticks: &mut T) -> Result<RestartReport, RestartError> {
        self.job.restart(ticks)
    }

    fn resume(
        &mut self,
        found: &Found,
        ticks: &mut T,
        on_event: &mut dyn FnMut(&Event),
    ) -> Result<(u32, EpisodeSummary), ResumeError> {
        let observe = &mut self.observe;
        let ep = u64::from(found.record.episode);
        self.job.resume(found, ticks, &mut |ev| {
            observe(ep, ev);
            on_event(ev);
        })
    }

    fn end_mission(&mut self) {
        self.job.end_mission();
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::float_cmp)]
mod tests {
    use super::*;

    #[test]
    fn the_latency_record_counts_misses_at_the_deadline_and_overruns() {
        let mut l = Latency::new();
        assert_eq!(l.mean_milli(), 0);
        l.record(400, false);
        l.record(CONTROL_DEADLINE, false);
        assert_eq!((l.periods, l.misses, l.overruns), (2, 0, 0));
        l.record(CONTROL_DEADLINE + 1, false);
        assert_eq!((l.misses, l.overruns), (1, 0));
        l.record(10, true);
        assert_eq!((l.periods, l.misses, l.overruns), (4, 2, 1));
        assert_eq!((l.best, l.worst), (10, CONTROL_DEADLINE + 1));
        let sum = 400 + 2 * u64::from(CONTROL_DEADLINE) + 1 + 10;
        assert_eq!(l.sum, sum);
        assert_eq!(l.mean_milli(), sum * 1000 / 4);
    }

    #[test]
    fn the_periods_are_those_of_the_stated_clock() {
        assert_eq!(CONTROL_PERIOD, 168_000);
        assert_eq!(CONTROL_PERIOD / TICK, 4_200);
        assert_eq!(TELEMETRY_PERIOD, 100 * CONTROL_PERIOD);
        assert_eq!(CONTROL_DEADLINE, 8_400);
    }

    #[test]
    fn the_controller_holds_the_set_point_against_the_load() {
        let mut c = ControlLoop::new();
        let mut worst_late = 0.0f32;
        for n in 0..20_000 {
            let y = c.sense();
            let u = c.control(y);
            assert!((0.0..=1.0).contains(&u));
            c.actuate(u);
            if n > 5_000 {
                worst_late = worst_late.max((c.state() - SET_POINT).abs());
            }
        }
        assert_eq!(c.n, 20_000);
        assert!(worst_late < 0.2, "off the set point by {worst_late} K");
    }

    #[test]
    fn the_sensor_noise_is_small_and_varies() {
        let mut c = ControlLoop::new();
        let a = c.sense();
        let b = c.sense();
        assert_ne!(a, b);
        assert!(a.abs() <= 0.01 && b.abs() <= 0.01);
    }
}
