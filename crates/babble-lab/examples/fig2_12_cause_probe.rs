//! Why Figure 2.12's fine-tuning never completes the task (issue #22), measured in two parts.
//!
//! `-- criterion TASK`: how much error the success check tolerates. The teaching signal's own
//! joint angles replayed offline as PD set points (as a generated motion is, via
//! `execute_offline`), exactly and perturbed (a lag of L samples, a uniform slow-down, a
//! constant offset, the excursion about the mean shrunk), each with its turns or cycles, the
//! success verdict of the experiment (`PlanarTask::succeeded`) and its joint-angle MSE against
//! the teaching signal (scaled units, the unit of the cells' `initial_joint_mse`). Then the
//! NLL per scored value (eq. 2.16) of the predictor that knows only each channel's mean and
//! variance over the sequence: the level a "smooth mean, large variance" plateau sits at.
//!
//! `-- train CACHE TASK CONDITION SEED RATIO OPT LR MU ITERS EVERY`: fine-tunes a cell's start
//! network (`fig2_12::cell_start`, default set-up, artefacts cached in CACHE) with training
//! input `x = r T + (1 - r) y` (RATIO r; 0 = closed loop, eq. 2.13), optimiser OPT `momentum`
//! (LR, MU) or `adam` (LR; MU ignored), for ITERS iterations; every EVERY iterations one line:
//! NLL per scored value, closed-loop joint MSE (scaled), mean predicted joint variance
//! (scaled), and the generated motion's turns or cycles and progress (`execute_generated`,
//! the cells' check). Last a `summary` line: first successful check, lowest NLL and joint
//! MSE, most turns or cycles.
use std::time::Instant;

use babble_lab::dataset::SequenceSet;
use babble_lab::experiments::fig2_12::{Condition, Sizes, cell_start, execute_generated};
use babble_lab::explore::tasks::{PlanarTaskKind, execute_offline, teaching_signal};
use babble_lab::explore::variance::{adam, momentum};
use babble_lab::reproduce::{ArtefactCache, Context, Settings, Silent};
use babble_lab::training::{TrainedModel, nn_sequences};
use babble_nn::mtrnn::{self, Batch, InitialState, InputMode, TrainConfig, Trainable, Trainer};

fn kind(s: &str) -> PlanarTaskKind {
    match s {
        "door" => PlanarTaskKind::Door,
        "crank" => PlanarTaskKind::Crank,
        _ => panic!("task must be crank or door, got `{s}`"),
    }
}

fn main() -> babble_lab::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let settings = Settings::new(false, None, vec!["fig2.12".into()]);
    let sizes = Sizes::for_settings(&settings)?;
    match a.first().map(String::as_str) {
        Some("criterion") => criterion(&sizes, kind(&a[1])),
        Some("train") => train(&settings, &sizes, &a[1..]),
        _ => panic!("usage: criterion TASK | train CACHE TASK CONDITION SEED RATIO OPT LR MU ITERS EVERY"),
    }
}

/// Scaled joint-angle MSE of set points `targets` (row k = set point of interval k, i.e. the
/// teaching row k + 1) against the teaching signal.
fn joint_mse_of_targets(set: &SequenceSet, targets: &[[f64; 3]]) -> f64 {
    let s = &set.sequences[0];
    let mut sum = 0.0;
    for (k, t) in targets.iter().enumerate() {
        for (j, v) in t.iter().enumerate() {
            let d = set.scaling.scale_value(j, *v) - set.scaling.scale_value(j, s.row(k + 1)[j]);
            sum += d * d;
        }
    }
    sum / (3 * targets.len()) as f64
}

/// Set points of interval k from the teaching signal.
type Perturbed<'a> = Box<dyn Fn(usize) -> [f64; 3] + 'a>;

