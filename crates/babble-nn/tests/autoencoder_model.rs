//! The autoencoder model of Table 3.1 as the MTRNN sees it: 15 features scaled to [0.1, 0.9] on
//! the training images (§3.3.3), decoding inverts the scaling, save/load round-trips bit for
//! bit, and bad designs and images are refused with the numbers in the error.

use babble_nn::Error;
use babble_nn::autoencoder::synthetic::{ToolShape, desk_images};
use babble_nn::autoencoder::{Autoencoder, AutoencoderConfig, FEATURE_HIGH, FEATURE_LOW};
use babble_nn::matrix::Matrix;

fn small() -> Autoencoder {
    let config = AutoencoderConfig {
        layers: vec![192, 48, 16, 6, 16, 48, 192],
        image_width: 16,
        image_height: 12,
        ..AutoencoderConfig::default()
    };
    Autoencoder::new(config).unwrap()
}

#[test]
fn default_design_is_table_3_1() {
    let net = Autoencoder::new(AutoencoderConfig::default()).unwrap();
    assert_eq!(net.config().layers, vec![768, 500, 250, 100, 50, 25, 15, 25, 50, 100, 250, 500, 768]);
    assert_eq!(net.config().features(), 15);
    // 2 * (768*500 + 500*250 + 250*100 + 100*50 + 50*25 + 25*15) weights plus the biases.
    let weights = 2 * (768 * 500 + 500 * 250 + 250 * 100 + 100 * 50 + 50 * 25 + 25 * 15);
    let biases: usize = net.config().layers[1..].iter().sum();
    assert_eq!(net.parameters().len(), weights + biases);
    let images = desk_images(3, 32, 24, &[ToolShape::Tee], 1);
    assert_eq!(net.encode(&images).unwrap().shape(), (3, 15));
}

#[test]
fn features_span_exactly_the_scaled_range_on_the_fitting_images() {
    let mut net = small();
    let images = desk_images(40, 16, 12, &[ToolShape::Bar, ToolShape::Tee], 2);
    assert!(
        matches!(net.features(&images), Err(Error::InvalidParameter { .. })),
        "scaling must be fitted first"
    );
    net.fit_scaling(&images).unwrap();
    let f = net.features(&images).unwrap();
    assert_eq!(f.shape(), (40, 6));
    for j in 0..6 {
        let col: Vec<f64> = (0..40).map(|i| f[(i, j)]).collect();
        let (lo, hi) = col.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(
            (lo - FEATURE_LOW).abs() < 1e-12 && (hi - FEATURE_HIGH).abs() < 1e-12,
            "feature {j}: [{lo}, {hi}]"
        );
    }
    let direct = net.reconstruct(&images).unwrap();
    let via_features = net.images_from_features(&f).unwrap();
    let diff =
        direct.as_slice().iter().zip(via_features.as_slice()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-12, "decoding scaled features must undo the scaling: {diff:e}");
}

#[test]
fn save_and_load_round_trip_bit_for_bit() {
    let mut net = small();
    let images = desk_images(10, 16, 12, &[ToolShape::Ell], 3);
    net.fit_scaling(&images).unwrap();
    let dir = tempfile::tempdir().unwrap();
    net.save(dir.path()).unwrap();
    let back = Autoencoder::load(dir.path()).unwrap();
    assert_eq!(back.parameters(), net.parameters());
    assert_eq!(back.scaling(), net.scaling());
    assert_eq!(back.config(), net.config());
    assert_eq!(back.features(&images).unwrap(), net.features(&images).unwrap());
}

#[test]
fn loading_a_mismatched_model_names_the_file_and_tensor() {
    let net = small();
    let dir = tempfile::tempdir().unwrap();
    net.save(dir.path()).unwrap();
    let json = std::fs::read_to_string(dir.path().join("autoencoder.json")).unwrap();
    std::fs::write(dir.path().join("autoencoder.json"), json.replace("48", "47")).unwrap();
    let err = Autoencoder::load(dir.path()).unwrap_err();
    assert!(matches!(&err, Error::ModelFile { reason, .. } if reason.contains("layer0.weight")), "{err}");
    assert!(matches!(Autoencoder::load(&dir.path().join("missing")), Err(Error::ModelFile { .. })));
}

#[test]
fn bad_designs_and_images_are_refused() {
    let odd = AutoencoderConfig { layers: vec![768, 15, 768, 768], ..AutoencoderConfig::default() };
    assert!(matches!(Autoencoder::new(odd), Err(Error::InvalidParameter { .. })));
    let wrong_input = AutoencoderConfig { layers: vec![700, 15, 768], ..AutoencoderConfig::default() };
    assert!(matches!(Autoencoder::new(wrong_input), Err(Error::InvalidParameter { .. })));
    let net = small();
    assert!(matches!(
        net.encode(&Matrix::filled(2, 768, 0.5)),
        Err(Error::Shape { expected: 192, actual: 768, .. })
    ));
    let mut negative = Matrix::filled(2, 192, 0.5);
    negative[(0, 3)] = -0.1;
    assert!(matches!(net.reconstruction_mse(&negative), Err(Error::OutOfRange { index: 3, .. })));
    assert!(matches!(net.loss(&Matrix::zeros(0, 192)), Err(Error::EmptyData { .. })));
    assert!(matches!(net.decode(&Matrix::zeros(1, 5)), Err(Error::Shape { expected: 6, actual: 5, .. })));
}
