//! Measures the §2.3.3 crank demonstration: turns completed by each stage (guided, replayed,
//! teaching) for several active-window half-widths and joint-friction factors.
//!
//! `cargo run --release -p babble-lab --example task_demo_crank -- [W...] [-- F D]`
//! W: active half-width in degrees; F, D: factors on the thesis's joint Coulomb friction and
//! viscous damping (default 1 1).
use babble_lab::tasks::{CrankTask, DemoParams, Task, demonstrate};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let split = args.iter().position(|a| a == "--").unwrap_or(args.len());
    let widths: Vec<f64> = args[..split].iter().filter_map(|a| a.parse().ok()).collect();
    let scales: Vec<f64> = args[split..].iter().filter_map(|a| a.parse().ok()).collect();
    let params = DemoParams {
        joint_friction_scale: scales.first().copied().unwrap_or(1.0),
        joint_damping_scale: scales.get(1).copied().unwrap_or(1.0),
        ..DemoParams::default()
    };
    let widths = if widths.is_empty() { vec![CrankTask::default().active_half_width_deg] } else { widths };
    for w in widths {
        let task = Task::Crank(CrankTask { active_half_width_deg: w, ..CrankTask::default() });
        let start = std::time::Instant::now();
        let demo = match demonstrate(&task, &params) {
            Ok(d) => d,
            Err(e) => {
                println!("w={w}: error {e}");
                continue;
            }
        };
        let secs = start.elapsed().as_secs_f64();
        let stages: Vec<String> = demo
            .stages
            .iter()
            .map(|s| {
                format!(
                    "{} {} ({:.3}) active {:.2}",
                    s.name,
                    s.score.count,
                    s.score.progress,
                    s.recording.active_fraction()
                )
            })
            .collect();
        println!(
            "w={w} friction x{} damping x{}: {} [{secs:.1} s]",
            params.joint_friction_scale,
            params.joint_damping_scale,
            stages.join(" | ")
        );
    }
}
