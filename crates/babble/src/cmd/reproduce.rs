//! `babble reproduce`, `babble plan`, `babble run-cell` and `babble reduce`: the thesis's
//! figures as one resumable, parallel run, or as independent commands for a cluster.

use std::path::PathBuf;

use babble_lab::experiments::registry;
use babble_lab::output::RunDir;
use babble_lab::reproduce::{self, PlanFormat, Settings};
use clap::{Args, ValueEnum};

use crate::cmd::JointModelArg;
use crate::exit::UsageError;
use crate::progress;

/// What a run computes, shared by `babble reproduce` and `babble plan`.
#[derive(Debug, Args)]
pub struct RunSelection {
    /// Experiments to run (all when none is named); dependencies run first.
    pub ids: Vec<String>,
    /// CI-sized runs: fewer seeds, shorter sequences, a lower iteration cap.
    #[arg(long)]
    pub quick: bool,
    /// Seeds per condition (default: the thesis's count, or the quick count).
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Only the cells whose id starts with PREFIX (e.g. `crank/` for Figure 2.6's crank); the
    /// summaries then cover those cells only. Cell ids are listed by `babble plan`.
    #[arg(long, value_name = "PREFIX")]
    pub cells: Option<String>,
    /// Reading of the §2.3.1 joint friction and damping for the chapter-2 simulations:
    /// `passive-rich` (default: c and d in N cm) or `literal` (N m as printed).
    #[arg(long, value_enum, default_value_t = JointModelArg::PassiveRich)]
    pub joint_model: JointModelArg,
    /// How long chapter 2's body models are pre-trained on babbling (Figures 2.6, 2.8 and the
    /// PD comparison): `thesis` (the Fig. 2.6 caption's average iterations per condition, the
    /// full-size default) or `target-mse` (until the MSE per scored value is below 1e-4, at most
    /// 160,000 iterations; the quick default). Default: each experiment's own.
    #[arg(long, value_enum)]
    pub pretrain_budget: Option<PretrainBudgetArg>,
    /// Precision of chapter 2's fine-tunings (one teaching sequence each): `f32` (default: the
    /// trainer's, which leaves a single sequence in `f64`, as every cell on record ran),
    /// `f32-single` (its vector-matrix products in `f32`, faster, numbers of their own) or
    /// `f64`.
    #[arg(long, value_name = "PRECISION")]
    pub fine_tune_products: Option<babble_nn::mtrnn::Products>,
    /// An experiment's config file (e.g. `configs/explore_earlier.toml` for Figure 2.12's
    /// set-up; the kind is the file's stem or its part before the first `_`); repeatable. It is
    /// checked like `babble config check` and stored, resolved, in the run's settings.
    #[arg(long, value_name = "FILE")]
    pub config: Vec<PathBuf>,
}

impl RunSelection {
    /// The run's settings, `experiments` as named (the runner adds their dependencies).
    fn settings(&self) -> anyhow::Result<Settings> {
        let mut configs = std::collections::BTreeMap::new();
        for path in &self.config {
            let kind = babble_lab::configs::kind_of_path(path)?;
            let text = std::fs::read_to_string(path)
                .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
            configs.insert(kind.name.to_string(), kind.resolve(&text, &path.display().to_string())?);
        }
        Ok(Settings {
            cells: self.cells.clone(),
            joint_model: self.joint_model.into(),
            pretrain_budget: self.pretrain_budget.map(PretrainBudgetArg::budget),
            fine_tune_products: self.fine_tune_products,
            configs,
            ..Settings::new(self.quick, self.seeds, self.ids.clone())
        })
    }
}

/// `--pretrain-budget` on the command line: the named rules of
/// [`babble_lab::taskbody::PretrainBudget`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PretrainBudgetArg {
    /// The thesis's average babbling iterations per condition (Fig. 2.6 caption).
    Thesis,
    /// Until the MSE per scored value is below the target (1e-4), at most the cap (160,000).
    TargetMse,
}

impl PretrainBudgetArg {
    fn budget(self) -> babble_lab::taskbody::PretrainBudget {
        match self {
            Self::Thesis => babble_lab::taskbody::PretrainBudget::Thesis,
            Self::TargetMse => babble_lab::taskbody::PretrainBudget::TargetMse,
        }
    }
}

/// `babble reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    #[command(flatten)]
    pub run: RunSelection,
    /// Independent runs at a time (each network single-threaded).
    #[arg(long, default_value_t = default_jobs())]
    pub jobs: usize,
    /// Output folder (default results/reproduce-<UTC timestamp>).
    #[arg(long, conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Resume the run in this folder: finished runs are kept, the rest computed.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Progress as JSON lines on stderr instead of bars.
    #[arg(long)]
    pub json: bool,
    /// Folder of the full-size runs on record whose verdicts the report shows beside its own
    /// (reduced with the current rules; nothing is computed or written there).
    #[arg(long, default_value = "docs/runs")]
    pub record: PathBuf,
}

