//! The full-size crank fine-tuning of Figure 2.6 (`babble run-cell`'s `fig2.6` crank cells),
//! single-threaded: one iteration as the cells run it (the 979-sample teaching signal,
//! direct learning's weights for seed 0, plain gradient descent at the cells' alpha, closed
//! loop: `taskbody::fine_tune_config`), and one of the closed-loop checks run every 1,000
//! iterations (generation and the offline run on the arm). A cell's cost per iteration is
//! the first plus a thousandth of the second. Run with `cargo bench -p babble-lab --bench
//! fine_tune`.

use babble_lab::dataset::SequenceSet;
use babble_lab::taskbody::{Sizes, execute_generated, fine_tune_config};
use babble_lab::tasks::{Task, demonstration};
use babble_lab::training::{TrainedModel, fresh_model, nn_sequences};
use babble_nn::mtrnn::{Batch, Trainer};

fn main() {
    divan::main();
}

/// The full-size crank, its teaching signal and the direct-learning start of seed 0.
fn crank() -> (Sizes, Task, SequenceSet, TrainedModel) {
    let sizes = Sizes::full();
    let task = sizes.crank();
    let teaching = demonstration(&task, &sizes.demo()).unwrap();
    let start = fresh_model(&teaching, &sizes.tuning(0)).unwrap();
    (sizes, task, teaching, start)
}

#[divan::bench(sample_count = 200)]
fn crank_fine_tune_iteration(bencher: divan::Bencher) {
    let (sizes, _, teaching, start) = crank();
    let batch = Batch::new(&start.model, &nn_sequences(&teaching, 0)).unwrap();
    let mut trainer = Trainer::new(&start.model, start.params, fine_tune_config(&sizes)).unwrap();
    bencher.bench_local(|| trainer.iterate(&batch).unwrap());
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn crank_check(bencher: divan::Bencher) {
    let (sizes, task, teaching, start) = crank();
    let demo = sizes.demo();
    bencher.bench_local(|| execute_generated(&task, &demo, &start, &teaching).unwrap());
}
