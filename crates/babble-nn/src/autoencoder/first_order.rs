//! First-order training of the autoencoder: Adam (Kingma & Ba 2015), the baseline against
//! which Hessian-free is compared, and full-batch gradient descent for "equal passes" tests.
//!
//! Adam, on the mini-batch gradient `g_t` of the objective of [`super::training`], is the one
//! optimiser of [`crate::optim`] (its update rule is written there), on one flat tensor.
//!
//! Gradient descent: `theta_t = theta_{t-1} - eta g_t` on the full batch.
//!
//! The thesis trains only with Hessian-free; Adam is the comparison the issue asks for, so its
//! defaults are Kingma & Ba's, not thesis values.

#![allow(clippy::neg_cmp_op_on_partial_ord, reason = "`!(x > 0.0)` deliberately rejects NaN too")]

use std::time::Instant;

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::Autoencoder;
use super::network::Scalar;
use super::training::{
    Control, Evaluator, Outcome, Precision, Progress, TrainReport, all_finite, parallelism,
};
use crate::matrix::Matrix;
use crate::optim::{Method, Optimiser, OptimiserConfig, Rate, Tensor};
use crate::{Error, Result};

/// Settings of mini-batch first-order training (Adam by default).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdamParams {
    /// Step size `eta`. Default 1e-3 (Kingma & Ba 2015).
    pub learning_rate: f64,
    /// The update rule: [`Method::ADAM`] by default (Kingma & Ba's 0.9, 0.999, 1e-8, written
    /// once in `babble_nn::optim`); momentum and plain gradient descent are accepted too.
    pub method: Method,
    /// Images per mini-batch. Default 100.
    pub batch_size: usize,
    /// Passes over the data. Default 100.
    pub epochs: usize,
    /// L2 weight cost `c`. Default 2e-5 (as for HF, so the objectives match).
    pub weight_cost: f64,
    /// Steps between progress reports. Default 50.
    pub report_every: usize,
    /// Threads for the products. Default 2.
    pub threads: usize,
    /// Number type of the passes over the images. Default [`Precision::F32`] (as for HF, so
    /// the two compare at equal precision).
    pub precision: Precision,
    /// Seed of the mini-batch order. Default 7.
    pub seed: u64,
}

impl Default for AdamParams {
    fn default() -> Self {
        Self {
            learning_rate: 1e-3,
            method: Method::ADAM,
            batch_size: 100,
            epochs: 100,
            weight_cost: 2e-5,
            report_every: 50,
            threads: 2,
            precision: Precision::F32,
            seed: 7,
        }
    }
}

impl AdamParams {
    /// Checks the settings, the update rule's through [`OptimiserConfig::check`].
    pub fn check(&self) -> Result<()> {
        let bad = |field: &str, reason: String| Err(Error::InvalidParameter { field: field.into(), reason });
        if !(self.learning_rate > 0.0) {
            return bad("learning_rate", format!("must be > 0, got {}", self.learning_rate));
        }
        if self.batch_size == 0 || self.report_every == 0 {
            return bad(
                "batch_size",
                format!("batch_size {} and report_every {} must be >= 1", self.batch_size, self.report_every),
            );
        }
        self.optimiser_config().check()
    }

    /// The optimiser these settings run: one tensor, all at `learning_rate`.
    fn optimiser_config(&self) -> OptimiserConfig {
        OptimiserConfig {
            method: self.method.clone(),
            learning_rate: self.learning_rate,
            init_learning_rate: 0.0,
            clip_norm: None,
        }
    }
}

/// Trains `model` on `images` with Adam. Progress is reported every `report_every` steps with
/// the mean mini-batch objective since the last report. Divergence restores the weights of the
/// last finite step and returns [`Error::Diverged`].
pub fn train_adam(
    model: &mut Autoencoder,
    images: &Matrix,
    params: &AdamParams,
    callback: impl FnMut(&Progress, &Autoencoder) -> Control,
) -> Result<TrainReport> {
    params.check()?;
    super::check_images(images, model.config().pixels(), "training images")?;
    match params.precision {
        Precision::F32 => adam_in::<f32>(model, images, params, callback),
        Precision::F64 => adam_in::<f64>(model, images, params, callback),
    }
}

