//! One planning step on extended RockSample 15 × 15, 15 rocks, 50-dimensional observations, for
//! both planners at the study's default budget (1000 simulations, horizon 40, 2000 belief particles,
//! the core's default search constants).
//!
//! Each step is `Agent::decide` (the generator advances from one iteration to the next, so every
//! iteration plans a fresh search of the same belief). Two beliefs are timed: the start of an episode (uniform over the 2¹⁵ rock qualities), and a
//! belief after the rover has moved three cells east and sensed three rocks, which is closer to a
//! typical mid-episode step.
//!
//! Run with `cargo bench -p host-sim --bench ext_rocksample_step`.

use criterion::{criterion_group, criterion_main, Criterion};
use shm_core::agent::{Agent, PomcpowAgent, ShmAgent};
use shm_core::belief::ParticleBelief;
use shm_core::planner::search::Branching;
use shm_core::planner::{Budget, ContinuousBranching, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::Problem;
use shm_core::rng::rng_from_seed;
use shm_scenarios::ext_rocksample::{ExtRockSample, ExtRsState, MapId, SensorParams};

const D: usize = 50;
type P = ExtRockSample<D>;
const NODES: usize = 1 << 16;
const EDGES: usize = 1 << 17;
const PARTICLES: usize = 1 << 18;
const BELIEF: usize = 2000;

type Shm = ShmAgent<P, BELIEF, NODES, EDGES>;
type Pom = PomcpowAgent<P, BELIEF, NODES, EDGES, PARTICLES>;

/// Builds large storage on a thread with a big stack (the constructors are `const fn` values).
fn on_big_stack<T: Send + 'static>(f: fn() -> T) -> T {
    match std::thread::Builder::new().stack_size(1 << 30).spawn(f) {
        Ok(h) => h.join().unwrap_or_else(|_| std::process::exit(2)),
        Err(_) => std::process::exit(2),
    }
}

/// Configures and starts `agent` (belief seed 11), and for the "mid" belief moves it three
/// cells east and senses three rocks (world seeds 12 and 13).
fn prepare<B: Branching<P>, const PT: usize>(
    p: &P,
    agent: &mut Agent<P, B, ParticleBelief<ExtRsState, BELIEF>, NODES, EDGES, PT>,
    mid: bool,
) {
    let started = agent
        .configure(SearchConfig::DEFAULT, Budget::new(1000, 40))
        .and_then(|()| agent.start(11, BELIEF, |g| p.sample_initial(g)));
    if started.is_err() {
        std::process::exit(2);
    }
    if !mid {
        return;
    }
    let mut s = p.sample_initial(&mut rng_from_seed(12));
    let mut world = rng_from_seed(13);
    for a in [2u8, 2, 2, 5, 6, 7] {
        s = p.step(&s, a, &mut world).state;
        let o = if p.is_sensing(a) {
            p.sample_observation(&s, a, &mut world)
        } else {
            p.null_observation()
        };
        if agent.observe(p, a, &o).is_err() {
            std::process::exit(2);
        }
    }
}

fn bench(c: &mut Criterion) {
    let Ok(p) = P::map(MapId::M15x15, SensorParams::DEFAULT) else {
        std::process::exit(2);
    };
    let mut group = c.benchmark_group("ext_rocksample_15x15_50D_step");
    group.sample_size(30);
    for (name, mid) in [("start", false), ("mid", true)] {
        let mut shm = on_big_stack(|| Box::new(Shm::new(ShmBranching)));
        prepare(&p, &mut *shm, mid);
        group.bench_function(format!("shm/{name}"), |bn| {
            bn.iter(|| shm.decide(&p, &mut NoTicks))
        });
        drop(shm);
        let mut pom = on_big_stack(|| Box::new(Pom::new(ContinuousBranching)));
        prepare(&p, &mut *pom, mid);
        group.bench_function(format!("pomcpow/{name}"), |bn| {
            bn.iter(|| pom.decide(&p, &mut NoTicks))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
