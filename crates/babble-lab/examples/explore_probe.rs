//! Measures the pieces of Figure 2.12's pipeline on the planar arm: the crank and door
//! demonstrations (turns / cycles, wall time), random babbling's channel extremes, and the
//! S-MTRNN's time per training iteration on babbling and on a task.
//!
//! `cargo run --release -p babble-lab --example explore_probe -- [crank|door|babble|all|babble-seeds N]`
use std::time::Instant;

use babble_lab::explore::babbling::{PlanarBabblingConfig, random_babbling};
use babble_lab::explore::planar::PlanarConfig;
use babble_lab::explore::tasks::{PlanarTask, teaching_signal};
use babble_lab::explore::variance::{SmtrnnTraining, fresh_smtrnn, train_smtrnn};

fn main() {
    let what = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    let planar = PlanarConfig::default();
    for (name, task) in [("crank", PlanarTask::crank()), ("door", PlanarTask::door())] {
        if what != "all" && what != name {
            continue;
        }
        let t = Instant::now();
        match teaching_signal(&task, &planar) {
            Ok((set, demo)) => {
                let secs = t.elapsed().as_secs_f64();
                let m = &demo.recording.mechanism;
                let (lo, hi) =
                    m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)));
                println!(
                    "{name}: {} steps, score {} ({:.3}), mechanism {:.1}..{:.1} deg, {secs:.1} s",
                    set.sequences[0].steps,
                    demo.score.count,
                    demo.score.progress,
                    lo.to_degrees(),
                    hi.to_degrees()
                );
                extremes(&set);
                let tr = SmtrnnTraining { iterations: 20, ..Default::default() };
                let t = Instant::now();
                let _ = train_smtrnn(fresh_smtrnn(&set, &tr).expect("net"), &set, &tr).expect("train");
                println!("  S-MTRNN on the task: {:.2} ms/iteration", t.elapsed().as_secs_f64() * 1e3 / 20.0);
            }
            Err(e) => println!("{name}: error {e}"),
        }
    }
    if what == "babble-seeds" {
        // Channel extremes of the first 30 random motions (both random phases) of seeds 0..N.
        let n: u64 = std::env::args().nth(2).map_or(10, |s| s.parse().expect("seeds"));
        for seed in 0..n {
            let c = PlanarBabblingConfig { count: 30, seed, ..Default::default() };
            print!("seed {seed}:");
            extremes(&random_babbling(&c).expect("babbling"));
        }
        return;
    }
    if what == "all" || what == "babble" {
        let c = PlanarBabblingConfig::default();
        let t = Instant::now();
        let set = random_babbling(&c).expect("babbling");
        println!("babbling: {} motions in {:.2} s", set.sequences.len(), t.elapsed().as_secs_f64());
        extremes(&set);
        let tr = SmtrnnTraining { iterations: 200, ..Default::default() };
        let t = Instant::now();
        let (_, curve) = train_smtrnn(fresh_smtrnn(&set, &tr).expect("net"), &set, &tr).expect("train");
        println!(
            "  S-MTRNN on babbling: {:.3} ms/iteration, curve {:?}",
            t.elapsed().as_secs_f64() * 1e3 / 200.0,
            curve
        );
    }
}

fn extremes(set: &babble_lab::dataset::SequenceSet) {
    let d = set.scaling.dims();
    let line: Vec<String> = (0..d)
        .map(|c| {
            let vals = set.sequences.iter().flat_map(|s| (0..s.steps).map(move |t| s.row(t)[c]));
            let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
            format!("{} {:.2}..{:.2}", set.scaling.channels[c].name, lo, hi)
        })
        .collect();
    println!("  {}", line.join(", "));
}
