//! Runs the babbling protocol for every tool and prints timing, grasp and success statistics.
//! `cargo run --release -p babble-table --example protocol_stats`

use std::time::Instant;

use babble_table::outcome::success_rates;
use babble_table::{ToolKind, WorldParams, generate_dataset};

fn main() -> babble_table::Result<()> {
    let params = WorldParams::default();
    let t0 = Instant::now();
    let train = generate_dataset(&[ToolKind::I, ToolKind::T], &params, 0)?;
    println!("256 training motions: {:.2} s ({} motions)", t0.elapsed().as_secs_f64(), train.len());
    let all = generate_dataset(&ToolKind::ALL, &params, 0)?;
    if let Some(name) = std::env::args().nth(1) {
        let tool = ToolKind::parse(&name)?;
        for (m, o) in all.motions.iter().zip(&all.outcomes).filter(|(m, _)| m.tool == tool) {
            println!(
                "loc {} touch {} {:?} {:?} grasp {} -> toward {:+.3} moved {:.3}",
                m.object_location,
                m.touch,
                m.stretch,
                m.finish,
                m.grasp as u8,
                o.toward_robot,
                o.distance_moved()
            );
        }
    }
    println!("tool  toward  grasped(of 64)  max_drift_mm  swing_g  pull_g  swing_ng  pull_ng");
    let rates_g = success_rates(&all.motions, &all.outcomes, true);
    let rates_n = success_rates(&all.motions, &all.outcomes, false);
    for tool in ToolKind::ALL {
        let idx: Vec<usize> = (0..all.len()).filter(|&i| all.motions[i].tool == tool).collect();
        let grasped = idx.iter().filter(|&&i| all.outcomes[i].grasped).count();
        let drift = idx.iter().map(|&i| all.recordings[i].grasp_drift).fold(0.0, f64::max);
        let r = |v: &[babble_table::outcome::SuccessRate], f| {
            v.iter().find(|s| s.tool == tool && s.finish == f).map_or(0.0, |s| s.rate())
        };
        use babble_table::protocol::Finish::*;
        println!(
            "{:5} {:6.3}  {:3}  {:8.2}  {:.2} {:.2} {:.2} {:.2}",
            tool.name(),
            all.toward_fraction(tool),
            grasped,
            drift * 1e3,
            r(&rates_g, Swing),
            r(&rates_g, Pull),
            r(&rates_n, Swing),
            r(&rates_n, Pull)
        );
    }
    Ok(())
}
