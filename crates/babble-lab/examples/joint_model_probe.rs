//! Measures a reading of the §2.3.1 joint friction and damping against the thesis's own
//! descriptions of passive motion (the acceptance criteria of `babble_sim::JointModel`):
//!
//! * `babbling F D [N]`: over N motions (default 50), the mean |qd| per joint after the switch
//!   step of active-passive babbling against active-only babbling of the same motions over the
//!   same steps, and the share of motions that move some joint faster than 0.05 rad/s there;
//! * `crank F D W [I]`: the crank demonstration pushed only within W degrees of the near and far
//!   points (crank inertia I kg m², default the task's): turns per stage;
//! * `door F D W [OPEN]`: the door pushed only within W degrees of each stroke's start, opened
//!   to OPEN degrees: cycles and largest angle per stage.
//!
//! * `speeds F D [S]`: peak |qd| and |tau| of 150-motion babbling over seeds 0..S (default 10).
//!
//! F, D: factors on c and d (`JointModel::Scaled`; `1 1` is `literal`).
//! `cargo run --release -p babble-lab --example joint_model_probe -- babbling 0.01 0.01`
use babble_lab::babbling::{BabblingConfig, BabblingMode, passive_motion};
use babble_lab::tasks::{CrankTask, DemoParams, DoorTask, Task, demonstrate, execute_offline};
use babble_sim::JointModel;

fn arg(args: &[String], i: usize, default: f64) -> f64 {
    args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let model = JointModel::Scaled { friction: arg(&args, 1, 1.0), damping: arg(&args, 2, 1.0) };
    let demo = DemoParams { joint_model: model, ..DemoParams::default() };
    let start = std::time::Instant::now();
    match args.first().map(String::as_str) {
        Some("babbling") => {
            let count = arg(&args, 3, 50.0) as usize;
            let config = BabblingConfig { count, joint_model: model, ..BabblingConfig::default() };
            let m = passive_motion(&config).expect("babbling runs");
            let fmt = |v: &[f64]| v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(" ");
            println!("{}: {} motions, mode {:?}", model.name(), count, BabblingMode::ActivePassive);
            println!("  passive mean |qd| per joint [rad/s]: {}", fmt(&m.passive_per_joint));
            println!("  active  mean |qd| per joint [rad/s]: {}", fmt(&m.active_per_joint));
            println!(
                "  mean |qd| passive {:.4} active {:.4} ratio {:.3}; moving motions {:.0} %",
                m.passive_mean,
                m.active_mean,
                m.ratio(),
                100.0 * m.moving_fraction
            );
        }
        Some("crank") => {
            let mut task =
                CrankTask { active_half_width_deg: Some(arg(&args, 3, 20.0)), ..CrankTask::default() };
            task.crank.inertia = arg(&args, 4, task.crank.inertia);
            for (i, c) in task.crank.centre.iter_mut().enumerate() {
                *c = arg(&args, 5 + i, *c);
            }
            report(&Task::Crank(task), &demo);
        }
        Some("speeds") => {
            // Peaks over seeds 0..S (default 10) of 150-motion babbling: what the velocity
            // channel of `babble_lab::arm_channels::DEFAULT_VELOCITY_BOUND` must cover.
            let seeds = arg(&args, 3, 10.0) as u64;
            for mode in [BabblingMode::ActivePassive, BabblingMode::Active] {
                let (mut qd_all, mut tau_all) = (0.0f64, 0.0f64);
                for seed in 0..seeds {
                    let config = BabblingConfig {
                        count: 150,
                        mode,
                        seed,
                        joint_model: model,
                        ..BabblingConfig::default()
                    };
                    let set = babble_lab::babbling::generate(&config).expect("babbling runs");
                    let max = |lo: usize, hi: usize| {
                        let mut m = 0.0f64;
                        for q in &set.sequences {
                            for t in 0..q.steps {
                                m = q.row(t)[lo..hi].iter().fold(m, |m, v| m.max(v.abs()));
                            }
                        }
                        m
                    };
                    let (qd, tau) = (max(7, 14), max(14, 21));
                    println!("{mode:?} seed {seed}: max |qd| {qd:.2} rad/s, max |tau| {tau:.1} N m");
                    qd_all = qd_all.max(qd);
                    tau_all = tau_all.max(tau);
                }
                println!(
                    "{mode:?} seeds 0-{}: max |qd| {qd_all:.2} rad/s, max |tau| {tau_all:.1} N m",
                    seeds - 1
                );
            }
        }
        Some("crank-trace") => {
            let mut task =
                CrankTask { active_half_width_deg: Some(arg(&args, 3, 20.0)), ..CrankTask::default() };
            task.crank.inertia = arg(&args, 4, task.crank.inertia);
            trace(&Task::Crank(task), &demo);
        }
        Some("door") => {
            let mut task = DoorTask { active_width_deg: Some(arg(&args, 3, 20.0)), ..DoorTask::default() };
            task.open_deg = arg(&args, 4, task.open_deg);
            task.success_high_deg = task.open_deg - 7.0;
            task.door.inertia = arg(&args, 5, task.door.inertia);
            task.door.damping = arg(&args, 6, task.door.damping);
            task.door.friction = arg(&args, 7, task.door.friction);
            if args.iter().any(|a| a == "--trace") {
                door_trace(&Task::Door(task), &demo);
            } else {
                report(&Task::Door(task), &demo);
            }
        }
        _ => eprintln!("usage: joint_model_probe babbling|crank|door F D [...]"),
    }
    eprintln!("[{:.1} s]", start.elapsed().as_secs_f64());
}

