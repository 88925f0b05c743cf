//! Forward kinematics and the end-effector Jacobian of an [`ArmModel`], written into the
//! reusable [`ArmData`] workspace (Pinocchio's `Data`).
//!
//! World pose of body i: `⁰T_i = ⁰T_{i−1} · ᵖT_i(q_i)` (see [`crate::model`]). The geometric
//! Jacobian of a point p, expressed in the root frame, has column i equal to
//! `(z_i × (p − o_i); z_i)` for a revolute joint and `(z_i; 0)` for a prismatic one, where
//! `z_i = ⁰R_i a_i` is the joint axis and `o_i` the body origin (linear rows first).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::error::{Result, check_len};
use crate::model::{ArmModel, JointKind};
use crate::spatial::{Force, Inertia, Motion, Transform};

/// Reusable workspace of the kinematics and dynamics algorithms (one per model).
#[derive(Debug, Clone)]
pub struct ArmData {
    /// Parent → child transform of each body for the last `q`.
    pub(crate) x: Vec<Transform>,
    /// World orientation of each body.
    pub(crate) rot: Vec<Matrix3<f64>>,
    /// World origin of each body (m).
    pub(crate) pos: Vec<Vector3<f64>>,
    pub(crate) v: Vec<Motion>,
    pub(crate) a: Vec<Motion>,
    pub(crate) f: Vec<Force>,
    pub(crate) composite: Vec<Inertia>,
    /// Joint-space mass matrix M(q) from the last [`crate::dynamics::crba`].
    pub mass: DMatrix<f64>,
    /// Cholesky factor of the last factored matrix.
    pub(crate) chol: DMatrix<f64>,
    /// Joint torques from the last [`crate::dynamics::rnea`].
    pub tau: DVector<f64>,
    /// Joint accelerations from the last [`crate::dynamics::forward_dynamics`].
    pub qdd: DVector<f64>,
    /// End-effector Jacobian (6×n, linear rows first) from the last [`ee_jacobian`].
    pub jac: DMatrix<f64>,
}

impl ArmData {
    /// A workspace sized for `model`.
    pub fn new(model: &ArmModel) -> Self {
        let n = model.dof();
        Self {
            x: model.joints.iter().map(|j| j.transform(0.0)).collect(),
            rot: vec![Matrix3::identity(); n],
            pos: vec![Vector3::zeros(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            f: vec![Force::default(); n],
            composite: vec![Inertia::zero(); n],
            mass: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            tau: DVector::zeros(n),
            qdd: DVector::zeros(n),
            jac: DMatrix::zeros(6, n),
        }
    }

    /// World orientation and origin of body `i` after [`forward_kinematics`].
    pub fn body_pose(&self, i: usize) -> (Matrix3<f64>, Vector3<f64>) {
        (self.rot[i], self.pos[i])
    }
}

/// Computes the transforms and world poses of all bodies for joint positions `q`.
pub fn forward_kinematics(model: &ArmModel, data: &mut ArmData, q: &[f64]) -> Result<()> {
    check_len("joint positions", model.dof(), q.len())?;
    fk_unchecked(model, data, q);
    Ok(())
}

pub(crate) fn fk_unchecked(model: &ArmModel, data: &mut ArmData, q: &[f64]) {
    let (mut rot, mut pos) = (Matrix3::identity(), Vector3::zeros());
    for (i, joint) in model.joints.iter().enumerate() {
        let (r, p) = joint.child_pose(q[i]);
        data.x[i] = Transform::from_pose(&r, &p);
        pos += rot * p;
        rot *= r;
        data.rot[i] = rot;
        data.pos[i] = pos;
    }
}

/// World pose (rotation, origin) of frame `frame` after [`forward_kinematics`].
pub fn frame_pose(model: &ArmModel, data: &ArmData, frame: usize) -> (Matrix3<f64>, Vector3<f64>) {
    let f = &model.frames[frame];
    match f.body {
        None => (f.rot, f.pos),
        Some(b) => (data.rot[b] * f.rot, data.pos[b] + data.rot[b] * f.pos),
    }
}

/// End-effector position in the root frame (m) after [`forward_kinematics`].
pub fn ee_position(model: &ArmModel, data: &ArmData) -> Vector3<f64> {
    frame_pose(model, data, model.ee_frame).1
}

/// End-effector position for joint positions `q` (runs forward kinematics).
pub fn ee_position_at(model: &ArmModel, data: &mut ArmData, q: &[f64]) -> Result<Vector3<f64>> {
    forward_kinematics(model, data, q)?;
    Ok(ee_position(model, data))
}

/// World joint axis of body `i` after [`forward_kinematics`].
fn world_axis(model: &ArmModel, data: &ArmData, i: usize) -> Vector3<f64> {
    data.rot[i] * model.joints[i].axis.into_inner()
}

/// Fills `data.jac` with the 6×n Jacobian of the end-effector origin (after FK).
pub fn ee_jacobian<'a>(model: &ArmModel, data: &'a mut ArmData) -> &'a DMatrix<f64> {
    let p = ee_position(model, data);
    let ee_body = model.frames[model.ee_frame].body;
    for i in 0..model.dof() {
        let z = world_axis(model, data, i);
        let moves = ee_body.is_some_and(|b| i <= b);
        let (lin, ang) = match (moves, model.joints[i].kind) {
            (false, _) => (Vector3::zeros(), Vector3::zeros()),
            (true, JointKind::Revolute) => (z.cross(&(p - data.pos[i])), z),
            (true, JointKind::Prismatic) => (z, Vector3::zeros()),
        };
        for r in 0..3 {
            data.jac[(r, i)] = lin[r];
            data.jac[(r + 3, i)] = ang[r];
        }
    }
    &data.jac
}
