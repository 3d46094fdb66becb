//! Mission checkpoints: save the state of a running mission and resume it exactly.
//!
//! A checkpoint holds everything the remaining decisions depend on:
//!
//! * the execution belief: its particles, their weights and whether it is in its equally
//!   weighted form (that flag selects the sampling path, so it is part of the state);
//! * the agent's random-number generator (the 16 state bytes of xoshiro128++);
//! * the step count;
//! * optionally, for simulations, the world: the true state and the world's generator;
//! * a caller-chosen `tag` (a mission or scenario identifier), so that a checkpoint of one
//!   mission is never resumed as another.
//!
//! It is written as a [`BlobKind::Checkpoint`] frame of the [`crate::codec`] (magic, version,
//! kind, length, CRC-32), so truncation, padding and bit flips are caught before any payload
//! byte is read. The payload is postcard:
//!
//! ```text
//! tag: u32 (varint) | step: u32 (varint) | agent_rng: [u8; 16]
//! world: Option<(S, [u8; 16])> | uniform: bool | len: u32 (varint)
//! len × S | len × f32 (little-endian)
//! ```
//!
//! [`load`] validates everything before it touches the caller's belief: the frame, the tag,
//! `0 < len ≤ N`, every state through [`Problem::is_valid_state`], the weights (finite,
//! non-negative, summing to 1 within [`WEIGHT_SUM_TOLERANCE`]; exactly `1/len` each when the
//! belief is marked uniform), non-zero generator states, and that no byte is left over. On any
//! error the belief is left untouched.
//!
//! Nothing here allocates and nothing holds a second copy of the belief: [`load`] decodes the
//! particles twice, once to validate them and once into the belief.
//!
//! ## Exactness
//! The belief is restored with [`ParticleBelief::restore`]: states, weights and the uniform
//! flag exactly as saved, without renormalising, so a resumed mission makes exactly the
//! decisions the uninterrupted one would have made.
//!
//! ## The generator
//! The agent's generator is the project's own xoshiro128++ ([`crate::rng::Rng`]), whose 16
//! state bytes are read and written through [`Rng::to_bytes`] and [`Rng::from_bytes`].

use core::fmt;

use serde::de::DeserializeOwned;
use serde::ser::SerializeTuple;
use serde::{Deserialize, Serialize, Serializer};

use crate::belief::{
    check_hierarchical, check_marginals, Belief, FactoredBelief, FactoredProblem,
    HierarchicalBelief, HierarchicalProblem, ParticleBelief,
};
use crate::codec::{self, BlobKind, CodecError};
use crate::problem::{ConstInit, Problem};
use crate::rng::Rng;

/// Largest accepted |Σ wᵢ − 1| of the saved weights.
pub const WEIGHT_SUM_TOLERANCE: f32 = 1e-3;

/// Bytes of a checkpoint frame other than the states: frame, header (with the world's
/// generator, without its state) and one weight per particle.
///
/// A checkpoint of `n` particles with states of at most `s` postcard bytes fits in
/// `max_len(s, n)` bytes.
pub const fn max_len(state_max_bytes: usize, n: usize) -> usize {
    // tag 5 + step 5 + rng 16 + option tag 1 + world rng 16 + uniform 1 + len 5 = 49.
    codec::FRAME_OVERHEAD + 49 + state_max_bytes + n * (state_max_bytes + 4)
}

/// Why a checkpoint could not be written or read. On a read error the belief is untouched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CheckpointError {
    /// The frame is damaged or of another kind, the output buffer is too small, or the payload
    /// does not decode ([`CodecError::Malformed`], also for trailing payload bytes).
    Codec(CodecError),
    /// The checkpoint belongs to another mission (its tag differs).
    WrongTag,
    /// The checkpoint holds no particle.
    Empty,
    /// The checkpoint holds more particles than the belief's capacity.
    Capacity,
    /// A weight is negative or not finite, the weights do not sum to one, or a belief marked
    /// uniform has unequal weights.
    BadWeights,
    /// A particle or the true state is not a valid state of the scenario.
    InvalidState,
    /// A generator state is all zero (xoshiro128++ cannot be in that state).
    BadRng,
    /// The checkpoint holds another kind of belief (particles where a factored belief was
    /// expected).
    OtherBelief,
}

