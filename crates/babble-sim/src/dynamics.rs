//! Rigid-body dynamics of the serial arm: inverse dynamics (RNEA), the joint-space mass matrix
//! (CRBA), forward dynamics and the mechanical energy, in body-frame spatial algebra.
//!
//! The equation of motion is `M(q) q̈ + b(q, q̇) = τ` with `b = C(q, q̇) q̇ + g(q)`.
//! RNEA (Featherstone 2008, Table 5.1): `v_i = X_i v_{i−1} + S_i q̇_i`,
//! `a_i = X_i a_{i−1} + S_i q̈_i + v_i × S_i q̇_i` with `a_0 = −g` (gravity as a base
//! acceleration), `f_i = I_i a_i + v_i ×* I_i v_i`, then from the tip `τ_i = S_iᵀ f_i`,
//! `f_{i−1} += X_iᵀ f_i`. CRBA (Table 6.2): composite inertias `I^c_{i−1} += X_iᵀ I^c_i X_i`,
//! `M_ii = S_iᵀ I^c_i S_i`, `M_ji = S_jᵀ (ʲX_i)ᵀ I^c_i S_i` for the ancestors j of i.
//! Forward dynamics solves `M q̈ = τ − b` by Cholesky. Energy: `E = ½ q̇ᵀ M q̇ − Σ m_i g·c_i`.

use nalgebra::DVector;

use crate::error::{Result, check_len};
use crate::kinematics::{ArmData, fk_unchecked};
use crate::linalg::{cholesky_in_place, cholesky_solve};
use crate::model::{ArmModel, JointKind};
use crate::spatial::Motion;

/// Motion subspace S_i of joint i (body frame).
pub(crate) fn subspace(model: &ArmModel, i: usize) -> Motion {
    let a = model.joints[i].axis.into_inner();
    match model.joints[i].kind {
        JointKind::Revolute => Motion { ang: a, lin: nalgebra::Vector3::zeros() },
        JointKind::Prismatic => Motion { ang: nalgebra::Vector3::zeros(), lin: a },
    }
}

fn check_state(model: &ArmModel, q: &[f64], qd: &[f64]) -> Result<()> {
    check_len("joint positions", model.dof(), q.len())?;
    check_len("joint velocities", model.dof(), qd.len())
}

/// Inverse dynamics: `τ = M(q) q̈ + b(q, q̇)` into `data.tau`.
pub fn rnea<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'a DVector<f64>> {
    check_state(model, q, qd)?;
    check_len("joint accelerations", model.dof(), qdd.len())?;
    fk_unchecked(model, data, q);
    rnea_pass(model, data, qd, Some(qdd));
    Ok(&data.tau)
}

/// Bias forces `b(q, q̇) = RNEA(q, q̇, 0)` into `data.tau`.
pub fn bias_forces<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64],
    qd: &[f64],
) -> Result<&'a DVector<f64>> {
    check_state(model, q, qd)?;
    fk_unchecked(model, data, q);
    rnea_pass(model, data, qd, None);
    Ok(&data.tau)
}

/// The RNEA passes on transforms already in `data.x`; `qdd = None` means zero acceleration.
pub(crate) fn rnea_pass(model: &ArmModel, data: &mut ArmData, qd: &[f64], qdd: Option<&[f64]>) {
    let n = model.dof();
    let a0 = Motion { ang: nalgebra::Vector3::zeros(), lin: -model.gravity };
    for i in 0..n {
        let s = subspace(model, i);
        let vj = s.scale(qd[i]);
        let (vp, ap) = if i == 0 { (Motion::zero(), a0) } else { (data.v[i - 1], data.a[i - 1]) };
        let v = data.x[i].apply_motion(&vp).add(&vj);
        let mut a = data.x[i].apply_motion(&ap).add(&v.cross_motion(&vj));
        if let Some(qdd) = qdd {
            a = a.add(&s.scale(qdd[i]));
        }
        let inertia = &model.inertias[i];
        data.f[i] = inertia.mul_motion(&a).add(&v.cross_force(&inertia.mul_motion(&v)));
        data.v[i] = v;
        data.a[i] = a;
    }
    for i in (0..n).rev() {
        data.tau[i] = data.f[i].dot(&subspace(model, i));
        if i > 0 {
            let fp = data.x[i].apply_force_transpose(&data.f[i]);
            data.f[i - 1] = data.f[i - 1].add(&fp);
        }
    }
}

/// Joint-space mass matrix M(q) into `data.mass`.
pub fn crba<'a>(model: &ArmModel, data: &'a mut ArmData, q: &[f64]) -> Result<&'a nalgebra::DMatrix<f64>> {
    check_len("joint positions", model.dof(), q.len())?;
    fk_unchecked(model, data, q);
    crba_pass(model, data);
    Ok(&data.mass)
}

/// The CRBA passes on transforms already in `data.x`.
pub(crate) fn crba_pass(model: &ArmModel, data: &mut ArmData) {
    let n = model.dof();
    data.composite.copy_from_slice(&model.inertias);
    for i in (1..n).rev() {
        let up = data.composite[i].to_parent(&data.x[i]);
        data.composite[i - 1] = data.composite[i - 1].add(&up);
    }
    for i in 0..n {
        let si = subspace(model, i);
        let mut f = data.composite[i].mul_motion(&si);
        data.mass[(i, i)] = f.dot(&si);
        for j in (0..i).rev() {
            f = data.x[j + 1].apply_force_transpose(&f);
            let mij = f.dot(&subspace(model, j));
            data.mass[(i, j)] = mij;
            data.mass[(j, i)] = mij;
        }
    }
}

