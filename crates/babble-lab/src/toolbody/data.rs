//! The chapter-3 teaching data of one tool: the babbling recordings of §3.3.3 (joint angles,
//! camera images, grasp signal, object track) and their MTRNN sequences
//! `T(t) = [q(t), f(t), g(t)]` (Table 3.2), `f = AE features scaled to [0.1, 0.9]` (eq. 3.1).
//!
//! Features of untrained tools may leave `[0.1, 0.9]` (the scaling is fitted on the training
//! images); they are clamped to `[FEATURE_CLAMP, 1 − FEATURE_CLAMP]` so that they stay inside
//! the sigmoid's open range `(0, 1)` that the MTRNN's IO nodes can produce.

use std::path::Path;

use babble_nn::autoencoder::Autoencoder;
use babble_nn::matrix::Matrix;
use babble_table::protocol::{KeyPoses, generate_motions};
use babble_table::{Dataset, Motion, Outcome, PlanarPose, Scene, TableModel, ToolKind, WorldParams};

use crate::error::{Error, Result};
use crate::output::{Npz, NpzArray, write_npz};

/// Joint-angle IO dimensions `0..3` (Table 3.2).
pub const JOINT_DIMS: std::ops::Range<usize> = 0..3;
/// Grasp-signal IO dimension (Table 3.2).
pub const GRASP_DIM: usize = 18;
/// IO width: 3 joints + 15 features + 1 grasp (Table 3.2).
pub const IO_DIMS: usize = 19;
/// Margin keeping clamped features inside the sigmoid's open range (module doc).
pub(crate) const FEATURE_CLAMP: f64 = 1e-3;

/// Image-feature IO dimensions `3..18` (Table 3.2).
pub fn feature_dims() -> std::ops::Range<usize> {
    3..GRASP_DIM
}

/// The recordings of some (usually all 128) protocol motions of one tool.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolData {
    /// The tool.
    pub tool: ToolKind,
    /// The motions (all 128: non-grasping first, then grasping, [`Motion::all_for`] order).
    pub motions: Vec<Motion>,
    /// Index of each motion in [`Motion::all_for`] of the tool.
    pub motion_index: Vec<usize>,
    /// Samples per motion (30, §3.3.3).
    pub steps: usize,
    /// Pixels per image (32 x 24 = 768).
    pub pixels: usize,
    /// Scaled joint angles, `N x steps x 3`.
    pub joints: Vec<f64>,
    /// Camera images, `N x steps x pixels`.
    pub images: Vec<f64>,
    /// Grasp signal, `N x steps`.
    pub grasp: Vec<f64>,
    /// Object centre (m), `N x steps x 2`.
    pub object: Vec<f64>,
}

impl ToolData {
    /// Runs the protocol motions `indices` (into [`Motion::all_for`]) of `tool`. Each motion
    /// draws its object jitter from `seed` and its place in `indices` (the jitter is 0 by
    /// default, and then the recordings equal those of [`babble_table::generate_dataset`]).
    pub fn generate(tool: ToolKind, indices: &[usize], world: &WorldParams, seed: u64) -> Result<Self> {
        let model = TableModel::new(world.clone())?;
        let keys = KeyPoses::new(&model)?;
        let all = Motion::all_for(tool);
        let motions: Vec<Motion> = indices
            .iter()
            .map(|&i| {
                all.get(i)
                    .copied()
                    .ok_or_else(|| Error::data(tool.name(), format!("motion {i} of {}", all.len())))
            })
            .collect::<Result<_>>()?;
        let recordings = generate_motions(&model, &keys, &motions, seed)?;
        let outcomes =
            recordings.iter().map(|r| Outcome::measure(r, world.protocol.toward_threshold)).collect();
        let c = &world.camera;
        let data = Dataset {
            motions,
            recordings,
            outcomes,
            steps: world.protocol.steps,
            image_shape: (c.height, c.width),
        };
        Ok(Self::from_dataset(tool, indices.to_vec(), &data))
    }

    /// Takes the arrays of a one-tool babbling dataset whose motions are `motion_index`.
    pub fn from_dataset(tool: ToolKind, motion_index: Vec<usize>, data: &Dataset) -> Self {
        let object = data.object_pose_flat().chunks(3).flat_map(|p| [p[0], p[1]]).collect();
        Self {
            tool,
            motions: data.motions.clone(),
            motion_index,
            steps: data.steps,
            pixels: data.image_shape.0 * data.image_shape.1,
            joints: data.joints_flat(),
            images: data.images_flat(),
            grasp: data.grasp_flat(),
            object,
        }
    }

    /// Number of motions.
    pub fn len(&self) -> usize {
        self.motions.len()
    }

