//! Online task execution with imperfect sensors: each interval's set point comes from a policy
//! that sees the *measured* state (joint-angle noise, end-effector noise and delay, §2.3.4.3 and
//! §2.4.3.2), and the PD loop of eq. 2.7 closes on the same measured joint angles.
//!
//! Measured joint angles `θ̃_k = θ_k + n_k`, `n_k,j ~ U(−a, a)` drawn once per sample interval
//! (the thesis's "random noise between 0 and 5°": a magnitude in [0, a] with a random sign).
//! Measured end effector `p̃_k = p_{k−d} + m_k`, `m_k,i ~ U(−b, b)`, d samples of delay
//! (`p_{k−d} = p_0` while `k < d`).
//!
//! **PD on the measured angles.** babble-sim's PD acts on the true state at every inner step.
//! With the noise held over the interval, `τ = P(θ_d − θ̃) + D(θ̇_d − θ̇) = P((θ_d − n_k) − θ) +
//! D(θ̇_d − θ̇)`, so the measured-angle PD is exactly the simulator's PD with set point
//! `θ_d − n_k`; the desired velocity stays the set points' backward difference
//! `(θ_d,k − θ_d,k−1)/Δt` (noise is on the angle reading only, not on the velocity reading).

use babble_sim::{Control, Sensors, Simulator};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::rig::{Rig, record};
use super::{DemoParams, Execution, Task, check_in_range, check_target};
use crate::config::ConfigError;
use crate::error::Result;

/// Sensor imperfections of an online run. Default: perfect sensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorNoise {
    /// Joint-angle noise amplitude a \[deg\]: uniform in ±a per joint and interval. Default 0;
    /// 5 in §2.3.4.3 (crank), 10 in §2.4.3.2 (drawer).
    pub joint_deg: f64,
    /// End-effector noise amplitude b \[m\]: uniform in ±b per axis and interval. Default 0;
    /// 0.025 in §2.4.3.2.
    pub ee_m: f64,
    /// End-effector delay d \[samples\]. Default 0; 50 in §2.4.3.2.
    pub ee_delay: usize,
    /// Seed of the noise draws.
    pub seed: u64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        Self { joint_deg: 0.0, ee_m: 0.0, ee_delay: 0, seed: 0 }
    }
}

impl SensorNoise {
    /// Joint-angle noise of amplitude `deg` from `seed`.
    pub fn joints(deg: f64, seed: u64) -> Self {
        Self { joint_deg: deg, seed, ..Self::default() }
    }

    /// Refuses negative or non-finite amplitudes.
    pub fn check(&self) -> Result<()> {
        check_in_range("noise.joint_deg", self.joint_deg, 0.0, 180.0)?;
        check_in_range("noise.ee_m", self.ee_m, 0.0, 10.0)?;
        Ok(())
    }
}

/// The measured-state model of one run (noise stream and end-effector history).
#[derive(Debug)]
struct Sensing {
    noise: SensorNoise,
    rng: ChaCha8Rng,
    ee_history: Vec<[f64; 3]>,
}

impl Sensing {
    fn new(noise: &SensorNoise) -> Self {
        Self { noise: noise.clone(), rng: ChaCha8Rng::seed_from_u64(noise.seed), ee_history: Vec::new() }
    }

    /// The measured reading of the true `s` and this interval's joint-angle noise `n_k`.
    fn measure(&mut self, s: &Sensors) -> (Sensors, Vec<f64>) {
        let a = self.noise.joint_deg.to_radians();
        let n: Vec<f64> = s.q.iter().map(|_| uniform(&mut self.rng, a)).collect();
        self.ee_history.push(s.ee);
        let k = self.ee_history.len() - 1;
        let delayed = self.ee_history[k.saturating_sub(self.noise.ee_delay)];
        let b = self.noise.ee_m;
        let mut measured = s.clone();
        measured.q = s.q.iter().zip(&n).map(|(q, e)| q + e).collect();
        measured.ee = delayed.map(|p| p + uniform(&mut self.rng, b));
        (measured, n)
    }
}

