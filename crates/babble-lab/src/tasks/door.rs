//! The door-opening/closing task of thesis §2.3.3: the ACTOROID arm opens and closes a door
//! (handle radius 0.55 m) 30 times in 66.95 s (1339 samples at 0.05 s), pushing only at the
//! start of each opening and each closing and moving passively in between.
//!
//! Step 1 drives the door by the fifth-order polynomial of `babble_sim::drive` between 0 and the
//! open angle, one way in `T Δt / (2 N)` (N cycles, T samples). Step 3 is active during stroke
//! k (opening when k is even) while the door is within `active_width_deg` of that stroke's
//! starting angle: opening, `s ≤ s_closed + w`; closing, `s ≥ s_open − w`.
//!
//! **Reachable range (deviation).** The thesis opens the door 0–145° and counts a cycle when it
//! covers 8–138°. With the 0.55 m radius, the 145° arc has a 1.05 m chord, more than the
//! ACTOROID arm can span; with babble's door placement only about 80° is reachable from the
//! closed position by inverse kinematics (`babble_sim::mechanisms::door`). Reachable is not
//! enough for step 1: at the thesis's speed (one stroke in 1.12 s) the *passive* arm, dragged
//! by the driven door, drifts in its null space while closing and is pulled past its joint
//! limits (measured with `examples/task_demo_door.rs` with `--open`: open 80° → q3 1.42 rad
//! beyond its limit and joint-speed spikes near 300 rad/s; open 70° → 1.41 rad beyond; open
//! 60° → inside the limits throughout). The task therefore opens to `open_deg` = 60° by default
//! and counts a cycle when the door covers `[success_low_deg, success_high_deg]` = [8°, 53°]:
//! the thesis's 8° margin at the closed end and its 7° margin (145° − 138°) at the open end.
//!
//! **Active width per joint model (measured, `examples/task_demo_door.rs` and
//! `examples/joint_model_probe.rs door`; the thesis gives none).**
//! * `literal`: as for the crank, the passive arm coasts only a few degrees: w = 10° and 20°
//!   stall the door for good at 16.6° and 27.0°; w = 30°, 40°, 45° give 29 of the 30 cycles;
//!   w = 50° (the default under it) gives all 30 with 30 % of the samples passive. The door's own
//!   inertia carries it past the 60° drive target (up to 79°) in the passive parts.
//! * `passive-rich`: the door coasts (and overshoots up to the arm's reach, 86.5°): w = 15, 20,
//!   25, 30, 35, 45, 55° cover 25, 26, 26, 28, 20, 22, 22 of the 30 cycles of 8–53° (open 60°);
//!   70° open, a hinge damping of 1–3 N m s/rad or a hinge friction of 1–3 N m do no better.
//!   The default is 30° (28 cycles, 52 % of the samples passive); Figure 2.6 then counts a
//!   generated door as successful when it covers at least the cycles the teaching signal's own
//!   joint angles cover when run offline (`taskbody::taught_count`), and at most 30.

use babble_sim::ik::ACTOROID_REACH_POSTURE;
use babble_sim::mechanisms::{DoorParams, MechanismConfig};
use babble_sim::{ArmModel, JointModel, PdGains, Trajectory, metrics};
use serde::{Deserialize, Serialize};

use super::rig::Setup;
use super::{TaskScore, check_count, check_in_range};
use crate::arm_channels::ArmScalingConfig;
use crate::config::ConfigError;
use crate::error::Result;

/// Door-task parameters; defaults are the thesis values of §2.3.3 unless marked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DoorTask {
    /// The door (handle radius 0.55 m, §2.3.3; placement babble's, see `babble_sim`).
    pub door: DoorParams,
    /// Open-close cycles. Default 30 (§2.3.3).
    pub cycles: usize,
    /// Samples of the teaching signal. Default 1339 (§2.3.3, 66.95 s at 0.05 s).
    pub steps: usize,
    /// Open angle of the drive \[deg\]. Default 60 (module docs; the thesis's is 145).
    pub open_deg: f64,
    /// A cycle starts at or below this angle \[deg\]. Default 8 (§2.3.4.1).
    pub success_low_deg: f64,
    /// A cycle reaches at least this angle \[deg\]. Default 53 (= open − 7°, the thesis's
    /// 145° − 138° margin; the thesis's value is 138).
    pub success_high_deg: f64,
    /// Width of the active part at the start of each stroke \[deg\]. Default (absent): the
    /// joint model's measured width, [`DoorTask::width_deg`] (babble's; the thesis gives none).
    pub active_width_deg: Option<f64>,
    /// PD gains of eq. 2.7 (not in the thesis; babble's ACTOROID defaults).
    pub gains: PdGains,
    /// Channel ranges mapped to [0.1, 0.9]: the babbling ranges of the ACTOROID arm.
    pub scaling: ArmScalingConfig,
    /// IK starting guess for attaching the hand to the closed door \[rad\].
    pub initial_q: Vec<f64>,
}

