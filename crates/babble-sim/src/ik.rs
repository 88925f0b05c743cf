//! Position-only inverse kinematics of the end effector, used to put the hand on a mechanism's
//! handle: damped least squares `Δq = Jᵀ (J Jᵀ + μ² 1)⁻¹ (p* − p(q))` with the result clamped
//! into the joint limits after every iteration.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Result, SimError, check_len};
use crate::kinematics::{ArmData, ee_jacobian, ee_position, fk_unchecked};
use crate::model::ArmModel;

/// Damping μ of the least-squares step (m).
const DAMPING: f64 = 1e-3;
/// Iteration budget.
const MAX_ITERATIONS: usize = 500;
/// Residual accepted as reached (m).
const TOLERANCE: f64 = 1e-10;

/// Joint angles within the limits that put the end effector at `target`, starting from `q0`.
pub fn solve_position(
    model: &ArmModel,
    data: &mut ArmData,
    target: &Vector3<f64>,
    q0: &[f64],
) -> Result<Vec<f64>> {
    check_len("joint angles", model.dof(), q0.len())?;
    let mut q = q0.to_vec();
    clamp_to_limits(model, &mut q, 1e-6);
    let mut residual = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        fk_unchecked(model, data, &q);
        let err = target - ee_position(model, data);
        residual = err.norm();
        if residual < TOLERANCE {
            return Ok(q);
        }
        let j = ee_jacobian(model, data).rows(0, 3).into_owned();
        let jjt: Matrix3<f64> =
            Matrix3::from_fn(|r, c| j.row(r).dot(&j.row(c))) + Matrix3::identity() * DAMPING * DAMPING;
        let y = jjt.try_inverse().unwrap_or_else(Matrix3::zeros) * err;
        for (i, qi) in q.iter_mut().enumerate() {
            *qi += (0..3).map(|r| j[(r, i)] * y[r]).sum::<f64>();
        }
        clamp_to_limits(model, &mut q, 1e-6);
    }
    Err(SimError::Unreachable {
        residual,
        iterations: MAX_ITERATIONS,
        target: [target.x, target.y, target.z],
    })
}

/// Clamps `q` into [lower + margin, upper − margin].
fn clamp_to_limits(model: &ArmModel, q: &mut [f64], margin: f64) {
    for (qi, j) in q.iter_mut().zip(model.joints()) {
        if j.lower.is_finite() && j.upper.is_finite() {
            *qi = qi.clamp(j.lower + margin, j.upper - margin);
        }
    }
}

/// A comfortable starting posture of the shipped arm for reaching forward (rad): shoulder
/// pitched forward 40°, elbow flexed 60°, wrist pitch/roll mid-range.
pub const ACTOROID_REACH_POSTURE: [f64; 7] = [0.7, 0.1, 0.0, 1.05, 0.0, 0.0, -0.35];
