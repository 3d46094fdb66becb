//! Model blobs with a valid frame but bad numbers inside (docs/hostile-inputs.md, table "Model
//! values"): the shipped Cuprite blob is decoded, one field is corrupted (NaN, ±∞, a huge
//! magnitude, a zero or negative variance, a projection that is no longer orthonormal), the
//! payload is re-encoded through the project's codec (so the frame and its CRC are valid), and
//! both decoders, `CupriteModel::from_blob` and the firmware's streaming
//! `Cuprite::init_from_blob`, must refuse it with the same typed error.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::codec::{self, BlobKind, CodecError};
use shm_core::model::{
    ModelError, MAX_PARAMETER_MAGNITUDE, MAX_VARIANCE, MIN_VARIANCE, ORTHONORMALITY_TOLERANCE,
};
use shm_core::problem::Problem;
use shm_scenarios::cuprite::{
    Cuprite, CupriteError, CupriteModel, CupriteModelWire, NUM_CLASSES, NUM_LEVELS, NUM_ROCKS,
    OBS_DIM, OBS_RANGE, SENSE_BASE,
};

const NON_FINITE: [f32; 3] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];

fn shipped_blob() -> Vec<u8> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    std::fs::read(path).unwrap()
}

/// The shipped blob's payload, decoded as its wire form.
fn shipped_wire() -> CupriteModelWire {
    codec::decode(BlobKind::Scenario, &shipped_blob()).unwrap()
}

/// The wire form re-encoded as a `Scenario` frame with a valid header and CRC.
fn frame(w: &CupriteModelWire) -> Vec<u8> {
    let mut buf = vec![0u8; 65536];
    let n = codec::encode(BlobKind::Scenario, w, &mut buf).unwrap();
    buf.truncate(n);
    assert!(codec::check_frame(BlobKind::Scenario, &buf).is_ok());
    buf
}

/// Both decoders refuse the framed `w` with exactly `e`; the in-place one leaves its
/// placeholder untouched.
fn assert_refused(w: &CupriteModelWire, e: ModelError, what: &str) {
    let b = frame(w);
    assert_eq!(
        CupriteModel::from_blob(&b),
        Err(CodecError::Invalid(e)),
        "from_blob, {what}"
    );
    let mut p = Box::new(Cuprite::PLACEHOLDER);
    assert_eq!(
        p.init_from_blob(&b, 7),
        Err(CupriteError::Blob(CodecError::Invalid(e))),
        "init_from_blob, {what}"
    );
    assert!(*p == Cuprite::PLACEHOLDER, "{what}: placeholder changed");
}

/// Both decoders accept the framed `w`, build the same instance, and every log-likelihood is
/// finite at in-range observations.
fn assert_accepted(w: &CupriteModelWire, what: &str) -> CupriteModel {
    let b = frame(w);
    let m = CupriteModel::from_blob(&b).unwrap_or_else(|e| panic!("{what}: {e:?}"));
    let two_step = Cuprite::new(&m, 7).unwrap();
    let mut in_place = Box::new(Cuprite::PLACEHOLDER);
    in_place.init_from_blob(&b, 7).unwrap();
    assert!(*in_place == two_step, "{what}: decoders disagree");
    assert_finite_likelihoods(&m, &two_step, what);
    m
}

