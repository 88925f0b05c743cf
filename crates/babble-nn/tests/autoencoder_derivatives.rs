//! The hand-written derivatives of the autoencoder are right: the backward-pass gradient and the
//! R-operator's `J v` match central finite differences (f64, relative error < 1e-6), `J^T` is
//! the adjoint of `J`, the Gauss-Newton product equals an explicit `J^T H J / n` that is
//! symmetric and positive semi-definite, the output curvature `H_L` is the Gauss-Newton
//! curvature of each loss (central differences), and the Fisher diagonal equals per-case
//! squared gradients. The `f32` passes agree with the checked `f64` ones to single precision.

use babble_nn::autoencoder::network::{self, Activations, Layout, Loss, Scratch};
use babble_nn::matrix::Parallelism;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SEQ: Parallelism = Parallelism::Sequential;
/// Central-difference step: truncation ~h^2, rounding ~1e-16/h, both far below 1e-6.
const H: f64 = 1e-5;

/// A tiny dense net with weights and inputs drawn from `seed`.
fn tiny(seed: u64, sizes: &[usize], batch: usize) -> (Layout, Vec<f64>, Vec<f64>) {
    let layout = Layout::new(sizes);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let theta = (0..layout.len()).map(|_| rng.random_range(-1.0..1.0)).collect();
    let x = (0..batch * sizes[0]).map(|_| rng.random_range(0.0..1.0)).collect();
    (layout, theta, x)
}

fn random_vec(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

fn loss_at(layout: &Layout, theta: &[f64], x: &[f64], batch: usize, loss: Loss) -> f64 {
    let mut acts = Activations::default();
    network::forward(layout, theta, x, batch, &mut acts, SEQ);
    network::batch_loss(loss, &acts, x)
}

fn z_out(layout: &Layout, theta: &[f64], x: &[f64], batch: usize) -> Vec<f64> {
    let mut acts = Activations::default();
    network::forward(layout, theta, x, batch, &mut acts, SEQ);
    acts.output_preactivation().to_vec()
}

fn shifted(theta: &[f64], v: &[f64], eps: f64) -> Vec<f64> {
    theta.iter().zip(v).map(|(t, v)| t + eps * v).collect()
}

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let diff: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
    let norm: f64 =
        a.iter().map(|x| x * x).sum::<f64>().sqrt().max(b.iter().map(|x| x * x).sum::<f64>().sqrt());
    diff / norm
}

fn gradient(layout: &Layout, theta: &[f64], x: &[f64], batch: usize, loss: Loss) -> Vec<f64> {
    let mut acts = Activations::default();
    network::forward(layout, theta, x, batch, &mut acts, SEQ);
    let mut delta = Vec::new();
    network::output_error(loss, &acts, x, &mut delta);
    let mut grad = vec![0.0; layout.len()];
    network::backward(layout, theta, &acts, &mut delta, &mut grad, None, &mut Scratch::default(), SEQ);
    grad
}

#[test]
fn gradient_matches_central_differences_for_both_losses() {
    for loss in [Loss::CrossEntropy, Loss::SquaredError] {
        let (layout, theta, x) = tiny(1, &[6, 4, 3, 4, 6], 5);
        let grad = gradient(&layout, &theta, &x, 5, loss);
        let fd: Vec<f64> = (0..layout.len())
            .map(|i| {
                let mut e = vec![0.0; layout.len()];
                e[i] = 1.0;
                (loss_at(&layout, &shifted(&theta, &e, H), &x, 5, loss)
                    - loss_at(&layout, &shifted(&theta, &e, -H), &x, 5, loss))
                    / (2.0 * H)
            })
            .collect();
        let err = rel_err(&grad, &fd);
        assert!(err < 1e-6, "{loss:?}: relative gradient error {err:e}");
    }
}

#[test]
fn r_operator_matches_central_differences_of_the_output() {
    let (layout, theta, x) = tiny(2, &[6, 5, 3, 5, 6], 4);
    let mut acts = Activations::default();
    network::forward(&layout, &theta, &x, 4, &mut acts, SEQ);
    for seed in 10..13 {
        let v = random_vec(seed, layout.len());
        let mut jv = Vec::new();
        network::r_forward(&layout, &theta, &v, &acts, &mut jv, &mut Scratch::default(), SEQ);
        let plus = z_out(&layout, &shifted(&theta, &v, H), &x, 4);
        let minus = z_out(&layout, &shifted(&theta, &v, -H), &x, 4);
        let fd: Vec<f64> = plus.iter().zip(&minus).map(|(p, m)| (p - m) / (2.0 * H)).collect();
        let err = rel_err(&jv, &fd);
        assert!(err < 1e-6, "seed {seed}: relative J v error {err:e}");
    }
}

