//! What one closed-loop check of a full-size fine-tuning costs (generation of the whole sequence
//! and its offline run on the arm, `taskbody::execute_generated`) for the crank and the door
//! under both joint-model readings, from direct learning's start of seed 0 (an untrained
//! network: its generated motion is not the task's, but the run has the task's length). The
//! door's checks come every 250 iterations, the crank's every 1000, so the door's are the ones
//! an estimate has to count (`taskbody::door_check_seconds`).
//!
//! `cargo run --release -p babble-lab --example check_cost_probe -- [REPEATS]` (default 5).

use std::time::Instant;

use babble_lab::stats::median;
use babble_lab::taskbody::{Sizes, TaskKind, execute_generated};
use babble_lab::tasks::demonstration;
use babble_lab::training::fresh_model;
use babble_sim::JointModel;

fn main() -> babble_lab::Result<()> {
    let repeats: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(5);
    for joint_model in [JointModel::PassiveRich, JointModel::Literal] {
        for kind in TaskKind::ALL {
            let sizes = Sizes { joint_model, ..Sizes::full() };
            let (task, demo) = (sizes.task(kind), sizes.demo());
            let teaching = demonstration(&task, &demo)?;
            let start = fresh_model(&teaching, &sizes.tuning(0))?;
            let seconds: Vec<f64> = (0..repeats)
                .map(|_| {
                    let t = Instant::now();
                    execute_generated(&task, &demo, &start, &teaching).map(|_| t.elapsed().as_secs_f64())
                })
                .collect::<babble_lab::Result<_>>()?;
            println!(
                "{} {}: one check median {:.3} s ({} runs, {:.3}-{:.3} s)",
                joint_model.name(),
                kind.name(),
                median(&seconds),
                repeats,
                seconds.iter().cloned().fold(f64::INFINITY, f64::min),
                seconds.iter().cloned().fold(0.0, f64::max)
            );
        }
    }
    Ok(())
}
