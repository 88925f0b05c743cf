//! Hessian-free optimisation works as Martens (2010) describes: CG solves a known positive
//! definite system (with and without preconditioning), the Levenberg-Marquardt damping moves the
//! right way on synthetic reduction ratios, HF beats plain gradient descent for equal work on a
//! small autoencoder, runs are deterministic, and divergence keeps the last good weights.

use babble_nn::Error;
use babble_nn::autoencoder::first_order::{AdamParams, train_adam, train_gradient_descent};
use babble_nn::autoencoder::hessian_free::{
    CgSettings, Damping, DampingRule, HfParams, conjugate_gradient, reduction_ratio, train,
};
use babble_nn::autoencoder::synthetic::{ToolShape, desk_images};
use babble_nn::autoencoder::{Autoencoder, AutoencoderConfig, Control};
use babble_nn::matrix::Matrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `A = Q^T Q + n I` for a random `Q`: symmetric positive definite, condition number moderate.
fn spd(n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let q: Vec<Vec<f64>> = (0..n).map(|_| (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()).collect();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    (0..n).map(|k| q[k][i] * q[k][j]).sum::<f64>() + if i == j { (i + 1) as f64 } else { 0.0 }
                })
                .collect()
        })
        .collect()
}

fn mat_vec(a: &[Vec<f64>], v: &[f64], out: &mut [f64]) {
    for (o, row) in out.iter_mut().zip(a) {
        *o = row.iter().zip(v).map(|(a, v)| a * v).sum();
    }
}

const EXACT: CgSettings =
    CgSettings { max_iterations: 200, min_iterations: 200, tolerance: 0.0, save_ratio: 1.3 };

#[test]
fn cg_solves_a_known_positive_definite_system() {
    let n = 20;
    let a = spd(n, 1);
    let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut b = vec![0.0; n];
    mat_vec(&a, &x_true, &mut b);
    let diag: Vec<f64> = (0..n).map(|i| a[i][i]).collect();
    for m in [vec![1.0; n], diag] {
        let result = conjugate_gradient(|v, out| mat_vec(&a, v, out), &b, &vec![0.0; n], &m, &EXACT);
        let x = &result.last().expect("an iterate").x;
        let err = x.iter().zip(&x_true).map(|(x, t)| (x - t).abs()).fold(0.0, f64::max);
        assert!(err < 1e-9, "max error {err:e} after {} iterations", result.iterations);
        // CG in exact arithmetic terminates in n steps; allow rounding a few more.
        assert!(result.iterations <= n + 5, "{} iterations for n = {n}", result.iterations);
        let phis: Vec<f64> = result.saved.iter().map(|s| s.phi).collect();
        assert!(phis.windows(2).all(|w| w[1] <= w[0] + 1e-12), "phi must not increase: {phis:?}");
        // phi at the solution is -1/2 b^T x*.
        let phi_star = -0.5 * b.iter().zip(&x_true).map(|(b, x)| b * x).sum::<f64>();
        assert!((phis.last().unwrap() - phi_star).abs() < 1e-9 * phi_star.abs());
    }
}

#[test]
fn cg_saves_iterates_on_the_geometric_schedule_and_warm_starts() {
    let n = 30;
    let a = spd(n, 2);
    let b: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
    let settings = CgSettings { max_iterations: 12, min_iterations: 12, tolerance: 0.0, save_ratio: 1.3 };
    let cold = conjugate_gradient(|v, out| mat_vec(&a, v, out), &b, &vec![0.0; n], &vec![1.0; n], &settings);
    let saved: Vec<usize> = cold.saved.iter().map(|s| s.iteration).collect();
    // ceil(1.3^j) for j = 0.. is 1, 2, 3, 3, 3, 4, 5, 7, 9, 11, 14: distinct values <= 12, then the last.
    assert_eq!(saved, vec![1, 2, 3, 4, 5, 7, 9, 11, 12]);
    let exact = conjugate_gradient(|v, out| mat_vec(&a, v, out), &b, &vec![0.0; n], &vec![1.0; n], &EXACT);
    let x_star = &exact.last().unwrap().x;
    let one = CgSettings { max_iterations: 1, min_iterations: 1, tolerance: 0.0, save_ratio: 1.3 };
    let warm = conjugate_gradient(|v, out| mat_vec(&a, v, out), &b, x_star, &vec![1.0; n], &one);
    let cold1 = conjugate_gradient(|v, out| mat_vec(&a, v, out), &b, &vec![0.0; n], &vec![1.0; n], &one);
    assert!(
        warm.last().unwrap().phi < cold1.last().unwrap().phi,
        "a warm start at the solution must beat one cold step"
    );
}

