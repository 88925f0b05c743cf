//! Learning claims of §2.2.1 and §3.2.3: a small MTRNN learns four distinct periodic patterns
//! and regenerates each one in closed loop from its own learned Cs(0) alone; initial-state
//! inference (eq. 3.4) from only the first and last steps of a pattern finds a code that
//! regenerates that pattern; an S-MTRNN's predicted variance tracks the noise of each dimension.

mod common;

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{
    Batch, InferenceConfig, InitConfig, InitialState, InputMode, MtrnnModel, MtrnnParams, Sequence,
    TrainConfig, Trainer, generate, infer_initial_state,
};
use babble_nn::optim::OptimiserConfig;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const LEN: usize = 38;

/// Table 2.3's structure scaled down: IO 2 (tau 2), Cf 24 (tau 4), Cs 4 (tau 16).
fn small_mtrnn() -> MtrnnModel {
    common::mtrnn((2, 2.0), (24, 4.0), (4, 16.0)).validate().unwrap()
}

/// Four periodic 2-D patterns that all start at the same point (0.5, 0.8): a circle of period
/// 10, the same circle run backwards, a figure-eight of period 10, a circle of period 20.
fn patterns() -> Vec<Matrix> {
    use std::f64::consts::TAU;
    let make = |f: &dyn Fn(f64) -> (f64, f64)| {
        let data = (0..LEN).flat_map(|t| {
            let (a, b) = f(t as f64);
            [0.5 + 0.3 * a, 0.5 + 0.3 * b]
        });
        Matrix::from_vec(LEN, 2, data.collect()).unwrap()
    };
    vec![
        make(&|t| ((TAU * t / 10.0).sin(), (TAU * t / 10.0).cos())),
        make(&|t| (-(TAU * t / 10.0).sin(), (TAU * t / 10.0).cos())),
        make(&|t| ((TAU * t / 10.0).sin(), (2.0 * TAU * t / 10.0).cos())),
        make(&|t| ((TAU * t / 20.0).sin(), (TAU * t / 20.0).cos())),
    ]
}