/// [`train_adam`] with the passes over the images in `S`.
fn adam_in<S: Scalar>(
    model: &mut Autoencoder,
    images: &Matrix,
    params: &AdamParams,
    mut callback: impl FnMut(&Progress, &Autoencoder) -> Control,
) -> Result<TrainReport> {
    let start = Instant::now();
    let (layout, loss, par) = (model.layout().clone(), model.config().loss, parallelism(params.threads));
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let mut order: Vec<usize> = (0..images.rows()).collect();
    let (mut optimiser, mut eval) = (Optimiser::new(params.optimiser_config())?, Evaluator::<S>::default());
    let mut grad = vec![0.0; layout.len()];
    let mut last_good = model.parameters().to_vec();
    let (mut history, mut sweeps, mut step, mut period_loss, mut period_steps) =
        (Vec::new(), 0_u64, 0, 0.0, 0);
    for _ in 0..params.epochs {
        order.shuffle(&mut rng);
        for batch in order.chunks(params.batch_size) {
            let f = eval.gradient(
                &layout,
                model.parameters(),
                loss,
                params.weight_cost,
                images,
                Some(batch),
                &mut grad,
                par,
            );
            sweeps += 2 * batch.len() as u64;
            if !f.is_finite() || !all_finite(&grad) {
                model.parameters_mut().copy_from_slice(&last_good);
                return Err(Error::Diverged {
                    iteration: step,
                    what: if f.is_finite() { "gradient" } else { "objective" }.into(),
                });
            }
            last_good.copy_from_slice(model.parameters());
            optimiser.step(&mut [Tensor {
                values: model.parameters_mut(),
                grad: &grad,
                rate: Rate::Weights,
            }]);
            (step, period_loss, period_steps) = (step + 1, period_loss + f, period_steps + 1);
            if step % params.report_every == 0 {
                let progress = Progress {
                    iteration: step,
                    loss: period_loss / period_steps as f64,
                    elapsed_s: start.elapsed().as_secs_f64(),
                    case_sweeps: sweeps,
                    lambda: 0.0,
                    cg_iterations: 0,
                    step: params.learning_rate,
                    hf: None,
                };
                (period_loss, period_steps) = (0.0, 0);
                history.push(progress.clone());
                if callback(&progress, model) == Control::Stop {
                    return Ok(TrainReport::finish(Outcome::Stopped, step, sweeps, start, history));
                }
            }
        }
    }
    Ok(TrainReport::finish(Outcome::Completed, step, sweeps, start, history))
}

/// Full-batch gradient descent with a fixed step `learning_rate`, stopped once `max_sweeps`
/// case-sweeps of work are spent (each step costs 2 per image). Reports every step.
pub fn train_gradient_descent(
    model: &mut Autoencoder,
    images: &Matrix,
    learning_rate: f64,
    weight_cost: f64,
    max_sweeps: u64,
    mut callback: impl FnMut(&Progress, &Autoencoder) -> Control,
) -> Result<TrainReport> {
    super::check_images(images, model.config().pixels(), "training images")?;
    if !(learning_rate > 0.0) {
        return Err(Error::InvalidParameter {
            field: "learning_rate".into(),
            reason: format!("must be > 0, got {learning_rate}"),
        });
    }
    let start = Instant::now();
    let (layout, loss) = (model.layout().clone(), model.config().loss);
    let mut eval = Evaluator::<f64>::default();
    let mut grad = vec![0.0; layout.len()];
    let (mut history, mut sweeps, mut step) = (Vec::new(), 0_u64, 0);
    let cost = 2 * images.rows() as u64;
    let mut last_good = model.parameters().to_vec();
    while sweeps + cost <= max_sweeps {
        let f = eval.gradient(
            &layout,
            model.parameters(),
            loss,
            weight_cost,
            images,
            None,
            &mut grad,
            parallelism(1),
        );
        if !f.is_finite() || !all_finite(&grad) {
            model.parameters_mut().copy_from_slice(&last_good);
            return Err(Error::Diverged { iteration: step, what: "objective".into() });
        }
        last_good.copy_from_slice(model.parameters());
        super::training::axpy(-learning_rate, &grad, model.parameters_mut());
        (sweeps, step) = (sweeps + cost, step + 1);
        let progress = Progress {
            iteration: step,
            loss: f,
            elapsed_s: start.elapsed().as_secs_f64(),
            case_sweeps: sweeps,
            lambda: 0.0,
            cg_iterations: 0,
            step: learning_rate,
            hf: None,
        };
        history.push(progress.clone());
        if callback(&progress, model) == Control::Stop {
            return Ok(TrainReport::finish(Outcome::Stopped, step, sweeps, start, history));
        }
    }
    Ok(TrainReport::finish(Outcome::Completed, step, sweeps, start, history))
}
