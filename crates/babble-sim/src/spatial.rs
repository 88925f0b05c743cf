//! Spatial (6D) algebra in Featherstone's convention, angular part first: motion vectors
//! `m = (ω, v)`, force vectors `f = (n, f)`, Plücker transforms and rigid-body inertias.
//!
//! A transform `X` from frame A to frame B is stored as `E` (the rotation taking A coordinates
//! to B coordinates) and `r` (B's origin expressed in A):
//! `X m = (E ω, E (v − r × ω))`, and its dual acting on forces from B back to A is
//! `Xᵀ f = (Eᵀ n + r × Eᵀ f, Eᵀ f)` (Featherstone, *Rigid Body Dynamics Algorithms*, eq. 2.24).

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Spatial motion vector (angular, linear).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Angular part ω (rad/s or rad/s²).
    pub ang: Vector3<f64>,
    /// Linear part v of the frame origin (m/s or m/s²).
    pub lin: Vector3<f64>,
}

/// Spatial force vector (moment, force).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Moment about the frame origin (N m).
    pub ang: Vector3<f64>,
    /// Force (N).
    pub lin: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub fn zero() -> Self {
        Self::default()
    }

    /// `self × m` (motion cross product, `crm`).
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { ang: self.ang.cross(&m.ang), lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang) }
    }

    /// `self ×* f` (force cross product, `crf`).
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin), lin: self.ang.cross(&f.lin) }
    }

    /// `self * s` for a scalar.
    pub fn scale(&self, s: f64) -> Motion {
        Motion { ang: self.ang * s, lin: self.lin * s }
    }

    /// Component-wise sum.
    pub fn add(&self, o: &Motion) -> Motion {
        Motion { ang: self.ang + o.ang, lin: self.lin + o.lin }
    }

    /// As a 6-vector (angular first).
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z)
    }
}

impl Force {
    /// Component-wise sum.
    pub fn add(&self, o: &Force) -> Force {
        Force { ang: self.ang + o.ang, lin: self.lin + o.lin }
    }

    /// Power pairing `m · f`.
    pub fn dot(&self, m: &Motion) -> f64 {
        self.ang.dot(&m.ang) + self.lin.dot(&m.lin)
    }

    /// From a 6-vector (moment first).
    pub fn from_vector(v: &Vector6<f64>) -> Force {
        Force { ang: Vector3::new(v[0], v[1], v[2]), lin: Vector3::new(v[3], v[4], v[5]) }
    }
}

/// Plücker transform from a parent frame A to a child frame B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation taking A coordinates to B coordinates (the transpose of B's orientation in A).
    pub e: Matrix3<f64>,
    /// Origin of B expressed in A (m).
    pub r: Vector3<f64>,
}

impl Transform {
    /// Transform of a child whose orientation in the parent is `rot` and origin is `pos`.
    pub fn from_pose(rot: &Matrix3<f64>, pos: &Vector3<f64>) -> Self {
        Self { e: rot.transpose(), r: *pos }
    }

    /// `X m`: a parent motion expressed in the child.
    pub fn apply_motion(&self, m: &Motion) -> Motion {
        Motion { ang: self.e * m.ang, lin: self.e * (m.lin - self.r.cross(&m.ang)) }
    }

    /// `Xᵀ f`: a child force expressed in the parent.
    pub fn apply_force_transpose(&self, f: &Force) -> Force {
        let lin = self.e.tr_mul(&f.lin);
        Force { ang: self.e.tr_mul(&f.ang) + self.r.cross(&lin), lin }
    }

    /// The 6×6 motion-transform matrix `[E 0; −E [r]× E]`.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let erx = -self.e * self.r.cross_matrix();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.e);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.e);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&erx);
        x
    }
}

/// Rigid-body inertia about a body frame's origin, in that frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass m (kg).
    pub mass: f64,
    /// First moment h = m c (kg m), c the centre of mass.
    pub h: Vector3<f64>,
    /// Rotational inertia about the frame origin, `I_c + m [c]×ᵀ [c]×` (kg m²).
    pub i_origin: Matrix3<f64>,
}

