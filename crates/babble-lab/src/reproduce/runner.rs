//! The runner: resolves experiments in dependency order, runs their missing cells on a pool of
//! `jobs` threads, reduces them and writes the report. Also the pieces for running outside
//! one process: [`plan`] writes one `babble run-cell` command per cell, [`run_cell`] runs one,
//! [`reduce_all`] merges them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use babble_sim::JointModel;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{ArtefactCache, Cell, Context, Event, Experiment, Progress, Reduced, cell_file_name};
use crate::error::{Error, Result};
use crate::output::{read_json, write_atomic, write_json};
use crate::taskbody::{MachineSpeed, machine_speed};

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
    /// How long chapter 2's body models are pre-trained on babbling
    /// ([`crate::taskbody::PretrainBudget`]); `None` means each experiment's own (the thesis's
    /// budgets at full size, the MSE rule when quick). Figures 2.6, 2.8 and the PD comparison
    /// read it; Figure 2.9's drawer keeps its caption's 20,000 at full size.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pretrain_budget: Option<crate::taskbody::PretrainBudget>,
    /// Precision of chapter 2's fine-tuning products ([`crate::taskbody::Sizes::fine_tune_products`]);
    /// `None` means the default ([`babble_nn::mtrnn::Products::F32`]: a single sequence in
    /// `f64`, as every cell on record ran).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fine_tune_products: Option<babble_nn::mtrnn::Products>,
    /// Experiment configs by kind (`explore` for Figure 2.12's set-up), each the resolved,
    /// checked config (`babble plan --config FILE`); an absent kind means its defaults.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub configs: BTreeMap<String, serde_json::Value>,
}

/// The joint model of runs recorded before [`Settings::joint_model`] existed.
fn literal() -> JointModel {
    JointModel::Literal
}

impl Settings {
    /// Settings of a run of `experiments` (no cell filter).
    pub fn new(quick: bool, seeds: Option<usize>, experiments: Vec<String>) -> Self {
        Self {
            quick,
            seeds,
            experiments,
            cells: None,
            joint_model: JointModel::default(),
            pretrain_budget: None,
            fine_tune_products: None,
            configs: BTreeMap::new(),
        }
    }

    /// Refuses settings that would run nothing: `--seeds 0`.
    pub fn check(&self) -> Result<()> {
        if self.seeds == Some(0) {
            return Err(usage("--seeds", "must be at least 1, got 0 (a run with no seeds has no results)"));
        }
        Ok(())
    }

