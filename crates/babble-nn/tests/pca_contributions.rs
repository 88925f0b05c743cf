//! PCA recovers known principal axes, variances and contribution ratios (Table 3.3's analyses
//! rely on them), projects onto them, and refuses degenerate input.

use babble_nn::Error;
use babble_nn::matrix::Matrix;
use babble_nn::pca::Pca;

/// Rows `±3 u1, ±2 u2, ±1 u3` (+ an offset) for an orthonormal rotated basis `u`: the scatter is
/// `2 (9 u1 u1^T + 4 u2 u2^T + u3 u3^T)`, so the variances are `2 * (9, 4, 1) / 5` and the
/// contribution ratios exactly `9/14, 4/14, 1/14`.
fn known() -> (Matrix, [[f64; 3]; 3]) {
    let (c, s) = (0.6_f64, 0.8_f64);
    let u = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]];
    let offset = [1.0, -2.0, 0.5];
    let mut rows = Vec::new();
    for (k, scale) in [3.0, 2.0, 1.0].iter().enumerate() {
        for sign in [1.0, -1.0] {
            rows.push((0..3).map(|i| offset[i] + sign * scale * u[k][i]).collect::<Vec<f64>>());
        }
    }
    let refs: Vec<&[f64]> = rows.iter().map(Vec::as_slice).collect();
    (Matrix::from_rows(&refs), u)
}

#[test]
fn pca_recovers_known_axes_variances_and_contribution_ratios() {
    let (data, u) = known();
    let pca = Pca::fit(&data).unwrap();
    let want = [9.0 / 14.0, 4.0 / 14.0, 1.0 / 14.0];
    for (got, want) in pca.contribution_ratios().iter().zip(want) {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
    for (got, want) in pca.variances().iter().zip([18.0 / 5.0, 8.0 / 5.0, 2.0 / 5.0]) {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
    for (k, axis) in u.iter().enumerate() {
        let dot: f64 = pca.components().row(k).iter().zip(axis).map(|(a, b)| a * b).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-12, "component {k} misaligned: |dot| = {}", dot.abs());
    }
    let cumulative = pca.cumulative_contribution_ratios();
    assert!((cumulative[2] - 1.0).abs() < 1e-12);
    assert!((pca.mean()[1] + 2.0).abs() < 1e-12);
}

#[test]
fn projection_gives_the_scores_along_each_axis() {
    let (data, _) = known();
    let pca = Pca::fit(&data).unwrap();
    let scores = pca.project(&data, 2).unwrap();
    assert_eq!(scores.shape(), (6, 2));
    // Row 0 is +3 u1: score ±3 on PC1, 0 on PC2.
    assert!((scores[(0, 0)].abs() - 3.0).abs() < 1e-12);
    assert!(scores[(0, 1)].abs() < 1e-12);
    assert!((scores[(2, 1)].abs() - 2.0).abs() < 1e-12);
}

#[test]
fn pca_refuses_degenerate_input() {
    assert!(matches!(Pca::fit(&Matrix::zeros(1, 3)), Err(Error::EmptyData { .. })));
    let mut nan = Matrix::zeros(3, 2);
    nan[(1, 1)] = f64::NAN;
    assert!(matches!(Pca::fit(&nan), Err(Error::OutOfRange { index: 3, .. })));
    let (data, _) = known();
    let pca = Pca::fit(&data).unwrap();
    assert!(matches!(pca.project(&Matrix::zeros(2, 4), 1), Err(Error::Shape { expected: 3, actual: 4, .. })));
    assert!(matches!(pca.project(&data, 4), Err(Error::InvalidParameter { .. })));
    let constant = Matrix::filled(4, 2, 1.0);
    assert_eq!(Pca::fit(&constant).unwrap().contribution_ratios(), vec![0.0, 0.0]);
}
