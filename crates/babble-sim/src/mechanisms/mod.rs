//! One-degree-of-freedom mechanisms closed by the hand (thesis §2.3.3, §2.4.2.1): a crank, a
//! door and a drawer, all described by their handle path `h(s)` in the root frame.
//!
//! Circular path (crank, door): `h(s) = C + r (cos(s + φ) u + sin(s + φ) w)`, with centre C,
//! radius r and the orthonormal pair (u, w) spanning the wheel/door plane (axis `n = u × w`;
//! positive s turns about +n). Linear path (drawer): `h(s) = P + s e`, e the unit pull
//! direction. The mechanism has inertia `I_m` (kg m² or kg), viscous damping, Coulomb friction
//! `c_m`, a constant torque/force `τ_m` and optional travel limits. The ball constraint
//! `p_ee(q) − h(s) = 0` joins it to the arm (see [`crate::sim`]).

pub mod crank;
pub mod door;
pub mod drawer;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};

pub use crank::CrankParams;
pub use door::DoorParams;
pub use drawer::DrawerParams;

/// Path of the handle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HandlePath {
    /// `h(s) = centre + radius (cos(s + phase) u + sin(s + phase) w)`.
    Circle {
        /// Centre C (m, root frame).
        centre: Vector3<f64>,
        /// Unit vector u in the plane.
        u: Vector3<f64>,
        /// Unit vector w in the plane, orthogonal to u.
        w: Vector3<f64>,
        /// Radius r (m).
        radius: f64,
        /// Angle φ of the handle at s = 0 (rad).
        phase: f64,
    },
    /// `h(s) = origin + s dir`.
    Line {
        /// Handle position at s = 0 (m, root frame).
        origin: Vector3<f64>,
        /// Unit pull direction.
        dir: Vector3<f64>,
    },
}

/// Which mechanism a [`Mechanism`] is (for sensors and metrics).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MechanismKind {
    /// Crank: s is the unwrapped crank angle (rad).
    Crank,
    /// Door: s is the door angle (rad).
    Door,
    /// Drawer: s is the drawer displacement (m).
    Drawer,
}

/// A 1-DOF mechanism the end effector is attached to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mechanism {
    /// Crank, door or drawer.
    pub kind: MechanismKind,
    /// Path of the handle.
    pub path: HandlePath,
    /// Inertia about/along its coordinate (kg m² or kg), > 0.
    pub inertia: f64,
    /// Viscous damping (N m s/rad or N s/m).
    pub damping: f64,
    /// Coulomb friction bound c_m (N m or N).
    pub friction: f64,
    /// Constant torque/force applied to the coordinate (N m or N); negative resists +s.
    pub torque: f64,
    /// Lower travel limit (rad or m), −∞ if none.
    pub lower: f64,
    /// Upper travel limit (rad or m), +∞ if none.
    pub upper: f64,
}

impl Mechanism {
    /// Handle position h(s) (m).
    pub fn handle(&self, s: f64) -> Vector3<f64> {
        match self.path {
            HandlePath::Circle { centre, u, w, radius, phase } => {
                centre + (u * (s + phase).cos() + w * (s + phase).sin()) * radius
            }
            HandlePath::Line { origin, dir } => origin + dir * s,
        }
    }

    /// Path tangent dh/ds (m/rad or 1).
    pub fn tangent(&self, s: f64) -> Vector3<f64> {
        match self.path {
            HandlePath::Circle { u, w, radius, phase, .. } => {
                (w * (s + phase).cos() - u * (s + phase).sin()) * radius
            }
            HandlePath::Line { dir, .. } => dir,
        }
    }

    /// Checks inertia, friction, damping and limits.
    pub fn check(&self) -> Result<()> {
        let bad = |field: &str, value: f64, reason: &str| SimError::Param {
            field: format!("mechanism.{field}"),
            value,
            reason: reason.into(),
        };
        if !(self.inertia > 0.0 && self.inertia.is_finite()) {
            return Err(bad("inertia", self.inertia, "must be > 0"));
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            return Err(bad("friction", self.friction, "must be finite and >= 0"));
        }
        if !(self.damping >= 0.0 && self.damping.is_finite()) {
            return Err(bad("damping", self.damping, "must be finite and >= 0"));
        }
        if !self.torque.is_finite() {
            return Err(bad("torque", self.torque, "must be finite"));
        }
        if self.lower.is_nan() || self.upper.is_nan() || self.lower >= self.upper {
            return Err(bad("lower", self.lower, "must be below upper"));
        }
        let point = match self.path {
            HandlePath::Circle { centre, .. } => centre,
            HandlePath::Line { origin, .. } => origin,
        };
        let field = match self.kind {
            MechanismKind::Crank => "centre",
            MechanismKind::Door => "hinge",
            MechanismKind::Drawer => "closed_handle",
        };
        if let Some(&v) = point.iter().find(|v| !v.is_finite()) {
            return Err(bad(field, v, "must be finite"));
        }
        Ok(())
    }
}

/// Orthonormal in-plane pair (u, w) with u × w = n for a plane with unit normal `n`, u chosen
/// as the projection of `hint` onto the plane.
pub(crate) fn plane_basis(
    field: &str,
    n: Vector3<f64>,
    hint: Vector3<f64>,
) -> Result<(Vector3<f64>, Vector3<f64>)> {
    let norm = n.norm();
    if !(norm.is_finite() && norm > 1e-12) {
        return Err(SimError::Param {
            field: field.into(),
            value: norm,
            reason: "must be a finite, non-zero direction (its norm is given)".into(),
        });
    }
    let n = n / norm;
    // An axis along the hint has no projection of it: fall back to the next root axis.
    let hint = if (hint - n * n.dot(&hint)).norm() > 1e-9 { hint } else { Vector3::y() };
    let u = (hint - n * n.dot(&hint)).normalize();
    Ok((u, n.cross(&u)))
}

/// Configuration of the mechanism of an episode (serde, thesis defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MechanismConfig {
    /// Crank (§2.3.3).
    Crank(CrankParams),
    /// Door (§2.3.3).
    Door(DoorParams),
    /// Drawer (§2.4.2.1).
    Drawer(DrawerParams),
}

impl MechanismConfig {
    /// The mechanism these parameters describe.
    pub fn build(&self) -> Result<Mechanism> {
        let m = match self {
            Self::Crank(p) => p.build()?,
            Self::Door(p) => p.build()?,
            Self::Drawer(p) => p.build()?,
        };
        m.check()?;
        Ok(m)
    }
}

pub(crate) fn positive(field: &str, value: f64) -> Result<()> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(SimError::Param { field: field.into(), value, reason: "must be > 0".into() })
    }
}
