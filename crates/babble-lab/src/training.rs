//! Training an MTRNN on a [`SequenceSet`]: pre-training on babbling, fine-tuning on a task from
//! pre-trained weights, and direct learning from random weights (thesis §2.2, eq. 2.4-2.6).
//!
//! The error criterion is the mean squared error per scored value,
//! `MSE = E / (number of scored (t, i) pairs)`, `E` the summed squared error of eq. 2.4 over the
//! sequences; training stops when it falls below [`TrainingConfig::target_mse`] or at
//! [`TrainingConfig::max_iterations`] (the thesis's cap is 160,000). The dataset's scaling is
//! stored next to the weights, so a trained model knows the physical meaning of its IO nodes.
//!
//! Long runs checkpoint: every `checkpoint_every` iterations the weights, initial states and
//! the learning curve are written atomically to `dir/checkpoint/`; [`train`] resumes from there.
//! A diverging run (NaN or inf) stops with an error naming the iteration, and the last
//! checkpoint is kept.

use std::path::Path;

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{
    self, Batch, InitConfig, InitialState, InputMode, MtrnnModel, MtrnnParams, MtrnnSpec, Products,
    TrainConfig, Trainable, Trainer,
};
use babble_nn::optim::{Method, OptimiserConfig};
use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::dataset::{Scaling, SequenceSet};
use crate::error::{Error, Result};
use crate::output::{read_json, write_json};

/// How to train. Defaults follow the thesis where it says, and say so where it does not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingConfig {
    /// Network preset (`ch2`: Table 2.3). Default `ch2`.
    pub preset: String,
    /// Iteration cap. Default 160,000 (§2.3.4.1).
    pub max_iterations: usize,
    /// Stop when the mean squared error per scored value is below this. Default 1e-4 (not in
    /// the thesis, which trains until "the error is minimised").
    pub target_mse: f64,
    /// Optimiser. Default plain gradient descent (eq. 2.5, 2.6) with alpha = 1e-4 on the summed
    /// error of eq. 2.4 (the thesis gives no alpha). GD's stable step shrinks with the number of
    /// scored values in the sum; on 150 babbling motions x 30 steps (`examples/lr_probe.rs`,
    /// MSE at 200 -> 2000 iterations) 3e-5 descends smoothly (1.61e-2 -> 1.58e-2), 1e-4 is at
    /// the edge of stability (down to 1.48e-2, oscillating), 1e-3 and above are worse or
    /// diverge. No rate reaches `target_mse` within 2000 iterations, nor, extrapolated, by the
    /// 160,000 cap; 1e-4 is kept as the fastest stable-on-average rate. Fine-tuning on one task
    /// sequence uses a larger rate (`taskbody::FINE_TUNE_ALPHA`). `configs/training.toml`.
    pub optimiser: OptimiserConfig,
    /// Weight and initial-state initialisation (and its seed).
    pub init: InitConfig,
    /// Checkpoint every this many iterations. Default 1000.
    pub checkpoint_every: usize,
    /// Record the learning curve every this many iterations. Default 100.
    pub log_every: usize,
    /// Precision of the batched matrix products ([`Products`]): `"f32"` (default; about 1.5
    /// times faster on 150 babbling motions x 30 steps, the gradient the same to single
    /// precision) or `"f64"`. The thesis does not say. Single-sequence training is `f64` either way.
    pub products: Products,
}

impl Default for TrainingConfig {
    fn default() -> Self {
        Self {
            preset: "ch2".into(),
            max_iterations: 160_000,
            target_mse: 1e-4,
            optimiser: OptimiserConfig {
                method: Method::GradientDescent,
                learning_rate: 1e-4,
                init_learning_rate: 1e-4,
                clip_norm: None,
            },
            init: InitConfig::default(),
            checkpoint_every: 1000,
            log_every: 100,
            products: Products::training_default(),
        }
    }
}

