//! Self-organising maps (Kohonen 1982 \[105\]): the image-feature baseline the thesis compares the
//! autoencoder with (§3.5.1, Figures 3.14-3.16).
//!
//! A map is a `rows x cols` grid of units, each with a reference vector `w_i` of the input's
//! dimension. Online training draws the inputs in a seeded order and moves every unit towards
//! the input `v` by its neighbourhood to the best-matching unit `c`:
//!
//! ```text
//! w_i <- w_i + alpha(t) exp(-|r_i - r_c|^2 / (2 s(t)^2)) (v - w_i),    c = argmin_j |w_j - v|
//! ```
//!
//! with `alpha` and the grid radius `s` decaying linearly over training. The image features are
//! the soft assignment of eq. 3.5,
//!
//! ```text
//! p_i = exp(-|w_i - v|^2 / sigma) / sum_j exp(-|w_j - v|^2 / sigma)                  (eq. 3.5)
//! ```
//!
//! and an image is recovered from its features as `sum_i p_i w_i` (Figure 3.16's comparison).
//! The thesis gives neither the schedules nor `sigma`; the defaults below are Kohonen's usual
//! choices and, for `sigma`, the mean squared quantisation error of the trained map (so that
//! `|w - v|^2 / sigma` is of order one for a typical input).
//!
//! ```
//! use babble_nn::matrix::Matrix;
//! use babble_nn::som::{Som, SomParams};
//! let data = Matrix::from_rows(&[&[0.0, 0.0], &[1.0, 1.0], &[0.0, 0.1], &[1.0, 0.9]]);
//! let som = Som::train(&data, &SomParams { rows: 1, cols: 2, ..SomParams::default() }).unwrap();
//! let p = som.features(&data).unwrap();
//! assert!((p.row(0).iter().sum::<f64>() - 1.0).abs() < 1e-12);
//! ```

#![allow(clippy::neg_cmp_op_on_partial_ord, reason = "`!(x > 0.0)` deliberately rejects NaN too")]

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::matrix::Matrix;
use crate::{Error, Result};

/// Settings of SOM training.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SomParams {
    /// Grid rows. Default 5 (the 5 x 5 map of Figure 3.14; §3.5.1.1 also uses 10 x 10).
    pub rows: usize,
    /// Grid columns. Default 5 (Figure 3.14).
    pub cols: usize,
    /// Passes over the data. Default 20 (not in the thesis).
    pub epochs: usize,
    /// Learning rate at the start, decaying linearly to `final_learning_rate`. Default 0.5
    /// (Kohonen's usual start; not in the thesis).
    pub initial_learning_rate: f64,
    /// Learning rate at the end. Default 0.01.
    pub final_learning_rate: f64,
    /// Neighbourhood radius at the start, grid units; 0 = half the larger grid side. Default 0.
    pub initial_radius: f64,
    /// Neighbourhood radius at the end, grid units. Default 0.5.
    pub final_radius: f64,
    /// `sigma` of eq. 3.5, squared input units; `None` = the mean squared quantisation error of
    /// the trained map on the training data. Default `None` (the thesis gives no value).
    pub sigma: Option<f64>,
    /// Seed of the initial reference vectors (random training samples) and the input order.
    /// Default 3.
    pub seed: u64,
}

impl Default for SomParams {
    fn default() -> Self {
        Self {
            rows: 5,
            cols: 5,
            epochs: 20,
            initial_learning_rate: 0.5,
            final_learning_rate: 0.01,
            initial_radius: 0.0,
            final_radius: 0.5,
            sigma: None,
            seed: 3,
        }
    }
}

