//! Framed blobs: round trips, and refusal of every kind of damage a link or a careless tool
//! can do (truncation, padding, bit flips, wrong header fields, invalid models).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use heapless::Vec as HVec;
use shm_core::codec::{
    check_frame, crc32, decode, decode_class_model, decode_gaussian, decode_pca, encode,
    encode_class_model, encode_gaussian, encode_pca, BlobKind, CodecError, GaussianWire,
    FORMAT_VERSION, FRAME_OVERHEAD, HEADER_LEN, MAGIC,
};
use shm_core::model::{ClassConditional, LowRankGaussian, ModelError, Pca};

type G = LowRankGaussian<4, 2>;

fn small_gaussian() -> G {
    G::new(
        &[0.5, -1.0, 2.0],
        &[0.2, 0.3, 0.4],
        &[1.0, 0.5, -0.25, 0.75, 0.1, -0.3],
        2,
    )
    .unwrap()
}

fn blob_of(g: &G) -> Vec<u8> {
    let mut buf = [0u8; 256];
    let n = encode_gaussian(g, &mut buf).unwrap();
    buf[..n].to_vec()
}

/// Rewrites the CRC so that only the field under test is wrong.
fn fix_crc(blob: &mut [u8]) {
    let n = blob.len();
    let crc = crc32(&blob[..n - 4]);
    blob[n - 4..].copy_from_slice(&crc.to_le_bytes());
}

/// Frames an arbitrary payload byte string (with a correct CRC).
fn frame_raw(kind: BlobKind, payload: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    v.extend_from_slice(&MAGIC);
    v.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    v.extend_from_slice(&kind.to_u16().to_le_bytes());
    v.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    v.extend_from_slice(payload);
    let crc = crc32(&v);
    v.extend_from_slice(&crc.to_le_bytes());
    v
}

fn hvec<const N: usize>(xs: &[f32]) -> HVec<f32, N> {
    HVec::from_slice(xs).unwrap()
}

fn encode_wire<const D: usize, const R: usize>(w: &GaussianWire<D, R>) -> Vec<u8> {
    let mut buf = [0u8; 512];
    let n = encode(BlobKind::LowRankGaussian, w, &mut buf).unwrap();
    buf[..n].to_vec()
}

#[test]
fn gaussian_round_trip_is_exact() {
    let g = small_gaussian();
    let blob = blob_of(&g);
    let back: G = decode_gaussian(&blob).unwrap();
    assert_eq!(back, g);
    // Rank 0 and full capacity too.
    let d = G::diagonal(&[1.0], &[2.0]).unwrap();
    assert_eq!(decode_gaussian::<4, 2>(&blob_of(&d)).unwrap(), d);
    let full = G::new(
        &[1.0, 2.0, 3.0, 4.0],
        &[1.0; 4],
        &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8],
        2,
    )
    .unwrap();
    assert_eq!(decode_gaussian::<4, 2>(&blob_of(&full)).unwrap(), full);
    // Decoding into a larger capacity is fine; into a smaller one is malformed.
    let wide: LowRankGaussian<8, 3> = decode_gaussian(&blob_of(&full)).unwrap();
    assert_eq!(wide.mean(), full.mean());
    let x = [0.3, 0.1, -0.2, 0.9, 0.0, 0.0, 0.0, 0.0];
    let x4 = [0.3, 0.1, -0.2, 0.9];
    assert_eq!(wide.log_density(&x), full.log_density(&x4));
    assert_eq!(
        decode_gaussian::<3, 2>(&blob_of(&full)),
        Err(CodecError::Malformed)
    );
    assert_eq!(
        decode_gaussian::<4, 1>(&blob_of(&full)),
        Err(CodecError::Malformed)
    );
}

