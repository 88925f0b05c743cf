//! The URDFs people have load as Pinocchio's reduced models: the chain to the chosen end
//! effector moves, everything else (fixed frames, fingers held at a stated position, links past
//! the end effector) is merged into the body it hangs from, with the same dynamics as the arm
//! written with those joints fixed; floating bases, closed loops and unknown end effectors are
//! refused naming the joint or link.

use std::collections::BTreeMap;

use babble_sim::urdf::UrdfOptions;
use babble_sim::{ArmData, ArmModel, SimError, dynamics, kinematics};

const BOX: &str = r#"<inertial><origin xyz="0.05 0.01 0.1" rpy="0.1 0.2 0.3"/><mass value="1.5"/><inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.01"/></inertial>"#;

/// A 2-link arm on a fixed base frame, with a tool frame and a prismatic finger on link `b`;
/// `finger` is the finger joint's type and extra elements.
fn gripper_arm(finger: &str) -> String {
    format!(
        r#"<robot name="g">
  <link name="world"/><link name="base"/>
  <link name="a">{BOX}</link><link name="b">{BOX}</link>
  <link name="tool"/><link name="finger">{BOX}</link>
  <joint name="base_joint" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 0.3" rpy="0 0 0.5"/></joint>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0 0 0.4" rpy="0.3 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="b"/><child link="tool"/><origin xyz="0 0 0.3"/></joint>
  <joint name="finger_joint" {finger}><parent link="b"/><child link="finger"/><origin xyz="0.02 0 0.25" rpy="0 0.4 0"/></joint>
</robot>"#
    )
}

const PRISMATIC: &str =
    r#"type="prismatic"><axis xyz="1 0 0"/><limit lower="0.01" upper="0.04" effort="1" velocity="1"/"#;

fn load(text: &str, options: &UrdfOptions) -> babble_sim::Result<ArmModel> {
    ArmModel::from_urdf_str_with(text, options)
}

/// Mass matrix, bias and end effector of `model` at a fixed state.
fn dynamics_at(model: &ArmModel) -> Vec<f64> {
    let (q, qd) = ([0.4, -1.1], [0.7, -0.3]);
    let mut data = ArmData::new(model);
    let mut out: Vec<f64> = dynamics::crba(model, &mut data, &q).unwrap().iter().copied().collect();
    out.extend(dynamics::bias_forces(model, &mut data, &q, &qd).unwrap().iter());
    out.extend(kinematics::ee_position_at(model, &mut data, &q).unwrap().iter());
    out
}

#[test]
fn a_held_finger_equals_the_same_finger_fixed_at_that_position() {
    let held = load(&gripper_arm(PRISMATIC), &UrdfOptions::ee("tool")).unwrap();
    assert_eq!(held.dof(), 2);
    // Held at 0 clamped into [0.01, 0.04]: the fixed twin has the finger origin moved by 0.01 along
    // the finger axis (x of the finger joint frame, rotated by pitch 0.4).
    let (c, s) = (0.4f64.cos(), 0.4f64.sin());
    let fixed_twin = gripper_arm(r#"type="fixed""#).replace(
        r#"<origin xyz="0.02 0 0.25" rpy="0 0.4 0"/>"#,
        &format!(r#"<origin xyz="{} 0 {}" rpy="0 0.4 0"/>"#, 0.02 + 0.01 * c, 0.25 - 0.01 * s),
    );
    let fixed = load(&fixed_twin, &UrdfOptions::ee("tool")).unwrap();
    for (a, b) in dynamics_at(&held).iter().zip(dynamics_at(&fixed)) {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
}

#[test]
fn a_stated_hold_position_is_used_and_checked() {
    let text = gripper_arm(PRISMATIC);
    let at =
        |q: f64| UrdfOptions { ee: Some("tool".into()), hold: BTreeMap::from([("finger_joint".into(), q)]) };
    let a = load(&text, &at(0.01)).unwrap();
    assert_eq!(a, load(&text, &UrdfOptions::ee("tool")).unwrap(), "default = 0 clamped = 0.01");
    assert_ne!(a, load(&text, &at(0.03)).unwrap());
    let err = load(&text, &at(0.5)).unwrap_err().to_string();
    assert!(err.contains("finger_joint") && err.contains("outside its limits"), "{err}");
    let on_chain = UrdfOptions { ee: Some("tool".into()), hold: BTreeMap::from([("j2".into(), 0.0)]) };
    let err = load(&text, &on_chain).unwrap_err().to_string();
    assert!(err.contains("`j2`") && err.contains("on the chain"), "{err}");
}

#[test]
fn the_chain_to_the_finger_moves_the_finger_and_holds_nothing() {
    let m = load(&gripper_arm(PRISMATIC), &UrdfOptions::ee("finger")).unwrap();
    let names: Vec<&str> = m.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["j1", "j2", "finger_joint"]);
    assert!(m.frame_index("tool").is_some() && m.frame_index("world").is_some());
}

#[test]
fn several_leaves_need_an_end_effector_and_the_error_lists_them() {
    let err = load(&gripper_arm(PRISMATIC), &UrdfOptions::default()).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, SimError::EndEffector { .. }), "{msg}");
    assert!(msg.contains("`tool`") && msg.contains("`finger`"), "{msg}");
    let err = load(&gripper_arm(PRISMATIC), &UrdfOptions::ee("hand")).unwrap_err().to_string();
    assert!(err.contains("hand") && err.contains("not a link") && err.contains("`tool`"), "{err}");
}

#[test]
fn continuous_joints_and_joints_without_a_range_are_unlimited() {
    let text = gripper_arm(PRISMATIC).replace(r#"lower="-2" upper="2""#, r#"lower="0" upper="0""#);
    let m = load(&text, &UrdfOptions::ee("tool")).unwrap();
    assert_eq!(m.limits(), (vec![f64::NEG_INFINITY; 2], vec![f64::INFINITY; 2]));
    let empty = gripper_arm(PRISMATIC).replace(r#"lower="-2" upper="2""#, r#"lower="1" upper="1""#);
    let err = load(&empty, &UrdfOptions::ee("tool")).unwrap_err().to_string();
    assert!(err.contains("`j1`") && err.contains("below upper"), "{err}");
}

#[test]
fn a_floating_base_is_refused_naming_the_joint() {
    let text = gripper_arm(PRISMATIC)
        .replace(r#"name="base_joint" type="fixed""#, r#"name="base_joint" type="floating""#);
    let err = load(&text, &UrdfOptions::ee("tool")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, SimError::FloatingBase { ref joint, .. } if joint == "base_joint"), "{msg}");
    assert!(msg.contains("floating base") && msg.contains("`base`"), "{msg}");
}

#[test]
fn a_closed_loop_is_refused_naming_the_link_and_joints() {
    let text = gripper_arm(PRISMATIC).replace(
        "</robot>",
        r#"<joint name="loop" type="fixed"><parent link="finger"/><child link="a"/></joint></robot>"#,
    );
    let err = load(&text, &UrdfOptions::ee("tool")).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, SimError::ClosedLoop { ref link, .. } if link == "a"), "{msg}");
    assert!(msg.contains("`j1`") && msg.contains("`loop`"), "{msg}");
}

#[test]
fn a_planar_joint_is_refused_naming_it() {
    let text = gripper_arm(r#"type="planar"><axis xyz="0 0 1"/"#);
    let err = load(&text, &UrdfOptions::ee("tool")).unwrap_err().to_string();
    assert!(err.contains("`finger_joint`") && err.contains("planar"), "{err}");
}