fn criterion(sizes: &Sizes, kind: PlanarTaskKind) -> babble_lab::Result<()> {
    let task = sizes.task(kind);
    let planar = &sizes.setup.planar;
    let (set, demo) = teaching_signal(&task, planar)?;
    let s = &set.sequences[0];
    let q = |t: f64| -> [f64; 3] {
        let t = t.clamp(0.0, (s.steps - 1) as f64);
        let (i, f) = (t.floor() as usize, t - t.floor());
        let j = (i + 1).min(s.steps - 1);
        std::array::from_fn(|c| (1.0 - f) * s.row(i)[c] + f * s.row(j)[c])
    };
    let mean: [f64; 3] =
        std::array::from_fn(|c| (0..s.steps).map(|t| s.row(t)[c]).sum::<f64>() / s.steps as f64);
    println!(
        "{kind:?}: demonstration {} of {} ({:.4}), {} samples",
        demo.score.count, task.repetitions, demo.score.progress, s.steps
    );
    println!("replay of the teaching joint angles | count (progress) | success | joint MSE (scaled)");
    let mut cases: Vec<(String, Perturbed<'_>)> = vec![("exact".into(), Box::new(|k| q((k + 1) as f64)))];
    for lag in [1usize, 2, 3, 5, 10, 20] {
        cases.push((format!("lag {lag} samples"), Box::new(move |k| q(k as f64 + 1.0 - lag as f64))));
    }
    for slow in [0.999, 0.998, 0.995, 0.99, 0.98] {
        cases.push((format!("slowed x{slow}"), Box::new(move |k| q((k + 1) as f64 * slow))));
    }
    for off in [0.3f64, 1.0, 3.0, -3.0] {
        let o = off.to_radians();
        cases.push((format!("offset {off:+} deg"), Box::new(move |k| q((k + 1) as f64).map(|v| v + o))));
    }
    for shrink in [0.95, 0.9, 0.8] {
        cases.push((
            format!("excursion x{shrink}"),
            Box::new(move |k| {
                let v = q((k + 1) as f64);
                std::array::from_fn(|c| mean[c] + shrink * (v[c] - mean[c]))
            }),
        ));
    }
    for (name, f) in &cases {
        let targets: Vec<[f64; 3]> = (0..s.steps - 1).map(f).collect();
        let run = execute_offline(&task, planar, &targets)?;
        println!(
            "{name} | {} ({:.4}) | {} | {:.2e}",
            run.score.count,
            run.score.progress,
            if task.succeeded(&run.score) { "yes" } else { "no" },
            joint_mse_of_targets(&set, &targets)
        );
    }
    plateau(&set);
    Ok(())
}

/// NLL per scored value of the per-channel mean-and-variance predictor (rows 1..).
fn plateau(set: &SequenceSet) {
    let scaled = &set.scaled()[0];
    let (steps, dims) = (set.sequences[0].steps, set.scaling.dims());
    let mut nll = Vec::new();
    for c in 0..dims {
        let v: Vec<f64> = (1..steps).map(|t| scaled[t * dims + c]).collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64;
        // The network's variance is v_min + exp(u) (`MtrnnSpec::variance_floor`, 1e-4).
        let fit = var.max(1e-4);
        nll.push((var, 0.5 * (std::f64::consts::TAU * fit).ln() + var / (2.0 * fit)));
    }
    let all = nll.iter().map(|x| x.1).sum::<f64>() / dims as f64;
    let joints = nll[..3].iter().map(|x| x.1).sum::<f64>() / 3.0;
    println!(
        "mean-and-variance predictor: NLL per scored value {all:.3} (variance floor 1e-4) (joint angles {joints:.3}); \
         per-channel variance (scaled) {}",
        nll.iter().map(|x| format!("{:.1e}", x.0)).collect::<Vec<_>>().join(" ")
    );
}

/// Closed-loop joint MSE and mean joint variance (scaled) of `model` on `set`.
fn closed_loop(model: &TrainedModel, set: &SequenceSet) -> babble_lab::Result<(f64, f64)> {
    let scaled = &set.scaled()[0];
    let (steps, dims) = (set.sequences[0].steps, set.scaling.dims());
    let g = mtrnn::generate(&model.model, &model.params, InitialState::Sequence(0), &scaled[..dims], steps)?;
    let (mut err, mut var) = (0.0, 0.0);
    for t in 1..steps {
        for j in 0..3 {
            err += (g.outputs.row(t)[j] - scaled[t * dims + j]).powi(2);
            var += g.variances.as_ref().map_or(0.0, |v| v.row(t)[j]);
        }
    }
    let n = (3 * (steps - 1)) as f64;
    Ok((err / n, var / n))
}

fn train(settings: &Settings, sizes: &Sizes, a: &[String]) -> babble_lab::Result<()> {
    assert!(a.len() == 10, "usage: train CACHE TASK CONDITION SEED RATIO OPT LR MU ITERS EVERY");
    let cache = ArtefactCache::new(&a[0]);
    let ctx = Context { settings, cache: &cache, progress: &Silent };
    let condition = Condition::parse(&a[2]).expect("condition");
    let seed: u64 = a[3].parse().expect("seed");
    let r: f64 = a[4].parse().expect("ratio");
    let (lr, mu): (f64, f64) = (a[6].parse().expect("lr"), a[7].parse().expect("mu"));
    let optimiser = match a[5].as_str() {
        "adam" => adam(lr),
        "momentum" => momentum(lr, mu),
        o => panic!("optimiser must be adam or momentum, got `{o}`"),
    };
    let (iters, every): (usize, usize) = (a[8].parse().expect("iters"), a[9].parse().expect("every"));
    let (task, teaching, start) = cell_start(&ctx, sizes, kind(&a[1]), condition, seed)?;
    let batch = Batch::new(&start.model, &nn_sequences(&teaching, 0))?;
    let scored = batch.total_weight();
    let input_mode =
        if r == 0.0 { InputMode::ClosedLoop } else { InputMode::Mix(vec![r; start.model.n_io()]) };
    let tc = TrainConfig { optimiser, input_mode, trainable: Trainable::All, ..TrainConfig::default() };
    let mut trainer = Trainer::new(&start.model, start.params.clone(), tc)?;
    let mut current = start;
    let head = format!("{} {} seed {seed} r {r} {} {lr:e} {mu}", a[1], condition.name(), a[5]);
    let (mut first, mut min_nll, mut min_mse, mut best) = (None, f64::INFINITY, f64::INFINITY, (0, 0.0));
    let clock = Instant::now();
    let mut it = 0;
    while it < iters {
        let mut loss = f64::NAN;
        for _ in 0..every {
            match trainer.iterate(&batch) {
                Ok(l) => loss = l / scored,
                Err(e) => {
                    println!("summary {head} | diverged at {}: {e}", it);
                    return Ok(());
                }
            }
            it += 1;
        }
        current.params.clone_from(trainer.params());
        let (mse, var) = closed_loop(&current, &teaching)?;
        let run = execute_generated(&task, &sizes.setup.planar, &current, &teaching)?;
        let ok = task.succeeded(&run.score);
        if ok && first.is_none() {
            first = Some(it);
        }
        (min_nll, min_mse) = (min_nll.min(loss), min_mse.min(mse));
        if (run.score.count, run.score.progress) > best {
            best = (run.score.count, run.score.progress);
        }
        println!(
            "  {it:6} nll {loss:7.3} joint mse {mse:.2e} var {var:.1e} | {} ({:.2}){}",
            run.score.count,
            run.score.progress,
            if ok { " success" } else { "" }
        );
    }
    println!(
        "summary {head} | first success {} | min NLL {min_nll:.3} | min joint MSE {min_mse:.2e} | best {} ({:.2}) | {:.0} s",
        first.map_or("-".into(), |i| i.to_string()),
        best.0,
        best.1,
        clock.elapsed().as_secs_f64()
    );
    Ok(())
}
