//! Beliefs: what the agent knows of the hidden state, and how an observation changes it.
//!
//! The planner needs three things of a belief: whether it holds anything, a state drawn from it
//! (the root of every simulation), and a state that shows the observable part (for the safe
//! action). Execution needs one more: folding in a validated observation. [`Belief`] is that
//! contract; two implementations fly:
//!
//! * [`ParticleBelief`]: `N` weighted states with systematic resampling, for any scenario;
//! * [`FactoredBelief`]: the exact posterior of a scenario whose hidden state is `F`
//!   independent discrete factors, each observed on its own (Cuprite: ten rocks, five mineral
//!   classes), stored as `F` marginals of `K` probabilities. A particle filter over such a state
//!   loses the diversity of every unsensed factor after a few confident readings; this belief
//!   does not, in `F·K` floats;
//! * [`HierarchicalBelief`]: the exact posterior of the full Science Hypothesis Map, with
//!   investigation hypotheses H above those factors (P(h) · Πᵢ P(yᵢ | h)): a mixture over h of
//!   factored posteriors weighted by P(h | data), in `H·(1 + F·K)` floats. A reading at one
//!   rock moves the others through h.

mod factored;
mod hypothesis;
mod particle;

pub(crate) use factored::check_marginals;
pub use factored::{FactoredBelief, FactoredProblem, MARGINAL_SUM_TOLERANCE};
pub(crate) use hypothesis::check_all as check_hierarchical;
pub use hypothesis::{
    HierarchicalBelief, HierarchicalProblem, HypothesisError, HypothesisMap, HypothesisPosterior,
    RowFault, MAX_HYPOTHESES,
};
pub use particle::ParticleBelief;

use crate::integrity::{Corruption, Seal};
use crate::problem::{ObservationError, Problem, Validated};
use rand_core::RngCore;

/// A belief the agent can plan from and update.
pub trait Belief<P: Problem>: Sized {
    /// The empty belief, usable in a `static` initialiser (all zero bytes when the scenario's
    /// `State::INIT` is).
    const EMPTY: Self;

    /// Whether the belief holds nothing to plan from (not started).
    fn is_empty(&self) -> bool;

    /// Draws a state from the belief (`None` when it is empty).
    fn draw<R: RngCore>(&self, problem: &P, rng: &mut R) -> Option<P::State>;

    /// A state whose fully observable part is the belief's (the rover's cell, the step count):
    /// what the scenario's safe action is chosen from. `None` when empty.
    fn representative(&self) -> Option<&P::State>;

    /// Execute of Algorithm 1 for an observation that has been validated: predict through the
    /// transition model, condition on the observation with the full likelihood.
    fn update_with<R: RngCore>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        rng: &mut R,
    ) -> UpdateEvent;

    /// Folds the belief (its weights or marginals, its bookkeeping and, through
    /// [`Problem::seal_state`], its states) into `seal`, and checks in the same pass that it is
    /// sound: every weight finite and non-negative with a positive total (particles), every
    /// marginal a distribution (factored).
    ///
    /// # Errors
    /// [`Corruption::NonFinite`] for an unsound belief (the seal is then meaningless).
    fn seal(&self, problem: &P, seal: &mut Seal) -> Result<(), Corruption>;

    /// [`Self::update_with`] for a belief sealed as `sealed` ([`Self::seal`]), checked while it
    /// runs: the belief it starts from must be the sealed one, and an upset of the belief while
    /// the update rewrites it must not be sealed into the result. Returns the event and the
    /// seal of the updated belief.
    ///
    /// This default checks the seal before the update and seals the result after it, which
    /// leaves the update itself unguarded; [`ParticleBelief`] overrides it with checks folded
    /// into the update's own passes.
    ///
    /// # Errors
    /// [`Corruption::Belief`] if the belief was not the sealed one when the update read it, or
    /// changed between the update's passes; [`Corruption::NonFinite`] if it was or became
    /// unsound. The belief is then not to be used: the caller restores a checkpoint.
    fn update_sealed<R: RngCore>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        rng: &mut R,
        sealed: u64,
    ) -> Result<(UpdateEvent, u64), Corruption> {
        let mut before = Seal::new();
        self.seal(problem, &mut before)?;
        if before.value() != sealed {
            return Err(Corruption::Belief);
        }
        let ev = self.update_with(problem, o, rng);
        let mut after = Seal::new();
        self.seal(problem, &mut after)?;
        Ok((ev, after.value()))
    }
}

/// What a belief update did besides the normal path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum UpdateEvent {
    /// Predicted, reweighted and resampled normally.
    Normal,
    /// Every particle gave the observation zero likelihood: the observation was ignored (the
    /// update is a prediction only) and the belief kept its prior weights.
    Deprived,
}

/// Why a belief operation was refused. The belief is left byte-identical.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum BeliefError {
    /// The observation failed the scenario's validation.
    Observation(ObservationError),
    /// The belief holds no particles, or none were offered.
    Empty,
    /// The states and the weights offered differ in number.
    LengthMismatch,
    /// More particles were offered than the capacity `N`.
    Capacity,
    /// A weight was negative, NaN or infinite, or all weights were zero.
    BadWeights,
}

impl core::fmt::Display for BeliefError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Observation(e) => write!(f, "observation rejected: {e}"),
            Self::Empty => f.write_str("belief has no particles"),
            Self::LengthMismatch => f.write_str("states and weights differ in number"),
            Self::Capacity => f.write_str("more particles than the belief capacity"),
            Self::BadWeights => f.write_str("weights are not a proper distribution"),
        }
    }
}

impl core::error::Error for BeliefError {}

impl From<ObservationError> for BeliefError {
    fn from(e: ObservationError) -> Self {
        Self::Observation(e)
    }
}
