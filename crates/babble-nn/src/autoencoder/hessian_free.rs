//! Hessian-free training of the autoencoder (Martens 2010 \[100\], thesis §3.2.1.1).
//!
//! Each outer iteration minimises the local quadratic model of eq. 3.2,
//!
//! ```text
//! q(p) = f(theta) + g^T p + 1/2 p^T B p,      B = G + (c + lambda) I          (eq. 3.2, 3.3)
//! ```
//!
//! where `G = J^T H_L J` is the Gauss-Newton matrix on a curvature mini-batch (products by the
//! R-operator, [`super::network::gauss_newton_product`]), `c` the weight cost and `lambda` the
//! Levenberg-Marquardt damping; `g` is the gradient on a large (by default the full) batch. The
//! thesis writes `B = H + lambda I`; like Martens we use the Gauss-Newton `G` for `H` (positive
//! semi-definite, so CG is well defined).
//!
//! The steps, following Martens (2010) §4 and Martens & Sutskever (2012) §8.7:
//! 1. **Preconditioned CG** on `B p = -g` with `M = (diag(F) + lambda)^0.75`, `F` the empirical
//!    Fisher diagonal `(1/n) sum_i grad_i^2` on the mini-batch (the scale of `G`), warm-started
//!    at `0.95 p_prev`, stopped by Martens' relative-progress rule: at iteration `i`, with
//!    `k = max(10, 0.1 i)`, stop once `phi_i < 0` and `(phi_i - phi_{i-k}) / phi_i < k eps`.
//! 2. **CG backtracking**: iterates saved at `ceil(1.3^j)` are tried from the last backwards
//!    while the mini-batch objective keeps falling.
//! 3. **Damping**: `rho = (f(theta+p) - f(theta)) / (q(p) - q(0))` with the *undamped* model
//!    (`lambda = 0`: the model of `f` itself, damping being the trust-region penalty);
//!    `lambda *= 3/2` when `rho < 1/4`, `lambda *= 2/3` when `rho > 3/4` (Martens), or
//!    Nielsen's continuous rule ([`DampingRule`]).
//! 4. **Line search**: Armijo backtracking `alpha <- 0.8 alpha` until
//!    `f(theta + alpha p) <= f(theta) + 0.01 alpha g^T p`; no acceptable `alpha`: no step.
//!
//! Objective values in steps 2-4 are taken on the curvature mini-batch, and so is the gradient
//! in `rho`'s model decrease and in the Armijo condition (it comes free with the Fisher
//! diagonal): both sides of each comparison then see the same data. (With the large-batch
//! gradient there, mini-batch noise made `rho` look poor and kept `lambda` needlessly high.)
//!
//! **What the diagnostics show** ([`HfDiagnostics`] in every [`Progress`]; `metrics.jsonl` of
//! `babble features train`). On the Table 3.1 net and the 7,680 I/T tabletop images the
//! objective falls in ~10 iterations from ~930 to the mean-image plateau (~60.7 per image,
//! reconstruction MSE 0.0065) with `rho` ~ 1 at every `lambda` from 10 down to ~0.04. On the
//! plateau the Gauss-Newton model stops predicting the objective once `lambda` is below ~0.05:
//! the model promises a fall of 0.5-3 and the mini-batch objective rises by 0.2-5 (`rho` -0.2
//! to -9) although CG, the gradients and `G` pass their checks. The failing steps are largest
//! in the encoder layers, where `|p_l| / |g_l|` ~ `1 / lambda`. This fits the picture that
//! while the decoder puts out the mean image whatever the code, `J` and so `G` are ~0 for the
//! encoder, and the curvature that bounds a useful encoder step lies in the coupling terms
//! that Gauss-Newton drops. The Martens rule then needs
//! ~12 iterations of `x 3/2` to bring `lambda` back to ~5, where `rho` turns positive and the
//! loss leaves the plateau (MSE 0.0060 after 150 s, curvature batch 256). Nielsen's rule
//! climbs faster but first drops `lambda` to 1e-3 on the way down, where each CG solve runs
//! 100-160 iterations for nothing, and ends level (0.0060). The uniform `lambda` is the
//! limit: on the plateau only a gradient-descent-like step of length `|g| / lambda` is safe.

