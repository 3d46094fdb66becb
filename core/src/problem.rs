//! The contract between a scenario and the planners.
//!
//! A scenario (standard RockSample, extended RockSample, Cuprite) implements [`Problem`]: a
//! generative model with a fixed-size action set, an observation model with a likelihood, and the
//! SHM pieces the planner needs to branch on inferred properties ỹ instead of raw observations:
//! an expected observation for a sampled state, the posterior P(ỹ | o_exp, s', a) and the prior
//! P(ỹ | s', a). Both planners and the particle belief use only this trait, so a scenario is
//! planned by the SHM planner and by POMCPOW without any change.
//!
//! Every method must be total: no panics for any state the scenario itself produced and any
//! action index below [`Problem::num_actions`]. Data from outside (real observations) goes
//! through [`Problem::validate_observation`] first.

use rand_core::RngCore;

use crate::integrity::Seal;

/// An index into a scenario's fixed action set (`0..num_actions`).
pub type Action = u8;

/// Largest action set any scenario may declare; the planners keep a 32-bit mask of tried actions.
pub const MAX_ACTIONS: usize = 32;

/// Largest inferred-property set |Ỹ| any scenario may declare (branches per sensing node).
pub const MAX_INFERRED: usize = 8;

/// The mask with the first `n` actions set (n ≤ [`MAX_ACTIONS`]).
pub fn all_actions(n: usize) -> u32 {
    if n >= MAX_ACTIONS {
        u32::MAX
    } else {
        (1u32 << n) - 1
    }
}

/// A value usable in `const` initialisers, so that planner storage can live in a `static`
/// without running code at start-up (and without `unsafe`).
pub trait ConstInit: Copy {
    /// The placeholder value stored in unused slots.
    const INIT: Self;
}

impl ConstInit for () {
    const INIT: Self = ();
}

impl<const N: usize> ConstInit for [f32; N] {
    const INIT: Self = [0.0; N];
}

impl ConstInit for u8 {
    const INIT: Self = 0;
}

/// The result of one generative step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<S> {
    /// The next state s'.
    pub state: S,
    /// The immediate reward R(s, a).
    pub reward: f32,
}

/// Why an observation from outside was refused. The belief is left untouched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ObservationError {
    /// A component is NaN or infinite.
    NonFinite,
    /// A component is larger in magnitude than the scenario's declared sensor range.
    OutOfRange,
    /// A component is subnormal (a sign of a corrupted or underflowed sensor word).
    Subnormal,
    /// The observation has the wrong number of components.
    WrongLength,
    /// The action index does not exist in this scenario.
    NoSuchAction,
    /// The action does not observe, but a non-null observation was supplied.
    UnexpectedObservation,
}

impl core::fmt::Display for ObservationError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            Self::NonFinite => "observation has a NaN or infinite component",
            Self::OutOfRange => "observation component outside the sensor range",
            Self::Subnormal => "observation component is subnormal",
            Self::WrongLength => "observation has the wrong length",
            Self::NoSuchAction => "no such action",
            Self::UnexpectedObservation => "a non-sensing action received an observation",
        };
        f.write_str(s)
    }
}

impl core::error::Error for ObservationError {}

/// An observation that passed [`Problem::validate_observation`] for an existing action.
///
/// The only way to build one is [`Validated::check`], so the belief's update functions that take
/// it cannot be handed an observation that was never checked.
#[derive(Clone, Copy, Debug)]
pub struct Validated<'a, O> {
    obs: &'a O,
    action: Action,
}

impl<'a, O> Validated<'a, O> {
    /// Checks that `a` is one of the scenario's actions and that `o` is a valid observation
    /// for it.
    ///
    /// # Errors
    /// [`ObservationError::NoSuchAction`] for an action out of range, else the scenario's
    /// own verdict.
    pub fn check<P: Problem<Obs = O>>(
        problem: &P,
        a: Action,
        o: &'a O,
    ) -> Result<Self, ObservationError> {
        if usize::from(a) >= problem.num_actions() {
            return Err(ObservationError::NoSuchAction);
        }
        problem.validate_observation(o, a)?;
        Ok(Self { obs: o, action: a })
    }

    /// The observation.
    pub fn observation(&self) -> &'a O {
        self.obs
    }

    /// The action it was validated for.
    pub fn action(&self) -> Action {
        self.action
    }
}

/// Preferred actions for the tree's action selection ([`Problem::action_prior`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionPrior {
    /// Bit a set = action a is preferred.
    pub mask: u32,
    /// Pseudo-visits a preferred action starts with (≥ 0).
    pub visits: f32,
    /// Mean return those pseudo-visits carry.
    pub value: f32,
    /// The tree tries only preferred actions where any is legal (POMCP's "smart" knowledge
    /// restricted to the preferred set); otherwise the others follow once every preferred
    /// action has been tried.
    pub exclusive: bool,
    /// Progressive un-pruning of an exclusive prior: a node already visited this many times
    /// tries the other legal actions too, so that a large budget can find what the preferred
    /// set leaves out while a small one stays within it. `u32::MAX`: never (the set binds at
    /// every visit count).
    pub unprune_at: u32,
}

