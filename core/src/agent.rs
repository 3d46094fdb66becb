//! The agent: the one decision loop a mission runs, on the host and on the firmware.
//!
//! An [`Agent`] owns everything a mission's plan → act → observe → update loop holds: the
//! execution belief, the search tree, the branching rule, the generator the planner and the
//! filter draw from, the search parameters and the per-step budget. Its storage is a plain
//! value with const capacities, so it can live in a zero-initialised `static` (its
//! [`Agent::new`] is a `const fn` of all-zero placeholders), on the heap of a host, or on a
//! thread's stack. No operation allocates, and none puts an array that grows with a capacity on
//! the stack: the belief's reweighting and resampling work in place.
//!
//! ## Life cycle
//! 1. [`Agent::configure`] validates and stores the [`SearchConfig`] and the [`Budget`];
//! 2. [`Agent::start`] seeds the generator and fills the belief from the prior (or
//!    [`Agent::load`] resumes from a checkpoint);
//! 3. then, every step: [`Agent::decide`] plans and returns the action, the caller executes it,
//!    and [`Agent::observe`] folds in what the sensor returned.
//!
//! Observations are validated exactly once, in [`Agent::observe`]; a refused observation leaves
//! the agent's state unchanged. When planning cannot produce an action (the arena cannot hold
//! the root, the budget allows no simulation, every particle is terminal), `decide` returns the
//! scenario's declared [`Problem::safe_action`] and says why in [`Decision::fallback`].
//!
//! ## Integrity
//! The agent seals its belief, generator, configuration and step count, and the scenario's
//! tables, at the end of every operation that changes them, and checks the seals at the start
//! of [`Agent::decide`] and [`Agent::observe`] (see [`crate::integrity`]), and again at the end
//! of the search (the belief and the tables it read) and of the update (the tables). The update
//! checks the belief as its passes read it ([`Belief::update_sealed`]), and
//! [`Agent::save_checked`] checks it before and after it writes a checkpoint. The search
//! and the update draw from a working copy of the generator, so that the sealed one only changes
//! when it is resealed. A broken seal is
//! [`AgentError::Corrupted`]: the agent's state can no longer be trusted and must be restored
//! with [`Agent::load`] from the last checkpoint (after rebuilding the scenario's tables from
//! their source if those were hit); repeating the step then gives exactly the decision the
//! undamaged agent would have made. The action the search returns is checked against the
//! scenario's legal actions before it leaves `decide`. The seals are armed by the first
//! `decide` or `observe` after [`Agent::start`] (which does not see the scenario) and by
//! [`Agent::load`]; [`Agent::set_integrity_checks`] turns them off, for measuring their cost.
//!
//! ## Checkpoints
//! [`Agent::save`] writes the agent's mission state (belief, generator, step count, and for a
//! simulation the world's state and generator) as a [`crate::checkpoint`] frame;
//! [`Agent::load`] validates such a frame completely before it replaces anything. The search
//! tree is not saved: it is rebuilt at every decision, or with tree reuse on (see
//! [`Agent::set_tree_reuse`]) at the first decision after a load.

use core::marker::PhantomData;

use crate::belief::{
    Belief, BeliefError, FactoredBelief, FactoredProblem, HierarchicalBelief, HierarchicalProblem,
    ParticleBelief, UpdateEvent,
};
use crate::checkpoint::{self, CheckpointError, Checkpointed};
use crate::integrity::{Corruption, Seal};
use crate::planner::arena::{NodeId, Tree};
use crate::planner::config::ConfigError;
use crate::planner::search::{plan, Branching};
use crate::planner::{
    Budget, ContinuousBranching, PlanError, SearchConfig, SearchStats, ShmBranching, Ticks,
};
use crate::problem::{Action, ObservationError, Problem, Validated, MAX_ACTIONS};
use crate::rng::{rng_from_seed, Rng};

/// The SHM-POMDP agent with a particle belief of `BN` states: branches on inferred properties
/// ([`ShmBranching`]); its tree stores no particles.
pub type ShmAgent<P, const BN: usize, const N: usize, const E: usize> =
    Agent<P, ShmBranching, ParticleBelief<<P as Problem>::State, BN>, N, E, 0>;

