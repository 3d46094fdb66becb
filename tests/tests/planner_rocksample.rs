//! The planners on standard RockSample: far ahead of a random policy, deterministic for a seed,
//! and within their budget. Every decision is the agent's (`Agent::decide`), every belief
//! update its `Agent::observe`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, Fallback, PomcpowAgent, ShmAgent};
use shm_core::belief::ParticleBelief;
use shm_core::planner::search::Branching;
use shm_core::planner::{Budget, ContinuousBranching, NoTicks, SearchConfig, ShmBranching, Ticks};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{below, rng_from_seed};
use shm_scenarios::rocksample::{RockSample, RsState};

const N: usize = 8192;
const BELIEF: usize = 512;

/// An agent of 512 particles on RS(7,8) with a tree of `N` nodes, `N` edges and `PT` particles.
type RsAgent<B, const PT: usize> = Agent<RockSample, B, ParticleBelief<RsState, BELIEF>, N, N, PT>;

fn big_stack(f: fn()) {
    shm_tests::on_big_stack(f);
}

/// One episode; `plan = false` is the random policy (drawing from the agent's generator).
/// Returns (discounted return, actions).
fn episode<B: Branching<RockSample>, const PT: usize>(
    agent: &mut RsAgent<B, PT>,
    plan: bool,
    seed: u64,
    sims: u32,
) -> (f32, Vec<Action>) {
    let p = RockSample::rs_7_8();
    let mut world = rng_from_seed(seed);
    let mut truth = p.sample_initial(&mut world);
    agent
        .configure(SearchConfig::DEFAULT, Budget::new(sims, 40))
        .unwrap();
    agent
        .start(seed ^ 0xA5A5, BELIEF, |r| p.sample_initial(r))
        .unwrap();
    let (mut g, mut disc) = (0.0f32, 1.0f32);
    let mut actions = Vec::new();
    for _ in 0..80 {
        if p.is_terminal(&truth) {
            break;
        }
        let a = if plan {
            let d = agent.decide(&p, &mut NoTicks).unwrap();
            assert_eq!(d.fallback, None, "the search produced no action: {d:?}");
            assert!(d.stats.simulations <= sims);
            assert!(d.stats.nodes as usize <= N);
            d.action
        } else {
            below(agent.rng_mut(), p.num_actions()) as Action
        };
        assert!(usize::from(a) < p.num_actions());
        let step = p.step(&truth, a, &mut world);
        g += disc * step.reward;
        disc *= p.discount();
        let o = if p.is_sensing(a) {
            p.sample_observation(&step.state, a, &mut world)
        } else {
            p.null_observation()
        };
        agent.observe(&p, a, &o).unwrap();
        truth = step.state;
        actions.push(a);
    }
    assert_eq!(agent.steps() as usize, actions.len());
    (g, actions)
}

fn mean(xs: &[f32]) -> f32 {
    xs.iter().sum::<f32>() / xs.len() as f32
}

#[test]
fn shm_planner_is_far_ahead_of_random() {
    big_stack(shm_planner_is_far_ahead_of_random_body);
}

fn shm_planner_is_far_ahead_of_random_body() {
    let mut agent: Box<ShmAgent<RockSample, BELIEF, N, N>> = Box::new(Agent::new(ShmBranching));
    let shm: Vec<f32> = (0..12)
        .map(|s| episode(&mut agent, true, s, 400).0)
        .collect();
    let rnd: Vec<f32> = (0..12)
        .map(|s| episode(&mut agent, false, s, 0).0)
        .collect();
    let (ms, mr) = (mean(&shm), mean(&rnd));
    assert!(ms > mr + 8.0, "SHM {ms} vs random {mr}");
    assert!(ms > 10.0, "SHM {ms}");
}

#[test]
fn pomcpow_is_far_ahead_of_random() {
    big_stack(pomcpow_is_far_ahead_of_random_body);
}

fn pomcpow_is_far_ahead_of_random_body() {
    let mut agent: Box<PomcpowAgent<RockSample, BELIEF, N, N, N>> =
        Box::new(Agent::new(ContinuousBranching));
    let pc: Vec<f32> = (0..12)
        .map(|s| episode(&mut agent, true, s, 400).0)
        .collect();
    let rnd: Vec<f32> = (0..12)
        .map(|s| episode(&mut agent, false, s, 0).0)
        .collect();
    assert!(
        mean(&pc) > mean(&rnd) + 8.0,
        "POMCPOW {} vs random {}",
        mean(&pc),
        mean(&rnd)
    );
}

#[test]
fn same_seed_same_trajectory() {
    big_stack(same_seed_same_trajectory_body);
}

fn same_seed_same_trajectory_body() {
    let mut a1: Box<ShmAgent<RockSample, BELIEF, N, N>> = Box::new(Agent::new(ShmBranching));
    let mut a2: Box<ShmAgent<RockSample, BELIEF, N, N>> = Box::new(Agent::new(ShmBranching));
    for seed in 0..4 {
        let a = episode(&mut a1, true, seed, 200);
        let b = episode(&mut a2, true, seed, 200);
        assert_eq!(a.1, b.1);
        assert_eq!(a.0.to_bits(), b.0.to_bits());
    }
    let a = episode(&mut a1, true, 1, 200);
    let c = episode(&mut a1, true, 2, 200);
    assert_ne!(a.1, c.1, "different seeds should differ");
}

