//! `babble features train` and `babble features encode`: the image-feature autoencoder of
//! §3.2.1.1 (Table 3.1), trained by Hessian-free optimisation (or Adam) on camera images.
//!
//! Images come from an npz archive: an array (default `images`) of shape `N x T x H x W`
//! (the tabletop dataset's motions) or `M x H x W`, values in `[0, 1]`.

use std::path::{Path, PathBuf};

use anyhow::Context;
use babble_lab::output::{Npz, NpzArray, RunDir, write_csv, write_json, write_npz};
use babble_lab::plot::{LinePlot, Series, line_plot};
use babble_lab::toolbody::artefacts::AeTrainer;
use babble_nn::autoencoder::first_order::AdamParams;
use babble_nn::autoencoder::hessian_free::HfParams;
use babble_nn::autoencoder::{Autoencoder, AutoencoderConfig, Control, Progress, TrainReport};
use babble_nn::matrix::{Matrix, Parallelism};
use clap::{Args, Subcommand, ValueEnum};
use serde::{Deserialize, Serialize};

use crate::exit::UsageError;

/// Feature-extraction subcommands.
#[derive(Debug, Subcommand)]
pub enum FeaturesCommand {
    /// Train the autoencoder on the images of an npz file and save it with its feature scaling.
    Train(TrainArgs),
    /// Encode the images of an npz file into 15 features scaled to [0.1, 0.9] (and reconstruct).
    Encode(EncodeArgs),
    /// Train by Hessian-free and by Adam from the same initial weights for equal wall time and
    /// plot both reconstruction-MSE curves (`compare.png`, `compare.csv`, `summary.json`); the
    /// two trained models go to `hf/` and `adam/` (for `features encode`).
    Compare(CompareArgs),
}

/// Arguments of `babble features compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Input npz with the images.
    #[arg(long)]
    data: PathBuf,
    /// Name of the image array in the npz.
    #[arg(long, default_value = "images")]
    array: String,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Training config as TOML (as for `features train`; `optimizer` is ignored).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Wall-time budget of each optimiser, seconds of training (evaluation time excluded).
    #[arg(long, default_value_t = 600.0)]
    seconds: f64,
    /// Every this-many-th image is in the evaluation subset of the MSE curves.
    #[arg(long, default_value_t = 5)]
    eval_stride: usize,
}

/// Which optimiser trains the autoencoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Optimizer {
    /// Hessian-free (Martens 2010), the thesis' method.
    Hf,
    /// Adam, the baseline.
    Adam,
}

/// Arguments of `babble features train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Input npz with the images.
    #[arg(long)]
    data: PathBuf,
    /// Name of the image array in the npz.
    #[arg(long, default_value = "images")]
    array: String,
    /// Optimiser.
    #[arg(long, value_enum, default_value_t = Optimizer::Hf)]
    optimizer: Optimizer,
    /// Output folder (model, config.toml, metrics.jsonl, loss.csv, loss plot, summary.json).
    #[arg(long)]
    out: PathBuf,
    /// Training config as TOML (`[autoencoder]`, `[hf]`, `[adam]`, `time_limit_s`, ...).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Stop after this many seconds of training (overrides the config).
    #[arg(long)]
    time_limit: Option<f64>,
    /// HF outer iterations (overrides `hf.max_iterations`).
    #[arg(long)]
    max_iterations: Option<usize>,
}

/// Arguments of `babble features encode`.
#[derive(Debug, Args)]
pub struct EncodeArgs {
    /// Model folder written by `features train`.
    #[arg(long)]
    model: PathBuf,
    /// Input npz with the images.
    #[arg(long)]
    data: PathBuf,
    /// Name of the image array in the npz.
    #[arg(long, default_value = "images")]
    array: String,
    /// Output npz: `features` (leading dims x 15), `reconstructions` (as the images), `mse`.
    #[arg(long)]
    out: PathBuf,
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
    fn trainer(&self) -> AeTrainer {
        self.trainer_for(self.optimizer)
    }

    /// The trainer of `optimizer` with this config's settings for it.
    fn trainer_for(&self, optimizer: Optimizer) -> AeTrainer {
        match optimizer {
            Optimizer::Hf => AeTrainer::HessianFree(self.hf.clone()),
            Optimizer::Adam => AeTrainer::Adam(self.adam.clone()),
        }
    }
}

/// Runs a `features` subcommand.
pub fn run(command: FeaturesCommand) -> anyhow::Result<()> {
    match command {
        FeaturesCommand::Train(args) => train_command(args),
        FeaturesCommand::Encode(args) => encode_command(args),
        FeaturesCommand::Compare(args) => compare_command(args),
    }
}

