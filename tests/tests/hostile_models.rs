//! Bad models, blobs and configurations (docs/hostile-inputs.md, tables "Models and blobs" and
//! "Configurations"), and exhaustive single- and double-bit corruption of a small model blob.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use shm_core::agent::{Agent, AgentError, Fallback, ShmAgent};
use shm_core::belief::BeliefError;
use shm_core::codec::{
    self, BlobKind, ClassModelWire, CodecError, GaussianWire, PcaWire, FORMAT_VERSION, HEADER_LEN,
};
use shm_core::model::{ClassConditional, LowRankGaussian, ModelError, Pca};
use shm_core::planner::{Budget, ConfigError, NoTicks, PlanError, SearchConfig, ShmBranching};
use shm_core::problem::Problem;
use shm_scenarios::cuprite::{CupriteModel, CupriteModelWire};
use shm_scenarios::rocksample::RockSample;

type G = LowRankGaussian<8, 4>;

fn small_gaussian() -> G {
    G::new(&[0.5, -1.0], &[1.0, 2.0], &[0.3, -0.2], 1).unwrap()
}

fn blob_of(g: &G) -> Vec<u8> {
    let mut buf = vec![0u8; 1024];
    let n = codec::encode_gaussian(g, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

/// Encodes a wire value as a frame of `kind` (so that invalid models can be framed).
fn frame<T: serde_free::Wire>(kind: BlobKind, w: &T) -> Vec<u8> {
    w.frame(kind)
}

mod serde_free {
    use super::*;
    /// The wire types this test frames by hand.
    pub trait Wire {
        fn frame(&self, kind: BlobKind) -> Vec<u8>;
    }
    macro_rules! wire {
        ($($t:ty),*) => {$(
            impl Wire for $t {
                fn frame(&self, kind: BlobKind) -> Vec<u8> {
                    let mut buf = vec![0u8; 65536];
                    let n = codec::encode(kind, self, &mut buf).unwrap();
                    buf.truncate(n);
                    buf
                }
            }
        )*};
    }
    wire!(
        GaussianWire<8, 4>,
        GaussianWire<16, 4>,
        GaussianWire<8, 8>,
        PcaWire<16, 4>,
        ClassModelWire<3, 16, 4, 2>,
        CupriteModelWire,
        (u8, u8)
    );
}

fn wire(g: &G) -> GaussianWire<8, 4> {
    GaussianWire::from_model(g)
}

/// Rebuilds the frame's CRC after editing the header or payload in place.
fn refresh_crc(b: &mut [u8]) {
    let n = b.len() - 4;
    let crc = codec::crc32(&b[..n]);
    b[n..].copy_from_slice(&crc.to_le_bytes());
}

// ---------------------------------------------------------------------------------------------
// Model values

#[test]
fn variances_must_be_positive_finite_and_normal() {
    for d in [0.0f32, -0.0, -1.0, 1e-40, f32::from_bits(1)] {
        assert_eq!(
            G::new(&[0.0, 0.0], &[1.0, d], &[], 0),
            Err(ModelError::NonPositiveVariance),
            "{d}"
        );
    }
    for d in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            G::new(&[0.0, 0.0], &[1.0, d], &[], 0),
            Err(ModelError::NonFinite),
            "{d}"
        );
    }
    // Through a blob: the frame is fine, the model is not.
    for (d, e) in [
        (0.0, ModelError::NonPositiveVariance),
        (-2.0, ModelError::NonPositiveVariance),
        (f32::NAN, ModelError::NonFinite),
    ] {
        let mut w = wire(&small_gaussian());
        w.diag[1] = d;
        let b = frame(BlobKind::LowRankGaussian, &w);
        assert_eq!(
            codec::decode_gaussian::<8, 4>(&b),
            Err(CodecError::Invalid(e))
        );
    }
}

