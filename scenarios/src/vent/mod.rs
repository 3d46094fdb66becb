//! Hydrothermal vent prospecting: the worked example of a user's own problem.
//!
//! None of the paper's three studies; small enough to read in one sitting, and shaped like the
//! problems the planner is for. An autonomous vehicle follows a transect of [`LENGTH`] cells
//! along a ridge. [`CHIMNEYS`] chimneys stand at fixed cells; each is *active* (venting, prior
//! probability [`P_ACTIVE`]) or *extinct*, which the vehicle cannot see. It can
//!
//! * move back or forward (forward off the last cell ends the survey with [`END_REWARD`] for
//!   the data it brings home: the safe action);
//! * **sniff** chimney k from where it is: a four-channel chemical reading (methane, hydrogen
//!   sulphide, temperature anomaly, pH anomaly), Gaussian around the active or the extinct
//!   signature, the active one fading with distance as exp(−d / [`PLUME_LENGTH`]);
//! * **sample** the chimney it is at: +10 if it is active, −10 if it is extinct (once each), so
//!   that sampling blind (expected −2 under the prior) is worse than sniffing first.
//!
//! The inferred property of a sniff is ỹ ∈ {reads active, reads extinct}: what a two-class
//! classifier of the reading says. That is what the SHM planner branches on; the belief update
//! uses the full four-channel likelihood.

use rand_core::RngCore;
use serde::{Deserialize, Serialize};

pub mod hypotheses;

use shm_core::math::normal_cdf;
use shm_core::problem::{Action, ConstInit, ObservationError, Problem, Step, MAX_INFERRED};
use shm_core::rng::{bernoulli, standard_normal};

/// Cells of the transect.
pub const LENGTH: u8 = 8;
/// Chimneys on the transect.
pub const CHIMNEYS: usize = 3;
/// Cells of the chimneys.
pub const CHIMNEY_CELLS: [u8; CHIMNEYS] = [1, 4, 6];
/// Prior probability that a chimney is active.
pub const P_ACTIVE: f32 = 0.4;
/// Channels of a reading.
pub const CHANNELS: usize = 4;
/// The mean reading next to an active chimney (methane, H₂S, ΔT, pH anomaly; in units of the
/// sensor noise σ = [`NOISE`]).
pub const ACTIVE_SIGNATURE: [f32; CHANNELS] = [1.6, 1.2, 0.8, -0.6];
/// The mean reading of an extinct chimney (background).
pub const EXTINCT_SIGNATURE: [f32; CHANNELS] = [0.0; CHANNELS];
/// Per-channel sensor noise σ.
pub const NOISE: f32 = 1.0;
/// Distance (cells) over which an active plume's signature falls by e.
pub const PLUME_LENGTH: f32 = 2.5;
/// Largest magnitude a valid reading may have (a sensor word beyond it is a fault).
pub const OBS_RANGE: f32 = 50.0;
/// Discount factor.
pub const GAMMA: f32 = 0.95;
/// Reward of a sniff (its time and power).
pub const SNIFF_COST: f32 = -0.5;
/// Reward for ending the survey (the data reach the surface).
pub const END_REWARD: f32 = 5.0;

/// Move towards cell 0.
pub const BACK: Action = 0;
/// Move towards the end of the transect (the safe action; off the last cell ends the survey).
pub const FORWARD: Action = 1;
/// Sample the chimney at the vehicle's cell.
pub const SAMPLE: Action = 2;
/// Sniff chimney k: action `SNIFF_BASE + k`.
pub const SNIFF_BASE: Action = 3;

/// ỹ of a sniff that reads active.
pub const READS_ACTIVE: usize = 0;
/// ỹ of a sniff that reads extinct.
pub const READS_EXTINCT: usize = 1;

/// The full state: the vehicle's cell, the chimneys' hidden activity and what has been sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct VentState {
    /// The vehicle's cell.
    pub x: u8,
    /// Bit k: chimney k is active (hidden).
    pub active: u8,
    /// Bit k: chimney k has been sampled.
    pub sampled: u8,
    /// The survey has ended.
    pub done: bool,
}

