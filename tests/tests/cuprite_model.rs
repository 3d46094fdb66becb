//! The shipped Cuprite model blob: it decodes and validates, a corrupted copy is refused, and a
//! short episode of the SHM agent on it is well behaved and deterministic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, ShmAgent};
use shm_core::codec::CodecError;
use shm_core::model::ModelError;
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::{Problem, MAX_INFERRED};
use shm_core::rng::rng_from_seed;
use shm_scenarios::cuprite::{
    Cuprite, CupriteError, CupriteModel, CupriteState, BUDGET, EPSILON, GOAL, NUM_CLASSES,
    NUM_LEVELS,
};

fn blob() -> Vec<u8> {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    std::fs::read(p).expect("data/cuprite/model.bin is shipped (regenerate with `shm-sim train`)")
}

#[test]
fn shipped_blob_decodes_and_is_validated() {
    let bytes = blob();
    let m = CupriteModel::from_blob(&bytes).unwrap();
    assert_eq!(m.classes().num_classes(), NUM_CLASSES);
    assert!(m.pca().dim() >= 2 && m.pca().dim() == m.classes().dim());
    assert_eq!(m.pca().raw_dim(), 224);
    for l in 0..NUM_LEVELS {
        for row in m.confusion(l) {
            assert!((row.iter().sum::<f32>() - 1.0).abs() < 1e-4);
        }
    }
    // Sensing at the rock is informative; far away it is not.
    assert!(m.confusion(0)[0][0] > 0.9);
    assert!(m.confusion(NUM_LEVELS - 1)[0][0] < 0.5);
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    assert_eq!(CupriteModel::from_blob(&bad), Err(CodecError::BadChecksum));
    assert_eq!(
        CupriteModel::from_blob(&bytes[..bytes.len() - 1]),
        Err(CodecError::Truncated)
    );
}

#[test]
fn in_place_construction_from_the_blob_equals_the_two_step_one() {
    let bytes = blob();
    let m = CupriteModel::from_blob(&bytes).unwrap();
    for seed in [0u64, 7, 12345] {
        let mut p = Cuprite::PLACEHOLDER;
        p.init_from_blob(&bytes, seed).unwrap();
        assert_eq!(p, Cuprite::new(&m, seed).unwrap(), "layout seed {seed}");
    }
    // Refusals: a flipped bit, a truncated blob, and a valid frame holding an invalid model
    // (a NaN in the projection, which this path checks without building it).
    let mut p = Cuprite::PLACEHOLDER;
    let mut bad = bytes.clone();
    bad[40] ^= 0x01;
    assert_eq!(
        p.init_from_blob(&bad, 7),
        Err(CupriteError::Blob(CodecError::BadChecksum))
    );
    assert!(p.init_from_blob(&bytes[..bytes.len() - 3], 7).is_err());
    assert_eq!(p, Cuprite::PLACEHOLDER);
    let mut wire = m.to_wire();
    wire.model.pca.mean[3] = f32::NAN;
    let mut buf = vec![0u8; bytes.len() + 64];
    let n = shm_core::codec::encode(shm_core::codec::BlobKind::Scenario, &wire, &mut buf).unwrap();
    assert_eq!(
        p.init_from_blob(&buf[..n], 7),
        Err(CupriteError::Blob(CodecError::Invalid(
            ModelError::NonFinite
        )))
    );
    assert_eq!(
        CupriteModel::from_blob(&buf[..n]),
        Err(CodecError::Invalid(ModelError::NonFinite))
    );
}

/// Runs `f` on a thread with a stack large enough to build the agent (its constructor
/// produces the value before it is boxed).
use shm_tests::on_big_stack as big_stack;

/// Runs a short episode of the SHM agent; returns the actions, the final state and the total
/// reward.
fn episode(seed: u64, sims: u32) -> (Vec<u8>, CupriteState, f32) {
    big_stack(move || episode_body(seed, sims))
}

/// The same world (seed) under a fixed policy that always plays `a`; returns the steps, the
/// final state and the total reward.
fn fixed_policy(seed: u64, a: u8) -> (usize, CupriteState, f32) {
    let model = CupriteModel::from_blob(&blob()).unwrap();
    let p = Cuprite::new(&model, seed).unwrap();
    let mut world = rng_from_seed(seed ^ 1);
    let mut s = p.sample_initial(&mut world);
    let (mut steps, mut total) = (0usize, 0.0f32);
    while !p.is_terminal(&s) && steps <= usize::from(BUDGET) {
        let st = p.step(&s, a, &mut world);
        total += st.reward;
        s = st.state;
        steps += 1;
    }
    (steps, s, total)
}