impl TrainingConfig {
    /// Refuses impossible values, naming the field.
    pub fn validate(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        MtrnnSpec::preset(&self.preset).map_err(|e| ConfigError::field(origin, "preset", e.to_string()))?;
        if self.max_iterations == 0 {
            return Err(ConfigError::field(origin, "max_iterations", "must be at least 1, got 0"));
        }
        if !(self.target_mse.is_finite() && self.target_mse >= 0.0) {
            return Err(ConfigError::field(
                origin,
                "target_mse",
                format!("must be >= 0, got {}", self.target_mse),
            ));
        }
        if self.checkpoint_every == 0 || self.log_every == 0 {
            return Err(ConfigError::field(origin, "checkpoint_every", "intervals must be at least 1"));
        }
        self.init.check().map_err(|e| ConfigError::field(origin, nn_field("init", &e), e.to_string()))?;
        self.optimiser
            .check()
            .map_err(|e| ConfigError::field(origin, nn_field("optimiser", &e), e.to_string()))
    }
}

/// The dotted config field of a `babble-nn` parameter error inside the `table` section.
fn nn_field(table: &str, e: &babble_nn::Error) -> String {
    match e {
        babble_nn::Error::InvalidParameter { field, .. } => format!("{table}.{field}"),
        _ => table.to_string(),
    }
}

/// A trained network with the scaling of its IO nodes.
#[derive(Debug, Clone)]
pub struct TrainedModel {
    /// The validated architecture.
    pub model: MtrnnModel,
    /// Weights and one initial state per training sequence.
    pub params: MtrnnParams,
    /// Physical meaning of the IO nodes.
    pub scaling: Scaling,
}

impl TrainedModel {
    /// Closed-loop generation (eq. 2.3) of `steps` rows from initial state 0, started from the
    /// first row of `teaching`'s first sequence; rows `1..steps` of the first `channels` outputs,
    /// unscaled to physical units: the set points of an offline run. `what` names the teaching
    /// signal in the error when it has no sequence or `steps < 2`.
    pub fn offline_targets(
        &self,
        teaching: &SequenceSet,
        steps: usize,
        channels: usize,
        what: &str,
    ) -> Result<Vec<Vec<f64>>> {
        let dims = teaching.scaling.dims();
        let scaled = teaching.scaled();
        let first = scaled.first().filter(|_| steps >= 2).ok_or_else(|| {
            Error::data(what, format!("need one sequence and >= 2 steps to generate, got {steps} steps"))
        })?;
        let g = mtrnn::generate(&self.model, &self.params, InitialState::Sequence(0), &first[..dims], steps)?;
        Ok((1..steps)
            .map(|t| {
                let row = g.outputs.row(t);
                (0..channels).map(|c| self.scaling.unscale_value(c, row[c])).collect()
            })
            .collect())
    }

    /// Writes `model.safetensors`, `model.json` and `scaling.json` into `dir`.
    pub fn save(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let (w, c) = (dir.join("model.safetensors"), dir.join("model.json"));
        let (tw, tc) = (dir.join(".model.safetensors.tmp"), dir.join(".model.json.tmp"));
        mtrnn::io::save(&self.model, &self.params, &tw, &tc)?;
        std::fs::rename(&tw, &w).map_err(|e| Error::io(&w, e))?;
        std::fs::rename(&tc, &c).map_err(|e| Error::io(&c, e))?;
        write_json(&dir.join("scaling.json"), &self.scaling)
    }

    /// Reads a model written by [`TrainedModel::save`].
    pub fn load(dir: &Path) -> Result<Self> {
        let (model, params) = mtrnn::io::load(&dir.join("model.safetensors"), &dir.join("model.json"))?;
        let scaling: Scaling = read_json(&dir.join("scaling.json"))?;
        if scaling.dims() != model.n_io() {
            return Err(Error::data(
                dir,
                format!("scaling has {} channels, the network {} IO nodes", scaling.dims(), model.n_io()),
            ));
        }
        Ok(Self { model, params, scaling })
    }
}

