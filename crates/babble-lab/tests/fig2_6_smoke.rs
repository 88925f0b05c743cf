//! Figure 2.6's pipeline at a tiny size: pre-training on babbling lowers its error, fine-tuning
//! on the crank lowers the task error, and each check's closed-loop joint angles are really
//! executed on the crank and scored (not the thesis numbers: those need the full run).

use babble_lab::taskbody::{
    Condition, PretrainBudget, Sizes, execute_generated, fine_tune_until_success, pretrain,
};
use babble_lab::tasks::{DemoParams, demonstration};
use babble_lab::training::fine_tune_start;

/// Quick sizes cut further: 1 turn of the crank in 98 samples, 60 iterations checked every 30.
fn tiny() -> Sizes {
    Sizes {
        max_iterations: 60,
        check_every: 30,
        pretrain_budget: PretrainBudget::Fixed { iterations: 40 },
        ..Sizes::quick()
    }
}

#[test]
fn babbling_pretraining_then_crank_fine_tuning_lower_the_error_and_are_scored_on_the_crank() {
    let sizes = tiny();
    let task = sizes.crank();
    let teaching = demonstration(&task, &DemoParams::default()).unwrap();
    assert_eq!(teaching.sequences[0].steps, 98);

    let babbling = sizes.babbling(Condition::Ap1, 0).unwrap();
    assert_eq!(babbling.count, 1, "ap1 is one active-passive motion (§2.3.2)");
    let set = babble_lab::babbling::generate(&babbling).unwrap();
    let config = babble_lab::training::TrainingConfig { log_every: 10, ..sizes.pretraining(&babbling) };
    let (model, log) = pretrain(&set, &config, None).unwrap();
    assert_eq!(log.iterations, 40);
    assert!(log.mse < log.curve[0].1, "pre-training error did not fall: {:?}", log.curve);

    let start = fine_tune_start(&model, &teaching, &sizes.tuning(0)).unwrap();
    let before = execute_generated(&task, &DemoParams::default(), &start, &teaching).unwrap();
    assert_eq!(before.recording.steps, 98, "one executed row per generated step");
    assert!(before.score.progress.is_finite());

    let outcome = fine_tune_until_success(start, &teaching, &task, &sizes, |_| {}).unwrap();
    let checks = &outcome.checks;
    assert!(!checks.is_empty() && checks.len() <= 2, "{checks:?}");
    assert!(checks.iter().all(|c| c.turns.is_finite() && c.turns >= 0.0));
    if outcome.success_iteration.is_none() {
        assert_eq!(checks.len(), 2);
        assert!(checks[1].mse < checks[0].mse, "fine-tuning error did not fall: {checks:?}");
    }
}

#[test]
fn cells_cover_both_tasks_every_condition_and_seed() {
    use babble_lab::reproduce::{Experiment, Settings};
    let settings = Settings::new(true, Some(3), vec![]);
    let cells = babble_lab::experiments::fig2_6::Fig2_6.cells(&settings).unwrap();
    assert_eq!(cells.len(), 2 * 5 * 3, "crank and door x 5 conditions x 3 seeds");
    assert!(cells.iter().any(|c| c.id == "crank/ap150/seed2"));
    assert!(cells.iter().any(|c| c.id == "door/none/seed0"));
    let crank = cells.iter().find(|c| c.id == "crank/none/seed0").unwrap();
    assert_eq!(
        crank.params,
        serde_json::json!({"condition": "none", "seed": 0}),
        "old crank cells keep their params"
    );
}
