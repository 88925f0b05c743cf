//! The forward pass: one batched step per time step, states kept in a reusable [`Workspace`].
//!
//! With `z(t) = [x(t), C(t)]` the `batch x n_in` layer input, one step is (eq. 2.1, 2.9)
//!
//! ```text
//! a(t)   = z(t-1) W_rec^T + b_rec                       (one gemm)
//! u(t)   = (1 - 1/tau) ⊙ u(t-1) + (1/tau) ⊙ a(t)        (integrating rows)
//! C(t)   = act(u(t)),  C_PB(t) = C_PB(t-1)              (eq. 2.10; PB: infinite tau)
//! MTRNN:   y(t) = sigmoid(u_IO(t))                      (eq. 2.2)
//! S-MTRNN: o(t) = C(t) W_out^T + b_out,  y = tanh(o_IO),  v = v_min + exp(o_V)   (2.11, 2.12)
//! x(t)   = r ⊙ T(t) + (1 - r) ⊙ y(t)                    (eq. 2.3 and the input modes)
//! ```
//!
//! and the step's error is eq. 2.4, `sum_i w_i (y_i(t) - T_i(t))^2`, or for the S-MTRNN the
//! negative of eq. 2.16 (read as a sum of logs: the printed products are a typo),
//! `sum_i w_i [ln(2 pi v_i) / 2 + (T_i - y_i)^2 / (2 v_i)]`.

use serde::{Deserialize, Serialize};

use super::data::{Batch, InputMode};
use super::params::MtrnnParams;
use super::spec::{Activation, MtrnnModel};
use crate::error::{Error, Result};
use crate::math;
use crate::matrix::{
    Op, Parallelism, Real, gemm, gemm_strided, pad_rows, padded_len, round_into, round_slice, vecmat_padded,
};

/// The floating-point type of the matrix products of a batched pass.
///
/// With [`Products::F32`] the three products of a batched MTRNN iteration whose nodes share
/// one activation (every preset but `ch3-pb` and the S-MTRNN), `a(t) = z(t-1) W_rec^T`,
/// `dz(t-1) = da(t) W_rec` and `dW_rec = sum_t da(t)^T z(t-1)`, take their operands rounded
/// to `f32` and return `f32` results, which the `f64` passes read: the states `u`, `z`, the
/// deltas carried through time, the loss and the parameters stay `f64`. faer's AVX-512 kernel
/// does 16 `f32` multiply-adds an instruction against 8 `f64`, so the products, ~70 % of an
/// iteration of `ch2` at 150 sequences x 30 steps, take about half the time (`babble bench
/// mtrnn --products f32|f64`, `docs/results.md`). The price is rounding: each product carries
/// a relative error of about `2^-24 sqrt(k)` for `k` terms, so every gradient tensor agrees
/// with the `f64` one to ~2e-7 of its largest entry and the loss to ~2e-9 (test
/// `f32_products_give_the_f64_gradient_to_single_precision`): noise far below a training
/// step. The parameters are updated in `f64` and rounded afresh each iteration, so updates
/// smaller than an `f32` ulp still accumulate. The thesis does not say what precision it
/// trained in. Single-sequence passes (one-row vector-matrix products) stay `f64` under
/// [`Products::F32`] and run in `f32` only under [`Products::F32Single`] (opt-in: every
/// single-sequence result on record was made in `f64`); the per-group passes of the other
/// networks stay `f64` whatever this says, and so does every gradient check.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Products {
    /// `f32` operands and results in batched passes, for speed ([`super::TrainConfig`]'s
    /// default); a single sequence's passes stay `f64`.
    F32,
    /// [`Products::F32`] in single-sequence passes too: `a(t) = W_rec z(t-1)` and
    /// `dz(t-1) = da(t) W_rec` as `f32` vector-matrix products on `W_rec` rounded once a pass
    /// (twice the lanes of an `f64` register), and `dW_rec` as one `f32` gemm over the steps.
    /// The fine-tunings of chapter 2 (one sequence of 979 or 1339 steps) are the users
    /// (choice, opt-in: `babble bench mtrnn --batch 1 --products f32-single` against `f64`
    /// gives the speed, `docs/results.md`).
    #[serde(rename = "f32-single")]
    F32Single,
    /// `f64` throughout (a [`Workspace::new`]'s choice, and the gradient checks').
    #[default]
    F64,
}

impl Products {
    /// The training default, [`Products::F32`]: the default of [`super::TrainConfig`],
    /// [`super::InferenceConfig`] and the lab's training settings.
    pub fn training_default() -> Self {
        Products::F32
    }
}

impl std::fmt::Display for Products {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Products::F32 => "f32",
            Products::F32Single => "f32-single",
            Products::F64 => "f64",
        })
    }
}

impl std::str::FromStr for Products {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "f32" => Ok(Products::F32),
            "f32-single" => Ok(Products::F32Single),
            "f64" => Ok(Products::F64),
            other => Err(format!("unknown products precision `{other}` (expected f32, f32-single or f64)")),
        }
    }
}

