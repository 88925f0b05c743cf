//! Babbling any URDF arm (`babble babble --urdf FILE [--ee LINK]`): the chain to the end
//! effector ([`babble_sim::urdf`]), its babbling ranges, PD gains and fixed channel scaling,
//! all from the URDF's joints, limits, efforts and inertias.
//!
//! Channels, as for the thesis arm (Table 2.3): n joint angles, n velocities, n torques and the
//! end-effector position (3n + 3). Fixed scaling to [0.1, 0.9]:
//! - angle of joint i: its limits `[lo_i, hi_i]`, or `[−π, π]` for a continuous joint or one
//!   without a range (babbling draws its poses in the same ranges);
//! - velocity: `±max(<limit velocity>, v_b)` with `v_b` the config's bound
//!   ([`ArmScalingConfig::velocity_bound`], 26 rad/s by default) (choice): a URDF velocity
//!   limit is a rated speed that the simulator does not enforce, and the passive phase of
//!   babbling (torque off, the arm falling under gravity) exceeds it (on `six_axis_tool.urdf`
//!   its 3.15 rad/s by a factor of about 2);
//! - torque: `±<limit effort>`, else the config's `scaling.torque_bound`;
//! - widened to the data (choice): a channel whose babbled values leave its range (a
//!   passive fall faster than `v_b`, a continuous joint turning past ±π) gets the data's
//!   extreme as its bound ([`widen_to`]), so every value maps into the network's range;
//! - end effector: the cube `[−r, r]³` about the root origin, `r = Σ_i |P_i| + |p_ee|` the
//!   chain's reach (joint offsets plus the end effector's offset in the last body).
//!
//! PD gains (not in the thesis, whose arm had its own): each joint is a critically damped
//! second-order system of bandwidth ω = [`PD_BANDWIDTH`] on its largest diagonal inertia
//! `m_i = max_q M_ii(q)` over 32 random poses in the babbling ranges: `P_i = ω² m_i`,
//! `D_i = 2 ω m_i`, torque limited by the URDF effort.

use std::f64::consts::PI;
use std::path::Path;

use babble_sim::urdf::UrdfOptions;
use babble_sim::{ArmData, ArmModel, PdGains, dynamics};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::arm_channels::ArmScalingConfig;
use crate::dataset::{Channel, Scaling};
use crate::error::Result;

/// Bandwidth ω of the PD gains derived for a URDF arm \[rad/s\] (babble's; not in the thesis).
pub(crate) const PD_BANDWIDTH: f64 = 15.0;

/// Loads the arm of URDF file `path` to end-effector link `ee` (default: `ee_link`, else the
/// single leaf).
pub fn load(path: &Path, ee: Option<&str>) -> Result<ArmModel> {
    Ok(ArmModel::from_urdf_file_with(path, &UrdfOptions::with_ee(ee))?)
}

/// Babbling range of every joint: its limits, or [−π, π] where a limit is infinite.
pub(crate) fn babbling_ranges(model: &ArmModel) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = model.limits();
    let bounded = |l: &f64, h: &f64| l.is_finite() && h.is_finite();
    let lo2 = lo.iter().zip(&hi).map(|(l, h)| if bounded(l, h) { *l } else { -PI }).collect();
    let hi2 = lo.iter().zip(&hi).map(|(l, h)| if bounded(l, h) { *h } else { PI }).collect();
    (lo2, hi2)
}

/// PD gains of bandwidth [`PD_BANDWIDTH`] on the largest diagonal inertia of each joint.
pub(crate) fn pd_gains(model: &ArmModel) -> Result<PdGains> {
    let n = model.dof();
    let (lo, hi) = babbling_ranges(model);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut data = ArmData::new(model);
    let mut m = vec![0.0f64; n];
    for _ in 0..32 {
        let q: Vec<f64> = lo.iter().zip(&hi).map(|(l, h)| rng.random_range(*l..=*h)).collect();
        let mass = dynamics::crba(model, &mut data, &q)?;
        for (i, mi) in m.iter_mut().enumerate() {
            *mi = mi.max(mass[(i, i)]);
        }
    }
    let w = PD_BANDWIDTH;
    Ok(PdGains {
        p: m.iter().map(|mi| w * w * mi).collect(),
        d: m.iter().map(|mi| 2.0 * w * mi).collect(),
        torque_limit: Vec::new(),
    })
}

/// Reach of the chain: `Σ |P_i|` over the joint placements plus the end effector's offset (m).
pub fn reach(model: &ArmModel) -> f64 {
    model.joints().iter().map(|j| j.placement_pos.norm()).sum::<f64>() + model.ee_frame().pos.norm()
}

