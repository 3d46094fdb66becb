//! `shm-sim train`: fits the Cuprite observation model and writes the validated model blob.
//!
//! 1. Synthesise training and held-out pixels ([`super::data`]).
//! 2. PCA on the training pixels (kept channels only), whitened so that every retained component
//!    has unit pooled variance; the variance kept per component count is reported.
//! 3. For every candidate dimension k = 2 … [`OBS_DIM`], one Gaussian per class with covariance
//!    diag + low rank (the top `rank` eigenvectors of the class covariance, scaled by
//!    √(λ − σ²) with σ² the mean of the remaining eigenvalues, and the diagonal set to the
//!    residual variance so that the marginal variances are exact). The held-out accuracy of the
//!    maximum-likelihood classifier decides k: the smallest k within 0.5 points of the best.
//! 4. The distance-noise coefficient η = v̄ / d₀², v̄ the mean within-class variance per
//!    dimension and d₀ (`--noise-ref-cells`) the distance at which the added noise equals it.
//! 5. P(ỹ | y, ℓ) by Monte Carlo from the noisy model: `--mc-samples` draws per class and level,
//!    labelled by the maximum-likelihood class, with ½-count smoothing so no entry is zero.
//! 6. Encode, decode again (validation) and write `data/cuprite/model.bin`, plus a report in
//!    `results/cuprite/latest/train.md` and `.json` (by default).

use super::data::{self, Library, PixelArgs, PixelModel, Pixels, Side, Split};
use crate::cli::values::{positive, usize_in};
use nalgebra::{DMatrix, SymmetricEigen};
use shm_core::model::LowRankGaussian;
use shm_core::rng::rng_from_seed;
use shm_scenarios::cuprite::{
    ClassModel, CupriteModel, CupritePca, LevelTable, CLASS_NAMES, NUM_CLASSES, NUM_LEVELS,
    OBS_DIM, RANK, RAW_BANDS,
};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `train`.
#[derive(Clone, Debug, clap::Args)]
pub struct TrainArgs {
    /// Directory with the library and band CSVs.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Where to write the model blob. The shipped `data/cuprite/model.bin` is replaced only
    /// with `--replace-shipped`.
    #[arg(long, default_value = "results/cuprite/latest/model.bin")]
    pub out: PathBuf,
    /// Allow `--out` inside the shipped data directory (to regenerate the shipped model).
    #[arg(long)]
    pub replace_shipped: bool,
    /// Directory for the report.
    #[arg(long, default_value = "results/cuprite/latest")]
    pub results: PathBuf,
    /// Seed of the split, the pixels and the Monte Carlo.
    #[arg(long, default_value_t = 2024)]
    pub seed: u64,
    /// Training pixels per class.
    #[arg(long, default_value_t = 1500, value_parser = usize_in(MIN_PIXELS_PER_CLASS, 1_000_000))]
    pub train_per_class: usize,
    /// Held-out pixels per class.
    #[arg(long, default_value_t = 600, value_parser = usize_in(1, 1_000_000))]
    pub test_per_class: usize,
    /// Force the PCA dimension instead of choosing it (2 … 8).
    #[arg(long, value_parser = usize_in(2, OBS_DIM))]
    pub dims: Option<usize>,
    /// Rank of the low-rank covariance part (0 … 4, and below the PCA dimension).
    #[arg(long, default_value_t = 3, value_parser = usize_in(0, RANK))]
    pub rank: usize,
    /// Distance (cells) at which the distance noise equals the mean within-class variance.
    #[arg(long, default_value_t = 1.5, value_parser = positive, allow_negative_numbers = true)]
    pub noise_ref_cells: f64,
    /// Monte Carlo draws per class and level for the confusion tables (100 … 10 000 000).
    #[arg(long, default_value_t = 20000, value_parser = usize_in(100, 10_000_000))]
    pub mc_samples: usize,
    /// The pixel model.
    #[command(flatten)]
    pub pixels: PixelArgs,
}

/// A fitted PCA: mean and eigenvectors on all 224 channels (zero on removed ones).
#[derive(Clone, Debug)]
pub struct PcaFit {
    /// Mean spectrum.
    pub mean: Vec<f64>,
    /// Eigenvalues, descending.
    pub evals: Vec<f64>,
    /// Unit eigenvectors (224 entries each).
    pub evecs: Vec<Vec<f64>>,
}