/// The SHM-POMDP agent with the exact [`FactoredBelief`] of `F` factors of `K` values.
pub type FactoredShmAgent<P, const F: usize, const K: usize, const N: usize, const E: usize> =
    Agent<P, ShmBranching, FactoredBelief<<P as Problem>::State, F, K>, N, E, 0>;

/// The SHM-POMDP agent with the exact [`HierarchicalBelief`]: `H` hypotheses above `F`
/// factors of `K` values (the full Science Hypothesis Map).
pub type HierarchicalShmAgent<
    P,
    const H: usize,
    const F: usize,
    const K: usize,
    const N: usize,
    const E: usize,
> = Agent<P, ShmBranching, HierarchicalBelief<<P as Problem>::State, H, F, K>, N, E, 0>;

/// The POMCPOW baseline agent: branches on raw observations ([`ContinuousBranching`]).
pub type PomcpowAgent<P, const BN: usize, const N: usize, const E: usize, const PT: usize> =
    Agent<P, ContinuousBranching, ParticleBelief<<P as Problem>::State, BN>, N, E, PT>;

/// What [`Agent::decide`] decided and what it cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The action to execute: argmax_a Q(b, a) at the root, or the scenario's safe action.
    pub action: Action,
    /// Its Q value (0 for the safe action).
    pub q: f32,
    /// Statistics of the search.
    pub stats: SearchStats,
    /// `None` when the action came from the search; otherwise why the search produced none
    /// and [`Problem::safe_action`] was returned instead.
    pub fallback: Option<Fallback>,
}

/// Why a decision is the scenario's safe action rather than the search's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Fallback {
    /// The search refused to run (the arena cannot hold the root, for instance).
    Search(PlanError),
    /// The search ran but no simulation reached an action (a budget of zero simulations or
    /// depth, a passed deadline, or a root whose every particle is terminal).
    NoSimulation,
    /// The search returned an action that is not one of the scenario's legal actions (only a
    /// memory upset in the search tree during the decision can do that).
    IllegalAction,
}

/// Why the agent refused an operation. The agent's state is unchanged by a refused operation,
/// except after [`AgentError::Corrupted`], when it is damaged anyway and must be restored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum AgentError {
    /// [`Agent::configure`] has not succeeded yet.
    NotConfigured,
    /// Neither [`Agent::start`] nor [`Agent::load`] has succeeded yet.
    NotStarted,
    /// An integrity check failed: memory the agent depends on changed behind its back. Restore
    /// the last checkpoint with [`Agent::load`] (rebuilding the scenario first for
    /// [`Corruption::Tables`]) before going on.
    Corrupted(Corruption),
    /// The search configuration is invalid.
    Config(ConfigError),
    /// The belief could not be filled (no particles requested, or more than its capacity).
    Belief(BeliefError),
    /// The observation or the action was refused.
    Observation(ObservationError),
    /// The checkpoint was refused.
    Checkpoint(CheckpointError),
    /// The scenario declares no actions, more than [`MAX_ACTIONS`], or a safe action out of
    /// range.
    BadProblem,
}

impl core::fmt::Display for AgentError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotConfigured => f.write_str("agent is not configured"),
            Self::NotStarted => f.write_str("agent has not started a mission"),
            Self::Corrupted(c) => write!(f, "integrity check failed: {c}"),
            Self::Config(e) => write!(f, "search configuration refused: {e}"),
            Self::Belief(e) => write!(f, "belief refused: {e}"),
            Self::Observation(e) => write!(f, "observation refused: {e}"),
            Self::Checkpoint(e) => write!(f, "checkpoint refused: {e}"),
            Self::BadProblem => f.write_str("scenario action count or safe action out of range"),
        }
    }
}

impl core::error::Error for AgentError {}

impl From<ObservationError> for AgentError {
    fn from(e: ObservationError) -> Self {
        Self::Observation(e)
    }
}

impl From<CheckpointError> for AgentError {
    fn from(e: CheckpointError) -> Self {
        Self::Checkpoint(e)
    }
}

