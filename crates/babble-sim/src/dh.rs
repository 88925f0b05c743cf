//! The ACTOROID right arm as a Denavit–Hartenberg table (thesis Table 2.1), read in the
//! modified (Craig) convention, and its forward kinematics — the independent reference the
//! shipped URDF is tested against.
//!
//! Each row gives `T_i = Rx(α_i) Tx(a_i) Rz(θ_i + q_i) Tz(d_i)`; the arm is
//! `T = B · T_1 ⋯ T_7` with the base rotation `B = Ry(π)`, so that in the root frame (x forward,
//! y left, z up) the arm hangs straight down at q = 0, the shoulder 0.171 m to the right.
//!
//! Why the modified reading: with it, q = 0 is a straight arm (wrist 0.513 m from the shoulder;
//! 0.684 m = 0.171 + 0.273 + 0.240 is the thesis' arm length) and the elbow range 0–145° flexes it
//! (shoulder–wrist distance 0.513 → 0.165 m), as a human elbow. The standard reading
//! `Rz(θ+q) Tz(d) Tx(a) Rx(α)` of the same table puts the wrist 0.034 m from the shoulder at
//! q = 0 (folded) and 0.487 m at 145°, so the arm is never straight (checked in `tests/dh_reading.rs`).

use nalgebra::{Matrix3, Rotation3, Vector3};

/// One row of a DH table (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Link length a (m).
    pub a: f64,
    /// Link twist α (rad).
    pub alpha: f64,
    /// Link offset d (m).
    pub d: f64,
    /// Joint-angle offset θ (rad).
    pub theta: f64,
}

const fn row(a_mm: f64, alpha_deg: f64, d_mm: f64, theta_deg: f64) -> DhRow {
    let r = std::f64::consts::PI / 180.0;
    DhRow { a: a_mm / 1000.0, alpha: alpha_deg * r, d: d_mm / 1000.0, theta: theta_deg * r }
}

/// Thesis Table 2.1 (a in mm, α in deg, d in mm, θ in deg) of RARM_SHOULDER_P … RARM_WRIST_R.
pub const ACTOROID_DH: [DhRow; 7] = [
    row(0.0, 90.0, 171.0, 90.0),
    row(0.0, 90.0, 0.0, 90.0),
    row(0.0, 90.0, 273.0, 90.0),
    row(-9.0, 90.0, 0.0, 0.0),
    row(0.0, -90.0, 240.0, 90.0),
    row(0.0, -90.0, 0.0, -90.0),
    row(0.0, -90.0, 0.0, 0.0),
];

/// Thesis Table 2.1: joint range of motion (q_min, q_max) in degrees.
pub const ACTOROID_RANGE_DEG: [(f64, f64); 7] = [
    (-50.0, 180.0),
    (-30.0, 140.0),
    (-80.0, 110.0),
    (0.0, 145.0),
    (-85.0, 90.0),
    (-85.0, 85.0),
    (-55.0, 15.0),
];

/// Joint names of Table 2.1 (the thesis' "RARM_ELEBOW" typo corrected to RARM_ELBOW).
pub const ACTOROID_JOINTS: [&str; 7] = [
    "RARM_SHOULDER_P",
    "RARM_SHOULDER_R",
    "RARM_SHOULDER_Y",
    "RARM_ELBOW",
    "RARM_WRIST_Y",
    "RARM_WRIST_P",
    "RARM_WRIST_R",
];

/// The base rotation `B = Ry(π)` from the root frame to the DH base frame.
pub fn actoroid_base() -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI).into_inner()
}

fn rx(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a).into_inner()
}

fn rz(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), a).into_inner()
}

/// Forward kinematics, modified convention: pose (rotation, origin) of the last frame in the root.
pub fn fk_modified(rows: &[DhRow], base: &Matrix3<f64>, q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
    let (mut r, mut p) = (*base, Vector3::zeros());
    for (row, qi) in rows.iter().zip(q) {
        p += r * rx(row.alpha) * Vector3::new(row.a, 0.0, 0.0);
        r = r * rx(row.alpha) * rz(row.theta + qi);
        p += r * Vector3::new(0.0, 0.0, row.d);
    }
    (r, p)
}

/// Forward kinematics, standard convention `Rz(θ+q) Tz(d) Tx(a) Rx(α)`, for the comparison.
pub fn fk_standard(rows: &[DhRow], base: &Matrix3<f64>, q: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
    let (mut r, mut p) = (*base, Vector3::zeros());
    for (row, qi) in rows.iter().zip(q) {
        r *= rz(row.theta + qi);
        p += r * Vector3::new(row.a, 0.0, row.d);
        r *= rx(row.alpha);
    }
    (r, p)
}

/// Origins of all frames (base, 1, …, 7) in the root, modified convention.
pub fn frame_origins_modified(rows: &[DhRow], base: &Matrix3<f64>, q: &[f64]) -> Vec<Vector3<f64>> {
    (0..=rows.len().min(q.len())).map(|k| fk_modified(&rows[..k], base, &q[..k]).1).collect()
}
