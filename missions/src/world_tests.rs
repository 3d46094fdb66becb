//! The flight runtime's recovery path in the simulated world, on the host: an upset of the
//! scenario's tables between two steps is found by the next decision, the scenario is rebuilt,
//! the checkpoint restored, and the episode goes on exactly as the undisturbed one; a mission
//! resumed after a reset from its recovery buffer goes on exactly as the uninterrupted one;
//! and the world's interlock executes the safe action instead of an illegal one.

extern crate std;

use super::*;
use core::cell::Cell;
use shm_core::agent::ShmAgent;
use shm_core::integrity::{Corruption, Seal};
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::{ConstInit, ObservationError, Step, MAX_INFERRED};
use shm_flight::platform::NoWatchdog;
use shm_flight::recovery::{find, MAX_RESUMES};
use shm_flight::runtime::{resume_episode, run_episode, Event, Mission, ResumeError, Vehicle};
use shm_flight::storage::RamSlots;
use shm_scenarios::vent::{Vent, VentState};
use std::vec::Vec;

/// The value the upset word holds when undamaged.
const WORD: u32 = 0x5EA1_5EA1;

/// The vent scenario with one table word the test can upset from outside.
struct Upsettable<'a> {
    vent: Vent,
    word: &'a Cell<u32>,
}

impl Problem for Upsettable<'_> {
    type State = VentState;
    type Obs = <Vent as Problem>::Obs;
    fn seal_tables(&self, s: &mut Seal) {
        s.u32(self.word.get());
    }
    fn seal_state(&self, st: &VentState, s: &mut Seal) {
        self.vent.seal_state(st, s);
    }
    fn num_actions(&self) -> usize {
        self.vent.num_actions()
    }
    fn safe_action(&self, s: &VentState) -> Action {
        self.vent.safe_action(s)
    }
    fn discount(&self) -> f32 {
        self.vent.discount()
    }
    fn is_terminal(&self, s: &VentState) -> bool {
        self.vent.is_terminal(s)
    }
    fn step<R: rand_core::RngCore>(&self, s: &VentState, a: Action, r: &mut R) -> Step<VentState> {
        self.vent.step(s, a, r)
    }
    fn is_sensing(&self, a: Action) -> bool {
        self.vent.is_sensing(a)
    }
    fn sample_observation<R: rand_core::RngCore>(
        &self,
        s: &VentState,
        a: Action,
        r: &mut R,
    ) -> Self::Obs {
        self.vent.sample_observation(s, a, r)
    }
    fn observation_log_likelihood(&self, o: &Self::Obs, s: &VentState, a: Action) -> f32 {
        self.vent.observation_log_likelihood(o, s, a)
    }
    fn validate_observation(&self, o: &Self::Obs, a: Action) -> Result<(), ObservationError> {
        self.vent.validate_observation(o, a)
    }
    fn num_inferred(&self, a: Action) -> usize {
        self.vent.num_inferred(a)
    }
    fn expected_observation(&self, s: &VentState, a: Action) -> Self::Obs {
        self.vent.expected_observation(s, a)
    }
    fn inferred_posterior(
        &self,
        o: &Self::Obs,
        s: &VentState,
        a: Action,
        out: &mut [f32; MAX_INFERRED],
    ) {
        self.vent.inferred_posterior(o, s, a, out);
    }
    fn inferred_prior(&self, s: &VentState, a: Action, y: usize) -> f32 {
        self.vent.inferred_prior(s, a, y)
    }
    fn legal_actions(&self, s: &VentState) -> u32 {
        self.vent.legal_actions(s)
    }
    fn rollout_action<R: rand_core::RngCore>(&self, s: &VentState, r: &mut R) -> Action {
        self.vent.rollout_action(s, r)
    }
    fn is_valid_state(&self, s: &VentState) -> bool {
        self.vent.is_valid_state(s)
    }
}

/// The world's start state and the belief's particles.
fn truth(p: &Upsettable<'_>, r: &mut Rng) -> VentState {
    p.vent.sample_initial(r)
}

