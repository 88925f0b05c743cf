//! The number types the autoencoder's passes run in ([`Scalar`]: `f64` and `f32`), with their
//! sigmoid and softplus from [`crate::math`].

use crate::math::{exp_f32, ln_1p_unit_f32, sigmoid, softplus};
use crate::matrix::{Real, simd};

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
}