#[test]
fn non_finite_means_and_factors() {
    assert_eq!(
        G::new(&[f32::NAN, 0.0], &[1.0, 1.0], &[], 0),
        Err(ModelError::NonFinite)
    );
    assert_eq!(
        G::new(&[0.0, 0.0], &[1.0, 1.0], &[f32::INFINITY, 0.0], 1),
        Err(ModelError::NonFinite)
    );
    let mut w = wire(&small_gaussian());
    w.factor[0][0] = f32::NEG_INFINITY;
    let b = frame(BlobKind::LowRankGaussian, &w);
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&b),
        Err(CodecError::Invalid(ModelError::NonFinite))
    );
}

#[test]
fn singular_factor() {
    // U so large relative to d that the capacitance I + Uᵀ D⁻¹ U would overflow f32: those
    // values are beyond the parameter bounds, which are checked first.
    assert_eq!(
        G::new(&[0.0, 0.0], &[1e-30, 1e-30], &[1e20, 1e20], 1),
        Err(ModelError::OutOfRange)
    );
    assert_eq!(
        G::new(&[0.0, 0.0], &[1.0, 1.0], &[3e38, 3e38], 1),
        Err(ModelError::OutOfRange)
    );
    // Within the bounds: two parallel columns at the largest magnitude over the smallest
    // variance; the identity in I + Uᵀ D⁻¹ U is lost to rounding and the factorisation fails.
    assert_eq!(
        G::new(&[0.0, 0.0], &[1e-12, 1e-12], &[1e6, 1e6, 1e6, 1e6], 2),
        Err(ModelError::SingularFactor)
    );
    let mut w = wire(&small_gaussian());
    w.diag[0] = 1e-12;
    w.diag[1] = 1e-12;
    w.factor[0][0] = 1e6;
    w.factor[1][0] = 1e6;
    w.factor[0].push(1e6).unwrap();
    w.factor[1].push(1e6).unwrap();
    let b = frame(BlobKind::LowRankGaussian, &w);
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&b),
        Err(CodecError::Invalid(ModelError::SingularFactor))
    );
}

#[test]
fn mismatched_dimensions() {
    assert_eq!(
        G::new(&[0.0, 0.0], &[1.0], &[], 0),
        Err(ModelError::LengthMismatch)
    );
    assert_eq!(
        G::new(&[0.0, 0.0], &[1.0, 1.0], &[0.1, 0.1, 0.1], 1),
        Err(ModelError::LengthMismatch)
    );
    assert_eq!(G::new(&[], &[], &[], 0), Err(ModelError::Empty));
    // Wire: diagonal shorter than the mean; factor rows of different lengths.
    let mut w = wire(&small_gaussian());
    w.diag.pop();
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&frame(BlobKind::LowRankGaussian, &w)),
        Err(CodecError::Invalid(ModelError::LengthMismatch))
    );
    let mut w = wire(&small_gaussian());
    w.factor[1].push(0.5).unwrap();
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&frame(BlobKind::LowRankGaussian, &w)),
        Err(CodecError::Invalid(ModelError::LengthMismatch))
    );
    // Class model whose classes have another dimension than the PCA output.
    let pca: Pca<16, 4> = Pca::new(
        &[0.0; 5],
        &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        2,
    )
    .unwrap();
    let g3: Vec<LowRankGaussian<4, 2>> = (0..3)
        .map(|k| LowRankGaussian::diagonal(&[k as f32; 3], &[1.0; 3]).unwrap())
        .collect();
    let cc = ClassConditional::<3, 1, 4, 2>::from_gaussians(&g3).unwrap();
    let w = ClassModelWire::<3, 16, 4, 2>::from_models(&pca, &cc);
    assert_eq!(
        codec::decode_class_model::<3, 16, 4, 2>(&frame(BlobKind::ClassModel, &w)),
        Err(CodecError::Invalid(ModelError::DimensionMismatch))
    );
    // PCA component row of the wrong length.
    let mut pw = PcaWire::from_model(&pca);
    pw.components[0].pop();
    assert_eq!(
        codec::decode_pca::<16, 4>(&frame(BlobKind::Pca, &pw)),
        Err(CodecError::Invalid(ModelError::LengthMismatch))
    );
}