impl VentState {
    /// Largest postcard encoding of a state (three bytes and a bool).
    pub const MAX_ENCODED_LEN: usize = 4;

    /// Whether chimney `k` is active.
    pub fn is_active(&self, k: usize) -> bool {
        k < CHIMNEYS && self.active & (1 << k) != 0
    }
}

impl ConstInit for VentState {
    const INIT: Self = Self {
        x: 0,
        active: 0,
        sampled: 0,
        done: false,
    };
}

/// The vent-prospecting problem. It has no parameters: every constant is above.
#[derive(Clone, Copy, Debug, Default)]
pub struct Vent;

impl Vent {
    /// A start state: the vehicle at cell 0, each chimney active with probability
    /// [`P_ACTIVE`].
    pub fn sample_initial<R: RngCore>(&self, rng: &mut R) -> VentState {
        let mut active = 0u8;
        for k in 0..CHIMNEYS {
            if bernoulli(rng, P_ACTIVE) {
                active |= 1 << k;
            }
        }
        VentState {
            active,
            ..VentState::INIT
        }
    }

    /// The chimney sniffed by `a`, if `a` is a sniff.
    pub fn sniffed(a: Action) -> Option<usize> {
        let k = usize::from(a.checked_sub(SNIFF_BASE)?);
        (k < CHIMNEYS).then_some(k)
    }

    /// The mean reading of chimney `k` from cell `x`.
    fn mean(x: u8, k: usize, active: bool) -> [f32; CHANNELS] {
        if !active {
            return EXTINCT_SIGNATURE;
        }
        let d = f32::from(x.abs_diff(CHIMNEY_CELLS[k % CHIMNEYS]));
        let g = libm::expf(-d / PLUME_LENGTH);
        let mut m = [0.0; CHANNELS];
        for ((m, a), e) in m.iter_mut().zip(ACTIVE_SIGNATURE).zip(EXTINCT_SIGNATURE) {
            *m = e + g * (a - e);
        }
        m
    }

    /// log N(o; mean, σ²I).
    fn log_density(o: &[f32; CHANNELS], mean: &[f32; CHANNELS]) -> f32 {
        let mut q = 0.0;
        for (x, m) in o.iter().zip(mean) {
            let z = (x - m) / NOISE;
            q += z * z;
        }
        // ½·ln(2π) = 0.918 938 5 per channel.
        -0.5 * q - CHANNELS as f32 * (0.918_938_5 + libm::logf(NOISE))
    }

    /// Distance between the two class means of a sniff of `k` from `x`, in units of σ.
    fn separation(x: u8, k: usize) -> f32 {
        let (a, e) = (Self::mean(x, k, true), Self::mean(x, k, false));
        let mut q = 0.0;
        for (a, e) in a.iter().zip(e.iter()) {
            q += (a - e) * (a - e);
        }
        libm::sqrtf(q) / NOISE
    }
}

impl Problem for Vent {
    type State = VentState;
    type Obs = [f32; CHANNELS];

    fn seal_state(&self, st: &VentState, s: &mut shm_core::integrity::Seal) {
        s.u32(
            u32::from(st.x)
                | u32::from(st.active) << 8
                | u32::from(st.sampled) << 16
                | u32::from(st.done) << 24,
        );
    }

    fn num_actions(&self) -> usize {
        usize::from(SNIFF_BASE) + CHIMNEYS
    }

    /// Forward: towards the end of the survey, legal everywhere.
    fn safe_action(&self, _s: &VentState) -> Action {
        FORWARD
    }

    fn discount(&self) -> f32 {
        GAMMA
    }

    fn is_terminal(&self, s: &VentState) -> bool {
        s.done
    }