/// The synthesised data of a run.
pub struct Dataset {
    /// The library.
    pub lib: Library,
    /// The split.
    pub split: Split,
    /// Training pixels.
    pub train: Pixels,
    /// Held-out pixels.
    pub test: Pixels,
}

/// Loads the library and synthesises both pixel sets.
pub fn dataset(
    dir: Option<&PathBuf>,
    seed: u64,
    n_train: usize,
    n_test: usize,
    pm: &PixelModel,
) -> Result<Dataset, String> {
    let dir = dir.cloned().unwrap_or_else(data::default_data_dir);
    let lib = data::load(&dir)?;
    let split = data::split(&lib, seed);
    let train = data::synthesise(&lib, &split, Side::Train, n_train, pm, seed);
    let test = data::synthesise(&lib, &split, Side::Test, n_test, pm, seed);
    Ok(Dataset {
        lib,
        split,
        train,
        test,
    })
}

/// PCA of the kept channels of `px`.
pub fn fit_pca(keep: &[usize], px: &Pixels) -> PcaFit {
    let n = px.x.len();
    let b = keep.len();
    let mut mean = vec![0.0; b];
    for x in &px.x {
        for (m, &k) in mean.iter_mut().zip(keep) {
            *m += x[k];
        }
    }
    for m in &mut mean {
        *m /= n as f64;
    }
    let mut centred = DMatrix::<f64>::zeros(n, b);
    for (i, x) in px.x.iter().enumerate() {
        for (j, &k) in keep.iter().enumerate() {
            centred[(i, j)] = x[k] - mean[j];
        }
    }
    let cov = (centred.transpose() * &centred) / ((n - 1) as f64);
    let eig = SymmetricEigen::new(cov);
    let mut order: Vec<usize> = (0..b).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let mut full_mean = vec![0.0; RAW_BANDS];
    for (j, &k) in keep.iter().enumerate() {
        full_mean[k] = mean[j];
    }
    let evals: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i].max(0.0)).collect();
    let evecs: Vec<Vec<f64>> = order
        .iter()
        .map(|&i| {
            let mut v = vec![0.0; RAW_BANDS];
            for (j, &k) in keep.iter().enumerate() {
                v[k] = eig.eigenvectors[(j, i)];
            }
            v
        })
        .collect();
    PcaFit {
        mean: full_mean,
        evals,
        evecs,
    }
}

/// Whitened scores of `x` on the first `k` components.
pub fn project(p: &PcaFit, k: usize, x: &[f64]) -> Vec<f64> {
    (0..k)
        .map(|j| {
            let s: f64 = p.evecs[j]
                .iter()
                .zip(x)
                .zip(&p.mean)
                .map(|((w, xi), m)| w * (xi - m))
                .sum();
            s / p.evals[j].max(1e-300).sqrt()
        })
        .collect()
}

/// The core PCA (whitened rows) for dimension `k`.
pub fn core_pca(p: &PcaFit, k: usize) -> Result<CupritePca, String> {
    let mean: Vec<f32> = p.mean.iter().map(|&v| v as f32).collect();
    let mut rows = Vec::with_capacity(k * RAW_BANDS);
    for j in 0..k {
        let s = p.evals[j].max(1e-300).sqrt();
        rows.extend(p.evecs[j].iter().map(|&w| (w / s) as f32));
    }
    CupritePca::new(&mean, &rows, k).map_err(|e| format!("pca: {e}"))
}

/// Per-class fit statistics.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ClassFit {
    /// Class name.
    pub class: String,
    /// Mean within-class variance per dimension (trace / k).
    pub mean_variance: f64,
    /// Fraction of the class covariance trace in the low-rank part.
    pub low_rank_fraction: f64,
}