/// Every level model of every class has a finite log-density at every class mean, at zero and
/// at the corners ±OBS_RANGE of the observation range; the scenario's observation likelihood
/// is finite for sensing every rock from its own cell.
fn assert_finite_likelihoods(m: &CupriteModel, p: &Cuprite, what: &str) {
    let dim = m.classes().dim();
    let mut points: Vec<[f32; OBS_DIM]> = vec![[0.0; OBS_DIM]];
    for sign in [1.0f32, -1.0] {
        let mut all = [0.0; OBS_DIM];
        let mut alternating = [0.0; OBS_DIM];
        for i in 0..dim {
            all[i] = sign * OBS_RANGE;
            alternating[i] = if i % 2 == 0 { sign } else { -sign } * OBS_RANGE;
        }
        points.extend([all, alternating]);
    }
    for y in 0..NUM_CLASSES {
        let mut mu = [0.0; OBS_DIM];
        mu[..dim].copy_from_slice(p.level_model(0, y).mean());
        points.push(mu);
    }
    for l in 0..NUM_LEVELS {
        for y in 0..NUM_CLASSES {
            for x in &points {
                let ld = p.level_model(l, y).log_density(x);
                assert!(ld.is_finite(), "{what}: level {l} class {y} at {x:?}: {ld}");
            }
        }
    }
    let s0 = p.initial_state(&[0, 1, 2, 3, 4, 0, 1, 2, 3, 4]);
    for i in 0..NUM_ROCKS {
        let a = SENSE_BASE + i as u8;
        let mut s = s0;
        s.rover = p.rock(i);
        for x in &points {
            if p.validate_observation(x, a).is_ok() {
                let ll = p.observation_log_likelihood(x, &s, a);
                assert!(ll.is_finite(), "{what}: rock {i} at {x:?}: {ll}");
            }
        }
    }
}

/// The next `f32` above `x > 0`.
fn next_up(x: f32) -> f32 {
    f32::from_bits(x.to_bits() + 1)
}

#[test]
fn the_shipped_blob_still_decodes() {
    let blob = shipped_blob();
    let w = shipped_wire();
    let m = assert_accepted(&w, "shipped");
    // The decoded model re-encodes to the very same bytes.
    let mut out = vec![0u8; blob.len()];
    assert_eq!(m.encode(&mut out), Ok(blob.len()));
    assert_eq!(out, blob);
    // It is well inside every bound (so the bounds refuse only absurd models).
    let p = &w.model.pca;
    let big = p.mean.iter().chain(p.components.iter().flatten());
    assert!(big.fold(0.0f32, |a, x| a.max(x.abs())) < 10.0);
    for g in &w.model.classes {
        assert!(g.mean.iter().all(|x| x.abs() < 10.0));
        assert!(g.diag.iter().all(|&d| d > 1e-3 && d < 1.0));
    }
}

#[test]
fn projection_mean_nan_inf_and_huge() {
    let base = shipped_wire();
    for x in NON_FINITE {
        let mut w = base.clone();
        w.model.pca.mean[17] = x;
        assert_refused(&w, ModelError::NonFinite, &format!("pca mean {x}"));
    }
    for x in [1e30, -1e30, f32::MAX, next_up(MAX_PARAMETER_MAGNITUDE)] {
        let mut w = base.clone();
        w.model.pca.mean[17] = x;
        assert_refused(&w, ModelError::OutOfRange, &format!("pca mean {x}"));
    }
    // The bound itself is accepted.
    let mut w = base.clone();
    w.model.pca.mean[17] = -MAX_PARAMETER_MAGNITUDE;
    assert_accepted(&w, "pca mean at the bound");
}

#[test]
fn projection_entry_nan_inf_and_huge() {
    let base = shipped_wire();
    for x in NON_FINITE {
        let mut w = base.clone();
        w.model.pca.components[3][100] = x;
        assert_refused(&w, ModelError::NonFinite, &format!("pca entry {x}"));
    }
    for x in [1e30, -1e30, -f32::MAX, next_up(MAX_PARAMETER_MAGNITUDE)] {
        let mut w = base.clone();
        w.model.pca.components[3][100] = x;
        assert_refused(&w, ModelError::OutOfRange, &format!("pca entry {x}"));
    }
    // Several faults: non-finite anywhere is reported before a huge value anywhere.
    let mut w = base.clone();
    w.model.pca.components[0][5] = 1e30;
    w.model.pca.components[6][5] = f32::NAN;
    assert_refused(&w, ModelError::NonFinite, "huge then NaN");
}

