//! # shm-core: the flight core of the Science Hypothesis Map POMDP planner
//!
//! Everything here runs without an operating system and without a heap: `#![no_std]`, no `alloc`,
//! `#![forbid(unsafe_code)]`. Storage is owned by the caller and lent to the planner, capacities
//! are const generics checked at compile time, randomness and budgets are arguments, and every
//! fallible operation returns a small `Copy` error enum instead of panicking.
//!
//! ## Layout
//! - [`math`]: dot products, small Cholesky, log-sum-exp, entropies (`f32` + `libm`).
//! - [`model`]: the low-rank Gaussian, PCA and per-class mixtures.
//! - [`belief`]: a fixed-size particle belief with systematic resampling and deprivation recovery.
//! - [`problem`]: the trait every scenario implements.
//! - [`agent`]: the agent a mission embeds (belief, tree, generator, configuration, budget):
//!   `decide`, `observe`, checkpoint `save` and `load`.
//! - [`planner`]: the SHM planner (Algorithm 1 of the paper) and the POMCPOW baseline, sharing one
//!   arena, one budget and one action-selection rule.
//! - [`codec`]: framed postcard blobs (magic, version, length, CRC-32) for models and checkpoints.
//!
//! ## Your own problem, end to end
//! A scenario is a type that implements [`Problem`]: a generative model (`step`), an observation
//! model (`sample_observation`, `observation_log_likelihood`, `validate_observation`), and the
//! SHM pieces that let the planner branch on an *inferred property* ỹ instead of raw
//! observations (`num_inferred`, `expected_observation`, `inferred_posterior`,
//! `inferred_prior`), plus the action it may always fall back to (`safe_action`). An
//! [`Agent`] then owns everything the decision loop needs; the loop is *decide, act, observe*.
//!
//! Below, a lander decides whether a vein under it is worth drilling. It can assay (a noisy
//! one-channel reading, N(+1, 1) over a rich vein and N(−1, 1) over a poor one), drill (+10 if
//! rich, −10 if poor, then done) or leave (0, done: the safe action). The inferred property of
//! an assay is "reads rich" or "reads poor".
//!
//! ```
//! use rand_core::RngCore;
//! use shm_core::problem::{ConstInit, Step, MAX_INFERRED};
//! use shm_core::rng::{bernoulli, standard_normal};
//! use shm_core::{Action, NoTicks, ObservationError, Problem, SearchConfig, ShmAgent, Budget};
//!
//! #[derive(Clone, Copy, Debug, PartialEq)]
//! struct Vein { rich: bool, done: bool }
//! impl ConstInit for Vein { const INIT: Self = Vein { rich: false, done: false }; }
//!
//! const LEAVE: Action = 0;
//! const DRILL: Action = 1;
//! const ASSAY: Action = 2;
//!
//! struct Lander;
//!
//! /// log N(o; mean, 1).
//! fn log_normal(o: f32, mean: f32) -> f32 {
//!     -0.5 * (o - mean) * (o - mean) - 0.918_938_5
//! }
//!
//! impl Problem for Lander {
//!     type State = Vein;
//!     type Obs = [f32; 1];
//!     fn num_actions(&self) -> usize { 3 }
//!     fn safe_action(&self, _s: &Vein) -> Action { LEAVE }
//!     fn discount(&self) -> f32 { 0.95 }
//!     fn is_terminal(&self, s: &Vein) -> bool { s.done }
//!     fn step<R: RngCore>(&self, s: &Vein, a: Action, _rng: &mut R) -> Step<Vein> {
//!         let reward = match a {
//!             DRILL if s.rich => 10.0,
//!             DRILL => -10.0,
//!             ASSAY => -0.5,
//!             _ => 0.0,
//!         };
//!         Step { state: Vein { done: a != ASSAY, ..*s }, reward }
//!     }
//!     fn is_sensing(&self, a: Action) -> bool { a == ASSAY }
//!     fn sample_observation<R: RngCore>(&self, s: &Vein, _a: Action, rng: &mut R) -> [f32; 1] {
//!         [if s.rich { 1.0 } else { -1.0 } + standard_normal(rng)]
//!     }
//!     fn observation_log_likelihood(&self, o: &[f32; 1], s: &Vein, a: Action) -> f32 {
//!         match a {
//!             ASSAY => log_normal(o[0], if s.rich { 1.0 } else { -1.0 }),
//!             _ if o[0] == 0.0 => 0.0,
//!             _ => f32::NEG_INFINITY,
//!         }
//!     }
//!     fn validate_observation(&self, o: &[f32; 1], a: Action) -> Result<(), ObservationError> {
//!         if !o[0].is_finite() {
//!             Err(ObservationError::NonFinite)
//!         } else if o[0].abs() > 100.0 {
//!             Err(ObservationError::OutOfRange)
//!         } else if a != ASSAY && o[0] != 0.0 {
//!             Err(ObservationError::UnexpectedObservation)
//!         } else {
//!             Ok(())
//!         }
//!     }
//!     // ỹ = 0 "reads rich", ỹ = 1 "reads poor" for the assay; one ỹ for the other actions.
//!     fn num_inferred(&self, a: Action) -> usize { if a == ASSAY { 2 } else { 1 } }
//!     fn expected_observation(&self, s: &Vein, _a: Action) -> [f32; 1] {
//!         [if s.rich { 1.0 } else { -1.0 }]
//!     }
//!     fn inferred_posterior(&self, o: &[f32; 1], _s: &Vein, a: Action, out: &mut [f32; MAX_INFERRED]) {
//!         if a != ASSAY {
//!             out[0] = 1.0;
//!             return;
//!         }
//!         // P(rich | o) with a flat prior: a logistic of the log-likelihood ratio 2·o.
//!         let p_rich = 1.0 / (1.0 + libm::expf(-2.0 * o[0]));
//!         out[0] = p_rich;
//!         out[1] = 1.0 - p_rich;
//!     }
//!     fn inferred_prior(&self, s: &Vein, a: Action, y: usize) -> f32 {
//!         // An assay reads the right way with probability Φ(1) ≈ 0.841.
//!         let right = if s.rich { y == 0 } else { y == 1 };
//!         match (a == ASSAY, right) {
//!             (false, _) => 1.0,
//!             (true, true) => 0.841,
//!             (true, false) => 0.159,
//!         }
//!     }
//! }
//!
//! // The agent: a belief of 64 particles, a tree of 512 nodes and 256 edges. A `static` works
//! // too (`Agent::new` is a `const fn`); here it lives on the stack.
//! let mut agent: ShmAgent<Lander, 64, 512, 256> = shm_core::Agent::new(shm_core::planner::ShmBranching);
//! agent.configure(SearchConfig::DEFAULT, Budget::new(1000, 10)).unwrap();
//! // The prior: rich with probability 0.5.
//! agent.start(7, 64, |rng| Vein { rich: bernoulli(rng, 0.5), done: false }).unwrap();
//!
//! // The world (here simulated; on a rover, the real one).
//! let problem = Lander;
//! let mut truth = Vein { rich: true, done: false };
//! let mut world = shm_core::rng::rng_from_seed(1);
//! let mut total = 0.0;
//! for _ in 0..10 {
//!     if problem.is_terminal(&truth) {
//!         break;
//!     }
//!     let d = agent.decide(&problem, &mut NoTicks).unwrap();
//!     let step = problem.step(&truth, d.action, &mut world);
//!     let o = if problem.is_sensing(d.action) {
//!         problem.sample_observation(&step.state, d.action, &mut world)
//!     } else {
//!         [0.0]
//!     };
//!     agent.observe(&problem, d.action, &o).unwrap();
//!     total += step.reward;
//!     truth = step.state;
//! }
//! // Over a rich vein, the agent assays until it is sure enough, then drills.
//! assert!(truth.done && total > 0.0, "return {total}");
//!
//! // A reading from a broken sensor is refused, and the agent's belief is left as it was.
//! assert!(agent.observe(&problem, ASSAY, &[f32::NAN]).is_err());
//! ```
//!
//! A checkpoint of the agent needs `serde` on the state ([`Agent::save`], [`Agent::load`]);
//! the firmware crate (`fw-example`) shows a mission held in `static`s, and
//! `docs/firmware.md` how to size them.
//!
//! ## Guarantees
//! - No function in this crate panics on any input that its types admit; inputs from outside
//!   (observations, blobs, configurations) are validated at the boundary.
//! - The work of one planning step is bounded by its [`planner::Budget`].
//! - The same seed gives the same decisions on every target.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

#[cfg(feature = "std")]
extern crate std;

pub mod agent;
pub mod belief;
pub mod checkpoint;
pub mod codec;
pub mod integrity;
pub mod math;
pub mod model;
pub mod planner;
pub mod problem;
pub mod rng;

#[cfg(test)]
mod test_problems;

pub use agent::{Agent, AgentError, Decision, Fallback, PomcpowAgent, ShmAgent};
pub use belief::{ParticleBelief, UpdateEvent};
pub use planner::arena::Tree;
pub use planner::search::Branching;
pub use planner::{Budget, NoTicks, SearchConfig, Ticks};
pub use problem::{Action, ActionPrior, ObservationError, Problem};