#[test]
fn capacities_exceeded() {
    // Dimension and rank beyond the type's capacity, through the constructor...
    assert_eq!(
        G::new(&[0.0; 9], &[1.0; 9], &[], 0),
        Err(ModelError::DimensionTooLarge)
    );
    assert_eq!(
        G::new(&[0.0; 4], &[1.0; 4], &[0.0; 20], 5),
        Err(ModelError::RankTooLarge)
    );
    assert_eq!(
        G::new(&[0.0; 2], &[1.0; 2], &[0.0; 6], 3),
        Err(ModelError::RankTooLarge)
    );
    // ...and through a blob written for a larger type: the sequence overflows the receiving
    // container, so the payload is malformed for this build.
    let big: LowRankGaussian<16, 4> = LowRankGaussian::diagonal(&[0.0; 12], &[1.0; 12]).unwrap();
    let b = frame(BlobKind::LowRankGaussian, &GaussianWire::from_model(&big));
    assert_eq!(codec::decode_gaussian::<16, 4>(&b).map(|g| g.dim()), Ok(12));
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&b),
        Err(CodecError::Malformed)
    );
    let wide: LowRankGaussian<8, 8> =
        LowRankGaussian::new(&[0.0; 6], &[1.0; 6], &[0.1; 36], 6).unwrap();
    let b = frame(BlobKind::LowRankGaussian, &GaussianWire::from_model(&wide));
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&b),
        Err(CodecError::Malformed)
    );
    // More classes than K.
    let g4: Vec<LowRankGaussian<4, 2>> = (0..4)
        .map(|k| LowRankGaussian::diagonal(&[k as f32; 2], &[1.0; 2]).unwrap())
        .collect();
    assert_eq!(
        ClassConditional::<3, 1, 4, 2>::from_gaussians(&g4).err(),
        Some(ModelError::TooMany)
    );
}

#[test]
fn cuprite_model_tables_and_scale() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/cuprite/model.bin");
    let m = CupriteModel::from_blob(&std::fs::read(path).unwrap()).unwrap();
    for eta in [f32::NAN, -1.0, f32::INFINITY] {
        let mut w = m.to_wire();
        w.noise_per_cell2 = eta;
        assert_eq!(
            CupriteModel::from_blob(&frame(BlobKind::Scenario, &w)),
            Err(CodecError::Invalid(ModelError::InvalidScale))
        );
    }
    let mut w = m.to_wire();
    w.confusion[2][0][0] = -0.1;
    assert_eq!(
        CupriteModel::from_blob(&frame(BlobKind::Scenario, &w)),
        Err(CodecError::Invalid(ModelError::BadProbabilities))
    );
    let mut w = m.to_wire();
    w.confusion.pop();
    assert_eq!(
        CupriteModel::from_blob(&frame(BlobKind::Scenario, &w)),
        Err(CodecError::Invalid(ModelError::LengthMismatch))
    );
    let mut w = m.to_wire();
    w.model.classes.pop();
    assert_eq!(
        CupriteModel::from_blob(&frame(BlobKind::Scenario, &w)),
        Err(CodecError::Invalid(ModelError::LengthMismatch))
    );
    let mut w = m.to_wire();
    w.model.classes[1].diag[0] = 0.0;
    assert_eq!(
        CupriteModel::from_blob(&frame(BlobKind::Scenario, &w)),
        Err(CodecError::Invalid(ModelError::NonPositiveVariance))
    );
}

// ---------------------------------------------------------------------------------------------
// Frames

