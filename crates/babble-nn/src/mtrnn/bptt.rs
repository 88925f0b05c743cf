//! Back-propagation through time (§2.2.1, [32]): the exact gradient of the forward pass's loss
//! with respect to every weight, bias and initial state, as a loop of [`backward_step`]s.
//!
//! Going back from `t = T-1` to `1`, with `dz(t) = dE/dz(t)` arriving from step `t+1`
//! through `a(t+1) = z(t) W_rec^T + b` and `du` the carried `(1 - 1/tau) ⊙ dE/du(t+1)`:
//!
//! ```text
//! g_y(t)   = dl(t)/dy + (1 - r) ⊙ dz_x(t)                     (loss + closed-loop feedback)
//! MTRNN:    dE/du_IO(t) = du_IO + sigmoid'(y) ⊙ g_y
//! S-MTRNN:  do_IO = tanh'(y) ⊙ g_y,  do_V = dl/dv ⊙ (v - v_min),  dz_C(t) += do W_out
//! dE/du_C(t) = du_C + act'(C(t)) ⊙ dz_C(t)       (PB: dz_C summed over the sequence)
//! da(t)    = (1/tau) ⊙ dE/du(t),   dz(t-1) = da(t) W_rec,   du = (1 - 1/tau) ⊙ dE/du(t)
//! ```
//!
//! then `dW_rec = sum_t da(t)^T z(t-1)` and `dW_out = sum_t do(t)^T C(t)` as one gemm each over
//! all steps (the bias gradients `sum_t da(t)`, `sum_t do(t)`; the fused pass of uniform-activation
//! networks sums `da` as it goes), and the initial states (eq. 2.6, on `u(0)`):
//! `dE/du(0) = du + act'(C(0)) ⊙ dz_C(0)`; for PB `act'(C_PB) ⊙ sum_t dz_PB(t)`.
//! The loss derivatives are `dl/dy = 2 w (y - T)` (eq. 2.4) or, for minus eq. 2.16,
//! `dl/dy = w (y - T) / v` and `dl/dv = w (1/(2v) - (T - y)^2 / (2 v^2))`.
//! In an `f32` pass ([`super::Products::F32`], and for a single sequence
//! [`super::Products::F32Single`]) the two products `da(t) W_rec` and `sum_t da(t)^T z(t-1)`
//! take `da` and `z` rounded to `f32`; the rest is the same.

use super::data::Batch;
use super::forward::{Workspace, simd, uniform_activation};
use super::params::MtrnnParams;
use super::spec::{Activation, MtrnnModel};
use crate::matrix::{
    Op, Parallelism, Real, gemm, gemm_strided, pad_rows, padded_len, vecmat_padded, widen_slice,
};

/// Writes into `grad` the gradient of the loss of the last [`super::forward`] call on the same
/// `batch` (connectivity-masked: unconnected weights get 0; biases get 0 when the spec has none).
pub fn backward(
    model: &MtrnnModel,
    params: &MtrnnParams,
    batch: &Batch,
    ws: &mut Workspace,
    grad: &mut MtrnnParams,
) {
    reset_grad(params, grad);
    ws.du.fill(0.0);
    ws.dz.fill(0.0);
    ws.dpb.fill(0.0);
    ws.db.fill(0.0);
    ws.dz32.fill(0.0);
    if batch.batch == 1 && ws.f32_pass {
        let (n_rec, n_in) = params.w_rec.shape();
        pad_rows(params.w_rec.as_slice(), n_rec, n_in, Op::N, &mut ws.w32);
        ws.row32.resize(padded_len(n_in), 0.0);
    } else if batch.batch == 1 {
        let (n_rec, n_in) = params.w_rec.shape();
        pad_rows(params.w_rec.as_slice(), n_rec, n_in, Op::N, &mut ws.w_padded);
        ws.row_padded.resize(padded_len(n_in), 0.0);
        let (n_out, n_ctx) = params.w_out.shape();
        if n_out > 0 {
            pad_rows(params.w_out.as_slice(), n_out, n_ctx, Op::N, &mut ws.w_out_padded);
            ws.out_row_padded.resize(padded_len(n_ctx), 0.0);
        }
    }
    let uniform = uniform_activation(model);
    for t in (1..batch.steps).rev() {
        match uniform {
            Some(act) => backward_step_fused(model, params, batch, ws, t, act),
            None if batch.batch == 1 => backward_step_single(model, batch, ws, t),
            None => backward_step(model, params, batch, ws, t),
        }
    }
    if ws.f32_pass {
        // dE/dz(0) came out of the last f32 product.
        widen_slice(&ws.dz32, &mut ws.dz);
    }
    initial_state_gradients(model, batch, ws, grad);
    weight_gradients(model, batch, ws, grad, uniform.is_some());
}

