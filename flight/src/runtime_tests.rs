//! The runtime against a platform that misbehaves: observations the agent must refuse, a
//! platform that fails mid-mission, storage that fails, and a checkpoint of another mission.
//! Each gets a typed error, and no committed step is lost.
//!
//! The platform here plays the vent scenario with its own model, with one fault injected at a
//! chosen step; the project's full simulated world is `shm_missions::world`.

extern crate std;

use super::*;
use crate::platform::{Executed, NoWatchdog};
use crate::recovery::{find, Found, LoadError, MAX_RESUMES};
use crate::storage::{RamSlots, Slot, StorageError};
use shm_core::agent::ShmAgent;
use shm_core::planner::ShmBranching;
use shm_core::problem::ObservationError;
use shm_core::rng::rng_from_seed;
use shm_scenarios::vent::{Vent, VentState};
use std::boxed::Box;
use std::vec::Vec;

type A = ShmAgent<Vent, 64, 512, 256>;

const MISSION: Mission = Mission {
    search: SearchConfig::DEFAULT,
    budget: Budget::new(150, 15),
    particles: 64,
    max_steps: 12,
};

fn prior(p: &Vent, r: &mut Rng) -> VentState {
    p.sample_initial(r)
}

fn no_rebuild(_: &mut Vent) -> Result<(), &'static str> {
    Ok(())
}

/// What the test platform does wrong, and at which step.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Fault {
    None,
    /// The observation's first component is NaN (on a sensing step at or after `at`).
    NanObservation,
    /// The observation's first component is far outside the sensor range.
    OutOfRange,
    /// A move returns a non-null observation.
    ObservationOnAMove,
    /// The platform cannot execute.
    Unavailable,
}

struct TestVent {
    state: VentState,
    rng: Rng,
    fault: Fault,
    at: u16,
    t: u16,
}

impl TestVent {
    fn new(fault: Fault, at: u16) -> Self {
        let mut rng = rng_from_seed(11);
        let state = Vent.sample_initial(&mut rng);
        Self {
            state,
            rng,
            fault,
            at,
            t: 0,
        }
    }
}

impl Platform<Vent> for TestVent {
    fn execute(
        &mut self,
        p: &Vent,
        action: Action,
    ) -> Result<Executed<<Vent as Problem>::Obs>, PlatformError> {
        let armed = self.t >= self.at;
        self.t += 1;
        if armed && self.fault == Fault::Unavailable {
            return Err(PlatformError::Unavailable);
        }
        let step = p.step(&self.state, action, &mut self.rng);
        let sensing = p.is_sensing(action);
        let mut observation = if sensing {
            p.sample_observation(&step.state, action, &mut self.rng)
        } else {
            p.null_observation()
        };
        match (armed, sensing, self.fault) {
            (true, true, Fault::NanObservation) => observation[0] = f32::NAN,
            (true, true, Fault::OutOfRange) => observation[0] = 1.0e30,
            (true, false, Fault::ObservationOnAMove) => observation[0] = 0.5,
            _ => {}
        }
        self.state = step.state;
        Ok(Executed {
            action,
            reward: step.reward,
            observation,
            go_on: !p.is_terminal(&self.state),
            blocked: false,
            illegal: false,
        })
    }

    fn safe_action(&self, p: &Vent) -> Action {
        p.safe_action(&self.state)
    }

    fn world(&self) -> Option<(&VentState, &Rng)> {
        Some((&self.state, &self.rng))
    }

    fn restore_world(&mut self, world: Option<(VentState, Rng)>) -> Result<(), PlatformError> {
        let (state, rng) = world.ok_or(PlatformError::BadWorld)?;
        self.state = state;
        self.rng = rng;
        Ok(())
    }
}

/// Storage in RAM whose writes start failing after `ok_writes` of them.
struct Failing<'a> {
    ram: RamSlots<'a>,
    ok_writes: usize,
}

