//! `babble features train`, `encode` and `compare`: the image-feature autoencoder of §3.2.1.1
//! (Table 3.1), trained by Hessian-free optimisation (or Adam) on camera images. This file only
//! converts arguments and prints; [`babble_lab::features`] does the work.

use std::path::PathBuf;

use babble_lab::features::{self, FeaturesTrainConfig, Optimizer as LabOptimizer};
use clap::{Args, Subcommand, ValueEnum};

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
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Optimizer {
    /// Hessian-free (Martens 2010), the thesis' method.
    Hf,
    /// Adam, the baseline.
    Adam,
}

impl From<Optimizer> for LabOptimizer {
    fn from(o: Optimizer) -> Self {
        match o {
            Optimizer::Hf => LabOptimizer::Hf,
            Optimizer::Adam => LabOptimizer::Adam,
        }
    }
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

/// Runs a `features` subcommand.
pub fn run(command: FeaturesCommand) -> anyhow::Result<()> {
    match command {
        FeaturesCommand::Train(args) => train_command(args),
        FeaturesCommand::Encode(args) => encode_command(args),
        FeaturesCommand::Compare(args) => compare_command(args),
    }
}

/// The config file (or the defaults) with the flags applied, checked.
fn resolve_config(args: &TrainArgs) -> anyhow::Result<FeaturesTrainConfig> {
    let mut config = load_config(args.config.as_ref())?;
    config.optimizer = args.optimizer.into();
    if let Some(t) = args.time_limit {
        config.time_limit_s = t;
    }
    if let Some(n) = args.max_iterations {
        config.hf.max_iterations = n;
    }
    let origin = args.config.as_ref().map_or("command line".to_string(), |p| p.display().to_string());
    config.check(&origin)?;
    Ok(config)
}

fn load_config(path: Option<&PathBuf>) -> anyhow::Result<FeaturesTrainConfig> {
    Ok(match path {
        Some(path) => babble_lab::config::load(path)?,
        None => FeaturesTrainConfig::default(),
    })
}

fn train_command(args: TrainArgs) -> anyhow::Result<()> {
    let config = resolve_config(&args)?;
    let bar = indicatif::ProgressBar::new_spinner();
    let summary = features::train(&config, &args.data, &args.array, &args.out, |p| {
        bar.set_message(format!("iteration {} loss {:.4} ({:.0} s)", p.iteration, p.loss, p.elapsed_s));
        bar.tick();
    });
    bar.finish_and_clear();
    let summary = summary?;
    println!(
        "trained {} iterations in {:.1} s; model and summary in {}",
        summary.iterations,
        summary.elapsed_s,
        args.out.display()
    );
    Ok(())
}

fn encode_command(args: EncodeArgs) -> anyhow::Result<()> {
    let s = features::encode(&args.model, &args.data, &args.array, &args.out)?;
    println!(
        "encoded {} images into {} features; reconstruction MSE {:.6}; wrote {}",
        s.images,
        s.features,
        s.mse,
        args.out.display()
    );
    Ok(())
}

fn compare_command(args: CompareArgs) -> anyhow::Result<()> {
    let config = load_config(args.config.as_ref())?;
    let origin = args.config.as_ref().map_or("command line".to_string(), |p| p.display().to_string());
    config.check(&origin)?;
    let bar = indicatif::ProgressBar::new_spinner();
    let lines = features::compare(
        &config,
        (&args.data, &args.array),
        &args.out,
        (args.seconds, args.eval_stride),
        |optimizer, p| {
            bar.set_message(format!("{optimizer:?}: {:.0} s, MSE {:.5}", p.train_s, p.mse));
            bar.tick();
        },
    );
    bar.finish_and_clear();
    for line in lines? {
        println!(
            "{:?}: {} iterations, {:.0} s of training, reconstruction MSE {:.5} on all images",
            line.optimizer, line.iterations, line.train_seconds, line.reconstruction_mse_all_images
        );
    }
    println!("curves in {}", args.out.display());
    Ok(())
}