fn reset_grad(params: &MtrnnParams, grad: &mut MtrnnParams) {
    if grad.w_rec.shape() != params.w_rec.shape()
        || grad.init.shape() != params.init.shape()
        || grad.w_out.shape() != params.w_out.shape()
    {
        *grad = params.zeros_like();
    }
    for (_, t) in grad.tensors_mut() {
        t.fill(0.0);
    }
}

/// One step of BPTT at time `t` (see the module docs); leaves `dz(t-1)` and the carried `du`.
pub(crate) fn backward_step(
    model: &MtrnnModel,
    params: &MtrnnParams,
    batch: &Batch,
    ws: &mut Workspace,
    t: usize,
) {
    let bsz = batch.batch;
    simd(
        #[inline(always)]
        || output_deltas(model, batch, ws, t),
    );
    if !model.is_mtrnn() {
        let (n_in, n_io, n_ctx, n_out) = (model.n_in(), model.n_io(), model.n_ctx(), model.n_out());
        let dout = &ws.dout[(t - 1) * bsz * n_out..t * bsz * n_out];
        let lhs = (dout, bsz, n_out, n_out, Op::N);
        let rhs = (params.w_out.as_slice(), n_out, n_ctx, n_ctx, Op::N);
        gemm_strided(&mut ws.dz[n_io..], bsz, n_ctx, n_in, 1.0, lhs, rhs, 1.0, Parallelism::Sequential);
    }
    let zt = &ws.z[t * bsz * model.n_in()..(t + 1) * bsz * model.n_in()];
    let n_rec = model.n_rec();
    let da = &mut ws.da[(t - 1) * bsz * n_rec..t * bsz * n_rec];
    let (dz, du, dpb) = (&ws.dz, &mut ws.du, &mut ws.dpb);
    simd(
        #[inline(always)]
        || {
            context_deltas(model, zt, dz, du, dpb, bsz);
            scale_and_carry(model, da, du);
        },
    );
    let (dz, w_padded, row) = (&mut ws.dz, &ws.w_padded, &mut ws.row_padded);
    input_deltas(params, da, dz, w_padded, row, bsz);
}

/// [`backward_step`] for a single sequence: the same passes in one SIMD context, with
/// `dz_C(t) += do(t) W_out` and `dz(t-1) = da(t) W_rec` by [`vecmat_padded`] on the padded
/// matrices that [`backward`] set up.
fn backward_step_single(model: &MtrnnModel, batch: &Batch, ws: &mut Workspace, t: usize) {
    let (n_in, n_io, n_rec, n_out) = (model.n_in(), model.n_io(), model.n_rec(), model.n_out());
    simd(
        #[inline(always)]
        || {
            output_deltas(model, batch, ws, t);
            if n_out > 0 {
                let (dout, row) = (&ws.dout[(t - 1) * n_out..t * n_out], &mut ws.out_row_padded);
                row.fill(0.0);
                vecmat_padded(row, dout, &ws.w_out_padded);
                for (d, r) in ws.dz[n_io..n_in].iter_mut().zip(row.iter()) {
                    *d += r;
                }
            }
            let zt = &ws.z[t * n_in..(t + 1) * n_in];
            let da = &mut ws.da[(t - 1) * n_rec..t * n_rec];
            context_deltas(model, zt, &ws.dz, &mut ws.du, &mut ws.dpb, 1);
            scale_and_carry(model, da, &mut ws.du);
            let row = &mut ws.row_padded;
            row.fill(0.0);
            vecmat_padded(row, da, &ws.w_padded);
            ws.dz[..n_in].copy_from_slice(&row[..n_in]);
        },
    );
}

/// `dz(t-1) = da(t) W_rec`: one gemm for a batch, [`vecmat_padded`] for a single sequence
/// (`w_padded` and `row` as set up by [`backward`]).
fn input_deltas(
    params: &MtrnnParams,
    da: &[f64],
    dz: &mut [f64],
    w_padded: &[f64],
    row: &mut [f64],
    bsz: usize,
) {
    let (n_rec, n_in) = params.w_rec.shape();
    if bsz == 1 {
        simd(
            #[inline(always)]
            || {
                row.fill(0.0);
                vecmat_padded(row, da, w_padded);
                dz[..n_in].copy_from_slice(&row[..n_in]);
            },
        );
        return;
    }
    gemm(
        dz,
        bsz,
        n_in,
        1.0,
        (da, bsz, n_rec, Op::N),
        (params.w_rec.as_slice(), n_rec, n_in, Op::N),
        0.0,
        Parallelism::Sequential,
    );
}

