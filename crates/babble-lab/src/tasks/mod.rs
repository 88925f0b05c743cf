//! Task demonstrations and task execution for chapter 2: the crank and the door of §2.3.3 on
//! the ACTOROID arm and the drawer of §2.4.2.1 on the PR2-like arm, each producing a 24-channel
//! teaching signal and scoring a run by the thesis's success measure.
//!
//! **Demonstration (§2.3.3), three steps** for the crank and the door:
//! 1. *guided*: the mechanism follows a prescribed trajectory (crank: constant angular velocity;
//!    door: fifth-order polynomial) with the arm passive (τ = 0) and attached; the joint angles
//!    `θ¹_k` are recorded every Δt = 0.05 s;
//! 2. *replayed*: the mechanism is free and the arm tracks `θ_d,k = θ¹_{k+1}` by PD (eq. 2.7)
//!    during interval k; the run `θ²_k` is recorded;
//! 3. *teaching*: the same PD tracking of `θ²_{k+1}`, but with the actuators on only while the
//!    mechanism is in the task's active part (crank: near the nearest and farthest points; door:
//!    at the start of each stroke) and `τ = 0` elsewhere. This run is the teaching signal.
//!
//! The drawer (§2.4.2.1) has its own two-posture procedure, see [`drawer`].
//!
//! **Execution.** [`execute_offline`] runs a sequence of joint-angle set points (for instance a
//! network's output in physical units) as PD targets held for Δt each; [`execute_online`] asks
//! a callback for each interval's set point from the measured state (§2.3.4.2). PD desired
//! velocity: the set point's backward difference `(θ_d,k − θ_d,k−1)/Δt` (θ_d,−1 = θ₀), so that
//! replaying a recorded trajectory is not braked by the D term; `track_velocity = false` uses 0.
//!
//! ```no_run
//! use babble_lab::tasks::{DemoParams, Task, demonstrate};
//! let demo = demonstrate(&Task::crank(), &DemoParams::default()).unwrap();
//! assert_eq!(demo.teaching().steps, 979);
//! println!("{} turns", demo.score.count);
//! ```

pub mod crank;
pub mod door;
pub mod drawer;
pub mod episode;
pub mod online;
pub mod pr2;
mod rig;

use babble_sim::{Control, JointModel, PdGains, Sensors, SimParams};
use serde::{Deserialize, Serialize};

pub use crank::CrankTask;
pub use door::DoorTask;
pub use drawer::DrawerTask;
pub use online::{SensorNoise, check_reachable, check_reachable_through, execute_measured, pd_replay};
pub use rig::{Smoothness, TaskRecording};

use crate::arm_channels::ArmScalingConfig;
use crate::config::ConfigError;
use crate::dataset::{Sequence, SequenceSet};
use crate::error::Result;
use rig::{Rig, Setup, pd, record};

/// One of the three tasks with its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "task", rename_all = "snake_case", deny_unknown_fields)]
pub enum Task {
    /// Crank turning (§2.3.3).
    Crank(CrankTask),
    /// Door opening/closing (§2.3.3).
    Door(DoorTask),
    /// Drawer opening/closing on the PR2-like arm (§2.4.2.1).
    Drawer(DrawerTask),
}

impl Task {
    /// The crank task with thesis defaults.
    pub fn crank() -> Self {
        Self::Crank(CrankTask::default())
    }

    /// The door task with thesis defaults.
    pub fn door() -> Self {
        Self::Door(DoorTask::default())
    }

    /// The drawer task with thesis defaults.
    pub fn drawer() -> Self {
        Self::Drawer(DrawerTask::default())
    }

    /// Checks the task parameters.
    pub fn check(&self) -> Result<()> {
        match self {
            Self::Crank(t) => t.check(),
            Self::Door(t) => t.check(),
            Self::Drawer(t) => t.check(),
        }
    }

    /// Samples of the teaching signal.
    pub fn steps(&self) -> usize {
        match self {
            Self::Crank(t) => t.steps,
            Self::Door(t) => t.steps,
            Self::Drawer(t) => t.steps,
        }
    }

    /// Channel ranges of the task's arm.
    pub fn scaling_config(&self) -> &ArmScalingConfig {
        match self {
            Self::Crank(t) => &t.scaling,
            Self::Door(t) => &t.scaling,
            Self::Drawer(t) => &t.scaling,
        }
    }

