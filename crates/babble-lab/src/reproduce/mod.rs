//! Running thesis experiments as independent *cells* with resume, caching, parallel jobs, and
//! a report (the machinery behind `babble reproduce`, `plan`, `run-cell` and `reduce`).
//!
//! An [`Experiment`] splits itself into cells (one per seed x condition, say), each of which
//! depends only on its own parameters and on cached shared artefacts, so cells can run in any
//! order, on any number of threads or machines, and give the same numbers. The runner keeps
//! one result file per finished cell, `OUT/<id>/cells/<cell>.json`, written atomically: a killed
//! run resumed on the same folder skips every cell whose file exists. When all cells of an
//! experiment are done, [`Experiment::reduce`] turns their results into `summary.json`, CSV
//! files, plots and the [`Claim`]s of the report.
//!
//! Layout of an output folder:
//!
//! ```text
//! OUT/reproduce.json             settings (quick, seeds, experiments) so `reduce` can redo it
//! OUT/cache/<name>-<key>/        shared artefacts (datasets, pre-trained models), keyed by config
//! OUT/<id>/cells/<cell>.json     one finished cell
//! OUT/<id>/summary.json ...      the experiment's outputs
//! OUT/report.md, report.html     the claims table and the figures
//! ```

mod cache;
mod record;
mod report;
mod runner;
mod verdict;

pub use cache::{ArtefactCache, cache_key};
pub use record::{
    Record, RecordedExperiment, SUMMARY_BEGIN, SUMMARY_END, current_summary, read_record, replace_summary,
};
pub use report::{Claim, Verdict, write_report, write_report_with_record};
pub use runner::{
    Estimate, ExperimentOutcome, PlanFormat, Settings, TaskLimits, estimate_here, expected_remaining_seconds,
    load_settings, plan, reduce_all, resolve, run_cell, run_experiments, selected_cells,
};
pub use verdict::{
    Evidence, MIN_PER_GROUP, NO_DIFFERENCE_MARGIN, PARTLY_P, QUALITATIVE_ALPHA, no_difference,
    no_difference_rule, p_text, verdict, weakest,
};

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One independent unit of work of an experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Unique within its experiment; `[A-Za-z0-9._-]` and `/` (e.g. `crank/ap150/seed3`).
    pub id: String,
    /// Whatever the experiment needs to run the cell (condition, seed, sizes).
    pub params: serde_json::Value,
}

impl Cell {
    /// The cell's `seed` parameter; an error naming the cell when it is missing or not a
    /// whole number.
    pub fn seed(&self) -> Result<u64> {
        let seed = &self.params["seed"];
        seed.as_u64().ok_or_else(|| Error::data(&self.id, format!("seed is not a number: {seed}")))
    }

    /// The cell's string parameter `name` (`""` when it is missing or not a string; the
    /// experiment's own parsing says what is wrong with it).
    pub fn text(&self, name: &str) -> &str {
        self.params[name].as_str().unwrap_or("")
    }
}

/// What a running cell reports, for progress bars. Implemented by the CLI; the library never
/// prints.
pub trait Progress: Sync {
    /// Something happened.
    fn event(&self, event: Event<'_>);
}

/// A progress event.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// An experiment starts: `cells` in all, `done` of them already finished (resume).
    ExperimentStarted {
        /// Experiment id.
        experiment: &'a str,
        /// Number of cells.
        cells: usize,
        /// Cells already finished.
        done: usize,
    },
    /// A cell starts.
    CellStarted {
        /// Experiment id.
        experiment: &'a str,
        /// Cell id.
        cell: &'a str,
    },
    /// A cell made progress (`fraction` in `[0, 1]`).
    CellProgress {
        /// Experiment id.
        experiment: &'a str,
        /// Cell id.
        cell: &'a str,
        /// Fraction done.
        fraction: f64,
        /// Short status (e.g. `iteration 1200, E = 0.013`).
        message: &'a str,
    },
    /// A cell finished after `seconds`.
    CellFinished {
        /// Experiment id.
        experiment: &'a str,
        /// Cell id.
        cell: &'a str,
        /// Wall time.
        seconds: f64,
    },
    /// A shared artefact is being computed (once) or reused from the cache.
    Artefact {
        /// Its name.
        name: &'a str,
        /// Whether it came from the cache.
        cached: bool,
    },
    /// An experiment's summaries are written.
    ExperimentFinished {
        /// Experiment id.
        experiment: &'a str,
        /// Wall time of its cells, summed, plus its reduction.
        seconds: f64,
    },
}

