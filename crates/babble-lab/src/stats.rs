//! Summary statistics and the two-sample t-test the thesis quotes (§2.3.4.1, §2.5.3:
//! "I confirmed that this difference was significant using t-test").
//!
//! The thesis does not say which t-test; babble uses Welch's (unequal variances), the safer
//! choice when conditions differ in spread as much as Figure 2.6's do:
//!
//! ```text
//! t = (m_a - m_b) / sqrt(s_a^2/n_a + s_b^2/n_b)
//! df = (s_a^2/n_a + s_b^2/n_b)^2 / ((s_a^2/n_a)^2/(n_a-1) + (s_b^2/n_b)^2/(n_b-1))
//! p = I_{df/(df+t^2)}(df/2, 1/2)            (two-sided)
//! ```
//!
//! with `I` the regularised incomplete beta function, evaluated by Lentz's continued fraction.
//!
//! Beside it, for samples whose means a few capped values decide (Figure 2.12's failed seeds
//! count at the iteration cap), the median and the Mann–Whitney U (Wilcoxon rank-sum) test in
//! its normal approximation with tie and continuity corrections, as `scipy.stats.mannwhitneyu`
//! (`method="asymptotic"`) computes it:
//!
//! ```text
//! U_a = R_a - n_a (n_a + 1) / 2,   U = max(U_a, n_a n_b - U_a)
//! s^2 = n_a n_b / 12 ((n + 1) - sum_ties (t^3 - t) / (n (n - 1)))
//! z = (U - n_a n_b / 2 - 1/2) / s,  p = 2 P(Z > z) = 2 Q(1/2, z^2 / 2)    (two-sided, <= 1)
//! ```
//!
//! with `R_a` the rank sum of `a` in the pooled sample (ties get their mean rank) and `Q` the
//! regularised upper incomplete gamma function.

use serde::{Deserialize, Serialize};

/// Mean of `xs` (NaN when empty).
pub fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sample standard deviation (n - 1 in the denominator; 0 for fewer than two values).
pub fn std_dev(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return 0.0;
    }
    let m = mean(xs);
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
}

/// Median of `xs` (mean of the middle two for an even count; NaN when empty).
pub fn median(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let k = v.len() / 2;
    if v.len() % 2 == 1 { v[k] } else { 0.5 * (v[k - 1] + v[k]) }
}

/// The result of a Mann–Whitney U test (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RankSumTest {
    /// U of the first sample (`scipy`'s statistic): the pairs in which it is the larger, ties
    /// counting one half.
    pub u: f64,
    /// The normal deviate, continuity-corrected.
    pub z: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Two-sided Mann–Whitney U test, normal approximation (module docs); `None` when a sample is
/// empty or every value is the same.
pub fn mann_whitney_u(a: &[f64], b: &[f64]) -> Option<RankSumTest> {
    let (na, nb) = (a.len() as f64, b.len() as f64);
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mut pooled: Vec<(f64, bool)> =
        a.iter().map(|&x| (x, true)).chain(b.iter().map(|&x| (x, false))).collect();
    pooled.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut rank_sum_a, mut tie_term, mut i) = (0.0, 0.0, 0);
    while i < pooled.len() {
        let j = (i..pooled.len()).find(|&j| pooled[j].0 != pooled[i].0).unwrap_or(pooled.len());
        let (t, mean_rank) = ((j - i) as f64, (i + j + 1) as f64 / 2.0);
        rank_sum_a += mean_rank * pooled[i..j].iter().filter(|x| x.1).count() as f64;
        tie_term += t * t * t - t;
        i = j;
    }
    let n = na + nb;
    let u = rank_sum_a - na * (na + 1.0) / 2.0;
    let s2 = na * nb / 12.0 * ((n + 1.0) - tie_term / (n * (n - 1.0)));
    if s2 <= 0.0 {
        return None;
    }
    let z = (u.max(na * nb - u) - na * nb / 2.0 - 0.5) / s2.sqrt();
    Some(RankSumTest { u, z, p: normal_two_sided_p(z).min(1.0) })
}

/// `2 P(Z > z)` for a standard normal Z (`2 Q(1/2, z^2/2)`; 1 for z <= 0).
pub fn normal_two_sided_p(z: f64) -> f64 {
    if z <= 0.0 { 1.0 } else { regularized_gamma_q(0.5, 0.5 * z * z) }
}

/// `Q(a, x) = Γ(a, x) / Γ(a)`, the regularised upper incomplete gamma function, for `a > 0`,
/// `x >= 0`: the series of `P = 1 - Q` below `x = a + 1`, Lentz's continued fraction above.
pub fn regularized_gamma_q(a: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    if x <= 0.0 {
        return 1.0;
    }
    let front = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut term, mut sum, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..1000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        return 1.0 - front * sum;
    }
    let mut b = x + 1.0 - a;
    let (mut c, mut d) = (1.0 / TINY, 1.0 / b);
    let mut h = d;
    for i in 1..1000 {
        let an = -f64::from(i) * (f64::from(i) - a);
        b += 2.0;
        d = an * d + b;
        d = if d.abs() < TINY { TINY } else { d };
        c = b + an / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        h *= d * c;
        if (d * c - 1.0).abs() < 1e-16 {
            break;
        }
    }
    front * h
}

/// The result of a two-sample t-test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TTest {
    /// The t statistic (positive when the first sample's mean is larger).
    pub t: f64,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Welch's two-sample t-test; `None` when a sample has fewer than two values or both have