    /// The task's success measure on a mechanism-coordinate series sampled every
    /// `sample_interval` s.
    pub fn score(&self, mechanism: &[f64], sample_interval: f64) -> TaskScore {
        match self {
            Self::Crank(t) => t.score(mechanism, sample_interval),
            Self::Door(t) => t.score(mechanism),
            Self::Drawer(t) => t.score(mechanism),
        }
    }

    fn base_setup(&self, joint_model: JointModel) -> Result<Setup> {
        match self {
            Self::Crank(t) => t.setup(),
            Self::Door(t) => t.setup(joint_model),
            Self::Drawer(t) => t.setup(),
        }
    }

    /// The rig description with the joint friction and damping of `params.joint_model` (the
    /// ACTOROID tasks; the PR2-like drawer keeps its own pr2_description terms).
    fn setup(&self, params: &DemoParams) -> Result<Setup> {
        let mut setup = self.base_setup(params.joint_model)?;
        if !matches!(self, Self::Drawer(_)) {
            setup.model = params.joint_model.apply(setup.model)?;
        }
        Ok(setup)
    }

    /// The 24 channels and their ranges for this task's arm under `joint_model`.
    pub fn scaling(&self, joint_model: JointModel) -> Result<crate::dataset::Scaling> {
        Ok(self.scaling_config().scaling(&self.base_setup(joint_model)?.model))
    }
}

/// Parameters shared by every task run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DemoParams {
    /// Sampling and control interval Δt \[s\]. Default 0.05 (§2.3.3, §2.4.2.1).
    pub sample_interval: f64,
    /// Feed the set point's backward difference as the PD desired velocity (eq. 2.7's θ̇_d).
    /// Default true (babble's; the thesis does not say).
    pub track_velocity: bool,
    /// Reading of the §2.3.1 joint friction and damping of the ACTOROID arm. Default
    /// `passive-rich` ([`babble_sim::JointModel`]); `literal` reads c and d in N m as printed.
    pub joint_model: JointModel,
    /// Simulator stepper (inner step 1 ms).
    pub sim: SimParams,
}

impl Default for DemoParams {
    fn default() -> Self {
        Self {
            sample_interval: 0.05,
            track_velocity: true,
            joint_model: JointModel::default(),
            sim: SimParams::default(),
        }
    }
}

/// A task's success measure on one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskScore {
    /// Crank: full turns in the turning direction; door: cycles covering the success range;
    /// drawer: out-and-back excursions of at least the success length.
    pub count: usize,
    /// Crank: turns as a fraction (max displacement / 2π); door: largest angle \[deg\];
    /// drawer: largest opening \[m\].
    pub progress: f64,
}

impl TaskScore {
    /// Whether the run did the task of `required` turns or cycles: exactly that many.
    ///
    /// Chapter 2's success (§2.3.4.1: "the crank turns 10 times", "the door completes 30
    /// cycles") is read as reproducing the taught motion, so *more* turns or cycles in the same
    /// duration fail too: a generated door flapping through 33 short cycles in a 10-cycle
    /// window (measured in fig2.12, planar door, 250 iterations after random babbling) is a
    /// different, faster motion, not the task. The demonstrations themselves count exactly
    /// `required` (they drive the mechanism through that many), which the experiments check.
    pub fn completes(&self, required: usize) -> bool {
        self.count == required
    }
}

/// One recorded stage of a demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// `guided`, `replayed`, `teaching` (crank, door) or `teaching` (drawer).
    pub name: &'static str,
    /// The run.
    pub recording: TaskRecording,
    /// Its success measure.
    pub score: TaskScore,
}

/// All stages of a demonstration; the last is the teaching signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// The stages in order.
    pub stages: Vec<Stage>,
    /// Success measure of the teaching run.
    pub score: TaskScore,
}

impl Demonstration {
    /// The teaching run (the last stage).
    pub fn teaching(&self) -> &TaskRecording {
        &self.stages[self.stages.len() - 1].recording
    }
}

/// A run of given set points and its success measure.
#[derive(Debug, Clone, PartialEq)]
pub struct Execution {
    /// The run.
    pub recording: TaskRecording,
    /// Its success measure.
    pub score: TaskScore,
}