    /// The run's config of `kind`, if it has one (`None`: the kind's defaults).
    pub fn config<T: serde::de::DeserializeOwned>(&self, kind: &str) -> Result<Option<T>> {
        self.configs
            .get(kind)
            .map(|v| {
                serde_json::from_value(v.clone())
                    .map_err(|e| usage(&format!("--config ({kind})"), format!("cannot be read back: {e}")))
            })
            .transpose()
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
pub(super) struct CellRecord {
    pub(super) cell: Cell,
    pub(super) result: serde_json::Value,
    /// Compute seconds of the cell, summed over every leg it ran in ([`LegClock`]); records
    /// written before legs were counted hold the last leg's only.
    pub(super) seconds: f64,
}

/// A usage error (exit code 2 at the CLI) about the command-line input `origin`.
fn usage(origin: &str, message: impl Into<String>) -> Error {
    Error::Config(crate::config::ConfigError {
        origin: origin.into(),
        line: None,
        field: None,
        message: message.into(),
    })
}

pub(super) fn find<'a>(registry: &[&'a dyn Experiment], id: &str) -> Result<&'a dyn Experiment> {
    registry.iter().copied().find(|e| e.id() == id).ok_or_else(|| {
        let known: Vec<&str> = registry.iter().map(|e| e.id()).collect();
        usage("experiment", format!("unknown experiment `{id}` (known: {})", known.join(", ")))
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

impl Settings {
    /// Whether a run started with `self` may go on with `next`: the same sizes, seeds, joint
    /// model, pre-training budget, fine-tuning products and configs, which change a cell's
    /// numbers (the cells of both would share one folder); else what differs.
    pub fn continued_by(&self, next: &Settings) -> std::result::Result<(), String> {
        if (self.quick, self.seeds) != (next.quick, next.seeds) {
            return Err(format!(
                "this folder holds a run with quick = {}, seeds = {:?}; cannot resume it with quick = {}, \
                 seeds = {:?}",
                self.quick, self.seeds, next.quick, next.seeds
            ));
        }
        if (self.joint_model, self.pretrain_budget) != (next.joint_model, next.pretrain_budget) {
            return Err(format!(
                "this folder holds a run with joint model {} and pre-training budget {:?}; cannot resume \
                 it with {} and {:?} (pass the same --joint-model and --pretrain-budget)",
                self.joint_model.name(),
                self.pretrain_budget,
                next.joint_model.name(),
                next.pretrain_budget
            ));
        }
        if self.fine_tune_products != next.fine_tune_products {
            let name =
                |p: Option<babble_nn::mtrnn::Products>| p.map_or("the default".into(), |p| p.to_string());
            return Err(format!(
                "this folder holds a run with fine-tuning products {}; cannot resume it with {} (pass the \
                 same --fine-tune-products)",
                name(self.fine_tune_products),
                name(next.fine_tune_products)
            ));
        }
        if self.configs != next.configs {
            return Err(format!(
                "this folder holds a run with other experiment configs ({:?}); pass the same --config files",
                self.configs.keys().collect::<Vec<_>>()
            ));
        }
        Ok(())
    }
}

/// Writes `settings` to `out`, refusing to mix runs in one folder
/// ([`Settings::continued_by`]).
fn store_settings(out: &Path, settings: &Settings) -> Result<()> {
    let path = settings_path(out);
    if path.exists() {
        let old: Settings = read_json(&path)?;
        old.continued_by(settings).map_err(|why| usage(&path.display().to_string(), why))?;
    }
    write_json(&path, settings)
}

/// Reads the settings a run stored in `out`.
pub fn load_settings(out: &Path) -> Result<Settings> {
    let path = settings_path(out);
    if !path.exists() {
        return Err(usage(
            &path.display().to_string(),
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
        return Err(usage(
            "--cells",
            format!(
                "`{prefix}` selects none of experiment `{}`'s cells (they look like `{first}`)",
                exp.id()
            ),
        ));
    }
    Ok(kept)
}

pub(super) fn cell_path(out: &Path, experiment: &str, cell: &Cell) -> PathBuf {
    out.join(experiment).join("cells").join(cell_file_name(&cell.id))
}

/// Expected compute \[s\] still to do for `experiments` in the run folder `out`: the own part
/// of each selected cell that has no record yet ([`Experiment::cell_seconds`]), and each shared
/// piece of work such a cell needs, once (an upper bound: a shared artefact that is already
/// cached costs nothing, and one computed by a finished cell of another experiment is counted
/// again if a cell left needs it). For a new folder this is [`super::expected_seconds`].
pub fn expected_remaining_seconds(
    experiments: &[&dyn Experiment],
    settings: &Settings,
    out: &Path,
) -> Result<f64> {
    let selected = |e: &dyn Experiment, cell: &Cell| -> Result<bool> {
        let chosen = settings.cells.as_ref().is_none_or(|prefix| cell.id.starts_with(prefix.as_str()));
        Ok(chosen && !cell_path(out, e.id(), cell).exists())
    };
    // `selected_cells` checks that a `--cells` prefix selects something.
    for e in experiments {
        selected_cells(*e, settings)?;
    }
    super::expected_cell_seconds(experiments, settings, selected)
}

/// [`expected_remaining_seconds`] carried to this machine: the estimate, made with
/// per-iteration costs measured on a reference machine, times this machine's
/// [`MachineSpeed::slowdown`] (a crank iteration timed here before the run starts).
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    /// Expected compute \[s\] here.
    pub seconds: f64,
    /// The speed it was carried by.
    pub speed: MachineSpeed,
}

/// The [`Estimate`] of what `experiments` have left to do in `out` on this machine.
pub fn estimate_here(experiments: &[&dyn Experiment], settings: &Settings, out: &Path) -> Result<Estimate> {
    let reference = expected_remaining_seconds(experiments, settings, out)?;
    let speed = machine_speed()?;
    Ok(Estimate { seconds: reference * speed.slowdown(), speed })
}

/// Runs `cell` unless its record exists; returns the record. The record's `seconds` are the
/// cell's compute over every leg it ran in ([`LegClock`]): a full-size cell killed at the end
/// of one session and resumed from its checkpoints in the next counts both.
fn ensure_cell(exp: &dyn Experiment, ctx: &Context<'_>, out: &Path, cell: &Cell) -> Result<CellRecord> {
    let path = cell_path(out, exp.id(), cell);
    if path.exists() {
        return read_json(&path);
    }
    ctx.progress.event(Event::CellStarted { experiment: exp.id(), cell: &cell.id });
    let clock = LegClock::start(leg_seconds_path(&path));
    let result = clock.running(LEG_SAVE_SECONDS, || exp.run_cell(ctx, cell))?;
    let seconds = clock.total();
    let record = CellRecord { cell: cell.clone(), result, seconds };
    write_json(&path, &record)?;
    // The record holds the total now; a stale leg file would only be read by a rerun.
    let _ = std::fs::remove_file(&clock.path);
    ctx.progress.event(Event::CellFinished { experiment: exp.id(), cell: &cell.id, seconds });
    Ok(record)
}

/// Seconds between two saves of a running cell's [`LegClock`].
const LEG_SAVE_SECONDS: f64 = 10.0;

/// `cells/.<cell>.seconds`: the compute seconds an unfinished cell has spent in earlier legs
/// (kept with the run folder, like the cache's `.work` checkpoints).
fn leg_seconds_path(record: &Path) -> PathBuf {
    let name = record.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    record.with_file_name(format!(".{name}.seconds"))
}

/// The compute clock of one cell across legs: the seconds of earlier legs (read from its leg
/// file) plus this leg's, saved to the leg file every [`LEG_SAVE_SECONDS`] by a thread beside
/// the cell while it runs ([`LegClock::running`]), whether or not the cell reports progress (a
/// pre-training reports none for minutes). A leg killed between two saves loses at most those
/// seconds from the count.
struct LegClock {
    path: PathBuf,
    earlier: f64,
    start: Instant,
}

impl LegClock {
    fn start(path: PathBuf) -> Self {
        let earlier = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| t.trim().parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.0)
            .unwrap_or(0.0);
        Self { path, earlier, start: Instant::now() }
    }

    fn total(&self) -> f64 {
        self.earlier + self.start.elapsed().as_secs_f64()
    }

    /// Best effort: a failed save only undercounts a later leg's total.
    fn save(&self) {
        let _ = write_atomic(&self.path, format!("{:.3}\n", self.total()).as_bytes());
    }

    /// Runs `work` here while a second thread saves the clock every `every` seconds, until
    /// `work` returns.
    fn running<R>(&self, every: f64, work: impl FnOnce() -> R) -> R {
        let (done, finished) = std::sync::mpsc::channel::<()>();
        let every = std::time::Duration::from_secs_f64(every);
        std::thread::scope(|s| {
            s.spawn(move || {
                while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(every) {
                    self.save();
                }
            });
            let result = work();
            drop(done);
            result
        })
    }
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
    settings.check()?;
    let selections = settings
        .experiments
        .iter()
        .map(|id| Ok((find(registry, id)?, selected_cells(find(registry, id)?, &settings)?)))
        .collect::<Result<Vec<_>>>()?;
    store_settings(out, &settings)?;
    remove_killed_temporaries(out, &settings);
    let cache = ArtefactCache::new(out.join("cache"));
    let ctx = Context { settings: &settings, cache: &cache, progress };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| Error::data(out, format!("cannot start {jobs} worker threads: {e}")))?;
    let mut outcomes = Vec::new();
    for (exp, cells) in selections {
        let id = exp.id();
        let done = cells.iter().filter(|c| cell_path(out, id, c).exists()).count();
        progress.event(Event::ExperimentStarted { experiment: id, cells: cells.len(), done });
        let records: Vec<CellRecord> =
            pool.install(|| cells.par_iter().map(|c| ensure_cell(exp, &ctx, out, c)).collect::<Result<_>>())?;
        outcomes.push(reduce_one(exp, &ctx, out, records)?);
    }
    super::write_report(out, &settings, &outcomes)?;
    Ok(outcomes)
}

/// Removes what killed runs left half-done in `out`: temporary artefact folders
/// (`cache/.NAME.tmpPID`) and temporary files of the cell records, when their process is gone.
fn remove_killed_temporaries(out: &Path, settings: &Settings) {
    crate::output::remove_stale_temporaries(&out.join("cache"));
    for id in &settings.experiments {
        crate::output::remove_stale_temporaries(&out.join(id).join("cells"));
    }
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
    /// A Slurm job array (`plan/jobs.slurm`), a dependent reduce job (`plan/reduce.slurm`) and
    /// `plan/submit.sh`, which submits both (`sbatch --dependency=afterok:<array>`).
    Slurm,
    /// A shell script running the commands with `xargs -P`, then `reduce`.
    Shell,
}

/// Slurm limits of one array task of a plan, from the experiments' estimates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskLimits {
    /// `--time` in minutes.
    pub minutes: u64,
    /// `--mem` in megabytes.
    pub memory_mb: u64,
}

