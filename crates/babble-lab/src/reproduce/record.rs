//! The full-size runs on record: every run folder under `docs/runs/` (a committed
//! `babble reproduce` folder, `docs/runs/README.md`) reduced with the current rules, so that a
//! quick report and `docs/results.md` show where the project stands at the thesis's sizes.
//!
//! A run on record may be unfinished: each experiment is reduced over the cells that have
//! finished (`n of m cells`), with the one verdict rule, which answers "inconclusive" where a
//! group has fewer than 2 runs. Until every cell of its selection has finished, an experiment's
//! claims count as inconclusive whatever the rule says of the cells so far (its interim verdict
//! is shown beside): a run the thesis sized at 10 seeds does not decide at 3
//! ([`RecordedExperiment::counted`]). Reduction writes its summaries and figures into a temporary
//! folder (the record is never modified) and computes no artefact (a read-only cache): an
//! experiment whose reduction needs one that is not on record says so instead of a verdict.
//! The commits are those `provenance.txt` names for the experiment's finished cells.
//!
//! ```text
//! docs/runs/<run>/reproduce.json            settings (quick runs are not on record)
//! docs/runs/<run>/<id>/cells/<cell>.json     finished cells
//! docs/runs/<run>/provenance.txt             `<id> <cell> <commit> <machine...>` per cell
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::runner::{CellRecord, cell_path, find};
use super::{ArtefactCache, Claim, Context, Experiment, Silent, Verdict, load_settings, selected_cells};
use crate::error::{Error, Result};
use crate::output::read_json;

/// One experiment of a run on record, reduced with the current rules.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedExperiment {
    /// The run's folder name (`ch2-passive-rich`).
    pub run: String,
    /// Experiment id.
    pub id: String,
    /// Cells with a result file.
    pub cells_done: usize,
    /// Cells of the run's selection.
    pub cells_total: usize,
    /// Ids of the selection's cells that have not finished.
    pub cells_left: Vec<String>,
    /// Commits of the binaries that ran the finished cells (`provenance.txt`), sorted.
    pub commits: Vec<String>,
    /// Its claims (none when no cell has finished or the reduction failed).
    pub claims: Vec<Claim>,
    /// Why the finished cells could not be reduced, when they could not.
    pub error: Option<String>,
}

impl RecordedExperiment {
    /// Whether every cell of the run's selection has finished.
    pub fn finished(&self) -> bool {
        self.cells_done == self.cells_total
    }

    /// The verdict claim `c` of this run counts as, with its label: the rule's verdict once the
    /// cells it reads have finished (all the run's, or those of its [`Claim::cells`] prefix);
    /// before, inconclusive, labelled with the interim verdict
    /// (`inconclusive (unfinished; so far not reproduced)`).
    pub fn counted(&self, c: &Claim) -> (Verdict, String) {
        let read = |id: &String| c.cells.as_ref().is_none_or(|prefix| id.starts_with(prefix.as_str()));
        if self.finished() || !self.cells_left.iter().any(read) {
            (c.verdict, c.verdict.label().to_string())
        } else {
            let label =
                format!("{} (unfinished; so far {})", Verdict::Inconclusive.label(), c.verdict.label());
            (Verdict::Inconclusive, label)
        }
    }

    /// `5 of 80 cells, 329331a`.
    pub fn provenance(&self) -> String {
        let commits = if self.commits.is_empty() { "no provenance".into() } else { self.commits.join(", ") };
        format!("{} of {} cells, {commits}", self.cells_done, self.cells_total)
    }
}

/// Every full-size run under a folder of runs on record.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The folder (`docs/runs`).
    pub dir: PathBuf,
    /// Its full-size runs' experiments, runs in name order, experiments in run order.
    pub experiments: Vec<RecordedExperiment>,
    /// Every experiment babble knows (the registry's ids), for the ones with no record.
    pub known: Vec<String>,
}

/// Reads and reduces every full-size run under `dir` (no run when `dir` does not exist).
pub fn read_record(registry: &[&dyn Experiment], dir: &Path) -> Result<Record> {
    let mut runs: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(entries) => entries.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(Error::io(dir, e)),
    };
    runs.retain(|r| r.join("reproduce.json").is_file());
    runs.sort();
    let mut experiments = Vec::new();
    for run in runs {
        experiments.extend(read_run(registry, &run)?);
    }
    let known = registry.iter().map(|e| e.id().to_string()).collect();
    Ok(Record { dir: dir.to_path_buf(), experiments, known })
}

