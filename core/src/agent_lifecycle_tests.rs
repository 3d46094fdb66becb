//! The agent's life cycle against hand-made scenarios: what each phase allows, the checks of
//! the action count and the safe action, the fallback for an illegal best action, tree reuse,
//! checked saves and the factored agent.

extern crate std;

use super::*;
use crate::agent::FactoredShmAgent;
use crate::planner::NoTicks;
use crate::test_problems::{Coins, Walk};
use std::string::ToString;

type W = ShmAgent<Walk, 16, 256, 256>;
type C = FactoredShmAgent<Coins, 2, 2, 256, 256>;

fn walk_agent(p: &Walk, sims: u32) -> std::boxed::Box<W> {
    let _ = p;
    let mut a = std::boxed::Box::new(W::new(ShmBranching));
    a.configure(SearchConfig::DEFAULT, Budget::new(sims, 6))
        .unwrap();
    a.start(1, 16, |_| 0).unwrap();
    a
}

#[test]
fn every_error_says_what_happened() {
    let all = [
        AgentError::NotConfigured,
        AgentError::NotStarted,
        AgentError::Corrupted(Corruption::Belief),
        AgentError::Config(ConfigError::NonFinite),
        AgentError::Belief(BeliefError::Empty),
        AgentError::Observation(ObservationError::NoSuchAction),
        AgentError::Checkpoint(CheckpointError::WrongTag),
        AgentError::BadProblem,
    ];
    let texts: std::vec::Vec<std::string::String> = all.iter().map(ToString::to_string).collect();
    for (i, t) in texts.iter().enumerate() {
        assert!(t.len() > 10, "{:?}: {t:?}", all[i]);
        assert!(!texts[..i].contains(t), "two errors read {t:?}");
    }
    assert!(texts[2].contains(&Corruption::Belief.to_string()));
    assert!(texts[6].contains(&CheckpointError::WrongTag.to_string()));
}

#[test]
fn the_phases_say_what_is_allowed() {
    let p = Walk::new(2);
    let mut a = std::boxed::Box::new(W::new(ShmBranching));
    assert!(!a.is_running());
    assert_eq!(a.start(1, 4, |_| 0), Err(AgentError::NotConfigured));
    assert_eq!(a.decide(&p, &mut NoTicks), Err(AgentError::NotStarted));
    a.configure(SearchConfig::DEFAULT, Budget::new(20, 6))
        .unwrap();
    assert!(!a.is_running());
    let mut buf = [0u8; 512];
    assert_eq!(a.save(1, None, &mut buf), Err(AgentError::NotStarted));
    assert_eq!(
        a.save_checked(&p, 1, None, &mut buf),
        Err(AgentError::NotStarted)
    );
    a.start(1, 4, |_| 0).unwrap();
    assert!(a.is_running());
    assert!(a.decide(&p, &mut NoTicks).is_ok());
}

#[test]
fn action_counts_from_one_to_max_actions_are_planned_and_others_refused() {
    let p = Walk::new(MAX_ACTIONS);
    let mut a = walk_agent(&p, 40);
    assert!(a.decide(&p, &mut NoTicks).unwrap().fallback.is_none());
    for na in [0, MAX_ACTIONS + 1] {
        p.na.set(na);
        assert_eq!(
            a.decide(&p, &mut NoTicks),
            Err(AgentError::BadProblem),
            "{na}"
        );
    }
    p.na.set(1);
    assert_eq!(a.decide(&p, &mut NoTicks).unwrap().action, 0);
    p.na.set(3);
    p.safe.set(3);
    assert_eq!(a.decide(&p, &mut NoTicks), Err(AgentError::BadProblem));
}