    fn step<R: RngCore>(&self, s: &VentState, a: Action, _rng: &mut R) -> Step<VentState> {
        let mut next = *s;
        if s.done {
            return Step {
                state: next,
                reward: 0.0,
            };
        }
        let mut reward = 0.0;
        match a {
            BACK => next.x = s.x.saturating_sub(1),
            FORWARD if s.x + 1 >= LENGTH => {
                next.done = true;
                reward = END_REWARD;
            }
            FORWARD => next.x = s.x + 1,
            SAMPLE => {
                if let Some(k) = CHIMNEY_CELLS.iter().position(|&c| c == s.x) {
                    if s.sampled & (1 << k) == 0 {
                        next.sampled |= 1 << k;
                        reward = if s.is_active(k) { 10.0 } else { -10.0 };
                    }
                }
            }
            // A sniff costs time and power.
            _ => reward = SNIFF_COST,
        }
        Step {
            state: next,
            reward,
        }
    }

    fn is_sensing(&self, a: Action) -> bool {
        Self::sniffed(a).is_some()
    }

    fn sample_observation<R: RngCore>(&self, s: &VentState, a: Action, rng: &mut R) -> [f32; 4] {
        let Some(k) = Self::sniffed(a) else {
            return [0.0; CHANNELS];
        };
        let mut o = Self::mean(s.x, k, s.is_active(k));
        for x in o.iter_mut() {
            *x += NOISE * standard_normal(rng);
        }
        o
    }

    fn observation_log_likelihood(&self, o: &[f32; 4], s: &VentState, a: Action) -> f32 {
        match Self::sniffed(a) {
            Some(k) => Self::log_density(o, &Self::mean(s.x, k, s.is_active(k))),
            None if o.iter().all(|&x| x == 0.0) => 0.0,
            None => f32::NEG_INFINITY,
        }
    }

    fn validate_observation(&self, o: &[f32; 4], a: Action) -> Result<(), ObservationError> {
        if usize::from(a) >= self.num_actions() {
            return Err(ObservationError::NoSuchAction);
        }
        for &x in o {
            if !x.is_finite() {
                return Err(ObservationError::NonFinite);
            }
            if x != 0.0 && !x.is_normal() {
                return Err(ObservationError::Subnormal);
            }
            if x.abs() > OBS_RANGE {
                return Err(ObservationError::OutOfRange);
            }
        }
        if !self.is_sensing(a) && o.iter().any(|&x| x != 0.0) {
            return Err(ObservationError::UnexpectedObservation);
        }
        Ok(())
    }

    fn num_inferred(&self, a: Action) -> usize {
        if self.is_sensing(a) {
            2
        } else {
            1
        }
    }

    fn expected_observation(&self, s: &VentState, a: Action) -> [f32; 4] {
        match Self::sniffed(a) {
            Some(k) => Self::mean(s.x, k, s.is_active(k)),
            None => [0.0; CHANNELS],
        }
    }

    /// The classifier's posterior with a flat prior: a logistic of the log-likelihood ratio.
    fn inferred_posterior(
        &self,
        o: &[f32; 4],
        s: &VentState,
        a: Action,
        out: &mut [f32; MAX_INFERRED],
    ) {
        let Some(k) = Self::sniffed(a) else {
            out[0] = 1.0;
            return;
        };
        let la = Self::log_density(o, &Self::mean(s.x, k, true));
        let le = Self::log_density(o, &Self::mean(s.x, k, false));
        let p = 1.0 / (1.0 + libm::expf(le - la));
        out[READS_ACTIVE] = p;
        out[READS_EXTINCT] = 1.0 - p;
    }

    /// The probability that the classifier reads the truth: Φ(Δ/2) for two Gaussian classes Δ σ
    /// apart.
    fn inferred_prior(&self, s: &VentState, a: Action, y: usize) -> f32 {
        let Some(k) = Self::sniffed(a) else {
            return 1.0;
        };
        let right = normal_cdf(0.5 * Self::separation(s.x, k));
        let truth = if s.is_active(k) {
            READS_ACTIVE
        } else {
            READS_EXTINCT
        };
        if y == truth {
            right
        } else {
            1.0 - right
        }
    }

