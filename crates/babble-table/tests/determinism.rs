//! Claim: episodes are bit-identical when rerun, replaying recorded joints reproduces the
//! recording, and the dataset does not depend on the number of threads.

use babble_table::protocol::{KeyPoses, Motion, generate_motions, run_motion};
use babble_table::{Episode, GraspCommand, TableModel, ToolKind, WorldParams};

#[test]
fn same_episode_twice_is_bit_identical() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let keys = KeyPoses::new(&model).unwrap();
    let m = Motion::all_for(ToolKind::T)[100];
    let a = run_motion(&model, &keys, &m, 7).unwrap();
    let b = run_motion(&model, &keys, &m, 7).unwrap();
    assert_eq!(a, b);
}

#[test]
fn replaying_recorded_joints_reproduces_the_episode() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let keys = KeyPoses::new(&model).unwrap();
    let m = Motion::all_for(ToolKind::I)[77];
    let rec = run_motion(&model, &keys, &m, 0).unwrap();
    let unscaled: Vec<[f64; 3]> = rec.joints_scaled.iter().map(|&s| model.arm().unscale(s)).collect();
    // Unscaling is exact to rounding; the replay must match within that rounding.
    let replay = Episode::run(&model, rec.scene, &unscaled, &GraspCommand::OnContact).unwrap();
    assert_eq!(replay.grasped_at, rec.grasped_at);
    let (a, b) = (replay.object_pose.last().unwrap(), rec.object_pose.last().unwrap());
    assert!((a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6, "{a:?} vs {b:?}");
    let exact = Episode::run(&model, rec.scene, &rec.joints, &GraspCommand::OnContact).unwrap();
    assert_eq!(exact, rec);
}

#[test]
fn dataset_is_independent_of_thread_count() {
    let mut params = WorldParams::default();
    params.protocol.object_jitter = 0.01; // exercise the seeded draws too
    let model = TableModel::new(params).unwrap();
    let keys = KeyPoses::new(&model).unwrap();
    let motions: Vec<Motion> = Motion::all_for(ToolKind::T).into_iter().step_by(8).collect();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let a = one.install(|| generate_motions(&model, &keys, &motions, 3)).unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let b = two.install(|| generate_motions(&model, &keys, &motions, 3)).unwrap();
    assert_eq!(a, b);
    let c = generate_motions(&model, &keys, &motions, 4).unwrap();
    assert_ne!(a, c, "a different seed must change the jittered scenes");
}
