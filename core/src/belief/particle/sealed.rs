//! The checked update of a particle belief: the same predict, reweight and resample as
//! [`ParticleBelief::update_validated`], bit for bit, with the integrity checks folded into its
//! own passes.
//!
//! The update rewrites the belief in place, so a seal checked before it and one taken after it
//! leave the update itself open: an upset of a particle that the update has not read yet is
//! carried into the result and sealed with it. Here every value is sealed as it is written and
//! checked when the next pass reads it:
//!
//! 1. **Predict** reads each particle once, folds it into the seal of the belief as it was
//!    (checked against the agent's seal at the end of the pass) and folds the predicted
//!    particle into the seal of the belief as it now is. A move (no sensing) ends here: that
//!    seal is the new belief's.
//! 2. **Reweight** reads each predicted particle once (folded and checked against the pass
//!    before), writes its log-weight and its record of the observation, and folds both.
//!    The exponentiation pass reads the log-weights back against their fold.
//! 3. **Resample**'s copying reads every source particle once before it is overwritten: their
//!    word sums are checked against the pass before, and Σᵢ cᵢ·words(sᵢ) (cᵢ copies of
//!    particle i) is the word sum the result must have, which the final seal checks.
//!
//! Word sums are the first half of the Fletcher seal ([`Seal`]), which does not depend on the
//! order of the words: a resampled belief is written out of order, and every single-bit flip
//! still changes the sum. What is left open is the two short weight-only passes between the
//! exponentiation and the resampling (about 5 % of the update, over the 8 % of the belief that
//! its weights are).

use super::ParticleBelief;
use crate::belief::UpdateEvent;
use crate::integrity::{Corruption, Seal};
use crate::problem::{Problem, Validated};
use crate::rng::uniform01;
use rand_core::RngCore;

/// The word sum of one state as [`Problem::seal_state`] folds it (order-free).
fn words<P: Problem>(problem: &P, s: &P::State) -> u32 {
    let mut h = Seal::new();
    problem.seal_state(s, &mut h);
    h.value() as u32
}

/// The first half of a seal's value: the wrapping sum of every word folded in.
const fn sum_of(seal: &Seal) -> u32 {
    seal.value() as u32
}