impl fmt::Display for CheckpointError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Codec(e) => write!(f, "checkpoint frame: {e}"),
            Self::WrongTag => f.write_str("checkpoint belongs to another mission"),
            Self::Empty => f.write_str("checkpoint holds no particle"),
            Self::Capacity => f.write_str("checkpoint holds more particles than the belief"),
            Self::BadWeights => f.write_str("checkpoint weights are not a distribution"),
            Self::InvalidState => f.write_str("checkpoint holds an invalid state"),
            Self::BadRng => f.write_str("checkpoint generator state is zero"),
            Self::OtherBelief => f.write_str("checkpoint holds another kind of belief"),
        }
    }
}

impl core::error::Error for CheckpointError {}

impl From<CodecError> for CheckpointError {
    fn from(e: CodecError) -> Self {
        Self::Codec(e)
    }
}

/// Everything of a mission besides its belief.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission<S> {
    /// The caller's mission identifier, checked on load.
    pub tag: u32,
    /// Steps executed so far.
    pub step: u32,
    /// The generator the planner and the belief update draw from.
    pub agent_rng: Rng,
    /// For simulations: the true state and the generator of the simulated world.
    pub world: Option<(S, Rng)>,
}

#[derive(Serialize, Deserialize)]
struct Header<S> {
    tag: u32,
    step: u32,
    agent_rng: [u8; 16],
    world: Option<(S, [u8; 16])>,
    uniform: bool,
    len: u32,
}

/// A slice written as a postcard tuple: its elements back to back, no length prefix (the
/// length is in the header).
struct Elems<'a, T>(&'a [T]);

impl<T: Serialize> Serialize for Elems<'_, T> {
    fn serialize<Z: Serializer>(&self, ser: Z) -> Result<Z::Ok, Z::Error> {
        let mut t = ser.serialize_tuple(self.0.len())?;
        for x in self.0 {
            t.serialize_element(x)?;
        }
        t.end()
    }
}

struct Out<'a, S> {
    header: Header<S>,
    states: &'a [S],
    weights: &'a [f32],
}

impl<S: Serialize> Serialize for Out<'_, S> {
    fn serialize<Z: Serializer>(&self, ser: Z) -> Result<Z::Ok, Z::Error> {
        let mut t = ser.serialize_tuple(3)?;
        t.serialize_element(&self.header)?;
        t.serialize_element(&Elems(self.states))?;
        t.serialize_element(&Elems(self.weights))?;
        t.end()
    }
}

/// Writes `belief` and `mission` as a [`BlobKind::Checkpoint`] frame at the start of `buf`;
/// returns the frame length. Reads only: the belief and the generators are not advanced.
///
/// # Errors
/// [`CheckpointError::Codec`]`(`[`CodecError::BufferTooSmall`]`)` if the frame does not fit
/// (see [`max_len`]); [`CheckpointError::Empty`] for an empty belief;
/// [`CheckpointError::BadRng`] if a generator is the unseeded placeholder.
pub fn save<S, const N: usize>(
    belief: &ParticleBelief<S, N>,
    mission: &Mission<S>,
    buf: &mut [u8],
) -> Result<usize, CheckpointError>
where
    S: ConstInit + Serialize + fmt::Debug,
{
    if belief.is_empty() {
        return Err(CheckpointError::Empty);
    }
    let len = u32::try_from(belief.len()).map_err(|_| CheckpointError::Capacity)?;
    let world = world_bytes(mission)?;
    let header = Header {
        tag: mission.tag,
        step: mission.step,
        agent_rng: rng_state(&mission.agent_rng)?,
        world,
        uniform: belief.is_uniform(),
        len,
    };
    let out = Out {
        header,
        states: belief.states(),
        weights: belief.weights(),
    };
    Ok(codec::encode(BlobKind::Checkpoint, &out, buf)?)
}

