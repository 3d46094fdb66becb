//! The firmware configurations: scenario, planner capacities, budget, seeds.
//!
//! Each configuration is a module of named capacities and settings with a `Config` type that
//! implements [`Configuration`]; the firmware binary, the host test and the memory-budget tool
//! all go through that trait ([`crate::config`]), and [`for_each`] lists the configurations for
//! the tools that take a configuration's name.
//!
//! The capacities are chosen so that no pool runs out at the configured budget (the traces print
//! `full=` and the cross-target test checks it stays 0) and the RAM budget holds.
#![forbid(unsafe_code)]

use crate::config::{self, Configuration, Sizes, Visit};
use crate::line::Line;
use shm_core::agent::Agent as CoreAgent;
use shm_core::planner::{Budget, SearchConfig, ShmBranching};
use shm_core::rng::Rng;
use shm_flight::runtime::Mission;

/// Every configuration's name, in the order the tools list them ([`for_each`]'s order).
pub const ALL: &[&str] = &[
    rs78::Config::NAME,
    ext78::Config::NAME,
    ext1515::Config::NAME,
    ext78fx::Config::NAME,
    ext1515fx::Config::NAME,
    cuprite::Config::NAME,
    vent::Config::NAME,
];

/// Calls `v.visit::<C>()` for every configuration, in the order of [`ALL`].
pub fn for_each<V: Visit>(v: &mut V) {
    v.visit::<rs78::Config>();
    v.visit::<ext78::Config>();
    v.visit::<ext1515::Config>();
    v.visit::<ext78fx::Config>();
    v.visit::<ext1515fx::Config>();
    v.visit::<cuprite::Config>();
    v.visit::<vent::Config>();
}

/// [`config::run_on_host`] for the configuration named `name` (the tools take names from the
/// command line and `budget.toml`). `None` for an unknown name or a scenario that could not be
/// built; otherwise whether every episode ran and the restart was identical.
pub fn run_by_name(name: &str, episodes: u64, emit: &mut dyn FnMut(&Line)) -> Option<bool> {
    struct Run<'a, 'b> {
        name: &'a str,
        episodes: u64,
        emit: &'a mut (dyn FnMut(&Line) + 'b),
        out: Option<bool>,
    }
    impl Visit for Run<'_, '_> {
        fn visit<C: Configuration>(&mut self) {
            if C::NAME == self.name {
                self.out = config::run_on_host::<C>(self.episodes, self.emit);
            }
        }
    }
    let mut r = Run {
        name,
        episodes,
        emit,
        out: None,
    };
    for_each(&mut r);
    r.out
}

/// [`Sizes`] of the configuration named `name`.
pub fn sizes(name: &str) -> Option<Sizes> {
    struct Find<'a>(&'a str, Option<Sizes>);
    impl Visit for Find<'_> {
        fn visit<C: Configuration>(&mut self) {
            if C::NAME == self.0 {
                self.1 = Some(config::sizes::<C>());
            }
        }
    }
    let mut f = Find(name, None);
    for_each(&mut f);
    f.1
}

/// Classic RockSample(7, 8) (Smith & Simmons): the end-to-end reference configuration.
pub mod rs78 {
    use super::*;
    use shm_core::agent::ShmAgent;
    use shm_core::belief::ParticleBelief;
    use shm_core::planner::ShmTree;
    use shm_scenarios::rocksample::{RockSample, RsState};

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
    pub fn init_problem(p: &mut Scenario) -> Result<(), &'static str> {
        p.set_rs_7_8();
        Ok(())
    }

    /// The configuration, for [`crate::config`].
    #[derive(Debug)]
    pub struct Config;

    impl Configuration for Config {
        const NAME: &'static str = NAME;
        type Scenario = Scenario;
        type Agent = Agent;
        type Tree = Tree;
        type Belief = Belief;
        const CAPACITIES: [usize; 3] = [NODES, EDGES, BELIEF];
        const MISSION: Mission = MISSION;
        const SEED: u64 = SEED;
        const EPISODES: u64 = EPISODES;
        const CHECKPOINT_BYTES: usize = CHECKPOINT_BYTES;
        const PLACEHOLDER: Scenario = PLACEHOLDER;
        const EMPTY_AGENT: Agent = CoreAgent::new(ShmBranching);

        fn init_problem(p: &mut Scenario) -> Result<(), &'static str> {
            init_problem(p)
        }

        fn initial_state(p: &Scenario, rng: &mut Rng) -> State {
            p.sample_initial(rng)
        }
    }
}

