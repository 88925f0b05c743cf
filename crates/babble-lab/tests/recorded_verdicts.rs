//! The full-size runs on record (`docs/runs/`) reduced with the current rules: docs/results.md's
//! verdict summary is exactly what `babble record` makes of them (no hand-written verdicts), and
//! a run with missing or broken cells says so ("n of m cells", "not reduced: <file>") instead of
//! deciding.

use std::path::{Path, PathBuf};

use babble_lab::experiments::{fig2_6::Fig2_6, registry};
use babble_lab::reproduce::{Experiment, Settings, Verdict, current_summary, read_record};
use serde_json::json;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn docs_results_md_verdict_summary_is_what_the_runs_on_record_give() {
    let mut record = read_record(&registry(), &root().join("docs/runs")).unwrap();
    record.dir = "docs/runs".into(); // as `babble record` run from the repository names it
    let text = std::fs::read_to_string(root().join("docs/results.md")).unwrap();
    let committed = current_summary(&text).expect("docs/results.md has the generated verdict block");
    assert_eq!(
        committed,
        record.markdown().trim(),
        "docs/results.md is out of date: run `babble record --write docs/results.md`"
    );
    // Every experiment on record says how many of its cells it rests on.
    assert!(!record.experiments.is_empty(), "docs/runs holds at least ch2-passive-rich");
    assert!(record.experiments.iter().all(|e| e.cells_done <= e.cells_total));
    // A run on record keeps only its cells: every experiment is scored from them, none needs an
    // artefact of the cache (fig3.13's pictures once did).
    for e in &record.experiments {
        assert!(e.error.is_none(), "{} in {} not reduced: {:?}", e.id, e.run, e.error);
    }
}

/// A cell record as the runner stores it, for Figure 2.6's crank.
fn cell(dir: &Path, condition: &str, seed: u64, result: serde_json::Value) {
    let id = format!("crank/{condition}/seed{seed}");
    let path = dir.join("fig2.6/cells").join(format!("crank__{condition}__seed{seed}.json"));
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    let record = json!({"cell": {"id": id, "params": {"condition": condition, "seed": seed}}, "result": result, "seconds": 1.0});
    std::fs::write(path, serde_json::to_string(&record).unwrap()).unwrap();
}

fn result(condition: &str, seed: u64, iterations: u64) -> serde_json::Value {
    json!({"condition": condition, "seed": seed, "success": true, "iterations": iterations,
           "babbling_iterations": 0, "babbling_mse": null, "checks": []})
}

fn run_folder(dir: &Path, quick: bool) -> Settings {
    let settings =
        Settings { cells: Some("crank/".into()), ..Settings::new(quick, Some(2), vec!["fig2.6".into()]) };
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("reproduce.json"), serde_json::to_string(&settings).unwrap()).unwrap();
    settings
}

#[test]
fn an_unfinished_run_on_record_is_reduced_over_its_finished_cells_and_cannot_decide() {
    let runs = tempfile::tempdir().unwrap();
    let run = runs.path().join("partial");
    let settings = run_folder(&run, false);
    cell(&run, "none", 0, result("none", 0, 90_000));
    cell(&run, "ap150", 0, result("ap150", 0, 30_000));
    std::fs::write(run.join("provenance.txt"), "fig2.6 crank/none/seed0 abc1234 AMD\nfig2.6 crank/ap150/seed0 abc1234 AMD\nfig2.6 crank/ap1/seed1 fff0000 AMD\n").unwrap();
    // A quick run beside it is not a full-size result.
    let quick = runs.path().join("quick");
    run_folder(&quick, true);
    cell(&quick, "none", 0, result("none", 0, 1));

    let record = read_record(&registry(), runs.path()).unwrap();
    assert_eq!(record.experiments.len(), 1, "{:?}", record.experiments);
    let e = &record.experiments[0];
    let total = Fig2_6.cells(&settings).unwrap().iter().filter(|c| c.id.starts_with("crank/")).count();
    assert_eq!((e.cells_done, e.cells_total), (2, total));
    assert_eq!(e.commits, vec!["abc1234".to_string()], "only the finished cells' commits");
    assert_eq!(e.provenance(), format!("2 of {total} cells, abc1234"));
    assert!(!e.claims.is_empty());
    // One seed per condition: every scored claim is inconclusive, none "reproduced".
    assert!(e.claims.iter().all(|c| c.verdict == Verdict::Inconclusive), "{:?}", e.claims);
    assert!(
        record.tally_line().contains(&format!(
            "thesis claims scored — 0 reproduced, 0 partly, 0 not reproduced, {} inconclusive",
            e.claims.len()
        )),
        "{}",
        record.tally_line()
    );
    assert!(record.tally_line().contains("fig2.9"), "experiments without a run are named");
    let column = record.verdict_of("fig2.6", &e.claims[0].claim);
    assert!(column.starts_with("inconclusive (unfinished; so far inconclusive) (partial: 2 of"), "{column}");
    assert_eq!(record.verdict_of("fig2.9", "anything"), "no full-size run on record");
    assert!(run.join("fig2.6").read_dir().unwrap().count() == 1, "the record is not written to");
}

#[test]
fn a_misspelt_cell_on_record_is_reported_by_file_and_field_not_scored() {
    let runs = tempfile::tempdir().unwrap();
    let run = runs.path().join("broken");
    run_folder(&run, false);
    let mut bad = result("none", 0, 90_000);
    bad["iteration"] = bad["iterations"].take();
    bad.as_object_mut().unwrap().remove("iterations");
    cell(&run, "none", 0, bad);
    let record = read_record(&registry(), runs.path()).unwrap();
    let e = &record.experiments[0];
    assert!(e.claims.is_empty());
    let err = e.error.as_deref().unwrap();
    assert!(err.contains("crank__none__seed0.json") && err.contains("iterations"), "{err}");
    assert!(record.markdown().contains("not reduced"), "{}", record.markdown());
}
