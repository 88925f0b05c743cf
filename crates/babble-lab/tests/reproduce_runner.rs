//! The reproduce runner's guarantees: results do not depend on `--jobs`, a resumed run computes
//! only the unfinished cells and ends with the same summaries, and a plan run cell by cell then
//! reduced equals one `reproduce`.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use babble_lab::reproduce::{
    Cell, Claim, Context, Experiment, PlanFormat, Reduced, Settings, Silent, Verdict, plan, reduce_all,
    run_cell, run_experiments,
};
use babble_lab::{Error, Result};
use rand::{RngExt, SeedableRng};
use serde_json::json;

/// A toy experiment: each cell draws 1000 numbers from its seed and reports their mean; it
/// can be told to fail on one cell to stand for a killed run.
struct Toy {
    calls: AtomicUsize,
    fail_on: Option<String>,
}

impl Toy {
    fn new(fail_on: Option<&str>) -> Self {
        Self { calls: AtomicUsize::new(0), fail_on: fail_on.map(String::from) }
    }
}

impl Experiment for Toy {
    fn id(&self) -> &'static str {
        "toy"
    }
    fn title(&self) -> &'static str {
        "means of seeded draws"
    }
    fn expected_seconds(&self, _: &Settings) -> f64 {
        0.0
    }
    fn cells(&self, s: &Settings) -> Result<Vec<Cell>> {
        let seeds = s.seeds_or(if s.quick { 3 } else { 10 });
        Ok((0..seeds)
            .flat_map(|seed| {
                ["a", "b"]
                    .map(|c| Cell { id: format!("{c}/seed{seed}"), params: json!({"cond": c, "seed": seed}) })
            })
            .collect())
    }
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<serde_json::Value> {
        if self.fail_on.as_deref() == Some(cell.id.as_str()) {
            return Err(Error::data("toy", "killed"));
        }
        self.calls.fetch_add(1, Ordering::SeqCst);
        let (dir, _) = ctx.cache.get_or_compute("offset", &1, |d| {
            std::fs::write(d.join("offset"), "0.5").map_err(|e| Error::io(d, e))
        })?;
        let offset: f64 = std::fs::read_to_string(dir.join("offset")).unwrap().parse().unwrap();
        let seed = cell.params["seed"].as_u64().unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mean = (0..1000).map(|_| rng.random::<f64>()).sum::<f64>() / 1000.0 + offset;
        Ok(json!({ "mean": mean }))
    }
    fn reduce(&self, _: &Context<'_>, results: &[(Cell, serde_json::Value)], dir: &Path) -> Result<Reduced> {
        let total: f64 = results.iter().map(|(_, r)| r["mean"].as_f64().unwrap()).sum();
        let mean = total / results.len() as f64;
        babble_lab::output::write_json(
            &dir.join("summary.json"),
            &json!({"mean": mean, "cells": results.len()}),
        )?;
        let verdict = if (mean - 1.0).abs() < 0.05 { Verdict::Reproduced } else { Verdict::NotReproduced };
        let claim = Claim {
            claim: "mean of U(0,1) plus 0.5 is 1".into(),
            thesis: "1.0".into(),
            ours: format!("{mean:.4}"),
            verdict,
            rule: "within 0.05".into(),
            test: String::new(),
            cells: None,
        };
        Ok(Reduced { claims: vec![claim], figures: vec![], goals: vec![] })
    }
}

fn summary(out: &Path) -> String {
    std::fs::read_to_string(out.join("toy/summary.json")).unwrap()
}

#[test]
fn results_do_not_depend_on_the_number_of_jobs() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let toy = Toy::new(None);
    run_experiments(&[&toy], &Settings::new(true, None, vec![]), a.path(), 1, &Silent).unwrap();
    run_experiments(&[&toy], &Settings::new(true, None, vec![]), b.path(), 2, &Silent).unwrap();
    assert_eq!(summary(a.path()), summary(b.path()));
    assert!(std::fs::read_to_string(a.path().join("report.md")).unwrap().contains("reproduced"));
}

