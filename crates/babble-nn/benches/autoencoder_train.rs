//! Wall-time measurement of autoencoder training (not a divan micro-benchmark: one long run).
//!
//! `cargo bench -p babble-nn --bench autoencoder_train -- [full|small] [hf|adam] [SECONDS] [IMAGES]`
//!
//! `full` trains the Table 3.1 net (768-500-250-100-50-25-15-...-768) on 7,680 synthetic 32 x 24
//! images with both cores and prints one line per progress report, then the final full-data loss
//! and reconstruction MSE. `small` is the 192-48-16-6 net of the HF tests, for tuning.
//! `gd` (full-batch gradient descent, step `GD_LR`) is a third optimiser; `HF_LAMBDA0` overrides
//! HF's initial damping. `profile` times one full-batch gradient (7,680 images) and one
//! Gauss-Newton product (768-image curvature batch) on the Table 3.1 net, one and two threads.

use std::time::Instant;

use babble_nn::autoencoder::first_order::{AdamParams, train_adam};

use babble_nn::autoencoder::hessian_free::{HfParams, train};
use babble_nn::autoencoder::synthetic::{ToolShape, desk_images};
use babble_nn::autoencoder::{Autoencoder, AutoencoderConfig, Control, Progress};
use babble_nn::matrix::Parallelism;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let size = args.first().map_or("full", String::as_str);
    if size == "profile" {
        profile();
        return;
    }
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

/// Median seconds of `f` over `reps` calls.
fn time_it(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// Times the two large operations of HF on the full net: the gradient over all images and one
/// `G v` product over the curvature batch.
fn profile() {
    use babble_nn::autoencoder::network::{self, Activations, Scratch};
    let config = AutoencoderConfig::default();
    let (w, h) = (config.image_width, config.image_height);
    let n = 7680;
    let images = desk_images(n, w, h, &[ToolShape::Bar, ToolShape::Tee], 11);
    let net = Autoencoder::new(config.clone()).expect("valid config");
    let layout = net.layout().clone();
    let theta = net.parameters().to_vec();
    let v: Vec<f64> = (0..layout.len()).map(|i| ((i * 7919) % 1000) as f64 * 1e-3 - 0.5).collect();
    for threads in [1, 2] {
        let par = if threads == 1 { Parallelism::Sequential } else { Parallelism::Threads(threads) };
        let (mut acts, mut scratch) = (Activations::default(), Scratch::default());
        let (mut grad, mut delta) = (vec![0.0; layout.len()], Vec::new());
        let chunk = 1024;
        let t_grad = time_it(3, || {
            for rows in images.as_slice().chunks(chunk * w * h) {
                let b = rows.len() / (w * h);
                network::forward(&layout, &theta, rows, b, &mut acts, par);
                network::output_error(config.loss, &acts, rows, &mut delta);
                network::backward(&layout, &theta, &acts, &mut delta, &mut grad, None, &mut scratch, par);
            }
        });
        let batch = &images.as_slice()[..768 * w * h];
        let t_fwd = time_it(5, || network::forward(&layout, &theta, batch, 768, &mut acts, par));
        let mut sig = acts.output().to_vec();
        let t_sig = time_it(5, || {
            sig.iter_mut().for_each(|x| *x = network::sigmoid(*x - 0.5));
        });
        let zeros = vec![0.0; layout.len()];
        let (mut out, mut rz) = (vec![0.0; layout.len()], Vec::new());
        let t_rf =
            time_it(5, || network::r_forward(&layout, &theta, &zeros, &acts, &mut rz, &mut scratch, par));
        let t_loss = time_it(5, || {
            std::hint::black_box(network::batch_loss(config.loss, &acts, batch));
        });
        println!(
            "  sigmoid over the 768 x 768 output {t_sig:.4} s, loss value {t_loss:.4} s, R-forward {t_rf:.4} s"
        );
        let t_gv = time_it(5, || {
            network::gauss_newton_product(
                &layout,
                &theta,
                config.loss,
                &acts,
                &v,
                &mut out,
                &mut rz,
                &mut scratch,
                par,
            )
        });
        println!(
            "threads {threads}: gradient on {n} images {t_grad:.3} s, forward on 768 {t_fwd:.4} s, G v on 768 {t_gv:.4} s"
        );
    }
}