#![allow(clippy::neg_cmp_op_on_partial_ord, reason = "`!(x > 0.0)` deliberately rejects NaN too")]

use std::time::Instant;

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::Autoencoder;
use super::network::{self, Layout, Loss, Scalar};
use super::training::{
    Control, Evaluator, HfDiagnostics, Outcome, Precision, Progress, TrainReport, all_finite, axpy, dot,
    gather_rows, parallelism,
};
use crate::matrix::{Matrix, Parallelism, lane_sum, round_into, simd};
use crate::{Error, Result};

/// Settings of Hessian-free training.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HfParams {
    /// Outer (Newton) iterations. Default 200 (not given in the thesis).
    pub max_iterations: usize,
    /// Initial damping `lambda` of eq. 3.3 (the thesis gives none). Default 1: with this
    /// objective (mean per image, summed over pixels) it reached loss 73.5 after 600 s on the
    /// Table 3.1 net and 7,680 synthetic images, against 96.6 when starting from 45
    /// (`benches/autoencoder_train.rs`, `HF_LAMBDA0`).
    pub initial_lambda: f64,
    /// How `lambda` follows the reduction ratio `rho`. Default [`DampingRule::Martens`].
    pub damping_rule: DampingRule,
    /// Factor on `lambda` when `rho < 1/4` (Martens rule). Default 3/2 (Martens 2010 §4.1).
    pub lambda_increase: f64,
    /// Factor on `lambda` when `rho > 3/4` (Martens rule). Default 2/3 (Martens 2010 §4.1).
    pub lambda_decrease: f64,
    /// L2 weight cost `c`. Default 2e-5 (Martens 2010 §5).
    pub weight_cost: f64,
    /// Images for the gradient each iteration; 0 = all. Default 0 (full batch).
    pub gradient_batch: usize,
    /// Images for the curvature (Gauss-Newton) mini-batch. Default 256, a thirtieth of Table
    /// 3.1's 7,680 (Martens used a tenth to a fifth): the path of the loss per iteration is the
    /// same as with 768 but iterations cost half, and on the mean-image plateau the number of
    /// iterations is what counts (7,680 I/T images, 150 s: 23 iterations and MSE 0.0060 with
    /// 256 against 12 and 0.0065 with 768).
    pub curvature_batch: usize,
    /// Largest number of CG iterations per outer iteration. Default 250 (Martens 2010).
    pub max_cg_iterations: usize,
    /// Fewest CG iterations before the stopping rule applies. Default 10.
    pub min_cg_iterations: usize,
    /// `eps` of Martens' CG stopping rule. Default 5e-4 (Martens 2010 §4.4).
    pub cg_tolerance: f64,
    /// Warm-start decay `zeta` on the previous CG solution. Default 0.95 (Martens 2010 §4.5).
    pub warm_start_decay: f64,
    /// Exponent `xi` of the diagonal preconditioner. Default 0.75 (Martens 2010 §4.7).
    pub preconditioner_exponent: f64,
    /// Ratio of the geometric schedule of saved CG iterates. Default 1.3 (Martens 2010 §4.6).
    pub backtrack_ratio: f64,
    /// Armijo constant of the line search. Default 0.01 (Martens & Sutskever 2012).
    pub armijo: f64,
    /// Shrink factor of the line search. Default 0.8 (Martens & Sutskever 2012).
    pub line_search_shrink: f64,
    /// Most line-search trials before the step is dropped. Default 40.
    pub line_search_trials: usize,
    /// Threads for the large products. Default 2 (the machine's cores).
    pub threads: usize,
    /// Number type of the passes over the images. Default [`Precision::F32`].
    pub precision: Precision,
    /// Seed of the mini-batch order. Default 7.
    pub seed: u64,
}