/// [`backward_step`] for a network with a [`uniform_activation`] (`du`, `dz` and `z` share one
/// column layout): one pass per sequence computes `dE/du(t)` (the IO deltas
/// `act'(y) ⊙ (dl/dy + (1 - r) ⊙ dz_x)` and the context deltas `act'(C) ⊙ dz_C` added to the
/// carried `du`), and from it `da(t)` and the next carried `du` ([`fused_row_deltas`]).
fn backward_step_fused(
    model: &MtrnnModel,
    params: &MtrnnParams,
    batch: &Batch,
    ws: &mut Workspace,
    t: usize,
    act: Activation,
) {
    let (n_in, n_io, bsz) = (model.n_in(), model.n_io(), batch.batch);
    let ys = t * bsz * n_io..(t + 1) * bsz * n_io;
    let (y, tg, w) = (&ws.y[ys.clone()], &batch.targets[ys.clone()], &batch.weights[ys]);
    let zt = &ws.z[t * bsz * n_in..(t + 1) * bsz * n_in];
    let block = (t - 1) * bsz * n_in..t * bsz * n_in;
    let (du, db, ratios) = (&mut ws.du, &mut ws.db[..n_in], &ws.ratios[..n_io]);
    let taus = (&model.leak[..n_in], &model.inv_tau[..n_in]);
    let outputs = (y, tg, w);
    if ws.f32_pass {
        let da = &mut ws.da32[block];
        simd(
            #[inline(always)]
            || fused_batch_deltas(act, n_io, (du, da, db, &ws.dz32, zt), outputs, ratios, taus),
        );
        if bsz == 1 {
            let (dz, row) = (&mut ws.dz32, &mut ws.row32);
            simd(
                #[inline(always)]
                || {
                    row.fill(0.0);
                    vecmat_padded(row, da, &ws.w32);
                    dz[..n_in].copy_from_slice(&row[..n_in]);
                },
            );
            return;
        }
        let (n_rec, n_in) = params.w_rec.shape();
        let w = (&ws.w32[..], n_rec, n_in, Op::N);
        gemm(&mut ws.dz32, bsz, n_in, 1.0, (&*da, bsz, n_rec, Op::N), w, 0.0, Parallelism::Sequential);
        return;
    }
    let da = &mut ws.da[block];
    simd(
        #[inline(always)]
        || fused_batch_deltas(act, n_io, (du, da, db, &ws.dz, zt), outputs, ratios, taus),
    );
    let (dz, w_padded, row) = (&mut ws.dz, &ws.w_padded, &mut ws.row_padded);
    input_deltas(params, da, dz, w_padded, row, bsz);
}

/// [`fused_row_deltas`] of every sequence of the batch: `(du, da, db, dz, z)` as in
/// [`RowDeltas`], over `batch` rows of `n_in`; `da` and `dz` are `f64` or, in an `f32` pass,
/// `f32` (`dz` read exactly, `da` rounded as it is stored).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn fused_batch_deltas<D: Real, Z: Real>(
    act: Activation,
    n_io: usize,
    (du, da, db, dz, zt): (&mut [f64], &mut [D], &mut [f64], &[Z], &[f64]),
    (y, tg, w): (&[f64], &[f64], &[f64]),
    ratios: &[f64],
    taus: (&[f64], &[f64]),
) {
    let n_in = db.len();
    for b in 0..zt.len() / n_in {
        let (rows, io) = (b * n_in..(b + 1) * n_in, b * n_io..(b + 1) * n_io);
        let rows = RowDeltas {
            du: &mut du[rows.clone()],
            da: &mut da[rows.clone()],
            db: &mut db[..],
            dz: &dz[rows.clone()],
            z: &zt[rows],
        };
        fused_row_deltas(act, n_io, rows, (&y[io.clone()], &tg[io.clone()], &w[io]), ratios, taus);
    }
}

/// One sequence's rows of the fused backward pass: the carried `du` (in: `(1 - 1/tau) ⊙
/// dE/du(t+1)`, out: the same for `t`), `da(t)` (written), `dz(t)` and `z(t)` (read).
struct RowDeltas<'a, D, Z> {
    du: &'a mut [f64],
    da: &'a mut [D],
    /// The running sum of `da` over sequences and steps (the bias gradient).
    db: &'a mut [f64],
    dz: &'a [Z],
    z: &'a [f64],
}

