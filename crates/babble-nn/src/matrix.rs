//! Dense row-major matrices of `f64`, with products delegated to `faer`.
//!
//! babble's networks never touch `faer` directly: its API moves between versions, so every
//! product goes through [`gemm`] (and the [`Matrix`] methods built on it). A matrix here is a
//! plain `Vec<f64>` in row-major order, so a batch of states is `batch x nodes` and a weight
//! matrix is `out x in`; `C = alpha * op(A) op(B) + beta * C` with `op` the identity or the
//! transpose, as in BLAS. [`gemm`] takes `f32` slices too (any [`Real`]), for the
//! autoencoder's single-precision passes.
//!
//! ```
//! use babble_nn::matrix::{Matrix, Op};
//! let a = Matrix::from_rows(&[&[1.0, 2.0], &[3.0, 4.0]]);
//! let b = Matrix::from_rows(&[&[1.0], &[1.0]]);
//! let mut c = Matrix::zeros(2, 1);
//! c.gemm(1.0, &a, Op::N, &b, Op::N, 0.0);
//! assert_eq!(c.as_slice(), &[3.0, 7.0]);
//! ```

use faer::{Accum, MatMut, MatRef, Par};

/// Whether an operand enters a product as is or transposed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// Use the matrix as stored.
    N,
    /// Use its transpose.
    T,
}

/// How many threads one product may use. Networks train single-threaded (one thread per
/// network, runs in parallel); the autoencoder's large products may use several.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// One thread (deterministic and the default).
    #[default]
    Sequential,
    /// Up to this many threads from the global rayon pool.
    Threads(usize),
}

impl Parallelism {
    fn to_faer(self) -> Par {
        match self {
            Parallelism::Sequential => Par::Seq,
            Parallelism::Threads(n) if n <= 1 => Par::Seq,
            Parallelism::Threads(n) => Par::rayon(n),
        }
    }
}

/// A dense row-major matrix.
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Matrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Matrix {
    /// A `rows x cols` matrix of zeros.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Self { rows, cols, data: vec![0.0; rows * cols] }
    }

    /// A `rows x cols` matrix filled with `value`.
    pub fn filled(rows: usize, cols: usize, value: f64) -> Self {
        Self { rows, cols, data: vec![value; rows * cols] }
    }

    /// Wraps row-major `data`; `None` when its length is not `rows * cols`.
    pub fn from_vec(rows: usize, cols: usize, data: Vec<f64>) -> Option<Self> {
        (data.len() == rows * cols).then_some(Self { rows, cols, data })
    }

    /// Builds a matrix from equal-length rows (panics on ragged rows: for literals in tests).
    pub fn from_rows(rows: &[&[f64]]) -> Self {
        let cols = rows.first().map_or(0, |r| r.len());
        assert!(rows.iter().all(|r| r.len() == cols), "ragged rows");
        let data = rows.iter().flat_map(|r| r.iter().copied()).collect();
        Self { rows: rows.len(), cols, data }
    }

    /// The identity of size `n`.
    pub fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n, n);
        for i in 0..n {
            m[(i, i)] = 1.0;
        }
        m
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// `(rows, cols)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.rows, self.cols)
    }

    /// The row-major data.
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The row-major data, mutable.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.data
    }

    /// Consumes the matrix, returning its row-major data.
    pub fn into_vec(self) -> Vec<f64> {
        self.data
    }

    /// Row `r` as a slice.
    pub fn row(&self, r: usize) -> &[f64] {
        &self.data[r * self.cols..(r + 1) * self.cols]
    }

    /// Row `r` as a mutable slice.
    pub fn row_mut(&mut self, r: usize) -> &mut [f64] {
        &mut self.data[r * self.cols..(r + 1) * self.cols]
    }

    /// Sets every entry to `value`.
    pub fn fill(&mut self, value: f64) {
        self.data.fill(value);
    }

    /// The transpose, as a new matrix.
    pub fn transpose(&self) -> Self {
        let mut t = Self::zeros(self.cols, self.rows);
        for r in 0..self.rows {
            for c in 0..self.cols {
                t.data[c * self.rows + r] = self.data[r * self.cols + c];
            }
        }
        t
    }

    /// `self = alpha * op(a) op(b) + beta * self`, single-threaded.
    ///
    /// Panics when the shapes do not agree (a programming error, not a data error).
    pub fn gemm(&mut self, alpha: f64, a: &Matrix, op_a: Op, b: &Matrix, op_b: Op, beta: f64) {
        self.gemm_par(alpha, a, op_a, b, op_b, beta, Parallelism::Sequential);
    }

    /// [`Matrix::gemm`] with an explicit thread budget.
    #[allow(clippy::too_many_arguments)]
    pub fn gemm_par(
        &mut self,
        alpha: f64,
        a: &Matrix,
        op_a: Op,
        b: &Matrix,
        op_b: Op,
        beta: f64,
        par: Parallelism,
    ) {
        let (rows, cols) = (self.rows, self.cols);
        gemm(
            &mut self.data,
            rows,
            cols,
            alpha,
            (&a.data, a.rows, a.cols, op_a),
            (&b.data, b.rows, b.cols, op_b),
            beta,
            par,
        );
    }

    /// `op(a) op(b)` as a new matrix.
    pub fn product(a: &Matrix, op_a: Op, b: &Matrix, op_b: Op) -> Matrix {
        let rows = if op_a == Op::N { a.rows } else { a.cols };
        let cols = if op_b == Op::N { b.cols } else { b.rows };
        let mut c = Matrix::zeros(rows, cols);
        c.gemm(1.0, a, op_a, b, op_b, 0.0);
        c
    }
}