/// Generates an extended-RockSample configuration module.
macro_rules! ext_config {
    (
        $(#[$doc:meta])* $m:ident, $name:literal, map = $map:ident, dim = $d:literal, table = $t:literal,
        arithmetic = $arith:ident,
        nodes = $n:literal, edges = $e:literal, belief = $b:literal,
        sims = $sims:literal, depth = $depth:literal, transitions = $tr:expr,
        max_steps = $steps:literal, seed = $seed:literal
    ) => {
        $(#[$doc])*
        pub mod $m {
            use super::*;
            use shm_core::belief::ParticleBelief;
            use shm_core::agent::ShmAgent;
    use shm_core::planner::ShmTree;
            use shm_scenarios::ext_rocksample::{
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
                    /// Episode settings.
            pub const MISSION: Mission = Mission {
                search: SearchConfig::DEFAULT,
                budget: Budget {
                    max_simulations: $sims,
                    max_depth: $depth,
                    max_nodes: NODES as u32,
                    max_transitions: $tr,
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
            pub fn init_problem(p: &mut Scenario) -> Result<(), &'static str> {
                p.init_map(MapId::$map, SensorParams::DEFAULT)
                    .map_err(|_| "map")?;
                p.set_arithmetic(Arithmetic::$arith)
                    .map_err(|_| "arithmetic")
            }


            /// The configuration, for [`crate::config`].
            #[derive(Debug)]
            pub struct Config;

            impl Configuration for Config {
                const NAME: &'static str = NAME;
                type Scenario = Scenario;
                type Agent = Agent;
                type Tree = Tree;
                type Belief = Belief;
                const CAPACITIES: [usize; 3] = [NODES, EDGES, BELIEF];
                const MISSION: Mission = MISSION;
                const SEED: u64 = SEED;
                const EPISODES: u64 = EPISODES;
                const CHECKPOINT_BYTES: usize = CHECKPOINT_BYTES;
                const PLACEHOLDER: Scenario = PLACEHOLDER;
                const EMPTY_AGENT: Agent = CoreAgent::new(ShmBranching);

                fn init_problem(p: &mut Scenario) -> Result<(), &'static str> {
                    init_problem(p)
                }

                fn initial_state(p: &Scenario, rng: &mut Rng) -> State {
                    p.sample_initial(rng)
                }
            }
        }
    };
}

ext_config!(
    /// Extended RockSample 7×7, 8 rocks, D = 10: the main firmware configuration (≤ 128 KiB).
    ext78, "ext78", map = M7x7, dim = 10, table = 73, arithmetic = Float,
    nodes = 1280, edges = 512, belief = 256,
    sims = 500, depth = 30, transitions = u32::MAX, max_steps = 80, seed = 0x5348_4D5F_4558_3738
);

/// The generative steps (tree and rollout) one ext1515 planning step may spend: 500 × 40 of
/// the 500 × 45 its simulations could. Without a cap the work of a step follows how far its
/// rollouts run (the step's transitions and instructions correlate at 0.98 over the 20
/// episodes), and the worst step cost 1.59 × the median on the M4F, over the 1.5 by which
/// the budget is to bound the work; the cap binds in about one step in seven
/// (`docs/firmware.md`, "ext1515's step budget, and the SysTick clock").
pub const EXT1515_TRANSITIONS: u32 = 20_000;

ext_config!(
    /// Extended RockSample 15×15, 15 rocks, D = 50 (≤ 256 KiB).
    ext1515, "ext1515", map = M15x15, dim = 50, table = 393, arithmetic = Float,
    nodes = 1536, edges = 512, belief = 512,
    sims = 500, depth = 45, transitions = EXT1515_TRANSITIONS, max_steps = 120,
    seed = 0x5348_4D5F_4558_3135
);

ext_config!(
    /// `ext78` with the fixed-point likelihood path (`Arithmetic::Fixed`): the soft-float
    /// comparison of issue 5. Same seeds as `ext78`.
    ext78fx, "ext78fx", map = M7x7, dim = 10, table = 73, arithmetic = Fixed,
    nodes = 1280, edges = 512, belief = 256,
    sims = 500, depth = 30, transitions = u32::MAX, max_steps = 80, seed = 0x5348_4D5F_4558_3738
);

ext_config!(
    /// `ext1515` with the fixed-point likelihood path. Same seeds as `ext1515`.
    ext1515fx, "ext1515fx", map = M15x15, dim = 50, table = 393, arithmetic = Fixed,
    nodes = 1536, edges = 512, belief = 512,
    sims = 500, depth = 45, transitions = EXT1515_TRANSITIONS, max_steps = 120,
    seed = 0x5348_4D5F_4558_3135
);

/// Cuprite geologic exploration with the trained model blob embedded in the firmware image and
/// validated at start (`Cuprite::init_from_blob`: frame, CRC-32, projection, every class model
/// through the checked constructors, noise scale, confusion tables), built in place.
pub mod cuprite {
    use super::*;
    use shm_core::agent::HierarchicalShmAgent;
    use shm_core::belief::HierarchicalBelief;
    use shm_core::planner::ShmTree;
    use shm_scenarios::cuprite::{
        Cuprite, CupriteState, BUDGET, EPSILON, NUM_CLASSES, NUM_HYPOTHESES, NUM_ROCKS,
    };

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
    /// Execution belief "capacity" as the tools list it: the hierarchical belief holds no
    /// particles, only [`NUM_HYPOTHESES`] weights and [`NUM_HYPOTHESES`] × [`NUM_ROCKS`] ×
    /// [`NUM_CLASSES`] conditional marginals.
    pub const BELIEF: usize = 0;
    /// The scenario.
    pub type Scenario = Cuprite;
    /// The scenario state.
    pub type State = CupriteState;
    /// The SHM tree.
    pub type Tree = ShmTree<State, NODES, EDGES>;
    /// The execution belief: the exact posterior of the full Science Hypothesis Map, P(h |
    /// data) above the per-rock marginals given h (see `shm_core::belief`), the belief the host
    /// hypothesis study runs too; every step's trace line reports P(h).
    pub type Belief = HierarchicalBelief<State, NUM_HYPOTHESES, NUM_ROCKS, NUM_CLASSES>;
    /// The agent: the SHM tree, the belief, the generator and the configuration.
    pub type Agent =
        HierarchicalShmAgent<Scenario, NUM_HYPOTHESES, NUM_ROCKS, NUM_CLASSES, NODES, EDGES>;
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
    /// transitions to the 36-step horizon, ε = 10⁻⁶, the exact hierarchical belief, the minerals
    /// objective. (The host studies plan with 1000 simulations: Table II with the flat factored
    /// belief, the hypothesis study with this one; here five ỹ branches per sensing use ~4
    /// nodes per simulation, and 128 KiB holds a 1536-node tree next to the 24 KB scenario; see
    /// docs/firmware.md.)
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
    /// Checkpoint buffer: the largest checkpoint of the hierarchical belief.
    pub const CHECKPOINT_BYTES: usize = shm_core::checkpoint::max_len_hierarchical(
        State::MAX_ENCODED_LEN,
        NUM_HYPOTHESES,
        NUM_ROCKS,
        NUM_CLASSES,
    );
    /// Storage for the scenario before [`init_problem`].
    pub const PLACEHOLDER: Scenario = Cuprite::PLACEHOLDER;

    /// Validates the embedded blob and builds the scenario into `p` in place; the error names
    /// what was refused ([`crate::trace::cuprite_error_name`]).
    pub fn init_problem(p: &mut Scenario) -> Result<(), &'static str> {
        p.init_from_blob(MODEL_BLOB, LAYOUT_SEED)
            .map_err(|e| crate::trace::cuprite_error_name(&e))
    }

    /// The configuration, for [`crate::config`].
    #[derive(Debug)]
    pub struct Config;

    impl Configuration for Config {
        const NAME: &'static str = NAME;
        type Scenario = Scenario;
        type Agent = Agent;
        type Tree = Tree;
        type Belief = Belief;
        const CAPACITIES: [usize; 3] = [NODES, EDGES, BELIEF];
        const MISSION: Mission = MISSION;
        const SEED: u64 = SEED;
        const EPISODES: u64 = EPISODES;
        const CHECKPOINT_BYTES: usize = CHECKPOINT_BYTES;
        const PLACEHOLDER: Scenario = PLACEHOLDER;
        const EMPTY_AGENT: Agent = CoreAgent::new(ShmBranching);

        fn init_problem(p: &mut Scenario) -> Result<(), &'static str> {
            init_problem(p)
        }

        fn initial_state(p: &Scenario, rng: &mut Rng) -> State {
            p.sample_initial(rng)
        }
    }
}

/// Hydrothermal vent prospecting (`shm_scenarios::vent`): the worked example of a user's
/// own problem, with its golden trace committed (`fw-example/golden/vent.txt`).
pub mod vent {
    use super::*;
    use shm_core::agent::ShmAgent;
    use shm_core::belief::ParticleBelief;
    use shm_core::planner::ShmTree;
    use shm_scenarios::vent::{Vent, VentState};

    /// Configuration name.
    pub const NAME: &str = "vent";
    /// Tree node capacity.
    pub const NODES: usize = 768;
    /// Tree edge capacity (≥ simulations + 1).
    pub const EDGES: usize = 320;
    /// Execution belief capacity.
    pub const BELIEF: usize = 128;
    /// The scenario.
    pub type Scenario = Vent;
    /// The scenario state.
    pub type State = VentState;
    /// The SHM tree.
    pub type Tree = ShmTree<State, NODES, EDGES>;
    /// The execution belief.
    pub type Belief = ParticleBelief<State, BELIEF>;
    /// The agent: the SHM tree, the belief, the generator and the configuration.
    pub type Agent = ShmAgent<Scenario, BELIEF, NODES, EDGES>;
    /// Episode settings: 300 simulations to a 20-step horizon.
    pub const MISSION: Mission = Mission {
        search: SearchConfig::DEFAULT,
        budget: Budget {
            max_simulations: 300,
            max_depth: 20,
            max_nodes: NODES as u32,
            max_transitions: u32::MAX,
            deadline: None,
        },
        particles: BELIEF,
        max_steps: 40,
    };
    /// Run seed.
    pub const SEED: u64 = 0x5348_4D5F_5645_4E54; // "SHM_VENT"
    /// Episodes per firmware run.
    pub const EPISODES: u64 = 20;
    /// Checkpoint buffer: the largest checkpoint of a full belief.
    pub const CHECKPOINT_BYTES: usize =
        shm_core::checkpoint::max_len(State::MAX_ENCODED_LEN, BELIEF);
    /// Storage for the scenario (it has no data).
    pub const PLACEHOLDER: Scenario = Vent;

    /// The scenario needs no building.
    pub fn init_problem(_p: &mut Scenario) -> Result<(), &'static str> {
        Ok(())
    }

    /// The configuration, for [`crate::config`].
    #[derive(Debug)]
    pub struct Config;

    impl Configuration for Config {
        const NAME: &'static str = NAME;
        type Scenario = Scenario;
        type Agent = Agent;
        type Tree = Tree;
        type Belief = Belief;
        const CAPACITIES: [usize; 3] = [NODES, EDGES, BELIEF];
        const MISSION: Mission = MISSION;
        const SEED: u64 = SEED;
        const EPISODES: u64 = EPISODES;
        const CHECKPOINT_BYTES: usize = CHECKPOINT_BYTES;
        const PLACEHOLDER: Scenario = PLACEHOLDER;
        const EMPTY_AGENT: Agent = CoreAgent::new(ShmBranching);

        fn init_problem(p: &mut Scenario) -> Result<(), &'static str> {
            init_problem(p)
        }

        fn initial_state(p: &Scenario, rng: &mut Rng) -> State {
            p.sample_initial(rng)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn for_each_visits_every_configuration_of_all_once_in_order() {
        struct Names(heapless_names::Names);
        impl Visit for Names {
            fn visit<C: Configuration>(&mut self) {
                self.0.push(C::NAME);
            }
        }
        let mut n = Names(heapless_names::Names::default());
        for_each(&mut n);
        assert_eq!(n.0.as_slice(), ALL);
        for name in ALL {
            assert!(sizes(name).is_some(), "{name}");
        }
        assert!(sizes("nope").is_none());
    }

    /// A fixed-capacity list of names (the crate is `no_std` and has no `heapless`).
    mod heapless_names {
        #[derive(Default)]
        pub struct Names {
            items: [&'static str; 16],
            len: usize,
        }
        impl Names {
            pub fn push(&mut self, s: &'static str) {
                if let Some(slot) = self.items.get_mut(self.len) {
                    *slot = s;
                    self.len += 1;
                }
            }
            pub fn as_slice(&self) -> &[&'static str] {
                &self.items[..self.len]
            }
        }
    }
}