/// Reads a checkpoint written by [`save`] for the mission `tag`, validates it completely, and
/// only then replaces `belief` by the saved particles. Returns the rest of the mission.
///
/// # Errors
/// See [`CheckpointError`]; the belief is untouched on every error.
pub fn load<P, const N: usize>(
    problem: &P,
    tag: u32,
    buf: &[u8],
    belief: &mut ParticleBelief<P::State, N>,
) -> Result<Mission<P::State>, CheckpointError>
where
    P: Problem,
    P::State: DeserializeOwned,
{
    let payload = codec::check_frame(BlobKind::Checkpoint, buf)?;
    let (header, rest) = take::<Header<P::State>>(payload).map_err(|e| {
        // A factored checkpoint has its marker (2) where this header has a bool.
        match take::<FactoredHeader<P::State>>(payload) {
            Ok((h, _)) if h.marker == FACTORED_MARKER => CheckpointError::OtherBelief,
            _ => e,
        }
    })?;
    if header.tag != tag {
        return Err(CheckpointError::WrongTag);
    }
    let len = usize::try_from(header.len).map_err(|_| CheckpointError::Capacity)?;
    if len == 0 {
        return Err(CheckpointError::Empty);
    }
    if len > N {
        return Err(CheckpointError::Capacity);
    }
    let agent_rng = rng_from_state(header.agent_rng)?;
    let world = world_from_bytes(problem, header.world)?;
    // Two passes over the particles, so that no second copy of the belief is ever held (on a
    // microcontroller that copy would double the belief's RAM, on the stack): the first decodes
    // and validates everything, the second decodes the same bytes again into the belief. The
    // decoder is a pure function of the bytes, so the second pass cannot fail where the first
    // succeeded, and the belief is untouched on every error.
    let weights_at = validate_particles(problem, rest, len, header.uniform)?;
    let mut states_in = rest;
    let mut weights_in = weights_at;
    let filled = belief.restore_with(len, header.uniform, |_| {
        let (s, r) = take::<P::State>(states_in).ok()?;
        states_in = r;
        let (w, r) = take::<f32>(weights_in).ok()?;
        weights_in = r;
        Some((s, w))
    });
    if !filled {
        return Err(CheckpointError::BadWeights);
    }
    Ok(Mission {
        tag: header.tag,
        step: header.step,
        agent_rng,
        world,
    })
}

fn take<T: DeserializeOwned>(bytes: &[u8]) -> Result<(T, &[u8]), CheckpointError> {
    postcard::take_from_bytes::<T>(bytes).map_err(|_| CheckpointError::Codec(CodecError::Malformed))
}

/// Pass one of [`load`]: decodes `len` states (each valid) and `len` weights (finite,
/// non-negative, summing to 1 within [`WEIGHT_SUM_TOLERANCE`], all equal to 1/len when
/// `uniform`) from `bytes`, which must hold nothing else. Returns the bytes at the weights.
fn validate_particles<'a, P: Problem>(
    problem: &P,
    bytes: &'a [u8],
    len: usize,
    uniform: bool,
) -> Result<&'a [u8], CheckpointError>
where
    P::State: DeserializeOwned,
{
    let mut rest = bytes;
    for _ in 0..len {
        let (s, r) = take::<P::State>(rest)?;
        if !problem.is_valid_state(&s) {
            return Err(CheckpointError::InvalidState);
        }
        rest = r;
    }
    let weights_at = rest;
    let w0 = 1.0 / len as f32;
    let mut total = 0.0f32;
    for _ in 0..len {
        let (w, r) = take::<f32>(rest)?;
        if !w.is_finite() || w < 0.0 || (uniform && w.to_bits() != w0.to_bits()) {
            return Err(CheckpointError::BadWeights);
        }
        total += w;
        rest = r;
    }
    if !rest.is_empty() {
        return Err(CheckpointError::Codec(CodecError::Malformed));
    }
    // The terms are finite and non-negative, so `total` is not NaN (it may be +∞).
    if (total - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
        return Err(CheckpointError::BadWeights);
    }
    Ok(weights_at)
}

