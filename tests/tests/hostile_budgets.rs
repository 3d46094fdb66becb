//! Budgets under adversarial settings and the core invariants, as property tests
//! (docs/hostile-inputs.md, table "Budgets"): ε = 0, extreme widening parameters and tiny
//! arenas still stop within the declared budget with a legal action; weights stay normalised,
//! likelihoods of valid observations are finite, the arena never exceeds its capacity.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use shm_core::agent::{Agent, Decision, Fallback, PomcpowAgent, ShmAgent};
use shm_core::belief::ParticleBelief;
use shm_core::planner::search::{Branching, MAX_SEARCH_DEPTH};
use shm_core::planner::{
    Budget, ContinuousBranching, NoTicks, PlanError, SearchConfig, ShmBranching, ShmTree,
    StopReason, Ticks,
};
use shm_core::problem::{all_actions, Problem, MAX_INFERRED};
use shm_core::rng::{rng_from_seed, Rng};
use shm_scenarios::cuprite::{Cuprite, CupriteModel, CupriteState, SENSE_BASE};
use shm_scenarios::grid::Cell;
use shm_scenarios::rocksample::{RockSample, RsState};
use std::sync::OnceLock;

fn cuprite() -> &'static Cuprite {
    static P: OnceLock<Cuprite> = OnceLock::new();
    P.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
        let model = CupriteModel::from_blob(&std::fs::read(path).unwrap()).unwrap();
        Cuprite::new(&model, 7).unwrap()
    })
}

/// Counts tick reads: the search reads the clock once when it starts and once before each
/// simulation (the deadline check), so a deadline of `dl` reads admits `dl - 1` simulations.
struct Counter(u64);
impl Ticks for Counter {
    fn now(&mut self) -> u64 {
        self.0 += 1;
        self.0 - 1
    }
}

/// Extreme but valid values for each parameter.
fn extreme(lo: f32, hi: f32) -> impl Strategy<Value = f32> {
    prop_oneof![Just(lo), Just(hi), Just(f32::MIN_POSITIVE.max(lo)), lo..=hi,]
}

prop_compose! {
    fn configs()(
        ucb_c in prop_oneof![Just(0.0f32), Just(1e30f32), Just(f32::MAX), 0.0f32..100.0],
        k_a in extreme(1e-30, 1e30),
        alpha_a in extreme(0.0, 1.0),
        k_o in extreme(1e-30, 1e30),
        alpha_o in extreme(0.0, 1.0),
        epsilon in prop_oneof![Just(0.0f32), Just(0.999_999f32), 0.0f32..1.0],
        max_node_particles in prop_oneof![Just(1u32), Just(u32::MAX), 1u32..1000],
    ) -> SearchConfig {
        SearchConfig { ucb_c, k_a, alpha_a, k_o, alpha_o, epsilon, max_node_particles }
    }
}

prop_compose! {
    fn budgets()(
        sims in 1u32..200,
        depth in prop_oneof![Just(1u16), Just(u16::MAX), 1u16..200],
        max_nodes in prop_oneof![Just(1u32), Just(2u32), Just(u32::MAX), 1u32..100],
        max_transitions in prop_oneof![Just(0u32), Just(u32::MAX), 0u32..2000],
        deadline in proptest::option::of(0u64..300),
    ) -> Budget {
        Budget { max_simulations: sims, max_depth: depth, max_nodes, max_transitions, deadline }
    }
}

