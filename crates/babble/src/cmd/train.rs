//! `babble train`: train an MTRNN on any dataset in the npz schema of
//! `babble_lab::dataset` (babbling recorded here or on a real robot), from random weights or,
//! with `--from`, fine-tuning a pre-trained model (thesis §2.2).

use std::path::PathBuf;

use babble_lab::dataset::SequenceSet;
use babble_lab::output::{RunDir, write_csv};
use babble_lab::plot::{LinePlot, Series, line_plot};
use babble_lab::training::{
    Flow, TrainedModel, TrainingConfig, check_resumable, fine_tune_start, fresh_model, train,
};
use babble_nn::mtrnn::Products;
use babble_nn::optim::Method;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};

use crate::exit::UsageError;

/// Optimiser on the command line.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Optimizer {
    /// Plain gradient descent (eq. 2.5).
    Gd,
    /// Adam.
    Adam,
}

/// `babble train` arguments; flags override the config file, which overrides the defaults.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// The dataset (npz: data, lengths, channels, channel_min, channel_max).
    #[arg(long)]
    pub data: PathBuf,
    /// Training config (TOML; see `babble_lab::training::TrainingConfig`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Fine-tune this pre-trained model folder (model.safetensors, model.json, scaling.json).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Iteration cap.
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Stop below this mean squared error per value.
    #[arg(long)]
    pub target_mse: Option<f64>,
    /// Optimiser.
    #[arg(long, value_enum)]
    pub optimizer: Option<Optimizer>,
    /// Learning rate (weights and initial states).
    #[arg(long)]
    pub lr: Option<f64>,
    /// Seed of the initial weights and states.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Precision of the batched matrix products: f32 (default) or f64.
    #[arg(long)]
    pub products: Option<Products>,
    /// Output folder (default results/train-<UTC timestamp>); an existing one resumes.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl TrainArgs {
    fn resolve(&self) -> anyhow::Result<TrainingConfig> {
        let mut c = match &self.config {
            Some(p) => babble_lab::config::load::<TrainingConfig>(p)?,
            None => TrainingConfig::default(),
        };
        if let Some(n) = self.iterations {
            c.max_iterations = n;
        }
        if let Some(m) = self.target_mse {
            c.target_mse = m;
        }
        if let Some(o) = self.optimizer {
            c.optimiser.method = match o {
                Optimizer::Gd => Method::GradientDescent,
                Optimizer::Adam => Method::ADAM,
            };
        }
        if let Some(lr) = self.lr {
            c.optimiser.learning_rate = lr;
            c.optimiser.init_learning_rate = lr;
        }
        if let Some(s) = self.seed {
            c.init.seed = s;
        }
        if let Some(p) = self.products {
            c.products = p;
        }
        let origin = self.config.as_ref().map_or("command line".to_string(), |p| p.display().to_string());
        c.validate(&origin)?;
        Ok(c)
    }
}

/// Runs `babble train`.
pub fn run(args: TrainArgs) -> anyhow::Result<()> {
    let config = args.resolve().map_err(|e| UsageError(format!("{e:#}")))?;
    let set = SequenceSet::read_npz(&args.data).map_err(|e| UsageError(e.to_string()))?;
    let start = match &args.from {
        Some(dir) => fine_tune_start(&TrainedModel::load(dir)?, &set, &config)?,
        None => fresh_model(&set, &config).map_err(|e| UsageError(e.to_string()))?,
    };
    let out = args.out.clone().unwrap_or_else(|| RunDir::default_path("train"));
    check_resumable(&out, &start, &set, &config)?;
    let run = RunDir::create(out)?;
    let _lock = run.lock()?;
    run.write_config(&config)?;
    let mut metrics = run.metrics()?;
    let bar = ProgressBar::new(config.max_iterations as u64).with_style(
        ProgressStyle::with_template("training [{bar:30}] {pos}/{len} it  {msg}  ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let mut log_error = None;
    let result = train(start, &set, &config, Some(run.path()), |it, mse| {
        bar.set_position(it as u64);
        bar.set_message(format!("MSE {mse:.3e}"));
        if let Err(e) = metrics.log(&serde_json::json!({"iteration": it, "mse": mse})) {
            log_error = Some(e);
            return Flow::Stop;
        }
        Flow::Continue
    });
    bar.finish_and_clear();
    if let Some(e) = log_error {
        return Err(e.into());
    }
    let (model, log) = result?;
    model.save(&run.join("model"))?;
    let rows: Vec<Vec<f64>> = log.curve.iter().map(|&(i, m)| vec![i as f64, m]).collect();
    write_csv(&run.join("learning_curve.csv"), &["iteration", "mse"], &rows)?;
    let points = log.curve.iter().map(|&(i, m)| (i as f64, m.max(1e-12).log10())).collect();
    let plot = LinePlot {
        title: "learning curve".into(),
        x_label: "iteration".into(),
        y_label: "log10 MSE per value".into(),
        series: vec![Series { label: "closed-loop training error".into(), points }],
    };
    line_plot(&run.join("learning_curve"), &plot)?;
    println!(
        "{} iterations, MSE {:.3e} ({}); model in {}",
        log.iterations,
        log.mse,
        if log.reached_target { "target reached" } else { "target not reached" },
        run.join("model").display()
    );
    Ok(())
}
