//! The planar three-joint set-up of thesis §2.5.2.1: the ACTOROID arm with joints 2, 4 and 6
//! moving and joints 1, 3, 5 and 7 held, so that the hand moves in a horizontal plane (the
//! desk), and the 11 input-output channels of Table 2.4 (3 angles, 3 velocities, 3 torques,
//! the 2D end-effector position) with their fixed physical ranges.
//!
//! **How "held" is realised.** No second model: the shipped 7-DOF model is used with the held
//! joints *locked* by the simulator ([`babble_sim::Simulator::lock_joints`]: taken out of the
//! step, zero velocity whatever the load), not servoed; their PD set point is the hold angle
//! too, and their limits are narrowed to `[a − b, a + b]` around the hold angle `a`
//! ([`PlanarConfig::hold_band`] b = 1e-4 rad) so that inverse kinematics keeps them there.
//! With [`PlanarConfig::lock_held`] off, the narrowed limits alone hold them: the simulator's
//! joint-limit rows (inelastic LCP constraints) keep each inside its band: the moving joints
//! then move the same to ~1e-6 rad (`babble-sim`'s `tests/joint_locking.rs`), at several times
//! the cost, because the projected Gauss–Seidel solver iterates ~19 coupled rows a step
//! instead of ~4 (30-60 sweeps instead of ~6 on the planar door). The
//! hold angles are the ones at which the axes of joints 2, 4 and 6 are vertical
//! (`examples/planar_probe.rs` searches the joint ranges for them): shoulder pitch q1 = 90°
//! lifts the arm forward to shoulder height, upper-arm yaw q3 = 90° and forearm yaw q5 = 90°
//! turn the elbow and wrist axes parallel to the shoulder-roll axis, q7 = 0. (q5 = 90° is the
//! URDF's upper limit; the locking band lets it sit up to `hold_band` beyond.) Gravity is then normal to the plane of motion and loads only the locked
//! joints, as an arm resting on a desk would.
//!
//! **Stiff joints.** "All joints were stiff instead of flexible joint" (§2.5.2.1): with
//! [`PlanarConfig::stiff_joints`] (default) every joint's passive terms of §2.3.1, the spring
//! k, the viscous damping d and the Coulomb friction c, are removed
//! ([`babble_sim::JointPassive::NONE`]), so only the PD torque (eq. 2.7), gravity (normal to the
//! plane, on the locked joints) and the mechanism act. The arm is driven by PD torque during the
//! whole motion (no switch to passive motion as in §2.3.2). With `stiff_joints = false` the
//! shipped model's k, d and c as printed (babble's earlier set-up) stay on.
//!
//! **End effector.** The model's end-effector frame is the wrist centre, on the axis of joint 6,
//! so the 2D EE position depends on q2 and q4 only; q6 (the hand's orientation in the plane)
//! is still driven, recorded and learned.

use std::f64::consts::FRAC_PI_2;

