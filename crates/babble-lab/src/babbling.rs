//! Active-passive motor babbling of the flexible-joint arm (thesis §2.3.2, Figure 2.2).
//!
//! From a random initial pose inside the joint ranges, the arm follows three random desired
//! angles per joint, each held for 3.0 s under PD control (eq. 2.7); joint angles, velocities,
//! torques and the end-effector position are sampled every 0.1 s for 9.0 s, and the window
//! 5.5–8.5 s (30 samples) is kept. In *active-passive* babbling the torque is switched off at
//! step `n = 5` of that window (0.5 s into it); *active* babbling never switches.
//!
//! The PR2-like arm (`robot = "pr2-like"`, §2.4.2, [`BabblingConfig::pr2_like`]) keeps 4.0–7.0 s
//! and switches at `n = 20` (2.0 s into the window); its passive counterbalance
//! ([`crate::tasks::pr2`]) acts at every simulator step, as on the robot.
//!
//! Any other arm babbles from its URDF (`urdf = "FILE"`, `ee = "LINK"`; [`crate::urdf_arm`]):
//! poses drawn in its joint limits (±π where it has none), its own channels and scaling, and PD
//! gains derived from its inertias unless `gains` are given.

use babble_sim::{ArmModel, Control, JointModel, PdGains, SimParams, Simulator};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::arm_channels::{ArmScalingConfig, push_row};
use crate::config::ConfigError;
use crate::config::Validate;
use crate::dataset::{Sequence, SequenceSet};
use crate::error::Result;

/// Whether babbling switches to passive motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BabblingMode {
    /// PD control until `switch_step`, then zero torque (thesis: "active-passive").
    ActivePassive,
    /// PD control throughout (the thesis's "only active" comparison).
    Active,
}

/// Parameters of one babbling dataset. Defaults are the thesis values (§2.3.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BabblingConfig {
    /// Robot model: `actoroid` (the shipped 7-DOF arm, §2.3.1) or `pr2-like` (the PR2-like
    /// arm of §2.4.1 with its counterbalance). Default `actoroid`.
    pub robot: String,
    /// URDF of the arm to babble instead of `robot` ([`crate::urdf_arm`]). Default: none.
    pub urdf: Option<std::path::PathBuf>,
    /// End-effector link of `urdf` (default: `ee_link`, else the single leaf of its tree).
    pub ee: Option<String>,
    /// Reading of the §2.3.1 joint friction and damping of the ACTOROID arm. Default
    /// `passive-rich` ([`babble_sim::JointModel`]: c and d read in N cm); `literal` reads them in
    /// N m as printed. The PR2-like arm keeps its own pr2_description terms.
    pub joint_model: JointModel,
    /// Number of babbling motions. Default 150; the thesis also uses 1 and 2 (§2.3.2).
    pub count: usize,
    /// Active-passive or active only. Default active-passive (§2.3.2).
    pub mode: BabblingMode,
    /// Step of the recorded window at which torque switches off \[samples\]. Default 5 (0.5 s).
    pub switch_step: usize,
    /// Random desired angles per joint. Default 3 (§2.3.2).
    pub targets_per_joint: usize,
    /// Time each desired angle is held \[s\]. Default 3.0 (§2.3.2).
    pub target_interval: f64,
    /// Sampling interval \[s\]. Default 0.1 (§2.3.2).
    pub sample_interval: f64,
    /// Start of the recorded window \[s\]. Default 5.5 (§2.3.2).
    pub window_start: f64,
    /// Number of samples in the recorded window. Default 30 (5.5–8.5 s at 0.1 s).
    pub window_steps: usize,
    /// Seed of the random poses and targets. Motion `i` draws from stream `i` of this seed,
    /// so a motion does not depend on how many others are made or on thread count.
    pub seed: u64,
    /// PD gains and torque limits (eq. 2.7; the thesis gives no values). With `urdf` and these
    /// defaults, gains derived from the URDF ([`crate::urdf_arm::pd_gains`]) are used instead.
    pub gains: PdGains,
    /// Simulator step and solver settings.
    pub sim: SimParams,
    /// Physical ranges mapped to [0.1, 0.9].
    pub scaling: ArmScalingConfig,
}

