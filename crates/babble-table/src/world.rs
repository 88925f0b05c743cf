//! One tabletop episode: the rapier world of arm, tool and object, stepped under a commanded
//! joint trajectory, with table friction, grasping and camera recording.
//!
//! **Arm.** The thesis's joints are stiff and PD-controlled (eq. 2.7,
//! `τ = P(θd − θ) + D(θ̇d − θ̇)`, §3.3.1). With stiff gains the tracking error vanishes, so the
//! links are kinematic bodies that follow `θ(t) = θd(t)` exactly (clamped to the joint ranges):
//! contacts push the tool and object but never deflect the arm. `θd(t)` interpolates the
//! commanded samples linearly over each 0.2 s interval.
//!
//! **Table friction.** A 2D engine has no table, so before every physics step each free body
//! loses speed by Coulomb friction with the table, bounded so that it never reverses:
//! `v ← v − min(μ g Δt, |v|) v/|v|`, `ω ← ω − min(μ m g r_f Δt / I, |ω|) sign ω`, where `r_f`
//! is the mean distance of the body's area from its centre of mass (uniform pressure).
//! Translation and rotation are slowed independently (an approximation of the coupled
//! Coulomb patch). A grasped tool is held by the hand and feels no table friction.
//!
//! **Grasping (§3.3.3).** While grasping is allowed, the first physics step after which the
//! hand is within `grasp_distance` of the tool attaches the tool by a fixed joint at the
//! contact point, keeping their relative pose; it is never released, and the tool then no
//! longer collides with the arm. The grasp signal is 0.4 before and 0.6 from the first sample
//! at which the tool is held.

use rapier2d_f64::parry::query;
use rapier2d_f64::prelude::*;

use crate::arm::ArmModel;
use crate::camera::{Camera, SceneState};
use crate::error::{Result, TableError};
use crate::geometry::{PlanarPose, Rect};
use crate::params::WorldParams;
use crate::tools::ToolKind;

/// Grasp signal before grasping (§3.3.3).
pub(crate) const GRASP_LOW: f64 = 0.4;
/// Grasp signal after grasping (§3.3.3).
pub(crate) const GRASP_HIGH: f64 = 0.6;

const ARM_GROUP: Group = Group::GROUP_1;
const TOOL_GROUP: Group = Group::GROUP_2;
const OBJECT_GROUP: Group = Group::GROUP_3;

/// The immutable model of the world: checked parameters, arm and camera.
#[derive(Debug, Clone)]
pub struct TableModel {
    params: WorldParams,
    arm: ArmModel,
    camera: Camera,
}

impl TableModel {
    /// Checks the parameters and builds the model.
    pub fn new(params: WorldParams) -> Result<Self> {
        params.check()?;
        let arm = ArmModel::new(&params.arm);
        let camera = Camera::new(&params.camera)?;
        Ok(Self { params, arm, camera })
    }

    /// The parameters.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }

    /// The arm model.
    pub fn arm(&self) -> &ArmModel {
        &self.arm
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Object radius (m).
    pub fn object_radius(&self) -> f64 {
        self.params.table.object_diameter / 2.0
    }
}

/// The initial placement of tool and object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    /// Which tool (or the bare hand).
    pub tool: ToolKind,
    /// Pose of the tool's handle-end frame.
    pub tool_pose: PlanarPose,
    /// Object centre (m).
    pub object: [f64; 2],
}

/// When the hand may grasp the tool.
#[derive(Debug, Clone, PartialEq)]
pub enum GraspCommand {
    /// Never grasp: the tool is only pushed (non-grasping babbling).
    Never,
    /// Grasp at the first contact (grasping babbling).
    OnContact,
    /// A commanded grasp signal per sample (e.g. from the MTRNN): grasping is allowed during
    /// the interval from sample `k` to `k + 1` when `signal[k + 1] > grasp_threshold`.
    Signal(Vec<f64>),
}