/// For one sequence, with `e = dE/du(t)`:
/// `e_IO = du_IO + act'(y) ⊙ (2 w (y - T) + (1 - r) ⊙ dz_x)` (eq. 2.4 and the feedback of
/// eq. 2.3), `e_C = du_C + act'(C) ⊙ dz_C`, then `da = (1/tau) ⊙ e` and `du = (1 - 1/tau) ⊙ e`:
/// the operations of [`output_deltas`], [`add_derivative_times`] and [`scale_and_carry`] in that
/// order (the same bits), in one pass over the row.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn fused_row_deltas<D: Real, Z: Real>(
    act: Activation,
    n_io: usize,
    r: RowDeltas<'_, D, Z>,
    outputs: (&[f64], &[f64], &[f64]),
    ratios: &[f64],
    taus: (&[f64], &[f64]),
) {
    // The match stays outside the loops: a branch inside a block stops its vectorisation.
    match act {
        Activation::Sigmoid => row_deltas_with(|a| a * (1.0 - a), n_io, r, outputs, ratios, taus),
        Activation::Tanh => row_deltas_with(|a| 1.0 - a * a, n_io, r, outputs, ratios, taus),
        Activation::Exp => row_deltas_with(|a| a, n_io, r, outputs, ratios, taus),
    }
}

/// [`fused_row_deltas`] with `dact(a)` the activation's derivative from its output (as
/// [`Activation::derivative_from_output`]), in blocks of 8 nodes and then single nodes: a
/// block of constant length becomes one vector operation per line (rows of 24 or 70 nodes are
/// too short for the loop vectoriser's unrolled main loop).
#[inline(always)]
fn row_deltas_with<D: Real, Z: Real>(
    dact: impl Fn(f64) -> f64 + Copy,
    n_io: usize,
    r: RowDeltas<'_, D, Z>,
    (y, tg, w): (&[f64], &[f64], &[f64]),
    ratios: &[f64],
    (leak, inv_tau): (&[f64], &[f64]),
) {
    let n = r.du.len();
    let (du, da, db, dz, z) = (r.du, r.da, r.db, r.dz, r.z);
    let mut s = 0;
    while s < n {
        let w8 = if s < n_io { n_io - s } else { n - s };
        let len = if w8 >= 8 { 8 } else { 1 };
        let c = s..s + len;
        let rows = RowDeltas {
            du: &mut du[c.clone()],
            da: &mut da[c.clone()],
            db: &mut db[c.clone()],
            dz: &dz[c.clone()],
            z: &z[c.clone()],
        };
        let taus = (&leak[c.clone()], &inv_tau[c.clone()]);
        match (s < n_io, len) {
            (true, 8) => io_block::<8, D, Z>(
                dact,
                rows,
                (&y[c.clone()], &tg[c.clone()], &w[c.clone()]),
                &ratios[c],
                taus,
            ),
            (true, _) => io_block::<1, D, Z>(
                dact,
                rows,
                (&y[c.clone()], &tg[c.clone()], &w[c.clone()]),
                &ratios[c],
                taus,
            ),
            (false, 8) => context_block::<8, D, Z>(dact, rows, taus),
            (false, _) => context_block::<1, D, Z>(dact, rows, taus),
        }
        s += len;
    }
}

/// `W` IO nodes of [`fused_row_deltas`]: `e = du + dact(y) (2 w (y - T) + (1 - r) dz)`.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn io_block<const W: usize, D: Real, Z: Real>(
    dact: impl Fn(f64) -> f64,
    r: RowDeltas<'_, D, Z>,
    (y, tg, w): (&[f64], &[f64], &[f64]),
    ratios: &[f64],
    taus: (&[f64], &[f64]),
) {
    let (y, tg, w, ratios, dz, du) = (&y[..W], &tg[..W], &w[..W], &ratios[..W], &r.dz[..W], &r.du[..W]);
    let mut e = [0.0; W];
    for i in 0..W {
        let gy = 2.0 * w[i] * (y[i] - tg[i]) + (1.0 - ratios[i]) * dz[i].to_f64();
        e[i] = du[i] + dact(y[i]) * gy;
    }
    store_scaled::<W, D>(&e, (r.da, r.db, r.du), taus);
}

/// `W` context nodes of [`fused_row_deltas`]: `e = du + dact(C) dz`.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn context_block<const W: usize, D: Real, Z: Real>(
    dact: impl Fn(f64) -> f64,
    r: RowDeltas<'_, D, Z>,
    taus: (&[f64], &[f64]),
) {
    let (z, dz, du) = (&r.z[..W], &r.dz[..W], &r.du[..W]);
    let mut e = [0.0; W];
    for j in 0..W {
        e[j] = du[j] + dact(z[j]) * dz[j].to_f64();
    }
    store_scaled::<W, D>(&e, (r.da, r.db, r.du), taus);
}

