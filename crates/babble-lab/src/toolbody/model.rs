//! The body model (§3.2.1) and its modulation (§3.2.2) as MTRNN training runs.
//!
//! Body model: `ch3-body` (IO 19, Cf 50, Cs 5) trained by BPTT on the non-grasping motions,
//! minimising eq. 2.4 `E = Σ_t Σ_i (y_i(t−1) − T_i(t))²` with the weights updated by eq. 2.5 and
//! one `Cs(0)` per motion by eq. 2.6.
//!
//! Modulation: the body's weights are copied into `ch3` (Ce 5, τ 20, fed only by itself and
//! feeding IO, Cf, Cs) or `ch3-pb` (PB 5, §3.5.2), the body rows/columns occupying the same
//! places, so that the modulated network with the Ce → body weights at zero is the body model.
//! Every motion (grasping and non-grasping) gets one initial-state row; its `Cs(0)` is the body
//! model's `Cs(0)` of its non-grasping twin (the same joint-angle motion, [`twin_index`]) and is
//! frozen with every body weight; only the weights into and out of Ce (PB), their biases and
//! `Ce(0)` (PB) are trained (eq. 2.5, 2.6), by the same loss. No label reaches training.

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{
    Batch, InitConfig, InitialState, MtrnnModel, MtrnnParams, MtrnnSpec, Products, Sequence, TrainConfig,
    Trainable, Trainer, generate,
};
use babble_nn::optim::OptimiserConfig;
use babble_table::Motion;
use serde::{Deserialize, Serialize};

use super::data::GRASP_DIM;
use crate::error::{Error, Result};
use crate::training::{Flow, Schedule, run_loop, scored_values};

/// What modulates the body model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Modulator {
    /// Extra-context nodes with a finite time constant (§3.2.2, the thesis's model).
    Ce,
    /// Parametric-bias nodes, constant over a sequence (§3.5.2, the baseline of \[29\]).
    Pb,
}

impl Modulator {
    /// The network preset: `ch3` or `ch3-pb`.
    pub fn spec(self) -> MtrnnSpec {
        match self {
            Modulator::Ce => MtrnnSpec::ch3(),
            Modulator::Pb => MtrnnSpec::ch3_pb(),
        }
    }

    /// The name of the modulating group (`ce`, `pb`).
    pub fn group(self) -> &'static str {
        match self {
            Modulator::Ce => "ce",
            Modulator::Pb => "pb",
        }
    }
}

/// One MTRNN training run. The thesis gives neither iteration counts nor learning rates for
/// chapter 3; the defaults are babble's (the full size of `babble reproduce`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSettings {
    /// BPTT iterations over the whole batch. Default 10,000 (measured: about 12 ms per
    /// iteration for the 128 body sequences on one core).
    pub iterations: usize,
    /// Optimiser (eq. 2.5 / 2.6 rates). Default Adam, weights 1e-3, initial states 1e-2.
    pub optimiser: OptimiserConfig,
    /// Seed of the random weights and initial states. Default 0.
    pub seed: u64,
    /// Iterations between records of the grasp-signal error (Figure 3.17); 0 = only the end.
    /// Default 500.
    pub record_every: usize,
    /// Precision of the batched matrix products ([`Products`]). Default `f32`; the PB network
    /// of Figure 3.17 runs per-group `f64` passes whatever this says.
    #[serde(default = "Products::training_default")]
    pub products: Products,
}

impl Default for TrainSettings {
    fn default() -> Self {
        Self {
            iterations: 10_000,
            optimiser: OptimiserConfig { init_learning_rate: 1e-2, ..OptimiserConfig::default() },
            seed: 0,
            record_every: 500,
            products: Products::training_default(),
        }
    }
}

/// A training record: iteration, eq. 2.4 loss per scored value, grasp-signal MSE.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// Iterations done.
    pub iteration: usize,
    /// Closed-loop loss per scored value (all 19 dims, steps 1..).
    pub mse: f64,
    /// Closed-loop squared error of the grasp signal per scored value (Figure 3.17).
    pub grasp_mse: f64,
}

/// The trained network and its records.
#[derive(Debug, Clone)]
pub struct Trained {
    /// The network.
    pub model: MtrnnModel,
    /// Its parameters.
    pub params: MtrnnParams,
    /// Training records.
    pub records: Vec<Record>,
}

fn sequences_of(seqs: &[Matrix]) -> Vec<Sequence> {
    seqs.iter().enumerate().map(|(k, m)| Sequence::new(m.clone(), k)).collect()
}

