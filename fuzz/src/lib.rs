//! The properties the fuzz targets check, as plain functions of the fuzz input, so that the
//! `replay` example can run a corpus (or a crash artifact) without libFuzzer.
//!
//! Every function must return normally for every input; any panic is a finding.
#![forbid(unsafe_code)]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::sync::OnceLock;

use shm_core::agent::{Agent, AgentError, Fallback, PomcpowAgent, ShmAgent};
use shm_core::belief::{BeliefError, HierarchicalBelief, ParticleBelief, UpdateEvent};
use shm_core::checkpoint::{self, Mission};
use shm_core::codec;
use shm_core::planner::search::{Branching, MAX_SEARCH_DEPTH};
use shm_core::planner::{
    Budget, ContinuousBranching, PlanError, SearchConfig, ShmBranching, StopReason, Ticks,
};
use shm_core::problem::{all_actions, ConstInit, Problem};
use shm_core::rng::{rng_from_seed, Rng};
use shm_scenarios::cuprite::{self, Cuprite, CupriteModel, CupriteState, Spectrum};
use shm_scenarios::grid::Cell;
use shm_scenarios::rocksample::{RockSample, RsState};

/// The shipped Cuprite model blob.
pub const CUPRITE_BLOB: &[u8] = include_bytes!("../../data/cuprite/model.bin");

/// Checkpoint tag the checkpoint target and its corpus use.
pub const TAG: u32 = 0x5EED;

/// The Cuprite instance every target shares (built once per process).
pub fn cuprite_problem() -> &'static Cuprite {
    static P: OnceLock<Cuprite> = OnceLock::new();
    P.get_or_init(|| {
        let m = CupriteModel::from_blob(CUPRITE_BLOB).expect("shipped model decodes");
        Cuprite::new(&m, 7).expect("shipped model builds")
    })
}

/// A cursor over the fuzz input; reads past the end give zeros.
#[derive(Debug)]
pub struct Input<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Input<'a> {
    /// A cursor at the start of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }
    /// Whether every byte was read.
    pub fn is_empty(&self) -> bool {
        self.pos >= self.data.len()
    }
    /// The next byte.
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    /// The next little-endian u16.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    /// The next little-endian u32.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    /// The next little-endian u64.
    pub fn u64(&mut self) -> u64 {
        u64::from(self.u32()) | (u64::from(self.u32()) << 32)
    }
    /// An f32: a tagged choice between raw bits (NaN, ±∞, subnormal, huge) and tame values.
    pub fn f32(&mut self) -> f32 {
        match self.u8() % 8 {
            0 => f32::from_bits(self.u32()),
            1 => 0.0,
            2 => f32::from(self.u8()) / 16.0,
            3 => -(f32::from(self.u8()) / 16.0),
            4 => f32::from(self.u16()) * 1e-6,
            5 => [
                f32::MAX,
                f32::MIN_POSITIVE,
                1e-45,
                1e30,
                -1e30,
                1e4,
                -0.0,
                1.0,
            ][usize::from(self.u8() % 8)],
            _ => f32::from(self.u16() as i16) / 64.0,
        }
    }
}

/// A belief's complete observable content (particles, weight bits, uniform flag), compared
/// after a refused operation. (Cheaper than comparing `Debug` text, so the long runs go faster.)
pub fn snapshot<S: ConstInit + Clone, const N: usize>(
    b: &ParticleBelief<S, N>,
) -> (Vec<S>, Vec<u32>, bool) {
    (
        b.states().to_vec(),
        b.weights().iter().map(|w| w.to_bits()).collect(),
        b.is_uniform(),
    )
}

