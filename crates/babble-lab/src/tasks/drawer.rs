//! The drawer-opening/closing task of thesis §2.4.2.1 on the PR2-like arm (which stands in for
//! the PR2 hardware, see [`super::pr2`]): a 0.52 m drawer opened and closed twice in 20.0 s
//! (400 samples at 0.05 s); a cycle counts when the drawer moves at least 0.36 m out and back
//! (§2.4.3.1).
//!
//! The thesis's teaching procedure: the joint angles at the start and end positions are taught
//! by hand, then the robot moves by linear interpolation between them and that run is recorded.
//! babble replaces the hand teaching by inverse kinematics of the handle at s = 0 and s = travel
//! (walked along the path in 1 cm steps, each started from the previous solution moved 10 % towards mid-range, so both solutions lie on one branch), then PD-tracks
//! (eq. 2.8) the joint-space interpolation `θ_d(t) = θ_closed + λ(t) (θ_open − θ_closed)`, λ a
//! triangle wave 0 → 1 → 0 with one stroke per `T Δt / (2 N)` s, with the drawer attached and
//! free. The straight joint-space line moves the hand along a slightly curved path; the drawer's
//! constraint keeps the hand on its rail and the PD absorbs the difference, as it would on the
//! robot. The PR2's counterbalance (§2.4.1) acts throughout.
//!
//! Placement (the thesis gives none): closed handle 0.80 m in front of the torso, 0.25 m to the
//! right and 0.30 m below the shoulder; it pulls straight towards the body (−x).

use babble_sim::ik::solve_position;
use babble_sim::mechanisms::{DrawerParams, MechanismConfig};
use babble_sim::{ArmData, ArmModel, PdGains};
use serde::{Deserialize, Serialize};

use super::pr2::{PR2_REACH_POSTURE, pr2_counterbalance, pr2_like_arm, pr2_scaling};
use super::rig::Setup;
use super::{TaskScore, check_count, check_in_range};
use crate::arm_channels::ArmScalingConfig;
use crate::error::Result;
use babble_sim::metrics;

/// Drawer-task parameters; defaults are the thesis values of §2.4.2.1 unless marked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrawerTask {
    /// The drawer: travel 0.52 m (§2.4.2.1); mass 2 kg and friction 2 N (unknown in the
    /// thesis); placement babble's (module docs).
    pub drawer: DrawerParams,
    /// Open-close cycles. Default 2 (§2.4.2.1).
    pub cycles: usize,
    /// Samples of the teaching signal. Default 400 (§2.4.2.1, 20.0 s at 0.05 s).
    pub steps: usize,
    /// Out-and-back excursion that counts as a cycle \[m\]. Default 0.36 (§2.4.3.1).
    pub success_length: f64,
    /// PD gains of eq. 2.8 (not in the thesis). Default P = 300 N m/rad, D = 20 N m s/rad,
    /// torque limits the URDF efforts (30 N m; 10 N m on the wrist).
    pub gains: PdGains,
    /// Channel ranges mapped to [0.1, 0.9] (see [`pr2_scaling`]).
    pub scaling: ArmScalingConfig,
    /// IK starting guess \[rad\]. Default [`PR2_REACH_POSTURE`].
    pub initial_q: Vec<f64>,
    /// Whether the passive counterbalance of §2.4.1 acts. Default true.
    pub counterbalance: bool,
}

impl Default for DrawerTask {
    fn default() -> Self {
        Self {
            drawer: DrawerParams {
                closed_handle: [0.80, -0.25, -0.30],
                direction: [-1.0, 0.0, 0.0],
                ..DrawerParams::default()
            },
            cycles: 2,
            steps: 400,
            success_length: 0.36,
            gains: PdGains::uniform(7, 300.0, 20.0),
            scaling: pr2_scaling(),
            initial_q: PR2_REACH_POSTURE.to_vec(),
            counterbalance: true,
        }
    }
}

impl DrawerTask {
    /// Refuses empty runs and a success length beyond the travel.
    pub fn check(&self) -> Result<()> {
        check_count("drawer.cycles", self.cycles, 1)?;
        check_count("drawer.steps", self.steps, 2)?;
        check_in_range("drawer.success_length", self.success_length, 0.0, self.drawer.travel)?;
        Ok(())
    }

    /// Duration of one stroke \[s\].
    pub fn half_period(&self, sample_interval: f64) -> f64 {
        self.steps as f64 * sample_interval / (2.0 * self.cycles as f64)
    }

    /// Triangle wave λ(t) ∈ [0, 1]: 0 closed, 1 open.
    pub fn stroke_fraction(&self, t: f64, sample_interval: f64) -> f64 {
        let x = (t / self.half_period(sample_interval)).max(0.0);
        let k = x.floor();
        let f = x - k;
        if (k as u64).is_multiple_of(2) { f } else { 1.0 - f }
    }

    /// Joint angles with the hand on the handle closed and fully open (the taught end points).
    pub fn end_postures(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        let setup = self.setup()?;
        let mut data = ArmData::new(&setup.model);
        let n = (self.drawer.travel / 0.01).ceil().max(1.0) as usize;
        let closed = solve_position(&setup.model, &mut data, &setup.mechanism.handle(0.0), &setup.q_guess)?;
        let (lo, hi) = setup.model.limits();
        let mut q = closed.clone();
        for k in 1..=n {
            let s = self.drawer.travel * k as f64 / n as f64;
            let guess = toward_mid_range(&q, &lo, &hi);
            q = solve_position(&setup.model, &mut data, &setup.mechanism.handle(s), &guess)?;
        }
        Ok((closed, q))
    }

    /// Cycles of at least `success_length` out and back, and the largest opening \[m\].
    pub fn score(&self, opening: &[f64]) -> TaskScore {
        let max = opening.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        TaskScore { count: metrics::excursion_cycles(opening, self.success_length), progress: max }
    }

    pub(crate) fn setup(&self) -> Result<Setup> {
        let model: ArmModel = pr2_like_arm()?;
        Ok(Setup {
            model,
            mechanism: MechanismConfig::Drawer(self.drawer.clone()).build()?,
            s0: 0.0,
            q_guess: self.initial_q.clone(),
            gains: self.gains.clone(),
            counterbalance: self.counterbalance.then(pr2_counterbalance),
        })
    }
}

/// `q` moved 10 % of the way to the middle of each joint's range: keeps the IK continuation
/// off the joint limits, where its clamped damped-least-squares steps converge slowly.
fn toward_mid_range(q: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
    q.iter().zip(lo.iter().zip(hi)).map(|(v, (l, h))| v + 0.1 * (0.5 * (l + h) - v)).collect()
}
