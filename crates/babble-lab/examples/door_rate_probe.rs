//! Figure 2.6's door fine-tuning at several plain-GD learning rates, from the cached body of
//! (CONDITION, SEED) in a run folder: the MSE, largest angle and completed cycles at every check
//! (every 1,000 iterations, full-size door: 30 cycles, 1,339 samples, `passive-rich`), up to
//! ITERS iterations or the first success.
//!
//! `cargo run --release -p babble-lab --example door_rate_probe -- RUN CONDITION SEED ITERS LR...`
//! (e.g. `docs/runs/ch2-passive-rich ap1 0 20000 3e-3 1e-3 3e-4`). Artefacts the run's cache lacks
//! (a pre-training, the teaching signal) are computed into it, as a cell would.

use babble_lab::reproduce::{ArtefactCache, Context, Settings, Silent};
use babble_lab::taskbody::{
    Condition, Sizes, TaskKind, fine_tune_until_success, pretrained, teaching_signal,
};
use babble_lab::training::{fine_tune_start, fresh_model};

fn main() -> babble_lab::error::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let usage = || babble_lab::error::Error::data("door_rate_probe", "usage: RUN CONDITION SEED ITERS LR...");
    if a.len() < 5 {
        return Err(usage());
    }
    let condition = Condition::parse(&a[1]).ok_or_else(usage)?;
    let seed: u64 = a[2].parse().map_err(|_| usage())?;
    let iterations: usize = a[3].parse().map_err(|_| usage())?;
    let rates: Vec<f64> = a[4..].iter().map(|s| s.parse().map_err(|_| usage())).collect::<Result<_, _>>()?;
    let settings = Settings::new(false, None, Vec::new());
    let cache = ArtefactCache::new(std::path::Path::new(&a[0]).join("cache"));
    let ctx = Context { settings: &settings, cache: &cache, progress: &Silent };
    let base = Sizes::for_settings(&settings).for_task(TaskKind::Door);
    let task = base.task(TaskKind::Door);
    let teaching = teaching_signal(&ctx, TaskKind::Door, &task, &base.demo())?;
    for lr in rates {
        let mut sizes = base.clone();
        sizes.max_iterations = iterations;
        sizes.fine_tune_optimiser.learning_rate = lr;
        sizes.fine_tune_optimiser.init_learning_rate = lr;
        let tune = sizes.tuning(seed);
        let start = match sizes.babbling(condition, seed) {
            Some(b) => fine_tune_start(&pretrained(&ctx, &b, &sizes.pretraining(&b))?.0, &teaching, &tune)?,
            None => fresh_model(&teaching, &tune)?,
        };
        let t = std::time::Instant::now();
        let mut line = Vec::new();
        let outcome = fine_tune_until_success(start, &teaching, &task, &sizes, |c| {
            line.push(format!("{}k:{:.4}/{:.0}°/{}", c.iteration / 1000, c.mse, c.turns, c.count));
        })?;
        println!(
            "{} seed {seed} lr {lr:e} ({:.0} s, success {:?}): {}",
            condition.name(),
            t.elapsed().as_secs_f64(),
            outcome.success_iteration,
            line.join(" ")
        );
    }
    Ok(())
}