/// Fits one diag + low-rank Gaussian per class on scores `z`.
pub fn fit_classes(
    z: &[Vec<f64>],
    y: &[usize],
    k: usize,
    rank: usize,
) -> Result<(ClassModel, Vec<ClassFit>), String> {
    let r = rank.min(k.saturating_sub(1)).min(RANK);
    let mut gs = Vec::new();
    let mut fits = Vec::new();
    #[allow(clippy::needless_range_loop)]
    for c in 0..NUM_CLASSES {
        let rows: Vec<&Vec<f64>> = z
            .iter()
            .zip(y)
            .filter(|(_, &yy)| yy == c)
            .map(|(v, _)| v)
            .collect();
        let n = rows.len();
        if n < k + 2 {
            return Err(format!("class {}: {n} pixels", CLASS_NAMES[c]));
        }
        let mut mu = vec![0.0; k];
        for v in &rows {
            for (m, x) in mu.iter_mut().zip(v.iter()) {
                *m += x;
            }
        }
        mu.iter_mut().for_each(|m| *m /= n as f64);
        let mut cov = DMatrix::<f64>::zeros(k, k);
        for v in &rows {
            for a in 0..k {
                for b in 0..k {
                    cov[(a, b)] += (v[a] - mu[a]) * (v[b] - mu[b]);
                }
            }
        }
        cov /= (n - 1) as f64;
        let eig = SymmetricEigen::new(cov.clone());
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        let lam: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i].max(0.0)).collect();
        let sigma2 = if r < k {
            lam[r..].iter().sum::<f64>() / (k - r) as f64
        } else {
            0.0
        };
        let mut factor = vec![0.0f64; k * r];
        for (j, &oi) in order.iter().take(r).enumerate() {
            let s = (lam[j] - sigma2).max(0.0).sqrt();
            for i in 0..k {
                factor[i * r + j] = eig.eigenvectors[(i, oi)] * s;
            }
        }
        let trace: f64 = (0..k).map(|i| cov[(i, i)]).sum();
        let floor = 1e-6 * trace / k as f64;
        let diag: Vec<f64> = (0..k)
            .map(|i| {
                let lr: f64 = (0..r).map(|j| factor[i * r + j].powi(2)).sum();
                (cov[(i, i)] - lr).max(floor)
            })
            .collect();
        let lr_trace: f64 = factor.iter().map(|v| v * v).sum();
        let f32v = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
        let g = LowRankGaussian::<OBS_DIM, RANK>::new(&f32v(&mu), &f32v(&diag), &f32v(&factor), r)
            .map_err(|e| format!("class {}: {e}", CLASS_NAMES[c]))?;
        gs.push(g);
        fits.push(ClassFit {
            class: CLASS_NAMES[c].to_string(),
            mean_variance: trace / k as f64,
            low_rank_fraction: if trace > 0.0 { lr_trace / trace } else { 0.0 },
        });
    }
    let model = ClassModel::from_gaussians(&gs).map_err(|e| e.to_string())?;
    Ok((model, fits))
}

/// Maximum-likelihood label of `o` under `models` (uniform class prior).
pub fn ml_label(models: &[LowRankGaussian<OBS_DIM, RANK>], o: &[f32; OBS_DIM]) -> usize {
    let mut best = (0usize, f32::NEG_INFINITY);
    for (k, g) in models.iter().enumerate() {
        let ll = g.log_density(o);
        if ll > best.1 {
            best = (k, ll);
        }
    }
    best.0
}

fn gaussians(model: &ClassModel) -> Vec<LowRankGaussian<OBS_DIM, RANK>> {
    model
        .classes()
        .iter()
        .filter_map(|m| m.component(0).copied())
        .collect()
}

/// Held-out ML accuracy and row-normalised confusion of a class model on scores `z`.
pub fn ml_confusion(model: &ClassModel, z: &[Vec<f64>], y: &[usize]) -> (f64, Vec<Vec<f64>>) {
    let gs = gaussians(model);
    let mut conf = vec![vec![0.0; NUM_CLASSES]; NUM_CLASSES];
    let mut correct = 0usize;
    for (v, &t) in z.iter().zip(y) {
        let mut o = [0.0f32; OBS_DIM];
        for (d, &s) in o.iter_mut().zip(v) {
            *d = s as f32;
        }
        let l = ml_label(&gs, &o);
        conf[t][l] += 1.0;
        correct += usize::from(l == t);
    }
    for row in &mut conf {
        let s: f64 = row.iter().sum();
        if s > 0.0 {
            row.iter_mut().for_each(|x| *x /= s);
        }
    }
    (correct as f64 / y.len().max(1) as f64, conf)
}