/// `da = (1/tau) ⊙ e`, `db += da`, then `du = e ⊙ (1 - 1/tau)` (separate loops, so that each
/// is one vector operation).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn store_scaled<const W: usize, D: Real>(
    e: &[f64; W],
    (da, db, du): (&mut [D], &mut [f64], &mut [f64]),
    (leak, inv_tau): (&[f64], &[f64]),
) {
    let (da, db, du, leak, inv_tau) = (&mut da[..W], &mut db[..W], &mut du[..W], &leak[..W], &inv_tau[..W]);
    let mut a = [0.0; W];
    for k in 0..W {
        a[k] = inv_tau[k] * e[k];
    }
    for k in 0..W {
        da[k] = D::from_f64(a[k]);
    }
    for k in 0..W {
        db[k] += a[k];
    }
    for k in 0..W {
        du[k] = e[k] * leak[k];
    }
}

/// `da(t) = (1/tau) ⊙ dE/du(t)`, then `du = (1 - 1/tau) ⊙ dE/du(t)` for the step before.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn scale_and_carry(model: &MtrnnModel, da: &mut [f64], du: &mut [f64]) {
    let n = model.n_rec();
    let (leak, inv_tau) = (&model.leak[..n], &model.inv_tau[..n]);
    for r in 0..du.len() / n {
        let (dar, dur) = (&mut da[r * n..(r + 1) * n], &mut du[r * n..(r + 1) * n]);
        for j in 0..n {
            dar[j] = inv_tau[j] * dur[j];
            dur[j] *= leak[j];
        }
    }
}

/// `dE/dy(t)` (loss plus feedback through `x(t)`) pushed into `du_IO` (MTRNN) or `do(t)`.
#[inline(always)]
fn output_deltas(model: &MtrnnModel, batch: &Batch, ws: &mut Workspace, t: usize) {
    let (n_io, n_in, n_rec, n_out, bsz) =
        (model.n_io(), model.n_in(), model.n_rec(), model.n_out(), batch.batch);
    let (act, floor, mtrnn) = (model.io_activation(), model.spec().variance_floor, model.is_mtrnn());
    for b in 0..bsz {
        let at = (t * bsz + b) * n_io;
        let (y, tg, w) = (&ws.y[at..at + n_io], &batch.targets[at..at + n_io], &batch.weights[at..at + n_io]);
        let dzx = &ws.dz[b * n_in..b * n_in + n_io];
        for i in 0..n_io {
            let d = y[i] - tg[i];
            let feedback = (1.0 - ws.ratios[i]) * dzx[i];
            if mtrnn {
                let gy = 2.0 * w[i] * d + feedback;
                ws.du[b * n_rec + i] += act.derivative_from_output(y[i]) * gy;
            } else {
                let v = ws.v[at + i];
                let gy = w[i] * d / v + feedback;
                let gv = w[i] * (0.5 / v - d * d / (2.0 * v * v));
                let o = ((t - 1) * bsz + b) * n_out;
                ws.dout[o + i] = act.derivative_from_output(y[i]) * gy;
                ws.dout[o + n_io + i] = gv * (v - floor);
            }
        }
    }
}

/// `du_C += act'(C(t)) ⊙ dz_C(t)` for integrating contexts; PB accumulates `dz_C` instead.
#[inline(always)]
fn context_deltas(model: &MtrnnModel, zt: &[f64], dz: &[f64], du: &mut [f64], dpb: &mut [f64], bsz: usize) {
    let (n_in, n_io, n_rec, n_ctx) = (model.n_in(), model.n_io(), model.n_rec(), model.n_ctx());
    for b in 0..bsz {
        let (zb, dzb) = (&zt[b * n_in + n_io..(b + 1) * n_in], &dz[b * n_in + n_io..(b + 1) * n_in]);
        for c in model.contexts() {
            match &c.rec {
                Some(rec) => {
                    let dub = &mut du[b * n_rec + rec.start..b * n_rec + rec.end];
                    let (zc, dzc) = (&zb[c.ctx.clone()], &dzb[c.ctx.clone()]);
                    add_derivative_times(c.activation, zc, dzc, dub);
                }
                None => {
                    for k in c.ctx.clone() {
                        dpb[b * n_ctx + k] += dzb[k];
                    }
                }
            }
        }
    }
}

/// `du += act'(C) ⊙ dz` (the match is outside the loop so that it vectorises).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn add_derivative_times(act: Activation, c: &[f64], dz: &[f64], du: &mut [f64]) {
    let n = du.len().min(c.len()).min(dz.len());
    let (c, dz, du) = (&c[..n], &dz[..n], &mut du[..n]);
    match act {
        Activation::Sigmoid => {
            for i in 0..n {
                du[i] += c[i] * (1.0 - c[i]) * dz[i];
            }
        }
        Activation::Tanh => {
            for i in 0..n {
                du[i] += (1.0 - c[i] * c[i]) * dz[i];
            }
        }
        Activation::Exp => {
            for i in 0..n {
                du[i] += c[i] * dz[i];
            }
        }
    }
}

