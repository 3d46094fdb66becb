//! The planners: the SHM planner (Algorithm 1) and the continuous-observation POMCPOW baseline.
//!
//! Both run the same search loop ([`search`]) over the same arena ([`arena::Tree`]) with the same
//! budget, action selection (UCB1 with action progressive widening) and rollouts. They differ in
//! one place only, the [`search::Branching`] rule that decides which child an (action,
//! observation) step leads to:
//!
//! * [`shm::ShmBranching`] branches over inferred properties ỹ with P(ỹ | o_exp, s', a) > ε;
//! * [`pomcpow::ContinuousBranching`] branches over sampled raw observations with observation
//!   progressive widening and likelihood-weighted particles.
//!
//! The rule also fixes the descent (SHM continues from the state that generated the branch,
//! POMCPOW draws it from the node's stored particles); [`descent`] has wrappers that swap only
//! the descent, for the 2 × 2 ablation of branching × descent.
//!
//! ## Tree policy between real steps
//! By default the tree is **discarded** after every real step and rebuilt from the updated
//! belief: every step's root is exactly the filtered belief and every step's work the same
//! declared bound. [`crate::agent::Agent::set_tree_reuse`] keeps instead the subtree of the
//! real action and the branch its observation selects ([`search::Branching::observed_child`]),
//! re-rooted in place ([`arena::Tree::reroot`]); the search then adds its budget of
//! simulations to the inherited ones (counted apart, [`SearchStats::reused`]). The root's
//! simulations still draw from the filtered belief; only the statistics below it are
//! inherited, and those were gathered under the planning approximation (o_exp, P(ỹ | s', a))
//! rather than the full likelihood. Every firmware configuration keeps reuse off.

pub mod arena;
pub mod budget;
pub mod config;
pub mod descent;
pub mod pomcpow;
pub mod search;
pub mod shm;

pub use budget::{Budget, NoTicks, StopReason, Ticks};
pub use config::{ConfigError, SearchConfig};
pub use descent::{ContinueDescent, ParticleDescent};
pub use pomcpow::{ContinuousBranching, PomcpowTree};
pub use search::{PlanError, SearchStats};
pub use shm::{ShmBranching, ShmTree};
