//! Writes the committed seed corpus `fuzz/corpus/<target>/` (small, valid inputs that reach
//! deep into each target): `cargo run --example make_corpus` from `fuzz/`.
use shm_core::codec;
use shm_core::model::{ClassConditional, LowRankGaussian, Pca};
use shm_core::planner::SearchConfig;
use std::path::Path;

fn write(target: &str, name: &str, bytes: &[u8]) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(name), bytes).unwrap();
}

fn sel(s: u8, blob: &[u8]) -> Vec<u8> {
    let mut v = vec![s];
    v.extend_from_slice(blob);
    v
}

fn f32_raw(v: &mut Vec<u8>, x: f32) {
    v.push(0);
    v.extend_from_slice(&x.to_le_bytes());
}

fn plan_input(
    sel: u8,
    cfg: &SearchConfig,
    sims: u8,
    depth: u16,
    nodes: u8,
    deadline: Option<u8>,
    cap: Option<u16>,
) -> Vec<u8> {
    let mut v = vec![sel];
    for x in [
        cfg.ucb_c,
        cfg.k_a,
        cfg.alpha_a,
        cfg.k_o,
        cfg.alpha_o,
        cfg.epsilon,
    ] {
        f32_raw(&mut v, x);
    }
    v.extend_from_slice(&[0, cfg.max_node_particles.min(255) as u8]);
    v.push(sims);
    v.extend_from_slice(&depth.to_le_bytes());
    v.extend_from_slice(&[0, nodes]);
    match deadline {
        Some(d) => v.extend_from_slice(&[1, d]),
        None => v.push(0),
    }
    v.push(7); // particles
    v.extend_from_slice(&42u64.to_le_bytes());
    // Rover cell (and, for Cuprite, the step count), then the transition cap.
    if sel & 1 == 0 {
        v.extend_from_slice(&[3, 4]);
    } else {
        v.extend_from_slice(&[3, 4, 5]);
    }
    match cap {
        Some(c) => {
            v.push(2);
            v.extend_from_slice(&c.to_le_bytes());
        }
        None => v.push(0),
    }
    v
}

