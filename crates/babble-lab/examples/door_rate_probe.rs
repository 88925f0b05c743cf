//! Figure 2.6's door fine-tuning at several plain-GD learning rates, from the cached body of
//! (CONDITION, SEED) in a run folder: the MSE, largest angle and completed cycles at every check
//! (every 1,000 iterations, full-size door: 30 cycles, 1,339 samples, `passive-rich`), up to
//! ITERS iterations or the first success.
//!
//! `cargo run --release -p babble-lab --example door_rate_probe -- RUN CONDITION SEED ITERS LR...`
//! (e.g. `docs/runs/ch2-passive-rich ap1 0 20000 3e-3 1e-3 3e-4`). Artefacts the run's cache lacks
//! (a pre-training, the teaching signal) are computed into it, as a cell would. `JOINT_MODEL=literal`
//! runs under the `literal` reading instead of the default `passive-rich`; `OPTIMISER=adam` fine-tunes
//! by Adam instead of plain gradient descent (a diagnostic: the thesis trains by eq. 2.5);
//! `DOOR_DEMO=before` uses the door demonstration of the earlier cells (no hold in step 1, PD gains
//! 1000/50, active width 30°).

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
    let mut settings = Settings::new(false, None, Vec::new());
    if let Ok(name) = std::env::var("JOINT_MODEL") {
        settings.joint_model = babble_sim::JointModel::parse(&name).ok_or_else(usage)?;
    }
    let cache = ArtefactCache::new(std::path::Path::new(&a[0]).join("cache"));
    let ctx = Context { settings: &settings, cache: &cache, progress: &Silent };
    let base = Sizes::for_settings(&settings).for_task(TaskKind::Door);
    let mut task = base.task(TaskKind::Door);
    if std::env::var("DOOR_DEMO").is_ok_and(|m| m == "before") {
        // The demonstration before binary 56cb483's successor: no hold, P 1000 D 50, w = 30°.
        if let babble_lab::tasks::Task::Door(d) = &mut task {
            d.gains = Some(babble_sim::PdGains::default());
            d.guide_hold = Some([0.0, 0.0]);
            d.active_width_deg = Some(30.0);
        }
    }
    let teaching = teaching_signal(&ctx, TaskKind::Door, &task, &base.demo())?;
    for lr in rates {
        let mut sizes = base.clone();
        sizes.max_iterations = iterations;
        sizes.fine_tune_optimiser.learning_rate = lr;
        sizes.fine_tune_optimiser.init_learning_rate = lr;
        if std::env::var("OPTIMISER").is_ok_and(|m| m == "adam") {
            sizes.fine_tune_optimiser.method = babble_nn::optim::Method::ADAM;
        }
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
