//! The drawer of thesis §2.4.2.1 (PR2 experiment): prismatic, 0.52 m travel, with mass and
//! friction (unknown in the thesis).
//!
//! Placement (not given in the thesis): closed handle at (0.30, 0.0, −0.28) m; it pulls out along
//! (−0.5, −0.866, 0), towards the body and 60° to the right, so the whole 0.52 m stays 0.30–0.45 m
//! from the shoulder and in front of the torso (a straight pull towards the body would need
//! 0.57 m of reach from the 0.513 m ACTOROID arm).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{HandlePath, Mechanism, MechanismKind, positive};
use crate::error::Result;

/// Drawer parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DrawerParams {
    /// Travel (m). Default 0.52 (§2.4.2.1, Fig. 2.10).
    pub travel: f64,
    /// Handle position when closed, root frame (m). Default (0.30, 0.0, −0.28).
    pub closed_handle: [f64; 3],
    /// Pull-out direction (normalised), root frame. Default (−0.5, −0.866, 0).
    pub direction: [f64; 3],
    /// Moving mass (kg). Default 2.0 (not given in the thesis).
    pub mass: f64,
    /// Coulomb friction (N). Default 2.0 (not given in the thesis).
    pub friction: f64,
    /// Viscous damping (N s/m). Default 0.
    pub damping: f64,
}

impl Default for DrawerParams {
    fn default() -> Self {
        Self {
            travel: 0.52,
            closed_handle: [0.30, 0.0, -0.28],
            direction: [-0.5, -0.866, 0.0],
            mass: 2.0,
            friction: 2.0,
            damping: 0.0,
        }
    }
}

impl DrawerParams {
    /// The drawer as a [`Mechanism`].
    pub fn build(&self) -> Result<Mechanism> {
        positive("drawer.travel", self.travel)?;
        let dir = Vector3::from(self.direction);
        positive("drawer.direction (norm)", dir.norm())?;
        Ok(Mechanism {
            kind: MechanismKind::Drawer,
            path: HandlePath::Line { origin: Vector3::from(self.closed_handle), dir: dir.normalize() },
            inertia: self.mass,
            damping: self.damping,
            friction: self.friction,
            torque: 0.0,
            lower: 0.0,
            upper: self.travel,
        })
    }
}
