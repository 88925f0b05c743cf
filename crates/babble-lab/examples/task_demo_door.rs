//! Measures the §2.3.3 door demonstration: per stage, the open-close cycles covering the success
//! range, the largest door angle, the active fraction, how far the arm went past its joint
//! limits and how fast it moved (the reason for the 60° default open angle), and how smooth the
//! recorded torques are (the share of samples x joints at the torque limit, at a joint limit,
//! and the mean sample-to-sample torque change as a share of the limit), and the cycles the
//! teaching signal's joint angles cover when run offline as PD set points (`taught_count`).
//!
//! `cargo run --release -p babble-lab --example task_demo_door -- [--open DEG] [--model M]
//! [--gains P D] [--hold P D] [--scales F D] [--joints] [W...]`
//! W: active width at the start of each stroke [deg] (default: the model's); M: `literal`,
//! `passive-rich` (default) or `scaled` with `--scales F D`, the factors on the thesis's joint
//! Coulomb friction and viscous damping; `--gains P D`: PD gains on every joint (default: the model's, `DoorTask::pd_gains`);
//! `--hold P D`: step 1's hold (default: the model's, `DoorTask::guide_hold`);
//! `--joints`: per-joint limits, speeds and torques too.
use babble_lab::tasks::{DemoParams, DoorTask, Task, demonstrate, execute_offline};
use babble_sim::{JointModel, PdGains};

fn value<T: std::str::FromStr>(args: &mut Vec<String>, flag: &str, n: usize) -> Option<Vec<T>> {
    let i = args.iter().position(|a| a == flag)?;
    let v: Vec<T> = args[i + 1..(i + 1 + n).min(args.len())].iter().filter_map(|a| a.parse().ok()).collect();
    args.drain(i..(i + 1 + n).min(args.len()));
    (v.len() == n).then_some(v)
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut task = DoorTask::default();
    if let Some(v) = value::<f64>(&mut args, "--open", 1) {
        task.open_deg = v[0];
        task.success_high_deg = task.open_deg - 7.0;
    }
    if let Some(v) = value::<f64>(&mut args, "--gains", 2) {
        task.gains = Some(PdGains::uniform(7, v[0], v[1]));
    }
    if let Some(v) = value::<f64>(&mut args, "--hold", 2) {
        task.guide_hold = Some([v[0], v[1]]);
    }
    let scales = value::<f64>(&mut args, "--scales", 2);
    let per_joint = args.iter().any(|a| a == "--joints");
    let model_name = value::<String>(&mut args, "--model", 1).map(|v| v[0].clone());
    let joint_model = match (model_name.as_deref(), scales) {
        (_, Some(s)) => JointModel::Scaled { friction: s[0], damping: s[1] },
        (None, None) => JointModel::PassiveRich,
        (Some(m), None) => JointModel::parse(m).unwrap_or_else(|| panic!("unknown --model {m}")),
    };
    let mut widths: Vec<f64> = args.iter().filter_map(|a| a.parse().ok()).collect();
    if widths.is_empty() {
        widths.push(task.width_deg(joint_model));
    }
    let params = DemoParams { joint_model, ..DemoParams::default() };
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
        let teaching = demo.teaching();
        let targets: Vec<Vec<f64>> = (1..teaching.steps).map(|k| teaching.q(k, 7).to_vec()).collect();
        match execute_offline(&Task::Door(t.clone()), &params, &targets) {
            Ok(e) => println!(
                "open {} w={w}: the teaching signal's joint angles run offline: cycles {} max {:.1} deg",
                t.open_deg, e.score.count, e.score.progress
            ),
            Err(e) => println!("open {} w={w}: offline replay error {e}", t.open_deg),
        }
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
            let smooth = r.smoothness(7, &lo, &hi, 200.0);
            println!(
                "open {} w={w} {} gains {}/{} hold {}/{} {:>8}: cycles {} max {:.1} deg active {:.2} past limits {:.3} rad max |qd| {:.1} rad/s | clamp {:.1}% at-limit {:.1}% |dtau| {:.1}%",
                t.open_deg,
                params.joint_model.name(),
                t.pd_gains(params.joint_model).p[0],
                t.pd_gains(params.joint_model).d[0],
                t.guide_hold(params.joint_model)[0],
                t.guide_hold(params.joint_model)[1],
                s.name,
                s.score.count,
                s.score.progress,
                r.active_fraction(),
                past.max(0.0),
                speed,
                100.0 * smooth.at_torque_limit,
                100.0 * smooth.at_joint_limit,
                100.0 * smooth.torque_change,
            );
            if per_joint {
                let share = |j: usize| {
                    (0..r.steps)
                        .filter(|&k| r.row(k)[j] <= lo[j] + 1e-3 || r.row(k)[j] >= hi[j] - 1e-3)
                        .count() as f64
                        / r.steps as f64
                };
                let peak = |j: usize| (0..r.steps).map(|k| r.row(k)[7 + j].abs()).fold(0.0, f64::max);
                let rms_tau = |j: usize| {
                    ((0..r.steps).map(|k| r.row(k)[14 + j].powi(2)).sum::<f64>() / r.steps as f64).sqrt()
                };
                for j in 0..7 {
                    println!(
                        "    joint {}: at-limit {:.1}% max |qd| {:.1} rad/s rms tau {:.1} N m range [{:.2}, {:.2}] of [{:.2}, {:.2}]",
                        j + 1,
                        100.0 * share(j),
                        peak(j),
                        rms_tau(j),
                        (0..r.steps).map(|k| r.row(k)[j]).fold(f64::INFINITY, f64::min),
                        (0..r.steps).map(|k| r.row(k)[j]).fold(f64::NEG_INFINITY, f64::max),
                        lo[j],
                        hi[j]
                    );
                }
            }
        }
    }
}