#[test]
fn backward_pass_is_the_adjoint_of_the_r_operator() {
    let (layout, theta, x) = tiny(3, &[7, 5, 2, 5, 7], 6);
    let mut acts = Activations::default();
    network::forward(&layout, &theta, &x, 6, &mut acts, SEQ);
    let v = random_vec(20, layout.len());
    let u = random_vec(21, acts.output().len());
    let mut jv = Vec::new();
    let mut scratch = Scratch::default();
    network::r_forward(&layout, &theta, &v, &acts, &mut jv, &mut scratch, SEQ);
    let mut jtu = vec![0.0; layout.len()];
    network::backward(&layout, &theta, &acts, &mut u.clone(), &mut jtu, None, &mut scratch, SEQ);
    let lhs: f64 = u.iter().zip(&jv).map(|(a, b)| a * b).sum();
    let rhs: f64 = jtu.iter().zip(&v).map(|(a, b)| a * b).sum();
    assert!((lhs - rhs).abs() <= 1e-12 * lhs.abs().max(1.0), "<u, Jv> = {lhs}, <J^T u, v> = {rhs}");
}

/// Explicit `J` (rows: output entries, columns: parameters) built from `J e_j`.
#[test]
fn output_curvature_is_the_gauss_newton_curvature_of_each_loss() {
    // Cross-entropy is the matching loss of the sigmoid: its exact second derivative in z,
    // d^2/dz^2 [softplus(z) - t z], is H_L. Squared error 0.5 (sigma(z) - t)^2 keeps the sigmoid
    // in the network's Jacobian: its Gauss-Newton curvature is (d sigma / dz)^2.
    // Second difference with h = 1e-3: truncation h^2/12 |L''''| < 1e-10, rounding
    // ~1e-16 |L| / h^2 < 1e-9, both far below 1e-6 of the smallest curvature tested
    // (6.6e-3 at |z| = 5).
    let h = 1e-3;
    for z in [-5.0, -1.3, 0.0, 0.4, 2.5, 5.0] {
        let y = network::sigmoid(z);
        let ce = |z: f64| network::softplus(z) - 0.3 * z;
        let d2 = (ce(z + h) - 2.0 * ce(z) + ce(z - h)) / (h * h);
        let want_ce = Loss::CrossEntropy.curvature(y);
        assert!((d2 - want_ce).abs() <= 1e-6 * want_ce, "z {z}: CE {d2} vs {want_ce}");
        let dsig = (network::sigmoid(z + H) - network::sigmoid(z - H)) / (2.0 * H);
        let want_se = Loss::SquaredError.curvature(y);
        assert!((dsig * dsig - want_se).abs() <= 1e-6 * want_se, "z {z}: SE {} vs {want_se}", dsig * dsig);
    }
}

fn explicit_jacobian(layout: &Layout, theta: &[f64], acts: &Activations) -> Vec<Vec<f64>> {
    (0..layout.len())
        .map(|j| {
            let mut e = vec![0.0; layout.len()];
            e[j] = 1.0;
            let mut col = Vec::new();
            network::r_forward(layout, theta, &e, acts, &mut col, &mut Scratch::default(), SEQ);
            col
        })
        .collect()
}

#[test]
fn gauss_newton_product_equals_explicit_jt_h_j_symmetric_and_psd() {
    for loss in [Loss::CrossEntropy, Loss::SquaredError] {
        let (layout, theta, x) = tiny(4, &[5, 3, 2, 3, 5], 3);
        let (n, batch) = (layout.len(), 3);
        let mut acts = Activations::default();
        network::forward(&layout, &theta, &x, batch, &mut acts, SEQ);
        let jac = explicit_jacobian(&layout, &theta, &acts);
        let h: Vec<f64> = acts.output().iter().map(|&y| loss.curvature(y) / batch as f64).collect();
        let explicit = |i: usize, j: usize| (0..h.len()).map(|k| jac[i][k] * h[k] * jac[j][k]).sum::<f64>();
        let mut g = faer::Mat::<f64>::zeros(n, n);
        let (mut out, mut rz, mut scratch) = (vec![0.0; n], Vec::new(), Scratch::default());
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            network::gauss_newton_product(
                &layout,
                &theta,
                loss,
                &acts,
                &e,
                &mut out,
                &mut rz,
                &mut scratch,
                SEQ,
            );
            for i in 0..n {
                g[(i, j)] = out[i];
                let want = explicit(i, j);
                assert!(
                    (out[i] - want).abs() <= 1e-12 * want.abs().max(1e-3),
                    "{loss:?} G[{i},{j}] = {} vs explicit {want}",
                    out[i]
                );
            }
        }
        for i in 0..n {
            for j in 0..i {
                assert!((g[(i, j)] - g[(j, i)]).abs() <= 1e-13, "{loss:?}: G not symmetric at ({i},{j})");
            }
        }
        let eig = g.self_adjoint_eigenvalues(faer::Side::Lower).expect("eigenvalues of a symmetric matrix");
        let (min, max) = eig.iter().fold((f64::INFINITY, 0.0_f64), |(a, b), &e| (a.min(e), b.max(e)));
        assert!(min >= -1e-12 * max, "{loss:?}: smallest eigenvalue {min:e} (largest {max:e})");
    }
}