#[test]
fn a_best_action_illegal_where_the_agent_stands_falls_back_to_the_safe_action() {
    // The first particle (the representative) stands at 0, where only action 0 is legal; the
    // others at 16, where only action 1 is, and action 1 pays more.
    let p = Walk::new(2);
    p.split_legal.set(true);
    let mut a = std::boxed::Box::new(W::new(ShmBranching));
    a.configure(SearchConfig::DEFAULT, Budget::new(200, 6))
        .unwrap();
    let mut first = true;
    a.start(1, 16, |_| {
        if core::mem::replace(&mut first, false) {
            0
        } else {
            16
        }
    })
    .unwrap();
    let d = a.decide(&p, &mut NoTicks).unwrap();
    assert_eq!(d.fallback, Some(Fallback::IllegalAction));
    assert_eq!(d.action, 0);
    assert_eq!(d.q, 0.0);
    // With every particle at 0 the search's choice is legal and is kept.
    a.start(1, 16, |_| 0).unwrap();
    let d = a.decide(&p, &mut NoTicks).unwrap();
    assert_eq!((d.action, d.fallback), (0, None));
}

#[test]
fn changing_the_deadline_or_reuse_reseals_intact_control_data_but_launders_no_upset() {
    let p = Walk::new(3);
    let mut a = walk_agent(&p, 30);
    a.decide(&p, &mut NoTicks).unwrap();
    a.set_deadline(Some(u64::MAX));
    assert!(a.decide(&p, &mut NoTicks).is_ok());
    a.set_tree_reuse(true);
    assert!(a.tree_reuse());
    assert!(a.decide(&p, &mut NoTicks).is_ok());
    a.set_tree_reuse(false);
    assert!(!a.tree_reuse());
    // An upset of the budget before the change is still found after it.
    a.budget.max_simulations ^= 1 << 12;
    a.set_deadline(None);
    assert_eq!(
        a.decide(&p, &mut NoTicks),
        Err(AgentError::Corrupted(Corruption::Control))
    );
    let mut b = walk_agent(&p, 30);
    b.decide(&p, &mut NoTicks).unwrap();
    b.budget.max_depth ^= 1;
    b.set_tree_reuse(true);
    assert_eq!(
        b.decide(&p, &mut NoTicks),
        Err(AgentError::Corrupted(Corruption::Control))
    );
}

#[test]
fn reuse_continues_from_the_real_actions_child_and_only_then() {
    let p = Walk::new(3);
    let mut a = walk_agent(&p, 120);
    a.set_tree_reuse(true);
    let d = a.decide(&p, &mut NoTicks).unwrap();
    assert_eq!(d.stats.reused, 0);
    // Each action of the walk has a single child: the one the real step keeps.
    for a_real in [d.action, (d.action + 1) % 3] {
        let mut b = walk_agent(&p, 120);
        b.set_tree_reuse(true);
        b.decide(&p, &mut NoTicks).unwrap();
        let (edge, _) = b
            .tree()
            .edges_of(NodeId::ROOT)
            .find(|(_, e)| e.action == a_real)
            .unwrap();
        let (_, child) = b.tree().children_of(edge).next().unwrap();
        let kept = child.visits;
        assert!(kept > 0);
        b.observe(&p, a_real, &0).unwrap();
        let next = b.decide(&p, &mut NoTicks).unwrap();
        assert_eq!(next.stats.reused, kept, "after action {a_real}");
        // Without an observation between them, the next decision starts afresh.
        let again = b.decide(&p, &mut NoTicks).unwrap();
        assert_eq!(again.stats.reused, 0);
    }
    // Reuse off: never inherited.
    let mut c = walk_agent(&p, 120);
    let d = c.decide(&p, &mut NoTicks).unwrap();
    c.observe(&p, d.action, &0).unwrap();
    assert_eq!(c.decide(&p, &mut NoTicks).unwrap().stats.reused, 0);
}