impl Inertia {
    /// From mass, centre of mass `com` and inertia `i_com` about the centre of mass (body axes).
    pub fn from_com(mass: f64, com: &Vector3<f64>, i_com: &Matrix3<f64>) -> Self {
        let cx = com.cross_matrix();
        Self { mass, h: com * mass, i_origin: i_com - cx * cx * mass }
    }

    /// The zero inertia (massless link).
    pub fn zero() -> Self {
        Self { mass: 0.0, h: Vector3::zeros(), i_origin: Matrix3::zeros() }
    }

    /// `I m` (momentum of motion `m`).
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            ang: self.i_origin * m.ang + self.h.cross(&m.lin),
            lin: m.lin * self.mass - self.h.cross(&m.ang),
        }
    }

    /// Centre of mass (m), or the origin for a massless body.
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 { self.h / self.mass } else { Vector3::zeros() }
    }

    /// Inertia about the centre of mass (kg m²).
    pub fn i_com(&self) -> Matrix3<f64> {
        if self.mass > 0.0 {
            let cx = self.com().cross_matrix();
            self.i_origin + cx * cx * self.mass
        } else {
            self.i_origin
        }
    }

    /// The 6×6 matrix `[Ī [h]×; [h]×ᵀ m 1]`.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        let hx = self.h.cross_matrix();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.i_origin);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx.transpose());
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * self.mass));
        m
    }

    /// The inertia of this body expressed in a parent frame A, where `x` maps A to this frame:
    /// `Xᵀ I X` (used to merge fixed links and in the composite-inertia pass).
    pub fn to_parent(&self, x: &Transform) -> Inertia {
        // hh = Eᵀ h; Ī_A = Eᵀ Ī E − [hh]×[r]× − [r]×[hh]× − m [r]×[r]× (parallel axis, no division).
        let hh = x.e.tr_mul(&self.h);
        let (rx, hx) = (x.r.cross_matrix(), hh.cross_matrix());
        let i_rot = x.e.tr_mul(&(self.i_origin * x.e));
        Inertia {
            mass: self.mass,
            h: hh + x.r * self.mass,
            i_origin: i_rot - hx * rx - rx * hx - rx * rx * self.mass,
        }
    }

    /// Sum of two inertias in the same frame.
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia { mass: self.mass + o.mass, h: self.h + o.h, i_origin: self.i_origin + o.i_origin }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn sample_transform() -> Transform {
        let rot = Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        Transform::from_pose(&rot, &Vector3::new(0.1, -0.2, 0.35))
    }

    #[test]
    fn force_transpose_is_the_dual_of_motion_transform() {
        // Power is frame independent: (X m) · f_B == m · (Xᵀ f_B).
        let x = sample_transform();
        let m = Motion { ang: Vector3::new(0.2, -1.0, 0.5), lin: Vector3::new(1.5, 0.3, -0.4) };
        let f = Force { ang: Vector3::new(-0.3, 0.8, 2.0), lin: Vector3::new(0.7, -1.2, 0.1) };
        let lhs = f.dot(&x.apply_motion(&m));
        let rhs = x.apply_force_transpose(&f).dot(&m);
        assert!((lhs - rhs).abs() < 1e-14);
        let xm = x.to_matrix() * m.to_vector();
        assert!((xm - x.apply_motion(&m).to_vector()).norm() < 1e-14);
    }

    #[test]
    fn inertia_to_parent_matches_matrix_congruence() {
        let x = sample_transform();
        let i_com = Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.4, -0.03, 0.02, -0.03, 0.5);
        let body = Inertia::from_com(1.7, &Vector3::new(0.05, -0.1, 0.2), &i_com);
        let xm = x.to_matrix();
        let expected = xm.transpose() * body.to_matrix() * xm;
        let got = body.to_parent(&x).to_matrix();
        assert!((expected - got).norm() < 1e-13);
    }
}