/// `dE/du(0)` of the learned groups, accumulated into the sequences' rows of `grad.init`.
fn initial_state_gradients(model: &MtrnnModel, batch: &Batch, ws: &Workspace, grad: &mut MtrnnParams) {
    let (n_in, n_io, n_rec, n_ctx) = (model.n_in(), model.n_io(), model.n_rec(), model.n_ctx());
    for b in 0..batch.batch {
        let z0 = &ws.z[b * n_in + n_io..(b + 1) * n_in];
        let dz0 = &ws.dz[b * n_in + n_io..(b + 1) * n_in];
        let row = grad.init.row_mut(batch.init_index[b]);
        for c in model.contexts() {
            let Some(ir) = &c.init else { continue };
            for (j, k) in ir.clone().zip(c.ctx.clone()) {
                let dact = c.activation.derivative_from_output(z0[k]);
                row[j] += match &c.rec {
                    Some(rec) => ws.du[b * n_rec + rec.start + (k - c.ctx.start)] + dact * dz0[k],
                    None => dact * (ws.dpb[b * n_ctx + k] + dz0[k]),
                };
            }
        }
    }
}

/// `dW_rec = sum_t da(t)^T z(t-1)`, `dW_out = sum_t do(t)^T C(t)` and the bias sums.
/// With `bias_summed` the fused pass has already summed `dE/db_rec` into `ws.db`.
fn weight_gradients(
    model: &MtrnnModel,
    batch: &Batch,
    ws: &mut Workspace,
    grad: &mut MtrnnParams,
    bias_summed: bool,
) {
    let (n_in, n_io, n_rec, n_ctx, n_out) =
        (model.n_in(), model.n_io(), model.n_rec(), model.n_ctx(), model.n_out());
    let rows = batch.steps.saturating_sub(1) * batch.batch;
    if rows == 0 {
        return;
    }
    if ws.f32_pass {
        let (z, g32) = (&ws.z32[..rows * n_in], &mut ws.g32);
        g32.resize(n_rec * n_in, 0.0);
        let (lhs, rhs) = ((&ws.da32[..], rows, n_rec, Op::T), (z, rows, n_in, Op::N));
        gemm(g32, n_rec, n_in, 1.0, lhs, rhs, 0.0, Parallelism::Sequential);
        widen_slice(g32, grad.w_rec.as_mut_slice());
    } else {
        let z = &ws.z[..rows * n_in];
        let (lhs, rhs) = ((&ws.da[..], rows, n_rec, Op::T), (z, rows, n_in, Op::N));
        gemm(grad.w_rec.as_mut_slice(), n_rec, n_in, 1.0, lhs, rhs, 0.0, Parallelism::Sequential);
    }
    simd(
        #[inline(always)]
        || {
            mask(grad.w_rec.as_mut_slice(), model.mask_rec.as_slice());
            if bias_summed {
                grad.b_rec.copy_from_slice(&ws.db);
            } else {
                column_sums(&ws.da, n_rec, &mut grad.b_rec);
            }
        },
    );
    if n_out > 0 {
        let c = &ws.z[batch.batch * n_in + n_io..];
        let (lhs, rhs) = ((&ws.dout[..], rows, n_out, n_out, Op::T), (c, rows, n_ctx, n_in, Op::N));
        gemm_strided(
            grad.w_out.as_mut_slice(),
            n_out,
            n_ctx,
            n_ctx,
            1.0,
            lhs,
            rhs,
            0.0,
            Parallelism::Sequential,
        );
        mask(grad.w_out.as_mut_slice(), model.mask_out.as_slice());
        column_sums(&ws.dout, n_out, &mut grad.b_out);
    }
    if !model.spec().bias {
        grad.b_rec.fill(0.0);
        grad.b_out.fill(0.0);
    }
}

#[inline(always)]
fn mask(g: &mut [f64], m: &[f64]) {
    g.iter_mut().zip(m).for_each(|(g, m)| *g *= m);
}

