//! Measures the §2.4.2.1 drawer demonstration on the PR2-like arm: cycles of at least 0.36 m,
//! the largest opening, the largest torque, and the largest joint speed.
//!
//! `cargo run --release -p babble-lab --example task_demo_drawer -- [X Y Z]` (closed handle, m)
use babble_lab::tasks::{DemoParams, DrawerTask, Task, demonstrate};

fn main() {
    let xyz: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let mut task = DrawerTask::default();
    if xyz.len() == 3 {
        task.drawer.closed_handle = [xyz[0], xyz[1], xyz[2]];
    }
    for counterbalance in [true, false] {
        let t = DrawerTask { counterbalance, ..task.clone() };
        match demonstrate(&Task::Drawer(t), &DemoParams::default()) {
            Ok(demo) => {
                let r = demo.teaching();
                let (mut tau, mut qd) = (0.0f64, 0.0f64);
                for k in 0..r.steps {
                    let row = r.row(k);
                    (0..7).for_each(|j| {
                        qd = qd.max(row[7 + j].abs());
                        tau = tau.max(row[14 + j].abs());
                    });
                }
                println!(
                    "counterbalance {counterbalance}: cycles {} max opening {:.3} m, max |tau| {tau:.1} N m, max |qd| {qd:.2} rad/s",
                    demo.score.count, demo.score.progress
                );
            }
            Err(e) => println!("counterbalance {counterbalance}: error {e}"),
        }
    }
}