/// Uniform in `±a` (0 without a draw when `a = 0`, so perfect sensors consume no randomness).
fn uniform(rng: &mut ChaCha8Rng, a: f64) -> f64 {
    if a > 0.0 { rng.random_range(-a..=a) } else { 0.0 }
}

/// Runs `steps` rows; interval k's set point \[rad\] is `policy(k, &measured_k)`, and the PD
/// closes on the measured joint angles (module docs). The recording holds the true state.
pub fn execute_measured(
    task: &Task,
    params: &DemoParams,
    noise: &SensorNoise,
    steps: usize,
    mut policy: impl FnMut(usize, &Sensors) -> Result<Vec<f64>>,
) -> Result<Execution> {
    task.check()?;
    noise.check()?;
    let setup = task.setup(params)?;
    let n = setup.model.dof();
    let mut rig = Rig::new(&setup, &params.sim, params.sample_interval, None)?;
    let mut prev = rig.sensors().q;
    let mut sensing = Sensing::new(noise);
    let dt = params.sample_interval;
    let rec = record(&mut rig, steps, |k, sensors| {
        let (measured, offset) = sensing.measure(sensors);
        let target = policy(k, &measured)?;
        check_target(k, &target, n)?;
        let shifted: Vec<f64> = target.iter().zip(&offset).map(|(t, e)| t - e).collect();
        let velocity = if params.track_velocity {
            target.iter().zip(&prev).map(|(a, b)| (a - b) / dt).collect()
        } else {
            Vec::new()
        };
        prev = target;
        Ok((Control::Pd { target: shifted, target_velocity: velocity }, true))
    })?;
    Ok(Execution { score: task.score(&rec.mechanism, params.sample_interval), recording: rec })
}

/// Refuses a task whose mechanism the arm cannot reach: attaches the hand at the start
/// coordinate by inverse kinematics, as every run does, without simulating (so that a bad
/// diameter or placement fails before any training).
pub fn check_reachable(task: &Task, params: &DemoParams) -> Result<()> {
    task.check()?;
    let setup = task.setup(params)?;
    match Rig::new(&setup, &params.sim, params.sample_interval, None) {
        Ok(_) => Ok(()),
        Err(e) => Err(ConfigError::field(
            "task",
            "mechanism placement",
            format!("the arm cannot attach to the mechanism: {e}"),
        )
        .into()),
    }
}

/// Refuses a task whose mechanism the arm cannot follow from its start coordinate s0 through
/// `s0 + span` (rad or m): attaches the hand by inverse kinematics at `points + 1` evenly spaced
/// coordinates, each from the posture of the one before (as babble-sim's reach test of the
/// default placements), without simulating. The error names the first coordinate out of reach.
pub fn check_reachable_through(task: &Task, params: &DemoParams, span: f64, points: usize) -> Result<()> {
    task.check()?;
    let setup = task.setup(params)?;
    let mut sim = Simulator::new(setup.model.clone(), Some(setup.mechanism), params.sim.clone())?;
    let mut q = setup.q_guess.clone();
    for k in 0..=points.max(1) {
        let s = setup.s0 + span * k as f64 / points.max(1) as f64;
        sim.attach(s, &q).map_err(|e| {
            ConfigError::field(
                "task",
                "mechanism placement",
                format!("the arm cannot follow the mechanism to s = {s:.4} (from {:.4}): {e}", setup.s0),
            )
        })?;
        q = sim.q().to_vec();
    }
    Ok(())
}

/// Replays `targets` (one set point per interval, e.g. the teaching signal's joint angles)
/// as PD set points closing on the measured joint angles: the thesis's PD-control baseline
/// (§2.3.4.3). Interval k uses `targets[min(k, len − 1)]`.
pub fn pd_replay(
    task: &Task,
    params: &DemoParams,
    noise: &SensorNoise,
    targets: &[Vec<f64>],
) -> Result<Execution> {
    let last = targets.len().checked_sub(1).ok_or_else(|| {
        crate::error::Error::from(ConfigError::field(
            "pd replay",
            "targets",
            "need at least 1 set point, got 0",
        ))
    })?;
    execute_measured(task, params, noise, targets.len() + 1, |k, _| Ok(targets[k.min(last)].clone()))
}
