//! Energy of the passive ACTOROID arm without friction, damping, stiffness and limits is
//! conserved: within 1e-6 (relative) over 10 s with the fine-step RK4 reference integrator, and the
//! simulator's first-order stepper converges to conservation (error halves with the step).
//! Relative to the energy available for motion, E(0) − U(hanging arm at q = 0), the lowest
//! potential energy of the arm.

use babble_sim::{ArmData, ArmModel, Control, SimParams, Simulator, dynamics, kinematics};

fn free_arm() -> ArmModel {
    let mut m = ArmModel::actoroid().unwrap().without_passive();
    for i in 0..m.dof() {
        m = m.with_limits(i, f64::NEG_INFINITY, f64::INFINITY).unwrap();
    }
    m
}

const Q0: [f64; 7] = [1.2, 0.6, -0.4, 1.0, 0.3, -0.5, 0.2];
const V0: [f64; 7] = [0.8, -0.5, 1.0, -0.7, 1.5, 0.6, -1.2];

fn energy_scale(model: &ArmModel, data: &mut ArmData, e0: f64) -> f64 {
    kinematics::forward_kinematics(model, data, &[0.0; 7]).unwrap();
    e0 - dynamics::potential_energy(model, data)
}

#[test]
fn rk4_conserves_energy_of_the_free_passive_arm_over_10_s() {
    let model = free_arm();
    let mut data = ArmData::new(&model);
    let (mut q, mut v) = (Q0.to_vec(), V0.to_vec());
    let e0 = dynamics::mechanical_energy(&model, &mut data, &q, &v).unwrap();
    let scale = energy_scale(&model, &mut data, e0);
    let h = 1e-4;
    let mut worst: f64 = 0.0;
    for k in 1..=100_000 {
        dynamics::rk4_step(&model, &mut data, &mut q, &mut v, &[0.0; 7], h).unwrap();
        if k % 100 == 0 {
            let e = dynamics::mechanical_energy(&model, &mut data, &q, &v).unwrap();
            worst = worst.max((e - e0).abs() / scale);
        }
    }
    assert!(worst < 1e-6, "relative energy error {worst:e}");
}

fn stepper_energy_error(h: f64) -> f64 {
    let model = free_arm();
    let mut sim = Simulator::new(model, None, SimParams { dt: h, ..SimParams::default() }).unwrap();
    sim.set_state(&Q0, &V0).unwrap();
    sim.set_control(Control::Passive).unwrap();
    let e0 = sim.arm_energy();
    let mut data = ArmData::new(sim.model());
    let scale = energy_scale(sim.model(), &mut data, e0);
    let mut worst: f64 = 0.0;
    let steps = (2.0 / h).round() as usize;
    for _ in 0..steps {
        sim.step().unwrap();
        worst = worst.max((sim.arm_energy() - e0).abs() / scale);
    }
    worst
}

#[test]
fn stepper_energy_error_is_first_order_in_the_step() {
    let e1 = stepper_energy_error(1e-3);
    let e2 = stepper_energy_error(5e-4);
    let ratio = e1 / e2;
    assert!((1.6..2.5).contains(&ratio), "errors {e1:e} (1 ms), {e2:e} (0.5 ms): ratio {ratio}");
}