fn rms(a: &Matrix, b: &Matrix) -> f64 {
    let n = a.as_slice().len() as f64;
    (a.as_slice().iter().zip(b.as_slice()).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt()
}

/// Trains with teacher forcing fading to closed loop (input ratio r from 0.9 to 0), Adam.
fn train_patterns(model: &MtrnnModel, pats: &[Matrix]) -> MtrnnParams {
    let seqs: Vec<Sequence> = pats.iter().enumerate().map(|(k, p)| Sequence::new(p.clone(), k)).collect();
    let batch = Batch::new(model, &seqs).unwrap();
    let mut params = MtrnnParams::random(model, pats.len(), &InitConfig { seed: 1, ..Default::default() });
    let optimiser = OptimiserConfig { learning_rate: 0.01, init_learning_rate: 0.01, ..Default::default() };
    for (r, iterations) in [(0.9, 500), (0.5, 500), (0.2, 500), (0.0, 20000)] {
        let config = TrainConfig {
            optimiser: optimiser.clone(),
            input_mode: InputMode::Mix(vec![r; 2]),
            ..Default::default()
        };
        let mut trainer = Trainer::new(model, params, config).unwrap();
        for _ in 0..iterations {
            trainer.iterate(&batch).unwrap();
        }
        params = trainer.into_params();
    }
    params
}

#[test]
fn mtrnn_learns_four_patterns_and_regenerates_each_from_its_slow_context() {
    let model = small_mtrnn();
    let pats = patterns();
    let params = train_patterns(&model, &pats);
    for (k, p) in pats.iter().enumerate() {
        let regen = generate(&model, &params, InitialState::Sequence(k), p.row(0), LEN).unwrap();
        let errs: Vec<f64> = pats.iter().map(|q| rms(&regen.outputs, q)).collect();
        eprintln!("pattern {k}: closed-loop RMS error to each pattern {errs:.4?}");
        // Amplitude 0.3: an RMS error below 0.03 is within 10 % of the motion's size.
        assert!(errs[k] < 0.03, "pattern {k} regenerated with RMS error {:.4}", errs[k]);
        let nearest = (0..pats.len()).min_by(|&a, &b| errs[a].total_cmp(&errs[b])).unwrap();
        assert_eq!(nearest, k, "pattern {k} regenerates closer to pattern {nearest}");
    }

    // Eq. 3.4: only the first steps (T(0) as input, T(1), T(2) scored) and the last step are
    // known; two end points alone are ambiguous here (a wrong code can meet both exactly, as
    // seen when training longer). Start from the learned
    // codes perturbed by up to ±0.5, so that the optimisation, not the start, must find them.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut perturbed = params.clone();
    perturbed.init.as_mut_slice().iter_mut().for_each(|v| *v += rng.random_range(-0.5..0.5));
    for (k, p) in pats.iter().enumerate() {
        let target = Sequence::scored_at(p.clone(), 0, &[1, 2, LEN - 1], &[0, 1]);
        let start = MtrnnParams { init: perturbed.init.clone(), ..params.clone() };
        let found = infer_initial_state(&model, &start, &target, &InferenceConfig::default()).unwrap();
        let errs: Vec<f64> = pats.iter().map(|q| rms(&found.outputs, q)).collect();
        eprintln!(
            "inferred pattern {k}: from start {} loss {:.2e}, RMS to each pattern {errs:.4?}",
            found.start, found.loss
        );
        assert!(errs[k] < 0.05, "inferred code regenerates pattern {k} with RMS error {:.4}", errs[k]);
        let nearest = (0..pats.len()).min_by(|&a, &b| errs[a].total_cmp(&errs[b])).unwrap();
        assert_eq!(nearest, k, "the code inferred for pattern {k} regenerates pattern {nearest}");
    }
}

/// Table 2.4's structure scaled down: IO 3, V 3, Cf 16 (tau 4), Cs 2 (tau 20), tanh.
fn small_smtrnn() -> MtrnnModel {
    common::smtrnn(3, (16, 4.0), (2, 20.0), 1e-4).validate().unwrap()
}

#[test]
fn smtrnn_predicted_variance_tracks_the_noise_of_each_dimension() {
    use std::f64::consts::TAU;
    let model = small_smtrnn();
    let sd = [0.02, 0.05, 0.1];
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let noise: Vec<Normal<f64>> = sd.iter().map(|&s| Normal::new(0.0, s).unwrap()).collect();
    let (n_seq, len) = (12, 40);
    let seqs: Vec<Sequence> = (0..n_seq)
        .map(|k| {
            let phase = k as f64 * 0.5;
            let data = (0..len).flat_map(|t| {
                let w = TAU * t as f64 / 12.0 + phase;
                let clean = [0.5 * w.sin(), 0.5 * w.cos(), 0.4 * (2.0 * w).sin()];
                (0..3).map(|i| clean[i] + noise[i].sample(&mut rng)).collect::<Vec<_>>()
            });
            Sequence::new(Matrix::from_vec(len, 3, data.collect()).unwrap(), k)
        })
        .collect();
    let batch = Batch::new(&model, &seqs).unwrap();
    let params = MtrnnParams::random(&model, n_seq, &InitConfig { seed: 2, ..Default::default() });
    let optimiser = OptimiserConfig { learning_rate: 0.005, init_learning_rate: 0.005, ..Default::default() };
    let config = TrainConfig { optimiser, input_mode: InputMode::TeacherForcing, ..Default::default() };
    let mut trainer = Trainer::new(&model, params, config).unwrap();
    for _ in 0..4000 {
        trainer.iterate(&batch).unwrap();
    }
    let params = trainer.into_params();
    // Mean predicted variance per dimension over every step t >= 1, generated on line with the
    // measured (noisy) previous value fed in as input (teacher forcing through the Generator).
    let mut mean_v = [0.0; 3];
    for (k, seq) in seqs.iter().enumerate() {
        let mut g =
            babble_nn::mtrnn::Generator::new(&model, &params, InitialState::Sequence(k), seq.targets.row(0))
                .unwrap();
        for t in 1..len {
            let prev: Vec<(usize, f64)> =
                if t == 1 { vec![] } else { (0..3).map(|i| (i, seq.targets[(t - 1, i)])).collect() };
            g.step(&prev).unwrap();
            (0..3).for_each(|i| mean_v[i] += g.variances()[i] / ((len - 1) * n_seq) as f64);
        }
    }
    let predicted_sd: Vec<f64> = mean_v.iter().map(|v| v.sqrt()).collect();
    eprintln!("true noise sd {sd:?}, predicted sd {predicted_sd:.4?}");
    for i in 0..3 {
        let ratio = predicted_sd[i] / sd[i];
        assert!(
            (0.8..1.25).contains(&ratio),
            "dimension {i}: predicted sd {:.4} vs true {}",
            predicted_sd[i],
            sd[i]
        );
    }
    assert!(predicted_sd[0] < predicted_sd[1] && predicted_sd[1] < predicted_sd[2]);
}
