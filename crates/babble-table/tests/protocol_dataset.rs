//! Claims about the babbling protocol (§3.3.3, Figure 3.4): 128 motions per tool, 256 for the
//! training tools I and T, 30 samples each with joints in [0.1, 0.9], images in [0, 1], grasp
//! signals 0.4/0.6, and both outcomes (object pulled toward the robot or not) for every tool.

use babble_table::protocol::{KeyPoses, Motion};
use babble_table::{TableModel, ToolKind, WorldParams, generate_dataset};

#[test]
fn training_set_has_256_motions_of_30_steps_and_both_outcomes() {
    let data = generate_dataset(&[ToolKind::I, ToolKind::T], &WorldParams::default(), 0).unwrap();
    assert_eq!(data.len(), 256);
    assert_eq!(data.joints_flat().len(), 256 * 30 * 3);
    assert_eq!(data.images_flat().len(), 256 * 30 * 24 * 32);
    assert_eq!(data.grasp_flat().len(), 256 * 30);
    assert_eq!(data.object_pose_flat().len(), 256 * 30 * 3);
    assert_eq!(data.label_key_poses().len(), 256 * 3);
    assert!(data.joints_flat().iter().all(|v| (0.1..=0.9).contains(v)));
    assert!(data.images_flat().iter().all(|v| (0.0..=1.0).contains(v)));
    assert!(data.grasp_flat().iter().all(|&g| g == 0.4 || g == 0.6));
    assert_eq!(data.label_grasp().iter().filter(|&&g| g == 1).count(), 128);
    for tool in [ToolKind::I, ToolKind::T] {
        let f = data.toward_fraction(tool);
        assert!(f > 0.0 && f < 1.0, "{tool}: fraction pulled toward the robot {f}");
        // Every grasping motion of a tool grasps it: key pose 1 touches the tool.
        let grasps =
            data.motions.iter().zip(&data.outcomes).filter(|(m, o)| m.tool == tool && m.grasp && o.grasped);
        assert_eq!(grasps.count(), 64, "{tool}");
    }
}

#[test]
fn protocol_enumerates_4_x_4_x_2_x_2_x_2_distinct_motions() {
    let all = Motion::all_for(ToolKind::C);
    assert_eq!(all.len(), 128);
    let mut uniq = all.clone();
    uniq.sort_by_key(|m| (m.object_location, m.touch, m.key_pose_label(), m.grasp));
    uniq.dedup();
    assert_eq!(uniq.len(), 128);
}

#[test]
fn trajectories_pass_through_key_poses() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let keys = KeyPoses::new(&model).unwrap();
    let m = Motion::all_for(ToolKind::I)[5];
    let traj = keys.trajectory(&model, &m);
    let ks = model.params().protocol.key_steps;
    assert_eq!(traj.len(), 30);
    assert_eq!(traj[0], keys.initial);
    assert_eq!(traj[ks[0]], keys.touch[m.touch]);
    for q in &traj {
        model.arm().check_range(*q).unwrap();
    }
}

/// Takes ~20 s in release on 2 cores (1,024 motions).
#[test]
#[ignore]
fn every_tool_both_succeeds_and_fails() {
    let data = generate_dataset(&ToolKind::ALL, &WorldParams::default(), 0).unwrap();
    for tool in ToolKind::ALL {
        let f = data.toward_fraction(tool);
        assert!(f > 0.0 && f < 1.0, "{tool}: {f}");
    }
}