impl std::ops::Index<(usize, usize)> for Matrix {
    type Output = f64;
    fn index(&self, (r, c): (usize, usize)) -> &f64 {
        &self.data[r * self.cols + c]
    }
}

impl std::ops::IndexMut<(usize, usize)> for Matrix {
    fn index_mut(&mut self, (r, c): (usize, usize)) -> &mut f64 {
        &mut self.data[r * self.cols + c]
    }
}

/// The floating-point types the products run in: `f64` everywhere by default, `f32` for the
/// autoencoder's passes when asked ([`crate::autoencoder::Precision`]), where 16-lane vectors
/// double faer's throughput.
pub trait Real:
    faer::traits::ComplexField
    + Copy
    + Default
    + PartialOrd
    + Send
    + Sync
    + std::fmt::Debug
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::Neg<Output = Self>
    + std::ops::AddAssign
    + std::ops::MulAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// `x` rounded to this type.
    fn from_f64(x: f64) -> Self;
    /// `self` as `f64` (exact).
    fn to_f64(self) -> f64;
    /// `|self|`.
    fn abs(self) -> Self;
    /// `self * a + b` with one rounding (a fused multiply-add inside a [`simd`] context).
    fn fma(self, a: Self, b: Self) -> Self;
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn fma(self, a: Self, b: Self) -> Self {
        self.mul_add(a, b)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn fma(self, a: Self, b: Self) -> Self {
        self.mul_add(a, b)
    }
}

/// Runs `f` compiled for the best instruction set of this CPU (AVX2 + FMA where present), so
/// that the element-wise loops inlined into it vectorise; results do not depend on the choice
/// beyond rounding of fused multiply-adds.
#[inline(always)]
pub(crate) fn simd<R>(f: impl FnOnce() -> R) -> R {
    pulp::Arch::new().dispatch(f)
}

/// `out = src` rounded to `S`, reusing `out`'s allocation.
pub(crate) fn round_into<S: Real>(src: &[f64], out: &mut Vec<S>) {
    out.clear();
    out.resize(src.len(), S::ZERO);
    simd(
        #[inline(always)]
        || round_slice(src, out),
    );
}

