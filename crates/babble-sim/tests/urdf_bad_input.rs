//! Bad URDF input is refused with an error naming the link or joint: malformed XML, a branching
//! tree, a non-positive-definite inertia, a zero axis; the stiffness extension is read; wrong state
//! lengths name expected and actual lengths.

use babble_sim::{ArmData, ArmModel, SimError, dynamics};

fn arm(inertia: &str, extra_joint: &str, joint2_extra: &str) -> String {
    format!(
        r#"<robot name="t">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia {inertia}/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="c"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="5" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="5" velocity="1"/>{joint2_extra}</joint>
  {extra_joint}
</robot>"#
    )
}

const GOOD: &str = r#"ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1""#;

#[test]
fn a_valid_arm_loads_and_reads_the_stiffness_extension() {
    let extra = r#"<joint name="j3" type="fixed"><parent link="b"/><child link="c"/></joint>"#;
    let m = ArmModel::from_urdf_str(&arm(
        GOOD,
        extra,
        r#"<dynamics damping="3" friction="4"/><babble_stiffness value="0.5" rest="0.1"/>"#,
    ))
    .unwrap();
    assert_eq!(m.dof(), 2);
    let p = m.joints()[1].passive;
    assert_eq!((p.stiffness, p.rest, p.damping, p.friction), (0.5, 0.1, 3.0, 4.0));
    assert_eq!(m.ee_frame().name, "c", "without ee_link the last link is the end effector");
}

#[test]
fn malformed_xml_is_a_urdf_error() {
    let err = ArmModel::from_urdf_str("<robot name=\"x\"><link name=\"a\">").unwrap_err();
    assert!(matches!(err, SimError::Urdf(_)), "{err}");
}

#[test]
fn a_branching_tree_without_an_end_effector_lists_its_leaves() {
    let extra = r#"<joint name="j3" type="fixed"><parent link="a"/><child link="c"/></joint>"#;
    let err = ArmModel::from_urdf_str(&arm(GOOD, extra, "")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, SimError::EndEffector { .. }), "{msg}");
    assert!(msg.contains("`b`") && msg.contains("`c`") && msg.contains("--ee"), "{msg}");
}

#[test]
fn a_second_root_is_named() {
    let err = ArmModel::from_urdf_str(&arm(GOOD, "", "")).unwrap_err();
    assert!(matches!(err, SimError::NotSerialChain { ref link, .. } if link == "c"), "{err}");
}

#[test]
fn a_non_positive_definite_inertia_names_the_link() {
    let bad = r#"ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1""#;
    let extra = r#"<joint name="j3" type="fixed"><parent link="b"/><child link="c"/></joint>"#;
    let err = ArmModel::from_urdf_str(&arm(bad, extra, "")).unwrap_err();
    assert!(matches!(err, SimError::BadInertia { ref link, .. } if link == "a"), "{err}");
}

#[test]
fn a_zero_axis_or_a_bad_stiffness_names_the_joint() {
    let extra = r#"<joint name="j3" type="fixed"><parent link="b"/><child link="c"/></joint>"#;
    let text = arm(GOOD, extra, "").replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    let err = ArmModel::from_urdf_str(&text).unwrap_err();
    assert!(matches!(err, SimError::BadJoint { ref joint, .. } if joint == "j2"), "{err}");
    let err = ArmModel::from_urdf_str(&arm(GOOD, extra, r#"<babble_stiffness value="stiff"/>"#)).unwrap_err();
    assert!(matches!(err, SimError::BadJoint { ref joint, .. } if joint == "j2"), "{err}");
    let err = ArmModel::from_urdf_str(&arm(GOOD, extra, r#"<babble_stiffness value="-1"/>"#)).unwrap_err();
    assert!(matches!(err, SimError::BadJoint { ref joint, .. } if joint == "j2"), "{err}");
}

#[test]
fn a_state_of_the_wrong_length_names_expected_and_actual() {
    let model = ArmModel::actoroid().unwrap();
    let mut data = ArmData::new(&model);
    let err = dynamics::forward_dynamics(&model, &mut data, &[0.0; 6], &[0.0; 7], &[0.0; 7]).unwrap_err();
    assert_eq!(err.to_string(), "expected 7 joint positions, got 6");
}