impl<S: Copy, const N: usize> ParticleBelief<S, N> {
    /// The update of [`ParticleBelief::update_validated`] for a belief sealed as `sealed`,
    /// checked while it runs (see the module documentation); returns the event and the seal
    /// of the updated belief.
    ///
    /// # Errors
    /// [`Corruption::Belief`] if the belief was not the sealed one when the update read it, or
    /// a value changed between the pass that wrote it and the pass that read it;
    /// [`Corruption::NonFinite`] if it was or became unsound. The belief is then partly
    /// updated and is not to be used.
    pub(crate) fn update_checked<P, R>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        rng: &mut R,
        sealed: u64,
    ) -> Result<(UpdateEvent, u64), Corruption>
    where
        P: Problem<State = S>,
        R: RngCore,
    {
        let n = self.len.min(N);
        let a = o.action();
        let mid = self.predict_checked(problem, a, n, rng, sealed)?;
        if !problem.is_sensing(a) {
            // The weights are unchanged: the fold of the predicted particles is the seal.
            return Ok((UpdateEvent::Normal, mid));
        }
        let (ev, written) = self.reweight_checked(problem, o, n, mid)?;
        let expected = self.resample_checked(problem, n, rng, written)?;
        Ok((ev, self.seal_resampled(problem, n, expected)?))
    }

    /// The seal of the resampled belief of `n` particles, whose states' word sum must be
    /// `expected` ([`Self::resample_checked`]).
    fn seal_resampled<P>(&self, problem: &P, n: usize, expected: u32) -> Result<u64, Corruption>
    where
        P: Problem<State = S>,
    {
        let mut after = Seal::new();
        <Self as crate::belief::Belief<P>>::seal(self, problem, &mut after)?;
        // The seal folds len, the flag (0) and n equal weights before the states.
        let step = (1.0 / n as f32).to_bits();
        let sum = (n as u32)
            .wrapping_add((n as u32).wrapping_mul(step))
            .wrapping_add(expected);
        if sum_of(&after) == sum {
            Ok(after.value())
        } else {
            Err(Corruption::Belief)
        }
    }

    /// Pass 1: checks the belief against `sealed` as it reads it and predicts every particle;
    /// returns the seal of the predicted belief.
    fn predict_checked<P, R>(
        &mut self,
        problem: &P,
        a: crate::problem::Action,
        n: usize,
        rng: &mut R,
        sealed: u64,
    ) -> Result<u64, Corruption>
    where
        P: Problem<State = S>,
        R: RngCore,
    {
        let mut before = Seal::new();
        before.u32(self.len as u32);
        before.u32(u32::from(self.weighted));
        let mut after = before;
        let mut sound = self.len == n && n > 0;
        let mut total = 0.0f32;
        for (s, &w) in self.states.iter_mut().zip(self.weights.iter()).take(n) {
            let here = *s;
            before.f32(w);
            sound &= w.is_finite() && w >= 0.0;
            total += w;
            problem.seal_state(&here, &mut before);
            let next = problem.step(&here, a, rng).state;
            *s = next;
            after.f32(w);
            problem.seal_state(&next, &mut after);
        }
        if !(sound && total > 0.0 && total.is_finite()) {
            return Err(Corruption::NonFinite);
        }
        if before.value() != sealed {
            return Err(Corruption::Belief);
        }
        Ok(after.value())
    }

    /// Pass 2: [`ParticleBelief::reweight`] and the observation's record in every particle, in
    /// one read of each predicted particle (checked against `mid`); returns the event and the
    /// word sum of the particles written.
    fn reweight_checked<P>(
        &mut self,
        problem: &P,
        o: &Validated<'_, P::Obs>,
        n: usize,
        mid: u64,
    ) -> Result<(UpdateEvent, u32), Corruption>
    where
        P: Problem<State = S>,
    {
        let (obs, a) = (o.observation(), o.action());
        let log_weight = |s: &S, w: f32| {
            let ll = problem.observation_log_likelihood(obs, s, a);
            if w > 0.0 && ll.is_finite() {
                libm::logf(w) + ll
            } else {
                f32::NEG_INFINITY
            }
        };
        let mut seen = Seal::new();
        seen.u32(self.len as u32);
        seen.u32(u32::from(self.weighted));
        let mut written = Seal::new();
        let mut logs = Seal::new();
        let mut max_lw = f32::NEG_INFINITY;
        let ev;
        if self.weighted {
            for (s, w) in self.states.iter().zip(self.weights.iter()).take(n) {
                max_lw = max_lw.max(log_weight(s, *w));
            }
            let keep = !max_lw.is_finite();
            for (s, w) in self.states.iter_mut().zip(self.weights.iter_mut()).take(n) {
                let here = *s;
                seen.f32(*w);
                problem.seal_state(&here, &mut seen);
                if !keep {
                    *w = log_weight(&here, *w);
                    logs.f32(*w);
                }
                let mut next = here;
                problem.observe_into_state(&mut next, a, obs);
                *s = next;
                problem.seal_state(&next, &mut written);
            }
            ev = if keep {
                UpdateEvent::Deprived
            } else {
                UpdateEvent::Normal
            };
        } else {
            let w0 = self.weights.first().copied().unwrap_or(0.0);
            for (s, w) in self.states.iter_mut().zip(self.weights.iter_mut()).take(n) {
                let here = *s;
                seen.f32(*w);
                problem.seal_state(&here, &mut seen);
                *w = log_weight(&here, w0);
                logs.f32(*w);
                if *w > max_lw {
                    max_lw = *w;
                }
                let mut next = here;
                problem.observe_into_state(&mut next, a, obs);
                *s = next;
                problem.seal_state(&next, &mut written);
            }
            if max_lw.is_finite() {
                ev = UpdateEvent::Normal;
            } else {
                for w in self.weights.iter_mut().take(n) {
                    *w = w0;
                }
                ev = UpdateEvent::Deprived;
            }
        }
        if seen.value() != mid {
            return Err(Corruption::Belief);
        }
        if ev == UpdateEvent::Normal {
            let mut read = Seal::new();
            let mut total = 0.0f32;
            for w in self.weights.iter_mut().take(n) {
                read.f32(*w);
                *w = libm::expf(*w - max_lw);
                total += *w;
            }
            if read != logs {
                return Err(Corruption::Belief);
            }
            for w in self.weights.iter_mut().take(n) {
                *w /= total;
            }
            self.weighted = true;
        }
        Ok((ev, sum_of(&written)))
    }

    /// Pass 3: [`ParticleBelief::resample`], checking every source particle's word sum against
    /// `written` as the copying first reads it; returns the word sum the result must have.
    fn resample_checked<P, R>(
        &mut self,
        problem: &P,
        n: usize,
        rng: &mut R,
        written: u32,
    ) -> Result<u32, Corruption>
    where
        P: Problem<State = S>,
        R: RngCore,
    {
        if n == 0 {
            return Ok(0);
        }
        let step = 1.0 / n as f32;
        let mut u = uniform01(rng) * step;
        let mut acc = self.weights.first().copied().unwrap_or(0.0);
        let mut j = 0usize;
        let mut count = 0u32;
        for _ in 0..n {
            while u >= acc && j + 1 < n {
                if let Some(w) = self.weights.get_mut(j) {
                    *w = f32::from_bits(count);
                }
                count = 0;
                j += 1;
                acc += self.weights.get(j).copied().unwrap_or(0.0);
            }
            count += 1;
            u += step;
        }
        if let Some(w) = self.weights.get_mut(j) {
            *w = f32::from_bits(count);
        }
        for w in self.weights.iter_mut().take(n).skip(j + 1) {
            *w = f32::from_bits(0);
        }
        let copies = |w: &[f32], i: usize| w.get(i).map_or(0, |c| c.to_bits() as usize);
        // The copying of `resample`, from the right end first: when particle i is read here, no
        // slot at or left of i has been written yet, so every source is read intact.
        let (mut read, mut result, mut placed) = (0u32, 0u32, 0usize);
        let mut hi = n;
        for i in (0..n).rev() {
            let c = copies(&self.weights, i);
            let lo = hi.saturating_sub(c);
            if let Some(&src) = self.states.get(i) {
                let sum = words(problem, &src);
                read = read.wrapping_add(sum);
                result = result.wrapping_add((c as u32).wrapping_mul(sum));
                placed = placed.saturating_add(c);
                for k in (lo.max(i + 1)..hi).rev() {
                    if let Some(d) = self.states.get_mut(k) {
                        *d = src;
                    }
                }
            }
            hi = lo;
        }
        if read != written || placed != n {
            return Err(Corruption::Belief);
        }
        let mut lo = 0usize;
        for i in 0..n {
            let end = lo.saturating_add(copies(&self.weights, i)).min(n);
            if let Some(&src) = self.states.get(i) {
                for k in lo..end.min(i) {
                    if let Some(d) = self.states.get_mut(k) {
                        *d = src;
                    }
                }
            }
            lo = end;
        }
        for w in self.weights.iter_mut().take(n) {
            *w = step;
        }
        self.weighted = false;
        Ok(result)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