/// P(ỹ | y, ℓ) by Monte Carlo with the distance noise δ(ℓ) = η ℓ².
pub fn mc_confusion(
    model: &ClassModel,
    eta: f32,
    samples: usize,
    seed: u64,
) -> Result<Vec<LevelTable>, String> {
    let base = gaussians(model);
    let mut out = Vec::with_capacity(NUM_LEVELS);
    for l in 0..NUM_LEVELS {
        let delta = eta * (l * l) as f32;
        let gs: Vec<_> = base
            .iter()
            .map(|g| g.with_added_diagonal(delta))
            .collect::<Result<_, _>>()
            .map_err(|e| format!("level {l}: {e}"))?;
        let mut table = [[0.0f32; NUM_CLASSES]; NUM_CLASSES];
        let mut rng = rng_from_seed(shm_core::rng::stream_seed(seed ^ 0xC0F, l as u64));
        for (y, row) in table.iter_mut().enumerate() {
            let mut counts = [0.5f64; NUM_CLASSES];
            let mut o = [0.0f32; OBS_DIM];
            for _ in 0..samples {
                gs[y].sample(&mut rng, &mut o);
                counts[ml_label(&gs, &o)] += 1.0;
            }
            let total: f64 = counts.iter().sum();
            for (p, c) in row.iter_mut().zip(counts) {
                *p = (c / total) as f32;
            }
        }
        out.push(table);
    }
    Ok(out)
}

/// The report of a training run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TrainReport {
    /// Command line.
    pub command: String,
    /// Seed.
    pub seed: u64,
    /// Kept channels.
    pub kept_bands: usize,
    /// Library spectra per class (train, test).
    pub spectra: Vec<(String, usize, usize)>,
    /// Names of the held-out library spectra.
    pub heldout_spectra: Vec<String>,
    /// Pixels per class (train, test).
    pub pixels_per_class: (usize, usize),
    /// Variance fraction of each of the first 12 components, and cumulative.
    pub variance: Vec<(usize, f64, f64)>,
    /// Held-out ML accuracy per candidate dimension.
    pub accuracy_by_dim: Vec<(usize, f64)>,
    /// The chosen dimension.
    pub dims: usize,
    /// Rank of the covariance factors.
    pub rank: usize,
    /// Class fit statistics.
    pub classes: Vec<ClassFit>,
    /// η.
    pub noise_per_cell2: f64,
    /// Held-out ML confusion (no distance noise).
    pub heldout_confusion: Vec<Vec<f64>>,
    /// Held-out ML accuracy at the chosen dimension.
    pub heldout_accuracy: f64,
    /// P(ỹ | y, ℓ) for every level.
    pub confusion: Vec<LevelTable>,
    /// Blob size in bytes.
    pub blob_bytes: usize,
}

/// Fewest training pixels per class: the class covariance of an 8-dimensional score needs
/// more samples than dimensions, with room to spare.
pub const MIN_PIXELS_PER_CLASS: usize = 20;

impl TrainArgs {
    /// The checks before any work: `--rank` below `--dims`, the pixel model, the outputs.
    pub fn check(&self) -> Result<(), String> {
        if let Some(d) = self.dims {
            if self.rank >= d {
                return Err(format!(
                    "--rank {}: must be below --dims {d} (a rank-k part needs k < dimension)",
                    self.rank
                ));
            }
        }
        self.pixels.model()?;
        data::check_data_dir(self.data.as_ref())?;
        crate::cli::prepare_file(&self.out, "--out", self.replace_shipped, "bin")?;
        crate::cli::prepare_dir(&self.results, "--results", false)?;
        Ok(())
    }
}

/// Runs the command. A model that cannot be fitted to the pixels the flags draw (a class
/// without variance under a huge SNR, a PCA of pure noise under a tiny one) is only found
/// once training has started; it is refused naming the flags that drew the pixels, with the
/// failing part, and (starting with a flag) exits with 2 like every other refusal.
pub fn run(args: &TrainArgs, command: &str) -> Result<TrainReport, String> {
    run_fitting(args, command).map_err(|e| match e {
        Fit::Refused(e) => {
            let p = &args.pixels;
            format!(
                "--snr-vnir {} --snr-swir {} --abundance-min {} --abundance-max {} --rank {} --train-per-class {}: the pixels these flags draw cannot be fitted ({e}); a very large SNR leaves a class without variance, a very small one buries the spectra in noise",
                p.snr_vnir, p.snr_swir, p.abundance_min, p.abundance_max, args.rank, args.train_per_class
            )
        }
        Fit::Other(e) => e,
    })
}

/// Why [`run_fitting`] stopped: the model could not be fitted to the drawn pixels, or
/// anything else (data files, outputs), reported as it is.
enum Fit {
    Refused(String),
    Other(String),
}

impl From<String> for Fit {
    fn from(e: String) -> Self {
        Fit::Other(e)
    }
}

