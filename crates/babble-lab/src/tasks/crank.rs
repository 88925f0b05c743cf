//! The crank-turning task of thesis §2.3.3: the ACTOROID arm turns a 0.30 m crank 10 times in
//! 48.95 s (979 samples at 0.05 s), pushing only near the points of the handle circle nearest
//! to and farthest from the body and moving passively in between.
//!
//! Step 1 drives the crank at constant angular velocity `ω = 2π N / (T Δt)` (N turns, T samples)
//! with the arm passive. Step 3 is active while the crank angle is within `active_half_width_deg`
//! of the nearest point (s ≡ 0 mod 2π, see `babble_sim::mechanisms::crank`) or of the farthest
//! (s ≡ π): with `r = s mod π`, active iff `min(r, π − r) ≤ w`. The thesis does not give w.
//!
//! **Friction caveat (measured with `examples/task_demo_crank.rs`, guarded by
//! `tests/task_demos.rs`).** With the thesis's joint friction (c = 10 N m on joints 1–4, 50 N m
//! on 5–7; d = 10 / 50 N m s/rad; 1 kg m² links) the passive arm in babble's exact stick-slip
//! simulator coasts only 3–13° of crank angle once the torque is off: with w = 15, 30, 45, 60,
//! 75, 85, 88° step 3 stalls for good at 0.08, 0.09, 0.14, 0.18, 0.23, 0.25, 0.25 turns. The
//! smallest window that completes the 10 turns is w = 89° (passive gaps of ±1° around the sides
//! of the circle, 1 % of the samples). Less friction alone does not rescue narrow windows at the
//! thesis's speed (gravity on the 7 kg arm and the PD-only pushes also stop it): w = 70° needs
//! c and d both × 0.01 (or c = 0, d × 0.1) to complete, with 27–33 % of the samples passive;
//! w = 45° fails even with c = d = 0 (3.4 turns). The default w = 89° is therefore babble's
//! minimal adjustment at the thesis friction, not a thesis value.

use std::f64::consts::{PI, TAU};

use babble_sim::ik::ACTOROID_REACH_POSTURE;
use babble_sim::mechanisms::{CrankParams, MechanismConfig};
use babble_sim::{ArmModel, PdGains, Trajectory};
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
    /// Default 89 (babble's: the thesis gives none; see the module docs for why).
    pub active_half_width_deg: f64,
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
            active_half_width_deg: 89.0,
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
        check_in_range("crank.active_half_width_deg", self.active_half_width_deg, 0.0, 90.0)?;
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

    /// Whether step 3 pushes at crank angle `s` (rad).
    pub fn is_active(&self, s: f64) -> bool {
        let r = s.rem_euclid(PI);
        r.min(PI - r) <= self.active_half_width_deg.to_radians()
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