/// A belief the agent can checkpoint: [`ParticleBelief`] (the format above) and
/// [`FactoredBelief`] (see [`save_factored`]).
pub trait Checkpointed<P: Problem>: Belief<P> {
    /// Writes the belief and `mission` as a checkpoint frame at the start of `buf`; returns
    /// the frame length.
    ///
    /// # Errors
    /// As [`save`].
    fn save_to(
        &self,
        mission: &Mission<P::State>,
        buf: &mut [u8],
    ) -> Result<usize, CheckpointError>;

    /// Validates the checkpoint in `buf` for mission `tag` completely, then replaces the belief
    /// and returns the rest of the mission; on any error the belief is untouched.
    ///
    /// # Errors
    /// As [`load`].
    fn load_from(
        &mut self,
        problem: &P,
        tag: u32,
        buf: &[u8],
    ) -> Result<Mission<P::State>, CheckpointError>;
}

impl<P, const N: usize> Checkpointed<P> for ParticleBelief<P::State, N>
where
    P: Problem,
    P::State: Serialize + DeserializeOwned,
{
    fn save_to(
        &self,
        mission: &Mission<P::State>,
        buf: &mut [u8],
    ) -> Result<usize, CheckpointError> {
        save(self, mission, buf)
    }

    fn load_from(
        &mut self,
        problem: &P,
        tag: u32,
        buf: &[u8],
    ) -> Result<Mission<P::State>, CheckpointError> {
        load(problem, tag, buf, self)
    }
}

/// The marker a factored checkpoint carries where a particle checkpoint has its `uniform`
/// flag: postcard decodes a `bool` only from 0 or 1, so a particle loader refuses a factored
/// checkpoint, and a factored loader refuses a particle one ([`CheckpointError::OtherBelief`]).
const FACTORED_MARKER: u8 = 2;

/// The marker of a [`HierarchicalBelief`] checkpoint (see [`save_hierarchical`]): the belief
/// format's version, so that a factored loader refuses it and the other way round.
const HIERARCHICAL_MARKER: u8 = 3;

/// Largest factored checkpoint: frame, the header of [`max_len`], the observable state, two
/// counts and `F·K` probabilities.
pub const fn max_len_factored(state_max_bytes: usize, factors: usize, values: usize) -> usize {
    // tag 5 + step 5 + rng 16 + option tag 1 + world rng 16 + marker 1 + counts 5 + 5 = 54.
    codec::FRAME_OVERHEAD + 54 + 2 * state_max_bytes + 4 * factors * values
}

#[derive(Serialize, Deserialize)]
struct FactoredHeader<S> {
    tag: u32,
    step: u32,
    agent_rng: [u8; 16],
    world: Option<(S, [u8; 16])>,
    marker: u8,
    observable: S,
    factors: u32,
    values: u32,
}

/// Writes a [`FactoredBelief`] and `mission` as a [`BlobKind::Checkpoint`] frame:
///
/// ```text
/// tag | step | agent_rng: [u8; 16] | world: Option<(S, [u8; 16])> | marker: u8 = 2
/// observable: S | F: u32 (varint) | K: u32 (varint) | F·K × f32 (row by row)
/// ```
///
/// # Errors
/// [`CheckpointError::Codec`]`(`[`CodecError::BufferTooSmall`]`)` if the frame does not fit
/// (see [`max_len_factored`]); [`CheckpointError::Empty`] for a belief not started;
/// [`CheckpointError::BadRng`] for an unseeded generator.
pub fn save_factored<S, const F: usize, const K: usize>(
    belief: &FactoredBelief<S, F, K>,
    mission: &Mission<S>,
    buf: &mut [u8],
) -> Result<usize, CheckpointError>
where
    S: ConstInit + Serialize,
{
    if !belief.is_started() {
        return Err(CheckpointError::Empty);
    }
    let world = world_bytes(mission)?;
    let header = FactoredHeader {
        tag: mission.tag,
        step: mission.step,
        agent_rng: rng_state(&mission.agent_rng)?,
        world,
        marker: FACTORED_MARKER,
        observable: *belief.observable(),
        factors: F as u32,
        values: K as u32,
    };
    let out = FactoredOut {
        header,
        marginals: belief.marginals(),
    };
    Ok(codec::encode(BlobKind::Checkpoint, &out, buf)?)
}