impl Default for BabblingConfig {
    fn default() -> Self {
        Self {
            robot: "actoroid".into(),
            urdf: None,
            ee: None,
            joint_model: JointModel::default(),
            count: 150,
            mode: BabblingMode::ActivePassive,
            switch_step: 5,
            targets_per_joint: 3,
            target_interval: 3.0,
            sample_interval: 0.1,
            window_start: 5.5,
            window_steps: 30,
            seed: 0,
            gains: PdGains::default(),
            sim: SimParams::default(),
            scaling: ArmScalingConfig::default(),
        }
    }
}

impl BabblingConfig {
    /// The PR2 protocol of §2.4.2: window 4.0–7.0 s (30 samples at 0.1 s), switch at n = 20,
    /// one motion; the drawer task's PD gains and channel ranges (so the tasks transfer).
    pub fn pr2_like() -> Self {
        let drawer = crate::tasks::DrawerTask::default();
        Self {
            robot: "pr2-like".into(),
            count: 1,
            switch_step: 20,
            window_start: 4.0,
            gains: drawer.gains,
            scaling: drawer.scaling,
            ..Self::default()
        }
    }

    fn is_pr2_like(&self) -> bool {
        self.robot == "pr2-like"
    }

    /// Total simulated time \[s\]: the targets' span (9.0 s by default).
    pub fn duration(&self) -> f64 {
        self.targets_per_joint as f64 * self.target_interval
    }
}

impl Validate for BabblingConfig {
    fn validate(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        let bad = |field: &str, msg: String| Err(ConfigError::field(origin, field, msg));
        if self.ee.is_some() && self.urdf.is_none() {
            return bad("ee", "an end-effector link needs a `urdf`".into());
        }
        if self.urdf.is_some() && self.robot != "actoroid" {
            return bad("urdf", format!("give either `robot` ({}) or `urdf`, not both", self.robot));
        }
        if self.robot != "actoroid" && !self.is_pr2_like() {
            return bad("robot", format!("unknown robot `{}` (known: actoroid, pr2-like)", self.robot));
        }
        if let Err(e) = self.joint_model.check() {
            return bad("joint_model", e.to_string());
        }
        if self.count == 0 {
            return bad("count", "a babbling dataset needs at least 1 motion, got 0".into());
        }
        if self.targets_per_joint == 0 {
            return bad("targets_per_joint", "must be at least 1, got 0".into());
        }
        for (field, v) in
            [("target_interval", self.target_interval), ("sample_interval", self.sample_interval)]
        {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("must be a positive number of seconds, got {v}"));
            }
        }
        if let Err(e) = babble_sim::SampleHold::new(self.sample_interval, self.sim.dt) {
            return bad("sample_interval", e.to_string());
        }
        if self.window_steps == 0 {
            return bad("window_steps", "must be at least 1, got 0".into());
        }
        let end = self.window_start + self.window_steps as f64 * self.sample_interval;
        if self.window_start.is_nan() || self.window_start < 0.0 || end > self.duration() + 1e-9 {
            return bad(
                "window_start",
                format!(
                    "window {:.2}-{end:.2} s does not fit in the {:.2} s motion",
                    self.window_start,
                    self.duration()
                ),
            );
        }
        if self.switch_step >= self.window_steps && self.mode == BabblingMode::ActivePassive {
            return bad(
                "switch_step",
                format!("must be below window_steps ({}), got {}", self.window_steps, self.switch_step),
            );
        }
        Ok(())
    }
}

