//! Training data for the networks: sequences of teaching signals `T(t)` with per-step and
//! per-dimension error weights, packed into a time-major padded [`Batch`]; and the input
//! modes that decide what enters the IO nodes at each step.
//!
//! Time indexing. A sequence has steps `t = 0 .. len-1`. The first row `T(0)` is the initial
//! state and enters as the input `x(0)` in every mode; step `t >= 1` takes `x(t-1)` and
//! `C(t-1)`, produces `y(t)` and is scored against `T(t)`. This is eq. 2.4's
//! `sum_t (y(t-1) - T(t))^2` with the output index shifted by one, and it makes the `t = 0`
//! term of eq. 3.4 hold by construction (the initial state is given, not predicted).
//! Weights of row 0 are therefore ignored.
//!
//! Input modes (eq. 2.3 and §2.3.4): `x(t) = r ⊙ T(t) + (1 - r) ⊙ y(t)` with `r = 0` (closed
//! loop), `r = 1` (teacher forcing) or a per-dimension `r` in `[0, 1]`.

use serde::{Deserialize, Serialize};

use super::spec::MtrnnModel;
use crate::error::{Error, Result};
use crate::matrix::Matrix;

/// One teaching sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
    /// `T(t)`, `len x n_io`, every value strictly inside the IO activation's range.
    pub targets: Matrix,
    /// Optional error weights `len x n_io` (>= 0); `None` means 1 everywhere (eq. 2.4).
    pub weights: Option<Matrix>,
    /// Row of [`crate::mtrnn::MtrnnParams::init`] holding this sequence's initial state.
    pub init_index: usize,
}

impl Sequence {
    /// A sequence with unit error weights.
    pub fn new(targets: Matrix, init_index: usize) -> Self {
        Self { targets, weights: None, init_index }
    }

    /// A sequence scored only at `steps` on `dims` (weight 1 there, 0 elsewhere), as eq. 3.4
    /// scores only `t = st` (the `t = 0` term holds because `T(0)` is the input). Rows of
    /// `targets` outside `steps` are only used as inputs in teacher/mixed modes.
    pub fn scored_at(targets: Matrix, init_index: usize, steps: &[usize], dims: &[usize]) -> Self {
        let mut w = Matrix::zeros(targets.rows(), targets.cols());
        for &t in steps.iter().filter(|&&t| t < targets.rows()) {
            for &d in dims.iter().filter(|&&d| d < targets.cols()) {
                w[(t, d)] = 1.0;
            }
        }
        Self { targets, weights: Some(w), init_index }
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.targets.rows()
    }

    /// Whether the sequence has no steps.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What enters the IO nodes at each step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputMode {
    /// `x(t) = y(t)` (eq. 2.3).
    ClosedLoop,
    /// `x(t) = T(t)`.
    TeacherForcing,
    /// `x(t) = r T(t) + (1 - r) y(t)`, one `r` in `[0, 1]` per IO dimension.
    Mix(Vec<f64>),
}

impl InputMode {
    /// The per-dimension teacher ratio `r`, checked against the IO width.
    pub fn ratios(&self, n_io: usize) -> Result<Vec<f64>> {
        let r = match self {
            InputMode::ClosedLoop => vec![0.0; n_io],
            InputMode::TeacherForcing => vec![1.0; n_io],
            InputMode::Mix(r) => r.clone(),
        };
        if r.len() != n_io {
            return Err(Error::Shape {
                what: "input-mode mix ratios".into(),
                expected: n_io,
                actual: r.len(),
            });
        }
        if let Some((i, v)) = r.iter().enumerate().find(|(_, v)| !(0.0..=1.0).contains(*v)) {
            return Err(Error::InvalidParameter {
                field: format!("input_mode.mix[{i}]"),
                reason: format!("must be in [0, 1], got {v}"),
            });
        }
        Ok(r)
    }
}

/// Sequences packed time-major and padded to the longest: entry `(t, b, i)` lives at
/// `(t * batch + b) * n_io + i`. Padding repeats the last row with weight 0.
#[derive(Clone, Debug)]
pub struct Batch {
    pub(crate) steps: usize,
    pub(crate) batch: usize,
    pub(crate) n_io: usize,
    pub(crate) targets: Vec<f64>,
    pub(crate) weights: Vec<f64>,
    pub(crate) init_index: Vec<usize>,
    pub(crate) lengths: Vec<usize>,
}

