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
//! * `passive-rich`, as first measured (step 1 fully passive, PD 1000/50 as the crank): the door
//!   coasts (and overshoots up to the arm's reach, 86.5°): w = 15, 20, 25, 30, 35, 45, 55° cover
//!   25, 26, 26, 28, 20, 22, 22 of the 30 cycles of 8–53° (open 60°); 70° open, a hinge damping
//!   of 1–3 N m s/rad or a hinge friction of 1–3 N m do no better. At 30° (28 cycles) that
//!   teaching signal was bang-bang and no condition of Figure 2.6 learnt it in 160,000
//!   iterations (docs/results.md): torques at the ±200 N m clamp in 7.1 % of the samples x
//!   joints, joints at a limit in 7.4 %, torques changing by 15 % of the limit every sample
//!   ([`crate::tasks::TaskRecording::smoothness`]; the crank's: 0 %, ≤ 0.4 %, 0.1–0.7 %).
//!
//! **Step 1's hold and the PD gains under `passive-rich` (babble's; measured with
//! `examples/task_demo_door.rs`).** The cause is step 1: with c and d at 0.01 the passive arm,
//! dragged by its hand through the quintic at the thesis's speed, flails: joints 5–7 sweep
//! their whole ranges, stand at a limit in 6.4 % of the samples and reach 24.6 rad/s (literal:
//! 5.5 rad/s), and steps 2 and 3 then track that path. So the guide holds the arm in step 1
//! (the thesis's arm is "manually guided"): PD towards the posture it is attached in, on every
//! joint, P 100 N m/rad, D 10 N m s/rad ([`DoorTask::guide_hold`]; holds 5/0.5, 20/2, 50/5
//! reach 217, 134, 38 rad/s, 100/10 gives 6.9 rad/s and 1.1 % at a limit, 200/20 5.0 rad/s
//! and 0.9 % with its own torque at the clamp in 16 % of the samples; holding only the wrist
//! pulls joints 1–4 1.4 rad past their limits). Steps 2 and 3
//! and every run of a generated motion use P 200, D 15 ([`DoorTask::pd_gains`]): at the hold
//! 100/10, w = 20°, gains 1000/50, 500/30, 300/20, 200/15 give 30, 30, 30, 30 cycles with
//! torques at the clamp in 9.6, 1.3, 0.5, 0.2 % and changing by 15.0, 7.1, 6.1, 4.9 % of
//! the limit a sample. Then w = 10, 15, 20, 25, 30, 40° cover 26, 30, 30, 30, 30, 30 cycles
//! (the teaching run) and 25, 30, 30, 30, 30, 30 (its joint angles run offline); the default is
//! the narrowest with all 30, **15°** (56 % of the samples passive; torques at the clamp
//! 0.3 %, joints at a limit 2.4 %, torque change 5.1 %, largest opening 77.5°). Under
//! `literal` the demonstration is unchanged (no hold, 1000/50, 50°). Figure 2.6 counts a
//! generated door as successful when it covers at least the cycles the teaching signal's own
//! joint angles cover when run offline (`taskbody::taught_count`), and at most 30.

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
    /// PD gains of eq. 2.7 in steps 2 and 3 and when a generated motion is run. Default
    /// (absent): the joint model's, [`DoorTask::pd_gains`] (not in the thesis).
    pub gains: Option<PdGains>,
    /// Step 1's hold (P \[N m/rad\], D \[N m s/rad\] on every joint) towards the posture the arm
    /// is attached in: the guide's grip on the arm while the door drags its hand. `[0, 0]` is the
    /// fully passive arm of §2.3.3. Default (absent): the joint model's,
    /// [`DoorTask::guide_hold`] (babble's; the thesis gives none).
    pub guide_hold: Option<[f64; 2]>,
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
            gains: None,
            guide_hold: None,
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
        if let Some(g) = &self.gains {
            g.check(7).map_err(|e| ConfigError::field("door task", "door.gains", e.to_string()))?;
        }
        if let Some(h) = self.guide_hold {
            for (name, v) in ["door.guide_hold[0]", "door.guide_hold[1]"].into_iter().zip(h) {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(ConfigError::field(
                        "door task",
                        name,
                        format!("must be finite and >= 0, got {v}"),
                    )
                    .into());
                }
            }
        }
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
    /// measured one (module docs): 50° under `literal` (and any `scaled` reading), 15° under
    /// `passive-rich`, each the smallest that completes all 30 cycles.
    pub fn width_deg(&self, joint_model: JointModel) -> f64 {
        self.active_width_deg.unwrap_or(match joint_model {
            JointModel::PassiveRich => 15.0,
            JointModel::Literal | JointModel::Scaled { .. } => 50.0,
        })
    }

    /// The PD gains under `joint_model`: `gains` when given, else the measured ones (module
    /// docs): P 1000, D 50 under `literal` (and any `scaled` reading), P 200, D 15 under
    /// `passive-rich`.
    pub fn pd_gains(&self, joint_model: JointModel) -> PdGains {
        self.gains.clone().unwrap_or_else(|| match joint_model {
            JointModel::PassiveRich => PdGains::uniform(7, 200.0, 15.0),
            JointModel::Literal | JointModel::Scaled { .. } => PdGains::default(),
        })
    }

    /// Step 1's hold (P, D) under `joint_model`: `guide_hold` when given, else the measured one
    /// (module docs): none (`[0, 0]`, the passive arm) under `literal` and any `scaled`
    /// reading, P 100, D 10 under `passive-rich`.
    pub fn guide_hold(&self, joint_model: JointModel) -> [f64; 2] {
        self.guide_hold.unwrap_or(match joint_model {
            JointModel::PassiveRich => [100.0, 10.0],
            JointModel::Literal | JointModel::Scaled { .. } => [0.0, 0.0],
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

    pub(crate) fn setup(&self, joint_model: JointModel) -> Result<Setup> {
        Ok(Setup {
            model: ArmModel::actoroid()?,
            mechanism: MechanismConfig::Door(self.door.clone()).build()?,
            s0: self.door.lower_deg.to_radians(),
            q_guess: self.initial_q.clone(),
            gains: self.pd_gains(joint_model),
            counterbalance: None,
        })
    }
}