impl Default for HfParams {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            initial_lambda: 1.0,
            damping_rule: DampingRule::Martens,
            lambda_increase: 1.5,
            lambda_decrease: 2.0 / 3.0,
            weight_cost: 2e-5,
            gradient_batch: 0,
            curvature_batch: 256,
            max_cg_iterations: 250,
            min_cg_iterations: 10,
            cg_tolerance: 5e-4,
            warm_start_decay: 0.95,
            preconditioner_exponent: 0.75,
            backtrack_ratio: 1.3,
            armijo: 0.01,
            line_search_shrink: 0.8,
            line_search_trials: 40,
            threads: 2,
            precision: Precision::F32,
            seed: 7,
        }
    }
}

impl HfParams {
    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        let bad = |field: &str, reason: String| Err(Error::InvalidParameter { field: field.into(), reason });
        if !(self.initial_lambda > 0.0) {
            return bad("initial_lambda", format!("must be > 0, got {}", self.initial_lambda));
        }
        if !(self.lambda_increase > 1.0 && self.lambda_decrease > 0.0 && self.lambda_decrease < 1.0) {
            return bad(
                "lambda_increase",
                format!(
                    "need increase > 1 and 0 < decrease < 1, got {} and {}",
                    self.lambda_increase, self.lambda_decrease
                ),
            );
        }
        if !(self.weight_cost >= 0.0) {
            return bad("weight_cost", format!("must be >= 0, got {}", self.weight_cost));
        }
        if self.curvature_batch == 0 || self.max_cg_iterations == 0 {
            return bad(
                "curvature_batch",
                format!(
                    "curvature_batch {} and max_cg_iterations {} must be >= 1",
                    self.curvature_batch, self.max_cg_iterations
                ),
            );
        }
        if !(self.backtrack_ratio > 1.0 && self.line_search_shrink > 0.0 && self.line_search_shrink < 1.0) {
            return bad(
                "backtrack_ratio",
                format!(
                    "need ratio > 1 and 0 < shrink < 1, got {} and {}",
                    self.backtrack_ratio, self.line_search_shrink
                ),
            );
        }
        Ok(())
    }
}

/// Which Levenberg-Marquardt rule moves `lambda` after each iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingRule {
    /// Martens (2010) §4.1: `lambda *= 3/2` when `rho < 1/4`, `lambda *= 2/3` when `rho > 3/4`.
    #[default]
    Martens,
    /// Nielsen (1999; Madsen, Nielsen & Tingleff 2004, eq. 2.21): when `rho > 0`,
    /// `lambda *= max(1/3, 1 - (2 rho - 1)^3)` and `nu = 2`; otherwise `lambda *= nu`, `nu *= 2`.
    /// It moves `lambda` by up to 3x down and by doubling factors up, so a run that meets a
    /// region where the Gauss-Newton model fails (the mean-image plateau of the autoencoder)
    /// reaches a working `lambda` in a few iterations instead of a dozen.
    Nielsen,
}

/// Levenberg-Marquardt adjustment of `lambda` from the reduction ratio `rho`: the model is
/// trusted more when it predicted the decrease well.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Damping {
    /// Current `lambda`.
    pub lambda: f64,
    /// The rule.
    pub rule: DampingRule,
    /// Factor when `rho < 1/4` (Martens rule).
    pub increase: f64,
    /// Factor when `rho > 3/4` (Martens rule).
    pub decrease: f64,
    /// Nielsen's growth factor `nu` of the next failure (starts at 2).
    pub nu: f64,
}

impl Damping {
    /// Damping with the rule and factors of `params`.
    pub fn new(params: &HfParams) -> Self {
        Self {
            lambda: params.initial_lambda,
            rule: params.damping_rule,
            increase: params.lambda_increase,
            decrease: params.lambda_decrease,
            nu: 2.0,
        }
    }

    /// Updates `lambda` for the reduction ratio `rho` (a non-finite `rho` counts as bad).
    pub fn update(&mut self, rho: f64) {
        match self.rule {
            DampingRule::Martens => self.martens_update(rho),
            DampingRule::Nielsen => self.nielsen_update(rho),
        }
    }

    fn martens_update(&mut self, rho: f64) {
        if !(rho >= 0.25) {
            self.lambda *= self.increase;
        } else if rho > 0.75 {
            self.lambda *= self.decrease;
        }
    }

