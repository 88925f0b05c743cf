//! The runner: resolves experiments in dependency order, runs their missing cells on a pool of
//! `jobs` threads, reduces them and writes the report. Also the pieces for running outside
//! one process: [`plan`] writes one `babble run-cell` command per cell, [`run_cell`] runs one,
//! [`reduce_all`] merges them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use babble_sim::JointModel;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ArtefactCache, Cell, Context, Event, Experiment, Progress, Reduced, cell_file_name};
use crate::error::{Error, Result};
use crate::output::{read_json, write_atomic, write_json};

/// Settings shared by every experiment of a run; stored as `OUT/reproduce.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Quick (CI-sized) instead of full (thesis-sized) experiments.
    pub quick: bool,
    /// Seeds per condition; `None` means each experiment's default (the thesis's count).
    pub seeds: Option<usize>,
    /// Experiments of the run, in dependency order.
    pub experiments: Vec<String>,
    /// Only the cells whose id starts with this (e.g. `crank/` for Figure 2.6's crank half);
    /// `None` runs them all. Each experiment then summarises the selected cells only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cells: Option<String>,
    /// Reading of the §2.3.1 joint friction and damping for every chapter-2 simulation of the
    /// run (babbling, demonstrations, checks): [`JointModel`]. Default `passive-rich`; a
    /// `reproduce.json` written before the setting existed ran under `literal` and reads so.
    #[serde(default = "literal")]
    pub joint_model: JointModel,
}

/// The joint model of runs recorded before [`Settings::joint_model`] existed.
fn literal() -> JointModel {
    JointModel::Literal
}

impl Settings {
    /// Settings of a run of `experiments` (no cell filter).
    pub fn new(quick: bool, seeds: Option<usize>, experiments: Vec<String>) -> Self {
        Self { quick, seeds, experiments, cells: None, joint_model: JointModel::default() }
    }

    /// `n` unless `--seeds` overrides it.
    pub fn seeds_or(&self, n: usize) -> usize {
        self.seeds.unwrap_or(n)
    }
}

/// One experiment's result in a run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExperimentOutcome {
    /// Experiment id.
    pub id: String,
    /// Its title.
    pub title: String,
    /// Sum of its cells' wall times plus its reduction \[s\] (independent of `--jobs`).
    pub seconds: f64,
    /// Claims and figures.
    pub reduced: Reduced,
}

/// A finished cell as stored on disk.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct CellRecord {
    cell: Cell,
    result: serde_json::Value,
    seconds: f64,
}

fn find<'a>(registry: &[&'a dyn Experiment], id: &str) -> Result<&'a dyn Experiment> {
    registry.iter().copied().find(|e| e.id() == id).ok_or_else(|| {
        let known: Vec<&str> = registry.iter().map(|e| e.id()).collect();
        Error::data("reproduce", format!("unknown experiment `{id}` (known: {})", known.join(", ")))
    })
}

/// `ids` (all of `registry` when empty) plus their dependencies, dependencies first.
pub fn resolve(registry: &[&dyn Experiment], ids: &[String]) -> Result<Vec<String>> {
    let wanted: Vec<String> =
        if ids.is_empty() { registry.iter().map(|e| e.id().to_string()).collect() } else { ids.to_vec() };
    let mut order = Vec::new();
    for id in &wanted {
        visit(registry, id, &mut order, &mut Vec::new())?;
    }
    Ok(order)
}

fn visit(
    registry: &[&dyn Experiment],
    id: &str,
    order: &mut Vec<String>,
    path: &mut Vec<String>,
) -> Result<()> {
    if order.iter().any(|o| o == id) {
        return Ok(());
    }
    if path.iter().any(|p| p == id) {
        return Err(Error::data("reproduce", format!("dependency cycle through `{id}`")));
    }
    path.push(id.to_string());
    for dep in find(registry, id)?.depends_on() {
        visit(registry, dep, order, path)?;
    }
    path.pop();
    order.push(id.to_string());
    Ok(())
}

fn settings_path(out: &Path) -> PathBuf {
    out.join("reproduce.json")
}

/// Writes `settings` to `out`, refusing to mix sizes with an earlier run in the same folder.
fn store_settings(out: &Path, settings: &Settings) -> Result<()> {
    let path = settings_path(out);
    if path.exists() {
        let old: Settings = read_json(&path)?;
        if (old.quick, old.seeds) != (settings.quick, settings.seeds) {
            return Err(Error::data(
                &path,
                format!(
                    "this folder holds a run with quick = {}, seeds = {:?}; cannot resume it with quick = {}, seeds = {:?}",
                    old.quick, old.seeds, settings.quick, settings.seeds
                ),
            ));
        }
    }
    write_json(&path, settings)
}

