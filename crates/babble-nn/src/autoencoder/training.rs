//! What every autoencoder optimiser shares: the progress report and stop control, the
//! objective and its gradient on a batch of images, and the bookkeeping of work done.
//!
//! The objective is the mean per-image loss plus an L2 weight cost,
//! `f(theta) = (1/N) sum_i L(x_i, x_hat_i(theta)) + (c/2) |theta|^2`, its gradient
//! `J^T dL/dz / N + c theta` (one forward and one backward sweep). Work is counted in
//! *case-sweeps*: one forward, backward or R-forward sweep of one image through the network
//! counts 1, so optimisers can be compared "for equal passes".

use crate::matrix::{Matrix, Parallelism, lane_sum, round_into, simd};

use super::network::{self, Activations, Layout, Loss, Scalar, Scratch};

/// Gradients are computed over the images this many at a time.
pub(crate) const GRADIENT_CHUNK: usize = 1024;

/// What the progress callback wants next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Keep training.
    Continue,
    /// Stop now, keeping the current weights.
    Stop,
}

/// One progress report, sent after every optimiser iteration (HF) or report period (Adam, GD).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Progress {
    /// Iterations done (HF outer iterations, Adam steps, GD steps).
    pub iteration: usize,
    /// Training objective (mean loss per image plus weight cost) at the start of the
    /// iteration for HF and GD (full gradient batch); for Adam the mean mini-batch objective
    /// over the report period.
    pub loss: f64,
    /// Seconds since training started.
    pub elapsed_s: f64,
    /// Case-sweeps of work done so far (see module docs).
    pub case_sweeps: u64,
    /// HF damping `lambda` after the iteration (0 for first-order methods).
    pub lambda: f64,
    /// CG iterations in this HF iteration (0 for first-order methods).
    pub cg_iterations: usize,
    /// Step length accepted by the line search (HF), or the learning rate.
    pub step: f64,
    /// What the HF iteration's quadratic model predicted and what happened (`None` for
    /// first-order methods).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hf: Option<HfDiagnostics>,
}

/// The inside of one Hessian-free iteration, for finding out why training stalls.
///
/// All objective values are on the iteration's curvature mini-batch.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct HfDiagnostics {
    /// Damping `lambda` the CG solve used (before this iteration's update).
    pub lambda_used: f64,
    /// Reduction ratio `rho` of the chosen CG iterate (`-inf` when the model predicted no decrease).
    pub rho: f64,
    /// Mini-batch objective at the start of the iteration.
    pub f_before: f64,
    /// Mini-batch objective at the chosen CG iterate (before the line search).
    pub f_chosen: f64,
    /// Undamped quadratic model's change `q(p) - q(0)` at the chosen iterate (negative = decrease).
    pub model_change: f64,
    /// CG iteration of the iterate chosen by backtracking.
    pub chosen_iteration: usize,
    /// `|alpha p|` per weight layer (weights and bias together), input layer first.
    pub step_norm: Vec<f64>,
    /// `|g|` of the large-batch gradient per weight layer, input layer first.
    pub gradient_norm: Vec<f64>,
}

/// How a training run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The iteration budget was used up.
    Completed,
    /// The callback asked to stop.
    Stopped,
}

/// Summary of a finished run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TrainReport {
    /// Why training ended.
    pub outcome: Outcome,
    /// Iterations done.
    pub iterations: usize,
    /// Case-sweeps of work.
    pub case_sweeps: u64,
    /// Seconds of training.
    pub elapsed_s: f64,
    /// Every progress report, in order (the loss curve).
    pub history: Vec<Progress>,
}

impl TrainReport {
    /// The report of a run that ended with `outcome` after `iterations`, timed from `start`.
    pub(crate) fn finish(
        outcome: Outcome,
        iterations: usize,
        case_sweeps: u64,
        start: std::time::Instant,
        history: Vec<Progress>,
    ) -> Self {
        Self { outcome, iterations, case_sweeps, elapsed_s: start.elapsed().as_secs_f64(), history }
    }
}

/// The number type of an optimiser's forward, backward and Gauss-Newton passes. Parameters,
/// gradients, CG vectors and losses are `f64` either way; only the passes over the images (their
/// matrix products and element-wise work, most of a Hessian-free iteration) run in this type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// `f32` passes: faer's products run at about twice the `f64` rate (AVX-512: 16 lanes, not
    /// 8); the first 12 HF iterations on the 7,680 tabletop images took 19.2 s against 33.6 s
    /// in `f64` (`docs/results.md`). The thesis does not say; Martens (2010) trained his
    /// autoencoders in single precision on a GPU. Default.
    #[default]
    F32,
    /// `f64` passes, as the gradient checks use.
    F64,
}