/// Everything recorded at the samples of one episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The scene the episode started from.
    pub scene: Scene,
    /// Joint angles (rad), one per sample.
    pub joints: Vec<[f64; 3]>,
    /// Joint angles scaled to `[0.1, 0.9]` (§3.3.3).
    pub joints_scaled: Vec<[f64; 3]>,
    /// Camera images, `height * width` each, row-major, in `[0, 1]`.
    pub images: Vec<Vec<f64>>,
    /// Grasp signal (0.4 / 0.6).
    pub grasp: Vec<f64>,
    /// Object pose `[x, y, angle]`.
    pub object_pose: Vec<[f64; 3]>,
    /// Tool pose `[x, y, angle]` (zeros for the bare hand).
    pub tool_pose: Vec<[f64; 3]>,
    /// First sample at which the tool is held, if ever.
    pub grasped_at: Option<usize>,
    /// Largest hand-to-tool drift of the grasp after attachment (m): how far the tool's grasp
    /// point moved away from the hand's grasp point (0 if never grasped).
    pub grasp_drift: f64,
}

impl Recording {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The scene as the camera saw it at sample `k`.
    pub fn scene_state(&self, k: usize) -> SceneState {
        let t = self.tool_pose[k];
        let o = self.object_pose[k];
        SceneState {
            joints: self.joints[k],
            tool: self.scene.tool,
            tool_pose: PlanarPose::new(t[0], t[1], t[2]),
            object: [o[0], o[1]],
        }
    }
}

#[derive(Debug, Clone)]
struct ToolBody {
    body: RigidBodyHandle,
    colliders: Vec<ColliderHandle>,
    friction_radius: f64,
}

#[derive(Debug, Clone, Copy)]
struct Grasp {
    /// Grasp point in the hand body's frame and in the tool body's frame.
    in_hand: [f64; 2],
    in_tool: [f64; 2],
}

/// The mutable state of one episode.
pub struct Episode<'m> {
    model: &'m TableModel,
    scene: Scene,
    world: PhysicsWorld,
    links: [RigidBodyHandle; 3],
    hand_collider: ColliderHandle,
    tool: Option<ToolBody>,
    object: RigidBodyHandle,
    object_friction_radius: f64,
    grasp: Option<Grasp>,
    grasp_drift: f64,
    q: [f64; 3],
    physics_step: usize,
}

impl std::fmt::Debug for Episode<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Episode")
            .field("scene", &self.scene)
            .field("q", &self.q)
            .field("grasped", &self.grasp.is_some())
            .field("physics_step", &self.physics_step)
            .finish()
    }
}

impl<'m> Episode<'m> {
    /// Builds the world with the arm at `q0` (rad); refuses bodies off the desk, overlapping
    /// each other or overlapping the arm, and joint angles out of range.
    pub fn new(model: &'m TableModel, scene: Scene, q0: [f64; 3]) -> Result<Self> {
        model.arm.check_range(q0)?;
        check_on_desk(model, &scene)?;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.dt = model.params.table.dt;
        let (links, hand_collider) = insert_arm(&mut world, model, q0);
        let tool = insert_tool(&mut world, model, &scene);
        let (object, object_friction_radius) = insert_object(&mut world, model, scene.object);
        let episode = Self {
            model,
            scene,
            world,
            links,
            hand_collider,
            tool,
            object,
            object_friction_radius,
            grasp: None,
            grasp_drift: 0.0,
            q: q0,
            physics_step: 0,
        };
        episode.check_no_overlap()?;
        Ok(episode)
    }