/// `out[i] = src[i]` rounded to `S` (inlined into the SIMD context it is called from).
#[inline(always)]
pub(crate) fn round_slice<S: Real>(src: &[f64], out: &mut [S]) {
    for (o, &x) in out.iter_mut().zip(src) {
        *o = S::from_f64(x);
    }
}

/// `out[i] = src[i]` as `f64` (exact): the way back from [`round_slice`]'s type.
pub(crate) fn widen_slice<S: Real>(src: &[S], out: &mut [f64]) {
    for (o, &x) in out.iter_mut().zip(src) {
        *o = x.to_f64();
    }
}

/// A row-major operand of [`gemm`]: `(data, rows, cols, op)` as stored, before `op`.
pub(crate) type Operand<'a, S = f64> = (&'a [S], usize, usize, Op);

fn view<'a, S: Real>((data, rows, cols, op): Operand<'a, S>) -> MatRef<'a, S> {
    let m = MatRef::from_row_major_slice(data, rows, cols);
    match op {
        Op::N => m,
        Op::T => m.transpose(),
    }
}

/// `c = alpha * op(a) op(b) + beta * c` on row-major slices, `c` being `rows x cols`.
///
/// `beta = 0` overwrites `c` without reading it (so stale NaNs in a buffer do not leak).
/// Panics when the shapes do not agree.
#[allow(clippy::too_many_arguments)]
pub fn gemm<S: Real>(
    c: &mut [S],
    rows: usize,
    cols: usize,
    alpha: S,
    a: Operand<'_, S>,
    b: Operand<'_, S>,
    beta: S,
    par: Parallelism,
) {
    assert_eq!(c.len(), rows * cols, "gemm: output buffer has the wrong length");
    assert_eq!(a.0.len(), a.1 * a.2, "gemm: lhs buffer has the wrong length");
    assert_eq!(b.0.len(), b.1 * b.2, "gemm: rhs buffer has the wrong length");
    let (lhs, rhs) = (view(a), view(b));
    let accum = if beta == S::ZERO {
        Accum::Replace
    } else {
        if beta != S::ONE {
            c.iter_mut().for_each(|x| *x *= beta);
        }
        Accum::Add
    };
    let dst: MatMut<'_, S> = MatMut::from_row_major_slice_mut(c, rows, cols);
    let par = worth_threads(par, rows * cols * lhs.ncols());
    faer::linalg::matmul::matmul(dst, accum, lhs, rhs, alpha, par.to_faer());
}

/// Products with fewer multiply-adds than this run on one thread whatever the budget: waking
/// and joining a second thread costs more than it saves on them (the autoencoder's inner
/// 50-25-15 layers at a 256-image batch).
const MIN_THREADED_MACS: usize = 1 << 20;

/// `par`, or sequential for a product of `macs` multiply-adds below [`MIN_THREADED_MACS`].
fn worth_threads(par: Parallelism, macs: usize) -> Parallelism {
    if macs < MIN_THREADED_MACS { Parallelism::Sequential } else { par }
}

/// A row-major operand with an explicit row stride (a column block of a wider matrix):
/// `(data, rows, cols, row_stride, op)`, `data` starting at the block's first entry.
pub(crate) type StridedOperand<'a> = (&'a [f64], usize, usize, usize, Op);

fn strided_view<'a>((data, rows, cols, stride, op): StridedOperand<'a>) -> MatRef<'a, f64> {
    assert!(rows == 0 || data.len() >= (rows - 1) * stride + cols, "gemm_strided: operand too short");
    let m = MatRef::from_row_major_slice_with_stride(data, rows, cols, stride);
    match op {
        Op::N => m,
        Op::T => m.transpose(),
    }
}

