//! The checkpoint format's promises: the bounds [`max_len`] and [`max_len_factored`] are the
//! largest frames (met exactly by the largest header), the weights are checked one by one
//! before the belief is touched, and a factored checkpoint refuses another shape.

#![allow(clippy::unwrap_used, clippy::float_cmp)]

extern crate std;

use super::*;
use crate::rng::rng_from_seed;
use crate::test_problems::Coins;

fn largest_mission() -> Mission<u8> {
    // Every varint at its widest (5 bytes) and a world: the header of the bound.
    Mission {
        tag: u32::MAX,
        step: u32::MAX,
        agent_rng: rng_from_seed(1),
        world: Some((3, rng_from_seed(2))),
    }
}

#[test]
fn max_len_is_met_by_the_widest_header_and_a_one_byte_count() {
    for n in [1usize, 5, 100] {
        let mut b = ParticleBelief::<u8, 100>::new();
        let states: std::vec::Vec<u8> = (0..n).map(|i| (i % 4) as u8).collect();
        let weights = std::vec![1.0f32; n];
        b.set_weighted(&states, &weights).unwrap();
        let mut buf = std::vec![0u8; max_len(1, n)];
        let len = save(&b, &largest_mission(), &mut buf).unwrap();
        // The particle count below 128 takes one varint byte of the five the bound allows.
        assert_eq!(len, max_len(1, n) - 4, "{n} particles");
        assert_eq!(
            save(&b, &largest_mission(), &mut buf[..len - 1]),
            Err(CheckpointError::Codec(CodecError::BufferTooSmall))
        );
    }
    assert_eq!(max_len(0, 0), codec::FRAME_OVERHEAD + 49);
    assert_eq!(max_len(3, 10), codec::FRAME_OVERHEAD + 49 + 3 + 10 * 7);
}

#[test]
fn max_len_factored_is_met_by_the_widest_header_and_one_byte_counts() {
    let p = Coins::new();
    let mut b = FactoredBelief::<u8, 2, 2>::new();
    b.start(&p, 0).unwrap();
    let mut buf = [0u8; 256];
    let len = save_factored(&b, &largest_mission(), &mut buf).unwrap();
    // Two counts of one byte each where the bound allows five.
    assert_eq!(len, max_len_factored(1, 2, 2) - 8);
    assert_eq!(max_len_factored(0, 0, 0), codec::FRAME_OVERHEAD + 54);
    assert_eq!(
        max_len_factored(2, 3, 5),
        codec::FRAME_OVERHEAD + 54 + 4 + 60
    );
    let mut back = FactoredBelief::<u8, 2, 2>::new();
    let m = load_factored(&p, u32::MAX, &buf[..len], &mut back).unwrap();
    assert_eq!(back.marginals(), b.marginals());
    assert_eq!(m.step, u32::MAX);
    assert_eq!(m.world.map(|(s, _)| s), Some(3));
}

#[test]
fn a_factored_checkpoint_refuses_another_shape_and_an_unstarted_belief_is_not_saved() {
    let p = Coins::new();
    let mut two = FactoredBelief::<u8, 2, 2>::new();
    let mut buf = [0u8; 256];
    assert_eq!(
        save_factored(&two, &largest_mission(), &mut buf),
        Err(CheckpointError::Empty)
    );
    two.start(&p, 0).unwrap();
    let len = save_factored(&two, &largest_mission(), &mut buf).unwrap();
    let mut one = FactoredBelief::<u8, 1, 2>::new();
    assert_eq!(
        load_factored(&p, u32::MAX, &buf[..len], &mut one).map(|_| ()),
        Err(CheckpointError::Capacity)
    );
    assert!(!one.is_started());
    one.start(&p, 0).unwrap();
    let len = save_factored(&one, &largest_mission(), &mut buf).unwrap();
    let mut again = FactoredBelief::<u8, 2, 2>::new();
    assert_eq!(
        load_factored(&p, u32::MAX, &buf[..len], &mut again).map(|_| ()),
        Err(CheckpointError::Capacity)
    );
    assert!(!again.is_started());
}