/// Reads the settings a run stored in `out`.
pub fn load_settings(out: &Path) -> Result<Settings> {
    let path = settings_path(out);
    if !path.exists() {
        return Err(Error::data(
            &path,
            "no run here (reproduce.json is missing); run `babble plan` or `babble reproduce` first",
        ));
    }
    read_json(&path)
}

/// The cells of `exp` that the run's [`Settings::cells`] filter selects; an error when a
/// filter selects none of them (so a typo does not silently run nothing).
pub fn selected_cells(exp: &dyn Experiment, settings: &Settings) -> Result<Vec<Cell>> {
    let cells = exp.cells(settings)?;
    let Some(prefix) = &settings.cells else { return Ok(cells) };
    let first = cells.first().map(|c| c.id.clone()).unwrap_or_default();
    let kept: Vec<Cell> = cells.into_iter().filter(|c| c.id.starts_with(prefix.as_str())).collect();
    if kept.is_empty() {
        return Err(Error::data(
            "--cells",
            format!(
                "`{prefix}` selects none of experiment `{}`'s cells (they look like `{first}`)",
                exp.id()
            ),
        ));
    }
    Ok(kept)
}

fn cell_path(out: &Path, experiment: &str, cell: &Cell) -> PathBuf {
    out.join(experiment).join("cells").join(cell_file_name(&cell.id))
}

/// Runs `cell` unless its record exists; returns the record.
fn ensure_cell(exp: &dyn Experiment, ctx: &Context<'_>, out: &Path, cell: &Cell) -> Result<CellRecord> {
    let path = cell_path(out, exp.id(), cell);
    if path.exists() {
        return read_json(&path);
    }
    ctx.progress.event(Event::CellStarted { experiment: exp.id(), cell: &cell.id });
    let start = Instant::now();
    let result = exp.run_cell(ctx, cell)?;
    let seconds = start.elapsed().as_secs_f64();
    let record = CellRecord { cell: cell.clone(), result, seconds };
    write_json(&path, &record)?;
    ctx.progress.event(Event::CellFinished { experiment: exp.id(), cell: &cell.id, seconds });
    Ok(record)
}

/// Runs (or resumes) the experiments `ids` with all their dependencies in `out`, `jobs` cells
/// at a time, then writes the report. Finished cells found in `out` are not recomputed.
pub fn run_experiments(
    registry: &[&dyn Experiment],
    request: &Settings,
    out: &Path,
    jobs: usize,
    progress: &dyn Progress,
) -> Result<Vec<ExperimentOutcome>> {
    let settings = Settings { experiments: resolve(registry, &request.experiments)?, ..request.clone() };
    store_settings(out, &settings)?;
    let cache = ArtefactCache::new(out.join("cache"));
    let ctx = Context { settings: &settings, cache: &cache, progress };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::data(out, format!("cannot start {jobs} worker threads: {e}")))?;
    let mut outcomes = Vec::new();
    for id in &settings.experiments {
        let exp = find(registry, id)?;
        let cells = selected_cells(exp, &settings)?;
        let done = cells.iter().filter(|c| cell_path(out, id, c).exists()).count();
        progress.event(Event::ExperimentStarted { experiment: id, cells: cells.len(), done });
        let records: Vec<CellRecord> =
            pool.install(|| cells.par_iter().map(|c| ensure_cell(exp, &ctx, out, c)).collect::<Result<_>>())?;
        outcomes.push(reduce_one(exp, &ctx, out, records)?);
    }
    super::write_report(out, &settings, &outcomes)?;
    Ok(outcomes)
}

fn reduce_one(
    exp: &dyn Experiment,
    ctx: &Context<'_>,
    out: &Path,
    records: Vec<CellRecord>,
) -> Result<ExperimentOutcome> {
    let dir = out.join(exp.id());
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let start = Instant::now();
    let cell_seconds: f64 = records.iter().map(|r| r.seconds).sum();
    let results: Vec<(Cell, serde_json::Value)> = records.into_iter().map(|r| (r.cell, r.result)).collect();
    let reduced = exp.reduce(ctx, &results, &dir)?;
    let seconds = cell_seconds + start.elapsed().as_secs_f64();
    ctx.progress.event(Event::ExperimentFinished { experiment: exp.id(), seconds });
    let outcome = ExperimentOutcome { id: exp.id().into(), title: exp.title().into(), seconds, reduced };
    write_json(&dir.join("outcome.json"), &outcome)?;
    Ok(outcome)
}