/// The experiments of one run folder on record (none for a quick run).
fn read_run(registry: &[&dyn Experiment], run: &Path) -> Result<Vec<RecordedExperiment>> {
    let settings = load_settings(run)?;
    if settings.quick {
        return Ok(Vec::new());
    }
    let name = run.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let provenance = std::fs::read_to_string(run.join("provenance.txt")).unwrap_or_default();
    let scratch = tempfile::tempdir().map_err(|e| Error::io(std::env::temp_dir(), e))?;
    let cache = ArtefactCache::read_only(run.join("cache"));
    let ctx = Context { settings: &settings, cache: &cache, progress: &Silent };
    let mut out = Vec::new();
    for id in &settings.experiments {
        let exp = find(registry, id)?;
        let cells = selected_cells(exp, &settings)?;
        let done: Vec<_> = cells.iter().filter(|c| cell_path(run, id, c).exists()).collect();
        let records =
            done.iter().map(|c| read_json(&cell_path(run, id, c))).collect::<Result<Vec<CellRecord>>>()?;
        let mut commits: Vec<String> = provenance
            .lines()
            .filter_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                (f.len() >= 3 && f[0] == id && done.iter().any(|c| c.id == f[1])).then(|| f[2].to_string())
            })
            .collect();
        commits.sort();
        commits.dedup();
        let mut e = RecordedExperiment {
            run: name.clone(),
            id: id.clone(),
            cells_done: records.len(),
            cells_total: cells.len(),
            cells_left: cells
                .iter()
                .filter(|c| !cell_path(run, id, c).exists())
                .map(|c| c.id.clone())
                .collect(),
            commits,
            claims: Vec::new(),
            error: None,
        };
        if !records.is_empty() {
            let results: Vec<_> = records.into_iter().map(|r| (r.cell, r.result)).collect();
            let dir = scratch.path().join(id);
            std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
            match exp.reduce(&ctx, &results, &dir) {
                Ok(reduced) => e.claims = reduced.claims,
                Err(err) => {
                    // Paths as seen from the run's folder: the text must not depend on where
                    // the record was read from (docs/results.md is compared with it).
                    let text = err.to_string().replace(&scratch.path().display().to_string(), "…");
                    e.error = Some(text.replace(&format!("{}/", run.display()), &format!("{name}/")))
                }
            }
        }
        out.push(e);
    }
    Ok(out)
}

impl Record {
    /// The recorded experiments of `id`.
    pub fn of(&self, id: &str) -> Vec<&RecordedExperiment> {
        self.experiments.iter().filter(|e| e.id == id).collect()
    }

    /// The full-size column of a quick row: each run's verdict of the same claim, or why there
    /// is none.
    pub fn verdict_of(&self, id: &str, claim: &str) -> String {
        let runs = self.of(id);
        if runs.is_empty() {
            return "no full-size run on record".into();
        }
        let parts: Vec<String> = runs
            .iter()
            .map(|e| {
                let found = e.claims.iter().find(|c| c.claim == claim);
                match (found, &e.error) {
                    (Some(c), _) => format!("{} ({}: {})", e.counted(c).1, e.run, e.provenance()),
                    (None, Some(err)) => format!("not reduced ({}: {err})", e.run),
                    (None, None) => format!("not scored yet ({}: {})", e.run, e.provenance()),
                }
            })
            .collect();
        parts.join("; ")
    }

    /// `At full size (1 run(s) on record in docs/runs: ...): 7 thesis claims scored — ...; no
    /// full-size result on record for 15 of 18 experiments (door-sizes, fig2.9, ...).`
    pub fn tally_line(&self) -> String {
        let verdicts: Vec<Verdict> =
            self.experiments.iter().flat_map(|e| e.claims.iter().map(|c| e.counted(c).0)).collect();
        let count = |v: Verdict| verdicts.iter().filter(|&&x| x == v).count();
        let missing: Vec<&str> = self
            .known
            .iter()
            .map(String::as_str)
            .filter(|id| self.of(id).iter().all(|e| e.claims.is_empty()))
            .collect();
        let runs: Vec<String> = {
            let mut r: Vec<String> = self.experiments.iter().map(|e| e.run.clone()).collect();
            r.dedup();
            r
        };
        format!(
            "At full size ({} run(s) on record in `{}`{}): {} thesis claims scored — {} reproduced, {} partly, \
             {} not reproduced, {} inconclusive; no full-size result on record for {} of {} experiments ({}).",
            runs.len(),
            self.dir.display(),
            if runs.is_empty() { String::new() } else { format!(": {}", runs.join(", ")) },
            verdicts.len(),
            count(Verdict::Reproduced),
            count(Verdict::Partly),
            count(Verdict::NotReproduced),
            count(Verdict::Inconclusive),
            missing.len(),
            self.known.len(),
            if missing.is_empty() { "none".into() } else { missing.join(", ") }
        )
    }

    /// The verdict summary of `docs/results.md`: the tally line and one row per recorded claim
    /// (run, cells and commits, verdict, test), then the experiments without one.
    pub fn markdown(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(md, "{}\n", self.tally_line());
        md.push_str(
            "| experiment | run (cells, commits) | claim | ours | test | verdict |\n| --- | --- | --- | --- | --- | --- |\n",
        );
        for e in &self.experiments {
            for c in &e.claims {
                let _ = writeln!(
                    md,
                    "| {} | {} ({}) | {} | {} | {} | **{}** |",
                    e.id,
                    e.run,
                    e.provenance(),
                    cell_text(&c.claim),
                    cell_text(&c.ours),
                    cell_text(&c.test),
                    e.counted(c).1
                );
            }
            if e.claims.is_empty() {
                let why = e
                    .error
                    .as_deref()
                    .map_or("no finished cell".to_string(), |err| format!("not reduced: {err}"));
                let _ =
                    writeln!(md, "| {} | {} ({}) | {} | | | |", e.id, e.run, e.provenance(), cell_text(&why));
            }
        }
        md
    }
}

