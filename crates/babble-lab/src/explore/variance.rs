//! S-MTRNN training on planar babbling and the variance it predicts per sequence and step
//! (thesis §2.5.1.1, Table 2.4).
//!
//! Training maximises the Gaussian log-likelihood (eq. 2.14-2.16) of the scaled sequences in
//! closed loop (eq. 2.13), every parameter and one learned `Cs(0)` per sequence, for a fixed
//! number of iterations: the loss is a negative log-likelihood, so an MSE-style stopping
//! threshold does not apply.
//!
//! **Predicted variance** of a sequence = the variance nodes' `v(t)` (eq. 2.12) while the
//! network regenerates the sequence closed loop from its initial state, without a teaching
//! signal ("the variance is calculated from the input signal without a teaching signal",
//! §2.5.1.1): for a trained sequence its learned `Cs(0)`; for a motion the network has not
//! seen, the `Cs(0)` inferred by eq. 3.4 (the same fit, weights fixed). In physical units a
//! joint-angle variance is `v · ((hi − lo) / 0.8)²` (the inverse of the [0.1, 0.9] scaling).

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{
    self, Batch, InferenceConfig, InitConfig, InitialState, InputMode, TrainConfig, Trainable, Trainer,
};
use babble_nn::optim::{Method, OptimiserConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::dataset::{SCALED_MAX, SCALED_MIN, SequenceSet};
use crate::error::{Error, Result};
use crate::training::{
    Flow, Schedule, TrainedModel, TrainingConfig, fresh_model, nn_sequences, run_loop, scored_values,
};

/// Number of joint-angle channels (the first 3 IO channels, Table 2.4).
pub(crate) const JOINT_ANGLES: usize = 3;

/// How the S-MTRNN is trained on babbling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmtrnnTraining {
    /// Iterations. Default 10,000 (babble's; the thesis gives none).
    pub iterations: usize,
    /// Optimiser. Default Adam, lr 1e-3 (babble's; the thesis uses gradient ascent with
    /// momentum, §2.5.1.1, without a rate).
    pub optimiser: OptimiserConfig,
    /// Weight and initial-state initialisation (seed included).
    pub init: InitConfig,
    /// Teacher ratio `r` of the training input, `x = r T + (1 - r) y` on every IO channel.
    /// Default 0.5 (babble's reading, see [`teacher_forced_mode`]).
    pub teacher_ratio: f64,
}

impl Default for SmtrnnTraining {
    fn default() -> Self {
        Self { iterations: 10_000, optimiser: adam(1e-3), init: InitConfig::default(), teacher_ratio: 0.5 }
    }
}

/// The S-MTRNN's training input: `x(t) = r T(t) + (1 - r) y(t-1)` on all `n_io` channels.
///
/// **Reading.** Eq. 2.13 (`x(t+1) = y(t)`) is how the thesis *generates*; its likelihood,
/// eq. 2.14, is conditioned on the inputs `x(1..t)`, which in the S-CTRNN it builds on
/// (Murata et al., its refs. 95-96) are the recorded states (open loop). Measured on the planar
/// tasks of §2.5 (`examples/fig2_12_probe.rs`, fresh network, Adam 3e-3): trained closed loop
/// (`r = 0`) the network settles in the "all noise" optimum, a smooth mean with variance
/// ~1e-2 (crank and door: closed-loop joint MSE stays at 0.020 and 0.010 over 8000
/// iterations, the crank never passes 0.1 turns); trained open loop (`r = 1`) the variance
/// falls to the floor but closed-loop generation is unstable (joint MSE jumping between
/// 1.6e-4 and 2.8e-1 from one check to the next); `r = 0.5` learns the crank to a closed-loop
/// joint MSE of 1e-5 by 11,000 iterations and opens the door through all cycles at 3500.
pub(crate) fn teacher_forced_mode(r: f64, n_io: usize) -> InputMode {
    if r == 0.0 { InputMode::ClosedLoop } else { InputMode::Mix(vec![r; n_io]) }
}

/// Adam with the usual moments at learning rate `lr` (weights and initial states).
pub fn adam(lr: f64) -> OptimiserConfig {
    OptimiserConfig { method: Method::ADAM, learning_rate: lr, init_learning_rate: lr, clip_norm: None }
}

/// Gradient descent with momentum `mu` at learning rate `lr` (weights and initial states), the
/// thesis's S-MTRNN optimiser (§2.5.1.1) on the summed NLL of eq. 2.16.
pub fn momentum(lr: f64, mu: f64) -> OptimiserConfig {
    OptimiserConfig {
        method: Method::Momentum { momentum: mu },
        learning_rate: lr,
        init_learning_rate: lr,
        clip_norm: None,
    }
}

/// A fresh `ch2-smtrnn` network (Table 2.4) for `set` with the seed of `config.init`.
pub fn fresh_smtrnn(set: &SequenceSet, config: &SmtrnnTraining) -> Result<TrainedModel> {
    let tc = TrainingConfig { preset: "ch2-smtrnn".into(), init: config.init.clone(), ..Default::default() };
    fresh_model(set, &tc)
}