/// Forward (and backward) buffers, reused across iterations; sized on demand.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    /// The precision asked for the products ([`Products`]).
    pub(crate) products: Products,
    /// Whether the last [`forward`] ran its products in `f32` ([`Products::F32`] on a fused
    /// batch of more than one sequence, [`Products::F32Single`] on any fused batch);
    /// [`super::backward`] follows it.
    pub(crate) f32_pass: bool,
    /// `f32` pass: `W_rec` rounded, `n_rec x n_in`; of a single sequence, padded as
    /// `w_padded` (`W_rec^T` in the forward pass, `W_rec` in BPTT).
    pub(crate) w32: Vec<f32>,
    /// `f32` pass of a single sequence: the padded row of `a(t)` (forward) or `dz(t-1)` (BPTT).
    pub(crate) row32: Vec<f32>,
    /// `f32` pass: `z(t)` rounded, `steps * batch * n_in`.
    pub(crate) z32: Vec<f32>,
    /// `f32` pass: `a(t) = z(t-1) W_rec^T`, `batch * n_rec`.
    pub(crate) a32: Vec<f32>,
    /// `f32` pass: `dE/da(t)` rounded, in place of `da`.
    pub(crate) da32: Vec<f32>,
    /// `f32` pass: `dE/dz(t)` from the product, `batch * n_in`.
    pub(crate) dz32: Vec<f32>,
    /// `f32` pass: `dW_rec` from the product, `n_rec x n_in`.
    pub(crate) g32: Vec<f32>,
    pub(crate) steps: usize,
    pub(crate) batch: usize,
    /// `z(t) = [x(t), C(t)]`, `steps * batch * n_in`.
    pub(crate) z: Vec<f64>,
    /// `y(t)`, `steps * batch * n_io` (row 0 unused).
    pub(crate) y: Vec<f64>,
    /// `v(t)` (S-MTRNN), `steps * batch * n_io`.
    pub(crate) v: Vec<f64>,
    /// Current internal state `u(t)`, `batch * n_rec`.
    pub(crate) u: Vec<f64>,
    /// Scratch `a(t)`, `batch * n_rec`.
    pub(crate) a: Vec<f64>,
    /// Scratch `o(t)`, `batch * n_out`.
    pub(crate) o: Vec<f64>,
    /// Per-sequence loss of the last forward pass.
    pub(crate) loss_seq: Vec<f64>,
    /// Teacher ratios `r` of the last forward pass.
    pub(crate) ratios: Vec<f64>,
    /// Backward: `dE/da(t)` for `t = 1..steps`, block `t - 1` (empty in an `f32` pass: `da32`).
    pub(crate) da: Vec<f64>,
    /// Backward: `dE/do(t)` (S-MTRNN), block `t - 1`.
    pub(crate) dout: Vec<f64>,
    /// Backward: carried `(1 - 1/tau) ⊙ dE/du(t+1)`.
    pub(crate) du: Vec<f64>,
    /// Backward: `dE/dz(t)`.
    pub(crate) dz: Vec<f64>,
    /// Backward: accumulated `dE/dC_PB` over the sequence.
    pub(crate) dpb: Vec<f64>,
    /// Backward: `dE/db_rec = sum_t sum_b da(t)`, summed by the fused pass as it goes.
    pub(crate) db: Vec<f64>,
    /// `1 - 1/tau` of every integrating node, repeated for each sequence (`batch * n_rec`), so
    /// that the element-wise passes run over the whole batch as one flat, vectorised loop.
    pub(crate) leak_tiled: Vec<f64>,
    /// `1/tau` repeated the same way.
    pub(crate) inv_tau_tiled: Vec<f64>,
    /// `b_rec` repeated the same way (set by each [`forward`] of a fused network).
    pub(crate) bias_tiled: Vec<f64>,
    /// MTRNN: the first inputs `x(0)` of the last batch (`batch * n_io`) and their
    /// `u_IO(0) = act^-1(x(0))`, recomputed only when `x(0)` changes (training repeats a batch).
    pub(crate) x0_seen: Vec<f64>,
    /// See `x0_seen`.
    pub(crate) u0_io: Vec<f64>,
    /// Single-sequence products: a weight matrix with zero-padded rows in the panel layout of
    /// [`crate::matrix::pad_rows`], `W_rec^T` in the forward pass and `W_rec` in BPTT.
    pub(crate) w_padded: Vec<f64>,
    /// Single-sequence products: the padded output row.
    pub(crate) row_padded: Vec<f64>,
    /// Single-sequence S-MTRNN products: `W_out^T` padded in the forward pass, `W_out` in BPTT.
    pub(crate) w_out_padded: Vec<f64>,
    /// Single-sequence S-MTRNN products: the padded row of `o(t)` (forward) or `dE/dC(t)` (BPTT).
    pub(crate) out_row_padded: Vec<f64>,
}

impl Workspace {
    /// An empty workspace whose passes are `f64` throughout; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty workspace whose products run in `products` (see [`Products`]: a single
    /// sequence stays `f64` unless it is [`Products::F32Single`]).
    pub fn with_products(products: Products) -> Self {
        Self { products, ..Self::default() }
    }

    /// The precision asked for the products.
    pub fn products(&self) -> Products {
        self.products
    }

