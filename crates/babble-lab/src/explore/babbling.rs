//! Random and exploratory motor babbling of the planar arm (thesis §2.5.1.2, §2.5.2.2).
//!
//! **Random babbling.** From a random initial pose inside the joint limits (joints 2, 4, 6),
//! the arm follows `targets` random desired angles per joint under PD control (eq. 2.7), each
//! held for an equal share of the motion; 30 samples over 2.07 s (Δt = 69 ms) record the 11
//! channels. The thesis gives only the duration and sample count; the piecewise-constant
//! random targets are chapter 2's scheme (§2.3.2) compressed to 2.07 s (babble's reading).
//!
//! **Exploratory babbling (eq. 2.17).** Every random motion i is replayed with noise on its
//! commanded joint angles:
//!
//! ```text
//! θ_new = θ_old + (1 − (v̄ − v_i)) / sqrt(2π σ²) · exp(−x² / (2σ²))        (2.17, as printed)
//! ```
//!
//! with σ² = 15, v_i the mean predicted joint-angle variance of sequence i and v̄ its mean
//! over all sequences. **babble's reading** ([`NoiseForm::Gaussian`], the default; the thesis
//! says only "based on a Gaussian distribution"): the Gaussian factor names the
//! *distribution* of the noise, so the added angle is `a_i · x` with
//! `x ~ N(0, σ²)` in degrees (σ = 3.87°) and the amplitude `a_i = 1 − (v̄ − v_i)`.
//!
//! * **Where the noise goes** (choice): to every commanded angle of the motion's plan, the
//!   initial pose and each desired angle of joints 2, 4, 6, one independent draw per angle
//!   (motion i draws from stream i of the exploration seed); perturbed angles are clamped into
//!   the joint limits. The PD controller then tracks the perturbed plan, so the recorded
//!   angles, velocities, torques and positions all change.
//! * **Units of v** ([`VarianceUnits`], default [`VarianceUnits::Scaled`], choice): the
//!   network's own units (the variance nodes' `v`, eq. 2.12, of the [0.1, 0.9]-scaled joint
//!   angles). There `0 < v ≪ 1`, so `a_i` stays positive and every motion gets noise ("noise
//!   was added to all random motor babbling motions", §2.5.2.2) that grows with its predicted
//!   variance; an amplitude `≤ 0` (a spread `v̄ − v_i ≥ 1`, impossible for variances below 1)
//!   is an error, not clamped. [`VarianceUnits::Relative`] reads the difference relative to
//!   the mean, `a_i = 1 − (v̄ − v_i) / v̄ = v_i / v̄` (scale-free, always positive, mean 1).
//!   [`VarianceUnits::Deg2Clamped`] is babble's earlier reading: variances in deg² of the
//!   physical angle, `a_i = max(0, 1 − (v̄ − v_i))`; with the S-MTRNN's 10²–10⁴ deg² that is a
//!   switch that replays about half the motions unchanged (issue #22), kept as an option.
//! * Printed literally ([`NoiseForm::Literal`]), the noise term is a density value in
//!   (0, a_i/sqrt(2πσ²)] = (0, 0.103 a_i] degrees: always positive and far below the PD
//!   tracking error, i.e. no exploration; it is kept as an option.
//!
//! The control of `fig2_12`'s `uniform` condition is the same noise with `a_i = 1` for every
//! motion ([`uniform_amplitudes`]): the amplitude every motion would get if all were predicted
//! equally well.

