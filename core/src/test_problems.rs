//! Scenarios small enough to compute by hand, shared by the core's unit tests (compiled for
//! tests only).

#![allow(clippy::unwrap_used)]

use crate::belief::{FactoredProblem, HierarchicalProblem, HypothesisMap};
use crate::integrity::Seal;
use crate::problem::{all_actions, Action, ObservationError, Problem, Step, MAX_INFERRED};
use crate::rng::uniform01;
use core::cell::Cell;
use rand_core::RngCore;

/// A generator that always returns the same word: `uniform01` of `Fixed(w)` is
/// `(w >> 8) · 2⁻²⁴`, so a test can place a draw exactly on a boundary.
pub(crate) struct Fixed(pub(crate) u32);

impl RngCore for Fixed {
    fn next_u32(&mut self) -> u32 {
        self.0
    }
    fn next_u64(&mut self) -> u64 {
        u64::from(self.0)
    }
    fn fill_bytes(&mut self, dst: &mut [u8]) {
        dst.fill(0);
    }
}

/// ln 0.8 and ln 0.2: a coin reading is right with probability 0.8.
const LN_RIGHT: f32 = -0.223_143_55;
const LN_WRONG: f32 = -1.609_438;

/// Two hidden coins (bits 0 and 1 of the state) and a step counter (bits 2–7). Action 0 ends
/// the mission and pays +10 if coin 0 shows 1, −10 otherwise; actions 1 and 2 read coin 0 and
/// coin 1 (right with probability 0.8, reward −1). The counter ends the mission after
/// [`Coins::STEPS`] steps. Both factors are independent, so the factored belief is exact.
pub(crate) struct Coins {
    /// The prior P(coin i = 1).
    pub(crate) heads: [f32; 2],
    /// Two hypotheses above the coins (for the hierarchical belief): "biased to heads"
    /// P(1 | h = 0) = 0.9 against "biased to tails" P(1 | h = 1) = 0.2, at P(h = 0) = 0.3.
    pub(crate) map: HypothesisMap<2, 2>,
}

impl Coins {
    /// Steps after which every state is terminal.
    pub(crate) const STEPS: u8 = 8;

    pub(crate) fn new() -> Self {
        Self {
            heads: [0.5, 0.7],
            map: HypothesisMap::new([0.3, 0.7], [[0.1, 0.9], [0.8, 0.2]]).unwrap(),
        }
    }

    pub(crate) fn coin(s: u8, i: usize) -> u8 {
        (s >> i) & 1
    }

    pub(crate) fn steps(s: u8) -> u8 {
        s >> 2
    }
}

impl Problem for Coins {
    type State = u8;
    type Obs = u8;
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
        Self::steps(*s) >= Self::STEPS
    }
    fn step<R: RngCore>(&self, s: &u8, a: Action, _rng: &mut R) -> Step<u8> {
        let coins = *s & 3;
        if a == 0 {
            return Step {
                state: coins | (Self::STEPS << 2),
                reward: if Self::coin(*s, 0) == 1 { 10.0 } else { -10.0 },
            };
        }
        Step {
            state: coins | ((Self::steps(*s) + 1).min(Self::STEPS) << 2),
            reward: -1.0,
        }
    }
    fn is_sensing(&self, a: Action) -> bool {
        a == 1 || a == 2
    }
    fn sample_observation<R: RngCore>(&self, s: &u8, a: Action, rng: &mut R) -> u8 {
        if !self.is_sensing(a) {
            return 0;
        }
        let c = Self::coin(*s, usize::from(a - 1));
        if uniform01(rng) < 0.8 {
            c
        } else {
            1 - c
        }
    }
    fn observation_log_likelihood(&self, o: &u8, s: &u8, a: Action) -> f32 {
        if !self.is_sensing(a) {
            return if *o == 0 { 0.0 } else { f32::NEG_INFINITY };
        }
        if *o == Self::coin(*s, usize::from(a - 1)) {
            LN_RIGHT
        } else {
            LN_WRONG
        }
    }
    fn validate_observation(&self, o: &u8, a: Action) -> Result<(), ObservationError> {
        if usize::from(a) >= self.num_actions() {
            Err(ObservationError::NoSuchAction)
        } else if *o > 1 {
            Err(ObservationError::OutOfRange)
        } else {
            Ok(())
        }
    }
    fn num_inferred(&self, a: Action) -> usize {
        if self.is_sensing(a) {
            2
        } else {
            1
        }
    }
    fn expected_observation(&self, s: &u8, a: Action) -> u8 {
        if self.is_sensing(a) {
            Self::coin(*s, usize::from(a - 1))
        } else {
            0
        }
    }
    fn inferred_posterior(&self, o: &u8, _s: &u8, a: Action, out: &mut [f32; MAX_INFERRED]) {
        if !self.is_sensing(a) {
            out[0] = 1.0;
            return;
        }
        let p1 = if *o == 1 { 0.8 } else { 0.2 };
        out[0] = 1.0 - p1;
        out[1] = p1;
    }
    fn inferred_prior(&self, s: &u8, a: Action, y: usize) -> f32 {
        if !self.is_sensing(a) {
            return 1.0;
        }
        if usize::from(Self::coin(*s, usize::from(a - 1))) == y {
            0.8
        } else {
            0.2
        }
    }
    fn seal_tables(&self, seal: &mut Seal) {
        seal.f32s(&self.heads);
    }
    fn seal_state(&self, s: &u8, seal: &mut Seal) {
        seal.u32(u32::from(*s));
    }
}