impl SlotStorage for Failing<'_> {
    const WRITE_GRANULE: usize = 1;
    fn slot_len(&self) -> usize {
        self.ram.slot_len()
    }
    fn read(&mut self, slot: Slot, offset: usize, out: &mut [u8]) -> Result<(), StorageError> {
        self.ram.read(slot, offset, out)
    }
    fn write(&mut self, slot: Slot, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        if self.ok_writes == 0 {
            return Err(StorageError::Device);
        }
        self.ok_writes -= 1;
        self.ram.write(slot, offset, data)
    }
    fn erase(&mut self, slot: Slot) -> Result<(), StorageError> {
        self.write(slot, 0, &[0; 4])
    }
    fn view(&self, slot: Slot) -> Option<&[u8]> {
        self.ram.view(slot)
    }
    fn view_mut(&mut self, slot: Slot) -> Option<&mut [u8]> {
        self.ram.view_mut(slot)
    }
}

/// Runs episode 0 against `platform` with RAM slots in `buf`; the steps and the outcome.
fn run(
    platform: &mut TestVent,
    buf: &mut [u8],
) -> (Vec<StepRecord>, Result<EpisodeSummary, MissionError>) {
    let mut agent = Box::new(A::new(ShmBranching));
    let mut store = RamSlots::new(buf);
    let mut steps = Vec::new();
    let vehicle = Vehicle {
        platform,
        storage: Some(&mut store),
        scratch: &mut [],
        watchdog: &mut NoWatchdog,
    };
    let r = run_episode(
        &mut Vent,
        &mut *agent,
        &MISSION,
        0,
        5,
        prior,
        vehicle,
        no_rebuild,
        &mut NoTicks,
        |ev| {
            if let Event::Step(s) = ev {
                steps.push(*s);
            }
        },
    );
    (steps, r)
}

#[test]
fn observations_the_agent_must_refuse_are_typed_and_leave_the_belief_as_it_was() {
    let mut golden_buf = std::vec![0u8; 16 * 1024];
    let (golden, _) = run(&mut TestVent::new(Fault::None, 0), &mut golden_buf);
    let first_sensing = golden
        .iter()
        .position(|s| Vent.is_sensing(s.action))
        .expect("a sensing step") as u16;
    let first_move = golden
        .iter()
        .position(|s| !Vent.is_sensing(s.action))
        .expect("a move") as u16;
    let cases = [
        (
            Fault::NanObservation,
            first_sensing,
            ObservationError::NonFinite,
        ),
        (
            Fault::OutOfRange,
            first_sensing,
            ObservationError::OutOfRange,
        ),
        (
            Fault::ObservationOnAMove,
            first_move,
            ObservationError::UnexpectedObservation,
        ),
    ];
    for (fault, at, expected) in cases {
        let mut buf = std::vec![0u8; 16 * 1024];
        let (steps, r) = run(&mut TestVent::new(fault, at), &mut buf);
        assert!(r.is_ok(), "{fault:?}: {r:?}");
        let s = &steps[usize::from(at)];
        assert_eq!(
            s.refused,
            Some(AgentError::Observation(expected)),
            "{fault:?}"
        );
        assert!(s.deprived, "{fault:?}");
        // The belief is the one before the step: the digest did not move.
        let before = if at == 0 {
            None
        } else {
            Some(steps[usize::from(at) - 1].digest)
        };
        if let Some(d) = before {
            assert_eq!(s.digest, d, "{fault:?}");
        }
        // Every step before the fault is the undisturbed one, and the last step is committed.
        for (a, g) in steps.iter().zip(&golden).take(usize::from(at)) {
            assert_eq!((a.action, a.digest), (g.action, g.digest), "{fault:?}");
        }
        let found = find(&mut RamSlots::new(&mut buf)).expect("a committed record");
        assert_eq!(usize::from(found.record.t), steps.len(), "{fault:?}");
    }
}

