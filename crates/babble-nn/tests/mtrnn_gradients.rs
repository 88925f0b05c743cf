//! BPTT is the exact gradient: every hand-written derivative of the MTRNN / S-MTRNN loss
//! (weights, biases, Cs(0), Ce(0), PB; every input mode; weighted errors) agrees with central
//! finite differences in f64 to a relative error below 1e-6.

mod common;

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{
    Batch, InitConfig, InputMode, MtrnnModel, MtrnnParams, MtrnnSpec, Sequence, Workspace, backward, forward,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A small MTRNN with the Table 2.3 connectivity: IO 3 (tau 2), Cf 4 (tau 3), Cs 2 (tau 6).
fn small_mtrnn() -> MtrnnSpec {
    common::mtrnn((3, 2.0), (4, 3.0), (2, 6.0))
}

/// A small S-MTRNN with the Table 2.4 connectivity: IO 3, V 3, Cf 4 (tau 3), Cs 2 (tau 6).
fn small_smtrnn() -> MtrnnSpec {
    common::smtrnn(3, (4, 3.0), (2, 6.0), 1e-2)
}

/// Three sequences of lengths 6, 4, 5 (variable lengths exercise the padding masks).
fn sequences(model: &MtrnnModel, weighted: bool, seed: u64) -> Vec<Sequence> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = model.io_activation().range();
    let n = model.n_io();
    [6usize, 4, 5]
        .iter()
        .enumerate()
        .map(|(k, &len)| {
            let data = (0..len * n).map(|_| lo + (hi - lo) * rng.random_range(0.1..0.9)).collect();
            let targets = Matrix::from_vec(len, n, data).unwrap();
            let weights = weighted.then(|| {
                Matrix::from_vec(len, n, (0..len * n).map(|_| rng.random_range(0.0..2.0)).collect()).unwrap()
            });
            Sequence { targets, weights, init_index: k }
        })
        .collect()
}

fn random_params(model: &MtrnnModel, seed: u64) -> MtrnnParams {
    let mut p = MtrnnParams::random(model, 3, &InitConfig { weight_scale: 2.0, init_scale: 1.0, seed });
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    p.b_rec.iter_mut().for_each(|b| *b = rng.random_range(-0.5..0.5));
    p.b_out.iter_mut().for_each(|b| *b = rng.random_range(-0.5..0.5));
    p
}

fn loss(model: &MtrnnModel, p: &MtrnnParams, batch: &Batch, mode: &InputMode) -> f64 {
    forward(model, p, batch, mode, &mut Workspace::new()).unwrap()
}

/// Relative error `|a - n| / (|a| + |n|)` of each tensor's connected entries, and the max.
fn check_gradients(model: &MtrnnModel, params: &MtrnnParams, batch: &Batch, mode: &InputMode) -> f64 {
    let mut ws = Workspace::new();
    forward(model, params, batch, mode, &mut ws).unwrap();
    let mut grad = params.zeros_like();
    backward(model, params, batch, &mut ws, &mut grad);
    let (mask_rec, mask_out) = model.connectivity();
    let h = 1e-5;
    let mut worst: f64 = 0.0;
    for k in 0..5 {
        let analytic = grad.tensors()[k].1.to_vec();
        let (mut diff2, mut norm2, mut count) = (0.0, 0.0, 0);
        for (i, &a) in analytic.iter().enumerate() {
            let connected = match k {
                0 => mask_rec.as_slice()[i] != 0.0,
                2 => mask_out.as_slice()[i] != 0.0,
                1 | 3 => model.spec().bias,
                _ => true,
            };
            if !connected {
                assert_eq!(a, 0.0, "unconnected entry {i} of tensor {k} has a gradient");
                continue;
            }
            let mut p = params.clone();
            p.tensors_mut()[k].1[i] += h;
            let up = loss(model, &p, batch, mode);
            p.tensors_mut()[k].1[i] -= 2.0 * h;
            let down = loss(model, &p, batch, mode);
            let numeric = (up - down) / (2.0 * h);
            diff2 += (a - numeric).powi(2);
            norm2 += (a.abs() + numeric.abs()).powi(2);
            count += 1;
        }
        if count > 0 && norm2 > 0.0 {
            let rel = (diff2 / norm2).sqrt();
            worst = worst.max(rel);
            assert!(
                rel < 1e-6,
                "tensor {} ({} entries): relative error {rel:e}",
                params.tensors()[k].0,
                count
            );
        }
    }
    assert!(grad.init.as_slice().iter().any(|g| g.abs() > 1e-8), "initial-state gradient is zero");
    worst
}

