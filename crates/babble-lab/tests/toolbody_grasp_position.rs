//! The grasping position read from an episode (`toolbody::trials::grasp_touch`, Figure 3.6) is
//! the protocol's touch: a recorded grasping babbling motion, which grasps at the touch it aimed
//! for (Figure 3.4-(b)), reads back as that touch.

use babble_lab::toolbody::trials::grasp_touch;
use babble_table::protocol::{KeyPoses, run_motion};
use babble_table::{Motion, TableModel, ToolKind, WorldParams};

#[test]
fn a_protocol_grasp_reads_back_as_its_touch() {
    let table = TableModel::new(WorldParams::default()).unwrap();
    let keys = KeyPoses::new(&table).unwrap();
    let mut checked = 0;
    for tool in [ToolKind::I, ToolKind::T, ToolKind::C] {
        for m in Motion::all_for(tool).iter().filter(|m| m.grasp && m.object_location == 0) {
            let rec = run_motion(&table, &keys, m, 0).unwrap();
            if rec.grasped_at.is_some() {
                assert_eq!(grasp_touch(&table, &rec), Some(m.touch), "{m:?}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 24, "only {checked} of 48 protocol motions grasped");
}
