//! Motion generation from the initial state and a target image (§3.2.3, Figure 3.2-(c)) and its
//! execution in the tabletop world.
//!
//! With every weight fixed, `Cs(0)` and `Ce(0)` are found by gradient descent (eq. 2.6) on
//!
//! ```text
//! E = Σ_{t ∈ {0, st}} Σ_{i ∈ IO} (y_i(t−1) − T_i(t))²                         (eq. 3.4)
//! ```
//!
//! where only part of the IO is shown: at `t = 0` the whole initial state (joints, image
//! features, grasp signal), which enters as `x(0)` and so holds exactly, and at `t = st` the
//! target image's 15 features. Reading of `st`: the thesis records 30 samples and uses
//! `st = 30` for the final image, so it counts samples from 1; sample `st` is row `st − 1` of a
//! babble sequence, and `st` must lie in `2..=steps` (row 0 is the given initial state).
//!
//! The winning code generates the motion closed loop (eq. 2.3); its joint outputs, unscaled to
//! radians, are the commanded angles of a tabletop episode and its grasp output the commanded
//! grasp signal (the hand grasps on contact while the signal exceeds the threshold, 0.5).
//! Candidate starts of the search are `candidates` training codes evenly spaced over the rows
//! (no label is used to choose them).

use babble_nn::autoencoder::Autoencoder;
use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{
    InferenceConfig, InitialState, MtrnnModel, MtrnnParams, MtrnnSpec, Products, Sequence, generate,
    infer_initial_state,
};
use babble_nn::optim::OptimiserConfig;
use babble_table::{Episode, GraspCommand, Recording, Scene, TableModel};
use serde::{Deserialize, Serialize};

use super::data::{GRASP_DIM, IO_DIMS, JOINT_DIMS, clamp_features, feature_dims};
use crate::error::{Error, Result};

/// Settings of eq. 3.4's search. The thesis gives none (it reuses eq. 2.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenerationConfig {
    /// Gradient iterations per candidate. Default 200.
    pub iterations: usize,
    /// Learning rate of `Cs(0)`, `Ce(0)` (Adam). Default 0.05.
    pub learning_rate: f64,
    /// Training codes tried as starts, evenly spaced over the rows. Default 16.
    pub candidates: usize,
    /// Sample of the target image, counted from 1 (module doc). Default 30 (§3.4.5).
    pub st: usize,
    /// Precision of the batched products of the search (the candidates are one batch).
    /// Default `f32`.
    #[serde(default = "Products::training_default")]
    pub products: Products,
}

impl Default for GenerationConfig {
    fn default() -> Self {
        Self {
            iterations: 200,
            learning_rate: 0.05,
            candidates: 16,
            st: 30,
            products: Products::training_default(),
        }
    }
}

/// What the robot is shown: the initial IO row and the target image's features at sample `st`.
#[derive(Debug, Clone, PartialEq)]
pub struct Goal {
    /// `T(0)`: joints, features and grasp signal at the start (19 values).
    pub x0: Vec<f64>,
    /// The target image's scaled features (15 values).
    pub target: Vec<f64>,
    /// Sample of the target image, counted from 1 (module doc).
    pub st: usize,
    /// Samples of the generated motion (30).
    pub steps: usize,
}

impl Goal {
    /// Checks sizes and `st`.
    pub fn new(x0: Vec<f64>, target: Vec<f64>, st: usize, steps: usize) -> Result<Self> {
        if x0.len() != IO_DIMS {
            return Err(Error::data(
                "goal",
                format!("initial state has {} values, expected {IO_DIMS}", x0.len()),
            ));
        }
        let n_f = feature_dims().len();
        if target.len() != n_f {
            return Err(Error::data("goal", format!("target has {} features, expected {n_f}", target.len())));
        }
        if !(2..=steps).contains(&st) {
            return Err(Error::data(
                "goal",
                format!("target step st = {st} outside the sequence (2..={steps})"),
            ));
        }
        Ok(Self { x0, target, st, steps })
    }

