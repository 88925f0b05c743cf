//! Contracts of the MTRNN API beyond the gradient: a saved and reloaded network reproduces
//! its outputs bit for bit; runs are deterministic; bad input is refused with the field and
//! the numbers; divergence stops with the iteration and keeps the last good parameters;
//! frozen parameter groups (§3.2.2: body fixed, only Ce trained) do not move; fine-tuning can
//! add initial states for new sequences; online generation takes outside inputs.

use babble_nn::Error;
use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{
    Batch, InitConfig, InitialState, InputMode, MtrnnParams, MtrnnSpec, Sequence, TrainConfig, Trainable,
    Trainer, generate, io,
};
use babble_nn::optim::{Method, OptimiserConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn wave(len: usize, width: usize, phase: f64, lo: f64, hi: f64) -> Matrix {
    let (mid, amp) = ((lo + hi) / 2.0, 0.3 * (hi - lo));
    let data =
        (0..len * width).map(|k| mid + amp * ((k / width) as f64 * 0.3 + (k % width) as f64 + phase).sin());
    Matrix::from_vec(len, width, data.collect()).unwrap()
}

fn ch3_data(n: usize) -> Vec<Sequence> {
    (0..n).map(|k| Sequence::new(wave(12, 19, k as f64, 0.0, 1.0), k)).collect()
}

#[test]
fn saved_and_loaded_network_reproduces_outputs_exactly() {
    for spec in [MtrnnSpec::ch3(), MtrnnSpec::ch2_smtrnn(), MtrnnSpec::ch3_pb()] {
        let model = spec.validate().unwrap();
        let params = MtrnnParams::random(&model, 3, &InitConfig { seed: 5, ..Default::default() });
        let dir = tempfile::tempdir().unwrap();
        let (w, c) = (dir.path().join("net.safetensors"), dir.path().join("net.json"));
        io::save(&model, &params, &w, &c).unwrap();
        let (model2, params2) = io::load(&w, &c).unwrap();
        assert_eq!(model2.spec(), model.spec());
        assert_eq!(params2, params);
        let (lo, hi) = model.io_activation().range();
        let x0 = wave(1, model.n_io(), 0.0, lo, hi);
        let a = generate(&model, &params, InitialState::Sequence(2), x0.row(0), 30).unwrap();
        let b = generate(&model2, &params2, InitialState::Sequence(2), x0.row(0), 30).unwrap();
        assert_eq!(a, b);
    }
}

#[test]
fn loading_a_corrupt_weight_file_names_the_file() {
    let model = MtrnnSpec::ch2().validate().unwrap();
    let params = MtrnnParams::random(&model, 1, &InitConfig::default());
    let dir = tempfile::tempdir().unwrap();
    let (w, c) = (dir.path().join("net.safetensors"), dir.path().join("net.json"));
    io::save(&model, &params, &w, &c).unwrap();
    std::fs::write(&w, b"not a safetensors file").unwrap();
    let e = io::load(&w, &c).unwrap_err().to_string();
    assert!(e.contains("net.safetensors"), "{e}");
}

#[test]
fn training_twice_from_the_same_seed_is_bit_identical() {
    let model = MtrnnSpec::ch3().validate().unwrap();
    let batch = Batch::new(&model, &ch3_data(4)).unwrap();
    let run = || {
        let params = MtrnnParams::random(&model, 4, &InitConfig { seed: 3, ..Default::default() });
        let mut t = Trainer::new(&model, params, TrainConfig::default()).unwrap();
        let losses: Vec<f64> = (0..5).map(|_| t.iterate(&batch).unwrap()).collect();
        (losses, t.into_params())
    };
    assert_eq!(run(), run());
}

#[test]
fn data_of_the_wrong_width_is_refused_with_both_sizes() {
    let model = MtrnnSpec::ch2().validate().unwrap();
    let e = Batch::new(&model, &[Sequence::new(wave(10, 23, 0.0, 0.0, 1.0), 0)]).unwrap_err();
    assert!(matches!(e, Error::Shape { expected: 24, actual: 23, .. }), "{e}");
}

#[test]
fn data_outside_the_activation_range_is_refused_with_the_position_and_value() {
    let model = MtrnnSpec::ch2().validate().unwrap();
    let mut m = wave(10, 24, 0.0, 0.0, 1.0);
    m[(3, 5)] = 1.0;
    let e = Batch::new(&model, &[Sequence::new(m, 0)]).unwrap_err().to_string();
    assert!(e.contains("targets[3][5]") && e.contains("(0, 1)"), "{e}");
    let smtrnn = MtrnnSpec::ch2_smtrnn().validate().unwrap();
    let mut m = wave(10, 11, 0.0, -1.0, 1.0);
    m[(0, 0)] = -1.5;
    let e = Batch::new(&smtrnn, &[Sequence::new(m, 0)]).unwrap_err().to_string();
    assert!(e.contains("-1.5") && e.contains("(-1, 1)"), "{e}");
}

#[test]
fn unknown_config_fields_and_bad_presets_are_refused() {
    let mut json: serde_json::Value = serde_json::to_value(MtrnnSpec::ch2()).unwrap();
    json["grups"] = serde_json::json!([]);
    assert!(serde_json::from_value::<MtrnnSpec>(json).unwrap_err().to_string().contains("grups"));
    assert!(MtrnnSpec::preset("ch9").unwrap_err().to_string().contains("ch9"));
}

#[test]
fn divergence_stops_with_the_iteration_and_keeps_the_last_good_parameters() {
    let model = MtrnnSpec::ch3().validate().unwrap();
    let batch = Batch::new(&model, &ch3_data(3)).unwrap();
    let params = MtrnnParams::random(&model, 3, &InitConfig::default());
    // alpha = 1e308 makes alpha * g overflow to inf in the first update.
    let optimiser = OptimiserConfig {
        method: Method::GradientDescent,
        learning_rate: 1e308,
        init_learning_rate: 1e308,
        clip_norm: None,
    };
    let mut t =
        Trainer::new(&model, params.clone(), TrainConfig { optimiser, ..Default::default() }).unwrap();
    match t.iterate(&batch) {
        Err(Error::Diverged { iteration: 0, what }) => assert_eq!(what, "parameters"),
        other => panic!("expected divergence at iteration 0, got {other:?}"),
    }
    assert_eq!(t.params(), &params);
    assert_eq!(t.iteration(), 0);
}

#[test]
fn training_only_ce_keeps_the_body_model_and_cs0_fixed() {
    let model = MtrnnSpec::ch3().validate().unwrap();
    let batch = Batch::new(&model, &ch3_data(3)).unwrap();
    let params = MtrnnParams::random(&model, 3, &InitConfig::default());
    let config = TrainConfig { trainable: Trainable::Groups(vec!["ce".into()]), ..Default::default() };
    let mut t = Trainer::new(&model, params.clone(), config).unwrap();
    for _ in 0..5 {
        t.iterate(&batch).unwrap();
    }
    let after = t.params();
    let ce_in = model.n_io()
        + model
            .contexts()
            .iter()
            .find(|c| c.kind == babble_nn::mtrnn::GroupKind::ExtraContext)
            .unwrap()
            .ctx
            .start;
    let ce_rows = model.n_rec() - 5..model.n_rec();
    for r in 0..model.n_rec() {
        for c in 0..model.n_in() {
            let touches_ce = ce_rows.contains(&r) || (ce_in..ce_in + 5).contains(&c);
            let moved = after.w_rec[(r, c)] != params.w_rec[(r, c)];
            assert!(!moved || touches_ce, "body weight ({r}, {c}) moved");
        }
    }
    // init columns: Cs(0) first (5), then Ce(0) (5).
    for k in 0..3 {
        assert_eq!(&after.init.row(k)[..5], &params.init.row(k)[..5], "Cs(0) of sequence {k} moved");
        assert_ne!(&after.init.row(k)[5..], &params.init.row(k)[5..], "Ce(0) of sequence {k} did not move");
    }
}

#[test]
fn fine_tuning_adds_initial_states_and_keeps_the_weights() {
    let model = MtrnnSpec::ch3().validate().unwrap();
    let mut params = MtrnnParams::random(&model, 2, &InitConfig::default());
    let old = params.clone();
    params.append_initial_states(3, 1.0, &mut ChaCha8Rng::seed_from_u64(1));
    assert_eq!(params.n_sequences(), 5);
    assert_eq!(&params.init.as_slice()[..2 * model.n_init()], old.init.as_slice());
    assert_eq!(params.w_rec, old.w_rec);
    let seqs: Vec<Sequence> =
        (0..3).map(|k| Sequence::new(wave(12, 19, k as f64, 0.0, 1.0), 2 + k)).collect();
    let batch = Batch::new(&model, &seqs).unwrap();
    let mut t = Trainer::new(&model, params, TrainConfig::default()).unwrap();
    assert!(t.iterate(&batch).unwrap().is_finite());
    let bad = Batch::new(&model, &[Sequence::new(wave(12, 19, 0.0, 0.0, 1.0), 7)]).unwrap();
    let e = t.iterate(&bad).unwrap_err().to_string();
    assert!(e.contains("init_index") && e.contains('7') && e.contains('5'), "{e}");
}

#[test]
fn generator_matches_closed_loop_generation_and_takes_outside_inputs() {
    let model = MtrnnSpec::ch2().validate().unwrap();
    let params = MtrnnParams::random(&model, 2, &InitConfig::default());
    let x0 = wave(1, 24, 0.0, 0.0, 1.0);
    let offline = generate(&model, &params, InitialState::Sequence(1), x0.row(0), 8).unwrap();
    let mut g =
        babble_nn::mtrnn::Generator::new(&model, &params, InitialState::Sequence(1), x0.row(0)).unwrap();
    for t in 1..8 {
        assert_eq!(g.step(&[]).unwrap(), offline.outputs.row(t));
    }
    // Online: measured values replace the prediction in the current input; the step's own
    // prediction becomes the default next input.
    let mut free = g.clone();
    let y_online = g.step(&[(0, 0.25), (23, 0.75)]).unwrap().to_vec();
    let y_free = free.step(&[]).unwrap().to_vec();
    assert_ne!(y_online, y_free);
    assert_eq!(g.input(), &y_online[..]);
    let mut manual = free.clone();
    let mut again = free.clone();
    let a = manual.step(&[(5, 0.3)]).unwrap().to_vec();
    let b = again.step(&[(5, 0.3)]).unwrap().to_vec();
    assert_eq!(a, b);
    assert!(g.step(&[(24, 0.5)]).is_err());
}

#[test]
fn teacher_forcing_feeds_the_teaching_signal_and_mixing_interpolates() {
    let model = MtrnnSpec::ch3_body().validate().unwrap();
    let params = MtrnnParams::random(&model, 1, &InitConfig::default());
    let batch = Batch::new(&model, &[Sequence::new(wave(6, 19, 0.0, 0.0, 1.0), 0)]).unwrap();
    let mut ws = babble_nn::mtrnn::Workspace::new();
    let mix = InputMode::Mix([0.25; 19].to_vec());
    babble_nn::mtrnn::forward(&model, &params, &batch, &mix, &mut ws).unwrap();
    let (y, x, t) =
        (ws.output(19, 3, 0).to_vec(), ws.layer_input(model.n_in(), 3, 0)[..19].to_vec(), batch.target(3, 0));
    for i in 0..19 {
        assert!((x[i] - (0.25 * t[i] + 0.75 * y[i])).abs() < 1e-15);
    }
    let e = babble_nn::mtrnn::forward(&model, &params, &batch, &InputMode::Mix(vec![1.5; 19]), &mut ws)
        .unwrap_err();
    assert!(e.to_string().contains("mix[0]") && e.to_string().contains("1.5"), "{e}");
}
