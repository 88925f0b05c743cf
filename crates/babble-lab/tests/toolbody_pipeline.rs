//! The chapter-3 pipeline's contracts: the modulated network starts as the body model (§3.2.2,
//! the body's weights and `Cs(0)` copied and frozen), grasping motions reuse their
//! non-grasping twin's `Cs(0)`, only the Ce weights and `Ce(0)` train, and bad input (a
//! target image of the wrong size, `st` outside the sequence, a network of another preset) is
//! refused with an error naming the numbers.

use babble_lab::toolbody::GenerationConfig;
use babble_lab::toolbody::generation::check_modulated;
use babble_lab::toolbody::model::TrainSettings;
use babble_lab::toolbody::{Goal, Modulator, embed_body, infer_motion, modulation, twin_index};
use babble_nn::autoencoder::{Autoencoder, AutoencoderConfig};
use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{InitConfig, InitialState, MtrnnParams, MtrnnSpec, generate};
use babble_table::{Motion, ToolKind};

fn body(n: usize) -> (babble_nn::mtrnn::MtrnnModel, MtrnnParams) {
    let model = MtrnnSpec::ch3_body().validate().unwrap();
    let params = MtrnnParams::random(&model, n, &InitConfig { seed: 3, ..InitConfig::default() });
    (model, params)
}

/// A smooth 30 x 19 sequence inside (0, 1).
fn sequence(phase: f64) -> Matrix {
    let mut m = Matrix::zeros(30, 19);
    for t in 0..30 {
        for i in 0..19 {
            m[(t, i)] = 0.5 + 0.3 * ((t as f64) * 0.2 + i as f64 * 0.3 + phase).sin();
        }
    }
    m
}

#[test]
fn grasping_motions_map_to_their_non_grasping_twins() {
    let all = Motion::all_for(ToolKind::I);
    let body: Vec<Motion> = all.iter().copied().filter(|m| !m.grasp).collect();
    let twin = twin_index(&body, &all).unwrap();
    // Motion::all_for lists the 64 non-grasping motions first, then the same 64 grasping.
    for (k, &j) in twin.iter().enumerate() {
        assert_eq!(j, k % 64);
        assert_eq!(Motion { grasp: false, ..all[k] }, body[j]);
    }
}

#[test]
fn modulated_network_with_silent_ce_reproduces_the_body_model() {
    let (bm, bp) = body(2);
    let (model, mut params) = embed_body(&bm, &bp, Modulator::Ce, &[0, 1, 0, 1], 9).unwrap();
    // Silence Ce -> body (columns of the ce inputs in the body rows): the body model remains.
    let ce = model.contexts().iter().find(|c| c.kind == babble_nn::mtrnn::GroupKind::ExtraContext).unwrap();
    let cols = model.n_io() + ce.ctx.start..model.n_io() + ce.ctx.end;
    for r in 0..bp.w_rec.rows() {
        params.w_rec.row_mut(r)[cols.clone()].fill(0.0);
    }
    let x0 = sequence(0.0).row(0).to_vec();
    let a = generate(&bm, &bp, InitialState::Sequence(1), &x0, 30).unwrap().outputs;
    let b = generate(&model, &params, InitialState::Sequence(3), &x0, 30).unwrap().outputs;
    for (u, v) in a.as_slice().iter().zip(b.as_slice()) {
        assert!((u - v).abs() < 1e-12, "{u} vs {v}");
    }
}

#[test]
fn modulation_training_changes_only_ce_weights_and_ce0() {
    let (bm, bp) = body(2);
    let (model, params) = embed_body(&bm, &bp, Modulator::Ce, &[0, 1, 0, 1], 9).unwrap();
    let seqs: Vec<Matrix> = (0..4).map(|k| sequence(k as f64)).collect();
    let settings = TrainSettings { iterations: 5, record_every: 0, ..TrainSettings::default() };
    let t = modulation(model, params.clone(), Modulator::Ce, &seqs, &settings, &mut |_, _| {}).unwrap();
    let (rows, cols) = (bp.w_rec.rows(), bp.w_rec.cols());
    for r in 0..rows {
        assert_eq!(&t.params.w_rec.row(r)[..cols], bp.w_rec.row(r), "body row {r} changed");
    }
    assert_eq!(&t.params.b_rec[..rows], &bp.b_rec[..]);
    for (k, twin) in [0, 1, 0, 1].iter().enumerate() {
        assert_eq!(&t.params.init.row(k)[..5], bp.init.row(*twin), "Cs(0) of row {k}");
    }
    assert_ne!(t.params.init.row(0)[5..], params.init.row(0)[5..], "Ce(0) did not train");
}

#[test]
fn another_preset_is_refused() {
    let ch2 = MtrnnSpec::ch2().validate().unwrap();
    let p = MtrnnParams::random(&ch2, 1, &InitConfig::default());
    let e = embed_body(&ch2, &p, Modulator::Ce, &[0], 0).unwrap_err().to_string();
    assert!(e.contains("ch3-body"), "{e}");
    let (bm, bp) = body(1);
    let e = check_modulated(&bm).unwrap_err().to_string();
    assert!(e.contains("ch3"), "{e}");
    let goal = Goal::new(vec![0.5; 19], vec![0.5; 15], 30, 30).unwrap();
    assert!(infer_motion(&bm, &bp, &goal, &GenerationConfig::default()).is_err());
}

#[test]
fn target_step_outside_the_sequence_is_refused() {
    for st in [0, 1, 31] {
        let e = Goal::new(vec![0.5; 19], vec![0.5; 15], st, 30).unwrap_err().to_string();
        assert!(e.contains(&format!("st = {st}")) && e.contains("2..=30"), "{e}");
    }
    assert!(Goal::new(vec![0.5; 19], vec![0.5; 15], 8, 30).is_ok());
}

#[test]
fn target_image_of_the_wrong_size_is_refused() {
    let config = AutoencoderConfig { layers: vec![768, 15, 768], ..AutoencoderConfig::default() };
    let ae = Autoencoder::new(config).unwrap();
    let good = vec![0.5; 768];
    let e = Goal::from_images(&ae, [0.5; 3], &good, 0.4, &[0.5; 320], 30, 30).unwrap_err().to_string();
    assert!(e.contains("target image has 320 pixels, expected 768 (32 x 24)"), "{e}");
}

#[test]
fn executing_a_recorded_motion_as_generated_output_replays_the_recording() {
    use babble_lab::toolbody::{ToolData, execute};
    use babble_table::{TableModel, WorldParams};
    // Motion 64 + 21: a grasping motion; features are irrelevant to execution (0.5 here).
    let world = WorldParams::default();
    let data = ToolData::generate(ToolKind::T, &[85], &world, 0).unwrap();
    let features = Matrix::filled(data.steps, 15, 0.5);
    let outputs = data.sequence(0, &features);
    let table = TableModel::new(world.clone()).unwrap();
    let rec = execute(&table, data.scene(0, &world), &outputs).unwrap();
    let (a, b) = (rec.object_pose.last().unwrap(), data.object_at(0, data.steps - 1));
    assert!((a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9, "replayed {a:?}, recorded {b:?}");
    let recorded_grasp: Vec<f64> = (0..data.steps).map(|t| data.grasp[t]).collect();
    assert_eq!(rec.grasp, recorded_grasp, "the commanded grasp signal grasps when the recording did");
}
