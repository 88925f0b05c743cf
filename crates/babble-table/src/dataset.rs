//! The babbling dataset of §3.3.3: the protocol's motions ([`crate::protocol`]) run for each
//! tool, with their recordings and outcomes, and its arrays as `babble table dataset` writes
//! them.

use crate::error::Result;
use crate::outcome::Outcome;
use crate::params::WorldParams;
use crate::protocol::{KeyPoses, Motion, generate_motions};
use crate::tools::ToolKind;
use crate::world::{Recording, TableModel};

/// The babbling dataset: motions, their recordings and outcomes, in protocol order.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The motions.
    pub motions: Vec<Motion>,
    /// One recording per motion.
    pub recordings: Vec<Recording>,
    /// One outcome per motion.
    pub outcomes: Vec<Outcome>,
    /// Samples per motion.
    pub steps: usize,
    /// Camera image `(height, width)`.
    pub image_shape: (usize, usize),
}

/// One named array of a [`Dataset`] ([`Dataset::arrays`]), values flattened row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetArray {
    /// The array's name in the npz.
    pub name: &'static str,
    /// Its shape.
    pub shape: Vec<usize>,
    /// Its values.
    pub values: ArrayValues,
}

/// The values of a [`DatasetArray`]: recordings as `f64`, labels as `i64`.
#[derive(Debug, Clone, PartialEq)]
pub enum ArrayValues {
    /// Recorded values.
    F64(Vec<f64>),
    /// Labels.
    I64(Vec<i64>),
}

/// Generates the protocol's 128 motions for each tool (256 for `[I, T]`, §3.3.3).
pub fn generate_dataset(tools: &[ToolKind], params: &WorldParams, seed: u64) -> Result<Dataset> {
    let model = TableModel::new(params.clone())?;
    let keys = KeyPoses::new(&model)?;
    let motions: Vec<Motion> = tools.iter().flat_map(|&t| Motion::all_for(t)).collect();
    let recordings = generate_motions(&model, &keys, &motions, seed)?;
    let threshold = params.protocol.toward_threshold;
    let outcomes = recordings.iter().map(|r| Outcome::measure(r, threshold)).collect();
    let c = &params.camera;
    Ok(Dataset {
        motions,
        recordings,
        outcomes,
        steps: params.protocol.steps,
        image_shape: (c.height, c.width),
    })
}

impl Dataset {
    /// Number of motions.
    pub fn len(&self) -> usize {
        self.motions.len()
    }

    /// Whether there are no motions.
    pub fn is_empty(&self) -> bool {
        self.motions.is_empty()
    }

    /// `joints`, `N x steps x 3`, scaled to `[0.1, 0.9]`, flattened row-major.
    pub fn joints_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.joints_scaled.iter().flatten().copied()).collect()
    }

    /// `images`, `N x steps x height x width`, flattened.
    pub fn images_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.images.iter().flatten().copied()).collect()
    }

    /// `grasp`, `N x steps`.
    pub fn grasp_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.grasp.iter().copied()).collect()
    }

    /// `object_pose`, `N x steps x 3`.
    pub fn object_pose_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.object_pose.iter().flatten().copied()).collect()
    }

    /// `tool_pose`, `N x steps x 3`.
    pub fn tool_pose_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.tool_pose.iter().flatten().copied()).collect()
    }

    /// `label_tool` (index in [`ToolKind::ALL`]), `N`.
    pub fn label_tool(&self) -> Vec<i64> {
        self.motions.iter().map(|m| m.tool.label()).collect()
    }

    /// `label_grasp_position` (touch 0..4 from the handle end), `N`.
    pub fn label_grasp_position(&self) -> Vec<i64> {
        self.motions.iter().map(|m| m.touch as i64).collect()
    }

    /// `label_key_poses` `[touch, stretch, finish]`, `N x 3`.
    pub fn label_key_poses(&self) -> Vec<i64> {
        self.motions.iter().flat_map(|m| m.key_pose_label()).collect()
    }

    /// `label_grasp` (1 = grasping motion), `N`.
    pub fn label_grasp(&self) -> Vec<i64> {
        self.motions.iter().map(|m| i64::from(m.grasp)).collect()
    }

    /// `label_object_location` (0..4), `N`.
    pub fn label_object_location(&self) -> Vec<i64> {
        self.motions.iter().map(|m| m.object_location as i64).collect()
    }

    /// Every array of the dataset with its shape, in the order and under the names of `babble
    /// table dataset`'s npz (and of the Python `babble.tabletop.dataset`): `joints`, `images`,
    /// `grasp`, `object_pose`, `tool_pose` (`f64`), then the `label_*` arrays (`i64`).
    pub fn arrays(&self) -> Vec<DatasetArray> {
        let (n, s) = (self.len(), self.steps);
        let (h, w) = self.image_shape;
        let f =
            |name, shape: Vec<usize>, values| DatasetArray { name, shape, values: ArrayValues::F64(values) };
        let i =
            |name, shape: Vec<usize>, values| DatasetArray { name, shape, values: ArrayValues::I64(values) };
        vec![
            f("joints", vec![n, s, 3], self.joints_flat()),
            f("images", vec![n, s, h, w], self.images_flat()),
            f("grasp", vec![n, s], self.grasp_flat()),
            f("object_pose", vec![n, s, 3], self.object_pose_flat()),
            f("tool_pose", vec![n, s, 3], self.tool_pose_flat()),
            i("label_tool", vec![n], self.label_tool()),
            i("label_grasp_position", vec![n], self.label_grasp_position()),
            i("label_key_poses", vec![n, 3], self.label_key_poses()),
            i("label_grasp", vec![n], self.label_grasp()),
            i("label_object_location", vec![n], self.label_object_location()),
        ]
    }

    /// Fraction of motions of `tool` that moved the object toward the robot.
    pub fn toward_fraction(&self, tool: ToolKind) -> f64 {
        let sel: Vec<bool> = self
            .motions
            .iter()
            .zip(&self.outcomes)
            .filter(|(m, _)| m.tool == tool)
            .map(|(_, o)| o.moved_toward_robot)
            .collect();
        if sel.is_empty() { 0.0 } else { sel.iter().filter(|&&b| b).count() as f64 / sel.len() as f64 }
    }
}
