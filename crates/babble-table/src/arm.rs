//! The planar three-joint arm: forward and inverse kinematics, joint limits and scaling.
//!
//! Joints `q = (q1, q2, q3)` are the ACTOROID's joints 2, 4, 6 (§3.3.1) turning about the
//! desk normal. Link `i` points along the absolute angle `φi = q1 + … + qi`, so with the
//! shoulder at the origin
//!
//! ```text
//! elbow = L1 (cos φ1, sin φ1),  wrist = elbow + L2 (cos φ2, sin φ2),
//! fingertip = wrist + L3 (cos φ3, sin φ3).
//! ```
//!
//! Reading of Table 2.1 in the plane: `q1 = 90°` points the upper arm straight ahead; the
//! elbow only flexes toward the robot's midline (`q2 ∈ [0°, 145°]`, counter-clockwise seen from
//! above for the right arm); the wrist turns either way (`q3 ∈ [-85°, 85°]`). The teaching
//! signal scales each joint linearly to `[0.1, 0.9]` over its range (§3.3.3):
//! `s = 0.1 + 0.8 (q - q_min) / (q_max - q_min)`.

use crate::error::{Result, TableError};
use crate::geometry::{PlanarPose, Rect};
use crate::params::ArmParams;

/// Lower end of the scaled joint range (§3.3.3).
pub(crate) const SCALE_LOW: f64 = 0.1;
/// Upper end of the scaled joint range (§3.3.3).
pub(crate) const SCALE_HIGH: f64 = 0.9;

/// The immutable arm model: lengths, widths, limits (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    /// Link lengths (m).
    pub lengths: [f64; 3],
    /// Link widths (m).
    pub widths: [f64; 3],
    /// Lower limits (rad).
    pub q_min: [f64; 3],
    /// Upper limits (rad).
    pub q_max: [f64; 3],
}

impl ArmModel {
    /// Builds the model from (checked) parameters.
    pub fn new(p: &ArmParams) -> Self {
        Self {
            lengths: p.link_lengths,
            widths: p.link_widths,
            q_min: p.joint_min_deg.map(f64::to_radians),
            q_max: p.joint_max_deg.map(f64::to_radians),
        }
    }

    /// Pose of each link frame: origin at its joint, `x` along the link.
    pub fn link_poses(&self, q: [f64; 3]) -> [PlanarPose; 3] {
        let mut poses = [PlanarPose::default(); 3];
        let (mut x, mut y, mut phi) = (0.0, 0.0, 0.0);
        for i in 0..3 {
            phi += q[i];
            poses[i] = PlanarPose::new(x, y, phi);
            x += self.lengths[i] * phi.cos();
            y += self.lengths[i] * phi.sin();
        }
        poses
    }

    /// The rectangle of link `i` in its link frame.
    pub fn link_rect(&self, i: usize) -> Rect {
        Rect::span(0.0, self.lengths[i], -self.widths[i] / 2.0, self.widths[i] / 2.0)
    }

    /// Pose of link `i`'s rectangle centre (the pose of its rigid body).
    pub fn link_body_poses(&self, q: [f64; 3]) -> [PlanarPose; 3] {
        let frames = self.link_poses(q);
        std::array::from_fn(|i| self.link_rect(i).center_pose(&frames[i]))
    }

    /// The fingertip (end of the hand), m.
    pub fn fingertip(&self, q: [f64; 3]) -> [f64; 2] {
        self.link_poses(q)[2].transform_point([self.lengths[2], 0.0])
    }

    /// Inverse kinematics for a fingertip position and hand heading `phi3` (rad), elbow
    /// flexed counter-clockwise (`q2 ≥ 0`); the result is checked against the joint ranges.
    pub fn inverse(&self, tip: [f64; 2], phi3: f64) -> Result<[f64; 3]> {
        let [l1, l2, l3] = self.lengths;
        let w = [tip[0] - l3 * phi3.cos(), tip[1] - l3 * phi3.sin()];
        let r2 = w[0] * w[0] + w[1] * w[1];
        let c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&c2) {
            return Err(TableError::Unreachable {
                x: tip[0],
                y: tip[1],
                distance: r2.sqrt(),
                min: (l1 - l2).abs(),
                max: l1 + l2,
            });
        }
        let q2 = c2.acos();
        let q1 = w[1].atan2(w[0]) - (l2 * q2.sin()).atan2(l1 + l2 * c2);
        let q3 = wrap_angle(phi3 - q1 - q2);
        let q = [wrap_angle(q1), q2, q3];
        self.check_range(q)?;
        Ok(q)
    }

    /// Refuses joint angles outside the ranges of Table 2.1.
    pub fn check_range(&self, q: [f64; 3]) -> Result<()> {
        for (joint, &v) in q.iter().enumerate() {
            if v < self.q_min[joint] - 1e-9 || v > self.q_max[joint] + 1e-9 {
                return Err(TableError::JointOutOfRange {
                    joint,
                    value_deg: v.to_degrees(),
                    min_deg: self.q_min[joint].to_degrees(),
                    max_deg: self.q_max[joint].to_degrees(),
                });
            }
        }
        Ok(())
    }

    /// Clamps joint angles to their ranges (the joint stops).
    pub fn clamp(&self, q: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| q[i].clamp(self.q_min[i], self.q_max[i]))
    }

    /// Joint angles (rad) scaled to `[0.1, 0.9]` by the joint ranges (§3.3.3).
    pub fn scale(&self, q: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| {
            SCALE_LOW + (SCALE_HIGH - SCALE_LOW) * (q[i] - self.q_min[i]) / (self.q_max[i] - self.q_min[i])
        })
    }

    /// Inverse of [`ArmModel::scale`]: scaled values back to radians.
    pub fn unscale(&self, s: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| {
            self.q_min[i] + (s[i] - SCALE_LOW) / (SCALE_HIGH - SCALE_LOW) * (self.q_max[i] - self.q_min[i])
        })
    }
}

/// Wraps an angle to `(-π, π]`.
pub(crate) fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut w = a % two_pi;
    if w <= -std::f64::consts::PI {
        w += two_pi;
    } else if w > std::f64::consts::PI {
        w -= two_pi;
    }
    w
}
