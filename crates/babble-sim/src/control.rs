//! Joint actuation: PD torque control (thesis eq. 2.7), passive mode, direct torques, with
//! per-joint gains and torque limits; and external disturbances.
//!
//! `τ = clamp(P (θ_d − θ) + D (θ̇_d − θ̇), −τ_max, τ_max)` (eq. 2.7), evaluated at every inner
//! step from the simulated state (a 1 kHz servo); passive: `τ = 0` (§2.3.1). The controller can be
//! switched at any step with [`crate::sim::Simulator::set_control`].

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError, check_len};

/// What drives the joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields, from = "StrictControl")]
pub enum Control {
    /// No actuator torque (passive motion, §2.3.1).
    Passive,
    /// Given joint torques (N m), clamped to the torque limits.
    Torque {
        /// One torque per joint.
        tau: Vec<f64>,
    },
    /// PD control to a desired position and velocity (eq. 2.7).
    Pd {
        /// Desired joint angles θ_d (rad).
        target: Vec<f64>,
        /// Desired joint velocities θ̇_d (rad/s); empty = zero.
        #[serde(default)]
        target_velocity: Vec<f64>,
    },
}

/// How a [`Control`] is read: the same, with `passive` as an empty struct variant, because
/// serde ignores unknown fields of an internally tagged *unit* variant even under
/// `deny_unknown_fields` (`mode = "passive"` with a stray `target = [...]` was accepted).
#[derive(Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
enum StrictControl {
    Passive {},
    Torque {
        tau: Vec<f64>,
    },
    Pd {
        target: Vec<f64>,
        #[serde(default)]
        target_velocity: Vec<f64>,
    },
}

impl From<StrictControl> for Control {
    fn from(c: StrictControl) -> Self {
        match c {
            StrictControl::Passive {} => Control::Passive,
            StrictControl::Torque { tau } => Control::Torque { tau },
            StrictControl::Pd { target, target_velocity } => Control::Pd { target, target_velocity },
        }
    }
}

impl Control {
    /// Checks vector lengths against `n` joints and that every value is finite.
    pub fn check(&self, n: usize) -> Result<()> {
        match self {
            Control::Passive => Ok(()),
            Control::Torque { tau } => {
                check_len("joint torques", n, tau.len())?;
                check_finite("schedule.control.tau", tau)
            }
            Control::Pd { target, target_velocity } => {
                check_len("desired joint angles", n, target.len())?;
                check_finite("schedule.control.target", target)?;
                if target_velocity.is_empty() {
                    Ok(())
                } else {
                    check_len("desired joint velocities", n, target_velocity.len())?;
                    check_finite("schedule.control.target_velocity", target_velocity)
                }
            }
        }
    }
}

/// PD gains and torque limits (eq. 2.7). The thesis gives no values; the defaults hold the
/// ACTOROID arm against its Coulomb friction (c ≤ 50 N m) to within c/P ≈ 3°.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PdGains {
    /// Proportional gain per joint (N m/rad). Default 1000 for each of 7 joints (not in the thesis).
    pub p: Vec<f64>,
    /// Derivative gain per joint (N m s/rad). Default 50 for each of 7 joints (not in the thesis).
    pub d: Vec<f64>,
    /// Torque limit per joint (N m); empty = the URDF `effort` (200 N m for the shipped arm).
    pub torque_limit: Vec<f64>,
}

impl Default for PdGains {
    fn default() -> Self {
        Self::uniform(7, 1000.0, 50.0)
    }
}

impl PdGains {
    /// Same gains on `n` joints, torque limits from the URDF.
    pub fn uniform(n: usize, p: f64, d: f64) -> Self {
        Self { p: vec![p; n], d: vec![d; n], torque_limit: Vec::new() }
    }

    /// Checks lengths and signs for `n` joints.
    pub fn check(&self, n: usize) -> Result<()> {
        check_len("P gains", n, self.p.len())?;
        check_len("D gains", n, self.d.len())?;
        if !self.torque_limit.is_empty() {
            check_len("torque limits", n, self.torque_limit.len())?;
        }
        let all = self
            .p
            .iter()
            .map(|v| ("gains.p", *v))
            .chain(self.d.iter().map(|v| ("gains.d", *v)))
            .chain(self.torque_limit.iter().map(|v| ("gains.torque_limit", *v)));
        for (field, v) in all {
            if v.is_nan() || v < 0.0 {
                return Err(SimError::Param { field: field.into(), value: v, reason: "must be >= 0".into() });
            }
        }
        check_finite("gains.p", &self.p)?;
        check_finite("gains.d", &self.d)
    }
}

/// External disturbances acting on the arm, held until changed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Disturbance {
    /// Extra joint torques (N m); empty = none.
    pub joint_torque: Vec<f64>,
    /// Force on the end-effector origin, root frame (N).
    pub ee_force: [f64; 3],
    /// Extra torque/force on the mechanism coordinate (N m or N), e.g. the 2.0 N m resisting
    /// torque of §2.3.4.3 when not set in the crank parameters.
    pub mechanism_torque: f64,
}

impl Disturbance {
    /// Checks lengths for `n` joints and that every value is finite.
    pub fn check(&self, n: usize) -> Result<()> {
        if !self.joint_torque.is_empty() {
            check_len("disturbance joint torques", n, self.joint_torque.len())?;
        }
        check_finite("disturbances.disturbance.joint_torque", &self.joint_torque)?;
        check_finite("disturbances.disturbance.ee_force", &self.ee_force)?;
        check_finite("disturbances.disturbance.mechanism_torque", &[self.mechanism_torque])
    }

    /// The end-effector force as a vector.
    pub fn ee_force(&self) -> Vector3<f64> {
        Vector3::from(self.ee_force)
    }
}

/// Refuses the first NaN or infinite value of `values`, naming `field`.
pub(crate) fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(SimError::Param { field: field.into(), value, reason: "must be finite".into() }),
        None => Ok(()),
    }
}

/// Actuator torque of joint `i` for `control` at state (q, q̇), clamped to `limit`.
pub(crate) fn actuator_torque(
    control: &Control,
    gains: &PdGains,
    i: usize,
    q: f64,
    qd: f64,
    limit: f64,
) -> f64 {
    let raw = match control {
        Control::Passive => 0.0,
        Control::Torque { tau } => tau[i],
        Control::Pd { target, target_velocity } => {
            let vd = target_velocity.get(i).copied().unwrap_or(0.0);
            gains.p[i] * (target[i] - q) + gains.d[i] * (vd - qd)
        }
    };
    raw.clamp(-limit, limit)
}