fn run(spec: MtrnnSpec, mode: InputMode, weighted: bool) {
    let model = spec.validate().unwrap();
    let params = random_params(&model, 7);
    let batch = Batch::new(&model, &sequences(&model, weighted, 3)).unwrap();
    check_gradients(&model, &params, &batch, &mode);
}

#[test]
fn mtrnn_closed_loop_gradient_matches_finite_differences() {
    run(small_mtrnn(), InputMode::ClosedLoop, false);
}

#[test]
fn mtrnn_teacher_forcing_gradient_matches_finite_differences() {
    run(small_mtrnn(), InputMode::TeacherForcing, false);
}

#[test]
fn mtrnn_mixed_input_gradient_matches_finite_differences() {
    run(small_mtrnn(), InputMode::Mix(vec![0.3, 1.0, 0.0]), false);
}

#[test]
fn mtrnn_weighted_error_gradient_matches_finite_differences() {
    run(small_mtrnn(), InputMode::Mix(vec![0.5, 0.2, 0.0]), true);
}

#[test]
fn mtrnn_with_extra_context_gradient_matches_finite_differences() {
    run(small_mtrnn().with_extra_context(2, 4.0), InputMode::ClosedLoop, true);
    run(small_mtrnn().with_extra_context(2, 4.0), InputMode::TeacherForcing, false);
}

#[test]
fn mtrnn_with_parametric_bias_gradient_matches_finite_differences() {
    run(small_mtrnn().with_parametric_bias(2), InputMode::ClosedLoop, true);
    run(small_mtrnn().with_parametric_bias(2), InputMode::Mix(vec![0.5, 0.5, 0.5]), false);
}

#[test]
fn mtrnn_with_extra_context_and_pb_gradient_matches_finite_differences() {
    run(small_mtrnn().with_extra_context(2, 4.0).with_parametric_bias(1), InputMode::ClosedLoop, false);
}

#[test]
fn smtrnn_likelihood_gradient_matches_finite_differences() {
    run(small_smtrnn(), InputMode::ClosedLoop, false);
    run(small_smtrnn(), InputMode::TeacherForcing, true);
    run(small_smtrnn(), InputMode::Mix(vec![0.2, 0.7, 1.0]), false);
}

#[test]
fn smtrnn_with_extra_context_and_pb_gradient_matches_finite_differences() {
    run(small_smtrnn().with_extra_context(2, 4.0).with_parametric_bias(2), InputMode::ClosedLoop, true);
}

#[test]
fn mtrnn_without_bias_has_zero_bias_gradient_and_exact_weights() {
    let mut spec = small_mtrnn();
    spec.bias = false;
    let model = spec.validate().unwrap();
    let mut params = random_params(&model, 11);
    params.b_rec.fill(0.0);
    let batch = Batch::new(&model, &sequences(&model, false, 5)).unwrap();
    let mut ws = Workspace::new();
    forward(&model, &params, &batch, &InputMode::ClosedLoop, &mut ws).unwrap();
    let mut grad = params.zeros_like();
    backward(&model, &params, &batch, &mut ws, &mut grad);
    assert!(grad.b_rec.iter().all(|&g| g == 0.0));
    check_gradients(&model, &params, &batch, &InputMode::ClosedLoop);
}

#[test]
fn single_sequence_gradient_matches_finite_differences() {
    // Batch 1 takes the matrix-vector paths instead of the gemm (the fused MTRNN step, the
    // single-sequence S-MTRNN step with Ce and PB).
    for spec in [
        small_mtrnn().with_extra_context(2, 4.0),
        small_smtrnn().with_parametric_bias(2),
        small_smtrnn().with_extra_context(2, 4.0).with_parametric_bias(1),
    ] {
        let model = spec.validate().unwrap();
        let params = random_params(&model, 13);
        let batch = Batch::new(&model, &sequences(&model, true, 8)[..1]).unwrap();
        check_gradients(&model, &params, &batch, &InputMode::Mix(vec![0.3, 0.0, 0.6]));
    }
}