/// `model` with initial states for `extra` more sequences (drawn like fresh ones), so that it
/// can go on training on a set whose first sequences it already knows.
pub(crate) fn with_more_sequences(model: &TrainedModel, extra: usize, init: &InitConfig) -> TrainedModel {
    let mut m = model.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(init.seed ^ 0x5eed);
    m.params.append_initial_states(extra, init.init_scale, &mut rng);
    m
}

/// Trains `start` on `set` for `config.iterations`; returns the model and `(iterations done,
/// loss per scored value of the last iteration)` every 100 iterations and at the end.
pub fn train_smtrnn(
    start: TrainedModel,
    set: &SequenceSet,
    config: &SmtrnnTraining,
) -> Result<(TrainedModel, Vec<(usize, f64)>)> {
    let batch = Batch::new(&start.model, &nn_sequences(set, 0))?;
    let tc = TrainConfig {
        optimiser: config.optimiser.clone(),
        input_mode: teacher_forced_mode(config.teacher_ratio, start.model.n_io()),
        trainable: Trainable::All,
        ..TrainConfig::default()
    };
    let mut trainer = Trainer::new(&start.model, start.params.clone(), tc)?;
    let mut curve = Vec::new();
    let schedule = Schedule { done: 0, max_iterations: config.iterations, every: 100, stop_below: None };
    run_loop(&mut trainer, &batch, scored_values(&batch), &schedule, |tick| {
        curve.push((tick.iteration, tick.loss));
        Ok(Flow::Continue)
    })?;
    Ok((TrainedModel { params: trainer.into_params(), ..start }, curve))
}

/// Per-step predicted variance `v(t)` (scaled units) of sequence `k` of `set`, regenerated
/// closed loop from `init`; rows 1.. (row 0 is the given initial input).
fn variance_rows(
    model: &TrainedModel,
    set: &SequenceSet,
    k: usize,
    init: InitialState<'_>,
) -> Result<Matrix> {
    let scaled = set.scaled();
    let seq = scaled.get(k).ok_or_else(|| Error::data("variance", format!("no sequence {k}")))?;
    let steps = set.sequences[k].steps;
    let dims = set.scaling.dims();
    let g = mtrnn::generate(&model.model, &model.params, init, &seq[..dims], steps)?;
    g.variances.ok_or_else(|| Error::data("variance", "the network is not an S-MTRNN (no variance nodes)"))
}

/// Joint-angle variance in deg² of scaled variance `v` on channel `c`.
pub(crate) fn variance_deg2(set: &SequenceSet, c: usize, v: f64) -> f64 {
    let ch = &set.scaling.channels[c];
    let factor = (ch.max - ch.min) / (SCALED_MAX - SCALED_MIN);
    v * (factor.to_degrees()).powi(2)
}

/// The unit a variance is reported in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// The network's own units: `v` of eq. 2.12 for the [0.1, 0.9]-scaled channel.
    Scaled,
    /// deg² of the physical joint angle ([`variance_deg2`]).
    Deg2,
}

/// Mean joint-angle variance (in `unit`) at each step t = 1.. of a variance matrix.
fn joint_variance_per_step(set: &SequenceSet, v: &Matrix, unit: Unit) -> Vec<f64> {
    let convert = |c: usize, x: f64| if unit == Unit::Deg2 { variance_deg2(set, c, x) } else { x };
    (1..v.rows())
        .map(|t| {
            let row = v.row(t);
            (0..JOINT_ANGLES).map(|c| convert(c, row[c])).sum::<f64>() / JOINT_ANGLES as f64
        })
        .collect()
}

/// Per-sequence, per-step mean joint-angle variance (in `unit`) of the sequences `model` was
/// trained on (sequence k uses learned initial state k).
pub fn trained_variance(model: &TrainedModel, set: &SequenceSet, unit: Unit) -> Result<Vec<Vec<f64>>> {
    (0..set.sequences.len())
        .map(|k| {
            Ok(joint_variance_per_step(set, &variance_rows(model, set, k, InitialState::Sequence(k))?, unit))
        })
        .collect()
}

/// The same for motions `model` has not seen: each sequence's `Cs(0)` is inferred first
/// (eq. 3.4, all steps and channels scored, weights fixed).
pub fn unseen_variance(
    model: &TrainedModel,
    set: &SequenceSet,
    inference: &InferenceConfig,
    unit: Unit,
) -> Result<Vec<Vec<f64>>> {
    nn_sequences(set, 0)
        .iter()
        .enumerate()
        .map(|(k, seq)| {
            let inferred = mtrnn::infer_initial_state(&model.model, &model.params, seq, inference)?;
            let v = variance_rows(model, set, k, InitialState::Code(&inferred.code))?;
            Ok(joint_variance_per_step(set, &v, unit))
        })
        .collect()
}

/// Mean over steps of each sequence's variance row (the v_i of eq. 2.17).
pub fn sequence_means(per_step: &[Vec<f64>]) -> Vec<f64> {
    per_step.iter().map(|r| r.iter().sum::<f64>() / r.len().max(1) as f64).collect()
}
