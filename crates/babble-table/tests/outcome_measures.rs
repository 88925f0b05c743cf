//! Claims about the outcome measures: displacement and "toward the robot" (§3.3.3), success
//! within n object diameters (Figure 3.12) and pull/swing success counts (Figure 3.10).

use babble_table::outcome::{success_rates, within_diameters};
use babble_table::protocol::{Finish, KeyPoses, Motion, generate_motions};
use babble_table::{Outcome, TableModel, ToolKind, WorldParams};

#[test]
fn within_n_diameters_is_a_distance_threshold() {
    // d = 0.08 m (§3.4.5): 0.1 m away is outside 1 d but inside 2 d.
    assert!(!within_diameters([0.1, 0.0], [0.0, 0.0], 1.0, 0.08));
    assert!(within_diameters([0.1, 0.0], [0.0, 0.0], 2.0, 0.08));
    assert!(within_diameters([0.06, 0.08], [0.0, 0.0], 1.25, 0.08), "0.1 m = 1.25 d exactly");
}

#[test]
fn outcomes_and_success_rates_agree_with_recordings() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let keys = KeyPoses::new(&model).unwrap();
    let motions: Vec<Motion> = Motion::all_for(ToolKind::T).into_iter().filter(|m| m.grasp).collect();
    let recs = generate_motions(&model, &keys, &motions, 0).unwrap();
    let thr = model.params().protocol.toward_threshold;
    let outcomes: Vec<Outcome> = recs.iter().map(|r| Outcome::measure(r, thr)).collect();
    for (r, o) in recs.iter().zip(&outcomes) {
        let (a, b) = (r.object_pose[0], r.object_pose[r.len() - 1]);
        assert_eq!(o.displacement, [b[0] - a[0], b[1] - a[1]]);
        assert_eq!(o.moved_toward_robot, a[1] - b[1] >= thr);
        assert!(o.within_diameters(o.last, 0.0, 0.08));
    }
    let rates = success_rates(&motions, &outcomes, true);
    assert_eq!(rates.len(), 2);
    for r in &rates {
        assert_eq!(r.total, 32, "4 x 4 x 2 motions per finish (Figure 3.10)");
        let direct = motions
            .iter()
            .zip(&outcomes)
            .filter(|(m, o)| m.finish == r.finish && o.moved_toward_robot)
            .count();
        assert_eq!(r.successes, direct);
    }
    // The T tool's left arm can hook the object: some pulls succeed (Figure 3.10).
    let pull = rates.iter().find(|r| r.finish == Finish::Pull).unwrap();
    assert!(pull.successes > 0);
}