/// Records the demonstration of `task` (module docs) and scores every stage.
pub fn demonstrate(task: &Task, params: &DemoParams) -> Result<Demonstration> {
    task.check()?;
    let setup = task.setup(params)?;
    let dt = params.sample_interval;
    let recordings = match task {
        Task::Crank(t) => {
            let w = t.half_width_deg(params.joint_model);
            let gate = |_: f64, s: f64| CrankTask::is_active(s, w);
            three_steps(&setup, params, task.steps(), t.drive(dt), [0.0, 0.0], gate)?
        }
        Task::Door(t) => {
            let w = t.width_deg(params.joint_model);
            let gate = |time: f64, s: f64| t.is_active(time, s, dt, w);
            let hold = t.guide_hold(params.joint_model);
            three_steps(&setup, params, task.steps(), t.drive(dt), hold, gate)?
        }
        Task::Drawer(t) => vec![("teaching", drawer_teaching(t, &setup, params)?)],
    };
    let stages: Vec<Stage> = recordings
        .into_iter()
        .map(|(name, recording)| Stage {
            name,
            score: task.score(&recording.mechanism, params.sample_interval),
            recording,
        })
        .collect();
    let score = stages[stages.len() - 1].score;
    Ok(Demonstration { stages, score })
}

/// The teaching signal of `task` as a one-sequence dataset (24 channels, the task's fixed
/// [`ArmScalingConfig`] ranges).
pub fn demonstration(task: &Task, params: &DemoParams) -> Result<SequenceSet> {
    let demo = demonstrate(task, params)?;
    let rec = demo.teaching();
    Ok(SequenceSet {
        scaling: task.scaling(params.joint_model)?,
        sequences: vec![Sequence { values: rec.rows.clone(), steps: rec.steps }],
    })
}

/// The teaching signal's joint angles, rows 1.. (PD replay set points) \[rad\].
pub fn replay_targets(teaching: &SequenceSet) -> Result<Vec<Vec<f64>>> {
    let seq = teaching
        .sequences
        .first()
        .ok_or_else(|| crate::error::Error::data("pd replay", "empty teaching set"))?;
    Ok((1..seq.steps).map(|t| seq.row(t)[..7].to_vec()).collect())
}

/// Runs `targets` (joint angles \[rad\], one per interval) as PD set points on the task's
/// mechanism, starting attached and at rest; the recording has `targets.len() + 1` rows.
pub fn execute_offline(task: &Task, params: &DemoParams, targets: &[Vec<f64>]) -> Result<Execution> {
    task.check()?;
    let setup = task.setup(params)?;
    check_targets(targets, setup.model.dof())?;
    let mut rig = Rig::new(&setup, &params.sim, params.sample_interval, None)?;
    let q0 = rig.sensors().q;
    let rec = record(&mut rig, targets.len() + 1, |k, _| {
        let prev = if k == 0 { &q0 } else { &targets[k - 1] };
        Ok((pd(&targets[k], prev, params.sample_interval, params.track_velocity), true))
    })?;
    Ok(Execution { score: task.score(&rec.mechanism, params.sample_interval), recording: rec })
}

/// Runs `steps` rows with the set point of interval k from `policy(k, &measured_state_k)`
/// \[rad\] (online generation, §2.3.4.2).
pub fn execute_online(
    task: &Task,
    params: &DemoParams,
    steps: usize,
    mut policy: impl FnMut(usize, &Sensors) -> Vec<f64>,
) -> Result<Execution> {
    task.check()?;
    let setup = task.setup(params)?;
    let n = setup.model.dof();
    let mut rig = Rig::new(&setup, &params.sim, params.sample_interval, None)?;
    let mut prev = rig.sensors().q;
    let rec = record(&mut rig, steps, |k, sensors| {
        let target = policy(k, sensors);
        check_target(k, &target, n)?;
        let c = pd(&target, &prev, params.sample_interval, params.track_velocity);
        prev = target;
        Ok((c, true))
    })?;
    Ok(Execution { score: task.score(&rec.mechanism, params.sample_interval), recording: rec })
}

