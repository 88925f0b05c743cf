//! Where a full-size crank fine-tuning iteration (Figure 2.6, direct learning, seed 0) spends
//! its time: the bare trainer iteration on the real 979-sample teaching signal with the
//! fine-tuning's plain gradient descent, the same on `babble bench mtrnn`'s synthetic data with
//! its Adam, one closed-loop check (generation and the offline run on the arm), and the whole
//! fine-tuning path (`taskbody::fine_tune_to_model`, checks included) for ITERS iterations.
//!
//! `cargo run --release -p babble-lab --example crank_iteration_probe -- [ITERS] [CHECK_EVERY]`
//! (defaults 2000 and 1000); with `TRAINER_ONLY=N` in the environment, only N bare trainer
//! iterations (for a profiler); with `CALIBRATE=1`, only `babble reproduce`'s calibration
//! iteration (`taskbody::calibration_iteration_seconds`, 300 timed).

use std::time::Instant;

use babble_lab::stats::median;
use babble_lab::taskbody::{Resume, Sizes, execute_generated, fine_tune_config, fine_tune_to_model};
use babble_lab::tasks::demonstration;
use babble_lab::training::{fresh_model, nn_sequences};
use babble_nn::mtrnn::{Batch, InitConfig, MtrnnParams, TrainConfig, Trainer};

/// Milliseconds per call of `f`, `n` timed calls after 5 untimed: (median, mean).
fn time_ms(n: usize, mut f: impl FnMut()) -> (f64, f64) {
    (0..5).for_each(|_| f());
    let samples: Vec<f64> = (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    (median(&samples), samples.iter().sum::<f64>() / n as f64)
}

/// Nanoseconds this thread has run on a CPU (Linux's `/proc/thread-self/schedstat`; 0
/// elsewhere): time-slicing with other jobs does not count, their cache traffic does.
fn cpu_ns() -> u64 {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    stat.split_whitespace().next().and_then(|s| s.parse().ok()).unwrap_or(0)
}

/// 64-bit FNV-1a of every parameter's bits (compares two builds' weights bit for bit).
fn params_hash(p: &MtrnnParams) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (_, t) in p.tensors() {
        for b in t.iter().flat_map(|v| v.to_bits().to_le_bytes()) {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

fn main() -> babble_lab::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let iters: usize = a.first().and_then(|s| s.parse().ok()).unwrap_or(2000);
    let check_every: usize = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let sizes = Sizes { max_iterations: iters, check_every, ..Sizes::full() };
    let task = sizes.crank();
    let teaching = demonstration(&task, &sizes.demo())?;
    let start = fresh_model(&teaching, &sizes.tuning(0))?;
    let batch = Batch::new(&start.model, &nn_sequences(&teaching, 0))?;
    let gd = fine_tune_config(&sizes);

    let mut real = Trainer::new(&start.model, start.params.clone(), gd)?;
    if let Ok(n) = std::env::var("TRAINER_ONLY").map(|v| v.parse::<usize>().unwrap_or(1000)) {
        // For a profiler: the real trainer iteration alone, `n` times.
        let (t, cpu) = (Instant::now(), cpu_ns());
        (0..n).for_each(|_| {
            real.iterate(&batch).unwrap();
        });
        let ms = t.elapsed().as_secs_f64() * 1e3 / n as f64;
        let cpu_ms = (cpu_ns() - cpu) as f64 * 1e-6 / n as f64;
        let hash = params_hash(real.params());
        println!("trainer alone: {ms:.3} ms per iteration ({cpu_ms:.3} ms on the CPU); weights {hash:016x}");
        return Ok(());
    }
    if std::env::var("CALIBRATE").is_ok() {
        // `babble reproduce`'s yardstick alone (`taskbody::calibration_iteration_seconds`).
        let ms = babble_lab::taskbody::calibration_iteration_seconds(300)? * 1e3;
        println!("calibration iteration: median {ms:.3} ms");
        return Ok(());
    }
    let (med, mean) = time_ms(300, || {
        real.iterate(&batch).unwrap();
    });
    println!("trainer, real crank 1 x {}, GD: median {med:.3} ms, mean {mean:.3} ms", batch.steps());

    let seq = babble_lab::taskbody::smooth_sequence(batch.steps(), start.model.n_io());
    let bench_batch = Batch::new(&start.model, &[seq])?;
    let params = MtrnnParams::random(&start.model, 1, &InitConfig::default());
    let mut bench = Trainer::new(&start.model, params, TrainConfig::default())?;
    let (med, mean) = time_ms(300, || {
        bench.iterate(&bench_batch).unwrap();
    });
    println!("trainer, bench's synthetic 1 x {}, Adam: median {med:.3} ms, mean {mean:.3} ms", batch.steps());

    let (med, mean) = time_ms(5, || {
        execute_generated(&task, &sizes.demo(), &start, &teaching).unwrap();
    });
    println!("one check (generation + offline run): median {med:.1} ms, mean {mean:.1} ms");

    let t = Instant::now();
    let mut last = (Instant::now(), 0);
    let (outcome, _) = fine_tune_to_model(Resume::fresh(start), &teaching, &task, &sizes, |c, _| {
        let ms = last.0.elapsed().as_secs_f64() * 1e3 / (c.iteration - last.1) as f64;
        println!("  check at {}: {ms:.3} ms per iteration since the last, MSE {:.3e}", c.iteration, c.mse);
        last = (Instant::now(), c.iteration);
        Ok(())
    })?;
    let s = t.elapsed().as_secs_f64();
    println!(
        "fine_tune_to_model, {iters} iterations checked every {check_every}: {s:.2} s, {:.3} ms per iteration ({} checks)",
        s * 1e3 / iters as f64,
        outcome.checks.len()
    );
    Ok(())
}
