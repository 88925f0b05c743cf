//! The crank-turning task of thesis §2.3.3: the ACTOROID arm turns a 0.30 m crank 10 times in
//! 48.95 s (979 samples at 0.05 s), pushing only near the points of the handle circle nearest
//! to and farthest from the body and moving passively in between.
//!
//! Step 1 drives the crank at constant angular velocity `ω = 2π N / (T Δt)` (N turns, T samples)
//! with the arm passive. Step 3 is active while the crank angle is within `active_half_width_deg`
//! of the nearest point (s ≡ 0 mod 2π, see `babble_sim::mechanisms::crank`) or of the farthest
//! (s ≡ π): with `r = s mod π`, active iff `min(r, π − r) ≤ w`. The thesis does not give w.
//!
//! **Active window per joint model (measured with `examples/joint_model_probe.rs`, guarded by
//! `tests/task_demos.rs` and `tests/joint_model_criteria.rs`).** The thesis gives no w.
//! * `literal` (c = 10 / 50 N m, d = 10 / 50 N m s/rad; 1 kg m² links): the passive arm in
//!   babble's exact stick-slip simulator coasts only 3–13° of crank angle once the torque is
//!   off: with w = 15, 30, 45, 60, 75, 85, 88° step 3 stalls for good at 0.08, 0.09, 0.14, 0.18,
//!   0.23, 0.25, 0.25 turns. The smallest window that completes the 10 turns is w = 89° (passive
//!   gaps of ±1° around the sides of the circle, 1 % of the samples): the default under it.
//! * `passive-rich` (c, d × 0.01): w = 55° and 60° complete the 10 turns with 51 % and 43 % of
//!   the samples passive, w = 50° stalls at 0.85 turns; the default is 60°. The thesis's "only
//!   at the nearest and most distant positions" (the issue's ±20°) completes under no reading:
//!   with the torque off the crank and the 7 kg arm swing as a gravity pendulum about the sides
//!   of the circle (traced with ±20° windows: 30°–153° and back), and c = d = 0 gives 1.85 turns.
//!   A crank inertia of 0.3 kg m² instead of 0.01 carries ±20° to 4.6 turns, not 10.

use std::f64::consts::{PI, TAU};

use babble_sim::ik::ACTOROID_REACH_POSTURE;
use babble_sim::mechanisms::{CrankParams, MechanismConfig};
use babble_sim::{ArmModel, JointModel, PdGains, Trajectory};
use serde::{Deserialize, Serialize};

use super::rig::Setup;
use super::{TaskScore, check_count, check_in_range};
use crate::arm_channels::ArmScalingConfig;
use crate::error::Result;

/// Crank-task parameters; defaults are the thesis values of §2.3.3 unless marked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CrankTask {
    /// The crank (diameter 0.30 m, §2.3.3; placement babble's, see `babble_sim`).
    pub crank: CrankParams,
    /// Full turns of the demonstration. Default 10 (§2.3.3).
    pub turns: usize,
    /// Samples of the teaching signal. Default 979 (§2.3.3, 48.95 s at 0.05 s).
    pub steps: usize,
    /// Half-width w of each active window around the nearest and farthest points \[deg\].
    /// Default (absent): the joint model's measured window, [`CrankTask::half_width_deg`]
    /// (babble's: the thesis gives none; see the module docs for why).
    pub active_half_width_deg: Option<f64>,
    /// PD gains of eq. 2.7 (not in the thesis; babble's ACTOROID defaults).
    pub gains: PdGains,
    /// Channel ranges mapped to [0.1, 0.9]: the babbling ranges of the ACTOROID arm.
    pub scaling: ArmScalingConfig,
    /// IK starting guess for attaching the hand at s = 0 \[rad\]. Default the reach posture.
    pub initial_q: Vec<f64>,
}

