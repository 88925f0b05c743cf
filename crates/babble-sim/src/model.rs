//! The immutable description of a serial arm, [`ArmModel`]: one body per moving joint (fixed
//! links merged into their parent), joint placements, axes, limits, passive terms and named frames.
//!
//! Body `i` moves with joint `i`. Its frame is the joint frame after the joint motion:
//! `ᵖT_i(q_i) = P_i · Rot(a_i, q_i)` (revolute) or `P_i · Trans(a_i q_i)` (prismatic), with `P_i`
//! the fixed placement (URDF `<origin>`, composed with any fixed joints in between) and `a_i` the
//! unit axis. Gravity is `g = (0, 0, −9.81) m/s²` in the root frame.
//!
//! Passive joint terms (thesis §2.3.1): torque `−k (q − q₀) − d q̇` and Coulomb friction of
//! magnitude at most `c`, read from `<dynamics damping="d" friction="c"/>` and the babble
//! extension `<babble_stiffness value="k" rest="q₀"/>` (see [`crate::urdf`]).

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use crate::error::{Result, SimError};
use crate::spatial::{Inertia, Transform};

/// The shipped ACTOROID right arm (thesis Tables 2.1, 2.2), `assets/actoroid_right_arm.urdf`.
pub(crate) const ACTOROID_URDF: &str = include_str!("../../../assets/actoroid_right_arm.urdf");

/// Standard gravity along −z of the root frame (m/s²).
pub(crate) const GRAVITY: f64 = 9.81;

/// Kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the axis (rad).
    Revolute,
    /// Translation along the axis (m).
    Prismatic,
}

/// Passive terms of one joint (thesis §2.3.1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointPassive {
    /// Stiffness k (N m/rad or N/m); the thesis uses 0.2 for all joints (§2.3.1).
    pub stiffness: f64,
    /// Spring rest position q₀ (rad or m); 0 for the shipped arm (not stated in the thesis).
    pub rest: f64,
    /// Viscous damping d (N m s/rad or N s/m); 10 for joints 1–4, 50 for 5–7 (§2.3.1).
    pub damping: f64,
    /// Coulomb friction c (N m or N); 10 for joints 1–4, 50 for 5–7 (§2.3.1).
    pub friction: f64,
}

impl JointPassive {
    /// No spring, no damping, no friction.
    pub const NONE: JointPassive = JointPassive { stiffness: 0.0, rest: 0.0, damping: 0.0, friction: 0.0 };

    fn check(&self, joint: &str) -> Result<()> {
        let fields = [("stiffness", self.stiffness), ("damping", self.damping), ("friction", self.friction)];
        for (name, v) in fields {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::BadJoint {
                    joint: joint.to_owned(),
                    problem: format!("{name} must be finite and >= 0, got {v}"),
                });
            }
        }
        if !self.rest.is_finite() {
            return Err(SimError::BadJoint {
                joint: joint.to_owned(),
                problem: format!("rest must be finite, got {}", self.rest),
            });
        }
        Ok(())
    }
}

/// One moving joint and the fixed placement of its frame in the parent body.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// URDF joint name.
    pub name: String,
    /// Name of the child link (the body this joint moves).
    pub link: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Orientation of the joint frame in the parent body frame at q = 0.
    pub placement_rot: Matrix3<f64>,
    /// Origin of the joint frame in the parent body frame (m).
    pub placement_pos: Vector3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower position limit (rad or m), −∞ if none.
    pub lower: f64,
    /// Upper position limit (rad or m), +∞ if none.
    pub upper: f64,
    /// Actuator effort limit (N m or N), +∞ if the URDF gives none (or 0).
    pub effort: f64,
    /// Velocity limit (rad/s or m/s), +∞ if the URDF gives none (or 0). Not enforced by the
    /// simulator; babbling scales the velocity channels by it.
    pub velocity: f64,
    /// Passive spring, damping and friction.
    pub passive: JointPassive,
}

impl Joint {
    /// Pose of the child body in the parent body for joint position `q`: (rotation, origin).
    pub fn child_pose(&self, q: f64) -> (Matrix3<f64>, Vector3<f64>) {
        match self.kind {
            JointKind::Revolute => {
                let r = Rotation3::from_axis_angle(&self.axis, q);
                (self.placement_rot * r.matrix(), self.placement_pos)
            }
            JointKind::Prismatic => {
                (self.placement_rot, self.placement_pos + self.placement_rot * (self.axis.into_inner() * q))
            }
        }
    }

