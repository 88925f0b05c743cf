//! Chooses the fine-tuning rate and momentum of Figure 2.12 from the networks the cells really
//! start from (issue #22): for each task, condition and (rate, momentum) of a grid, builds the
//! cell's start network as `Fig2_12::run_cell` does ([`cell_start`]: fresh weights for `none`,
//! the babbled second-phase network with a fresh `Cs(0)` otherwise; default set-up, closed loop,
//! network seed SEED) and fine-tunes it with the experiment's own loop and success check
//! ([`fine_tune_until_success`]: a check every 250 iterations, searched back every 10) up to
//! ITERS iterations. One line per run: first success (or `-` if none by ITERS), NLL per scored
//! value (eq. 2.16) at iteration 0, at the last check and the lowest at any check, the relative
//! weight change, the most turns or cycles any check completed and its progress, the wall time;
//! a diverging run prints its error.
//!
//! At the end it prints the setting [`choose_fine_tuning`] picks from its runs (the rule of
//! Figure 2.12's default fine-tuning optimiser).
//!
//! `cargo run --release -p babble-lab --example fig2_12_finetune_probe -- CACHE SEED ITERS TASKS CONDITIONS RATES MOMENTA [CLIPS]`
//!
//! CLIPS (optional): global gradient-norm clippings to try, `none` or a norm, e.g. `none,10,1`
//! (default `none`); a clipped run's head ends with `clip=C`.
//!
//! e.g. `/tmp/fig2_12-probe 0 10000 crank,door none,random 1e-6,3e-6,1e-5,3e-5,1e-4 0.5,0.9`.
//! CACHE is an artefact cache (the babbled networks and teaching signals are computed into it
//! once, as a cell would, and reused by the later runs). `-- choose TABLE` applies the rule to
//! the lines of a saved table (this program's output) instead.
//!
//! `-- babbling2 CACHE SEEDS CONDITIONS RATES MOMENTA` probes the second babbling phase instead
//! ([`second_phase_curve`]: the first phase as the set-up trains it, the second at each rate and
//! momentum): the NLL per scored value on the 30 babbling motions after 100 iterations, its
//! lowest, and at the end (10,000 iterations), per condition and network seed.
use std::time::Instant;

use babble_lab::experiments::fig2_12::{
    Condition, ProbeRun, Sizes, cell_start, choose_fine_tuning, fine_tune_until_success, parse_probe_line,
    second_phase_curve,
};
use babble_lab::explore::tasks::PlanarTaskKind;
use babble_lab::explore::variance::momentum;
use babble_lab::reproduce::{ArtefactCache, Context, Settings, Silent};

fn list<T>(s: &str, parse: impl Fn(&str) -> Option<T>) -> Vec<T> {
    s.split(',').map(|x| parse(x).unwrap_or_else(|| panic!("cannot read `{x}`"))).collect()
}

fn print_choice(runs: &[ProbeRun]) {
    match choose_fine_tuning(runs) {
        Some(o) => println!(
            "chosen (choose_fine_tuning, {} runs): rate {:e}, momentum {:?}, clip {:?}",
            runs.len(),
            o.learning_rate,
            o.method,
            o.clip_norm
        ),
        None => println!("chosen: none (every setting diverged somewhere)"),
    }
}

