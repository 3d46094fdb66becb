//! The agent's integrity checks against hand-made upsets: each kind of damage is refused with
//! its [`Corruption`] before a decision uses it, and restoring the last checkpoint gives the
//! decision of an undisturbed twin.

extern crate std;

use super::*;
use crate::planner::NoTicks;
use crate::problem::{ObservationError, Step, MAX_INFERRED};
use crate::rng::standard_normal;
use core::cell::Cell;
use rand_core::RngCore;

/// A vein is rich (state 1) or poor (0); assay (2) reads N(±gain, 1), drill (1) pays ±10 and
/// ends, leave (0) ends. `gain` is the scenario's one table entry.
struct Vein {
    gain: Cell<f32>,
}

impl Vein {
    fn new() -> Self {
        Self {
            gain: Cell::new(1.0),
        }
    }
}

const DONE: u8 = 2;

impl Problem for Vein {
    type State = u8;
    type Obs = [f32; 1];
    fn num_actions(&self) -> usize {
        3
    }
    fn safe_action(&self, _s: &u8) -> Action {
        0
    }
    fn discount(&self) -> f32 {
        0.95
    }
    fn is_terminal(&self, s: &u8) -> bool {
        *s & DONE != 0
    }
    fn step<R: RngCore>(&self, s: &u8, a: Action, _rng: &mut R) -> Step<u8> {
        let rich = *s & 1 == 1;
        match a {
            1 => Step {
                state: *s | DONE,
                reward: if rich { 10.0 } else { -10.0 },
            },
            2 => Step {
                state: *s,
                reward: -0.5,
            },
            _ => Step {
                state: *s | DONE,
                reward: 0.0,
            },
        }
    }
    fn is_sensing(&self, a: Action) -> bool {
        a == 2
    }
    fn sample_observation<R: RngCore>(&self, s: &u8, _a: Action, rng: &mut R) -> [f32; 1] {
        let m = if *s & 1 == 1 { 1.0 } else { -1.0 } * self.gain.get();
        [m + standard_normal(rng)]
    }
    fn observation_log_likelihood(&self, o: &[f32; 1], s: &u8, a: Action) -> f32 {
        if a != 2 {
            return if o[0] == 0.0 { 0.0 } else { f32::NEG_INFINITY };
        }
        let m = if *s & 1 == 1 { 1.0 } else { -1.0 } * self.gain.get();
        -0.5 * (o[0] - m) * (o[0] - m)
    }
    fn validate_observation(&self, o: &[f32; 1], _a: Action) -> Result<(), ObservationError> {
        if o[0].is_finite() {
            Ok(())
        } else {
            Err(ObservationError::NonFinite)
        }
    }
    fn num_inferred(&self, a: Action) -> usize {
        if a == 2 {
            2
        } else {
            1
        }
    }
    fn expected_observation(&self, s: &u8, _a: Action) -> [f32; 1] {
        [if *s & 1 == 1 { 1.0 } else { -1.0 } * self.gain.get()]
    }
    fn inferred_posterior(&self, o: &[f32; 1], _s: &u8, a: Action, out: &mut [f32; MAX_INFERRED]) {
        if a != 2 {
            out[0] = 1.0;
            return;
        }
        let p = 1.0 / (1.0 + libm::expf(-2.0 * self.gain.get() * o[0]));
        out[0] = 1.0 - p;
        out[1] = p;
    }
    fn inferred_prior(&self, s: &u8, a: Action, y: usize) -> f32 {
        if a != 2 {
            return 1.0;
        }
        let right = (y == 1) == (*s & 1 == 1);
        if right {
            0.84
        } else {
            0.16
        }
    }
    fn seal_tables(&self, s: &mut Seal) {
        s.f32(self.gain.get());
    }
    fn seal_state(&self, st: &u8, s: &mut Seal) {
        s.u32(u32::from(*st));
    }
}

type A = ShmAgent<Vein, 64, 256, 128>;

/// A started agent that has decided and observed one assay; and its checkpoint.
fn running(p: &Vein) -> (std::boxed::Box<A>, std::vec::Vec<u8>) {
    let mut a = std::boxed::Box::new(A::new(ShmBranching));
    a.configure(SearchConfig::DEFAULT, Budget::new(200, 8))
        .unwrap();
    a.start(7, 64, |r| (r.next_u32() & 1) as u8).unwrap();
    a.decide(p, &mut NoTicks).unwrap();
    a.observe(p, 2, &[0.7]).unwrap();
    let mut buf = std::vec![0u8; 4096];
    let n = a.save(1, None, &mut buf).unwrap();
    buf.truncate(n);
    (a, buf)
}

