//! The planar crank and door of thesis §2.5.2.3 for the three-joint arm: demonstration,
//! offline execution of set points, and the success measures of chapter 2.
//!
//! * crank: diameter 0.30 m, 5 turns of 240 samples (1200 samples, 60 s at Δt = 0.05 s);
//! * door: handle radius 0.55 m, 10 open-close cycles of 120 samples (1200 samples, 60 s).
//!
//! Both mechanisms lie in the plane of motion (axis vertical, at the EE's height) and close
//! the loop with the simulator's ball constraint at the hand. **Demonstration** (chapter 2's
//! §2.3.3 steps 1 and 2): the mechanism is driven (crank at constant speed, door by the
//! fifth-order back-and-forth profile) with the arm passive and attached, then the arm tracks
//! the recorded joint angles by PD (eq. 2.7, desired velocity the set points' backward
//! difference) with the mechanism free; that run is the teaching signal. Chapter 2's third,
//! partly passive step is left out: the stiff-joint set-up of §2.5 does not use passive motion.
//!
//! **Success** (chapter 2's measures, [`CrankTask::score`] and [`DoorTask::score`]): the crank
//! completes all its turns; the door covers `[success_low_deg, success_high_deg]` in every
//! cycle. The door's reachable travel in the plane is limited by the arm's 0.51 m reach (a
//! 0.55 m arc); babble opens it to `open_deg` and keeps chapter 2's 8° / 7° margins.
//! Placements are babble's (the thesis gives none), chosen inside the reach and limits.

use babble_sim::mechanisms::{CrankParams, DoorParams, MechanismConfig};
use babble_sim::{Control, Mechanism, Simulator, Trajectory};
use serde::{Deserialize, Serialize};

use super::planar::{CHANNELS, MOVING, PlanarConfig, push_planar_row};
use crate::dataset::{Sequence, SequenceSet};
use crate::error::{Error, Result};
use crate::tasks::{CrankTask, DoorTask, TaskScore};

/// Which planar task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanarTaskKind {
    /// Crank turning.
    Crank,
    /// Door opening/closing.
    Door,
}

/// A planar task. Defaults: §2.5.2.3, placements babble's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanarTask {
    /// Crank or door.
    pub kind: PlanarTaskKind,
    /// Crank turns or door cycles. Default 5 (crank, §2.5.2.3).
    pub repetitions: usize,
    /// Samples per turn or cycle. Default 240 (crank, §2.5.2.3).
    pub steps_per_repetition: usize,
    /// Sampling and control interval \[s\]. Default 0.05 (12 s / 240, §2.5.2.3).
    pub sample_interval: f64,
    /// Crank diameter \[m\]. Default 0.30 (§2.5.2.3).
    pub crank_diameter: f64,
    /// Crank centre (x, y) in the plane \[m\]. Default (0.20, −0.47): 0.36 m from the shoulder,
    /// forward right, inside the shoulder-roll range all round (babble's; at (0.23, −0.40) the
    /// near side needs q2 below its −30° limit and the demonstration stalls at 0.66 turns).
    pub crank_centre: [f64; 2],
    /// Door handle radius \[m\]. Default 0.55 (§2.5.2.3).
    pub door_radius: f64,
    /// Door hinge (x, y) in the plane \[m\]. Default (0.45, −0.17): 0.45 m straight ahead of the
    /// shoulder (babble's).
    pub door_hinge: [f64; 2],
    /// Angle of the handle about the hinge when closed, from +x \[deg\]. Default 198 (babble's:
    /// the handle 0.19 m from the shoulder, opening away from it).
    pub door_closed_angle_deg: f64,
    /// Door opening of the demonstration \[deg\]. Default 35 (module docs: the reach allows ~38°).
    pub door_open_deg: f64,
    /// A door cycle starts at or below this angle \[deg\]. Default 8 (chapter 2, §2.3.4.1).
    pub door_success_low_deg: f64,
    /// A door cycle reaches at least this angle \[deg\]. Default 28 (open − 7°, chapter 2's margin).
    pub door_success_high_deg: f64,
    /// IK guess for attaching the hand (q2, q4, q6) \[rad\]. Default (0.6, 1.2, 0).
    pub attach_guess: [f64; 3],
}

