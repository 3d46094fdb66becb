//! Extended RockSample end to end: short episodes of both planners on the 7 × 7 map with 10- and
//! 50-dimensional observations, deterministic for a seed, legal, within budget, and better than
//! acting at random; the execution belief follows the sensed rock. Every decision is the
//! agent's (`Agent::decide`), every belief update its `Agent::observe`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, PomcpowAgent, ShmAgent};
use shm_core::belief::ParticleBelief;
use shm_core::planner::search::Branching;
use shm_core::planner::{Budget, ContinuousBranching, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{below, rng_from_seed};
use shm_scenarios::ext_rocksample::{ExtRockSample, ExtRsState, MapId, SensorParams, SENSE_BASE};

const N: usize = 8192;
const PT: usize = 16384;
const BELIEF: usize = 512;

/// An agent of 512 particles on extended RockSample with a tree of `N` nodes, `N` edges and
/// `P` particles.
type ExtAgent<const D: usize, B, const P: usize> =
    Agent<ExtRockSample<D>, B, ParticleBelief<ExtRsState, BELIEF>, N, N, P>;

/// One episode of at most `steps` steps; `plan = false` is the random policy (drawing from the
/// agent's generator). Returns the discounted return and the actions.
fn episode<const D: usize, B: Branching<ExtRockSample<D>>, const P: usize>(
    agent: &mut ExtAgent<D, B, P>,
    plan: bool,
    seed: u64,
    sims: u32,
    steps: usize,
) -> (f32, Vec<Action>) {
    let p = ExtRockSample::<D>::map(MapId::M7x7, SensorParams::DEFAULT).unwrap();
    let mut world = rng_from_seed(seed);
    let mut truth = p.sample_initial(&mut world);
    agent
        .configure(SearchConfig::DEFAULT, Budget::new(sims, 30))
        .unwrap();
    agent
        .start(seed ^ 0xA5A5, BELIEF, |r| p.sample_initial(r))
        .unwrap();
    let (mut g, mut disc) = (0.0f32, 1.0f32);
    let mut actions = Vec::new();
    for _ in 0..steps {
        if p.is_terminal(&truth) {
            break;
        }
        let a = if plan {
            // The planner only picks actions the observable state allows.
            let legal = p.legal_actions(&agent.belief().states()[0]);
            let d = agent.decide(&p, &mut NoTicks).unwrap();
            assert_eq!(d.fallback, None, "the search produced no action: {d:?}");
            assert!(d.stats.simulations <= sims);
            assert!(d.stats.nodes as usize <= N);
            assert!(legal & (1 << d.action) != 0, "illegal action {}", d.action);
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
        p.validate_observation(&o, a).unwrap();
        agent.observe(&p, a, &o).unwrap();
        truth = step.state;
        // Every particle agrees with the truth on everything observable.
        for s in agent.belief().states() {
            assert_eq!(s.rover, truth.rover);
            assert_eq!(s.sampled, truth.sampled);
            assert_eq!(s.exited, truth.exited);
        }
        actions.push(a);
    }
    (g, actions)
}

fn big_stack(f: fn()) {
    shm_tests::on_big_stack(f);
}

/// The SHM agent (its tree stores no particles).
fn shm_agent<const D: usize>() -> Box<ShmAgent<ExtRockSample<D>, BELIEF, N, N>> {
    Box::new(Agent::new(ShmBranching))
}

/// The POMCPOW agent, with `PT` tree particles.
fn pom_agent<const D: usize>() -> Box<PomcpowAgent<ExtRockSample<D>, BELIEF, N, N, PT>> {
    Box::new(Agent::new(ContinuousBranching))
}

#[test]
fn same_seed_same_actions_for_both_planners() {
    big_stack(same_seed_same_actions_for_both_planners_body);
}

fn same_seed_same_actions_for_both_planners_body() {
    let mut t = shm_agent::<10>();
    let a = episode(&mut *t, true, 3, 200, 12);
    let b = episode(&mut *t, true, 3, 200, 12);
    assert_eq!(a, b);
    let mut u = pom_agent::<10>();
    let c = episode(&mut *u, true, 3, 200, 12);
    let d = episode(&mut *u, true, 3, 200, 12);
    assert_eq!(c, d);
    assert!(!a.1.is_empty() && !c.1.is_empty());
    // A different seed gives a different episode.
    let e = episode(&mut *t, true, 4, 200, 12);
    assert_ne!(a, e);
}

#[test]
fn fifty_dimensions_run_and_beat_random() {
    big_stack(fifty_dimensions_run_and_beat_random_body);
}

fn fifty_dimensions_run_and_beat_random_body() {
    let mut t = shm_agent::<50>();
    let mut u = pom_agent::<50>();
    let (mut shm, mut pom, mut rnd) = (0.0f32, 0.0f32, 0.0f32);
    let n = 4;
    for seed in 0..n {
        shm += episode(&mut *t, true, seed, 300, 40).0;
        pom += episode(&mut *u, true, seed, 300, 40).0;
        rnd += episode(&mut *t, false, seed, 0, 40).0;
    }
    let (shm, pom, rnd) = (shm / n as f32, pom / n as f32, rnd / n as f32);
    assert!(shm > rnd + 3.0, "SHM {shm} vs random {rnd}");
    assert!(pom > rnd + 3.0, "POMCPOW {pom} vs random {rnd}");
}

#[test]
fn sensing_at_the_rock_settles_the_belief() {
    big_stack(sensing_at_the_rock_settles_the_belief_body);
}

fn sensing_at_the_rock_settles_the_belief_body() {
    let p = ExtRockSample::<30>::map(MapId::M5x5, SensorParams::DEFAULT).unwrap();
    let mut world = rng_from_seed(21);
    // No decision is taken here, so the agent's tree can be the smallest.
    let mut agent: Box<ShmAgent<ExtRockSample<30>, BELIEF, 1, 1>> =
        Box::new(Agent::new(ShmBranching));
    agent
        .configure(SearchConfig::DEFAULT, Budget::new(0, 0))
        .unwrap();
    let truth = p.initial_state(0b0101);
    agent.start(22, BELIEF, |r| p.sample_initial(r)).unwrap();
    // Walk to rock 0 through the belief (moves are deterministic), then sense it there.
    let target = p.layout().cell(0).unwrap();
    let mut s = truth;
    while s.rover != target {
        let a = if s.rover.x < target.x {
            2
        } else if s.rover.x > target.x {
            3
        } else if s.rover.y < target.y {
            0
        } else {
            1
        };
        s = p.step(&s, a, &mut world).state;
        agent.observe(&p, a, &p.null_observation()).unwrap();
    }
    let o = p.sample_observation(&s, SENSE_BASE, &mut world);
    agent.observe(&p, SENSE_BASE, &o).unwrap();
    let b = agent.belief();
    let p_good = b.expectation(|x| f32::from(u8::from(x.is_good(0))));
    assert!(p_good > 0.999, "belief that rock 0 is good: {p_good}");
    // The record agrees, and rock 1 (never sensed) is still uncertain.
    assert!(b.states()[0].log_odds(0) > 10.0);
    let p1 = b.expectation(|x| f32::from(u8::from(x.is_good(1))));
    assert!(p1 > 0.3 && p1 < 0.7, "rock 1: {p1}");
}
