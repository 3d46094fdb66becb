//! Tree reuse across real steps (`Agent::set_tree_reuse`) on standard RockSample, for both
//! planners: the next search starts from exactly the subtree of the real action and
//! observation, counts what it inherited apart from its own simulations, and never starts from
//! a tree that does not belong to the current belief (after a checkpoint load, or with reuse
//! off).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::Agent;
use shm_core::belief::ParticleBelief;
use shm_core::planner::arena::NodeId;
use shm_core::planner::search::Branching;
use shm_core::planner::{Budget, ContinuousBranching, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::Problem;
use shm_core::rng::rng_from_seed;
use shm_scenarios::rocksample::{inferred_of, RockSample, RsState, CHECK_BASE};

const N: usize = 8192;
const BELIEF: usize = 256;

type RsAgent<B, const PT: usize> = Agent<RockSample, B, ParticleBelief<RsState, BELIEF>, N, N, PT>;

/// Visits of the SHM child the real (action, observation) leads to, read from the tree of the
/// last decision: the branch of the observed ỹ.
fn shm_visits(agent: &RsAgent<ShmBranching, 0>, a: u8, o: u8) -> u32 {
    let t = agent.tree();
    let Some((edge, _)) = t.edges_of(NodeId::ROOT).find(|(_, e)| e.action == a) else {
        return 0;
    };
    let key = inferred_of(o).map_or(0, |k| k as u16);
    t.find_child(edge, key).map_or(0, |c| t.node(c).visits)
}

/// The same for POMCPOW: the node holding that observation.
fn pomcpow_visits(agent: &RsAgent<ContinuousBranching, N>, a: u8, o: u8) -> u32 {
    let t = agent.tree();
    let Some((edge, _)) = t.edges_of(NodeId::ROOT).find(|(_, e)| e.action == a) else {
        return 0;
    };
    t.children_of(edge)
        .find(|(id, _)| t.payload(*id).is_some_and(|x| *x == o))
        .map_or(0, |(_, n)| n.visits)
}

/// Runs `steps` real steps with reuse `on`, forcing a check of rock 0 first (so that a sensing
/// branch is reused), and returns for every step after the first (inherited, expected).
fn run<B: Branching<RockSample>, const PT: usize>(
    agent: &mut RsAgent<B, PT>,
    on: bool,
    visits: fn(&RsAgent<B, PT>, u8, u8) -> u32,
) -> Vec<(u32, u32)> {
    let p = RockSample::rs_7_8();
    let mut world = rng_from_seed(9);
    let mut truth = p.sample_initial(&mut world);
    agent
        .configure(SearchConfig::DEFAULT, Budget::new(400, 40))
        .unwrap();
    agent.set_tree_reuse(on);
    agent.start(3, BELIEF, |r| p.sample_initial(r)).unwrap();
    let mut out = Vec::new();
    let mut expected = None;
    for t in 0..8 {
        let d = agent.decide(&p, &mut NoTicks).unwrap();
        assert!(
            d.stats.simulations <= 400,
            "the budget counts only new simulations"
        );
        if let Some(e) = expected {
            out.push((d.stats.reused, e));
        } else {
            assert_eq!(d.stats.reused, 0, "the first search inherits nothing");
        }
        let a = if t == 0 { CHECK_BASE } else { d.action };
        let step = p.step(&truth, a, &mut world);
        let o = if p.is_sensing(a) {
            p.sample_observation(&step.state, a, &mut world)
        } else {
            p.null_observation()
        };
        expected = Some(visits(agent, a, o));
        agent.observe(&p, a, &o).unwrap();
        truth = step.state;
        if p.is_terminal(&truth) {
            break;
        }
    }
    out
}

#[test]
fn shm_reuse_inherits_exactly_the_observed_branch() {
    shm_tests::on_big_stack(|| {
        let mut agent: Box<RsAgent<ShmBranching, 0>> = Box::new(Agent::new(ShmBranching));
        let steps = run(&mut agent, true, shm_visits);
        assert!(!steps.is_empty());
        for (inherited, expected) in &steps {
            assert_eq!(inherited, expected);
        }
        assert!(
            steps.iter().any(|(i, _)| *i > 0),
            "nothing was reused: {steps:?}"
        );
    });
}

#[test]
fn pomcpow_reuse_inherits_exactly_the_observed_node() {
    shm_tests::on_big_stack(|| {
        let mut agent: Box<RsAgent<ContinuousBranching, N>> =
            Box::new(Agent::new(ContinuousBranching));
        let steps = run(&mut agent, true, pomcpow_visits);
        for (inherited, expected) in &steps {
            assert_eq!(inherited, expected);
        }
        assert!(
            steps.iter().any(|(i, _)| *i > 0),
            "nothing was reused: {steps:?}"
        );
    });
}

#[test]
fn without_reuse_every_search_starts_empty() {
    shm_tests::on_big_stack(|| {
        let mut agent: Box<RsAgent<ShmBranching, 0>> = Box::new(Agent::new(ShmBranching));
        for (inherited, _) in run(&mut agent, false, shm_visits) {
            assert_eq!(inherited, 0);
        }
    });
}

#[test]
fn a_loaded_checkpoint_starts_from_an_empty_tree() {
    shm_tests::on_big_stack(|| {
        let p = RockSample::rs_7_8();
        let mut agent: Box<RsAgent<ShmBranching, 0>> = Box::new(Agent::new(ShmBranching));
        agent
            .configure(SearchConfig::DEFAULT, Budget::new(300, 40))
            .unwrap();
        agent.set_tree_reuse(true);
        agent.start(5, BELIEF, |r| p.sample_initial(r)).unwrap();
        let d = agent.decide(&p, &mut NoTicks).unwrap();
        assert!(usize::from(d.action) < p.num_actions());
        // East, a move: its observation is the null one.
        agent.observe(&p, 2, &p.null_observation()).unwrap();
        let mut buf = vec![0u8; 64 * 1024];
        let len = agent.save(7, None, &mut buf).unwrap();
        agent.load(&p, 7, &buf[..len]).unwrap();
        assert!(agent.tree_reuse(), "loading keeps the setting");
        assert_eq!(agent.decide(&p, &mut NoTicks).unwrap().stats.reused, 0);
    });
}