impl Default for PlanarTask {
    fn default() -> Self {
        Self {
            kind: PlanarTaskKind::Crank,
            repetitions: 5,
            steps_per_repetition: 240,
            sample_interval: 0.05,
            crank_diameter: 0.30,
            crank_centre: [0.20, -0.47],
            door_radius: 0.55,
            door_hinge: [0.45, -0.17],
            door_closed_angle_deg: 198.0,
            door_open_deg: 35.0,
            door_success_low_deg: 8.0,
            door_success_high_deg: 28.0,
            attach_guess: [0.6, 1.2, 0.0],
        }
    }
}

impl PlanarTask {
    /// The crank of §2.5.2.3 (5 turns x 240 samples).
    pub fn crank() -> Self {
        Self::default()
    }

    /// The door of §2.5.2.3 (10 cycles x 120 samples).
    pub fn door() -> Self {
        Self { kind: PlanarTaskKind::Door, repetitions: 10, steps_per_repetition: 120, ..Self::default() }
    }

    /// Samples of the teaching signal (1200 for both thesis tasks).
    pub fn steps(&self) -> usize {
        self.repetitions * self.steps_per_repetition
    }

    fn mechanism(&self, planar: &PlanarConfig) -> Result<Mechanism> {
        let z = planar.plane_height()?;
        let config = match self.kind {
            PlanarTaskKind::Crank => MechanismConfig::Crank(CrankParams {
                diameter: self.crank_diameter,
                centre: [self.crank_centre[0], self.crank_centre[1], z],
                ..CrankParams::default()
            }),
            PlanarTaskKind::Door => MechanismConfig::Door(DoorParams {
                handle_radius: self.door_radius,
                hinge: [self.door_hinge[0], self.door_hinge[1], z],
                closed_angle_deg: self.door_closed_angle_deg,
                ..DoorParams::default()
            }),
        };
        Ok(config.build()?)
    }

    /// Chapter 2's crank task with these turns and samples, for its score.
    fn crank_task(&self) -> CrankTask {
        CrankTask { turns: self.repetitions, steps: self.steps(), ..CrankTask::default() }
    }

    /// Chapter 2's door task with these cycles, samples and success range, for its score.
    fn door_task(&self) -> DoorTask {
        DoorTask {
            cycles: self.repetitions,
            steps: self.steps(),
            open_deg: self.door_open_deg,
            success_low_deg: self.door_success_low_deg,
            success_high_deg: self.door_success_high_deg,
            ..DoorTask::default()
        }
    }

    /// The demonstration's drive of the mechanism.
    fn drive(&self) -> Trajectory {
        match self.kind {
            PlanarTaskKind::Crank => Trajectory::ConstantVelocity {
                start: 0.0,
                velocity: self.crank_task().angular_speed(self.sample_interval),
            },
            PlanarTaskKind::Door => Trajectory::QuinticBackAndForth {
                from: 0.0,
                to: self.door_open_deg.to_radians(),
                half_period: self.door_task().half_period(self.sample_interval),
            },
        }
    }

    /// Turns completed / door cycles, as chapter 2 scores them.
    pub fn score(&self, mechanism: &[f64]) -> TaskScore {
        match self.kind {
            PlanarTaskKind::Crank => self.crank_task().score(mechanism, self.sample_interval),
            PlanarTaskKind::Door => self.door_task().score(mechanism),
        }
    }

    /// Whether `score` completes exactly the taught turns or cycles ([`TaskScore::completes`]).
    pub fn succeeded(&self, score: &TaskScore) -> bool {
        score.completes(self.repetitions)
    }
}

/// One run of the planar arm on a mechanism: the 11 channels per row and the mechanism angle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanarRecording {
    /// Rows (samples).
    pub steps: usize,
    /// Row-major `steps x 11`, physical units.
    pub rows: Vec<f64>,
    /// Crank or door angle per row \[rad\].
    pub mechanism: Vec<f64>,
}

impl PlanarRecording {
    /// Moving joint angles of row `k` \[rad\].
    pub fn q(&self, k: usize) -> [f64; 3] {
        let r = &self.rows[k * CHANNELS..];
        [r[0], r[1], r[2]]
    }
}

/// A scored run.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarExecution {
    /// The run.
    pub recording: PlanarRecording,
    /// Its success measure.
    pub score: TaskScore,
    /// The simulator's inner steps and solver sweeps ([`Simulator::solver_work`]).
    pub solver_work: (u64, u64),
}