/// [`gemm`] on column blocks: `c` is `rows x cols` with row stride `c_stride` (`beta` is 0 or 1:
/// 0 overwrites, 1 accumulates). Panics when the shapes do not agree.
#[allow(clippy::too_many_arguments)]
pub(crate) fn gemm_strided(
    c: &mut [f64],
    rows: usize,
    cols: usize,
    c_stride: usize,
    alpha: f64,
    a: StridedOperand<'_>,
    b: StridedOperand<'_>,
    beta: f64,
    par: Parallelism,
) {
    assert!(beta == 0.0 || beta == 1.0, "gemm_strided: beta must be 0 or 1");
    assert!(rows == 0 || c.len() >= (rows - 1) * c_stride + cols, "gemm_strided: output too short");
    let (lhs, rhs) = (strided_view(a), strided_view(b));
    let accum = if beta == 0.0 { Accum::Replace } else { Accum::Add };
    // faer 0.24.4's `from_row_major_slice_with_stride_mut` swaps the strides (it builds a
    // column-major view), so the row-major block is built as a transposed column-major one.
    let dst = MatMut::from_column_major_slice_with_stride_mut(c, cols, rows, c_stride).transpose_mut();
    let par = worth_threads(par, rows * cols * lhs.ncols());
    faer::linalg::matmul::matmul(dst, accum, lhs, rhs, alpha, par.to_faer());
}

/// Rounds a row length up to a whole number of 8-wide vectors (the padded leading dimension
/// of [`vecmat_padded`] operands).
pub(crate) fn padded_len(n: usize) -> usize {
    n.div_ceil(8) * 8
}

/// Copies the row-major `rows x cols` matrix `m` (or its transpose, `op = Op::T`) into `out`
/// with its rows zero-padded to [`padded_len`] columns, in the panel layout [`vecmat_padded`]
/// reads: the padded matrix cut into its column blocks ([`column_blocks_of`]), each block
/// stored row by row and contiguous, so that the product streams through memory once in
/// order. Each entry is rounded to `S` (exact for `f64`).
pub(crate) fn pad_rows<S: Real>(m: &[f64], rows: usize, cols: usize, op: Op, out: &mut Vec<S>) {
    let (r_out, c_out) = if op == Op::N { (rows, cols) } else { (cols, rows) };
    let ld = padded_len(c_out);
    out.clear();
    out.resize(r_out * ld, S::ZERO);
    for (c0, w) in column_blocks_of::<S>(ld) {
        let panel = &mut out[c0 * r_out..(c0 + w) * r_out];
        for (i, panel_row) in panel.chunks_exact_mut(w).enumerate() {
            for (l, v) in panel_row.iter_mut().enumerate().take(c_out.saturating_sub(c0)) {
                let j = c0 + l;
                *v = S::from_f64(if op == Op::N { m[i * cols + j] } else { m[j * cols + i] });
            }
        }
    }
}

/// The register blocks `(first column, width)` of [`vecmat_padded`] in `f64` over a padded
/// row of `ld` columns: blocks of 48 (12 AVX2 accumulators of the 16 registers, 6 of
/// AVX-512's), then one block of the whole 8s that remain (8 to 40), then single columns
/// (never reached for a [`padded_len`] width). The panels of [`pad_rows`] are these. `ch2`'s
/// 94 nodes pad to 96, two blocks of 48: 12 % faster on a crank iteration than three of 32
/// (Zen 3, AVX2, `examples/crank_iteration_probe.rs`), the same bits.
#[cfg(test)] // the f64 rule, which the code reaches through column_blocks_of
pub(crate) fn column_blocks(ld: usize) -> impl Iterator<Item = (usize, usize)> {
    column_blocks_from(0, ld)
}

/// [`column_blocks`] of the columns `start..ld`.
fn column_blocks_from(start: usize, ld: usize) -> impl Iterator<Item = (usize, usize)> {
    let full = start + (ld - start) / 48 * 48;
    let rest = (ld - full) / 8 * 8;
    let wide = (start..full).step_by(48).map(|c0| (c0, 48));
    let last = (rest > 0).then_some((full, rest));
    let singles = (full + rest..ld).map(|c0| (c0, 1));
    wide.chain(last).chain(singles)
}