    /// Runs a whole commanded episode: `joints[k]` (rad) is the desired angle at sample `k`;
    /// the arm starts at `joints[0]`.
    pub fn run(
        model: &'m TableModel,
        scene: Scene,
        joints: &[[f64; 3]],
        grasp: &GraspCommand,
    ) -> Result<Recording> {
        check_commands(joints, grasp)?;
        let first = joints.first().copied().ok_or(TableError::LengthMismatch {
            what: "joint command",
            expected: 2,
            got: 0,
        })?;
        let mut episode = Episode::new(model, scene, model.arm.clamp(first))?;
        let mut rec = episode.empty_recording(joints.len());
        episode.record(&mut rec);
        for (k, &q) in joints.iter().enumerate().skip(1) {
            let allowed = grasp_allowed(grasp, k, model.params.table.grasp_threshold);
            episode.advance_sample(q, allowed)?;
            episode.record(&mut rec);
        }
        rec.grasp_drift = episode.grasp_drift;
        Ok(rec)
    }

    /// Moves the arm from its current angles to `q_target` over one sample interval.
    pub fn advance_sample(&mut self, q_target: [f64; 3], grasp_allowed: bool) -> Result<()> {
        let n = self.model.params.protocol.substeps(self.model.params.table.dt);
        let q_start = self.q;
        for j in 1..=n {
            let s = j as f64 / n as f64;
            let q = std::array::from_fn(|i| q_start[i] + s * (q_target[i] - q_start[i]));
            self.physics_substep(self.model.arm.clamp(q), grasp_allowed)?;
        }
        Ok(())
    }

    /// Whether the tool is held.
    pub fn is_grasped(&self) -> bool {
        self.grasp.is_some()
    }

    /// Current joint angles (rad).
    pub fn joints(&self) -> [f64; 3] {
        self.q
    }

    /// Current object pose.
    pub fn object_pose(&self) -> PlanarPose {
        PlanarPose::from_rapier(self.world.bodies[self.object].position())
    }

    /// Current object velocity `[vx, vy]` (m/s).
    pub fn object_velocity(&self) -> [f64; 2] {
        let v = self.world.bodies[self.object].linvel();
        [v.x, v.y]
    }

    /// Current tool pose (identity for the bare hand).
    pub fn tool_pose(&self) -> PlanarPose {
        self.tool
            .as_ref()
            .map_or(PlanarPose::default(), |t| PlanarPose::from_rapier(self.world.bodies[t.body].position()))
    }

    /// Sets the object's velocity (for tests and scripted pushes).
    pub fn set_object_velocity(&mut self, v: [f64; 2], angvel: f64) {
        let body = &mut self.world.bodies[self.object];
        body.set_linvel(Vector::new(v[0], v[1]), true);
        body.set_angvel(angvel, true);
    }

    /// What the camera sees now.
    pub fn scene_state(&self) -> SceneState {
        SceneState {
            joints: self.q,
            tool: self.scene.tool,
            tool_pose: self.tool_pose(),
            object: {
                let p = self.object_pose();
                [p.x, p.y]
            },
        }
    }

    /// One physics step with the arm driven to `q`.
    pub fn physics_substep(&mut self, q: [f64; 3], grasp_allowed: bool) -> Result<()> {
        let poses = self.model.arm.link_body_poses(q);
        for (h, p) in self.links.iter().zip(poses) {
            self.world.bodies[*h].set_next_kinematic_position(p.to_rapier());
        }
        self.apply_table_friction();
        self.world.step();
        self.q = q;
        self.physics_step += 1;
        self.check_finite()?;
        if grasp_allowed && self.grasp.is_none() {
            self.try_grasp();
        }
        self.measure_grasp_drift();
        Ok(())
    }

    fn apply_table_friction(&mut self) {
        let t = &self.model.params.table;
        let decel = t.table_friction * t.gravity * t.dt;
        let mut bodies = vec![(self.object, self.object_friction_radius)];
        if let (Some(tool), None) = (&self.tool, &self.grasp) {
            bodies.push((tool.body, tool.friction_radius));
        }
        for (h, r_f) in bodies {
            coulomb_table_friction(&mut self.world.bodies[h], decel, r_f);
        }
    }