fn main() {
    let mut buf = vec![0u8; 32768];
    // model_blob
    let g1 = LowRankGaussian::<8, 4>::new(&[0.5, -1.0], &[1.0, 2.0], &[0.3, -0.2], 1).unwrap();
    let n = codec::encode_gaussian(&g1, &mut buf).unwrap();
    write("model_blob", "gaussian-d2r1", &sel(0, &buf[..n]));
    let g2 = LowRankGaussian::<8, 4>::diagonal(&[1.0; 8], &[0.5; 8]).unwrap();
    let n = codec::encode_gaussian(&g2, &mut buf).unwrap();
    write("model_blob", "gaussian-d8r0", &sel(0, &buf[..n]));
    let u: Vec<f32> = (0..32)
        .map(|i| ((i * 7 % 11) as f32 - 5.0) / 10.0)
        .collect();
    let g3 = LowRankGaussian::<8, 4>::new(&[0.0; 8], &[0.1; 8], &u, 4).unwrap();
    let n = codec::encode_gaussian(&g3, &mut buf).unwrap();
    write("model_blob", "gaussian-d8r4", &sel(0, &buf[..n]));
    let pca = Pca::<16, 4>::new(
        &[0.1, 0.2, 0.3, 0.4, 0.5],
        &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.6, 0.8, 0.0, 0.0],
        2,
    )
    .unwrap();
    let n = codec::encode_pca(&pca, &mut buf).unwrap();
    write("model_blob", "pca-5to2", &sel(1, &buf[..n]));
    let cls: Vec<LowRankGaussian<4, 2>> = (0..3)
        .map(|k| {
            LowRankGaussian::new(&[k as f32, -(k as f32)], &[1.0, 0.5], &[0.2, 0.1], 1).unwrap()
        })
        .collect();
    let cc = ClassConditional::<3, 1, 4, 2>::from_gaussians(&cls).unwrap();
    let n = codec::encode_class_model(&pca, &cc, &mut buf).unwrap();
    write("model_blob", "class-3x2", &sel(2, &buf[..n]));
    write(
        "model_blob",
        "cuprite-shipped",
        &sel(3, shm_fuzz::CUPRITE_BLOB),
    );

    // checkpoint
    write(
        "checkpoint",
        "rs-4-uniform",
        &sel(0, &shm_fuzz::sample_checkpoint(false, 4, 2, true)),
    );
    write(
        "checkpoint",
        "rs-3-weighted",
        &sel(0, &shm_fuzz::sample_checkpoint(false, 3, 3, false)),
    );
    write(
        "checkpoint",
        "rs-16",
        &sel(2, &shm_fuzz::sample_checkpoint(false, 16, 4, true)),
    );
    write(
        "checkpoint",
        "cu-4",
        &sel(1, &shm_fuzz::sample_checkpoint(true, 4, 5, true)),
    );
    write(
        "checkpoint",
        "cu-1",
        &sel(3, &shm_fuzz::sample_checkpoint(true, 1, 6, false)),
    );
    write(
        "checkpoint",
        "cu-hierarchical",
        &sel(5, &shm_fuzz::sample_hierarchical_checkpoint(7, 8)),
    );

    // belief_rocksample: rover, n, (rocks, weight) × n, seed, (action, obs) pairs.
    let mut v = vec![2, 0, 3];
    for i in 0..4u8 {
        v.extend_from_slice(&[i * 37, 1 + i % 3]);
    }
    v.extend_from_slice(&9u64.to_le_bytes());
    v.extend_from_slice(&[5, 1, 4, 0, 6, 2, 0, 0, 5, 2, 13, 1, 5, 7]);
    write("belief_rocksample", "rover-on-rock0", &v);
    let mut v = vec![0, 3, 7];
    for i in 0..8u8 {
        v.extend_from_slice(&[i, 1]);
    }
    v.extend_from_slice(&1u64.to_le_bytes());
    v.extend_from_slice(&[7, 1, 8, 2, 2, 0, 12, 1, 0, 1]);
    write("belief_rocksample", "start", &v);

    // belief_cuprite: rover, t, n, seed, seed, (action, mode, payload) ...
    let mut v = vec![0, 9, 0, 7];
    v.extend_from_slice(&3u64.to_le_bytes());
    v.extend_from_slice(&4u64.to_le_bytes());
    v.extend_from_slice(&[4, 2, 0, 1, 0]); // sampled spectrum, component 0 set to 0
    v.extend_from_slice(&[6, 2, 3, 2, 16]);
    v.extend_from_slice(&[1, 3]);
    v.extend_from_slice(&[5, 1, 2, 16, 2, 32, 3, 8, 1, 0, 2, 1, 2, 2, 2, 3, 2, 4]);
    write("belief_cuprite", "start", &v);
    let mut v = vec![5, 5, 30, 4];
    v.extend_from_slice(&5u64.to_le_bytes());
    v.extend_from_slice(&6u64.to_le_bytes());
    v.extend_from_slice(&[8, 0]);
    for x in [f32::NAN, 1e-40, 1e30, 0.0, 1.0, -1.0, f32::INFINITY, 2.0] {
        v.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    v.extend_from_slice(&[9, 2, 1, 5, 7]);
    write("belief_cuprite", "late-hostile", &v);

    // plan_step
    let d = SearchConfig::DEFAULT;
    write(
        "plan_step",
        "rs-shm",
        &plan_input(0, &d, 64, 40, 255, None, None),
    );
    write(
        "plan_step",
        "rs-pomcpow",
        &plan_input(2, &d, 64, 40, 255, None, None),
    );
    let eps0 = SearchConfig { epsilon: 0.0, ..d };
    write(
        "plan_step",
        "cu-shm-eps0",
        &plan_input(1, &eps0, 64, 36, 255, None, None),
    );
    let wide = SearchConfig {
        k_a: 1e30,
        alpha_a: 1.0,
        k_o: 1e30,
        alpha_o: 1.0,
        ..d
    };
    write(
        "plan_step",
        "cu-pomcpow-wide",
        &plan_input(3, &wide, 64, 1000, 3, Some(9), None),
    );
    let narrow = SearchConfig {
        k_a: 1e-30,
        alpha_a: 0.0,
        k_o: 1e-30,
        alpha_o: 0.0,
        ucb_c: 0.0,
        ..d
    };
    write(
        "plan_step",
        "rs-narrow",
        &plan_input(0, &narrow, 64, 0, 1, None, None),
    );
    write(
        "plan_step",
        "rs-shm-cap",
        &plan_input(0, &d, 64, 40, 255, None, Some(300)),
    );
    write(
        "plan_step",
        "cu-shm-cap",
        &plan_input(1, &eps0, 64, 36, 255, None, Some(500)),
    );
    println!("corpus written");
}
