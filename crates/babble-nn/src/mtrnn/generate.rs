//! Motion generation from a trained network: offline closed-loop regeneration of a sequence
//! from its initial state alone (eq. 2.3, `x(t+1) = y(t)`), and the step-wise [`Generator`]
//! for online generation, where chosen input dimensions come each step from outside (the
//! measured robot state, §2.3.4.2) and the rest are the network's own predictions.
//!
//! ```
//! use babble_nn::mtrnn::{Generator, InitConfig, InitialState, MtrnnParams, MtrnnSpec};
//! let model = MtrnnSpec::ch2().validate().unwrap();
//! let params = MtrnnParams::random(&model, 1, &InitConfig::default());
//! let mut g = Generator::new(&model, &params, InitialState::Sequence(0), &[0.5; 24]).unwrap();
//! let y1 = g.step(&[]).unwrap().to_vec();          // prediction of step 1 from x(0)
//! let y2 = g.step(&[(0, 0.4), (1, 0.6)]).unwrap(); // measured dims 0, 1 replace y1's
//! assert_eq!((y1.len(), y2.len()), (24, 24));
//! ```

use super::forward::{forward_step, initial_state};
use super::params::MtrnnParams;
use super::spec::MtrnnModel;
use crate::error::{Error, Result};
use crate::matrix::Matrix;

/// Where a generated sequence's learned initial states come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialState<'a> {
    /// Row `k` of [`MtrnnParams::init`] (a trained sequence).
    Sequence(usize),
    /// An explicit `u(0)` row of width `n_init` (e.g. from inference, eq. 3.4).
    Code(&'a [f64]),
}

/// A generated sequence, indexed like the training data: row 0 is `x(0)`, row `t >= 1` is
/// `y(t)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Generated {
    /// IO outputs, `steps x n_io`.
    pub outputs: Matrix,
    /// S-MTRNN variances `v(t)` (row 0 is 0), `steps x n_io`; `None` for an MTRNN.
    pub variances: Option<Matrix>,
    /// Context activations `C(t)`, `steps x n_ctx`.
    pub contexts: Matrix,
}

/// Closed-loop generation of `steps` rows from `x0` and an initial state.
pub fn generate(
    model: &MtrnnModel,
    params: &MtrnnParams,
    init: InitialState<'_>,
    x0: &[f64],
    steps: usize,
) -> Result<Generated> {
    let mut g = Generator::new(model, params, init, x0)?;
    let n_io = model.n_io();
    let mut outputs = Matrix::zeros(steps, n_io);
    let mut variances = (!model.is_mtrnn()).then(|| Matrix::zeros(steps, n_io));
    let mut contexts = Matrix::zeros(steps, model.n_ctx());
    if steps > 0 {
        outputs.row_mut(0).copy_from_slice(x0);
        contexts.row_mut(0).copy_from_slice(g.contexts());
    }
    for t in 1..steps {
        outputs.row_mut(t).copy_from_slice(g.step(&[])?);
        if let Some(v) = variances.as_mut() {
            v.row_mut(t).copy_from_slice(g.variances());
        }
        contexts.row_mut(t).copy_from_slice(g.contexts());
    }
    Ok(Generated { outputs, variances, contexts })
}

/// Step-by-step generation with optional outside inputs (batch of one).
#[derive(Clone, Debug)]
pub struct Generator<'m> {
    model: &'m MtrnnModel,
    params: &'m MtrnnParams,
    z: Vec<f64>,
    z_next: Vec<f64>,
    u: Vec<f64>,
    a: Vec<f64>,
    o: Vec<f64>,
    y: Vec<f64>,
    v: Vec<f64>,
    step: usize,
}

impl<'m> Generator<'m> {
    /// Starts at `t = 0` with input `x(0) = x0` (strictly inside the IO activation's range).
    pub fn new(
        model: &'m MtrnnModel,
        params: &'m MtrnnParams,
        init: InitialState<'_>,
        x0: &[f64],
    ) -> Result<Self> {
        params.check(model)?;
        check_x0(model, x0)?;
        let row = init_row(model, params, init)?;
        let (n_in, n_io) = (model.n_in(), model.n_io());
        let mut g = Self {
            model,
            params,
            z: vec![0.0; n_in],
            z_next: vec![0.0; n_in],
            u: vec![0.0; model.n_rec()],
            a: vec![0.0; model.n_rec()],
            o: vec![0.0; model.n_out()],
            y: vec![0.0; n_io],
            v: vec![0.0; if model.n_out() > 0 { n_io } else { 0 }],
            step: 0,
        };
        initial_state(model, x0, &row, &mut g.z, &mut g.u);
        Ok(g)
    }

    /// Replaces the given dimensions of the current input `x(t)` by outside values
    /// `(dimension, value)`, then advances one step: returns `y(t+1)`, which becomes the next
    /// input for every dimension not overridden at the next call.
    pub fn step(&mut self, overrides: &[(usize, f64)]) -> Result<&[f64]> {
        let n_io = self.model.n_io();
        for &(d, value) in overrides {
            if d >= n_io {
                return Err(Error::Shape {
                    what: "override dimension (must be < IO size)".into(),
                    expected: n_io,
                    actual: d,
                });
            }
            self.z[d] = value;
        }
        let (m, p) = (self.model, self.params);
        forward_step(
            m,
            p,
            &self.z,
            &mut self.z_next,
            &mut self.u,
            (&mut self.a, &mut self.o),
            &mut self.y,
            &mut self.v,
            1,
        );
        self.z_next[..n_io].copy_from_slice(&self.y);
        std::mem::swap(&mut self.z, &mut self.z_next);
        self.step += 1;
        Ok(&self.y)
    }

    /// The context activations `C(t)` at the current step.
    pub fn contexts(&self) -> &[f64] {
        &self.z[self.model.n_io()..]
    }

    /// The S-MTRNN variances of the last step (empty for an MTRNN).
    pub fn variances(&self) -> &[f64] {
        &self.v
    }

    /// The current input `x(t)`.
    pub fn input(&self) -> &[f64] {
        &self.z[..self.model.n_io()]
    }

    /// The current step `t`.
    pub fn step_index(&self) -> usize {
        self.step
    }
}

fn init_row(model: &MtrnnModel, params: &MtrnnParams, init: InitialState<'_>) -> Result<Vec<f64>> {
    match init {
        InitialState::Sequence(k) if k < params.n_sequences() => Ok(params.init.row(k).to_vec()),
        InitialState::Sequence(k) => Err(Error::InvalidParameter {
            field: "initial_state.sequence".into(),
            reason: format!("{k} but the parameters hold {} initial states", params.n_sequences()),
        }),
        InitialState::Code(c) if c.len() == model.n_init() => Ok(c.to_vec()),
        InitialState::Code(c) => Err(Error::Shape {
            what: "initial-state code (n_init)".into(),
            expected: model.n_init(),
            actual: c.len(),
        }),
    }
}

fn check_x0(model: &MtrnnModel, x0: &[f64]) -> Result<()> {
    if x0.len() != model.n_io() {
        return Err(Error::Shape { what: "x(0) (IO size)".into(), expected: model.n_io(), actual: x0.len() });
    }
    let act = model.io_activation();
    if let Some((i, v)) = x0.iter().enumerate().find(|(_, v)| !act.contains(**v)) {
        let (lo, hi) = act.range();
        return Err(Error::InvalidParameter {
            field: format!("x0[{i}]"),
            reason: format!("{v} is outside the output range ({lo}, {hi}) of the IO activation"),
        });
    }
    Ok(())
}