/// The learning curve and how training ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingLog {
    /// Iterations done.
    pub iterations: usize,
    /// MSE per scored value at the last iteration.
    pub mse: f64,
    /// Whether `target_mse` was reached.
    pub reached_target: bool,
    /// `(iteration, mse)` every `log_every` iterations.
    pub curve: Vec<(usize, f64)>,
}

/// What the caller may say after each logged iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// Stop now (the result so far is returned).
    Stop,
}

/// The scaled sequences of `set` as network teaching signals; sequence `k` uses initial state
/// `first_init + k`.
pub fn nn_sequences(set: &SequenceSet, first_init: usize) -> Vec<mtrnn::Sequence> {
    set.scaled()
        .into_iter()
        .zip(&set.sequences)
        .enumerate()
        .map(|(k, (values, s))| {
            let targets = Matrix::from_vec(s.steps, set.scaling.dims(), values).expect("rows x dims values");
            mtrnn::Sequence::new(targets, first_init + k)
        })
        .collect()
}

/// Random weights for `set` (direct learning, or the start of pre-training). The preset gives
/// the context groups and time constants; the IO group (and an S-MTRNN's variance group) has one
/// node per data channel, so that the Table 2.3 network (24 IO nodes for the ACTOROID arm's
/// channels) also learns an n-joint URDF arm's 3n + 3 channels.
pub fn fresh_model(set: &SequenceSet, config: &TrainingConfig) -> Result<TrainedModel> {
    let model = MtrnnSpec::preset(&config.preset)?.with_io(set.scaling.dims()).validate()?;
    let params = MtrnnParams::random(&model, set.sequences.len(), &config.init);
    Ok(TrainedModel { model, params, scaling: set.scaling.clone() })
}

/// Pre-trained weights with fresh initial states for the sequences of `set` (fine-tuning,
/// §2.2.2): the weights carry what babbling learned; each task sequence gets its own new
/// `Cs(0)`, drawn like a fresh network's (uniform in `±init.init_scale`, from `init.seed`).
pub fn fine_tune_start(
    pretrained: &TrainedModel,
    set: &SequenceSet,
    config: &TrainingConfig,
) -> Result<TrainedModel> {
    if pretrained.scaling != set.scaling {
        return Err(Error::data("task data", "its channel scaling differs from the pre-trained model's"));
    }
    let mut params = pretrained.params.clone();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(config.init.seed);
    let width = params.init.cols();
    params.set_initial_states(Matrix::zeros(0, width))?;
    params.append_initial_states(set.sequences.len(), config.init.init_scale, &mut rng);
    Ok(TrainedModel { model: pretrained.model.clone(), params, scaling: pretrained.scaling.clone() })
}

/// When the one training loop ([`run_loop`]) stops and how often it reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Schedule {
    /// Iterations already done (a resumed run continues the count).
    pub done: usize,
    /// Stop after this many iterations in all.
    pub max_iterations: usize,
    /// Call the loop's callback every this many iterations (counted from 0, not from `done`),
    /// and once more at `max_iterations`.
    pub every: usize,
    /// Stop as soon as an iteration's loss per scored value is below this (before the callback
    /// of that iteration); `None` never.
    pub stop_below: Option<f64>,
}

/// What the loop's callback sees every [`Schedule::every`] iterations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tick<'a> {
    /// Iterations done.
    pub iteration: usize,
    /// Loss per scored value of the last iteration (its forward pass, before its update).
    pub loss: f64,
    /// The parameters after `iteration` updates.
    pub params: &'a MtrnnParams,
}

/// How the one training loop ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ended {
    /// Iterations done in all (with [`Schedule::done`]).
    pub iterations: usize,
    /// Loss per scored value of the last iteration; `NaN` when none ran.
    pub loss: f64,
    /// Whether [`Schedule::stop_below`] was reached.
    pub reached_target: bool,
    /// Whether the callback said [`Flow::Stop`].
    pub stopped: bool,
}

