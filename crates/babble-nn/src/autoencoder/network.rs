//! The passes of a fully connected sigmoid network over one flat parameter vector: forward,
//! backward (gradient), the R-operator (forward-mode `J v`) and the Gauss-Newton product.
//!
//! Layer `l` maps `h_l` (batch x `n_l`) to `h_{l+1}` with (eq. 3.1)
//!
//! ```text
//! z_{l+1} = h_l W_l^T + 1 b_l^T,     h_{l+1} = sigma(z_{l+1}),     sigma(z) = 1 / (1 + e^-z)
//! ```
//!
//! The Jacobian `J = d z_L / d theta` is taken at the output *pre-activation* `z_L`, so that the
//! loss `L(z_L)` carries all output non-linearity and its curvature `H_L = d^2 L / d z_L^2` is
//! diagonal. The R-operator (Pearlmutter 1994) propagates a direction `v = (V_W, v_b)`:
//!
//! ```text
//! R{z_{l+1}} = R{h_l} W_l^T + h_l V_W^T + 1 v_b^T,     R{h_{l+1}} = h_{l+1}(1 - h_{l+1}) R{z_{l+1}}
//! ```
//!
//! with `R{h_0} = 0`, and the Gauss-Newton product of Martens (2010), the `B` of eq. 3.2 before
//! the damping of eq. 3.3, is `G v = J^T H_L J v`: a forward R-pass, the loss curvature, and the
//! ordinary backward pass seeded with `H_L R{z_L}` instead of the output error.
//!
//! Parameters are one flat vector: for each layer the weights `W_l` (`n_{l+1} x n_l`, row-major)
//! then the bias `b_l` (`n_{l+1}`), so that CG works on plain vectors. Every pass is generic over
//! the [`Scalar`] it computes in: `f64` (the model's own parameters, the gradient checks) or `f32`
//! (the optimisers' large products, [`super::Precision`]).

pub use super::scalar::Scalar;
use crate::matrix::{Op, Parallelism, gemm, lane_sum, simd};

/// Where each layer's weights and bias sit in the flat parameter vector.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    sizes: Vec<usize>,
    offsets: Vec<usize>,
    len: usize,
}

impl Layout {
    /// The layout of a network with these layer widths (input first). At least two widths.
    pub fn new(sizes: &[usize]) -> Self {
        let mut offsets = Vec::with_capacity(sizes.len());
        let mut len = 0;
        for w in sizes.windows(2) {
            offsets.push(len);
            len += w[1] * w[0] + w[1];
        }
        Self { sizes: sizes.to_vec(), offsets, len }
    }

    /// Layer widths, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Number of weight layers (`sizes.len() - 1`).
    pub fn layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Total number of parameters.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the network has no parameters.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `(inputs, outputs)` of weight layer `l`.
    pub fn dims(&self, l: usize) -> (usize, usize) {
        (self.sizes[l], self.sizes[l + 1])
    }

    /// Range of weight layer `l`'s weights in the flat vector.
    pub fn weight_range(&self, l: usize) -> std::ops::Range<usize> {
        let (i, o) = self.dims(l);
        self.offsets[l]..self.offsets[l] + o * i
    }

    /// Range of weight layer `l`'s bias in the flat vector.
    pub fn bias_range(&self, l: usize) -> std::ops::Range<usize> {
        let end = self.weight_range(l).end;
        end..end + self.sizes[l + 1]
    }

    /// `(W_l, b_l)` as slices of `theta`.
    pub fn layer<'a, S>(&self, theta: &'a [S], l: usize) -> (&'a [S], &'a [S]) {
        (&theta[self.weight_range(l)], &theta[self.bias_range(l)])
    }

    /// `(W_l, b_l)` as mutable slices of `theta`.
    pub fn layer_mut<'a, S>(&self, theta: &'a mut [S], l: usize) -> (&'a mut [S], &'a mut [S]) {
        let (w, b) = (self.weight_range(l), self.bias_range(l));
        let (head, tail) = theta[w.start..b.end].split_at_mut(w.len());
        (head, tail)
    }
}

pub use crate::math::{sigmoid, softplus};

/// The training loss on the output layer, as a function of its pre-activation `z_L`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// Bernoulli cross-entropy `sum softplus(z) - t z` (the matching loss of sigmoid outputs,
    /// used by Martens 2010 for his deep autoencoders). Curvature `y(1-y)`.
    #[default]
    CrossEntropy,
    /// Half squared error `0.5 sum (y - t)^2` with `y = sigma(z)`. Gauss-Newton curvature
    /// `(y(1-y))^2` (squared error is linear-output-matching in `y`, not in `z`).
    SquaredError,
}