/// Images of `array` in `path` as rows of `height * width` pixels, plus the leading dimensions.
fn read_images(
    path: &Path,
    array: &str,
    width: usize,
    height: usize,
) -> anyhow::Result<(Matrix, Vec<usize>)> {
    let npz = Npz::read(path).map_err(|e| UsageError(e.to_string()))?;
    let a = npz.get(array).map_err(|e| UsageError(e.to_string()))?;
    let origin = format!("{} `{array}`", path.display());
    Ok(babble_lab::tabletop::image_rows(a.data.clone(), &a.shape, width, height, &origin)?)
}

fn resolve_config(args: &TrainArgs) -> anyhow::Result<FeaturesTrainConfig> {
    let mut config: FeaturesTrainConfig = match &args.config {
        Some(path) => babble_lab::config::load(path)?,
        None => FeaturesTrainConfig::default(),
    };
    config.optimizer = args.optimizer;
    if let Some(t) = args.time_limit {
        config.time_limit_s = t;
    }
    if let Some(n) = args.max_iterations {
        config.hf.max_iterations = n;
    }
    let checks = [config.autoencoder.check(), config.hf.check(), config.adam.check()];
    for check in checks {
        check.map_err(|e| UsageError(format!("config: {e}")))?;
    }
    if config.time_limit_s < 0.0 {
        return Err(
            UsageError(format!("config: time_limit_s must be >= 0, got {}", config.time_limit_s)).into()
        );
    }
    Ok(config)
}

fn train_command(args: TrainArgs) -> anyhow::Result<()> {
    let config = resolve_config(&args)?;
    let (w, h) = (config.autoencoder.image_width, config.autoencoder.image_height);
    let (images, _) = read_images(&args.data, &args.array, w, h)?;
    let run = RunDir::create(&args.out)?;
    let _lock = run.lock()?;
    run.write_config(&config)?;
    let mut net = Autoencoder::new(config.autoencoder.clone()).map_err(|e| UsageError(e.to_string()))?;
    net.set_parallelism(Parallelism::Threads(config.hf.threads.max(config.adam.threads)));
    let mut metrics = run.metrics()?;
    let bar = indicatif::ProgressBar::new_spinner();
    let (mut reports, mut save_error) = (0_usize, None);
    let callback = |p: &Progress, model: &Autoencoder| {
        bar.set_message(format!("iteration {} loss {:.4} ({:.0} s)", p.iteration, p.loss, p.elapsed_s));
        bar.tick();
        reports += 1;
        let checkpoint = config.checkpoint_every > 0 && reports.is_multiple_of(config.checkpoint_every);
        let logged = metrics.log(p).map_err(anyhow::Error::from);
        let saved = if checkpoint { model.save(run.path()).map_err(anyhow::Error::from) } else { Ok(()) };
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
    bar.finish_and_clear();
    if let Some(e) = save_error {
        return Err(e.context("writing progress or checkpoint"));
    }
    net.fit_scaling(&images)?;
    net.save(run.path())?;
    let report = result.with_context(|| {
        format!("training stopped; the last good weights are saved in {}", run.path().display())
    })?;
    write_outputs(&run, &net, &images, &report, config.optimizer)?;
    println!(
        "trained {} iterations in {:.1} s; model and summary in {}",
        report.iterations,
        report.elapsed_s,
        run.path().display()
    );
    Ok(())
}

/// Summary of a training run (`summary.json`).
#[derive(Debug, Serialize)]
struct TrainSummary<'a> {
    optimizer: Optimizer,
    outcome: babble_nn::autoencoder::Outcome,
    images: usize,
    iterations: usize,
    elapsed_s: f64,
    case_sweeps: u64,
    final_loss: f64,
    reconstruction_mse: f64,
    scaling: Option<&'a babble_nn::autoencoder::FeatureScaling>,
}

fn write_outputs(
    run: &RunDir,
    net: &Autoencoder,
    images: &Matrix,
    report: &TrainReport,
    optimizer: Optimizer,
) -> anyhow::Result<()> {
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
        scaling: net.scaling(),
    };
    write_json(&run.join("summary.json"), &summary)?;
    Ok(())
}

fn encode_command(args: EncodeArgs) -> anyhow::Result<()> {
    let mut net = Autoencoder::load(&args.model).map_err(|e| UsageError(e.to_string()))?;
    net.set_parallelism(Parallelism::Threads(2));
    let (w, h) = (net.config().image_width, net.config().image_height);
    let (images, lead) = read_images(&args.data, &args.array, w, h)?;
    let features = net.features(&images).map_err(|e| UsageError(e.to_string()))?;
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
    write_npz(&args.out, &arrays)?;
    println!(
        "encoded {} images into {} features; reconstruction MSE {mse:.6}; wrote {}",
        images.rows(),
        features.cols(),
        args.out.display()
    );
    Ok(())
}