    fn nielsen_update(&mut self, rho: f64) {
        if rho > 0.0 && rho.is_finite() {
            self.lambda *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
            self.nu = 2.0;
        } else {
            self.lambda *= self.nu;
            self.nu *= 2.0;
        }
    }
}

/// Reduction ratio `(f(theta+p) - f(theta)) / (q(p) - q(0))`; a model that predicts no decrease
/// gives `-inf` (treated as a failed step).
pub fn reduction_ratio(f_new: f64, f_old: f64, model_decrease: f64) -> f64 {
    if model_decrease < 0.0 { (f_new - f_old) / model_decrease } else { f64::NEG_INFINITY }
}

/// Settings of one CG solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CgSettings {
    /// Most iterations.
    pub max_iterations: usize,
    /// Fewest iterations before the relative-progress rule may stop.
    pub min_iterations: usize,
    /// `eps` of the rule.
    pub tolerance: f64,
    /// Ratio of the geometric save schedule (iterates `ceil(ratio^j)` are kept).
    pub save_ratio: f64,
}

/// A saved CG iterate: the iteration, the point and `phi` there.
#[derive(Clone, Debug, PartialEq)]
pub struct CgIterate {
    /// CG iteration that produced it.
    pub iteration: usize,
    /// The point `x`.
    pub x: Vec<f64>,
    /// `phi(x) = 1/2 x^T A x - b^T x`.
    pub phi: f64,
}

/// Result of [`conjugate_gradient`].
#[derive(Clone, Debug, PartialEq)]
pub struct CgResult {
    /// Saved iterates on the geometric schedule, the final one last.
    pub saved: Vec<CgIterate>,
    /// Iterations run.
    pub iterations: usize,
}

impl CgResult {
    /// The final iterate.
    pub fn last(&self) -> Option<&CgIterate> {
        self.saved.last()
    }
}

/// Preconditioned conjugate gradient on `A x = b` (`A` symmetric positive definite, applied by
/// `apply(v, out)`), from `x0`, with the diagonal preconditioner `m` (`M^-1 r = r / m`).
///
/// Minimises `phi(x) = 1/2 x^T A x - b^T x`, tracked as `phi = -1/2 x^T (b + r)` with the
/// residual `r = b - A x`. Stops at `max_iterations`, on Martens' relative-progress rule, once
/// `r^T M^-1 r` has fallen by 1e-28 (converged to rounding), or on non-positive curvature
/// `p^T A p <= 0`.
pub fn conjugate_gradient(
    mut apply: impl FnMut(&[f64], &mut [f64]),
    b: &[f64],
    x0: &[f64],
    m: &[f64],
    settings: &CgSettings,
) -> CgResult {
    let n = b.len();
    let mut x = x0.to_vec();
    let mut ap = vec![0.0; n];
    apply(&x, &mut ap);
    let mut r: Vec<f64> = b.iter().zip(&ap).map(|(b, a)| b - a).collect();
    let mut y: Vec<f64> = r.iter().zip(m).map(|(r, m)| r / m).collect();
    let mut p = y.clone();
    let mut ry = dot(&r, &y);
    let converged = ry * 1e-28;
    let mut phis = Vec::with_capacity(settings.max_iterations);
    let mut saved = Vec::new();
    let mut next_save = 1.0_f64;
    let mut i = 0;
    while i < settings.max_iterations {
        apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if !(pap > 0.0) || ry <= converged {
            break;
        }
        let alpha = ry / pap;
        let (phi, ry_new) = cg_update(alpha, &p, &ap, b, m, (&mut x, &mut r, &mut y));
        i += 1;
        phis.push(phi);
        if i as f64 >= next_save.ceil() {
            saved.push(CgIterate { iteration: i, x: x.clone(), phi });
            while next_save.ceil() <= i as f64 {
                next_save *= settings.save_ratio;
            }
        }
        if martens_stop(&phis, settings) {
            break;
        }
        let beta = ry_new / ry;
        ry = ry_new;
        simd(
            #[inline(always)]
            || p.iter_mut().zip(&y).for_each(|(p, y)| *p = y + beta * *p),
        );
    }
    if saved.last().is_none_or(|s| s.iteration != i) {
        let phi = phis.last().copied().unwrap_or_else(|| phi_of(&x, b, &r));
        saved.push(CgIterate { iteration: i, x, phi });
    }
    CgResult { saved, iterations: i }
}

