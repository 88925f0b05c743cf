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

use crate::matrix::{Real, simd};

/// The logistic sigmoid `1 / (1 + e^-z)` with [`exp`].
#[inline(always)]
pub fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + exp(-z))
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
#[inline(always)]
pub fn softplus(z: f64) -> f64 {
    z.max(0.0) + ln_1p_unit(exp(-z.abs()))
}

/// High part of ln 2 in `f32` (low 12 mantissa bits zero, so `k * LN2_HI_F32` is exact).
const LN2_HI_F32: f32 = 0.693_145_75;
/// `ln 2 - LN2_HI_F32`.
const LN2_LO_F32: f32 = 1.428_606_8e-6;
/// `1.5 * 2^23`: adding and subtracting it rounds an `f32` to the nearest integer.
const ROUNDER_F32: f32 = 12_582_912.0;

/// `e^x` in `f32`, branch-free: `2^k e^r` as [`exp`], `e^r` by its Taylor series to degree 7
/// (truncation below 6e-9 for `|r| <= ln(2)/2`, under half an `f32` ulp); arguments clamped to
/// `[-87, 88]` so that `2^k` stays a normal number. Relative error below 3e-7 (tested).
#[inline(always)]
pub fn exp_f32(x: f32) -> f32 {
    let x = x.clamp(-87.0, 88.0);
    let kr = x * std::f32::consts::LOG2_E + ROUNDER_F32;
    let k = kr - ROUNDER_F32;
    let r = (x - k * LN2_HI_F32) - k * LN2_LO_F32;
    let mut p = 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let ki = (kr.to_bits() as i32).wrapping_sub(ROUNDER_F32.to_bits() as i32);
    p * f32::from_bits((ki.wrapping_add(127) as u32) << 23)
}

/// `ln(1 + u)` for `u` in `[0, 1]` in `f32`: [`ln_1p_unit`]'s series to `j = 4` (`s^2 <= 0.0296`,
/// truncation below 3e-9 relative).
#[inline(always)]
pub fn ln_1p_unit_f32(u: f32) -> f32 {
    let high = u > std::f32::consts::SQRT_2 - 1.0;
    let s = if high { (u - 1.0) / (u + 3.0) } else { u / (2.0 + u) };
    let s2 = s * s;
    let series = (0..=4).rev().fold(0.0, |acc, j| acc * s2 + 1.0 / (2 * j + 1) as f32);
    2.0 * s * series + if high { std::f32::consts::LN_2 } else { 0.0 }
}

/// A number type the autoencoder's passes run in: a [`Real`] with its sigmoid and softplus.
pub trait Scalar: Real {
    /// Magnitudes below this are flushed to zero by the backward and R passes, well above the
    /// type's smallest normal number (see `network::flush_subnormal`).
    const FLUSH_BELOW: Self;
    /// `sigma` applied in place to every entry.
    fn sigmoid_in_place(values: &mut [Self]);
    /// `ln(1 + e^z)`.
    fn softplus(z: Self) -> Self;
}

impl Scalar for f64 {
    const FLUSH_BELOW: Self = 1e-150;
    fn sigmoid_in_place(values: &mut [Self]) {
        simd(
            #[inline(always)]
            || values.iter_mut().for_each(|x| *x = sigmoid(*x)),
        );
    }
    #[inline(always)]
    fn softplus(z: Self) -> Self {
        softplus(z)
    }
}

impl Scalar for f32 {
    const FLUSH_BELOW: Self = 1e-30;
    fn sigmoid_in_place(values: &mut [Self]) {
        simd(
            #[inline(always)]
            || values.iter_mut().for_each(|x| *x = 1.0 / (1.0 + exp_f32(-*x))),
        );
    }
    #[inline(always)]
    fn softplus(z: Self) -> Self {
        z.max(0.0) + ln_1p_unit_f32(exp_f32(-z.abs()))
    }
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
    fn f32_exp_and_softplus_match_the_library_to_f32_rounding() {
        let (mut worst_exp, mut worst_sp, mut worst_sig): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for i in 0..=200_000 {
            let x = -87.0 + 175.0 * i as f64 / 200_000.0;
            let xf = x as f32;
            let lib = f64::from(xf).exp();
            worst_exp = worst_exp.max(((f64::from(exp_f32(xf)) - lib) / lib).abs());
            let z = f64::from(xf);
            let sp = if z > 0.0 { z + (-z).exp().ln_1p() } else { z.exp().ln_1p() };
            worst_sp = worst_sp.max(((f64::from(<f32 as Scalar>::softplus(xf)) - sp) / sp).abs());
            let mut v = [xf];
            <f32 as Scalar>::sigmoid_in_place(&mut v);
            let sig = 1.0 / (1.0 + (-z).exp());
            worst_sig = worst_sig.max(((f64::from(v[0]) - sig) / sig).abs());
        }
        assert!(worst_exp < 3e-7, "exp: worst relative error {worst_exp:e}");
        assert!(worst_sp < 1e-6, "softplus: worst relative error {worst_sp:e}");
        assert!(worst_sig < 1e-6, "sigmoid: worst relative error {worst_sig:e}");
        assert!(exp_f32(-1000.0) > 0.0 && exp_f32(1000.0).is_finite());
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
