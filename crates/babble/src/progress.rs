//! Progress for long runs: indicatif bars on a terminal (one per experiment, one per running
//! cell, with ETA), or one JSON object per line on stderr with `--json` for scripts.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::Instant;

use babble_lab::reproduce::{Event, Progress};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

/// Progress bars on stderr.
pub struct Bars {
    multi: MultiProgress,
    experiments: Mutex<HashMap<String, ProgressBar>>,
    cells: Mutex<HashMap<(String, String), ProgressBar>>,
}

impl Bars {
    /// New, empty set of bars.
    pub fn new() -> Self {
        Self { multi: MultiProgress::new(), experiments: Mutex::default(), cells: Mutex::default() }
    }

    fn experiment_style() -> ProgressStyle {
        ProgressStyle::with_template(
            "{prefix:>12.bold} [{bar:30}] {pos}/{len} cells  {elapsed_precise} (ETA {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ")
    }

    fn cell_style() -> ProgressStyle {
        ProgressStyle::with_template("  {prefix:<28} [{bar:20}] {percent:>3}% {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ")
    }
}

impl Progress for Bars {
    fn event(&self, event: Event<'_>) {
        let key = |e: &str, c: &str| (e.to_string(), c.to_string());
        match event {
            Event::ExperimentStarted { experiment, cells, done } => {
                let bar = self.multi.add(ProgressBar::new(cells as u64).with_style(Self::experiment_style()));
                bar.set_prefix(experiment.to_string());
                bar.set_position(done as u64);
                bar.enable_steady_tick(std::time::Duration::from_millis(500));
                lock(&self.experiments).insert(experiment.into(), bar);
            }
            Event::CellStarted { experiment, cell } => {
                let bar = self.multi.add(ProgressBar::new(1000).with_style(Self::cell_style()));
                bar.set_prefix(cell.to_string());
                lock(&self.cells).insert(key(experiment, cell), bar);
            }
            Event::CellProgress { experiment, cell, fraction, message } => {
                if let Some(bar) = lock(&self.cells).get(&key(experiment, cell)) {
                    bar.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
                    bar.set_message(message.to_string());
                }
            }
            Event::CellFinished { experiment, cell, .. } => {
                if let Some(bar) = lock(&self.cells).remove(&key(experiment, cell)) {
                    bar.finish_and_clear();
                }
                if let Some(bar) = lock(&self.experiments).get(experiment) {
                    bar.inc(1);
                }
            }
            Event::Artefact { name, cached } => {
                let what = if cached { "reusing cached" } else { "computing" };
                let _ = self.multi.println(format!("  {what} {name}"));
            }
            Event::ExperimentFinished { experiment, seconds } => {
                if let Some(bar) = lock(&self.experiments).remove(experiment) {
                    bar.finish_with_message(format!("{seconds:.1} s"));
                }
            }
        }
    }
}

/// One JSON object per event on stderr (`--json`).
pub struct JsonLines {
    start: Instant,
}

impl JsonLines {
    /// Starts the clock.
    pub fn new() -> Self {
        Self { start: Instant::now() }
    }
}

impl Progress for JsonLines {
    fn event(&self, event: Event<'_>) {
        let t = self.start.elapsed().as_secs_f64();
        let v = match event {
            Event::ExperimentStarted { experiment, cells, done } => {
                serde_json::json!({"t": t, "event": "experiment_started", "experiment": experiment, "cells": cells, "done": done})
            }
            Event::CellStarted { experiment, cell } => {
                serde_json::json!({"t": t, "event": "cell_started", "experiment": experiment, "cell": cell})
            }
            Event::CellProgress { experiment, cell, fraction, message } => {
                serde_json::json!({"t": t, "event": "cell_progress", "experiment": experiment, "cell": cell, "fraction": fraction, "message": message})
            }
            Event::CellFinished { experiment, cell, seconds } => {
                serde_json::json!({"t": t, "event": "cell_finished", "experiment": experiment, "cell": cell, "seconds": seconds})
            }
            Event::Artefact { name, cached } => {
                serde_json::json!({"t": t, "event": "artefact", "name": name, "cached": cached})
            }
            Event::ExperimentFinished { experiment, seconds } => {
                serde_json::json!({"t": t, "event": "experiment_finished", "experiment": experiment, "seconds": seconds})
            }
        };
        eprintln!("{v}");
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The progress sink for `--json` or not.
pub fn sink(json: bool) -> Box<dyn Progress> {
    if json { Box::new(JsonLines::new()) } else { Box::new(Bars::new()) }
}