#[test]
fn pca_and_class_model_round_trip() {
    let pca: Pca<6, 3> = Pca::new(
        &[0.1, 0.2, 0.3, 0.4, 0.5],
        &[
            1.0, 0.0, 0.0, 0.0, 0.0, //
            0.0, 0.6, 0.8, 0.0, 0.0, //
            0.0, 0.0, 0.0, 0.6, 0.8,
        ],
        3,
    )
    .unwrap();
    let mut buf = [0u8; 1024];
    let n = encode_pca(&pca, &mut buf).unwrap();
    assert_eq!(decode_pca::<6, 3>(&buf[..n]).unwrap(), pca);

    let g = |m: f32| {
        LowRankGaussian::<3, 1>::new(&[m, 0.0, -m], &[0.5, 0.5, 0.5], &[0.3, 0.2, 0.1], 1).unwrap()
    };
    let classes: ClassConditional<4, 1, 3, 1> =
        ClassConditional::from_gaussians(&[g(0.0), g(1.0), g(-2.0)]).unwrap();
    let n = encode_class_model(&pca, &classes, &mut buf).unwrap();
    let (p2, c2) = decode_class_model::<4, 6, 3, 1>(&buf[..n]).unwrap();
    assert_eq!(p2, pca);
    assert_eq!(c2, classes);
    // Wrong kind for the other decoders.
    assert_eq!(
        decode_gaussian::<3, 1>(&buf[..n]),
        Err(CodecError::WrongKind)
    );
    assert_eq!(decode_pca::<6, 3>(&buf[..n]), Err(CodecError::WrongKind));
    // More classes than the receiving capacity.
    assert_eq!(
        decode_class_model::<2, 6, 3, 1>(&buf[..n]),
        Err(CodecError::Malformed)
    );
}

#[test]
fn class_model_with_mismatched_dims_is_invalid() {
    let pca: Pca<4, 2> = Pca::new(&[0.0; 3], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0], 2).unwrap();
    let g3 = LowRankGaussian::<3, 1>::diagonal(&[0.0; 3], &[1.0; 3]).unwrap();
    let pca3: Pca<4, 3> =
        Pca::new(&[0.0; 3], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], 3).unwrap();
    let classes: ClassConditional<2, 1, 3, 1> = ClassConditional::from_gaussians(&[g3]).unwrap();
    // Encode with a 3-dim PCA, then swap in the 2-dim PCA wire by hand.
    let mut wire = shm_core::codec::ClassModelWire::<2, 4, 3, 1>::from_models(&pca3, &classes);
    let p2 = shm_core::codec::PcaWire::<4, 2>::from_model(&pca);
    wire.pca = shm_core::codec::PcaWire {
        mean: p2.mean.clone(),
        components: p2.components.iter().cloned().collect(),
    };
    let mut buf = [0u8; 512];
    let n = encode(BlobKind::ClassModel, &wire, &mut buf).unwrap();
    assert_eq!(
        decode_class_model::<2, 4, 3, 1>(&buf[..n]),
        Err(CodecError::Invalid(ModelError::DimensionMismatch))
    );
}

#[test]
fn every_truncation_is_rejected() {
    let blob = blob_of(&small_gaussian());
    for n in 0..blob.len() {
        assert_eq!(
            decode_gaussian::<4, 2>(&blob[..n]),
            Err(CodecError::Truncated),
            "length {n}"
        );
    }
    assert!(decode_gaussian::<4, 2>(&blob).is_ok());
}

#[test]
fn padding_is_rejected() {
    let blob = blob_of(&small_gaussian());
    for pad in 1..=8 {
        let mut padded = blob.clone();
        padded.extend(std::iter::repeat_n(0u8, pad));
        assert_eq!(
            decode_gaussian::<4, 2>(&padded),
            Err(CodecError::LengthMismatch),
            "pad {pad}"
        );
    }
}

#[test]
fn every_single_bit_flip_is_rejected_with_the_right_error() {
    let blob = blob_of(&small_gaussian());
    let len = blob.len();
    for byte in 0..len {
        for bit in 0..8 {
            let mut bad = blob.clone();
            bad[byte] ^= 1 << bit;
            let err = decode_gaussian::<4, 2>(&bad).unwrap_err();
            let ok = match byte {
                0..=3 => err == CodecError::BadMagic,
                4..=5 => err == CodecError::UnsupportedVersion,
                6..=7 => err == CodecError::WrongKind,
                8..=11 => matches!(err, CodecError::Truncated | CodecError::LengthMismatch),
                _ => err == CodecError::BadChecksum,
            };
            assert!(ok, "byte {byte} bit {bit}: {err:?}");
        }
    }
}