impl TaskLimits {
    /// The largest cell of `experiments`: its own share of the experiment's expected time plus
    /// the shared artefact it may have to compute first (the first cell to need one computes
    /// it), doubled and rounded up to whole minutes with 10 minutes to spare; memory the
    /// largest [`Experiment::cell_memory_mb`].
    pub fn of(experiments: &[&dyn Experiment], settings: &Settings) -> Self {
        let mut seconds: f64 = 0.0;
        let mut memory_mb = 0;
        for &e in experiments {
            let cells = e.cells(settings).unwrap_or_default();
            for cell in &cells {
                let cost = super::cell_cost(e, settings, cell, cells.len());
                seconds = seconds.max(cost.own + cost.shared.iter().map(|(_, s)| s).sum::<f64>());
            }
            memory_mb = memory_mb.max(e.cell_memory_mb(settings));
        }
        let minutes = if seconds.is_finite() { (2.0 * seconds / 60.0).ceil() as u64 + 10 } else { 10 };
        Self { minutes, memory_mb: memory_mb.max(256) }
    }

    /// `D-HH:MM:00` for `--time`.
    fn slurm_time(&self) -> String {
        let (d, h, m) = (self.minutes / 1440, self.minutes % 1440 / 60, self.minutes % 60);
        format!("{d}-{h:02}:{m:02}:00")
    }
}

