//! Checkpoint validation (docs/hostile-inputs.md, table "Checkpoints") and exhaustive single-
//! and double-bit corruption of a small checkpoint. A refused checkpoint leaves the belief
//! untouched.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::belief::ParticleBelief;
use shm_core::checkpoint::{self, CheckpointError, Mission};
use shm_core::codec::{self, BlobKind, CodecError, HEADER_LEN};
use shm_core::rng::rng_from_seed;
use shm_scenarios::rocksample::{RockSample, RsState};

const TAG: u32 = 77;

fn snapshot<const N: usize>(b: &ParticleBelief<RsState, N>) -> String {
    format!("{b:?}")
}

fn small_checkpoint(
    n: usize,
    world: bool,
) -> (Vec<u8>, ParticleBelief<RsState, 8>, Mission<RsState>) {
    let p = RockSample::rs_7_8();
    let mut agent = rng_from_seed(5);
    let mut b: ParticleBelief<RsState, 8> = ParticleBelief::new();
    b.fill_with(n, &mut agent, |r| p.sample_initial(r)).unwrap();
    let w = rng_from_seed(6);
    let m = Mission {
        tag: TAG,
        step: 12,
        agent_rng: agent,
        world: world.then(|| (p.initial_state(0b1010_0101), w)),
    };
    let mut buf = vec![0u8; checkpoint::max_len(32, 8)];
    let len = checkpoint::save(&b, &m, &mut buf).unwrap();
    buf.truncate(len);
    (buf, b, m)
}

/// Loads into a belief pre-filled with other particles; on error, checks it is untouched.
fn load(bytes: &[u8]) -> Result<Mission<RsState>, CheckpointError> {
    let p = RockSample::rs_7_8();
    let mut b: ParticleBelief<RsState, 8> = ParticleBelief::new();
    b.fill_with(3, &mut rng_from_seed(1), |r| p.sample_initial(r))
        .unwrap();
    let before = snapshot(&b);
    let r = checkpoint::load(&p, TAG, bytes, &mut b);
    if r.is_err() {
        assert_eq!(
            snapshot(&b),
            before,
            "a refused checkpoint changed the belief"
        );
    }
    r
}