/// The arm a babbling config names.
pub fn robot_model(config: &BabblingConfig) -> Result<ArmModel> {
    if let Some(path) = &config.urdf {
        crate::urdf_arm::load(path, config.ee.as_deref())
    } else if config.is_pr2_like() {
        crate::tasks::pr2::pr2_like_arm()
    } else {
        Ok(config.joint_model.actoroid()?)
    }
}

/// Records `config.count` babbling motions (in parallel; each one single-threaded).
pub fn generate(config: &BabblingConfig) -> Result<SequenceSet> {
    config.validate("babbling config")?;
    let model = robot_model(config)?;
    let config = &BabblingConfig { gains: gains(config, &model)?, ..config.clone() };
    let sequences = (0..config.count)
        .into_par_iter()
        .map(|i| babble_once(config, &model, i as u64))
        .collect::<Result<Vec<_>>>()?;
    let scaling = match config.urdf {
        Some(_) => {
            let mut s = crate::urdf_arm::scaling(&model, &config.scaling);
            crate::urdf_arm::widen_to(&mut s, &sequences);
            s
        }
        None => config.scaling.scaling(&model),
    };
    Ok(SequenceSet { scaling, sequences })
}

/// The PD gains babbling uses: the config's, or for a URDF arm with the default gains those
/// derived from its inertias.
pub fn gains(config: &BabblingConfig, model: &ArmModel) -> Result<PdGains> {
    if config.urdf.is_some() && config.gains == PdGains::default() {
        crate::urdf_arm::pd_gains(model)
    } else {
        Ok(config.gains.clone())
    }
}

/// The random initial pose and desired angles of motion `index`: uniform inside the limits
/// (±π for a joint without limits).
pub(crate) fn draw_motion(
    config: &BabblingConfig,
    model: &ArmModel,
    index: u64,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    rng.set_stream(index);
    let (lo, hi) = crate::urdf_arm::babbling_ranges(model);
    let mut pose = || lo.iter().zip(&hi).map(|(l, h)| rng.random_range(*l..=*h)).collect::<Vec<f64>>();
    let start = pose();
    let targets = (0..config.targets_per_joint).map(|_| pose()).collect();
    (start, targets)
}

/// Simulates motion `index` and returns its recorded window.
fn babble_once(config: &BabblingConfig, model: &ArmModel, index: u64) -> Result<Sequence> {
    let (start, targets) = draw_motion(config, model, index);
    let mut sim = Simulator::new(model.clone(), None, config.sim.clone())?;
    sim.set_gains(config.gains.clone())?;
    if config.is_pr2_like() {
        sim.set_passive_torque(Some(std::sync::Arc::new(crate::tasks::pr2::pr2_counterbalance())));
    }
    sim.set_state(&start, &vec![0.0; model.dof()])?;
    let dt = config.sample_interval;
    let hold = babble_sim::SampleHold::new(dt, config.sim.dt)?;
    let first = (config.window_start / dt).round() as usize;
    let total = (config.duration() / dt).round() as usize;
    let mut values = Vec::with_capacity(config.window_steps * 24);
    for k in 0..total {
        let t = k as f64 * dt;
        let target = &targets[((t + 1e-9) / config.target_interval) as usize % targets.len()];
        let passive = config.mode == BabblingMode::ActivePassive && k >= first + config.switch_step;
        let control = if passive {
            Control::Passive
        } else {
            Control::Pd { target: target.clone(), target_velocity: vec![] }
        };
        sim.set_control(control)?;
        hold.advance(&mut sim)?;
        if (first..first + config.window_steps).contains(&k) {
            push_row(&mut values, &sim.sensors());
        }
    }
    Ok(Sequence { values, steps: config.window_steps })
}

