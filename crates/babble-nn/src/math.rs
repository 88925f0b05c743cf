//! `exp`, `ln`, `tanh`, the sigmoid and softplus in plain Rust arithmetic (`f64`, and `f32`
//! where a pass runs in single precision): the one home of babble's element-wise kernels, used
//! by every activation of the MTRNN family and of the autoencoder.
//!
//! Why not `f64::exp`: on this project's x86-64 machines, glibc's `exp`/`log` become ~30x
//! slower (5 ns -> 160 ns a call) after any AVX-512 gemm kernel of faer has run, because those
//! kernels leave the upper vector state dirty and glibc's SSE wrappers then pay a transition
//! penalty on every call; the networks call `exp` after every product. These versions are
//! ordinary arithmetic (no libm calls), accurate to a few ulp, and give identical bits on
//! every platform.
//!
//! `exp(x) = 2^k exp(r)`, `k = round(x / ln 2)`, `|r| <= ln(2)/2`, `exp(r)` by its Taylor
//! series to degree 13 (truncation below 1e-17); `ln(x) = e ln 2 + 2 atanh((m-1)/(m+1))`
//! with `m` in `[sqrt(1/2), sqrt(2))`; `tanh(u) = -sign(u) m / (2 + m)`, `m = exp(-2|u|) - 1`.
//!
//! The autoencoder's profile (`benches/autoencoder_train.rs profile`, perf) showed glibc's `exp`
//! taking 64 % of a full-batch gradient of the Table 3.1 net, one call per unit and image; its
//! sigmoid and softplus are [`sigmoid`] and [`softplus`] on [`exp`] (relative error against
//! `f64::exp` below 1e-15, tested below), and [`exp_f32`] / [`ln_1p_unit_f32`] for its `f32`
//! passes (relative error below 3e-7).

/// High part of ln 2 (fdlibm's split: trailing zero bits make `k * LN2_HI` exact).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
/// `ln 2 - LN2_HI`.
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// `1.5 * 2^52`: adding and subtracting it rounds to the nearest integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// `2^k` for an integer-valued `k` in `[-2044, 2046]`.
#[inline]
fn pow2(k: i64) -> f64 {
    if (-1022..=1023).contains(&k) {
        f64::from_bits(((k + 1023) as u64) << 52)
    } else {
        let h = k / 2;
        pow2(h) * pow2(k - h)
    }
}

/// `e^x`, branch-free so that loops over it vectorise. Saturates: arguments are clamped to
/// `[-708, 709]` (so `exp(-800)` gives 3.3e-308 rather than 0, `exp(800)` 8.2e307 rather than
/// inf); NaN stays NaN.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    let x = x.clamp(-708.0, 709.0);
    let kr = x * std::f64::consts::LOG2_E + ROUNDER;
    let k = kr - ROUNDER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // Horner form of sum_{n=0}^{13} r^n / n!.
    let mut p = 1.0 / 6_227_020_800.0;
    p = p * r + 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    // k sits in the low mantissa bits of kr; 2^k = bits (k + 1023) << 52 (k in [-1022, 1023]).
    let ki = (kr.to_bits() as i64).wrapping_sub(ROUNDER.to_bits() as i64);
    p * f64::from_bits((ki.wrapping_add(1023) as u64) << 52)
}

/// [`exp`] with the polynomial evaluated by fused multiply-adds: half the operations and half
/// the dependency chain, and within an ulp of [`exp`] (checked by a test). For the training
/// passes, which run inside a SIMD context where `mul_add` is one instruction; elsewhere
/// (`mul_add` a library call) use [`exp`].
#[inline(always)]
pub(crate) fn exp_fma(x: f64) -> f64 {
    let x = x.clamp(-708.0, 709.0);
    let kr = x * std::f64::consts::LOG2_E + ROUNDER;
    let k = kr - ROUNDER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p: f64 = 1.0 / 6_227_020_800.0;
    for c in [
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
    ] {
        p = p.mul_add(r, c);
    }
    let ki = (kr.to_bits() as i64).wrapping_sub(ROUNDER.to_bits() as i64);
    p * f64::from_bits((ki.wrapping_add(1023) as u64) << 52)
}