/// The one training loop of babble: every MTRNN training (pre-training, fine-tuning, the
/// S-MTRNN of §2.5, chapter 3's body model and its modulation) runs through it.
///
/// It iterates `trainer` on `batch` (a forward pass, BPTT and an update, eq. 2.4-2.6) from
/// `schedule.done` up to `schedule.max_iterations`, divides each loss by `scored` (the number
/// of scored values: the loss per scored value), stops early below `schedule.stop_below`, and
/// calls `every` after each `schedule.every`-th iteration and at the cap. The callback checks
/// (a closed-loop generation run on a task), records, checkpoints, and may stop the loop; an
/// error from it stops the loop with that error. A diverging iteration is an error naming the
/// run's iteration (the parameters are the last good ones, [`Trainer::iterate`]).
pub(crate) fn run_loop(
    trainer: &mut Trainer,
    batch: &Batch,
    scored: f64,
    schedule: &Schedule,
    mut every: impl FnMut(&Tick<'_>) -> Result<Flow>,
) -> Result<Ended> {
    let mut ended =
        Ended { iterations: schedule.done, loss: f64::NAN, reached_target: false, stopped: false };
    let interval = schedule.every.max(1);
    while ended.iterations < schedule.max_iterations {
        let loss = trainer.iterate(batch).map_err(|e| shift_iteration(e, schedule.done))? / scored;
        ended.iterations += 1;
        ended.loss = loss;
        if schedule.stop_below.is_some_and(|target| loss < target) {
            ended.reached_target = true;
            break;
        }
        if ended.iterations.is_multiple_of(interval) || ended.iterations == schedule.max_iterations {
            let tick = Tick { iteration: ended.iterations, loss, params: trainer.params() };
            if every(&tick)? == Flow::Stop {
                ended.stopped = true;
                break;
            }
        }
    }
    Ok(ended)
}

/// The scored-value count of `batch` (at least 1), the divisor of [`run_loop`]'s losses.
pub(crate) fn scored_values(batch: &Batch) -> f64 {
    batch.total_weight().max(1.0)
}

/// Trains `start` on `set` (every parameter, closed loop), calling `on_log(iteration, mse)`
/// every `log_every` iterations. With `dir`, checkpoints there and resumes from its checkpoint.
pub fn train(
    start: TrainedModel,
    set: &SequenceSet,
    config: &TrainingConfig,
    dir: Option<&Path>,
    mut on_log: impl FnMut(usize, f64) -> Flow,
) -> Result<(TrainedModel, TrainingLog)> {
    config.validate("training config")?;
    if start.scaling != set.scaling {
        return Err(Error::data(
            "training data",
            "its channel scaling differs from the model's; rescale the data to the model's ranges",
        ));
    }
    let batch = Batch::new(&start.model, &nn_sequences(set, 0))?;
    let inputs = inputs_key(&start, set, config);
    let (mut current, mut log) =
        match dir.map(|d| d.join("checkpoint")).filter(|c| c.join("log.json").exists()) {
            Some(ckpt) => {
                check_checkpoint_inputs(&ckpt, &inputs)?;
                (TrainedModel::load(&ckpt)?, read_json::<TrainingLog>(&ckpt.join("log.json"))?)
            }
            None => (
                start,
                TrainingLog { iterations: 0, mse: f64::INFINITY, reached_target: false, curve: Vec::new() },
            ),
        };
    let tc = TrainConfig {
        optimiser: config.optimiser.clone(),
        input_mode: InputMode::ClosedLoop,
        trainable: Trainable::All,
        products: config.products,
    };
    let mut trainer = Trainer::new(&current.model, current.params.clone(), tc)?;
    let schedule = Schedule {
        done: log.iterations,
        max_iterations: config.max_iterations,
        every: gcd(config.log_every, config.checkpoint_every),
        stop_below: Some(config.target_mse),
    };
    let ended = run_loop(&mut trainer, &batch, scored_values(&batch), &schedule, |tick| {
        let mut flow = Flow::Continue;
        if tick.iteration % config.log_every == 0 {
            log.curve.push((tick.iteration, tick.loss));
            flow = on_log(tick.iteration, tick.loss);
        }
        if let Some(d) =
            dir.filter(|_| flow == Flow::Continue && tick.iteration % config.checkpoint_every == 0)
        {
            current.params.clone_from(tick.params);
            log.iterations = tick.iteration;
            log.mse = tick.loss;
            checkpoint(d, &current, &log, &inputs)?;
        }
        Ok(flow)
    })?;
    if ended.iterations > schedule.done {
        (log.iterations, log.mse) = (ended.iterations, ended.loss);
    }
    log.reached_target = ended.reached_target;
    log.curve.push((log.iterations, log.mse));
    current.params = trainer.into_params();
    Ok((current, log))
}

/// Greatest common divisor (the loop's report interval for two schedules).
fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a.max(1) } else { gcd(b, a % b) }
}

