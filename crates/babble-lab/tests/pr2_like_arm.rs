//! The PR2-like arm (`assets/pr2_like_right_arm.urdf`, stand-in for the PR2 of §2.4.1) loads
//! with the PR2's joint order and link lengths, and its counterbalance cancels gravity on
//! shoulder lift, upper-arm roll and elbow flex exactly at the distal zero posture and is the
//! gradient of a potential (conservative) elsewhere; as the simulator's passive-torque hook it
//! moves the arm exactly as its torque applied by hand before every step did.

use std::sync::Arc;

use babble_lab::tasks::pr2::{JOINT_NAMES, pr2_counterbalance, pr2_like_arm};
use babble_sim::dynamics::{bias_forces, potential_energy};
use babble_sim::kinematics::{ee_position_at, forward_kinematics};
use babble_sim::{ArmData, ArmModel, Control, Disturbance, PassiveTorque, SimParams, Simulator};

#[test]
fn pr2_like_arm_has_the_pr2_joint_order_and_link_lengths() {
    let model = pr2_like_arm().unwrap();
    let names: Vec<&str> = model.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, JOINT_NAMES);
    let mut data = ArmData::new(&model);
    // Straight arm at q = 0 points along +x from the shoulder at y = −0.188 m:
    // 0.100 (pan → lift) + 0.400 (upper arm) + 0.321 (forearm) + 0.180 (tool) = 1.001 m.
    let ee = ee_position_at(&model, &mut data, &[0.0; 7]).unwrap();
    assert!((ee.x - 1.001).abs() < 1e-12 && (ee.y + 0.188).abs() < 1e-12 && ee.z.abs() < 1e-12, "{ee:?}");
    // Elbow flex at −90° folds the forearm up (about +y): tool point 0.501 m above the elbow.
    let ee = ee_position_at(&model, &mut data, &[0.0, 0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0])
        .unwrap();
    assert!((ee.x - 0.5).abs() < 1e-12 && (ee.z - 0.501).abs() < 1e-12, "{ee:?}");
}

#[test]
fn every_pr2_like_joint_range_is_finite_for_the_fixed_scaling() {
    let (lo, hi) = pr2_like_arm().unwrap().limits();
    assert!(lo.iter().zip(&hi).all(|(l, h)| l.is_finite() && h.is_finite() && l < h));
}

fn gravity(model: &ArmModel, q: &[f64]) -> Vec<f64> {
    let mut data = ArmData::new(model);
    bias_forces(model, &mut data, q, &[0.0; 7]).unwrap().iter().copied().collect()
}

#[test]
fn counterbalance_cancels_gravity_on_its_three_joints_at_the_distal_zero_posture() {
    let model = pr2_like_arm().unwrap();
    let q = [-0.4, 0.6, -0.7, -1.1, 0.0, 0.0, 0.0];
    let mut data = ArmData::new(&model);
    let mut tau = [0.0; 7];
    pr2_counterbalance().torque(&model, &mut data, &q, &[0.0; 7], &mut tau).unwrap();
    let g = gravity(&model, &q);
    for j in [1, 2, 3] {
        assert!((tau[j] - g[j]).abs() < 1e-12, "joint {j}: {} vs {}", tau[j], g[j]);
        assert!(g[j].abs() > 0.01 || j == 2, "gravity on joint {j} is not trivial: {}", g[j]);
    }
    for j in [0, 4, 5, 6] {
        assert_eq!(tau[j], 0.0);
    }
}

#[test]
fn counterbalance_torque_is_minus_the_gradient_of_its_potential() {
    // V(q) = −U_g(q₁..q₄, 0, 0, 0); central differences of V against the torque (module docs).
    let model = pr2_like_arm().unwrap();
    let mut data = ArmData::new(&model);
    let potential = |q: &[f64], data: &mut ArmData| {
        let mut r = q.to_vec();
        r[4..].iter_mut().for_each(|v| *v = 0.0);
        forward_kinematics(&model, data, &r).unwrap();
        -potential_energy(&model, data)
    };
    let q = [-0.3, 0.4, -0.5, -1.3, 0.8, -0.6, 0.4];
    let mut tau = [0.0; 7];
    pr2_counterbalance().torque(&model, &mut data, &q, &[0.0; 7], &mut tau).unwrap();
    let h = 1e-6;
    for j in 0..7 {
        let (mut p, mut m) = (q, q);
        p[j] += h;
        m[j] -= h;
        let grad = (potential(&p, &mut data) - potential(&m, &mut data)) / (2.0 * h);
        assert!((tau[j] + grad).abs() < 1e-6, "joint {j}: torque {} vs −∂V {}", tau[j], -grad);
    }
}

#[test]
fn the_counterbalance_hook_moves_the_arm_as_its_torque_applied_before_each_step() {
    // The loop the lab ran before the hook existed: evaluate the torque at the step's start
    // state, set it as the disturbance, step. The hook must give the same trajectory, bit for bit.
    let model = pr2_like_arm().unwrap();
    let start = [-0.3, 0.4, -0.5, -1.3, 0.8, -0.6, 0.4];
    let new_sim = || {
        let mut sim = Simulator::new(model.clone(), None, SimParams::default()).unwrap();
        sim.set_state(&start, &[0.0; 7]).unwrap();
        sim.set_control(Control::Passive).unwrap();
        sim
    };
    let (mut by_hand, mut hooked) = (new_sim(), new_sim());
    hooked.set_passive_torque(Some(Arc::new(pr2_counterbalance())));
    let (mut data, mut tau) = (ArmData::new(&model), vec![0.0; 7]);
    for _ in 0..500 {
        let q = by_hand.q().to_vec();
        pr2_counterbalance().torque(&model, &mut data, &q, &[0.0; 7], &mut tau).unwrap();
        by_hand.set_disturbance(Disturbance { joint_torque: tau.clone(), ..Disturbance::default() }).unwrap();
        by_hand.step().unwrap();
        hooked.step().unwrap();
    }
    assert_eq!((by_hand.q(), by_hand.qd()), (hooked.q(), hooked.qd()));
    let moved: f64 = hooked.q().iter().zip(&start).map(|(a, b)| (a - b).abs()).sum();
    assert!(moved > 1e-3, "the arm moves passively under the remaining gravity: {moved}");
}