/// Where the agent is in its life cycle. Zero is "unconfigured", so that a new agent is all
/// zero bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Unconfigured = 0,
    Configured,
    Running,
}

/// The agent of one mission: the branching rule `B`, the belief `L`, and a tree of `N` nodes,
/// `E` edges and `PT` tree particles (see [`ShmAgent`], [`FactoredShmAgent`] and
/// [`PomcpowAgent`]).
pub struct Agent<P, B, L, const N: usize, const E: usize, const PT: usize>
where
    P: Problem,
    B: Branching<P>,
    L: Belief<P>,
{
    tree: Tree<P::State, B::Payload, N, E, PT>,
    belief: L,
    branching: B,
    rng: Rng,
    search: SearchConfig,
    budget: Budget,
    steps: u32,
    phase: Phase,
    seals: Seals,
    reuse: Reuse,
    problem: PhantomData<fn(&P)>,
}

/// Tree reuse across real steps ([`Agent::set_tree_reuse`]); all `false` (off) in a new agent.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Reuse {
    /// Reuse is on.
    on: bool,
    /// The tree is the one the last `decide` built for the current belief.
    planned: bool,
    /// The tree was re-rooted at the belief after the last observation: the next `decide`
    /// extends it.
    ready: bool,
}

impl Reuse {
    const OFF: Self = Self {
        on: false,
        planned: false,
        ready: false,
    };
}

/// The agent's integrity seals ([`crate::integrity`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Seals {
    /// The seals below are current (set by the first `decide` or `observe` after `start`, and by
    /// `load`).
    armed: bool,
    /// Checks are off ([`Agent::set_integrity_checks`]); zero is "on", so that a new agent is
    /// all zero bytes.
    off: bool,
    belief: u64,
    control: u64,
    tables: u64,
}

impl Seals {
    const NEW: Self = Self {
        armed: false,
        off: false,
        belief: 0,
        control: 0,
        tables: 0,
    };
}

impl<P, B, L, const N: usize, const E: usize, const PT: usize> core::fmt::Debug
    for Agent<P, B, L, N, E, PT>
where
    P: Problem,
    B: Branching<P>,
    L: Belief<P>,
{
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Agent")
            .field("phase", &self.phase)
            .field("steps", &self.steps)
            .field("search", &self.search)
            .field("budget", &self.budget)
            .finish_non_exhaustive()
    }
}

/// The all-zero search configuration of an unconfigured agent (never used to search).
const UNSET_SEARCH: SearchConfig = SearchConfig {
    ucb_c: 0.0,
    k_a: 0.0,
    alpha_a: 0.0,
    k_o: 0.0,
    alpha_o: 0.0,
    epsilon: 0.0,
    max_node_particles: 0,
};

/// The all-zero budget of an unconfigured agent.
const UNSET_BUDGET: Budget = Budget {
    max_simulations: 0,
    max_depth: 0,
    max_nodes: 0,
    max_transitions: 0,
    deadline: None,
};