#[test]
fn a_platform_that_fails_stops_the_mission_with_its_steps_committed() {
    let mut buf = std::vec![0u8; 16 * 1024];
    let (steps, r) = run(&mut TestVent::new(Fault::Unavailable, 3), &mut buf);
    assert_eq!(r, Err(MissionError::Platform(PlatformError::Unavailable)));
    assert_eq!(steps.len(), 3);
    let found = find(&mut RamSlots::new(&mut buf)).unwrap();
    assert_eq!(found.record.t, 3);
    // Resumed on a platform that works, the mission goes on from the committed step.
    let mut agent = Box::new(A::new(ShmBranching));
    let mut platform = TestVent::new(Fault::None, 0);
    let mut after = Vec::new();
    let (ep, _) = resume_episode(
        &mut Vent,
        &mut *agent,
        &MISSION,
        &mut platform,
        &mut RamSlots::new(&mut buf),
        &mut [],
        &mut NoWatchdog,
        &found,
        no_rebuild,
        &mut NoTicks,
        |ev| {
            if let Event::Step(s) = ev {
                after.push(s.t);
            }
        },
    )
    .unwrap();
    assert_eq!(ep, 0);
    assert_eq!(after.first(), Some(&3));
}

#[test]
fn storage_that_fails_is_reported_per_step_and_loses_no_committed_step() {
    let mut buf = std::vec![0u8; 16 * 1024];
    let mut agent = Box::new(A::new(ShmBranching));
    let mut platform = TestVent::new(Fault::None, 0);
    // The start's erase and record (its frame goes in place), then step 0's: then failure.
    let mut store = Failing {
        ram: RamSlots::new(&mut buf),
        ok_writes: 4,
    };
    let mut steps = Vec::new();
    let vehicle = Vehicle {
        platform: &mut platform,
        storage: Some(&mut store),
        scratch: &mut [],
        watchdog: &mut NoWatchdog,
    };
    let r = run_episode(
        &mut Vent,
        &mut *agent,
        &MISSION,
        0,
        5,
        prior,
        vehicle,
        no_rebuild,
        &mut NoTicks,
        |ev| {
            if let Event::Step(s) = ev {
                steps.push(*s);
            }
        },
    );
    assert!(r.is_ok(), "{r:?}");
    assert_eq!(steps[0].unsaved, None);
    assert!(steps[1..]
        .iter()
        .all(|s| s.unsaved == Some(SaveError::Storage(StorageError::Device))));
    // Storage still holds step 0's committed record.
    let found = find(&mut store).unwrap();
    assert_eq!(found.record.t, 1);
}

/// Resumes episode 0 from `found` in `buf` with `agent` against `platform`.
fn resume_with<Ag: MissionAgent<Vent>>(
    agent: &mut Ag,
    platform: &mut TestVent,
    buf: &mut [u8],
    found: &Found,
) -> Result<(u32, EpisodeSummary), ResumeError> {
    resume_episode(
        &mut Vent,
        agent,
        &MISSION,
        platform,
        &mut RamSlots::new(buf),
        &mut [],
        &mut NoWatchdog,
        found,
        no_rebuild,
        &mut NoTicks,
        |_| {},
    )
}

#[test]
fn a_checkpoint_of_another_mission_is_refused_on_resume() {
    let mut buf = std::vec![0u8; 16 * 1024];
    let _ = run(&mut TestVent::new(Fault::None, 0), &mut buf);
    let found = find(&mut RamSlots::new(&mut buf)).unwrap();
    // Another agent type: the checkpoint's particle count exceeds its capacity, or its tag
    // differs; either way a typed refusal.
    type Small = ShmAgent<Vent, 8, 512, 256>;
    let mut small = Box::new(Small::new(ShmBranching));
    for _ in 0..=MAX_RESUMES {
        let r = resume_with(
            &mut *small,
            &mut TestVent::new(Fault::None, 0),
            &mut buf,
            &found,
        );
        assert!(matches!(r, Err(ResumeError::Agent(_))), "{r:?}");
        // Refused before its commit: not counted, and the record found is the one it was.
        assert_eq!(find(&mut RamSlots::new(&mut buf)), Some(found));
    }
    // The agent the checkpoint is for resumes from it.
    let mut agent = Box::new(A::new(ShmBranching));
    let r = resume_with(
        &mut *agent,
        &mut TestVent::new(Fault::None, 0),
        &mut buf,
        &found,
    );
    assert!(r.is_ok(), "{r:?}");
}