fn run_fitting(args: &TrainArgs, command: &str) -> Result<TrainReport, Fit> {
    let ds = dataset(
        args.data.as_ref(),
        args.seed,
        args.train_per_class,
        args.test_per_class,
        &args.pixels.model()?,
    )?;
    let pca = fit_pca(&ds.lib.keep, &ds.train);
    let total: f64 = pca.evals.iter().sum();
    let mut variance = Vec::new();
    let mut cum = 0.0;
    for (j, &l) in pca.evals.iter().take(12).enumerate() {
        cum += l / total;
        variance.push((j + 1, l / total, cum));
    }
    println!(
        "PCA on {} training pixels, {} kept channels",
        ds.train.x.len(),
        ds.lib.keep.len()
    );
    println!("{:>4} {:>10} {:>12}", "k", "variance", "cumulative");
    for (k, v, c) in &variance {
        println!("{k:>4} {:>9.4}% {:>11.4}%", v * 100.0, c * 100.0);
    }
    let score = |k: usize, px: &Pixels| -> Vec<Vec<f64>> {
        px.x.iter().map(|x| project(&pca, k, x)).collect()
    };
    let mut accuracy_by_dim = Vec::new();
    println!(
        "held-out accuracy of the ML classifier (diag + rank-{} Gaussians):",
        args.rank
    );
    for k in 2..=OBS_DIM {
        let (m, _) =
            fit_classes(&score(k, &ds.train), &ds.train.y, k, args.rank).map_err(Fit::Refused)?;
        let (acc, _) = ml_confusion(&m, &score(k, &ds.test), &ds.test.y);
        println!("  k = {k}: {:.2}%", acc * 100.0);
        accuracy_by_dim.push((k, acc));
    }
    let best = accuracy_by_dim.iter().map(|a| a.1).fold(0.0, f64::max);
    let dims = match args.dims {
        Some(d) => d.clamp(2, OBS_DIM),
        None => accuracy_by_dim
            .iter()
            .find(|a| a.1 >= best - 0.005)
            .map_or(OBS_DIM, |a| a.0),
    };
    println!("chosen dimension: {dims} (smallest within 0.5 points of the best held-out accuracy)");
    let z_train = score(dims, &ds.train);
    let (classes, fits) =
        fit_classes(&z_train, &ds.train.y, dims, args.rank).map_err(Fit::Refused)?;
    let (heldout_accuracy, heldout_confusion) =
        ml_confusion(&classes, &score(dims, &ds.test), &ds.test.y);
    let vbar = fits.iter().map(|f| f.mean_variance).sum::<f64>() / fits.len() as f64;
    let eta = (vbar / (args.noise_ref_cells * args.noise_ref_cells)) as f32;
    println!("distance noise: delta(l) = {eta:.4} * l^2 (mean within-class variance {vbar:.4})");
    let confusion =
        mc_confusion(&classes, eta, args.mc_samples, args.seed).map_err(Fit::Refused)?;
    let model = CupriteModel::new(
        core_pca(&pca, dims).map_err(Fit::Refused)?,
        classes,
        eta,
        &confusion,
    )
    .map_err(|e| Fit::Refused(format!("model: {e}")))?;
    let mut buf = vec![0u8; 1 << 16];
    let n = model.encode(&mut buf).map_err(|e| format!("encode: {e}"))?;
    buf.truncate(n);
    let back = CupriteModel::from_blob(&buf).map_err(|e| format!("decode check: {e}"))?;
    if back != model {
        return Err(Fit::Other("decode check: the decoded model differs".into()));
    }
    let out = &args.out;
    let mut files = crate::cli::Outputs::new();
    files.add(out, buf);
    let spectra = (0..NUM_CLASSES)
        .map(|k| {
            let (tr, te) = &ds.split.classes[k];
            (CLASS_NAMES[k].to_string(), tr.len(), te.len())
        })
        .collect();
    let heldout_spectra = (0..NUM_CLASSES)
        .flat_map(|k| ds.split.classes[k].1.iter().map(move |&i| (k, i)))
        .map(|(k, i)| ds.lib.classes[k][i].name.clone())
        .collect();
    let report = TrainReport {
        heldout_spectra,
        command: command.to_string(),
        seed: args.seed,
        kept_bands: ds.lib.keep.len(),
        spectra,
        pixels_per_class: (args.train_per_class, args.test_per_class),
        variance,
        accuracy_by_dim,
        dims,
        rank: args.rank.min(dims - 1),
        classes: fits,
        noise_per_cell2: f64::from(eta),
        heldout_confusion,
        heldout_accuracy,
        confusion,
        blob_bytes: n,
    };
    let dir = &args.results;
    files.add_json(dir.join("train.json"), &report)?;
    files.add(dir.join("train.md"), markdown(&report));
    files.commit()?;
    println!(
        "wrote {} ({n} bytes) and {}/train.{{json,md}}",
        out.display(),
        dir.display()
    );
    print_levels(&report);
    Ok(report)
}

