//! The generalisation runs of §2.3.4.2-§2.3.4.3 on babble's arm: PD replay of the crank's
//! teaching signal closes on the measured joint angles and is stalled by a large enough
//! resisting torque (but not by the thesis's 2.0 N m: babble's PD gains are stiff), and bad
//! placements are refused before any training.
//!
//! Numbers measured with `examples/pd_disturbance_sweep.rs` (1-turn crank, 98 samples): PD
//! replay turns 0.999 at 0 and 2 N m, 0.978 at 40 N m, 0.412 at 80 N m; ±5° joint noise 1.003.

use babble_lab::experiments::fig2_8::crank_with_diameter;
use babble_lab::experiments::pd_compare::{disturbed, replay_targets};
use babble_lab::reproduce::{Experiment, Settings};
use babble_lab::taskbody::Sizes;
use babble_lab::tasks::{
    CrankTask, DemoParams, SensorNoise, Task, check_reachable, demonstration, pd_replay,
};

fn one_turn() -> CrankTask {
    CrankTask { turns: 1, steps: 98, ..CrankTask::default() }
}

fn replay(task: &Task, noise: &SensorNoise) -> f64 {
    let demo = DemoParams::default();
    let teaching = demonstration(&Task::Crank(one_turn()), &demo).unwrap();
    pd_replay(task, &demo, noise, &replay_targets(&teaching).unwrap()).unwrap().score.progress
}

#[test]
fn pd_replay_turns_the_crank_at_the_thesis_2nm_resisting_torque_but_stalls_at_80nm() {
    let sizes = Sizes::quick();
    let (nominal, quiet) = disturbed(&sizes, "nominal", 0).unwrap();
    assert!(replay(&nominal, &quiet) > 0.99, "PD replay of its own teaching signal must turn");
    let (thesis, _) = disturbed(&sizes, "torque2", 0).unwrap();
    assert!(replay(&thesis, &quiet) > 0.99, "measured 0.999 turns at 2 N m");
    let mut heavy = one_turn();
    heavy.crank.resisting_torque = 80.0;
    let turns = replay(&Task::Crank(heavy), &quiet);
    assert!(turns < 0.6, "80 N m against the turn should stall PD (measured 0.412), got {turns}");
}

#[test]
fn joint_noise_reaches_the_pd_loop_and_changes_the_run() {
    let task = Task::Crank(one_turn());
    let clean = replay(&task, &SensorNoise::default());
    let noisy = replay(&task, &SensorNoise::joints(20.0, 3));
    assert_ne!(clean, noisy, "PD must close on the noisy measured angles");
    assert_eq!(noisy, replay(&task, &SensorNoise::joints(20.0, 3)), "same seed, same run");
}

#[test]
fn a_crank_the_arm_cannot_reach_is_refused_before_training() {
    let sizes = Sizes::quick();
    let demo = DemoParams::default();
    for d in [0.30, 0.18, 0.14] {
        check_reachable(&crank_with_diameter(&sizes, d), &demo).unwrap();
    }
    let err = check_reachable(&crank_with_diameter(&sizes, 2.5), &demo).unwrap_err();
    assert!(err.to_string().contains("cannot attach"), "{err}");
}

#[test]
fn pd_compare_cells_pair_each_method_with_every_seed() {
    let settings = Settings::new(true, Some(2), vec![]);
    let cells = babble_lab::experiments::pd_compare::PdCompare.cells(&settings).unwrap();
    let ids: Vec<&str> = cells.iter().map(|c| c.id.as_str()).collect();
    assert_eq!(ids, ["mtrnn/seed0", "mtrnn/seed1", "pd/seed0", "pd/seed1"]);
}

/// Quick sizes, ap1 seed 0: pre-training (52 iterations to MSE 1e-4) then crank fine-tuning;
/// `reproduce fig2.6 --quick` measured the first turning check at 8500 iterations and
/// `reproduce fig2.8 --quick` 0.996 turns online on the 0.30 m crank. About 10 s.
#[test]
fn fine_tuned_after_one_babbling_motion_the_quick_crank_turns_offline_and_online() {
    use babble_lab::babbling;
    use babble_lab::experiments::fig2_8::{Feedback, mtrnn_online};
    use babble_lab::taskbody::{Condition, Resume, fine_tune_to_model, pretrain};
    use babble_lab::training::fine_tune_start;
    use babble_nn::mtrnn::InitialState;

    let sizes = Sizes::quick();
    let task = sizes.crank();
    let teaching = demonstration(&task, &DemoParams::default()).unwrap();
    let config = sizes.babbling(Condition::Ap1, 0).unwrap();
    let set = babbling::generate(&config).unwrap();
    let (model, _) = pretrain(&set, &sizes.pretraining(&config), None).unwrap();
    let start = fine_tune_start(&model, &teaching, &sizes.tuning(0)).unwrap();
    let resume = Resume::fresh(start);
    let (outcome, tuned) = fine_tune_to_model(resume, &teaching, &task, &sizes, |_, _| Ok(())).unwrap();
    let at = outcome.success_iteration.expect("the offline crank should turn within the quick cap");
    assert!(at <= sizes.max_iterations);
    let online = mtrnn_online(
        &task,
        &DemoParams::default(),
        &SensorNoise::default(),
        &tuned,
        InitialState::Sequence(0),
        sizes.crank_steps,
        Feedback::FULL,
    )
    .unwrap();
    assert!(online.score.progress > 0.9, "online run turned only {:.3}", online.score.progress);
}
