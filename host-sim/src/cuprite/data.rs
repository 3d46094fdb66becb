//! Loading the shipped USGS library subset and synthesising airborne-like pixels from it.
//!
//! ## Data
//! `data/cuprite/usgs1995_aviris224_cuprite_subset.csv` (the rows of the USGS 1995 library on
//! the 224 AVIRIS channels that this study needs; provenance in `data/cuprite/README.md`) and
//! `data/cuprite/usgs1995_aviris224_bands.csv` (band centres and FWHM).
//!
//! ## Band mask
//! The atmospheric water-absorption regions 1.35–1.45 µm and 1.80–1.95 µm and everything above
//! 2.45 µm (low signal, noisy detector edge) are removed: 193 of 224 channels remain. Removed
//! channels get weight zero in the PCA, so the trained projection still takes a full 224-channel
//! spectrum.
//!
//! ## Pixel synthesis (the physical model)
//! A pixel of class y from library spectrum r (reflectance, per band b) is
//!
//! x_b = s · ((1 − a) r_b + a g_b) + σ_b z_b
//!
//! * s ~ U[0.7, 1.3]: illumination / topographic scale (slope, shadow, albedo calibration);
//! * a ~ U[0, 0.35]: areal abundance of a Cuprite background mineral in the footprint (linear
//!   mixing), g a spectrum of alunite, kaolinite or muscovite (mineral and spectrum uniform);
//! * z_b ~ N(0, 1), σ_b = ρ_ref / SNR(λ_b) with ρ_ref = 0.3 and SNR(λ) = 150 for λ ≤ 1.0 µm,
//!   falling linearly to 50 at 2.45 µm (the shape of an imaging spectrometer's SNR curve: the
//!   SWIR detector sees far fewer photons than the VNIR one).
//!
//! ## Train/test split by library spectrum
//! For every mineral (the five classes and the three backgrounds) the library spectra are
//! shuffled with a fixed seed and ⌈n/3⌉ are held out. Training pixels use only training spectra
//! (of the class and of the background), test pixels only held-out spectra, so no test pixel
//! comes from a spectrum seen in training. (Grain-size fractions of one specimen, e.g. Chlorite
//! SMR-13.a–e, are separate library spectra and may fall on both sides.)

use shm_core::rng::{below, rng_from_seed, standard_normal, uniform01, Rng};
use shm_scenarios::cuprite::{CLASS_NAMES, NUM_CLASSES, RAW_BANDS};
use std::path::{Path, PathBuf};

/// Background minerals mixed into the pixels.
pub const BACKGROUND_NAMES: [&str; 3] = ["alunite", "kaolinite", "muscovite"];

/// Library file name.
pub const LIBRARY_FILE: &str = "usgs1995_aviris224_cuprite_subset.csv";
/// Band file name.
pub const BANDS_FILE: &str = "usgs1995_aviris224_bands.csv";

/// The default data directory: `data/cuprite` of the workspace.
pub fn default_data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("data")
        .join("cuprite")
}

/// One library spectrum.
#[derive(Clone, Debug)]
pub struct LibSpectrum {
    /// The USGS sample name.
    pub name: String,
    /// Reflectance on the 224 channels.
    pub values: Vec<f64>,
}

/// The library subset and the band mask.
#[derive(Clone, Debug)]
pub struct Library {
    /// Band centres, µm.
    pub wavelengths: Vec<f64>,
    /// Indices of the kept channels.
    pub keep: Vec<usize>,
    /// Spectra of each class, in [`CLASS_NAMES`] order.
    pub classes: Vec<Vec<LibSpectrum>>,
    /// Spectra of each background mineral, in [`BACKGROUND_NAMES`] order.
    pub backgrounds: Vec<Vec<LibSpectrum>>,
}

/// Whether a channel at `um` micrometres is kept.
pub fn band_kept(um: f64) -> bool {
    !((1.35..=1.45).contains(&um) || (1.80..=1.95).contains(&um) || um > 2.45)
}

fn class_of(name: &str) -> Option<(bool, usize)> {
    let n = name.to_ascii_lowercase();
    if n.contains('+') {
        return None;
    }
    let first = n.split([' ', '_']).next().unwrap_or("");
    if let Some(k) = CLASS_NAMES.iter().position(|c| *c == first) {
        return Some((true, k));
    }
    BACKGROUND_NAMES
        .iter()
        .position(|c| *c == first)
        .map(|k| (false, k))
}

