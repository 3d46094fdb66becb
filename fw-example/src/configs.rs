//! The firmware configurations: scenario, planner capacities, budget, seeds.
//!
//! Each configuration is a module with the same items, so that a firmware binary, the host test
//! and the memory-budget tool name one set of types and constants:
//!
//! * `NAME`: the name in traces, in `memory-budget/budget.toml` and in the binary `fw-NAME`;
//! * `Agent`: the planner resources (the firmware keeps it in a `static`), and its parts `Tree`
//!   and `Belief`, whose sizes the memory-budget tool reports;
//! * `MISSION`: search parameters, per-step budget, particles, episode length;
//! * `SEED`, `EPISODES`: the fixed seeds (episode `i` uses [`episode_seeds`]`(SEED, i)`);
//! * `PLACEHOLDER`, `init_problem()`, `episode()`, `restart()`, `Job`: the scenario (built in
//!   place), one episode through [`run_episode`], the checkpoint-and-restart check, and both
//!   bundled for [`crate::trace::run_all`].
//!
//! The capacities are chosen so that no pool runs out at the configured budget (the traces print
//! `full=` and the cross-target test checks it stays 0) and the RAM budget holds.
#![forbid(unsafe_code)]

use crate::line::Line;
use crate::mission::{
    episode_seeds, restart_check, run_episode, EpisodeSummary, Event, Mission, MissionError,
    RestartError, RestartReport,
};
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching, Ticks};

/// Every configuration's name, in the order the tools list them.
pub const ALL: &[&str] = &[
    rs78::NAME,
    ext78::NAME,
    ext1515::NAME,
    ext78fx::NAME,
    ext1515fx::NAME,
    cuprite::NAME,
];

/// The episode of every configuration that is checkpointed and restarted after the episodes.
pub const RESTART_EPISODE: u64 = 0;
/// The step after which that episode is checkpointed.
pub const RESTART_AT: u16 = 10;

/// Runs `episodes` episodes of configuration `name` with planner storage on the stack (a host
/// convenience: the tree is large, so call it from a thread with a few MiB of stack) and hands
/// every trace line, without instruction counts, to `emit`. `None` for an unknown name;
/// otherwise whether every episode ran without error.
pub fn run_by_name(name: &str, episodes: u64, emit: &mut dyn FnMut(&Line)) -> Option<bool> {
    macro_rules! host_run {
        ($m:ident) => {{
            let mut ticks = NoTicks;
            let mut agent = $m::Agent::new(ShmBranching);
            let mut buf = [0u8; $m::CHECKPOINT_BYTES];
            let mut p = $m::PLACEHOLDER;
            if !$m::init_problem(&mut p) {
                return None;
            }
            let mut job = $m::Job {
                problem: &p,
                agent: &mut agent,
                buf: &mut buf,
            };
            let (ok, _) = crate::trace::run_all(name, episodes, &mut ticks, false, &mut job, emit);
            Some(ok)
        }};
    }
    match name {
        rs78::NAME => host_run!(rs78),
        ext78::NAME => host_run!(ext78),
        ext1515::NAME => host_run!(ext1515),
        ext78fx::NAME => host_run!(ext78fx),
        ext1515fx::NAME => host_run!(ext1515fx),
        cuprite::NAME => host_run!(cuprite),
        _ => None,
    }
}

/// `size_of` of a configuration's resources on the target this is compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sizes {
    /// The agent (tree, belief, generator, configuration).
    pub agent: usize,
    /// The agent's tree.
    pub tree: usize,
    /// The agent's execution belief.
    pub belief: usize,
    /// One scenario state.
    pub state: usize,
    /// Tree capacities (nodes, edges) and belief capacity.
    pub capacities: [usize; 3],
}

/// [`Sizes`] of configuration `name`.
pub fn sizes(name: &str) -> Option<Sizes> {
    macro_rules! sizes_of {
        ($m:ident) => {
            Sizes {
                agent: core::mem::size_of::<$m::Agent>(),
                tree: core::mem::size_of::<$m::Tree>(),
                belief: core::mem::size_of::<$m::Belief>(),
                state: core::mem::size_of::<$m::State>(),
                capacities: [$m::NODES, $m::EDGES, $m::BELIEF],
            }
        };
    }
    match name {
        rs78::NAME => Some(sizes_of!(rs78)),
        ext78::NAME => Some(sizes_of!(ext78)),
        ext1515::NAME => Some(sizes_of!(ext1515)),
        ext78fx::NAME => Some(sizes_of!(ext78fx)),
        ext1515fx::NAME => Some(sizes_of!(ext1515fx)),
        cuprite::NAME => Some(sizes_of!(cuprite)),
        _ => None,
    }
}