/// The format of a plan's job script.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanFormat {
    /// A Slurm job-array script (`sbatch --array=1-N jobs.slurm`).
    Slurm,
    /// A shell script running the commands with `xargs -P`.
    Shell,
}

/// Writes `out/plan/commands.txt` (one `babble run-cell` per cell) and a job script; returns
/// the number of commands. `exe` is how the script calls babble.
pub fn plan(
    registry: &[&dyn Experiment],
    request: &Settings,
    out: &Path,
    exe: &str,
    format: PlanFormat,
) -> Result<usize> {
    let settings = Settings { experiments: resolve(registry, &request.experiments)?, ..request.clone() };
    store_settings(out, &settings)?;
    let mut lines = Vec::new();
    for id in &settings.experiments {
        for cell in selected_cells(find(registry, id)?, &settings)? {
            lines.push(format!(
                "{exe} run-cell --json --out {} {id} {}",
                shell_quote(&out.display().to_string()),
                cell.id
            ));
        }
    }
    let dir = out.join("plan");
    write_atomic(&dir.join("commands.txt"), (lines.join("\n") + "\n").as_bytes())?;
    let reduce = format!("{exe} reduce {}", shell_quote(&out.display().to_string()));
    let script = match format {
        PlanFormat::Slurm => format!(
            "#!/bin/bash\n#SBATCH --job-name=babble\n#SBATCH --array=1-{n}\n#SBATCH --cpus-per-task=1\n# Submit with: sbatch jobs.slurm; when all tasks are done: {reduce}\nset -euo pipefail\ncmd=$(sed -n \"${{SLURM_ARRAY_TASK_ID}}p\" \"$(dirname \"$0\")/commands.txt\")\neval \"$cmd\"\n",
            n = lines.len()
        ),
        PlanFormat::Shell => format!(
            "#!/bin/bash\n# Runs every cell, JOBS at a time (default 2), then merges them.\nset -euo pipefail\ncd \"$(dirname \"$0\")\"\nxargs -P \"${{JOBS:-2}}\" -I CMD sh -c CMD < commands.txt\n{reduce}\n"
        ),
    };
    let name = if format == PlanFormat::Slurm { "jobs.slurm" } else { "run.sh" };
    write_atomic(&dir.join(name), script.as_bytes())?;
    Ok(lines.len())
}

fn shell_quote(s: &str) -> String {
    if s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// Runs one cell of a planned run in `out` (a no-op when it is already finished).
pub fn run_cell(
    registry: &[&dyn Experiment],
    out: &Path,
    experiment: &str,
    cell_id: &str,
    progress: &dyn Progress,
) -> Result<()> {
    let settings = load_settings(out)?;
    let exp = find(registry, experiment)?;
    let cells = selected_cells(exp, &settings)?;
    let cell = cells
        .iter()
        .find(|c| c.id == cell_id)
        .ok_or_else(|| Error::data(out, format!("experiment `{experiment}` has no cell `{cell_id}`")))?;
    let cache = ArtefactCache::new(out.join("cache"));
    let ctx = Context { settings: &settings, cache: &cache, progress };
    ensure_cell(exp, &ctx, out, cell).map(|_| ())
}

/// Reduces every experiment of the run in `out` from its cell files and writes the report;
/// fails, naming the missing cells, if any cell has not run.
pub fn reduce_all(
    registry: &[&dyn Experiment],
    out: &Path,
    progress: &dyn Progress,
) -> Result<Vec<ExperimentOutcome>> {
    let settings = load_settings(out)?;
    let cache = ArtefactCache::new(out.join("cache"));
    let ctx = Context { settings: &settings, cache: &cache, progress };
    let mut outcomes = Vec::new();
    for id in &settings.experiments {
        let exp = find(registry, id)?;
        let cells = selected_cells(exp, &settings)?;
        let missing: Vec<&str> =
            cells.iter().filter(|c| !cell_path(out, id, c).exists()).map(|c| c.id.as_str()).collect();
        if !missing.is_empty() {
            return Err(Error::data(
                out,
                format!(
                    "experiment `{id}`: {} of {} cells have not run (first: {})",
                    missing.len(),
                    cells.len(),
                    missing[0]
                ),
            ));
        }
        let records =
            cells.iter().map(|c| read_json(&cell_path(out, id, c))).collect::<Result<Vec<CellRecord>>>()?;
        outcomes.push(reduce_one(exp, &ctx, out, records)?);
    }
    super::write_report(out, &settings, &outcomes)?;
    Ok(outcomes)
}