#[test]
fn a_resume_cut_short_again_and_again_stops_at_the_reset_loop_limit() {
    let mut buf = std::vec![0u8; 16 * 1024];
    let (steps, _) = run(&mut TestVent::new(Fault::Unavailable, 3), &mut buf);
    assert_eq!(steps.len(), 3);
    let mut agent = Box::new(A::new(ShmBranching));
    let mut last: Option<Found> = None;
    for n in 0..=MAX_RESUMES {
        let found = find(&mut RamSlots::new(&mut buf)).unwrap();
        // Each resume's copy is the later valid slot: the other slot, one more resume, the
        // next sequence number, the same step.
        assert_eq!((found.record.resumes, found.record.t), (n, 3));
        if let Some(l) = last {
            assert_eq!((found.slot, found.seq), (l.slot ^ 1, l.seq + 1));
        }
        // The platform fails at once: the resume stops in its first step, as at a reset there.
        let r = resume_with(
            &mut *agent,
            &mut TestVent::new(Fault::Unavailable, 0),
            &mut buf,
            &found,
        );
        if n < MAX_RESUMES {
            assert_eq!(r, Err(ResumeError::Platform(PlatformError::Unavailable)));
        } else {
            assert_eq!(r, Err(ResumeError::ResetLoop));
        }
        last = Some(found);
    }
    // A slot that is not the later valid one is not resumed (its copy would erase the later).
    let mut stale = last.unwrap();
    stale.record.resumes = 0;
    let older = find(&mut RamSlots::new(&mut buf)).unwrap();
    stale.slot = older.slot ^ 1;
    stale.seq = older.seq - 1;
    let r = resume_with(
        &mut *agent,
        &mut TestVent::new(Fault::None, 0),
        &mut buf,
        &stale,
    );
    assert_eq!(r, Err(ResumeError::Load(LoadError::Empty)));
    assert_eq!(find(&mut RamSlots::new(&mut buf)), Some(older));
}

#[test]
fn the_deadline_is_armed_on_every_decision() {
    // A tick source that advances by more than the deadline per reading: every decision
    // stops at its first deadline check, so the mission still runs, on safe or shallow
    // decisions, and never past its step limit.
    struct Fast(u64);
    impl Ticks for Fast {
        fn now(&mut self) -> u64 {
            self.0 += STEP_DEADLINE;
            self.0
        }
    }
    let mut buf = std::vec![0u8; 16 * 1024];
    let mut agent = Box::new(A::new(ShmBranching));
    let mut platform = TestVent::new(Fault::None, 0);
    let mut store = RamSlots::new(&mut buf);
    let mut sims = Vec::new();
    let vehicle = Vehicle {
        platform: &mut platform,
        storage: Some(&mut store),
        scratch: &mut [],
        watchdog: &mut NoWatchdog,
    };
    let r = run_episode(
        &mut Vent,
        &mut *agent,
        &MISSION,
        0,
        5,
        prior,
        vehicle,
        no_rebuild,
        &mut Fast(0),
        |ev| {
            if let Event::Step(s) = ev {
                sims.push(s.stats.simulations);
            }
        },
    );
    assert!(r.is_ok(), "{r:?}");
    assert!(!sims.is_empty());
    assert!(sims.iter().all(|&n| n <= 1), "{sims:?}");
}