fn print_levels(r: &TrainReport) {
    println!("P(label = true class | y, level) from the Monte Carlo tables:");
    print!("{:>16}", "level");
    for l in [0usize, 1, 2, 3, 4, 6, 9, 13] {
        print!("{l:>7}");
    }
    println!();
    for (y, name) in CLASS_NAMES.iter().enumerate() {
        print!("{name:>16}");
        for l in [0usize, 1, 2, 3, 4, 6, 9, 13] {
            print!("{:>7.3}", r.confusion[l][y][y]);
        }
        println!();
    }
}

fn markdown(r: &TrainReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Cuprite observation model (generated by `shm-sim train`)\n"
    );
    let _ = writeln!(s, "Command: `{}`\n", r.command);
    let _ = writeln!(
        s,
        "Seed {}; {} kept AVIRIS channels; {} training and {} held-out pixels per class.\n",
        r.seed, r.kept_bands, r.pixels_per_class.0, r.pixels_per_class.1
    );
    let _ = writeln!(
        s,
        "| class | library spectra (train) | (held out) |\n|---|---|---|"
    );
    for (c, a, b) in &r.spectra {
        let _ = writeln!(s, "| {c} | {a} | {b} |");
    }
    let _ = writeln!(s, "\nHeld-out spectra: {}.", r.heldout_spectra.join(", "));
    let _ = writeln!(
        s,
        "\n## PCA variance kept\n\n| k | variance | cumulative |\n|---|---|---|"
    );
    for (k, v, c) in &r.variance {
        let _ = writeln!(s, "| {k} | {:.4} % | {:.4} % |", v * 100.0, c * 100.0);
    }
    let _ = writeln!(
        s,
        "\n## Held-out accuracy of the ML classifier by dimension\n\n| k | accuracy |\n|---|---|"
    );
    for (k, a) in &r.accuracy_by_dim {
        let _ = writeln!(s, "| {k} | {:.2} % |", a * 100.0);
    }
    let _ = writeln!(
        s,
        "\nChosen: k = {} (smallest within 0.5 points of the best), rank {}; held-out accuracy {:.2} %.\n",
        r.dims,
        r.rank,
        r.heldout_accuracy * 100.0
    );
    let _ = writeln!(
        s,
        "| class | mean within-class variance | low-rank share of the trace |\n|---|---|---|"
    );
    for c in &r.classes {
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.3} |",
            c.class, c.mean_variance, c.low_rank_fraction
        );
    }
    let _ = writeln!(
        s,
        "\nDistance noise δ(ℓ) = η ℓ², η = {:.5}.\n",
        r.noise_per_cell2
    );
    let _ = writeln!(
        s,
        "## Held-out confusion (rows: true class, columns: ML label; no distance noise)\n"
    );
    table(&mut s, &r.heldout_confusion);
    let _ = writeln!(s, "\n## P(label = y | y, ℓ) from the Monte Carlo tables\n");
    let _ = write!(s, "| class |");
    for l in 0..NUM_LEVELS {
        let _ = write!(s, " ℓ={l} |");
    }
    let _ = writeln!(s, "\n|---|{}", "---|".repeat(NUM_LEVELS));
    for (y, name) in CLASS_NAMES.iter().enumerate() {
        let _ = write!(s, "| {name} |");
        for t in &r.confusion {
            let _ = write!(s, " {:.3} |", t[y][y]);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "\nBlob: {} bytes.", r.blob_bytes);
    s
}

/// Appends a 5 × 5 Markdown table.
pub fn table(s: &mut String, m: &[Vec<f64>]) {
    let _ = write!(s, "| true \\ label |");
    for n in CLASS_NAMES {
        let _ = write!(s, " {n} |");
    }
    let _ = writeln!(s, "\n|---|{}", "---|".repeat(NUM_CLASSES));
    for (y, row) in m.iter().enumerate() {
        let _ = write!(s, "| {} |", CLASS_NAMES[y]);
        for v in row {
            let _ = write!(s, " {:.3} |", v);
        }
        let _ = writeln!(s);
    }
}
