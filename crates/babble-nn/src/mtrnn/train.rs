//! The training loop: one [`Trainer::iterate`] is a forward pass, BPTT, masking of frozen
//! parameters, optional clipping and one optimiser update (eq. 2.5 for the weights, eq. 2.6
//! for the initial states, each with its own learning rate).
//!
//! Divergence: a non-finite loss or gradient stops the iteration before any update; a
//! non-finite parameter after an update restores the parameters from before it. Either way
//! the error names the iteration and the parameters stay the last good ones.
//!
//! Fine-tuning from pre-trained weights on new sequences: add initial states with
//! [`MtrnnParams::append_initial_states`] (or replace them with
//! [`MtrnnParams::set_initial_states`]) and start a new `Trainer` with the same weights.

use serde::{Deserialize, Serialize};

use super::bptt::backward;
use super::data::{Batch, InputMode};
use super::forward::{Products, Workspace, forward};
use super::params::{MtrnnParams, TrainMask, Trainable};
use super::spec::MtrnnModel;
use crate::error::{Error, Result};
use crate::optim::{Optimiser, OptimiserConfig, Rate, Tensor, clip_global_norm};

/// Everything a training run needs besides the data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Optimiser and learning rates.
    pub optimiser: OptimiserConfig,
    /// What enters the IO nodes during training. Default closed loop (eq. 2.3).
    pub input_mode: InputMode,
    /// Which parameters change. Default all.
    pub trainable: Trainable,
    /// Precision of the batched products ([`Products`]). Default `f32`: about 1.5 times
    /// faster on `ch2` at 150 x 30, the gradient the same to single precision.
    pub products: Products,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            optimiser: OptimiserConfig::default(),
            input_mode: InputMode::ClosedLoop,
            trainable: Trainable::All,
            products: Products::training_default(),
        }
    }
}

/// A network being trained: model, parameters, optimiser state and reusable buffers.
#[derive(Clone, Debug)]
pub struct Trainer {
    model: MtrnnModel,
    params: MtrnnParams,
    backup: MtrnnParams,
    grad: MtrnnParams,
    optimiser: Optimiser,
    mask: TrainMask,
    mode: InputMode,
    ws: Workspace,
    iteration: usize,
}

impl Trainer {
    /// Checks the config and parameter shapes and sets up the buffers.
    pub fn new(model: &MtrnnModel, params: MtrnnParams, config: TrainConfig) -> Result<Self> {
        params.check(model)?;
        config.input_mode.ratios(model.n_io())?;
        let mask = TrainMask::new(model, &config.trainable)?;
        Ok(Self {
            model: model.clone(),
            backup: params.clone(),
            grad: params.zeros_like(),
            params,
            optimiser: Optimiser::new(config.optimiser)?,
            mask,
            mode: config.input_mode,
            ws: Workspace::with_products(config.products),
            iteration: 0,
        })
    }

    /// One iteration over the whole batch; returns the loss before the update.
    pub fn iterate(&mut self, batch: &Batch) -> Result<f64> {
        let loss = forward(&self.model, &self.params, batch, &self.mode, &mut self.ws)?;
        self.check_finite(loss.is_finite(), "loss")?;
        backward(&self.model, &self.params, batch, &mut self.ws, &mut self.grad);
        self.mask.apply(&mut self.grad);
        if let Some(c) = self.optimiser.config().clip_norm {
            let mut g = self.grad.tensors_mut().map(|(_, t)| t);
            clip_global_norm(&mut g, c);
        }
        let finite = self.grad.is_finite();
        self.check_finite(finite, "gradient")?;
        copy_params(&mut self.backup, &self.params);
        self.update();
        if !self.params.is_finite() {
            copy_params(&mut self.params, &self.backup);
            return Err(Error::Diverged { iteration: self.iteration, what: "parameters".into() });
        }
        self.iteration += 1;
        Ok(loss)
    }

    fn check_finite(&self, ok: bool, what: &str) -> Result<()> {
        if ok { Ok(()) } else { Err(Error::Diverged { iteration: self.iteration, what: what.into() }) }
    }

    fn update(&mut self) {
        let grads = self.grad.tensors();
        let mut tensors: Vec<Tensor<'_>> = self
            .params
            .tensors_mut()
            .into_iter()
            .zip(grads)
            .map(|((name, values), (_, grad))| {
                let rate = if name == "init" { Rate::InitialStates } else { Rate::Weights };
                Tensor { values, grad, rate }
            })
            .collect();
        self.optimiser.step(&mut tensors);
    }

    /// The loss of the current parameters on `batch`, without updating (uses the training
    /// input mode).
    pub fn loss(&mut self, batch: &Batch) -> Result<f64> {
        forward(&self.model, &self.params, batch, &self.mode, &mut self.ws)
    }

    /// Per-sequence losses of the last forward pass ([`Trainer::iterate`] or
    /// [`Trainer::loss`]).
    pub fn sequence_losses(&self) -> &[f64] {
        self.ws.sequence_losses()
    }

    /// The current parameters.
    pub fn params(&self) -> &MtrnnParams {
        &self.params
    }

    /// The current parameters, consuming the trainer.
    pub fn into_params(self) -> MtrnnParams {
        self.params
    }

    /// The gradient of the last iteration (after masking and clipping).
    pub fn gradient(&self) -> &MtrnnParams {
        &self.grad
    }

    /// Number of successful iterations.
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// The model.
    pub fn model(&self) -> &MtrnnModel {
        &self.model
    }
}

/// `dst = src` without reallocating when the shapes agree (every iteration keeps a backup).
fn copy_params(dst: &mut MtrnnParams, src: &MtrnnParams) {
    let same = dst.tensors().iter().zip(src.tensors()).all(|((_, d), (_, s))| d.len() == s.len())
        && dst.w_rec.shape() == src.w_rec.shape()
        && dst.w_out.shape() == src.w_out.shape()
        && dst.init.shape() == src.init.shape();
    if !same {
        dst.clone_from(src);
        return;
    }
    for ((_, d), (_, s)) in dst.tensors_mut().into_iter().zip(src.tensors()) {
        d.copy_from_slice(s);
    }
}