/// Forward dynamics: `q̈ = M⁻¹ (τ − b)` into `data.qdd` (rigid body; no passive terms).
pub fn forward_dynamics<'a>(
    model: &ArmModel,
    data: &'a mut ArmData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'a DVector<f64>> {
    check_state(model, q, qd)?;
    check_len("joint torques", model.dof(), tau.len())?;
    fk_unchecked(model, data, q);
    crba_pass(model, data);
    rnea_pass(model, data, qd, None);
    data.chol.copy_from(&data.mass);
    cholesky_in_place(&mut data.chol, "mass matrix")?;
    for ((out, t), b) in data.qdd.iter_mut().zip(tau).zip(data.tau.iter()) {
        *out = t - b;
    }
    cholesky_solve(&data.chol, data.qdd.as_mut_slice());
    Ok(&data.qdd)
}

/// Gravitational potential energy `−Σ m_i g·c_i` (J, zero at the root origin) after FK.
pub fn potential_energy(model: &ArmModel, data: &ArmData) -> f64 {
    (0..model.dof())
        .map(|i| {
            let ib = &model.inertias[i];
            let c = data.pos[i] + data.rot[i] * ib.com();
            -ib.mass * model.gravity.dot(&c)
        })
        .sum()
}

/// Mechanical energy `½ q̇ᵀ M q̇ + U(q)` (J) of the rigid arm.
pub fn mechanical_energy(model: &ArmModel, data: &mut ArmData, q: &[f64], qd: &[f64]) -> Result<f64> {
    crba(model, data, q)?;
    let v = DVector::from_column_slice(qd);
    let kinetic = 0.5 * v.dot(&(&data.mass * &v));
    Ok(kinetic + potential_energy(model, data))
}

/// One classical Runge–Kutta (RK4) step of the rigid arm `q̈ = FD(q, q̇, τ)` with constant τ:
/// a fine-step reference integrator (4th order; no friction, limits or constraints), used for
/// the energy-conservation check of the dynamics.
pub fn rk4_step(
    model: &ArmModel,
    data: &mut ArmData,
    q: &mut [f64],
    qd: &mut [f64],
    tau: &[f64],
    h: f64,
) -> Result<()> {
    let n = model.dof();
    check_state(model, q, qd)?;
    let (q0, v0) = (q.to_vec(), qd.to_vec());
    let mut kq = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let mut kv = kq.clone();
    let (mut qs, mut vs) = (q0.clone(), v0.clone());
    for stage in 0..4 {
        if stage > 0 {
            let c = if stage == 3 { h } else { 0.5 * h };
            for i in 0..n {
                qs[i] = q0[i] + c * kq[stage - 1][i];
                vs[i] = v0[i] + c * kv[stage - 1][i];
            }
        }
        let a = forward_dynamics(model, data, &qs, &vs, tau)?;
        kq[stage].copy_from_slice(&vs);
        kv[stage].copy_from_slice(a.as_slice());
    }
    for i in 0..n {
        q[i] = q0[i] + h / 6.0 * (kq[0][i] + 2.0 * kq[1][i] + 2.0 * kq[2][i] + kq[3][i]);
        qd[i] = v0[i] + h / 6.0 * (kv[0][i] + 2.0 * kv[1][i] + 2.0 * kv[2][i] + kv[3][i]);
    }
    Ok(())
}

/// What `babble dynamics` answers for one state: forward dynamics, end-effector origin in the
/// root frame, the mass matrix (rows) and the bias forces RNEA(q, q̇, 0).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RigidBodySummary {
    /// Joint accelerations q̈ = M⁻¹(τ − b) (rad/s² or m/s²).
    pub qdd: Vec<f64>,
    /// End-effector origin in the root frame (m).
    pub ee: [f64; 3],
    /// Mass matrix M(q), row by row.
    pub mass: Vec<Vec<f64>>,
    /// Bias forces b(q, q̇) = RNEA(q, q̇, 0) (N m or N).
    pub bias: Vec<f64>,
}

/// The [`RigidBodySummary`] of state (q, q̇, τ); refuses non-finite inputs and states whose
/// dynamics are not finite, naming the input.
pub fn summary(
    model: &ArmModel,
    data: &mut ArmData,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<RigidBodySummary> {
    for (field, values) in [("q", q), ("qd", qd), ("tau", tau)] {
        if let Some(&value) = values.iter().find(|v| !v.is_finite()) {
            return Err(crate::SimError::Param {
                field: field.into(),
                value,
                reason: "must be finite".into(),
            });
        }
    }
    let mass = crba(model, data, q)?;
    let mass = (0..model.dof()).map(|r| mass.row(r).iter().copied().collect()).collect();
    let bias = bias_forces(model, data, q, qd)?.as_slice().to_vec();
    let qdd = forward_dynamics(model, data, q, qd, tau)?.as_slice().to_vec();
    let ee = crate::kinematics::ee_position_at(model, data, q)?;
    let out = RigidBodySummary { qdd, ee: [ee.x, ee.y, ee.z], mass, bias };
    let values = out.qdd.iter().chain(&out.ee).chain(out.mass.iter().flatten()).chain(&out.bias);
    if values.into_iter().all(|v| v.is_finite()) {
        return Ok(out);
    }
    let value = q.iter().chain(qd).chain(tau).fold(0.0_f64, |m, v| m.max(v.abs()));
    Err(crate::SimError::Param {
        field: "q, qd, tau".into(),
        value,
        reason: "are too large: the dynamics are not finite (NaN or infinity) for this state".into(),
    })
}