/// The 3n + 3 channels of a URDF arm with their fixed ranges (see the module docs).
pub fn scaling(model: &ArmModel, fallback: &ArmScalingConfig) -> Scaling {
    let (lo, hi) = babbling_ranges(model);
    let joints = model.joints();
    let finite_or = |v: f64, d: f64| if v.is_finite() && v > 0.0 { v } else { d };
    let v_default = fallback.velocity_bound();
    let mut channels = Vec::with_capacity(3 * joints.len() + 3);
    channels.extend((0..joints.len()).map(|j| Channel {
        name: format!("q{}", j + 1),
        min: lo[j],
        max: hi[j],
    }));
    channels.extend(joints.iter().enumerate().map(|(j, jt)| {
        let v = finite_or(jt.velocity, v_default).max(v_default);
        Channel { name: format!("qd{}", j + 1), min: -v, max: v }
    }));
    channels.extend(joints.iter().enumerate().map(|(j, jt)| {
        let t = finite_or(jt.effort, fallback.torque_bound);
        Channel { name: format!("tau{}", j + 1), min: -t, max: t }
    }));
    let r = reach(model).max(1e-3);
    channels.extend(["ee_x", "ee_y", "ee_z"].iter().map(|a| Channel { name: (*a).into(), min: -r, max: r }));
    Scaling { channels }
}

/// Widens each channel of `scaling` to contain the values of `sequences` (rows of
/// `scaling.dims()` values).
pub(crate) fn widen_to(scaling: &mut Scaling, sequences: &[crate::dataset::Sequence]) {
    let d = scaling.dims();
    for s in sequences {
        for row in s.values.chunks(d) {
            for (c, v) in scaling.channels.iter_mut().zip(row) {
                c.min = c.min.min(*v);
                c.max = c.max.max(*v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A test arm of `babble-sim/tests/urdf/` (babble's own URDFs shaped like the public ones).
    fn test_arm(name: &str, ee: Option<&str>) -> ArmModel {
        let path = format!("{}/../babble-sim/tests/urdf/{name}.urdf", env!("CARGO_MANIFEST_DIR"));
        load(Path::new(&path), ee).unwrap()
    }

    #[test]
    fn channels_come_from_the_limits_velocities_and_efforts() {
        let m = test_arm("six_axis_tool", None);
        let s = scaling(&m, &ArmScalingConfig::default());
        assert_eq!(s.channels.len(), 21);
        // six_axis_tool.urdf: shoulder_pan_joint limit ±2π, velocity 3.15, effort 150; wrist_1
        // velocity 3.2 and effort 28.
        let tau = std::f64::consts::TAU;
        assert_eq!((s.channels[0].min, s.channels[0].max), (-tau, tau));
        // Velocities: the URDF's 3.15 and 3.2 rad/s are below the config bound, which is used.
        let v = ArmScalingConfig::default().velocity_bound();
        assert_eq!((s.channels[6].max, s.channels[9].max), (v, v));
        let fast = ArmScalingConfig { velocity_bound: Some(2.0), ..ArmScalingConfig::default() };
        let s2 = scaling(&m, &fast);
        assert_eq!((s2.channels[6].max, s2.channels[9].max), (3.15, 3.2));
        assert_eq!((s.channels[12].min, s.channels[15].max), (-150.0, 28.0));
        // Reach: |world_joint + shoulder offset| + the other joint offsets + the ee_link offset.
        let norm = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let r = norm([0.1, -0.2, 0.59]) + 0.136 + norm([0.0, -0.12, 0.425]) + 0.392 + 0.093 + 0.095 + 0.082;
        assert!((s.channels[18].max - r).abs() < 1e-12, "reach {} vs {r}", s.channels[18].max);
        assert_eq!(s.channels[20].name, "ee_z");
    }

    #[test]
    fn a_joint_without_a_velocity_or_effort_limit_falls_back_to_the_config_bounds() {
        let m = test_arm("double_pendulum_free", None);
        let fallback = ArmScalingConfig::default();
        let s = scaling(&m, &fallback);
        // joint1 is continuous without <limit>; joint2 gives velocity 10 and effort 30.
        let v = fallback.velocity_bound();
        assert_eq!((s.channels[2].max, s.channels[3].max), (v, v));
        assert_eq!((s.channels[4].max, s.channels[5].max), (fallback.torque_bound, 30.0));
    }

    #[test]
    fn widening_keeps_ranges_that_hold_the_data_and_stretches_the_others() {
        let m = test_arm("double_pendulum_free", None);
        let mut s = scaling(&m, &ArmScalingConfig::default());
        let before = s.clone();
        let mut values = vec![0.0; 2 * 9];
        values[9] = 4.0; // second row, q1 past π
        widen_to(&mut s, &[crate::dataset::Sequence { values, steps: 2 }]);
        assert_eq!((s.channels[0].min, s.channels[0].max), (-PI, 4.0));
        assert_eq!(s.channels[1..], before.channels[1..]);
    }

    #[test]
    fn derived_gains_are_critically_damped_at_the_bandwidth() {
        let g = pd_gains(&test_arm("six_axis_tool", None)).unwrap();
        for (p, d) in g.p.iter().zip(&g.d) {
            assert!(*p > 0.0);
            let m = p / (PD_BANDWIDTH * PD_BANDWIDTH);
            assert!((d - 2.0 * PD_BANDWIDTH * m).abs() < 1e-9 * d);
        }
    }

    #[test]
    fn unlimited_joints_babble_in_minus_pi_to_pi() {
        let m = test_arm("double_pendulum_free", None);
        assert_eq!(babbling_ranges(&m), (vec![-PI; 2], vec![PI; 2]));
        let g = test_arm("gripper_arm", Some("hand"));
        assert_eq!(babbling_ranges(&g).1[3], -0.07, "joint4's own limit is kept");
    }
}