impl Batch {
    /// Validates and packs `sequences` for `model`.
    pub fn new(model: &MtrnnModel, sequences: &[Sequence]) -> Result<Self> {
        if sequences.is_empty() {
            return Err(Error::InvalidParameter { field: "sequences".into(), reason: "no sequences".into() });
        }
        for (k, s) in sequences.iter().enumerate() {
            check_sequence(model, k, s)?;
        }
        let steps = sequences.iter().map(Sequence::len).max().unwrap_or(0);
        let (batch, n_io) = (sequences.len(), model.n_io());
        let mut b = Self {
            steps,
            batch,
            n_io,
            targets: vec![0.0; steps * batch * n_io],
            weights: vec![0.0; steps * batch * n_io],
            init_index: sequences.iter().map(|s| s.init_index).collect(),
            lengths: sequences.iter().map(Sequence::len).collect(),
        };
        for (k, s) in sequences.iter().enumerate() {
            b.pack(k, s);
        }
        Ok(b)
    }

    fn pack(&mut self, k: usize, s: &Sequence) {
        let n = self.n_io;
        for t in 0..self.steps {
            let src = t.min(s.len() - 1);
            let at = (t * self.batch + k) * n;
            self.targets[at..at + n].copy_from_slice(s.targets.row(src));
            let w = &mut self.weights[at..at + n];
            match (&s.weights, t) {
                (_, 0) => w.fill(0.0),
                (_, t) if t >= s.len() => w.fill(0.0),
                (Some(m), t) => w.copy_from_slice(m.row(t)),
                (None, _) => w.fill(1.0),
            }
        }
    }

    /// Number of time steps (longest sequence).
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// Number of sequences.
    pub fn batch(&self) -> usize {
        self.batch
    }
    /// Length of each sequence.
    pub fn lengths(&self) -> &[usize] {
        &self.lengths
    }
    /// Initial-state row of each sequence.
    pub fn init_index(&self) -> &[usize] {
        &self.init_index
    }
    /// `T(t)` of sequence `b`.
    pub fn target(&self, t: usize, b: usize) -> &[f64] {
        let at = (t * self.batch + b) * self.n_io;
        &self.targets[at..at + self.n_io]
    }
    /// Sum of the error weights (the number of scored values with unit weights).
    pub fn total_weight(&self) -> f64 {
        self.weights.iter().sum()
    }
}

fn check_sequence(model: &MtrnnModel, k: usize, s: &Sequence) -> Result<()> {
    let n_io = model.n_io();
    if s.targets.cols() != n_io {
        return Err(Error::Shape {
            what: format!("sequence {k} width (IO size)"),
            expected: n_io,
            actual: s.targets.cols(),
        });
    }
    if s.len() < 2 {
        return Err(Error::InvalidParameter {
            field: format!("sequences[{k}]"),
            reason: format!("needs at least 2 steps, got {}", s.len()),
        });
    }
    let act = model.io_activation();
    let (lo, hi) = act.range();
    if let Some((i, v)) = s.targets.as_slice().iter().enumerate().find(|(_, v)| !act.contains(**v)) {
        return Err(Error::InvalidParameter {
            field: format!("sequences[{k}].targets[{}][{}]", i / n_io, i % n_io),
            reason: format!("{v} is outside the output range ({lo}, {hi}) of the IO activation"),
        });
    }
    if let Some(w) = &s.weights {
        check_weights(k, s, w)?;
    }
    Ok(())
}

fn check_weights(k: usize, s: &Sequence, w: &Matrix) -> Result<()> {
    if w.shape() != s.targets.shape() {
        return Err(Error::Shape {
            what: format!("sequence {k} weights (rows x cols, flattened)"),
            expected: s.targets.rows() * s.targets.cols(),
            actual: w.rows() * w.cols(),
        });
    }
    if let Some((i, v)) = w.as_slice().iter().enumerate().find(|(_, v)| !(v.is_finite() && **v >= 0.0)) {
        return Err(Error::InvalidParameter {
            field: format!("sequences[{k}].weights[{}][{}]", i / w.cols(), i % w.cols()),
            reason: format!("must be finite and >= 0, got {v}"),
        });
    }
    Ok(())
}