#[test]
fn header_fields_are_checked_before_the_crc() {
    let blob = blob_of(&small_gaussian());

    let mut bad = blob.clone();
    bad[..4].copy_from_slice(b"SHMQ");
    fix_crc(&mut bad);
    assert_eq!(decode_gaussian::<4, 2>(&bad), Err(CodecError::BadMagic));

    let mut bad = blob.clone();
    bad[4..6].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    fix_crc(&mut bad);
    assert_eq!(
        decode_gaussian::<4, 2>(&bad),
        Err(CodecError::UnsupportedVersion)
    );

    let mut bad = blob.clone();
    bad[6..8].copy_from_slice(&BlobKind::Checkpoint.to_u16().to_le_bytes());
    fix_crc(&mut bad);
    assert_eq!(decode_gaussian::<4, 2>(&bad), Err(CodecError::WrongKind));
    let mut bad = blob.clone();
    bad[6..8].copy_from_slice(&0xBEEFu16.to_le_bytes());
    fix_crc(&mut bad);
    assert_eq!(decode_gaussian::<4, 2>(&bad), Err(CodecError::WrongKind));

    // A declared length that is consistent with the buffer but wrong for the CRC position.
    let mut bad = blob.clone();
    bad[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    assert_eq!(decode_gaussian::<4, 2>(&bad), Err(CodecError::Truncated));

    // Header order: a blob wrong in everything reports the first check.
    let mut bad = blob.clone();
    bad[0] ^= 0xFF;
    bad[5] ^= 0xFF;
    bad[7] ^= 0xFF;
    assert_eq!(decode_gaussian::<4, 2>(&bad), Err(CodecError::BadMagic));
    assert_eq!(decode_gaussian::<4, 2>(&[]), Err(CodecError::Truncated));
    assert_eq!(
        decode_gaussian::<4, 2>(&blob[..HEADER_LEN - 1]),
        Err(CodecError::Truncated)
    );
    // The frame alone checks out and hands back the payload.
    let payload = check_frame(BlobKind::LowRankGaussian, &blob).unwrap();
    assert_eq!(payload.len(), blob.len() - FRAME_OVERHEAD);
}

#[test]
fn malformed_payloads_are_rejected() {
    // A valid frame around garbage.
    let junk = frame_raw(BlobKind::LowRankGaussian, &[0xFF; 7]);
    assert_eq!(decode_gaussian::<4, 2>(&junk), Err(CodecError::Malformed));
    // An empty payload.
    let empty = frame_raw(BlobKind::LowRankGaussian, &[]);
    assert_eq!(decode_gaussian::<4, 2>(&empty), Err(CodecError::Malformed));
    // A valid payload followed by an extra byte inside the frame.
    let blob = blob_of(&small_gaussian());
    let mut payload = blob[HEADER_LEN..blob.len() - 4].to_vec();
    payload.push(0);
    let extra = frame_raw(BlobKind::LowRankGaussian, &payload);
    assert_eq!(decode_gaussian::<4, 2>(&extra), Err(CodecError::Malformed));
    // And the same payload without the extra byte is fine (frame_raw agrees with encode).
    payload.pop();
    assert_eq!(frame_raw(BlobKind::LowRankGaussian, &payload), blob);
}

#[test]
fn invalid_models_are_rejected_through_the_constructor() {
    let base = GaussianWire::<4, 2> {
        mean: hvec(&[0.0, 1.0]),
        diag: hvec(&[1.0, 1.0]),
        factor: HVec::from_slice(&[hvec(&[0.5]), hvec(&[0.25])]).unwrap(),
    };
    assert!(decode_gaussian::<4, 2>(&encode_wire(&base)).is_ok());

    let mut w = base.clone();
    w.diag = hvec(&[1.0, -0.5]);
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::NonPositiveVariance))
    );

    let mut w = base.clone();
    w.diag = hvec(&[1.0, 0.0]);
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::NonPositiveVariance))
    );

    let mut w = base.clone();
    w.mean = hvec(&[f32::NAN, 1.0]);
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::NonFinite))
    );

    let mut w = base.clone();
    w.factor = HVec::from_slice(&[hvec(&[f32::INFINITY]), hvec(&[0.0])]).unwrap();
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::NonFinite))
    );

    // rank 2 > dim 1.
    let w = GaussianWire::<4, 2> {
        mean: hvec(&[0.0]),
        diag: hvec(&[1.0]),
        factor: HVec::from_slice(&[hvec(&[0.5, 0.5])]).unwrap(),
    };
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::RankTooLarge))
    );

    // Ragged factor rows, and row count different from dim.
    let mut w = base.clone();
    w.factor = HVec::from_slice(&[hvec(&[0.5]), hvec(&[0.25, 1.0])]).unwrap();
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::LengthMismatch))
    );
    let mut w = base.clone();
    w.factor = HVec::from_slice(&[hvec(&[0.5])]).unwrap();
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::LengthMismatch))
    );

    // Empty model.
    let w = GaussianWire::<4, 2> {
        mean: HVec::new(),
        diag: HVec::new(),
        factor: HVec::new(),
    };
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::Empty))
    );

    // A factor so large that the capacitance would overflow f32 is beyond the parameter bound.
    let mut w = base.clone();
    w.factor = HVec::from_slice(&[hvec(&[1e30]), hvec(&[1e30])]).unwrap();
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::OutOfRange))
    );
    // Within the bounds: two parallel columns huge against the diagonal make the capacitance
    // numerically singular.
    let mut w = base.clone();
    w.diag = hvec(&[1e-12, 1e-12]);
    w.factor = HVec::from_slice(&[hvec(&[1e6, 1e6]), hvec(&[1e6, 1e6])]).unwrap();
    assert_eq!(
        decode_gaussian::<4, 2>(&encode_wire(&w)),
        Err(CodecError::Invalid(ModelError::SingularFactor))
    );
}