    /// The Plücker transform parent → child for joint position `q`.
    pub fn transform(&self, q: f64) -> Transform {
        let (rot, pos) = self.child_pose(q);
        Transform::from_pose(&rot, &pos)
    }
}

/// A named frame rigidly attached to a body (or to the root).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Link name.
    pub name: String,
    /// Body it is attached to; `None` = the fixed root.
    pub body: Option<usize>,
    /// Orientation in that body's frame.
    pub rot: Matrix3<f64>,
    /// Origin in that body's frame (m).
    pub pos: Vector3<f64>,
}

/// Immutable serial-arm model (Pinocchio's `Model`). Build it with [`ArmModel::from_urdf_str`],
/// [`ArmModel::from_urdf_file`] or [`ArmModel::actoroid`].
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    /// Robot name from the URDF.
    pub name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) inertias: Vec<Inertia>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) ee_frame: usize,
    pub(crate) gravity: Vector3<f64>,
}

impl ArmModel {
    /// The shipped ACTOROID right arm of thesis §2.3.1.
    pub fn actoroid() -> Result<Self> {
        Self::from_urdf_str(ACTOROID_URDF)
    }

    /// Assembles a model from its parts (used by the URDF loader).
    pub(crate) fn new(
        name: String,
        joints: Vec<Joint>,
        inertias: Vec<Inertia>,
        frames: Vec<Frame>,
        ee_frame: usize,
    ) -> Self {
        Self { name, joints, inertias, frames, ee_frame, gravity: Vector3::new(0.0, 0.0, -GRAVITY) }
    }

    /// Number of moving joints (= degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Inertia of body `i` in its own frame (fixed child links merged in).
    pub fn inertia(&self, i: usize) -> &Inertia {
        &self.inertias[i]
    }

    /// All named frames (one per URDF link).
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Index of the frame named `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// The end-effector frame: `ee_link` if the URDF has it, else the last link of the chain.
    pub fn ee_frame(&self) -> &Frame {
        &self.frames[self.ee_frame]
    }

    /// Gravity in the root frame (m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Lower and upper limits of every joint.
    pub fn limits(&self) -> (Vec<f64>, Vec<f64>) {
        (self.joints.iter().map(|j| j.lower).collect(), self.joints.iter().map(|j| j.upper).collect())
    }

    /// The same model with gravity `g` (m/s², root frame).
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Self {
        self.gravity = g;
        self
    }

    /// Joint `i`, or an error naming the number of joints.
    fn joint_mut(&mut self, i: usize) -> Result<&mut Joint> {
        let n = self.dof();
        self.joints.get_mut(i).ok_or(SimError::Length { what: "joint index below", expected: n, actual: i })
    }

    /// The same model with the passive terms of joint `i` replaced.
    pub fn with_passive(mut self, i: usize, passive: JointPassive) -> Result<Self> {
        let joint = self.joint_mut(i)?;
        passive.check(&joint.name)?;
        joint.passive = passive;
        Ok(self)
    }

    /// The same model with every joint's passive terms removed (the rigid arm of `babble dynamics`).
    pub fn without_passive(mut self) -> Self {
        for j in &mut self.joints {
            j.passive = JointPassive::NONE;
        }
        self
    }

    /// The same model with joint `i`'s limits replaced (rad or m; ±∞ for none).
    pub fn with_limits(mut self, i: usize, lower: f64, upper: f64) -> Result<Self> {
        let joint = self.joint_mut(i)?;
        if lower.is_nan() || upper.is_nan() || lower > upper {
            return Err(SimError::BadJoint {
                joint: joint.name.clone(),
                problem: format!("limits [{lower}, {upper}] are not an interval"),
            });
        }
        joint.lower = lower;
        joint.upper = upper;
        Ok(self)
    }

    /// Checks the passive terms of every joint.
    pub(crate) fn check_passive(&self) -> Result<()> {
        self.joints.iter().try_for_each(|j| j.passive.check(&j.name))
    }
}