#[test]
fn projection_that_is_not_orthonormal() {
    let base = shipped_wire();
    let rows = base.model.pca.components.len();
    assert!(rows >= 2);
    // A row mixed into another (a shear): cosine ≈ 0.5 · ‖w₀‖ / ‖w₁ + 0.5 w₀‖.
    let mut w = base.clone();
    let r0 = w.model.pca.components[0].clone();
    for (x, y) in w.model.pca.components[1].iter_mut().zip(&r0) {
        *x += 0.5 * y;
    }
    assert_refused(&w, ModelError::NotOrthonormal, "shear");
    // A duplicated row.
    let mut w = base.clone();
    w.model.pca.components[rows - 1] = w.model.pca.components[0].clone();
    assert_refused(&w, ModelError::NotOrthonormal, "duplicate row");
    // A row scaled to zero has no direction.
    let mut w = base.clone();
    for x in w.model.pca.components[2].iter_mut() {
        *x = 0.0;
    }
    assert_refused(&w, ModelError::NotOrthonormal, "zero row");
    // A leak of 10 × the tolerance of one component into another (relative to the lengths).
    let mut w = base.clone();
    let (r2, r3) = (
        w.model.pca.components[2].clone(),
        w.model.pca.components[3].clone(),
    );
    let n = |r: &[f32]| r.iter().map(|x| x * x).sum::<f32>().sqrt();
    let k = 10.0 * ORTHONORMALITY_TOLERANCE * n(&r3) / n(&r2);
    for (x, y) in w.model.pca.components[3].iter_mut().zip(&r2) {
        *x += k * y;
    }
    assert_refused(&w, ModelError::NotOrthonormal, "small leak");
}

#[test]
fn projection_scaled_beyond_the_bound_or_orthogonally() {
    let base = shipped_wire();
    // A row scaled by 10⁸ (its largest entry is 0.037): entries beyond the magnitude bound.
    let mut w = base.clone();
    for x in w.model.pca.components[0].iter_mut() {
        *x *= 1e8;
    }
    assert_refused(&w, ModelError::OutOfRange, "row × 1e8");
    // A row scaled by 10⁻⁴⁰: every entry underflows to zero or a subnormal, no direction left.
    let mut w = base.clone();
    for x in w.model.pca.components[4].iter_mut() {
        *x *= 1e-20;
        *x *= 1e-20;
    }
    assert_refused(&w, ModelError::NotOrthonormal, "row × 1e-40");
    // Known limit: rescaling rows while keeping them orthogonal is accepted, because the shipped
    // projection is whitened (row j is axis j / √λⱼ, lengths 0.41 … 11.8) and the blob does
    // not carry the λⱼ: a row × 2 is indistinguishable from a component of a quarter of the
    // variance. It cannot make a likelihood non-finite.
    let mut w = base.clone();
    for x in w.model.pca.components[1].iter_mut() {
        *x *= 2.0;
    }
    assert_accepted(&w, "row × 2 (orthogonal)");
}

#[test]
fn class_mean_nan_inf_and_huge() {
    let base = shipped_wire();
    for x in NON_FINITE {
        let mut w = base.clone();
        w.model.classes[2].mean[1] = x;
        assert_refused(&w, ModelError::NonFinite, &format!("class mean {x}"));
    }
    // Beyond the model bound, and beyond Cuprite's observation range (an expected spectrum
    // that could never be observed).
    for x in [
        1e30,
        -f32::MAX,
        next_up(MAX_PARAMETER_MAGNITUDE),
        2.0 * OBS_RANGE,
    ] {
        let mut w = base.clone();
        w.model.classes[2].mean[1] = x;
        assert_refused(&w, ModelError::OutOfRange, &format!("class mean {x}"));
    }
    let mut w = base.clone();
    w.model.classes[2].mean[1] = -OBS_RANGE;
    assert_accepted(&w, "class mean at the observation range");
}

#[test]
fn class_variance_nan_inf_zero_negative_and_huge() {
    let base = shipped_wire();
    for x in NON_FINITE {
        let mut w = base.clone();
        w.model.classes[4].diag[0] = x;
        assert_refused(&w, ModelError::NonFinite, &format!("variance {x}"));
    }
    for x in [0.0, -0.0, -1.0, -1e30, 1e-40] {
        let mut w = base.clone();
        w.model.classes[4].diag[0] = x;
        assert_refused(
            &w,
            ModelError::NonPositiveVariance,
            &format!("variance {x}"),
        );
    }
    for x in [1e30, f32::MAX, 1e-20, next_up(MAX_VARIANCE)] {
        let mut w = base.clone();
        w.model.classes[4].diag[0] = x;
        assert_refused(&w, ModelError::OutOfRange, &format!("variance {x}"));
    }
    let mut w = base.clone();
    w.model.classes[4].diag[0] = MIN_VARIANCE;
    assert_accepted(&w, "variance at the lower bound");
}