#[test]
fn a_checked_save_writes_what_save_writes_and_refuses_a_damaged_belief() {
    let p = Walk::new(2);
    let mut a = walk_agent(&p, 20);
    let d = a.decide(&p, &mut NoTicks).unwrap();
    a.observe(&p, d.action, &0).unwrap();
    let (mut x, mut y) = ([0u8; 512], [0u8; 512]);
    let n = a.save(9, None, &mut x).unwrap();
    assert_eq!(a.save_checked(&p, 9, None, &mut y), Ok(n));
    assert_eq!(x[..n], y[..n]);
    // One particle changed behind the agent's back.
    let mut moved: std::vec::Vec<u8> = a.belief.states().to_vec();
    moved[3] ^= 1;
    let weights: std::vec::Vec<f32> = a.belief.weights().to_vec();
    a.belief.set_weighted(&moved, &weights).unwrap();
    let mut z = [0u8; 512];
    assert_eq!(
        a.save_checked(&p, 9, None, &mut z),
        Err(AgentError::Corrupted(Corruption::Belief))
    );
    assert!(z.iter().all(|&b| b == 0), "nothing written");
    // A changed generator is a control upset.
    let mut a = walk_agent(&p, 20);
    a.decide(&p, &mut NoTicks).unwrap();
    assert!(a.save_checked(&p, 9, None, &mut z).is_ok());
    let mut bytes = a.rng.to_bytes();
    bytes[0] ^= 1;
    a.rng = Rng::from_bytes(bytes).unwrap();
    assert_eq!(
        a.save_checked(&p, 9, None, &mut z),
        Err(AgentError::Corrupted(Corruption::Control))
    );
}

#[test]
fn the_factored_agent_runs_saves_and_resumes_exactly() {
    let p = Coins::new();
    let mut a = std::boxed::Box::new(C::new(ShmBranching));
    assert_eq!(a.start(&p, 5, 0), Err(AgentError::NotConfigured));
    assert!(!a.is_running());
    a.configure(SearchConfig::DEFAULT, Budget::new(300, 8))
        .unwrap();
    a.start(&p, 5, 0).unwrap();
    assert!(a.is_running());
    assert_eq!(a.belief().marginals(), &[[0.5, 0.5], [0.3, 0.7]]);
    a.decide(&p, &mut NoTicks).unwrap();
    a.observe(&p, 1, &1).unwrap();
    // Coin 0 read 1: 0.5·0.8 : 0.5·0.2; coin 1 unchanged.
    assert!((a.belief().probability(0, 1) - 0.8).abs() < 1e-6);
    assert_eq!(a.belief().marginals()[1], [0.3, 0.7]);
    let mut buf = [0u8; 256];
    let n = a.save_checked(&p, 4, None, &mut buf).unwrap();
    assert_eq!(a.save(4, None, &mut [0u8; 256]), Ok(n));
    let mut twin = std::boxed::Box::new(C::new(ShmBranching));
    twin.configure(SearchConfig::DEFAULT, Budget::new(300, 8))
        .unwrap();
    twin.load(&p, 4, &buf[..n]).unwrap();
    assert_eq!(twin.belief().marginals(), a.belief().marginals());
    assert_eq!(twin.steps(), 1);
    for step in 0..3 {
        let d = a.decide(&p, &mut NoTicks).unwrap();
        assert_eq!(d, twin.decide(&p, &mut NoTicks).unwrap(), "step {step}");
        let o = u8::from(step % 2 == 0);
        let o = if p.is_sensing(d.action) { o } else { 0 };
        assert_eq!(a.observe(&p, d.action, &o), twin.observe(&p, d.action, &o));
    }
}