/// Writes `out/plan/commands.txt` (one `babble run-cell` per cell) and the job scripts of
/// `format`; returns the number of commands. `exe` is how the scripts call babble; it and
/// `out` are written as absolute paths, so the scripts run from anywhere (Slurm runs a copy of
/// a batch script from its spool folder, so a script must never find its files through `$0`).
pub fn plan(
    registry: &[&dyn Experiment],
    request: &Settings,
    out: &Path,
    exe: &str,
    format: PlanFormat,
) -> Result<usize> {
    let settings = Settings { experiments: resolve(registry, &request.experiments)?, ..request.clone() };
    settings.check()?;
    let out = std::path::absolute(out).map_err(|e| Error::io(out, e))?;
    // A path is made absolute; a bare name (`babble`) is left to the job's PATH.
    let exe = match exe.contains('/') {
        true => std::path::absolute(exe).map_or_else(|_| exe.to_string(), |p| p.display().to_string()),
        false => exe.to_string(),
    };
    let (q_exe, q_out) = (shell_quote(&exe), shell_quote(&out.display().to_string()));
    let mut lines = Vec::new();
    let mut planned = Vec::new();
    for id in &settings.experiments {
        let exp = find(registry, id)?;
        let cells = selected_cells(exp, &settings)?;
        planned.push(exp);
        for cell in cells {
            lines.push(format!("{q_exe} run-cell --json --out {q_out} {id} {}", shell_quote(&cell.id)));
        }
    }
    store_settings(&out, &settings)?;
    let dir = out.join("plan");
    let commands = dir.join("commands.txt");
    write_atomic(&commands, (lines.join("\n") + "\n").as_bytes())?;
    let reduce = format!("{q_exe} reduce {q_out}");
    let q_commands = shell_quote(&commands.display().to_string());
    match format {
        PlanFormat::Slurm => {
            let limits = TaskLimits::of(&planned, &settings);
            let logs = dir.join("logs");
            std::fs::create_dir_all(&logs).map_err(|e| Error::io(&logs, e))?;
            write_atomic(&dir.join("jobs.slurm"), slurm_array(lines.len(), &limits, &q_commands).as_bytes())?;
            write_atomic(&dir.join("reduce.slurm"), slurm_reduce(&reduce).as_bytes())?;
            write_atomic(&dir.join("submit.sh"), slurm_submit(&dir).as_bytes())?;
        }
        PlanFormat::Shell => {
            write_atomic(&dir.join("run.sh"), shell_script(&q_commands, &reduce).as_bytes())?
        }
    }
    Ok(lines.len())
}

