//! Prescribed mechanism trajectories for recording demonstrations with the arm passive (thesis
//! §2.3.3, step 1): constant angular velocity (crank), fifth-order polynomial back and forth
//! (door), linear back and forth (drawer, §2.4.2.1).
//!
//! Quintic from s₀ to s₁ over T: `s = s₀ + (s₁ − s₀)(10σ³ − 15σ⁴ + 6σ⁵)`, σ = t/T (zero velocity
//! and acceleration at both ends); the next half-cycle returns to s₀. Linear: constant speed
//! `(s₁ − s₀)/T` each way.

use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};

/// A prescribed trajectory s(t) of the mechanism coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Trajectory {
    /// `s = start + velocity · t` (crank).
    ConstantVelocity {
        /// s at t = 0 (rad).
        start: f64,
        /// ṡ (rad/s).
        velocity: f64,
    },
    /// Quintic from `from` to `to` in `half_period`, then back, repeated (door).
    QuinticBackAndForth {
        /// Start (rad or m).
        from: f64,
        /// Turning point (rad or m).
        to: f64,
        /// Duration of one way (s).
        half_period: f64,
    },
    /// Constant speed from `from` to `to` in `half_period`, then back, repeated (drawer).
    LinearBackAndForth {
        /// Start (rad or m).
        from: f64,
        /// Turning point (rad or m).
        to: f64,
        /// Duration of one way (s).
        half_period: f64,
    },
}

impl Trajectory {
    /// Checks the durations.
    pub fn check(&self) -> Result<()> {
        match self {
            Self::ConstantVelocity { start, velocity } if start.is_finite() && velocity.is_finite() => Ok(()),
            Self::QuinticBackAndForth { half_period, .. } | Self::LinearBackAndForth { half_period, .. }
                if *half_period > 0.0 =>
            {
                Ok(())
            }
            Self::ConstantVelocity { velocity, .. } => Err(SimError::Param {
                field: "drive.velocity".into(),
                value: *velocity,
                reason: "must be finite".into(),
            }),
            Self::QuinticBackAndForth { half_period, .. } | Self::LinearBackAndForth { half_period, .. } => {
                Err(SimError::Param {
                    field: "drive.half_period".into(),
                    value: *half_period,
                    reason: "must be > 0".into(),
                })
            }
        }
    }

    /// (s, ṡ) at time t (s).
    pub fn eval(&self, t: f64) -> (f64, f64) {
        match *self {
            Self::ConstantVelocity { start, velocity } => (start + velocity * t, velocity),
            Self::QuinticBackAndForth { from, to, half_period } => {
                back_and_forth(from, to, half_period, t, quintic)
            }
            Self::LinearBackAndForth { from, to, half_period } => {
                back_and_forth(from, to, half_period, t, |x| (x, 1.0))
            }
        }
    }
}

/// Quintic blend and its derivative at σ ∈ [0, 1].
fn quintic(x: f64) -> (f64, f64) {
    let x2 = x * x;
    (x2 * x * (10.0 - 15.0 * x + 6.0 * x2), 30.0 * x2 * (1.0 - 2.0 * x + x2))
}

fn back_and_forth(from: f64, to: f64, half: f64, t: f64, blend: impl Fn(f64) -> (f64, f64)) -> (f64, f64) {
    let cycle = (t / half).max(0.0);
    let k = cycle.floor();
    let x = cycle - k;
    let (b, db) = blend(x);
    let span = to - from;
    if (k as u64).is_multiple_of(2) {
        (from + span * b, span * db / half)
    } else {
        (to - span * b, -span * db / half)
    }
}