/// The nn error counts iterations from the trainer's start; report the run's iteration.
fn shift_iteration(e: babble_nn::Error, done: usize) -> Error {
    match e {
        babble_nn::Error::Diverged { iteration, what } => {
            Error::Nn(babble_nn::Error::Diverged { iteration: iteration + done, what })
        }
        other => Error::Nn(other),
    }
}

fn checkpoint(dir: &Path, model: &TrainedModel, log: &TrainingLog, inputs: &str) -> Result<()> {
    let ckpt = dir.join("checkpoint");
    model.save(&ckpt)?;
    write_json(&ckpt.join(INPUTS_FILE), &inputs)?;
    write_json(&ckpt.join("log.json"), log)
}

/// The checkpoint's record of what it was trained on ([`inputs_key`]).
const INPUTS_FILE: &str = "inputs.json";

/// A key of everything a checkpoint's weights depend on: the data (values and scaling), the
/// starting weights and the config fields that change the path of training. The stopping and
/// logging fields (`max_iterations`, `target_mse`, `checkpoint_every`, `log_every`) are left
/// out, so a run may be resumed with a higher cap.
fn inputs_key(start: &TrainedModel, set: &SequenceSet, config: &TrainingConfig) -> String {
    let mut h = Fnv::default();
    for s in &set.sequences {
        h.write(&(s.steps as u64).to_le_bytes());
        s.values.iter().for_each(|v| h.write(&v.to_le_bytes()));
    }
    for (_, t) in start.params.tensors() {
        h.write(&(t.len() as u64).to_le_bytes());
        t.iter().for_each(|v| h.write(&v.to_le_bytes()));
    }
    let fields = (&config.preset, &config.optimiser, &config.init, &config.products, &set.scaling);
    h.write(serde_json::to_string(&fields).unwrap_or_default().as_bytes());
    format!("{:016x}", h.0)
}

/// 64-bit FNV-1a (the hash of `reproduce::cache_key`), fed piece by piece.
#[derive(Debug)]
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Refuses a run folder `dir` whose checkpoint (if any) was trained on other data, starting
/// weights or config than these; [`train`] runs the same check before resuming. Call it before
/// writing anything into `dir`.
pub fn check_resumable(
    dir: &Path,
    start: &TrainedModel,
    set: &SequenceSet,
    config: &TrainingConfig,
) -> Result<()> {
    let ckpt = dir.join("checkpoint");
    if !ckpt.join("log.json").exists() {
        return Ok(());
    }
    check_checkpoint_inputs(&ckpt, &inputs_key(start, set, config))
}

