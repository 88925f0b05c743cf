//! The task rig owns one run of an arm attached to a mechanism, advanced one sample interval
//! at a time under a per-sample controller, and its 24-channel recording.
//!
//! Each sample interval Δt (0.05 s in §2.3.3, §2.4.2.1) is `Δt / h` inner simulator steps
//! (h = 1 ms). The controller chosen for interval k (PD of eq. 2.7, or passive τ = 0) is held
//! for the whole interval. Row 0 of a recording is the attached arm at rest at t = 0; row k + 1
//! is the state at the end of interval k, so a recording of `steps` rows has `steps − 1`
//! controlled intervals ([`SampleHold`]). A counterbalance (PR2-like arm,
//! [`GravityCounterbalance`]) is the simulator's passive-torque hook, re-evaluated at every
//! inner step and applied as an external joint torque; it is part of the robot, not of the
//! actuator, so the recorded torque channels never contain it.

use std::sync::Arc;

use babble_sim::{
    ArmModel, Control, GravityCounterbalance, Mechanism, PdGains, SampleHold, Sensors, SimParams, Simulator,
    Trajectory,
};

use crate::arm_channels::push_row;
use crate::config::ConfigError;
use crate::error::Result;

/// Everything a task needs to build its rig.
#[derive(Debug, Clone)]
pub(crate) struct Setup {
    pub model: ArmModel,
    pub mechanism: Mechanism,
    /// Mechanism coordinate the hand is attached at (rad or m).
    pub s0: f64,
    /// IK starting guess for the attachment (rad).
    pub q_guess: Vec<f64>,
    pub gains: PdGains,
    pub counterbalance: Option<GravityCounterbalance>,
}

/// One recorded run: the 24 channels per row plus the mechanism coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskRecording {
    /// Number of rows (samples).
    pub steps: usize,
    /// Row-major `steps × 24` (q, q̇, τ, end effector), physical units.
    pub rows: Vec<f64>,
    /// Mechanism coordinate per row: crank angle or door angle (rad), drawer opening (m).
    pub mechanism: Vec<f64>,
    /// Whether the actuators were on during interval k (`steps − 1` entries).
    pub active: Vec<bool>,
}

impl TaskRecording {
    /// Width of a row (24 for a 7-joint arm).
    pub fn width(&self) -> usize {
        self.rows.len() / self.steps.max(1)
    }

    /// Row `k`.
    pub fn row(&self, k: usize) -> &[f64] {
        let w = self.width();
        &self.rows[k * w..(k + 1) * w]
    }

    /// Joint angles of row `k` (the first `dof` channels).
    pub fn q(&self, k: usize, dof: usize) -> &[f64] {
        &self.row(k)[..dof]
    }

    /// How violent the recorded torques and joint angles are, over the samples x joints of a
    /// `dof`-joint arm with joint limits `lower`, `upper` \[rad\] and torque limit `limit`
    /// \[N m\] (the measure behind the door demonstration's defaults, `tasks::door`).
    pub fn smoothness(&self, dof: usize, lower: &[f64], upper: &[f64], limit: f64) -> Smoothness {
        let (mut clamped, mut at_limit, mut change) = (0usize, 0usize, 0.0f64);
        for k in 0..self.steps {
            let row = self.row(k);
            for j in 0..dof {
                let tau = row[2 * dof + j];
                clamped += usize::from(tau.abs() >= 0.995 * limit);
                at_limit += usize::from(row[j] <= lower[j] + 1e-3 || row[j] >= upper[j] - 1e-3);
                if k > 0 {
                    change += (tau - self.row(k - 1)[2 * dof + j]).abs() / limit;
                }
            }
        }
        let n = (self.steps * dof).max(1) as f64;
        Smoothness {
            at_torque_limit: clamped as f64 / n,
            at_joint_limit: at_limit as f64 / n,
            torque_change: change / (self.steps.saturating_sub(1) * dof).max(1) as f64,
        }
    }

    /// Fraction of the intervals with the actuators on.
    pub fn active_fraction(&self) -> f64 {
        self.active.iter().filter(|a| **a).count() as f64 / self.active.len().max(1) as f64
    }
}

/// [`TaskRecording::smoothness`]: shares of the samples x joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smoothness {
    /// Share with the torque at its limit (within 0.5 %).
    pub at_torque_limit: f64,
    /// Share with the joint within 1e-3 rad of a limit.
    pub at_joint_limit: f64,
    /// Mean |τ_k − τ_(k−1)| as a share of the torque limit.
    pub torque_change: f64,
}

/// A simulator advanced per sample interval.
#[derive(Debug)]
pub(crate) struct Rig {
    sim: Simulator,
    hold: SampleHold,
}

impl Rig {
    /// The arm attached to the mechanism at `setup.s0`, at rest; `drive` prescribes the
    /// mechanism (demonstration step 1) or leaves it free (None).
    pub fn new(
        setup: &Setup,
        sim: &SimParams,
        sample_interval: f64,
        drive: Option<Trajectory>,
    ) -> Result<Self> {
        let hold = SampleHold::new(sample_interval, sim.dt)
            .map_err(|e| ConfigError::field("task parameters", "sample_interval", e.to_string()))?;
        let mut simulator = Simulator::new(setup.model.clone(), Some(setup.mechanism), sim.clone())?;
        simulator.set_gains(setup.gains.clone())?;
        simulator.attach(setup.s0, &setup.q_guess)?;
        simulator.set_drive(drive)?;
        simulator.set_passive_torque(setup.counterbalance.clone().map(|c| Arc::new(c) as _));
        Ok(Self { sim: simulator, hold })
    }

    /// True readings now.
    pub fn sensors(&mut self) -> Sensors {
        self.sim.sensors()
    }

    /// One sample interval under `control`.
    pub fn advance(&mut self, control: Control) -> Result<()> {
        self.sim.set_control(control)?;
        Ok(self.hold.advance(&mut self.sim)?)
    }
}

/// Runs `steps` rows: `control(k, sensors)` gives interval k's controller and whether it is active.
pub(crate) fn record(
    rig: &mut Rig,
    steps: usize,
    mut control: impl FnMut(usize, &Sensors) -> Result<(Control, bool)>,
) -> Result<TaskRecording> {
    let mut rec = TaskRecording {
        steps,
        rows: Vec::with_capacity(steps * 24),
        mechanism: Vec::with_capacity(steps),
        active: Vec::with_capacity(steps.saturating_sub(1)),
    };
    let mut sensors = rig.sensors();
    push(&mut rec, &sensors);
    for k in 0..steps.saturating_sub(1) {
        let (c, active) = control(k, &sensors)?;
        rig.advance(c)?;
        rec.active.push(active);
        sensors = rig.sensors();
        push(&mut rec, &sensors);
    }
    Ok(rec)
}

fn push(rec: &mut TaskRecording, s: &Sensors) {
    push_row(&mut rec.rows, s);
    rec.mechanism.push(s.mechanism.unwrap_or(f64::NAN));
}

/// PD set point `target` for one interval (eq. 2.7). With `track_velocity` the desired
/// velocity is the set point's backward difference `(θ_d,k − θ_d,k−1) / Δt`, else 0.
pub(crate) fn pd(target: &[f64], previous: &[f64], dt: f64, track_velocity: bool) -> Control {
    let target_velocity = if track_velocity {
        target.iter().zip(previous).map(|(a, b)| (a - b) / dt).collect()
    } else {
        Vec::new()
    };
    Control::Pd { target: target.to_vec(), target_velocity }
}
