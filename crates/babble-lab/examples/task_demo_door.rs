//! Measures the §2.3.3 door demonstration: per stage, the open-close cycles covering the success
//! range, the largest door angle, the active fraction, and how far the arm went past its joint
//! limits and how fast it moved (the reason for the 60° default open angle).
//!
//! `cargo run --release -p babble-lab --example task_demo_door -- [--open DEG] [W...] [-- F D]`
//! W: active width at the start of each stroke [deg]; F, D: factors on the thesis's joint
//! Coulomb friction and viscous damping (default 1 1: the `literal` reading).
use babble_lab::tasks::{DemoParams, DoorTask, Task, demonstrate};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut task = DoorTask::default();
    if let Some(i) = args.iter().position(|a| a == "--open") {
        task.open_deg = args.get(i + 1).and_then(|a| a.parse().ok()).unwrap_or(task.open_deg);
        task.success_high_deg = task.open_deg - 7.0;
        args.drain(i..(i + 2).min(args.len()));
    }
    let split = args.iter().position(|a| a == "--").unwrap_or(args.len());
    let mut widths: Vec<f64> = args[..split].iter().filter_map(|a| a.parse().ok()).collect();
    let scales: Vec<f64> = args[split..].iter().filter_map(|a| a.parse().ok()).collect();
    if widths.is_empty() {
        widths.push(task.width_deg(babble_sim::JointModel::Literal));
    }
    let params = DemoParams {
        joint_model: babble_sim::JointModel::Scaled {
            friction: scales.first().copied().unwrap_or(1.0),
            damping: scales.get(1).copied().unwrap_or(1.0),
        },
        ..DemoParams::default()
    };
    let model = babble_sim::ArmModel::actoroid().expect("shipped ACTOROID model loads");
    let (lo, hi) = model.limits();
    for w in widths {
        let t = DoorTask { active_width_deg: Some(w), ..task.clone() };
        let demo = match demonstrate(&Task::Door(t.clone()), &params) {
            Ok(d) => d,
            Err(e) => {
                println!("open {} w={w}: error {e}", t.open_deg);
                continue;
            }
        };
        for s in &demo.stages {
            let r = &s.recording;
            let (mut past, mut speed) = (0.0f64, 0.0f64);
            for k in 0..r.steps {
                let row = r.row(k);
                for j in 0..7 {
                    past = past.max(lo[j] - row[j]).max(row[j] - hi[j]);
                    speed = speed.max(row[7 + j].abs());
                }
            }
            println!(
                "open {} w={w} friction x{} damping x{} {:>8}: cycles {} max {:.1} deg active {:.2} past limits {:.3} rad max |qd| {:.1} rad/s",
                t.open_deg,
                params.joint_model.factors().0,
                params.joint_model.factors().1,
                s.name,
                s.score.count,
                s.score.progress,
                r.active_fraction(),
                past.max(0.0),
                speed
            );
        }
    }
}