impl Loss {
    /// Per-element loss given pre-activation `z`, output `y = sigma(z)` and target `t`.
    #[inline(always)]
    fn value<S: Scalar>(self, z: S, y: S, t: S) -> S {
        match self {
            Loss::CrossEntropy => S::softplus(z) - t * z,
            Loss::SquaredError => {
                let e = y - t;
                S::from_f64(0.5) * e * e
            }
        }
    }

    /// `dL/dz` per element.
    fn dz<S: Scalar>(self, y: S, t: S) -> S {
        match self {
            Loss::CrossEntropy => y - t,
            Loss::SquaredError => (y - t) * y * (S::ONE - y),
        }
    }

    /// Gauss-Newton curvature `H_L` per element (diagonal, non-negative).
    pub fn curvature<S: Scalar>(self, y: S) -> S {
        match self {
            Loss::CrossEntropy => y * (S::ONE - y),
            Loss::SquaredError => {
                let s = y * (S::ONE - y);
                s * s
            }
        }
    }
}

/// The activations of one batch: `h[0]` the input, `h[l]` the output of weight layer `l - 1`,
/// plus the output pre-activation `z_L`. Reused between calls (the mutable half of the model).
#[derive(Clone, Debug, Default)]
pub struct Activations<S = f64> {
    batch: usize,
    h: Vec<Vec<S>>,
    z_out: Vec<S>,
}

impl<S: Scalar> Activations<S> {
    /// Number of cases in the last forward pass.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// The network output `h_L` (batch x `n_L`, row-major).
    pub fn output(&self) -> &[S] {
        self.h.last().map_or(&[], |h| h.as_slice())
    }

    /// The output pre-activation `z_L`.
    pub fn output_preactivation(&self) -> &[S] {
        &self.z_out
    }

    /// Activation of layer `l` (`0` = input).
    pub fn layer(&self, l: usize) -> &[S] {
        &self.h[l]
    }

    fn resize(&mut self, layout: &Layout, batch: usize) {
        self.batch = batch;
        self.h.resize(layout.sizes.len(), Vec::new());
        for (h, &n) in self.h.iter_mut().zip(&layout.sizes) {
            h.resize(batch * n, S::ZERO);
        }
        self.z_out.resize(batch * layout.sizes[layout.layers()], S::ZERO);
    }
}

/// `out = input W^T + 1 b^T` for a batch (`input` is batch x `n_in`, `out` batch x `n_out`).
fn affine_step<S: Scalar>(out: &mut [S], input: &[S], w: &[S], b: &[S], batch: usize, par: Parallelism) {
    let (n_out, n_in) = (b.len(), w.len() / b.len().max(1));
    for row in out.chunks_exact_mut(n_out) {
        row.copy_from_slice(b);
    }
    gemm(out, batch, n_out, S::ONE, (input, batch, n_in, Op::N), (w, n_out, n_in, Op::T), S::ONE, par);
}

/// Forward pass of the whole network on `batch` cases of `input` (batch x `n_0`).
pub fn forward<S: Scalar>(
    layout: &Layout,
    theta: &[S],
    input: &[S],
    batch: usize,
    acts: &mut Activations<S>,
    par: Parallelism,
) {
    acts.resize(layout, batch);
    acts.h[0].copy_from_slice(input);
    for l in 0..layout.layers() {
        let (w, b) = layout.layer(theta, l);
        let (done, rest) = acts.h.split_at_mut(l + 1);
        let out = &mut rest[0];
        affine_step(out, &done[l], w, b, batch, par);
        if l + 1 == layout.layers() {
            acts.z_out.copy_from_slice(out);
        }
        S::sigmoid_in_place(out);
    }
}

/// Propagates `input` through weight layers `from..to` only (e.g. the encoder half), returning
/// the activation of layer `to`.
pub(crate) fn propagate<S: Scalar>(
    layout: &Layout,
    theta: &[S],
    layers: std::ops::Range<usize>,
    input: &[S],
    batch: usize,
    par: Parallelism,
) -> Vec<S> {
    let mut h = input.to_vec();
    for l in layers {
        let (w, b) = layout.layer(theta, l);
        let mut out = vec![S::ZERO; batch * layout.sizes[l + 1]];
        affine_step(&mut out, &h, w, b, batch, par);
        S::sigmoid_in_place(&mut out);
        h = out;
    }
    h
}

