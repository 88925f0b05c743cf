//! The learnable parameters of a network: weights, biases and the per-sequence initial states,
//! kept apart from the model (which never changes) and from the forward buffers.
//!
//! Initial states: for Cs, Ce and PB the learned quantity is the internal state `u(0)` of each
//! sequence (one row of [`MtrnnParams::init`]), and the activation is `C(0) = act(u(0))`. The
//! thesis updates `Cs(0)` by eq. 2.6; learning `u(0)` instead gives both the leaky state and the
//! activation at `t = 0` from one vector and keeps `C(0)` inside the activation's range without
//! clipping. The gradients differ by the positive factor `act'(u(0))`, so the fixed points of
//! eq. 2.6 are the same. Cf starts at `u(0) = 0`; the IO state of an MTRNN starts at
//! `u_IO(0) = act^-1(x(0))`, so that the IO nodes "are at" the first observed state.
//!
//! [`Trainable`] names the parameter groups an optimiser may change (e.g. only the weights
//! touching Ce and `Ce(0)`, §3.2.2).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::spec::MtrnnModel;
use crate::error::{Error, Result};
use crate::matrix::Matrix;

/// Weights, biases and initial states of one network.
#[derive(Clone, Debug, PartialEq)]
pub struct MtrnnParams {
    /// Integrating-layer weights `W_rec` (`n_rec x n_in`, input `[x, C]`); masked blocks are 0.
    pub w_rec: Matrix,
    /// Integrating-layer biases (`n_rec`).
    pub b_rec: Vec<f64>,
    /// S-MTRNN read-out weights `W_out` (`n_out x n_ctx`); empty for an MTRNN.
    pub w_out: Matrix,
    /// Read-out biases (`n_out`).
    pub b_out: Vec<f64>,
    /// Per-sequence initial internal states `u(0)` of Cs, Ce and PB (`n_sequences x n_init`).
    pub init: Matrix,
}

/// How new parameters are drawn. Not given by the thesis ("randomly set initial values",
/// §2.3.4); these are the usual choices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitConfig {
    /// Weights are uniform in `±weight_scale / sqrt(fan_in)`, fan-in counted over connected
    /// inputs. Default 1.0.
    pub weight_scale: f64,
    /// Initial states `u(0)` are uniform in `±init_scale`. Default 1.0 (sigmoid 0.27-0.73).
    pub init_scale: f64,
    /// RNG seed. Default 0.
    pub seed: u64,
}

impl Default for InitConfig {
    fn default() -> Self {
        Self { weight_scale: 1.0, init_scale: 1.0, seed: 0 }
    }
}

impl InitConfig {
    /// Refuses scales that are negative, NaN or infinite (the uniform ranges `±scale` would be
    /// empty or unbounded); zero is allowed (all-zero weights or states).
    pub fn check(&self) -> Result<()> {
        for (field, v) in [("weight_scale", self.weight_scale), ("init_scale", self.init_scale)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    field: field.into(),
                    reason: format!("must be finite and >= 0, got {v}"),
                });
            }
        }
        Ok(())
    }
}

fn random_masked(mask: &Matrix, scale: f64, rng: &mut ChaCha8Rng) -> Matrix {
    let mut w = Matrix::zeros(mask.rows(), mask.cols());
    for r in 0..mask.rows() {
        let fan_in = mask.row(r).iter().filter(|&&m| m != 0.0).count().max(1);
        let a = scale / (fan_in as f64).sqrt();
        for (wv, &m) in w.row_mut(r).iter_mut().zip(mask.row(r)) {
            *wv = if m != 0.0 { rng.random_range(-a..=a) } else { 0.0 };
        }
    }
    w
}