use babble_sim::{
    ArmData, ArmModel, JointPassive, Mechanism, PdGains, Sensors, SimParams, Simulator, kinematics,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::config::ConfigError;
use crate::dataset::{Channel, Scaling};
use crate::error::{Error, Result};

/// Indices (0-based) of the moving joints 2, 4, 6.
pub(crate) const MOVING: [usize; 3] = [1, 3, 5];
/// Indices (0-based) of the held joints 1, 3, 5, 7.
pub const HELD: [usize; 4] = [0, 2, 4, 6];
/// Number of IO channels (Table 2.4).
pub(crate) const CHANNELS: usize = 11;

/// The planar set-up. Defaults: module docs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanarConfig {
    /// Hold angles of joints 1, 3, 5, 7 \[rad\]. Default (π/2, π/2, π/2, 0): axes of joints 2, 4, 6
    /// vertical (module docs; the thesis says only "maintained constant", §2.5.2.1).
    pub held_angles: [f64; 4],
    /// Half-width of the narrowed limits around a held joint's angle \[rad\]. Default 1e-4
    /// (babble's).
    pub hold_band: f64,
    /// Lock the held joints in the simulator (module docs). Default true; false holds them by
    /// the narrowed limits alone.
    pub lock_held: bool,
    /// Stiff joints: no k, d, c on any joint (§2.5.2.1, module docs). Default true; false keeps
    /// the flexible-joint terms of §2.3.1 as printed (babble's earlier set-up).
    pub stiff_joints: bool,
    /// PD gains of eq. 2.7 for all 7 joints (held ones included). Default 1000 N m/rad and
    /// 50 N m s/rad (babble's ACTOROID defaults; the thesis gives none).
    pub gains: PdGains,
    /// Joint velocities are mapped from [−v, v] [rad/s]. Default 30.0 (babble's: stiff random
    /// planar babbling peaks at 24.2 rad/s over the first 30 motions of seeds 0-19,
    /// `examples/explore_probe.rs babble-seeds 20`; the flexible-joint set-up peaked at
    /// 11.6 rad/s (seed 0) and used 16; the babbling tests check the range).
    pub velocity_bound: f64,
    /// Joint torques are mapped from [−t, t] [N m]. Default 200 (the URDF effort limit).
    pub torque_bound: f64,
    /// EE box in the plane, lower corner (x, y), root frame \[m\]. Default (−0.6, −0.8): the
    /// reach of the arm (shoulder at (0, −0.171), 0.513 m) seen by `examples/planar_probe.rs`.
    pub workspace_min: [f64; 2],
    /// EE box in the plane, upper corner (x, y), root frame \[m\]. Default (0.6, 0.2).
    pub workspace_max: [f64; 2],
    /// Simulator stepper (inner step 1 ms).
    pub sim: SimParams,
}

impl Default for PlanarConfig {
    fn default() -> Self {
        Self {
            held_angles: [FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 0.0],
            hold_band: 1e-4,
            lock_held: true,
            stiff_joints: true,
            gains: PdGains::default(),
            velocity_bound: 30.0,
            torque_bound: 200.0,
            workspace_min: [-0.6, -0.8],
            workspace_max: [0.6, 0.2],
            sim: SimParams::default(),
        }
    }
}

