//! The motor-babbling protocol of §3.3.3 / Figure 3.4 (its dataset is [`crate::dataset`]).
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
pub(crate) fn scene_for(model: &TableModel, m: &Motion, rng: &mut ChaCha8Rng) -> Scene {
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
