//! Claim 2.8-d ("no significant difference in the performance even with different door
//! sizes", §2.3.4.2) end to end at quick size: `door-sizes` fine-tunes the quick door (Figure
//! 2.6's cached fine-tuning when run beside it), runs the network online on the doors of handle
//! radius 0.55, 0.45 and 0.40 m, and reduces the cells to the no-difference row with one Fisher
//! test per unseen radius. Direct learning only (`--cells none/`), 2 seeds, to stay short.

use babble_lab::experiments::registry;
use babble_lab::output::read_json;
use babble_lab::reproduce::{Settings, Silent, Verdict, run_experiments};
use serde_json::Value;

#[test]
fn door_sizes_quick_runs_end_to_end_to_the_no_difference_row() {
    let out = tempfile::tempdir().unwrap();
    let settings =
        Settings { cells: Some("none/".into()), ..Settings::new(true, None, vec!["door-sizes".into()]) };
    let outcomes = run_experiments(&registry(), &settings, out.path(), 1, &Silent).unwrap();
    let claims = &outcomes[0].reduced.claims;
    assert_eq!(claims.len(), 1, "{claims:?}");
    let row = &claims[0];
    assert!(
        row.rule.contains("a claim of no difference") && row.rule.contains("<= 15 points"),
        "{}",
        row.rule
    );
    assert!(row.test.contains("none 0.45 m p = ") && row.test.contains("none 0.40 m p = "), "{}", row.test);
    assert_ne!(row.verdict, Verdict::Inconclusive, "2 seeds decide: {row:?}");
    let summary: Value = read_json(&out.path().join("door-sizes/summary.json")).unwrap();
    for r in ["0.55", "0.45", "0.40"] {
        assert_eq!(summary["none"][r]["seeds"], 2, "{summary}");
        assert!(summary["none"][r]["cycles_mean"].as_f64().unwrap() >= 0.0);
    }
    let cell: Value = read_json(&out.path().join("door-sizes/cells/none__seed1.json")).unwrap();
    assert_eq!(cell["result"]["taught_count"], 2, "the quick door's 2 cycles are taught: {cell}");
    assert!(out.path().join("door-sizes/door_sizes.png").is_file());
}