/// The register blocks of [`vecmat_padded`] for elements of type `S`: [`column_blocks`] for
/// `f64`; for `f32`, whose AVX2 register holds 8 of them, blocks of 96 first (the same 12
/// accumulators), then [`column_blocks`]' rule on the columns left. `ch2`'s 96 padded columns
/// are one block of 96 in `f32`. The one rule of both [`pad_rows`] and [`vecmat_padded`].
pub(crate) fn column_blocks_of<S: Real>(ld: usize) -> impl Iterator<Item = (usize, usize)> {
    let wide = if std::mem::size_of::<S>() == 4 { ld / 96 * 96 } else { 0 };
    (0..wide).step_by(96).map(|c0| (c0, 96)).chain(column_blocks_from(wide, ld))
}

/// `out += x M` for one row `x` (`M` is `x.len() x ld`, `ld = out.len()`, in the panel layout
/// of [`pad_rows`] for `S`): the vector-matrix product of a single sequence, where a library
/// gemm spends more on dispatch than on arithmetic. Columns go in the register blocks of
/// [`column_blocks_of`] (so that its vectors are independent chains of fused multiply-adds,
/// not one chain after another), each accumulated over all rows, so every block of `M` is read
/// once, in order, and `out` stays in registers; every column is summed over the rows in order
/// whatever its block (`out[j] = fma(x[k], M[k, j], out[j])` for `k = 0, 1, ...`: the bits do
/// not depend on the layout). Inline it into a SIMD context (see `simd` here).
#[inline(always)]
pub(crate) fn vecmat_padded<S: Real>(out: &mut [S], x: &[S], m: &[S]) {
    let (ld, rows) = (out.len(), x.len());
    assert!(m.len() >= rows * ld, "vecmat_padded: matrix too short");
    for (c0, w) in column_blocks_of::<S>(ld) {
        let panel = &m[c0 * rows..(c0 + w) * rows];
        match w {
            96 => column_block::<S, 96>(out, x, panel, c0),
            48 => column_block::<S, 48>(out, x, panel, c0),
            40 => column_block::<S, 40>(out, x, panel, c0),
            32 => column_block::<S, 32>(out, x, panel, c0),
            24 => column_block::<S, 24>(out, x, panel, c0),
            16 => column_block::<S, 16>(out, x, panel, c0),
            8 => column_block::<S, 8>(out, x, panel, c0),
            _ => column_block::<S, 1>(out, x, panel, c0),
        }
    }
}

/// `out[c0..c0 + W] += sum_k x[k] panel[k, ..]` with the `W` sums held in registers (`panel`
/// is the block's `x.len() x W` rows, contiguous).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops inline into the SIMD context; zip folds do not
fn column_block<S: Real, const W: usize>(out: &mut [S], x: &[S], panel: &[S], c0: usize) {
    let mut acc = [S::ZERO; W];
    acc.copy_from_slice(&out[c0..c0 + W]);
    for (&xk, row) in x.iter().zip(panel.chunks_exact(W)) {
        for l in 0..W {
            acc[l] = xk.fma(row[l], acc[l]);
        }
    }
    out[c0..c0 + W].copy_from_slice(&acc);
}

