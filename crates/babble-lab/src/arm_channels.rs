//! The 24 input-output channels of the chapter-2 MTRNN (Table 2.3) and their fixed physical
//! ranges: 7 joint angles, 7 joint velocities, 7 joint torques and the 3D end-effector position.
//!
//! Joint-angle ranges are the model's joint limits (Table 2.1). The thesis gives no velocity,
//! torque or workspace bounds; babble's defaults below are chosen to contain what babbling and
//! the tasks produce on the shipped arm (the babbling test checks that they do) without wasting
//! the network's range.

use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::dataset::{Channel, Scaling};
use babble_sim::{ArmModel, Sensors};

/// The default velocity bound v [rad/s] (choice), one for every joint model so that the
/// readings' networks see the same channels and differ only in the arm. [-v, v] maps to
/// [0.1, 0.9], so speeds up to 1.25 v fit the IO activation's (0, 1). Peaks of 150-motion
/// babbling over seeds 0-9 at single samples (`examples/joint_model_probe.rs speeds F D 10`):
/// active-only 28.1 rad/s under `passive-rich` (seed 2; 22.3-28.1 over the seeds), 16.3 under
/// `literal` (seed 3; 13.6-16.3); active-passive 4.6 and 0.9. Until session 16 `literal` had
/// 12 rad/s (at most 15 fits), which four seeds' active150 babbling exceeded.
pub const DEFAULT_VELOCITY_BOUND: f64 = 26.0;

/// Physical bounds mapped to [0.1, 0.9] for the non-angle channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmScalingConfig {
    /// Joint velocities are mapped from [-v, v] [rad/s]. Default (absent):
    /// [`DEFAULT_VELOCITY_BOUND`], the same under every joint model (babble's; not in the thesis).
    pub velocity_bound: Option<f64>,
    /// Joint torques are mapped from [-t, t] [N m]. Default 200.0 (the URDF effort limit).
    pub torque_bound: f64,
    /// End-effector box, lower corner, root frame \[m\]. Default (-0.7, -0.7, -0.7) (arm 0.684 m).
    pub workspace_min: [f64; 3],
    /// End-effector box, upper corner, root frame \[m\]. Default (0.7, 0.7, 0.7).
    pub workspace_max: [f64; 3],
}

impl Default for ArmScalingConfig {
    fn default() -> Self {
        Self { velocity_bound: None, torque_bound: 200.0, workspace_min: [-0.7; 3], workspace_max: [0.7; 3] }
    }
}

impl ArmScalingConfig {
    /// The velocity bound v: `velocity_bound` when given, else [`DEFAULT_VELOCITY_BOUND`].
    pub fn velocity_bound(&self) -> f64 {
        self.velocity_bound.unwrap_or(DEFAULT_VELOCITY_BOUND)
    }

    /// Refuses empty or non-finite ranges.
    pub fn validate(&self, origin: &str) -> Result<(), ConfigError> {
        let v = self.velocity_bound.unwrap_or(1.0);
        for (field, v) in [("scaling.velocity_bound", v), ("scaling.torque_bound", self.torque_bound)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::field(origin, field, format!("must be a positive number, got {v}")));
            }
        }
        for i in 0..3 {
            if self.workspace_min[i].partial_cmp(&self.workspace_max[i]) != Some(std::cmp::Ordering::Less) {
                return Err(ConfigError::field(
                    origin,
                    "scaling.workspace_min",
                    format!(
                        "axis {i}: min {} is not below max {}",
                        self.workspace_min[i], self.workspace_max[i]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The 24 channels of `model` (7 q, 7 qd, 7 tau, ee_x, ee_y, ee_z).
    pub fn scaling(&self, model: &ArmModel) -> Scaling {
        let (lo, hi) = model.limits();
        let n = model.dof();
        let mut channels = Vec::with_capacity(3 * n + 3);
        channels.extend((0..n).map(|j| Channel { name: format!("q{}", j + 1), min: lo[j], max: hi[j] }));
        let v = self.velocity_bound();
        channels.extend((0..n).map(|j| Channel { name: format!("qd{}", j + 1), min: -v, max: v }));
        let t = self.torque_bound;
        channels.extend((0..n).map(|j| Channel { name: format!("tau{}", j + 1), min: -t, max: t }));
        for (i, axis) in ["ee_x", "ee_y", "ee_z"].iter().enumerate() {
            channels.push(Channel {
                name: (*axis).into(),
                min: self.workspace_min[i],
                max: self.workspace_max[i],
            });
        }
        Scaling { channels }
    }
}

/// One row of the 24 channels from a sensor reading, appended to `row`.
pub(crate) fn push_row(row: &mut Vec<f64>, s: &Sensors) {
    row.extend_from_slice(&s.q);
    row.extend_from_slice(&s.qd);
    row.extend_from_slice(&s.tau);
    row.extend_from_slice(&s.ee);
}