impl Default for DoorTask {
    fn default() -> Self {
        Self {
            door: DoorParams::default(),
            cycles: 30,
            steps: 1339,
            open_deg: 60.0,
            success_low_deg: 8.0,
            success_high_deg: 53.0,
            active_width_deg: None,
            gains: PdGains::default(),
            scaling: ArmScalingConfig::default(),
            initial_q: ACTOROID_REACH_POSTURE.to_vec(),
        }
    }
}

impl DoorTask {
    /// Refuses empty runs and ranges outside the door's travel.
    pub fn check(&self) -> Result<()> {
        check_count("door.cycles", self.cycles, 1)?;
        check_count("door.steps", self.steps, 2)?;
        check_in_range("door.open_deg", self.open_deg, self.door.lower_deg, self.door.upper_deg)?;
        if let Some(w) = self.active_width_deg {
            check_in_range("door.active_width_deg", w, 0.0, self.open_deg)?;
        }
        if self.success_low_deg.partial_cmp(&self.success_high_deg) != Some(std::cmp::Ordering::Less) {
            return Err(ConfigError::field(
                "door task",
                "door.success_low_deg",
                format!("{} must be below success_high_deg {}", self.success_low_deg, self.success_high_deg),
            )
            .into());
        }
        Ok(())
    }

    /// Duration of one stroke \[s\].
    pub fn half_period(&self, sample_interval: f64) -> f64 {
        self.steps as f64 * sample_interval / (2.0 * self.cycles as f64)
    }

    /// Step 1's drive: quintic 0 → open → 0, repeated.
    pub fn drive(&self, sample_interval: f64) -> Trajectory {
        Trajectory::QuinticBackAndForth {
            from: self.door.lower_deg.to_radians(),
            to: self.open_deg.to_radians(),
            half_period: self.half_period(sample_interval),
        }
    }

    /// The active width w \[deg\] under `joint_model`: `active_width_deg` when given, else the
    /// measured one (module docs): 50° under `literal` (and any `scaled` reading), the smallest
    /// that completes all 30 cycles; 30° under `passive-rich`, the width with the most cycles
    /// (28 of 30: no width completes them all).
    pub fn width_deg(&self, joint_model: JointModel) -> f64 {
        self.active_width_deg.unwrap_or(match joint_model {
            JointModel::PassiveRich => 30.0,
            JointModel::Literal | JointModel::Scaled { .. } => 50.0,
        })
    }

    /// Whether step 3 pushes at time `t` \[s\] with the door at `s` \[rad\] and the active width
    /// `w_deg`.
    pub fn is_active(&self, t: f64, s: f64, sample_interval: f64, w_deg: f64) -> bool {
        let stroke = (t / self.half_period(sample_interval) + 1e-9).floor() as u64;
        let w = w_deg.to_radians();
        if stroke.is_multiple_of(2) {
            s <= self.door.lower_deg.to_radians() + w
        } else {
            s >= self.open_deg.to_radians() - w
        }
    }

    /// Cycles covering the success range, and the largest door angle reached \[deg\].
    pub fn score(&self, angle: &[f64]) -> TaskScore {
        let (lo, hi) = (self.success_low_deg.to_radians(), self.success_high_deg.to_radians());
        let max = angle.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        TaskScore { count: metrics::range_cycles(angle, lo, hi), progress: max.to_degrees() }
    }

    pub(crate) fn setup(&self) -> Result<Setup> {
        Ok(Setup {
            model: ArmModel::actoroid()?,
            mechanism: MechanismConfig::Door(self.door.clone()).build()?,
            s0: self.door.lower_deg.to_radians(),
            q_guess: self.initial_q.clone(),
            gains: self.gains.clone(),
            counterbalance: None,
        })
    }
}
