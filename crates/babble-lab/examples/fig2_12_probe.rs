//! Why the planar crank is not learned in Figure 2.12: trains a fresh S-MTRNN on the crank
//! teaching signal with one training input mode and prints, every K iterations, the NLL, the
//! closed-loop joint-angle error against the teaching signal, the mean predicted joint variance
//! and the executed crank's turns.
//!
//! `cargo run --release -p babble-lab --example fig2_12_probe -- [closed|teacher|mix R] [lr] [iterations] [every] [crank|door]`
use std::time::Instant;

use babble_lab::experiments::fig2_12::execute_generated;
use babble_lab::explore::planar::PlanarConfig;
use babble_lab::explore::tasks::{PlanarTask, execute_offline, teaching_signal};
use babble_lab::explore::variance::{SmtrnnTraining, adam, fresh_smtrnn};
use babble_lab::training::nn_sequences;
use babble_nn::mtrnn::{self, Batch, InitialState, InputMode, TrainConfig, Trainable, Trainer};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("placement") {
        return placements();
    }
    let mode = args.first().map_or("closed", String::as_str);
    let (input_mode, rest) = match mode {
        "teacher" => (InputMode::TeacherForcing, &args[1.min(args.len())..]),
        "mix" => {
            let r: f64 = args[1].parse().expect("r");
            (InputMode::Mix(vec![r; 11]), &args[2..])
        }
        _ => (InputMode::ClosedLoop, &args[1.min(args.len())..]),
    };
    let lr: f64 = rest.first().map_or(3e-3, |s| s.parse().expect("lr"));
    let iterations: usize = rest.get(1).map_or(6000, |s| s.parse().expect("iterations"));
    let every: usize = rest.get(2).map_or(500, |s| s.parse().expect("every"));
    let task = if rest.get(3).map(String::as_str) == Some("door") {
        PlanarTask::door()
    } else {
        PlanarTask::crank()
    };
    let (set, demo) = teaching_signal(&task, &PlanarConfig::default()).expect("teaching");
    println!("demonstration: count {} progress {:.5}", demo.score.count, demo.score.progress);
    replays(&task, &set);
    let start = fresh_smtrnn(&set, &SmtrnnTraining::default()).expect("net");
    let batch = Batch::new(&start.model, &nn_sequences(&set, 0)).expect("batch");
    let scored = batch.total_weight();
    let tc =
        TrainConfig { optimiser: adam(lr), input_mode, trainable: Trainable::All, ..TrainConfig::default() };
    let mut trainer = Trainer::new(&start.model, start.params.clone(), tc).expect("trainer");
    let mut current = start;
    let scaled = set.scaled();
    let teach = &scaled[0];
    let dims = set.scaling.dims();
    let steps = set.sequences[0].steps;
    let (mut t_train, mut t_check) = (0.0, 0.0);
    let mut it = 0;
    while it < iterations {
        let c = Instant::now();
        let mut loss = 0.0;
        for _ in 0..every {
            loss = trainer.iterate(&batch).expect("iterate") / scored;
        }
        it += every;
        t_train += c.elapsed().as_secs_f64();
        let c = Instant::now();
        current.params.clone_from(trainer.params());
        let g = mtrnn::generate(
            &current.model,
            &current.params,
            InitialState::Sequence(0),
            &teach[..dims],
            steps,
        )
        .expect("generate");
        let (mut err, mut var) = (0.0, 0.0);
        for t in 1..steps {
            for j in 0..3 {
                err += (g.outputs.row(t)[j] - teach[t * dims + j]).powi(2);
                var += g.variances.as_ref().map_or(0.0, |v| v.row(t)[j]);
            }
        }
        let n = (3 * (steps - 1)) as f64;
        let run = execute_generated(&task, &PlanarConfig::default(), &current, &set).expect("execute");
        t_check += c.elapsed().as_secs_f64();
        println!(
            "{it:6} nll {loss:8.4} closed-loop joint mse {:.5} var {:.2e} count {} progress {:.2}",
            err / n,
            var / n,
            run.score.count,
            run.score.progress
        );
    }
    println!(
        "train {:.2} ms/iteration, check {:.2} s each",
        t_train * 1e3 / it as f64,
        t_check / (it / every) as f64
    );
}

/// PD replay of the teaching signal's own joint angles, exact and offset by a constant.
fn replays(task: &PlanarTask, set: &babble_lab::dataset::SequenceSet) {
    let s = &set.sequences[0];
    for offset_deg in [0.0, 0.1, 0.3, 1.0, -0.3] {
        let off = f64::to_radians(offset_deg);
        let targets: Vec<[f64; 3]> =
            (1..s.steps).map(|t| [s.row(t)[0] + off, s.row(t)[1] + off, s.row(t)[2] + off]).collect();
        let run = execute_offline(task, &PlanarConfig::default(), &targets).expect("replay");
        println!(
            "replay offset {offset_deg:+.1} deg: count {} progress {:.5}",
            run.score.count, run.score.progress
        );
    }
}

/// Scans crank centres: the demonstration's turns and how many offset PD replays still
/// complete them (robustness of the placement to set-point errors).
fn placements() {
    let offsets: [[f64; 3]; 8] = [
        [0.0; 3],
        [1.0; 3],
        [-1.0; 3],
        [2.0; 3],
        [-2.0; 3],
        [2.0, -2.0, 1.0],
        [-2.0, 2.0, -1.0],
        [0.0, 3.0, -3.0],
    ];
    for xi in 0..6 {
        for yi in 0..8 {
            let centre = [0.10 + 0.05 * xi as f64, -0.60 + 0.05 * yi as f64];
            let task = PlanarTask { crank_centre: centre, ..PlanarTask::crank() };
            let Ok((set, demo)) = teaching_signal(&task, &PlanarConfig::default()) else {
                println!("{centre:?}: no demonstration");
                continue;
            };
            let s = &set.sequences[0];
            let mut ok = 0;
            for off in offsets {
                let o = off.map(f64::to_radians);
                let targets: Vec<[f64; 3]> = (1..s.steps)
                    .map(|t| [s.row(t)[0] + o[0], s.row(t)[1] + o[1], s.row(t)[2] + o[2]])
                    .collect();
                if let Ok(run) = execute_offline(&task, &PlanarConfig::default(), &targets) {
                    ok += usize::from(task.succeeded(&run.score));
                }
            }
            println!(
                "{centre:.2?}: demo {} ({:.3}), replays ok {ok}/{}",
                demo.score.count,
                demo.score.progress,
                offsets.len()
            );
        }
    }
}
