//! Initial-state inference (§3.2.3, eq. 3.4): with every weight fixed, find the `Cs(0)`,
//! `Ce(0)` (or PB) that make the network's closed-loop motion fit the given dimensions at the
//! given steps, e.g. only the initial state and the target image at `t = st`:
//!
//! ```text
//! E = sum_{t in {0, st}} sum_{i in IO} w_i(t) (y_i(t-1) - T_i(t))^2          (eq. 3.4)
//! u(0) <- u(0) - alpha dE/du(0)                                                 (eq. 2.6)
//! ```
//!
//! The `t = 0` term is met by feeding `T(0)` as the input `x(0)` (see [`super::data`]); the
//! caller scores the other steps through [`Sequence::scored_at`] or its own weights.
//!
//! Restarts: every candidate start (by default each learned code of the training sequences)
//! is optimised at once as one batch, and the candidate with the lowest final error wins.

use serde::{Deserialize, Serialize};

use super::data::{Batch, InputMode, Sequence};
use super::forward::Products;
use super::generate::{InitialState, generate};
use super::params::{MtrnnParams, Trainable, learned_init_groups};
use super::spec::MtrnnModel;
use super::train::{TrainConfig, Trainer};
use crate::error::{Error, Result};
use crate::matrix::Matrix;
use crate::optim::{Method, OptimiserConfig};

/// Settings of the inference. Not given by the thesis (which only says eq. 2.6 is reused).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InferenceConfig {
    /// Gradient iterations per candidate. Default 300.
    pub iterations: usize,
    /// Optimiser; only `init_learning_rate` matters. Default Adam with rate 0.05.
    pub optimiser: OptimiserConfig,
    /// Groups whose initial states are searched; `None` = every learned group (Cs, Ce, PB).
    pub groups: Option<Vec<String>>,
    /// Initial-state rows of the parameters to start from; `None` = all of them.
    pub candidates: Option<Vec<usize>>,
    /// Precision of the batched products (the candidates are one batch). Default `f32`.
    pub products: Products,
}

impl Default for InferenceConfig {
    fn default() -> Self {
        Self {
            iterations: 300,
            optimiser: OptimiserConfig {
                method: Method::ADAM,
                learning_rate: 0.0,
                init_learning_rate: 0.05,
                clip_norm: None,
            },
            groups: None,
            candidates: None,
            products: Products::training_default(),
        }
    }
}

/// The result of [`infer_initial_state`].
#[derive(Clone, Debug, PartialEq)]
pub struct Inferred {
    /// The winning `u(0)` row (width `n_init`), usable as [`InitialState::Code`].
    pub code: Vec<f64>,
    /// Its error (eq. 3.4) after optimisation.
    pub loss: f64,
    /// The candidate row it started from.
    pub start: usize,
    /// Final error of every candidate, in candidate order.
    pub candidate_losses: Vec<f64>,
    /// The closed-loop sequence generated from `code` and `T(0)`, `len x n_io`.
    pub outputs: Matrix,
}

/// Runs eq. 3.4 for one partially known sequence `target` (its `init_index` is ignored).
pub fn infer_initial_state(
    model: &MtrnnModel,
    params: &MtrnnParams,
    target: &Sequence,
    config: &InferenceConfig,
) -> Result<Inferred> {
    let candidates = candidate_rows(params, config)?;
    let mut start = params.clone();
    let rows: Vec<f64> = candidates.iter().flat_map(|&k| params.init.row(k).to_vec()).collect();
    start.init = Matrix::from_vec(candidates.len(), model.n_init(), rows).ok_or_else(|| Error::Shape {
        what: "candidate codes".into(),
        expected: model.n_init(),
        actual: 0,
    })?;
    let seqs: Vec<Sequence> =
        (0..candidates.len()).map(|k| Sequence { init_index: k, ..target.clone() }).collect();
    let batch = Batch::new(model, &seqs)?;
    let groups = config.groups.clone().unwrap_or_else(|| learned_init_groups(model));
    let train = TrainConfig {
        optimiser: config.optimiser.clone(),
        input_mode: InputMode::ClosedLoop,
        trainable: Trainable::InitialStates(groups),
        products: config.products,
    };
    let mut trainer = Trainer::new(model, start, train)?;
    for _ in 0..config.iterations {
        trainer.iterate(&batch)?;
    }
    trainer.loss(&batch)?;
    let losses = trainer.sequence_losses().to_vec();
    let best = (0..losses.len()).min_by(|&a, &b| losses[a].total_cmp(&losses[b])).unwrap_or(0);
    let code = trainer.params().init.row(best).to_vec();
    let outputs =
        generate(model, params, InitialState::Code(&code), target.targets.row(0), target.len())?.outputs;
    Ok(Inferred { code, loss: losses[best], start: candidates[best], candidate_losses: losses, outputs })
}

fn candidate_rows(params: &MtrnnParams, config: &InferenceConfig) -> Result<Vec<usize>> {
    let rows = config.candidates.clone().unwrap_or_else(|| (0..params.n_sequences()).collect());
    if rows.is_empty() {
        return Err(Error::InvalidParameter {
            field: "candidates".into(),
            reason: "no candidate initial states".into(),
        });
    }
    if let Some(&k) = rows.iter().find(|&&k| k >= params.n_sequences()) {
        return Err(Error::InvalidParameter {
            field: "candidates".into(),
            reason: format!("row {k} but the parameters hold {} initial states", params.n_sequences()),
        });
    }
    Ok(rows)
}
