//! What the runtime needs of the vehicle: the traits an integrator implements for a board.
//!
//! * [`Platform`]: executes an action and returns what it observed, and whether the mission
//!   goes on. On a rover this is the mobility and instrument stack; in the project's tests,
//!   studies and QEMU demos it is a simulated world (`shm_missions::world::SimWorld`), which is
//!   one implementation among others and lives outside this crate.
//! * [`crate::storage::SlotStorage`]: persistent storage for the two checkpoint slots.
//! * [`Watchdog`]: kicked once per step.
//! * [`shm_core::planner::Ticks`]: the tick source the per-step deadline is counted on.
//! * [`ResetCause`]: why the processor last started, which decides whether a mission is resumed
//!   ([`crate::boot::boot`]).
//! * The log sink is the `on_event` callback every runtime function takes: it sees each
//!   [`crate::runtime::Event`] as it happens.
#![forbid(unsafe_code)]

use shm_core::problem::{Action, Problem};
use shm_core::rng::Rng;

/// What the platform did with one action.
#[derive(Clone, Copy, Debug)]
pub struct Executed<O> {
    /// The action that was executed: the one asked for, or the platform's safe action when its
    /// interlock refused that one ([`Executed::blocked`]).
    pub action: Action,
    /// The immediate reward the mission accounts for the step.
    pub reward: f32,
    /// What the instrument returned (the scenario's null observation after a move). The
    /// runtime hands it to the agent, which validates it: a wrong length, a NaN or a value out
    /// of range is refused there with a typed error, and the belief is left as it was.
    pub observation: O,
    /// Whether the mission goes on after this step (false: the goal is reached, or the
    /// platform ends it).
    pub go_on: bool,
    /// The platform's interlock refused the action asked for (it was not legal in the state
    /// the platform knows) and executed `action` instead.
    pub blocked: bool,
    /// The executed action was not legal in the true state. Only a platform that knows the
    /// true state (a simulation) can say so; a vehicle reports `false`.
    pub illegal: bool,
}

/// Why a platform could not execute an action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum PlatformError {
    /// The platform could not act (an actuator or instrument fault); the mission stops with
    /// its last committed step in storage.
    Unavailable,
    /// The world state handed back from a checkpoint was refused by the platform.
    BadWorld,
}

/// The vehicle the mission runs on.
///
/// The runtime calls [`Platform::execute`] once per step with the agent's decision. A
/// platform that keeps state the checkpoint must carry (a simulation's true state and
/// generator) hands it out through [`Platform::world`] and takes it back through
/// [`Platform::restore_world`] when a mission is resumed after a reset; a vehicle keeps both
/// defaults (its world is the environment, which does not reset).
pub trait Platform<P: Problem> {
    /// Executes `action` and returns what was observed.
    ///
    /// # Errors
    /// [`PlatformError`] when nothing was executed.
    fn execute(&mut self, problem: &P, action: Action) -> Result<Executed<P::Obs>, PlatformError>;

    /// The action to execute when the agent has none to give (its checks failed and the
    /// checkpoint could not be restored): the vehicle's safe mode.
    fn safe_action(&self, problem: &P) -> Action;

    /// The state the checkpoint carries for the platform, if it keeps one.
    fn world(&self) -> Option<(&P::State, &Rng)> {
        None
    }

    /// Takes back the state [`Platform::world`] handed to a checkpoint (`None` if the
    /// checkpoint carried none).
    ///
    /// # Errors
    /// [`PlatformError::BadWorld`] if the platform needs a world and the checkpoint has none.
    fn restore_world(&mut self, world: Option<(P::State, Rng)>) -> Result<(), PlatformError> {
        let _ = world;
        Ok(())
    }
}

/// A watchdog the runtime kicks once per step, before the decision: its period bounds a step.
pub trait Watchdog {
    /// Restarts the watchdog's period.
    fn kick(&mut self);
}

/// No watchdog (host runs, tests).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoWatchdog;

impl Watchdog for NoWatchdog {
    fn kick(&mut self) {}
}

/// Why the processor last started: a board reads it from its reset controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ResetCause {
    /// Power came on: storage that does not survive power loss holds nothing.
    PowerOn,
    /// The watchdog expired.
    Watchdog,
    /// A fault handler reset the processor.
    Fault,
    /// Software asked for a reset.
    Software,
    /// The board cannot tell.
    Unknown,
}