/// Rebuilding the scenario restores the word.
fn rebuild(p: &mut Upsettable<'_>) -> Result<(), &'static str> {
    p.word.set(WORD);
    Ok(())
}

type A<'a> = ShmAgent<Upsettable<'a>, 64, 512, 256>;

const MISSION: Mission = Mission {
    search: SearchConfig::DEFAULT,
    budget: Budget::new(150, 15),
    particles: 64,
    max_steps: 12,
};

/// (action, digest, recovered) of every step of episode 0, with the word upset after step
/// `upset_after` (never if `None`); with `recover`, a recovery buffer. Also whether the word
/// held its undamaged value at the end.
fn trace(
    upset_after: Option<u16>,
    recover: bool,
) -> (Vec<(Action, u32, Option<Corruption>)>, bool) {
    let word = Cell::new(WORD);
    let mut p = Upsettable {
        vent: Vent,
        word: &word,
    };
    let mut agent = std::boxed::Box::new(A::new(ShmBranching));
    let mut buf = std::vec![0u8; 16 * 1024];
    let mut store = RamSlots::new(&mut buf[..]);
    let (ws, seed) = episode_seeds(3, 0);
    let mut world = SimWorld::new(&p, ws, truth);
    let vehicle = Vehicle {
        platform: &mut world,
        storage: recover.then_some(&mut store),
        scratch: &mut [],
        watchdog: &mut NoWatchdog,
    };
    let mut out = Vec::new();
    run_episode(
        &mut p,
        &mut *agent,
        &MISSION,
        0,
        seed,
        truth,
        vehicle,
        rebuild,
        &mut NoTicks,
        |ev| {
            if let Event::Step(s) = ev {
                out.push((s.action, s.digest, s.recovered));
                if Some(s.t) == upset_after {
                    word.set(WORD ^ 0x400);
                }
            }
        },
    )
    .unwrap_or_default();
    (out, word.get() == WORD)
}

#[test]
fn an_upset_of_the_tables_is_recovered_and_the_episode_is_the_undisturbed_one() {
    let (golden, _) = trace(None, true);
    assert!(golden.len() > 4, "{golden:?}");
    assert!(golden.iter().all(|s| s.2.is_none()));
    let (upset, rebuilt) = trace(Some(2), true);
    assert!(rebuilt, "the scenario was not rebuilt");
    assert_eq!(upset.len(), golden.len());
    for (i, (u, g)) in upset.iter().zip(&golden).enumerate() {
        assert_eq!((u.0, u.1), (g.0, g.1), "step {i}");
        let expected = (i == 3).then_some(Corruption::Tables);
        assert_eq!(u.2, expected, "step {i}");
    }
}

#[test]
fn without_a_recovery_buffer_the_upset_ends_in_safe_actions() {
    let (golden, _) = trace(None, false);
    let (upset, _) = trace(Some(2), false);
    // Step 3 and later: the agent refuses every decision (the seal stays broken), so the
    // mission executes the safe action; the first steps are the undisturbed ones.
    assert_eq!(&upset[..3], &golden[..3]);
    assert_eq!(upset[3].2, Some(Corruption::Tables));
    assert!(upset[3..]
        .iter()
        .all(|s| s.0 == Vent.safe_action(&VentState::INIT)));
}

#[test]
fn the_interlock_executes_the_safe_action_instead_of_an_illegal_one() {
    let s = VentState::INIT;
    let na = Vent.num_actions();
    let legal = (0..na as u8)
        .find(|&a| is_legal(&Vent, &s, a))
        .unwrap_or_default();
    assert_eq!(interlock(&Vent, &s, legal), (legal, false));
    for bad in [na as u8, na as u8 + 7, u8::MAX] {
        assert_eq!(
            interlock(&Vent, &s, bad),
            (Vent.safe_action(&s), true),
            "action {bad}"
        );
    }
    assert!(is_legal(&Vent, &s, Vent.safe_action(&s)));
}

#[test]
fn a_mission_resumed_after_a_reset_goes_on_as_the_uninterrupted_one() {
    let word = Cell::new(WORD);
    let mut p = Upsettable {
        vent: Vent,
        word: &word,
    };
    let (ws, seed) = episode_seeds(3, 0);
    let run = |p: &mut Upsettable<'_>, mission: &Mission, buf: &mut [u8]| {
        let mut agent = std::boxed::Box::new(A::new(ShmBranching));
        let mut world = SimWorld::new(&*p, ws, truth);
        let mut store = RamSlots::new(buf);
        let mut steps = Vec::new();
        let vehicle = Vehicle {
            platform: &mut world,
            storage: Some(&mut store),
            scratch: &mut [],
            watchdog: &mut NoWatchdog,
        };
        let sum = run_episode(
            p,
            &mut *agent,
            mission,
            0,
            seed,
            truth,
            vehicle,
            rebuild,
            &mut NoTicks,
            |ev| {
                if let Event::Step(s) = ev {
                    steps.push((s.t, s.action, s.reward.to_bits(), s.digest));
                }
            },
        )
        .unwrap();
        (steps, sum)
    };
    type Resumed = (
        shm_flight::recovery::Found,
        Vec<(u16, u8, u32, u32)>,
        Result<(u32, shm_flight::runtime::EpisodeSummary), ResumeError>,
    );
    fn resume<'w>(
        p: &mut Upsettable<'w>,
        mission: &Mission,
        buf: &mut [u8],
        agent: &mut A<'w>,
    ) -> Resumed {
        let found = find(&mut RamSlots::new(&mut *buf)).unwrap();
        // A world that knows nothing: the checkpoint brings the true state and generator back.
        let mut world = SimWorld::new(&*p, 0, |_, _| VentState::INIT);
        let mut after = Vec::new();
        let r = resume_episode(
            p,
            agent,
            mission,
            &mut world,
            &mut RamSlots::new(buf),
            &mut [],
            &mut NoWatchdog,
            &found,
            rebuild,
            &mut NoTicks,
            |ev| {
                if let Event::Step(s) = ev {
                    after.push((s.t, s.action, s.reward.to_bits(), s.digest));
                }
            },
        );
        (found, after, r)
    }
    let mut buf = std::vec![0u8; 16 * 1024];
    let (golden, golden_sum) = run(&mut p, &MISSION, &mut buf);
    assert!(golden.len() > 4, "{golden:?}");
    for k in 0..=golden.len() as u16 {
        // The mission is cut after step k (as a reset would cut it) ...
        let mut buf = std::vec![0u8; 16 * 1024];
        let cut = Mission {
            max_steps: k,
            ..MISSION
        };
        let (before, _) = run(&mut p, &cut, &mut buf);
        assert_eq!(before.len(), usize::from(k));
        // ... and resumed by a new agent from the buffer alone.
        let mut agent = std::boxed::Box::new(A::new(ShmBranching));
        let (found, after, r) = resume(&mut p, &MISSION, &mut buf, &mut agent);
        assert_eq!(found.record.t, k);
        let (ep, sum) = r.unwrap();
        assert_eq!(ep, 0);
        let whole: Vec<_> = before.iter().chain(&after).copied().collect();
        assert_eq!(whole, golden, "cut after step {k}");
        assert_eq!(sum, golden_sum, "cut after step {k}");
    }
}

