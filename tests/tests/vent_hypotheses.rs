//! The guide's second step (`scenarios/src/vent/hypotheses.rs`, docs/porting.md "Your own
//! hypotheses"): the vent example with an active field against an extinct one. Its factor
//! likelihoods are the scenario's, a sniff of one chimney moves the others through P(h), and a
//! hierarchical agent's missions end, on average, surer of the true field than they began.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, HierarchicalShmAgent};
use shm_core::belief::FactoredProblem;
use shm_core::model::sample_categorical;
use shm_core::planner::{Budget, NoTicks, SearchConfig, ShmBranching};
use shm_core::problem::{ConstInit, Problem};
use shm_core::rng::rng_from_seed;
use shm_scenarios::vent::hypotheses::FIELD_MAP;
use shm_scenarios::vent::{Vent, VentState, CHIMNEYS, SNIFF_BASE};

type FieldAgent = HierarchicalShmAgent<Vent, 2, CHIMNEYS, 2, 768, 320>;

fn agent(seed: u64) -> Box<FieldAgent> {
    let mut a: Box<FieldAgent> = Box::new(Agent::new(ShmBranching));
    a.configure(SearchConfig::DEFAULT, Budget::new(300, 20))
        .unwrap();
    a.start(&Vent, seed, VentState::INIT).unwrap();
    a
}

#[test]
fn factor_likelihoods_are_the_scenarios_observation_likelihood() {
    let p = Vent;
    let mut rng = rng_from_seed(3);
    for _ in 0..200 {
        let mut s = p.sample_initial(&mut rng);
        s.x = (rand_core::RngCore::next_u32(&mut rng) % 8) as u8;
        for k in 0..CHIMNEYS {
            let a = SNIFF_BASE + k as u8;
            let o = p.sample_observation(&s, a, &mut rng);
            let mut ll = [0.0f32; 2];
            assert_eq!(p.factor_log_likelihoods(&o, &s, a, &mut ll), Some(k));
            for v in 0..2u8 {
                let mut values = [0u8; CHIMNEYS];
                values[k] = v;
                let sv = p.with_factors(&s, &values);
                assert_eq!(ll[usize::from(v)], p.observation_log_likelihood(&o, &sv, a));
            }
        }
    }
}

#[test]
fn a_sniff_of_one_chimney_moves_the_others_and_missions_learn_the_field() {
    shm_tests::on_big_stack(|| {
        let p = Vent;
        // An active-looking reading of chimney 1 from its cell raises P(active field) and the
        // other chimneys' P(active).
        let mut a = agent(1);
        let before = a.belief().probability(0, 1);
        let mut s = *a.belief().observable();
        for _ in 0..4 {
            let st = p.step(&s, shm_scenarios::vent::FORWARD, &mut rng_from_seed(0));
            a.observe(&p, shm_scenarios::vent::FORWARD, &p.null_observation())
                .unwrap();
            s = st.state;
        }
        let sniff = SNIFF_BASE + 1;
        let active = p.with_factors(&s, &[1; CHIMNEYS]);
        let o = p.sample_observation(&active, sniff, &mut rng_from_seed(5));
        a.observe(&p, sniff, &o).unwrap();
        assert!(
            a.hypothesis_posterior()[0] > 0.6,
            "{:?}",
            a.hypothesis_posterior()
        );
        assert!(a.belief().probability(0, 1) > before + 0.05);

        // Twenty missions in worlds drawn from the map: P(true field) rises on average.
        let mut total = 0.0f64;
        for ep in 0..20u64 {
            let mut world = rng_from_seed(100 + ep);
            let h = sample_categorical(&mut world, FIELD_MAP.prior());
            let mut values = [0u8; CHIMNEYS];
            for v in values.iter_mut() {
                *v = sample_categorical(&mut world, &FIELD_MAP.conditional()[h]) as u8;
            }
            let mut s = p.with_factors(&VentState::INIT, &values);
            let mut a = agent(ep);
            for _ in 0..40 {
                if p.is_terminal(&s) {
                    break;
                }
                let d = a.decide(&p, &mut NoTicks).unwrap();
                let st = p.step(&s, d.action, &mut world);
                let o = p.sample_observation(&st.state, d.action, &mut world);
                a.observe(&p, d.action, &o).unwrap();
                s = st.state;
            }
            total += f64::from(a.hypothesis_posterior()[h]);
        }
        let mean = total / 20.0;
        assert!(mean > 0.6, "mean final P(true field) {mean}");
    });
}