/// A progress sink that discards everything (tests, library use).
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn event(&self, _: Event<'_>) {}
}

/// Everything a cell or a reduction may use: sizes, the cache, the progress sink.
pub struct Context<'a> {
    /// The run's settings.
    pub settings: &'a Settings,
    /// Shared artefacts.
    pub cache: &'a ArtefactCache,
    /// Where progress goes.
    pub progress: &'a dyn Progress,
}

impl Context<'_> {
    /// A figure that needs cached artefacts (a teaching signal, a network, pictures): `None`
    /// when the run is reduced on a read-only cache that lacks them (a run on record keeps only
    /// its cells), so that its claims, which come from the cells alone, are still scored; any
    /// other error stands.
    pub fn figure_unless_on_record<T>(&self, figure: Result<T>) -> Result<Option<T>> {
        match figure {
            Ok(f) => Ok(Some(f)),
            Err(_) if self.cache.is_read_only() => Ok(None),
            Err(e) => Err(e),
        }
    }
}

impl std::fmt::Debug for Context<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Context").field("settings", self.settings).finish_non_exhaustive()
    }
}

/// What a reduction produced: the claims it checks and the figures it drew.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct Reduced {
    /// Rows of the report's claims table: the thesis's claims only.
    pub claims: Vec<Claim>,
    /// Rows of the report's "babble's goals" table (wall time against the thesis's seconds,
    /// speed): babble's own targets, never thesis claims.
    #[serde(default)]
    pub goals: Vec<Claim>,
    /// PNG figures (paths relative to the output folder), shown in the report.
    pub figures: Vec<PathBuf>,
}

/// A thesis experiment (one figure or claim).
pub trait Experiment: Sync {
    /// Id used on the command line and as folder name (`fig2.6`).
    fn id(&self) -> &'static str;
    /// One line on what it reproduces.
    fn title(&self) -> &'static str;
    /// Ids of experiments whose outputs this one reads (run first).
    fn depends_on(&self) -> &'static [&'static str] {
        &[]
    }
    /// Rough wall time of the full-size experiment on this machine \[s\], printed before a run:
    /// its own part, without [`Experiment::shared_seconds`].
    fn expected_seconds(&self, settings: &Settings) -> f64;
    /// Work this experiment shares with others through the artefact cache (e.g. chapter 3's
    /// autoencoder, body model and modulation; chapter 2's crank fine-tunings): names and their
    /// wall times \[s\]. Estimates count each name once, however many selected experiments
    /// share it ([`expected_seconds`]).
    fn shared_seconds(&self, _settings: &Settings) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// Expected compute of `cell` (one of [`Experiment::cells`]): its own part and the shared
    /// work it needs, which the first cell to need it computes. `None` (the default) means an
    /// equal share of [`Experiment::expected_seconds`] and every piece of
    /// [`Experiment::shared_seconds`] ([`cell_cost`]); experiments whose cells differ (Figure
    /// 2.6's crank and door) or need only some of the shared work (Figure 2.8, the PD
    /// comparison) say so.
    fn cell_seconds(&self, _settings: &Settings, _cell: &Cell) -> Option<CellCost> {
        None
    }
    /// Peak memory of one cell \[MB\], for the `--mem` of a planned Slurm job. The default,
    /// 2048 MB, is a ceiling with room to spare, not a measurement: babble's cells hold a few
    /// small networks and datasets (a quick fig2.6 crank cell, its pre-training included, peaked at
    /// 11 MB resident, `/usr/bin/time -v babble run-cell ...`).
    fn cell_memory_mb(&self, _settings: &Settings) -> u64 {
        2048
    }
    /// The independent cells, for these settings.
    fn cells(&self, settings: &Settings) -> Result<Vec<Cell>>;
    /// Runs one cell; its JSON result is stored and later handed to [`Experiment::reduce`].
    fn run_cell(&self, ctx: &Context<'_>, cell: &Cell) -> Result<serde_json::Value>;
    /// Turns all cells' results into `dir/summary.json`, CSV, plots and claims.
    fn reduce(&self, ctx: &Context<'_>, results: &[(Cell, serde_json::Value)], dir: &Path)
    -> Result<Reduced>;
}

/// A cell's expected compute \[s\] ([`Experiment::cell_seconds`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CellCost {
    /// Its own work.
    pub own: f64,
    /// The shared work it needs: a name (equal names are the same work, in any experiment)
    /// and its seconds.
    pub shared: Vec<(String, f64)>,
}