/// The arm attached to the task's mechanism at its start, at rest.
fn attached(task: &PlanarTask, planar: &PlanarConfig, drive: Option<Trajectory>) -> Result<Simulator> {
    let mech = task.mechanism(planar)?;
    let h = mech.handle(0.0);
    let q = planar.planar_ik([h.x, h.y], &task.attach_guess)?;
    let mut sim = planar.simulator(Some(mech))?;
    sim.attach(0.0, &planar.full_pose(&q))?;
    sim.set_drive(drive)?;
    Ok(sim)
}

/// Records `steps` rows; `control(k)` gives the controller of interval k (row k -> k + 1).
fn record(
    sim: &mut Simulator,
    steps: usize,
    dt: f64,
    mut control: impl FnMut(usize) -> Result<Control>,
) -> Result<PlanarRecording> {
    let hold = babble_sim::SampleHold::new(dt, sim.params().dt)?;
    let mut rec =
        PlanarRecording { steps, rows: Vec::with_capacity(steps * CHANNELS), mechanism: Vec::new() };
    let push = |rec: &mut PlanarRecording, sim: &mut Simulator| {
        let s = sim.sensors();
        push_planar_row(&mut rec.rows, &s);
        rec.mechanism.push(s.mechanism.unwrap_or(f64::NAN));
    };
    push(&mut rec, sim);
    for k in 0..steps.saturating_sub(1) {
        sim.set_control(control(k)?)?;
        hold.advance(sim)?;
        push(&mut rec, sim);
    }
    Ok(rec)
}

/// PD set point of joints 2, 4, 6 (held joints at their angles) with desired velocity the
/// set point's backward difference.
fn pd(planar: &PlanarConfig, target: &[f64; 3], previous: &[f64; 3], dt: f64) -> Control {
    let velocity: Vec<f64> = (0..7)
        .map(|j| MOVING.iter().position(|&m| m == j).map_or(0.0, |k| (target[k] - previous[k]) / dt))
        .collect();
    Control::Pd { target: planar.full_pose(target), target_velocity: velocity }
}

/// The demonstration (module docs): guided run, then its PD replay = teaching signal.
pub fn demonstrate(task: &PlanarTask, planar: &PlanarConfig) -> Result<PlanarExecution> {
    let (steps, dt) = (task.steps(), task.sample_interval);
    let mut guided_sim = attached(task, planar, Some(task.drive()))?;
    let guided = record(&mut guided_sim, steps, dt, |_| Ok(Control::Passive))?;
    let targets: Vec<[f64; 3]> = (1..steps).map(|k| guided.q(k)).collect();
    execute_offline(task, planar, &targets)
}

/// The teaching signal as a one-sequence 11-channel set.
pub fn teaching_signal(task: &PlanarTask, planar: &PlanarConfig) -> Result<(SequenceSet, PlanarExecution)> {
    let demo = demonstrate(task, planar)?;
    let rec = &demo.recording;
    let set = SequenceSet {
        scaling: planar.scaling()?,
        sequences: vec![Sequence { values: rec.rows.clone(), steps: rec.steps }],
    };
    Ok((set, demo))
}

/// Runs `targets` (q2, q4, q6 \[rad\], one per interval) as PD set points from the attached
/// start; the recording has `targets.len() + 1` rows.
pub fn execute_offline(
    task: &PlanarTask,
    planar: &PlanarConfig,
    targets: &[[f64; 3]],
) -> Result<PlanarExecution> {
    if let Some(k) = targets.iter().position(|t| t.iter().any(|v| !v.is_finite())) {
        return Err(Error::data(
            "planar execution",
            format!("set point {k} is not finite: {:?}", targets[k]),
        ));
    }
    let mut sim = attached(task, planar, None)?;
    let q0 = {
        let q = sim.q();
        [q[MOVING[0]], q[MOVING[1]], q[MOVING[2]]]
    };
    let dt = task.sample_interval;
    let rec = record(&mut sim, targets.len() + 1, dt, |k| {
        let prev = if k == 0 { q0 } else { targets[k - 1] };
        Ok(pd(planar, &targets[k], &prev, dt))
    })?;
    Ok(PlanarExecution { score: task.score(&rec.mechanism), recording: rec, solver_work: sim.solver_work() })
}
