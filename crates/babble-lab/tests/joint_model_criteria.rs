//! The `passive-rich` reading of §2.3.1's joint friction and damping (c, d × 0.01: N cm) lets
//! the arm move passively as §2.2.1 and §2.3.3 describe, where the `literal` reading (N m) does
//! not; the criteria are those of `babble_sim::JointModel`'s docs, measured with
//! `examples/joint_model_probe.rs` (release build, seed 0) and recorded in docs/results.md.
//!
//! (a) babbling: mean |qd| after the switch step at least a quarter of active-only babbling's over
//!     the same steps, and 90 % of 50 motions moving some joint faster than 0.05 rad/s there.
//!     Measured: passive-rich 0.472 vs 0.502 rad/s (ratio 0.94), 100 % moving; literal 0.0128 vs
//!     0.357 (ratio 0.036), 48 %.
//! (b) crank: the thesis's "only at the nearest and most distant positions". Measured: with
//!     ±60° windows the passive-rich teaching completes the 10 turns with 43 % of the samples
//!     passive, literal stalls at 0.20 turns (it needs ±89°, 1 % passive). The issue's ±20°
//!     completes under neither reading (passive-rich stalls at 0.43 turns): with the torque off,
//!     the crank and the 7 kg arm swing as a gravity pendulum about the sides of the circle
//!     (traced: 30°–153°), whatever c and d are (c = d = 0 gives 1.85 turns).
//! (c) door: at its 15° default the passive-rich teaching covers all 30 cycles of 8–53°
//!     (56 % passive), literal needs 50° for all 30 (30 % passive). Under passive-rich the door
//!     demonstration holds the arm in step 1 (P 100, D 10) and runs PD gains 200/15; without
//!     them (the fully passive step 1, 1000/50, 30°) it covered 28 cycles and its torques sat at
//!     the clamp in 7.1 % of the samples x joints (`tasks::door`'s docs).

use babble_lab::babbling::{BabblingConfig, passive_motion};
use babble_lab::tasks::{CrankTask, DemoParams, DoorTask, Task, demonstrate};
use babble_sim::JointModel;

fn demo(joint_model: JointModel) -> DemoParams {
    DemoParams { joint_model, ..DemoParams::default() }
}

#[test]
fn passive_rich_babbling_moves_after_the_switch_and_literal_barely_does() {
    let measure = |joint_model| {
        passive_motion(&BabblingConfig { count: 50, joint_model, ..BabblingConfig::default() }).unwrap()
    };
    let rich = measure(JointModel::PassiveRich);
    assert!(rich.ratio() >= 0.25, "{rich:?}");
    assert!(rich.moving_fraction >= 0.9, "{rich:?}");
    let literal = measure(JointModel::Literal);
    assert!(literal.ratio() < 0.1, "{literal:?}");
    assert!(literal.moving_fraction < 0.9, "{literal:?}");
}

#[test]
fn passive_rich_crank_coasts_between_60_degree_windows_where_literal_stalls() {
    let crank = |w: f64, joint_model| {
        let task = Task::Crank(CrankTask { active_half_width_deg: Some(w), ..CrankTask::default() });
        demonstrate(&task, &demo(joint_model)).unwrap()
    };
    let rich = crank(60.0, JointModel::PassiveRich);
    assert_eq!(rich.score.count, 10, "{:?}", rich.score);
    assert!(rich.teaching().active_fraction() < 0.6, "{}", rich.teaching().active_fraction());
    assert_eq!(crank(60.0, JointModel::Literal).score.count, 0);
    // Neither reading carries the crank through ±20° windows (module docs: gravity).
    let narrow = crank(20.0, JointModel::PassiveRich).score;
    assert!(narrow.count == 0 && narrow.progress < 0.5, "{narrow:?}");
}

#[test]
fn each_reading_has_its_own_measured_task_windows() {
    let crank = CrankTask::default();
    assert_eq!(crank.half_width_deg(JointModel::PassiveRich), 60.0);
    assert_eq!(crank.half_width_deg(JointModel::Literal), 89.0);
    let door = DoorTask::default();
    assert_eq!(door.width_deg(JointModel::PassiveRich), 15.0);
    assert_eq!(door.width_deg(JointModel::Literal), 50.0);
    let rich = demonstrate(&Task::door(), &demo(JointModel::PassiveRich)).unwrap();
    assert_eq!(rich.score.count, 30, "{:?}", rich.score);
    assert!(rich.teaching().active_fraction() < 0.5, "{}", rich.teaching().active_fraction());
}

/// The door's passive-rich teaching signal is smooth enough to learn (measured with
/// `examples/task_demo_door.rs`: torques at the ±200 N m clamp in 0.3 % of the samples x joints,
/// joints at a limit in 2.4 %, torques changing by 5.1 % of the limit a sample), where the
/// earlier demonstration (fully passive step 1, PD 1000/50, 30°) was bang-bang (7.1 %, 7.4 %,
/// 15.0 %) and was not learnt by any condition in 160,000 iterations (docs/results.md). Its
/// joint angles, run offline as PD set points, cover all 30 cycles (`taught_count`).
#[test]
fn the_passive_rich_door_demonstration_is_smooth_where_the_fully_passive_one_was_bang_bang() {
    use babble_lab::tasks::execute_offline;
    let (lo, hi) = babble_sim::ArmModel::actoroid().unwrap().limits();
    let params = demo(JointModel::PassiveRich);
    let smooth = |task: &DoorTask| {
        let d = demonstrate(&Task::Door(task.clone()), &params).unwrap();
        (d.teaching().smoothness(7, &lo, &hi, 200.0), d)
    };
    let (now, d) = smooth(&DoorTask::default());
    assert!(now.at_torque_limit < 0.01 && now.at_joint_limit < 0.04 && now.torque_change < 0.07, "{now:?}");
    let rec = d.teaching();
    let targets: Vec<Vec<f64>> = (1..rec.steps).map(|k| rec.q(k, 7).to_vec()).collect();
    let offline = execute_offline(&Task::door(), &params, &targets).unwrap();
    assert_eq!(offline.score.count, 30, "{:?}", offline.score);
    let before = DoorTask {
        gains: Some(babble_sim::PdGains::default()),
        guide_hold: Some([0.0, 0.0]),
        active_width_deg: Some(30.0),
        ..DoorTask::default()
    };
    let (then, _) = smooth(&before);
    assert!(then.at_torque_limit > 0.05 && then.torque_change > 0.1, "{then:?}");
}

#[test]
fn cache_keys_of_babbling_pretraining_and_teaching_differ_between_readings() {
    use babble_lab::reproduce::{Settings, cache_key};
    use babble_lab::taskbody::{Condition, Sizes};
    let sizes = |joint_model| {
        let settings = Settings { joint_model, ..Settings::new(true, None, vec!["fig2.6".into()]) };
        Sizes::for_settings(&settings)
    };
    let (rich, literal) = (sizes(JointModel::PassiveRich), sizes(JointModel::Literal));
    // The pre-trained model's key is (babbling config, training config); the teaching
    // signal's is (task, demonstration parameters), as `taskbody::pretrained` / `teaching_signal`.
    let pre = |s: &Sizes| {
        let b = s.babbling(Condition::Ap150, 0).unwrap();
        cache_key("pretrained", &(&b, s.pretraining(&b)))
    };
    assert_ne!(pre(&rich), pre(&literal));
    let teach = |s: &Sizes| cache_key("crank-teaching", &(s.crank(), s.demo()));
    assert_ne!(teach(&rich), teach(&literal));
}