    fn try_grasp(&mut self) {
        let Some(tool) = &self.tool else { return };
        let hand = &self.world.colliders[self.hand_collider];
        let limit = self.model.params.table.grasp_distance;
        let mut best: Option<query::Contact> = None;
        for &c in &tool.colliders {
            let col = &self.world.colliders[c];
            if let Ok(Some(ct)) =
                query::contact(hand.position(), hand.shape(), col.position(), col.shape(), limit)
                && best.is_none_or(|b| ct.dist < b.dist)
            {
                best = Some(ct);
            }
        }
        if let Some(ct) = best.filter(|ct| ct.dist <= limit) {
            self.attach_tool((ct.point1 + ct.point2) * 0.5);
        }
    }

    fn attach_tool(&mut self, point: Vector) {
        let Some(tool) = &self.tool else { return };
        let hand_pose = *self.world.bodies[self.links[2]].position();
        let tool_pose = *self.world.bodies[tool.body].position();
        let at = Pose::from_translation(point);
        let joint = FixedJointBuilder::new()
            .local_frame1(hand_pose.inv_mul(&at))
            .local_frame2(tool_pose.inv_mul(&at))
            .contacts_enabled(false);
        self.world.insert_impulse_joint(self.links[2], tool.body, joint);
        let only_object = InteractionGroups::new(TOOL_GROUP, OBJECT_GROUP, InteractionTestMode::And);
        for &c in &tool.colliders {
            self.world.colliders[c].set_collision_groups(only_object);
        }
        let in_hand = hand_pose.inverse_transform_point(point);
        let in_tool = tool_pose.inverse_transform_point(point);
        self.grasp = Some(Grasp { in_hand: [in_hand.x, in_hand.y], in_tool: [in_tool.x, in_tool.y] });
    }

    fn measure_grasp_drift(&mut self) {
        let (Some(g), Some(tool)) = (self.grasp, &self.tool) else { return };
        let hand = self.world.bodies[self.links[2]].position();
        let tool_p = self.world.bodies[tool.body].position();
        let a = hand.transform_point(Vector::new(g.in_hand[0], g.in_hand[1]));
        let b = tool_p.transform_point(Vector::new(g.in_tool[0], g.in_tool[1]));
        self.grasp_drift = self.grasp_drift.max((a - b).length());
    }

    fn check_finite(&self) -> Result<()> {
        let finite = |h: RigidBodyHandle| {
            let p = self.world.bodies[h].position();
            p.translation.is_finite() && p.rotation.angle().is_finite()
        };
        if !finite(self.object) {
            return Err(TableError::Diverged { step: self.physics_step, body: "object" });
        }
        if self.tool.as_ref().is_some_and(|t| !finite(t.body)) {
            return Err(TableError::Diverged { step: self.physics_step, body: "tool" });
        }
        Ok(())
    }

    fn check_no_overlap(&self) -> Result<()> {
        let mut named: Vec<(String, ColliderHandle)> = self
            .links
            .iter()
            .enumerate()
            .flat_map(|(i, &b)| {
                self.world.bodies[b].colliders().iter().map(move |&c| (format!("arm link {}", i + 1), c))
            })
            .collect();
        if let Some(tool) = &self.tool {
            named.extend(tool.colliders.iter().map(|&c| ("tool".to_string(), c)));
        }
        named.extend(self.world.bodies[self.object].colliders().iter().map(|&c| ("object".to_string(), c)));
        for (i, (na, ca)) in named.iter().enumerate() {
            for (nb, cb) in &named[i + 1..] {
                if na == nb || (na.starts_with("arm") && nb.starts_with("arm")) {
                    continue;
                }
                let (a, b) = (&self.world.colliders[*ca], &self.world.colliders[*cb]);
                if let Ok(Some(ct)) = query::contact(a.position(), a.shape(), b.position(), b.shape(), 0.0)
                    && ct.dist < 0.0
                {
                    return Err(TableError::Overlap { a: na.clone(), b: nb.clone(), depth: -ct.dist });
                }
            }
        }
        Ok(())
    }