/// One CG step in a single pass over the vectors (they are parameter-sized, ~1e6 entries, so
/// the pass is limited by memory, not arithmetic): `x += alpha p`, `r -= alpha A p`,
/// `y = r / m`; returns `phi = -1/2 x^T (b + r)` and `r^T y` at the new point.
fn cg_update(
    alpha: f64,
    p: &[f64],
    ap: &[f64],
    b: &[f64],
    m: &[f64],
    (x, r, y): (&mut [f64], &mut [f64], &mut [f64]),
) -> (f64, f64) {
    let n = x.len();
    assert!(p.len() == n && ap.len() == n && b.len() == n && m.len() == n && r.len() == n && y.len() == n);
    let (mut phi, mut ry) = ([0.0; 8], [0.0; 8]);
    simd(
        #[inline(always)]
        || {
            let mut step = |i: usize, k: usize| {
                let xi = x[i] + alpha * p[i];
                let ri = r[i] - alpha * ap[i];
                let yi = ri / m[i];
                (x[i], r[i], y[i]) = (xi, ri, yi);
                phi[k] += xi * (b[i] + ri);
                ry[k] += ri * yi;
            };
            let whole = n - n % 8;
            for i0 in (0..whole).step_by(8) {
                for k in 0..8 {
                    step(i0 + k, k);
                }
            }
            for (k, i) in (whole..n).enumerate() {
                step(i, k);
            }
        },
    );
    (-0.5 * phi.iter().sum::<f64>(), ry.iter().sum())
}

/// `phi = -1/2 x^T (b + r)`.
fn phi_of(x: &[f64], b: &[f64], r: &[f64]) -> f64 {
    let n = x.len().min(b.len()).min(r.len());
    -0.5 * simd(
        #[inline(always)]
        || {
            lane_sum(
                n,
                #[inline(always)]
                |i| x[i] * (b[i] + r[i]),
            )
        },
    )
}

/// Martens' rule: with `k = max(10, 0.1 i)`, stop when `phi_i < 0` and
/// `(phi_i - phi_{i-k}) / phi_i < k eps` (`phis[j]` is `phi` after iteration `j + 1`).
fn martens_stop(phis: &[f64], s: &CgSettings) -> bool {
    let i = phis.len();
    let k = ((0.1 * i as f64).ceil() as usize).max(10);
    if i < s.min_iterations || i <= k {
        return false;
    }
    let (now, before) = (phis[i - 1], phis[i - 1 - k]);
    now < 0.0 && (now - before) / now < k as f64 * s.tolerance
}

/// Hessian-free state carried between outer iterations (the mutable half of training).
#[derive(Clone, Debug)]
struct HfState {
    damping: Damping,
    warm_start: Vec<f64>,
    order: Vec<usize>,
    cursor: usize,
    rng: ChaCha8Rng,
}

impl HfState {
    fn new(params: &HfParams, n_params: usize, n_images: usize) -> Self {
        Self {
            damping: Damping::new(params),
            warm_start: vec![0.0; n_params],
            order: (0..n_images).collect(),
            cursor: n_images,
            rng: ChaCha8Rng::seed_from_u64(params.seed),
        }
    }

    /// The next `size` image indices of a seeded permutation, reshuffled every epoch.
    fn next_batch(&mut self, size: usize) -> Vec<usize> {
        let size = size.min(self.order.len());
        if self.cursor + size > self.order.len() {
            self.order.shuffle(&mut self.rng);
            self.cursor = 0;
        }
        let batch = self.order[self.cursor..self.cursor + size].to_vec();
        self.cursor += size;
        batch
    }
}

/// Everything one outer iteration needs about the model and its curvature mini-batch.
struct Problem<'a, S> {
    layout: &'a Layout,
    loss: Loss,
    weight_cost: f64,
    par: Parallelism,
    batch: Vec<S>,
    batch_len: usize,
}