#[test]
fn the_hierarchical_agent_starts_from_the_map_and_resumes_exactly() {
    type Hc = crate::agent::HierarchicalShmAgent<Coins, 2, 2, 2, 256, 256>;
    let p = Coins::new();
    let mut a = std::boxed::Box::new(Hc::new(ShmBranching));
    assert_eq!(a.start(&p, 5, 0), Err(AgentError::NotConfigured));
    assert!(!a.is_running());
    a.configure(SearchConfig::DEFAULT, Budget::new(300, 8))
        .unwrap();
    a.start(&p, 5, 0b100).unwrap();
    assert!(a.is_running());
    assert_eq!(a.steps(), 0);
    assert_eq!(a.hypothesis_posterior(), &[0.3, 0.7]);
    assert_eq!(a.belief().observable(), &0b100);
    a.decide(&p, &mut NoTicks).unwrap();
    a.observe(&p, 1, &1).unwrap();
    assert_ne!(a.hypothesis_posterior(), &[0.3, 0.7]);
    // Started again with another seed: back to the map, step 0.
    a.start(&p, 6, 0).unwrap();
    assert_eq!(a.hypothesis_posterior(), &[0.3, 0.7]);
    assert_eq!(a.steps(), 0);
    a.observe(&p, 2, &0).unwrap();
    let mut buf = [0u8; 256];
    let n = a.save_checked(&p, 4, None, &mut buf).unwrap();
    let mut twin = std::boxed::Box::new(Hc::new(ShmBranching));
    twin.configure(SearchConfig::DEFAULT, Budget::new(300, 8))
        .unwrap();
    twin.load(&p, 4, &buf[..n]).unwrap();
    assert_eq!(twin.hypothesis_posterior(), a.hypothesis_posterior());
    for step in 0..3 {
        let d = a.decide(&p, &mut NoTicks).unwrap();
        assert_eq!(d, twin.decide(&p, &mut NoTicks).unwrap(), "step {step}");
        let o = if p.is_sensing(d.action) { 1 } else { 0 };
        assert_eq!(a.observe(&p, d.action, &o), twin.observe(&p, d.action, &o));
    }
}

#[test]
fn a_deadline_already_passed_stops_the_search_before_its_first_simulation() {
    let p = Walk::new(3);
    let mut a = walk_agent(&p, 50);
    a.set_deadline(Some(0));
    assert_eq!(a.budget().deadline, Some(0));
    let d = a.decide(&p, &mut NoTicks).unwrap();
    assert_eq!(d.stats.stop, crate::planner::StopReason::Deadline);
    assert_eq!(d.stats.simulations, 0);
    assert_eq!(d.fallback, Some(Fallback::NoSimulation));
    a.set_deadline(None);
    assert_eq!(a.decide(&p, &mut NoTicks).unwrap().stats.simulations, 50);
}

#[test]
fn with_the_checks_off_an_upset_after_a_decision_goes_unseen_and_on_again_they_rearm() {
    let p = Walk::new(3);
    let mut a = walk_agent(&p, 20);
    a.set_integrity_checks(false);
    a.decide(&p, &mut NoTicks).unwrap();
    a.budget.max_depth ^= 1;
    assert!(
        a.decide(&p, &mut NoTicks).is_ok(),
        "off: nothing is checked"
    );
    // On again: the next operation seals what is there, and a later upset is found.
    a.set_integrity_checks(true);
    a.decide(&p, &mut NoTicks).unwrap();
    a.budget.max_depth ^= 1;
    assert_eq!(
        a.decide(&p, &mut NoTicks),
        Err(AgentError::Corrupted(Corruption::Control))
    );
}

#[test]
fn a_checked_save_right_after_the_start_compares_no_unarmed_seal() {
    // Started, never decided: the seals are not armed yet, and there is nothing to compare.
    let p = Walk::new(2);
    let a = walk_agent(&p, 20);
    let mut buf = [0u8; 512];
    let n = a.save(3, None, &mut [0u8; 512]).unwrap();
    assert_eq!(a.save_checked(&p, 3, None, &mut buf), Ok(n));
}

#[test]
fn steps_count_the_observations_and_a_loaded_mission_starts_without_a_tree() {
    let p = Walk::new(3);
    let mut a = walk_agent(&p, 60);
    assert_eq!(a.steps(), 0);
    a.set_tree_reuse(true);
    let d = a.decide(&p, &mut NoTicks).unwrap();
    let mut buf = [0u8; 512];
    let n = a.save(2, None, &mut buf).unwrap();
    a.observe(&p, d.action, &0).unwrap();
    assert_eq!(a.steps(), 1);
    // Loaded: the tree of the last decision is not the loaded belief's, so the next
    // observation keeps none of it and the decision after starts afresh.
    a.load(&p, 2, &buf[..n]).unwrap();
    assert_eq!(a.steps(), 0);
    a.observe(&p, d.action, &0).unwrap();
    assert_eq!(a.steps(), 1);
    assert_eq!(a.decide(&p, &mut NoTicks).unwrap().stats.reused, 0);
}