/// Replaces one particle's state without going through the agent (as an upset would).
fn damage_belief(a: &mut A) {
    let states: std::vec::Vec<u8> = a.belief.states().to_vec();
    let weights: std::vec::Vec<f32> = a.belief.weights().to_vec();
    let uniform = a.belief.is_uniform();
    let mut s = states.clone();
    s[5] ^= 1;
    a.belief.restore(&s, &weights, uniform).unwrap();
}

#[test]
fn a_changed_particle_is_refused_before_the_next_decision() {
    let p = Vein::new();
    let (mut a, _) = running(&p);
    damage_belief(&mut a);
    assert_eq!(
        a.decide(&p, &mut NoTicks),
        Err(AgentError::Corrupted(Corruption::Belief))
    );
    assert_eq!(
        a.observe(&p, 2, &[0.1]),
        Err(AgentError::Corrupted(Corruption::Belief))
    );
}

#[test]
fn a_flipped_generator_bit_is_refused() {
    let p = Vein::new();
    let (mut a, _) = running(&p);
    let mut bytes = a.rng.to_bytes();
    bytes[3] ^= 0x10;
    a.rng = Rng::from_bytes(bytes).unwrap();
    assert_eq!(
        a.decide(&p, &mut NoTicks),
        Err(AgentError::Corrupted(Corruption::Control))
    );
}

#[test]
fn a_changed_budget_or_step_count_is_refused() {
    let p = Vein::new();
    let (mut a, _) = running(&p);
    a.budget.max_simulations ^= 1 << 20;
    assert_eq!(
        a.decide(&p, &mut NoTicks),
        Err(AgentError::Corrupted(Corruption::Control))
    );
    let (mut a, _) = running(&p);
    a.steps ^= 4;
    assert_eq!(
        a.observe(&p, 2, &[0.1]),
        Err(AgentError::Corrupted(Corruption::Control))
    );
}

#[test]
fn changed_scenario_tables_are_refused() {
    let p = Vein::new();
    let (mut a, _) = running(&p);
    p.gain.set(f32::from_bits(1.0f32.to_bits() ^ 1));
    assert_eq!(
        a.decide(&p, &mut NoTicks),
        Err(AgentError::Corrupted(Corruption::Tables))
    );
}

#[test]
fn restoring_the_checkpoint_gives_the_undisturbed_decision() {
    let p = Vein::new();
    let (mut twin, _) = running(&p);
    let (mut a, ckpt) = running(&p);
    damage_belief(&mut a);
    assert!(a.decide(&p, &mut NoTicks).is_err());
    a.load(&p, 1, &ckpt).unwrap();
    let d = a.decide(&p, &mut NoTicks).unwrap();
    assert_eq!(d, twin.decide(&p, &mut NoTicks).unwrap());
    assert_eq!(
        a.observe(&p, d.action, &[0.3]),
        twin.observe(&p, d.action, &[0.3])
    );
    assert_eq!(a.belief.states(), twin.belief.states());
}

#[test]
fn with_the_checks_off_the_damage_goes_unseen() {
    let p = Vein::new();
    let (mut a, _) = running(&p);
    a.set_integrity_checks(false);
    damage_belief(&mut a);
    p.gain.set(2.0);
    assert!(a.decide(&p, &mut NoTicks).is_ok());
}

#[test]
fn the_checks_do_not_change_a_single_decision() {
    let p = Vein::new();
    let (mut on, _) = running(&p);
    let (mut off, _) = running(&p);
    off.set_integrity_checks(false);
    for step in 0..6 {
        let d = on.decide(&p, &mut NoTicks).unwrap();
        assert_eq!(d, off.decide(&p, &mut NoTicks).unwrap(), "step {step}");
        let o = [0.2 * step as f32 - 0.5];
        let o = if d.action == 2 { o } else { [0.0] };
        assert_eq!(on.observe(&p, d.action, &o), off.observe(&p, d.action, &o));
    }
    assert_eq!(on.rng, off.rng);
}
