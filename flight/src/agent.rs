//! What the runtime needs of an agent: the core's [`Agent`] with SHM branching and either
//! belief, started the way its belief starts.
#![forbid(unsafe_code)]

use shm_core::agent::{Agent, AgentError, Decision};
use shm_core::belief::{
    FactoredBelief, FactoredProblem, HierarchicalBelief, HierarchicalProblem, HypothesisPosterior,
    ParticleBelief, UpdateEvent,
};
use shm_core::checkpoint::Checkpointed;
use shm_core::integrity::Seal;
use shm_core::planner::{ShmBranching, Ticks};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{rng_from_seed, Rng};

use crate::digest::BeliefDigest;
use crate::runtime::Mission;

/// What the mission loop needs of a configuration's agent: the core's [`Agent`] with SHM
/// branching and either belief, started the way its belief starts. The compiler checks that a
/// configuration's `Agent` type implements it.
pub trait MissionAgent<P: Problem> {
    /// Configures the agent with the mission's search parameters and budget and starts it from
    /// the agent stream `seed`; `prior` draws a state of the initial belief from a generator.
    ///
    /// # Errors
    /// The agent's refusal (an invalid configuration, zero particles).
    fn begin<Pr: FnMut(&mut Rng) -> P::State>(
        &mut self,
        problem: &P,
        mission: &Mission,
        seed: u64,
        prior: Pr,
    ) -> Result<(), AgentError>;

    /// [`Agent::decide`].
    ///
    /// # Errors
    /// As [`Agent::decide`].
    fn decide<T: Ticks>(&mut self, problem: &P, ticks: &mut T) -> Result<Decision, AgentError>;

    /// [`Agent::observe`].
    ///
    /// # Errors
    /// As [`Agent::observe`].
    fn observe(&mut self, problem: &P, a: Action, o: &P::Obs) -> Result<UpdateEvent, AgentError>;

    /// [`Agent::save`].
    ///
    /// # Errors
    /// As [`Agent::save`].
    fn save(
        &self,
        tag: u32,
        world: Option<(&P::State, &Rng)>,
        buf: &mut [u8],
    ) -> Result<usize, AgentError>;

    /// [`Agent::load`].
    ///
    /// # Errors
    /// As [`Agent::load`].
    fn load(
        &mut self,
        problem: &P,
        tag: u32,
        buf: &[u8],
    ) -> Result<Option<(P::State, Rng)>, AgentError>;

    /// [`Agent::save_checked`].
    ///
    /// # Errors
    /// As [`Agent::save_checked`].
    fn save_checked(
        &self,
        problem: &P,
        tag: u32,
        world: Option<(&P::State, &Rng)>,
        buf: &mut [u8],
    ) -> Result<usize, AgentError>;

    /// [`Agent::set_deadline`].
    fn set_deadline(&mut self, deadline: Option<u64>);

    /// Configures the agent again with the mission's search parameters, budget and integrity
    /// checks (from the firmware image), as a recovery or a resume does before it loads the
    /// checkpoint: a checkpoint holds the belief, the generator and the step count, not the
    /// configuration.
    ///
    /// # Errors
    /// As [`Agent::configure`].
    fn reconfigure(&mut self, mission: &Mission) -> Result<(), AgentError>;

    /// [`Agent::steps`].
    fn steps(&self) -> u32;

    /// The digest of the agent's belief ([`BeliefDigest`]).
    fn digest(&self) -> u32;

    /// P(h | data) over the investigation hypotheses, for a belief that has them (empty
    /// otherwise): reported with every step.
    fn hypotheses(&self) -> HypothesisPosterior {
        HypothesisPosterior::NONE
    }

    /// Whether the agent's belief is sound (finite, non-negative weights with a positive total,
    /// or marginals that are distributions): what the fault campaign checks after every
    /// decision the agent accepted.
    fn sound(&self, problem: &P) -> bool;

    /// Where the belief, the tree and the generator are in memory and how large they are (for
    /// the fault campaign's memory map).
    fn regions(&self) -> (Region, Region, Region);
}

/// A region of memory: its first byte's address and its length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// First byte.
    pub addr: usize,
    /// Bytes.
    pub len: usize,
}

impl Region {
    /// The region a value occupies.
    pub fn of<T: ?Sized>(v: &T) -> Self {
        Self {
            addr: core::ptr::from_ref(v).cast::<u8>() as usize,
            len: core::mem::size_of_val(v),
        }
    }
}