impl SomParams {
    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        let bad = |field: &str, reason: String| Err(Error::InvalidParameter { field: field.into(), reason });
        if self.rows == 0 || self.cols == 0 || self.epochs == 0 {
            return bad(
                "rows",
                format!("rows {}, cols {} and epochs {} must be >= 1", self.rows, self.cols, self.epochs),
            );
        }
        let rates = [self.initial_learning_rate, self.final_learning_rate];
        if rates.iter().any(|r| !(0.0..=1.0).contains(r)) {
            return bad("initial_learning_rate", format!("learning rates must lie in [0, 1], got {rates:?}"));
        }
        if self.initial_radius < 0.0 || !(self.final_radius > 0.0) {
            return bad(
                "final_radius",
                format!("radii must be >= 0 and > 0, got {} and {}", self.initial_radius, self.final_radius),
            );
        }
        match self.sigma {
            Some(s) if !(s > 0.0) => bad("sigma", format!("must be > 0, got {s}")),
            _ => Ok(()),
        }
    }
}

/// A trained map: grid size, reference vectors (one row per unit, unit `r * cols + c`) and the
/// `sigma` of eq. 3.5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Som {
    rows: usize,
    cols: usize,
    weights: Matrix,
    sigma: f64,
}

/// `|a - b|^2`.
fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Linear interpolation from `start` to `end` at progress `s` in `[0, 1]`.
fn lerp(start: f64, end: f64, s: f64) -> f64 {
    start + (end - start) * s
}