    /// Whether there are no motions.
    pub fn is_empty(&self) -> bool {
        self.motions.is_empty()
    }

    /// Writes the arrays as npz.
    pub fn save(&self, path: &Path) -> Result<()> {
        let (n, s) = (self.len(), self.steps);
        let index: Vec<i64> = self.motion_index.iter().map(|&i| i as i64).collect();
        write_npz(
            path,
            &[
                NpzArray::i64("motion_index", &[n], &index),
                NpzArray::f64("joints", &[n, s, 3], &self.joints),
                NpzArray::f64("images", &[n, s, self.pixels], &self.images),
                NpzArray::f64("grasp", &[n, s], &self.grasp),
                NpzArray::f64("object", &[n, s, 2], &self.object),
            ],
        )
    }

    /// Reads what [`ToolData::save`] wrote.
    pub fn load(tool: ToolKind, path: &Path) -> Result<Self> {
        let npz = Npz::read(path)?;
        let images = npz.get_rank("images", 3)?;
        let (n, steps, pixels) = (images.shape[0], images.shape[1], images.shape[2]);
        let all = Motion::all_for(tool);
        let motion_index: Vec<usize> =
            npz.get_rank("motion_index", 1)?.data.iter().map(|&v| v as usize).collect();
        if motion_index.len() != n || motion_index.iter().any(|&i| i >= all.len()) {
            return Err(Error::data(
                path,
                format!("`motion_index` does not name {n} motions of {}", tool.name()),
            ));
        }
        let motions = motion_index.iter().map(|&i| all[i]).collect();
        let get = |name: &str, rank: usize, width: usize| -> Result<Vec<f64>> {
            let a = npz.get_rank(name, rank)?;
            if a.data.len() != n * steps * width {
                return Err(Error::data(
                    path,
                    format!("`{name}` has {} values, expected {}", a.data.len(), n * steps * width),
                ));
            }
            Ok(a.data.clone())
        };
        Ok(Self {
            tool,
            motions,
            motion_index,
            steps,
            pixels,
            joints: get("joints", 3, 3)?,
            images: images.data.clone(),
            grasp: get("grasp", 2, 1)?,
            object: get("object", 3, 2)?,
        })
    }

    /// Image of motion `k` at sample `t`.
    pub fn image(&self, k: usize, t: usize) -> &[f64] {
        let at = (k * self.steps + t) * self.pixels;
        &self.images[at..at + self.pixels]
    }

    /// Object centre of motion `k` at sample `t` (m).
    pub fn object_at(&self, k: usize, t: usize) -> [f64; 2] {
        let at = (k * self.steps + t) * 2;
        [self.object[at], self.object[at + 1]]
    }

    /// Every image, one per row (`N * steps x pixels`).
    pub fn image_matrix(&self) -> Result<Matrix> {
        Matrix::from_vec(self.len() * self.steps, self.pixels, self.images.clone())
            .ok_or_else(|| Error::data(self.tool.name(), "ragged images"))
    }

    /// The AE features of every image, scaled and clamped (module doc), `N * steps x 15`.
    pub fn features(&self, ae: &Autoencoder) -> Result<Matrix> {
        let mut f = ae.features(&self.image_matrix()?)?;
        clamp_features(f.as_mut_slice());
        Ok(f)
    }

    /// The MTRNN teaching sequence of motion `k`, `steps x 19`, from precomputed `features`
    /// ([`ToolData::features`]).
    pub fn sequence(&self, k: usize, features: &Matrix) -> Matrix {
        let mut m = Matrix::zeros(self.steps, IO_DIMS);
        for t in 0..self.steps {
            let row = m.row_mut(t);
            let j = (k * self.steps + t) * 3;
            row[JOINT_DIMS].copy_from_slice(&self.joints[j..j + 3]);
            row[feature_dims()].copy_from_slice(features.row(k * self.steps + t));
            row[GRASP_DIM] = self.grasp[k * self.steps + t];
        }
        m
    }

    /// The initial scene of motion `k`: the protocol's tool pose and the recorded object start.
    pub fn scene(&self, k: usize, world: &WorldParams) -> Scene {
        let p = world.protocol.tool_pose;
        Scene {
            tool: self.tool,
            tool_pose: PlanarPose::new(p[0], p[1], p[2].to_radians()),
            object: self.object_at(k, 0),
        }
    }
}

/// Clamps scaled features into `[FEATURE_CLAMP, 1 − FEATURE_CLAMP]`.
pub(crate) fn clamp_features(values: &mut [f64]) {
    values.iter_mut().for_each(|v| *v = v.clamp(FEATURE_CLAMP, 1.0 - FEATURE_CLAMP));
}