use babble_sim::Control;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::planar::{CHANNELS, PlanarConfig, push_planar_row};
use crate::config::ConfigError;
use crate::dataset::{Sequence, SequenceSet};
use crate::error::{Error, Result};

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
        if babble_sim::SampleHold::new(self.sample_interval(), self.planar.sim.dt).is_err() {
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
pub(crate) fn draw_plan(config: &PlanarBabblingConfig, index: u64) -> Result<MotionPlan> {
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
pub(crate) fn simulate_plan(config: &PlanarBabblingConfig, plan: &MotionPlan) -> Result<Sequence> {
    let p = &config.planar;
    let mut sim = p.simulator(None)?;
    sim.set_state(&p.full_pose(&plan.start), &[0.0; 7])?;
    let hold = babble_sim::SampleHold::new(config.sample_interval(), p.sim.dt)?;
    let per_target = config.steps.div_ceil(plan.targets.len().max(1));
    let mut values = Vec::with_capacity(config.steps * CHANNELS);
    for k in 0..config.steps {
        let target = plan.targets[(k / per_target).min(plan.targets.len() - 1)];
        sim.set_control(Control::Pd { target: p.full_pose(&target), target_velocity: vec![] })?;
        hold.advance(&mut sim)?;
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

/// The units of the variances in eq. 2.17's amplitude `1 − (v̄ − v_i)` (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VarianceUnits {
    /// The network's scaled units; `a_i = 1 − (v̄ − v_i)`, an error if `≤ 0` (default, choice).
    Scaled,
    /// Relative to the mean: `a_i = 1 − (v̄ − v_i) / v̄ = v_i / v̄` (scaled units in, choice).
    Relative,
    /// deg² of the physical angle, `a_i = max(0, 1 − (v̄ − v_i))` (babble's earlier reading).
    Deg2Clamped,
}

impl VarianceUnits {
    /// Whether the variances are wanted in deg² (else in the network's scaled units).
    pub fn in_deg2(self) -> bool {
        self == Self::Deg2Clamped
    }
}

/// Exploratory babbling parameters (eq. 2.17).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExplorationConfig {
    /// σ² of eq. 2.17 \[deg²\]. Default 15.0 (§2.5.1.2).
    pub sigma2: f64,
    /// Reading of the noise term. Default [`NoiseForm::Gaussian`] (module docs).
    pub noise: NoiseForm,
    /// Units of the variances in the amplitude. Default [`VarianceUnits::Scaled`] (module docs).
    pub units: VarianceUnits,
    /// Seed of the noise draws (motion i uses stream i).
    pub seed: u64,
}

impl Default for ExplorationConfig {
    fn default() -> Self {
        Self { sigma2: 15.0, noise: NoiseForm::Gaussian, units: VarianceUnits::Scaled, seed: 0 }
    }
}

impl ExplorationConfig {
    /// Refuses a non-positive or non-finite σ².
    pub fn validate(&self, origin: &str) -> std::result::Result<(), ConfigError> {
        if !(self.sigma2.is_finite() && self.sigma2 > 0.0) {
            return Err(ConfigError::field(origin, "sigma2", format!("must be > 0, got {}", self.sigma2)));
        }
        Ok(())
    }
}

/// The amplitude `a_i` of eq. 2.17 for mean variance `v_mean` and variance `v_i` in the units
/// `units` asks for (module docs); an error when the reading gives `a_i ≤ 0` unclamped.
pub fn noise_amplitude(units: VarianceUnits, v_mean: f64, v_i: f64) -> Result<f64> {
    let a = match units {
        VarianceUnits::Scaled => 1.0 - (v_mean - v_i),
        VarianceUnits::Relative => 1.0 - (v_mean - v_i) / v_mean,
        VarianceUnits::Deg2Clamped => return Ok((1.0 - (v_mean - v_i)).max(0.0)),
    };
    if a.is_finite() && a > 0.0 {
        Ok(a)
    } else {
        Err(Error::data(
            "eq. 2.17",
            format!(
                "noise amplitude 1 - (v_mean - v_i) = {a} is not positive (v_mean {v_mean}, v_i {v_i}, \
                 units {units:?}): this reading needs every v_mean - v_i below 1"
            ),
        ))
    }
}

/// The amplitudes `a_i` of eq. 2.17 for the per-sequence mean variances `variances`.
pub fn amplitudes(config: &ExplorationConfig, variances: &[f64]) -> Result<Vec<f64>> {
    let v_mean = variances.iter().sum::<f64>() / variances.len().max(1) as f64;
    variances.iter().map(|&v| noise_amplitude(config.units, v_mean, v)).collect()
}

/// The `uniform` control's amplitudes: `a_i = 1` for each of `count` motions (module docs).
pub fn uniform_amplitudes(count: usize) -> Vec<f64> {
    vec![1.0; count]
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
/// (mean predicted joint-angle variance of sequence i, in the units of `config.units`); angles
/// stay inside `limits`.
pub fn exploratory_plans(
    config: &ExplorationConfig,
    plans: &[MotionPlan],
    variances: &[f64],
    limits: &(Vec<f64>, Vec<f64>),
) -> Result<Vec<MotionPlan>> {
    Ok(noisy_plans(config, plans, &amplitudes(config, variances)?, limits))
}

/// Perturbs every commanded angle of `plans[i]` by `amplitudes[i] · x`, `x ~ N(0, σ²)` \[deg\]
/// (module docs); angles stay inside `limits`.
pub fn noisy_plans(
    config: &ExplorationConfig,
    plans: &[MotionPlan],
    amplitudes: &[f64],
    limits: &(Vec<f64>, Vec<f64>),
) -> Vec<MotionPlan> {
    plans
        .iter()
        .zip(amplitudes)
        .enumerate()
        .map(|(i, (plan, &a))| {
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

/// How many sequences of `new` differ from the sequence of the same index in `old` (any
/// recorded value; the `exploratory_motions_changed` of Figure 2.12's cells).
pub(crate) fn motions_changed(old: &SequenceSet, new: &SequenceSet) -> usize {
    new.sequences.iter().zip(&old.sequences).filter(|(n, o)| n.values != o.values).count()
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

    fn constant_plans(n: usize) -> Vec<MotionPlan> {
        (0..n).map(|_| MotionPlan { start: [1.0, 1.2, 0.0], targets: vec![[1.0, 1.2, 0.0]; 200] }).collect()
    }

    fn changes(new: &[MotionPlan], old: &[MotionPlan]) -> Vec<f64> {
        new.iter().zip(old).map(|(n, o)| plan_change_deg(n, o)).collect()
    }

    #[test]
    fn deg2_clamped_reading_zeroes_the_noise_of_well_predicted_motions() {
        // babble's earlier reading: a_i = max(0, 1 - (v_mean - v_i)) in deg^2.
        let plans = constant_plans(3);
        let limits = (vec![-10.0; 3], vec![10.0; 3]);
        let config = ExplorationConfig { units: VarianceUnits::Deg2Clamped, ..Default::default() };
        let new = exploratory_plans(&config, &plans, &[1.0, 3.0, 5.0], &limits).unwrap();
        let change = changes(&new, &plans);
        assert_eq!(change[0], 0.0, "a = max(0, 1 - 2) = 0");
        // a = 1 - (3 - 3) = 1 and 1 - (3 - 5) = 3; E|x| of N(0, 15) is sqrt(2 * 15 / pi) = 3.09 deg,
        // so the mean changes are about 3.09 and 9.27 deg (601 draws each).
        assert!((change[1] - 3.09).abs() < 0.4, "{change:?}");
        assert!((change[2] / 3.0 - 3.09).abs() < 0.4, "{change:?}");
    }

    #[test]
    fn scaled_reading_gives_every_motion_noise_that_grows_with_its_variance() {
        // Scaled units (default): v_mean = 0.0203, a = 1 - (0.0203 - v_i) = 0.9807, 0.9897, 1.0297.
        let variances = [0.001, 0.01, 0.05];
        let a = amplitudes(&ExplorationConfig::default(), &variances).unwrap();
        let v_mean = 0.061 / 3.0;
        for (ai, vi) in a.iter().zip(variances) {
            assert!((ai - (1.0 - (v_mean - vi))).abs() < 1e-12, "{a:?}");
        }
        assert!(a[0] > 0.0 && a[0] < a[1] && a[1] < a[2], "{a:?}");
        let plans = constant_plans(3);
        let limits = (vec![-10.0; 3], vec![10.0; 3]);
        let new = exploratory_plans(&ExplorationConfig::default(), &plans, &variances, &limits).unwrap();
        // Same streams, amplitudes a_i: the changes are a_i times the same draws' mean |x|.
        let change = changes(&new, &plans);
        assert!(change.iter().all(|c| *c > 1.0), "{change:?}");
        assert!(change[0] < change[1] && change[1] < change[2], "{change:?}");
    }

    #[test]
    fn relative_reading_is_the_variance_over_its_mean() {
        let config = ExplorationConfig { units: VarianceUnits::Relative, ..Default::default() };
        let a = amplitudes(&config, &[1.0, 3.0, 5.0]).unwrap();
        for (got, want) in a.iter().zip([1.0 / 3.0, 1.0, 5.0 / 3.0]) {
            assert!((got - want).abs() < 1e-12, "{a:?}");
        }
    }

    #[test]
    fn scaled_reading_refuses_a_spread_that_would_zero_the_noise() {
        let err = amplitudes(&ExplorationConfig::default(), &[1.0, 3.0, 5.0]).unwrap_err();
        assert!(err.to_string().contains("not positive"), "{err}");
    }

    #[test]
    fn all_15_exploratory_motions_differ_from_their_sources() {
        // "Noise was added to all random motor babbling motions" (§2.5.2.2): N_e = N_r = 15.
        let c = PlanarBabblingConfig { seed: 3, ..Default::default() };
        let plans = random_plans(&c).unwrap();
        let source = execute_plans(&c, &plans).unwrap();
        // Scaled variances spread over two decades, as a trained S-MTRNN predicts them.
        let v: Vec<f64> = (0..15).map(|i| 1e-4 * 10f64.powf(i as f64 / 7.0)).collect();
        let limits = c.planar.moving_limits().unwrap();
        let new_plans = exploratory_plans(&ExplorationConfig::default(), &plans, &v, &limits).unwrap();
        let new = execute_plans(&c, &new_plans).unwrap();
        assert_eq!(motions_changed(&source, &new), 15);
        assert!(changes(&new_plans, &plans).iter().all(|d| *d > 0.1), "{:?}", changes(&new_plans, &plans));
        assert_eq!(motions_changed(&source, &source), 0);
    }
}
