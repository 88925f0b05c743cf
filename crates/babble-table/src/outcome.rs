//! Outcome measures of an episode: object displacement, "moved toward the robot", success
//! within `n` object diameters of a target (Figure 3.12) and pull/swing success rates per tool
//! (Figure 3.10).
//!
//! Toward the robot means toward the desk edge `y = 0` at which the robot stands:
//! `Δ_toward = y_initial − y_final ≥ threshold` (§3.3.3 "pull the object toward itself").
//! Within `n d` of a target `p*`: `‖p_final − p*‖ ≤ n d`, `d = 0.08` m (§3.4.5).

use serde::{Deserialize, Serialize};

use crate::protocol::{Finish, Motion};
use crate::tools::ToolKind;
use crate::world::Recording;

/// What happened to the object in one episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Object centre at the first sample (m).
    pub initial: [f64; 2],
    /// Object centre at the last sample (m).
    pub last: [f64; 2],
    /// `last − initial` (m).
    pub displacement: [f64; 2],
    /// `y_initial − y_last` (m): positive when the object came toward the robot.
    pub toward_robot: f64,
    /// Whether `toward_robot ≥ threshold`.
    pub moved_toward_robot: bool,
    /// Whether the tool was grasped at some sample.
    pub grasped: bool,
}

impl Outcome {
    /// Measures a recording with the "toward the robot" threshold (m).
    pub fn measure(rec: &Recording, threshold: f64) -> Self {
        let first = rec.object_pose.first().copied().unwrap_or([0.0; 3]);
        let last = rec.object_pose.last().copied().unwrap_or(first);
        let toward = first[1] - last[1];
        Self {
            initial: [first[0], first[1]],
            last: [last[0], last[1]],
            displacement: [last[0] - first[0], last[1] - first[1]],
            toward_robot: toward,
            moved_toward_robot: toward >= threshold,
            grasped: rec.grasped_at.is_some(),
        }
    }

    /// Distance moved (m).
    pub fn distance_moved(&self) -> f64 {
        self.displacement[0].hypot(self.displacement[1])
    }

    /// Whether the object ended within `n` diameters `d` of `target` (Figure 3.12).
    pub fn within_diameters(&self, target: [f64; 2], n: f64, diameter: f64) -> bool {
        within_diameters(self.last, target, n, diameter)
    }
}

/// `‖p − target‖ ≤ n d` (§3.4.5).
pub fn within_diameters(p: [f64; 2], target: [f64; 2], n: f64, diameter: f64) -> bool {
    (p[0] - target[0]).hypot(p[1] - target[1]) <= n * diameter
}

/// Success count of one tool and one key pose 3 (Figure 3.10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SuccessRate {
    /// The tool.
    pub tool: ToolKind,
    /// Swing or pull.
    pub finish: Finish,
    /// Motions that moved the object toward the robot.
    pub successes: usize,
    /// Motions counted.
    pub total: usize,
}

impl SuccessRate {
    /// `successes / total` (0 when empty).
    pub fn rate(&self) -> f64 {
        if self.total == 0 { 0.0 } else { self.successes as f64 / self.total as f64 }
    }
}

/// Pull and swing success per tool, counting only motions with `grasp == grasping` (the
/// thesis's Figure 3.10 counts the 32 grasping motions per tool and motion).
pub fn success_rates(motions: &[Motion], outcomes: &[Outcome], grasping: bool) -> Vec<SuccessRate> {
    let mut tools: Vec<ToolKind> = motions.iter().map(|m| m.tool).collect();
    tools.sort();
    tools.dedup();
    let mut out = Vec::new();
    for tool in tools {
        for finish in [Finish::Swing, Finish::Pull] {
            let sel = motions
                .iter()
                .zip(outcomes)
                .filter(|(m, _)| m.tool == tool && m.finish == finish && m.grasp == grasping);
            let (mut successes, mut total) = (0, 0);
            for (_, o) in sel {
                total += 1;
                successes += usize::from(o.moved_toward_robot);
            }
            out.push(SuccessRate { tool, finish, successes, total });
        }
    }
    out
}