impl MtrnnParams {
    /// Random weights (zero biases) and `n_sequences` random initial states.
    pub fn random(model: &MtrnnModel, n_sequences: usize, config: &InitConfig) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let w_rec = random_masked(&model.mask_rec, config.weight_scale, &mut rng);
        let w_out = random_masked(&model.mask_out, config.weight_scale, &mut rng);
        let mut p = Self {
            w_rec,
            b_rec: vec![0.0; model.n_rec()],
            w_out,
            b_out: vec![0.0; model.n_out()],
            init: Matrix::zeros(0, model.n_init()),
        };
        p.append_initial_states(n_sequences, config.init_scale, &mut rng);
        p
    }

    /// All-zero parameters of the right shapes (a gradient accumulator).
    pub fn zeros_like(&self) -> Self {
        Self {
            w_rec: Matrix::zeros(self.w_rec.rows(), self.w_rec.cols()),
            b_rec: vec![0.0; self.b_rec.len()],
            w_out: Matrix::zeros(self.w_out.rows(), self.w_out.cols()),
            b_out: vec![0.0; self.b_out.len()],
            init: Matrix::zeros(self.init.rows(), self.init.cols()),
        }
    }

    /// Number of sequences with an initial state.
    pub fn n_sequences(&self) -> usize {
        self.init.rows()
    }

    /// Appends `count` initial states uniform in `±scale` (fine-tuning on new sequences keeps
    /// the weights and the old states).
    pub fn append_initial_states(&mut self, count: usize, scale: f64, rng: &mut ChaCha8Rng) {
        let (rows, width) = (self.init.rows() + count, self.init.cols());
        let mut data = std::mem::take(&mut self.init).into_vec();
        data.extend((0..count * width).map(|_| rng.random_range(-scale..=scale)));
        self.init = Matrix::from_vec(rows, width, data).unwrap_or_else(|| Matrix::zeros(rows, width));
    }

    /// Replaces every initial state (e.g. with codes from inference); width must be `n_init`.
    pub fn set_initial_states(&mut self, init: Matrix) -> Result<()> {
        if init.cols() != self.init.cols() {
            return Err(Error::Shape {
                what: "initial states (columns = n_init)".into(),
                expected: self.init.cols(),
                actual: init.cols(),
            });
        }
        self.init = init;
        Ok(())
    }

    /// Checks every shape against `model`.
    pub fn check(&self, model: &MtrnnModel) -> Result<()> {
        let shape = |what: &str, expected: usize, actual: usize| {
            (expected != actual).then(|| Error::Shape { what: what.into(), expected, actual })
        };
        let errs = [
            shape("w_rec rows", model.n_rec(), self.w_rec.rows()),
            shape("w_rec columns", model.n_in(), self.w_rec.cols()),
            shape("b_rec length", model.n_rec(), self.b_rec.len()),
            shape("w_out rows", model.n_out(), self.w_out.rows()),
            shape(
                "w_out columns",
                if model.n_out() > 0 { model.n_ctx() } else { self.w_out.cols() },
                self.w_out.cols(),
            ),
            shape("b_out length", model.n_out(), self.b_out.len()),
            shape("init columns", model.n_init(), self.init.cols()),
        ];
        errs.into_iter().flatten().next().map_or(Ok(()), Err)
    }

    /// The tensors in a fixed order with their names: `w_rec`, `b_rec`, `w_out`, `b_out`, `init`.
    pub fn tensors(&self) -> [(&'static str, &[f64]); 5] {
        [
            ("w_rec", self.w_rec.as_slice()),
            ("b_rec", &self.b_rec),
            ("w_out", self.w_out.as_slice()),
            ("b_out", &self.b_out),
            ("init", self.init.as_slice()),
        ]
    }

    /// Mutable [`MtrnnParams::tensors`].
    pub fn tensors_mut(&mut self) -> [(&'static str, &mut [f64]); 5] {
        [
            ("w_rec", self.w_rec.as_mut_slice()),
            ("b_rec", &mut self.b_rec),
            ("w_out", self.w_out.as_mut_slice()),
            ("b_out", &mut self.b_out),
            ("init", self.init.as_mut_slice()),
        ]
    }

    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        self.tensors().iter().all(|(_, t)| t.iter().all(|v| v.is_finite()))
    }

    /// Number of scalars (weights including masked zeros, biases, initial states).
    pub fn len(&self) -> usize {
        self.tensors().iter().map(|(_, t)| t.len()).sum()
    }

    /// Whether there are no parameters at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The activations `C(0) = act(u(0))` of the learned groups for sequence `seq`, in `init`
    /// order (what the thesis calls `Cs(0)`, `Ce(0)`, PB).
    pub fn initial_activations(&self, model: &MtrnnModel, seq: usize) -> Vec<f64> {
        let mut out = self.init.row(seq).to_vec();
        for c in model.contexts() {
            if let Some(r) = &c.init {
                out[r.clone()].iter_mut().for_each(|v| *v = c.activation.apply(*v));
            }
        }
        out
    }
}