#[test]
fn resumed_run_recomputes_nothing_finished_and_matches_an_uninterrupted_one() {
    let (killed, clean) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let dying = Toy::new(Some("b/seed2"));
    assert!(
        run_experiments(&[&dying], &Settings::new(true, None, vec![]), killed.path(), 1, &Silent).is_err()
    );
    let finished = dying.calls.load(Ordering::SeqCst);
    assert!(finished > 0 && finished < 6);
    let resumed = Toy::new(None);
    run_experiments(&[&resumed], &Settings::new(true, None, vec![]), killed.path(), 1, &Silent).unwrap();
    assert_eq!(resumed.calls.load(Ordering::SeqCst), 6 - finished);
    run_experiments(&[&Toy::new(None)], &Settings::new(true, None, vec![]), clean.path(), 2, &Silent)
        .unwrap();
    assert_eq!(summary(killed.path()), summary(clean.path()));
}

#[test]
fn resume_removes_the_temporary_folders_of_killed_runs_and_keeps_live_ones() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    // pid_max is at most 2^22 on Linux, so pid 4999999 is no process: a run killed by SIGTERM.
    let killed = cache.join(".toy-data-0123.tmp4999999");
    let live = cache.join(format!(".toy-data-4567.tmp{}", std::process::id()));
    let work = cache.join(".toy-model-89ab.work");
    for d in [&killed, &live, &work] {
        std::fs::create_dir_all(d.join("part")).unwrap();
    }
    run_experiments(&[&Toy::new(None)], &Settings::new(true, None, vec![]), dir.path(), 1, &Silent).unwrap();
    assert!(!killed.exists(), "the killed run's half-computed artefact is gone");
    assert!(live.exists() && work.exists(), "a live process's folder and resumable checkpoints stay");
}

#[test]
fn resume_with_other_sizes_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    run_experiments(&[&Toy::new(None)], &Settings::new(true, None, vec![]), dir.path(), 1, &Silent).unwrap();
    let err =
        run_experiments(&[&Toy::new(None)], &Settings::new(false, None, vec![]), dir.path(), 1, &Silent)
            .unwrap_err();
    assert!(err.to_string().contains("cannot resume"), "{err}");
}

#[test]
fn plan_run_cell_and_reduce_equal_reproduce() {
    let (planned, direct) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let toy = Toy::new(None);
    let n = plan(&[&toy], &Settings::new(true, Some(2), vec![]), planned.path(), "babble", PlanFormat::Slurm)
        .unwrap();
    assert_eq!(n, 4);
    let commands = std::fs::read_to_string(planned.path().join("plan/commands.txt")).unwrap();
    assert!(reduce_all(&[&toy], planned.path(), &Silent).is_err(), "reduce before the cells ran must fail");
    for line in commands.lines() {
        let cell = line.split_whitespace().last().unwrap();
        run_cell(&[&toy], planned.path(), "toy", cell, &Silent).unwrap();
    }
    reduce_all(&[&toy], planned.path(), &Silent).unwrap();
    run_experiments(&[&toy], &Settings::new(true, Some(2), vec![]), direct.path(), 2, &Silent).unwrap();
    assert_eq!(summary(planned.path()), summary(direct.path()));
    assert!(std::fs::read_to_string(planned.path().join("plan/jobs.slurm")).unwrap().contains("--array=1-4"));
}

#[test]
fn a_cell_filter_runs_and_summarises_only_the_selected_cells() {
    let dir = tempfile::tempdir().unwrap();
    let toy = Toy::new(None);
    let only_a = Settings { cells: Some("a/".into()), ..Settings::new(true, None, vec![]) };
    run_experiments(&[&toy], &only_a, dir.path(), 2, &Silent).unwrap();
    assert_eq!(toy.calls.load(Ordering::SeqCst), 3, "three seeds of condition a, none of b");
    let s: serde_json::Value = babble_lab::output::read_json(&dir.path().join("toy/summary.json")).unwrap();
    assert_eq!(s["cells"], 3);
    assert!(std::fs::read_to_string(dir.path().join("report.md")).unwrap().contains("starts with `a/`"));
    reduce_all(&[&toy], dir.path(), &Silent).unwrap();
    let typo = Settings { cells: Some("c/".into()), ..Settings::new(true, None, vec![]) };
    let err = run_experiments(&[&toy], &typo, tempfile::tempdir().unwrap().path(), 1, &Silent).unwrap_err();
    assert!(err.to_string().contains("selects none") && err.to_string().contains("a/seed0"), "{err}");
}