#[test]
fn martens_rule_stops_cg_early_on_slow_progress() {
    let n = 200;
    let a = spd(n, 3);
    let b = vec![1.0; n];
    let settings = CgSettings { max_iterations: 500, min_iterations: 10, tolerance: 5e-4, save_ratio: 1.3 };
    let result =
        conjugate_gradient(|v, out| mat_vec(&a, v, out), &b, &vec![0.0; n], &vec![1.0; n], &settings);
    assert!(result.iterations < n, "stopped after {} of at most {n} useful iterations", result.iterations);
    assert!(result.iterations > 10, "k = 10 iterations are needed before the rule applies");
}

#[test]
fn damping_follows_the_reduction_ratio() {
    let params = HfParams { initial_lambda: 1.0, ..HfParams::default() };
    // (rho, expected factor) per Martens 2010 §4.1: < 1/4 -> 3/2, > 3/4 -> 2/3, else 1.
    let cases = [
        (0.1, 1.5),
        (-3.0, 1.5),
        (f64::NAN, 1.5),
        (f64::NEG_INFINITY, 1.5),
        (0.25, 1.0),
        (0.5, 1.0),
        (0.75, 1.0),
        (0.9, 2.0 / 3.0),
        (1.7, 2.0 / 3.0),
    ];
    for (rho, factor) in cases {
        let mut d = Damping::new(&params);
        d.update(rho);
        assert!((d.lambda - factor).abs() < 1e-15, "rho {rho}: lambda {} expected {factor}", d.lambda);
    }
    let mut d = Damping::new(&params);
    for rho in [0.9, 0.9, 0.1] {
        d.update(rho);
    }
    assert!((d.lambda - (2.0f64 / 3.0).powi(2) * 1.5).abs() < 1e-15);
    assert_eq!(reduction_ratio(0.5, 1.0, -1.0), 0.5);
    assert_eq!(reduction_ratio(0.5, 1.0, 0.0), f64::NEG_INFINITY);
}

#[test]
fn nielsen_damping_follows_its_continuous_rule_and_doubles_on_failures() {
    let params = HfParams { initial_lambda: 1.0, damping_rule: DampingRule::Nielsen, ..HfParams::default() };
    // (rho, factor) by Madsen, Nielsen & Tingleff (2004) eq. 2.21, max(1/3, 1 - (2 rho - 1)^3):
    // rho 1 -> max(1/3, 0); 0.5 -> 1; 0.75 -> 1 - 0.5^3; 0.1 -> 1 + 0.8^3; failures -> nu = 2.
    let cases = [(1.0, 1.0 / 3.0), (0.5, 1.0), (0.75, 0.875), (0.1, 1.512), (-3.0, 2.0), (f64::NAN, 2.0)];
    for (rho, factor) in cases {
        let mut d = Damping::new(&params);
        d.update(rho);
        assert!((d.lambda - factor).abs() < 1e-12, "rho {rho}: lambda {} expected {factor}", d.lambda);
    }
    // Consecutive failures multiply by 2, 4, 8; a success (rho 0.5: factor 1) resets nu to 2.
    let mut d = Damping::new(&params);
    for rho in [-1.0, f64::NEG_INFINITY, -0.5] {
        d.update(rho);
    }
    assert_eq!(d.lambda, 64.0);
    d.update(0.5);
    d.update(-1.0);
    assert_eq!(d.lambda, 128.0);
}

fn small_problem() -> (Autoencoder, Matrix) {
    let config = AutoencoderConfig {
        layers: vec![192, 48, 16, 6, 16, 48, 192],
        image_width: 16,
        image_height: 12,
        ..AutoencoderConfig::default()
    };
    let images = desk_images(120, 16, 12, &[ToolShape::Bar, ToolShape::Tee], 11);
    (Autoencoder::new(config).unwrap(), images)
}

fn small_hf() -> HfParams {
    HfParams {
        max_iterations: 18,
        initial_lambda: 1.0,
        curvature_batch: 120,
        max_cg_iterations: 60,
        threads: 1,
        ..HfParams::default()
    }
}

#[test]
fn hessian_free_reaches_lower_error_than_gradient_descent_for_equal_passes() {
    let (mut hf_net, images) = small_problem();
    let start = hf_net.loss(&images).unwrap();
    let report = train(&mut hf_net, &images, &small_hf(), |_, _| Control::Continue).unwrap();
    let hf_loss = hf_net.loss(&images).unwrap();
    assert!(hf_loss < 0.8 * start, "HF must learn: {start} -> {hf_loss}");
    // Gradient descent gets the same case-sweeps; the best of a sweep of step sizes is kept.
    let mut best_gd = f64::INFINITY;
    for lr in [0.3, 1.0, 3.0] {
        let (mut gd_net, _) = small_problem();
        if train_gradient_descent(&mut gd_net, &images, lr, 2e-5, report.case_sweeps, |_, _| {
            Control::Continue
        })
        .is_ok()
        {
            best_gd = best_gd.min(gd_net.loss(&images).unwrap());
        }
    }
    assert!(hf_loss < best_gd, "HF {hf_loss} vs best GD {best_gd} after {} case-sweeps", report.case_sweeps);
}