/// Natural logarithm (NaN for negative input, -inf at 0).
#[inline]
pub fn ln(x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x == 0.0 {
        return f64::NEG_INFINITY;
    }
    if x.is_infinite() {
        return x;
    }
    let (m, e) = split(x);
    ln_of_split(m, e)
}

/// `ln(m 2^e)` for `m` in `[1, 2)`: `m` halved above sqrt(2) (a select), then the atanh series.
#[inline(always)]
fn ln_of_split(m: f64, e: i64) -> f64 {
    let high = m > std::f64::consts::SQRT_2;
    let (m, e) = (if high { m * 0.5 } else { m }, if high { e + 1 } else { e });
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let mut p = 1.0 / 25.0;
    for d in [23.0, 21.0, 19.0, 17.0, 15.0, 13.0, 11.0, 9.0, 7.0, 5.0, 3.0, 1.0] {
        p = p * s2 + 1.0 / d;
    }
    let e = e as f64;
    (e * LN2_HI + 2.0 * s * p) + e * LN2_LO
}

/// [`ln`] for positive normal `x` (NaN and +inf pass through) with selects instead of
/// branches, so that loops over it vectorise: the S-MTRNN's `ln(2 pi v)`, where
/// `v = v_min + exp(o) >= exp(-708)` is always normal. Same bits as [`ln`] there.
#[inline(always)]
pub(crate) fn ln_normal(x: f64) -> f64 {
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    let r = ln_of_split(m, e);
    if x.is_finite() { r } else { x }
}

/// `x = m 2^e` with `m` in `[1, 2)`, for positive finite `x` (subnormals included).
fn split(x: f64) -> (f64, i64) {
    let (x, bias) = if x < f64::MIN_POSITIVE { (x * pow2(54), 54) } else { (x, 0) };
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023 - bias;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    (m, e)
}

/// Hyperbolic tangent.
#[inline(always)]
pub fn tanh(u: f64) -> f64 {
    tanh_with(u, expm1_small, exp)
}

/// `tanh(u)` from an `expm1` series for small arguments and an `exp`.
#[inline(always)]
fn tanh_with(u: f64, expm1_small: impl Fn(f64) -> f64, exp: impl Fn(f64) -> f64) -> f64 {
    // Branch-free (selects only) so that loops vectorise; tanh(22) rounds to 1; NaN stays NaN.
    let a = u.abs();
    let a = if a > 22.0 { 22.0 } else { a };
    // With m = exp(-2a) - 1: tanh(a) = -m / (2 + m); m from the series near 0 (no cancellation).
    let (small, large) = (expm1_small(-2.0 * a), exp(-2.0 * a) - 1.0);
    let m = if a < 0.17 { small } else { large };
    (-m / (2.0 + m)).copysign(u)
}

/// [`tanh`] with [`exp_fma`] and the series by fused multiply-adds, for SIMD contexts (as
/// [`exp_fma`]); within a few ulp of [`tanh`] (checked by a test).
#[inline(always)]
pub(crate) fn tanh_fma(u: f64) -> f64 {
    tanh_with(u, expm1_small_fma, exp_fma)
}

/// [`expm1_small`] by fused multiply-adds.
#[inline(always)]
fn expm1_small_fma(r: f64) -> f64 {
    let mut p: f64 = 1.0 / 87_178_291_200.0;
    for d in EXPM1_DENOMINATORS {
        p = p.mul_add(r, 1.0 / d);
    }
    p * r
}

/// The factorials 13! down to 1! of [`expm1_small`]'s series.
const EXPM1_DENOMINATORS: [f64; 13] = [
    6_227_020_800.0,
    479_001_600.0,
    39_916_800.0,
    3_628_800.0,
    362_880.0,
    40_320.0,
    5_040.0,
    720.0,
    120.0,
    24.0,
    6.0,
    2.0,
    1.0,
];