/// Asserts the belief invariants: 1 ≤ len ≤ N, weights finite, non-negative, summing to 1,
/// every particle a valid state.
pub fn assert_proper<P: Problem, const N: usize>(p: &P, b: &ParticleBelief<P::State, N>) {
    assert!(!b.is_empty() && b.len() <= N);
    let mut total = 0.0f32;
    for &w in b.weights() {
        assert!(w.is_finite() && w >= 0.0, "weight {w}");
        total += w;
    }
    assert!((total - 1.0).abs() < 1e-3, "weights sum to {total}");
    for s in b.states() {
        assert!(p.is_valid_state(s), "invalid particle {s:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// Model blobs

/// Deterministic probe inputs of dimension `dim` (entries beyond it zero) within ±`bound`: zero,
/// every active entry at +bound and at −bound, alternating signs both ways, and each of
/// `centres` (clamped into the bound) together with the centre moved by +1 and −1 in every
/// entry.
pub fn probe_points<const D: usize>(dim: usize, bound: f32, centres: &[&[f32]]) -> Vec<[f32; D]> {
    let dim = dim.min(D);
    let mut out = vec![[0.0f32; D]];
    for sign in [1.0f32, -1.0] {
        let mut all = [0.0f32; D];
        let mut alternating = [0.0f32; D];
        for i in 0..dim {
            all[i] = sign * bound;
            alternating[i] = if i % 2 == 0 { sign } else { -sign } * bound;
        }
        out.extend([all, alternating]);
    }
    for c in centres {
        for shift in [0.0f32, 1.0, -1.0] {
            let mut x = [0.0f32; D];
            for (xi, &ci) in x.iter_mut().zip(c.iter()).take(dim) {
                *xi = (ci + shift).clamp(-bound, bound);
            }
            out.push(x);
        }
    }
    out
}

/// Decodes `data[1..]` as the blob kind selected by `data[0]`; a decoded model must be usable
/// and re-encode to an identical model. "Usable" means finite log-densities (and projections)
/// at every probe point within [`shm_core::model::MAX_PARAMETER_MAGNITUDE`] (for Cuprite:
/// within the observation range, at every distance level), which the decoder's range checks
/// guarantee (see `MAX_PARAMETER_MAGNITUDE`); an accepted model with a NaN or infinite
/// log-density is a finding.
pub fn model_blob(data: &[u8]) {
    let bound = shm_core::model::MAX_PARAMETER_MAGNITUDE;
    let Some((&sel, blob)) = data.split_first() else {
        return;
    };
    let mut buf = vec![0u8; blob.len() + 64];
    match sel % 4 {
        0 => {
            if let Ok(g) = codec::decode_gaussian::<8, 4>(blob) {
                let mut m = [0.0f32; 8];
                m[..g.dim()].copy_from_slice(g.mean());
                let ld = g.log_density(&m);
                assert!(
                    ld.is_finite() && ld == g.log_norm(),
                    "{ld} vs {}",
                    g.log_norm()
                );
                for x in probe_points::<8>(g.dim(), bound, &[g.mean()]) {
                    let ld = g.log_density(&x);
                    assert!(ld.is_finite(), "log-density {ld} at {x:?}");
                }
                let n = codec::encode_gaussian(&g, &mut buf).unwrap();
                assert_eq!(codec::decode_gaussian::<8, 4>(&buf[..n]).unwrap(), g);
            }
        }
        1 => {
            if let Ok(p) = codec::decode_pca::<16, 4>(blob) {
                let mut raw = [0.0f32; 16];
                raw[..p.raw_dim()].copy_from_slice(p.mean());
                let mut out = [1.0f32; 4];
                p.project(&raw, &mut out);
                assert!(out.iter().all(|x| *x == 0.0), "{out:?}");
                for x in probe_points::<16>(p.raw_dim(), bound, &[p.mean()]) {
                    p.project(&x, &mut out);
                    assert!(out.iter().all(|v| v.is_finite()), "{out:?} at {x:?}");
                }
                let n = codec::encode_pca(&p, &mut buf).unwrap();
                assert_eq!(codec::decode_pca::<16, 4>(&buf[..n]).unwrap(), p);
            }
        }
        2 => {
            if let Ok((p, c)) = codec::decode_class_model::<3, 16, 4, 2>(blob) {
                assert_eq!(p.dim(), c.dim());
                let n = codec::encode_class_model(&p, &c, &mut buf).unwrap();
                let (p2, c2) = codec::decode_class_model::<3, 16, 4, 2>(&buf[..n]).unwrap();
                assert!(p2 == p && c2 == c);
                let means: Vec<&[f32]> = c
                    .classes()
                    .iter()
                    .filter_map(|m| m.component(0))
                    .map(|g| g.mean())
                    .collect();
                let mut ll = [0.0f32; 3];
                for x in probe_points::<4>(c.dim(), bound, &means) {
                    c.log_likelihoods(&x, &mut ll);
                    let active = &ll[..c.num_classes()];
                    assert!(active.iter().all(|v| v.is_finite()), "{ll:?} at {x:?}");
                }
            }
        }
        _ => {
            // The firmware's streaming, in-place decoder accepts exactly what the two-step one
            // accepts, and builds the same instance.
            let mut in_place = Box::new(Cuprite::PLACEHOLDER);
            let streamed = in_place.init_from_blob(blob, u64::from(sel));
            let two_step = CupriteModel::from_blob(blob)
                .map_err(cuprite::CupriteError::Blob)
                .and_then(|m| Cuprite::new(&m, u64::from(sel)));
            match (&streamed, two_step) {
                (Ok(()), Ok(p)) => assert!(*in_place == p, "in-place instance differs"),
                (Err(a), Err(b)) => assert_eq!(*a, b, "different refusals"),
                (a, b) => panic!("in-place {a:?} vs two-step {:?}", b.map(|_| ())),
            }
            if let Ok(m) = CupriteModel::from_blob(blob) {
                let mut out = vec![0u8; 32768];
                let n = m.encode(&mut out).unwrap();
                assert_eq!(CupriteModel::from_blob(&out[..n]).unwrap(), m);
                // Building adds the distance noise; its variances were checked at decode, but a
                // numerically singular capacitance could still be refused then, as a typed error.
                if let Ok(p) = Cuprite::new(&m, u64::from(sel)) {
                    let means: Vec<&[f32]> = (0..cuprite::NUM_CLASSES)
                        .map(|y| p.level_model(0, y).mean())
                        .collect();
                    let points =
                        probe_points::<{ cuprite::OBS_DIM }>(p.dim(), cuprite::OBS_RANGE, &means);
                    for l in 0..cuprite::NUM_LEVELS {
                        for y in 0..cuprite::NUM_CLASSES {
                            for x in &points {
                                let ld = p.level_model(l, y).log_density(x);
                                assert!(ld.is_finite(), "level {l} class {y}: {ld} at {x:?}");
                            }
                        }
                    }
                    let mut rng = rng_from_seed(u64::from(sel));
                    let mut s = p.sample_initial(&mut rng);
                    for i in 0..cuprite::NUM_ROCKS {
                        let a = cuprite::SENSE_BASE + i as u8;
                        s.rover = p.rock(i);
                        let o = p.expected_observation(&s, a);
                        if p.validate_observation(&o, a).is_ok() {
                            let ll = p.observation_log_likelihood(&o, &s, a);
                            assert!(ll.is_finite(), "ll {ll} at the class mean");
                        }
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Checkpoints

fn check_checkpoint<P, const N: usize>(p: &P, blob: &[u8], prior: &mut ParticleBelief<P::State, N>)
where
    P: Problem,
    P::State: serde_traits::State,
{
    let before = snapshot(prior);
    match checkpoint::load(p, TAG, blob, prior) {
        Err(_) => assert_eq!(
            snapshot(prior),
            before,
            "a refused checkpoint changed the belief"
        ),
        Ok(m) => {
            assert_proper(p, prior);
            if let Some((s, _)) = &m.world {
                assert!(p.is_valid_state(s));
            }
            // Idempotent: save → load gives the same mission and belief.
            let mut buf = vec![0u8; blob.len() + 64];
            let n = checkpoint::save(prior, &m, &mut buf).unwrap();
            let mut again: Box<ParticleBelief<P::State, N>> = Box::new(ParticleBelief::new());
            let m2 = checkpoint::load(p, TAG, &buf[..n], &mut again).unwrap();
            assert_eq!(m2, m);
            assert_eq!(snapshot(&again).1, snapshot(prior).1);
            assert_eq!(again.states(), prior.states());
        }
    }
}

/// Serde bounds for the states, named once.
pub mod serde_traits {
    /// A state a checkpoint can hold.
    pub trait State: serde::Serialize + serde::de::DeserializeOwned + PartialEq {}
    impl<T: serde::Serialize + serde::de::DeserializeOwned + PartialEq> State for T {}
}

/// The Cuprite hierarchical belief the checkpoint target loads into.
type CupriteHier = HierarchicalBelief<
    CupriteState,
    { cuprite::NUM_HYPOTHESES },
    { cuprite::NUM_ROCKS },
    { cuprite::NUM_CLASSES },
>;

/// Loads `blob` as a hierarchical Cuprite checkpoint into a started, updated belief: refused,
/// the belief is unchanged; accepted, it holds distributions, and saving and loading it again
/// gives the same mission and the same belief bit for bit.
fn check_hierarchical_checkpoint(blob: &[u8]) {
    let p = cuprite_problem();
    let mut b = CupriteHier::new();
    b.start(p, p.initial_state(&[0; cuprite::NUM_ROCKS]));
    b.condition(2, &[-1.0, -2.0, -0.5, -3.0, -1.5]);
    let bits = |b: &CupriteHier| {
        let mut v: Vec<u32> = b.posterior().iter().map(|x| x.to_bits()).collect();
        for rows in b.conditional_marginals() {
            for row in rows {
                v.extend(row.iter().map(|x| x.to_bits()));
            }
        }
        (v, *b.observable())
    };
    let before = bits(&b);
    match checkpoint::load_hierarchical(p, TAG, blob, &mut b) {
        Err(_) => assert_eq!(bits(&b), before, "a refused checkpoint changed the belief"),
        Ok(m) => {
            let total: f32 = b.posterior().iter().sum();
            assert!((total - 1.0).abs() <= 1e-3 && b.posterior().iter().all(|x| *x >= 0.0));
            assert!(p.is_valid_state(b.observable()));
            let mut buf = vec![0u8; blob.len() + 64];
            let n = checkpoint::save_hierarchical(&b, &m, &mut buf).unwrap();
            let mut again = CupriteHier::new();
            let m2 = checkpoint::load_hierarchical(p, TAG, &buf[..n], &mut again).unwrap();
            assert_eq!(m2, m);
            assert_eq!(bits(&again), bits(&b));
        }
    }
}

/// A hierarchical Cuprite checkpoint after `readings` updates, for the seed corpus.
pub fn sample_hierarchical_checkpoint(readings: usize, seed: u64) -> Vec<u8> {
    let p = cuprite_problem();
    let mut b = CupriteHier::new();
    b.start(p, p.initial_state(&[0; cuprite::NUM_ROCKS]));
    for k in 0..readings {
        let x = (k % 5) as f32;
        b.condition(
            k % cuprite::NUM_ROCKS,
            &[-x, -1.0, -2.0 + x * 0.1, -0.5, -1.0],
        );
    }
    let m = Mission {
        tag: TAG,
        step: seed as u32,
        agent_rng: rng_from_seed(seed),
        world: Some((
            p.initial_state(&[1; cuprite::NUM_ROCKS]),
            rng_from_seed(seed ^ 1),
        )),
    };
    let mut buf = vec![0u8; 8192];
    let n = checkpoint::save_hierarchical(&b, &m, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

/// Loads `data[1..]` as a checkpoint by `data[0]`: even, RS(7,8) particles; odd with bit 2
/// set, a hierarchical Cuprite belief; otherwise Cuprite particles (a belief of 16).
pub fn checkpoint_blob(data: &[u8]) {
    let Some((&sel, blob)) = data.split_first() else {
        return;
    };
    let mut rng = rng_from_seed(u64::from(sel));
    if sel & 1 == 1 && sel & 4 != 0 {
        check_hierarchical_checkpoint(blob);
    } else if sel & 1 == 0 {
        let p = RockSample::rs_7_8();
        let mut b: ParticleBelief<RsState, 16> = ParticleBelief::new();
        b.fill_with(5, &mut rng, |r| p.sample_initial(r)).unwrap();
        check_checkpoint(&p, blob, &mut b);
    } else {
        let p = cuprite_problem();
        let mut b: ParticleBelief<CupriteState, 16> = ParticleBelief::new();
        b.fill_with(5, &mut rng, |r| p.sample_initial(r)).unwrap();
        check_checkpoint(p, blob, &mut b);
    }
}

/// A checkpoint of `n` particles of RS(7,8) or Cuprite, for the seed corpus.
pub fn sample_checkpoint(cuprite_scenario: bool, n: usize, seed: u64, world: bool) -> Vec<u8> {
    let mut agent = rng_from_seed(seed);
    let mut wrng = rng_from_seed(seed ^ 1);
    let mut buf = vec![0u8; 8192];
    let len = if cuprite_scenario {
        let p = cuprite_problem();
        let mut b: ParticleBelief<CupriteState, 16> = ParticleBelief::new();
        b.fill_with(n, &mut agent, |r| p.sample_initial(r)).unwrap();
        let truth = p.sample_initial(&mut wrng);
        let m = Mission {
            tag: TAG,
            step: seed as u32,
            agent_rng: agent,
            world: world.then_some((truth, wrng)),
        };
        checkpoint::save(&b, &m, &mut buf).unwrap()
    } else {
        let p = RockSample::rs_7_8();
        let mut b: ParticleBelief<RsState, 16> = ParticleBelief::new();
        b.fill_with(n, &mut agent, |r| p.sample_initial(r)).unwrap();
        if seed % 2 == 1 {
            // A non-uniform belief.
            let states: Vec<RsState> = b.states().to_vec();
            let w: Vec<f32> = (0..states.len()).map(|i| 1.0 + i as f32).collect();
            b.set_weighted(&states, &w).unwrap();
        }
        let truth = p.sample_initial(&mut wrng);
        let m = Mission {
            tag: TAG,
            step: seed as u32,
            agent_rng: agent,
            world: world.then_some((truth, wrng)),
        };
        checkpoint::save(&b, &m, &mut buf).unwrap()
    };
    buf.truncate(len);
    buf
}

// ---------------------------------------------------------------------------------------------
// Belief updates

/// Checks one update: a refused observation leaves belief and generator untouched; an accepted
/// one leaves a proper belief of the same size.
fn check_update<P: Problem, const N: usize>(
    p: &P,
    b: &mut ParticleBelief<P::State, N>,
    a: u8,
    o: &P::Obs,
    rng: &mut Rng,
) -> Result<UpdateEvent, BeliefError> {
    let before = snapshot(b);
    let rng_before = rng.clone();
    let len = b.len();
    let valid = p.validate_observation(o, a);
    let r = b.update(p, a, o, rng);
    match r {
        Err(e) => {
            assert_eq!(
                snapshot(b),
                before,
                "refused update changed the belief ({e:?})"
            );
            assert_eq!(*rng, rng_before, "refused update used the generator");
            if let BeliefError::Observation(oe) = e {
                assert!(valid == Err(oe) || usize::from(a) >= p.num_actions());
            }
        }
        Ok(_) => {
            assert!(valid.is_ok());
            assert_eq!(b.len(), len);
            assert_proper(p, b);
        }
    }
    r
}

/// Classic RockSample: rover position (the measurement condition) and particle qualities from
/// the input, then up to 16 (action, observation) pairs, both raw bytes.
pub fn belief_rocksample(data: &[u8]) {
    let mut inp = Input::new(data);
    let p = RockSample::rs_7_8();
    let rover = Cell::new(inp.u8() % 7, inp.u8() % 7);
    let n = usize::from(inp.u8() % 16) + 1;
    let mut states = [RsState::INIT; 16];
    let mut weights = [0.0f32; 16];
    for (s, w) in states.iter_mut().zip(weights.iter_mut()).take(n) {
        *s = p.initial_state(u32::from(inp.u8()));
        s.rover = rover;
        *w = f32::from(inp.u8() % 4);
    }
    let mut b: ParticleBelief<RsState, 16> = ParticleBelief::new();
    if b.set_weighted(&states[..n], &weights[..n]).is_err() {
        b.set_weighted(&states[..n], &[1.0; 16][..n]).unwrap();
    }
    let mut rng = rng_from_seed(inp.u64());
    for _ in 0..16 {
        if inp.is_empty() {
            break;
        }
        let a = inp.u8();
        let o = match inp.u8() {
            x if x < 200 => x % 3,
            x => x,
        };
        let a = if a < 230 { a % 14 } else { a };
        if p.validate_observation(&o, a).is_ok() {
            let s_next: Vec<RsState> = b
                .states()
                .iter()
                .map(|s| p.step(s, a, &mut rng_from_seed(0)).state)
                .collect();
            for s in &s_next {
                let ll = p.observation_log_likelihood(&o, s, a);
                assert!(!ll.is_nan() && ll <= 0.0, "ll {ll}");
            }
        }
        let _ = check_update(&p, &mut b, a, &o, &mut rng);
    }
}

/// Cuprite with the shipped model: rover cell, step count (the shield may force the action),
/// and particle minerals from the input; then up to 8 (action, spectrum) pairs where each
/// spectrum is raw bits, a tame vector, or a sampled spectrum with one component replaced.
pub fn belief_cuprite(data: &[u8]) {
    let mut inp = Input::new(data);
    let p = cuprite_problem();
    let rover = Cell::new(inp.u8() % cuprite::GRID, inp.u8() % cuprite::GRID);
    let t = inp.u8() % (cuprite::BUDGET + 1);
    let n = usize::from(inp.u8() % 16) + 1;
    let mut b: ParticleBelief<CupriteState, 16> = ParticleBelief::new();
    let mut srng = rng_from_seed(inp.u64());
    b.fill_with(n, &mut srng, |r| {
        let mut s = p.sample_initial(r);
        s.rover = rover;
        s.t = t;
        s.done = rover == cuprite::GOAL;
        s
    })
    .unwrap();
    let mut rng = rng_from_seed(inp.u64());
    for _ in 0..8 {
        if inp.is_empty() {
            break;
        }
        let raw_a = inp.u8();
        let a = if raw_a < 240 { raw_a % 14 } else { raw_a };
        let mut o: Spectrum = [0.0; cuprite::OBS_DIM];
        match inp.u8() % 4 {
            0 => o.iter_mut().for_each(|x| *x = f32::from_bits(inp.u32())),
            1 => o.iter_mut().for_each(|x| *x = inp.f32()),
            2 => {
                if let (Some(s), true) = (b.states().first(), usize::from(a) < p.num_actions()) {
                    let s_next = p.step(s, a, &mut rng_from_seed(0)).state;
                    o = p.sample_observation(&s_next, a, &mut srng);
                }
                let k = usize::from(inp.u8()) % cuprite::OBS_DIM;
                o[k] = inp.f32();
            }
            _ => {}
        }
        if usize::from(a) < p.num_actions() && p.validate_observation(&o, a).is_ok() {
            for s in b.states() {
                let s_next = p.step(s, a, &mut rng_from_seed(0)).state;
                let ll = p.observation_log_likelihood(&o, &s_next, a);
                assert!(!ll.is_nan() && ll != f32::INFINITY, "ll {ll}");
                if p.is_sensing(a) && !s_next.forced {
                    assert!(ll.is_finite(), "validated spectrum {o:?} has ll {ll}");
                }
            }
        }
        let _ = check_update(p, &mut b, a, &o, &mut rng);
    }
}

// ---------------------------------------------------------------------------------------------
// Planning

/// A tick source that advances by one per reading.
#[derive(Debug, Default)]
pub struct Counter(pub u64);

impl Ticks for Counter {
    fn now(&mut self) -> u64 {
        let t = self.0;
        self.0 += 1;
        t
    }
}

/// A search configuration from the input (not necessarily valid).
pub fn config(inp: &mut Input<'_>) -> SearchConfig {
    SearchConfig {
        ucb_c: inp.f32(),
        k_a: inp.f32(),
        alpha_a: inp.f32(),
        k_o: inp.f32(),
        alpha_o: inp.f32(),
        epsilon: inp.f32(),
        max_node_particles: match inp.u8() % 3 {
            0 => u32::from(inp.u8()),
            1 => inp.u32(),
            _ => 256,
        },
    }
}

/// A budget from the input: at most 64 simulations (to bound the time of one execution), any
/// depth, any node limit, an optional deadline, no transition cap (see [`transition_cap`]).
pub fn budget(inp: &mut Input<'_>) -> Budget {
    Budget {
        max_simulations: u32::from(inp.u8() % 65),
        max_depth: inp.u16(),
        max_nodes: match inp.u8() % 3 {
            0 => u32::from(inp.u8()),
            1 => inp.u32(),
            _ => u32::MAX,
        },
        max_transitions: u32::MAX,
        deadline: (inp.u8() % 2 == 1).then(|| u64::from(inp.u8())),
    }
}

/// A transition cap from the input, read after everything else so that inputs written before
/// the cap existed keep their meaning: tags 1, 2 and 3 give a u8, u16 or u32 cap, anything else
/// (an exhausted input reads 0) none.
pub fn transition_cap(inp: &mut Input<'_>) -> u32 {
    match inp.u8() {
        1 => u32::from(inp.u8()),
        2 => u32::from(inp.u16()),
        3 => inp.u32(),
        _ => u32::MAX,
    }
}

const PN: usize = 48;
const PE: usize = 96;
const PP: usize = 128;

/// The planning agents of `plan_step`: a belief of 16 particles and a tiny arena (48 nodes,
/// 96 edges, 128 tree particles for POMCPOW).
type FuzzAgent<P, B, const PT: usize> =
    Agent<P, B, ParticleBelief<<P as Problem>::State, 16>, PN, PE, PT>;

/// Configures `agent` (the configuration may be invalid), starts it with `n` particles drawn
/// by `prior` from the generator seeded with `seed`, decides once and checks the decision.
fn check_plan<P, B, const PT: usize>(
    p: &P,
    agent: &mut FuzzAgent<P, B, PT>,
    cfg: &SearchConfig,
    budget: &Budget,
    n: usize,
    seed: u64,
    prior: impl FnMut(&mut Rng) -> P::State,
) where
    P: Problem,
    B: Branching<P>,
{
    // A refused configuration is refused whole, before anything else.
    let configured = agent.configure(*cfg, *budget);
    if let Err(e) = cfg.validate() {
        assert_eq!(configured, Err(AgentError::Config(e)));
        assert_eq!(agent.start(seed, n, prior), Err(AgentError::NotConfigured));
        return;
    }
    assert_eq!(configured, Ok(()));
    agent.start(seed, n, prior).unwrap();
    let s0 = agent.belief().states()[0];
    let mut ticks = Counter::default();
    // The scenarios' action counts and safe actions are in range: decide never refuses.
    let d = agent.decide(p, &mut ticks).unwrap();
    let na = p.num_actions();
    assert!(usize::from(d.action) < na, "action {} of {na}", d.action);
    let safe = p.safe_action(&s0);
    if budget.max_nodes == 0 {
        assert_eq!(d.fallback, Some(Fallback::Search(PlanError::NoRoom)));
    }
    match d.fallback {
        None => assert!(
            d.stats.edges > 0,
            "a search action without a root edge: {d:?}"
        ),
        Some(Fallback::Search(e)) => {
            // The only refusal left to the search: no room for the root.
            assert_eq!(e, PlanError::NoRoom);
            assert_eq!(budget.max_nodes, 0);
        }
        Some(Fallback::NoSimulation) => assert!(budget.max_nodes > 0),
        // Only a memory upset during the search can produce an action outside the legal set.
        Some(Fallback::IllegalAction) => panic!("an illegal search action without an upset: {d:?}"),
    }
    if d.fallback.is_some() {
        assert_eq!(
            d.action, safe,
            "a fallback that is not the safe action: {d:?}"
        );
        assert_eq!(d.q, 0.0);
    }
    let legal = match p.legal_actions(&s0) & all_actions(na) {
        0 => all_actions(na),
        m => m,
    };
    // Every returned action is legal, including the fallback (a bug this target found when
    // the fallback was a random move: regression input fuzz/regressions/plan_step/, test
    // `hostile_budgets::fallback_action_is_legal`).
    if !p.is_terminal(&s0) {
        assert!(
            legal & (1 << d.action) != 0,
            "illegal action {} (mask {legal:#b}), {:?}",
            d.action,
            d.stats
        );
    }
    assert!(d.q.is_finite(), "q {}", d.q);
    let st = d.stats;
    assert!(st.simulations <= budget.max_simulations);
    assert!(st.nodes <= budget.max_nodes.min(PN as u32) && st.edges <= PE as u32);
    assert!(st.particles <= PT as u32);
    let tree = agent.tree();
    assert!(tree.nodes_used() as usize <= PN && tree.edges_used() as usize <= PE);
    assert!(tree.particles_used() as usize <= PT);
    let depth = u32::from(budget.max_depth).min(MAX_SEARCH_DEPTH as u32);
    assert!(
        st.transitions <= st.simulations * depth,
        "{} transitions for {} simulations of depth {depth}",
        st.transitions,
        st.simulations
    );
    assert!(u32::from(st.max_depth) <= depth);
    assert!(
        st.transitions <= budget.max_transitions,
        "{} transitions over the cap {}",
        st.transitions,
        budget.max_transitions
    );
    if st.stop == StopReason::Transitions {
        assert!(st.transitions + depth > budget.max_transitions);
    }
    if let Some(dl) = budget.deadline {
        // One tick is read when the search starts and one per simulation started (plus the
        // stop check), so a deadline of `dl` reads admits `dl - 1` simulations.
        assert!(u64::from(st.simulations) <= dl);
        if st.stop == StopReason::Deadline {
            assert!(u64::from(st.simulations) == dl.saturating_sub(1));
        }
    }
}

/// One decision of the SHM or POMCPOW agent on RS(7,8) or Cuprite under a configuration and
/// budget from the input, in a tiny arena (48 nodes, 96 edges, 128 particles).
pub fn plan_step(data: &[u8]) {
    let mut inp = Input::new(data);
    let sel = inp.u8();
    let cfg = config(&mut inp);
    let mut budget = budget(&mut inp);
    let n = usize::from(inp.u8() % 16) + 1;
    let seed = inp.u64();
    if sel & 1 == 0 {
        let p = RockSample::rs_7_8();
        let rover = Cell::new(inp.u8() % 7, inp.u8() % 7);
        budget.max_transitions = transition_cap(&mut inp);
        let prior = |r: &mut Rng| {
            let mut s = p.sample_initial(r);
            s.rover = rover;
            s
        };
        if sel & 2 == 0 {
            let mut a: Box<ShmAgent<RockSample, 16, PN, PE>> = Box::new(Agent::new(ShmBranching));
            check_plan(&p, &mut *a, &cfg, &budget, n, seed, prior);
        } else {
            let mut a: Box<PomcpowAgent<RockSample, 16, PN, PE, PP>> =
                Box::new(Agent::new(ContinuousBranching));
            check_plan(&p, &mut *a, &cfg, &budget, n, seed, prior);
        }
    } else {
        let p = cuprite_problem();
        let rover = Cell::new(inp.u8() % cuprite::GRID, inp.u8() % cuprite::GRID);
        let t0 = inp.u8() % (cuprite::BUDGET + 1);
        budget.max_transitions = transition_cap(&mut inp);
        let prior = |r: &mut Rng| {
            let mut s = p.sample_initial(r);
            s.rover = rover;
            s.t = t0;
            s.done = rover == cuprite::GOAL;
            s
        };
        if sel & 2 == 0 {
            let mut a: Box<ShmAgent<Cuprite, 16, PN, PE>> = Box::new(Agent::new(ShmBranching));
            check_plan(p, &mut *a, &cfg, &budget, n, seed, prior);
        } else {
            let mut a: Box<PomcpowAgent<Cuprite, 16, PN, PE, PP>> =
                Box::new(Agent::new(ContinuousBranching));
            check_plan(p, &mut *a, &cfg, &budget, n, seed, prior);
        }
    }
}

/// Fuzz target `shard_file`: any bytes as the text of a shard file (`shm_shard::file::parse`,
/// what every merge reads from outside). Properties: no panic; a file that is accepted
/// renders back (`render`) to a file that parses to the same header and records.
pub fn shard_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok((header, records)) = shm_shard::file::parse("fuzz", text) {
        let again =
            shm_shard::file::render(&header, &records).expect("an accepted shard file renders");
        let back = shm_shard::file::parse("fuzz", &again).expect("a rendered shard file parses");
        assert_eq!(back, (header, records), "render/parse round trip");
    }
}