#[test]
fn hessian_free_is_deterministic_bit_for_bit() {
    let params = HfParams { max_iterations: 3, ..small_hf() };
    let run = || {
        let (mut net, images) = small_problem();
        train(&mut net, &images, &params, |_, _| Control::Continue).unwrap();
        net.parameters().to_vec()
    };
    assert_eq!(run(), run());
}

#[test]
fn diagnostics_report_the_reduction_ratio_they_are_computed_from() {
    let (mut net, images) = small_problem();
    let params = HfParams { max_iterations: 4, ..small_hf() };
    let layers = net.layout().layers();
    let mut logs = Vec::new();
    train(&mut net, &images, &params, |p, _| {
        logs.push((p.lambda, p.hf.clone()));
        Control::Continue
    })
    .unwrap();
    assert_eq!(logs.len(), 4);
    let mut lambda_before = params.initial_lambda;
    for (lambda_after, log) in logs {
        let d = log.expect("HF fills its diagnostics");
        assert_eq!(
            d.lambda_used, lambda_before,
            "the CG solve uses the lambda left by the previous iteration"
        );
        assert_eq!((d.step_norm.len(), d.gradient_norm.len()), (layers, layers));
        assert!(d.gradient_norm.iter().all(|g| g.is_finite() && *g > 0.0));
        assert!(d.model_change < 0.0, "CG must find a descent direction of the model: {}", d.model_change);
        let rho = (d.f_chosen - d.f_before) / d.model_change;
        assert!((d.rho - rho).abs() <= 1e-12 * rho.abs().max(1.0), "rho {} vs {rho}", d.rho);
        lambda_before = lambda_after;
    }
}

#[test]
fn callback_can_stop_training_and_sees_every_iteration() {
    let (mut net, images) = small_problem();
    let mut seen = Vec::new();
    let report = train(&mut net, &images, &small_hf(), |p, _| {
        seen.push(p.iteration);
        if p.iteration == 2 { Control::Stop } else { Control::Continue }
    })
    .unwrap();
    assert_eq!(seen, vec![1, 2]);
    assert_eq!(report.iterations, 2);
    assert_eq!(report.outcome, babble_nn::autoencoder::Outcome::Stopped);
}

#[test]
fn diverging_gradient_descent_stops_with_the_last_good_weights() {
    let (mut net, images) = small_problem();
    let initial = net.parameters().to_vec();
    let err = train_gradient_descent(&mut net, &images, f64::MAX, 0.0, 4000, |_, _| Control::Continue)
        .expect_err("a step of 1e300 must diverge");
    assert!(matches!(err, Error::Diverged { iteration: 1, .. }), "{err}");
    assert_eq!(net.parameters(), initial.as_slice(), "the weights before the bad step are kept");
}

#[test]
fn adam_lowers_the_loss() {
    let (mut net, images) = small_problem();
    let start = net.loss(&images).unwrap();
    let params =
        AdamParams { epochs: 5, batch_size: 20, threads: 1, report_every: 10, ..AdamParams::default() };
    let report = train_adam(&mut net, &images, &params, |_, _| Control::Continue).unwrap();
    // 120 images / 20 per batch = 6 steps per epoch, 5 epochs; a report every 10 steps.
    assert_eq!(report.iterations, 30);
    assert_eq!(report.history.len(), 3);
    let end = net.loss(&images).unwrap();
    assert!(end < 0.9 * start, "{start} -> {end}");
}

#[test]
fn training_refuses_bad_images() {
    let (mut net, _) = small_problem();
    let wrong_size = Matrix::filled(4, 100, 0.5);
    assert!(matches!(
        train(&mut net, &wrong_size, &small_hf(), |_, _| Control::Continue),
        Err(Error::Shape { expected: 192, actual: 100, .. })
    ));
    let mut out_of_range = Matrix::filled(4, 192, 0.5);
    out_of_range[(2, 7)] = 1.5;
    assert!(matches!(
        train(&mut net, &out_of_range, &small_hf(), |_, _| Control::Continue),
        Err(Error::OutOfRange { index: 391, .. })
    ));
    let empty = Matrix::zeros(0, 192);
    assert!(matches!(
        train(&mut net, &empty, &small_hf(), |_, _| Control::Continue),
        Err(Error::EmptyData { .. })
    ));
}
