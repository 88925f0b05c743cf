//! Inner steps per second of the simulator, single-threaded: the ACTOROID arm alone (PD control,
//! friction active) and closed on the crank (free crank pushed by the passive arm). Prints the
//! median of 7 runs of 20 000 steps. Run: `cargo bench -p babble-sim --bench steps`.

use std::time::Instant;

use babble_sim::ik::ACTOROID_REACH_POSTURE;
use babble_sim::mechanisms::{CrankParams, MechanismConfig};
use babble_sim::{ArmModel, Control, Disturbance, SimParams, Simulator};

const STEPS: usize = 20_000;
const RUNS: usize = 7;

fn arm_alone() -> Simulator {
    let mut sim =
        Simulator::new(ArmModel::actoroid().expect("shipped arm"), None, SimParams::default()).expect("sim");
    sim.set_state(&ACTOROID_REACH_POSTURE, &[0.0; 7]).expect("state");
    sim.set_control(Control::Pd {
        target: vec![0.3, 0.4, -0.2, 1.2, 0.3, 0.2, -0.1],
        target_velocity: vec![],
    })
    .expect("control");
    sim
}

fn with_crank() -> Simulator {
    let crank = MechanismConfig::Crank(CrankParams::default()).build().expect("crank");
    let mut sim =
        Simulator::new(ArmModel::actoroid().expect("shipped arm"), Some(crank), SimParams::default())
            .expect("sim");
    sim.attach(0.0, &ACTOROID_REACH_POSTURE).expect("attach");
    sim.set_disturbance(Disturbance { ee_force: [0.0, -150.0, 0.0], ..Disturbance::default() })
        .expect("disturbance");
    sim
}

fn median_rate(make: fn() -> Simulator) -> f64 {
    let mut rates: Vec<f64> = (0..RUNS)
        .map(|_| {
            let mut sim = make();
            let start = Instant::now();
            for _ in 0..STEPS {
                sim.step().expect("step");
            }
            STEPS as f64 / start.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[RUNS / 2]
}

fn main() {
    println!("arm alone : {:>10.0} steps/s (median of {RUNS} x {STEPS})", median_rate(arm_alone));
    println!("with crank: {:>10.0} steps/s (median of {RUNS} x {STEPS})", median_rate(with_crank));
}