    fn empty_recording(&self, n: usize) -> Recording {
        Recording {
            scene: self.scene,
            joints: Vec::with_capacity(n),
            joints_scaled: Vec::with_capacity(n),
            images: Vec::with_capacity(n),
            grasp: Vec::with_capacity(n),
            object_pose: Vec::with_capacity(n),
            tool_pose: Vec::with_capacity(n),
            grasped_at: None,
            grasp_drift: 0.0,
        }
    }

    fn record(&self, rec: &mut Recording) {
        let state = self.scene_state();
        let img = self.model.camera.capture(&self.model.arm, &state, self.model.object_radius());
        rec.images.push(img.pixels);
        rec.joints.push(self.q);
        rec.joints_scaled.push(self.model.arm.scale(self.q));
        if self.grasp.is_some() && rec.grasped_at.is_none() {
            rec.grasped_at = Some(rec.grasp.len());
        }
        rec.grasp.push(if self.grasp.is_some() { GRASP_HIGH } else { GRASP_LOW });
        rec.object_pose.push(self.object_pose().to_array());
        rec.tool_pose.push(self.tool_pose().to_array());
    }
}

/// Coulomb table friction on one body, bounded so it never reverses the motion (module doc).
fn coulomb_table_friction(body: &mut RigidBody, decel: f64, friction_radius: f64) {
    let v = body.linvel();
    let speed = v.length();
    if speed > 0.0 {
        let new = v * ((speed - decel.min(speed)) / speed);
        body.set_linvel(new, false);
    }
    let inertia = body.mass_properties().local_mprops.principal_inertia();
    let w = body.angvel();
    if w != 0.0 && inertia > 0.0 {
        let dw = (decel * body.mass() * friction_radius / inertia).min(w.abs());
        body.set_angvel(w - dw * w.signum(), false);
    }
}

fn grasp_allowed(cmd: &GraspCommand, k: usize, threshold: f64) -> bool {
    match cmd {
        GraspCommand::Never => false,
        GraspCommand::OnContact => true,
        GraspCommand::Signal(s) => s[k] > threshold,
    }
}

fn check_commands(joints: &[[f64; 3]], grasp: &GraspCommand) -> Result<()> {
    if joints.len() < 2 {
        return Err(TableError::LengthMismatch { what: "joint command", expected: 2, got: joints.len() });
    }
    if let Some(step) = joints.iter().position(|q| q.iter().any(|v| !v.is_finite())) {
        return Err(TableError::NonFinite { what: "joint command", step });
    }
    if let GraspCommand::Signal(s) = grasp {
        if s.len() != joints.len() {
            return Err(TableError::LengthMismatch {
                what: "grasp signal",
                expected: joints.len(),
                got: s.len(),
            });
        }
        if let Some(step) = s.iter().position(|v| !v.is_finite()) {
            return Err(TableError::NonFinite { what: "grasp signal", step });
        }
    }
    Ok(())
}

fn check_on_desk(model: &TableModel, scene: &Scene) -> Result<()> {
    let t = &model.params.table;
    let off = |body: &'static str, p: [f64; 2]| TableError::OffDesk {
        body,
        x: p[0],
        y: p[1],
        min_x: t.desk_min[0],
        max_x: t.desk_max[0],
        min_y: t.desk_min[1],
        max_y: t.desk_max[1],
    };
    let inside = |p: [f64; 2]| (0..2).all(|k| p[k] >= t.desk_min[k] && p[k] <= t.desk_max[k]);
    for rect in scene.tool.rects() {
        if let Some(c) = rect.corners(&scene.tool_pose).into_iter().find(|&c| !inside(c)) {
            return Err(off("tool", c));
        }
    }
    let r = model.object_radius();
    let [x, y] = scene.object;
    for p in [[x - r, y], [x + r, y], [x, y - r], [x, y + r]] {
        if !inside(p) {
            return Err(off("object", scene.object));
        }
    }
    Ok(())
}

