//! PD replay of the 1-turn crank teaching signal (98 samples) under growing resisting torque
//! and joint-angle noise: where the PD baseline of §2.3.4.3 starts to fail on babble's arm.
//!
//! `cargo run --release -p babble-lab --example pd_disturbance_sweep`

use babble_lab::experiments::pd_compare::replay_targets;
use babble_lab::tasks::{CrankTask, DemoParams, SensorNoise, Task, demonstration, pd_replay};

fn main() -> babble_lab::error::Result<()> {
    let demo = DemoParams::default();
    let base = CrankTask { turns: 1, steps: 98, ..CrankTask::default() };
    let teaching = demonstration(&Task::Crank(base.clone()), &demo)?;
    let targets = replay_targets(&teaching)?;
    for torque in [0.0, 2.0, 5.0, 10.0, 20.0, 40.0, 80.0] {
        let mut c = base.clone();
        c.crank.resisting_torque = torque;
        let run = pd_replay(&Task::Crank(c), &demo, &SensorNoise::default(), &targets)?;
        println!("resisting {torque:5.1} N m: {:.3} turns", run.score.progress);
    }
    for deg in [0.0, 5.0, 10.0, 20.0, 40.0] {
        let run = pd_replay(&Task::Crank(base.clone()), &demo, &SensorNoise::joints(deg, 0), &targets)?;
        println!("joint noise ±{deg:4.1} deg: {:.3} turns", run.score.progress);
    }
    Ok(())
}