impl<S: Scalar> Problem<'_, S> {
    fn objective(&self, eval: &mut Evaluator<S>, theta: &[f64], sweeps: &mut u64) -> f64 {
        *sweeps += self.batch_len as u64;
        eval.objective(self.layout, theta, self.loss, self.weight_cost, &self.batch, self.batch_len, self.par)
    }
}

/// What one outer iteration did.
#[derive(Clone, Debug)]
struct StepReport {
    cg_iterations: usize,
    alpha: f64,
    diagnostics: HfDiagnostics,
}

/// `|v_l|` of each weight layer's part (weights and bias) of a flat parameter-sized vector.
pub(crate) fn layer_norms(layout: &Layout, v: &[f64]) -> Vec<f64> {
    (0..layout.layers())
        .map(|l| {
            let (w, b) = layout.layer(v, l);
            (dot(w, w) + dot(b, b)).sqrt()
        })
        .collect()
}

/// Trains `model` on `images` (one image per row) by Hessian-free optimisation.
///
/// `callback` sees every [`Progress`] and the model after each iteration (e.g. to checkpoint it)
/// and may stop training. If the objective or gradient becomes non-finite, the weights of the
/// last good iteration are restored and [`Error::Diverged`] is returned.
pub fn train(
    model: &mut Autoencoder,
    images: &Matrix,
    params: &HfParams,
    callback: impl FnMut(&Progress, &Autoencoder) -> Control,
) -> Result<TrainReport> {
    params.check()?;
    super::check_images(images, model.config().pixels(), "training images")?;
    match params.precision {
        Precision::F32 => train_in::<f32>(model, images, params, callback),
        Precision::F64 => train_in::<f64>(model, images, params, callback),
    }
}

/// [`train`] with the passes over the images in `S`.
fn train_in<S: Scalar>(
    model: &mut Autoencoder,
    images: &Matrix,
    params: &HfParams,
    mut callback: impl FnMut(&Progress, &Autoencoder) -> Control,
) -> Result<TrainReport> {
    let start = Instant::now();
    let (layout, loss) = (model.layout().clone(), model.config().loss);
    let par = parallelism(params.threads);
    let mut state = HfState::new(params, layout.len(), images.rows());
    let mut eval = Evaluator::<S>::default();
    let mut grad = vec![0.0; layout.len()];
    let mut history = Vec::new();
    let mut sweeps = 0_u64;
    let mut outcome = Outcome::Completed;
    let mut iteration = 0;
    let mut last_good = model.parameters().to_vec();
    while iteration < params.max_iterations {
        let grad_rows = (params.gradient_batch > 0 && params.gradient_batch < images.rows())
            .then(|| state.next_batch(params.gradient_batch));
        let n_grad = grad_rows.as_ref().map_or(images.rows(), Vec::len);
        let f0 = eval.gradient(
            &layout,
            model.parameters(),
            loss,
            params.weight_cost,
            images,
            grad_rows.as_deref(),
            &mut grad,
            par,
        );
        sweeps += 2 * n_grad as u64;
        if !f0.is_finite() || !all_finite(&grad) {
            model.parameters_mut().copy_from_slice(&last_good);
            let what = if f0.is_finite() { "gradient" } else { "objective" };
            return Err(Error::Diverged { iteration, what: what.into() });
        }
        last_good.copy_from_slice(model.parameters());
        let mut problem = Problem {
            layout: &layout,
            loss,
            weight_cost: params.weight_cost,
            par,
            batch: Vec::new(),
            batch_len: 0,
        };
        let rows = state.next_batch(params.curvature_batch);
        gather_rows(images, &rows, &mut problem.batch);
        problem.batch_len = rows.len();
        let step =
            outer_step(model.parameters_mut(), &problem, &grad, params, &mut state, &mut eval, &mut sweeps);
        iteration += 1;
        let progress = Progress {
            iteration,
            loss: f0,
            elapsed_s: start.elapsed().as_secs_f64(),
            case_sweeps: sweeps,
            lambda: state.damping.lambda,
            cg_iterations: step.cg_iterations,
            step: step.alpha,
            hf: Some(step.diagnostics),
        };
        history.push(progress.clone());
        if callback(&progress, model) == Control::Stop {
            outcome = Outcome::Stopped;
            break;
        }
    }
    Ok(TrainReport::finish(outcome, iteration, sweeps, start, history))
}

