//! A branch-free `exp` for the sigmoid, the autoencoder's hottest element-wise kernel.
//!
//! Profiling (`benches/autoencoder_train.rs profile`, perf) showed glibc's `exp` taking 64 % of
//! a full-batch gradient of the Table 3.1 net: one call per unit and image, ~0.35 us each on
//! this machine, against ~0.03 s for all the matrix products of a 768-image forward pass. This
//! version is plain arithmetic that the compiler vectorises. With `k = round(x / ln 2)` and
//! `r = x - k ln 2` (Cody-Waite split of `ln 2`, `|r| <= ln 2 / 2`),
//!
//! ```text
//! e^x = 2^k e^r,      e^r = sum_{j=0}^{13} r^j / j!   (truncation < 0.347^14 / 14! < 1e-17)
//! ```
//!
//! and `2^k` is built from its exponent bits. Arguments are clamped to `[-708, 709]`, where
//! `e^x` is a normal number, so the result stays finite and normal (the sigmoid of `|z| > 708`
//! is then within 1e-307 of 0 or 1). Relative error against `f64::exp`: below 1e-15 (tested).

/// `ln 2` split so that `k * LN2_HI` is exact for `|k| < 2^11` (fdlibm's `ln2_hi`, `ln2_lo`).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// `1.5 * 2^52`: adding it rounds a double of magnitude < 2^51 to an integer held in the low
/// mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// Taylor coefficients `1/j!`, `j = 13 .. 0` (Horner order).
const COEFFS: [f64; 14] = [
    1.0 / 6_227_020_800.0,
    1.0 / 479_001_600.0,
    1.0 / 39_916_800.0,
    1.0 / 3_628_800.0,
    1.0 / 362_880.0,
    1.0 / 40_320.0,
    1.0 / 5_040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    0.5,
    1.0,
    1.0,
];

/// `e^x` for `x` clamped to `[-708, 709]` (see the module docs); NaN stays NaN.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let x = x.clamp(-708.0, 709.0);
    let shifted = x * std::f64::consts::LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let poly = COEFFS.iter().fold(0.0, |acc, &c| acc * r + c);
    let k_int = shifted.to_bits().wrapping_sub(ROUND_MAGIC.to_bits()) as i64;
    // |k| <= 1023 on the clamped range (709 / ln 2 = 1022.9), so 2^k is a normal double.
    poly * f64::from_bits(((k_int + 1023) as u64) << 52)
}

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