#[test]
fn fisher_diagonal_equals_batch_times_sum_of_squared_per_case_gradients() {
    let (layout, theta, x) = tiny(5, &[4, 3, 2, 3, 4], 5);
    let batch = 5;
    let mut want = vec![0.0; layout.len()];
    for case in 0..batch {
        let xi = &x[case * 4..(case + 1) * 4];
        // Per-case gradient of the mean loss is grad_i / batch.
        for (w, g) in want.iter_mut().zip(gradient(&layout, &theta, xi, 1, Loss::CrossEntropy)) {
            *w += batch as f64 * (g / batch as f64).powi(2);
        }
    }
    let mut acts = Activations::default();
    network::forward(&layout, &theta, &x, batch, &mut acts, SEQ);
    let mut delta = Vec::new();
    network::output_error(Loss::CrossEntropy, &acts, &x, &mut delta);
    let (mut grad, mut diag) = (vec![0.0; layout.len()], vec![0.0; layout.len()]);
    network::backward(
        &layout,
        &theta,
        &acts,
        &mut delta,
        &mut grad,
        Some(&mut diag),
        &mut Scratch::default(),
        SEQ,
    );
    assert!(rel_err(&diag, &want) < 1e-12, "relative error {:e}", rel_err(&diag, &want));
}

#[test]
fn two_thread_products_match_sequential_ones() {
    let (layout, theta, x) = tiny(6, &[40, 30, 10, 30, 40], 64);
    let run = |par| {
        let mut acts = Activations::default();
        network::forward(&layout, &theta, &x, 64, &mut acts, par);
        acts.output().to_vec()
    };
    let err = rel_err(&run(SEQ), &run(Parallelism::Threads(2)));
    assert!(err < 1e-13, "relative difference {err:e}");
}

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

fn to_f64(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| f64::from(x)).collect()
}

/// The `f32` passes the optimisers use by default (`Precision::F32`) compute the same loss,
/// gradient and Gauss-Newton product as the `f64` passes checked above, to `f32` rounding.
#[test]
fn f32_passes_agree_with_the_checked_f64_passes_to_single_precision() {
    for loss in [Loss::CrossEntropy, Loss::SquaredError] {
        let (layout, theta, x) = tiny(7, &[48, 20, 6, 20, 48], 16);
        let v = random_vec(8, layout.len());
        let (theta32, x32, v32) = (to_f32(&theta), to_f32(&x), to_f32(&v));
        let mut acts64 = Activations::default();
        network::forward(&layout, &theta, &x, 16, &mut acts64, SEQ);
        let mut acts32 = Activations::<f32>::default();
        network::forward(&layout, &theta32, &x32, 16, &mut acts32, SEQ);
        let (l64, l32) = (network::batch_loss(loss, &acts64, &x), network::batch_loss(loss, &acts32, &x32));
        assert!((l64 - l32).abs() <= 1e-5 * l64.abs(), "{loss:?}: loss {l64} vs {l32}");

        let grad64 = gradient(&layout, &theta, &x, 16, loss);
        let mut delta = Vec::new();
        network::output_error(loss, &acts32, &x32, &mut delta);
        let mut grad32 = vec![0.0_f32; layout.len()];
        network::backward(
            &layout,
            &theta32,
            &acts32,
            &mut delta,
            &mut grad32,
            None,
            &mut Scratch::default(),
            SEQ,
        );
        let err = rel_err(&grad64, &to_f64(&grad32));
        assert!(err < 1e-5, "{loss:?}: gradient relative error {err:e}");

        let (mut gv64, mut rz64) = (vec![0.0; layout.len()], Vec::new());
        let mut scratch64 = Scratch::default();
        network::gauss_newton_product(
            &layout,
            &theta,
            loss,
            &acts64,
            &v,
            &mut gv64,
            &mut rz64,
            &mut scratch64,
            SEQ,
        );
        let (mut gv32, mut rz32) = (vec![0.0_f32; layout.len()], Vec::new());
        let mut scratch32 = Scratch::default();
        network::gauss_newton_product(
            &layout,
            &theta32,
            loss,
            &acts32,
            &v32,
            &mut gv32,
            &mut rz32,
            &mut scratch32,
            SEQ,
        );
        let err = rel_err(&gv64, &to_f64(&gv32));
        assert!(err < 1e-5, "{loss:?}: Gauss-Newton product relative error {err:e}");
    }
}