/// Rewrites the report of `out` with the full-size verdicts on record in `dir` and prints
/// their tally. A record that cannot be read leaves the report as the run wrote it, with a
/// warning: it never fails a finished run.
fn report_with_record(
    out: &std::path::Path,
    settings: &Settings,
    outcomes: &[reproduce::ExperimentOutcome],
    dir: &std::path::Path,
) -> anyhow::Result<()> {
    match reproduce::read_record(&registry(), dir) {
        Ok(record) => {
            reproduce::write_report_with_record(out, settings, outcomes, Some(&record))?;
            println!("{}", record.tally_line());
        }
        Err(e) => eprintln!("warning: the runs on record in {} were not read: {e}", dir.display()),
    }
    Ok(())
}

/// An estimate as `babble reproduce` and `babble plan` print it: the compute left, on `jobs`
/// jobs, and the machine's speed it was carried by.
fn estimate_text(estimate: &reproduce::Estimate, jobs: usize) -> String {
    format!(
        "expected about {} of compute for the cells left (about {} on {} jobs; this machine runs a crank \
         iteration in {:.2} ms against the estimates' {:.2} ms)",
        duration(estimate.seconds, "core-"),
        duration(estimate.seconds / jobs.max(1) as f64, ""),
        jobs,
        estimate.speed.iteration_seconds * 1e3,
        estimate.speed.reference_seconds * 1e3,
    )
}

/// `seconds` as `1.5 {unit}hours` from an hour up, else whole `{unit}minutes` (at least 1).
fn duration(seconds: f64, unit: &str) -> String {
    if seconds >= 3600.0 {
        format!("{:.1} {unit}hours", seconds / 3600.0)
    } else {
        format!("{:.0} {unit}minutes", (seconds / 60.0).max(1.0))
    }
}

fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs `babble reproduce`.
pub fn run(args: ReproduceArgs) -> anyhow::Result<()> {
    let experiments = registry();
    if args.jobs == 0 {
        return Err(UsageError("--jobs must be at least 1".into()).into());
    }
    let run = &args.run;
    // Resuming without naming experiments resumes the ones the folder holds.
    let stored = args.resume.as_deref().map(reproduce::load_settings).transpose()?;
    let named = match &stored {
        Some(old) if run.ids.is_empty() => old.experiments.clone(),
        _ => run.ids.clone(),
    };
    let ids = reproduce::resolve(&experiments, &named).map_err(|e| UsageError(e.to_string()))?;
    if ids.is_empty() {
        return Err(UsageError("no experiments are implemented yet".into()).into());
    }
    let settings = Settings { experiments: ids.clone(), ..run.settings()? };
    let selected: Vec<&dyn reproduce::Experiment> =
        ids.iter().filter_map(|id| experiments.iter().find(|e| e.id() == id)).copied().collect();
    // Everything the command line chose is checked before the folder is made.
    settings.check()?;
    for e in &selected {
        reproduce::selected_cells(*e, &settings)?;
    }
    let out = match (&args.resume, &args.out, &stored) {
        (Some(dir), _, Some(old)) => {
            check_resumable(dir, old, &settings)?;
            dir.clone()
        }
        (_, Some(dir), _) => dir.clone(),
        _ => RunDir::default_path("reproduce"),
    };
    let _lock = RunDir::create(&out)?.lock()?;
    let estimate = reproduce::estimate_here(&selected, &settings, &out)?;
    eprintln!(
        "babble reproduce: {} ({}), {}, into {}",
        ids.join(", "),
        if run.quick { "quick" } else { "full size" },
        estimate_text(&estimate, args.jobs),
        out.display()
    );
    let sink = progress::sink(args.json);
    let outcomes = reproduce::run_experiments(&experiments, &settings, &out, args.jobs, sink.as_ref())?;
    let stored = reproduce::load_settings(&out)?;
    report_with_record(&out, &stored, &outcomes, &args.record)?;
    for o in &outcomes {
        for c in &o.reduced.claims {
            println!(
                "{:<10} {:<16} {}  (thesis: {}; ours: {})",
                o.id,
                format!("{:?}", c.verdict),
                c.claim,
                c.thesis,
                c.ours
            );
        }
    }
    println!("report: {}", out.join("report.md").display());
    Ok(())
}

/// Refuses to resume `dir` with other settings than the ones it was started with
/// ([`Settings::continued_by`]: sizes, seeds, joint model, pre-training budget, fine-tuning
/// products, configs), a cell filter or experiments (with their dependencies) of its own.
/// Nothing in `dir` is touched when it refuses.
fn check_resumable(dir: &std::path::Path, old: &Settings, settings: &Settings) -> anyhow::Result<()> {
    old.continued_by(settings).map_err(|why| UsageError(format!("{}: {why}", dir.display())))?;
    if old.cells != settings.cells {
        return Err(UsageError(format!(
            "{} was started with cells = {:?}; pass the same --cells to resume it",
            dir.display(),
            old.cells
        ))
        .into());
    }
    if old.experiments != settings.experiments {
        return Err(UsageError(format!(
            "{} holds a run of {} (with dependencies), not {}; name the same experiments to resume it",
            dir.display(),
            old.experiments.join(", "),
            settings.experiments.join(", ")
        ))
        .into());
    }
    Ok(())
}

