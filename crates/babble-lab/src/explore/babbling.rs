//! Random and exploratory motor babbling of the planar arm (thesis §2.5.1.2, §2.5.2.2).
//!
//! **Random babbling.** From a random initial pose inside the joint limits (joints 2, 4, 6),
//! the arm follows `targets` random desired angles per joint under PD control (eq. 2.7), each
//! held for an equal share of the motion; 30 samples over 2.07 s (Δt = 69 ms) record the 11
//! channels. The thesis gives only the duration and sample count; the piecewise-constant
//! random targets are chapter 2's scheme (§2.3.2) compressed to 2.07 s (babble's reading).
//!
//! **Exploratory babbling (eq. 2.17).** Every random motion i is replayed with noise on its
//! joint angles (initial pose and desired angles):
//!
//! ```text
//! θ_new = θ_old + (1 − (v̄ − v_i)) / sqrt(2π σ²) · exp(−x² / (2σ²))        (2.17, as printed)
//! ```
//!
//! with σ² = 15, v_i the mean predicted joint-angle variance of sequence i and v̄ its mean
//! over all sequences. **babble's reading** ([`NoiseForm::Gaussian`], the default): the
//! Gaussian factor names the *distribution* of the noise, so the added angle is
//! `a_i · x` with `x ~ N(0, σ²)` in degrees (σ = 3.87°) and the amplitude
//! `a_i = max(0, 1 − (v̄ − v_i))`; the variances are in deg² of the physical joint angle (the
//! network's scaled variance times `(range / 0.8)²`), the units of σ². A sequence predicted
//! worse than average (v_i > v̄) gets more noise, one predicted better gets less and none when
//! v̄ − v_i ≥ 1 deg². Printed literally ([`NoiseForm::Literal`]), the term is a density value
//! in (0, 1/sqrt(2πσ²)] = (0, 0.103] degrees: always positive and far below the PD tracking
//! error, i.e. no exploration; it is kept as an option. Perturbed angles are clamped into the
//! joint limits.
//!
//! **Measured consequence of the deg² reading** (quick fig2.12, seed 0): the S-MTRNN's
//! closed-loop variances are 10²–10⁴ deg², so `a_i` acts as a switch: 0 for the 7 of 15
//! motions below the mean (replayed unchanged) and 18–1013 for the others, whose commanded
//! angles move by 14–81° on average (mostly clamped at the limits). Reading v in the network's
//! scaled units instead would give `a_i ≈ 1` for every motion (uniform N(0, 15 deg²) noise).

use babble_sim::Control;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::planar::{CHANNELS, PlanarConfig, push_planar_row};
use crate::config::ConfigError;
use crate::dataset::{Sequence, SequenceSet};
use crate::error::Result;

/// Parameters of random planar babbling. Defaults: §2.5.2.2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanarBabblingConfig {
    /// Number of motions N_r. Default 15 (§2.5.2.2).
    pub count: usize,
    /// Samples per motion. Default 30 (§2.5.2.2).
    pub steps: usize,
    /// Duration of a motion \[s\]. Default 2.07 (§2.5.2.2).
    pub duration: f64,
    /// Random desired angles per joint. Default 3 (chapter 2's count, §2.3.2; not in §2.5).
    pub targets: usize,
    /// Seed; motion `i` draws from stream `i`.
    pub seed: u64,
    /// Index of the first motion (so that a second random set continues the first's streams).
    pub first_index: u64,
    /// The arm.
    pub planar: PlanarConfig,
}

impl Default for PlanarBabblingConfig {
    fn default() -> Self {
        Self {
            count: 15,
            steps: 30,
            duration: 2.07,
            targets: 3,
            seed: 0,
            first_index: 0,
            planar: PlanarConfig::default(),
        }
    }
}

impl PlanarBabblingConfig {
    /// Refuses empty sets and intervals that are not whole simulator steps.
    pub fn validate(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        self.planar.validate(origin)?;
        for (field, v) in [("count", self.count), ("steps", self.steps), ("targets", self.targets)] {
            if v == 0 {
                return Err(ConfigError::field(origin, field, "must be at least 1, got 0"));
            }
        }
        let per = self.sample_interval() / self.planar.sim.dt;
        if !(per.is_finite() && per >= 1.0 && (per - per.round()).abs() < 1e-6) {
            return Err(ConfigError::field(
                origin,
                "duration",
                format!(
                    "{} s / {} samples is not a whole number of simulator steps",
                    self.duration, self.steps
                ),
            ));
        }
        Ok(())
    }

