//! Measurement disturbances on the sensor channels (thesis §2.3.4.3, §2.4.3.2): uniform noise on
//! the joint angles (degrees), uniform noise on the end-effector position (mm) and a delay of the
//! end-effector channel by whole samples. Seeded (ChaCha8), so runs repeat exactly.
//!
//! `θ̃ = θ + u`, `u ~ U(−a, a)`, a in degrees ("random noise between 0 to 5°", §2.3.4.3, read as a
//! magnitude up to a, zero-mean); `p̃(t) = p(t − D Δt) + e`, `e ~ U(−b, b)` per axis ("noise of the
//! interval of −25 and 25 mm", §2.4.3.2), D samples of delay (50 in §2.4.3.2; the first D samples
//! repeat the first reading).

use std::collections::VecDeque;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};
use crate::sim::Sensors;

/// Measurement-disturbance parameters; the default is no disturbance.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeasurementNoise {
    /// Joint-angle noise amplitude a (deg). Default 0; 5 in §2.3.4.3, 10 in §2.4.3.2.
    pub joint_angle_deg: f64,
    /// End-effector noise amplitude b per axis (mm). Default 0; 25 in §2.4.3.2.
    pub ee_mm: f64,
    /// End-effector delay D (samples). Default 0; 50 in §2.4.3.2.
    pub ee_delay_samples: usize,
    /// Seed of the noise generator. Default 0.
    pub seed: u64,
}

impl MeasurementNoise {
    /// Checks the amplitudes.
    pub fn check(&self) -> Result<()> {
        for (field, v) in [("noise.joint_angle_deg", self.joint_angle_deg), ("noise.ee_mm", self.ee_mm)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(SimError::Param {
                    field: field.into(),
                    value: v,
                    reason: "must be finite and >= 0".into(),
                });
            }
        }
        Ok(())
    }
}

/// Applies [`MeasurementNoise`] to successive samples.
#[derive(Debug, Clone)]
pub(crate) struct SensorModel {
    noise: MeasurementNoise,
    rng: ChaCha8Rng,
    history: VecDeque<[f64; 3]>,
}

impl SensorModel {
    /// A sensor model with its own seeded generator.
    pub fn new(noise: MeasurementNoise) -> Result<Self> {
        noise.check()?;
        let rng = ChaCha8Rng::seed_from_u64(noise.seed);
        Ok(Self { noise, rng, history: VecDeque::new() })
    }

    /// The measured version of one sample (call once per sample, in order).
    pub fn measure(&mut self, truth: &Sensors) -> Sensors {
        let mut out = truth.clone();
        let a = self.noise.joint_angle_deg.to_radians();
        if a > 0.0 {
            out.q.iter_mut().for_each(|q| *q += self.rng.random_range(-a..=a));
        }
        self.history.push_back(truth.ee);
        while self.history.len() > self.noise.ee_delay_samples + 1 {
            self.history.pop_front();
        }
        out.ee = self.history[0];
        let b = self.noise.ee_mm / 1000.0;
        if b > 0.0 {
            out.ee.iter_mut().for_each(|x| *x += self.rng.random_range(-b..=b));
        }
        out
    }
}
