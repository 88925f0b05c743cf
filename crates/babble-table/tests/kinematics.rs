//! Claims about the planar arm: inverse kinematics inverts forward kinematics, the joint
//! ranges of Table 2.1 are enforced, and joint scaling to [0.1, 0.9] round-trips (§3.3.3).

use babble_table::{ArmModel, ArmParams, TableError};

#[test]
fn inverse_kinematics_inverts_forward_kinematics() {
    let arm = ArmModel::new(&ArmParams::default());
    for q in [[0.3, 1.2, 0.4], [1.5, 0.2, -0.7], [2.0, 2.3, 1.1], [-0.4, 1.0, 0.0]] {
        let tip = arm.fingertip(q);
        let heading = q.iter().sum::<f64>();
        let back = arm.inverse(tip, heading).unwrap();
        for i in 0..3 {
            assert!((back[i] - q[i]).abs() < 1e-9, "{q:?} -> {back:?}");
        }
    }
}

#[test]
fn stretched_arm_reaches_table_2_1_lengths() {
    // Straight arm along +y: fingertip at 0.273 + 0.240 + 0.10 m (Table 2.1 + chosen hand).
    let arm = ArmModel::new(&ArmParams::default());
    let tip = arm.fingertip([std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
    assert!(tip[0].abs() < 1e-12 && (tip[1] - 0.613).abs() < 1e-12);
}

#[test]
fn joint_ranges_are_enforced() {
    let arm = ArmModel::new(&ArmParams::default());
    let err = arm.check_range([0.0, -0.1, 0.0]).unwrap_err();
    assert!(matches!(err, TableError::JointOutOfRange { joint: 1, .. }));
    let c = arm.clamp([3.0, 3.0, -3.0]);
    assert_eq!(c, [140f64.to_radians(), 145f64.to_radians(), -85f64.to_radians()]);
    assert!(arm.inverse([2.0, 0.0], 0.0).is_err(), "2 m is out of reach");
}

#[test]
fn scaling_maps_ranges_to_0_1_0_9_and_back() {
    let arm = ArmModel::new(&ArmParams::default());
    assert_eq!(arm.scale(arm.q_min), [0.1; 3]);
    let hi = arm.scale(arm.q_max);
    assert!(hi.iter().all(|v| (v - 0.9).abs() < 1e-12));
    let q = [0.5, 1.0, -0.2];
    let back = arm.unscale(arm.scale(q));
    assert!((0..3).all(|i| (back[i] - q[i]).abs() < 1e-12));
}
