//! Plain gradient descent (eq. 2.5, 2.6) on the summed error of eq. 2.4 at several learning
//! rates: pre-training on COUNT active-passive babbling motions (30 steps each) and direct
//! learning of the crank teaching signal (TURNS turns, 98 samples per turn), ITERS iterations
//! each; prints the MSE per scored value at 10 points and whether it diverged.
//!
//! `cargo run --release -p babble-lab --example lr_probe -- COUNT TURNS ITERS LR...` (COUNT or
//! TURNS 0 skips that probe).

use babble_lab::babbling::{BabblingConfig, generate};
use babble_lab::dataset::SequenceSet;
use babble_lab::tasks::{CrankTask, DemoParams, Task, demonstration};
use babble_lab::training::{Flow, TrainingConfig, fresh_model, train};
use babble_nn::optim::{Method, OptimiserConfig};

fn probe(name: &str, set: &SequenceSet, iters: usize, lr: f64) {
    let config = TrainingConfig {
        max_iterations: iters,
        target_mse: 0.0,
        log_every: (iters / 10).max(1),
        optimiser: OptimiserConfig {
            method: Method::GradientDescent,
            learning_rate: lr,
            init_learning_rate: lr,
            clip_norm: None,
        },
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let curve = match fresh_model(set, &config)
        .and_then(|m| train(m, set, &config, None, |_, _| Flow::Continue))
    {
        Ok((_, log)) => log.curve.iter().map(|(i, m)| format!("{i}:{m:.2e}")).collect::<Vec<_>>().join(" "),
        Err(e) => format!("error: {e}"),
    };
    println!("{name} lr {lr:e} ({:.1} s): {curve}", t.elapsed().as_secs_f64());
}

fn main() -> babble_lab::error::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let count: usize = a.first().and_then(|s| s.parse().ok()).unwrap_or(150);
    let turns: usize = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let iters: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let lrs: Vec<f64> = a.iter().skip(3).filter_map(|s| s.parse().ok()).collect();
    let babbling = generate(&BabblingConfig { count: count.max(1), ..Default::default() })?;
    let crank =
        CrankTask { turns: turns.max(1), steps: (979 * turns.max(1)).div_ceil(10), ..CrankTask::default() };
    let teaching = demonstration(&Task::Crank(crank), &DemoParams::default())?;
    for lr in &lrs {
        if count > 0 {
            probe(&format!("babbling {count}x30"), &babbling, iters, *lr);
        }
        if turns > 0 {
            probe(&format!("crank {}", teaching.sequences[0].steps), &teaching, iters, *lr);
        }
    }
    Ok(())
}
