//! Property tests of the URDF loader (issue #21): any number in any attribute of a small arm
//! (NaN, infinities, huge, negative, zero) and any cut of the text is loaded or refused, never
//! a panic; an arm that loads has finite dynamics at q = 0 or refuses with an error.

use babble_sim::{ArmData, ArmModel, dynamics};
use proptest::prelude::*;

/// The attribute values of the template below, in order.
const SLOTS: usize = 22;

fn arm(v: &[String]) -> String {
    format!(
        r#"<robot name="t">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="{} {} {}" rpy="0 0 0"/><mass value="{}"/>
    <inertia ixx="{}" ixy="{}" ixz="0" iyy="{}" iyz="0" izz="{}"/></inertial></link>
  <link name="b"><inertial><mass value="{}"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="{} {} {}" rpy="{} 0 0"/><axis xyz="{} {} 1"/>
    <limit lower="{}" upper="{}" effort="{}" velocity="1"/><dynamics damping="{}" friction="{}"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="5" velocity="1"/><babble_stiffness value="{}" rest="{}"/></joint>
</robot>"#,
        v[0],
        v[1],
        v[2],
        v[3],
        v[4],
        v[5],
        v[6],
        v[7],
        v[8],
        v[9],
        v[10],
        v[11],
        v[12],
        v[13],
        v[14],
        v[15],
        v[16],
        v[17],
        v[18],
        v[19],
        v[20],
        v[21]
    )
}

/// Attribute text: good numbers, edge numbers, and not numbers at all.
fn number() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "0", "1", "-1", "0.5", "2", "NaN", "nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "", "x", "1 2",
    ])
    .prop_map(str::to_string)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn any_attribute_values_load_or_are_refused_never_a_panic(values in prop::collection::vec(number(), SLOTS)) {
        if let Ok(model) = ArmModel::from_urdf_str(&arm(&values)) {
            let mut data = ArmData::new(&model);
            let zeros = vec![0.0; model.dof()];
            if let Ok(qdd) = dynamics::forward_dynamics(&model, &mut data, &zeros, &zeros, &zeros) {
                prop_assert!(qdd.iter().all(|v| v.is_finite()), "{values:?}: {qdd:?}");
            }
        }
    }

    #[test]
    fn any_cut_or_edit_of_the_text_is_refused_or_loaded_never_a_panic(
        cut in any::<prop::sample::Index>(),
        edit in any::<prop::sample::Index>(),
        byte in prop::sample::select(vec![b'<', b'>', b'"', b'/', b' ', b'0', b'-', b'&']),
    ) {
        let good: Vec<String> = ["0", "0", "0", "1", "1", "0", "1", "1", "1", "0", "0", "0.1", "0", "0", "0", "-1", "1", "5", "0", "0", "0", "0"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut text = arm(&good).into_bytes();
        let i = edit.index(text.len());
        text[i] = byte;
        text.truncate(cut.index(text.len()).max(i));
        let _ = ArmModel::from_urdf_str(&String::from_utf8_lossy(&text));
    }
}