#[test]
fn class_factor_nan_inf_and_huge() {
    let base = shipped_wire();
    for x in NON_FINITE {
        let mut w = base.clone();
        w.model.classes[0].factor[3][1] = x;
        assert_refused(&w, ModelError::NonFinite, &format!("factor {x}"));
    }
    for x in [1e30, -1e30, next_up(MAX_PARAMETER_MAGNITUDE)] {
        let mut w = base.clone();
        w.model.classes[0].factor[3][1] = x;
        assert_refused(&w, ModelError::OutOfRange, &format!("factor {x}"));
    }
}

#[test]
fn noise_scale_nan_inf_negative_and_huge() {
    let base = shipped_wire();
    for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0] {
        let mut w = base.clone();
        w.noise_per_cell2 = x;
        assert_refused(&w, ModelError::InvalidScale, &format!("η {x}"));
    }
    // The farthest level's variance d + η (L − 1)² must stay within MAX_VARIANCE: refused at
    // decode, not later when the scenario is built.
    let levels2 = ((NUM_LEVELS - 1) * (NUM_LEVELS - 1)) as f32;
    for x in [1e30, f32::MAX, 1.01 * MAX_VARIANCE / levels2] {
        let mut w = base.clone();
        w.noise_per_cell2 = x;
        assert_refused(&w, ModelError::OutOfRange, &format!("η {x}"));
    }
    let mut w = base.clone();
    w.noise_per_cell2 = 0.99 * MAX_VARIANCE / levels2;
    assert_accepted(&w, "η near the bound");
}

#[test]
fn confusion_entry_nan_inf_and_huge() {
    let base = shipped_wire();
    for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e-3, 2.0] {
        let mut w = base.clone();
        w.confusion[5][3][3] = x;
        assert_refused(&w, ModelError::BadProbabilities, &format!("confusion {x}"));
    }
}

/// The bit patterns of NaN, +∞ and 10³⁰ written over every 4 payload bytes of the shipped blob
/// (aligned with a float or straddling two, or over lengths), CRC recomputed: every blob is
/// refused, or both decoders build the same instance and every likelihood is finite.
#[test]
fn raw_bytes_over_every_payload_offset() {
    let blob = shipped_blob();
    let n = blob.len();
    let patterns = [
        f32::NAN.to_le_bytes(),
        f32::INFINITY.to_le_bytes(),
        1e30f32.to_le_bytes(),
    ];
    let (mut accepted, mut refused) = (0usize, 0usize);
    let mut in_place = Box::new(Cuprite::PLACEHOLDER);
    for off in codec::HEADER_LEN..n - codec::TRAILER_LEN - 4 {
        let mut b = blob.clone();
        b[off..off + 4].copy_from_slice(&patterns[off % 3]);
        let crc = codec::crc32(&b[..n - 4]);
        b[n - 4..].copy_from_slice(&crc.to_le_bytes());
        let two_step = CupriteModel::from_blob(&b)
            .map_err(CupriteError::Blob)
            .and_then(|m| Cuprite::new(&m, 7).map(|p| (m, p)));
        let streamed = in_place.init_from_blob(&b, 7);
        match (two_step, streamed) {
            (Ok((m, p)), Ok(())) => {
                assert!(*in_place == p, "offset {off}: decoders disagree");
                assert_finite_likelihoods(&m, &p, &format!("offset {off}"));
                accepted += 1;
            }
            (Err(a), Err(b)) => {
                assert_eq!(a, b, "offset {off}: different refusals");
                refused += 1;
            }
            (a, b) => panic!(
                "offset {off}: two-step {:?} vs in-place {b:?}",
                a.map(|_| ())
            ),
        }
    }
    println!("{accepted} accepted (finite likelihoods), {refused} refused");
    assert!(refused > 0 && accepted + refused == n - codec::FRAME_OVERHEAD - 4);
}