impl ActionPrior {
    /// No preference: the plain UCB1.
    pub const NONE: Self = Self {
        mask: 0,
        visits: 0.0,
        value: 0.0,
        exclusive: false,
        unprune_at: u32::MAX,
    };
}

/// A POMDP scenario as the planners see it.
pub trait Problem {
    /// A full state s = (y, s_r): hidden physical properties and the rest.
    type State: ConstInit + PartialEq + core::fmt::Debug;
    /// A raw observation (a fixed-size vector, or a small enum for discrete sensors).
    type Obs: ConstInit + PartialEq;

    /// Number of actions; always ≤ [`MAX_ACTIONS`].
    fn num_actions(&self) -> usize;

    /// Discount factor γ in `[0, 1)`.
    fn discount(&self) -> f32;

    /// The action the agent executes when planning cannot produce one (an arena too small for
    /// the root, a budget that allows no simulation, a root whose every particle is terminal):
    /// an action that is always legal in `s` and never harmful, such as heading for the exit.
    /// It must be below [`Problem::num_actions`]; otherwise every `decide` is refused with
    /// `AgentError::BadProblem`.
    fn safe_action(&self, s: &Self::State) -> Action;

    /// Whether `s` is terminal (no further reward).
    fn is_terminal(&self, s: &Self::State) -> bool;

    /// Samples s' ~ T(s, a, ·) and returns it with R(s, a).
    fn step<R: RngCore>(&self, s: &Self::State, a: Action, rng: &mut R) -> Step<Self::State>;

    /// Whether `a` returns an informative observation (a sensing action).
    fn is_sensing(&self, a: Action) -> bool;

    /// The observation every non-sensing action returns.
    fn null_observation(&self) -> Self::Obs {
        Self::Obs::INIT
    }

    /// Samples o ~ P(o | s', a).
    fn sample_observation<R: RngCore>(
        &self,
        s_next: &Self::State,
        a: Action,
        rng: &mut R,
    ) -> Self::Obs;

    /// log P(o | s', a); `-inf` when impossible. Finite for every validated `o`.
    fn observation_log_likelihood(&self, o: &Self::Obs, s_next: &Self::State, a: Action) -> f32;

    /// Checks an observation that came from outside (a sensor, an uplink) before any belief
    /// update uses it.
    fn validate_observation(&self, o: &Self::Obs, a: Action) -> Result<(), ObservationError>;

    /// Number of inferred properties |Ỹ| that action `a` can produce (1 for non-sensing actions);
    /// always ≤ [`MAX_INFERRED`].
    fn num_inferred(&self, a: Action) -> usize;

    /// ComputeExpectedObs(s') of Algorithm 1: the characteristic observation of `s_next` under `a`.
    fn expected_observation(&self, s_next: &Self::State, a: Action) -> Self::Obs;

    /// P(ỹ | o, s', a) for every ỹ, normalised, written to `out[..num_inferred(a)]`.
    fn inferred_posterior(
        &self,
        o: &Self::Obs,
        s_next: &Self::State,
        a: Action,
        out: &mut [f32; MAX_INFERRED],
    );

    /// P(ỹ | o_exp, s', a) at o_exp = [`Problem::expected_observation`]`(s_next, a)`: what the
    /// SHM branch rule evaluates at every sensing expansion. The default computes exactly that;
    /// a scenario whose answer depends only on a few discrete features of `s_next` may return
    /// it from a table built with the same arithmetic (extended RockSample does: on a
    /// soft-float target this was most of a planning step), so the result must be
    /// bit-identical to the default.
    fn expected_inferred_posterior(
        &self,
        s_next: &Self::State,
        a: Action,
        out: &mut [f32; MAX_INFERRED],
    ) {
        let o_exp = self.expected_observation(s_next, a);
        self.inferred_posterior(&o_exp, s_next, a, out);
    }

    /// The inferred property ỹ that the real observation `o` of `a` selects, with `s_next` a
    /// state of the updated belief: the SHM branch a reused tree continues from (see
    /// [`crate::agent::Agent::set_tree_reuse`]). The default is the most probable ỹ under
    /// [`Problem::inferred_posterior`]; a scenario whose sensor reports ỹ itself returns it.
    fn observed_branch(&self, o: &Self::Obs, s_next: &Self::State, a: Action) -> usize {
        let mut p = [0.0f32; MAX_INFERRED];
        self.inferred_posterior(o, s_next, a, &mut p);
        let k = self.num_inferred(a).clamp(1, MAX_INFERRED);
        let mut best = 0usize;
        for i in 1..k {
            if p[i] > p[best] {
                best = i;
            }
        }
        best
    }

    /// How far apart two observations of `a` are, for POMCPOW's tree reuse (it continues from
    /// the observation node nearest the real observation, and only at a finite distance). The
    /// default is 0 for equal observations and +∞ otherwise, which suits discrete sensors.
    fn observation_distance(&self, _a: Action, x: &Self::Obs, y: &Self::Obs) -> f32 {
        if x == y {
            0.0
        } else {
            f32::INFINITY
        }
    }

