//! The compute budget of one planning step.
//!
//! A step runs at most `max_simulations` simulations; each simulation takes at most `max_depth`
//! generative steps in total (tree descent plus rollout), so the work of a step is bounded by
//! `min(max_simulations × max_depth, max_transitions)` transitions, each with O(|A|) action
//! selection, O(|Ỹ|) (SHM) or O(children · d) (POMCPOW) branching work, and O(particles in the
//! node) sampling, itself bounded by the particle pool. The tree never holds more than
//! `max_nodes` nodes (and never more than the arena's capacity).
//!
//! `max_transitions` is the deterministic stand-in for a wall-clock budget. With simulations
//! alone, the work of a step follows the remaining horizon: a mission with a fixed step budget
//! (Cuprite: 36 steps) plans 36-deep simulations at its first step and 1-deep ones at its last,
//! so the first steps cost several times the median. A transition cap bounds every step's work
//! by the same figure whatever the horizon, and unlike a clock it gives the same search, hence
//! the same decision, on every target. A simulation starts only if it cannot overrun the cap
//! (transitions so far + `max_depth` ≤ `max_transitions`), so the cap is never exceeded.
//!
//! A caller may add a deadline measured by its own tick source (a cycle counter, a timer): the
//! core has no clock.

/// Limits for one planning step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Budget {
    /// Simulations (calls of TreeSearch from the root) per step.
    pub max_simulations: u32,
    /// Horizon of a simulation: tree depth plus rollout steps.
    pub max_depth: u16,
    /// Node limit for this step (clamped to the arena capacity).
    pub max_nodes: u32,
    /// Generative steps (tree plus rollout) for this step; `u32::MAX` for no cap beyond
    /// `max_simulations × max_depth`.
    pub max_transitions: u32,
    /// Stop when the caller's tick source reaches this value (checked before each simulation;
    /// the search also reads the source once when it starts, for its per-simulation figures).
    pub deadline: Option<u64>,
}

impl Budget {
    /// A budget with `sims` simulations, horizon `depth`, as many nodes as the arena holds and
    /// no transition cap.
    pub const fn new(sims: u32, depth: u16) -> Self {
        Self {
            max_simulations: sims,
            max_depth: depth,
            max_nodes: u32::MAX,
            max_transitions: u32::MAX,
            deadline: None,
        }
    }
}

/// A caller-supplied monotonic tick counter for deadlines.
pub trait Ticks {
    /// The current tick.
    fn now(&mut self) -> u64;
}

/// The tick source for budgets without a deadline.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoTicks;

impl Ticks for NoTicks {
    fn now(&mut self) -> u64 {
        0
    }
}

/// Why a step's search stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum StopReason {
    /// All simulations ran.
    #[default]
    Simulations,
    /// The deadline passed.
    Deadline,
    /// Another simulation could have overrun `max_transitions`.
    Transitions,
    /// The root state is terminal: nothing to plan.
    Terminal,
}
