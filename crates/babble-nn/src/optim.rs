//! Gradient-based optimisers over flat parameter tensors: plain gradient descent (eq. 2.5,
//! 2.6), gradient descent with momentum (§2.5.1.1) and Adam, with global gradient-norm
//! clipping.
//!
//! With gradient `g`, learning rate `alpha` and step count `k`:
//!
//! ```text
//! gradient descent:  w <- w - alpha g                                   (eq. 2.5)
//! momentum:          m <- mu m - alpha g;   w <- w + m
//! Adam:              m <- b1 m + (1-b1) g;  s <- b2 s + (1-b2) g^2
//!                    w <- w - alpha (m / (1-b1^k)) / (sqrt(s / (1-b2^k)) + eps)
//! clipping:          g <- g * min(1, c / ||g||)   over all tensors together
//! ```
//!
//! The optimiser owns its learning rates: each [`Tensor`] names which of the config's two rates
//! it takes ([`Rate`]), and the config is checked once, when the [`Optimiser`] is made.
//!
//! ```
//! use babble_nn::optim::{Method, Optimiser, OptimiserConfig, Rate, Tensor};
//! let config = OptimiserConfig { method: Method::GradientDescent, learning_rate: 0.1, ..Default::default() };
//! let mut opt = Optimiser::new(config).unwrap();
//! let mut w = vec![1.0];
//! opt.step(&mut [Tensor { values: &mut w, grad: &[2.0], rate: Rate::Weights }]);
//! assert!((w[0] - 0.8).abs() < 1e-15);
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The update rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Method {
    /// Plain gradient descent, eq. 2.5 / 2.6 (the thesis's MTRNN training).
    GradientDescent,
    /// Gradient descent with a momentum term (the thesis's S-MTRNN training, §2.5.1.1).
    Momentum {
        /// Momentum coefficient `mu` in `[0, 1)`; the thesis gives no value; 0.9 is usual.
        momentum: f64,
    },
    /// Adam (Kingma & Ba); not used by the thesis, offered because it needs no tuning of alpha.
    Adam {
        /// First-moment decay `b1`, usually 0.9.
        beta1: f64,
        /// Second-moment decay `b2`, usually 0.999.
        beta2: f64,
        /// Denominator guard `eps`, usually 1e-8.
        epsilon: f64,
    },
}

impl Method {
    /// Adam with Kingma & Ba's defaults `b1 = 0.9`, `b2 = 0.999`, `eps = 1e-8` (written once).
    pub const ADAM: Method = Method::Adam { beta1: 0.9, beta2: 0.999, epsilon: 1e-8 };
}

/// Optimiser settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimiserConfig {
    /// Update rule. Default Adam (0.9, 0.999, 1e-8): the thesis trains by plain gradient descent
    /// (eq. 2.5) but reports no learning rate `alpha`, so the default is the method that works
    /// without one; choose [`Method::GradientDescent`] to follow eq. 2.5 literally.
    pub method: Method,
    /// Learning rate `alpha` of the weights and biases (eq. 2.5). Default 1e-3.
    pub learning_rate: f64,
    /// Learning rate of the per-sequence initial states (eq. 2.6). Default 1e-3.
    pub init_learning_rate: f64,
    /// Clip the global gradient norm to this value; `None` = no clipping. Default `None`.
    pub clip_norm: Option<f64>,
}

impl Default for OptimiserConfig {
    fn default() -> Self {
        Self { method: Method::ADAM, learning_rate: 1e-3, init_learning_rate: 1e-3, clip_norm: None }
    }
}