fn cell_text(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The marker lines around the generated verdict summary in `docs/results.md`.
pub const SUMMARY_BEGIN: &str =
    "<!-- verdicts: generated by `babble record --write docs/results.md`; do not edit -->";
/// The line after it.
pub const SUMMARY_END: &str = "<!-- end of generated verdicts -->";

/// `text` with the block between [`SUMMARY_BEGIN`] and [`SUMMARY_END`] replaced by `summary`;
/// an error naming `origin` when the markers are missing.
pub fn replace_summary(text: &str, summary: &str, origin: &Path) -> Result<String> {
    let missing = || Error::data(origin, format!("no line `{SUMMARY_BEGIN}` followed by `{SUMMARY_END}`"));
    let start = text.find(SUMMARY_BEGIN).ok_or_else(missing)? + SUMMARY_BEGIN.len();
    let end = start + text[start..].find(SUMMARY_END).ok_or_else(missing)?;
    Ok(format!("{}\n\n{}\n{}", &text[..start], summary.trim_end(), &text[end..]))
}

/// The block of `text` between the markers (what [`replace_summary`] wrote), trimmed.
pub fn current_summary(text: &str) -> Option<&str> {
    let start = text.find(SUMMARY_BEGIN)? + SUMMARY_BEGIN.len();
    let end = start + text[start..].find(SUMMARY_END)?;
    Some(text[start..end].trim())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claim(verdict: Verdict) -> Claim {
        Claim {
            claim: "c".into(),
            thesis: String::new(),
            ours: String::new(),
            verdict,
            rule: String::new(),
            test: String::new(),
            cells: None,
        }
    }

    #[test]
    fn an_unfinished_runs_claims_count_as_inconclusive_with_the_interim_verdict_beside() {
        let e = |done| RecordedExperiment {
            run: "r".into(),
            id: "fig2.6".into(),
            cells_done: done,
            cells_total: 100,
            cells_left: (done..100).map(|k| format!("door/{k}")).collect(),
            commits: vec!["abc".into()],
            claims: vec![claim(Verdict::NotReproduced), claim(Verdict::Reproduced)],
            error: None,
        };
        let record = |done| Record {
            dir: "docs/runs".into(),
            experiments: vec![e(done)],
            known: vec!["fig2.6".into()],
        };
        let partial = record(15);
        assert!(partial.tally_line().contains("0 reproduced, 0 partly, 0 not reproduced, 2 inconclusive"));
        assert!(partial.markdown().contains("**inconclusive (unfinished; so far not reproduced)**"));
        assert!(
            partial.verdict_of("fig2.6", "c").starts_with("inconclusive (unfinished; so far not reproduced)")
        );
        let finished = record(100);
        assert!(finished.tally_line().contains("1 reproduced, 0 partly, 1 not reproduced, 0 inconclusive"));
        assert!(finished.markdown().contains("**not reproduced**"));
    }

    #[test]
    fn a_row_that_reads_only_finished_cells_is_decided_before_its_run_finishes() {
        // Figure 2.6 with its crank cells finished and its door cells not: a crank row is
        // decided, a door row and a row of every cell are not.
        let scoped =
            |prefix: Option<&str>| Claim { cells: prefix.map(String::from), ..claim(Verdict::NotReproduced) };
        let e = RecordedExperiment {
            run: "r".into(),
            id: "fig2.6".into(),
            cells_done: 55,
            cells_total: 100,
            cells_left: (5..50).map(|k| format!("door/seed{k}")).collect(),
            commits: vec!["abc".into()],
            claims: vec![scoped(Some("crank/")), scoped(Some("door/")), scoped(None)],
            error: None,
        };
        let counted: Vec<Verdict> = e.claims.iter().map(|c| e.counted(c).0).collect();
        assert_eq!(counted, [Verdict::NotReproduced, Verdict::Inconclusive, Verdict::Inconclusive]);
    }

    #[test]
    fn the_summary_block_is_replaced_between_its_markers_only() {
        let text = format!("# R\n\nbefore\n{SUMMARY_BEGIN}\nold | table\n{SUMMARY_END}\nafter\n");
        let new = replace_summary(&text, "new line\n", Path::new("r.md")).unwrap();
        assert_eq!(current_summary(&new), Some("new line"));
        assert!(
            new.starts_with("# R\n\nbefore\n") && new.ends_with(&format!("{SUMMARY_END}\nafter\n")),
            "{new}"
        );
        assert_eq!(replace_summary(&new, "new line", Path::new("r.md")).unwrap(), new, "idempotent");
        let err = replace_summary("no markers", "x", Path::new("r.md")).unwrap_err().to_string();
        assert!(err.contains("r.md") && err.contains("verdicts"), "{err}");
    }
}