/// Copies the listed rows of `images` into `out` (row-major), rounded to `S`.
pub(crate) fn gather_rows<S: Scalar>(images: &Matrix, rows: &[usize], out: &mut Vec<S>) {
    out.clear();
    for &r in rows {
        out.extend(images.row(r).iter().map(|&x| S::from_f64(x)));
    }
}

/// Buffers reused by objective and gradient evaluations, computing in `S`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Evaluator<S = f64> {
    pub acts: Activations<S>,
    pub scratch: Scratch<S>,
    pub delta: Vec<S>,
    /// The parameters of the last evaluation, rounded to `S`.
    pub theta: Vec<S>,
    grad_chunk: Vec<S>,
    rows: Vec<S>,
}

impl<S: Scalar> Evaluator<S> {
    /// Objective and gradient over `rows` of `images` (all rows when `None`), in chunks.
    /// Returns the objective; writes the gradient. Counts 2 case-sweeps per image.
    #[allow(clippy::too_many_arguments)]
    pub fn gradient(
        &mut self,
        layout: &Layout,
        theta: &[f64],
        loss: Loss,
        weight_cost: f64,
        images: &Matrix,
        rows: Option<&[usize]>,
        grad: &mut [f64],
        par: Parallelism,
    ) -> f64 {
        let all: Vec<usize>;
        let rows = match rows {
            Some(r) => r,
            None => {
                all = (0..images.rows()).collect();
                &all
            }
        };
        round_into(theta, &mut self.theta);
        grad.fill(0.0);
        self.grad_chunk.resize(layout.len(), S::ZERO);
        let mut total = 0.0;
        for chunk in rows.chunks(GRADIENT_CHUNK) {
            gather_rows(images, chunk, &mut self.rows);
            network::forward(layout, &self.theta, &self.rows, chunk.len(), &mut self.acts, par);
            total += network::batch_loss(loss, &self.acts, &self.rows) * chunk.len() as f64;
            network::output_error(loss, &self.acts, &self.rows, &mut self.delta);
            network::backward(
                layout,
                &self.theta,
                &self.acts,
                &mut self.delta,
                &mut self.grad_chunk,
                None,
                &mut self.scratch,
                par,
            );
            let w = chunk.len() as f64 / rows.len() as f64;
            grad.iter_mut().zip(&self.grad_chunk).for_each(|(g, c)| *g += w * c.to_f64());
        }
        grad.iter_mut().zip(theta).for_each(|(g, t)| *g += weight_cost * t);
        total / rows.len().max(1) as f64 + weight_cost_value(theta, weight_cost)
    }

    /// Objective on the batch `input` (`batch` cases), leaving its activations in `self.acts`
    /// and `theta` rounded in `self.theta`. Counts 1 case-sweep per image.
    #[allow(clippy::too_many_arguments)]
    pub fn objective(
        &mut self,
        layout: &Layout,
        theta: &[f64],
        loss: Loss,
        weight_cost: f64,
        input: &[S],
        batch: usize,
        par: Parallelism,
    ) -> f64 {
        round_into(theta, &mut self.theta);
        network::forward(layout, &self.theta, input, batch, &mut self.acts, par);
        network::batch_loss(loss, &self.acts, input) + weight_cost_value(theta, weight_cost)
    }
}

/// `(c/2) |theta|^2`.
pub(crate) fn weight_cost_value(theta: &[f64], c: f64) -> f64 {
    if c == 0.0 { 0.0 } else { 0.5 * c * theta.iter().map(|t| t * t).sum::<f64>() }
}

/// Whether every entry is finite.
pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `a . b`.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    simd(
        #[inline(always)]
        || {
            lane_sum(
                a.len().min(b.len()),
                #[inline(always)]
                |i| a[i] * b[i],
            )
        },
    )
}

/// `y += alpha x`.
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    simd(
        #[inline(always)]
        || y.iter_mut().zip(x).for_each(|(y, x)| *y += alpha * x),
    );
}

/// The thread budget for `threads` (1 or less: sequential).
pub(crate) fn parallelism(threads: usize) -> Parallelism {
    if threads <= 1 { Parallelism::Sequential } else { Parallelism::Threads(threads) }
}