/// Configures `agent` with `budget` and starts it with 16 particles drawn from the
/// initial-state distribution by the generator seeded with `seed`.
fn start16<B: Branching<RockSample>, const N2: usize, const E2: usize, const PT: usize>(
    agent: &mut Agent<RockSample, B, ParticleBelief<RsState, 16>, N2, E2, PT>,
    p: &RockSample,
    budget: Budget,
    seed: u64,
) {
    agent.configure(SearchConfig::DEFAULT, budget).unwrap();
    agent.start(seed, 16, |r| p.sample_initial(r)).unwrap();
}

#[test]
fn tiny_arena_and_zero_budget_still_give_legal_actions() {
    let p = RockSample::rs_7_8();
    // Two nodes, one edge, one tree particle.
    let mut tiny: Box<Agent<RockSample, ShmBranching, ParticleBelief<RsState, 16>, 2, 1, 1>> =
        Box::new(Agent::new(ShmBranching));
    start16(&mut tiny, &p, Budget::new(0, 30), 4);
    for sims in [0, 1, 50] {
        tiny.configure(SearchConfig::DEFAULT, Budget::new(sims, 30))
            .unwrap();
        let s0 = tiny.belief().states()[0];
        let d = tiny.decide(&p, &mut NoTicks).unwrap();
        assert!(usize::from(d.action) < p.num_actions());
        assert!(p.legal_actions(&s0) & (1 << d.action) != 0, "{d:?}");
        assert!(d.stats.nodes <= 2 && d.stats.edges <= 1);
        if sims == 0 {
            // No simulation: the scenario's safe action, and the agent says so.
            assert_eq!(d.fallback, Some(Fallback::NoSimulation));
            assert_eq!(d.action, p.safe_action(&s0));
        } else {
            assert_eq!(d.fallback, None, "{d:?}");
        }
        if sims == 50 {
            assert!(d.stats.arena_full > 0, "a full arena must be reported");
        }
    }
}

#[test]
fn deadline_stops_the_search() {
    big_stack(deadline_stops_the_search_body);
}

fn deadline_stops_the_search_body() {
    struct Counter(u64);
    impl Ticks for Counter {
        fn now(&mut self) -> u64 {
            self.0 += 1;
            self.0
        }
    }
    let p = RockSample::rs_7_8();
    let mut agent: Box<ShmAgent<RockSample, 16, N, N>> = Box::new(Agent::new(ShmBranching));
    let budget = Budget {
        deadline: Some(10),
        ..Budget::new(10_000, 30)
    };
    start16(&mut agent, &p, budget, 8);
    let d = agent.decide(&p, &mut Counter(0)).unwrap();
    // Reads 1 (the search's start), 2 to 9 (eight simulations), 10 (the deadline).
    assert_eq!(d.stats.simulations, 8);
    assert_eq!(d.stats.stop, shm_core::planner::StopReason::Deadline);
    assert_eq!(d.fallback, None);
}

/// A transition cap bounds a step's work whatever the horizon: a deep and a shallow search
/// under the same cap each stay within it, the deep one by running fewer simulations, and a
/// cap that no simulation can fit leaves the search empty (the safe action).
#[test]
fn transition_cap_bounds_the_work() {
    big_stack(transition_cap_bounds_the_work_body);
}

fn transition_cap_bounds_the_work_body() {
    let p = RockSample::rs_7_8();
    let mut agent: Box<ShmAgent<RockSample, 16, N, N>> = Box::new(Agent::new(ShmBranching));
    // Every run restarts the agent: the same belief and the same generator.
    let mut run = |budget: Budget| {
        start16(&mut agent, &p, budget, 9);
        agent.decide(&p, &mut NoTicks).unwrap()
    };
    let free = run(Budget::new(200, 40)).stats;
    assert_eq!(free.simulations, 200);
    assert!(free.transitions > 2000, "{free:?}");
    let cap = 2000;
    let deep = run(Budget {
        max_transitions: cap,
        ..Budget::new(200, 40)
    })
    .stats;
    let shallow = run(Budget {
        max_transitions: cap,
        ..Budget::new(200, 5)
    })
    .stats;
    assert_eq!(deep.stop, shm_core::planner::StopReason::Transitions);
    assert!(
        deep.transitions <= cap && deep.transitions + 40 > cap,
        "{deep:?}"
    );
    assert!(deep.simulations < 200, "{deep:?}");
    assert!(shallow.transitions <= cap, "{shallow:?}");
    assert!(
        shallow.simulations > deep.simulations,
        "{shallow:?} {deep:?}"
    );
    let none = run(Budget {
        max_transitions: 39,
        ..Budget::new(200, 40)
    });
    assert_eq!((none.stats.simulations, none.stats.transitions), (0, 0));
    assert_eq!(none.stats.stop, shm_core::planner::StopReason::Transitions);
    assert_eq!(none.fallback, Some(Fallback::NoSimulation));
    assert_eq!(none.action, p.safe_action(&p.initial_state(0)));
}
