//! Coulomb joint friction (thesis §2.3.1, c = 10 N m on joints 1–4): a joint holds exactly while
//! the load on it stays below c, slips when the load exceeds c (with acceleration (τ − c)/I for a
//! single joint), and a loaded arm at rest does not chatter. Joint limits stop a joint.

use babble_sim::{ArmModel, Control, Disturbance, JointPassive, SimParams, Simulator};

/// A single revolute joint, no gravity torque (vertical axis), inertia 0.5 kg m² about it.
const ONE_JOINT: &str = r#"<robot name="one">
  <link name="base"/>
  <link name="rotor"><inertial><mass value="1"/><inertia ixx="0.5" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="rotor"/><axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="1000" velocity="1"/><dynamics damping="0" friction="10"/></joint>
</robot>"#;

fn one_joint(torque: f64) -> Simulator {
    let model = ArmModel::from_urdf_str(ONE_JOINT).unwrap();
    let mut sim = Simulator::new(model, None, SimParams::default()).unwrap();
    sim.set_control(Control::Torque { tau: vec![torque] }).unwrap();
    sim
}

#[test]
fn a_joint_holds_exactly_below_c() {
    let mut sim = one_joint(9.99);
    sim.step_for(2.0).unwrap();
    assert_eq!(sim.q()[0], 0.0);
    assert_eq!(sim.qd()[0], 0.0);
}

#[test]
fn a_joint_slips_above_c_with_acceleration_tau_minus_c_over_inertia() {
    let mut sim = one_joint(12.0);
    sim.step_for(1.0).unwrap();
    // v(1 s) = (τ − c)/I · t = (12 − 10)/0.5 · 1 = 4 rad/s (exact for the stepper: constant force).
    assert!((sim.qd()[0] - 4.0).abs() < 1e-9, "v = {}", sim.qd()[0]);
}

#[test]
fn a_sliding_joint_stops_and_stays_stopped_without_load() {
    let mut sim = one_joint(0.0);
    sim.set_state(&[0.0], &[1.0]).unwrap();
    // Deceleration c/I = 20 rad/s² stops 1 rad/s in 0.05 s.
    sim.step_for(0.049).unwrap();
    assert!(sim.qd()[0] > 0.0);
    sim.step_for(0.002).unwrap();
    assert_eq!(sim.qd()[0], 0.0);
    let q_stop = sim.q()[0];
    sim.step_for(1.0).unwrap();
    assert_eq!(sim.q()[0], q_stop, "no creep or chatter at rest");
}

#[test]
fn actoroid_elbow_holds_under_a_load_below_c_and_slips_above() {
    for (load, moves) in [(9.5, false), (10.5, true)] {
        let model = ArmModel::actoroid().unwrap();
        let mut sim = Simulator::new(model, None, SimParams::default()).unwrap();
        let q0 = [0.0, 0.0, 0.0, 0.8, 0.0, 0.0, 0.0];
        sim.set_state(&q0, &[0.0; 7]).unwrap();
        // Net static load on the elbow = disturbance − g₄(q); choose the disturbance so it is `load`.
        let mut d = Disturbance { joint_torque: vec![0.0; 7], ..Disturbance::default() };
        d.joint_torque[3] = load + gravity_on_elbow(&q0);
        sim.set_disturbance(d).unwrap();
        sim.step_for(0.5).unwrap();
        let elbow_moved = (sim.q()[3] - q0[3]).abs() > 1e-6;
        assert_eq!(elbow_moved, moves, "load {load} N m: elbow moved {}", sim.q()[3] - q0[3]);
    }
}

/// Gravity torque on the elbow of the hanging arm with the forearm raised 0.8 rad.
fn gravity_on_elbow(q: &[f64; 7]) -> f64 {
    let model = ArmModel::actoroid().unwrap();
    let mut data = babble_sim::ArmData::new(&model);
    babble_sim::dynamics::bias_forces(&model, &mut data, q, &[0.0; 7]).unwrap()[3]
}

#[test]
fn a_loaded_arm_at_rest_does_not_chatter() {
    // A pose where gravity loads every joint, each below its c (checked), so the arm stays put.
    let model = ArmModel::actoroid().unwrap();
    let q0 = [0.2, 0.1, 0.1, 0.3, 0.0, 0.0, 0.0];
    let mut data = babble_sim::ArmData::new(&model);
    let g = babble_sim::dynamics::bias_forces(&model, &mut data, &q0, &[0.0; 7]).unwrap().clone();
    assert!(g[0].abs() > 1.0 && g[3].abs() > 1.0, "loaded: {g}");
    assert!(g.iter().zip(model.joints()).all(|(g, j)| g.abs() < j.passive.friction), "{g}");
    let mut sim = Simulator::new(model, None, SimParams::default()).unwrap();
    sim.set_state(&q0, &[0.0; 7]).unwrap();
    sim.step_for(3.0).unwrap();
    // Chatter would show velocities of order h c / I = 1e-2 rad/s; round-off of the coupled
    // friction rows is ~1e-19.
    assert!(sim.qd().iter().all(|v| v.abs() < 1e-12), "{:?}", sim.qd());
    assert!(sim.q().iter().zip(q0).all(|(q, q0)| (q - q0).abs() < 1e-12), "{:?}", sim.q());
}

#[test]
fn a_joint_limit_stops_the_joint_without_crossing() {
    let model = ArmModel::from_urdf_str(ONE_JOINT).unwrap().with_limits(0, -0.2, 0.3).unwrap();
    let model = model.with_passive(0, JointPassive::NONE).unwrap();
    let mut sim = Simulator::new(model, None, SimParams::default()).unwrap();
    sim.set_control(Control::Torque { tau: vec![5.0] }).unwrap();
    let mut max_q: f64 = 0.0;
    for _ in 0..1000 {
        sim.step().unwrap();
        max_q = max_q.max(sim.q()[0]);
    }
    assert!(max_q <= 0.3 + 1e-12, "crossed the limit: {max_q}");
    assert!((sim.q()[0] - 0.3).abs() < 1e-9 && sim.qd()[0].abs() < 1e-9);
}