    /// A goal from images: the initial joints (scaled), image and grasp signal, and the target
    /// image, encoded by `ae`; images of the wrong size are refused.
    pub fn from_images(
        ae: &Autoencoder,
        joints: [f64; 3],
        image: &[f64],
        grasp: f64,
        target_image: &[f64],
        st: usize,
        steps: usize,
    ) -> Result<Self> {
        let px = ae.config().pixels();
        for (what, img) in [("initial image", image), ("target image", target_image)] {
            if img.len() != px {
                let (w, h) = (ae.config().image_width, ae.config().image_height);
                return Err(Error::data(
                    "goal",
                    format!("{what} has {} pixels, expected {px} ({w} x {h})", img.len()),
                ));
            }
        }
        let both = Matrix::from_vec(2, px, [image, target_image].concat())
            .ok_or_else(|| Error::data("goal", "images"))?;
        let mut f = ae.features(&both)?;
        clamp_features(f.as_mut_slice());
        let mut x0 = joints.to_vec();
        x0.extend_from_slice(f.row(0));
        x0.push(grasp);
        Self::new(x0, f.row(1).to_vec(), st, steps)
    }

    /// The partially known sequence of eq. 3.4, scored at `st` on the image features.
    fn sequence(&self) -> Result<Sequence> {
        let mut t = Matrix::filled(self.steps, IO_DIMS, 0.5);
        t.row_mut(0).copy_from_slice(&self.x0);
        t.row_mut(self.st - 1)[feature_dims()].copy_from_slice(&self.target);
        let dims: Vec<usize> = feature_dims().collect();
        Ok(Sequence::scored_at(t, 0, &[self.st - 1], &dims))
    }
}

/// A generated motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Trial {
    /// Closed-loop outputs, `steps x 19` (row 0 is `x(0)`).
    pub outputs: Matrix,
    /// The `u(0)` code of Cs, Ce (PB) that generated it.
    pub code: Vec<f64>,
    /// Eq. 3.4 error of the code (NaN for a code not inferred).
    pub loss: f64,
}

/// Refuses networks that are not a modulated chapter-3 model (`ch3` or `ch3-pb`).
pub fn check_modulated(model: &MtrnnModel) -> Result<()> {
    let s = model.spec();
    if s == &MtrnnSpec::ch3() || s == &MtrnnSpec::ch3_pb() {
        Ok(())
    } else {
        Err(Error::data(
            "network",
            "expected the modulated `ch3` (or `ch3-pb`) preset: IO 19, Cf 50, Cs 5, Ce 5",
        ))
    }
}

/// Eq. 3.4: infers `Cs(0)`, `Ce(0)` for `goal` and generates the motion closed loop.
pub fn infer_motion(
    model: &MtrnnModel,
    params: &MtrnnParams,
    goal: &Goal,
    cfg: &GenerationConfig,
) -> Result<Trial> {
    check_modulated(model)?;
    let n = params.n_sequences();
    let k = cfg.candidates.clamp(1, n.max(1));
    let candidates: Vec<usize> = (0..k).map(|i| i * n / k).collect();
    let config = InferenceConfig {
        iterations: cfg.iterations,
        optimiser: OptimiserConfig {
            init_learning_rate: cfg.learning_rate,
            ..InferenceConfig::default().optimiser
        },
        groups: None,
        candidates: Some(candidates),
        products: cfg.products,
    };
    let inferred = infer_initial_state(model, params, &goal.sequence()?, &config)?;
    Ok(Trial { outputs: inferred.outputs, code: inferred.code, loss: inferred.loss })
}

/// The chance baseline: the motion generated from training code `row` (no inference).
pub fn random_code_motion(
    model: &MtrnnModel,
    params: &MtrnnParams,
    goal: &Goal,
    row: usize,
) -> Result<Trial> {
    check_modulated(model)?;
    let g = generate(model, params, InitialState::Sequence(row), &goal.x0, goal.steps)?;
    Ok(Trial { outputs: g.outputs, code: params.init.row(row).to_vec(), loss: f64::NAN })
}

/// Runs generated `outputs` in the tabletop world from `scene`: joints unscaled to radians
/// (clamped to the joint ranges), the grasp output as the commanded grasp signal.
pub fn execute(table: &TableModel, scene: Scene, outputs: &Matrix) -> Result<Recording> {
    if outputs.cols() != IO_DIMS {
        return Err(Error::data(
            "generated motion",
            format!("{} columns, expected {IO_DIMS}", outputs.cols()),
        ));
    }
    let arm = table.arm();
    let joints: Vec<[f64; 3]> = (0..outputs.rows())
        .map(|t| {
            let r = &outputs.row(t)[JOINT_DIMS];
            arm.clamp(arm.unscale([r[0], r[1], r[2]]))
        })
        .collect();
    let grasp: Vec<f64> = (0..outputs.rows()).map(|t| outputs.row(t)[GRASP_DIM]).collect();
    Ok(Episode::run(table, scene, &joints, &GraspCommand::Signal(grasp))?)
}
