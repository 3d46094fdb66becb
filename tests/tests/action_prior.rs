//! `Problem::action_prior` in the search: an exclusive prior keeps the tree to the preferred
//! actions until its un-pruning visit count, pseudo-visits steer the descent but not the action chosen at the root, and no
//! prior is the plain UCB1.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use rand_core::RngCore;
use shm_core::agent::{Agent, ShmAgent};
use shm_core::planner::arena::NodeId;
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::{Action, ActionPrior, ObservationError, Problem, Step, MAX_INFERRED};

/// One decision: action a ends the episode with reward `REWARD[a]`.
struct Bandit {
    prior: ActionPrior,
}

const REWARD: [f32; 3] = [1.0, 0.5, 0.0];

impl Problem for Bandit {
    type State = u8;
    type Obs = u8;
    fn num_actions(&self) -> usize {
        3
    }
    fn discount(&self) -> f32 {
        0.9
    }
    fn safe_action(&self, _s: &u8) -> Action {
        2
    }
    fn is_terminal(&self, s: &u8) -> bool {
        *s == 1
    }
    fn step<R: RngCore>(&self, _s: &u8, a: Action, _rng: &mut R) -> Step<u8> {
        Step {
            state: 1,
            reward: REWARD[usize::from(a)],
        }
    }
    fn is_sensing(&self, _a: Action) -> bool {
        false
    }
    fn sample_observation<R: RngCore>(&self, _s: &u8, _a: Action, _rng: &mut R) -> u8 {
        0
    }
    fn observation_log_likelihood(&self, _o: &u8, _s: &u8, _a: Action) -> f32 {
        0.0
    }
    fn validate_observation(&self, _o: &u8, _a: Action) -> Result<(), ObservationError> {
        Ok(())
    }
    fn num_inferred(&self, _a: Action) -> usize {
        1
    }
    fn expected_observation(&self, _s: &u8, _a: Action) -> u8 {
        0
    }
    fn inferred_posterior(&self, _o: &u8, _s: &u8, _a: Action, out: &mut [f32; MAX_INFERRED]) {
        out[0] = 1.0;
    }
    fn inferred_prior(&self, _s: &u8, _a: Action, y: usize) -> f32 {
        if y == 0 {
            1.0
        } else {
            0.0
        }
    }
    fn action_prior(&self, _s: &u8) -> ActionPrior {
        self.prior
    }
}

/// The decision and the root's (action, visits) after `sims` simulations.
fn decide(prior: ActionPrior, sims: u32) -> (Action, Vec<(Action, u32)>) {
    let p = Bandit { prior };
    let mut agent: Box<ShmAgent<Bandit, 8, 64, 64>> = Box::new(Agent::new(ShmBranching));
    agent
        .configure(SearchConfig::DEFAULT, Budget::new(sims, 4))
        .unwrap();
    agent.start(7, 8, |_| 0u8).unwrap();
    let d = agent.decide(&p, &mut NoTicks).unwrap();
    let mut root: Vec<(Action, u32)> = agent
        .tree()
        .edges_of(NodeId::ROOT)
        .map(|(_, e)| (e.action, e.visits))
        .collect();
    root.sort_unstable();
    (d.action, root)
}

#[test]
fn no_prior_is_the_plain_ucb1() {
    let (a, root) = decide(ActionPrior::NONE, 200);
    assert_eq!(a, 0);
    assert_eq!(root.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1, 2]);
    // A prior that prefers nothing is no prior at all, visit for visit.
    let empty = ActionPrior {
        mask: 0,
        visits: 50.0,
        value: 9.0,
        exclusive: true,
        unprune_at: u32::MAX,
    };
    assert_eq!(decide(empty, 200), (a, root));
}

#[test]
fn an_exclusive_prior_keeps_the_tree_to_the_preferred_actions() {
    let prior = ActionPrior {
        mask: 0b110,
        visits: 0.0,
        value: 0.0,
        exclusive: true,
        unprune_at: u32::MAX,
    };
    let (a, root) = decide(prior, 200);
    assert_eq!(a, 1, "the better of the preferred actions");
    assert_eq!(root.iter().map(|r| r.0).collect::<Vec<_>>(), [1, 2]);
}

#[test]
fn an_unpruned_prior_binds_below_its_visit_count_and_lets_a_large_budget_find_the_best() {
    let prior = ActionPrior {
        mask: 0b110,
        visits: 0.0,
        value: 0.0,
        exclusive: true,
        unprune_at: 100,
    };
    // 100 simulations: the root has fewer than 100 visits at each of them, so the set binds.
    let (a, root) = decide(prior, 100);
    assert_eq!(a, 1);
    assert_eq!(root.iter().map(|r| r.0).collect::<Vec<_>>(), [1, 2]);
    // 101: the last simulation finds the root at 100 visits and tries action 0, once.
    let (_, root) = decide(prior, 101);
    assert_eq!(root.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1, 2]);
    assert_eq!(root[0].1, 1, "{root:?}");
    // 400: the action outside the set, the best, is found and chosen.
    let (a, root) = decide(prior, 400);
    assert_eq!(a, 0, "{root:?}");
}

#[test]
fn pseudo_visits_steer_the_descent_but_not_the_choice() {
    // Action 2 (the worst) starts with 1000 pseudo-visits worth 5 each: UCB1 gives it most
    // of the simulations, yet every action is tried and the root still picks by the
    // simulations' own Q.
    let prior = ActionPrior {
        mask: 0b100,
        visits: 1000.0,
        value: 5.0,
        exclusive: false,
        unprune_at: u32::MAX,
    };
    let (a, root) = decide(prior, 200);
    assert_eq!(a, 0);
    assert_eq!(root.iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1, 2]);
    let visits = |act: Action| root.iter().find(|r| r.0 == act).unwrap().1;
    assert!(visits(2) > visits(0) + visits(1), "{root:?}");
    // Without the prior the best action gets most visits.
    let (_, plain) = decide(ActionPrior::NONE, 200);
    let plain_best = plain.iter().max_by_key(|r| r.1).unwrap().0;
    assert_eq!(plain_best, 0, "{plain:?}");
}