impl<P, B, L, const N: usize, const E: usize, const PT: usize> Agent<P, B, L, N, E, PT>
where
    P: Problem,
    B: Branching<P>,
    L: Belief<P>,
{
    /// An unconfigured agent with the branching rule `branching`; usable in a `static`
    /// initialiser (every field is a placeholder of zero bytes when the scenario's
    /// `State::INIT` is).
    pub const fn new(branching: B) -> Self {
        Self {
            tree: Tree::new(),
            belief: L::EMPTY,
            branching,
            rng: Rng::UNSEEDED,
            search: UNSET_SEARCH,
            budget: UNSET_BUDGET,
            steps: 0,
            phase: Phase::Unconfigured,
            seals: Seals::NEW,
            reuse: Reuse::OFF,
            problem: PhantomData,
        }
    }

    /// Validates and stores the search parameters and the per-step budget. May be called again
    /// during a mission (to change the budget, say); the belief and the generator are kept.
    ///
    /// # Errors
    /// [`AgentError::Config`] for an invalid configuration; the agent is then unchanged.
    pub fn configure(&mut self, search: SearchConfig, budget: Budget) -> Result<(), AgentError> {
        search.validate().map_err(AgentError::Config)?;
        let intact = self.control_intact();
        self.search = search;
        self.budget = budget;
        if self.phase == Phase::Unconfigured {
            self.phase = Phase::Configured;
        }
        if intact {
            self.seals.control = self.control_seal();
        }
        Ok(())
    }

    /// Sets the budget's deadline (in the caller's ticks) for the decisions that follow: a
    /// watchdog that bounds a step even if an upset of the search's own counters would
    /// prolong it.
    pub fn set_deadline(&mut self, deadline: Option<u64>) {
        let intact = self.control_intact();
        self.budget.deadline = deadline;
        if intact {
            self.seals.control = self.control_seal();
        }
    }

    /// Whether the control data still match their seal (or are not sealed): a change of the
    /// configuration reseals them only then, so that it never launders an upset.
    fn control_intact(&self) -> bool {
        self.seals.off || !self.seals.armed || self.control_seal() == self.seals.control
    }

    /// Turns tree reuse across real steps on or off (off by default). On, [`Self::observe`]
    /// keeps the subtree of the last decision under the real action and the branch its
    /// observation selects ([`Branching::observed_child`]), re-rooted in place
    /// ([`Tree::reroot`]), and the next [`Self::decide`] extends it instead of starting from an
    /// empty tree: the simulations already spent below that branch are not lost.
    /// [`SearchStats::reused`] counts what was inherited; the budget counts only the step's
    /// own simulations. A checkpoint does not hold the tree, so the first decision after
    /// [`Self::load`] starts afresh.
    pub fn set_tree_reuse(&mut self, on: bool) {
        let intact = self.control_intact();
        self.reuse = Reuse { on, ..Reuse::OFF };
        if intact {
            self.seals.control = self.control_seal();
        }
    }

    /// Whether tree reuse is on ([`Self::set_tree_reuse`]).
    pub fn tree_reuse(&self) -> bool {
        self.reuse.on
    }

    /// Turns the integrity checks ([`crate::integrity`]) on (the default) or off. Off, the agent
    /// neither seals nor checks, which is only useful to measure what the checks cost; turning
    /// them back on re-arms them at the next `decide` or `observe`.
    pub fn set_integrity_checks(&mut self, on: bool) {
        self.seals.off = !on;
        self.seals.armed = false;
    }

    /// The seal over the generator, the search configuration, the budget, the step count and
    /// the phase.
    fn control_seal(&self) -> u64 {
        let mut h = Seal::new();
        h.bytes(&self.rng.to_bytes());
        let c = &self.search;
        h.f32s(&[c.ucb_c, c.k_a, c.alpha_a, c.k_o, c.alpha_o, c.epsilon]);
        h.u32(c.max_node_particles);
        let b = &self.budget;
        h.u32(b.max_simulations);
        h.u32(u32::from(b.max_depth));
        h.u32(b.max_nodes);
        h.u32(b.max_transitions);
        match b.deadline {
            Some(d) => {
                h.u32(1);
                h.u64(d);
            }
            None => h.u32(0),
        }
        h.u32(self.steps);
        h.u32(self.phase as u32);
        if self.reuse.on {
            // Folded in only when on, so that an agent without reuse seals as it always did.
            h.u32(0x7EE5_0001);
        }
        h.value()
    }

    /// The seal over the belief, or [`Corruption::NonFinite`] if the belief is unsound.
    fn belief_seal(&self, problem: &P) -> Result<u64, Corruption> {
        let mut h = Seal::new();
        self.belief.seal(problem, &mut h)?;
        Ok(h.value())
    }

    /// The seal over the scenario's tables.
    fn tables_seal(problem: &P) -> u64 {
        let mut h = Seal::new();
        problem.seal_tables(&mut h);
        h.value()
    }

    /// Seals everything (the belief must be sound) and arms the checks.
    fn arm(&mut self, problem: &P) -> Result<(), Corruption> {
        if self.seals.off {
            return Ok(());
        }
        self.seals.belief = self.belief_seal(problem)?;
        self.seals.tables = Self::tables_seal(problem);
        self.seals.control = self.control_seal();
        self.seals.armed = true;
        Ok(())
    }

    /// Checks every seal (arming them if they are not armed yet).
    fn verify(&mut self, problem: &P) -> Result<(), Corruption> {
        let armed = self.seals.armed;
        self.verify_at_rest(problem)?;
        if self.seals.off || !armed {
            return Ok(());
        }
        if self.belief_seal(problem)? != self.seals.belief {
            return Err(Corruption::Belief);
        }
        Ok(())
    }

    /// Checks the seals of the control data and the tables (arming every seal if they are
    /// not armed yet), leaving the belief's to the caller.
    fn verify_at_rest(&mut self, problem: &P) -> Result<(), Corruption> {
        if self.seals.off {
            return Ok(());
        }
        if !self.seals.armed {
            return self.arm(problem);
        }
        if self.control_seal() != self.seals.control {
            return Err(Corruption::Control);
        }
        if Self::tables_seal(problem) != self.seals.tables {
            return Err(Corruption::Tables);
        }
        Ok(())
    }

    /// Plans one step from the belief within the budget and returns the action to execute.
    /// `ticks` is the caller's clock for the budget's deadline ([`crate::planner::NoTicks`]
    /// without one).
    ///
    /// # Errors
    /// [`AgentError::NotStarted`] before a mission has started; [`AgentError::BadProblem`] if
    /// the scenario's action count or safe action is out of range. A search that cannot run is
    /// not an error: the decision is then the safe action, with [`Decision::fallback`] set.
    pub fn decide<T: Ticks>(&mut self, problem: &P, ticks: &mut T) -> Result<Decision, AgentError> {
        if self.phase != Phase::Running {
            return Err(AgentError::NotStarted);
        }
        let na = problem.num_actions();
        if na == 0 || na > MAX_ACTIONS {
            return Err(AgentError::BadProblem);
        }
        self.verify(problem).map_err(AgentError::Corrupted)?;
        // The belief is never empty while running: `start` and `load` fill it and no update
        // empties it.
        let Some(here) = self.belief.representative() else {
            return Err(AgentError::NotStarted);
        };
        let safe = problem.safe_action(here);
        if usize::from(safe) >= na {
            return Err(AgentError::BadProblem);
        }
        let legal = match problem.legal_actions(here) & crate::problem::all_actions(na) {
            0 => crate::problem::all_actions(na),
            m => m,
        };
        // The search draws from a working copy of the generator (on the stack, mostly in
        // registers) so that the sealed copy is at rest, and checkable, whenever the agent is.
        // The search works on copies of the configuration and the budget too: an upset of the
        // sealed originals during the search cannot change it (and is found just after).
        let mut rng = self.rng.clone();
        let (search, budget) = (self.search, self.budget);
        let outcome = plan(
            problem,
            &self.branching,
            &mut self.tree,
            &self.belief,
            &search,
            &budget,
            &mut rng,
            ticks,
            self.reuse.on && self.reuse.ready,
        );
        self.reuse.planned = self.reuse.on && outcome.is_ok();
        self.reuse.ready = false;
        if !self.seals.off {
            // What the search read must not have changed while it ran: otherwise its decision
            // came from damaged data and the caller must restore and decide again. The sealed
            // generator is still the one the search started from.
            self.verify(problem).map_err(AgentError::Corrupted)?;
            self.rng = rng;
            self.seals.control = self.control_seal();
        } else {
            self.rng = rng;
        }
        Ok(match outcome {
            Ok(o) => match o.best {
                Some((action, _)) if usize::from(action) >= na || (legal >> action) & 1 == 0 => {
                    Decision {
                        action: safe,
                        q: 0.0,
                        stats: o.stats,
                        fallback: Some(Fallback::IllegalAction),
                    }
                }
                Some((action, q)) => Decision {
                    action,
                    q,
                    stats: o.stats,
                    fallback: None,
                },
                None => Decision {
                    action: safe,
                    q: 0.0,
                    stats: o.stats,
                    fallback: Some(Fallback::NoSimulation),
                },
            },
            Err(e) => Decision {
                action: safe,
                q: 0.0,
                stats: SearchStats::default(),
                fallback: Some(Fallback::Search(e)),
            },
        })
    }

    /// Folds in the outcome of executing `a`: validates `o` (the null observation for a
    /// non-sensing action), then predicts every particle through the transition model,
    /// reweights with the full observation likelihood and resamples.
    ///
    /// # Errors
    /// [`AgentError::NotStarted`] before a mission has started; [`AgentError::Observation`]
    /// for an action out of range or an observation the scenario refuses (wrong length, NaN,
    /// out of the sensor's range, ...). The agent's state is then byte-identical.
    pub fn observe(
        &mut self,
        problem: &P,
        a: Action,
        o: &P::Obs,
    ) -> Result<UpdateEvent, AgentError> {
        if self.phase != Phase::Running {
            return Err(AgentError::NotStarted);
        }
        // The belief's seal is checked by the update itself, as it reads the belief.
        self.verify_at_rest(problem)
            .map_err(AgentError::Corrupted)?;
        let o = Validated::check(problem, a, o)?;
        let mut rng = self.rng.clone();
        let ev = if self.seals.off {
            self.belief.update_with(problem, &o, &mut rng)
        } else {
            // An upset of the belief before or while the update rewrites it, a belief the
            // update left unsound, and tables or control data that changed during it, are
            // reported now, before any decision uses them.
            let (ev, seal) = self
                .belief
                .update_sealed(problem, &o, &mut rng, self.seals.belief)
                .map_err(AgentError::Corrupted)?;
            if self.control_seal() != self.seals.control {
                return Err(AgentError::Corrupted(Corruption::Control));
            }
            if Self::tables_seal(problem) != self.seals.tables {
                return Err(AgentError::Corrupted(Corruption::Tables));
            }
            self.seals.belief = seal;
            ev
        };
        self.rng = rng;
        self.steps = self.steps.saturating_add(1);
        if !self.seals.off {
            self.seals.control = self.control_seal();
        }
        self.reroot_after(problem, a, o.observation());
        Ok(ev)
    }

    /// With reuse on and a tree from the last decision, keeps the subtree under the real
    /// action `a` and observation `o` as the next search's start (see [`Self::set_tree_reuse`]).
    fn reroot_after(&mut self, problem: &P, a: Action, o: &P::Obs) {
        let planned = core::mem::replace(&mut self.reuse.planned, false);
        self.reuse.ready = false;
        if !(self.reuse.on && planned) {
            return;
        }
        let root = NodeId::ROOT;
        let child = match (
            self.tree.edges_of(root).find(|(_, e)| e.action == a),
            self.belief.representative(),
        ) {
            (Some((edge, _)), Some(here)) => self
                .branching
                .observed_child(&self.tree, problem, edge, a, o, here),
            _ => None,
        };
        if let Some(c) = child {
            self.reuse.ready = self.tree.reroot(c).is_ok();
        }
    }

    /// The execution belief.
    pub fn belief(&self) -> &L {
        &self.belief
    }

    /// The search tree of the last decision (for inspection and tests).
    pub fn tree(&self) -> &Tree<P::State, B::Payload, N, E, PT> {
        &self.tree
    }

    /// The agent's generator, for a caller's own baseline policy that must draw from the same
    /// stream as the agent (the host's uniformly random planner). Drawing from it changes the
    /// decisions that follow.
    pub fn rng_mut(&mut self) -> &mut Rng {
        // The caller changes the generator: the seals are re-armed at the next operation.
        self.seals.armed = false;
        &mut self.rng
    }

    /// The agent's generator (read only; see [`Self::rng_mut`]).
    pub fn generator(&self) -> &Rng {
        &self.rng
    }

    /// The end of every `start`: the generator `rng`, step 0, running, the seals disarmed
    /// until the next operation arms them, and no earlier tree to re-use.
    fn run_from(&mut self, rng: Rng) {
        self.rng = rng;
        self.steps = 0;
        self.phase = Phase::Running;
        self.seals.armed = false;
        self.reuse.planned = false;
        self.reuse.ready = false;
    }

    /// Steps observed since the mission started (restored by [`Self::load`]).
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Whether a mission is running (started or loaded).
    pub fn is_running(&self) -> bool {
        self.phase == Phase::Running
    }

    /// The search parameters.
    pub fn search_config(&self) -> &SearchConfig {
        &self.search
    }

    /// The per-step budget.
    pub fn budget(&self) -> &Budget {
        &self.budget
    }
}

