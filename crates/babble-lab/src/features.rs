//! The image-feature autoencoder of §3.2.1.1 (Table 3.1) on image files: what `babble features
//! train`, `encode` and `compare` do (the CLI converts its arguments into these calls and
//! prints). Training goes through [`AeTrainer::fit`], the one way babble trains an autoencoder.
//!
//! Images come from an npz archive: an array (default `images`) of shape `N x T x H x W` (the
//! tabletop dataset's motions) or `M x H x W`, values in `[0, 1]`. Bad input (the npz, its
//! array, the config, a model folder) is a [`ConfigError`] naming the file, found before any
//! training starts.

use std::path::Path;

use babble_nn::autoencoder::first_order::AdamParams;
use babble_nn::autoencoder::hessian_free::HfParams;
use babble_nn::autoencoder::{
    Autoencoder, AutoencoderConfig, Control, FeatureScaling, Outcome, Progress, TrainReport,
};
use babble_nn::matrix::{Matrix, Parallelism};
use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::error::{Error, Result};
use crate::output::{Npz, NpzArray, RunDir, write_csv, write_json, write_npz};
use crate::plot::{LinePlot, Series, line_plot};
use crate::toolbody::AeTrainer;

/// Which optimiser trains the autoencoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Optimizer {
    /// Hessian-free (Martens 2010), the thesis' method.
    Hf,
    /// Adam, the baseline.
    Adam,
}

impl Optimizer {
    /// The name in files and messages (`hf`, `adam`).
    pub fn name(self) -> &'static str {
        match self {
            Optimizer::Hf => "hf",
            Optimizer::Adam => "adam",
        }
    }
}

/// The resolved training config, written as `config.toml` beside the model.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeaturesTrainConfig {
    /// Optimiser (`hf` or `adam`).
    pub optimizer: Optimizer,
    /// Network design (Table 3.1 defaults).
    pub autoencoder: AutoencoderConfig,
    /// Hessian-free settings (Martens 2010 defaults).
    pub hf: HfParams,
    /// Adam settings.
    pub adam: AdamParams,
    /// Wall-time budget of training, seconds (0 = none). Default 0.
    pub time_limit_s: f64,
    /// Save the model every this many progress reports (0 = only at the end). Default 10.
    pub checkpoint_every: usize,
}

impl Default for FeaturesTrainConfig {
    fn default() -> Self {
        Self {
            optimizer: Optimizer::Hf,
            autoencoder: AutoencoderConfig::default(),
            hf: HfParams::default(),
            adam: AdamParams::default(),
            time_limit_s: 0.0,
            checkpoint_every: 10,
        }
    }
}

impl FeaturesTrainConfig {
    /// The trainer this config selects, with its settings.
    pub fn trainer(&self) -> AeTrainer {
        self.trainer_for(self.optimizer)
    }

    /// The trainer of `optimizer` with this config's settings for it.
    pub fn trainer_for(&self, optimizer: Optimizer) -> AeTrainer {
        match optimizer {
            Optimizer::Hf => AeTrainer::HessianFree(self.hf.clone()),
            Optimizer::Adam => AeTrainer::Adam(self.adam.clone()),
        }
    }

    /// Checks every section; `origin` names the config (a file, or the command line).
    pub fn check(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        let checks =
            [("autoencoder", self.autoencoder.check()), ("hf", self.hf.check()), ("adam", self.adam.check())];
        for (section, check) in checks {
            check.map_err(|e| ConfigError::field(origin, section, e.to_string()))?;
        }
        if self.time_limit_s.is_nan() || self.time_limit_s < 0.0 {
            let message = format!("must be >= 0, got {}", self.time_limit_s);
            return Err(ConfigError::field(origin, "time_limit_s", message));
        }
        Ok(())
    }

    /// The threads the products use (the larger of the two trainers' settings).
    fn threads(&self) -> usize {
        self.hf.threads.max(self.adam.threads)
    }
}