    pub(crate) fn resize(&mut self, model: &MtrnnModel, steps: usize, batch: usize) {
        self.steps = steps;
        self.batch = batch;
        let sb = steps * batch;
        let (n_in, n_io, n_rec, n_out) = (model.n_in(), model.n_io(), model.n_rec(), model.n_out());
        let steps1 = steps.saturating_sub(1) * batch;
        for (buf, len) in [
            (&mut self.z, sb * n_in),
            (&mut self.y, sb * n_io),
            (&mut self.v, if n_out > 0 { sb * n_io } else { 0 }),
            (&mut self.u, batch * n_rec),
            (&mut self.a, batch * n_rec),
            (&mut self.o, batch * n_out),
            (&mut self.loss_seq, batch),
            (&mut self.da, if self.f32_pass { 0 } else { steps1 * n_rec }),
            (&mut self.dout, steps1 * n_out),
            (&mut self.du, batch * n_rec),
            (&mut self.dz, batch * n_in),
            (&mut self.dpb, batch * model.n_ctx()),
            (&mut self.db, n_rec),
        ] {
            buf.resize(len, 0.0);
        }
        let f32_len = |len: usize| if self.f32_pass { len } else { 0 };
        for (buf, len) in [
            (&mut self.z32, f32_len(sb * n_in)),
            (&mut self.a32, f32_len(batch * n_rec)),
            (&mut self.da32, f32_len(steps1 * n_rec)),
            (&mut self.dz32, f32_len(batch * n_in)),
        ] {
            buf.resize(len, 0.0);
        }
        tile(&model.leak, batch, &mut self.leak_tiled);
        tile(&model.inv_tau, batch, &mut self.inv_tau_tiled);
    }

    /// `y(t)` of sequence `b` after a forward pass (`t >= 1`).
    pub fn output(&self, n_io: usize, t: usize, b: usize) -> &[f64] {
        let at = (t * self.batch + b) * n_io;
        &self.y[at..at + n_io]
    }

    /// `[x(t), C(t)]` of sequence `b` after a forward pass.
    pub fn layer_input(&self, n_in: usize, t: usize, b: usize) -> &[f64] {
        let at = (t * self.batch + b) * n_in;
        &self.z[at..at + n_in]
    }

    /// Per-sequence losses of the last forward pass.
    pub fn sequence_losses(&self) -> &[f64] {
        &self.loss_seq
    }
}

/// `out = row` repeated `times` times.
fn tile(row: &[f64], times: usize, out: &mut Vec<f64>) {
    out.clear();
    for _ in 0..times {
        out.extend_from_slice(row);
    }
}

/// The activation shared by every node of an MTRNN whose integrating layer covers its whole
/// input in the same order (no PB nodes, so `n_in == n_rec` and row `j` of `u` is column `j`
/// of `z`), or `None`. Such a network (every preset but `ch3-pb` and the S-MTRNN) takes the
/// fused passes: `[y(t), C(t)] = act(u(t))` in one flat loop over the batch.
pub(crate) fn uniform_activation(model: &MtrnnModel) -> Option<Activation> {
    let act = model.io_activation();
    let n_io = model.n_io();
    let same = |c: &super::spec::ContextGroup| {
        c.activation == act && c.rec == Some(n_io + c.ctx.start..n_io + c.ctx.end)
    };
    (model.is_mtrnn() && model.n_in() == model.n_rec() && model.contexts().iter().all(same)).then_some(act)
}

pub(crate) use crate::matrix::simd;

/// Sets `z(0)` and `u(0)` of one sequence from its first input `x0` and its learned initial
/// internal states `init_row` (see the module docs of [`super::params`]).
pub(crate) fn initial_state(
    model: &MtrnnModel,
    x0: &[f64],
    init_row: &[f64],
    z0: &mut [f64],
    u0: &mut [f64],
) {
    let n_io = model.n_io();
    z0[..n_io].copy_from_slice(x0);
    if model.is_mtrnn() {
        let act = model.io_activation();
        u0[..n_io].iter_mut().zip(x0).for_each(|(u, &x)| *u = act.inverse(x));
    }
    context_initial_state(model, init_row, z0, u0);
}

/// The context part of [`initial_state`]: `C(0)` into `z0` and the contexts' `u(0)` into `u0`.
fn context_initial_state(model: &MtrnnModel, init_row: &[f64], z0: &mut [f64], u0: &mut [f64]) {
    let n_io = model.n_io();
    for c in model.contexts() {
        let (zc, act) = (&mut z0[n_io + c.ctx.start..n_io + c.ctx.end], c.activation);
        match &c.init {
            Some(r) => zc.iter_mut().zip(&init_row[r.clone()]).for_each(|(z, &u)| *z = act.apply(u)),
            None => zc.fill(act.apply(0.0)),
        }
        if let Some(rec) = &c.rec {
            match &c.init {
                Some(r) => u0[rec.clone()].copy_from_slice(&init_row[r.clone()]),
                None => u0[rec.clone()].fill(0.0),
            }
        }
    }
}

/// `a = z W^T + bias` for `batch` rows (`z` is `batch x n_in`, `W` is `n_out x n_in`).
fn affine(a: &mut [f64], z: &[f64], w: &crate::matrix::Matrix, bias: &[f64], batch: usize) {
    let (n_out, n_in) = w.shape();
    for row in a.chunks_exact_mut(n_out) {
        row.copy_from_slice(bias);
    }
    gemm(
        a,
        batch,
        n_out,
        1.0,
        (z, batch, n_in, Op::N),
        (w.as_slice(), n_out, n_in, Op::T),
        1.0,
        Parallelism::Sequential,
    );
}

