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
//! The tree is **discarded** after every real step and rebuilt from the updated particle belief.
//! Reusing the subtree would require mapping the real observation to a branch, and the child's
//! particles were weighted by the planning approximation (o_exp, P(ỹ | s', a)), not by the full
//! likelihood that execution uses; rebuilding keeps every step's root exactly the filtered belief
//! and every step's work the same declared bound, which matters more on a flight processor than
//! the simulations a reused subtree would save.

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
