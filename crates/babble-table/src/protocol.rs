//! The motor-babbling protocol of §3.3.3 / Figure 3.4 and the dataset it produces.
//!
//! Each motion starts from the initial pose (a) and passes smoothly through three key poses:
//! (b) one of four touches along the tool (the grasping position), (c) the arm stretched to
//! its reach and swung left or right, (d) a swing to the robot's left or a pull back toward
//! the robot. Between key samples `k_a < k_b` the desired angles follow a cosine blend
//!
//! ```text
//! q(k) = q_a + ½ (1 − cos(π (k − k_a)/(k_b − k_a))) (q_b − q_a),
//! ```
//!
//! zero-velocity at every key pose. With 4 object locations x 4 touches x 2 stretches x 2
//! finishes x {grasp, no grasp} = 128 motions per tool; I and T give the 256 teaching motions.
//! Motions are independent, so they run in parallel (rayon) and the result does not depend on
//! the number of threads.

use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::geometry::PlanarPose;
use crate::outcome::Outcome;
use crate::params::WorldParams;
use crate::tools::{SHAFT_WIDTH, ToolKind};
use crate::world::{Episode, GraspCommand, Recording, Scene, TableModel};

/// Key pose 2: the side the stretched arm swings to (Figure 3.4-(c)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    /// The robot's left (−x).
    Left,
    /// The robot's right (+x).
    Right,
}

/// Key pose 3 (Figure 3.4-(d)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum Finish {
    /// Swing the stretched arm to the robot's left.
    Swing,
    /// Pull the hand back toward the robot.
    Pull,
}

/// One protocol motion: the combination of Figure 3.4's choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Motion {
    /// The tool on the desk.
    pub tool: ToolKind,
    /// Initial object location, 0..4 (Figure 3.4-(a)).
    pub object_location: usize,
    /// Touch / grasping position along the tool, 0..4 from the handle end (Figure 3.4-(b)).
    pub touch: usize,
    /// Key pose 2.
    pub stretch: Side,
    /// Key pose 3.
    pub finish: Finish,
    /// Whether the hand grasps on contact.
    pub grasp: bool,
}

impl Motion {
    /// The 128 motions of one tool, non-grasping first, then in the order location, touch,
    /// stretch, finish.
    pub fn all_for(tool: ToolKind) -> Vec<Motion> {
        let mut v = Vec::with_capacity(128);
        for grasp in [false, true] {
            for object_location in 0..4 {
                for touch in 0..4 {
                    for stretch in [Side::Left, Side::Right] {
                        for finish in [Finish::Swing, Finish::Pull] {
                            v.push(Motion { tool, object_location, touch, stretch, finish, grasp });
                        }
                    }
                }
            }
        }
        v
    }

    /// Analysis label `[touch, stretch, finish]` (0-based; stretch 0 = left, finish 0 = swing).
    pub fn key_pose_label(&self) -> [i64; 3] {
        [self.touch as i64, i64::from(self.stretch == Side::Right), i64::from(self.finish == Finish::Pull)]
    }
}

/// The key poses of the protocol (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct KeyPoses {
    /// Figure 3.4-(a).
    pub initial: [f64; 3],
    /// Figure 3.4-(b): the four touches.
    pub touch: [[f64; 3]; 4],
    /// Figure 3.4-(c): stretched left, right.
    pub stretch: [[f64; 3]; 2],
    /// Figure 3.4-(d) swing, after stretching left, right.
    pub swing: [[f64; 3]; 2],
    /// Figure 3.4-(d) pull, after stretching left, right.
    pub pull: [[f64; 3]; 2],
}

impl KeyPoses {
    /// Computes the key poses: touches and pulls by inverse kinematics, the rest from the
    /// parameters; every pose is checked against the joint ranges.
    pub fn new(model: &TableModel) -> Result<Self> {
        let p = &model.params().protocol;
        let arm = model.arm();
        let deg = |a: [f64; 3]| a.map(f64::to_radians);
        let initial = deg(p.initial_joints_deg);
        arm.check_range(initial)?;
        let tool = tool_pose(p.tool_pose);
        let mut touch = [[0.0; 3]; 4];
        for (i, &s) in p.touch_offsets.iter().enumerate() {
            let tip = tool.transform_point([SHAFT_WIDTH / 2.0 - p.touch_depth, s]);
            touch[i] = arm.inverse(tip, touch_heading(tool.angle, p.touch_angle_deg))?;
        }
        let stretch = p.stretch_joints_deg.map(deg);
        let mut swing = stretch;
        let mut pull = stretch;
        for s in 0..2 {
            arm.check_range(stretch[s])?;
            swing[s][0] = p.swing_shoulder_deg.to_radians();
            arm.check_range(swing[s])?;
            pull[s] = pull_pose(model, stretch[s])?;
        }
        Ok(Self { initial, touch, stretch, swing, pull })
    }