/// Mean loss per case over the batch of the last forward pass (each term in `S`, summed in `f64`).
pub fn batch_loss<S: Scalar>(loss: Loss, acts: &Activations<S>, target: &[S]) -> f64 {
    let (z, y) = (acts.output_preactivation(), acts.output());
    let n = z.len().min(y.len()).min(target.len());
    // `value` is inlined and its `match` hoisted out of the loop, which then vectorises.
    let total = simd(
        #[inline(always)]
        || {
            lane_sum(
                n,
                #[inline(always)]
                |i| loss.value(z[i], y[i], target[i]).to_f64(),
            )
        },
    );
    total / acts.batch.max(1) as f64
}

/// Writes the output error `dL/dz_L / batch` (the seed of the backward pass of the mean loss).
pub fn output_error<S: Scalar>(loss: Loss, acts: &Activations<S>, target: &[S], delta: &mut Vec<S>) {
    let scale = S::from_f64(1.0 / acts.batch.max(1) as f64);
    delta.clear();
    delta.extend(acts.output().iter().zip(target).map(|(&y, &t)| loss.dz(y, t) * scale));
}

/// `x`, or 0 when `|x|` is below [`Scalar::FLUSH_BELOW`] (1e-150 in `f64`, 1e-30 in `f32`):
/// saturated sigmoids otherwise fill the error signals of the backward and R passes with
/// subnormal numbers, on which x86 arithmetic is ~100x slower; anything this small contributes
/// nothing to a sum of normal-sized terms.
#[inline(always)]
fn flush_subnormal<S: Scalar>(x: S) -> S {
    if x.abs() < S::FLUSH_BELOW { S::ZERO } else { x }
}

/// Ping-pong buffers for the backward and R passes.
#[derive(Clone, Debug, Default)]
pub struct Scratch<S = f64> {
    a: Vec<S>,
    b: Vec<S>,
    sq_delta: Vec<S>,
    sq_h: Vec<S>,
}

/// Adds `sum over rows of delta` to `gb`, `delta` being batch x `gb.len()`.
fn add_column_sums<S: Scalar>(gb: &mut [S], delta: &[S]) {
    for row in delta.chunks_exact(gb.len()) {
        gb.iter_mut().zip(row).for_each(|(g, &d)| *g += d);
    }
}

/// `delta_prev = (delta W) * h (1 - h)`: the error one layer down.
fn backward_step<S: Scalar>(
    delta_prev: &mut Vec<S>,
    delta: &[S],
    w: &[S],
    h: &[S],
    batch: usize,
    dims: (usize, usize),
    par: Parallelism,
) {
    let (n_in, n_out) = dims;
    delta_prev.resize(batch * n_in, S::ZERO);
    gemm(
        delta_prev,
        batch,
        n_in,
        S::ONE,
        (delta, batch, n_out, Op::N),
        (w, n_out, n_in, Op::N),
        S::ZERO,
        par,
    );
    simd(
        #[inline(always)]
        || delta_prev.iter_mut().zip(h).for_each(|(d, &y)| *d = flush_subnormal(*d * y * (S::ONE - y))),
    );
}

/// Backward pass: `grad = J^T delta_out`, `delta_out` being `dL/dz_L` for each case (batch x
/// `n_L`), consumed. When `fisher_diag` is given it receives `batch * sum_i (J_i^T delta_i)^2`,
/// the diagonal of the empirical Fisher of the mean loss (Martens' preconditioner), when
/// `delta_out` is the error of the mean loss.
#[allow(clippy::too_many_arguments)]
pub fn backward<S: Scalar>(
    layout: &Layout,
    theta: &[S],
    acts: &Activations<S>,
    delta_out: &mut Vec<S>,
    grad: &mut [S],
    mut fisher_diag: Option<&mut [S]>,
    scratch: &mut Scratch<S>,
    par: Parallelism,
) {
    let batch = acts.batch;
    std::mem::swap(&mut scratch.a, delta_out);
    for l in (0..layout.layers()).rev() {
        let (n_in, n_out) = layout.dims(l);
        let h = &acts.h[l];
        let (gw, gb) = layout.layer_mut(grad, l);
        gemm(
            gw,
            n_out,
            n_in,
            S::ONE,
            (&scratch.a, batch, n_out, Op::T),
            (h, batch, n_in, Op::N),
            S::ZERO,
            par,
        );
        gb.fill(S::ZERO);
        add_column_sums(gb, &scratch.a);
        if let Some(diag) = fisher_diag.as_deref_mut() {
            fisher_step(
                layout,
                l,
                diag,
                &scratch.a,
                h,
                batch,
                (&mut scratch.sq_delta, &mut scratch.sq_h),
                par,
            );
        }
        if l > 0 {
            let (w, _) = layout.layer(theta, l);
            backward_step(&mut scratch.b, &scratch.a, w, h, batch, (n_in, n_out), par);
            std::mem::swap(&mut scratch.a, &mut scratch.b);
        }
    }
    std::mem::swap(&mut scratch.a, delta_out);
}