/// Defines a configuration's `episode` and `restart` (truth and prior both drawn with the
/// scenario's `sample_initial`) and `Job`, its resources borrowed for a run, implementing
/// [`crate::trace::Runs`]. Expects `Scenario`, `Agent`, `MISSION`, `SEED` and
/// `CHECKPOINT_BYTES` in the module.
macro_rules! runs {
    () => {
        /// Episode `index` (seeds [`episode_seeds`]`(SEED, index)`): truth and prior drawn from
        /// the scenario's initial distribution.
        pub fn episode<T: Ticks, F: FnMut(&Event)>(
            p: &Scenario,
            agent: &mut Agent,
            index: u64,
            ticks: &mut T,
            on_event: F,
        ) -> Result<EpisodeSummary, MissionError> {
            run_episode(
                p,
                agent,
                &MISSION,
                episode_seeds(SEED, index),
                |w| p.sample_initial(w),
                |r| p.sample_initial(r),
                ticks,
                on_event,
            )
        }

        /// The checkpoint-and-restart check of episode [`RESTART_EPISODE`] at step
        /// [`RESTART_AT`] ([`restart_check`]).
        pub fn restart<T: Ticks>(
            p: &Scenario,
            agent: &mut Agent,
            buf: &mut [u8],
            ticks: &mut T,
        ) -> Result<RestartReport, RestartError> {
            restart_check(
                p,
                agent,
                &MISSION,
                episode_seeds(SEED, RESTART_EPISODE),
                |w| p.sample_initial(w),
                |r| p.sample_initial(r),
                RESTART_AT,
                buf,
                ticks,
            )
        }

        /// The configuration's resources, borrowed for a run.
        #[derive(Debug)]
        pub struct Job<'a> {
            /// The scenario.
            pub problem: &'a Scenario,
            /// The agent: tree, belief, generator, configuration.
            pub agent: &'a mut Agent,
            /// The checkpoint buffer (at least [`CHECKPOINT_BYTES`]).
            pub buf: &'a mut [u8],
        }

        impl<T: Ticks> crate::trace::Runs<T> for Job<'_> {
            fn episode(
                &mut self,
                ep: u64,
                ticks: &mut T,
                on_event: &mut dyn FnMut(&Event),
            ) -> Result<EpisodeSummary, MissionError> {
                episode(self.problem, self.agent, ep, ticks, on_event)
            }

            fn restart(&mut self, ticks: &mut T) -> Result<RestartReport, RestartError> {
                restart(self.problem, self.agent, self.buf, ticks)
            }
        }
    };
}

/// Classic RockSample(7, 8) (Smith & Simmons): the end-to-end reference configuration.
pub mod rs78 {
    use super::*;
    use shm_core::agent::ShmAgent;
    use shm_core::belief::ParticleBelief;
    use shm_core::planner::ShmTree;
    use shm_core::scenario::rocksample::{RockSample, RsState};

    /// Configuration name.
    pub const NAME: &str = "rs78";
    /// Tree node capacity (about twice the simulations are used; a full pool makes the search
    /// roll out instead, reported as `full=` in the trace).
    pub const NODES: usize = 1280;
    /// Tree edge capacity (≥ simulations + 1: a simulation adds at most one edge).
    pub const EDGES: usize = 512;
    /// Execution belief capacity.
    pub const BELIEF: usize = 256;
    /// The scenario.
    pub type Scenario = RockSample;
    /// The scenario state.
    pub type State = RsState;
    /// The SHM tree.
    pub type Tree = ShmTree<State, NODES, EDGES>;
    /// The execution belief.
    pub type Belief = ParticleBelief<State, BELIEF>;
    /// The agent: the SHM tree, the belief, the generator and the configuration.
    pub type Agent = ShmAgent<Scenario, BELIEF, NODES, EDGES>;
    runs!();
    /// Episode settings.
    pub const MISSION: Mission = Mission {
        search: SearchConfig::DEFAULT,
        budget: Budget {
            max_simulations: 500,
            max_depth: 40,
            max_nodes: NODES as u32,
            max_transitions: u32::MAX,
            deadline: None,
        },
        particles: BELIEF,
        max_steps: 80,
    };
    /// Run seed.
    pub const SEED: u64 = 0x5348_4D5F_5253_3738; // "SHM_RS78"
    /// Episodes per firmware run.
    pub const EPISODES: u64 = 20;

    /// Checkpoint buffer: the largest checkpoint of a full belief.
    pub const CHECKPOINT_BYTES: usize =
        shm_core::checkpoint::max_len(State::MAX_ENCODED_LEN, BELIEF);

    /// Storage for the scenario before [`init_problem`].
    pub const PLACEHOLDER: Scenario = RockSample::PLACEHOLDER;

