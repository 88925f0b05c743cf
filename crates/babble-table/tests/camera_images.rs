//! Claims about the overhead camera (§3.3.3): 32 x 24 images in [0, 1], the block average of
//! the 320 x 240 render, arm / tool / object distinguishable, and different tools look different.

use babble_table::camera::block_average;
use babble_table::{PlanarPose, SceneState, TableModel, ToolKind, WorldParams};

fn state(tool: ToolKind) -> SceneState {
    SceneState {
        joints: [0.0, 140f64.to_radians(), -50f64.to_radians()],
        tool,
        tool_pose: PlanarPose::new(-0.12, 0.16, 0.0),
        object: [-0.19, 0.42],
    }
}

#[test]
fn images_are_block_averages_in_unit_range() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let cam = model.camera();
    let hi = cam.render(model.arm(), &state(ToolKind::T), 0.04);
    let lo = cam.capture(model.arm(), &state(ToolKind::T), 0.04);
    assert_eq!((hi.width, hi.height, lo.width, lo.height), (320, 240, 32, 24));
    assert!(lo.pixels.iter().all(|&v| (0.0..=1.0).contains(&v)));
    // Block averaging preserves the mean grey level.
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!((mean(&hi.pixels) - mean(&lo.pixels)).abs() < 1e-12);
    assert_eq!(block_average(&hi, 32, 24), lo);
}

#[test]
fn arm_tool_and_object_have_distinct_grey_levels() {
    let params = WorldParams::default();
    let c = params.camera.clone();
    let model = TableModel::new(params).unwrap();
    let hi = model.camera().render(model.arm(), &state(ToolKind::T), 0.04);
    for level in [c.grey_desk, c.grey_arm, c.grey_tool, c.grey_object] {
        let n = hi.pixels.iter().filter(|&&v| v == level).count();
        assert!(n > 50, "grey level {level} covers only {n} pixels");
    }
    // The 8 cm object covers about π (4 cm)^2 / (4 mm)^2 = 314 render pixels (4 mm pixels).
    let obj = hi.pixels.iter().filter(|&&v| v == c.grey_object).count();
    assert!((280..=350).contains(&obj), "object pixels {obj}");
}

#[test]
fn images_of_different_tools_differ() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let imgs: Vec<Vec<f64>> =
        ToolKind::ALL.iter().map(|&t| model.camera().capture(model.arm(), &state(t), 0.04).pixels).collect();
    for i in 0..imgs.len() {
        for j in i + 1..imgs.len() {
            let d: f64 = imgs[i].iter().zip(&imgs[j]).map(|(a, b)| (a - b).abs()).sum();
            assert!(d > 0.1, "{} and {} look the same (L1 {d})", ToolKind::ALL[i], ToolKind::ALL[j]);
        }
    }
}

#[test]
fn rendering_is_deterministic() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let a = model.camera().capture(model.arm(), &state(ToolKind::J), 0.04);
    let b = model.camera().capture(model.arm(), &state(ToolKind::J), 0.04);
    assert_eq!(a, b);
}
