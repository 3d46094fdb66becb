//! The planners on standard RockSample: far ahead of a random policy, deterministic for a seed,
//! and within their budget.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::belief::ParticleBelief;
use shm_core::planner::arena::Tree;
use shm_core::planner::search::Branching;
use shm_core::planner::{plan, Budget, ContinuousBranching, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{below, rng_from_seed, Rng};
use shm_core::scenario::rocksample::{RockSample, RsState};

const N: usize = 8192;

/// One episode; `planner = None` is the random policy. Returns (discounted return, actions).
fn episode<B: Branching<RockSample>, const PT: usize>(
    planner: Option<&B>,
    tree: &mut Tree<RsState, B::Payload, N, N, PT>,
    seed: u64,
    sims: u32,
) -> (f32, Vec<Action>) {
    let p = RockSample::rs_7_8();
    let mut world = rng_from_seed(seed);
    let mut agent = rng_from_seed(seed ^ 0xA5A5);
    let mut truth = p.sample_initial(&mut world);
    let mut b: Box<ParticleBelief<RsState, 512>> = Box::default();
    b.fill_with(512, &mut agent, |r| p.sample_initial(r))
        .unwrap();
    let (mut g, mut disc) = (0.0f32, 1.0f32);
    let mut actions = Vec::new();
    for _ in 0..80 {
        if p.is_terminal(&truth) {
            break;
        }
        let a = match planner {
            Some(br) => {
                let d = plan(
                    &p,
                    br,
                    tree,
                    &b,
                    &SearchConfig::DEFAULT,
                    &Budget::new(sims, 40),
                    &mut agent,
                    &mut NoTicks,
                )
                .unwrap();
                assert!(d.stats.simulations <= sims);
                assert!(d.stats.nodes as usize <= N);
                d.action
            }
            None => below(&mut agent, p.num_actions()) as Action,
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
        b.update(&p, a, &o, &mut agent).unwrap();
        truth = step.state;
        actions.push(a);
    }
    (g, actions)
}

fn mean(xs: &[f32]) -> f32 {
    xs.iter().sum::<f32>() / xs.len() as f32
}

#[test]
fn shm_planner_is_far_ahead_of_random() {
    let mut tree: Box<Tree<RsState, (), N, N, 0>> = Box::default();
    let shm: Vec<f32> = (0..12)
        .map(|s| episode(Some(&ShmBranching), &mut tree, s, 400).0)
        .collect();
    let rnd: Vec<f32> = (0..12)
        .map(|s| episode(None::<&ShmBranching>, &mut tree, s, 0).0)
        .collect();
    let (ms, mr) = (mean(&shm), mean(&rnd));
    assert!(ms > mr + 8.0, "SHM {ms} vs random {mr}");
    assert!(ms > 10.0, "SHM {ms}");
}

#[test]
fn pomcpow_is_far_ahead_of_random() {
    let mut tree: Box<Tree<RsState, u8, N, N, N>> = Box::default();
    let pc: Vec<f32> = (0..12)
        .map(|s| episode(Some(&ContinuousBranching), &mut tree, s, 400).0)
        .collect();
    let rnd: Vec<f32> = (0..12)
        .map(|s| episode(None::<&ContinuousBranching>, &mut tree, s, 0).0)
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
    let mut t1: Box<Tree<RsState, (), N, N, 0>> = Box::default();
    let mut t2: Box<Tree<RsState, (), N, N, 0>> = Box::default();
    for seed in 0..4 {
        let a = episode(Some(&ShmBranching), &mut t1, seed, 200);
        let b = episode(Some(&ShmBranching), &mut t2, seed, 200);
        assert_eq!(a.1, b.1);
        assert_eq!(a.0.to_bits(), b.0.to_bits());
    }
    let a = episode(Some(&ShmBranching), &mut t1, 1, 200);
    let c = episode(Some(&ShmBranching), &mut t1, 2, 200);
    assert_ne!(a.1, c.1, "different seeds should differ");
}

/// 16 particles drawn from the initial-state distribution.
fn initial_belief(p: &RockSample, rng: &mut Rng) -> ParticleBelief<RsState, 16> {
    let mut b = ParticleBelief::new();
    b.fill_with(16, rng, |r| p.sample_initial(r)).unwrap();
    b
}

#[test]
fn tiny_arena_and_zero_budget_still_give_legal_actions() {
    let p = RockSample::rs_7_8();
    let mut rng = rng_from_seed(4);
    let b = initial_belief(&p, &mut rng);
    let mut tiny: Tree<RsState, (), 2, 1, 1> = Tree::new();
    for sims in [0, 1, 50] {
        let d = plan(
            &p,
            &ShmBranching,
            &mut tiny,
            &b,
            &SearchConfig::DEFAULT,
            &Budget::new(sims, 30),
            &mut rng,
            &mut NoTicks,
        )
        .unwrap();
        assert!(usize::from(d.action) < p.num_actions());
        assert!(d.stats.nodes <= 2 && d.stats.edges <= 1);
        if sims == 50 {
            assert!(d.stats.arena_full > 0, "a full arena must be reported");
        }
    }
}

#[test]
fn deadline_stops_the_search() {
    struct Counter(u64);
    impl shm_core::planner::Ticks for Counter {
        fn now(&mut self) -> u64 {
            self.0 += 1;
            self.0
        }
    }
    let p = RockSample::rs_7_8();
    let mut rng = rng_from_seed(8);
    let b = initial_belief(&p, &mut rng);
    let mut tree: Box<Tree<RsState, (), N, N, 0>> = Box::default();
    let budget = Budget {
        deadline: Some(10),
        ..Budget::new(10_000, 30)
    };
    let d = plan(
        &p,
        &ShmBranching,
        &mut *tree,
        &b,
        &SearchConfig::DEFAULT,
        &budget,
        &mut rng,
        &mut Counter(0),
    )
    .unwrap();
    assert_eq!(d.stats.simulations, 9);
    assert_eq!(d.stats.stop, shm_core::planner::StopReason::Deadline);
}

/// A transition cap bounds a step's work whatever the horizon: a deep and a shallow search
/// under the same cap each stay within it, the deep one by running fewer simulations, and a
/// cap that no simulation can fit leaves the search empty (the fallback action).
#[test]
fn transition_cap_bounds_the_work() {
    let p = RockSample::rs_7_8();
    let mut rng = rng_from_seed(9);
    let b = initial_belief(&p, &mut rng);
    let mut tree: Box<Tree<RsState, (), N, N, 0>> = Box::default();
    let mut run = |budget: Budget| {
        plan(
            &p,
            &ShmBranching,
            &mut *tree,
            &b,
            &SearchConfig::DEFAULT,
            &budget,
            &mut rng_from_seed(10),
            &mut shm_core::planner::NoTicks,
        )
        .unwrap()
        .stats
    };
    let free = run(Budget::new(200, 40));
    assert_eq!(free.simulations, 200);
    assert!(free.transitions > 2000, "{free:?}");
    let cap = 2000;
    let deep = run(Budget {
        max_transitions: cap,
        ..Budget::new(200, 40)
    });
    let shallow = run(Budget {
        max_transitions: cap,
        ..Budget::new(200, 5)
    });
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
    assert_eq!((none.simulations, none.transitions), (0, 0));
    assert_eq!(none.stop, shm_core::planner::StopReason::Transitions);
}