#[test]
fn encode_reports_small_buffers() {
    let g = small_gaussian();
    let need = blob_of(&g).len();
    let mut buf = vec![0u8; need];
    for n in 0..need {
        assert_eq!(
            encode_gaussian(&g, &mut buf[..n]),
            Err(CodecError::BufferTooSmall),
            "buffer {n}"
        );
    }
    assert_eq!(encode_gaussian(&g, &mut buf), Ok(need));
}

#[test]
fn errors_display_and_chain() {
    use core::error::Error;
    let e = CodecError::Invalid(ModelError::NonFinite);
    assert_eq!(e.to_string(), "invalid model: non-finite value");
    assert!(e.source().is_some());
    assert!(CodecError::BadChecksum.source().is_none());
    assert_eq!(
        CodecError::from(ModelError::Empty),
        CodecError::Invalid(ModelError::Empty)
    );
}

#[test]
fn generic_payloads_round_trip() {
    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Checkpoint {
        step: u32,
        seed: u64,
        weights: HVec<f32, 8>,
        done: bool,
    }
    let cp = Checkpoint {
        step: 17,
        seed: 0xDEAD_BEEF_0123_4567,
        weights: hvec(&[0.25, 0.5, 0.25]),
        done: false,
    };
    let mut buf = [0u8; 128];
    let n = encode(BlobKind::Checkpoint, &cp, &mut buf).unwrap();
    assert_eq!(
        decode::<Checkpoint>(BlobKind::Checkpoint, &buf[..n]),
        Ok(cp)
    );
    assert_eq!(
        decode::<Checkpoint>(BlobKind::Scenario, &buf[..n]),
        Err(CodecError::WrongKind)
    );
}