    /// Back only off cell 0, sample only at a chimney not yet sampled; forward and every sniff
    /// always. Depends only on the observable part of the state.
    fn legal_actions(&self, s: &VentState) -> u32 {
        let mut m = (1u32 << FORWARD) | (((1u32 << CHIMNEYS) - 1) << SNIFF_BASE);
        if s.x > 0 {
            m |= 1 << BACK;
        }
        if let Some(k) = CHIMNEY_CELLS.iter().position(|&c| c == s.x) {
            if s.sampled & (1 << k) == 0 {
                m |= 1 << SAMPLE;
            }
        }
        m
    }

    /// Heads for the end of the survey (it never looks at the hidden activity).
    fn rollout_action<R: RngCore>(&self, _s: &VentState, _rng: &mut R) -> Action {
        FORWARD
    }

    fn is_valid_state(&self, s: &VentState) -> bool {
        let mask = (1u8 << CHIMNEYS) - 1;
        s.x < LENGTH && s.active & !mask == 0 && s.sampled & !mask == 0
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use shm_core::rng::rng_from_seed;

    #[test]
    fn sampling_pays_once_and_forward_off_the_end_ends_the_survey() {
        let p = Vent;
        let mut rng = rng_from_seed(1);
        let mut s = VentState {
            x: 1,
            active: 0b001,
            ..VentState::INIT
        };
        let st = p.step(&s, SAMPLE, &mut rng);
        assert_eq!(st.reward, 10.0);
        assert_eq!(p.step(&st.state, SAMPLE, &mut rng).reward, 0.0);
        s.x = 4;
        assert_eq!(p.step(&s, SAMPLE, &mut rng).reward, -10.0);
        s.x = LENGTH - 1;
        let end = p.step(&s, FORWARD, &mut rng);
        assert!(end.state.done && p.is_terminal(&end.state));
        assert_eq!(end.reward, END_REWARD);
        assert_eq!(p.legal_actions(&VentState::INIT) & (1 << BACK), 0);
        assert_ne!(p.legal_actions(&s) & (1 << BACK), 0);
    }

    #[test]
    fn the_classifier_is_right_more_often_near_the_chimney() {
        let p = Vent;
        let near = VentState {
            x: 4,
            active: 0b010,
            ..VentState::INIT
        };
        let far = VentState { x: 0, ..near };
        let a = SNIFF_BASE + 1;
        let (pn, pf) = (
            p.inferred_prior(&near, a, READS_ACTIVE),
            p.inferred_prior(&far, a, READS_ACTIVE),
        );
        assert!(pn > pf && pf > 0.5, "{pn} {pf}");
        assert!((p.inferred_prior(&near, a, READS_EXTINCT) + pn - 1.0).abs() < 1e-6);
        let mut out = [0.0; MAX_INFERRED];
        p.inferred_posterior(&p.expected_observation(&near, a), &near, a, &mut out);
        assert!(out[READS_ACTIVE] > 0.9, "{out:?}");
    }

    #[test]
    fn readings_from_outside_are_checked() {
        let p = Vent;
        let a = SNIFF_BASE;
        assert_eq!(
            p.validate_observation(&[f32::NAN, 0.0, 0.0, 0.0], a),
            Err(ObservationError::NonFinite)
        );
        assert_eq!(
            p.validate_observation(&[60.0, 0.0, 0.0, 0.0], a),
            Err(ObservationError::OutOfRange)
        );
        assert_eq!(
            p.validate_observation(&[1.0, 0.0, 0.0, 0.0], FORWARD),
            Err(ObservationError::UnexpectedObservation)
        );
        assert_eq!(
            p.validate_observation(&[0.0; 4], 9),
            Err(ObservationError::NoSuchAction)
        );
        assert!(p.validate_observation(&[1.0, -2.0, 0.5, 0.0], a).is_ok());
    }
}
