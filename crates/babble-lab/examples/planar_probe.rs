//! Searches the hold angles of joints 1, 3, 5 that make the axes of joints 2, 4, 6 vertical
//! (the planar set-up of `babble_lab::explore::planar`), and prints the axes.
//!
//! `cargo run --release -p babble-lab --example planar_probe`
use babble_sim::{ArmData, ArmModel, kinematics};

fn main() {
    let m = ArmModel::actoroid().expect("shipped model");
    let mut d = ArmData::new(&m);
    let (lo, hi) = m.limits();
    let mut best = (0.0, [0.0; 3]);
    let n = 64;
    for a in 0..=n {
        for b in 0..=n {
            for c in 0..=n {
                let mut q = vec![0.0; 7];
                q[0] = lo[0] + (hi[0] - lo[0]) * a as f64 / n as f64;
                q[2] = lo[2] + (hi[2] - lo[2]) * b as f64 / n as f64;
                q[4] = lo[4] + (hi[4] - lo[4]) * c as f64 / n as f64;
                kinematics::forward_kinematics(&m, &mut d, &q).expect("7 angles");
                let vert = [1, 3, 5].iter().map(|&i| d.body_pose(i).0[(2, 2)].abs()).fold(1.0, f64::min);
                if vert > best.0 {
                    best = (vert, [q[0], q[2], q[4]]);
                }
            }
        }
    }
    println!(
        "best min |axis_z| {:.6} at q1 {:.4} q3 {:.4} q5 {:.4}",
        best.0, best.1[0], best.1[1], best.1[2]
    );
    for q1 in [0.0, std::f64::consts::FRAC_PI_2] {
        let q = [q1, 0.3, 0.0, 0.5, 0.0, 0.2, 0.0];
        kinematics::forward_kinematics(&m, &mut d, &q).expect("7 angles");
        for i in 0..7 {
            let (r, p) = d.body_pose(i);
            println!(
                "q1 {q1:.3}: joint {} axis ({:.3}, {:.3}, {:.3}) origin ({:.3}, {:.3}, {:.3})",
                i + 1,
                r[(0, 2)],
                r[(1, 2)],
                r[(2, 2)],
                p.x,
                p.y,
                p.z
            );
        }
    }
    let c = babble_lab::explore::planar::PlanarConfig::default();
    let (mlo, mhi) = c.moving_limits().expect("limits");
    for a in 0..=8 {
        let row: Vec<String> = (0..=8)
            .map(|b| {
                let q2 = mlo[0] + (mhi[0] - mlo[0]) * a as f64 / 8.0;
                let q4 = mlo[1] + (mhi[1] - mlo[1]) * b as f64 / 8.0;
                let p = kinematics::ee_position_at(&m, &mut d, &c.full_pose(&[q2, q4, 0.0])).expect("pose");
                format!("({:.2},{:.2},{:.3})", p.x, p.y, p.z)
            })
            .collect();
        println!("q2 row {a}: {}", row.join(" "));
    }
}