fn insert_arm(
    world: &mut PhysicsWorld,
    model: &TableModel,
    q0: [f64; 3],
) -> ([RigidBodyHandle; 3], ColliderHandle) {
    let poses = model.arm.link_body_poses(q0);
    let groups = InteractionGroups::new(ARM_GROUP, TOOL_GROUP | OBJECT_GROUP, InteractionTestMode::And);
    let mut colliders = Vec::with_capacity(3);
    let links = std::array::from_fn(|i| {
        let half = model.arm.link_rect(i).half;
        let body = RigidBodyBuilder::kinematic_position_based().pose(poses[i].to_rapier());
        let col = ColliderBuilder::cuboid(half[0], half[1])
            .friction(model.params.table.contact_friction)
            .collision_groups(groups);
        let (b, c) = world.insert(body, col);
        colliders.push(c);
        b
    });
    (links, colliders[2])
}

fn insert_tool(world: &mut PhysicsWorld, model: &TableModel, scene: &Scene) -> Option<ToolBody> {
    let rects = scene.tool.rects();
    if rects.is_empty() {
        return None;
    }
    let t = &model.params.table;
    let density = t.tool_mass / rects.iter().map(Rect::area).sum::<f64>();
    let groups = InteractionGroups::new(TOOL_GROUP, ARM_GROUP | OBJECT_GROUP, InteractionTestMode::And);
    let body =
        world.insert_body(RigidBodyBuilder::dynamic().pose(scene.tool_pose.to_rapier()).can_sleep(false));
    let colliders = rects
        .iter()
        .map(|r| {
            let col = ColliderBuilder::cuboid(r.half[0], r.half[1])
                .translation(Vector::new(r.center[0], r.center[1]))
                .density(density)
                .friction(t.contact_friction)
                .collision_groups(groups);
            world.insert_collider(col, Some(body))
        })
        .collect();
    let com = world.bodies[body].local_center_of_mass();
    let friction_radius = mean_distance(&rects, [com.x, com.y]);
    Some(ToolBody { body, colliders, friction_radius })
}

fn insert_object(world: &mut PhysicsWorld, model: &TableModel, at: [f64; 2]) -> (RigidBodyHandle, f64) {
    let t = &model.params.table;
    let r = model.object_radius();
    let density = t.object_mass / (std::f64::consts::PI * r * r);
    let groups = InteractionGroups::new(OBJECT_GROUP, ARM_GROUP | TOOL_GROUP, InteractionTestMode::And);
    let body = RigidBodyBuilder::dynamic().translation(Vector::new(at[0], at[1])).can_sleep(false);
    let col = ColliderBuilder::ball(r).density(density).friction(t.contact_friction).collision_groups(groups);
    let (b, _) = world.insert(body, col);
    // Mean distance from the centre of a uniform disk: 2R/3.
    (b, 2.0 * r / 3.0)
}

/// Mean distance of the area of `rects` from `center` (m), by midpoint quadrature on a grid of
/// at most 2.5 mm cells.
pub(crate) fn mean_distance(rects: &[Rect], center: [f64; 2]) -> f64 {
    let (mut sum, mut area) = (0.0, 0.0);
    for r in rects {
        let nx = ((2.0 * r.half[0]) / 0.0025).ceil().max(1.0) as usize;
        let ny = ((2.0 * r.half[1]) / 0.0025).ceil().max(1.0) as usize;
        let (dx, dy) = (2.0 * r.half[0] / nx as f64, 2.0 * r.half[1] / ny as f64);
        for i in 0..nx {
            for j in 0..ny {
                let x = r.center[0] - r.half[0] + (i as f64 + 0.5) * dx;
                let y = r.center[1] - r.half[1] + (j as f64 + 0.5) * dy;
                sum += ((x - center[0]).powi(2) + (y - center[1]).powi(2)).sqrt() * dx * dy;
                area += dx * dy;
            }
        }
    }
    sum / area
}
