//! The vent example's second step: its own hypotheses above the chimneys.
//!
//! Is this ridge segment an **active field** (h = 0: a chimney vents with probability 0.7) or
//! an **extinct field** (h = 1: 0.1)? With P(h) = (½, ½) each chimney's marginal is
//! [`super::P_ACTIVE`] = 0.4, so the flat prior of the first step is the hierarchy's marginal.
//! Three things make a scenario hierarchical, and this file is all of them:
//!
//! 1. its hidden state as independent factors given h: [`FactoredProblem`] (here three
//!    chimneys of two values, 0 extinct and 1 active, each sniff bearing on one chimney);
//! 2. a [`HypothesisMap`], checked when the crate compiles ([`FIELD_MAP`]);
//! 3. [`HierarchicalProblem`], which hands the map to the belief.
//!
//! The agent is then `shm_core::agent::HierarchicalShmAgent<Vent, 2, 3, 2, N, E>`, started
//! with `start(&problem, seed, initial)`, and `hypothesis_posterior()` says after every step
//! how strongly the data support each hypothesis (`tests/tests/vent_hypotheses.rs` runs it).

use super::{Vent, VentState, CHIMNEYS};
use shm_core::belief::{FactoredProblem, HierarchicalProblem, HypothesisMap};
use shm_core::problem::Action;

/// The hypotheses in index order.
pub const FIELD_NAMES: [&str; 2] = ["active field", "extinct field"];
/// P(h) and P(chimney extinct, active | h).
pub const FIELD_MAP: HypothesisMap<2, 2> =
    match HypothesisMap::new([0.5, 0.5], [[0.3, 0.7], [0.9, 0.1]]) {
        Ok(m) => m,
        Err(_) => panic!("FIELD_MAP must be a hypothesis map"),
    };

impl FactoredProblem<CHIMNEYS, 2> for Vent {
    fn prior_marginals(&self) -> [[f32; 2]; CHIMNEYS] {
        [[1.0 - super::P_ACTIVE, super::P_ACTIVE]; CHIMNEYS]
    }

    fn with_factors(&self, s: &VentState, values: &[u8; CHIMNEYS]) -> VentState {
        let mut active = 0u8;
        for (k, &v) in values.iter().enumerate() {
            if v == 1 {
                active |= 1 << k;
            }
        }
        VentState { active, ..*s }
    }

    fn factor_log_likelihoods(
        &self,
        o: &[f32; super::CHANNELS],
        s_next: &VentState,
        a: Action,
        out: &mut [f32; 2],
    ) -> Option<usize> {
        let k = Self::sniffed(a)?;
        out[0] = Self::log_density(o, &Self::mean(s_next.x, k, false));
        out[1] = Self::log_density(o, &Self::mean(s_next.x, k, true));
        Some(k)
    }
}

impl HierarchicalProblem<2, CHIMNEYS, 2> for Vent {
    fn hypotheses(&self) -> &HypothesisMap<2, 2> {
        &FIELD_MAP
    }
}