impl<P, B, L, const N: usize, const E: usize, const PT: usize> Agent<P, B, L, N, E, PT>
where
    P: Problem,
    B: Branching<P>,
    L: Checkpointed<P>,
{
    /// Writes the mission state as a checkpoint frame tagged `tag` at the start of `buf` and
    /// returns its length: the belief, the generator and the step count, and for a
    /// simulation the world's true state and generator. Reads only.
    ///
    /// # Errors
    /// [`AgentError::NotStarted`] before a mission has started; [`AgentError::Checkpoint`] if
    /// `buf` is too small (see [`checkpoint::max_len`] and [`checkpoint::max_len_factored`]).
    pub fn save(
        &self,
        tag: u32,
        world: Option<(&P::State, &Rng)>,
        buf: &mut [u8],
    ) -> Result<usize, AgentError> {
        if self.phase != Phase::Running {
            return Err(AgentError::NotStarted);
        }
        let mission = checkpoint::Mission {
            tag,
            step: self.steps,
            agent_rng: self.rng.clone(),
            world: world.map(|(s, r)| (*s, r.clone())),
        };
        Ok(self.belief.save_to(&mission, buf)?)
    }

    /// [`Self::save`] between two checks of the seals, so that a checkpoint never preserves an
    /// upset: a belief or generator that changed since they were sealed is refused with
    /// [`AgentError::Corrupted`] before anything is written, and one that changed while the
    /// frame was being written (which the frame may then hold) is refused after it. On that
    /// refusal the caller keeps its previous checkpoint, which is why it saves into another
    /// buffer than the one holding it, restores it and repeats the step.
    ///
    /// # Errors
    /// As [`Self::save`], and [`AgentError::Corrupted`]: `buf` is not written when the check
    /// before fails, and must not be loaded when the check after fails.
    pub fn save_checked(
        &self,
        problem: &P,
        tag: u32,
        world: Option<(&P::State, &Rng)>,
        buf: &mut [u8],
    ) -> Result<usize, AgentError> {
        if self.phase != Phase::Running {
            return Err(AgentError::NotStarted);
        }
        self.check_at_save(problem)?;
        let len = self.save(tag, world, buf)?;
        self.check_at_save(problem)?;
        Ok(len)
    }

    /// The checks of [`Self::save_checked`]: the generator and the belief (what a checkpoint
    /// holds) against their seals.
    fn check_at_save(&self, problem: &P) -> Result<(), AgentError> {
        if !self.seals.off && self.seals.armed {
            if self.control_seal() != self.seals.control {
                return Err(AgentError::Corrupted(Corruption::Control));
            }
            if self.belief_seal(problem).map_err(AgentError::Corrupted)? != self.seals.belief {
                return Err(AgentError::Corrupted(Corruption::Belief));
            }
        }
        Ok(())
    }

    /// Resumes the mission saved in `buf` under `tag`: validates the frame completely, then
    /// replaces the belief, the generator and the step count. Returns the world's state and
    /// generator if the checkpoint holds them.
    ///
    /// # Errors
    /// [`AgentError::NotConfigured`] before [`Self::configure`]; [`AgentError::Checkpoint`]
    /// for a damaged frame, another mission's tag, another kind or shape of belief (more
    /// particles than the capacity, other factor counts) or states that are not this
    /// scenario's. The agent is then unchanged.
    pub fn load(
        &mut self,
        problem: &P,
        tag: u32,
        buf: &[u8],
    ) -> Result<Option<(P::State, Rng)>, AgentError> {
        if self.phase == Phase::Unconfigured {
            return Err(AgentError::NotConfigured);
        }
        let m = self.belief.load_from(problem, tag, buf)?;
        self.rng = m.agent_rng;
        self.steps = m.step;
        self.phase = Phase::Running;
        // The tree is not in the checkpoint: the next decision starts from an empty one.
        self.reuse.planned = false;
        self.reuse.ready = false;
        // A loaded belief is sound (the frame was validated); the seals start from it.
        self.seals.armed = false;
        self.arm(problem).map_err(AgentError::Corrupted)?;
        Ok(m.world)
    }
}