/// The array job: task `SLURM_ARRAY_TASK_ID` runs line that of the commands file.
fn slurm_array(n: usize, limits: &TaskLimits, q_commands: &str) -> String {
    format!(
        "#!/bin/bash\n\
         #SBATCH --job-name=babble-cells\n\
         #SBATCH --array=1-{n}\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --time={time}\n\
         #SBATCH --mem={mem}M\n\
         # One babble cell per array task; submit with plan/submit.sh (which also queues reduce).\n\
         # Paths are absolute: Slurm runs a copy of this script from its spool folder.\n\
         set -euo pipefail\n\
         cmd=$(sed -n \"${{SLURM_ARRAY_TASK_ID}}p\" {q_commands})\n\
         if [ -z \"$cmd\" ]; then echo \"no command on line $SLURM_ARRAY_TASK_ID of \"{q_commands} >&2; exit 2; fi\n\
         eval \"$cmd\"\n",
        time = limits.slurm_time(),
        mem = limits.memory_mb,
    )
}

/// The reduce job, queued after the whole array succeeded.
fn slurm_reduce(reduce: &str) -> String {
    format!(
        "#!/bin/bash\n\
         #SBATCH --job-name=babble-reduce\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --time=0-01:00:00\n\
         #SBATCH --mem=2048M\n\
         # Merges the cells into summaries and the report (queued by plan/submit.sh).\n\
         set -euo pipefail\n\
         {reduce}\n"
    )
}

/// Submits the array, then reduce with `--dependency=afterok:<array id>`.
fn slurm_submit(dir: &Path) -> String {
    let q = |name: &str| shell_quote(&dir.join(name).display().to_string());
    format!(
        "#!/bin/bash\n\
         # Submits the cells as a job array and reduce as a job that starts when all of them succeeded.\n\
         set -euo pipefail\n\
         array=$(sbatch --parsable --output={logs} {jobs})\n\
         array=${{array%%;*}}\n\
         reduce=$(sbatch --parsable --dependency=afterok:\"$array\" --output={reduce_log} {reduce})\n\
         echo \"submitted cells as job $array and reduce as job ${{reduce%%;*}}\"\n",
        logs = q("logs/cell-%A_%a.out"),
        jobs = q("jobs.slurm"),
        reduce_log = q("logs/reduce-%j.out"),
        reduce = q("reduce.slurm"),
    )
}

/// Runs every line of the commands file, JOBS at a time, then reduce. `xargs -d '\n'` passes
/// each line whole (no quote processing), and `bash -c 'eval "$1"'` reads the shell quoting
/// the plan wrote, so any output path works (spaces, quotes).
fn shell_script(q_commands: &str, reduce: &str) -> String {
    format!(
        "#!/bin/bash\n\
         # Runs every cell, JOBS at a time (default 2), then merges them.\n\
         set -euo pipefail\n\
         xargs -d '\\n' -n 1 -P \"${{JOBS:-2}}\" bash -c 'eval \"$1\"' cell < {q_commands}\n\
         {reduce}\n"
    )
}