impl Som {
    /// Trains a map on the rows of `data`.
    pub fn train(data: &Matrix, params: &SomParams) -> Result<Self> {
        params.check()?;
        if data.rows() == 0 || data.cols() == 0 {
            return Err(Error::EmptyData { what: "SOM training data".into() });
        }
        if let Some(index) = data.as_slice().iter().position(|x| !x.is_finite()) {
            let value = data.as_slice()[index];
            return Err(Error::OutOfRange {
                what: "SOM training data".into(),
                index,
                value,
                min: f64::MIN,
                max: f64::MAX,
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let units = params.rows * params.cols;
        let mut weights = Matrix::zeros(units, data.cols());
        for u in 0..units {
            weights.row_mut(u).copy_from_slice(data.row(rng.random_range(0..data.rows())));
        }
        let mut som = Self { rows: params.rows, cols: params.cols, weights, sigma: 1.0 };
        som.run_epochs(data, params, &mut rng);
        som.sigma = match params.sigma {
            Some(s) => s,
            None => som.quantization_error(data)?.max(f64::MIN_POSITIVE),
        };
        Ok(som)
    }

    /// The online Kohonen updates over all epochs.
    fn run_epochs(&mut self, data: &Matrix, params: &SomParams, rng: &mut ChaCha8Rng) {
        let r0 = if params.initial_radius > 0.0 {
            params.initial_radius
        } else {
            0.5 * self.rows.max(self.cols) as f64
        };
        let r0 = r0.max(params.final_radius);
        let total = (params.epochs * data.rows()).max(2) as f64 - 1.0;
        let mut order: Vec<usize> = (0..data.rows()).collect();
        let mut t = 0.0;
        for _ in 0..params.epochs {
            order.shuffle(rng);
            for &i in &order {
                let s = t / total;
                let alpha = lerp(params.initial_learning_rate, params.final_learning_rate, s);
                let radius = lerp(r0, params.final_radius, s);
                self.update_step(data.row(i), alpha, radius);
                t += 1.0;
            }
        }
    }

    /// Moves every unit towards `v` by `alpha` times its neighbourhood to the winner.
    fn update_step(&mut self, v: &[f64], alpha: f64, radius: f64) {
        let winner = self.best_matching_unit(v);
        let (wr, wc) = self.grid_position(winner);
        let denom = 2.0 * radius * radius;
        for u in 0..self.units() {
            let (r, c) = self.grid_position(u);
            let d2 = (r as f64 - wr as f64).powi(2) + (c as f64 - wc as f64).powi(2);
            let h = alpha * (-d2 / denom).exp();
            if h > 1e-12 {
                self.weights.row_mut(u).iter_mut().zip(v).for_each(|(w, x)| *w += h * (x - *w));
            }
        }
    }

    /// A map with given reference vectors (`rows * cols` of them) and `sigma`.
    pub fn from_parts(rows: usize, cols: usize, weights: Matrix, sigma: f64) -> Result<Self> {
        if weights.rows() != rows * cols {
            return Err(Error::Shape {
                what: "SOM reference vectors".into(),
                expected: rows * cols,
                actual: weights.rows(),
            });
        }
        if !(sigma > 0.0) {
            return Err(Error::InvalidParameter {
                field: "sigma".into(),
                reason: format!("must be > 0, got {sigma}"),
            });
        }
        Ok(Self { rows, cols, weights, sigma })
    }

    /// Grid rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Grid columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Number of units, `rows * cols` (the feature dimension of eq. 3.5).
    pub fn units(&self) -> usize {
        self.rows * self.cols
    }

    /// The `sigma` of eq. 3.5.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Reference vectors, one row per unit in row-major grid order (Figures 3.14-3.15 draw
    /// these as images).
    pub fn reference_vectors(&self) -> &Matrix {
        &self.weights
    }

    /// `(row, col)` of unit `u` on the grid.
    pub fn grid_position(&self, u: usize) -> (usize, usize) {
        (u / self.cols, u % self.cols)
    }

    /// The unit whose reference vector is nearest to `v` (lowest index on ties).
    pub fn best_matching_unit(&self, v: &[f64]) -> usize {
        let mut best = (0, f64::INFINITY);
        for u in 0..self.units() {
            let d = squared_distance(self.weights.row(u), v);
            if d < best.1 {
                best = (u, d);
            }
        }
        best.0
    }

    fn check_dim(&self, data: &Matrix) -> Result<()> {
        if data.cols() != self.weights.cols() {
            return Err(Error::Shape {
                what: "SOM input dimension".into(),
                expected: self.weights.cols(),
                actual: data.cols(),
            });
        }
        Ok(())
    }

    /// Grid position of the best-matching unit of each row of `data`.
    pub fn map(&self, data: &Matrix) -> Result<Vec<(usize, usize)>> {
        self.check_dim(data)?;
        Ok((0..data.rows()).map(|i| self.grid_position(self.best_matching_unit(data.row(i)))).collect())
    }

    /// Eq. 3.5 features of each row of `data` (N x units, each row sums to 1). Computed with the
    /// smallest distance subtracted first, which leaves eq. 3.5 unchanged and cannot underflow.
    pub fn features(&self, data: &Matrix) -> Result<Matrix> {
        self.check_dim(data)?;
        let mut out = Matrix::zeros(data.rows(), self.units());
        for i in 0..data.rows() {
            let d: Vec<f64> =
                (0..self.units()).map(|u| squared_distance(self.weights.row(u), data.row(i))).collect();
            let d_min = d.iter().copied().fold(f64::INFINITY, f64::min);
            let row = out.row_mut(i);
            row.iter_mut().zip(&d).for_each(|(p, d)| *p = (-(d - d_min) / self.sigma).exp());
            let total: f64 = row.iter().sum();
            row.iter_mut().for_each(|p| *p /= total);
        }
        Ok(out)
    }

    /// Inputs recovered from eq. 3.5 features: `sum_i p_i w_i` per row.
    pub fn reconstruct_from_features(&self, features: &Matrix) -> Result<Matrix> {
        if features.cols() != self.units() {
            return Err(Error::Shape {
                what: "SOM features per row".into(),
                expected: self.units(),
                actual: features.cols(),
            });
        }
        Ok(Matrix::product(features, crate::matrix::Op::N, &self.weights, crate::matrix::Op::N))
    }

    /// Encode by eq. 3.5 and recover: the SOM's counterpart of an autoencoder reconstruction.
    pub fn reconstruct(&self, data: &Matrix) -> Result<Matrix> {
        self.reconstruct_from_features(&self.features(data)?)
    }

    /// Mean over rows of `|v - w_c|^2`, `c` the best-matching unit.
    pub fn quantization_error(&self, data: &Matrix) -> Result<f64> {
        self.check_dim(data)?;
        if data.rows() == 0 {
            return Err(Error::EmptyData { what: "SOM data".into() });
        }
        let total: f64 = (0..data.rows())
            .map(|i| squared_distance(self.weights.row(self.best_matching_unit(data.row(i))), data.row(i)))
            .sum();
        Ok(total / data.rows() as f64)
    }
}
