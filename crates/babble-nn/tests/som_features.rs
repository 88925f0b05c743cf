//! The self-organising map of §3.5.1 behaves as Kohonen's algorithm should: eq. 3.5 features
//! are a normalised soft assignment, reference vectors settle on well-separated clusters, a
//! line of units orders itself along one-dimensional data, training is deterministic, and bad
//! input is refused.

use babble_nn::Error;
use babble_nn::matrix::Matrix;
use babble_nn::som::{Som, SomParams};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn eq_3_5_features_match_a_hand_computation() {
    let weights = Matrix::from_rows(&[&[0.0, 0.0], &[1.0, 0.0], &[0.0, 2.0], &[1.0, 1.0]]);
    let som = Som::from_parts(2, 2, weights, 0.5).unwrap();
    let v = Matrix::from_rows(&[&[0.5, 0.5]]);
    let p = som.features(&v).unwrap();
    // |w_i - v|^2 = 0.5, 0.5, 2.5, 0.5; p_i = exp(-d_i / 0.5) / sum_j exp(-d_j / 0.5).
    let e: Vec<f64> = [0.5_f64, 0.5, 2.5, 0.5].iter().map(|d| (-d / 0.5).exp()).collect();
    let z: f64 = e.iter().sum();
    for (i, &ei) in e.iter().enumerate() {
        assert!((p[(0, i)] - ei / z).abs() < 1e-15, "p_{i} = {} vs {}", p[(0, i)], ei / z);
    }
    let recovered = som.reconstruct(&v).unwrap();
    let want_x = (e[1] + e[3]) / z;
    assert!((recovered[(0, 0)] - want_x).abs() < 1e-15);
}

fn clusters(n_per: usize, seed: u64) -> (Matrix, Vec<[f64; 2]>) {
    let centres = vec![[0.0, 0.0], [10.0, 0.0], [0.0, 10.0], [10.0, 10.0]];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut data = Matrix::zeros(4 * n_per, 2);
    for i in 0..4 * n_per {
        let c = centres[i % 4];
        data.row_mut(i)
            .copy_from_slice(&[c[0] + rng.random_range(-0.5..0.5), c[1] + rng.random_range(-0.5..0.5)]);
    }
    (data, centres)
}

#[test]
fn reference_vectors_settle_on_separated_clusters() {
    let (data, centres) = clusters(50, 1);
    // A final radius of 0.2 grid units leaves neighbours a pull of exp(-1 / 0.08) ~ 4e-6, so
    // each unit ends on its own cluster's mean.
    let params = SomParams { rows: 2, cols: 2, epochs: 30, final_radius: 0.2, ..SomParams::default() };
    let som = Som::train(&data, &params).unwrap();
    for c in &centres {
        let nearest = (0..4)
            .map(|u| {
                let w = som.reference_vectors().row(u);
                ((w[0] - c[0]).powi(2) + (w[1] - c[1]).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.5, "cluster {c:?}: nearest reference vector {nearest} away");
    }
    // Points spread uniformly in a 1 x 1 square around their centre: E|v - c|^2 = 2/12.
    let qe = som.quantization_error(&data).unwrap();
    assert!(qe < 0.25, "quantisation error {qe}");
    assert_eq!(som.sigma(), qe, "default sigma is the quantisation error");
    let p = som.features(&data).unwrap();
    for i in 0..data.rows() {
        assert!((p.row(i).iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn a_line_of_units_orders_itself_along_one_dimensional_data() {
    let data = Matrix::from_vec(101, 1, (0..=100).map(|i| i as f64 / 100.0).collect()).unwrap();
    let som = Som::train(&data, &SomParams { rows: 1, cols: 6, epochs: 40, ..SomParams::default() }).unwrap();
    let w: Vec<f64> = (0..6).map(|u| som.reference_vectors()[(u, 0)]).collect();
    let increasing = w.windows(2).all(|p| p[1] > p[0]);
    let decreasing = w.windows(2).all(|p| p[1] < p[0]);
    assert!(increasing || decreasing, "topological order lost: {w:?}");
    let mapped = som.map(&data).unwrap();
    assert_eq!(mapped.len(), 101);
    assert!(mapped.iter().all(|&(r, c)| r == 0 && c < 6));
}

#[test]
fn som_training_is_deterministic_and_seed_dependent() {
    let (data, _) = clusters(20, 2);
    let params = SomParams { rows: 3, cols: 3, epochs: 5, ..SomParams::default() };
    let a = Som::train(&data, &params).unwrap();
    assert_eq!(a, Som::train(&data, &params).unwrap());
    let b = Som::train(&data, &SomParams { seed: 99, ..params }).unwrap();
    assert_ne!(a.reference_vectors(), b.reference_vectors());
}

#[test]
fn som_refuses_bad_input() {
    let empty = Matrix::zeros(0, 3);
    assert!(matches!(Som::train(&empty, &SomParams::default()), Err(Error::EmptyData { .. })));
    let (data, _) = clusters(5, 3);
    let som = Som::train(&data, &SomParams { rows: 2, cols: 2, ..SomParams::default() }).unwrap();
    assert!(matches!(som.features(&Matrix::zeros(1, 3)), Err(Error::Shape { expected: 2, actual: 3, .. })));
    let bad = SomParams { rows: 0, ..SomParams::default() };
    assert!(matches!(Som::train(&data, &bad), Err(Error::InvalidParameter { .. })));
}