/// Configures `agent`, starts it with `n` particles drawn by `prior` from the generator
/// seeded with `seed`, decides once and checks the budget, the arena and the action.
fn check<P, B, const N: usize, const E: usize, const PT: usize>(
    p: &P,
    agent: &mut Agent<P, B, ParticleBelief<P::State, 16>, N, E, PT>,
    prior: impl FnMut(&mut Rng) -> P::State,
    n: usize,
    cfg: &SearchConfig,
    budget: &Budget,
    seed: u64,
) -> Result<Decision, TestCaseError>
where
    P: Problem,
    B: Branching<P>,
{
    prop_assert_eq!(cfg.validate(), Ok(()));
    prop_assert_eq!(agent.configure(*cfg, *budget), Ok(()));
    prop_assert_eq!(agent.start(seed, n, prior), Ok(()));
    let s0 = agent.belief().states()[0];
    let mut ticks = Counter(0);
    let d = agent.decide(p, &mut ticks).unwrap();
    let st = d.stats;
    let na = p.num_actions();
    prop_assert!(usize::from(d.action) < na);
    prop_assert!(d.q.is_finite());
    prop_assert!(st.simulations <= budget.max_simulations);
    let depth = u32::from(budget.max_depth).min(MAX_SEARCH_DEPTH as u32);
    prop_assert!(st.transitions <= st.simulations * depth, "{:?}", st);
    prop_assert!(st.transitions <= budget.max_transitions, "{:?}", st);
    if st.stop == StopReason::Transitions {
        prop_assert!(st.transitions + depth > budget.max_transitions, "{:?}", st);
    }
    let tree = agent.tree();
    prop_assert!(st.nodes <= budget.max_nodes.min(N as u32));
    prop_assert!(st.nodes == tree.nodes_used() && tree.nodes_used() as usize <= N);
    prop_assert!(tree.edges_used() as usize <= E && tree.particles_used() as usize <= PT);
    if let Some(dl) = budget.deadline {
        prop_assert!(u64::from(st.simulations) <= dl);
        if st.stop == StopReason::Deadline {
            prop_assert_eq!(u64::from(st.simulations), dl.saturating_sub(1));
        }
    }
    match d.fallback {
        // The search's action: some simulation went through a root edge.
        None => prop_assert!(st.edges > 0, "{:?}", d),
        // No action from the search: the scenario's safe action (see
        // `fallback_action_is_legal`).
        Some(f) => {
            prop_assert_eq!(d.action, p.safe_action(&s0), "{:?}", d);
            prop_assert_eq!(d.q, 0.0);
            // Every arena here holds the root and the node limit is at least one.
            prop_assert_eq!(f, Fallback::NoSimulation, "{:?}", d);
        }
    }
    // Every action is legal, the search's and the safe one.
    let legal = match p.legal_actions(&s0) & all_actions(na) {
        0 => all_actions(na),
        m => m,
    };
    if !p.is_terminal(&s0) {
        prop_assert!(
            legal & (1 << d.action) != 0,
            "illegal {} mask {:#b}",
            d.action,
            legal
        );
    }
    Ok(d)
}

/// The initial-state distribution of RS(7,8) with the rover at `rover`.
fn rs_prior(rover: Cell) -> impl FnMut(&mut Rng) -> RsState + Copy {
    move |r| {
        let mut s = RockSample::rs_7_8().sample_initial(r);
        s.rover = rover;
        s
    }
}

/// The initial-state distribution of Cuprite with the rover at `rover` after `t` steps.
fn cu_prior(rover: Cell, t: u8) -> impl FnMut(&mut Rng) -> CupriteState + Copy {
    move |r| {
        let mut s = cuprite().sample_initial(r);
        s.rover = rover;
        s.t = t;
        s
    }
}