/// One outer iteration: CG on the damped model, backtracking, damping update, line search and
/// the update of `theta` (left unchanged when no finite decrease is found).
fn outer_step<S: Scalar>(
    theta: &mut [f64],
    problem: &Problem<'_, S>,
    grad: &[f64],
    params: &HfParams,
    state: &mut HfState,
    eval: &mut Evaluator<S>,
    sweeps: &mut u64,
) -> StepReport {
    let f_old = problem.objective(eval, theta, sweeps);
    let (precond, grad_mb) =
        preconditioner(problem, theta, eval, state.damping.lambda, params.preconditioner_exponent, sweeps);
    let lambda = state.damping.lambda;
    let x0: Vec<f64> = state.warm_start.iter().map(|p| params.warm_start_decay * p).collect();
    let b: Vec<f64> = grad.iter().map(|g| -g).collect();
    let settings = CgSettings {
        max_iterations: params.max_cg_iterations,
        min_iterations: params.min_cg_iterations,
        tolerance: params.cg_tolerance,
        save_ratio: params.backtrack_ratio,
    };
    let (mut rz, mut v_s, mut out_s) = (Vec::new(), Vec::new(), vec![S::ZERO; theta.len()]);
    let mut products = 0_u64;
    // The objective at `theta` just above left the mini-batch's activations and `theta` in `S`.
    let (acts, scratch, theta_s) = (&eval.acts, &mut eval.scratch, &eval.theta);
    let apply = |v: &[f64], out: &mut [f64]| {
        round_into(v, &mut v_s);
        network::gauss_newton_product(
            problem.layout,
            theta_s,
            problem.loss,
            acts,
            &v_s,
            &mut out_s,
            &mut rz,
            scratch,
            problem.par,
        );
        let d = problem.weight_cost + lambda;
        simd(
            #[inline(always)]
            || out.iter_mut().zip(&out_s).zip(v).for_each(|((o, g), v)| *o = g.to_f64() + d * v),
        );
        products += 1;
    };
    let cg = conjugate_gradient(apply, &b, &x0, &precond, &settings);
    *sweeps += 2 * products * problem.batch_len as u64;
    let mut diagnostics = HfDiagnostics {
        lambda_used: lambda,
        rho: f64::NEG_INFINITY,
        f_before: f_old,
        f_chosen: f_old,
        model_change: 0.0,
        chosen_iteration: 0,
        step_norm: vec![0.0; problem.layout.layers()],
        gradient_norm: layer_norms(problem.layout, grad),
    };
    let Some(last) = cg.last() else {
        return StepReport { cg_iterations: 0, alpha: 0.0, diagnostics };
    };
    state.warm_start.clone_from(&last.x);
    let (chosen, f_new) = backtrack(&cg.saved, theta, problem, eval, sweeps);
    let model_decrease = minibatch_model_decrease(chosen, grad, &grad_mb, lambda);
    let rho = reduction_ratio(f_new, f_old, model_decrease);
    state.damping.update(rho);
    let alpha = line_search(theta, &chosen.x, &grad_mb, f_old, f_new, problem, params, eval, sweeps);
    if alpha > 0.0 {
        axpy(alpha, &chosen.x, theta);
    }
    let step_norm = layer_norms(problem.layout, &chosen.x).iter().map(|n| alpha * n).collect();
    diagnostics = HfDiagnostics {
        rho,
        f_chosen: f_new,
        model_change: model_decrease,
        chosen_iteration: chosen.iteration,
        step_norm,
        ..diagnostics
    };
    StepReport { cg_iterations: cg.iterations, alpha, diagnostics }
}