/// Checks, before any work, that `--data` (default: the shipped folder) holds both CSVs.
pub fn check_data_dir(dir: Option<&PathBuf>) -> Result<(), String> {
    let dir = dir.cloned().unwrap_or_else(default_data_dir);
    for f in [LIBRARY_FILE, BANDS_FILE] {
        let p = dir.join(f);
        if !p.is_file() {
            return Err(format!(
                "--data {}: no file {f} there (the shipped copy is in data/cuprite/)",
                dir.display()
            ));
        }
    }
    Ok(())
}

/// Loads the library from `dir`.
pub fn load(dir: &Path) -> Result<Library, String> {
    let read = |f: &str| {
        let p = dir.join(f);
        crate::cli::input::read_text(&p, crate::cli::input::DATA_CAP)
    };
    let bands = read(BANDS_FILE)?;
    let mut wavelengths = Vec::new();
    for (i, line) in bands.lines().enumerate().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        let w = cols
            .get(1)
            .and_then(|s| s.trim().parse::<f64>().ok())
            .ok_or(format!("{BANDS_FILE}: bad line {}", i + 1))?;
        wavelengths.push(w);
    }
    if wavelengths.len() != RAW_BANDS {
        return Err(format!(
            "{BANDS_FILE}: {} bands, expected {RAW_BANDS}",
            wavelengths.len()
        ));
    }
    let keep: Vec<usize> = (0..RAW_BANDS)
        .filter(|&b| band_kept(wavelengths[b]))
        .collect();
    let lib = read(LIBRARY_FILE)?;
    let mut classes = vec![Vec::new(); NUM_CLASSES];
    let mut backgrounds = vec![Vec::new(); BACKGROUND_NAMES.len()];
    for (i, line) in lib.lines().enumerate().skip(1) {
        let mut cols = line.split(',');
        let name = cols.next().unwrap_or("").trim().to_string();
        let values: Result<Vec<f64>, _> = cols.map(|c| c.trim().parse::<f64>()).collect();
        let values = values.map_err(|e| format!("{LIBRARY_FILE}: line {}: {e}", i + 1))?;
        if values.len() != RAW_BANDS || values.iter().any(|v| !v.is_finite()) {
            return Err(format!("{LIBRARY_FILE}: line {}: bad spectrum", i + 1));
        }
        match class_of(&name) {
            Some((true, k)) => classes[k].push(LibSpectrum { name, values }),
            Some((false, k)) => backgrounds[k].push(LibSpectrum { name, values }),
            None => {}
        }
    }
    for (k, c) in classes.iter().enumerate() {
        if c.len() < 2 {
            return Err(format!(
                "class {} has {} spectra (need 2)",
                CLASS_NAMES[k],
                c.len()
            ));
        }
    }
    for (k, c) in backgrounds.iter().enumerate() {
        if c.len() < 2 {
            return Err(format!(
                "background {} has {} spectra",
                BACKGROUND_NAMES[k],
                c.len()
            ));
        }
    }
    Ok(Library {
        wavelengths,
        keep,
        classes,
        backgrounds,
    })
}

/// Which side of the split.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Training spectra.
    Train,
    /// Held-out spectra.
    Test,
}

/// The split: for every mineral, the indices of its training and held-out spectra.
#[derive(Clone, Debug)]
pub struct Split {
    /// Per class: (train indices, test indices).
    pub classes: Vec<(Vec<usize>, Vec<usize>)>,
    /// Per background mineral: (train indices, test indices).
    pub backgrounds: Vec<(Vec<usize>, Vec<usize>)>,
}

fn split_one(n: usize, rng: &mut Rng) -> (Vec<usize>, Vec<usize>) {
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = below(rng, i + 1);
        idx.swap(i, j);
    }
    let n_test = n.div_ceil(3);
    let test: Vec<usize> = idx[..n_test].to_vec();
    let mut train: Vec<usize> = idx[n_test..].to_vec();
    train.sort_unstable();
    let mut test = test;
    test.sort_unstable();
    (train, test)
}

/// The seeded split by library spectrum.
pub fn split(lib: &Library, seed: u64) -> Split {
    let mut rng = rng_from_seed(seed ^ 0x5011_7000);
    Split {
        classes: lib
            .classes
            .iter()
            .map(|c| split_one(c.len(), &mut rng))
            .collect(),
        backgrounds: lib
            .backgrounds
            .iter()
            .map(|c| split_one(c.len(), &mut rng))
            .collect(),
    }
}

/// Parameters of the pixel model (see the module docs).
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct PixelModel {
    /// Illumination scale range.
    pub scale: (f64, f64),
    /// Background abundance range.
    pub abundance: (f64, f64),
    /// Reference reflectance of the noise.
    pub rho_ref: f64,
    /// SNR at and below 1.0 µm.
    pub snr_vnir: f64,
    /// SNR at 2.45 µm.
    pub snr_swir: f64,
}