/// A usage error about the file or folder `origin` (named once, also when `problem`'s text
/// starts with it).
fn bad_input(origin: &Path, problem: impl std::fmt::Display) -> Error {
    let (origin, text) = (origin.display().to_string(), problem.to_string());
    let message = text.strip_prefix(&format!("{origin}: ")).unwrap_or(&text).to_string();
    ConfigError { origin, line: None, field: None, message }.into()
}

/// Images of `array` in `path` as rows of `height * width` pixels, plus the leading dimensions.
pub(crate) fn read_images(
    path: &Path,
    array: &str,
    width: usize,
    height: usize,
) -> Result<(Matrix, Vec<usize>)> {
    let npz = Npz::read(path).map_err(|e| bad_input(path, e))?;
    let a = npz.get(array).map_err(|e| bad_input(path, e))?;
    let origin = format!("{} `{array}`", path.display());
    Ok(crate::tabletop::image_rows(a.data.clone(), &a.shape, width, height, &origin)?)
}

/// What a finished `features train` made: the report and the saved model's figures
/// (`summary.json`).
#[derive(Debug, Serialize)]
pub struct TrainSummary {
    /// Optimiser.
    pub optimizer: Optimizer,
    /// Completed, stopped by the callback or the time limit.
    pub outcome: Outcome,
    /// Training images.
    pub images: usize,
    /// Iterations run.
    pub iterations: usize,
    /// Training wall time \[s\].
    pub elapsed_s: f64,
    /// Passes over single images (2 per gradient).
    pub case_sweeps: u64,
    /// The objective on all images at the end.
    pub final_loss: f64,
    /// Reconstruction MSE per pixel on all images at the end.
    pub reconstruction_mse: f64,
    /// The fitted feature scaling.
    pub scaling: Option<FeatureScaling>,
}