#[test]
fn truncated_and_padded_blobs() {
    let b = blob_of(&small_gaussian());
    assert!(codec::decode_gaussian::<8, 4>(&b).is_ok());
    for cut in 0..b.len() {
        assert_eq!(
            codec::decode_gaussian::<8, 4>(&b[..cut]),
            Err(CodecError::Truncated),
            "cut {cut}"
        );
    }
    for pad in [1usize, 3, 100] {
        let mut p = b.clone();
        p.extend(std::iter::repeat_n(0u8, pad));
        assert_eq!(
            codec::decode_gaussian::<8, 4>(&p),
            Err(CodecError::LengthMismatch)
        );
    }
    // A declared length of u32::MAX is truncation, not an allocation or an overflow.
    let mut h = b.clone();
    h[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&h),
        Err(CodecError::Truncated)
    );
}

#[test]
fn wrong_magic_version_and_kind() {
    let b = blob_of(&small_gaussian());
    let mut m = b.clone();
    m[0] = b'X';
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&m),
        Err(CodecError::BadMagic)
    );
    for v in [0u16, FORMAT_VERSION + 1, u16::MAX] {
        let mut x = b.clone();
        x[4..6].copy_from_slice(&v.to_le_bytes());
        refresh_crc(&mut x);
        assert_eq!(
            codec::decode_gaussian::<8, 4>(&x),
            Err(CodecError::UnsupportedVersion)
        );
    }
    assert_eq!(codec::decode_pca::<16, 4>(&b), Err(CodecError::WrongKind));
    assert_eq!(CupriteModel::from_blob(&b), Err(CodecError::WrongKind));
    let mut k = b.clone();
    k[6..8].copy_from_slice(&999u16.to_le_bytes());
    refresh_crc(&mut k);
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&k),
        Err(CodecError::WrongKind)
    );
}

#[test]
fn valid_frame_with_a_bad_payload() {
    let b = blob_of(&small_gaussian());
    // Garbage payload under a correct CRC.
    let mut g = b.clone();
    for x in &mut g[HEADER_LEN..b.len() - 4] {
        *x = 0xFF;
    }
    refresh_crc(&mut g);
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&g),
        Err(CodecError::Malformed)
    );
    // A payload with bytes left over.
    let two = frame(BlobKind::LowRankGaussian, &(7u8, 8u8));
    assert_eq!(
        codec::decode_gaussian::<8, 4>(&two),
        Err(CodecError::Malformed)
    );
}

/// Every single-bit and every pair of bits flipped in a 45-byte Gaussian blob is detected.
#[test]
fn every_single_and_double_bit_flip_of_a_model_blob_is_detected() {
    let b = blob_of(&small_gaussian());
    let bits = b.len() * 8;
    let mut x = b.clone();
    let (mut singles, mut doubles) = (0usize, 0usize);
    let mut kinds = std::collections::BTreeMap::<String, usize>::new();
    let flip = |x: &mut Vec<u8>, i: usize| x[i / 8] ^= 1 << (i % 8);
    for i in 0..bits {
        flip(&mut x, i);
        let r = codec::decode_gaussian::<8, 4>(&x);
        assert!(r.is_err(), "flip {i} undetected");
        *kinds.entry(format!("{:?}", r.err().unwrap())).or_default() += 1;
        singles += 1;
        for j in i + 1..bits {
            flip(&mut x, j);
            assert!(
                codec::decode_gaussian::<8, 4>(&x).is_err(),
                "flips {i},{j} undetected"
            );
            doubles += 1;
            flip(&mut x, j);
        }
        flip(&mut x, i);
    }
    assert_eq!(x, b);
    assert_eq!(singles, bits);
    assert_eq!(doubles, bits * (bits - 1) / 2);
    println!("model blob of {} bytes: {singles}/{singles} single and {doubles}/{doubles} double flips detected; single-flip errors {kinds:?}", b.len());
}

// ---------------------------------------------------------------------------------------------
// Configurations

