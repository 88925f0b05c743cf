//! The chapter-2 task demonstrations (§2.3.3, §2.4.2.1) produce teaching signals of the thesis's
//! length (979 / 1339 / 400 samples, 24 channels inside the fixed scaling ranges) that complete
//! their task, repeat bit for bit, and the thesis's joint friction read literally (N m) lets the
//! passive arm coast only a few degrees (the measured behaviour behind that reading's wide active
//! windows; the default `passive-rich` reading is measured in `joint_model_criteria.rs`).
//!
//! Numbers below were measured with `examples/joint_model_probe.rs` / `task_demo_door.rs` /
//! `task_demo_drawer.rs` (release build, babble-sim at this commit).

use babble_lab::tasks::{
    CrankTask, DemoParams, DoorTask, DrawerTask, Task, demonstrate, demonstration, execute_offline,
    execute_online,
};

/// The thesis's friction and damping read in N m as printed (`JointModel::Literal`).
fn literal() -> DemoParams {
    DemoParams { joint_model: babble_sim::JointModel::Literal, ..DemoParams::default() }
}

/// Scaled values must lie in [0.1, 0.9]. A joint pressed on its limit may sit past it by a
/// few 1e-5 rad: babble-sim's loop-closure projection runs after the limit rows. Measured worst:
/// `literal`, door teaching, q1 at step 555, 4.1e-6 scaled (2.0e-5 rad); `passive-rich` (the
/// default), door teaching, q7 at step 886, 4.03e-5 scaled (6.1e-5 rad: the passive door drags
/// the arm onto its limits harder; 1.08e-5 at q5 before the door's PD gains became 200/15,
/// whose softer joints sit deeper in the limit rows); crank and drawer: none.
const SCALED_SLACK: f64 = 5e-5;

fn assert_in_scaling(task: &Task) {
    for params in [DemoParams::default(), literal()] {
        assert_in_scaling_under(task, &params);
    }
}

fn assert_in_scaling_under(task: &Task, params: &DemoParams) {
    let set = demonstration(task, params).unwrap();
    assert_eq!(set.sequences.len(), 1);
    let seq = &set.sequences[0];
    assert_eq!(seq.steps, task.steps());
    assert_eq!(set.scaling.dims(), 24);
    assert_eq!(seq.values.len(), task.steps() * 24);
    let (mut worst, mut at) = (0.0f64, String::new());
    for (i, v) in set.scaled()[0].iter().enumerate() {
        let excess = (0.1 - v).max(v - 0.9);
        if excess > worst {
            (worst, at) = (excess, format!("step {} {}", i / 24, set.scaling.channels[i % 24].name));
        }
    }
    assert!(worst <= SCALED_SLACK, "{}: {at}: {worst:e} outside [0.1, 0.9]", params.joint_model.name());
}

#[test]
fn crank_teaching_signal_has_979_steps_of_24_channels_inside_the_scaling() {
    assert_in_scaling(&Task::crank());
}

#[test]
fn door_teaching_signal_has_1339_steps_of_24_channels_inside_the_scaling() {
    assert_in_scaling(&Task::door());
}

#[test]
fn drawer_teaching_signal_has_400_steps_of_24_channels_inside_the_scaling() {
    assert_in_scaling(&Task::drawer());
}

#[test]
fn crank_demonstration_completes_10_turns_under_thesis_friction_with_passive_gaps() {
    let demo = demonstrate(&Task::crank(), &literal()).unwrap();
    let names: Vec<&str> = demo.stages.iter().map(|s| s.name).collect();
    assert_eq!(names, ["guided", "replayed", "teaching"]);
    for stage in &demo.stages {
        assert_eq!(stage.score.count, 10, "{}: {:?}", stage.name, stage.score);
    }
    // Step 1 is passive throughout; step 3 has zero-torque samples (the ±1° gaps around the
    // sides of the circle with the default 89° half-width: measured 1 % of the intervals).
    let teaching = demo.teaching();
    let passive: Vec<usize> = (0..teaching.active.len()).filter(|k| !teaching.active[*k]).collect();
    assert!(!passive.is_empty() && passive.len() < teaching.active.len() / 10, "{} passive", passive.len());
    for &k in &passive {
        assert!(teaching.row(k + 1)[14..21].iter().all(|t| *t == 0.0), "torque in passive interval {k}");
    }
}

#[test]
fn thesis_friction_stalls_the_crank_within_degrees_once_the_torque_is_off() {
    // Measured: with a ±85° window the crank stops at 0.253 turns (91°), 6° past the window;
    // with ±45°, at 0.14 turns (50°). The passive arm cannot carry a 10° gap.
    let task = Task::Crank(CrankTask { active_half_width_deg: Some(85.0), ..CrankTask::default() });
    let demo = demonstrate(&task, &literal()).unwrap();
    let teaching = demo.stages[2].score;
    assert_eq!(teaching.count, 0, "{teaching:?}");
    assert!(teaching.progress > 85.0 / 360.0 && teaching.progress < 100.0 / 360.0, "{teaching:?}");
}