/// Refuses to resume `ckpt` when it was trained on other data, weights or config. A
/// checkpoint written before babble kept this record is trusted.
fn check_checkpoint_inputs(ckpt: &Path, inputs: &str) -> Result<()> {
    let path = ckpt.join(INPUTS_FILE);
    if !path.exists() {
        return Ok(());
    }
    let old: String = read_json(&path)?;
    if old == inputs {
        return Ok(());
    }
    let dir = ckpt.parent().unwrap_or(ckpt);
    Err(Error::Config(ConfigError {
        origin: dir.display().to_string(),
        line: None,
        field: None,
        message: format!(
            "holds a training checkpoint of other data, starting weights or config (inputs {old}, this run {inputs}); \
             pass another --out, or delete {} to start over",
            ckpt.display()
        ),
    }))
}

/// The changes `a − b` of the weights and biases of two parameter sets of one architecture
/// (initial states left out: fine-tuning draws new ones; entries that are 0 in both, the masked
/// blocks of `W_rec`, left out too).
fn weight_changes<'a>(a: &'a MtrnnParams, b: &'a MtrnnParams) -> impl Iterator<Item = (f64, f64)> + 'a {
    a.tensors()
        .into_iter()
        .zip(b.tensors())
        .filter(|((name, _), _)| *name != "init")
        .flat_map(|((_, x), (_, y))| x.iter().zip(y.iter()))
        .filter(|(p, q)| **p != 0.0 || **q != 0.0)
        .map(|(p, q)| (p - q, *q))
}

/// `‖a − b‖ / ‖b‖` over the weights and biases of two parameter sets (initial states excluded).
pub(crate) fn relative_weight_change(a: &MtrnnParams, b: &MtrnnParams) -> f64 {
    let (diff, norm) =
        weight_changes(a, b).fold((0.0, 0.0), |(d, n), (delta, q)| (d + delta * delta, n + q * q));
    (diff / norm.max(f64::MIN_POSITIVE)).sqrt()
}

