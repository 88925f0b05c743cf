//! Claim: the object stays put unless touched, and table friction slows a sliding object at
//! the Coulomb rate `μ g` without ever reversing it (module doc of `world`).

use babble_table::{Episode, PlanarPose, Scene, TableModel, ToolKind, WorldParams};

fn bare_scene(object: [f64; 2]) -> Scene {
    Scene { tool: ToolKind::Hand, tool_pose: PlanarPose::default(), object }
}

fn initial_q(model: &TableModel) -> [f64; 3] {
    model.params().protocol.initial_joints_deg.map(f64::to_radians)
}

#[test]
fn untouched_object_does_not_move() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let q0 = initial_q(&model);
    let mut ep = Episode::new(&model, bare_scene([-0.3, 0.6]), q0).unwrap();
    // The arm moves, but nowhere near the object (the shoulder only turns a little).
    for k in 1..=10 {
        let q = [q0[0] + 0.01 * k as f64, q0[1], q0[2]];
        ep.advance_sample(q, false).unwrap();
    }
    let p = ep.object_pose();
    assert_eq!([p.x, p.y, p.angle], [-0.3, 0.6, 0.0]);
}

#[test]
fn sliding_object_slows_at_coulomb_rate_and_stops_without_reversing() {
    let params = WorldParams::default();
    let (mu, g, dt) = (params.table.table_friction, params.table.gravity, params.table.dt);
    let model = TableModel::new(params).unwrap();
    let q0 = initial_q(&model);
    let mut ep = Episode::new(&model, bare_scene([-0.4, 0.4]), q0).unwrap();
    let v0 = 0.5;
    ep.set_object_velocity([0.0, v0], 0.0);
    let mut last_speed = v0;
    let mut steps = 0;
    // Expected stopping distance of the discrete scheme: v_k = v0 - k μ g dt (friction applied
    // before each step), x += v_k dt, until v_k = 0.
    let a = mu * g * dt;
    let n_stop = (v0 / a).ceil() as usize;
    let expected: f64 = (1..=n_stop).map(|k| (v0 - k as f64 * a).max(0.0) * dt).sum();
    while steps < 200 {
        ep.physics_substep(q0, false).unwrap();
        steps += 1;
        let v = ep.object_velocity();
        assert!(v[1] >= 0.0, "friction reversed the motion at step {steps}: vy = {}", v[1]);
        assert!(v[0].abs() < 1e-12);
        let speed = v[1];
        if last_speed > a {
            assert!((last_speed - speed - a).abs() < 1e-9, "step {steps}: dv = {}", last_speed - speed);
        }
        last_speed = speed;
    }
    assert_eq!(last_speed, 0.0, "object still sliding after 2 s");
    let travelled = ep.object_pose().y - 0.4;
    assert!((travelled - expected).abs() < 1e-9, "travelled {travelled}, expected {expected}");
    // Continuous-time check: v0^2 / (2 μ g) = 0.0425 m, within one step's travel.
    assert!((travelled - v0 * v0 / (2.0 * mu * g)).abs() < v0 * dt);
}

#[test]
fn spinning_object_spins_down() {
    let model = TableModel::new(WorldParams::default()).unwrap();
    let q0 = initial_q(&model);
    let mut ep = Episode::new(&model, bare_scene([-0.4, 0.4]), q0).unwrap();
    ep.set_object_velocity([0.0, 0.0], 5.0);
    for _ in 0..200 {
        ep.physics_substep(q0, false).unwrap();
    }
    let p = ep.object_pose();
    assert!(p.angle > 0.0, "it did spin");
    assert!((p.x + 0.4).abs() < 1e-12 && (p.y - 0.4).abs() < 1e-12, "spinning alone moved it");
    // Spun down: another step leaves the angle unchanged.
    ep.physics_substep(q0, false).unwrap();
    assert_eq!(ep.object_pose().angle, p.angle);
}