fn cu_belief(seed: u64, n: usize, rover: Cell, t: u8) -> ParticleBelief<CupriteState, 16> {
    let mut b = ParticleBelief::new();
    b.fill_with(n, &mut rng_from_seed(seed), cu_prior(rover, t))
        .unwrap();
    b
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn rocksample_planning_stays_within_budget(
        cfg in configs(), budget in budgets(), seed in any::<u64>(),
        n in 1usize..=16, x in 0u8..7, y in 0u8..7, pomcpow in any::<bool>(),
    ) {
        let p = RockSample::rs_7_8();
        let prior = rs_prior(Cell::new(x, y));
        if pomcpow {
            let mut a: Box<PomcpowAgent<RockSample, 16, 4, 4, 4>> =
                Box::new(Agent::new(ContinuousBranching));
            check(&p, &mut *a, prior, n, &cfg, &budget, seed)?;
        } else {
            // The tiniest arena: one node (the root) and one edge.
            let mut a: Box<ShmAgent<RockSample, 16, 1, 1>> = Box::new(Agent::new(ShmBranching));
            check(&p, &mut *a, prior, n, &cfg, &budget, seed)?;
            let mut a: Box<ShmAgent<RockSample, 16, 64, 128>> = Box::new(Agent::new(ShmBranching));
            check(&p, &mut *a, prior, n, &cfg, &budget, seed)?;
        }
    }

    #[test]
    fn cuprite_planning_stays_within_budget(
        cfg in configs(), budget in budgets(), seed in any::<u64>(),
        n in 1usize..=16, x in 0u8..10, y in 0u8..10, t in 0u8..=36, pomcpow in any::<bool>(),
    ) {
        let p = cuprite();
        let prior = cu_prior(Cell::new(x, y), t);
        if pomcpow {
            let mut a: Box<PomcpowAgent<Cuprite, 16, 8, 8, 8>> =
                Box::new(Agent::new(ContinuousBranching));
            check(p, &mut *a, prior, n, &cfg, &budget, seed)?;
        } else {
            let mut a: Box<ShmAgent<Cuprite, 16, 2, 2>> = Box::new(Agent::new(ShmBranching));
            check(p, &mut *a, prior, n, &cfg, &budget, seed)?;
        }
    }

    #[test]
    fn epsilon_zero_keeps_every_branch_and_the_budget(seed in any::<u64>(), sims in 1u32..300) {
        let p = cuprite();
        let cfg = SearchConfig { epsilon: 0.0, ..SearchConfig::DEFAULT };
        let budget = Budget::new(sims, 36);
        let mut a: Box<ShmAgent<Cuprite, 16, 512, 1024>> = Box::new(Agent::new(ShmBranching));
        let d = check(p, &mut *a, cu_prior(Cell::new(0, 9), 0), 16, &cfg, &budget, seed)?;
        prop_assert_eq!(d.stats.simulations, sims);
        // The branches: at ε = 0 one branching step of every sensing action creates a child for
        // every ỹ the scenario gives a positive probability at the arriving state, none fewer.
        let mut t: Box<ShmTree<CupriteState, 64, 16>> = Box::new(ShmTree::new());
        let mut rng = rng_from_seed(seed ^ 0xB);
        let mut prior = cu_prior(Cell::new((seed % 10) as u8, 9), 0);
        for a in (0..p.num_actions() as u8).filter(|&a| p.is_sensing(a)) {
            t.clear(u32::MAX);
            let root = t.add_node(0, ()).unwrap();
            let e = t.add_edge(root, a).unwrap();
            let s2 = p.step(&prior(&mut rng), a, &mut rng).state;
            let mut probs = [0.0f32; MAX_INFERRED];
            p.expected_inferred_posterior(&s2, a, &mut probs);
            let positive = probs
                .iter()
                .take(p.num_inferred(a))
                .filter(|x| x.is_finite() && **x > 0.0)
                .count()
                .max(1);
            let mut deposited = s2;
            ShmBranching.branch(&mut *t, p, &cfg, e, &mut deposited, a, &mut rng).unwrap();
            prop_assert_eq!(usize::from(t.edge(e).num_children), positive, "action {}", a);
        }
    }

    #[test]
    fn cuprite_weights_stay_normalised_and_likelihoods_finite(
        seed in any::<u64>(), n in 1usize..=16,
        actions in proptest::collection::vec(0u8..14, 1..20),
    ) {
        let p = cuprite();
        let mut world = rng_from_seed(seed ^ 7);
        let mut truth = p.sample_initial(&mut world);
        let mut b = cu_belief(seed, n, truth.rover, 0);
        let mut rng = rng_from_seed(seed);
        for a in actions {
            if p.is_terminal(&truth) {
                break;
            }
            let st = p.step(&truth, a, &mut world);
            truth = st.state;
            let o = if p.is_sensing(a) { p.sample_observation(&truth, a, &mut world) } else { p.null_observation() };
            prop_assert_eq!(p.validate_observation(&o, a), Ok(()));
            for s in b.states() {
                let s2 = p.step(s, a, &mut rng_from_seed(0)).state;
                let ll = p.observation_log_likelihood(&o, &s2, a);
                prop_assert!(ll.is_finite(), "ll {} for action {}", ll, a);
            }
            b.update(p, a, &o, &mut rng).unwrap();
            let total: f32 = b.weights().iter().sum();
            prop_assert!((total - 1.0).abs() < 1e-4);
            prop_assert!(b.weights().iter().all(|w| w.is_finite() && *w >= 0.0));
            prop_assert_eq!(b.len(), n);
            prop_assert!(b.states().iter().all(|s| p.is_valid_state(s)));
        }
    }

    #[test]
    fn arena_never_exceeds_its_capacity(
        seed in any::<u64>(), sims in 1u32..400, max_nodes in 1u32..200,
    ) {
        let p = cuprite();
        let cfg = SearchConfig { k_o: 1e30, alpha_o: 1.0, k_a: 1e30, epsilon: 0.0, ..SearchConfig::DEFAULT };
        let budget = Budget { max_nodes, ..Budget::new(sims, 36) };
        let mut a: Box<PomcpowAgent<Cuprite, 16, 32, 32, 32>> =
            Box::new(Agent::new(ContinuousBranching));
        let d = check(p, &mut *a, cu_prior(Cell::new(2, 7), 4), 16, &cfg, &budget, seed)?;
        prop_assert!(d.stats.nodes <= 32 && d.stats.edges <= 32 && d.stats.particles <= 32);
    }
}

