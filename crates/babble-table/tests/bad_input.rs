//! Claim: bad input is refused with a clear error naming the numbers: unknown tool names,
//! tools off the desk or overlapping the arm, image sizes that do not divide, bad commands.

use babble_table::{Episode, GraspCommand, PlanarPose, Scene, TableError, TableModel, ToolKind, WorldParams};

fn q0(model: &TableModel) -> [f64; 3] {
    model.params().protocol.initial_joints_deg.map(f64::to_radians)
}

#[test]
fn unknown_tool_name_is_refused() {
    let err = ToolKind::parse("hammer").unwrap_err();
    assert!(matches!(err, TableError::UnknownTool { ref name } if name == "hammer"));
    assert!(err.to_string().contains("hammer"));
    assert_eq!(ToolKind::parse_list("I,T").unwrap(), vec![ToolKind::I, ToolKind::T]);
    for t in ToolKind::ALL {
        assert_eq!(ToolKind::parse(t.name()).unwrap(), t);
    }
}

#[test]
fn tool_off_the_desk_is_refused() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let scene = Scene { tool: ToolKind::I, tool_pose: PlanarPose::new(0.5, 0.6, 0.0), object: [-0.3, 0.5] };
    let err = Episode::new(&model, scene, q0(&model)).unwrap_err();
    assert!(matches!(err, TableError::OffDesk { body: "tool", .. }), "{err}");
}

#[test]
fn tool_overlapping_the_arm_is_refused() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    // The initial pose's forearm passes through (0.18, 0.08); lay the tool across it.
    let scene = Scene {
        tool: ToolKind::I,
        tool_pose: PlanarPose::new(0.38, 0.08, std::f64::consts::FRAC_PI_2),
        object: [-0.3, 0.5],
    };
    let err = Episode::new(&model, scene, q0(&model)).unwrap_err();
    assert!(
        matches!(err, TableError::Overlap { ref a, ref b, .. } if a.starts_with("arm") && b == "tool"),
        "{err}"
    );
}

#[test]
fn object_overlapping_the_tool_is_refused() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let scene =
        Scene { tool: ToolKind::I, tool_pose: PlanarPose::new(-0.12, 0.16, 0.0), object: [-0.12, 0.3] };
    let err = Episode::new(&model, scene, q0(&model)).unwrap_err();
    assert!(matches!(err, TableError::Overlap { .. }), "{err}");
}

#[test]
fn image_size_that_does_not_divide_is_refused() {
    let mut params = WorldParams::default();
    params.camera.width = 30;
    let err = TableModel::new(params).unwrap_err();
    assert_eq!(
        err,
        TableError::ImageSizeNotDivisible { render_width: 320, render_height: 240, width: 30, height: 24 }
    );
}

#[test]
fn bad_commands_are_refused() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let scene = Scene { tool: ToolKind::Hand, tool_pose: PlanarPose::default(), object: [-0.3, 0.5] };
    let q = q0(&model);
    let err = Episode::run(&model, scene, &[q], &GraspCommand::Never).unwrap_err();
    assert!(matches!(err, TableError::LengthMismatch { .. }));
    let err = Episode::run(&model, scene, &[q, q], &GraspCommand::Signal(vec![0.4])).unwrap_err();
    assert!(matches!(err, TableError::LengthMismatch { expected: 2, got: 1, .. }));
    let err = Episode::run(&model, scene, &[q, [f64::NAN, 0.0, 0.0]], &GraspCommand::Never).unwrap_err();
    assert!(matches!(err, TableError::NonFinite { step: 1, .. }));
}

#[test]
fn non_positive_time_step_is_refused() {
    let mut params = WorldParams::default();
    params.table.dt = 0.0;
    assert!(matches!(
        TableModel::new(params).unwrap_err(),
        TableError::InvalidParameter { field: "table.dt", .. }
    ));
}