struct FactoredOut<'a, S, const F: usize, const K: usize> {
    header: FactoredHeader<S>,
    marginals: &'a [[f32; K]; F],
}

impl<S: Serialize, const F: usize, const K: usize> Serialize for FactoredOut<'_, S, F, K> {
    fn serialize<Z: Serializer>(&self, ser: Z) -> Result<Z::Ok, Z::Error> {
        let mut t = ser.serialize_tuple(1 + F)?;
        t.serialize_element(&self.header)?;
        for row in self.marginals {
            t.serialize_element(&Elems(row))?;
        }
        t.end()
    }
}

/// Reads a checkpoint written by [`save_factored`] for mission `tag`, validates it completely
/// (frame, tag, marker, factor and value counts equal to `F` and `K`, valid states, finite
/// non-negative marginals summing to one within
/// [`crate::belief::MARGINAL_SUM_TOLERANCE`], non-zero generators, no trailing byte), and only
/// then replaces `belief`.
///
/// # Errors
/// See [`CheckpointError`]; the belief is untouched on every error.
pub fn load_factored<P, const F: usize, const K: usize>(
    problem: &P,
    tag: u32,
    buf: &[u8],
    belief: &mut FactoredBelief<P::State, F, K>,
) -> Result<Mission<P::State>, CheckpointError>
where
    P: FactoredProblem<F, K>,
    P::State: DeserializeOwned,
{
    let payload = codec::check_frame(BlobKind::Checkpoint, buf)?;
    // A particle checkpoint of the same state type decodes as far as the marker, where it has
    // its `uniform` flag (0 or 1): refused below as another kind of belief.
    let (header, mut rest) = take::<FactoredHeader<P::State>>(payload)?;
    if header.tag != tag {
        return Err(CheckpointError::WrongTag);
    }
    if header.marker != FACTORED_MARKER {
        return Err(CheckpointError::OtherBelief);
    }
    if header.factors as usize != F || header.values as usize != K {
        return Err(CheckpointError::Capacity);
    }
    let agent_rng = rng_from_state(header.agent_rng)?;
    let world = world_from_bytes(problem, header.world)?;
    if !problem.is_valid_state(&header.observable) {
        return Err(CheckpointError::InvalidState);
    }
    let mut marginals = [[0.0f32; K]; F];
    for row in marginals.iter_mut() {
        for p in row.iter_mut() {
            let (v, r) = take::<f32>(rest)?;
            *p = v;
            rest = r;
        }
    }
    if !rest.is_empty() {
        return Err(CheckpointError::Codec(CodecError::Malformed));
    }
    check_marginals(&marginals).map_err(|_| CheckpointError::BadWeights)?;
    belief
        .restore(header.observable, marginals)
        .map_err(|_| CheckpointError::BadWeights)?;
    Ok(Mission {
        tag: header.tag,
        step: header.step,
        agent_rng,
        world,
    })
}

impl<P, const F: usize, const K: usize> Checkpointed<P> for FactoredBelief<P::State, F, K>
where
    P: FactoredProblem<F, K>,
    P::State: Serialize + DeserializeOwned,
{
    fn save_to(
        &self,
        mission: &Mission<P::State>,
        buf: &mut [u8],
    ) -> Result<usize, CheckpointError> {
        save_factored(self, mission, buf)
    }

    fn load_from(
        &mut self,
        problem: &P,
        tag: u32,
        buf: &[u8],
    ) -> Result<Mission<P::State>, CheckpointError> {
        load_factored(problem, tag, buf, self)
    }
}

/// Largest hierarchical checkpoint: that of [`max_len_factored`] for `H·F` factors, one more
/// count and the `H` weights.
pub const fn max_len_hierarchical(
    state_max_bytes: usize,
    hypotheses: usize,
    factors: usize,
    values: usize,
) -> usize {
    max_len_factored(state_max_bytes, hypotheses * factors, values) + 5 + 4 * hypotheses
}