impl<P, B, const BN: usize, const N: usize, const E: usize, const PT: usize>
    Agent<P, B, ParticleBelief<P::State, BN>, N, E, PT>
where
    P: Problem,
    B: Branching<P>,
{
    /// Starts a mission: seeds the generator from `seed` and fills the belief with `particles`
    /// equally weighted states drawn by `prior` from that generator.
    ///
    /// # Errors
    /// [`AgentError::NotConfigured`] before [`Self::configure`]; [`AgentError::Belief`] for
    /// zero particles or more than the capacity `BN`. The agent is then unchanged.
    pub fn start<F>(&mut self, seed: u64, particles: usize, prior: F) -> Result<(), AgentError>
    where
        F: FnMut(&mut Rng) -> P::State,
    {
        if self.phase == Phase::Unconfigured {
            return Err(AgentError::NotConfigured);
        }
        if particles == 0 {
            return Err(AgentError::Belief(BeliefError::Empty));
        }
        if particles > BN {
            return Err(AgentError::Belief(BeliefError::Capacity));
        }
        let mut rng = rng_from_seed(seed);
        self.belief
            .fill_with(particles, &mut rng, prior)
            .map_err(AgentError::Belief)?;
        self.run_from(rng);
        Ok(())
    }
}

impl<P, B, const F: usize, const K: usize, const N: usize, const E: usize, const PT: usize>
    Agent<P, B, FactoredBelief<P::State, F, K>, N, E, PT>