/// One layer of the empirical-Fisher diagonal: `diag_W = batch (delta^2)^T (h^2)`.
#[allow(clippy::too_many_arguments)]
fn fisher_step<S: Scalar>(
    layout: &Layout,
    l: usize,
    diag: &mut [S],
    delta: &[S],
    h: &[S],
    batch: usize,
    (sq_delta, sq_h): (&mut Vec<S>, &mut Vec<S>),
    par: Parallelism,
) {
    let (n_in, n_out) = layout.dims(l);
    let scale = S::from_f64(batch as f64);
    sq_delta.clear();
    sq_delta.extend(delta.iter().map(|&d| d * d));
    sq_h.clear();
    sq_h.extend(h.iter().map(|&x| x * x));
    let (dw, db) = layout.layer_mut(diag, l);
    gemm(dw, n_out, n_in, scale, (sq_delta, batch, n_out, Op::T), (sq_h, batch, n_in, Op::N), S::ZERO, par);
    db.fill(S::ZERO);
    add_column_sums(db, sq_delta);
    db.iter_mut().for_each(|x| *x *= scale);
}

/// Forward R-pass: writes `R{z_L} = J v` (batch x `n_L`) into `rz_out` for the batch of the
/// last forward pass.
pub fn r_forward<S: Scalar>(
    layout: &Layout,
    theta: &[S],
    v: &[S],
    acts: &Activations<S>,
    rz_out: &mut Vec<S>,
    scratch: &mut Scratch<S>,
    par: Parallelism,
) {
    let batch = acts.batch;
    for l in 0..layout.layers() {
        let (n_in, n_out) = layout.dims(l);
        let (vw, vb) = layout.layer(v, l);
        scratch.b.resize(batch * n_out, S::ZERO);
        affine_step(&mut scratch.b, &acts.h[l], vw, vb, batch, par);
        if l > 0 {
            let (w, _) = layout.layer(theta, l);
            gemm(
                &mut scratch.b,
                batch,
                n_out,
                S::ONE,
                (&scratch.a, batch, n_in, Op::N),
                (w, n_out, n_in, Op::T),
                S::ONE,
                par,
            );
        }
        if l + 1 < layout.layers() {
            let h = &acts.h[l + 1];
            simd(
                #[inline(always)]
                || {
                    scratch
                        .b
                        .iter_mut()
                        .zip(h)
                        .for_each(|(r, &y)| *r = flush_subnormal(*r * y * (S::ONE - y)))
                },
            );
        }
        std::mem::swap(&mut scratch.a, &mut scratch.b);
    }
    rz_out.clear();
    rz_out.extend_from_slice(&scratch.a);
}

/// Gauss-Newton product of the mean loss, `out = (1/batch) sum_i J_i^T H_L J_i v`, on the batch
/// of the last forward pass. `rz` is a reusable buffer.
#[allow(clippy::too_many_arguments)]
pub fn gauss_newton_product<S: Scalar>(
    layout: &Layout,
    theta: &[S],
    loss: Loss,
    acts: &Activations<S>,
    v: &[S],
    out: &mut [S],
    rz: &mut Vec<S>,
    scratch: &mut Scratch<S>,
    par: Parallelism,
) {
    r_forward(layout, theta, v, acts, rz, scratch, par);
    let scale = S::from_f64(1.0 / acts.batch.max(1) as f64);
    rz.iter_mut().zip(acts.output()).for_each(|(r, &y)| *r *= loss.curvature(y) * scale);
    backward(layout, theta, acts, rz, out, None, scratch, par);
}