/// Each cell's result read back as `T`: a missing or mistyped field is an error naming the
/// cell's file and the field (serde's message), never a NaN in a verdict.
pub(crate) fn typed_results<T: serde::de::DeserializeOwned>(
    results: &[(Cell, serde_json::Value)],
) -> Result<Vec<(&Cell, T)>> {
    results.iter().map(|(cell, r)| read_typed(cell, r).map(|t| (cell, t))).collect()
}

/// A typed cell result as the JSON the runner stores (the inverse of [`typed_results`]).
pub(crate) fn to_result<T: Serialize>(cell: &Cell, result: &T) -> Result<serde_json::Value> {
    serde_json::to_value(result).map_err(|e| crate::error::Error::data(&cell.id, e.to_string()))
}

/// One cell's result as `T` ([`typed_results`]).
fn read_typed<T: serde::de::DeserializeOwned>(cell: &Cell, r: &serde_json::Value) -> Result<T> {
    T::deserialize(r).map_err(|e| {
        let file = Path::new("cells").join(cell_file_name(&cell.id));
        crate::error::Error::data(file, format!("cell `{}`: {e}", cell.id))
    })
}

/// A cell id as a file name: `/` becomes `__`, anything outside `[A-Za-z0-9._-]` becomes `_`.
pub(crate) fn cell_file_name(id: &str) -> String {
    let safe: String = id
        .replace('/', "__")
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' })
        .collect();
    format!("{safe}.json")
}

/// The expected compute of `cell`, one of the `cells` of `e` ([`Experiment::cell_seconds`],
/// or its default: an equal share of the experiment's own part and all its shared work).
pub fn cell_cost(e: &dyn Experiment, settings: &Settings, cell: &Cell, cells: usize) -> CellCost {
    e.cell_seconds(settings, cell).unwrap_or_else(|| CellCost {
        own: e.expected_seconds(settings) / cells.max(1) as f64,
        shared: e.shared_seconds(settings).into_iter().map(|(n, s)| (n.to_string(), s)).collect(),
    })
}

/// Expected wall time \[s\] of the `cells` of `experiments` (each experiment's cells, or the
/// cells `keep` lets through): their own parts plus each shared piece of work once.
pub(crate) fn expected_cell_seconds(
    experiments: &[&dyn Experiment],
    settings: &Settings,
    keep: impl Fn(&dyn Experiment, &Cell) -> Result<bool>,
) -> Result<f64> {
    let mut shared: Vec<String> = Vec::new();
    let mut total = 0.0;
    for e in experiments {
        let cells = e.cells(settings)?;
        for cell in &cells {
            if !keep(*e, cell)? {
                continue;
            }
            let cost = cell_cost(*e, settings, cell, cells.len());
            total += cost.own;
            for (name, secs) in cost.shared {
                if !shared.contains(&name) {
                    shared.push(name);
                    total += secs;
                }
            }
        }
    }
    Ok(total)
}

/// Expected wall time \[s\] of running `experiments` together: every cell's own part plus
/// each shared piece of work once (0 if an experiment's cells cannot be listed).
pub fn expected_seconds(experiments: &[&dyn Experiment], settings: &Settings) -> f64 {
    expected_cell_seconds(experiments, settings, |_, _| Ok(true)).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::Cell;

    #[test]
    fn a_cell_without_a_whole_seed_is_an_error_naming_the_cell_and_the_value() {
        let cell = |params| Cell { id: "crank/none/seed3".into(), params };
        assert_eq!(cell(json!({"seed": 3, "condition": "none"})).seed().unwrap(), 3);
        assert_eq!(cell(json!({"seed": 3, "condition": "none"})).text("condition"), "none");
        assert_eq!(cell(json!({"seed": 3})).text("condition"), "");
        for bad in [json!({"seed": "3"}), json!({"seed": -1}), json!({"seed": 2.5}), json!({})] {
            let message = cell(bad.clone()).seed().unwrap_err().to_string();
            assert!(message.contains("crank/none/seed3"), "{message}");
            assert!(message.contains("seed is not a number"), "{message}");
            assert!(message.contains(&bad["seed"].to_string()), "{message}");
        }
    }
}