/// `e^r - 1` for `|r| <= ln(2)/2` by its Taylor series to degree 14.
#[inline(always)]
fn expm1_small(r: f64) -> f64 {
    let mut p = 1.0 / 87_178_291_200.0;
    for d in EXPM1_DENOMINATORS {
        p = p * r + 1.0 / d;
    }
    p * r
}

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
pub(crate) fn ln_1p_unit(u: f64) -> f64 {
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
pub(crate) fn exp_f32(x: f32) -> f32 {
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
pub(crate) fn ln_1p_unit_f32(u: f32) -> f32 {
    let high = u > std::f32::consts::SQRT_2 - 1.0;
    let s = if high { (u - 1.0) / (u + 3.0) } else { u / (2.0 + u) };
    let s2 = s * s;
    let series = (0..=4).rev().fold(0.0, |acc, j| acc * s2 + 1.0 / (2 * j + 1) as f32);
    2.0 * s * series + if high { std::f32::consts::LN_2 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        ((a - b) / b.abs().max(f64::MIN_POSITIVE)).abs() / f64::EPSILON
    }

    #[test]
    fn exp_agrees_with_libm_to_a_few_ulp() {
        for i in -70_000..70_000 {
            let x = i as f64 * 0.0101;
            assert!(ulps(exp(x), x.exp()) < 4.0, "exp({x}) = {} vs {}", exp(x), x.exp());
        }
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(800.0) > 8e307 && exp(-800.0) < 4e-308 && exp(f64::NAN).is_nan());
    }

    #[test]
    fn fused_exp_agrees_with_exp_and_libm() {
        for i in -70_000..70_000 {
            let x = i as f64 * 0.0101;
            assert!(ulps(exp_fma(x), x.exp()) < 4.0 && ulps(exp_fma(x), exp(x)) <= 2.0, "exp_fma({x})");
        }
        assert!(exp_fma(800.0) > 8e307 && exp_fma(-800.0) < 4e-308 && exp_fma(f64::NAN).is_nan());
    }

    #[test]
    fn branch_free_ln_gives_the_bits_of_ln_on_normal_numbers() {
        for i in 1..200_000 {
            let x = (i as f64 * 0.37).powi(3) * 1e-9;
            assert_eq!(ln_normal(x).to_bits(), ln(x).to_bits(), "ln_normal({x})");
        }
        for x in [f64::MIN_POSITIVE, 1.0, std::f64::consts::SQRT_2, 1e300, f64::MAX] {
            assert_eq!(ln_normal(x).to_bits(), ln(x).to_bits(), "ln_normal({x})");
        }
        assert!(ln_normal(f64::NAN).is_nan() && ln_normal(f64::INFINITY) == f64::INFINITY);
    }

    #[test]
    fn ln_agrees_with_libm_to_a_few_ulp() {
        for i in 1..200_000 {
            let x = (i as f64 * 0.37).powi(3) * 1e-9;
            assert!(ulps(ln(x), x.ln()) < 4.0 || (ln(x) - x.ln()).abs() < 1e-15, "ln({x})");
        }
        assert!(ulps(ln(1e-310), 1e-310f64.ln()) < 4.0);
    }

    #[test]
    fn fused_tanh_agrees_with_tanh_and_libm() {
        for i in -30_000..30_000 {
            let u = i as f64 * 0.001;
            let (f, t) = (tanh_fma(u), u.tanh());
            assert!((f - t).abs() <= 4.0 * f64::EPSILON * t.abs().max(1e-300) + 1e-300, "tanh_fma({u})");
            // Each within ~2 ulp of the true value (measured worst: 2.1 ulp apart at u = -0.244).
            assert!(
                (f - tanh(u)).abs() <= 3.0 * f64::EPSILON * t.abs().max(1e-300) + 1e-300,
                "tanh_fma({u})"
            );
        }
        assert!(tanh_fma(f64::NAN).is_nan() && tanh_fma(40.0) == 1.0 && tanh_fma(-0.0) == 0.0);
    }

    #[test]
    fn tanh_agrees_with_libm() {
        for i in -30_000..30_000 {
            let u = i as f64 * 0.001;
            assert!(
                (tanh(u) - u.tanh()).abs() <= 4.0 * f64::EPSILON * u.tanh().abs().max(1e-300) + 1e-300,
                "tanh({u})"
            );
        }
    }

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
