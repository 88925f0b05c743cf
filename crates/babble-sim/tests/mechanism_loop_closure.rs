//! The hand stays on the handle: the ball-constraint violation |p_ee(q) − h(s)| stays below
//! 1e-6 m over 60 s, for the crank driven at constant angular velocity with the arm passive
//! (§2.3.3 step 1: 10 turns in 48.95 s) and for a free crank turned by the arm under a torque
//! disturbance; the default placements are reachable; the same episode twice is bit-identical.

use babble_sim::ik::ACTOROID_REACH_POSTURE;
use babble_sim::mechanisms::{CrankParams, DoorParams, DrawerParams, MechanismConfig};
use babble_sim::{ArmModel, Control, Disturbance, SimParams, Simulator, Trajectory};

fn crank_sim() -> Simulator {
    let crank = MechanismConfig::Crank(CrankParams::default()).build().unwrap();
    let mut sim = Simulator::new(ArmModel::actoroid().unwrap(), Some(crank), SimParams::default()).unwrap();
    sim.attach(0.0, &ACTOROID_REACH_POSTURE).unwrap();
    sim
}

fn max_violation(sim: &mut Simulator, seconds: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for _ in 0..(seconds / sim.params().dt).round() as usize {
        sim.step().unwrap();
        worst = worst.max(sim.constraint_violation());
    }
    worst
}

#[test]
fn driven_crank_keeps_the_hand_on_the_handle_for_60_s() {
    let mut sim = crank_sim();
    let omega = 2.0 * std::f64::consts::PI / 4.895; // 10 turns in 48.95 s (§2.3.3)
    sim.set_drive(Some(Trajectory::ConstantVelocity { start: 0.0, velocity: omega })).unwrap();
    let worst = max_violation(&mut sim, 60.0);
    assert!(worst < 1e-6, "violation {worst:e} m");
    let turns = sim.mechanism_state().unwrap().0 / (2.0 * std::f64::consts::PI);
    assert!((turns - 60.0 / 4.895).abs() < 1e-9, "{turns} turns");
}

#[test]
fn free_crank_turned_by_the_arm_keeps_the_loop_closed_for_60_s() {
    let mut sim = crank_sim();
    // Passive arm pushed along the handle tangent (−y at s = 0) for 2 s, then left alone.
    sim.set_disturbance(Disturbance { ee_force: [0.0, -150.0, 0.0], ..Disturbance::default() }).unwrap();
    let mut worst = max_violation(&mut sim, 2.0);
    sim.set_disturbance(Disturbance::default()).unwrap();
    worst = worst.max(max_violation(&mut sim, 58.0));
    assert!(worst < 1e-6, "violation {worst:e} m");
    let (s, _) = sim.mechanism_state().unwrap();
    assert!(s.abs() > 0.1, "the crank turned: s = {s}");
}

#[test]
fn default_mechanism_paths_are_reachable_within_the_joint_limits() {
    let cases: [(MechanismConfig, f64, usize); 3] = [
        (MechanismConfig::Crank(CrankParams::default()), 2.0 * std::f64::consts::PI, 72),
        // Door: only about 80° of the 0–145° arc is reachable (see mechanisms::door).
        (MechanismConfig::Door(DoorParams::default()), 80f64.to_radians(), 40),
        (MechanismConfig::Drawer(DrawerParams::default()), 0.52, 52),
    ];
    for (cfg, span, n) in cases {
        let mech = cfg.build().unwrap();
        let mut sim =
            Simulator::new(ArmModel::actoroid().unwrap(), Some(mech), SimParams::default()).unwrap();
        let mut q = ACTOROID_REACH_POSTURE.to_vec();
        for k in 0..=n {
            let s = span * k as f64 / n as f64;
            sim.attach(s, &q).unwrap_or_else(|e| panic!("{:?} at s = {s}: {e}", mech.kind));
            q = sim.q().to_vec();
        }
    }
}

fn crank_episode() -> (Vec<f64>, Vec<f64>) {
    let mut sim = crank_sim();
    sim.set_drive(Some(Trajectory::ConstantVelocity { start: 0.0, velocity: 1.0 })).unwrap();
    sim.step_for(2.0).unwrap();
    sim.set_drive(None).unwrap();
    let q = sim.q().to_vec();
    sim.set_control(Control::Pd { target: q, target_velocity: vec![] }).unwrap();
    sim.step_for(1.0).unwrap();
    (sim.q().to_vec(), sim.qd().to_vec())
}

#[test]
fn the_same_episode_twice_is_bit_identical() {
    let (a, b) = (crank_episode(), crank_episode());
    assert!(a.0.iter().zip(&b.0).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(a.1.iter().zip(&b.1).all(|(x, y)| x.to_bits() == y.to_bits()));
}
