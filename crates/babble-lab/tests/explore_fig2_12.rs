//! Figure 2.12's pipeline on the planar arm: the crank and door demonstrations succeed by
//! their own measure, fine-tuning lowers the likelihood loss and every check is really
//! executed on the mechanism; the quick experiment writes the summary the issue asks for.

use babble_lab::experiments::fig2_12::{
    Condition, Fig2_12, Sizes, execute_generated, fine_tune_until_success,
};
use babble_lab::explore::planar::PlanarConfig;
use babble_lab::explore::tasks::{PlanarTask, PlanarTaskKind, teaching_signal};
use babble_lab::explore::variance::fresh_smtrnn;
use babble_lab::reproduce::{Experiment, Settings, Silent, run_experiments};

#[test]
fn planar_demonstrations_turn_the_crank_5_times_and_cycle_the_door_10_times() {
    // §2.5.2.3: 5 turns x 240 samples and 10 cycles x 120 samples, 1200 samples (60 s) each.
    for (task, reps) in [(PlanarTask::crank(), 5), (PlanarTask::door(), 10)] {
        let (set, demo) = teaching_signal(&task, &PlanarConfig::default()).unwrap();
        assert_eq!(set.sequences[0].steps, 1200);
        assert_eq!(demo.score.count, reps, "{:?}: {:?}", task.kind, demo.score);
        for (i, v) in set.scaled()[0].iter().enumerate() {
            assert!((0.1..=0.9).contains(v), "{:?} channel {} = {v}", task.kind, i % 11);
        }
    }
}

#[test]
fn door_fine_tuning_lowers_the_loss_and_each_check_runs_the_door() {
    let sizes = Sizes { max_iterations: 60, check_every: 30, ..Sizes::quick() };
    let task = sizes.task(PlanarTaskKind::Door);
    let (teaching, _) = teaching_signal(&task, &PlanarConfig::default()).unwrap();
    assert_eq!(teaching.sequences[0].steps, 120, "one door cycle (quick size)");
    let start = fresh_smtrnn(&teaching, &sizes.smtrnn(0)).unwrap();
    let before = execute_generated(&task, &PlanarConfig::default(), &start, &teaching).unwrap();
    assert_eq!(before.recording.steps, 120, "one executed row per generated step");
    let outcome = fine_tune_until_success(start, &teaching, &task, &sizes, |_| {}).unwrap();
    let c = &outcome.checks;
    assert!(!c.is_empty(), "{c:?}");
    assert!(c.iter().all(|c| c.progress.is_finite()));
    if outcome.success_iteration.is_none() {
        assert_eq!(c.len(), 2, "two coarse checks, no search back: {c:?}");
        assert!(c[1].loss < outcome.transfer.initial_nll, "loss did not fall: {c:?} {:?}", outcome.transfer);
    }
    assert!(outcome.transfer.weight_change > 0.0, "{:?}", outcome.transfer);
    assert!(outcome.transfer.initial_joint_mse > 0.0, "{:?}", outcome.transfer);
    assert!(outcome.seconds > 0.0);
}

#[test]
fn cells_cover_both_tasks_every_condition_and_seed() {
    let settings = Settings::new(false, None, vec![]);
    let cells = Fig2_12.cells(&settings).unwrap();
    assert_eq!(cells.len(), 2 * 5 * 5, "tasks x conditions x 5 seeds (§2.5.3)");
    assert!(cells.iter().any(|c| c.id == "door/exploratory/seed4"));
    let names: Vec<&str> = Condition::ALL.iter().map(|c| c.name()).collect();
    assert_eq!(names, ["none", "random", "exploratory", "duplicates", "uniform"]);
}

/// The whole quick experiment (15 s wall on 2 idle cores, 60-90 s when shared).
#[test]
fn quick_fig2_12_writes_the_summary_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let experiments = babble_lab::experiments::registry();
    let outcomes = run_experiments(
        &experiments,
        &Settings::new(true, None, vec!["fig2.12".into()]),
        dir.path(),
        2,
        &Silent,
    )
    .unwrap();
    let out = dir.path().join("fig2.12");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for task in ["crank", "door"] {
        for c in Condition::ALL {
            let s = &summary[task][c.name()];
            for key in
                ["iterations_mean", "iterations_std", "seconds_mean", "seeds", "success_rate", "censored"]
            {
                assert!(s[key].is_number(), "{task}/{}: {key} missing in {s}", c.name());
            }
            // The Kaplan-Meier median: null when fewer than half the seeds succeed by the cap.
            let m = &s["iterations_median"];
            assert!(m.is_number() || (m.is_null() && s["success_rate"].as_f64() <= Some(0.5)), "{s}");
            assert_eq!(s["seeds"], 1, "{task}/{}", c.name());
            for key in ["initial_nll_median", "initial_joint_mse_median", "weight_change_median"] {
                assert!(s[key].is_number(), "{task}/{}: transfer {key} missing in {s}", c.name());
            }
        }
        // All 15 exploratory motions differ from their sources (issue #22).
        assert_eq!(summary[task]["exploratory_motions_changed_min"], 15, "{task}");
        assert!(summary[task]["reduction_exploratory_vs_random"].is_number());
        let log_rank = &summary[task]["p_value_log_rank_exploratory_vs_random"];
        assert!(log_rank.is_null() || log_rank.is_number(), "{log_rank}");
    }
    assert_eq!(summary["exploratory_motions_changed_min"], summary["exploratory_motions"]);
    // One seed per condition decides nothing: every row says so.
    for c in &outcomes[0].reduced.claims {
        assert_eq!(c.verdict, babble_lab::reproduce::Verdict::Inconclusive, "{c:?}");
    }
    for f in
        ["fig2_12_crank.png", "fig2_12_door.png", "fig2_13_crank.png", "fig2_13_door.png", "variance_map.png"]
    {
        assert!(out.join(f).exists(), "{f} missing");
    }
}
