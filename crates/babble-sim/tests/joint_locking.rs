//! Locked joints ([`Simulator::lock_joints`]) are taken out of the step: they do not move at
//! all whatever the load, the other joints move as they do when the locked ones are held by
//! narrow limits instead (the older way, which the lock replaces), and the solver needs fewer
//! sweeps because the locked joints add no rows.

use std::f64::consts::FRAC_PI_2;

use babble_sim::{ArmModel, Control, SimParams, Simulator};

/// Joints 1, 3, 5, 7 (0-based 0, 2, 4, 6) at the planar hold angles of thesis §2.5.2.1.
const HELD: [usize; 4] = [0, 2, 4, 6];
const HOLD: [f64; 4] = [FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, 0.0];
const BAND: f64 = 1e-4;

fn start_pose() -> Vec<f64> {
    let mut q = vec![0.3, 0.4, 0.0, 0.9, 0.0, -0.2, 0.0];
    for (k, &j) in HELD.iter().enumerate() {
        q[j] = HOLD[k];
    }
    q
}

fn simulator(lock: bool) -> Simulator {
    let mut model = ArmModel::actoroid().unwrap();
    for (k, &j) in HELD.iter().enumerate() {
        model = model.with_limits(j, HOLD[k] - BAND, HOLD[k] + BAND).unwrap();
    }
    let mut sim = Simulator::new(model, None, SimParams::default()).unwrap();
    sim.set_state(&start_pose(), &[0.0; 7]).unwrap();
    if lock {
        sim.lock_joints(&HELD).unwrap();
    }
    // A PD motion of the free joints that loads the held ones (gravity and the swing).
    let mut target = start_pose();
    target[1] = -0.4;
    target[3] = 1.6;
    target[5] = 0.5;
    sim.set_control(Control::Pd { target, target_velocity: vec![] }).unwrap();
    sim
}

#[test]
fn locked_joints_stay_exactly_put_and_the_free_joints_move_as_with_narrow_limits() {
    let (mut locked, mut banded) = (simulator(true), simulator(false));
    let q0 = locked.q().to_vec();
    let mut worst_free: f64 = 0.0;
    for _ in 0..1000 {
        locked.step().unwrap();
        banded.step().unwrap();
        for &j in &HELD {
            assert_eq!(locked.q()[j], q0[j], "locked joint {j} moved");
            assert_eq!(locked.qd()[j], 0.0, "locked joint {j} has a velocity");
            assert!((banded.q()[j] - HOLD[HELD.iter().position(|&h| h == j).unwrap()]).abs() <= 1.001 * BAND);
        }
        for j in [1, 3, 5] {
            worst_free = worst_free.max((locked.q()[j] - banded.q()[j]).abs());
        }
    }
    // The free joints travelled ~0.8 rad; the band lets the held ones give up to 1e-4 rad,
    // which moves the free ones by ~1e-6 rad (measured 8e-7).
    assert!((locked.q()[1] - 0.4).abs() > 0.5, "the motion happened: q2 = {}", locked.q()[1]);
    assert!(worst_free < 1e-5, "free joints differ by {worst_free:e} rad");
    let (steps, locked_sweeps) = locked.solver_work();
    let (_, banded_sweeps) = banded.solver_work();
    assert_eq!(steps, 1000);
    assert!(
        // Measured 1,638 against 6,505 (on the planar door with the ball constraint, ~6 against
        // 30-60 a step).
        3 * locked_sweeps < banded_sweeps,
        "sweeps: locked {locked_sweeps}, narrow limits {banded_sweeps}"
    );
}

#[test]
fn locking_a_joint_that_does_not_exist_is_refused() {
    let mut sim = Simulator::new(ArmModel::actoroid().unwrap(), None, SimParams::default()).unwrap();
    let e = sim.lock_joints(&[2, 7]).unwrap_err().to_string();
    assert!(e.contains("locked joint") && e.contains('7'), "{e}");
    assert!(sim.locked_joints().is_empty());
}