fn main() -> babble_lab::error::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.first().map(String::as_str) == Some("babbling2") {
        return babbling2(&a[1..]);
    }
    if a.first().map(String::as_str) == Some("choose") {
        let text = std::fs::read_to_string(&a[1]).expect("table");
        print_choice(&text.lines().filter_map(parse_probe_line).collect::<Vec<_>>());
        return Ok(());
    }
    assert!(matches!(a.len(), 7 | 8), "usage: CACHE SEED ITERS TASKS CONDITIONS RATES MOMENTA [CLIPS]");
    let seed: u64 = a[1].parse().expect("seed");
    let iterations: usize = a[2].parse().expect("iterations");
    let tasks = list(&a[3], |t| match t {
        "crank" => Some(PlanarTaskKind::Crank),
        "door" => Some(PlanarTaskKind::Door),
        _ => None,
    });
    let conditions = list(&a[4], Condition::parse);
    let rates = list(&a[5], |x| x.parse::<f64>().ok());
    let momenta = list(&a[6], |x| x.parse::<f64>().ok());
    let clips = match a.get(7) {
        Some(c) => list(c, |x| if x == "none" { Some(None) } else { x.parse::<f64>().ok().map(Some) }),
        None => vec![None],
    };
    let settings = Settings::new(false, None, vec!["fig2.12".into()]);
    let cache = ArtefactCache::new(&a[0]);
    let ctx = Context { settings: &settings, cache: &cache, progress: &Silent };
    let base = Sizes::for_settings(&settings)?;
    println!("task condition lr mu | success | NLL at 0, last, min | weight change | most done | s");
    let mut runs = Vec::new();
    for &kind in &tasks {
        for &condition in &conditions {
            let (task, teaching, start) = cell_start(&ctx, &base, kind, condition, seed)?;
            let mut grid: Vec<(f64, f64, Option<f64>)> = Vec::new();
            for &lr in &rates {
                for &mu in &momenta {
                    grid.extend(clips.iter().map(|&c| (lr, mu, c)));
                }
            }
            for (lr, mu, clip_norm) in grid {
                {
                    let mut run = ProbeRun {
                        learning_rate: lr,
                        momentum: mu,
                        clip_norm,
                        condition,
                        success: None,
                        final_nll: None,
                        weight_change: f64::NAN,
                    };
                    let mut sizes = base.clone();
                    sizes.max_iterations = iterations;
                    sizes.setup.fine_tune_optimiser = run.optimiser();
                    let clock = Instant::now();
                    let clip = clip_norm.map_or(String::new(), |c| format!(" clip={c}"));
                    let head = format!("{kind:?} {} {lr:e} {mu}{clip}", condition.name());
                    match fine_tune_until_success(start.clone(), &teaching, &task, &sizes, |_| {}) {
                        Ok(o) => {
                            let last = o.checks.last().map_or(f64::NAN, |c| c.loss);
                            let min = o.checks.iter().map(|c| c.loss).fold(f64::INFINITY, f64::min);
                            let best = o
                                .checks
                                .iter()
                                .max_by(|x, y| {
                                    (x.count, x.progress).partial_cmp(&(y.count, y.progress)).unwrap()
                                })
                                .map_or((0, f64::NAN), |c| (c.count, c.progress));
                            println!(
                                "{head} | {} | {:.3} {last:.3} {min:.3} | {:.4} | {} ({:.2}) | {:.0}",
                                o.success_iteration.map_or("-".to_string(), |i| i.to_string()),
                                o.transfer.initial_nll,
                                o.transfer.weight_change,
                                best.0,
                                best.1,
                                clock.elapsed().as_secs_f64()
                            );
                            run.success = o.success_iteration;
                            run.final_nll = Some(last);
                            run.weight_change = o.transfer.weight_change;
                        }
                        Err(e) => println!("{head} | diverged: {e} | {:.0}", clock.elapsed().as_secs_f64()),
                    }
                    runs.push(run);
                }
            }
        }
    }
    print_choice(&runs);
    Ok(())
}

/// `babbling2 CACHE SEEDS CONDITIONS RATES MOMENTA` (module docs).
fn babbling2(a: &[String]) -> babble_lab::error::Result<()> {
    assert!(a.len() == 5, "usage: babbling2 CACHE SEEDS CONDITIONS RATES MOMENTA");
    let seeds = list(&a[1], |x| x.parse::<u64>().ok());
    let conditions = list(&a[2], Condition::parse);
    let rates = list(&a[3], |x| x.parse::<f64>().ok());
    let momenta = list(&a[4], |x| x.parse::<f64>().ok());
    let settings = Settings::new(false, None, vec!["fig2.12".into()]);
    let cache = ArtefactCache::new(&a[0]);
    let ctx = Context { settings: &settings, cache: &cache, progress: &Silent };
    let sizes = Sizes::for_settings(&settings)?;
    println!("condition seed lr mu | second-phase NLL at 100, min, at the end | s");
    for &condition in &conditions {
        for &seed in &seeds {
            for &lr in &rates {
                for &mu in &momenta {
                    let clock = Instant::now();
                    let head = format!("{} {seed} {lr:e} {mu}", condition.name());
                    match second_phase_curve(&ctx, &sizes, condition, seed, &momentum(lr, mu)) {
                        Ok(c) => println!(
                            "{head} | {:.3} {:.3} {:.3} | {:.0}",
                            c.first().map_or(f64::NAN, |x| x.1),
                            c.iter().map(|x| x.1).fold(f64::INFINITY, f64::min),
                            c.last().map_or(f64::NAN, |x| x.1),
                            clock.elapsed().as_secs_f64()
                        ),
                        Err(e) => println!("{head} | diverged: {e} | {:.0}", clock.elapsed().as_secs_f64()),
                    }
                }
            }
        }
    }
    Ok(())
}
