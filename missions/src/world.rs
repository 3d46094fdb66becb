//! The simulated world: a [`Platform`] that plays the rover in the project's tests, studies and
//! QEMU demos. It draws the true start state from the world stream, steps it with the
//! scenario's own transition model, samples each sensing action's observation from the
//! scenario's own observation model, and keeps the true state and its generator in every
//! checkpoint, so that a mission resumed after a reset goes on in the world it left.
//!
//! A vehicle implements [`Platform`] with its mobility and instruments instead; nothing in the
//! flight runtime (`shm_flight`) knows of this module.
//!
//! Randomness comes in two independent streams derived from the run seed and the episode
//! index ([`episode_seeds`]): the world's (truth, transitions, observations), used here, and
//! the agent's (planning and filtering), as in `host-sim`'s episodes.
#![forbid(unsafe_code)]

use shm_core::problem::{all_actions, Action, Problem};
use shm_core::rng::{rng_from_seed, Rng};
use shm_flight::platform::{Executed, Platform, PlatformError};

/// The (world, agent) seeds of episode `index` of a run seeded with `seed`.
pub use shm_core::rng::trial_seeds as episode_seeds;

/// The true state of a simulated episode and the world's generator.
#[derive(Clone, Debug)]
pub struct SimWorld<P: Problem> {
    state: P::State,
    rng: Rng,
}

impl<P: Problem> SimWorld<P> {
    /// A world seeded with `seed` whose true start state `truth` draws from the world stream.
    pub fn new<Tr: FnOnce(&P, &mut Rng) -> P::State>(problem: &P, seed: u64, truth: Tr) -> Self {
        let mut rng = rng_from_seed(seed);
        let state = truth(problem, &mut rng);
        Self { state, rng }
    }

    /// The true state.
    pub fn state(&self) -> &P::State {
        &self.state
    }
}

impl<P: Problem> Platform<P> for SimWorld<P> {
    /// The executor's interlock first: the agent checked its action, but the value can be
    /// struck on its way here; an action that is not legal in the true state is not executed,
    /// the scenario's safe action is. Then the true transition and, for a sensing action, an
    /// observation sampled in the state reached.
    fn execute(&mut self, problem: &P, action: Action) -> Result<Executed<P::Obs>, PlatformError> {
        let (action, blocked) = interlock(problem, &self.state, action);
        let illegal = !is_legal(problem, &self.state, action);
        let step = problem.step(&self.state, action, &mut self.rng);
        let observation = if problem.is_sensing(action) {
            problem.sample_observation(&step.state, action, &mut self.rng)
        } else {
            problem.null_observation()
        };
        self.state = step.state;
        Ok(Executed {
            action,
            reward: step.reward,
            observation,
            go_on: !problem.is_terminal(&self.state),
            blocked,
            illegal,
        })
    }

    fn safe_action(&self, problem: &P) -> Action {
        problem.safe_action(&self.state)
    }

    fn world(&self) -> Option<(&P::State, &Rng)> {
        Some((&self.state, &self.rng))
    }

    fn restore_world(&mut self, world: Option<(P::State, Rng)>) -> Result<(), PlatformError> {
        let (state, rng) = world.ok_or(PlatformError::BadWorld)?;
        self.state = state;
        self.rng = rng;
        Ok(())
    }
}

/// Whether `a` is one of the scenario's legal actions in `state` (all actions when the
/// scenario declares none).
pub fn is_legal<P: Problem>(problem: &P, state: &P::State, a: Action) -> bool {
    let na = problem.num_actions();
    let legal = match problem.legal_actions(state) & all_actions(na) {
        0 => all_actions(na),
        m => m,
    };
    usize::from(a) < na && (legal >> a) & 1 == 1
}

/// The executor's interlock: the action to execute and whether `a` was blocked.
pub fn interlock<P: Problem>(problem: &P, state: &P::State, a: Action) -> (Action, bool) {
    if is_legal(problem, state, a) {
        (a, false)
    } else {
        (problem.safe_action(state), true)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
#[path = "world_tests.rs"]
mod tests;