/// The parts of [`MissionAgent`] every belief shares.
macro_rules! mission_agent_common {
    () => {
        fn decide<T: Ticks>(&mut self, problem: &P, ticks: &mut T) -> Result<Decision, AgentError> {
            Agent::decide(self, problem, ticks)
        }

        fn observe(
            &mut self,
            problem: &P,
            a: Action,
            o: &P::Obs,
        ) -> Result<UpdateEvent, AgentError> {
            Agent::observe(self, problem, a, o)
        }

        fn save(
            &self,
            tag: u32,
            world: Option<(&P::State, &Rng)>,
            buf: &mut [u8],
        ) -> Result<usize, AgentError> {
            Agent::save(self, tag, world, buf)
        }

        fn load(
            &mut self,
            problem: &P,
            tag: u32,
            buf: &[u8],
        ) -> Result<Option<(P::State, Rng)>, AgentError> {
            Agent::load(self, problem, tag, buf)
        }

        fn save_checked(
            &self,
            problem: &P,
            tag: u32,
            world: Option<(&P::State, &Rng)>,
            buf: &mut [u8],
        ) -> Result<usize, AgentError> {
            Agent::save_checked(self, problem, tag, world, buf)
        }

        fn set_deadline(&mut self, deadline: Option<u64>) {
            Agent::set_deadline(self, deadline)
        }

        fn reconfigure(&mut self, mission: &Mission) -> Result<(), AgentError> {
            self.configure(mission.search, mission.budget)?;
            self.set_integrity_checks(!cfg!(feature = "no-integrity-checks"));
            Ok(())
        }

        fn steps(&self) -> u32 {
            Agent::steps(self)
        }

        fn digest(&self) -> u32 {
            self.belief().digest()
        }

        fn sound(&self, problem: &P) -> bool {
            shm_core::belief::Belief::seal(self.belief(), problem, &mut Seal::new()).is_ok()
        }

        fn regions(&self) -> (Region, Region, Region) {
            (
                Region::of(self.belief()),
                Region::of(self.tree()),
                Region::of(self.generator()),
            )
        }
    };
}

/// A particle-belief agent starts with `mission.particles` states drawn by `prior`.
impl<P, const BN: usize, const N: usize, const E: usize> MissionAgent<P>
    for Agent<P, ShmBranching, ParticleBelief<P::State, BN>, N, E, 0>
where
    P: Problem,
    P::State: serde::Serialize + serde::de::DeserializeOwned,
    ParticleBelief<P::State, BN>: Checkpointed<P> + BeliefDigest,
{
    fn begin<Pr: FnMut(&mut Rng) -> P::State>(
        &mut self,
        _problem: &P,
        mission: &Mission,
        seed: u64,
        prior: Pr,
    ) -> Result<(), AgentError> {
        self.configure(mission.search, mission.budget)?;
        self.set_integrity_checks(!cfg!(feature = "no-integrity-checks"));
        self.start(seed, mission.particles.clamp(1, BN), prior)
    }

    mission_agent_common!();
}

/// A factored-belief agent starts from the scenario's prior marginals; of the prior it uses one
/// draw (from a generator of its own, so the agent stream is untouched), for the observable part
/// of the start state.
impl<P, const F: usize, const K: usize, const N: usize, const E: usize> MissionAgent<P>
    for Agent<P, ShmBranching, FactoredBelief<P::State, F, K>, N, E, 0>
where
    P: FactoredProblem<F, K>,
    P::State: serde::Serialize + serde::de::DeserializeOwned,
    FactoredBelief<P::State, F, K>: Checkpointed<P> + BeliefDigest,
{
    fn begin<Pr: FnMut(&mut Rng) -> P::State>(
        &mut self,
        problem: &P,
        mission: &Mission,
        seed: u64,
        mut prior: Pr,
    ) -> Result<(), AgentError> {
        self.configure(mission.search, mission.budget)?;
        self.set_integrity_checks(!cfg!(feature = "no-integrity-checks"));
        let start = prior(&mut rng_from_seed(seed));
        self.start(problem, seed, start)
    }

    mission_agent_common!();
}

/// A hierarchical-belief agent starts from the scenario's hypothesis map, as the factored one
/// from its prior marginals (one draw of the prior, from a generator of its own, for the
/// observable part of the start state); it reports P(h | data) with every step.
impl<P, const H: usize, const F: usize, const K: usize, const N: usize, const E: usize>
    MissionAgent<P> for Agent<P, ShmBranching, HierarchicalBelief<P::State, H, F, K>, N, E, 0>
where
    P: HierarchicalProblem<H, F, K>,
    P::State: serde::Serialize + serde::de::DeserializeOwned,
    HierarchicalBelief<P::State, H, F, K>: Checkpointed<P> + BeliefDigest,
{
    fn begin<Pr: FnMut(&mut Rng) -> P::State>(
        &mut self,
        problem: &P,
        mission: &Mission,
        seed: u64,
        mut prior: Pr,
    ) -> Result<(), AgentError> {
        self.configure(mission.search, mission.budget)?;
        self.set_integrity_checks(!cfg!(feature = "no-integrity-checks"));
        let start = prior(&mut rng_from_seed(seed));
        self.start(problem, seed, start)
    }

    fn hypotheses(&self) -> HypothesisPosterior {
        HypothesisPosterior::new(self.hypothesis_posterior())
    }

    mission_agent_common!();
}
