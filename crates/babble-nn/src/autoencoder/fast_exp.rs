//! The autoencoder's element-wise kernels (sigmoid, softplus) on babble's branch-free `exp`.
//!
//! Profiling (`benches/autoencoder_train.rs profile`, perf) showed glibc's `exp` taking 64 % of
//! a full-batch gradient of the Table 3.1 net: one call per unit and image, ~0.35 us each on
//! this machine, against ~0.03 s for all the matrix products of a 768-image forward pass. The
//! `exp` used here is [`crate::mtrnn::math::exp`] (plain arithmetic the compiler vectorises:
//! `e^x = 2^k e^r`, Cody-Waite split of `ln 2`, Taylor series of `e^r` to degree 13; arguments
//! clamped to `[-708, 709]`, so the sigmoid of `|z| > 708` is within 1e-307 of 0 or 1).
//! Relative error against `f64::exp`: below 1e-15 (tested below).

pub use crate::mtrnn::math::exp;

/// The logistic sigmoid `1 / (1 + e^-z)` with [`exp`].
#[inline(always)]
pub fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + exp(-z))
}

/// `sigma` applied in place to every entry.
pub fn sigmoid_in_place(values: &mut [f64]) {
    values.iter_mut().for_each(|x| *x = sigmoid(*x));
}

/// `ln(1 + u)` for `u` in `[0, 1]` (the softplus tail; glibc's `ln_1p` was 2.4x the cost of a
/// whole 768-image forward pass in the loss value). With `s = u / (2 + u)`, or, for
/// `u > sqrt 2 - 1`, `ln 2 + ln((1 + u) / 2)` with `s = (u - 1) / (u + 3)` (so `|s| <= 0.172`),
///
/// ```text
/// ln(1 + u) = 2 atanh(s) = 2 sum_{j=0}^{10} s^{2j+1} / (2j + 1)   (truncation < 1e-17)
/// ```
#[inline(always)]
pub fn ln_1p_unit(u: f64) -> f64 {
    let high = u > std::f64::consts::SQRT_2 - 1.0;
    let s = if high { (u - 1.0) / (u + 3.0) } else { u / (2.0 + u) };
    let s2 = s * s;
    let series = (0..=10).rev().fold(0.0, |acc, j| acc * s2 + 1.0 / (2 * j + 1) as f64);
    2.0 * s * series + if high { std::f64::consts::LN_2 } else { 0.0 }
}

/// `ln(1 + e^z)` without overflow: `max(z, 0) + ln(1 + e^-|z|)`.
#[inline]
pub fn softplus(z: f64) -> f64 {
    z.max(0.0) + ln_1p_unit(exp(-z.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_matches_the_library_to_1e_15_relative() {
        let mut worst: f64 = 0.0;
        for i in 0..=200_000 {
            let x = -708.0 + 1417.0 * i as f64 / 200_000.0;
            let (ours, lib) = (exp(x), x.exp());
            worst = worst.max(((ours - lib) / lib).abs());
        }
        assert!(worst < 1e-15, "worst relative error {worst:e}");
    }

    #[test]
    fn ln_1p_unit_matches_the_library_to_1e_15_relative() {
        let mut worst: f64 = 0.0;
        for i in 0..=100_000 {
            for u in [i as f64 / 100_000.0, 1e-300 * (1.0 + i as f64)] {
                let (ours, lib) = (ln_1p_unit(u), u.ln_1p());
                if lib > 0.0 {
                    worst = worst.max(((ours - lib) / lib).abs());
                }
            }
        }
        assert!(worst < 1e-15, "worst relative error {worst:e}");
        assert_eq!(ln_1p_unit(0.0), 0.0);
    }

    #[test]
    fn exp_is_finite_and_clamped_beyond_its_range() {
        assert_eq!(exp(-1000.0), exp(-708.0));
        assert!(exp(-1000.0) > 0.0 && exp(1000.0).is_finite());
        assert!(exp(f64::NAN).is_nan());
    }

    #[test]
    fn sigmoid_and_softplus_match_their_definitions() {
        for i in 0..=4000 {
            let z = -40.0 + 0.02 * i as f64;
            let s = 1.0 / (1.0 + (-z).exp());
            assert!((sigmoid(z) - s).abs() <= 1e-15 * s.max(1e-300) + 1e-300, "sigmoid({z})");
            let sp = if z > 0.0 { z + (-z).exp().ln_1p() } else { z.exp().ln_1p() };
            assert!((softplus(z) - sp).abs() <= 1e-14 * sp, "softplus({z})");
        }
        assert_eq!(sigmoid(800.0), 1.0);
        assert!(sigmoid(-800.0) < 1e-300);
    }
}