impl PlanarConfig {
    /// Refuses non-positive bands and bounds and empty boxes, naming the field.
    pub fn validate(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        for (field, v) in [
            ("hold_band", self.hold_band),
            ("velocity_bound", self.velocity_bound),
            ("torque_bound", self.torque_bound),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::field(origin, field, format!("must be > 0, got {v}")));
            }
        }
        for i in 0..2 {
            if self.workspace_min[i].partial_cmp(&self.workspace_max[i]) != Some(std::cmp::Ordering::Less) {
                return Err(ConfigError::field(
                    origin,
                    "workspace_min",
                    format!("axis {i}: {} is not below {}", self.workspace_min[i], self.workspace_max[i]),
                ));
            }
        }
        Ok(())
    }

    /// The ACTOROID model with the held joints' limits narrowed and, with
    /// [`PlanarConfig::stiff_joints`], no passive joint terms (module docs).
    pub fn model(&self) -> Result<ArmModel> {
        self.validate("planar config")?;
        let mut model = ArmModel::actoroid()?;
        if self.stiff_joints {
            for j in 0..model.dof() {
                model = model.with_passive(j, JointPassive::NONE)?;
            }
        }
        for (k, &j) in HELD.iter().enumerate() {
            let a = self.held_angles[k];
            model = model.with_limits(j, a - self.hold_band, a + self.hold_band)?;
        }
        Ok(model)
    }

    /// A simulator of the set-up, with its gains and the held joints locked
    /// ([`PlanarConfig::lock_held`]), at q = 0 at rest.
    pub fn simulator(&self, mechanism: Option<Mechanism>) -> Result<Simulator> {
        let mut sim = Simulator::new(self.model()?, mechanism, self.sim.clone())?;
        sim.set_gains(self.gains.clone())?;
        if self.lock_held {
            sim.lock_joints(&HELD)?;
        }
        Ok(sim)
    }

    /// The 7 joint angles with the moving ones `moving` \[rad\].
    pub fn full_pose(&self, moving: &[f64]) -> Vec<f64> {
        let mut q = vec![0.0; 7];
        for (k, &j) in HELD.iter().enumerate() {
            q[j] = self.held_angles[k];
        }
        for (k, &j) in MOVING.iter().enumerate() {
            q[j] = moving.get(k).copied().unwrap_or(0.0);
        }
        q
    }

    /// Limits of the moving joints (lower, upper) \[rad\], from the model (Table 2.1).
    pub fn moving_limits(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        let (lo, hi) = ArmModel::actoroid()?.limits();
        Ok((MOVING.iter().map(|&j| lo[j]).collect(), MOVING.iter().map(|&j| hi[j]).collect()))
    }

    /// The 11 channels (q2, q4, q6, qd.., tau.., ee_x, ee_y) and their ranges.
    pub fn scaling(&self) -> Result<Scaling> {
        let (lo, hi) = self.moving_limits()?;
        let mut channels = Vec::with_capacity(CHANNELS);
        let names = |p: &str| MOVING.map(|j| format!("{p}{}", j + 1));
        for (k, n) in names("q").into_iter().enumerate() {
            channels.push(Channel { name: n, min: lo[k], max: hi[k] });
        }
        let (v, t) = (self.velocity_bound, self.torque_bound);
        channels.extend(names("qd").into_iter().map(|name| Channel { name, min: -v, max: v }));
        channels.extend(names("tau").into_iter().map(|name| Channel { name, min: -t, max: t }));
        for (i, name) in ["ee_x", "ee_y"].into_iter().enumerate() {
            channels.push(Channel {
                name: name.into(),
                min: self.workspace_min[i],
                max: self.workspace_max[i],
            });
        }
        Ok(Scaling { channels })
    }

    /// Height of the plane of motion: the EE's z at the hold angles \[m\] (any moving angles).
    pub fn plane_height(&self) -> Result<f64> {
        let model = ArmModel::actoroid()?;
        let mut data = ArmData::new(&model);
        Ok(kinematics::ee_position_at(&model, &mut data, &self.full_pose(&[0.0; 3]))?.z)
    }

    /// Moving joint angles that put the EE at `(x, y)` in the plane, by damped Newton steps
    /// from `guess` clamped to the limits (used to attach the hand to a mechanism).
    pub fn planar_ik(&self, target: [f64; 2], guess: &[f64; 3]) -> Result<[f64; 3]> {
        let model = ArmModel::actoroid()?;
        let mut data = ArmData::new(&model);
        let (lo, hi) = self.moving_limits()?;
        let mut q = *guess;
        let ee = |q: &[f64; 3], data: &mut ArmData| -> Result<Vector3<f64>> {
            Ok(kinematics::ee_position_at(&model, data, &self.full_pose(q))?)
        };
        for _ in 0..200 {
            let p = ee(&q, &mut data)?;
            let err = [target[0] - p.x, target[1] - p.y];
            if err[0].hypot(err[1]) < 1e-13 {
                return Ok(q);
            }
            let jac = planar_jacobian(&q, &p, |q| ee(q, &mut data))?;
            let step = damped_solve(jac, err);
            for k in 0..2 {
                q[k] = (q[k] + step[k]).clamp(lo[k] + 1e-6, hi[k] - 1e-6);
            }
        }
        let p = ee(&q, &mut data)?;
        Err(Error::data(
            "planar set-up",
            format!(
                "EE target ({:.3}, {:.3}) m not reached: residual {:.2e} m",
                target[0],
                target[1],
                (target[0] - p.x).hypot(target[1] - p.y)
            ),
        ))
    }
}