fn report(task: &Task, demo: &DemoParams) {
    match demonstrate(task, demo) {
        Ok(d) => {
            for s in &d.stages {
                println!(
                    "{} {:>8}: count {} progress {:.3} active {:.2}",
                    demo.joint_model.name(),
                    s.name,
                    s.score.count,
                    s.score.progress,
                    s.recording.active_fraction()
                );
            }
            let r = d.teaching();
            let targets: Vec<Vec<f64>> = (1..r.steps).map(|k| r.q(k, 7).to_vec()).collect();
            match execute_offline(task, demo, &targets) {
                Ok(e) => println!(
                    "  teaching's joint angles run offline: count {} progress {:.3}",
                    e.score.count, e.score.progress
                ),
                Err(e) => println!("  offline: error {e}"),
            }
        }
        Err(e) => println!("{}: error {e}", demo.joint_model.name()),
    }
}

/// Prints the teaching stage every 5 samples: time, mechanism angle, active, q and qd.
fn trace(task: &Task, demo: &DemoParams) {
    let d = demonstrate(task, demo).expect("demonstration runs");
    let r = d.teaching();
    let (lo, hi) = babble_sim::ArmModel::actoroid().expect("model").limits();
    for k in (0..r.steps.min(200)).step_by(2) {
        let row = r.row(k);
        let at_limit: Vec<String> = (0..7)
            .filter(|j| row[*j] - lo[*j] < 0.02 || hi[*j] - row[*j] < 0.02)
            .map(|j| format!("q{}", j + 1))
            .collect();
        println!(
            "t {:5.2} s {:7.1} deg active {} qd {} limits {}",
            k as f64 * 0.05,
            r.mechanism[k].to_degrees(),
            r.active.get(k).copied().unwrap_or(false) as u8,
            (7..14).map(|j| format!("{:6.2}", row[j])).collect::<Vec<_>>().join(""),
            at_limit.join(",")
        );
    }
}

/// Door angle of the teaching stage, one line per stroke (deg, every sample).
fn door_trace(task: &Task, demo: &DemoParams) {
    let d = demonstrate(task, demo).expect("demonstration runs");
    let r = d.teaching();
    for (i, chunk) in r.mechanism.chunks(22).enumerate().take(40) {
        let a: Vec<String> = chunk.iter().map(|s| format!("{:.0}", s.to_degrees())).collect();
        println!("{i:2}: {}", a.join(" "));
    }
}