/// One forward step for the whole batch: from `z_prev = z(t-1)` and `u = u(t-1)` computes
/// `u(t)`, the contexts `C(t)` (into the context part of `z_next`), `y(t)` and `v(t)`.
/// The input part of `z_next` is left for [`feed_input`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn forward_step(
    model: &MtrnnModel,
    params: &MtrnnParams,
    z_prev: &[f64],
    z_next: &mut [f64],
    u: &mut [f64],
    scratch: (&mut [f64], &mut [f64]),
    y: &mut [f64],
    v: &mut [f64],
    batch: usize,
) {
    let (a, o) = scratch;
    affine(a, z_prev, &params.w_rec, &params.b_rec, batch);
    simd(
        #[inline(always)]
        || {
            integrate(model, u, a);
            activate_contexts(model, z_prev, z_next, u, batch);
            if model.is_mtrnn() {
                io_outputs(model, u, y, batch);
            }
        },
    );
    if !model.is_mtrnn() {
        read_out(model, params, z_next, o, y, v, batch);
    }
}

/// `u = (1 - 1/tau) u + (1/tau) a`, row by row (eq. 2.1).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn integrate(model: &MtrnnModel, u: &mut [f64], a: &[f64]) {
    let n = model.n_rec();
    let (leak, inv_tau) = (&model.leak[..n], &model.inv_tau[..n]);
    for r in 0..u.len() / n {
        let (ur, ar) = (&mut u[r * n..(r + 1) * n], &a[r * n..(r + 1) * n]);
        for j in 0..n {
            ur[j] = leak[j] * ur[j] + inv_tau[j] * ar[j];
        }
    }
}

/// `C(t) = act(u(t))` per context group; PB copies its constant value forward.
#[inline(always)]
fn activate_contexts(model: &MtrnnModel, z_prev: &[f64], z_next: &mut [f64], u: &[f64], batch: usize) {
    let (n_in, n_io, n_rec) = (model.n_in(), model.n_io(), model.n_rec());
    for b in 0..batch {
        let (zp, zn, ub) = (
            &z_prev[b * n_in..(b + 1) * n_in],
            &mut z_next[b * n_in..(b + 1) * n_in],
            &u[b * n_rec..(b + 1) * n_rec],
        );
        for c in model.contexts() {
            let cols = n_io + c.ctx.start..n_io + c.ctx.end;
            match &c.rec {
                Some(rec) => c.activation.apply_slice_fma(&ub[rec.clone()], &mut zn[cols]),
                None => zn[cols.clone()].copy_from_slice(&zp[cols]),
            }
        }
    }
}

/// MTRNN outputs `y = act(u_IO)` (eq. 2.2); the IO rows come first in the integrating layer.
#[inline(always)]
fn io_outputs(model: &MtrnnModel, u: &[f64], y: &mut [f64], batch: usize) {
    let (n_io, n_rec, act) = (model.n_io(), model.n_rec(), model.io_activation());
    for b in 0..batch {
        act.apply_slice_fma(&u[b * n_rec..b * n_rec + n_io], &mut y[b * n_io..(b + 1) * n_io]);
    }
}

/// S-MTRNN read-out `o = C(t) W_out^T + b_out`, `y = tanh(o_IO)`, `v = v_min + exp(o_V)`.
#[allow(clippy::too_many_arguments)]
fn read_out(
    model: &MtrnnModel,
    params: &MtrnnParams,
    z_next: &[f64],
    o: &mut [f64],
    y: &mut [f64],
    v: &mut [f64],
    batch: usize,
) {
    let (n_in, n_io, n_ctx, n_out) = (model.n_in(), model.n_io(), model.n_ctx(), model.n_out());
    for row in o.chunks_exact_mut(n_out) {
        row.copy_from_slice(&params.b_out);
    }
    let lhs = (&z_next[n_io..], batch, n_ctx, n_in, Op::N);
    let rhs = (params.w_out.as_slice(), n_out, n_ctx, n_ctx, Op::T);
    gemm_strided(o, batch, n_out, n_out, 1.0, lhs, rhs, 1.0, Parallelism::Sequential);
    simd(
        #[inline(always)]
        || {
            for b in 0..batch {
                let (yb, vb) = (&mut y[b * n_io..(b + 1) * n_io], &mut v[b * n_io..(b + 1) * n_io]);
                smtrnn_outputs(model, &o[b * n_out..(b + 1) * n_out], yb, vb);
            }
        },
    );
}

/// One sequence's S-MTRNN outputs from its read-out row `o`: `y = act(o_IO)`,
/// `v = v_min + exp(o_V)` (eq. 2.11, 2.12).
#[inline(always)]
fn smtrnn_outputs(model: &MtrnnModel, o: &[f64], y: &mut [f64], v: &mut [f64]) {
    let n_io = model.n_io();
    model.io_activation().apply_slice_fma(&o[..n_io], y);
    Activation::Exp.apply_slice_fma(&o[n_io..], v);
    let floor = model.spec().variance_floor;
    v.iter_mut().for_each(|v| *v += floor);
}

/// Writes `x(t) = r ⊙ T(t) + (1 - r) ⊙ y(t)` into the input part of `z_next`.
#[inline(always)]
pub(crate) fn feed_input(
    n_io: usize,
    n_in: usize,
    z_next: &mut [f64],
    y: &[f64],
    targets: &[f64],
    ratios: &[f64],
    batch: usize,
) {
    for b in 0..batch {
        let x = &mut z_next[b * n_in..b * n_in + n_io];
        let (yb, tb) = (&y[b * n_io..(b + 1) * n_io], &targets[b * n_io..(b + 1) * n_io]);
        for i in 0..n_io {
            // Both sides computed, then selected: the loop vectorises; `r = 0` passes y exactly.
            let (r, mixed) = (ratios[i], ratios[i] * tb[i] + (1.0 - ratios[i]) * yb[i]);
            x[i] = if r == 0.0 { yb[i] } else { mixed };
        }
    }
}