/// `out = sum of the rows` (the bias gradients); inlined into the SIMD context.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn column_sums(rows: &[f64], width: usize, out: &mut [f64]) {
    let out = &mut out[..width];
    out.fill(0.0);
    for r in rows.chunks_exact(width) {
        for c in 0..width {
            out[c] += r[c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mtrnn::test_batches::{weighted_batch, weighted_sequences};
    use crate::mtrnn::{InitConfig, InputMode, MtrnnSpec, forward};

    /// [`backward`] with the generic per-group [`backward_step`] at every step.
    fn generic_backward(
        model: &MtrnnModel,
        params: &MtrnnParams,
        batch: &Batch,
        ws: &mut Workspace,
    ) -> MtrnnParams {
        let mut grad = params.zeros_like();
        reset_grad(params, &mut grad);
        ws.du.fill(0.0);
        ws.dz.fill(0.0);
        ws.dpb.fill(0.0);
        for t in (1..batch.steps).rev() {
            backward_step(model, params, batch, ws, t);
        }
        initial_state_gradients(model, batch, ws, &mut grad);
        weight_gradients(model, batch, ws, &mut grad, false);
        grad
    }

    #[test]
    fn single_sequence_smtrnn_passes_agree_with_the_batched_passes() {
        // One sequence takes `run_step_single` and `backward_step_single` (vector-matrix
        // products in one SIMD context); the same sequence twice takes the batched gemm passes.
        // The pair's loss and gradient are twice the single ones, up to the rounding of sums
        // taken in another order (the finite-difference checks cover both paths).
        let spec = MtrnnSpec::preset("ch2-smtrnn").unwrap().with_extra_context(2, 4.0);
        let model = spec.validate().unwrap();
        assert!(uniform_activation(&model).is_none());
        let params = MtrnnParams::random(&model, 1, &InitConfig { seed: 5, ..Default::default() });
        let mut seq = weighted_sequences(&model, 7).swap_remove(0);
        seq.init_index = 0;
        let ratios: Vec<f64> = (0..model.n_io()).map(|i| [0.0, 0.5, 1.0][i % 3]).collect();
        let mode = InputMode::Mix(ratios);
        let run = |seqs: &[crate::mtrnn::Sequence]| {
            let batch = Batch::new(&model, seqs).unwrap();
            let mut ws = Workspace::new();
            let loss = forward(&model, &params, &batch, &mode, &mut ws).unwrap();
            let mut grad = params.zeros_like();
            backward(&model, &params, &batch, &mut ws, &mut grad);
            (loss, grad)
        };
        let (single_loss, single) = run(std::slice::from_ref(&seq));
        let (pair_loss, pair) = run(&[seq.clone(), seq]);
        assert!(
            (pair_loss - 2.0 * single_loss).abs() <= 1e-12 * pair_loss.abs(),
            "{pair_loss} {single_loss}"
        );
        for ((name, one), (_, two)) in single.tensors().iter().zip(pair.tensors()) {
            let scale = two.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = one.iter().zip(two).fold(0.0f64, |m, (a, b)| m.max((2.0 * a - b).abs()));
            assert!(scale > 0.0 || *name == "b_rec" || *name == "b_out", "tensor {name} is all zero");
            assert!(worst <= 1e-12 * scale, "tensor {name}: differs by {worst:e} (scale {scale:e})");
        }
    }

    #[test]
    fn fused_backward_gives_the_generic_gradient() {
        // The fused pass performs the generic pass's operations in the same order, so the
        // gradients agree exactly (ch2 of Table 2.3, a mixed input mode, weighted errors),
        // except the bias gradient: the fused pass sums `da` over steps from the last one
        // back, the generic pass from the first, so the two sums differ by rounding only.
        let model = MtrnnSpec::preset("ch2").unwrap().validate().unwrap();
        assert!(uniform_activation(&model).is_some());
        let params = MtrnnParams::random(&model, 4, &InitConfig { seed: 3, ..Default::default() });
        let batch = weighted_batch(&model, 5);
        let ratios: Vec<f64> = (0..model.n_io()).map(|i| [0.0, 0.4, 1.0][i % 3]).collect();
        let mode = InputMode::Mix(ratios);
        let mut ws = Workspace::new();
        forward(&model, &params, &batch, &mode, &mut ws).unwrap();
        let mut fused = params.zeros_like();
        backward(&model, &params, &batch, &mut ws, &mut fused);
        let generic = generic_backward(&model, &params, &batch, &mut ws);
        for ((name, f), (_, g)) in fused.tensors().iter().zip(generic.tensors()) {
            if *name == "b_rec" {
                let scale = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let worst = f.iter().zip(g).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                // 32 rows summed: reordering moves each sum by a few ulp of the largest term.
                assert!(worst <= 1e-14 * scale, "b_rec differs by {worst:e} (scale {scale:e})");
            } else {
                assert_eq!(*f, g, "tensor {name}");
            }
        }
    }

    #[test]
    fn f32_products_give_the_f64_gradient_to_single_precision() {
        // The f32 products round their operands to 24 bits; everything else stays f64, so the
        // loss and every gradient tensor agree with the all-f64 pass to a few times 2^-24 of
        // their scale (measured: loss 1.5e-9 / 2.1e-9 relative, the worst tensor entry 1.7e-7
        // / 2.1e-7 of its tensor's largest), and differ (the f32 path ran) by more than f64
        // rounding. A wrong f32 operand or a missed conversion moves them by O(1).
        use crate::mtrnn::Products;
        for (preset, seed) in [("ch2", 3), ("ch3", 4)] {
            let model = MtrnnSpec::preset(preset).unwrap().validate().unwrap();
            assert!(uniform_activation(&model).is_some());
            let params = MtrnnParams::random(&model, 4, &InitConfig { seed, ..Default::default() });
            let batch = weighted_batch(&model, seed + 10);
            let ratios: Vec<f64> = (0..model.n_io()).map(|i| [0.0, 0.4, 1.0][i % 3]).collect();
            let mode = InputMode::Mix(ratios);
            let run = |products| pass_in(products, (&model, &params), &batch, &mode);
            let (loss64, grad64, pass64) = run(Products::F64);
            let (loss32, grad32, pass32) = run(Products::F32);
            assert!(pass32 && !pass64, "{preset}: the f32 products did not run");
            assert_single_precision(preset, (loss32, &grad32), (loss64, &grad64), 2e-6);
        }
    }

    /// One forward and backward pass in `products`: the loss, the gradient and whether the
    /// products ran in `f32`.
    fn pass_in(
        products: crate::mtrnn::Products,
        (model, params): (&MtrnnModel, &MtrnnParams),
        batch: &Batch,
        mode: &InputMode,
    ) -> (f64, MtrnnParams, bool) {
        let mut ws = Workspace::with_products(products);
        let loss = forward(model, params, batch, mode, &mut ws).unwrap();
        let mut grad = params.zeros_like();
        backward(model, params, batch, &mut ws, &mut grad);
        (loss, grad, ws.f32_pass)
    }

    /// `f32` against `f64`: the loss to 1e-7 relative, every gradient tensor to `tol` of its
    /// largest entry, and some tensor differing by more than f64 rounding (the f32 path ran).
    fn assert_single_precision(
        label: &str,
        (loss32, grad32): (f64, &MtrnnParams),
        (loss64, grad64): (f64, &MtrnnParams),
        tol: f64,
    ) {
        let rel = (loss32 - loss64).abs() / loss64.abs();
        assert!(rel <= 1e-7, "{label}: loss {loss32} against {loss64} ({rel:e})");
        let mut largest = 0.0f64;
        for ((name, a), (_, b)) in grad32.tensors().iter().zip(grad64.tensors()) {
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(worst <= tol * scale, "{label} {name}: differs by {worst:e} (scale {scale:e})");
            if scale > 0.0 {
                largest = largest.max(worst / scale);
            }
        }
        assert!(largest > 1e-12, "{label}: the gradients are those of the f64 pass");
    }

    #[test]
    fn f32_single_products_give_one_sequences_f64_gradient_to_single_precision_and_f32_leaves_it_f64() {
        // One closed-loop-mixed sequence of 300 steps (the crank's fine-tuning is one of 979):
        // `f32-single` runs the one-row products in f32 and agrees with f64 to single
        // precision (the padded f32 panels of 96 columns included; measured: loss 2.8e-10 /
        // 2.0e-10 relative, the worst tensor entry 6.6e-7 / 4.1e-7 of its tensor's largest,
        // ch2 / ch3); plain `f32` leaves a single sequence in f64, bit for bit (the cells on
        // record were made so).
        use crate::mtrnn::{Products, Sequence};
        for (preset, seed) in [("ch2", 5), ("ch3", 6)] {
            let model = MtrnnSpec::preset(preset).unwrap().validate().unwrap();
            let params = MtrnnParams::random(&model, 1, &InitConfig { seed, ..Default::default() });
            let (n, steps) = (model.n_io(), 300);
            let wave = |k: usize| 0.5 + 0.35 * ((k % n) as f64 * 0.7 + (k / n) as f64 * 0.05).sin();
            let seq = Sequence {
                targets: crate::matrix::Matrix::from_vec(steps, n, (0..steps * n).map(wave).collect())
                    .unwrap(),
                weights: None,
                init_index: 0,
            };
            let batch = Batch::new(&model, &[seq]).unwrap();
            let mode = InputMode::Mix(vec![0.2; n]);
            let run = |products| pass_in(products, (&model, &params), &batch, &mode);
            let (loss64, grad64, pass64) = run(Products::F64);
            let (loss32, grad32, pass32) = run(Products::F32);
            let (loss_s, grad_s, pass_s) = run(Products::F32Single);
            assert!(!pass64 && !pass32 && pass_s, "{preset}: which passes ran f32");
            assert_eq!(loss32.to_bits(), loss64.to_bits(), "{preset}: f32 kept one sequence f64");
            for ((name, a), (_, b)) in grad32.tensors().iter().zip(grad64.tensors()) {
                assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()), "{preset} {name}");
            }
            assert_single_precision(preset, (loss_s, &grad_s), (loss64, &grad64), 5e-6);
        }
    }
}