/// A particle checkpoint payload written field by field, to put weights in it that no belief
/// would hold.
fn frame(uniform: bool, states: [u8; 2], weights: [f32; 2]) -> std::vec::Vec<u8> {
    let payload = (
        7u32,
        0u32,
        rng_from_seed(1).to_bytes(),
        None::<(u8, [u8; 16])>,
        uniform,
        2u32,
        states,
        weights,
    );
    let mut buf = std::vec![0u8; 128];
    let n = codec::encode(BlobKind::Checkpoint, &payload, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

#[test]
fn each_weight_is_checked_before_the_belief_is_touched() {
    let p = Coins::new();
    let mut b = ParticleBelief::<u8, 4>::new();
    b.set_weighted(&[1, 2, 3], &[0.2, 0.3, 0.5]).unwrap();
    let before = (b.states().to_vec(), b.weights().to_vec());
    for (uniform, w) in [
        (false, [f32::NAN, 1.0]),
        (false, [f32::INFINITY, 0.0]),
        (false, [-0.5, 1.5]),
        (false, [0.25, 0.25]),
        (true, [0.25, 0.75]),
    ] {
        let buf = frame(uniform, [0, 1], w);
        assert_eq!(
            load(&p, 7, &buf, &mut b).map(|_| ()),
            Err(CheckpointError::BadWeights),
            "{w:?} (uniform {uniform})"
        );
        assert_eq!((b.states().to_vec(), b.weights().to_vec()), before);
    }
    // A zero weight is a weight: accepted, and restored as it was.
    load(&p, 7, &frame(false, [0, 1], [0.0, 1.0]), &mut b).unwrap();
    assert_eq!(b.weights(), &[0.0, 1.0]);
    load(&p, 7, &frame(true, [2, 3], [0.5, 0.5]), &mut b).unwrap();
    assert_eq!(b.states(), &[2, 3]);
    assert!(b.is_uniform());
    // Within the tolerance of one.
    load(
        &p,
        7,
        &frame(false, [0, 1], [0.5, 0.5 + WEIGHT_SUM_TOLERANCE / 2.0]),
        &mut b,
    )
    .unwrap();
    assert_eq!(
        load(
            &p,
            7,
            &frame(false, [0, 1], [0.5, 0.5 + 2.0 * WEIGHT_SUM_TOLERANCE]),
            &mut b
        )
        .map(|_| ()),
        Err(CheckpointError::BadWeights)
    );
}

/// A particle frame with `flag` where the `uniform` bool goes: 0 and 1 are particle
/// checkpoints, 2 is the factored marker, anything else is no checkpoint at all.
fn frame_with_flag(flag: u8) -> std::vec::Vec<u8> {
    let payload = (
        7u32,
        0u32,
        rng_from_seed(1).to_bytes(),
        None::<(u8, [u8; 16])>,
        flag,
        2u32,
        [0u8, 1],
        [0.5f32, 0.5],
    );
    let mut buf = std::vec![0u8; 128];
    let n = codec::encode(BlobKind::Checkpoint, &payload, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

#[test]
fn only_the_factored_marker_makes_an_undecodable_particle_header_another_belief() {
    let p = Coins::new();
    let mut b = ParticleBelief::<u8, 4>::new();
    assert!(load(&p, 7, &frame_with_flag(1), &mut b).is_ok());
    assert_eq!(
        load(&p, 7, &frame_with_flag(2), &mut b).map(|_| ()),
        Err(CheckpointError::OtherBelief)
    );
    assert_eq!(
        load(&p, 7, &frame_with_flag(3), &mut b).map(|_| ()),
        Err(CheckpointError::Codec(CodecError::Malformed))
    );
}

#[test]
fn every_checkpoint_error_says_what_happened() {
    use std::string::ToString;
    let all = [
        CheckpointError::Codec(CodecError::Truncated),
        CheckpointError::WrongTag,
        CheckpointError::Empty,
        CheckpointError::Capacity,
        CheckpointError::BadWeights,
        CheckpointError::InvalidState,
        CheckpointError::BadRng,
        CheckpointError::OtherBelief,
    ];
    let texts: std::vec::Vec<std::string::String> = all.iter().map(ToString::to_string).collect();
    for (i, t) in texts.iter().enumerate() {
        assert!(t.len() > 10, "{:?}: {t:?}", all[i]);
        assert!(!texts[..i].contains(t), "two errors read {t:?}");
    }
    assert!(texts[0].contains(&CodecError::Truncated.to_string()));
}