    /// Makes `p` the scenario.
    pub fn init_problem(p: &mut Scenario) -> bool {
        *p = RockSample::rs_7_8();
        true
    }
}

/// Generates an extended-RockSample configuration module.
macro_rules! ext_config {
    (
        $(#[$doc:meta])* $m:ident, $name:literal, map = $map:ident, dim = $d:literal, table = $t:literal,
        arithmetic = $arith:ident,
        nodes = $n:literal, edges = $e:literal, belief = $b:literal,
        sims = $sims:literal, depth = $depth:literal, max_steps = $steps:literal, seed = $seed:literal
    ) => {
        $(#[$doc])*
        pub mod $m {
            use super::*;
            use shm_core::belief::ParticleBelief;
            use shm_core::agent::ShmAgent;
    use shm_core::planner::ShmTree;
            use shm_core::scenario::ext_rocksample::{
                Arithmetic, ExtRockSample, ExtRsState, MapId, SensorParams,
            };

            /// Configuration name.
            pub const NAME: &str = $name;
            /// Observation dimension D.
            pub const DIM: usize = $d;
            /// Geometry-table capacity 2(n − 1)² + 1: every rover–rock distance of the map, and
            /// no more (68 bytes per entry; the scenario value lives on the stack).
            pub const TABLE: usize = $t;
            /// Tree node capacity (about twice the simulations are used; a full pool makes the
            /// search roll out instead, reported as `full=` in the trace).
            pub const NODES: usize = $n;
            /// Tree edge capacity (≥ simulations + 1: a simulation adds at most one edge).
            pub const EDGES: usize = $e;
            /// Execution belief capacity.
            pub const BELIEF: usize = $b;
            /// The scenario.
            pub type Scenario = ExtRockSample<DIM, TABLE>;
            /// The scenario state.
            pub type State = ExtRsState;
            /// The SHM tree.
            pub type Tree = ShmTree<State, NODES, EDGES>;
            /// The execution belief.
            pub type Belief = ParticleBelief<State, BELIEF>;
            /// The agent: the SHM tree, the belief, the generator and the configuration.
            pub type Agent = ShmAgent<Scenario, BELIEF, NODES, EDGES>;
            runs!();
            /// Episode settings.
            pub const MISSION: Mission = Mission {
                search: SearchConfig::DEFAULT,
                budget: Budget {
                    max_simulations: $sims,
                    max_depth: $depth,
                    max_nodes: NODES as u32,
                    max_transitions: u32::MAX,
                    deadline: None,
                },
                particles: BELIEF,
                max_steps: $steps,
            };
            /// Run seed.
            pub const SEED: u64 = $seed;
            /// Episodes per firmware run.
            pub const EPISODES: u64 = 20;

            /// Checkpoint buffer: the largest checkpoint of a full belief.
            pub const CHECKPOINT_BYTES: usize =
                shm_core::checkpoint::max_len(State::MAX_ENCODED_LEN, BELIEF);

            /// Storage for the scenario before [`init_problem`].
            pub const PLACEHOLDER: Scenario = Scenario::PLACEHOLDER;

            /// Builds the scenario into `p` in place (false only if the map constants were
            /// invalid), evaluating observation likelihoods in the configuration's arithmetic.
            /// In place because the instance holds the geometry table: each by-value move of
            /// it would be another table on the stack.
            pub fn init_problem(p: &mut Scenario) -> bool {
                p.init_map(MapId::$map, SensorParams::DEFAULT).is_ok()
                    && p.set_arithmetic(Arithmetic::$arith).is_ok()
            }

        }
    };
}

ext_config!(
    /// Extended RockSample 7×7, 8 rocks, D = 10: the main firmware configuration (≤ 128 KiB).
    ext78, "ext78", map = M7x7, dim = 10, table = 73, arithmetic = Float,
    nodes = 1280, edges = 512, belief = 256,
    sims = 500, depth = 30, max_steps = 80, seed = 0x5348_4D5F_4558_3738
);

ext_config!(
    /// Extended RockSample 15×15, 15 rocks, D = 50 (≤ 256 KiB).
    ext1515, "ext1515", map = M15x15, dim = 50, table = 393, arithmetic = Float,
    nodes = 1536, edges = 512, belief = 512,
    sims = 500, depth = 45, max_steps = 120, seed = 0x5348_4D5F_4558_3135
);

ext_config!(
    /// `ext78` with the fixed-point likelihood path (`Arithmetic::Fixed`): the soft-float
    /// comparison of issue 5. Same seeds as `ext78`.
    ext78fx, "ext78fx", map = M7x7, dim = 10, table = 73, arithmetic = Fixed,
    nodes = 1280, edges = 512, belief = 256,
    sims = 500, depth = 30, max_steps = 80, seed = 0x5348_4D5F_4558_3738
);

ext_config!(
    /// `ext1515` with the fixed-point likelihood path. Same seeds as `ext1515`.
    ext1515fx, "ext1515fx", map = M15x15, dim = 50, table = 393, arithmetic = Fixed,
    nodes = 1536, edges = 512, belief = 512,
    sims = 500, depth = 45, max_steps = 120, seed = 0x5348_4D5F_4558_3135
);

/// Cuprite geologic exploration with the trained model blob embedded in the firmware image and
/// validated at start (`Cuprite::init_from_blob`: frame, CRC-32, projection, every class model
/// through the checked constructors, noise scale, confusion tables), built in place.
pub mod cuprite {
    use super::*;
    use shm_core::agent::ShmAgent;
    use shm_core::belief::ParticleBelief;
    use shm_core::planner::ShmTree;
    use shm_core::scenario::cuprite::{Cuprite, CupriteState, BUDGET, EPSILON};

    /// Configuration name.
    pub const NAME: &str = "cuprite";
    /// The model blob `shm-sim train` wrote (data/cuprite/model.bin, provenance beside it).
    pub static MODEL_BLOB: &[u8] = include_bytes!("../../data/cuprite/model.bin");
    /// The rock layout's seed (one fixed map; the minerals are drawn per episode).
    pub const LAYOUT_SEED: u64 = 7;
    /// Tree node capacity (observed maximum 1234 in the 20 firmware episodes; a full pool makes
    /// the search roll out instead, `full=` in the trace).
    pub const NODES: usize = 1536;
    /// Tree edge capacity: every edge the first step's 300 simulations open. Later steps, with
    /// up to 600 simulations, fill it and spend the rest refining the edges it holds (`full=`).
    pub const EDGES: usize = 320;
    /// Execution belief capacity.
    pub const BELIEF: usize = 256;
    /// The scenario.
    pub type Scenario = Cuprite;
    /// The scenario state.
    pub type State = CupriteState;
    /// The SHM tree.
    pub type Tree = ShmTree<State, NODES, EDGES>;
    /// The execution belief.
    pub type Belief = ParticleBelief<State, BELIEF>;
    /// The agent: the SHM tree, the belief, the generator and the configuration.
    pub type Agent = ShmAgent<Scenario, BELIEF, NODES, EDGES>;
    runs!();
    /// Transitions per planning step: the first step's work, 300 simulations to the full
    /// 36-step horizon. With simulations alone a step's work follows the remaining horizon,
    /// so the first steps cost 1.65× the median; under this cap the shorter-horizon later
    /// steps spend the same work on more simulations (up to [`MAX_SIMULATIONS`]), and every
    /// step costs about the same (see docs/firmware.md, "Cuprite's step budget").
    pub const MAX_TRANSITIONS: u32 = 300 * BUDGET as u32;
    /// Simulations per planning step: twice the first step's 300, so that per-simulation
    /// overhead, which the transition cap does not count, stays bounded at short horizons.
    pub const MAX_SIMULATIONS: u32 = 600;
    /// Episode settings: at most [`MAX_SIMULATIONS`] simulations and [`MAX_TRANSITIONS`]
    /// transitions to the 36-step horizon, ε = 10⁻⁶, a plain particle filter of 256 particles.
    /// (The host study plans with 1000 simulations and a factored belief; here five ỹ branches
    /// per sensing use ~4 nodes per simulation, and 128 KiB holds a 1536-node tree next to the
    /// 24 KB scenario; see docs/firmware.md.)
    pub const MISSION: Mission = Mission {
        search: SearchConfig {
            epsilon: EPSILON,
            ..SearchConfig::DEFAULT
        },
        budget: Budget {
            max_simulations: MAX_SIMULATIONS,
            max_depth: BUDGET as u16,
            max_nodes: NODES as u32,
            max_transitions: MAX_TRANSITIONS,
            deadline: None,
        },
        particles: BELIEF,
        max_steps: BUDGET as u16 + 1,
    };
    /// Run seed.
    pub const SEED: u64 = 0x5348_4D5F_4355_5052; // "SHM_CUPR"
    /// Episodes per firmware run.
    pub const EPISODES: u64 = 20;
    /// Checkpoint buffer: the largest checkpoint of a full belief.
    pub const CHECKPOINT_BYTES: usize =
        shm_core::checkpoint::max_len(State::MAX_ENCODED_LEN, BELIEF);
    /// Storage for the scenario before [`init_problem`].
    pub const PLACEHOLDER: Scenario = Cuprite::PLACEHOLDER;

    /// Validates the embedded blob and builds the scenario into `p` in place (false if the
    /// blob is refused).
    pub fn init_problem(p: &mut Scenario) -> bool {
        p.init_from_blob(MODEL_BLOB, LAYOUT_SEED).is_ok()
    }
}