/// 2x2 Jacobian of (x, y) w.r.t. q2, q4 by central differences (q6 does not move the EE).
fn planar_jacobian(
    q: &[f64; 3],
    _p: &Vector3<f64>,
    mut ee: impl FnMut(&[f64; 3]) -> Result<Vector3<f64>>,
) -> Result<[[f64; 2]; 2]> {
    let h = 1e-6;
    let mut jac = [[0.0; 2]; 2];
    for k in 0..2 {
        let (mut a, mut b) = (*q, *q);
        a[k] += h;
        b[k] -= h;
        let d = (ee(&a)? - ee(&b)?) / (2.0 * h);
        jac[0][k] = d.x;
        jac[1][k] = d.y;
    }
    Ok(jac)
}

/// `Jᵀ (J Jᵀ + μ² I)⁻¹ e` for a 2x2 J (μ = 1e-4 m).
fn damped_solve(j: [[f64; 2]; 2], e: [f64; 2]) -> [f64; 2] {
    let mu2 = 1e-8;
    let a = j[0][0] * j[0][0] + j[0][1] * j[0][1] + mu2;
    let b = j[0][0] * j[1][0] + j[0][1] * j[1][1];
    let d = j[1][0] * j[1][0] + j[1][1] * j[1][1] + mu2;
    let det = a * d - b * b;
    let y = [(d * e[0] - b * e[1]) / det, (a * e[1] - b * e[0]) / det];
    [j[0][0] * y[0] + j[1][0] * y[1], j[0][1] * y[0] + j[1][1] * y[1]]
}

/// One row of the 11 channels from a 7-joint sensor reading, appended to `row`.
pub(crate) fn push_planar_row(row: &mut Vec<f64>, s: &Sensors) {
    row.extend(MOVING.iter().map(|&j| s.q[j]));
    row.extend(MOVING.iter().map(|&j| s.qd[j]));
    row.extend(MOVING.iter().map(|&j| s.tau[j]));
    row.extend_from_slice(&s.ee[..2]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_joint_axes_are_vertical_at_the_hold_angles() {
        // Planarity on a desk (§2.5.2.1): the axes of joints 2, 4, 6 are parallel to gravity.
        let c = PlanarConfig::default();
        let model = ArmModel::actoroid().unwrap();
        let mut data = ArmData::new(&model);
        for moving in [[0.3, 0.5, -0.2], [1.5, 2.0, 1.0]] {
            kinematics::forward_kinematics(&model, &mut data, &c.full_pose(&moving)).unwrap();
            for &j in &MOVING {
                let axis = data.body_pose(j).0.column(2).into_owned();
                assert!(axis.z.abs() > 1.0 - 1e-12, "joint {} axis {axis:?}", j + 1);
            }
        }
    }

    #[test]
    fn stiff_joints_have_no_spring_damping_or_friction_and_the_flexible_set_up_keeps_them() {
        // §2.5.2.1: "all joints were stiff instead of flexible joint".
        let stiff = PlanarConfig::default().model().unwrap();
        assert!(stiff.joints().iter().all(|j| j.passive == JointPassive::NONE));
        let flexible = PlanarConfig { stiff_joints: false, ..Default::default() }.model().unwrap();
        let urdf = ArmModel::actoroid().unwrap();
        for (f, u) in flexible.joints().iter().zip(urdf.joints()) {
            assert_eq!(f.passive, u.passive);
        }
        assert!(urdf.joints().iter().any(|j| j.passive.friction > 0.0 && j.passive.stiffness > 0.0));
    }

    #[test]
    fn planar_ik_reaches_a_point_in_the_plane() {
        let c = PlanarConfig::default();
        let q = c.planar_ik([0.35, -0.47], &[0.6, 1.2, 0.0]).unwrap();
        let model = ArmModel::actoroid().unwrap();
        let mut data = ArmData::new(&model);
        let p = kinematics::ee_position_at(&model, &mut data, &c.full_pose(&q)).unwrap();
        assert!((p.x - 0.35).abs() < 1e-9 && (p.y + 0.47).abs() < 1e-9, "{p:?}");
        assert!((p.z - c.plane_height().unwrap()).abs() < 1e-12);
    }
}