/// Which parameters an optimiser may change.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Trainable {
    /// Every weight, bias and initial state.
    All,
    /// Only parameters touching these groups: weights into or out of them, their biases and
    /// their initial states (e.g. `["ce"]`: the body modulation of §3.2.2 on a fixed body).
    Groups(Vec<String>),
    /// Only the initial states of these groups, all weights fixed (inference, eq. 3.4).
    InitialStates(Vec<String>),
}

/// 0/1 multipliers on each gradient tensor, built from a [`Trainable`] and the connectivity.
#[derive(Clone, Debug)]
pub struct TrainMask {
    pub(crate) w_rec: Matrix,
    pub(crate) b_rec: Vec<f64>,
    pub(crate) w_out: Matrix,
    pub(crate) b_out: Vec<f64>,
    /// Per init column.
    pub(crate) init_cols: Vec<f64>,
}

impl TrainMask {
    /// Builds the mask; unknown group names are an error.
    pub fn new(model: &MtrnnModel, trainable: &Trainable) -> Result<Self> {
        let (groups, weights) = match trainable {
            Trainable::All => ((0..model.spec().groups.len()).collect(), true),
            Trainable::Groups(g) => (names_to_indices(model, g)?, true),
            Trainable::InitialStates(g) => (names_to_indices(model, g)?, false),
        };
        let sel = |g: usize| if groups.contains(&g) { 1.0 } else { 0.0 };
        let bias = if model.spec().bias && weights { 1.0 } else { 0.0 };
        let w = if weights { 1.0 } else { 0.0 };
        let mut m = Self {
            w_rec: model.mask_rec.clone(),
            b_rec: model.rec_group.iter().map(|&g| sel(g) * bias).collect(),
            w_out: model.mask_out.clone(),
            b_out: model.out_group.iter().map(|&g| sel(g) * bias).collect(),
            init_cols: vec![0.0; model.n_init()],
        };
        scale_rows_cols(&mut m.w_rec, &model.rec_group, &model.in_group, &sel, w);
        scale_rows_cols(&mut m.w_out, &model.out_group, &model.in_group[model.n_io()..], &sel, w);
        for c in model.contexts() {
            if let Some(r) = &c.init {
                m.init_cols[r.clone()].fill(sel(c.group));
            }
        }
        Ok(m)
    }

    /// Multiplies each gradient by its mask (frozen and unconnected entries become 0).
    pub fn apply(&self, grad: &mut MtrnnParams) {
        mul(grad.w_rec.as_mut_slice(), self.w_rec.as_slice());
        mul(&mut grad.b_rec, &self.b_rec);
        mul(grad.w_out.as_mut_slice(), self.w_out.as_slice());
        mul(&mut grad.b_out, &self.b_out);
        let width = self.init_cols.len();
        if width > 0 {
            for row in grad.init.as_mut_slice().chunks_mut(width) {
                mul(row, &self.init_cols);
            }
        }
    }
}

fn mul(a: &mut [f64], m: &[f64]) {
    a.iter_mut().zip(m).for_each(|(a, m)| *a *= m);
}

/// Keeps entry (r, c) of `m` when row r's or column c's group is selected and weights train.
fn scale_rows_cols(m: &mut Matrix, rows: &[usize], cols: &[usize], sel: &dyn Fn(usize) -> f64, w: f64) {
    for (r, &gr) in rows.iter().enumerate() {
        for (c, &gc) in cols.iter().enumerate() {
            m[(r, c)] *= w * sel(gr).max(sel(gc));
        }
    }
}

fn names_to_indices(model: &MtrnnModel, names: &[String]) -> Result<Vec<usize>> {
    names.iter().map(|n| model.group_by_name(n)).collect()
}

/// The groups with a learned initial state, by name (the default for inference).
pub fn learned_init_groups(model: &MtrnnModel) -> Vec<String> {
    model
        .contexts()
        .iter()
        .filter(|c| c.kind.has_learned_init())
        .map(|c| model.spec().groups[c.group].name.clone())
        .collect()
}