/// Regression test for the first plan_step fuzz finding (fuzz/regressions/): with no root
/// edge (depth budget 0, zero simulations, or a deadline already passed) the planner used to
/// fall back to the rollout policy, whose random moves ignore `legal_actions`: at (0, 3) it
/// could return West, which RockSample's mask excludes. The agent now returns the scenario's
/// safe action (East, always legal), whatever its generator, and says why.
#[test]
fn fallback_action_is_legal() {
    let p = RockSample::rs_7_8();
    let prior = rs_prior(p.start());
    let mut agent: Box<ShmAgent<RockSample, 16, 64, 64>> = Box::new(Agent::new(ShmBranching));
    for seed in 0..64 {
        for budget in [
            Budget::new(0, 40),
            Budget::new(64, 0),
            Budget {
                deadline: Some(0),
                ..Budget::new(64, 40)
            },
        ] {
            agent.configure(SearchConfig::DEFAULT, budget).unwrap();
            agent.start(seed, 8, prior).unwrap();
            let s0 = agent.belief().states()[0];
            let legal = p.legal_actions(&s0);
            let d = agent.decide(&p, &mut NoTicks).unwrap();
            assert_eq!(d.stats.edges, 0);
            assert_eq!(d.fallback, Some(Fallback::NoSimulation), "{budget:?}");
            assert_eq!(d.action, p.safe_action(&s0), "seed {seed} {budget:?}");
            assert!(
                legal & (1 << d.action) != 0,
                "seed {seed} {budget:?}: illegal action {} (mask {legal:#b})",
                d.action
            );
        }
    }
}

/// A step whose node limit leaves no room for the root: the search refuses and the agent
/// returns the safe action. (An arena of no node at all does not compile: `Tree` requires
/// at least one node and one edge.)
#[test]
fn no_room_for_the_root_gives_the_safe_action() {
    let p = RockSample::rs_7_8();
    let prior = rs_prior(Cell::new(0, 3));
    let budget = Budget {
        max_nodes: 0,
        ..Budget::new(64, 40)
    };
    let mut tiny: Box<ShmAgent<RockSample, 16, 1, 1>> = Box::new(Agent::new(ShmBranching));
    let mut roomy: Box<PomcpowAgent<RockSample, 16, 64, 64, 64>> =
        Box::new(Agent::new(ContinuousBranching));
    tiny.configure(SearchConfig::DEFAULT, budget).unwrap();
    roomy.configure(SearchConfig::DEFAULT, budget).unwrap();
    tiny.start(3, 8, prior).unwrap();
    roomy.start(3, 8, prior).unwrap();
    for d in [
        tiny.decide(&p, &mut NoTicks).unwrap(),
        roomy.decide(&p, &mut NoTicks).unwrap(),
    ] {
        assert_eq!(d.fallback, Some(Fallback::Search(PlanError::NoRoom)));
        assert_eq!(d.action, p.safe_action(&tiny.belief().states()[0]));
        assert_eq!(d.stats.simulations, 0);
    }
}

#[test]
fn cuprite_sense_actions_exist() {
    let p = cuprite();
    assert_eq!(p.num_actions(), usize::from(SENSE_BASE) + 10);
    let mut rng = rng_from_seed(3);
    for a in 0..p.num_actions() as u8 {
        assert_eq!(p.is_sensing(a), a >= SENSE_BASE, "action {a}");
        if !p.is_sensing(a) {
            continue;
        }
        // A sensing action senses the hidden site: from some cell, two sites that differ give
        // different expected readings.
        let senses = (0..100u8).any(|c| {
            let cell = Cell::new(c % 10, c / 10);
            let mut draw = cu_prior(cell, 0);
            let first = p.expected_observation(&draw(&mut rng), a);
            (0..8).any(|_| p.expected_observation(&draw(&mut rng), a) != first)
        });
        assert!(senses, "sense action {a} reads nothing of the site");
    }
}
