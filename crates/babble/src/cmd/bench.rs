//! `babble bench ...`: timing of library kernels on this machine, single-threaded.
//!
//! `babble bench mtrnn --preset ch2 --batch 150 --steps 30 [--json]` times one MTRNN training
//! iteration (forward pass, BPTT and the optimiser update) on synthetic sequences and prints
//! the median over the timed iterations and the network size, and for the three sizes of issue
//! #3's speed targets the target and whether the median meets it (`--json`: `target_ms`,
//! `target_met`, both `null` for other sizes). `--products f64` times the `f64` products
//! instead of the training default `f32` ([`babble_nn::mtrnn::Products`]).
//!
//! `babble bench planar --task door [--json]` times one closed-loop check of Figure 2.12: the
//! planar arm replaying its 1,200-sample (60 s) teaching motion on the crank or door, at the
//! simulator's 1 ms inner step, and reports the median, the inner steps and the projected
//! Gauss–Seidel sweeps per step (`--unlocked`: the held joints held by narrow limits instead of
//! locked, for comparison).

use std::time::Instant;

use anyhow::Context;
use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{Batch, InitConfig, MtrnnParams, MtrnnSpec, Products, Sequence, TrainConfig, Trainer};
use clap::{Args, Subcommand};

use crate::exit::UsageError;

/// What to benchmark.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Median time of one MTRNN training iteration (forward, BPTT, update).
    Mtrnn(MtrnnBenchArgs),
    /// Median time of one planar offline run of 60 s (Figure 2.12's check).
    Planar(PlanarBenchArgs),
}