/// The weighted error of one step of one sequence (eq. 2.4, or minus eq. 2.16).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
pub(crate) fn step_loss(mtrnn: bool, y: &[f64], v: &[f64], t: &[f64], w: &[f64]) -> f64 {
    let mut e = 0.0;
    if mtrnn {
        for i in 0..y.len() {
            let d = y[i] - t[i];
            e += if w[i] == 0.0 { 0.0 } else { w[i] * d * d };
        }
        return e;
    }
    // Every term computed, zero-weight ones then dropped by a select (so that the logarithms
    // vectorise); `ln_normal` is `ln` on these normal variances.
    let (v, t, w) = (&v[..y.len()], &t[..y.len()], &w[..y.len()]);
    for i in 0..y.len() {
        let d = y[i] - t[i];
        let term = w[i] * (0.5 * math::ln_normal(std::f64::consts::TAU * v[i]) + d * d / (2.0 * v[i]));
        e += if w[i] == 0.0 { 0.0 } else { term };
    }
    e
}

/// Checks that `params` and `batch` fit `model` (and the initial-state rows exist).
pub(crate) fn check_inputs(model: &MtrnnModel, params: &MtrnnParams, batch: &Batch) -> Result<()> {
    params.check(model)?;
    if batch.n_io != model.n_io() {
        return Err(Error::Shape {
            what: "batch width (IO size)".into(),
            expected: model.n_io(),
            actual: batch.n_io,
        });
    }
    if let Some((k, &i)) = batch.init_index.iter().enumerate().find(|(_, i)| **i >= params.n_sequences()) {
        return Err(Error::InvalidParameter {
            field: format!("sequences[{k}].init_index"),
            reason: format!("{i} but the parameters hold {} initial states", params.n_sequences()),
        });
    }
    Ok(())
}

/// Runs the whole batch forward in `mode`; returns the total loss (sum over sequences, steps
/// and dimensions of the weighted error) and leaves every state in `ws` for [`super::backward`].
pub fn forward(
    model: &MtrnnModel,
    params: &MtrnnParams,
    batch: &Batch,
    mode: &InputMode,
    ws: &mut Workspace,
) -> Result<f64> {
    check_inputs(model, params, batch)?;
    ws.ratios = mode.ratios(model.n_io())?;
    let fused = uniform_activation(model).is_some();
    ws.f32_pass = fused
        && match ws.products {
            Products::F32 => batch.batch > 1,
            Products::F32Single => true,
            Products::F64 => false,
        };
    ws.resize(model, batch.steps, batch.batch);
    set_initial_states(model, params, batch, ws);
    if ws.f32_pass {
        let (n_rec, n_in) = params.w_rec.shape();
        if batch.batch == 1 {
            pad_rows(params.w_rec.as_slice(), n_rec, n_in, Op::T, &mut ws.w32);
            ws.row32.resize(padded_len(n_rec), 0.0);
        } else {
            round_into(params.w_rec.as_slice(), &mut ws.w32);
        }
        let first = batch.batch * model.n_in();
        round_slice(&ws.z[..first], &mut ws.z32[..first]);
    }
    if batch.batch == 1 && !ws.f32_pass {
        let (n_rec, n_in) = params.w_rec.shape();
        pad_rows(params.w_rec.as_slice(), n_rec, n_in, Op::T, &mut ws.w_padded);
        ws.row_padded.resize(padded_len(n_rec), 0.0);
        let (n_out, n_ctx) = params.w_out.shape();
        if n_out > 0 {
            pad_rows(params.w_out.as_slice(), n_out, n_ctx, Op::T, &mut ws.w_out_padded);
            ws.out_row_padded.resize(padded_len(n_out), 0.0);
        }
    } else if fused {
        tile(&params.b_rec, batch.batch, &mut ws.bias_tiled);
    }
    ws.loss_seq.fill(0.0);
    for t in 1..batch.steps {
        run_step(model, params, batch, ws, t);
    }
    if !fused {
        simd(
            #[inline(always)]
            || accumulate_losses(model, batch, ws),
        );
    }
    Ok(ws.loss_seq.iter().sum())
}

/// Per-sequence sums of [`step_loss`] over the steps (`loss_seq` starts at 0).
#[inline(always)]
fn accumulate_losses(model: &MtrnnModel, batch: &Batch, ws: &mut Workspace) {
    let (mtrnn, n_io) = (model.is_mtrnn(), model.n_io());
    for t in 1..batch.steps {
        for b in 0..batch.batch {
            let at = (t * batch.batch + b) * n_io;
            let v = if mtrnn { &[][..] } else { &ws.v[at..at + n_io] };
            let (y, tg, w) =
                (&ws.y[at..at + n_io], &batch.targets[at..at + n_io], &batch.weights[at..at + n_io]);
            ws.loss_seq[b] += step_loss(mtrnn, y, v, tg, w);
        }
    }
}