/// Trains an autoencoder on the images of `array` in `data` by `config` into the run folder
/// `out` (model, `config.toml`, `metrics.jsonl`, `loss.csv`, loss plot, `summary.json`),
/// `progress` seeing each report. The model is saved every `checkpoint_every` reports and,
/// if training fails, with the last good weights.
pub fn train(
    config: &FeaturesTrainConfig,
    data: &Path,
    array: &str,
    out: &Path,
    mut progress: impl FnMut(&Progress),
) -> Result<TrainSummary> {
    let (w, h) = (config.autoencoder.image_width, config.autoencoder.image_height);
    let (images, _) = read_images(data, array, w, h)?;
    let run = RunDir::create(out)?;
    let _lock = run.lock()?;
    run.write_config(config)?;
    let mut net = Autoencoder::new(config.autoencoder.clone())?;
    net.set_parallelism(Parallelism::Threads(config.threads()));
    let mut metrics = run.metrics()?;
    let (mut reports, mut save_error) = (0_usize, None);
    let callback = |p: &Progress, model: &Autoencoder| {
        progress(p);
        reports += 1;
        let checkpoint = config.checkpoint_every > 0 && reports.is_multiple_of(config.checkpoint_every);
        let logged = metrics.log(p);
        let saved = if checkpoint { model.save(run.path()).map_err(Error::from) } else { Ok(()) };
        if let Err(e) = logged.and(saved) {
            save_error = Some(e);
            return Control::Stop;
        }
        if config.time_limit_s > 0.0 && p.elapsed_s >= config.time_limit_s {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let result = config.trainer().fit(&mut net, &images, callback);
    if let Some(e) = save_error {
        return Err(e);
    }
    net.fit_scaling(&images)?;
    net.save(run.path())?;
    let report = result.map_err(|e| {
        let dir = run.path().display();
        Error::Data {
            path: run.path().to_path_buf(),
            reason: format!("training stopped ({e}); the last good weights are saved in {dir}"),
        }
    })?;
    write_outputs(&run, &net, &images, &report, config.optimizer)
}

fn write_outputs(
    run: &RunDir,
    net: &Autoencoder,
    images: &Matrix,
    report: &TrainReport,
    optimizer: Optimizer,
) -> Result<TrainSummary> {
    let rows: Vec<Vec<f64>> =
        report.history.iter().map(|p| vec![p.iteration as f64, p.elapsed_s, p.loss, p.lambda]).collect();
    write_csv(&run.join("loss.csv"), &["iteration", "elapsed_s", "loss", "lambda"], &rows)?;
    let plot = LinePlot {
        title: format!("autoencoder training ({optimizer:?})"),
        x_label: "wall time [s]".into(),
        y_label: "loss per image".into(),
        series: vec![Series {
            label: format!("{optimizer:?}"),
            points: report.history.iter().map(|p| (p.elapsed_s, p.loss)).collect(),
        }],
    };
    line_plot(&run.join("loss"), &plot)?;
    let summary = TrainSummary {
        optimizer,
        outcome: report.outcome,
        images: images.rows(),
        iterations: report.iterations,
        elapsed_s: report.elapsed_s,
        case_sweeps: report.case_sweeps,
        final_loss: net.loss(images)?,
        reconstruction_mse: net.reconstruction_mse(images)?,
        scaling: net.scaling().cloned(),
    };
    write_json(&run.join("summary.json"), &summary)?;
    Ok(summary)
}

/// What `features encode` wrote.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EncodeSummary {
    /// Images encoded.
    pub images: usize,
    /// Features per image.
    pub features: usize,
    /// Reconstruction MSE per pixel.
    pub mse: f64,
}

/// Encodes the images of `array` in `data` with the model folder `model` into the npz `out`:
/// `features` (leading dims x 15, scaled to [0.1, 0.9]), `reconstructions` (as the images),
/// `mse`.
pub fn encode(model: &Path, data: &Path, array: &str, out: &Path) -> Result<EncodeSummary> {
    let mut net = Autoencoder::load(model).map_err(|e| bad_input(model, e))?;
    net.set_parallelism(Parallelism::Threads(2));
    let (w, h) = (net.config().image_width, net.config().image_height);
    let (images, lead) = read_images(data, array, w, h)?;
    let features = net.features(&images).map_err(|e| bad_input(model, e))?;
    let recon = net.reconstruct(&images)?;
    let mse = babble_nn::autoencoder::mean_squared_error(&images, &recon);
    let mut f_shape = lead.clone();
    f_shape.push(features.cols());
    let mut r_shape = lead;
    r_shape.extend([h, w]);
    let arrays = [
        NpzArray::f64("features", &f_shape, features.as_slice()),
        NpzArray::f64("reconstructions", &r_shape, recon.as_slice()),
        NpzArray::f64("mse", &[1], std::slice::from_ref(&mse)),
    ];
    write_npz(out, &arrays)?;
    Ok(EncodeSummary { images: images.rows(), features: features.cols(), mse })
}

/// One point of a comparison curve: training seconds (evaluations excluded) and the
/// reconstruction MSE per pixel on the evaluation subset.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CurvePoint {
    /// Training seconds so far.
    pub train_s: f64,
    /// Reconstruction MSE per pixel on the evaluation images.
    pub mse: f64,
}

/// One optimiser's line of a comparison.
#[derive(Debug, Clone, Serialize)]
pub struct CompareLine {
    /// The optimiser.
    #[serde(skip)]
    pub optimizer: Optimizer,
    /// Iterations run in the budget.
    pub iterations: usize,
    /// Training seconds spent (evaluations excluded).
    pub train_seconds: f64,
    /// Reconstruction MSE per pixel on all images at the end.
    pub reconstruction_mse_all_images: f64,
    /// The MSE curve on the evaluation images.
    pub curve: Vec<CurvePoint>,
}

/// Trains `net` with `optimizer` for `seconds` of training time, evaluating the MSE on `eval`
/// after every progress report (the evaluation's own time is taken off the clock).
fn timed_curve(
    net: &mut Autoencoder,
    (images, eval): (&Matrix, &Matrix),
    config: &FeaturesTrainConfig,
    optimizer: Optimizer,
    seconds: f64,
    progress: &mut impl FnMut(Optimizer, &CurvePoint),
) -> Result<(Vec<CurvePoint>, TrainReport)> {
    let mut curve = vec![CurvePoint { train_s: 0.0, mse: net.reconstruction_mse(eval)? }];
    let mut eval_s = 0.0;
    let callback = |p: &Progress, model: &Autoencoder| {
        let started = std::time::Instant::now();
        let mse = model.reconstruction_mse(eval).unwrap_or(f64::NAN);
        eval_s += started.elapsed().as_secs_f64();
        let point = CurvePoint { train_s: p.elapsed_s - eval_s, mse };
        progress(optimizer, &point);
        curve.push(point);
        if point.train_s >= seconds { Control::Stop } else { Control::Continue }
    };
    let mut trainer = config.trainer_for(optimizer);
    match &mut trainer {
        AeTrainer::HessianFree(hf) => hf.max_iterations = usize::MAX,
        AeTrainer::Adam(adam) => adam.epochs = usize::MAX / 2,
    }
    let report = trainer.fit(net, images, callback)?;
    Ok((curve, report))
}

