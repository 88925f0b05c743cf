//! The shipped URDF is thesis Table 2.1 read in the modified (Craig) DH convention: its forward
//! kinematics equal the DH table's at random poses; only that reading gives a straight arm at
//! q = 0 that the elbow's 0–145° range flexes; limits, masses and passive terms are Tables 2.1/2.2
//! and §2.3.1.

use babble_sim::dh::{
    ACTOROID_DH, ACTOROID_JOINTS, ACTOROID_RANGE_DEG, actoroid_base, fk_modified, fk_standard,
    frame_origins_modified,
};
use babble_sim::{ArmData, ArmModel, kinematics};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn shoulder_to_wrist(q: &[f64], standard: bool) -> f64 {
    let base = actoroid_base();
    let shoulder = fk_modified(&ACTOROID_DH[..1], &base, &q[..1]).1;
    let wrist =
        if standard { fk_standard(&ACTOROID_DH, &base, q).1 } else { fk_modified(&ACTOROID_DH, &base, q).1 };
    let shoulder_std = fk_standard(&ACTOROID_DH[..1], &base, &q[..1]).1;
    (wrist - if standard { shoulder_std } else { shoulder }).norm()
}

#[test]
fn urdf_fk_equals_modified_dh_fk_at_random_poses() {
    let model = ArmModel::actoroid().unwrap();
    let mut data = ArmData::new(&model);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..200 {
        let q: Vec<f64> = ACTOROID_RANGE_DEG
            .iter()
            .map(|(lo, hi)| rng.random_range(lo.to_radians()..hi.to_radians()))
            .collect();
        kinematics::forward_kinematics(&model, &mut data, &q).unwrap();
        let (rot, pos) = kinematics::frame_pose(&model, &data, model.frame_index("ee_link").unwrap());
        let (rot_dh, pos_dh) = fk_modified(&ACTOROID_DH, &actoroid_base(), &q);
        assert!((pos - pos_dh).norm() < 1e-12, "{pos} vs {pos_dh}");
        assert!((rot - rot_dh).norm() < 1e-12);
    }
}

#[test]
fn modified_reading_is_straight_at_zero_and_the_elbow_flexes_it() {
    let mut q = [0.0; 7];
    // Table 2.1: 0.273 m upper arm, 0.240 m forearm, 9 mm elbow offset -> sqrt(0.513² + 0.009²).
    let straight = (0.513f64.powi(2) + 0.009f64.powi(2)).sqrt();
    assert!((shoulder_to_wrist(&q, false) - straight).abs() < 1e-12);
    q[3] = 145f64.to_radians();
    assert!(shoulder_to_wrist(&q, false) < 0.2, "flexed elbow brings the wrist to the shoulder");
    // The standard reading: folded at 0 (0.034 m), opened at 145° — never straight.
    assert!(shoulder_to_wrist(&[0.0; 7], true) < 0.04);
    let mut max_std = 0.0f64;
    for k in 0..=145 {
        q[3] = (k as f64).to_radians();
        max_std = max_std.max(shoulder_to_wrist(&q, true));
    }
    assert!(max_std < 0.49, "standard reading reaches at most {max_std} m < 0.513 m");
}

#[test]
fn straight_arm_hangs_down_with_the_shoulder_on_the_right() {
    let origins = frame_origins_modified(&ACTOROID_DH, &actoroid_base(), &[0.0; 7]);
    let shoulder = origins[1];
    let wrist = origins[7];
    assert!((shoulder - nalgebra::Vector3::new(0.0, -0.171, 0.0)).norm() < 1e-12);
    assert!((wrist.z + 0.513).abs() < 1e-12, "arm along -z (down), wrist at {wrist}");
    // Arm length 0.684 m (§2.3.1) = shoulder offset + upper arm + forearm.
    let length: f64 = ACTOROID_DH.iter().map(|r| r.d).sum();
    assert!((length - 0.684).abs() < 1e-12);
    // Shoulder pitch (+) raises the arm forward (+x), shoulder roll (+) abducts it to the right (-y).
    let mut q = [0.0; 7];
    q[0] = 0.5;
    assert!(fk_modified(&ACTOROID_DH, &actoroid_base(), &q).1.x > 0.2);
    let mut q = [0.0; 7];
    q[1] = 0.5;
    assert!(fk_modified(&ACTOROID_DH, &actoroid_base(), &q).1.y < -0.3);
}

#[test]
fn shipped_urdf_carries_table_2_1_limits_table_2_2_inertia_and_section_2_3_1_passive_terms() {
    let model = ArmModel::actoroid().unwrap();
    assert_eq!(model.dof(), 7);
    for (i, j) in model.joints().iter().enumerate() {
        assert_eq!(j.name, ACTOROID_JOINTS[i]);
        let (lo, hi) = ACTOROID_RANGE_DEG[i];
        assert!((j.lower - lo.to_radians()).abs() < 1e-15 && (j.upper - hi.to_radians()).abs() < 1e-15);
        let (d, c) = if i < 4 { (10.0, 10.0) } else { (50.0, 50.0) };
        assert_eq!((j.passive.stiffness, j.passive.damping, j.passive.friction), (0.2, d, c));
        let inertia = model.inertia(i);
        assert_eq!(inertia.mass, 1.0);
        assert!(
            inertia.com().norm() == 0.0 && (inertia.i_com() - nalgebra::Matrix3::identity()).norm() < 1e-15
        );
    }
}