impl PixelModel {
    /// The documented defaults.
    pub const DEFAULT: Self = Self {
        scale: (0.7, 1.3),
        abundance: (0.0, 0.35),
        rho_ref: 0.3,
        snr_vnir: 150.0,
        snr_swir: 50.0,
    };

    /// SNR at `um` micrometres.
    pub fn snr(&self, um: f64) -> f64 {
        if um <= 1.0 {
            self.snr_vnir
        } else {
            let t = ((um - 1.0) / (2.45 - 1.0)).clamp(0.0, 1.0);
            self.snr_vnir + t * (self.snr_swir - self.snr_vnir)
        }
    }
}

/// The pixel model's parameters on the command line (`train` and `lda`), defaulting to
/// [`PixelModel::DEFAULT`]; other values are for sensitivity studies (docs/cuprite.md).
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct PixelArgs {
    /// Smallest background abundance a of a pixel.
    #[arg(long, default_value_t = PixelModel::DEFAULT.abundance.0)]
    pub abundance_min: f64,
    /// Largest background abundance a of a pixel.
    #[arg(long, default_value_t = PixelModel::DEFAULT.abundance.1)]
    pub abundance_max: f64,
    /// Sensor SNR at and below 1.0 µm.
    #[arg(long, default_value_t = PixelModel::DEFAULT.snr_vnir)]
    pub snr_vnir: f64,
    /// Sensor SNR at 2.45 µm.
    #[arg(long, default_value_t = PixelModel::DEFAULT.snr_swir)]
    pub snr_swir: f64,
}

impl PixelArgs {
    /// The pixel model, or why the values are refused.
    pub fn model(&self) -> Result<PixelModel, String> {
        let (lo, hi) = (self.abundance_min, self.abundance_max);
        if !(0.0..=1.0).contains(&lo) || !(0.0..=1.0).contains(&hi) || lo > hi {
            return Err(format!(
                "background abundance range [{lo}, {hi}] must lie in [0, 1], min ≤ max"
            ));
        }
        for snr in [self.snr_vnir, self.snr_swir] {
            if !(snr.is_finite() && snr > 0.0) {
                return Err(format!("SNR {snr} must be positive and finite"));
            }
        }
        Ok(PixelModel {
            abundance: (lo, hi),
            snr_vnir: self.snr_vnir,
            snr_swir: self.snr_swir,
            ..PixelModel::DEFAULT
        })
    }
}

/// Synthesised pixels: full 224-channel rows (removed channels are kept but never used).
#[derive(Clone, Debug, Default)]
pub struct Pixels {
    /// Rows of 224 reflectances.
    pub x: Vec<Vec<f64>>,
    /// Class of each row.
    pub y: Vec<usize>,
}

fn u(rng: &mut Rng, r: (f64, f64)) -> f64 {
    r.0 + (r.1 - r.0) * f64::from(uniform01(rng))
}

/// Synthesises `per_class` pixels of every class from one side of the split.
pub fn synthesise(
    lib: &Library,
    split: &Split,
    side: Side,
    per_class: usize,
    model: &PixelModel,
    seed: u64,
) -> Pixels {
    let mut rng = rng_from_seed(seed ^ if side == Side::Train { 0x7A1 } else { 0x7E57 });
    let sigma: Vec<f64> = lib
        .wavelengths
        .iter()
        .map(|&w| model.rho_ref / model.snr(w))
        .collect();
    let pick = |(tr, te): &(Vec<usize>, Vec<usize>)| -> Vec<usize> {
        if side == Side::Train {
            tr.clone()
        } else {
            te.clone()
        }
    };
    let mut out = Pixels::default();
    for k in 0..NUM_CLASSES {
        let own = pick(&split.classes[k]);
        for _ in 0..per_class {
            let r = &lib.classes[k][own[below(&mut rng, own.len())]].values;
            let bm = below(&mut rng, BACKGROUND_NAMES.len());
            let bidx = pick(&split.backgrounds[bm]);
            let g = &lib.backgrounds[bm][bidx[below(&mut rng, bidx.len())]].values;
            let s = u(&mut rng, model.scale);
            let a = u(&mut rng, model.abundance);
            let x: Vec<f64> = (0..RAW_BANDS)
                .map(|b| {
                    let z = f64::from(standard_normal(&mut rng));
                    s * ((1.0 - a) * r[b] + a * g[b]) + sigma[b] * z
                })
                .collect();
            out.x.push(x);
            out.y.push(k);
        }
    }
    out
}
