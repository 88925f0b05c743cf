//! Prints how much babbling moves inside its recorded window for several PD gains, and
//! per-channel extremes (used to choose PD gains and the fixed scaling bounds; not in the thesis).
//!
//! `cargo run --release -p babble-lab --example babble_stats [P D ...]`
use babble_lab::babbling::{BabblingConfig, BabblingMode, generate};
use babble_sim::PdGains;

fn main() {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let gains: Vec<(f64, f64)> =
        if args.len() >= 2 { args.chunks(2).map(|c| (c[0], c[1])).collect() } else { vec![(1000.0, 50.0)] };
    for (p, d) in gains {
        for mode in [BabblingMode::ActivePassive, BabblingMode::Active] {
            let config =
                BabblingConfig { count: 40, mode, gains: PdGains::uniform(7, p, d), ..Default::default() };
            let t = std::time::Instant::now();
            let set = generate(&config).unwrap();
            let secs = t.elapsed().as_secs_f64();
            let dims = set.scaling.dims();
            let (mut lo, mut hi) = (vec![f64::INFINITY; dims], vec![f64::NEG_INFINITY; dims]);
            let mut travel = 0.0;
            for s in &set.sequences {
                for (k, v) in s.values.iter().enumerate() {
                    lo[k % dims] = lo[k % dims].min(*v);
                    hi[k % dims] = hi[k % dims].max(*v);
                }
                for t in 1..s.steps {
                    travel += (0..7).map(|j| (s.row(t)[j] - s.row(t - 1)[j]).abs()).sum::<f64>();
                }
            }
            let moving_after_switch: f64 = set
                .sequences
                .iter()
                .map(|s| (6..s.steps).map(|t| (7..14).map(|j| s.row(t)[j].abs()).sum::<f64>()).sum::<f64>())
                .sum::<f64>()
                / 40.0;
            println!(
                "P={p} D={d} {mode:?}: {secs:.2} s; mean joint travel in window {:.3} rad; mean sum|qd| after step 5 {:.3}; |qd|max {:.2}; |tau|max {:.1}",
                travel / 40.0,
                moving_after_switch,
                (7..14).map(|c| lo[c].abs().max(hi[c].abs())).fold(0.0, f64::max),
                (14..21).map(|c| lo[c].abs().max(hi[c].abs())).fold(0.0, f64::max)
            );
        }
    }
}
