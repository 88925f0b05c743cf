//! Planar poses and the two shapes of the world (rectangles and disks).
//!
//! A pose `(x, y, θ)` maps a local point `p` to `R(θ) p + (x, y)`; composition is
//! `a ∘ b = (R(θa) tb + ta, θa + θb)`.

use rapier2d_f64::prelude::{Pose, Vector};
use serde::{Deserialize, Serialize};

/// A planar rigid pose: position (m) and heading (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct PlanarPose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad), counter-clockwise from +x.
    pub angle: f64,
}

impl PlanarPose {
    /// A pose from its parts.
    pub const fn new(x: f64, y: f64, angle: f64) -> Self {
        Self { x, y, angle }
    }

    /// Maps a local point to the parent frame.
    pub fn transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        [c * p[0] - s * p[1] + self.x, s * p[0] + c * p[1] + self.y]
    }

    /// Maps a parent-frame point into this local frame.
    pub fn inverse_transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        let (dx, dy) = (p[0] - self.x, p[1] - self.y);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// `self ∘ other`: `other` expressed in `self`'s frame, mapped to the parent frame.
    pub fn compose(&self, other: &PlanarPose) -> PlanarPose {
        let [x, y] = self.transform_point([other.x, other.y]);
        PlanarPose::new(x, y, self.angle + other.angle)
    }

    /// As a rapier pose.
    pub fn to_rapier(self) -> Pose {
        Pose::new(Vector::new(self.x, self.y), self.angle)
    }

    /// From a rapier pose.
    pub fn from_rapier(p: &Pose) -> Self {
        Self::new(p.translation.x, p.translation.y, p.rotation.angle())
    }

    /// `[x, y, angle]`.
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.angle]
    }
}

/// An axis-aligned rectangle in some local frame: centre and half extents (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    /// Centre in the local frame (m).
    pub center: [f64; 2],
    /// Half width and half height (m).
    pub half: [f64; 2],
}

impl Rect {
    /// A rectangle spanning `[x0, x1] x [y0, y1]`.
    pub fn span(x0: f64, x1: f64, y0: f64, y1: f64) -> Self {
        Self {
            center: [(x0 + x1) / 2.0, (y0 + y1) / 2.0],
            half: [(x1 - x0).abs() / 2.0, (y1 - y0).abs() / 2.0],
        }
    }

    /// Area (m^2).
    pub fn area(&self) -> f64 {
        4.0 * self.half[0] * self.half[1]
    }

    /// The four corners in the parent frame of `pose`.
    pub fn corners(&self, pose: &PlanarPose) -> [[f64; 2]; 4] {
        let [cx, cy] = self.center;
        let [hx, hy] = self.half;
        [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]].map(|[dx, dy]| pose.transform_point([cx + dx, cy + dy]))
    }

    /// Whether the parent-frame point `p` lies inside the rectangle placed at `pose`.
    pub fn contains(&self, pose: &PlanarPose, p: [f64; 2]) -> bool {
        let [lx, ly] = pose.inverse_transform_point(p);
        (lx - self.center[0]).abs() <= self.half[0] && (ly - self.center[1]).abs() <= self.half[1]
    }

    /// Pose of the rectangle's centre in the parent frame of `pose`.
    pub fn center_pose(&self, pose: &PlanarPose) -> PlanarPose {
        pose.compose(&PlanarPose::new(self.center[0], self.center[1], 0.0))
    }
}
