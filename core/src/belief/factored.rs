//! The exact posterior of a scenario with independent discrete hidden factors.
//!
//! When the hidden state is `F` independent factors with `K` values each (a prior that is a
//! product of marginals) and every observation bears on one factor given the fully observable
//! part of the state, the posterior stays a product of marginals, and the update is Bayes'
//! rule on one row: pᵢₖ ← pᵢₖ · P(o | factor i = k, s', a) / Z. [`FactoredBelief`] keeps those
//! `F × K` probabilities and one state for the observable part; drawing a state for the planner
//! draws every factor from its marginal. The update is exact, costs `K` likelihoods instead of
//! one per particle, and never loses the diversity of a factor it has not observed, which a
//! bootstrap particle filter over the `K^F` joint states does after a few confident readings.
//!
//! ## Deprivation
//! A valid observation that every value of its factor finds impossible (every log-likelihood
//! −∞) leaves the marginal as it was and reports [`UpdateEvent::Deprived`], as the particle
//! belief does.

use super::{Belief, BeliefError, UpdateEvent};
use crate::integrity::{Corruption, Seal};
use crate::problem::{Action, ConstInit, Problem, Validated};
use crate::rng::uniform01;
use rand_core::RngCore;

/// Largest accepted |Σₖ pᵢₖ − 1| of a marginal that comes from outside (a scenario's prior, a
/// checkpoint): well above the rounding of a sum of a few `f32`s, far below any real error.
pub const MARGINAL_SUM_TOLERANCE: f32 = 1e-3;

/// A scenario whose hidden state is `F` independent factors of `K` values each, observed one
/// factor at a time (Cuprite: ten rocks, five mineral classes).
pub trait FactoredProblem<const F: usize, const K: usize>: Problem {
    /// The prior marginals P(factor i = k); each row sums to one.
    fn prior_marginals(&self) -> [[f32; K]; F];

    /// `s` with factor i set to `values[i]` (each below `K`) and everything else unchanged.
    fn with_factors(&self, s: &Self::State, values: &[u8; F]) -> Self::State;

    /// For the sensing step that led to `s_next` with action `a`: the factor the observation
    /// bears on, with log P(o | factor = k, observable part of `s_next`, a) for every k written
    /// to `out`. `None` when the step observes no factor. Must agree with
    /// [`Problem::observation_log_likelihood`] for the state with that factor set to k.
    fn factor_log_likelihoods(
        &self,
        o: &Self::Obs,
        s_next: &Self::State,
        a: Action,
        out: &mut [f32; K],
    ) -> Option<usize>;
}

/// The factored belief: `F` marginals of `K` probabilities and one state for the observable
/// part. A new belief is all zero bytes (when `S::INIT` is) and empty until [`Self::start`].
#[derive(Clone, Debug)]
pub struct FactoredBelief<S, const F: usize, const K: usize> {
    observable: S,
    marginals: [[f32; K]; F],
    started: bool,
}

impl<S: ConstInit, const F: usize, const K: usize> Default for FactoredBelief<S, F, K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S: ConstInit, const F: usize, const K: usize> FactoredBelief<S, F, K> {
    const CHECK: () = assert!(
        F > 0 && K > 0 && K <= 256,
        "a factored belief needs at least one factor and 1..=256 values per factor"
    );

    /// An empty belief; usable in a `static` initialiser.
    pub const fn new() -> Self {
        let () = Self::CHECK;
        Self {
            observable: S::INIT,
            marginals: [[0.0; K]; F],
            started: false,
        }
    }

    /// Starts from the scenario's prior marginals, with the observable part of `initial`.
    ///
    /// # Errors
    /// [`BeliefError::BadWeights`] if the prior is not a distribution per factor (then the
    /// belief is unchanged).
    pub fn start<P>(&mut self, problem: &P, initial: S) -> Result<(), BeliefError>
    where
        P: FactoredProblem<F, K, State = S>,
    {
        self.restore(initial, problem.prior_marginals())
    }

