//! One planning step on extended RockSample 15 × 15, 15 rocks, 50-dimensional observations, for
//! both planners at the study's default budget (1000 simulations, horizon 40, 2000 belief particles,
//! the core's default search constants).
//!
//! Two beliefs are timed: the start of an episode (uniform over the 2¹⁵ rock qualities), and a
//! belief after the rover has moved three cells east and sensed three rocks, which is closer to a
//! typical mid-episode step.
//!
//! Run with `cargo bench -p host-sim --bench ext_rocksample_step`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use shm_core::belief::ParticleBelief;
use shm_core::planner::{
    plan, Budget, ContinuousBranching, NoTicks, PomcpowTree, SearchConfig, ShmBranching, ShmTree,
};
use shm_core::problem::Problem;
use shm_core::rng::rng_from_seed;
use shm_core::scenario::ext_rocksample::{ExtRockSample, ExtRsState, MapId, SensorParams};

const D: usize = 50;
type P = ExtRockSample<D>;
const NODES: usize = 1 << 16;
const EDGES: usize = 1 << 17;
const PARTICLES: usize = 1 << 18;
const BELIEF: usize = 2000;

type Shm = ShmTree<ExtRsState, NODES, EDGES>;
type Pom = PomcpowTree<ExtRsState, [f32; D], NODES, EDGES, PARTICLES>;
type Belief = ParticleBelief<ExtRsState, BELIEF>;

/// Builds large storage on a thread with a big stack (the constructors are `const fn` values).
fn on_big_stack<T: Send + 'static>(f: fn() -> T) -> T {
    match std::thread::Builder::new().stack_size(1 << 30).spawn(f) {
        Ok(h) => h.join().unwrap_or_else(|_| std::process::exit(2)),
        Err(_) => std::process::exit(2),
    }
}

fn beliefs(p: &P) -> [(&'static str, Box<Belief>); 2] {
    let mut start = on_big_stack(|| Box::new(Belief::new()));
    let mut rng = rng_from_seed(11);
    if start
        .fill_with(BELIEF, &mut rng, |g| p.sample_initial(g))
        .is_err()
    {
        std::process::exit(2);
    }
    let mut mid = start.clone();
    let truth = p.sample_initial(&mut rng_from_seed(12));
    let mut world = rng_from_seed(13);
    let mut s = truth;
    for a in [2u8, 2, 2, 5, 6, 7] {
        s = p.step(&s, a, &mut world).state;
        let o = if p.is_sensing(a) {
            p.sample_observation(&s, a, &mut world)
        } else {
            p.null_observation()
        };
        if mid.update(p, a, &o, &mut rng).is_err() {
            std::process::exit(2);
        }
    }
    [("start", start), ("mid", mid)]
}

fn bench(c: &mut Criterion) {
    let Ok(p) = P::map(MapId::M15x15, SensorParams::DEFAULT) else {
        std::process::exit(2);
    };
    let cfg = SearchConfig::DEFAULT;
    let budget = Budget::new(1000, 40);
    let mut shm = on_big_stack(|| Box::new(Shm::new()));
    let mut pom = on_big_stack(|| Box::new(Pom::new()));
    let mut group = c.benchmark_group("ext_rocksample_15x15_50D_step");
    group.sample_size(30);
    for (name, b) in beliefs(&p) {
        let mut seed = 0u64;
        group.bench_function(format!("shm/{name}"), |bn| {
            bn.iter_batched(
                || {
                    seed += 1;
                    rng_from_seed(seed)
                },
                |mut rng| {
                    plan(
                        &p,
                        &ShmBranching,
                        &mut *shm,
                        &b,
                        &cfg,
                        &budget,
                        &mut rng,
                        &mut NoTicks,
                    )
                },
                BatchSize::SmallInput,
            )
        });
        let mut seed = 0u64;
        group.bench_function(format!("pomcpow/{name}"), |bn| {
            bn.iter_batched(
                || {
                    seed += 1;
                    rng_from_seed(seed)
                },
                |mut rng| {
                    plan(
                        &p,
                        &ContinuousBranching,
                        &mut *pom,
                        &b,
                        &cfg,
                        &budget,
                        &mut rng,
                        &mut NoTicks,
                    )
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
