//! The crank of thesis §2.3.3: a wheel of diameter D (0.30 m; 0.18 and 0.14 m in §2.3.4.2)
//! turned by its handle, with optional Coulomb friction and a constant resisting torque
//! (c = 2.0 N m and 2.0 N m in §2.3.4.3).
//!
//! Placement (not given in the thesis; chosen reachable inside the joint limits): horizontal wheel
//! (axis +z, root frame) centred at (0.25, −0.20, −0.25) m, i.e. 0.25 m in front of the torso,
//! just inside the right shoulder and 0.25 m below it. s = 0 puts the handle at the point nearest
//! the body, (0.25 − D/2, −0.20, −0.25); +s turns counter-clockwise seen from above.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{HandlePath, Mechanism, MechanismKind, positive};
use crate::error::Result;

/// Crank parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CrankParams {
    /// Handle-circle diameter D (m). Default 0.30 (§2.3.3); 0.18 and 0.14 in §2.3.4.2.
    pub diameter: f64,
    /// Wheel centre in the root frame (m). Default (0.25, −0.20, −0.25) (babble's placement).
    pub centre: [f64; 3],
    /// Wheel axis (unit after normalising), root frame. Default +z (horizontal wheel).
    pub axis: [f64; 3],
    /// Moment of inertia about the axis (kg m²). Default 0.01 (not given in the thesis).
    pub inertia: f64,
    /// Coulomb friction (N m). Default 0; 2.0 in §2.3.4.3.
    pub friction: f64,
    /// Viscous damping (N m s/rad). Default 0 (not given in the thesis).
    pub damping: f64,
    /// Constant resisting torque magnitude (N m), applied against `direction`. Default 0;
    /// 2.0 in §2.3.4.3.
    pub resisting_torque: f64,
    /// Turning direction of the task, +1 or −1 about `axis`. Default +1.
    pub direction: f64,
}

impl Default for CrankParams {
    fn default() -> Self {
        Self {
            diameter: 0.30,
            centre: [0.25, -0.20, -0.25],
            axis: [0.0, 0.0, 1.0],
            inertia: 0.01,
            friction: 0.0,
            damping: 0.0,
            resisting_torque: 0.0,
            direction: 1.0,
        }
    }
}

impl CrankParams {
    /// The crank as a [`Mechanism`].
    pub fn build(&self) -> Result<Mechanism> {
        positive("crank.diameter", self.diameter)?;
        let dir = if self.direction < 0.0 { -1.0 } else { 1.0 };
        let (u, w) = super::plane_basis("crank.axis", Vector3::from(self.axis), Vector3::x())?;
        Ok(Mechanism {
            kind: MechanismKind::Crank,
            path: HandlePath::Circle {
                centre: Vector3::from(self.centre),
                u,
                w,
                radius: self.diameter / 2.0,
                phase: std::f64::consts::PI,
            },
            inertia: self.inertia,
            damping: self.damping,
            friction: self.friction,
            torque: -dir * self.resisting_torque,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
        })
    }
}
