//! Benchmarks of the core kernels: one SHM planning step (`Agent::decide`) on RS(7,8) at 1000
//! and at 10 000 simulations (the raw search speed in simulations per second is the simulation
//! count over the step time), and at 8 000 with the tree's preferred actions, re-rooting that step's tree at the most visited grandchild in place
//! (`reroot/in_place_*`, `Tree::reroot`) and into a second arena (`reroot/into_*`,
//! `Tree::reroot_into`), and the low-rank Gaussian
//! log-density at d = 50, r = 5, and one rollout of the default policy from the start
//! (`rollout_rs78_start_60steps`).
//!
//! `cargo bench -p shm-scenarios --bench kernels`
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use criterion::{criterion_group, BatchSize, Criterion};
use shm_core::agent::{Agent, ShmAgent};
use shm_core::model::gaussian::LowRankGaussian;
use shm_core::planner::arena::NodeId;
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::rng::{rng_from_seed, standard_normal};
use shm_scenarios::rocksample::{RockSample, TreePrior};
use std::hint::black_box;

/// An SHM agent for RS(7,8) with `sims` simulations per step and horizon 60, started from a
/// 1000-particle belief (agent seed 1), in an arena of `N` nodes and `E` edges.
fn rs78_agent<const N: usize, const E: usize>(
    p: &RockSample,
    sims: u32,
) -> Box<ShmAgent<RockSample, 1000, N, E>> {
    let mut agent: Box<ShmAgent<RockSample, 1000, N, E>> = Box::new(Agent::new(ShmBranching));
    agent
        .configure(SearchConfig::DEFAULT, Budget::new(sims, 60))
        .unwrap();
    agent.start(1, 1000, |r| p.sample_initial(r)).unwrap();
    agent
}

fn planning_step(c: &mut Criterion) {
    let p = RockSample::rs_7_8();
    for sims in [1000u32, 10_000] {
        let mut agent = rs78_agent::<131072, 262144>(&p, sims);
        // Deciding does not change the belief: every iteration searches from the same one,
        // each with the generator where the previous search left it.
        c.bench_function(&format!("shm_plan_step_rs78_{sims}sims"), |b| {
            b.iter(|| {
                let d = agent.decide(&p, &mut NoTicks).unwrap();
                black_box(d.action)
            })
        });
    }
}

/// The same step with the tree's preferred actions (`--tree-prior 0,0,16,x`, the frontier's
/// prior), at the budget the planning-quality issue's 20 ms target is about. (A function of
/// its own: in one frame with the two above, the agents overflow the bench's stack.)
fn planning_step_prior(c: &mut Criterion) {
    let mut q = RockSample::rs_7_8();
    let prior = TreePrior {
        visits: 0.0,
        value: 0.0,
        exclusive: true,
        unprune_at: u32::MAX,
        sure: 16,
    };
    assert!(q.set_tree_prior(Some(prior)));
    let mut agent = rs78_agent::<131072, 262144>(&q, 8000);
    c.bench_function("shm_plan_step_rs78_prior_8000sims", |b| {
        b.iter(|| {
            let d = agent.decide(&q, &mut NoTicks).unwrap();
            black_box(d.action)
        })
    });
}

/// The two ways to keep the subtree of the real action and observation (docs/design.md,
/// "Between real steps"), on the tree of one RS(7,8) step: the most visited child of the most
/// visited root edge stands for the matching branch.
fn reroot(c: &mut Criterion) {
    let p = RockSample::rs_7_8();
    let mut g = c.benchmark_group("reroot");
    // The in-place variant needs a fresh copy of the tree per iteration (untimed, but it is
    // what the wall time goes to): few samples, and an arena just large enough for the step.
    g.sample_size(20);
    for sims in [1000u32, 10_000] {
        let mut agent = rs78_agent::<16384, 65536>(&p, sims);
        let d = agent.decide(&p, &mut NoTicks).unwrap();
        assert_eq!(
            d.stats.arena_full, 0,
            "the arena must hold the whole step's tree"
        );
        let tree = agent.tree();
        let edge = tree
            .edges_of(NodeId::ROOT)
            .max_by_key(|(_, e)| e.visits)
            .unwrap()
            .0;
        let child = tree
            .children_of(edge)
            .max_by_key(|(_, n)| n.visits)
            .unwrap()
            .0;
        let mut dst = Box::new(tree.clone());
        let kept = tree.reroot_into(child, &mut dst).unwrap();
        eprintln!(
            "reroot after {sims} simulations: tree {} nodes, kept {} nodes, {} edges",
            tree.nodes_used(),
            kept.nodes,
            kept.edges
        );
        g.bench_function(format!("in_place_rs78_{sims}sims"), |b| {
            b.iter_batched(
                || Box::new(tree.clone()),
                |mut t| black_box(t.reroot(child).unwrap().nodes),
                BatchSize::LargeInput,
            )
        });
        g.bench_function(format!("into_rs78_{sims}sims"), |b| {
            b.iter(|| black_box(tree.reroot_into(child, &mut dst).unwrap().nodes))
        });
    }
    g.finish();
}

fn log_density(c: &mut Criterion) {
    const D: usize = 50;
    const R: usize = 5;
    let mut rng = rng_from_seed(2);
    let mean: Vec<f32> = (0..D).map(|_| standard_normal(&mut rng)).collect();
    let diag: Vec<f32> = (0..D).map(|i| 0.5 + (i % 7) as f32 * 0.1).collect();
    let factor: Vec<f32> = (0..D * R)
        .map(|_| 0.3 * standard_normal(&mut rng))
        .collect();
    let g: LowRankGaussian<D, R> = LowRankGaussian::new(&mean, &diag, &factor, R).unwrap();
    let mut x = [0.0f32; D];
    for v in x.iter_mut() {
        *v = standard_normal(&mut rng);
    }
    c.bench_function("lowrank_log_density_d50_r5", |b| {
        b.iter(|| black_box(g.log_density(black_box(&x))))
    });
}

/// One default-policy rollout of 60 steps from a random RS(7,8) start state (the rollouts a
/// planning step from the start spends about half its time in), the generator carried on.
fn rollout(c: &mut Criterion) {
    use shm_core::problem::Problem;
    let p = RockSample::rs_7_8();
    let mut rng = rng_from_seed(3);
    let starts: Vec<_> = (0..64).map(|_| p.sample_initial(&mut rng)).collect();
    let mut k = 0usize;
    c.bench_function("rollout_rs78_start_60steps", |b| {
        b.iter(|| {
            k = (k + 1) % starts.len();
            black_box(p.rollout(black_box(&starts[k]), 60, &mut rng))
        })
    });
}

criterion_group!(
    benches,
    rollout,
    planning_step,
    planning_step_prior,
    reroot,
    log_density
);

/// `criterion_main!`'s body on a thread with a big stack: the agents' arenas are built by
/// value (`Agent::new` is a `const fn`) before they are boxed, and overflow the main thread's
/// 8 MiB.
fn main() {
    let run = || {
        benches();
        Criterion::default().configure_from_args().final_summary();
    };
    match std::thread::Builder::new().stack_size(1 << 30).spawn(run) {
        Ok(h) => {
            if h.join().is_err() {
                std::process::exit(101);
            }
        }
        Err(_) => std::process::exit(2),
    }
}