    /// Replaces the belief by `marginals` and the observable part of `observable`, exactly
    /// (no renormalisation, so that a restored belief is bit-identical).
    ///
    /// # Errors
    /// [`BeliefError::BadWeights`] unless every entry is finite and non-negative and every row
    /// sums to one within [`MARGINAL_SUM_TOLERANCE`] (then the belief is unchanged).
    pub fn restore(&mut self, observable: S, marginals: [[f32; K]; F]) -> Result<(), BeliefError> {
        check_marginals(&marginals)?;
        self.observable = observable;
        self.marginals = marginals;
        self.started = true;
        Ok(())
    }

    /// The marginals P(factor i = k), row i for factor i.
    pub fn marginals(&self) -> &[[f32; K]; F] {
        &self.marginals
    }

    /// P(factor `i` = `k`); 0 outside the ranges.
    pub fn probability(&self, i: usize, k: usize) -> f32 {
        self.marginals
            .get(i)
            .and_then(|r| r.get(k))
            .copied()
            .unwrap_or(0.0)
    }

    /// The state that carries the observable part (its factor values mean nothing).
    pub fn observable(&self) -> &S {
        &self.observable
    }

    /// Whether [`Self::start`] or [`Self::restore`] has filled the belief.
    pub fn is_started(&self) -> bool {
        self.started
    }
}

/// Every entry finite and non-negative, every row summing to one within the tolerance.
pub(crate) fn check_marginals<const F: usize, const K: usize>(
    m: &[[f32; K]; F],
) -> Result<(), BeliefError> {
    for row in m {
        let mut total = 0.0f32;
        for &p in row {
            if !p.is_finite() || p < 0.0 {
                return Err(BeliefError::BadWeights);
            }
            total += p;
        }
        // Written so that a NaN total (impossible here, the terms are finite) is refused too.
        if (total - 1.0).abs().is_nan() || (total - 1.0).abs() > MARGINAL_SUM_TOLERANCE {
            return Err(BeliefError::BadWeights);
        }
    }
    Ok(())
}

/// Index drawn from the categorical `row` with the uniform `u` ∈ [0, 1): the first k whose
/// cumulative mass exceeds u, else the last value with positive mass (rounding).
pub(crate) fn categorical<const K: usize>(row: &[f32; K], u: f32) -> u8 {
    let mut acc = 0.0f32;
    let mut last = 0usize;
    for (k, &p) in row.iter().enumerate() {
        if p > 0.0 {
            last = k;
        }
        acc += p;
        if u < acc {
            return k.min(255) as u8;
        }
    }
    last.min(255) as u8
}

impl<P, const F: usize, const K: usize> Belief<P> for FactoredBelief<P::State, F, K>
where
    P: FactoredProblem<F, K>,
{
    const EMPTY: Self = Self::new();

    fn is_empty(&self) -> bool {
        !self.started
    }

    fn draw<R: RngCore>(&self, problem: &P, rng: &mut R) -> Option<P::State> {
        if !self.started {
            return None;
        }
        let mut values = [0u8; F];
        for (v, row) in values.iter_mut().zip(self.marginals.iter()) {
            *v = categorical(row, uniform01(rng));
        }
        Some(problem.with_factors(&self.observable, &values))
    }

    fn representative(&self) -> Option<&P::State> {
        self.started.then_some(&self.observable)
    }

    fn update_with<R: RngCore>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        rng: &mut R,
    ) -> UpdateEvent {
        let (obs, a) = (o.observation(), o.action());
        // The observable part moves without looking at the factors (a requirement of the
        // factorisation: the transition of the observable part does not depend on them).
        self.observable = problem.step(&self.observable, a, rng).state;
        if !problem.is_sensing(a) {
            return UpdateEvent::Normal;
        }
        let mut ll = [0.0f32; K];
        let ev = match problem.factor_log_likelihoods(obs, &self.observable, a, &mut ll) {
            None => UpdateEvent::Normal,
            Some(i) => match self.marginals.get_mut(i) {
                Some(row) => bayes(row, &ll),
                None => UpdateEvent::Deprived,
            },
        };
        problem.observe_into_state(&mut self.observable, a, obs);
        ev
    }

    fn seal(&self, problem: &P, seal: &mut Seal) -> Result<(), Corruption> {
        seal.u32(u32::from(self.started));
        for row in &self.marginals {
            seal.f32s(row);
        }
        problem.seal_state(&self.observable, seal);
        if self.started && check_marginals(&self.marginals).is_ok() {
            Ok(())
        } else {
            Err(Corruption::NonFinite)
        }
    }
}