fn episode_body(seed: u64, sims: u32) -> (Vec<u8>, CupriteState, f32) {
    let model = CupriteModel::from_blob(&blob()).unwrap();
    let p = Cuprite::new(&model, seed).unwrap();
    let mut world = rng_from_seed(seed ^ 1);
    let truth = p.sample_initial(&mut world);
    let mut agent: Box<ShmAgent<Cuprite, 512, 8192, 16384>> = Box::new(Agent::new(ShmBranching));
    let cfg = SearchConfig {
        ucb_c: 5.0,
        epsilon: EPSILON,
        ..SearchConfig::DEFAULT
    };
    agent.configure(cfg, Budget::new(sims, 36)).unwrap();
    agent.start(seed ^ 2, 512, |r| p.sample_initial(r)).unwrap();
    let mut s = truth;
    let mut actions = Vec::new();
    let mut total = 0.0f32;
    while !p.is_terminal(&s) {
        let d = agent.decide(&p, &mut NoTicks).unwrap();
        assert_eq!(d.fallback, None, "the search produced no action: {d:?}");
        assert!(usize::from(d.action) < p.num_actions());
        assert!(d.q.is_finite());
        let st = p.step(&s, d.action, &mut world);
        let o = if p.is_sensing(d.action) {
            p.sample_observation(&st.state, d.action, &mut world)
        } else {
            p.null_observation()
        };
        assert_eq!(p.validate_observation(&o, d.action), Ok(()));
        assert!(p
            .observation_log_likelihood(&o, &st.state, d.action)
            .is_finite());
        let mut post = [0.0; MAX_INFERRED];
        p.inferred_posterior(&o, &st.state, d.action, &mut post);
        assert!((post.iter().sum::<f32>() - 1.0).abs() < 1e-4);
        agent.observe(&p, d.action, &o).unwrap();
        actions.push(d.action);
        total += st.reward;
        s = st.state;
    }
    (actions, s, total)
}

/// Reaching the goal is the budget shield's guarantee for any policy (the first test), so the
/// planner's episode must also earn more than the policy that only walks (the second).
#[test]
fn short_episode_reaches_the_goal_within_budget() {
    // The shield: a policy that always walks away (north, then west) still ends at the goal
    // within the budget.
    for a in [0u8, 3] {
        let (steps, s, _) = fixed_policy(3, a);
        assert!(s.done && s.rover == GOAL, "action {a}: {s:?}");
        assert!(steps <= usize::from(BUDGET), "action {a}: {steps} steps");
    }
    // The planner: within the budget, it earns more than the walk-away policies, which sense
    // nothing and collect only the goal reward less the step costs.
    let (actions, s, total) = episode(3, 150);
    assert!(s.done && s.rover == GOAL);
    assert!(actions.len() <= usize::from(BUDGET));
    for a in [0u8, 3] {
        let (_, _, walk) = fixed_policy(3, a);
        assert!(total > walk, "planner {total} against always-{a} {walk}");
    }
}

#[test]
fn episodes_are_deterministic() {
    assert_eq!(episode(5, 100), episode(5, 100));
}

proptest::proptest! {
    /// The detection reward's bookkeeping on the shipped model, for any resolved value and
    /// level: a reading never lowers what is resolved, never pays more than κ of what is left
    /// (plus one storage step), pays exactly what it stores, and a run of readings pays in
    /// total exactly the resolved value it ends at.
    #[test]
    fn readings_resolve_monotonically_and_pay_what_they_store(
        r in 0u8..=255,
        levels in proptest::collection::vec(0usize..(NUM_LEVELS + 3), 1..40),
    ) {
        let model = CupriteModel::from_blob(&blob()).unwrap();
        let p = Cuprite::new(&model, 7).unwrap();
        let mut now = r;
        let mut paid = 0.0f32;
        for &l in &levels {
            let (after, gain) = p.resolve(now, l);
            proptest::prop_assert!(after >= now);
            let left = 1.0 - f32::from(now) / 255.0;
            proptest::prop_assert!(gain <= left * p.quality(l) + 1.0 / 255.0 + 1e-6);
            proptest::prop_assert!((gain - f32::from(after - now) / 255.0).abs() < 1e-7);
            paid += gain;
            now = after;
        }
        proptest::prop_assert!((paid - f32::from(now - r) / 255.0).abs() < 1e-4);
        proptest::prop_assert!(paid <= 1.0 + 1e-4);
    }
}
