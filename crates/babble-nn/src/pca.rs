//! Principal component analysis with contribution ratios, used for every analysis of internal
//! representations in the thesis (Table 3.3, Figures 3.5-3.9).
//!
//! For data rows `x_n` with mean `m`, the covariance `C = (1/(N-1)) sum_n (x_n - m)(x_n - m)^T`
//! is diagonalised, `C u_k = lambda_k u_k` with `lambda_1 >= lambda_2 >= ...`; the contribution
//! ratio of component `k` is `lambda_k / sum_j lambda_j` and the score of `x` on it is
//! `u_k^T (x - m)`. Each `u_k` is signed so that its largest-magnitude entry is positive, so
//! results are reproducible.
//!
//! ```
//! use babble_nn::matrix::Matrix;
//! use babble_nn::pca::Pca;
//! let data = Matrix::from_rows(&[&[2.0, 0.0], &[-2.0, 0.0], &[0.0, 1.0], &[0.0, -1.0]]);
//! let pca = Pca::fit(&data).unwrap();
//! assert!((pca.contribution_ratios()[0] - 0.8).abs() < 1e-12); // 4 / (4 + 1)
//! ```

use faer::{Mat, Side};

use crate::matrix::{Matrix, Op};
use crate::{Error, Result};

/// A fitted PCA: mean, components (rows, by decreasing variance) and their variances.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pca {
    mean: Vec<f64>,
    components: Matrix,
    variances: Vec<f64>,
}

impl Pca {
    /// Fits on the rows of `data` (at least 2 rows, 1 column, finite values).
    pub fn fit(data: &Matrix) -> Result<Self> {
        if data.rows() < 2 || data.cols() == 0 {
            return Err(Error::EmptyData {
                what: format!("PCA data ({} rows x {} columns; need >= 2 rows)", data.rows(), data.cols()),
            });
        }
        if let Some(index) = data.as_slice().iter().position(|x| !x.is_finite()) {
            let value = data.as_slice()[index];
            return Err(Error::OutOfRange {
                what: "PCA data".into(),
                index,
                value,
                min: f64::MIN,
                max: f64::MAX,
            });
        }
        let mean = column_means(data);
        let cov = covariance(data, &mean);
        let (components, variances) = sorted_eigen(&cov)?;
        Ok(Self { mean, components, variances })
    }

    /// The data mean.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Principal axes, one unit row per component, by decreasing variance.
    pub fn components(&self) -> &Matrix {
        &self.components
    }

    /// Variance along each component, `lambda_k` (negative rounding noise clipped to 0).
    pub fn variances(&self) -> &[f64] {
        &self.variances
    }

    /// Contribution ratios `lambda_k / sum_j lambda_j` (all 0 for constant data).
    pub fn contribution_ratios(&self) -> Vec<f64> {
        let total: f64 = self.variances.iter().sum();
        self.variances.iter().map(|v| if total > 0.0 { v / total } else { 0.0 }).collect()
    }

    /// Cumulative contribution ratios.
    pub fn cumulative_contribution_ratios(&self) -> Vec<f64> {
        self.contribution_ratios()
            .iter()
            .scan(0.0, |acc, r| {
                *acc += r;
                Some(*acc)
            })
            .collect()
    }

    /// Scores of each row of `data` on the first `k` components (N x k).
    pub fn project(&self, data: &Matrix, k: usize) -> Result<Matrix> {
        let d = self.mean.len();
        if data.cols() != d {
            return Err(Error::Shape {
                what: "PCA input dimension".into(),
                expected: d,
                actual: data.cols(),
            });
        }
        if k == 0 || k > d {
            return Err(Error::InvalidParameter {
                field: "k".into(),
                reason: format!("need 1 <= k <= {d}, got {k}"),
            });
        }
        let mut centred = data.clone();
        for r in 0..centred.rows() {
            centred.row_mut(r).iter_mut().zip(&self.mean).for_each(|(x, m)| *x -= m);
        }
        let mut top = Matrix::zeros(k, d);
        for c in 0..k {
            top.row_mut(c).copy_from_slice(self.components.row(c));
        }
        Ok(Matrix::product(&centred, Op::N, &top, Op::T))
    }
}

fn column_means(data: &Matrix) -> Vec<f64> {
    let mut mean = vec![0.0; data.cols()];
    for r in 0..data.rows() {
        mean.iter_mut().zip(data.row(r)).for_each(|(m, x)| *m += x);
    }
    mean.iter_mut().for_each(|m| *m /= data.rows() as f64);
    mean
}

/// `(1/(N-1)) Xc^T Xc`.
fn covariance(data: &Matrix, mean: &[f64]) -> Matrix {
    let mut centred = data.clone();
    for r in 0..centred.rows() {
        centred.row_mut(r).iter_mut().zip(mean).for_each(|(x, m)| *x -= m);
    }
    let mut cov = Matrix::zeros(data.cols(), data.cols());
    cov.gemm(1.0 / (data.rows() - 1) as f64, &centred, Op::T, &centred, Op::N, 0.0);
    cov
}

/// Eigenvectors (rows) and eigenvalues of a symmetric matrix, by decreasing eigenvalue, each
/// vector signed so its largest-magnitude entry is positive.
fn sorted_eigen(cov: &Matrix) -> Result<(Matrix, Vec<f64>)> {
    let d = cov.rows();
    let a = Mat::<f64>::from_fn(d, d, |i, j| cov[(i, j)]);
    let evd = a.self_adjoint_eigen(Side::Lower).map_err(|e| Error::InvalidParameter {
        field: "PCA covariance".into(),
        reason: format!("eigendecomposition failed: {e:?}"),
    })?;
    let (u, s) = (evd.U(), evd.S());
    let mut components = Matrix::zeros(d, d);
    let mut variances = Vec::with_capacity(d);
    for (k, col) in (0..d).rev().enumerate() {
        variances.push(s[col].max(0.0));
        let v: Vec<f64> = (0..d).map(|i| u[(i, col)]).collect();
        let pivot = v.iter().copied().fold(0.0_f64, |a, x| if x.abs() > a.abs() { x } else { a });
        let sign = if pivot < 0.0 { -1.0 } else { 1.0 };
        components.row_mut(k).iter_mut().zip(&v).for_each(|(c, x)| *c = sign * x);
    }
    Ok((components, variances))
}