/// Bayes' rule on one marginal in log space (max trick); a deprivation leaves it unchanged.
pub(crate) fn bayes<const K: usize>(row: &mut [f32; K], ll: &[f32; K]) -> UpdateEvent {
    let mut lw = [f32::NEG_INFINITY; K];
    let mut max = f32::NEG_INFINITY;
    for ((w, &p), &l) in lw.iter_mut().zip(row.iter()).zip(ll.iter()) {
        if p > 0.0 && l.is_finite() {
            *w = libm::logf(p) + l;
            max = max.max(*w);
        }
    }
    if !max.is_finite() {
        return UpdateEvent::Deprived;
    }
    let mut total = 0.0f32;
    for (p, &w) in row.iter_mut().zip(lw.iter()) {
        *p = libm::expf(w - max);
        total += *p;
    }
    // total ≥ 1: the largest term is exp(0).
    for p in row.iter_mut() {
        *p /= total;
    }
    UpdateEvent::Normal
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn bayes_is_the_hand_computed_posterior_and_deprivation_keeps_the_row() {
        let mut row = [0.2f32, 0.3, 0.5];
        let ll = [libm::logf(0.5), libm::logf(0.1), f32::NEG_INFINITY];
        assert_eq!(bayes(&mut row, &ll), UpdateEvent::Normal);
        // 0.2·0.5 : 0.3·0.1 : 0 = 0.10 : 0.03 : 0.
        assert!((row[0] - 0.10 / 0.13).abs() < 1e-6, "{row:?}");
        assert!((row[1] - 0.03 / 0.13).abs() < 1e-6, "{row:?}");
        assert_eq!(row[2], 0.0);
        let before = row;
        assert_eq!(
            bayes(&mut row, &[f32::NEG_INFINITY; 3]),
            UpdateEvent::Deprived
        );
        assert_eq!(row, before);
    }

    #[test]
    fn categorical_draws_follow_the_cumulative_mass() {
        let row = [0.25f32, 0.0, 0.75];
        assert_eq!(categorical(&row, 0.0), 0);
        assert_eq!(categorical(&row, 0.2499), 0);
        assert_eq!(categorical(&row, 0.25), 2);
        assert_eq!(categorical(&row, 0.999_999_9), 2);
        // Rounding: a u beyond the accumulated mass takes the last value with mass.
        assert_eq!(categorical(&[0.5f32, 0.49, 0.0], 0.995), 1);
    }

    #[test]
    fn marginals_from_outside_are_checked() {
        let mut b = FactoredBelief::<u8, 2, 2>::new();
        assert_eq!(
            b.restore(0, [[0.5, 0.5], [0.7, 0.7]]),
            Err(BeliefError::BadWeights)
        );
        assert_eq!(
            b.restore(0, [[f32::NAN, 1.0], [0.5, 0.5]]),
            Err(BeliefError::BadWeights)
        );
        assert_eq!(
            b.restore(0, [[-0.1, 1.1], [0.5, 0.5]]),
            Err(BeliefError::BadWeights)
        );
        assert!(!b.is_started());
        b.restore(3, [[1.0, 0.0], [0.5, 0.5]]).unwrap();
        assert!(b.is_started());
        assert_eq!(b.probability(1, 0), 0.5);
        assert_eq!(b.probability(9, 0), 0.0);
    }

    #[test]
    fn a_nan_log_likelihood_counts_as_impossible() {
        let mut row = [0.5f32, 0.5];
        assert_eq!(
            bayes(&mut row, &[f32::NAN, libm::logf(0.5)]),
            UpdateEvent::Normal
        );
        assert_eq!(row, [0.0, 1.0]);
    }

    #[test]
    fn it_is_empty_and_draws_nothing_until_started_then_draws_the_marginals() {
        use crate::test_problems::Coins;
        let p = Coins::new();
        let mut b = FactoredBelief::<u8, 2, 2>::new();
        assert!(<FactoredBelief<u8, 2, 2> as Belief<Coins>>::is_empty(&b));
        let mut rng = crate::rng::rng_from_seed(4);
        assert_eq!(b.draw(&p, &mut rng), None);
        b.start(&p, 0b1000).unwrap();
        assert!(!<FactoredBelief<u8, 2, 2> as Belief<Coins>>::is_empty(&b));
        let mut heads = [0u32; 2];
        for _ in 0..4000 {
            let s = b.draw(&p, &mut rng).unwrap();
            assert_eq!(s & !3, 0b1000, "the observable part is kept");
            heads[0] += u32::from(Coins::coin(s, 0));
            heads[1] += u32::from(Coins::coin(s, 1));
        }
        assert!((1850..2150).contains(&heads[0]), "{heads:?}");
        assert!((2650..2950).contains(&heads[1]), "{heads:?}");
    }

    #[test]
    fn a_reading_moves_only_its_own_factor() {
        use crate::problem::Validated;
        use crate::test_problems::Coins;
        let p = Coins::new();
        let mut b = FactoredBelief::<u8, 2, 2>::new();
        b.start(&p, 0).unwrap();
        let mut rng = crate::rng::rng_from_seed(4);
        let v = Validated::check(&p, 2, &0).unwrap();
        assert_eq!(b.update_with(&p, &v, &mut rng), UpdateEvent::Normal);
        assert_eq!(b.marginals()[0], [0.5, 0.5]);
        // 0.3·0.8 : 0.7·0.2.
        assert!((b.probability(1, 0) - 0.24 / 0.38).abs() < 1e-6);
        assert_eq!(Coins::steps(*b.observable()), 1);
        let v = Validated::check(&p, 0, &0).unwrap();
        let before = *b.marginals();
        assert_eq!(b.update_with(&p, &v, &mut rng), UpdateEvent::Normal);
        assert_eq!(b.marginals(), &before);
        assert_eq!(Coins::steps(*b.observable()), Coins::STEPS);
    }

    #[test]
    fn the_sealed_update_checks_the_seal_before_and_returns_the_one_after() {
        use crate::problem::Validated;
        use crate::test_problems::Coins;
        let p = Coins::new();
        let mut b = FactoredBelief::<u8, 2, 2>::new();
        b.start(&p, 0).unwrap();
        let seal_of = |b: &FactoredBelief<u8, 2, 2>| {
            let mut s = Seal::new();
            <FactoredBelief<u8, 2, 2> as Belief<Coins>>::seal(b, &p, &mut s).unwrap();
            s.value()
        };
        let v = Validated::check(&p, 1, &1).unwrap();
        let mut rng = crate::rng::rng_from_seed(1);
        let before = b.clone();
        assert_eq!(
            b.update_sealed(&p, &v, &mut rng, seal_of(&b) ^ 1),
            Err(Corruption::Belief)
        );
        assert_eq!(b.marginals(), before.marginals());
        let (ev, after) = b.update_sealed(&p, &v, &mut rng, seal_of(&b)).unwrap();
        assert_eq!(ev, UpdateEvent::Normal);
        assert_eq!(after, seal_of(&b));
        assert_ne!(after, seal_of(&before));
    }

    #[test]
    fn the_seal_refuses_an_unstarted_belief_and_a_damaged_marginal() {
        use crate::test_problems::Coins;
        let p = Coins::new();
        let mut b = FactoredBelief::<u8, 2, 2>::new();
        let seal = |b: &FactoredBelief<u8, 2, 2>| {
            <FactoredBelief<u8, 2, 2> as Belief<Coins>>::seal(b, &p, &mut Seal::new())
        };
        assert_eq!(seal(&b), Err(Corruption::NonFinite));
        b.start(&p, 0).unwrap();
        assert_eq!(seal(&b), Ok(()));
        b.marginals[1][0] = f32::NAN;
        assert_eq!(seal(&b), Err(Corruption::NonFinite));
    }
}
