//! Sample-and-hold stepping: a controller (or a recorder) that acts once per sample interval
//! over a simulator of inner step `dt` holds its command for `interval / dt` inner steps. The
//! one place that converts a sample interval into inner steps, and refuses an interval that is
//! not a whole number of them.

use crate::error::{Result, SimError};
use crate::sim::Simulator;

/// Inner steps per sample interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleHold {
    steps: usize,
}

impl SampleHold {
    /// The hold of `sample_interval` (s) over inner steps of `dt` (s): an error naming
    /// `sample_interval` unless it is a positive whole number (within 1e-6) of steps.
    pub fn new(sample_interval: f64, dt: f64) -> Result<Self> {
        let ratio = sample_interval / dt;
        if !(ratio.is_finite() && ratio.round() >= 1.0 && (ratio - ratio.round()).abs() < 1e-6) {
            return Err(SimError::Param {
                field: "sample_interval".into(),
                value: sample_interval,
                reason: format!("must be a positive whole number of {dt} s simulator steps"),
            });
        }
        Ok(Self { steps: ratio.round() as usize })
    }

    /// Inner steps per interval.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Advances `sim` by one sample interval (its control and disturbance held).
    pub fn advance(&self, sim: &mut Simulator) -> Result<()> {
        for _ in 0..self.steps {
            sim.step()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interval_is_a_whole_number_of_steps_or_an_error_naming_it() {
        assert_eq!(SampleHold::new(0.05, 0.001).unwrap().steps(), 50);
        assert_eq!(SampleHold::new(0.001, 0.001).unwrap().steps(), 1);
        for bad in [0.0505, 0.0, -0.05, f64::NAN, f64::INFINITY, 0.0004] {
            let err = SampleHold::new(bad, 0.001).unwrap_err().to_string();
            assert!(err.contains("sample_interval"), "{bad}: {err}");
        }
    }
}
