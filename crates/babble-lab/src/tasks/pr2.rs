//! The PR2-like right arm of the drawer task (thesis §2.4.1), which stands in for the PR2
//! hardware babble does not have: the model `assets/pr2_like_right_arm.urdf` and its passive
//! gravity counterbalance on shoulder lift, upper-arm roll and elbow flex.
//!
//! **Counterbalance.** The PR2's spring counterbalance is designed to carry the arm's weight;
//! babble models the ideal such mechanism as a spring with potential
//!
//! `V(q₁..q₄) = −U_g(q₁, q₂, q₃, q₄, 0, 0, 0)`,
//!
//! the negative of the arm's gravitational potential with the distal joints (forearm roll,
//! wrist flex, wrist roll) at their zero posture. Its joint torque is `τ_cb,j = −∂V/∂q_j =
//! g_j(q₁..q₄, 0, 0, 0)` (the gravity torque from RNEA at zero velocity and acceleration, eq. of
//! motion `M q̈ + b = τ`) for j ∈ {shoulder lift, upper-arm roll, elbow flex}, and 0 on the other
//! joints. Because the shoulder-pan axis is vertical, U_g does not depend on q₁, so the torque
//! is the exact gradient of V: the counterbalance is conservative (it stores and returns energy,
//! like a spring) and, with the distal joints at zero, cancels gravity on those three joints
//! exactly. It is *not* an actuator: it is applied as an external torque and the recorded
//! torque channels do not contain it (as on the PR2, whose joint torque readings are the
//! motors'). The spring itself is babble-sim's [`GravityCounterbalance`], a passive-torque hook
//! of the simulator.

use babble_sim::{ArmModel, GravityCounterbalance};

use crate::arm_channels::ArmScalingConfig;
use crate::error::Result;

/// The shipped PR2-like arm (`assets/pr2_like_right_arm.urdf`).
pub(crate) const PR2_LIKE_URDF: &str = include_str!("../../../../assets/pr2_like_right_arm.urdf");

/// Joint names in order (the PR2's right arm).
pub const JOINT_NAMES: [&str; 7] = [
    "r_shoulder_pan_joint",
    "r_shoulder_lift_joint",
    "r_upper_arm_roll_joint",
    "r_elbow_flex_joint",
    "r_forearm_roll_joint",
    "r_wrist_flex_joint",
    "r_wrist_roll_joint",
];

/// A reaching posture of the PR2-like arm (rad): shoulder lifted 0.3 rad, elbow flexed
/// −1.2 rad, wrist flexed −0.4 rad; the IK starting guess for the drawer.
pub(crate) const PR2_REACH_POSTURE: [f64; 7] = [-0.3, 0.3, 0.0, -1.2, 0.0, -0.4, 0.0];

/// The PR2-like arm model.
pub fn pr2_like_arm() -> Result<ArmModel> {
    Ok(ArmModel::from_urdf_str(PR2_LIKE_URDF)?)
}

/// Fixed channel ranges for the PR2-like arm: the torque bound is its largest effort limit
/// (30 N m) and the workspace box holds its ≈1.0 m reach around the shoulder (babble's choice;
/// the thesis gives no ranges).
pub(crate) fn pr2_scaling() -> ArmScalingConfig {
    ArmScalingConfig {
        velocity_bound: Some(12.0),
        torque_bound: 30.0,
        workspace_min: [-1.2, -1.2, -1.2],
        workspace_max: [1.2, 1.2, 1.2],
    }
}

/// The PR2's counterbalance (module docs): shoulder lift, upper-arm roll and elbow flex (joints
/// 1, 2, 3), the distal joints 4-6 at zero in the spring's potential; the simulator's
/// passive-torque hook ([`babble_sim::hooks`]).
pub fn pr2_counterbalance() -> GravityCounterbalance {
    GravityCounterbalance { joints: vec![1, 2, 3], distal: vec![4, 5, 6] }
}