    /// P(ỹ | s', a): the probability that sensing with `a` in `s_next` leads to inferring `y_tilde`.
    /// UpdateBelief of Algorithm 1 weights a child's particles by it.
    fn inferred_prior(&self, s_next: &Self::State, a: Action, y_tilde: usize) -> f32;

    /// The actions that make sense in `s`, as a bit mask over `0..num_actions()` (bit a set =
    /// action a allowed). It may depend only on the fully observable part of the state, so that
    /// every particle of a belief agrees. The planners never try other actions; an empty mask
    /// is treated as "all actions". The default allows every action.
    fn legal_actions(&self, s: &Self::State) -> u32 {
        let _ = s;
        all_actions(self.num_actions())
    }

    /// Domain knowledge for the tree's action selection (POMCP's "preferred actions" in the
    /// tree): the actions worth trying in `s`, each of which UCB1 then treats as if it had
    /// already been tried [`ActionPrior::visits`] times with mean return
    /// [`ActionPrior::value`]. Like [`Self::legal_actions`] it may depend only on the fully
    /// observable part of the state. The prior only steers which action the descent tries;
    /// the Q values backed up, and so the action chosen at the root, stay the simulations'
    /// own. The default prefers nothing, and the search is then exactly the plain UCB1.
    fn action_prior(&self, s: &Self::State) -> ActionPrior {
        let _ = s;
        ActionPrior::NONE
    }

    /// Folds an observation into the fully observable part of a state (the rover's record of
    /// what it has sensed), for scenarios whose rollout policy uses that record, as POMCP's
    /// preferred actions used the history. Called on every particle by the belief update, and on
    /// the particles POMCPOW deposits under an observation node. The default does nothing.
    fn observe_into_state(&self, s: &mut Self::State, a: Action, o: &Self::Obs) {
        let _ = (s, a, o);
    }

    /// The same for an inferred property ỹ: called on the particles the SHM planner deposits
    /// under the branch (a, ỹ). The default does nothing.
    fn infer_into_state(&self, s: &mut Self::State, a: Action, y_tilde: usize) {
        let _ = (s, a, y_tilde);
    }

    /// The rollout policy at the frontier of the tree. The default is uniformly random; a scenario
    /// may supply domain knowledge (as POMCP's preferred actions did) and must document whether it
    /// looks at hidden state.
    fn rollout_action<R: RngCore>(&self, s: &Self::State, rng: &mut R) -> Action {
        let _ = s;
        crate::rng::below(rng, self.num_actions()) as Action
    }

    /// A rollout from `s` of at most `steps` generative steps with [`Self::rollout_action`]:
    /// the discounted return Σ γᵗ rₜ and the number of steps taken. The default is the plain
    /// loop (stop at a terminal state; an out-of-range policy action becomes action 0). Most of
    /// a search's transitions are rollout steps, so a scenario may replace the loop with one
    /// specialised to its dynamics; it must be bit-identical to the default (the same draws in
    /// the same order, the same arithmetic), which its tests must show.
    fn rollout<R: RngCore>(&self, s: &Self::State, steps: usize, rng: &mut R) -> (f32, u32) {
        let gamma = self.discount();
        let na = self.num_actions();
        let mut s = *s;
        let mut g = 0.0f32;
        let mut disc = 1.0f32;
        let mut taken = 0u32;
        for _ in 0..steps {
            if self.is_terminal(&s) {
                break;
            }
            let mut a = self.rollout_action(&s, rng);
            if usize::from(a) >= na {
                a = 0;
            }
            let step = self.step(&s, a, rng);
            taken += 1;
            g += disc * step.reward;
            disc *= gamma;
            s = step.state;
        }
        (g, taken)
    }

    /// Whether `s` is a state this scenario could have produced (rover on the grid, hidden
    /// properties in range, ...). Used to vet states that come from outside, such as the
    /// particles of a loaded [`crate::checkpoint`]. The default accepts every state.
    fn is_valid_state(&self, s: &Self::State) -> bool {
        let _ = s;
        true
    }

    /// Folds the scenario's tables (what planning reads and no operation changes: the map, the
    /// model parameters, precomputed tables) into `seal`. The agent seals them when a mission
    /// starts and checks the seal before every decision and update, so that a memory upset in
    /// them is caught before it is used (see [`crate::integrity`]). The default folds nothing,
    /// which leaves the tables unprotected.
    fn seal_tables(&self, seal: &mut Seal) {
        let _ = seal;
    }

    /// Folds every field of state `s` into `seal`, for the belief's seal (see
    /// [`crate::integrity`]). The default folds nothing, which leaves the belief's states
    /// unprotected (its weights still are).
    fn seal_state(&self, s: &Self::State, seal: &mut Seal) {
        let _ = (s, seal);
    }
}

#[cfg(test)]
mod default_tests;