/// zero variance.
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Option<TTest> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let (va, vb) = (std_dev(a).powi(2) / a.len() as f64, std_dev(b).powi(2) / b.len() as f64);
    if va + vb == 0.0 {
        return None;
    }
    let t = (mean(a) - mean(b)) / (va + vb).sqrt();
    let df = (va + vb).powi(2) / (va * va / (a.len() - 1) as f64 + vb * vb / (b.len() - 1) as f64);
    Some(TTest { t, df, p: student_two_sided_p(t, df) })
}

/// Two-sided p-value of Student's t distribution with `df` degrees of freedom.
pub fn student_two_sided_p(t: f64, df: f64) -> f64 {
    regularized_incomplete_beta(df / (df + t * t), 0.5 * df, 0.5)
}

/// `I_x(a, b)`, the regularised incomplete beta function, for `x` in `[0, 1]`.
pub fn regularized_incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    // The continued fraction converges fast for x < (a + 1) / (a + b + 2); use symmetry otherwise.
    if x < (a + 1.0) / (a + b + 2.0) {
        ln_front.exp() * beta_continued_fraction(x, a, b) / a
    } else {
        1.0 - ln_front.exp() * beta_continued_fraction(1.0 - x, b, a) / b
    }
}

/// Lentz's evaluation of the incomplete beta continued fraction.
fn beta_continued_fraction(x: f64, a: f64, b: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut c = 1.0;
    let mut d = 1.0 - (a + b) * x / (a + 1.0);
    d = if d.abs() < TINY { TINY } else { d };
    d = 1.0 / d;
    let mut h = d;
    for m in 1..500 {
        let m = f64::from(m);
        for coefficient in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + coefficient * d;
            d = if d.abs() < TINY { TINY } else { d };
            c = 1.0 + coefficient / c;
            c = if c.abs() < TINY { TINY } else { c };
            d = 1.0 / d;
            h *= d * c;
        }
        if (d * c - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, 9 terms; relative error below 1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 - x) = π / sin(πx).
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let series = G[1..].iter().enumerate().fold(G[0], |acc, (i, g)| acc + g / (x + i as f64 + 1.0));
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + series.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn normal_and_rank_sum_p_values_match_scipy() {
        // scipy 1.17: 2 * scipy.stats.norm.sf(z)
        assert!(close(normal_two_sided_p(1.96), 0.04999579029644087, 1e-10));
        assert!(close(normal_two_sided_p(0.1), 0.920344325445942, 1e-10));
        assert!(close(normal_two_sided_p(4.0), 6.334248366623973e-05, 1e-10));
        // scipy.stats.mannwhitneyu(a, b, alternative="two-sided", method="asymptotic"): Figure
        // 2.12's ten-seed crank iterations, exploratory against random (ties, capped values),
        // and a tie-free pair.
        let ex = [6750.0, 7000.0, 18250.0, 18000.0, 9250.0, 23750.0, 30000.0, 30000.0, 2500.0, 19000.0];
        let ra = [3250.0, 11750.0, 3000.0, 30000.0, 28000.0, 3750.0, 1250.0, 15500.0, 30000.0, 30000.0];
        let r = mann_whitney_u(&ex, &ra).unwrap();
        assert_eq!(r.u, 54.0);
        assert!(close(r.p, 0.7897870595375459, 1e-10), "{r:?}");
        let r = mann_whitney_u(&[1.2, 3.4, 0.5, 7.7, 2.2], &[5.5, 6.1, 8.0, 9.3, 4.4, 7.0]).unwrap();
        assert_eq!(r.u, 4.0);
        assert!(close(r.p, 0.05523425371806383, 1e-10), "{r:?}");
        assert!(mann_whitney_u(&[2.0, 2.0], &[2.0]).is_none() && mann_whitney_u(&[], &[1.0]).is_none());
        assert_eq!((median(&ex), median(&ra), median(&[3.0, 1.0, 2.0])), (18125.0, 13625.0, 2.0));
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn student_p_values_match_scipy() {
        // scipy 1.x: 2 * scipy.stats.t.sf(t, df)
        assert!(close(student_two_sided_p(2.0, 10.0), 0.07338803477074037, 1e-10));
        assert!(close(student_two_sided_p(0.5, 3.5), 0.6468504393225509, 1e-10));
        assert!(close(student_two_sided_p(8.0, 7.3), 7.261973208191443e-05, 1e-9));
    }

    #[test]
    fn welch_test_matches_scipy() {
        // scipy.stats.ttest_ind(a, b, equal_var=False)
        let a = [1200.0, 1500.0, 900.0, 1800.0, 1300.0];
        let b = [3000.0, 2500.0, 4100.0, 3600.0, 2900.0, 3300.0];
        let r = welch_t_test(&a, &b).unwrap();
        assert!(close(r.t, -6.8809320806702186, 1e-12));
        assert!(close(r.p, 0.00010752815710706545, 1e-9));
    }

    #[test]
    fn ln_gamma_matches_factorials() {
        for (n, fact) in [(1.0, 1.0), (5.0, 24.0), (11.0, 3_628_800.0_f64)] {
            assert!(close(ln_gamma(n), fact.ln(), 1e-13) || fact == 1.0 && ln_gamma(n).abs() < 1e-14);
        }
        assert!(close(ln_gamma(0.5), std::f64::consts::PI.sqrt().ln(), 1e-13));
    }

    #[test]
    fn degenerate_samples_give_no_test() {
        assert!(welch_t_test(&[1.0], &[2.0, 3.0]).is_none());
        assert!(welch_t_test(&[1.0, 1.0], &[1.0, 1.0]).is_none());
        assert_eq!(std_dev(&[4.0]), 0.0);
    }
}
