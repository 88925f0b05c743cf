//! Rigid-body dynamics of babble-sim equal Pinocchio's: mass matrix (CRBA), bias forces
//! RNEA(q, q̇, 0), forward dynamics (ABA) and end-effector position/Jacobian, norm-wise relative
//! error below 1e-9, for 60 random states of the shipped ACTOROID arm and of a mixed test arm
//! (prismatic joint, merged fixed link, offset/rotated inertias). Expected values:
//! `tools/pinocchio_golden.py` (Pinocchio 4.1.0), stored in `tests/golden/*.csv`.
//!
//! The same for babble's own test arms shaped like the URDFs people have
//! (`tests/urdf/`, golden files by the same script, Pinocchio's `buildReducedModel` for the held
//! joints): a six-axis arm with fixed base, sensor and tool frames (UR5-like), a four-joint arm to
//! its `hand` with two prismatic fingers held at 0 (Panda-like), and a double pendulum whose
//! joints have no range (one continuous). The real example-robot-data arms (UR5, Panda, Z1, the
//! double pendulum) are checked against Pinocchio from Python (`python/tests/test_urdf.py`).

use babble_sim::urdf::UrdfOptions;
use babble_sim::{ArmData, ArmModel, dynamics, kinematics};

const TOL: f64 = 1e-9;

struct Row {
    q: Vec<f64>,
    qd: Vec<f64>,
    tau: Vec<f64>,
    mass: Vec<f64>,
    bias: Vec<f64>,
    qdd: Vec<f64>,
    ee: Vec<f64>,
    jac: Vec<f64>,
}

fn read_golden(text: &str, n: usize) -> Vec<Row> {
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|s| s.parse().expect("golden CSV holds numbers")).collect();
            assert_eq!(v.len(), 3 * n + n * n + 2 * n + 3 + 6 * n);
            let mut it = v.into_iter();
            let mut take = |k: usize| -> Vec<f64> { it.by_ref().take(k).collect() };
            Row {
                q: take(n),
                qd: take(n),
                tau: take(n),
                mass: take(n * n),
                bias: take(n),
                qdd: take(n),
                ee: take(3),
                jac: take(6 * n),
            }
        })
        .collect()
}

/// Norm-wise relative error ‖got − want‖∞ / ‖want‖∞.
fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let diff = got.iter().zip(want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let scale = want.iter().map(|b| b.abs()).fold(0.0, f64::max);
    diff / scale
}

fn check_against_golden(model: &ArmModel, csv: &str) -> [f64; 5] {
    let n = model.dof();
    let rows = read_golden(csv, n);
    assert!(rows.len() >= 50, "need >= 50 golden states, found {}", rows.len());
    let mut data = ArmData::new(model);
    let mut worst = [0.0f64; 5];
    for (k, r) in rows.iter().enumerate() {
        let mass: Vec<f64> =
            dynamics::crba(model, &mut data, &r.q).unwrap().transpose().iter().copied().collect();
        let bias = dynamics::bias_forces(model, &mut data, &r.q, &r.qd).unwrap().as_slice().to_vec();
        let qdd =
            dynamics::forward_dynamics(model, &mut data, &r.q, &r.qd, &r.tau).unwrap().as_slice().to_vec();
        let ee = kinematics::ee_position_at(model, &mut data, &r.q).unwrap();
        let jac: Vec<f64> = kinematics::ee_jacobian(model, &mut data).transpose().iter().copied().collect();
        let errs = [
            rel_err(&mass, &r.mass),
            rel_err(&bias, &r.bias),
            rel_err(&qdd, &r.qdd),
            rel_err(ee.as_slice(), &r.ee),
            rel_err(&jac, &r.jac),
        ];
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
        assert!(errs.iter().all(|e| *e < TOL), "state {k}: relative errors [M, bias, qdd, ee, J] = {errs:?}");
    }
    assert!(worst.iter().all(|e| *e < TOL), "{worst:?}");
    eprintln!(
        "{}: worst relative errors [M, bias, qdd, ee, J] = {:?}",
        model.name,
        worst.map(|e| format!("{e:.1e}"))
    );
    worst
}

/// A test arm from `tests/urdf/`.
fn test_arm(name: &str, ee: Option<&str>) -> ArmModel {
    let path = format!("{}/tests/urdf/{name}.urdf", env!("CARGO_MANIFEST_DIR"));
    ArmModel::from_urdf_file_with(&path, &UrdfOptions::with_ee(ee)).unwrap().without_passive()
}

#[test]
fn six_axis_arm_with_fixed_base_sensor_and_tool_frames_matches_pinocchio() {
    let model = test_arm("six_axis_tool", None);
    assert_eq!((model.dof(), model.ee_frame().name.as_str()), (6, "ee_link"));
    assert!(model.frame_index("tool0").is_some() && model.frame_index("base_sensor").is_some());
    check_against_golden(&model, include_str!("golden/six_axis_tool_pinocchio.csv"));
}

#[test]
fn gripper_arm_to_its_hand_with_the_fingers_held_matches_pinocchio() {
    let model = test_arm("gripper_arm", Some("hand"));
    assert_eq!(model.dof(), 4);
    assert!(model.frame_index("leftfinger").is_some(), "held links stay frames");
    check_against_golden(&model, include_str!("golden/gripper_arm_pinocchio.csv"));
}

#[test]
fn double_pendulum_with_continuous_and_rangeless_joints_matches_pinocchio() {
    let model = test_arm("double_pendulum_free", None);
    assert_eq!(model.limits(), (vec![f64::NEG_INFINITY; 2], vec![f64::INFINITY; 2]));
    check_against_golden(&model, include_str!("golden/double_pendulum_free_pinocchio.csv"));
}

#[test]
fn actoroid_dynamics_match_pinocchio() {
    let model = ArmModel::actoroid().unwrap();
    check_against_golden(&model, include_str!("golden/actoroid_pinocchio.csv"));
}

#[test]
fn mixed_arm_with_prismatic_and_fixed_links_matches_pinocchio() {
    let model = ArmModel::from_urdf_str(include_str!("golden/mixed_arm.urdf")).unwrap();
    assert_eq!(model.dof(), 5);
    check_against_golden(&model, include_str!("golden/mixed_arm_pinocchio.csv"));
}

#[test]
fn rnea_inverts_forward_dynamics() {
    // rnea(q, q̇, aba(q, q̇, τ)) == τ (Pinocchio's own unit-test identity).
    let model = ArmModel::actoroid().unwrap();
    let mut data = ArmData::new(&model);
    let (q, qd, tau) = (
        [0.3, 0.2, -0.4, 1.0, 0.1, -0.3, -0.2],
        [0.5, -1.0, 0.3, 0.8, -0.2, 0.4, 1.1],
        [3.0, -2.0, 1.0, 0.5, -0.7, 0.2, 0.9],
    );
    let qdd = dynamics::forward_dynamics(&model, &mut data, &q, &qd, &tau).unwrap().as_slice().to_vec();
    let back = dynamics::rnea(&model, &mut data, &q, &qd, &qdd).unwrap();
    for (a, b) in back.iter().zip(tau) {
        assert!((a - b).abs() < 1e-11, "{a} vs {b}");
    }
}