/// [`initial_state`] of every sequence, with `u_IO(0)` from the cache in `ws` (`x0_seen`).
fn set_initial_states(model: &MtrnnModel, params: &MtrnnParams, batch: &Batch, ws: &mut Workspace) {
    let (n_in, n_io, n_rec) = (model.n_in(), model.n_io(), model.n_rec());
    let x0 = &batch.targets[..batch.batch * n_io];
    let mtrnn = model.is_mtrnn();
    if mtrnn && ws.x0_seen.as_slice() != x0 {
        let act = model.io_activation();
        ws.x0_seen.clear();
        ws.x0_seen.extend_from_slice(x0);
        ws.u0_io.clear();
        ws.u0_io.extend(x0.iter().map(|&x| act.inverse(x)));
    }
    for b in 0..batch.batch {
        let init_row = params.init.row(batch.init_index[b]);
        let z0 = &mut ws.z[b * n_in..(b + 1) * n_in];
        let u0 = &mut ws.u[b * n_rec..(b + 1) * n_rec];
        z0[..n_io].copy_from_slice(&x0[b * n_io..(b + 1) * n_io]);
        if mtrnn {
            u0[..n_io].copy_from_slice(&ws.u0_io[b * n_io..(b + 1) * n_io]);
        }
        context_initial_state(model, init_row, z0, u0);
    }
}

fn run_step(model: &MtrnnModel, params: &MtrnnParams, batch: &Batch, ws: &mut Workspace, t: usize) {
    match uniform_activation(model) {
        Some(act) => run_step_fused(model, params, batch, ws, t, act),
        None if batch.batch == 1 => run_step_single(model, params, batch, ws, t),
        None => run_step_generic(model, params, batch, ws, t),
    }
}

/// [`run_step_generic`] for a single sequence (the S-MTRNN of §2.5 learns one teaching
/// sequence of 1200 steps): the same passes in one SIMD context, with `a(t) = W_rec z(t-1) +
/// b_rec` and `o(t) = W_out C(t) + b_out` by [`vecmat_padded`] on the padded transposes that
/// [`forward`] set up (a library gemm of one row spends more on dispatch than on arithmetic).
fn run_step_single(model: &MtrnnModel, params: &MtrnnParams, batch: &Batch, ws: &mut Workspace, t: usize) {
    let (n_in, n_io, n_rec, n_out) = (model.n_in(), model.n_io(), model.n_rec(), model.n_out());
    let (before, after) = ws.z.split_at_mut(t * n_in);
    let z_prev = &before[(t - 1) * n_in..];
    let z_next = &mut after[..n_in];
    let ys = t * n_io..(t + 1) * n_io;
    let v: &mut [f64] = if n_out > 0 { &mut ws.v[ys.clone()] } else { &mut [] };
    let y = &mut ws.y[ys.clone()];
    let (u, row, out_row) = (&mut ws.u, &mut ws.row_padded, &mut ws.out_row_padded);
    let (w_rec_t, w_out_t, ratios) = (&ws.w_padded, &ws.w_out_padded, &ws.ratios);
    let targets = &batch.targets[ys];
    simd(
        #[inline(always)]
        || {
            single_affine(row, z_prev, w_rec_t, &params.b_rec);
            integrate(model, u, &row[..n_rec]);
            activate_contexts(model, z_prev, z_next, u, 1);
            if model.is_mtrnn() {
                io_outputs(model, u, y, 1);
            } else {
                single_affine(out_row, &z_next[n_io..], w_out_t, &params.b_out);
                smtrnn_outputs(model, &out_row[..n_out], y, v);
            }
            feed_input(n_io, n_in, z_next, y, targets, ratios, 1);
        },
    );
}

/// [`run_step`] by the per-group passes: [`forward_step`], then [`feed_input`].
fn run_step_generic(model: &MtrnnModel, params: &MtrnnParams, batch: &Batch, ws: &mut Workspace, t: usize) {
    let (n_in, n_io, bsz) = (model.n_in(), model.n_io(), batch.batch);
    let (before, after) = ws.z.split_at_mut(t * bsz * n_in);
    let z_prev = &before[(t - 1) * bsz * n_in..];
    let z_next = &mut after[..bsz * n_in];
    let ys = t * bsz * n_io..(t + 1) * bsz * n_io;
    let v: &mut [f64] = if model.n_out() > 0 { &mut ws.v[ys.clone()] } else { &mut [] };
    let y = &mut ws.y[ys.clone()];
    forward_step(model, params, z_prev, z_next, &mut ws.u, (&mut ws.a, &mut ws.o), y, v, bsz);
    simd(
        #[inline(always)]
        || feed_input(n_io, n_in, z_next, y, &batch.targets[ys], &ws.ratios, bsz),
    );
}