/// Writes a [`HierarchicalBelief`] and `mission` as a [`BlobKind::Checkpoint`] frame:
///
/// ```text
/// tag | step | agent_rng: [u8; 16] | world: Option<(S, [u8; 16])> | marker: u8 = 3
/// observable: S | F: u32 (varint) | K: u32 (varint) | H: u32 (varint)
/// H × f32 (P(h | data)) | H·F·K × f32 (P(yᵢ = k | h, data), hypothesis by hypothesis)
/// ```
///
/// # Errors
/// As [`save_factored`] (see [`max_len_hierarchical`] for the size).
pub fn save_hierarchical<S, const H: usize, const F: usize, const K: usize>(
    belief: &HierarchicalBelief<S, H, F, K>,
    mission: &Mission<S>,
    buf: &mut [u8],
) -> Result<usize, CheckpointError>
where
    S: ConstInit + Serialize,
{
    if !belief.is_started() {
        return Err(CheckpointError::Empty);
    }
    let world = world_bytes(mission)?;
    let header = FactoredHeader {
        tag: mission.tag,
        step: mission.step,
        agent_rng: rng_state(&mission.agent_rng)?,
        world,
        marker: HIERARCHICAL_MARKER,
        observable: *belief.observable(),
        factors: F as u32,
        values: K as u32,
    };
    let out = HierarchicalOut {
        header,
        hypotheses: H as u32,
        posterior: belief.posterior(),
        marginals: belief.conditional_marginals(),
    };
    Ok(codec::encode(BlobKind::Checkpoint, &out, buf)?)
}

struct HierarchicalOut<'a, S, const H: usize, const F: usize, const K: usize> {
    header: FactoredHeader<S>,
    hypotheses: u32,
    posterior: &'a [f32; H],
    marginals: &'a [[[f32; K]; F]; H],
}

impl<S: Serialize, const H: usize, const F: usize, const K: usize> Serialize
    for HierarchicalOut<'_, S, H, F, K>
{
    fn serialize<Z: Serializer>(&self, ser: Z) -> Result<Z::Ok, Z::Error> {
        let mut t = ser.serialize_tuple(3 + H * F)?;
        t.serialize_element(&self.header)?;
        t.serialize_element(&self.hypotheses)?;
        t.serialize_element(&Elems(self.posterior))?;
        for rows in self.marginals {
            for row in rows {
                t.serialize_element(&Elems(row))?;
            }
        }
        t.end()
    }
}

/// Reads a checkpoint written by [`save_hierarchical`] for mission `tag`, validates it
/// completely (frame, tag, marker, the counts equal to `H`, `F` and `K`, valid states, the
/// posterior and every marginal a distribution within [`crate::belief::MARGINAL_SUM_TOLERANCE`],
/// non-zero generators, no trailing byte), and only then replaces `belief`.
///
/// # Errors
/// See [`CheckpointError`]; the belief is untouched on every error. A factored checkpoint is
/// [`CheckpointError::OtherBelief`].
pub fn load_hierarchical<P, const H: usize, const F: usize, const K: usize>(
    problem: &P,
    tag: u32,
    buf: &[u8],
    belief: &mut HierarchicalBelief<P::State, H, F, K>,
) -> Result<Mission<P::State>, CheckpointError>
where
    P: HierarchicalProblem<H, F, K>,
    P::State: DeserializeOwned,
{
    let payload = codec::check_frame(BlobKind::Checkpoint, buf)?;
    let (header, rest) = take::<FactoredHeader<P::State>>(payload)?;
    if header.tag != tag {
        return Err(CheckpointError::WrongTag);
    }
    if header.marker != HIERARCHICAL_MARKER {
        return Err(CheckpointError::OtherBelief);
    }
    let (hypotheses, mut rest) = take::<u32>(rest)?;
    if header.factors as usize != F || header.values as usize != K || hypotheses as usize != H {
        return Err(CheckpointError::Capacity);
    }
    let agent_rng = rng_from_state(header.agent_rng)?;
    let world = world_from_bytes(problem, header.world)?;
    if !problem.is_valid_state(&header.observable) {
        return Err(CheckpointError::InvalidState);
    }
    let mut posterior = [0.0f32; H];
    for p in posterior.iter_mut() {
        let (v, r) = take::<f32>(rest)?;
        *p = v;
        rest = r;
    }
    let mut marginals = [[[0.0f32; K]; F]; H];
    for rows in marginals.iter_mut() {
        for row in rows.iter_mut() {
            for p in row.iter_mut() {
                let (v, r) = take::<f32>(rest)?;
                *p = v;
                rest = r;
            }
        }
    }
    if !rest.is_empty() {
        return Err(CheckpointError::Codec(CodecError::Malformed));
    }
    check_hierarchical(&posterior, &marginals).map_err(|_| CheckpointError::BadWeights)?;
    belief
        .restore(header.observable, posterior, marginals)
        .map_err(|_| CheckpointError::BadWeights)?;
    Ok(Mission {
        tag: header.tag,
        step: header.step,
        agent_rng,
        world,
    })
}