    /// Sampling interval \[s\] (69 ms by default).
    pub fn sample_interval(&self) -> f64 {
        self.duration / self.steps as f64
    }
}

/// The commanded angles of one motion: initial pose and desired angles (joints 2, 4, 6) \[rad\].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionPlan {
    /// Initial pose, at rest.
    pub start: [f64; 3],
    /// Desired angles, each held for `steps / targets` samples.
    pub targets: Vec<[f64; 3]>,
}

/// The random plan of motion `index`: uniform inside the limits of the moving joints.
pub fn draw_plan(config: &PlanarBabblingConfig, index: u64) -> Result<MotionPlan> {
    let (lo, hi) = config.planar.moving_limits()?;
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    rng.set_stream(index);
    let mut pose = || -> [f64; 3] { std::array::from_fn(|k| rng.random_range(lo[k]..=hi[k])) };
    let start = pose();
    Ok(MotionPlan { start, targets: (0..config.targets).map(|_| pose()).collect() })
}

/// The plans of a random babbling set.
pub fn random_plans(config: &PlanarBabblingConfig) -> Result<Vec<MotionPlan>> {
    (0..config.count as u64).map(|i| draw_plan(config, config.first_index + i)).collect()
}

/// Simulates `plans` (in parallel) and records them as an 11-channel set.
pub fn execute_plans(config: &PlanarBabblingConfig, plans: &[MotionPlan]) -> Result<SequenceSet> {
    config.validate("planar babbling config")?;
    let sequences = plans.par_iter().map(|p| simulate_plan(config, p)).collect::<Result<Vec<_>>>()?;
    Ok(SequenceSet { scaling: config.planar.scaling()?, sequences })
}

/// Random babbling: [`random_plans`] executed.
pub fn random_babbling(config: &PlanarBabblingConfig) -> Result<SequenceSet> {
    execute_plans(config, &random_plans(config)?)
}

/// Runs one plan from rest; records the state after each of the `steps` intervals.
pub fn simulate_plan(config: &PlanarBabblingConfig, plan: &MotionPlan) -> Result<Sequence> {
    let p = &config.planar;
    let mut sim = p.simulator(None)?;
    sim.set_state(&p.full_pose(&plan.start), &[0.0; 7])?;
    let dt = config.sample_interval();
    let per_target = config.steps.div_ceil(plan.targets.len().max(1));
    let mut values = Vec::with_capacity(config.steps * CHANNELS);
    for k in 0..config.steps {
        let target = plan.targets[(k / per_target).min(plan.targets.len() - 1)];
        sim.set_control(Control::Pd { target: p.full_pose(&target), target_velocity: vec![] })?;
        sim.step_for(dt)?;
        push_planar_row(&mut values, &sim.sensors());
    }
    Ok(Sequence { values, steps: config.steps })
}

/// How eq. 2.17's noise term is read (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseForm {
    /// `a_i · x`, `x ~ N(0, σ²)` \[deg\] (babble's reading).
    Gaussian,
    /// `a_i · exp(−x²/2σ²) / sqrt(2πσ²)` \[deg\], `x ~ N(0, σ²)` (as printed).
    Literal,
}

/// Exploratory babbling parameters (eq. 2.17).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExplorationConfig {
    /// σ² of eq. 2.17 \[deg²\]. Default 15.0 (§2.5.1.2).
    pub sigma2: f64,
    /// Reading of the noise term. Default [`NoiseForm::Gaussian`] (module docs).
    pub noise: NoiseForm,
    /// Seed of the noise draws (motion i uses stream i).
    pub seed: u64,
}

impl Default for ExplorationConfig {
    fn default() -> Self {
        Self { sigma2: 15.0, noise: NoiseForm::Gaussian, seed: 0 }
    }
}

/// The amplitude `a_i = max(0, 1 − (v̄ − v_i))` of eq. 2.17 (variances in deg²).
pub fn noise_amplitude(v_mean: f64, v_i: f64) -> f64 {
    (1.0 - (v_mean - v_i)).max(0.0)
}