impl Default for CrankTask {
    fn default() -> Self {
        Self {
            crank: CrankParams::default(),
            turns: 10,
            steps: 979,
            active_half_width_deg: None,
            gains: PdGains::default(),
            scaling: ArmScalingConfig::default(),
            initial_q: ACTOROID_REACH_POSTURE.to_vec(),
        }
    }
}

impl CrankTask {
    /// Refuses empty runs and impossible windows.
    pub fn check(&self) -> Result<()> {
        check_count("crank.turns", self.turns, 1)?;
        check_count("crank.steps", self.steps, 2)?;
        if let Some(w) = self.active_half_width_deg {
            check_in_range("crank.active_half_width_deg", w, 0.0, 90.0)?;
        }
        Ok(())
    }

    /// Turning direction (±1).
    pub fn direction(&self) -> f64 {
        if self.crank.direction < 0.0 { -1.0 } else { 1.0 }
    }

    /// Demonstration angular speed ω = 2π N / ((T − 1) Δt) [rad/s]: N turns between the first
    /// and the last of the T samples (10 turns in 48.90 s; the thesis's "48.95 s (979 steps)"
    /// counts samples, not intervals, and would leave the 10th turn unfinished at the last one).
    pub fn angular_speed(&self, sample_interval: f64) -> f64 {
        TAU * self.turns as f64 / ((self.steps - 1) as f64 * sample_interval)
    }

    /// Step 1's drive: `s = d ω t`.
    pub fn drive(&self, sample_interval: f64) -> Trajectory {
        Trajectory::ConstantVelocity {
            start: 0.0,
            velocity: self.direction() * self.angular_speed(sample_interval),
        }
    }

    /// The active half-width w \[deg\] under `joint_model`: `active_half_width_deg` when
    /// given, else the smallest window (in 5° steps) whose demonstration completes the 10
    /// turns under that reading (module docs): 89° under `literal` (and any `scaled` reading),
    /// 60° under `passive-rich`.
    pub fn half_width_deg(&self, joint_model: JointModel) -> f64 {
        self.active_half_width_deg.unwrap_or(match joint_model {
            JointModel::PassiveRich => 60.0,
            JointModel::Literal | JointModel::Scaled { .. } => 89.0,
        })
    }

    /// Whether step 3 pushes at crank angle `s` (rad) with the half-width `w_deg`.
    pub fn is_active(s: f64, w_deg: f64) -> bool {
        let r = s.rem_euclid(PI);
        r.min(PI - r) <= w_deg.to_radians()
    }

    /// Full turns in the turning direction, and the fractional turns (max displacement / 2π).
    ///
    /// A turn counts when completed to within one sample's travel at the demonstration speed,
    /// `ω Δt` (3.68° for the defaults, 1.5° for the planar crank of §2.5): a recording of `N`
    /// samples ends one sample short of the last turn, and a PD run follows its set points about
    /// one sample behind, so a run that tracks the demonstration to within one sample completes
    /// its turns. Half a sample was too tight: PD replay of the planar crank's own teaching
    /// signal reaches 1799.0° of 1800° (the demonstration 1799.5°) and failed by 0.25°
    /// (`examples/fig2_12_probe.rs`). (`babble_sim::metrics::crank_revolutions` is the same
    /// count without this resolution.)
    pub fn score(&self, angle: &[f64], sample_interval: f64) -> TaskScore {
        let d = self.direction();
        let s0 = angle.first().copied().unwrap_or(0.0);
        let best = angle.iter().map(|s| d * (s - s0)).fold(0.0, f64::max);
        let resolution = self.angular_speed(sample_interval) * sample_interval;
        let count = ((best + resolution) / TAU).floor() as usize;
        TaskScore { count, progress: best / TAU }
    }

    pub(crate) fn setup(&self) -> Result<Setup> {
        Ok(Setup {
            model: ArmModel::actoroid()?,
            mechanism: MechanismConfig::Crank(self.crank.clone()).build()?,
            s0: 0.0,
            q_guess: self.initial_q.clone(),
            gains: self.gains.clone(),
            counterbalance: None,
        })
    }
}
