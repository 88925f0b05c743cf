//! Scripted episodes: a mechanism (or none), a controller schedule, a prescribed drive,
//! disturbances and measurement noise over a duration, recorded at the sampling interval into
//! named channels. Defaults are the babbling run of thesis §2.3.2 (9.0 s sampled every 0.1 s).
//!
//! Controls switch at the first inner step at or after their `at` time (any control step); the
//! recording holds the sample at t = 0 and every `sample_interval` up to `duration`.
//!
//! ```
//! use babble_sim::episode::{EpisodeConfig, run_episode};
//! let cfg = EpisodeConfig { duration: 0.2, ..EpisodeConfig::default() };
//! let rec = run_episode(&babble_sim::ArmModel::actoroid().unwrap(), &cfg).unwrap();
//! assert_eq!(rec.time.len(), 3);
//! ```

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::control::{Control, Disturbance, PdGains};
use crate::drive::Trajectory;
use crate::error::{Result, SimError, check_len};
use crate::ik::ACTOROID_REACH_POSTURE;
use crate::mechanisms::{Mechanism, MechanismConfig};
use crate::model::ArmModel;
use crate::sensing::{MeasurementNoise, SensorModel};
use crate::sim::{Sensors, SimParams, Simulator};

/// One controller switch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduledControl {
    /// Time the controller takes over (s).
    pub at: f64,
    /// The controller.
    pub control: Control,
}

/// One change of the external disturbances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduledDisturbance {
    /// Time it starts (s).
    pub at: f64,
    /// The disturbance (held until the next entry).
    pub disturbance: Disturbance,
}

/// A scripted episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Mechanism the hand holds; none by default.
    pub mechanism: Option<MechanismConfig>,
    /// Initial joint angles (rad); with a mechanism, the IK starting guess. Default: the reach
    /// posture `ik::ACTOROID_REACH_POSTURE` (7 joints).
    pub initial_q: Vec<f64>,
    /// Initial mechanism coordinate (rad or m). Default 0.
    pub initial_s: f64,
    /// Prescribed mechanism trajectory (demonstration step 1 of §2.3.3); none by default.
    pub drive: Option<Trajectory>,
    /// Controller switches, in time order. Default: passive from t = 0.
    pub schedule: Vec<ScheduledControl>,
    /// Disturbance changes, in time order. Default: none.
    pub disturbances: Vec<ScheduledDisturbance>,
    /// Measurement disturbances of the recorded "measured" channels. Default: none.
    pub noise: MeasurementNoise,
    /// PD gains (eq. 2.7).
    pub gains: PdGains,
    /// Stepper parameters (inner step 1 ms).
    pub sim: SimParams,
    /// Duration (s). Default 9.0 (§2.3.2).
    pub duration: f64,
    /// Sampling interval (s). Default 0.1 (§2.3.2; 0.05 in the tasks of §2.3.3).
    pub sample_interval: f64,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        Self {
            mechanism: None,
            initial_q: ACTOROID_REACH_POSTURE.to_vec(),
            initial_s: 0.0,
            drive: None,
            schedule: vec![ScheduledControl { at: 0.0, control: Control::Passive }],
            disturbances: Vec::new(),
            noise: MeasurementNoise::default(),
            gains: PdGains::default(),
            sim: SimParams::default(),
            duration: 9.0,
            sample_interval: 0.1,
        }
    }
}

impl EpisodeConfig {
    /// Checks durations, intervals and the schedule order for an arm of `n` joints.
    pub fn check(&self, n: usize) -> Result<()> {
        self.sim.check()?;
        self.noise.check()?;
        self.gains.check(n)?;
        check_len("initial joint angles", n, self.initial_q.len())?;
        crate::control::check_finite("initial_q", &self.initial_q)?;
        crate::control::check_finite("initial_s", &[self.initial_s])?;
        let bad = |field: &str, value: f64, reason: &str| {
            Err(SimError::Param { field: field.into(), value, reason: reason.into() })
        };
        if !(self.duration >= 0.0 && self.duration.is_finite()) {
            return bad("duration", self.duration, "must be finite and >= 0");
        }
        if crate::stepper::SampleHold::new(self.sample_interval, self.sim.dt).is_err() {
            return bad(
                "sample_interval",
                self.sample_interval,
                "must be a positive whole number of inner steps",
            );
        }
        let times = self.schedule.iter().map(|s| s.at).chain(self.disturbances.iter().map(|d| d.at));
        if let Some(t) = times.clone().find(|t| !t.is_finite() || *t < 0.0) {
            return bad("schedule.at", t, "must be finite and >= 0");
        }
        let sorted = |v: Vec<f64>| v.windows(2).all(|w| w[0] <= w[1]);
        if !sorted(self.schedule.iter().map(|s| s.at).collect())
            || !sorted(self.disturbances.iter().map(|s| s.at).collect())
        {
            return bad("schedule.at", 0.0, "entries must be in time order");
        }
        self.schedule.iter().try_for_each(|s| s.control.check(n))?;
        self.disturbances.iter().try_for_each(|d| d.disturbance.check(n))?;
        if let Some(d) = &self.drive {
            d.check()?;
        }
        Ok(())
    }
}