where
    P: FactoredProblem<F, K>,
    B: Branching<P>,
{
    /// Starts a mission: seeds the generator from `seed` and sets the belief to the scenario's
    /// prior marginals, with the observable part of `initial`.
    ///
    /// # Errors
    /// [`AgentError::NotConfigured`] before [`Self::configure`]; [`AgentError::Belief`] if the
    /// scenario's prior is not a distribution. The agent is then unchanged.
    pub fn start(&mut self, problem: &P, seed: u64, initial: P::State) -> Result<(), AgentError> {
        if self.phase == Phase::Unconfigured {
            return Err(AgentError::NotConfigured);
        }
        self.belief
            .start(problem, initial)
            .map_err(AgentError::Belief)?;
        self.run_from(rng_from_seed(seed));
        Ok(())
    }
}

impl<
        P,
        B,
        const H: usize,
        const F: usize,
        const K: usize,
        const N: usize,
        const E: usize,
        const PT: usize,
    > Agent<P, B, HierarchicalBelief<P::State, H, F, K>, N, E, PT>
where
    P: HierarchicalProblem<H, F, K>,
    B: Branching<P>,
{
    /// Starts a mission: seeds the generator from `seed` and sets the belief to the scenario's
    /// hypothesis map (P(h), and P(y | h) for every factor), with the observable part of
    /// `initial`.
    ///
    /// # Errors
    /// [`AgentError::NotConfigured`] before [`Self::configure`]; the agent is then unchanged.
    pub fn start(&mut self, problem: &P, seed: u64, initial: P::State) -> Result<(), AgentError> {
        if self.phase == Phase::Unconfigured {
            return Err(AgentError::NotConfigured);
        }
        self.belief.start(problem, initial);
        self.run_from(rng_from_seed(seed));
        Ok(())
    }

    /// P(h | data): the posterior over the investigation hypotheses that the next decision
    /// plans from (and the last observation produced). Part of every step's report: the
    /// question the science team asks of the downlink is which hypothesis the data support.
    pub fn hypothesis_posterior(&self) -> &[f32; H] {
        self.belief.posterior()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
#[path = "agent_integrity_tests.rs"]
mod integrity_tests;

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
#[path = "agent_lifecycle_tests.rs"]
mod lifecycle_tests;