#[test]
fn search_configurations_are_validated() {
    let d = SearchConfig::DEFAULT;
    let cases = [
        (
            SearchConfig {
                ucb_c: f32::NAN,
                ..d
            },
            ConfigError::NonFinite,
        ),
        (
            SearchConfig {
                k_a: f32::INFINITY,
                ..d
            },
            ConfigError::NonFinite,
        ),
        (
            SearchConfig {
                epsilon: f32::NAN,
                ..d
            },
            ConfigError::NonFinite,
        ),
        (
            SearchConfig {
                alpha_o: f32::NEG_INFINITY,
                ..d
            },
            ConfigError::NonFinite,
        ),
        (SearchConfig { ucb_c: -1.0, ..d }, ConfigError::OutOfRange),
        (SearchConfig { k_a: 0.0, ..d }, ConfigError::OutOfRange),
        (SearchConfig { k_o: -3.0, ..d }, ConfigError::OutOfRange),
        (SearchConfig { alpha_a: 1.5, ..d }, ConfigError::OutOfRange),
        (SearchConfig { alpha_o: -0.1, ..d }, ConfigError::OutOfRange),
        (SearchConfig { epsilon: 1.0, ..d }, ConfigError::OutOfRange),
        (
            SearchConfig {
                epsilon: -1e-9,
                ..d
            },
            ConfigError::OutOfRange,
        ),
        (
            SearchConfig {
                max_node_particles: 0,
                ..d
            },
            ConfigError::OutOfRange,
        ),
    ];
    let p = RockSample::rs_7_8();
    let prior = |r: &mut shm_core::rng::Rng| p.sample_initial(r);
    let mut agent: Box<ShmAgent<RockSample, 8, 64, 64>> = Box::new(Agent::new(ShmBranching));
    // Refused before the agent was ever configured: it stays unconfigured.
    for (cfg, e) in cases {
        assert_eq!(cfg.validate(), Err(e), "{cfg:?}");
        assert_eq!(
            agent.configure(cfg, Budget::new(10, 10)),
            Err(AgentError::Config(e))
        );
        assert_eq!(agent.start(1, 8, prior), Err(AgentError::NotConfigured));
    }
    // Refused during a mission: the agent keeps its configuration and its belief.
    let budget = Budget::new(10, 10);
    agent.configure(d, budget).unwrap();
    agent.start(1, 8, prior).unwrap();
    let states = agent.belief().states().to_vec();
    for (cfg, e) in cases {
        assert_eq!(
            agent.configure(cfg, Budget::new(99, 99)),
            Err(AgentError::Config(e))
        );
        assert_eq!(*agent.search_config(), d);
        assert_eq!(*agent.budget(), budget);
        assert_eq!(agent.belief().states(), &states[..]);
    }
    assert_eq!(agent.decide(&p, &mut NoTicks).unwrap().fallback, None);
    // A node limit of zero leaves no room for the root: the search refuses and the agent
    // returns the safe action.
    let no_room = Budget {
        max_nodes: 0,
        ..Budget::new(10, 10)
    };
    agent.configure(d, no_room).unwrap();
    let s0 = agent.belief().states()[0];
    let dec = agent.decide(&p, &mut NoTicks).unwrap();
    assert_eq!(dec.fallback, Some(Fallback::Search(PlanError::NoRoom)));
    assert_eq!(dec.action, p.safe_action(&s0));
    // An empty belief cannot be planned on: the agent cannot be started with one, and does
    // not decide before it has started.
    let mut empty: Box<ShmAgent<RockSample, 8, 64, 64>> = Box::new(Agent::new(ShmBranching));
    empty.configure(d, Budget::new(10, 10)).unwrap();
    assert_eq!(
        empty.start(1, 0, prior),
        Err(AgentError::Belief(BeliefError::Empty))
    );
    assert!(empty.belief().is_empty() && !empty.is_running());
    assert_eq!(empty.decide(&p, &mut NoTicks), Err(AgentError::NotStarted));
}
