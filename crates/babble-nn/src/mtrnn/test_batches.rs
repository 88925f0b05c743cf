//! Test data shared by the fused-pass tests of [`super::forward`] and [`super::bptt`].

use super::{Batch, MtrnnModel, Sequence};
use crate::matrix::Matrix;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Four weighted sequences of lengths 9, 5, 7, 9 strictly inside the sigmoid's range, some
/// weights exactly 0.
pub(crate) fn weighted_batch(model: &MtrnnModel, seed: u64) -> Batch {
    Batch::new(model, &weighted_sequences(model, seed)).unwrap()
}

/// The sequences of [`weighted_batch`].
pub(crate) fn weighted_sequences(model: &MtrnnModel, seed: u64) -> Vec<Sequence> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = model.n_io();
    [9usize, 5, 7, 9]
        .iter()
        .enumerate()
        .map(|(k, &len)| {
            let data = (0..len * n).map(|_| rng.random_range(0.1..0.9)).collect();
            let w = (0..len * n).map(|_| rng.random_range(-0.5f64..2.0).max(0.0)).collect();
            Sequence {
                targets: Matrix::from_vec(len, n, data).unwrap(),
                weights: Some(Matrix::from_vec(len, n, w).unwrap()),
                init_index: k,
            }
        })
        .collect()
}