/// Format of `babble plan`'s job script.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum Format {
    /// A Slurm job-array script.
    Slurm,
    /// A shell script using `xargs -P`.
    Shell,
}

/// `babble plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    #[command(flatten)]
    pub run: RunSelection,
    /// Job script format.
    #[arg(long, value_enum, default_value = "slurm")]
    pub format: Format,
    /// Output folder of the run (the cells write their results here).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `babble plan`.
pub fn plan(args: PlanArgs) -> anyhow::Result<()> {
    let experiments = registry();
    let format = match args.format {
        Format::Slurm => PlanFormat::Slurm,
        Format::Shell => PlanFormat::Shell,
    };
    let exe = std::env::current_exe().map_or_else(|_| "babble".to_string(), |p| p.display().to_string());
    let settings = args.run.settings()?;
    let n = reproduce::plan(&experiments, &settings, &args.out, &exe, format)
        .map_err(|e| UsageError(e.to_string()))?;
    println!("{n} commands in {}", args.out.join("plan/commands.txt").display());
    // The planned run's settings, dependencies resolved, as `plan` stored them.
    let stored = reproduce::load_settings(&args.out)?;
    let selected: Vec<&dyn reproduce::Experiment> = stored
        .experiments
        .iter()
        .filter_map(|id| experiments.iter().find(|e| e.id() == id))
        .copied()
        .collect();
    let estimate = reproduce::estimate_here(&selected, &stored, &args.out)?;
    eprintln!("babble plan: {}", estimate_text(&estimate, default_jobs()));
    Ok(())
}

/// `babble run-cell`.
#[derive(Debug, Args)]
pub struct RunCellArgs {
    /// The run's folder (made by `babble plan`).
    #[arg(long)]
    pub out: PathBuf,
    /// Experiment id.
    pub experiment: String,
    /// Cell id (as listed in plan/commands.txt).
    pub cell: String,
    /// Progress as JSON lines on stderr (for job logs) instead of bars.
    #[arg(long)]
    pub json: bool,
}

/// Runs `babble run-cell`.
pub fn run_cell(args: RunCellArgs) -> anyhow::Result<()> {
    let sink = progress::sink(args.json);
    reproduce::run_cell(&registry(), &args.out, &args.experiment, &args.cell, sink.as_ref())?;
    Ok(())
}

/// `babble reduce`.
#[derive(Debug, Args)]
pub struct ReduceArgs {
    /// The run's folder.
    pub out: PathBuf,
    /// Folder of the full-size runs on record shown beside the report's verdicts.
    #[arg(long, default_value = "docs/runs")]
    pub record: PathBuf,
}

/// Runs `babble reduce`.
pub fn reduce(args: ReduceArgs) -> anyhow::Result<()> {
    let outcomes = reproduce::reduce_all(&registry(), &args.out, &reproduce::Silent)?;
    report_with_record(&args.out, &reproduce::load_settings(&args.out)?, &outcomes, &args.record)?;
    println!("reduced {} experiments; report: {}", outcomes.len(), args.out.join("report.md").display());
    Ok(())
}

/// `babble record`.
#[derive(Debug, Args)]
pub struct RecordArgs {
    /// Folder of the full-size runs on record.
    #[arg(default_value = "docs/runs")]
    pub dir: PathBuf,
    /// Replace the generated verdict summary in FILE (between its marker lines, e.g.
    /// docs/results.md) instead of printing it.
    #[arg(long, value_name = "FILE")]
    pub write: Option<PathBuf>,
}

/// Runs `babble record`: the runs on record reduced with the current rules, as markdown.
pub fn record(args: RecordArgs) -> anyhow::Result<()> {
    let summary = reproduce::read_record(&registry(), &args.dir)?.markdown();
    let Some(file) = args.write else {
        print!("{summary}");
        return Ok(());
    };
    let text = std::fs::read_to_string(&file).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let new = reproduce::replace_summary(&text, &summary, &file)?;
    std::fs::write(&file, &new).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    println!("{}: verdict summary {}", file.display(), if new == text { "unchanged" } else { "regenerated" });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::duration;

    #[test]
    fn estimates_under_an_hour_are_printed_in_minutes_and_longer_ones_in_hours() {
        assert_eq!(duration(7.0 * 3600.0 + 1800.0, "core-"), "7.5 core-hours");
        assert_eq!(duration(3600.0, ""), "1.0 hours");
        assert_eq!(duration(1500.0, "core-"), "25 core-minutes");
        assert_eq!(duration(5.0, ""), "1 minutes");
    }
}
