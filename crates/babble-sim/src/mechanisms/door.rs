//! The door of thesis §2.3.3: a vertical hinge, handle radius 0.55 m, opening 0–145°.
//!
//! Placement (not given in the thesis): hinge axis +z through (0.64, −0.22, −0.20) m; at s = 0
//! (closed) the handle is at angle 135° about the hinge, (0.251, 0.169, −0.20) m, in front of the
//! torso; opening (+s) sweeps it towards the right. **Reach:** a 0.55 m arc over 145° has a chord
//! of 2 · 0.55 · sin 72.5° = 1.05 m, more than the 2 × 0.513 m the hand can span around a fixed
//! shoulder, so no placement lets the ACTOROID arm follow the whole range; this one is the best
//! of a grid search for the range reachable from s = 0 (about 80°, measured by
//! `tests/mechanism_reach.rs`). The door's own limits stay 0–145°.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{HandlePath, Mechanism, MechanismKind, positive};
use crate::error::Result;

/// Door parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DoorParams {
    /// Handle radius about the hinge (m). Default 0.55 (§2.3.3).
    pub handle_radius: f64,
    /// A point on the hinge axis, root frame (m). Default (0.64, −0.22, −0.20).
    pub hinge: [f64; 3],
    /// Hinge axis, root frame. Default +z.
    pub axis: [f64; 3],
    /// Angle of the handle about the hinge at s = 0, from +x (deg). Default 135.
    pub closed_angle_deg: f64,
    /// Lower door angle limit (deg). Default 0 (§2.3.3).
    pub lower_deg: f64,
    /// Upper door angle limit (deg). Default 145 (§2.3.3).
    pub upper_deg: f64,
    /// Moment of inertia about the hinge (kg m²). Default 0.6 (a 5 kg, 0.6 m wide door,
    /// m w²/3; not given in the thesis).
    pub inertia: f64,
    /// Coulomb friction of the hinge (N m). Default 0.
    pub friction: f64,
    /// Viscous damping of the hinge (N m s/rad). Default 0.
    pub damping: f64,
}

impl Default for DoorParams {
    fn default() -> Self {
        Self {
            handle_radius: 0.55,
            hinge: [0.64, -0.22, -0.20],
            axis: [0.0, 0.0, 1.0],
            closed_angle_deg: 135.0,
            lower_deg: 0.0,
            upper_deg: 145.0,
            inertia: 0.6,
            friction: 0.0,
            damping: 0.0,
        }
    }
}

impl DoorParams {
    /// The door as a [`Mechanism`].
    pub fn build(&self) -> Result<Mechanism> {
        positive("door.handle_radius", self.handle_radius)?;
        let (u, w) = super::plane_basis("door.axis", Vector3::from(self.axis), Vector3::x())?;
        Ok(Mechanism {
            kind: MechanismKind::Door,
            path: HandlePath::Circle {
                centre: Vector3::from(self.hinge),
                u,
                w,
                radius: self.handle_radius,
                phase: self.closed_angle_deg.to_radians(),
            },
            inertia: self.inertia,
            damping: self.damping,
            friction: self.friction,
            torque: 0.0,
            lower: self.lower_deg.to_radians(),
            upper: self.upper_deg.to_radians(),
        })
    }
}
