//! The hierarchical checkpoint: it round-trips bit for bit within its bound, refuses another
//! shape or kind of belief, and leaves the belief untouched on every error.

#![allow(clippy::unwrap_used, clippy::float_cmp)]

use super::*;
use crate::belief::UpdateEvent;
use crate::rng::rng_from_seed;
use crate::test_problems::Coins;

fn mission() -> Mission<u8> {
    Mission {
        tag: u32::MAX,
        step: u32::MAX,
        agent_rng: rng_from_seed(1),
        world: Some((3, rng_from_seed(2))),
    }
}

fn updated() -> HierarchicalBelief<u8, 2, 2, 2> {
    let p = Coins::new();
    let mut b = HierarchicalBelief::<u8, 2, 2, 2>::new();
    b.start(&p, 4);
    assert_eq!(
        b.condition(0, &[libm::logf(0.2), libm::logf(0.8)]),
        UpdateEvent::Normal
    );
    b
}

#[test]
fn it_round_trips_exactly_within_its_bound() {
    let p = Coins::new();
    let b = updated();
    let mut buf = [0u8; 256];
    let len = save_hierarchical(&b, &mission(), &mut buf).unwrap();
    // Three counts of one byte where the bound allows five.
    assert_eq!(len, max_len_hierarchical(1, 2, 2, 2) - 12);
    assert_eq!(
        save_hierarchical(&b, &mission(), &mut buf[..len - 1]),
        Err(CheckpointError::Codec(CodecError::BufferTooSmall))
    );
    let mut back = HierarchicalBelief::<u8, 2, 2, 2>::new();
    let m = load_hierarchical(&p, u32::MAX, &buf[..len], &mut back).unwrap();
    assert_eq!(m, mission());
    assert_eq!(
        back.posterior().map(f32::to_bits),
        b.posterior().map(f32::to_bits)
    );
    assert_eq!(back.conditional_marginals(), b.conditional_marginals());
    assert_eq!(back.observable(), b.observable());
    assert_eq!(
        save_hierarchical(
            &HierarchicalBelief::<u8, 2, 2, 2>::new(),
            &mission(),
            &mut buf
        ),
        Err(CheckpointError::Empty)
    );
}

#[test]
fn another_kind_or_shape_is_refused_and_the_belief_is_untouched() {
    let p = Coins::new();
    let b = updated();
    let mut buf = [0u8; 256];
    let len = save_hierarchical(&b, &mission(), &mut buf).unwrap();
    let mut target = HierarchicalBelief::<u8, 2, 2, 2>::new();
    target.start(&p, 0);
    let before = target.clone();
    let same = |t: &HierarchicalBelief<u8, 2, 2, 2>| {
        t.posterior() == before.posterior()
            && t.conditional_marginals() == before.conditional_marginals()
            && t.observable() == before.observable()
    };
    // Another mission.
    assert_eq!(
        load_hierarchical(&p, 7, &buf[..len], &mut target).unwrap_err(),
        CheckpointError::WrongTag
    );
    // A factored loader refuses it, and a hierarchical loader a factored checkpoint.
    let mut f = FactoredBelief::<u8, 2, 2>::new();
    assert_eq!(
        load_factored(&p, u32::MAX, &buf[..len], &mut f).unwrap_err(),
        CheckpointError::OtherBelief
    );
    let mut fb = FactoredBelief::<u8, 2, 2>::new();
    fb.start(&p, 0).unwrap();
    let mut fbuf = [0u8; 256];
    let flen = save_factored(&fb, &mission(), &mut fbuf).unwrap();
    assert_eq!(
        load_hierarchical(&p, u32::MAX, &fbuf[..flen], &mut target).unwrap_err(),
        CheckpointError::OtherBelief
    );
    // Another number of hypotheses (the one-hypothesis belief of the same factors).
    let mut one = HierarchicalBelief::<u8, 1, 2, 2>::new();
    one.restore(0, [1.0], [[[0.5, 0.5], [0.5, 0.5]]]).unwrap();
    let mut obuf = [0u8; 256];
    let olen = save_hierarchical(&one, &mission(), &mut obuf).unwrap();
    assert_eq!(
        load_hierarchical(&p, u32::MAX, &obuf[..olen], &mut target).unwrap_err(),
        CheckpointError::Capacity
    );
    // A trailing byte, a truncated payload.
    assert!(load_hierarchical(&p, u32::MAX, &buf[..len - 1], &mut target).is_err());
    assert!(same(&target));
}

#[test]
fn a_posterior_that_is_not_a_distribution_is_refused() {
    let p = Coins::new();
    let mut target = HierarchicalBelief::<u8, 2, 2, 2>::new();
    target.start(&p, 0);
    let before = *target.posterior();
    let mut buf = [0u8; 256];
    for bad in [[0.5f32, 0.6], [f32::NAN, 1.0], [-0.5, 1.5]] {
        // `restore` refuses these, so the frame is written from a belief built field by field.
        let mut b = updated();
        b.posterior = bad;
        let len = save_hierarchical(&b, &mission(), &mut buf).unwrap();
        assert_eq!(
            load_hierarchical(&p, u32::MAX, &buf[..len], &mut target).unwrap_err(),
            CheckpointError::BadWeights,
            "{bad:?}"
        );
        assert_eq!(target.posterior(), &before);
    }
}

/// A belief of two hypotheses over three factors (H·F ≠ H + F, so that the bound's product is
/// seen), filled without a scenario.
fn three_factors() -> HierarchicalBelief<u8, 2, 3, 2> {
    let mut b = HierarchicalBelief::<u8, 2, 3, 2>::new();
    b.restore(1, [0.4, 0.6], [[[0.5, 0.5]; 3], [[0.25, 0.75]; 3]])
        .unwrap();
    b
}

#[test]
fn the_bound_counts_every_hypothesis_and_factor() {
    let b = three_factors();
    let mut buf = [0u8; 256];
    let len = save_hierarchical(&b, &mission(), &mut buf).unwrap();
    assert_eq!(len, max_len_hierarchical(1, 2, 3, 2) - 12);
}

#[test]
fn another_factor_count_is_refused() {
    let p = Coins::new();
    let mut buf = [0u8; 256];
    let len = save_hierarchical(&three_factors(), &mission(), &mut buf).unwrap();
    let mut target = HierarchicalBelief::<u8, 2, 2, 2>::new();
    target.start(&p, 0);
    assert_eq!(
        load_hierarchical(&p, u32::MAX, &buf[..len], &mut target).unwrap_err(),
        CheckpointError::Capacity
    );
}

#[test]
fn the_checkpointed_trait_saves_and_loads_the_same_frame() {
    let p = Coins::new();
    let b = updated();
    let mut buf = [0u8; 256];
    let n =
        <HierarchicalBelief<u8, 2, 2, 2> as Checkpointed<Coins>>::save_to(&b, &mission(), &mut buf)
            .unwrap();
    assert_eq!(
        n,
        save_hierarchical(&b, &mission(), &mut [0u8; 256]).unwrap()
    );
    let mut back = HierarchicalBelief::<u8, 2, 2, 2>::new();
    let m = <HierarchicalBelief<u8, 2, 2, 2> as Checkpointed<Coins>>::load_from(
        &mut back,
        &p,
        u32::MAX,
        &buf[..n],
    )
    .unwrap();
    assert_eq!(m, mission());
    assert_eq!(back.posterior(), b.posterior());
}