impl<P, const H: usize, const F: usize, const K: usize> Checkpointed<P>
    for HierarchicalBelief<P::State, H, F, K>
where
    P: HierarchicalProblem<H, F, K>,
    P::State: Serialize + DeserializeOwned,
{
    fn save_to(
        &self,
        mission: &Mission<P::State>,
        buf: &mut [u8],
    ) -> Result<usize, CheckpointError> {
        save_hierarchical(self, mission, buf)
    }

    fn load_from(
        &mut self,
        problem: &P,
        tag: u32,
        buf: &[u8],
    ) -> Result<Mission<P::State>, CheckpointError> {
        load_hierarchical(problem, tag, buf, self)
    }
}

/// The world of `mission` as saved: its state and its generator's state bytes.
fn world_bytes<S: Copy>(mission: &Mission<S>) -> Result<Option<(S, [u8; 16])>, CheckpointError> {
    match &mission.world {
        Some((s, rng)) => Ok(Some((*s, rng_state(rng)?))),
        None => Ok(None),
    }
}

/// The saved world, vetted: a valid state of the scenario and a non-zero generator.
fn world_from_bytes<P: Problem>(
    problem: &P,
    world: Option<(P::State, [u8; 16])>,
) -> Result<Option<(P::State, Rng)>, CheckpointError> {
    match world {
        Some((s, bytes)) => {
            if !problem.is_valid_state(&s) {
                return Err(CheckpointError::InvalidState);
            }
            Ok(Some((s, rng_from_state(bytes)?)))
        }
        None => Ok(None),
    }
}

/// The generator for saved state bytes.
///
/// # Errors
/// [`CheckpointError::BadRng`] for the all-zero state, which xoshiro128++ cannot leave.
pub fn rng_from_state(bytes: [u8; 16]) -> Result<Rng, CheckpointError> {
    Rng::from_bytes(bytes).ok_or(CheckpointError::BadRng)
}

/// The 16 state bytes of a generator ([`Rng::to_bytes`]).
///
/// # Errors
/// [`CheckpointError::BadRng`] for the unseeded placeholder, which could not be loaded back.
pub fn rng_state(rng: &Rng) -> Result<[u8; 16], CheckpointError> {
    if rng.is_unseeded() {
        return Err(CheckpointError::BadRng);
    }
    Ok(rng.to_bytes())
}

#[cfg(test)]
mod format_tests;

#[cfg(test)]
mod hierarchical_tests;

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::rng::rng_from_seed;
    use rand_core::RngCore;

    #[test]
    fn rng_state_roundtrips_and_continues_the_stream() {
        for seed in 0..200 {
            let mut g = rng_from_seed(seed);
            for _ in 0..seed {
                g.next_u32();
            }
            let bytes = rng_state(&g).unwrap();
            let mut h = rng_from_state(bytes).unwrap();
            assert_eq!(h, g);
            for _ in 0..16 {
                assert_eq!(h.next_u32(), g.next_u32());
            }
        }
        assert_eq!(rng_from_state([0; 16]), Err(CheckpointError::BadRng));
    }
}