/// Steps 1–3 of §2.3.3; `gate(t, s)` says whether step 3 is active at time t, coordinate s.
/// In step 1 the arm is passive, or with `hold = [P, D]` non-zero held by PD gains P, D on every
/// joint towards the posture it is attached in (the guide's grip, [`DoorTask::guide_hold`]).
fn three_steps(
    setup: &Setup,
    params: &DemoParams,
    steps: usize,
    drive: babble_sim::Trajectory,
    hold: [f64; 2],
    gate: impl Fn(f64, f64) -> bool,
) -> Result<Vec<(&'static str, TaskRecording)>> {
    let dt = params.sample_interval;
    let guided = if hold == [0.0, 0.0] {
        let mut rig = Rig::new(setup, &params.sim, dt, Some(drive))?;
        record(&mut rig, steps, |_, _| Ok((Control::Passive, false)))?
    } else {
        let n = setup.model.dof();
        let held = Setup { gains: PdGains::uniform(n, hold[0], hold[1]), ..setup.clone() };
        let mut rig = Rig::new(&held, &params.sim, dt, Some(drive))?;
        let posture = rig.sensors().q;
        record(&mut rig, steps, |_, _| {
            Ok((Control::Pd { target: posture.clone(), target_velocity: Vec::new() }, false))
        })?
    };
    let replayed = replay(setup, params, &guided, |_, _| true)?;
    let teaching = replay(setup, params, &replayed, |k, s| gate(k as f64 * dt, s))?;
    Ok(vec![("guided", guided), ("replayed", replayed), ("teaching", teaching)])
}

/// PD tracking of `source`'s joint angles (set point of interval k = row k + 1) with the
/// mechanism free, active only where `active(k, s_k)`.
fn replay(
    setup: &Setup,
    params: &DemoParams,
    source: &TaskRecording,
    active: impl Fn(usize, f64) -> bool,
) -> Result<TaskRecording> {
    let (dt, n) = (params.sample_interval, setup.model.dof());
    let mut rig = Rig::new(setup, &params.sim, dt, None)?;
    record(&mut rig, source.steps, |k, sensors| {
        let s = sensors.mechanism.unwrap_or(f64::NAN);
        if !active(k, s) {
            return Ok((Control::Passive, false));
        }
        let c = pd(source.q(k + 1, n), source.q(k, n), dt, params.track_velocity);
        Ok((c, true))
    })
}

/// The drawer procedure of §2.4.2.1 (see [`drawer`]).
fn drawer_teaching(task: &DrawerTask, setup: &Setup, params: &DemoParams) -> Result<TaskRecording> {
    let (closed, open) = task.end_postures()?;
    let dt = params.sample_interval;
    let posture = |k: usize| -> Vec<f64> {
        let l = task.stroke_fraction(k as f64 * dt, dt);
        closed.iter().zip(&open).map(|(a, b)| a + l * (b - a)).collect()
    };
    let mut rig = Rig::new(setup, &params.sim, dt, None)?;
    record(&mut rig, task.steps, |k, _| {
        Ok((pd(&posture(k + 1), &posture(k), dt, params.track_velocity), true))
    })
}

fn check_targets(targets: &[Vec<f64>], n: usize) -> Result<()> {
    if targets.is_empty() {
        return Err(
            ConfigError::field("task execution", "targets", "need at least 1 set point, got 0").into()
        );
    }
    targets.iter().enumerate().try_for_each(|(k, t)| check_target(k, t, n))
}

fn check_target(k: usize, target: &[f64], n: usize) -> Result<()> {
    if target.len() != n {
        return Err(ConfigError::field(
            "task execution",
            "targets",
            format!("set point {k} has {} joint angles, expected {n}", target.len()),
        )
        .into());
    }
    if let Some(j) = target.iter().position(|v| !v.is_finite()) {
        return Err(ConfigError::field(
            "task execution",
            "targets",
            format!("set point {k} joint {j} is {}", target[j]),
        )
        .into());
    }
    Ok(())
}

pub(crate) fn check_count(field: &str, value: usize, min: usize) -> Result<()> {
    if value < min {
        return Err(ConfigError::field("task", field, format!("must be at least {min}, got {value}")).into());
    }
    Ok(())
}

pub(crate) fn check_in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if !(value >= lo && value <= hi) {
        return Err(ConfigError::field("task", field, format!("must be in [{lo}, {hi}], got {value}")).into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::TaskScore;

    #[test]
    fn success_is_exactly_the_taught_count_not_more_nor_fewer() {
        let score = |count| TaskScore { count, progress: 0.0 };
        assert!(score(10).completes(10));
        assert!(!score(9).completes(10), "one cycle short");
        // The fig2.12 door that flapped through 33 short cycles in a 10-cycle window.
        assert!(!score(33).completes(10), "a faster, different motion");
    }
}
