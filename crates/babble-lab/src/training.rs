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
    /// sequence uses a larger rate (`experiments::fig2_6::FINE_TUNE_ALPHA`). `configs/training.toml`.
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

/// Random weights for `set` (direct learning, or the start of pre-training).
pub fn fresh_model(set: &SequenceSet, config: &TrainingConfig) -> Result<TrainedModel> {
    let model = MtrnnSpec::preset(&config.preset)?.validate()?;
    if model.n_io() != set.scaling.dims() {
        return Err(Error::data(
            "training data",
            format!(
                "preset `{}` has {} IO nodes but the data has {} channels",
                config.preset,
                model.n_io(),
                set.scaling.dims()
            ),
        ));
    }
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
    let scored = batch.total_weight().max(1.0);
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
    while log.iterations < config.max_iterations {
        let mse = trainer.iterate(&batch).map_err(|e| shift_iteration(e, log.iterations))? / scored;
        log.iterations += 1;
        log.mse = mse;
        if mse < config.target_mse {
            log.reached_target = true;
            break;
        }
        if log.iterations % config.log_every == 0 {
            log.curve.push((log.iterations, mse));
            if on_log(log.iterations, mse) == Flow::Stop {
                break;
            }
        }
        if let Some(d) = dir.filter(|_| log.iterations % config.checkpoint_every == 0) {
            current.params.clone_from(trainer.params());
            checkpoint(d, &current, &log, &inputs)?;
        }
    }
    log.curve.push((log.iterations, log.mse));
    current.params = trainer.into_params();
    Ok((current, log))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{Channel, Sequence};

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