/// `sum_{i < n} f(i)` accumulated in 8 interleaved partial sums (`i mod 8`), added at the end:
/// a fixed order, so deterministic, and one the compiler can vectorise (a single running sum
/// is a chain of dependent additions it may not reorder). Call inside [`simd`].
#[inline(always)]
pub(crate) fn lane_sum(n: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut acc = [0.0; 8];
    let whole = n - n % 8;
    for i0 in (0..whole).step_by(8) {
        for (k, a) in acc.iter_mut().enumerate() {
            *a += f(i0 + k);
        }
    }
    for (k, i) in (whole..n).enumerate() {
        acc[k] += f(i);
    }
    acc.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &Matrix, ta: Op, b: &Matrix, tb: Op) -> Matrix {
        let a = if ta == Op::T { a.transpose() } else { a.clone() };
        let b = if tb == Op::T { b.transpose() } else { b.clone() };
        let mut c = Matrix::zeros(a.rows(), b.cols());
        for i in 0..a.rows() {
            for j in 0..b.cols() {
                c[(i, j)] = (0..a.cols()).map(|k| a[(i, k)] * b[(k, j)]).sum();
            }
        }
        c
    }

    fn seq(rows: usize, cols: usize, seed: f64) -> Matrix {
        let data = (0..rows * cols).map(|i| ((i as f64 + seed) * 0.731).sin()).collect();
        Matrix::from_vec(rows, cols, data).unwrap()
    }

    #[test]
    fn gemm_matches_naive_product_for_every_transpose_combination() {
        for (ta, tb) in [(Op::N, Op::N), (Op::T, Op::N), (Op::N, Op::T), (Op::T, Op::T)] {
            let a = if ta == Op::N { seq(5, 7, 1.0) } else { seq(7, 5, 1.0) };
            let b = if tb == Op::N { seq(7, 3, 2.0) } else { seq(3, 7, 2.0) };
            let want = naive(&a, ta, &b, tb);
            let mut c = seq(5, 3, 3.0);
            let c0 = c.clone();
            c.gemm(2.0, &a, ta, &b, tb, 0.5);
            for i in 0..5 {
                for j in 0..3 {
                    let w = 2.0 * want[(i, j)] + 0.5 * c0[(i, j)];
                    assert!((c[(i, j)] - w).abs() < 1e-12, "{ta:?} {tb:?}");
                }
            }
        }
    }

    #[test]
    fn gemm_strided_on_column_blocks_matches_the_dense_product() {
        // A 3x5 matrix whose columns 1..4 form the 3x3 operand; output block columns 2..4 of 3x6.
        let wide = seq(3, 5, 4.0);
        let block =
            Matrix::from_vec(3, 3, (0..3).flat_map(|r| wide.row(r)[1..4].to_vec()).collect()).unwrap();
        let b = seq(3, 2, 5.0);
        let want = naive(&block, Op::N, &b, Op::N);
        let mut out = Matrix::filled(3, 6, 7.0);
        let data = out.as_mut_slice();
        gemm_strided(
            &mut data[2..],
            3,
            2,
            6,
            1.0,
            (&wide.as_slice()[1..], 3, 3, 5, Op::N),
            (b.as_slice(), 3, 2, 2, Op::N),
            1.0,
            Parallelism::Sequential,
        );
        for i in 0..3 {
            for j in 0..2 {
                assert!((out[(i, j + 2)] - 7.0 - want[(i, j)]).abs() < 1e-12);
            }
            assert_eq!((out[(i, 0)], out[(i, 1)], out[(i, 4)], out[(i, 5)]), (7.0, 7.0, 7.0, 7.0));
        }
    }

    #[test]
    fn gemm_with_zero_beta_ignores_nan_in_output() {
        let a = seq(4, 4, 0.0);
        let mut c = Matrix::filled(4, 4, f64::NAN);
        c.gemm(1.0, &a, Op::N, &Matrix::identity(4), Op::N, 0.0);
        assert_eq!(c, a);
    }

    /// `out[j] = fma(x[k], M[k, j], out[j])` for `k = 0, 1, ...` in order, column by column:
    /// the definition of [`vecmat_padded`]'s bits, whatever layout and blocks it uses.
    fn ordered_fma_chain(out: &[f64], x: &[f64], m: &Matrix) -> Vec<f64> {
        (0..m.cols())
            .map(|j| x.iter().enumerate().fold(out[j], |acc, (k, &xk)| xk.mul_add(m[(k, j)], acc)))
            .collect()
    }

    #[test]
    fn vecmat_padded_sums_each_column_over_the_rows_in_order_bit_for_bit() {
        // The single-sequence MTRNN passes (`ch2`: 94 x 94, padded to 96 = 2 blocks of 48) get
        // the same bits from the panel layout as from any layout that keeps each column's chain
        // of fused multiply-adds in row order (the row-major layout before it): so a change of
        // layout cannot change a trained weight. Widths 8..=104 cover every block kind (48s,
        // a last block of 8 to 40), both operand orientations, and the padding stays 0.
        for (rows, cols) in
            [(94, 94), (70, 70), (80, 31), (45, 37), (22, 33), (11, 22), (7, 5), (60, 3), (5, 100)]
        {
            for op in [Op::N, Op::T] {
                let w = seq(rows, cols, 3.0 + rows as f64);
                let (k, n) = if op == Op::N { (rows, cols) } else { (cols, rows) };
                let m = if op == Op::N { w.clone() } else { w.transpose() };
                let x: Vec<f64> = (0..k).map(|i| ((i as f64) * 1.37 + 0.2).cos()).collect();
                let mut packed = Vec::new();
                pad_rows(w.as_slice(), rows, cols, op, &mut packed);
                let mut out = vec![0.0; padded_len(n)];
                out[..n].iter_mut().enumerate().for_each(|(j, o)| *o = 0.1 * j as f64 - 1.0);
                let want = ordered_fma_chain(&out, &x, &m);
                vecmat_padded(&mut out, &x, &packed);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&out[..n]), bits(&want), "{rows}x{cols} {op:?}");
                assert!(out[n..].iter().all(|&v| v == 0.0), "{rows}x{cols} {op:?}: padding");
            }
        }
    }

    #[test]
    fn column_blocks_tile_the_padded_row_as_vecmat_padded_walks_it() {
        let walk = |ld: usize| column_blocks(ld).collect::<Vec<_>>();
        assert_eq!(walk(96), [(0, 48), (48, 48)]);
        assert_eq!(walk(104), [(0, 48), (48, 48), (96, 8)]);
        assert_eq!(walk(88), [(0, 48), (48, 40)]);
        assert_eq!(walk(72), [(0, 48), (48, 24)]);
        assert_eq!(walk(8), [(0, 8)]);
        assert_eq!(walk(3), [(0, 1), (1, 1), (2, 1)]);
        assert_eq!(walk(51), [(0, 48), (48, 1), (49, 1), (50, 1)]);
        for ld in 0..200 {
            let mut next = 0;
            for (c0, w) in walk(ld) {
                assert_eq!(c0, next, "ld {ld}: blocks are contiguous");
                next += w;
            }
            assert_eq!(next, ld, "ld {ld}: blocks cover the row");
        }
    }

    #[test]
    fn vecmat_padded_matches_the_naive_product_for_both_layouts() {
        // x W^T and d W for W of these shapes: padded widths 48 (32 + 16), 40 (32 + 8), 24, 16,
        // 8 and 64 exercise every block; the naive triple loop is the reference, and the
        // padding columns stay 0.
        for (rows, cols) in [(45, 37), (22, 33), (11, 22), (7, 5), (60, 3)] {
            let w = seq(rows, cols, 6.0);
            let x = seq(1, cols, 7.0);
            let want = naive(&x, Op::N, &w, Op::T);
            let mut wt = Vec::new();
            pad_rows(w.as_slice(), rows, cols, Op::T, &mut wt);
            let mut out = vec![0.0; padded_len(rows)];
            out[..rows].fill(1.0);
            vecmat_padded(&mut out, x.as_slice(), &wt);
            for j in 0..rows {
                assert!((out[j] - 1.0 - want[(0, j)]).abs() < 1e-12, "{rows}x{cols}: column {j}");
            }
            assert!(out[rows..].iter().all(|&v| v == 0.0));
            let d = seq(1, rows, 8.0);
            let want = naive(&d, Op::N, &w, Op::N);
            let mut wp = Vec::new();
            pad_rows(w.as_slice(), rows, cols, Op::N, &mut wp);
            let mut out = vec![0.0; padded_len(cols)];
            vecmat_padded(&mut out, d.as_slice(), &wp);
            for j in 0..cols {
                assert!((out[j] - want[(0, j)]).abs() < 1e-12, "{rows}x{cols}: W column {j}");
            }
        }
    }
}
