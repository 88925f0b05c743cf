//! One MTRNN training iteration (forward, BPTT, Adam update), single-threaded, at the sizes
//! of the speed targets: `ch2` 1 x 979 steps, `ch2` 150 x 30, `ch3` 256 x 30, and the
//! S-MTRNN of Table 2.4 at 15 x 30, with the training default's `f32` products; and the two
//! batched sizes with `f64` products, and the one-sequence `ch2` size with `f32-single`
//! products. Run with `cargo bench -p babble-nn --bench mtrnn`.

use babble_nn::matrix::Matrix;
use babble_nn::mtrnn::{Batch, InitConfig, MtrnnParams, MtrnnSpec, Products, Sequence, TrainConfig, Trainer};

fn main() {
    divan::main();
}

fn setup(preset: &str, batch: usize, steps: usize, products: Products) -> (Trainer, Batch) {
    let model = MtrnnSpec::preset(preset).unwrap().validate().unwrap();
    let (lo, hi) = model.io_activation().range();
    let (mid, amp, n) = ((lo + hi) / 2.0, 0.35 * (hi - lo), model.n_io());
    let seqs: Vec<Sequence> = (0..batch)
        .map(|b| {
            let data =
                (0..steps * n).map(|k| mid + amp * (0.1 * (k / n) as f64 + 0.3 * b as f64 + k as f64).sin());
            Sequence::new(Matrix::from_vec(steps, n, data.collect()).unwrap(), b)
        })
        .collect();
    let data = Batch::new(&model, &seqs).unwrap();
    let params = MtrnnParams::random(&model, batch, &InitConfig::default());
    let config = TrainConfig { products, ..TrainConfig::default() };
    (Trainer::new(&model, params, config).unwrap(), data)
}

#[divan::bench(args = [("ch2", 1, 979), ("ch2", 150, 30), ("ch3", 256, 30), ("ch2-smtrnn", 15, 30)])]
fn train_iteration(bencher: divan::Bencher, (preset, batch, steps): (&str, usize, usize)) {
    let (mut trainer, data) = setup(preset, batch, steps, Products::F32);
    bencher.bench_local(|| trainer.iterate(&data).unwrap());
}

#[divan::bench(args = [("ch2", 150, 30), ("ch3", 256, 30)])]
fn train_iteration_f64_products(bencher: divan::Bencher, (preset, batch, steps): (&str, usize, usize)) {
    let (mut trainer, data) = setup(preset, batch, steps, Products::F64);
    bencher.bench_local(|| trainer.iterate(&data).unwrap());
}

#[divan::bench(args = [("ch2", 1, 979)])]
fn train_iteration_f32_single_products(
    bencher: divan::Bencher,
    (preset, batch, steps): (&str, usize, usize),
) {
    let (mut trainer, data) = setup(preset, batch, steps, Products::F32Single);
    bencher.bench_local(|| trainer.iterate(&data).unwrap());
}