/// Trains the body model (§3.2.1) on the non-grasping sequences, one `Cs(0)` each.
pub fn body_model(
    seqs: &[Matrix],
    settings: &TrainSettings,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Trained> {
    let model = MtrnnSpec::ch3_body().validate()?;
    let init = InitConfig { seed: settings.seed, ..InitConfig::default() };
    let params = MtrnnParams::random(&model, seqs.len(), &init);
    run_training(model, params, seqs, settings, Trainable::All, progress)
}

fn run_training(
    model: MtrnnModel,
    params: MtrnnParams,
    seqs: &[Matrix],
    settings: &TrainSettings,
    trainable: Trainable,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Trained> {
    let batch = Batch::new(&model, &sequences_of(seqs))?;
    let config = TrainConfig {
        optimiser: settings.optimiser.clone(),
        trainable,
        products: settings.products,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(&model, params, config)?;
    let mut records = Vec::new();
    let every = settings.record_every;
    if every > 0 && settings.iterations > 0 {
        records.push(record(&model, trainer.params(), seqs, 0)?);
        progress(0, records[0].mse);
    }
    // Records every `record_every` iterations; the loop's call at the cap is the final record.
    let schedule = Schedule {
        done: 0,
        max_iterations: settings.iterations,
        every: if every > 0 { every } else { settings.iterations.max(1) },
        stop_below: None,
    };
    run_loop(&mut trainer, &batch, scored_values(&batch), &schedule, |tick| {
        records.push(record(&model, tick.params, seqs, tick.iteration)?);
        if tick.iteration < settings.iterations {
            progress(tick.iteration, records.last().map_or(f64::NAN, |r| r.mse));
        }
        Ok(Flow::Continue)
    })?;
    let params = trainer.into_params();
    if settings.iterations == 0 {
        records.push(record(&model, &params, seqs, 0)?);
    }
    Ok(Trained { model, params, records })
}

/// Closed-loop errors of every training sequence from its own initial state.
pub fn record(model: &MtrnnModel, params: &MtrnnParams, seqs: &[Matrix], iteration: usize) -> Result<Record> {
    let (mut all, mut grasp, mut n) = (0.0, 0.0, 0.0);
    for (k, s) in seqs.iter().enumerate() {
        let g = generate(model, params, InitialState::Sequence(k), s.row(0), s.rows())?;
        for t in 1..s.rows() {
            let (y, target) = (g.outputs.row(t), s.row(t));
            all += y.iter().zip(target).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
            grasp += (y[GRASP_DIM] - target[GRASP_DIM]).powi(2);
            n += 1.0;
        }
    }
    Ok(Record { iteration, mse: all / (n * model.n_io() as f64), grasp_mse: grasp / n })
}

/// For each motion of `all`, the index in `body` (the body model's rows) of its non-grasping
/// twin: the same tool, object location, touch, stretch and finish, without grasping.
pub fn twin_index(body: &[Motion], all: &[Motion]) -> Result<Vec<usize>> {
    all.iter()
        .map(|m| {
            let twin = Motion { grasp: false, ..*m };
            body.iter().position(|b| *b == twin).ok_or_else(|| {
                Error::data(
                    "body model",
                    format!("no non-grasping twin of {m:?} among its {} motions", body.len()),
                )
            })
        })
        .collect()
}

/// Copies the body model into a `ch3` / `ch3-pb` network (module doc); row `r` of the new
/// initial states takes `Cs(0)` from body row `twin[r]` and a random `Ce(0)` (PB).
pub fn embed_body(
    body_model: &MtrnnModel,
    body: &MtrnnParams,
    modulator: Modulator,
    twin: &[usize],
    seed: u64,
) -> Result<(MtrnnModel, MtrnnParams)> {
    if body_model.spec() != &MtrnnSpec::ch3_body() {
        return Err(Error::data(
            "body model",
            "expected the `ch3-body` preset (IO 19, Cf 50, Cs 5, no Ce/PB)",
        ));
    }
    body.check(body_model)?;
    let model = modulator.spec().validate()?;
    let mut p = MtrnnParams::random(&model, twin.len(), &InitConfig { seed, ..InitConfig::default() });
    let (rows, cols) = (body.w_rec.rows(), body.w_rec.cols());
    for r in 0..rows {
        p.w_rec.row_mut(r)[..cols].copy_from_slice(body.w_rec.row(r));
    }
    p.b_rec[..rows].copy_from_slice(&body.b_rec);
    let n_cs = body.init.cols();
    for (r, &k) in twin.iter().enumerate() {
        if k >= body.n_sequences() {
            return Err(Error::data(
                "body model",
                format!("twin row {k} of {} initial states", body.n_sequences()),
            ));
        }
        let src = body.init.row(k).to_vec();
        p.init.row_mut(r)[..n_cs].copy_from_slice(&src);
    }
    Ok((model, p))
}

/// Trains the modulation (§3.2.2): only the `modulator` group's weights and initial states.
pub fn modulation(
    model: MtrnnModel,
    params: MtrnnParams,
    modulator: Modulator,
    seqs: &[Matrix],
    settings: &TrainSettings,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Trained> {
    let trainable = Trainable::Groups(vec![modulator.group().to_string()]);
    run_training(model, params, seqs, settings, trainable, progress)
}