/// Recorded channels, one row per sample (row-major, `samples × width`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Recording {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Joint angles (rad), true.
    pub q: Vec<f64>,
    /// Joint angles (rad), measured (with noise).
    pub q_measured: Vec<f64>,
    /// Joint velocities (rad/s).
    pub qd: Vec<f64>,
    /// Actuator torques (N m).
    pub tau: Vec<f64>,
    /// End-effector position (m), true.
    pub ee: Vec<f64>,
    /// End-effector position (m), measured (noise and delay).
    pub ee_measured: Vec<f64>,
    /// Mechanism coordinate (rad or m); empty without a mechanism.
    pub mechanism: Vec<f64>,
    /// Force of the mechanism on the hand (N); empty without a mechanism.
    pub handle_force: Vec<f64>,
    /// Number of joints.
    pub dof: usize,
}

impl Recording {
    /// Every channel as (name, columns, row-major data), for `.npz` output.
    pub fn channels(&self) -> Vec<(&'static str, usize, &[f64])> {
        let n = self.dof;
        let mut out = vec![
            ("time", 1, self.time.as_slice()),
            ("q", n, &self.q),
            ("q_measured", n, &self.q_measured),
            ("qd", n, &self.qd),
            ("tau", n, &self.tau),
            ("ee", 3, &self.ee),
            ("ee_measured", 3, &self.ee_measured),
        ];
        if !self.mechanism.is_empty() {
            out.push(("mechanism", 1, &self.mechanism));
            out.push(("handle_force", 3, &self.handle_force));
        }
        out
    }

    /// Loop-closure violation `|p_ee − h(s)|` (m) of every sample, from the true end-effector
    /// and mechanism channels and the handle path of `mechanism` (the one the episode ran
    /// with); empty when the recording has no mechanism channel.
    pub fn loop_closure_violation(&self, mechanism: &Mechanism) -> Vec<f64> {
        self.mechanism
            .iter()
            .zip(self.ee.chunks_exact(3))
            .map(|(&s, ee)| (Vector3::new(ee[0], ee[1], ee[2]) - mechanism.handle(s)).norm())
            .collect()
    }

    fn push(&mut self, truth: &Sensors, measured: &Sensors) {
        self.time.push(truth.time);
        self.q.extend_from_slice(&truth.q);
        self.q_measured.extend_from_slice(&measured.q);
        self.qd.extend_from_slice(&truth.qd);
        self.tau.extend_from_slice(&truth.tau);
        self.ee.extend_from_slice(&truth.ee);
        self.ee_measured.extend_from_slice(&measured.ee);
        if let Some(s) = truth.mechanism {
            self.mechanism.push(s);
            self.handle_force.extend_from_slice(&truth.handle_force);
        }
    }
}

/// A simulator set up at t = 0 as `cfg` says (hand attached to the mechanism if any).
pub fn setup(model: &ArmModel, cfg: &EpisodeConfig) -> Result<Simulator> {
    cfg.check(model.dof())?;
    let mechanism = cfg.mechanism.as_ref().map(MechanismConfig::build).transpose()?;
    let mut sim = Simulator::new(model.clone(), mechanism, cfg.sim.clone())?;
    sim.set_gains(cfg.gains.clone())?;
    let s0 = cfg.drive.as_ref().map_or(cfg.initial_s, |d| d.eval(0.0).0);
    if mechanism.is_some() {
        sim.attach(s0, &cfg.initial_q)?;
    } else {
        sim.set_state(&cfg.initial_q, &vec![0.0; model.dof()])?;
    }
    sim.set_drive(cfg.drive.clone())?;
    Ok(sim)
}

/// Runs the episode and records every channel.
pub fn run_episode(model: &ArmModel, cfg: &EpisodeConfig) -> Result<Recording> {
    let mut sim = setup(model, cfg)?;
    let mut sensors = SensorModel::new(cfg.noise.clone())?;
    let mut rec = Recording { dof: model.dof(), ..Recording::default() };
    let dt = cfg.sim.dt;
    let per_sample = crate::stepper::SampleHold::new(cfg.sample_interval, dt)?.steps() as u64;
    let total = (cfg.duration / dt + 1e-9).floor() as u64;
    let (mut next_control, mut next_dist) = (0, 0);
    for step in 0..=total {
        let t = step as f64 * dt;
        while next_control < cfg.schedule.len() && cfg.schedule[next_control].at <= t + 0.5 * dt {
            sim.set_control(cfg.schedule[next_control].control.clone())?;
            next_control += 1;
        }
        while next_dist < cfg.disturbances.len() && cfg.disturbances[next_dist].at <= t + 0.5 * dt {
            sim.set_disturbance(cfg.disturbances[next_dist].disturbance.clone())?;
            next_dist += 1;
        }
        if step % per_sample == 0 {
            let truth = sim.sensors();
            let measured = sensors.measure(&truth);
            rec.push(&truth, &measured);
        }
        if step < total {
            sim.step()?;
        }
    }
    Ok(rec)
}
