//! Wall-time measurement of autoencoder training (not a divan micro-benchmark: one long run).
//!
//! `cargo bench -p babble-nn --bench autoencoder_train -- [full|small] [hf|adam] [SECONDS] [IMAGES]`
//!
//! `full` trains the Table 3.1 net (768-500-250-100-50-25-15-...-768) on 7,680 synthetic 32 x 24
//! images with both cores and prints one line per progress report, then the final full-data loss
//! and reconstruction MSE. `small` is the 192-48-16-6 net of the HF tests, for tuning.
//! `gd` (full-batch gradient descent, step `GD_LR`) is a third optimiser; `HF_LAMBDA0` overrides
//! HF's initial damping.

use std::time::Instant;

use babble_nn::autoencoder::first_order::{AdamParams, train_adam};

use babble_nn::autoencoder::hessian_free::{HfParams, train};
use babble_nn::autoencoder::synthetic::{ToolShape, desk_images};
use babble_nn::autoencoder::{Autoencoder, AutoencoderConfig, Control, Progress};
use babble_nn::matrix::Parallelism;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let size = args.first().map_or("full", String::as_str);
    let optimizer = args.get(1).map_or("hf", String::as_str);
    let seconds: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(600.0);
    let (config, n_default, threads) = match size {
        "small" => (
            AutoencoderConfig {
                layers: vec![192, 48, 16, 6, 16, 48, 192],
                image_width: 16,
                image_height: 12,
                ..AutoencoderConfig::default()
            },
            200,
            1,
        ),
        _ => (AutoencoderConfig::default(), 7680, 2),
    };
    let n: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(n_default);
    let (w, h) = (config.image_width, config.image_height);
    let images = desk_images(n, w, h, &[ToolShape::Bar, ToolShape::Tee], 11);
    let mut net = Autoencoder::new(config).expect("valid config");
    net.set_parallelism(Parallelism::Threads(threads));
    let start = Instant::now();
    let callback = |p: &Progress, _: &Autoencoder| {
        println!(
            "it {:5} t {:7.1}s loss {:10.4} lambda {:9.3e} cg {:3} step {:.3} sweeps {}",
            p.iteration, p.elapsed_s, p.loss, p.lambda, p.cg_iterations, p.step, p.case_sweeps
        );
        if start.elapsed().as_secs_f64() > seconds { Control::Stop } else { Control::Continue }
    };
    let report = match optimizer {
        "gd" => {
            let lr = std::env::var("GD_LR").ok().and_then(|s| s.parse().ok()).unwrap_or(1.0);
            babble_nn::autoencoder::first_order::train_gradient_descent(
                &mut net,
                &images,
                lr,
                2e-5,
                u64::MAX,
                callback,
            )
        }
        "adam" => {
            let params = AdamParams { epochs: 100_000, threads, report_every: 20, ..AdamParams::default() };
            train_adam(&mut net, &images, &params, callback)
        }
        _ => {
            let params = HfParams {
                max_iterations: 100_000,
                threads,
                initial_lambda: std::env::var("HF_LAMBDA0")
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(HfParams::default().initial_lambda),
                curvature_batch: if size == "small" { 200 } else { HfParams::default().curvature_batch },
                ..HfParams::default()
            };
            train(&mut net, &images, &params, callback)
        }
    }
    .expect("training runs");
    let loss = net.loss(&images).expect("loss");
    let mse = net.reconstruction_mse(&images).expect("mse");
    println!(
        "{size} {optimizer}: {} iterations in {:.1}s, final loss {loss:.4}, reconstruction MSE {mse:.5}",
        report.iterations, report.elapsed_s
    );
}