/// [`run_step`] for a network with a [`uniform_activation`]: `a(t) = z(t-1) W_rec^T` by one
/// gemm (or, for a single sequence, `a(t) + b` by [`vecmat_padded`] on `W_rec^T`), then eq. 2.1
/// and 2.2 fused in one flat pass, `u = (1 - 1/tau) u + (1/tau) (a + b)` and `[y, C] = act(u)`
/// written straight into `z(t)`, then `y(t)` copied out, `x(t)` fed in and the step's error
/// added to each sequence's loss.
fn run_step_fused(
    model: &MtrnnModel,
    params: &MtrnnParams,
    batch: &Batch,
    ws: &mut Workspace,
    t: usize,
    act: Activation,
) {
    let (n_in, n_io, bsz) = (model.n_in(), model.n_io(), batch.batch);
    let (before, after) = ws.z.split_at_mut(t * bsz * n_in);
    let z_prev = &before[(t - 1) * bsz * n_in..];
    let z_next = &mut after[..bsz * n_in];
    let ys = t * bsz * n_io..(t + 1) * bsz * n_io;
    let y = &mut ws.y[ys.clone()];
    let (u, a, a32, ratios) = (&mut ws.u, &mut ws.a, &mut ws.a32, &ws.ratios);
    let data = (&batch.targets[ys.clone()], &batch.weights[ys]);
    let (leak, inv_tau, bias) = (&ws.leak_tiled, &ws.inv_tau_tiled, &ws.bias_tiled);
    let (w_padded, row, loss) = (&ws.w_padded, &mut ws.row_padded, &mut ws.loss_seq);
    let (w32, row32) = (&ws.w32, &mut ws.row32);
    let f32_pass = ws.f32_pass;
    let (z32_before, z32_after) = ws.z32.split_at_mut(if f32_pass { t * bsz * n_in } else { 0 });
    let (n_rec, n_in) = params.w_rec.shape();
    let z32_prev = if f32_pass { &z32_before[(t - 1) * bsz * n_in..] } else { &[] };
    if f32_pass && bsz > 1 {
        let w = (&ws.w32[..], n_rec, n_in, Op::T);
        gemm(a32, bsz, n_rec, 1.0, (z32_prev, bsz, n_in, Op::N), w, 0.0, Parallelism::Sequential);
    } else if bsz > 1 {
        let w = (params.w_rec.as_slice(), n_rec, n_in, Op::T);
        gemm(a, bsz, n_rec, 1.0, (z_prev, bsz, n_in, Op::N), w, 0.0, Parallelism::Sequential);
    }
    simd(
        #[inline(always)]
        || {
            if bsz == 1 && f32_pass {
                row32.fill(0.0);
                vecmat_padded(row32, z32_prev, w32);
                integrate_activate(act, u, &row32[..n_rec], &params.b_rec, (leak, inv_tau), z_next);
            } else if bsz == 1 {
                single_affine(row, z_prev, w_padded, &params.b_rec);
                integrate_activate(act, u, &row[..n_in], &[], (leak, inv_tau), z_next);
            } else if f32_pass {
                integrate_activate(act, u, a32, bias, (leak, inv_tau), z_next);
            } else {
                integrate_activate(act, u, a, bias, (leak, inv_tau), z_next);
            }
            feed_input_from_outputs(n_io, n_in, (z_next, y), data, ratios, loss);
            if f32_pass {
                round_slice(z_next, &mut z32_after[..bsz * n_in]);
            }
        },
    );
}

/// For each sequence: moves `y(t)`, which [`integrate_activate`] left in the input part of
/// `z(t)`, to `y`, writes `x(t) = r ⊙ T(t) + (1 - r) ⊙ y(t)` in its place (one pass, as
/// [`feed_input`]) and adds the step's error to the sequence's `loss` ([`row_loss`]).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn feed_input_from_outputs(
    n_io: usize,
    n_in: usize,
    (z, y): (&mut [f64], &mut [f64]),
    (targets, weights): (&[f64], &[f64]),
    ratios: &[f64],
    loss: &mut [f64],
) {
    let ratios = &ratios[..n_io];
    let rows = z.chunks_exact_mut(n_in).zip(y.chunks_exact_mut(n_io));
    let data = targets.chunks_exact(n_io).zip(weights.chunks_exact(n_io));
    for (((zb, yb), (tb, wb)), lb) in rows.zip(data).zip(loss.iter_mut()) {
        let (x, yb, tb) = (&mut zb[..n_io], &mut yb[..n_io], &tb[..n_io]);
        for i in 0..n_io {
            let (r, yi) = (ratios[i], x[i]);
            yb[i] = yi;
            let mixed = r * tb[i] + (1.0 - r) * yi;
            x[i] = if r == 0.0 { yi } else { mixed };
        }
        *lb += row_loss(yb, tb, wb);
    }
}

/// [`step_loss`] of an MTRNN row, `sum_i w_i (y_i - T_i)^2` (eq. 2.4, terms with `w_i = 0`
/// left out), summed in 8 interleaved partial sums so that it vectorises: the same terms as
/// [`step_loss`], added in another order (the sums differ by rounding only).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn row_loss(y: &[f64], tg: &[f64], w: &[f64]) -> f64 {
    let n = y.len();
    let (tg, w) = (&tg[..n], &w[..n]);
    let term = |i: usize| {
        let d = y[i] - tg[i];
        if w[i] == 0.0 { 0.0 } else { w[i] * d * d }
    };
    let mut acc = [0.0; 8];
    let mut s = 0;
    while s + 8 <= n {
        for l in 0..8 {
            acc[l] += term(s + l);
        }
        s += 8;
    }
    let rest: f64 = (s..n).map(term).sum();
    acc.iter().sum::<f64>() + rest
}

/// `row = bias + W z` for one sequence, `W^T` given padded in `w_t` (the padding stays 0).
#[inline(always)]
fn single_affine(row: &mut [f64], z: &[f64], w_t: &[f64], bias: &[f64]) {
    row[..bias.len()].copy_from_slice(bias);
    row[bias.len()..].fill(0.0);
    vecmat_padded(row, z, w_t);
}

/// `u = leak ⊙ u + inv_tau ⊙ (a + bias)` and `out = act(u)` over flat `batch * n_rec` buffers
/// (eq. 2.1, 2.2; `bias` empty when `a` already holds it); the match is outside the loops so
/// that each vectorises. The exponential is [`math::exp_fma`] (this runs in the SIMD context),
/// so `act` differs from [`Activation::apply`] by at most an ulp or two of rounding.
#[inline(always)]
fn integrate_activate<A: Real>(
    act: Activation,
    u: &mut [f64],
    a: &[A],
    bias: &[f64],
    taus: (&[f64], &[f64]),
    out: &mut [f64],
) {
    match act {
        Activation::Sigmoid => integrate_with(|u| 1.0 / (1.0 + math::exp_fma(-u)), u, a, bias, taus, out),
        Activation::Tanh => integrate_with(math::tanh_fma, u, a, bias, taus, out),
        Activation::Exp => integrate_with(math::exp_fma, u, a, bias, taus, out),
    }
}

