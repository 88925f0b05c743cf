//! Pre-trains the ch2 MTRNN on active-passive babbling for a few thousand iterations with a
//! given optimiser and prints the learning curve and the time per iteration (to choose defaults).
//!
//! `cargo run --release -p babble-lab --example pretrain_probe -- COUNT ITERS gd|adam LR`
use babble_lab::babbling::{BabblingConfig, generate};
use babble_lab::training::{Flow, TrainingConfig, fresh_model, train};
use babble_nn::optim::{Method, OptimiserConfig};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let count: usize = a.first().and_then(|s| s.parse().ok()).unwrap_or(150);
    let iters: usize = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let method = match a.get(2).map(String::as_str) {
        Some("gd") => Method::GradientDescent,
        _ => Method::ADAM,
    };
    let lr: f64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
    let set = generate(&BabblingConfig { count, ..Default::default() }).unwrap();
    let config = TrainingConfig {
        max_iterations: iters,
        target_mse: 0.0,
        log_every: iters / 10,
        optimiser: OptimiserConfig { method, learning_rate: lr, init_learning_rate: lr, clip_norm: None },
        ..Default::default()
    };
    let start = fresh_model(&set, &config).unwrap();
    let t = std::time::Instant::now();
    let (_, log) = train(start, &set, &config, None, |i, mse| {
        println!("  {i:>7} {mse:.3e}");
        Flow::Continue
    })
    .unwrap();
    let s = t.elapsed().as_secs_f64();
    println!(
        "{count} seqs, {} iterations: final MSE {:.3e}, {:.2} ms/iteration",
        log.iterations,
        log.mse,
        1e3 * s / log.iterations as f64
    );
}