/// The share of the total absolute change `Σ|a − b|` that the largest `fraction` of the
/// weights' and biases' changes carry (at least one weight; initial states and masked zeros
/// left out, as [`relative_weight_change`]): 1 when a single weight moved, `fraction` when all
/// moved alike. NaN when nothing moved. The measure of §2.3.4.1's "excessive changes only in a
/// small number of weights" (choice: the thesis gives no measure; `fraction` 0.01 in Figure
/// 2.6's cells).
pub(crate) fn weight_change_concentration(a: &MtrnnParams, b: &MtrnnParams, fraction: f64) -> f64 {
    let mut changes: Vec<f64> = weight_changes(a, b).map(|(delta, _)| delta.abs()).collect();
    let total: f64 = changes.iter().sum();
    if changes.is_empty() || total == 0.0 {
        return f64::NAN;
    }
    changes.sort_by(|x, y| y.total_cmp(x));
    let top = ((fraction * changes.len() as f64).ceil() as usize).clamp(1, changes.len());
    changes[..top].iter().sum::<f64>() / total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{Channel, Sequence};

    fn ch2_params(seed: u64) -> MtrnnParams {
        let model = mtrnn::MtrnnSpec::preset("ch2-smtrnn").unwrap().with_io(11).validate().unwrap();
        MtrnnParams::random(&model, 2, &mtrnn::InitConfig { seed, ..mtrnn::InitConfig::default() })
    }

    #[test]
    fn relative_weight_change_leaves_out_the_initial_states() {
        let a = ch2_params(0);
        let mut b = a.clone();
        b.init.as_mut_slice().iter_mut().for_each(|v| *v += 1.0);
        assert_eq!(relative_weight_change(&b, &a), 0.0);
        b.b_out.iter_mut().for_each(|v| *v = 0.0);
        let out_sq: f64 = a.b_out.iter().map(|v| v * v).sum();
        let all_sq: f64 =
            a.tensors().iter().filter(|(n, _)| *n != "init").flat_map(|(_, t)| t.iter()).map(|v| v * v).sum();
        assert!((relative_weight_change(&b, &a) - (out_sq / all_sq).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn weight_change_concentration_is_one_for_a_single_moved_weight_and_the_fraction_for_a_uniform_move() {
        let a = ch2_params(1);
        let live = weight_changes(&a, &a).count();
        let masked = a.w_rec.as_slice().iter().filter(|v| **v == 0.0).count();
        assert!(masked > 0, "the ch2 S-MTRNN has masked blocks");
        // Initial states and masked zeros are not weights that moved.
        let mut b = a.clone();
        b.init.as_mut_slice().iter_mut().for_each(|v| *v += 1.0);
        assert!(weight_change_concentration(&b, &a, 0.01).is_nan());
        // One weight moved: it carries everything.
        b.b_rec[3] += 0.5;
        assert_eq!(weight_change_concentration(&b, &a, 0.01), 1.0);
        // Every live weight moved by the same amount: the top 1 % carry their own share.
        let mut c = a.clone();
        for (_, t) in c.tensors_mut().into_iter().filter(|(n, _)| *n != "init") {
            t.iter_mut().filter(|v| **v != 0.0).for_each(|v| *v += 0.25);
        }
        let top = (0.01 * live as f64).ceil();
        assert!((weight_change_concentration(&c, &a, 0.01) - top / live as f64).abs() < 1e-12);
        // Half the change in one weight, the rest spread: between the two.
        let mut d = c.clone();
        d.b_out[0] += 0.25 * (live as f64 - 1.0);
        let share = weight_change_concentration(&d, &a, 0.01);
        assert!(share > 0.5 && share < 0.52, "{share}");
    }

    fn sine_set() -> SequenceSet {
        let channels = (0..24).map(|i| Channel { name: format!("c{i}"), min: -1.0, max: 1.0 }).collect();
        let sequences = (0..2)
            .map(|k| {
                let values = (0..20)
                    .flat_map(|t| {
                        (0..24).map(move |i| 0.5 * ((t as f64) * 0.3 + i as f64 * 0.1 + k as f64).sin())
                    })
                    .collect();
                Sequence { values, steps: 20 }
            })
            .collect();
        SequenceSet { scaling: Scaling { channels }, sequences }
    }

    fn quick() -> TrainingConfig {
        TrainingConfig {
            max_iterations: 60,
            log_every: 10,
            checkpoint_every: 20,
            optimiser: OptimiserConfig {
                learning_rate: 1e-2,
                init_learning_rate: 1e-2,
                ..OptimiserConfig::default()
            },
            ..Default::default()
        }
    }

    #[test]
    fn training_lowers_the_error() {
        let set = sine_set();
        let start = fresh_model(&set, &quick()).unwrap();
        let (_, log) = train(start, &set, &quick(), None, |_, _| Flow::Continue).unwrap();
        assert_eq!(log.iterations, 60);
        assert!(log.curve.last().unwrap().1 < 0.5 * log.curve[0].1, "{:?}", log.curve);
    }

    #[test]
    fn resumed_training_matches_uninterrupted_training() {
        // Adam's moments are not checkpointed, so the comparison uses plain gradient descent,
        // whose state is the parameters alone.
        let config = TrainingConfig {
            optimiser: OptimiserConfig {
                method: Method::GradientDescent,
                learning_rate: 1e-3,
                init_learning_rate: 1e-3,
                clip_norm: None,
            },
            ..quick()
        };
        let set = sine_set();
        let dir = tempfile::tempdir().unwrap();
        let start = fresh_model(&set, &config).unwrap();
        let mut calls = 0;
        let stop_at_30 = |i: usize, _: f64| {
            calls += 1;
            if i >= 45 { Flow::Stop } else { Flow::Continue }
        };
        train(start.clone(), &set, &config, Some(dir.path()), stop_at_30).unwrap();
        assert!(calls > 0);
        let (resumed, log) =
            train(start.clone(), &set, &config, Some(dir.path()), |_, _| Flow::Continue).unwrap();
        let (direct, direct_log) = train(start, &set, &config, None, |_, _| Flow::Continue).unwrap();
        assert_eq!(log.iterations, direct_log.iterations);
        assert_eq!(resumed.params, direct.params);
    }

    fn loop_setup() -> (Trainer, Batch, f64) {
        let set = sine_set();
        let start = fresh_model(&set, &quick()).unwrap();
        let batch = Batch::new(&start.model, &nn_sequences(&set, 0)).unwrap();
        let tc = TrainConfig {
            optimiser: quick().optimiser,
            input_mode: InputMode::ClosedLoop,
            trainable: Trainable::All,
            products: quick().products,
        };
        let trainer = Trainer::new(&start.model, start.params.clone(), tc).unwrap();
        let scored = scored_values(&batch);
        (trainer, batch, scored)
    }

    #[test]
    fn run_loop_calls_back_every_n_iterations_from_the_resumed_count_and_at_the_cap() {
        let (mut trainer, batch, scored) = loop_setup();
        let schedule = Schedule { done: 5, max_iterations: 27, every: 10, stop_below: None };
        let mut seen = Vec::new();
        let ended = run_loop(&mut trainer, &batch, scored, &schedule, |t| {
            assert!(t.loss.is_finite() && t.loss > 0.0);
            seen.push(t.iteration);
            Ok(Flow::Continue)
        })
        .unwrap();
        assert_eq!(seen, [10, 20, 27], "multiples of `every` counted from 0, then the cap");
        assert_eq!(ended, Ended { iterations: 27, loss: ended.loss, reached_target: false, stopped: false });
    }

    #[test]
    fn run_loop_stops_when_the_callback_says_so_or_below_the_target() {
        let (mut trainer, batch, scored) = loop_setup();
        let schedule = Schedule { done: 0, max_iterations: 100, every: 4, stop_below: None };
        let ended = run_loop(&mut trainer, &batch, scored, &schedule, |t| {
            Ok(if t.iteration == 8 { Flow::Stop } else { Flow::Continue })
        })
        .unwrap();
        assert_eq!((ended.iterations, ended.stopped, ended.reached_target), (8, true, false));

        // A target above any loss stops after the first iteration, before its callback.
        let (mut trainer, batch, scored) = loop_setup();
        let schedule = Schedule { done: 0, max_iterations: 100, every: 1, stop_below: Some(1e9) };
        let mut calls = 0;
        let ended = run_loop(&mut trainer, &batch, scored, &schedule, |_| {
            calls += 1;
            Ok(Flow::Continue)
        })
        .unwrap();
        assert_eq!((ended.iterations, ended.reached_target, calls), (1, true, 0));
    }

    #[test]
    fn run_loop_passes_a_callback_error_through_and_runs_nothing_past_the_cap() {
        let (mut trainer, batch, scored) = loop_setup();
        let schedule = Schedule { done: 0, max_iterations: 10, every: 5, stop_below: None };
        let err = run_loop(&mut trainer, &batch, scored, &schedule, |_| Err(Error::data("check", "boom")));
        assert!(err.unwrap_err().to_string().contains("boom"));
        let schedule = Schedule { done: 10, max_iterations: 10, every: 5, stop_below: None };
        let ended =
            run_loop(&mut trainer, &batch, scored, &schedule, |_| panic!("no iteration is left")).unwrap();
        assert_eq!(ended.iterations, 10);
        assert!(ended.loss.is_nan());
    }

    #[test]
    fn saved_model_loads_with_its_scaling() {
        let set = sine_set();
        let m = fresh_model(&set, &quick()).unwrap();
        let dir = tempfile::tempdir().unwrap();
        m.save(dir.path()).unwrap();
        let back = TrainedModel::load(dir.path()).unwrap();
        assert_eq!(back.params, m.params);
        assert_eq!(back.scaling, m.scaling);
    }
}

#[cfg(test)]
mod config_file_tests {
    use super::TrainingConfig;

    #[test]
    fn shipped_training_toml_is_the_default_config() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/training.toml");
        let parsed: TrainingConfig = crate::config::load(std::path::Path::new(path)).unwrap();
        assert_eq!(parsed, TrainingConfig::default());
    }
}