/// [`integrate_activate`] with the activation `f`.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn integrate_with<A: Real>(
    f: impl Fn(f64) -> f64,
    u: &mut [f64],
    a: &[A],
    bias: &[f64],
    (leak, inv_tau): (&[f64], &[f64]),
    out: &mut [f64],
) {
    let n = u.len();
    let (a, leak, inv_tau, out) = (&a[..n], &leak[..n], &inv_tau[..n], &mut out[..n]);
    if bias.is_empty() {
        for k in 0..n {
            u[k] = leak[k] * u[k] + inv_tau[k] * a[k].to_f64();
            out[k] = f(u[k]);
        }
    } else {
        let bias = &bias[..n];
        for k in 0..n {
            u[k] = leak[k] * u[k] + inv_tau[k] * (a[k].to_f64() + bias[k]);
            out[k] = f(u[k]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mtrnn::test_batches::weighted_batch;
    use crate::mtrnn::{InitConfig, MtrnnSpec};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn fused_forward_agrees_with_the_generic_passes() {
        // Reference: forward_step + feed_input + accumulate_losses (bias added before the
        // product, libm-free `math::exp`, losses summed term by term). The fused pass uses
        // `exp_fma` (within 2 ulp of `exp`, math.rs tests) and sums in another order, so the
        // two agree to rounding: 1e-13 absolute on states in (0, 1), relative on the losses.
        let model = MtrnnSpec::preset("ch2").unwrap().validate().unwrap();
        let mut params = MtrnnParams::random(&model, 4, &InitConfig { seed: 9, ..Default::default() });
        let mut rng = ChaCha8Rng::seed_from_u64(10);
        params.b_rec.iter_mut().for_each(|b| *b = rng.random_range(-0.5..0.5));
        let batch = weighted_batch(&model, 11);
        let mode = InputMode::Mix((0..model.n_io()).map(|i| [0.0, 0.3, 1.0][i % 3]).collect());
        let mut fused = Workspace::new();
        forward(&model, &params, &batch, &mode, &mut fused).unwrap();
        let mut generic = Workspace::new();
        generic.ratios = mode.ratios(model.n_io()).unwrap();
        generic.resize(&model, batch.steps, batch.batch);
        set_initial_states(&model, &params, &batch, &mut generic);
        for t in 1..batch.steps {
            run_step_generic(&model, &params, &batch, &mut generic, t);
        }
        generic.loss_seq.fill(0.0);
        accumulate_losses(&model, &batch, &mut generic);
        for (name, f, g) in
            [("z", &fused.z, &generic.z), ("y", &fused.y, &generic.y), ("u", &fused.u, &generic.u)]
        {
            let worst = f.iter().zip(g.iter()).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            assert!(worst < 1e-13, "{name} differs by {worst:e}");
        }
        for (f, g) in fused.loss_seq.iter().zip(&generic.loss_seq) {
            assert!((f - g).abs() <= 1e-13 * g.abs() && *g > 0.0, "loss {f} vs {g}");
        }
    }

    #[test]
    fn a_new_batch_in_a_used_workspace_gives_the_fresh_result() {
        // The cached u_IO(0) must follow the batch: forward on batch A, then on batch B (same
        // shape, other x(0)) in the same workspace equals forward on B in a new one, bit for bit.
        let model = MtrnnSpec::preset("ch2").unwrap().validate().unwrap();
        let params = MtrnnParams::random(&model, 4, &InitConfig { seed: 2, ..Default::default() });
        let (a, b) = (weighted_batch(&model, 21), weighted_batch(&model, 22));
        let mut used = Workspace::new();
        forward(&model, &params, &a, &InputMode::ClosedLoop, &mut used).unwrap();
        let loss_used = forward(&model, &params, &b, &InputMode::ClosedLoop, &mut used).unwrap();
        let mut fresh = Workspace::new();
        let loss_fresh = forward(&model, &params, &b, &InputMode::ClosedLoop, &mut fresh).unwrap();
        assert_eq!(loss_used, loss_fresh);
        assert_eq!(used.y, fresh.y);
    }

    #[test]
    fn row_loss_is_the_weighted_squared_error_without_zero_weight_terms() {
        // 21 terms (two blocks of 8 and a rest of 5); the zero-weight terms carry NaN outputs,
        // which `step_loss` skips, and so must `row_loss`.
        let y: Vec<f64> = (0..21).map(|i| if i % 4 == 0 { f64::NAN } else { 0.05 * i as f64 }).collect();
        let tg: Vec<f64> = (0..21).map(|i| 0.9 - 0.03 * i as f64).collect();
        let w: Vec<f64> = (0..21).map(|i| if i % 4 == 0 { 0.0 } else { 0.5 + 0.1 * i as f64 }).collect();
        let reference = step_loss(true, &y, &[], &tg, &w);
        let got = row_loss(&y, &tg, &w);
        assert!(
            reference.is_finite() && (got - reference).abs() <= 1e-15 * reference,
            "{got} vs {reference}"
        );
    }
}