/// One noise value of eq. 2.17 [deg] for amplitude `a` (module docs).
fn noise_deg(config: &ExplorationConfig, a: f64, rng: &mut ChaCha8Rng) -> f64 {
    let sigma = config.sigma2.max(0.0).sqrt();
    let x = Normal::new(0.0, sigma).map_or(0.0, |n| n.sample(rng));
    match config.noise {
        NoiseForm::Gaussian => a * x,
        NoiseForm::Literal => {
            a * (-x * x / (2.0 * config.sigma2)).exp() / (2.0 * std::f64::consts::PI * config.sigma2).sqrt()
        }
    }
}

/// Perturbs every commanded angle of `plans[i]` by eq. 2.17 with variance `variances[i]`
/// (mean predicted joint-angle variance of sequence i, deg²); angles stay inside `limits`.
pub fn exploratory_plans(
    config: &ExplorationConfig,
    plans: &[MotionPlan],
    variances: &[f64],
    limits: &(Vec<f64>, Vec<f64>),
) -> Vec<MotionPlan> {
    let v_mean = variances.iter().sum::<f64>() / variances.len().max(1) as f64;
    plans
        .iter()
        .zip(variances)
        .enumerate()
        .map(|(i, (plan, &v))| {
            let a = noise_amplitude(v_mean, v);
            let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
            rng.set_stream(i as u64);
            let mut perturb = |q: &[f64; 3]| -> [f64; 3] {
                std::array::from_fn(|k| {
                    (q[k] + noise_deg(config, a, &mut rng).to_radians()).clamp(limits.0[k], limits.1[k])
                })
            };
            MotionPlan {
                start: perturb(&plan.start),
                targets: plan.targets.iter().map(&mut perturb).collect(),
            }
        })
        .collect()
}

/// Mean absolute change of the commanded angles between two plans \[deg\].
pub fn plan_change_deg(a: &MotionPlan, b: &MotionPlan) -> f64 {
    let pairs = std::iter::once((&a.start, &b.start)).chain(a.targets.iter().zip(&b.targets));
    let (sum, n) = pairs.fold((0.0, 0usize), |(s, n), (x, y)| {
        (s + x.iter().zip(y).map(|(p, q)| (p - q).abs()).sum::<f64>(), n + 3)
    });
    (sum / n.max(1) as f64).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> PlanarBabblingConfig {
        PlanarBabblingConfig { count: 4, seed: 5, ..Default::default() }
    }

    #[test]
    fn random_babbling_stays_in_the_plane_and_inside_the_scaling_ranges() {
        let c = small();
        let set = random_babbling(&c).unwrap();
        assert_eq!(set.sequences.len(), 4);
        for (i, seq) in set.scaled().iter().enumerate() {
            assert_eq!(seq.len(), 30 * CHANNELS);
            for (k, v) in seq.iter().enumerate() {
                let ch = &set.scaling.channels[k % CHANNELS].name;
                assert!((0.1 - 1e-9..=0.9 + 1e-9).contains(v), "motion {i} {ch}: {v}");
            }
        }
    }

    #[test]
    fn the_same_seed_gives_bit_identical_babbling() {
        assert_eq!(random_babbling(&small()).unwrap(), random_babbling(&small()).unwrap());
    }

    #[test]
    fn exploratory_noise_grows_with_the_predicted_variance() {
        // eq. 2.17: a_i = 1 - (v_mean - v_i) grows with v_i; mean |noise| follows it.
        let plans: Vec<MotionPlan> = (0..3)
            .map(|_| MotionPlan { start: [1.0, 1.2, 0.0], targets: vec![[1.0, 1.2, 0.0]; 200] })
            .collect();
        let limits = (vec![-10.0; 3], vec![10.0; 3]);
        let variances = [1.0, 3.0, 5.0];
        let new = exploratory_plans(&ExplorationConfig::default(), &plans, &variances, &limits);
        let change: Vec<f64> = new.iter().zip(&plans).map(|(n, o)| plan_change_deg(n, o)).collect();
        assert_eq!(change[0], 0.0, "a = max(0, 1 - 2) = 0");
        // a = 1 - (3 - 3) = 1 and 1 - (3 - 5) = 3; E|x| of N(0, 15) is sqrt(2 * 15 / pi) = 3.09 deg,
        // so the mean changes are about 3.09 and 9.27 deg (601 draws each).
        assert!((change[1] - 3.09).abs() < 0.4, "{change:?}");
        assert!((change[2] / 3.0 - 3.09).abs() < 0.4, "{change:?}");
    }
}