/// Re-frames an edited payload (so that the payload checks, not the CRC, are exercised).
fn reframe(payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(payload.len() + 16);
    out.extend_from_slice(&codec::MAGIC);
    out.extend_from_slice(&codec::FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&BlobKind::Checkpoint.to_u16().to_le_bytes());
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(payload);
    let crc = codec::crc32(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

fn payload(b: &[u8]) -> Vec<u8> {
    b[HEADER_LEN..b.len() - 4].to_vec()
}

#[test]
fn roundtrip_is_exact() {
    let (bytes, b, m) = small_checkpoint(5, true);
    let p = RockSample::rs_7_8();
    let mut r: ParticleBelief<RsState, 8> = ParticleBelief::new();
    assert_eq!(checkpoint::load(&p, TAG, &bytes, &mut r), Ok(m));
    assert_eq!(snapshot(&r), snapshot(&b));
    // A weighted (non-uniform) belief keeps its states and weights to within renormalisation.
    let states: Vec<RsState> = b.states().to_vec();
    let mut w: ParticleBelief<RsState, 8> = ParticleBelief::new();
    w.set_weighted(&states, &[1.0, 2.0, 3.0, 4.0, 0.0]).unwrap();
    let mut buf = vec![0u8; 1024];
    let n = checkpoint::save(&w, &small_checkpoint(1, false).2, &mut buf).unwrap();
    checkpoint::load(&p, TAG, &buf[..n], &mut r).unwrap();
    assert_eq!(r.states(), w.states());
    for (a, b) in r.weights().iter().zip(w.weights()) {
        assert!((a - b).abs() <= f32::EPSILON * b.max(1e-30), "{a} vs {b}");
    }
}

#[test]
fn frame_damage_is_refused() {
    let (b, _, _) = small_checkpoint(4, true);
    assert_eq!(
        load(&b[..b.len() - 1]),
        Err(CheckpointError::Codec(CodecError::Truncated))
    );
    assert_eq!(
        load(&b[..5]),
        Err(CheckpointError::Codec(CodecError::Truncated))
    );
    let mut p = b.clone();
    p.push(0);
    assert_eq!(
        load(&p),
        Err(CheckpointError::Codec(CodecError::LengthMismatch))
    );
    let mut m = b.clone();
    m[1] ^= 0x20;
    assert_eq!(load(&m), Err(CheckpointError::Codec(CodecError::BadMagic)));
    let mut v = b.clone();
    v[4] = 9;
    assert_eq!(
        load(&v),
        Err(CheckpointError::Codec(CodecError::UnsupportedVersion))
    );
    let mut c = b.clone();
    let mid = c.len() / 2;
    c[mid] ^= 1;
    assert_eq!(
        load(&c),
        Err(CheckpointError::Codec(CodecError::BadChecksum))
    );
    // A model blob is not a checkpoint.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    assert_eq!(
        load(&std::fs::read(path).unwrap()),
        Err(CheckpointError::Codec(CodecError::WrongKind))
    );
    // Trailing payload bytes under a valid CRC.
    let mut pl = payload(&b);
    pl.push(0);
    assert_eq!(
        load(&reframe(&pl)),
        Err(CheckpointError::Codec(CodecError::Malformed))
    );
    // A payload cut short under a valid CRC.
    let pl = payload(&b);
    assert_eq!(
        load(&reframe(&pl[..pl.len() - 2])),
        Err(CheckpointError::Codec(CodecError::Malformed))
    );
}

#[test]
fn wrong_tag_empty_and_over_capacity() {
    let (b, bel, m) = small_checkpoint(4, false);
    let p = RockSample::rs_7_8();
    let mut r: ParticleBelief<RsState, 8> = ParticleBelief::new();
    assert_eq!(
        checkpoint::load(&p, TAG + 1, &b, &mut r),
        Err(CheckpointError::WrongTag)
    );
    // Eight particles do not fit a belief of four.
    let mut eight: ParticleBelief<RsState, 8> = ParticleBelief::new();
    eight
        .fill_with(8, &mut rng_from_seed(2), |g| p.sample_initial(g))
        .unwrap();
    let mut buf = vec![0u8; 2048];
    let n = checkpoint::save(&eight, &m, &mut buf).unwrap();
    let mut four: ParticleBelief<RsState, 4> = ParticleBelief::new();
    assert_eq!(
        checkpoint::load(&p, TAG, &buf[..n], &mut four),
        Err(CheckpointError::Capacity)
    );
    assert!(four.is_empty());
    // An empty belief cannot be saved, and a checkpoint that claims zero particles is refused:
    // header = tag 77 (1 byte), step 12, 16 rng bytes, None, uniform, len.
    let empty: ParticleBelief<RsState, 8> = ParticleBelief::new();
    assert_eq!(
        checkpoint::save(&empty, &m, &mut buf),
        Err(CheckpointError::Empty)
    );
    let mut pl = payload(&b);
    let len_at = 1 + 1 + 16 + 1 + 1;
    assert_eq!(pl[len_at], 4);
    pl[len_at] = 0;
    pl.truncate(len_at + 1);
    assert_eq!(load(&reframe(&pl)), Err(CheckpointError::Empty));
    // A huge declared count.
    let mut pl = payload(&b);
    pl.splice(len_at..=len_at, [0xFF, 0xFF, 0xFF, 0xFF, 0x0F]);
    assert_eq!(load(&reframe(&pl)), Err(CheckpointError::Capacity));
    let _ = bel;
}

#[test]
fn bad_weights_are_refused() {
    let (b, _, _) = small_checkpoint(4, false);
    let pl = payload(&b);
    let w_at = pl.len() - 16; // four f32 weights at the end
    for (k, bad) in [(0usize, f32::NAN), (1, -0.25), (2, f32::INFINITY), (3, 0.3)] {
        let mut x = pl.clone();
        x[w_at + 4 * k..w_at + 4 * k + 4].copy_from_slice(&bad.to_le_bytes());
        assert_eq!(
            load(&reframe(&x)),
            Err(CheckpointError::BadWeights),
            "weight {k} = {bad}"
        );
    }
    // Marked uniform but unequal (still summing to one).
    let mut x = pl.clone();
    x[w_at..w_at + 4].copy_from_slice(&0.3f32.to_le_bytes());
    x[w_at + 4..w_at + 8].copy_from_slice(&0.2f32.to_le_bytes());
    assert_eq!(load(&reframe(&x)), Err(CheckpointError::BadWeights));
    // All zero.
    let mut x = pl.clone();
    x[w_at..].fill(0);
    assert_eq!(load(&reframe(&x)), Err(CheckpointError::BadWeights));
}

#[test]
fn invalid_states_and_generators_are_refused() {
    let (b, _, _) = small_checkpoint(2, true);
    let pl = payload(&b);
    // The agent generator's 16 bytes follow tag (1 byte) and step (1 byte).
    let mut x = pl.clone();
    x[2..18].fill(0);
    assert_eq!(load(&reframe(&x)), Err(CheckpointError::BadRng));
    // The world's true state follows the Some tag: rover x first. Move it off the 7×7 grid.
    let mut x = pl.clone();
    assert_eq!(x[18], 1);
    x[19] = 9;
    assert_eq!(load(&reframe(&x)), Err(CheckpointError::InvalidState));
    // A particle with a rock that RS(7,8) does not have: write a state by hand.
    let p = RockSample::rs_7_8();
    let mut s = p.initial_state(0);
    s.rocks = 1 << 9;
    let mut bad: ParticleBelief<RsState, 8> = ParticleBelief::new();
    bad.fill_with(2, &mut rng_from_seed(1), |_| s).unwrap();
    let mut buf = vec![0u8; 1024];
    let m = small_checkpoint(1, false).2;
    let n = checkpoint::save(&bad, &m, &mut buf).unwrap();
    assert_eq!(load(&buf[..n]), Err(CheckpointError::InvalidState));
    // A sampled rock that is still good.
    let mut s = p.initial_state(0b1);
    s.evidence[0] = shm_scenarios::rocksample::SAMPLED;
    bad.fill_with(2, &mut rng_from_seed(1), |_| s).unwrap();
    let n = checkpoint::save(&bad, &m, &mut buf).unwrap();
    assert_eq!(load(&buf[..n]), Err(CheckpointError::InvalidState));
    // Output buffer too small.
    assert_eq!(
        checkpoint::save(&bad, &m, &mut buf[..20]),
        Err(CheckpointError::Codec(CodecError::BufferTooSmall))
    );
}

/// Every single-bit and every pair of bits flipped in a small checkpoint is detected.
#[test]
fn every_single_and_double_bit_flip_of_a_checkpoint_is_detected() {
    let (b, _, _) = small_checkpoint(2, true);
    let p = RockSample::rs_7_8();
    let mut target: ParticleBelief<RsState, 8> = ParticleBelief::new();
    let bits = b.len() * 8;
    let mut x = b.clone();
    let flip = |x: &mut Vec<u8>, i: usize| x[i / 8] ^= 1 << (i % 8);
    let (mut singles, mut doubles) = (0usize, 0usize);
    for i in 0..bits {
        flip(&mut x, i);
        assert!(
            checkpoint::load(&p, TAG, &x, &mut target).is_err(),
            "flip {i} undetected"
        );
        singles += 1;
        for j in i + 1..bits {
            flip(&mut x, j);
            assert!(
                checkpoint::load(&p, TAG, &x, &mut target).is_err(),
                "flips {i},{j} undetected"
            );
            doubles += 1;
            flip(&mut x, j);
        }
        flip(&mut x, i);
    }
    assert!(target.is_empty(), "a corrupted checkpoint was loaded");
    assert_eq!(x, b);
    assert_eq!(doubles, bits * (bits - 1) / 2);
    println!("checkpoint of {} bytes: {singles}/{singles} single and {doubles}/{doubles} double flips detected", b.len());
}