/// One point of a comparison curve: training seconds (evaluations excluded) and the
/// reconstruction MSE per pixel on the evaluation subset.
#[derive(Debug, Clone, Copy, Serialize)]
struct CurvePoint {
    train_s: f64,
    mse: f64,
}

/// Trains `net` with `optimizer` for `seconds` of training time, evaluating the MSE on `eval`
/// after every progress report (the evaluation's own time is taken off the clock).
fn timed_curve(
    net: &mut Autoencoder,
    images: &Matrix,
    eval: &Matrix,
    config: &FeaturesTrainConfig,
    optimizer: Optimizer,
    seconds: f64,
) -> anyhow::Result<(Vec<CurvePoint>, TrainReport)> {
    let mut curve = vec![CurvePoint { train_s: 0.0, mse: net.reconstruction_mse(eval)? }];
    let mut eval_s = 0.0;
    let bar = indicatif::ProgressBar::new_spinner();
    let callback = |p: &Progress, model: &Autoencoder| {
        let started = std::time::Instant::now();
        let mse = model.reconstruction_mse(eval).unwrap_or(f64::NAN);
        eval_s += started.elapsed().as_secs_f64();
        let train_s = p.elapsed_s - eval_s;
        curve.push(CurvePoint { train_s, mse });
        bar.set_message(format!("{optimizer:?}: {train_s:.0} s, MSE {mse:.5}"));
        bar.tick();
        if train_s >= seconds { Control::Stop } else { Control::Continue }
    };
    let mut trainer = config.trainer_for(optimizer);
    match &mut trainer {
        AeTrainer::HessianFree(hf) => hf.max_iterations = usize::MAX,
        AeTrainer::Adam(adam) => adam.epochs = usize::MAX / 2,
    }
    let report = trainer.fit(net, images, callback)?;
    bar.finish_and_clear();
    Ok((curve, report))
}

fn compare_command(args: CompareArgs) -> anyhow::Result<()> {
    let config: FeaturesTrainConfig = match &args.config {
        Some(path) => babble_lab::config::load(path)?,
        None => FeaturesTrainConfig::default(),
    };
    if args.seconds.is_nan() || args.seconds <= 0.0 || args.eval_stride == 0 {
        return Err(UsageError("--seconds must be > 0 and --eval-stride >= 1".into()).into());
    }
    let (w, h) = (config.autoencoder.image_width, config.autoencoder.image_height);
    let (images, _) = read_images(&args.data, &args.array, w, h)?;
    let eval_rows: Vec<usize> = (0..images.rows()).step_by(args.eval_stride).collect();
    let mut eval = Matrix::zeros(eval_rows.len(), images.cols());
    for (i, &r) in eval_rows.iter().enumerate() {
        eval.row_mut(i).copy_from_slice(images.row(r));
    }
    let run = RunDir::create(&args.out)?;
    run.write_config(&config)?;
    let mut series = Vec::new();
    let mut rows = Vec::new();
    let mut summary = serde_json::Map::new();
    for optimizer in [Optimizer::Hf, Optimizer::Adam] {
        let mut net = Autoencoder::new(config.autoencoder.clone()).map_err(|e| UsageError(e.to_string()))?;
        net.set_parallelism(Parallelism::Threads(config.hf.threads.max(config.adam.threads)));
        let (curve, report) = timed_curve(&mut net, &images, &eval, &config, optimizer, args.seconds)?;
        let full_mse = net.reconstruction_mse(&images)?;
        net.fit_scaling(&images)?;
        net.save(&run.join(format!("{optimizer:?}").to_lowercase()))?;
        println!(
            "{optimizer:?}: {} iterations, {:.0} s of training, reconstruction MSE {full_mse:.5} on all {} images",
            report.iterations,
            curve.last().map_or(0.0, |p| p.train_s),
            images.rows()
        );
        let code = if optimizer == Optimizer::Hf { 0.0 } else { 1.0 };
        rows.extend(curve.iter().map(|p| vec![code, p.train_s, p.mse]));
        series.push(Series {
            label: format!("{optimizer:?}"),
            points: curve.iter().map(|p| (p.train_s, p.mse)).collect(),
        });
        let name = format!("{optimizer:?}").to_lowercase();
        summary.insert(
            name,
            serde_json::json!({
                "iterations": report.iterations,
                "train_seconds": curve.last().map_or(0.0, |p| p.train_s),
                "reconstruction_mse_all_images": full_mse,
                "curve": curve,
            }),
        );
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
    println!("curves in {}", run.path().display());
    Ok(())
}