/// `q(p) - q(0)` of the undamped model with the mini-batch gradient: `g_mb^T p + 1/2 p^T (G + c) p`,
/// the curvature term taken from CG's `phi = g^T p + 1/2 p^T (G + c + lambda) p`.
fn minibatch_model_decrease(chosen: &CgIterate, grad: &[f64], grad_mb: &[f64], lambda: f64) -> f64 {
    let p = &chosen.x;
    let curvature = chosen.phi - dot(grad, p) - 0.5 * lambda * dot(p, p);
    dot(grad_mb, p) + curvature
}

/// Martens' preconditioner `(diag(F) + lambda)^xi` from the empirical Fisher diagonal on the
/// mini-batch (forward activations must be those of the mini-batch at `theta`), and the
/// mini-batch gradient of the objective computed on the way.
fn preconditioner<S: Scalar>(
    problem: &Problem<'_, S>,
    theta: &[f64],
    eval: &mut Evaluator<S>,
    lambda: f64,
    xi: f64,
    sweeps: &mut u64,
) -> (Vec<f64>, Vec<f64>) {
    let mut diag = vec![S::ZERO; theta.len()];
    let mut grad_s = vec![S::ZERO; theta.len()];
    network::output_error(problem.loss, &eval.acts, &problem.batch, &mut eval.delta);
    network::backward(
        problem.layout,
        &eval.theta,
        &eval.acts,
        &mut eval.delta,
        &mut grad_s,
        Some(&mut diag),
        &mut eval.scratch,
        problem.par,
    );
    *sweeps += problem.batch_len as u64;
    let mut grad: Vec<f64> = grad_s.iter().map(|g| g.to_f64()).collect();
    axpy(problem.weight_cost, theta, &mut grad);
    (diag.iter().map(|d| (d.to_f64() + lambda).powf(xi)).collect(), grad)
}

/// Tries the saved CG iterates from the last backwards while the objective keeps falling;
/// returns the chosen one and its objective.
fn backtrack<'c, S: Scalar>(
    saved: &'c [CgIterate],
    theta: &[f64],
    problem: &Problem<'_, S>,
    eval: &mut Evaluator<S>,
    sweeps: &mut u64,
) -> (&'c CgIterate, f64) {
    let mut trial = theta.to_vec();
    let mut value_at = |x: &[f64], eval: &mut Evaluator<S>, sweeps: &mut u64| {
        trial.iter_mut().zip(theta).zip(x).for_each(|((t, th), x)| *t = th + x);
        finite_or_inf(problem.objective(eval, &trial, sweeps))
    };
    let last = saved.len() - 1;
    let (mut best, mut f_best) = (last, value_at(&saved[last].x, eval, sweeps));
    for j in (0..last).rev() {
        let f = value_at(&saved[j].x, eval, sweeps);
        if f >= f_best {
            break;
        }
        (best, f_best) = (j, f);
    }
    (&saved[best], f_best)
}

/// Armijo backtracking on `alpha`; 0 when no trial satisfies the condition.
#[allow(clippy::too_many_arguments)]
fn line_search<S: Scalar>(
    theta: &[f64],
    p: &[f64],
    grad: &[f64],
    f_old: f64,
    f_full_step: f64,
    problem: &Problem<'_, S>,
    params: &HfParams,
    eval: &mut Evaluator<S>,
    sweeps: &mut u64,
) -> f64 {
    let slope = dot(grad, p);
    if !(slope < 0.0) {
        return 0.0;
    }
    let mut alpha = 1.0;
    let mut f = f_full_step;
    let mut trial = theta.to_vec();
    for _ in 0..params.line_search_trials {
        if f <= f_old + params.armijo * alpha * slope {
            return alpha;
        }
        alpha *= params.line_search_shrink;
        trial.iter_mut().zip(theta).zip(p).for_each(|((t, th), p)| *t = th + alpha * p);
        f = finite_or_inf(problem.objective(eval, &trial, sweeps));
    }
    0.0
}

/// `x`, or `+inf` when `x` is not finite (a non-finite trial never wins a comparison).
fn finite_or_inf(x: f64) -> f64 {
    if x.is_finite() { x } else { f64::INFINITY }
}
