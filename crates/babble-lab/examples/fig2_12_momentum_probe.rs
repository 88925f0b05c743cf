//! Chooses the learning rate and momentum of Figure 2.12's momentum gradient descent (§2.5.1.1
//! gives the method, "gradient ascent ... with a momentum term", but no values): trains a fresh
//! S-MTRNN closed loop (eq. 2.13, teacher ratio 0) on the stiff planar arm's 15 random motions
//! (data seed 0) and, separately, on one task's teaching signal, for each (rate, momentum) of
//! a grid, and prints the likelihood loss (NLL per scored value, eq. 2.16) along the way and
//! whether the run diverged.
//!
//! `cargo run --release -p babble-lab --example fig2_12_momentum_probe -- [babbling|crank|door|crank1|door1] [iterations] [r=RATIO] [rates...]`
//!
//! Network seed 0; momentum 0.5 and 0.9 for every rate given (default 1e-5 3e-5 1e-4 3e-4 1e-3);
//! `r=RATIO` trains with the teacher ratio RATIO instead of closed loop (issue #22: the set-up's
//! default became 0.5, `examples/fig2_12_cause_probe.rs`).
use std::time::Instant;

use babble_lab::explore::babbling::{PlanarBabblingConfig, random_babbling};
use babble_lab::explore::planar::PlanarConfig;
use babble_lab::explore::tasks::{PlanarTask, teaching_signal};
use babble_lab::explore::variance::{SmtrnnTraining, fresh_smtrnn, momentum, train_smtrnn};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let what = args.first().map_or("babbling", String::as_str);
    let iterations: usize = args.get(1).map_or(2000, |s| s.parse().expect("iterations"));
    let ratio: f64 =
        args.iter().find_map(|a| a.strip_prefix("r=")).map_or(0.0, |r| r.parse().expect("ratio"));
    let rest: Vec<&String> = args.iter().skip(2).filter(|a| !a.starts_with("r=")).collect();
    let rates: Vec<f64> = if !rest.is_empty() {
        rest.iter().map(|s| s.parse().expect("rate")).collect()
    } else {
        vec![1e-5, 3e-5, 1e-4, 3e-4, 1e-3]
    };
    let planar = PlanarConfig::default();
    let set = match what {
        "crank" | "door" | "crank1" | "door1" => {
            let task = if what.starts_with("door") { PlanarTask::door() } else { PlanarTask::crank() };
            // crank / door: the thesis's 5 turns / 10 cycles (1200 samples); crank1 / door1 the
            // quick size, one turn or cycle (240 or 120 samples).
            let task = if what.ends_with('1') { PlanarTask { repetitions: 1, ..task } } else { task };
            teaching_signal(&task, &planar).expect("teaching").0
        }
        _ => random_babbling(&PlanarBabblingConfig { planar, ..Default::default() }).expect("babbling"),
    };
    println!("{what}: {} sequences, {iterations} iterations, teacher ratio {ratio}", set.sequences.len());
    for &lr in &rates {
        for mu in [0.5, 0.9] {
            let t = SmtrnnTraining {
                iterations,
                optimiser: momentum(lr, mu),
                teacher_ratio: ratio,
                ..Default::default()
            };
            let clock = Instant::now();
            let start = fresh_smtrnn(&set, &t).expect("net");
            match train_smtrnn(start, &set, &t) {
                Ok((_, curve)) => {
                    let pick = |k: usize| curve.get(k).map_or(f64::NAN, |c| c.1);
                    let n = curve.len();
                    println!(
                        "lr {lr:e} mu {mu}: NLL at {} {:.4}, at {} {:.4}, at {} {:.4}, min {:.4} ({:.1} s)",
                        curve[0].0,
                        pick(0),
                        curve[n / 2].0,
                        pick(n / 2),
                        curve[n - 1].0,
                        pick(n - 1),
                        curve.iter().map(|c| c.1).fold(f64::INFINITY, f64::min),
                        clock.elapsed().as_secs_f64()
                    );
                }
                Err(e) => println!("lr {lr:e} mu {mu}: {e}"),
            }
        }
    }
}