impl HierarchicalProblem<2, 2, 2> for Coins {
    fn hypotheses(&self) -> &HypothesisMap<2, 2> {
        &self.map
    }
}

impl FactoredProblem<2, 2> for Coins {
    fn prior_marginals(&self) -> [[f32; 2]; 2] {
        [
            [1.0 - self.heads[0], self.heads[0]],
            [1.0 - self.heads[1], self.heads[1]],
        ]
    }
    fn with_factors(&self, s: &u8, values: &[u8; 2]) -> u8 {
        (*s & !3) | (values[0] & 1) | ((values[1] & 1) << 1)
    }
    fn factor_log_likelihoods(
        &self,
        o: &u8,
        _s: &u8,
        a: Action,
        out: &mut [f32; 2],
    ) -> Option<usize> {
        if !self.is_sensing(a) {
            return None;
        }
        for (k, l) in out.iter_mut().enumerate() {
            *l = if usize::from(*o) == k {
                LN_RIGHT
            } else {
                LN_WRONG
            };
        }
        Some(usize::from(a - 1))
    }
}

/// A walk of `na` actions that pays `reward[a]` per step and ends after 5 steps, with a
/// declared action count, safe action and legal mask the tests can change. The legal mask
/// depends on the state (state 0 allows only action 0, any other state only action 1), which
/// a real scenario must not do: it lets a test make the search's best action illegal where
/// the agent stands.
pub(crate) struct Walk {
    pub(crate) na: Cell<usize>,
    pub(crate) safe: Cell<Action>,
    pub(crate) split_legal: Cell<bool>,
}

impl Walk {
    pub(crate) fn new(na: usize) -> Self {
        Self {
            na: Cell::new(na),
            safe: Cell::new(0),
            split_legal: Cell::new(false),
        }
    }
}

impl Problem for Walk {
    type State = u8;
    type Obs = u8;
    fn num_actions(&self) -> usize {
        self.na.get()
    }
    fn safe_action(&self, _s: &u8) -> Action {
        self.safe.get()
    }
    fn discount(&self) -> f32 {
        0.9
    }
    fn is_terminal(&self, s: &u8) -> bool {
        *s >= 5 + 16
    }
    fn step<R: RngCore>(&self, s: &u8, a: Action, _rng: &mut R) -> Step<u8> {
        // States 0 and 16 start the two halves of the split legal mask; both walk on.
        Step {
            state: s.saturating_add(1).max(16),
            reward: f32::from(a),
        }
    }
    fn is_sensing(&self, _a: Action) -> bool {
        false
    }
    fn sample_observation<R: RngCore>(&self, _s: &u8, _a: Action, _rng: &mut R) -> u8 {
        0
    }
    fn observation_log_likelihood(&self, o: &u8, _s: &u8, _a: Action) -> f32 {
        if *o == 0 {
            0.0
        } else {
            f32::NEG_INFINITY
        }
    }
    fn validate_observation(&self, _o: &u8, a: Action) -> Result<(), ObservationError> {
        if usize::from(a) < self.na.get() {
            Ok(())
        } else {
            Err(ObservationError::NoSuchAction)
        }
    }
    fn num_inferred(&self, _a: Action) -> usize {
        1
    }
    fn expected_observation(&self, _s: &u8, _a: Action) -> u8 {
        0
    }
    fn inferred_posterior(&self, _o: &u8, _s: &u8, _a: Action, out: &mut [f32; MAX_INFERRED]) {
        out[0] = 1.0;
    }
    fn inferred_prior(&self, _s: &u8, _a: Action, _y: usize) -> f32 {
        1.0
    }
    fn legal_actions(&self, s: &u8) -> u32 {
        if !self.split_legal.get() {
            return all_actions(self.na.get());
        }
        if *s == 0 {
            0b01
        } else {
            0b10
        }
    }
}

/// The same coins seen as one factor (coin 0 only): a second shape of factored belief, for
/// checkpoints that must refuse another shape.
impl FactoredProblem<1, 2> for Coins {
    fn prior_marginals(&self) -> [[f32; 2]; 1] {
        [[1.0 - self.heads[0], self.heads[0]]]
    }
    fn with_factors(&self, s: &u8, values: &[u8; 1]) -> u8 {
        (*s & !1) | (values[0] & 1)
    }
    fn factor_log_likelihoods(
        &self,
        o: &u8,
        s: &u8,
        a: Action,
        out: &mut [f32; 2],
    ) -> Option<usize> {
        match <Self as FactoredProblem<2, 2>>::factor_log_likelihoods(self, o, s, a, out) {
            Some(0) => Some(0),
            _ => None,
        }
    }
}
