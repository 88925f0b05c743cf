//! `babble features train` and `babble features encode`: the image-feature autoencoder of
//! §3.2.1.1 (Table 3.1), trained by Hessian-free optimisation (or Adam) on camera images.
//!
//! Images come from an npz archive: an array (default `images`) of shape `N x T x H x W`
//! (the tabletop dataset's motions) or `M x H x W`, values in `[0, 1]`.

use std::path::{Path, PathBuf};

use anyhow::Context;
use babble_lab::output::{Npz, NpzArray, RunDir, write_csv, write_json, write_npz};
use babble_lab::plot::{LinePlot, Series, line_plot};
use babble_nn::autoencoder::first_order::{AdamParams, train_adam};
use babble_nn::autoencoder::hessian_free::{HfParams, train};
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

/// Runs a `features` subcommand.
pub fn run(command: FeaturesCommand) -> anyhow::Result<()> {
    match command {
        FeaturesCommand::Train(args) => train_command(args),
        FeaturesCommand::Encode(args) => encode_command(args),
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
    let rank = a.shape.len();
    if !(rank == 3 || rank == 4) {
        let msg = format!(
            "{}: array `{array}` must be N x T x {height} x {width} or M x {height} x {width}, has shape {:?}",
            path.display(),
            a.shape
        );
        return Err(UsageError(msg).into());
    }
    let (h, w) = (a.shape[rank - 2], a.shape[rank - 1]);
    if (h, w) != (height, width) {
        let msg = format!(
            "{}: images are {w} x {h} pixels (W x H), the autoencoder expects {width} x {height}",
            path.display()
        );
        return Err(UsageError(msg).into());
    }
    let lead = a.shape[..rank - 2].to_vec();
    let n: usize = lead.iter().product();
    let images =
        Matrix::from_vec(n, h * w, a.data.clone()).context("image array length does not match its shape")?;
    babble_nn::autoencoder::check_images(&images, h * w, &format!("{} `{array}`", path.display()))
        .map_err(|e| UsageError(e.to_string()))?;
    Ok((images, lead))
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
    let result = match config.optimizer {
        Optimizer::Hf => train(&mut net, &images, &config.hf, callback),
        Optimizer::Adam => train_adam(&mut net, &images, &config.adam, callback),
    };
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