    /// The 30-sample desired joint trajectory of a motion.
    pub fn trajectory(&self, model: &TableModel, m: &Motion) -> Vec<[f64; 3]> {
        let p = &model.params().protocol;
        let s = usize::from(m.stretch == Side::Right);
        let last = match m.finish {
            Finish::Swing => self.swing[s],
            Finish::Pull => self.pull[s],
        };
        let keys = [
            (0, self.initial),
            (p.key_steps[0], self.touch[m.touch]),
            (p.key_steps[1], self.stretch[s]),
            (p.key_steps[2], last),
        ];
        (0..p.steps).map(|k| blend_keys(&keys, k)).collect()
    }
}

/// The hand drawn back by `pull_distance` along the direction a shaft grasped at key pose 1
/// points (hand heading − touch angle), keeping the hand's heading.
fn pull_pose(model: &TableModel, stretch: [f64; 3]) -> Result<[f64; 3]> {
    let arm = model.arm();
    let tip = arm.fingertip(stretch);
    let heading = stretch.iter().sum::<f64>();
    let p = &model.params().protocol;
    let shaft = heading - p.touch_angle_deg.to_radians();
    let d = p.pull_distance;
    arm.inverse([tip[0] - d * shaft.cos(), tip[1] - d * shaft.sin()], heading)
}

/// Hand heading at key pose 1: `tool angle + 90° + touch angle` (see
/// [`crate::params::ProtocolParams::touch_angle_deg`]).
fn touch_heading(tool_angle: f64, touch_angle_deg: f64) -> f64 {
    tool_angle + std::f64::consts::FRAC_PI_2 + touch_angle_deg.to_radians()
}

fn tool_pose(p: [f64; 3]) -> PlanarPose {
    PlanarPose::new(p[0], p[1], p[2].to_radians())
}

/// Cosine blend through `(sample, pose)` keys (module doc); holds the last key afterwards.
fn blend_keys(keys: &[(usize, [f64; 3])], k: usize) -> [f64; 3] {
    for w in keys.windows(2) {
        let ((ka, qa), (kb, qb)) = (w[0], w[1]);
        if k >= ka && k <= kb {
            let s = (k - ka) as f64 / (kb - ka) as f64;
            let b = 0.5 * (1.0 - (std::f64::consts::PI * s).cos());
            return std::array::from_fn(|i| qa[i] + b * (qb[i] - qa[i]));
        }
    }
    keys.last().map_or([0.0; 3], |&(_, q)| q)
}

/// The initial scene of a motion; `rng` draws the optional object jitter.
pub fn scene_for(model: &TableModel, m: &Motion, rng: &mut ChaCha8Rng) -> Scene {
    let p = &model.params().protocol;
    let [x, y] = p.object_locations[m.object_location];
    let j = p.object_jitter;
    let (dx, dy) = if j > 0.0 { (rng.random_range(-j..=j), rng.random_range(-j..=j)) } else { (0.0, 0.0) };
    Scene { tool: m.tool, tool_pose: tool_pose(p.tool_pose), object: [x + dx, y + dy] }
}

/// Runs one protocol motion.
pub fn run_motion(model: &TableModel, keys: &KeyPoses, m: &Motion, seed: u64) -> Result<Recording> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scene = scene_for(model, m, &mut rng);
    let cmd = if m.grasp { GraspCommand::OnContact } else { GraspCommand::Never };
    Episode::run(model, scene, &keys.trajectory(model, m), &cmd)
}

/// The babbling dataset: motions, their recordings and outcomes, in protocol order.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The motions.
    pub motions: Vec<Motion>,
    /// One recording per motion.
    pub recordings: Vec<Recording>,
    /// One outcome per motion.
    pub outcomes: Vec<Outcome>,
    /// Samples per motion.
    pub steps: usize,
    /// Camera image `(height, width)`.
    pub image_shape: (usize, usize),
}

/// One named array of a [`Dataset`] ([`Dataset::arrays`]), values flattened row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetArray {
    /// The array's name in the npz.
    pub name: &'static str,
    /// Its shape.
    pub shape: Vec<usize>,
    /// Its values.
    pub values: ArrayValues,
}

/// The values of a [`DatasetArray`]: recordings as `f64`, labels as `i64`.
#[derive(Debug, Clone, PartialEq)]
pub enum ArrayValues {
    /// Recorded values.
    F64(Vec<f64>),
    /// Labels.
    I64(Vec<i64>),
}

