//! Claims about grasping (§3.3.3): in a grasping motion the first hand-tool contact attaches
//! the tool, which then stays rigidly with the hand for the rest of the motion (grasp signal
//! 0.4 then 0.6); in a non-grasping motion the same joint trajectory pushes the tool away.

use babble_table::protocol::{Finish, KeyPoses, Motion, Side, run_motion};
use babble_table::{Episode, GraspCommand, TableModel, ToolKind, WorldParams};

fn motion(tool: ToolKind, grasp: bool) -> Motion {
    Motion { tool, object_location: 0, touch: 1, stretch: Side::Right, finish: Finish::Pull, grasp }
}

#[test]
fn grasped_tool_stays_attached_through_the_motion() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let keys = KeyPoses::new(&model).unwrap();
    for tool in [ToolKind::I, ToolKind::T, ToolKind::C] {
        let rec = run_motion(&model, &keys, &motion(tool, true), 0).unwrap();
        let k = rec.grasped_at.expect("the hand touches the tool at key pose 1");
        assert!(k <= model.params().protocol.key_steps[0], "{tool}: grasped only at sample {k}");
        assert!(rec.grasp[..k].iter().all(|&g| g == 0.4), "{tool}: signal before grasp");
        assert!(rec.grasp[k..].iter().all(|&g| g == 0.6), "{tool}: released after grasp");
        // Rigid attachment: the grasp point on the tool never leaves the grasp point on the hand
        // by more than 2 mm (the joint solver's tolerance; measured ~0.5 mm).
        assert!(rec.grasp_drift < 2e-3, "{tool}: drift {} m", rec.grasp_drift);
        // And the held tool really travels with the arm.
        let (a, b) = (rec.tool_pose[k], rec.tool_pose[rec.len() - 1]);
        assert!((a[0] - b[0]).hypot(a[1] - b[1]) > 0.05, "{tool}: tool did not move with the hand");
    }
}

#[test]
fn non_grasped_tool_is_pushed_not_carried() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let keys = KeyPoses::new(&model).unwrap();
    let rec = run_motion(&model, &keys, &motion(ToolKind::I, false), 0).unwrap();
    assert!(rec.grasped_at.is_none());
    assert!(rec.grasp.iter().all(|&g| g == 0.4));
    let first = rec.tool_pose[0];
    let pushed = rec.tool_pose[model.params().protocol.key_steps[0] + 1];
    let moved = (first[0] - pushed[0]).hypot(first[1] - pushed[1]) + (first[2] - pushed[2]).abs();
    assert!(moved > 1e-3, "the touch should push the tool (moved {moved})");
    // Carried would mean following the hand ~0.3 m to the stretched pose; pushed tools lag far behind.
    let grasped = run_motion(&model, &keys, &motion(ToolKind::I, true), 0).unwrap();
    let end = |r: &babble_table::Recording| r.tool_pose[r.len() - 1];
    let (e1, e2) = (end(&rec), end(&grasped));
    assert!((e1[0] - e2[0]).hypot(e1[1] - e2[1]) > 0.05, "pushed and carried tools end alike");
}

#[test]
fn grasp_signal_command_gates_grasping() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let keys = KeyPoses::new(&model).unwrap();
    let m = motion(ToolKind::T, true);
    let joints = keys.trajectory(&model, &m);
    let scene = babble_table::Scene {
        tool: ToolKind::T,
        tool_pose: {
            let p = model.params().protocol.tool_pose;
            babble_table::PlanarPose::new(p[0], p[1], p[2].to_radians())
        },
        object: model.params().protocol.object_locations[0],
    };
    let low = vec![0.4; joints.len()];
    let rec = Episode::run(&model, scene, &joints, &GraspCommand::Signal(low)).unwrap();
    assert!(rec.grasped_at.is_none(), "signal 0.4 must never grasp");
    let high = vec![0.6; joints.len()];
    let rec = Episode::run(&model, scene, &joints, &GraspCommand::Signal(high)).unwrap();
    let on_contact = Episode::run(&model, scene, &joints, &GraspCommand::OnContact).unwrap();
    assert!(rec.grasped_at.is_some());
    assert_eq!(rec, on_contact, "signal 0.6 throughout = grasp on first contact");
}