#[test]
fn a_reset_that_repeats_at_the_same_point_is_not_resumed_again() {
    let word = Cell::new(WORD);
    let mut p = Upsettable {
        vent: Vent,
        word: &word,
    };
    let (ws, seed) = episode_seeds(3, 0);
    let mut buf = std::vec![0u8; 16 * 1024];
    let mut agent = std::boxed::Box::new(A::new(ShmBranching));
    let cut = Mission {
        max_steps: 2,
        ..MISSION
    };
    let mut world = SimWorld::new(&p, ws, truth);
    let mut store = RamSlots::new(&mut buf[..]);
    let vehicle = Vehicle {
        platform: &mut world,
        storage: Some(&mut store),
        scratch: &mut [],
        watchdog: &mut NoWatchdog,
    };
    run_episode(
        &mut p,
        &mut *agent,
        &cut,
        0,
        seed,
        truth,
        vehicle,
        rebuild,
        &mut NoTicks,
        |_| {},
    )
    .unwrap();
    // Each resume is cut short again at the same point (the mission of two steps is over at
    // once), so the record is resumed until the limit, then refused.
    for n in 0..=MAX_RESUMES {
        let found = find(&mut RamSlots::new(&mut buf[..])).unwrap();
        let r = resume_episode(
            &mut p,
            &mut *agent,
            &cut,
            &mut world,
            &mut RamSlots::new(&mut buf[..]),
            &mut [],
            &mut NoWatchdog,
            &found,
            rebuild,
            &mut NoTicks,
            |_| {},
        );
        if n < MAX_RESUMES {
            assert!(r.is_ok(), "resume {n}: {r:?}");
        } else {
            assert_eq!(r, Err(ResumeError::ResetLoop));
        }
    }
}
