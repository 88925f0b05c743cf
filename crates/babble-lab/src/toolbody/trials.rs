//! Inferred and executed test motions (§3.2.3, §3.4): for each tested protocol motion of a
//! tool, the `u(0)` code eq. 3.4 infers from the motion's initial state and its target image
//! at sample `st`, the closed-loop motion it generates, and what that motion did in the tabletop
//! world. Computed once per config and cached ([`super::Pipeline::trials`]), so that every
//! chapter-3 figure reads the same codes.
//!
//! The target image is either the recorded camera image at sample `st`
//! ([`TargetImage::Recorded`], §3.4.2-3.4.5) or the same instant rendered without the tool
//! ([`TargetImage::WithoutTool`], §3.4.1.2: "to prevent determining the grasping position
//! directly from the target image, it is shown without the tool").
//!
//! The grasping position of an executed motion is the touch of the protocol (Figure 3.4-(b),
//! distances `s_i` from the handle end along the shaft) nearest to the fingertip at the first
//! grasped sample, expressed in the tool frame: `i* = argmin_i |s_tip − s_i|`; touches 0, 1 are
//! the bottom of the tool (near the robot), 2, 3 its top.

use babble_nn::autoencoder::Autoencoder;
use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{MtrnnModel, MtrnnParams};
use babble_table::{PlanarPose, Recording, SceneState, TableModel, ToolKind};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::data::{IO_DIMS, ToolData, clamp_features, feature_dims};
use super::generation::{GenerationConfig, Goal, execute, infer_motion};
use crate::error::{Error, Result};

/// Which image the robot is shown as target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetImage {
    /// The recorded camera image at sample `st`.
    Recorded,
    /// The same instant rendered without the tool (§3.4.1.2, Figure 3.6).
    WithoutTool,
}

/// One inferred and executed test motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Index of the target motion in the tool's [`babble_table::Motion::all_for`].
    pub motion: usize,
    /// The inferred `u(0)` (Cs then Ce, pre-activation).
    pub code: Vec<f64>,
    /// Eq. 3.4 error of the code.
    pub loss: f64,
    /// The target image's scaled features (15).
    pub target_features: Vec<f64>,
    /// Generated closed-loop outputs, `steps x 19`, row-major (row 0 is `x(0)`).
    pub outputs: Vec<f64>,
    /// Object centre at the start (m).
    pub initial_object: [f64; 2],
    /// Object centre in the target motion's recording at sample `st` (m).
    pub target_object: [f64; 2],
    /// Object centre at the end of the executed motion (m).
    pub final_object: [f64; 2],
    /// First sample at which the executed motion held the tool.
    pub grasped_at: Option<usize>,
    /// Protocol touch (0..4) nearest to where it grasped (module doc).
    pub grasp_touch: Option<usize>,
}

impl TrialRecord {
    /// The generated outputs as a `steps x 19` matrix.
    pub fn output_matrix(&self) -> Result<Matrix> {
        Matrix::from_vec(self.outputs.len() / IO_DIMS, IO_DIMS, self.outputs.clone()).ok_or_else(|| {
            Error::data("trial", format!("{} outputs, not rows of {IO_DIMS}", self.outputs.len()))
        })
    }

    /// Sigmoid activations of the code, `Cs(0)` then `Ce(0)`.
    pub fn activations(&self) -> Vec<f64> {
        self.code.iter().map(|u| 1.0 / (1.0 + (-u).exp())).collect()
    }

    /// Whether the executed motion grasped the top of the tool (touch 2 or 3); `None` if it
    /// never grasped.
    pub fn grasped_top(&self) -> Option<bool> {
        self.grasp_touch.map(|t| t >= 2)
    }
}

/// What [`run_trials`] needs besides the recordings.
pub(crate) struct TrialInputs<'a> {
    /// The tabletop world.
    pub table: &'a TableModel,
    /// The autoencoder (for targets rendered without the tool).
    pub ae: &'a Autoencoder,
    /// The modulated network.
    pub model: &'a MtrnnModel,
    /// Its parameters.
    pub params: &'a MtrnnParams,
    /// Eq. 3.4 settings (its `st` is the target sample).
    pub generation: &'a GenerationConfig,
    /// Which target image.
    pub target: TargetImage,
}

