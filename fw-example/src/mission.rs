//! The episode loop the firmware runs, shared with the host so that both execute one code path.
//!
//! An episode: fill the execution belief from the prior; then, until the true state is terminal
//! or `max_steps` steps have run: plan with the SHM planner from the belief, execute the action
//! in the simulated world (true transition and, for a sensing action, a sampled observation),
//! and fold the observation into the belief (predict, reweight with the full likelihood,
//! resample). Randomness comes in two independent streams derived from the run seed and the
//! episode index: the world's (truth, transitions, observations) and the agent's (planning and
//! filtering), as in `host-sim`'s episodes.
//!
//! The planning step's cost is measured with the caller's [`Ticks`] source (an instruction
//! counter on firmware, [`NoTicks`] on the host); it is the only target-dependent number.
#![forbid(unsafe_code)]

use shm_core::belief::{ParticleBelief, UpdateEvent};
use shm_core::planner::{plan, Budget, SearchConfig, SearchStats, ShmBranching, ShmTree, Ticks};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{rng_from_seed, stream_seed, Rng};

pub use shm_core::planner::NoTicks;

use crate::digest::belief_digest;

/// Settings of the episodes of one firmware configuration.
#[derive(Clone, Copy, Debug)]
pub struct Mission {
    /// Search parameters.
    pub search: SearchConfig,
    /// Per-step budget.
    pub budget: Budget,
    /// Particles in the execution belief (at most its capacity).
    pub particles: usize,
    /// Episode length limit.
    pub max_steps: u16,
}

/// One executed step.
#[derive(Clone, Copy, Debug)]
pub struct StepRecord {
    /// Step index from 0.
    pub t: u16,
    /// The action executed.
    pub action: Action,
    /// The immediate reward.
    pub reward: f32,
    /// [`belief_digest`] of the belief after the update.
    pub digest: u32,
    /// Ticks of the caller's counter spent in `plan` (instructions on firmware).
    pub plan_ticks: u64,
    /// The search's counters.
    pub stats: SearchStats,
    /// Whether the planner returned an error (the action is then 0).
    pub plan_failed: bool,
    /// Whether the belief update was a deprivation (or was refused).
    pub deprived: bool,
}

/// What the loop reports as it goes.
#[derive(Clone, Copy, Debug)]
pub enum Event {
    /// The belief was filled from the prior; its digest.
    Start {
        /// [`belief_digest`] of the initial belief.
        digest: u32,
    },
    /// A step was executed.
    Step(StepRecord),
}

/// The outcome of an episode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeSummary {
    /// Steps executed.
    pub steps: u16,
    /// Σ γᵗ rₜ (f32, summed in step order).
    pub discounted_return: f32,
    /// Σ rₜ.
    pub total_reward: f32,
    /// Whether the true state became terminal.
    pub terminated: bool,
    /// Steps whose belief update was a deprivation or was refused.
    pub deprivations: u16,
    /// Steps whose planning failed.
    pub plan_failures: u16,
    /// Largest per-step tick count.
    pub worst_plan_ticks: u64,
}

/// Why an episode could not start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MissionError {
    /// The belief could not be filled (zero particles requested).
    EmptyBelief,
}

/// The (world, agent) seeds of episode `index` of a run seeded with `seed`; the same derivation
/// as `host-sim`'s `trial_seeds`.
pub fn episode_seeds(seed: u64, index: u64) -> (u64, u64) {
    let base = stream_seed(seed, index);
    (stream_seed(base, 1), stream_seed(base, 2))
}

/// Runs one episode. `truth` draws the true start state from the world stream, `prior` draws a
/// particle of the initial belief from the agent stream; `on_event` sees every step.
#[allow(clippy::too_many_arguments)]
pub fn run_episode<P, T, Tr, Pr, F, const BN: usize, const N: usize, const E: usize>(
    problem: &P,
    tree: &mut ShmTree<P::State, N, E>,
    belief: &mut ParticleBelief<P::State, BN>,
    mission: &Mission,
    seeds: (u64, u64),
    truth: Tr,
    mut prior: Pr,
    ticks: &mut T,
    mut on_event: F,
) -> Result<EpisodeSummary, MissionError>
where
    P: Problem,
    P::State: serde::Serialize,
    T: Ticks,
    Tr: FnOnce(&mut Rng) -> P::State,
    Pr: FnMut(&mut Rng) -> P::State,
    F: FnMut(&Event),
{
    let mut world = rng_from_seed(seeds.0);
    let mut agent = rng_from_seed(seeds.1);
    let mut state = truth(&mut world);
    belief
        .fill_with(mission.particles.clamp(1, BN), &mut agent, &mut prior)
        .map_err(|_| MissionError::EmptyBelief)?;
    on_event(&Event::Start {
        digest: belief_digest(belief),
    });

    let gamma = problem.discount();
    let mut disc = 1.0f32;
    let mut sum = EpisodeSummary::default();
    for t in 0..mission.max_steps {
        if problem.is_terminal(&state) {
            break;
        }
        let t0 = ticks.now();
        let planned = plan(
            problem,
            &ShmBranching,
            tree,
            belief,
            &mission.search,
            &mission.budget,
            &mut agent,
            ticks,
        );
        let plan_ticks = ticks.now().wrapping_sub(t0);
        let (action, stats, plan_failed) = match planned {
            Ok(d) => (d.action, d.stats, false),
            Err(_) => (0, SearchStats::default(), true),
        };
        let step = problem.step(&state, action, &mut world);
        let obs = if problem.is_sensing(action) {
            problem.sample_observation(&step.state, action, &mut world)
        } else {
            problem.null_observation()
        };
        let deprived = !matches!(
            belief.update(problem, action, &obs, &mut agent),
            Ok(UpdateEvent::Normal)
        );
        state = step.state;
        sum.discounted_return += disc * step.reward;
        sum.total_reward += step.reward;
        disc *= gamma;
        sum.steps = t + 1;
        sum.deprivations += u16::from(deprived);
        sum.plan_failures += u16::from(plan_failed);
        sum.worst_plan_ticks = sum.worst_plan_ticks.max(plan_ticks);
        on_event(&Event::Step(StepRecord {
            t,
            action,
            reward: step.reward,
            digest: belief_digest(belief),
            plan_ticks,
            stats,
            plan_failed,
            deprived,
        }));
    }
    sum.terminated = problem.is_terminal(&state);
    Ok(sum)
}