/// Trains by Hessian-free and by Adam from the same initial weights for `seconds` of training
/// each, and writes both reconstruction-MSE curves on every `eval_stride`-th image to `out`
/// (`compare.png`, `compare.csv`, `summary.json`) and the two trained models to `hf/` and
/// `adam/`. `progress` sees each curve point.
pub fn compare(
    config: &FeaturesTrainConfig,
    (data, array): (&Path, &str),
    out: &Path,
    (seconds, eval_stride): (f64, usize),
    mut progress: impl FnMut(Optimizer, &CurvePoint),
) -> Result<Vec<CompareLine>> {
    if seconds.is_nan() || seconds <= 0.0 || eval_stride == 0 {
        return Err(ConfigError::field(
            "command line",
            "seconds",
            "--seconds must be > 0 and --eval-stride >= 1",
        )
        .into());
    }
    let (w, h) = (config.autoencoder.image_width, config.autoencoder.image_height);
    let (images, _) = read_images(data, array, w, h)?;
    let eval_rows: Vec<usize> = (0..images.rows()).step_by(eval_stride).collect();
    let mut eval = Matrix::zeros(eval_rows.len(), images.cols());
    for (i, &r) in eval_rows.iter().enumerate() {
        eval.row_mut(i).copy_from_slice(images.row(r));
    }
    let run = RunDir::create(out)?;
    run.write_config(config)?;
    let (mut series, mut rows, mut lines) = (Vec::new(), Vec::new(), Vec::new());
    let mut summary = serde_json::Map::new();
    for optimizer in [Optimizer::Hf, Optimizer::Adam] {
        let mut net = Autoencoder::new(config.autoencoder.clone())?;
        net.set_parallelism(Parallelism::Threads(config.threads()));
        let (curve, report) =
            timed_curve(&mut net, (&images, &eval), config, optimizer, seconds, &mut progress)?;
        let full_mse = net.reconstruction_mse(&images)?;
        net.fit_scaling(&images)?;
        net.save(&run.join(optimizer.name()))?;
        let code = if optimizer == Optimizer::Hf { 0.0 } else { 1.0 };
        rows.extend(curve.iter().map(|p| vec![code, p.train_s, p.mse]));
        series.push(Series {
            label: format!("{optimizer:?}"),
            points: curve.iter().map(|p| (p.train_s, p.mse)).collect(),
        });
        let line = CompareLine {
            optimizer,
            iterations: report.iterations,
            train_seconds: curve.last().map_or(0.0, |p| p.train_s),
            reconstruction_mse_all_images: full_mse,
            curve,
        };
        summary.insert(optimizer.name().into(), serde_json::to_value(&line).map_err(|e| bad_input(out, e))?);
        lines.push(line);
    }
    write_csv(&run.join("compare.csv"), &["optimizer_hf0_adam1", "train_s", "mse"], &rows)?;
    let plot = LinePlot {
        title: format!("autoencoder: Hessian-free vs Adam, {} images", images.rows()),
        x_label: "training wall time [s]".into(),
        y_label: "reconstruction MSE per pixel".into(),
        series,
    };
    line_plot(&run.join("compare"), &plot)?;
    summary.insert("images".into(), serde_json::json!(images.rows()));
    summary.insert("eval_images".into(), serde_json::json!(eval.rows()));
    write_json(&run.join("summary.json"), &serde_json::Value::Object(summary))?;
    Ok(lines)
}