#[test]
fn door_demonstration_completes_30_cycles_of_the_reachable_range_under_literal_friction() {
    let demo = demonstrate(&Task::door(), &literal()).unwrap();
    for stage in &demo.stages {
        assert_eq!(stage.score.count, 30, "{}: {:?}", stage.name, stage.score);
    }
    // Measured: 70 % of the intervals are active with the default 50° width.
    let active = demo.teaching().active_fraction();
    assert!(active > 0.5 && active < 0.9, "active fraction {active}");
}

#[test]
fn drawer_demonstration_opens_and_closes_twice_by_at_least_0_36_m() {
    let demo = demonstrate(&Task::drawer(), &DemoParams::default()).unwrap();
    assert_eq!(demo.score.count, 2, "{:?}", demo.score);
    assert!(demo.score.progress > 0.5, "opening {}", demo.score.progress);
}

#[test]
fn the_same_demonstration_twice_is_bit_identical() {
    let quick = Task::Crank(CrankTask { turns: 2, steps: 200, ..CrankTask::default() });
    let a = demonstration(&quick, &DemoParams::default()).unwrap();
    let b = demonstration(&quick, &DemoParams::default()).unwrap();
    let bits = |s: &babble_lab::dataset::SequenceSet| {
        s.sequences[0].values.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn replaying_the_teaching_angles_offline_and_online_turns_the_crank() {
    let quick = Task::Crank(CrankTask { turns: 2, steps: 200, ..CrankTask::default() });
    let params = DemoParams::default();
    let demo = demonstrate(&quick, &params).unwrap();
    let rec = demo.teaching();
    let targets: Vec<Vec<f64>> = (1..rec.steps).map(|k| rec.q(k, 7).to_vec()).collect();
    let offline = execute_offline(&quick, &params, &targets).unwrap();
    assert_eq!(offline.recording.steps, rec.steps);
    assert_eq!(offline.score.count, 2, "{:?}", offline.score);
    let online = execute_online(&quick, &params, rec.steps, |k, _| targets[k].clone()).unwrap();
    assert_eq!(online.recording.rows, offline.recording.rows, "same set points, same run");
}

#[test]
fn holding_the_start_posture_does_not_turn_the_crank() {
    let quick = Task::Crank(CrankTask { turns: 2, steps: 100, ..CrankTask::default() });
    let params = DemoParams::default();
    let run = execute_online(&quick, &params, 100, |_, s| s.q.clone()).unwrap();
    assert_eq!(run.score.count, 0);
    assert!(run.score.progress.abs() < 0.01, "{:?}", run.score);
}

#[test]
fn a_set_point_of_the_wrong_length_is_refused_naming_the_step() {
    let quick = Task::Crank(CrankTask { turns: 1, steps: 10, ..CrankTask::default() });
    let mut targets = vec![vec![0.5; 7]; 9];
    targets[4] = vec![0.5; 6];
    let err = execute_offline(&quick, &DemoParams::default(), &targets).unwrap_err().to_string();
    assert!(err.contains("set point 4 has 6 joint angles, expected 7"), "{err}");
}

#[test]
fn task_configs_refuse_unknown_fields_and_bad_values() {
    let text = "task = \"door\"\ncycles = 30\ncycels = 2\n";
    assert!(toml::from_str::<Task>(text).is_err(), "unknown fields are refused");
    let bad = Task::Door(DoorTask { open_deg: 170.0, ..DoorTask::default() });
    let err = demonstrate(&bad, &DemoParams::default()).unwrap_err().to_string();
    assert!(err.contains("door.open_deg") && err.contains("170"), "{err}");
    let bad = Task::Door(DoorTask { guide_hold: Some([-1.0, 10.0]), ..DoorTask::default() });
    let err = demonstrate(&bad, &DemoParams::default()).unwrap_err().to_string();
    assert!(err.contains("door.guide_hold[0]") && err.contains("-1"), "{err}");
    let bad = Task::Door(DoorTask {
        gains: Some(babble_sim::PdGains::uniform(6, 200.0, 15.0)),
        ..DoorTask::default()
    });
    let err = demonstrate(&bad, &DemoParams::default()).unwrap_err().to_string();
    assert!(err.contains("door.gains"), "{err}");
    let bad = Task::Drawer(DrawerTask { success_length: 0.6, ..DrawerTask::default() });
    assert!(demonstrate(&bad, &DemoParams::default()).unwrap_err().to_string().contains("success_length"));
}