/// How much the arm moves once the torque is off: the passive-motion criterion of
/// [`babble_sim::JointModel`] (§2.2.1: "the joint moves passively under the effect of the
/// inertia, gravity, and joint friction and stiffness").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PassiveMotion {
    /// Motions measured.
    pub motions: usize,
    /// Mean |qd| per joint over the samples after the switch step, active-passive \[rad/s\].
    pub passive_per_joint: Vec<f64>,
    /// The same samples of the same motions babbled active-only \[rad/s\].
    pub active_per_joint: Vec<f64>,
    /// Mean over joints of `passive_per_joint` \[rad/s\].
    pub passive_mean: f64,
    /// Mean over joints of `active_per_joint` \[rad/s\].
    pub active_mean: f64,
    /// Share of the active-passive motions in which some joint is faster than
    /// [`MOVING_SPEED`] at some sample after the switch step.
    pub moving_fraction: f64,
}

impl PassiveMotion {
    /// `passive_mean / active_mean`.
    pub fn ratio(&self) -> f64 {
        self.passive_mean / self.active_mean
    }
}

/// A joint "moves" above this speed \[rad/s\] (the criterion of [`PassiveMotion`]).
pub(crate) const MOVING_SPEED: f64 = 0.05;

/// Babbles `config`'s motions active-passive and active-only (same poses and targets) and
/// measures their joint speeds at the samples after `config.switch_step` (the fully passive
/// ones: `switch_step + 1 ..`).
pub fn passive_motion(config: &BabblingConfig) -> Result<PassiveMotion> {
    let ap = generate(&BabblingConfig { mode: BabblingMode::ActivePassive, ..config.clone() })?;
    let active = generate(&BabblingConfig { mode: BabblingMode::Active, ..config.clone() })?;
    let dof = robot_model(config)?.dof();
    let speeds = |set: &SequenceSet| -> Vec<f64> {
        let mut sum = vec![0.0; dof];
        let mut n = 0usize;
        for seq in &set.sequences {
            for t in config.switch_step + 1..seq.steps {
                for (j, s) in sum.iter_mut().enumerate() {
                    *s += seq.row(t)[dof + j].abs();
                }
                n += 1;
            }
        }
        sum.iter().map(|s| s / n.max(1) as f64).collect()
    };
    let moving = ap
        .sequences
        .iter()
        .filter(|seq| {
            (config.switch_step + 1..seq.steps)
                .any(|t| seq.row(t)[dof..2 * dof].iter().any(|v| v.abs() > MOVING_SPEED))
        })
        .count();
    let (p, a) = (speeds(&ap), speeds(&active));
    Ok(PassiveMotion {
        motions: ap.sequences.len(),
        passive_mean: crate::stats::mean(&p),
        active_mean: crate::stats::mean(&a),
        passive_per_joint: p,
        active_per_joint: a,
        moving_fraction: moving as f64 / ap.sequences.len().max(1) as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(mode: BabblingMode) -> BabblingConfig {
        BabblingConfig { count: 6, mode, seed: 3, ..Default::default() }
    }

    #[test]
    fn active_passive_babbling_turns_torque_off_at_the_switch_step() {
        let set = generate(&small(BabblingMode::ActivePassive)).unwrap();
        let tau = 14..21;
        for seq in &set.sequences {
            assert_eq!(seq.steps, 30);
            assert!((0..5).any(|t| seq.row(t)[tau.clone()].iter().any(|v| v.abs() > 1e-6)));
            for t in 6..30 {
                assert!(seq.row(t)[tau.clone()].iter().all(|v| *v == 0.0), "torque at step {t}");
            }
        }
    }

    #[test]
    fn babbling_stays_inside_the_fixed_scaling_ranges() {
        for mode in [BabblingMode::ActivePassive, BabblingMode::Active] {
            let set = generate(&small(mode)).unwrap();
            for (i, seq) in set.scaled().iter().enumerate() {
                for (k, v) in seq.iter().enumerate() {
                    let ch = &set.scaling.channels[k % 24].name;
                    assert!((0.1 - 1e-9..=0.9 + 1e-9).contains(v), "{mode:?} motion {i} {ch}: {v}");
                }
            }
        }
    }

    /// The fastest 150-motion active babbling of seeds 0-9 under each reading (`literal` seed 3,
    /// 16.3 rad/s; `passive-rich` seed 2, 28.1 rad/s; `examples/joint_model_probe.rs speeds`)
    /// fits the IO activation's (0, 1) under the default velocity bound. With `literal`'s
    /// earlier 12 rad/s, seed 3 gave 1.04 and could not be trained on.
    #[test]
    fn the_fastest_babbling_of_either_reading_fits_the_default_velocity_channel() {
        for (joint_model, seed, peak) in [(JointModel::Literal, 3, 16.2), (JointModel::PassiveRich, 2, 28.0)]
        {
            let config = BabblingConfig {
                count: 150,
                mode: BabblingMode::Active,
                seed,
                joint_model,
                ..BabblingConfig::default()
            };
            let set = generate(&config).unwrap();
            let fastest = set
                .sequences
                .iter()
                .flat_map(|q| (0..q.steps).flat_map(move |t| q.row(t)[7..14].to_vec()))
                .fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(fastest > peak, "{} seed {seed}: peak {fastest} (the case guarded)", joint_model.name());
            for (i, seq) in set.scaled().iter().enumerate() {
                assert!(
                    seq.iter().all(|v| *v > 0.0 && *v < 1.0),
                    "{} motion {i} outside (0, 1)",
                    joint_model.name()
                );
            }
        }
    }

    #[test]
    fn same_seed_gives_bit_identical_babbling_and_motions_do_not_depend_on_count() {
        let a = generate(&small(BabblingMode::ActivePassive)).unwrap();
        let b = generate(&BabblingConfig { count: 2, ..small(BabblingMode::ActivePassive) }).unwrap();
        assert_eq!(a.sequences[..2], b.sequences[..]);
        assert_eq!(a, generate(&small(BabblingMode::ActivePassive)).unwrap());
    }

    #[test]
    fn config_written_to_a_run_folder_reads_back_equal() {
        let dir = tempfile::tempdir().unwrap();
        let run = crate::output::RunDir::create(dir.path().join("run")).unwrap();
        let c = BabblingConfig { count: 2, mode: BabblingMode::Active, seed: 11, ..Default::default() };
        let path = run.write_config(&c).unwrap();
        assert_eq!(crate::config::load::<BabblingConfig>(&path).unwrap(), c);
    }

    #[test]
    fn defaults_are_the_thesis_protocol() {
        let c = BabblingConfig::default();
        assert_eq!(c.duration(), 9.0);
        assert_eq!(c.window_start + c.window_steps as f64 * c.sample_interval, 8.5);
        assert_eq!((c.count, c.switch_step), (150, 5));
    }

    #[test]
    fn pr2_like_babbling_switches_at_step_20_and_stays_in_its_ranges() {
        let set = generate(&BabblingConfig { count: 2, ..BabblingConfig::pr2_like() }).unwrap();
        let tau = 14..21;
        for (seq, scaled) in set.sequences.iter().zip(set.scaled()) {
            assert_eq!(seq.steps, 30);
            assert!((0..20).any(|t| seq.row(t)[tau.clone()].iter().any(|v| v.abs() > 1e-6)));
            assert!((21..30).all(|t| seq.row(t)[tau.clone()].iter().all(|v| *v == 0.0)));
            assert!(scaled.iter().all(|v| (0.1 - 1e-6..=0.9 + 1e-6).contains(v)), "outside [0.1, 0.9]");
        }
    }

    #[test]
    fn zero_motions_are_refused_naming_the_field() {
        let c = BabblingConfig { count: 0, ..Default::default() };
        let err = c.validate("b.toml").unwrap_err();
        assert_eq!(err.field.as_deref(), Some("count"));
    }

    #[test]
    fn window_past_the_motion_is_refused() {
        let c = BabblingConfig { window_steps: 40, ..Default::default() };
        assert_eq!(c.validate("b.toml").unwrap_err().field.as_deref(), Some("window_start"));
    }
}
