//! The Cuprite study: data, pixel synthesis, model training, LDA, baselines and Table II.
//!
//! * [`data`]: the shipped USGS library subset, the band mask and the pixel model.
//! * [`train`]: `shm-sim train`, PCA + diag-plus-low-rank class Gaussians + confusion tables,
//!   written as the model blob `data/cuprite/model.bin`.
//! * [`lda`]: `shm-sim lda`, the LDA confusion matrix on held-out pixels.
//! * [`baselines`]: Random, Greedy and pSPIEL (and their oracle variants) with ML-collapsed
//!   belief updates.
//! * [`study`]: `shm-sim cuprite`, 100 seeded trials per planner, Table II, the path figure.
//! * [`sweep`]: `shm-sim cuprite-sweep`, the study across sensor qualities.
//! * [`hypotheses`]: `shm-sim hypotheses`, the study with investigation hypotheses above the
//!   minerals (flat against hierarchical belief, Y against H objective); its figure in
//!   [`hypotheses_figure`].
//! * [`svg`]: the figures.

pub mod baselines;
pub mod data;
pub mod hypotheses;
pub mod hypotheses_figure;
pub mod lda;
pub mod study;
pub mod svg;
pub mod sweep;
pub mod train;

use shm_scenarios::cuprite::CupriteModel;
use std::path::Path;

/// Loads and validates the model blob at `path` (default `data/cuprite/model.bin`).
pub fn load_model(path: Option<&Path>) -> Result<CupriteModel, String> {
    let p = path.map_or_else(
        || data::default_data_dir().join("model.bin"),
        Path::to_path_buf,
    );
    let bytes = crate::cli::input::read_capped(&p, crate::cli::input::MODEL_CAP)?;
    CupriteModel::from_blob(&bytes).map_err(|e| format!("{}: {e}", p.display()))
}

/// The command line as typed, for the reports (the main job, typed as a bare `shm-sim`, is
/// recorded with the subcommand it runs).
pub fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() {
        "shm-sim (the main job: shm-sim cuprite --results results/cuprite/latest)".into()
    } else {
        format!("shm-sim {}", args.join(" "))
    }
}