impl std::fmt::Debug for TrialInputs<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrialInputs")
            .field("generation", self.generation)
            .field("target", &self.target)
            .finish_non_exhaustive()
    }
}

/// Infers, generates and executes every motion of `data` (in parallel; the result does not
/// depend on the number of threads).
pub(crate) fn run_trials(inputs: &TrialInputs<'_>, data: &ToolData) -> Result<Vec<TrialRecord>> {
    let st = inputs.generation.st;
    if !(2..=data.steps).contains(&st) {
        return Err(Error::data("trials", format!("st = {st} outside 2..={} recorded samples", data.steps)));
    }
    let features = data.features(inputs.ae)?;
    (0..data.len()).into_par_iter().map(|k| run_trial(inputs, data, &features, k)).collect()
}

fn run_trial(inputs: &TrialInputs<'_>, data: &ToolData, features: &Matrix, k: usize) -> Result<TrialRecord> {
    let st = inputs.generation.st;
    let seq = data.sequence(k, features);
    let target = match inputs.target {
        TargetImage::Recorded => seq.row(st - 1)[feature_dims()].to_vec(),
        TargetImage::WithoutTool => toolless_features(inputs, data, k, st - 1)?,
    };
    let goal = Goal::new(seq.row(0).to_vec(), target.clone(), st, data.steps)?;
    let trial = infer_motion(inputs.model, inputs.params, &goal, inputs.generation)?;
    let rec = execute(inputs.table, data.scene(k, inputs.table.params()), &trial.outputs)?;
    let last = rec.object_pose.last().map_or([f64::NAN; 2], |p| [p[0], p[1]]);
    Ok(TrialRecord {
        motion: data.motion_index[k],
        code: trial.code,
        loss: trial.loss,
        target_features: target,
        outputs: trial.outputs.as_slice().to_vec(),
        initial_object: data.object_at(k, 0),
        target_object: data.object_at(k, st - 1),
        final_object: last,
        grasped_at: rec.grasped_at,
        grasp_touch: grasp_touch(inputs.table, &rec),
    })
}

/// The recorded instant `t` of motion `k` as the camera would see it without the tool.
pub(crate) fn toolless_image(table: &TableModel, data: &ToolData, k: usize, t: usize) -> Vec<f64> {
    let state = toolless_state(table, data, k, t);
    table.camera().capture(table.arm(), &state, table.object_radius()).pixels
}

/// The scene of motion `k` at sample `t` with the tool removed (joints and object recorded).
pub(crate) fn toolless_state(table: &TableModel, data: &ToolData, k: usize, t: usize) -> SceneState {
    let j = (k * data.steps + t) * 3;
    let scaled = [data.joints[j], data.joints[j + 1], data.joints[j + 2]];
    SceneState {
        joints: table.arm().unscale(scaled),
        tool: ToolKind::Hand,
        tool_pose: PlanarPose::new(0.0, 0.0, 0.0),
        object: data.object_at(k, t),
    }
}

fn toolless_features(inputs: &TrialInputs<'_>, data: &ToolData, k: usize, t: usize) -> Result<Vec<f64>> {
    let img = toolless_image(inputs.table, data, k, t);
    let m = Matrix::from_vec(1, img.len(), img).ok_or_else(|| Error::data("target image", "empty"))?;
    let mut f = inputs.ae.features(&m)?;
    clamp_features(f.as_mut_slice());
    Ok(f.row(0).to_vec())
}

/// The protocol touch nearest to the fingertip at the first grasped sample (module doc).
pub fn grasp_touch(table: &TableModel, rec: &Recording) -> Option<usize> {
    let k = rec.grasped_at?;
    let [x, y, a] = *rec.tool_pose.get(k)?;
    let tip = table.arm().fingertip(*rec.joints.get(k)?);
    let s = PlanarPose::new(x, y, a).inverse_transform_point(tip)[1];
    let offsets = table.params().protocol.touch_offsets;
    (0..offsets.len()).min_by(|&i, &j| (s - offsets[i]).abs().total_cmp(&(s - offsets[j]).abs()))
}