/// Arguments of `babble bench planar`.
#[derive(Debug, Args)]
pub struct PlanarBenchArgs {
    /// Task: crank or door (the thesis's sizes, §2.5.2.3).
    #[arg(long, default_value = "door")]
    pub task: String,
    /// Timed runs (the median is reported).
    #[arg(long, default_value_t = 10)]
    pub iterations: usize,
    /// Hold joints 1, 3, 5, 7 by narrow limits instead of locking them.
    #[arg(long)]
    pub unlocked: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `babble bench mtrnn`.
#[derive(Debug, Args)]
pub struct MtrnnBenchArgs {
    /// Network preset: ch2, ch2-smtrnn, ch3, ch3-body, ch3-pb.
    #[arg(long, default_value = "ch2")]
    pub preset: String,
    /// Number of sequences in the batch.
    #[arg(long, default_value_t = 1)]
    pub batch: usize,
    /// Steps per sequence.
    #[arg(long, default_value_t = 979)]
    pub steps: usize,
    /// Timed iterations (the median is reported).
    #[arg(long, default_value_t = 50)]
    pub iterations: usize,
    /// Untimed warm-up iterations.
    #[arg(long, default_value_t = 5)]
    pub warmup: usize,
    /// Precision of the products: f32 (the training default: batched products in f32, a single
    /// sequence in f64), f32-single (a single sequence in f32 too) or f64.
    #[arg(long, default_value_t = Products::training_default())]
    pub products: Products,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs a bench subcommand.
pub fn run(cmd: BenchCommand) -> anyhow::Result<()> {
    match cmd {
        BenchCommand::Mtrnn(a) => mtrnn(a),
        BenchCommand::Planar(a) => planar(a),
    }
}

fn planar(a: PlanarBenchArgs) -> anyhow::Result<()> {
    use babble_lab::explore::planar::PlanarConfig;
    use babble_lab::explore::tasks::{PlanarTask, demonstrate, execute_offline};
    let task = match a.task.as_str() {
        "crank" => PlanarTask::crank(),
        "door" => PlanarTask::door(),
        other => return Err(UsageError(format!("--task must be crank or door, got {other:?}")).into()),
    };
    if a.iterations == 0 {
        return Err(UsageError("--iterations must be >= 1".into()).into());
    }
    let planar = PlanarConfig { lock_held: !a.unlocked, ..PlanarConfig::default() };
    let demo = demonstrate(&task, &planar).context("the planar demonstration")?;
    let targets: Vec<[f64; 3]> = (1..demo.recording.steps).map(|k| demo.recording.q(k)).collect();
    let mut samples = Vec::with_capacity(a.iterations);
    let mut work = (0, 0);
    for _ in 0..a.iterations {
        let start = Instant::now();
        let run = execute_offline(&task, &planar, &targets)?;
        samples.push(start.elapsed().as_secs_f64() * 1e3);
        work = run.solver_work;
    }
    let (median, min, max) = summarize(&samples);
    let sweeps = work.1 as f64 / work.0.max(1) as f64;
    let simulated = demo.recording.steps.saturating_sub(1) as f64 * task.sample_interval;
    if a.json {
        let out = serde_json::json!({
            "median_ms": median, "min_ms": min, "max_ms": max, "task": a.task, "locked": !a.unlocked,
            "simulated_s": simulated, "inner_steps": work.0, "sweeps_per_step": sweeps,
            "iterations": a.iterations, "threads": 1,
        });
        println!("{out}");
    } else {
        println!(
            "planar {} ({}): median {median:.1} ms per {simulated:.2} s run (min {min:.1}, max {max:.1}, {} timed)",
            a.task,
            if a.unlocked { "held by narrow limits" } else { "held joints locked" },
            a.iterations
        );
        println!("  {} inner steps, {sweeps:.1} solver sweeps a step", work.0);
    }
    Ok(())
}

/// Smooth synthetic sequences strictly inside the IO activation's range.
fn synthetic(n_io: usize, lo: f64, hi: f64, batch: usize, steps: usize) -> Vec<Sequence> {
    let (mid, amp) = ((lo + hi) / 2.0, 0.35 * (hi - lo));
    (0..batch)
        .map(|b| {
            let data = (0..steps * n_io)
                .map(|k| {
                    let (t, i) = ((k / n_io) as f64, (k % n_io) as f64);
                    mid + amp * (0.1 * t * (1.0 + 0.05 * i) + 0.3 * b as f64).sin()
                })
                .collect();
            Sequence::new(Matrix::from_vec(steps, n_io, data).unwrap_or_default(), b)
        })
        .collect()
}

/// Issue #3's speed targets on the project's 2-core machine, single thread:
/// `(preset, batch, steps, median at most this many ms)`.
const TARGETS: [(&str, usize, usize, f64); 3] =
    [("ch2", 1, 979, 5.0), ("ch2", 150, 30, 5.0), ("ch3", 256, 30, 10.0)];

/// The target for this size, if it is one of [`TARGETS`].
fn target_ms(preset: &str, batch: usize, steps: usize) -> Option<f64> {
    TARGETS.iter().find(|t| (t.0, t.1, t.2) == (preset, batch, steps)).map(|t| t.3)
}

/// `(median, min, max)` of the timed samples \[ms\].
fn summarize(samples: &[f64]) -> (f64, f64, f64) {
    let (min, max) = samples.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &s| (lo.min(s), hi.max(s)));
    (babble_lab::stats::median(samples), min, max)
}

fn mtrnn(a: MtrnnBenchArgs) -> anyhow::Result<()> {
    if a.batch == 0 || a.steps < 2 || a.iterations == 0 {
        return Err(UsageError(format!(
            "--batch must be >= 1, --steps >= 2 and --iterations >= 1 (got {}, {}, {})",
            a.batch, a.steps, a.iterations
        ))
        .into());
    }
    let spec = MtrnnSpec::preset(&a.preset).map_err(|e| UsageError(e.to_string()))?;
    let model = spec.validate().context("validating the preset")?;
    let params = MtrnnParams::random(&model, a.batch, &InitConfig::default());
    let (lo, hi) = model.io_activation().range();
    let batch = Batch::new(&model, &synthetic(model.n_io(), lo, hi, a.batch, a.steps))?;
    let config = TrainConfig { products: a.products, ..TrainConfig::default() };
    let mut trainer = Trainer::new(&model, params, config)?;
    for _ in 0..a.warmup {
        trainer.iterate(&batch)?;
    }
    let mut samples = Vec::with_capacity(a.iterations);
    for _ in 0..a.iterations {
        let start = Instant::now();
        trainer.iterate(&batch)?;
        samples.push(start.elapsed().as_secs_f64() * 1e3);
    }
    let (median, min, max) = summarize(&samples);
    let parameters = model.n_weights() + a.batch * model.n_init();
    let target = target_ms(&a.preset, a.batch, a.steps);
    let met = target.map(|t| median <= t);
    if a.json {
        let out = serde_json::json!({
            "median_ms": median, "min_ms": min, "max_ms": max, "preset": a.preset, "batch": a.batch,
            "steps": a.steps, "iterations": a.iterations, "parameters": parameters,
            "weights": model.n_weights(), "nodes": model.n_nodes(), "threads": 1,
            "target_ms": target, "target_met": met, "products": a.products.to_string(),
        });
        println!("{out}");
    } else {
        println!(
            "mtrnn {} batch {} x {} steps, {} products: median {median:.3} ms per iteration (min {min:.3}, max {max:.3}, {} timed)",
            a.preset, a.batch, a.steps, a.products, a.iterations
        );
        println!(
            "  {} nodes, {} weights + {} initial-state values = {parameters} parameters",
            model.n_nodes(),
            model.n_weights(),
            a.batch * model.n_init()
        );
        if let Some(t) = target {
            let verdict = if median <= t { "met" } else { "MISSED" };
            println!("  target (issue #3): median <= {t} ms: {verdict}");
        }
    }
    Ok(())
}