/// `s` quoted for a POSIX shell (as is when it needs no quoting).
fn shell_quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "/._-=:+,".contains(c)) {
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
    let cell = cells.iter().find(|c| c.id == cell_id).ok_or_else(|| {
        let first = cells.first().map_or("", |c| c.id.as_str());
        usage("cell", format!("experiment `{experiment}` has no cell `{cell_id}` (they look like `{first}`)"))
    })?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::{Reduced, Silent};

    /// One cell that reports progress for `seconds` of wall time, then returns `{}`.
    struct Sleeper {
        seconds: f64,
    }

    impl Experiment for Sleeper {
        fn id(&self) -> &'static str {
            "sleeper"
        }
        fn title(&self) -> &'static str {
            "a cell that takes a while"
        }
        fn expected_seconds(&self, _: &Settings) -> f64 {
            self.seconds
        }
        fn cells(&self, _: &Settings) -> Result<Vec<Cell>> {
            Ok(vec![Cell { id: "only".into(), params: serde_json::Value::Null }])
        }
        fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<serde_json::Value> {
            let start = Instant::now();
            while start.elapsed().as_secs_f64() < self.seconds {
                let fraction = start.elapsed().as_secs_f64() / self.seconds;
                ctx.progress.event(Event::CellProgress {
                    experiment: "sleeper",
                    cell: &cell.id,
                    fraction,
                    message: "",
                });
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            Ok(serde_json::json!({}))
        }
        fn reduce(&self, _: &Context<'_>, _: &[(Cell, serde_json::Value)], _: &Path) -> Result<Reduced> {
            unreachable!("not reduced here")
        }
    }

    #[test]
    fn a_cell_resumed_in_a_later_leg_records_the_seconds_of_both_legs() {
        let dir = tempfile::tempdir().unwrap();
        let settings = Settings::new(true, None, vec!["sleeper".into()]);
        let cache = ArtefactCache::new(dir.path().join("cache"));
        let ctx = Context { settings: &settings, cache: &cache, progress: &Silent };
        let exp = Sleeper { seconds: 0.05 };
        let cell = &exp.cells(&settings).unwrap()[0];
        let record_path = cell_path(dir.path(), "sleeper", cell);
        std::fs::create_dir_all(record_path.parent().unwrap()).unwrap();
        // An earlier leg, killed after 100 s of compute, left its clock beside the record.
        let leg = leg_seconds_path(&record_path);
        assert_eq!(leg.file_name().unwrap(), ".only.seconds");
        std::fs::write(&leg, "100.000\n").unwrap();
        let record = ensure_cell(&exp, &ctx, dir.path(), cell).unwrap();
        assert!((100.05..101.0).contains(&record.seconds), "{}", record.seconds);
        assert!(!leg.exists(), "the finished record holds the total");
        // Without an earlier leg the record is this leg's time alone.
        std::fs::remove_file(&record_path).unwrap();
        let record = ensure_cell(&exp, &ctx, dir.path(), cell).unwrap();
        assert!((0.05..1.0).contains(&record.seconds), "{}", record.seconds);
    }

    #[test]
    fn a_running_cell_saves_its_clock_for_a_later_leg_without_reporting_progress() {
        // A pre-training reports nothing for minutes: the clock is saved all the same (a leg
        // killed then kept its seconds only from session 21 on), with the earlier legs' 7.5 s.
        let dir = tempfile::tempdir().unwrap();
        let leg = dir.path().join(".c.seconds");
        std::fs::write(&leg, "7.5\n").unwrap();
        let clock = LegClock::start(leg.clone());
        let saved: f64 = clock.running(0.01, || {
            std::thread::sleep(std::time::Duration::from_millis(200));
            std::fs::read_to_string(&leg).unwrap().trim().parse().unwrap()
        });
        assert!((7.5..8.5).contains(&saved) && saved > 7.5, "{saved}");
    }
}