impl OptimiserConfig {
    /// Checks every field.
    pub fn check(&self) -> Result<()> {
        let bad = |field: &str, reason: String| Err(Error::InvalidParameter { field: field.into(), reason });
        for (f, v) in [("learning_rate", self.learning_rate), ("init_learning_rate", self.init_learning_rate)]
        {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(f, format!("must be finite and >= 0, got {v}"));
            }
        }
        if let Some(c) = self.clip_norm.filter(|c| c.is_nan() || *c <= 0.0) {
            return bad("clip_norm", format!("must be > 0, got {c}"));
        }
        match self.method {
            Method::Momentum { momentum } if !(0.0..1.0).contains(&momentum) => {
                bad("method.momentum", format!("must be in [0, 1), got {momentum}"))
            }
            Method::Adam { beta1, beta2, epsilon } => {
                if !(0.0..1.0).contains(&beta1) || !(0.0..1.0).contains(&beta2) {
                    return bad("method.adam", format!("betas must be in [0, 1), got {beta1}, {beta2}"));
                }
                if epsilon.is_nan() || epsilon <= 0.0 {
                    return bad("method.adam.epsilon", format!("must be > 0, got {epsilon}"));
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// Which of the config's learning rates a tensor is updated with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rate {
    /// [`OptimiserConfig::learning_rate`]: weights and biases (eq. 2.5).
    Weights,
    /// [`OptimiserConfig::init_learning_rate`]: per-sequence initial states (eq. 2.6).
    InitialStates,
}

/// One parameter tensor with its gradient.
#[derive(Debug)]
pub struct Tensor<'a> {
    /// The values, updated in place.
    pub values: &'a mut [f64],
    /// `dE/dvalues`, same length.
    pub grad: &'a [f64],
    /// Which learning rate of the optimiser's config this tensor takes.
    pub rate: Rate,
}

/// Optimiser state (moments per tensor, by position in the slice passed to [`Optimiser::step`]).
#[derive(Clone, Debug)]
pub struct Optimiser {
    config: OptimiserConfig,
    first: Vec<Vec<f64>>,
    second: Vec<Vec<f64>>,
    steps: u64,
}

impl Optimiser {
    /// A fresh optimiser (checked config).
    pub fn new(config: OptimiserConfig) -> Result<Self> {
        config.check()?;
        Ok(Self { config, first: Vec::new(), second: Vec::new(), steps: 0 })
    }

    /// The settings.
    pub fn config(&self) -> &OptimiserConfig {
        &self.config
    }

    /// Number of updates made.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Forgets the moments (e.g. after the parameter shapes changed).
    pub fn reset(&mut self) {
        self.first.clear();
        self.second.clear();
        self.steps = 0;
    }

    /// One update of every tensor. A tensor whose length changed since the last call gets
    /// fresh moments.
    pub fn step(&mut self, tensors: &mut [Tensor<'_>]) {
        self.steps += 1;
        self.first.resize_with(tensors.len(), Vec::new);
        self.second.resize_with(tensors.len(), Vec::new);
        for (k, t) in tensors.iter_mut().enumerate() {
            if self.first[k].len() != t.values.len() {
                self.first[k] = vec![0.0; t.values.len()];
                self.second[k] = vec![0.0; t.values.len()];
            }
            self.update(k, t);
        }
    }

    fn update(&mut self, k: usize, t: &mut Tensor<'_>) {
        let alpha = match t.rate {
            Rate::Weights => self.config.learning_rate,
            Rate::InitialStates => self.config.init_learning_rate,
        };
        match self.config.method {
            Method::GradientDescent => t.values.iter_mut().zip(t.grad).for_each(|(w, g)| *w -= alpha * g),
            Method::Momentum { momentum } => {
                for ((w, g), m) in t.values.iter_mut().zip(t.grad).zip(&mut self.first[k]) {
                    *m = momentum * *m - alpha * g;
                    *w += *m;
                }
            }
            Method::Adam { beta1, beta2, epsilon } => {
                let c1 = 1.0 - beta1.powf(self.steps as f64);
                let c2 = 1.0 - beta2.powf(self.steps as f64);
                let (m, s) = (&mut self.first[k], &mut self.second[k]);
                for (((w, &g), m), s) in t.values.iter_mut().zip(t.grad).zip(m.iter_mut()).zip(s.iter_mut()) {
                    *m = beta1 * *m + (1.0 - beta1) * g;
                    *s = beta2 * *s + (1.0 - beta2) * g * g;
                    *w -= alpha * (*m / c1) / ((*s / c2).sqrt() + epsilon);
                }
            }
        }
    }
}

/// The L2 norm of all gradients together.
pub fn global_norm(grads: &[&[f64]]) -> f64 {
    grads.iter().flat_map(|g| g.iter()).map(|g| g * g).sum::<f64>().sqrt()
}

/// Scales all gradients so that their global norm is at most `max_norm`; returns the norm
/// before clipping.
pub(crate) fn clip_global_norm(grads: &mut [&mut [f64]], max_norm: f64) -> f64 {
    let norm = grads.iter().flat_map(|g| g.iter()).map(|g| g * g).sum::<f64>().sqrt();
    if norm > max_norm && norm.is_finite() {
        let s = max_norm / norm;
        grads.iter_mut().for_each(|g| g.iter_mut().for_each(|v| *v *= s));
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quadratic_run(method: Method, lr: f64, iters: usize) -> f64 {
        // f(w) = 0.5 * sum_i c_i w_i^2 with c = (1, 10): minimum at 0.
        let c = [1.0, 10.0];
        let config = OptimiserConfig { method, learning_rate: lr, ..Default::default() };
        let mut opt = Optimiser::new(config).unwrap();
        let mut w = vec![1.0, 1.0];
        for _ in 0..iters {
            let g: Vec<f64> = w.iter().zip(&c).map(|(w, c)| c * w).collect();
            opt.step(&mut [Tensor { values: &mut w, grad: &g, rate: Rate::Weights }]);
        }
        w.iter().map(|w| w.abs()).fold(0.0, f64::max)
    }

    #[test]
    fn every_method_converges_on_a_quadratic() {
        assert!(quadratic_run(Method::GradientDescent, 0.1, 300) < 1e-6);
        assert!(quadratic_run(Method::Momentum { momentum: 0.9 }, 0.01, 600) < 1e-6);
        assert!(quadratic_run(Method::ADAM, 0.05, 2000) < 1e-3);
    }

    #[test]
    fn first_adam_step_moves_each_weight_by_the_learning_rate() {
        // Bias-corrected first step: m/c1 = g, s/c2 = g^2, so the step is alpha * sign(g).
        let mut opt = Optimiser::new(OptimiserConfig { learning_rate: 0.5, ..Default::default() }).unwrap();
        let mut w = vec![0.0, 0.0];
        opt.step(&mut [Tensor { values: &mut w, grad: &[3.0, -0.01], rate: Rate::Weights }]);
        assert!((w[0] + 0.5).abs() < 1e-6 && (w[1] - 0.5).abs() < 1e-3, "{w:?}");
    }

    #[test]
    fn each_tensor_takes_the_rate_it_names() {
        let config = OptimiserConfig {
            method: Method::GradientDescent,
            learning_rate: 0.5,
            init_learning_rate: 0.25,
            ..Default::default()
        };
        let mut opt = Optimiser::new(config).unwrap();
        let (mut w, mut x) = (vec![1.0], vec![1.0]);
        opt.step(&mut [
            Tensor { values: &mut w, grad: &[1.0], rate: Rate::Weights },
            Tensor { values: &mut x, grad: &[1.0], rate: Rate::InitialStates },
        ]);
        assert_eq!((w[0], x[0]), (0.5, 0.75));
    }

    #[test]
    fn clipping_bounds_the_global_norm() {
        let (mut a, mut b) = (vec![3.0], vec![4.0]);
        let n = clip_global_norm(&mut [&mut a, &mut b], 1.0);
        assert_eq!(n, 5.0);
        assert!((global_norm(&[&a, &b]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_settings_are_refused_with_the_field() {
        let c = OptimiserConfig { learning_rate: -1.0, ..Default::default() };
        assert!(Optimiser::new(c).unwrap_err().to_string().contains("learning_rate"));
        let c = OptimiserConfig { method: Method::Momentum { momentum: 1.0 }, ..Default::default() };
        assert!(Optimiser::new(c).unwrap_err().to_string().contains("momentum"));
    }
}