/// Per-motion seed: the dataset seed mixed with the motion's index (SplitMix64 increment),
/// so that each motion's draws do not depend on thread scheduling.
fn motion_seed(seed: u64, index: usize) -> u64 {
    seed ^ (index as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// Runs `motions` in parallel (rayon); motion `i` draws from `motion_seed(seed, i)`, so the
/// result is the same for any number of threads.
pub fn generate_motions(
    model: &TableModel,
    keys: &KeyPoses,
    motions: &[Motion],
    seed: u64,
) -> Result<Vec<Recording>> {
    motions.par_iter().enumerate().map(|(i, m)| run_motion(model, keys, m, motion_seed(seed, i))).collect()
}

/// Generates the protocol's 128 motions for each tool (256 for `[I, T]`, §3.3.3).
pub fn generate_dataset(tools: &[ToolKind], params: &WorldParams, seed: u64) -> Result<Dataset> {
    let model = TableModel::new(params.clone())?;
    let keys = KeyPoses::new(&model)?;
    let motions: Vec<Motion> = tools.iter().flat_map(|&t| Motion::all_for(t)).collect();
    let recordings = generate_motions(&model, &keys, &motions, seed)?;
    let threshold = params.protocol.toward_threshold;
    let outcomes = recordings.iter().map(|r| Outcome::measure(r, threshold)).collect();
    let c = &params.camera;
    Ok(Dataset {
        motions,
        recordings,
        outcomes,
        steps: params.protocol.steps,
        image_shape: (c.height, c.width),
    })
}

impl Dataset {
    /// Number of motions.
    pub fn len(&self) -> usize {
        self.motions.len()
    }

    /// Whether there are no motions.
    pub fn is_empty(&self) -> bool {
        self.motions.is_empty()
    }

    /// `joints`, `N x steps x 3`, scaled to `[0.1, 0.9]`, flattened row-major.
    pub fn joints_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.joints_scaled.iter().flatten().copied()).collect()
    }

    /// `images`, `N x steps x height x width`, flattened.
    pub fn images_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.images.iter().flatten().copied()).collect()
    }

    /// `grasp`, `N x steps`.
    pub fn grasp_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.grasp.iter().copied()).collect()
    }

    /// `object_pose`, `N x steps x 3`.
    pub fn object_pose_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.object_pose.iter().flatten().copied()).collect()
    }

    /// `tool_pose`, `N x steps x 3`.
    pub fn tool_pose_flat(&self) -> Vec<f64> {
        self.recordings.iter().flat_map(|r| r.tool_pose.iter().flatten().copied()).collect()
    }

    /// `label_tool` (index in [`ToolKind::ALL`]), `N`.
    pub fn label_tool(&self) -> Vec<i64> {
        self.motions.iter().map(|m| m.tool.label()).collect()
    }

    /// `label_grasp_position` (touch 0..4 from the handle end), `N`.
    pub fn label_grasp_position(&self) -> Vec<i64> {
        self.motions.iter().map(|m| m.touch as i64).collect()
    }

    /// `label_key_poses` `[touch, stretch, finish]`, `N x 3`.
    pub fn label_key_poses(&self) -> Vec<i64> {
        self.motions.iter().flat_map(|m| m.key_pose_label()).collect()
    }

    /// `label_grasp` (1 = grasping motion), `N`.
    pub fn label_grasp(&self) -> Vec<i64> {
        self.motions.iter().map(|m| i64::from(m.grasp)).collect()
    }

    /// `label_object_location` (0..4), `N`.
    pub fn label_object_location(&self) -> Vec<i64> {
        self.motions.iter().map(|m| m.object_location as i64).collect()
    }

    /// Every array of the dataset with its shape, in the order and under the names of `babble
    /// table dataset`'s npz (and of the Python `babble.tabletop.dataset`): `joints`, `images`,
    /// `grasp`, `object_pose`, `tool_pose` (`f64`), then the `label_*` arrays (`i64`).
    pub fn arrays(&self) -> Vec<DatasetArray> {
        let (n, s) = (self.len(), self.steps);
        let (h, w) = self.image_shape;
        let f =
            |name, shape: Vec<usize>, values| DatasetArray { name, shape, values: ArrayValues::F64(values) };
        let i =
            |name, shape: Vec<usize>, values| DatasetArray { name, shape, values: ArrayValues::I64(values) };
        vec![
            f("joints", vec![n, s, 3], self.joints_flat()),
            f("images", vec![n, s, h, w], self.images_flat()),
            f("grasp", vec![n, s], self.grasp_flat()),
            f("object_pose", vec![n, s, 3], self.object_pose_flat()),
            f("tool_pose", vec![n, s, 3], self.tool_pose_flat()),
            i("label_tool", vec![n], self.label_tool()),
            i("label_grasp_position", vec![n], self.label_grasp_position()),
            i("label_key_poses", vec![n, 3], self.label_key_poses()),
            i("label_grasp", vec![n], self.label_grasp()),
            i("label_object_location", vec![n], self.label_object_location()),
        ]
    }

    /// Fraction of motions of `tool` that moved the object toward the robot.
    pub fn toward_fraction(&self, tool: ToolKind) -> f64 {
        let sel: Vec<bool> = self
            .motions
            .iter()
            .zip(&self.outcomes)
            .filter(|(m, _)| m.tool == tool)
            .map(|(_, o)| o.moved_toward_robot)
            .collect();
        if sel.is_empty() { 0.0 } else { sel.iter().filter(|&&b| b).count() as f64 / sel.len() as f64 }
    }
}
