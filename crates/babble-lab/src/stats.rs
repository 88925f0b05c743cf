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
//!
//! For iterations to success, which a failed run reports only as "more than the cap", the
//! survival view: failures are right-censored at the cap, the Kaplan–Meier estimate
//! `S(t) = prod_{t_j <= t} (1 - d_j / n_j)` gives medians, and the log-rank test compares two
//! groups (`Z = sum (O - E) / sqrt(sum V)`, `p = P(chi2_1 > Z^2)`, as `scipy.stats.logrank`);
//! success rates go to Fisher's exact test (as `scipy.stats.fisher_exact`); an accuracy against
//! chance to a label-permutation test and a difference in means to a permutation test, both with
//! a fixed seed; a reduction `1 - mean(a) / mean(b)` gets a percentile-bootstrap interval.
//! Spearman's rank correlation (Pearson's `r` of the tie-averaged ranks, p by Student's t on
//! `n - 2` degrees of freedom) scores an ordering, as `scipy.stats.spearmanr`; the one-way
//! ANOVA F (`scipy.stats.f_oneway`) how much of a component a label explains; a statistic that
//! refits a model on resampled items (a PCA's contribution ratios) gets a percentile-bootstrap
//! interval and p over the items; paired per-image errors go to the one-sided Wilcoxon
//! signed-rank test (`scipy.stats.wilcoxon`, normal approximation).
//! `tools/stats_reference.py` computes the scipy values the tests compare with
//! (`crates/babble-lab/tests/data/stats_reference.json`).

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

/// One subject of a survival sample: the time of its event (iterations to success), or the
/// time it was last seen without one (a failure, right-censored at the cap).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Event or censoring time.
    pub time: f64,
    /// `true` when the event was observed at `time`, `false` when censored there.
    pub event: bool,
}

impl Observation {
    /// Iterations to success of one run: an event at `iterations` when it succeeded, censored
    /// there (the cap) when it did not.
    pub fn capped(iterations: f64, success: bool) -> Self {
        Self { time: iterations, event: success }
    }
}

/// The Kaplan–Meier estimate of a survival function: `S(t) = prod_{t_j <= t} (1 - d_j / n_j)`
/// over the event times `t_j`, with `d_j` events among the `n_j` subjects still at risk
/// (censored subjects leave the risk set after the events at their time).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KaplanMeier {
    /// Distinct event times, ascending.
    pub times: Vec<f64>,
    /// `S` just after each of `times`.
    pub survival: Vec<f64>,
}

impl KaplanMeier {
    /// `S(t)`: 1 before the first event.
    pub fn at(&self, t: f64) -> f64 {
        let k = self.times.partition_point(|&x| x <= t);
        if k == 0 { 1.0 } else { self.survival[k - 1] }
    }

    /// The median time: the first event time at which `S <= 1/2` (lifelines' convention and the
    /// quantile of `scipy.stats.ecdf(...).sf`); `None` when more than half are censored first.
    pub fn median(&self) -> Option<f64> {
        let k = self.survival.iter().position(|&s| s <= 0.5 + 1e-12)?;
        Some(self.times[k])
    }
}

/// The distinct times of `sample` with their event and at-risk counts, ascending:
/// `(t, events at t, subjects with time >= t)`.
fn risk_table(sample: &[Observation]) -> Vec<(f64, usize, usize)> {
    let mut times: Vec<f64> = sample.iter().map(|o| o.time).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let at = |t: f64| {
        let events = sample.iter().filter(|o| o.event && o.time == t).count();
        (t, events, sample.iter().filter(|o| o.time >= t).count())
    };
    times.into_iter().map(at).collect()
}

/// Kaplan–Meier estimate of `sample` ([`KaplanMeier`]).
pub fn kaplan_meier(sample: &[Observation]) -> KaplanMeier {
    let (mut km, mut s) = (KaplanMeier { times: Vec::new(), survival: Vec::new() }, 1.0);
    for (t, d, n) in risk_table(sample) {
        if d > 0 {
            s *= 1.0 - d as f64 / n as f64;
            km.times.push(t);
            km.survival.push(s);
        }
    }
    km
}

/// The result of a two-sample log-rank test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LogRankTest {
    /// `Z = sum_j (O_aj - E_aj) / sqrt(sum_j V_aj)`, negative when the first sample has fewer
    /// events than expected (it survives longer: more iterations to success); `scipy`'s
    /// statistic.
    pub z: f64,
    /// Two-sided p-value: `P(chi2_1 > Z^2)`.
    pub p: f64,
}

/// Two-sided log-rank (Mantel–Cox) test of two censored samples, as `scipy.stats.logrank`:
/// at each event time `t_j` of the pooled sample, with `O_j` events among `N_j` at risk of which
/// `N_aj` in `a`, `E_aj = O_j N_aj / N_j` and `V_aj = E_aj (N_j - O_j) / N_j (N_j - N_aj) / (N_j - 1)`.
/// `None` when a sample is empty or the variance is zero (no event, or one group at risk).
pub fn log_rank(a: &[Observation], b: &[Observation]) -> Option<LogRankTest> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let pooled: Vec<Observation> = a.iter().chain(b).copied().collect();
    let (mut o_minus_e, mut var) = (0.0, 0.0);
    for (t, d, n) in risk_table(&pooled).into_iter().filter(|r| r.1 > 0) {
        let n_a = a.iter().filter(|o| o.time >= t).count() as f64;
        let d_a = a.iter().filter(|o| o.event && o.time == t).count() as f64;
        let (d, n) = (d as f64, n as f64);
        let e = d * n_a / n;
        o_minus_e += d_a - e;
        if n > 1.0 {
            var += e * (n - d) / n * (n - n_a) / (n - 1.0);
        }
    }
    if var <= 0.0 {
        return None;
    }
    let z = o_minus_e / var.sqrt();
    Some(LogRankTest { z, p: regularized_gamma_q(0.5, 0.5 * z * z) })
}

/// The result of Fisher's exact test on a 2x2 table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FisherTest {
    /// The sample odds ratio `a d / (b c)` of `[[a, b], [c, d]]` (infinite when only `b c` is
    /// zero, NaN when both products are).
    pub odds_ratio: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// `ln C(n, k)`.
fn ln_choose(n: u64, k: u64) -> f64 {
    ln_gamma(n as f64 + 1.0) - ln_gamma(k as f64 + 1.0) - ln_gamma((n - k) as f64 + 1.0)
}

/// Fisher's exact test of `[[a, b], [c, d]]` (rows: groups; columns: success, failure),
/// two-sided as `scipy.stats.fisher_exact`: the sum of the hypergeometric probabilities (margins
/// fixed) of every table no more probable than the observed one (relative tolerance 1e-7).
pub fn fisher_exact(table: [[u64; 2]; 2]) -> FisherTest {
    let [[a, b], [c, d]] = table;
    let (ad, bc) = ((a * d) as f64, (b * c) as f64);
    let odds_ratio = if bc > 0.0 {
        ad / bc
    } else if ad > 0.0 {
        f64::INFINITY
    } else {
        f64::NAN
    };
    let (row, other_row, col) = (a + b, c + d, a + c);
    let n = row + other_row;
    if row == 0 || other_row == 0 || col == 0 || col == n {
        return FisherTest { odds_ratio, p: 1.0 };
    }
    let ln_pmf = |x: u64| ln_choose(row, x) + ln_choose(other_row, col - x) - ln_choose(n, col);
    let observed = ln_pmf(a).exp();
    let lo = col.saturating_sub(other_row);
    let p: f64 = (lo..=row.min(col)).map(|x| ln_pmf(x).exp()).filter(|&q| q <= observed * (1.0 + 1e-7)).sum();
    FisherTest { odds_ratio, p: p.min(1.0) }
}

/// Exact McNemar test of paired successes: of the `b + c` pairs on which two methods disagree,
/// `b` favour the first; two-sided binomial test of `b` against `Bin(b + c, 1/2)`
/// (`scipy.stats.binomtest(b, b + c, 0.5).pvalue`), 1 when they never disagree.
pub fn mcnemar_exact(b: u64, c: u64) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    let tail: f64 = (0..=b.min(c)).map(|k| (ln_choose(n, k) - n as f64 * std::f64::consts::LN_2).exp()).sum();
    (2.0 * tail).min(1.0)
}

/// Exact one-sided binomial test of `k` successes in `n` trials against a success probability
/// `p0`: `P(X >= k)` for `X ~ Bin(n, p0)` (`scipy.stats.binomtest(k, n, p0,
/// alternative="greater").pvalue`); 1 when `k` is 0, 0 when `k > n` or `p0 <= 0` (and `k > 0`).
pub fn binomial_test_greater(k: u64, n: u64, p0: f64) -> f64 {
    if n == 0 || k == 0 {
        return 1.0;
    }
    if k > n || p0 <= 0.0 {
        return 0.0;
    }
    if p0 >= 1.0 {
        return 1.0;
    }
    let (lp, lq) = (p0.ln(), (1.0 - p0).ln());
    let tail: f64 = (k..=n).map(|j| (ln_choose(n, j) + j as f64 * lp + (n - j) as f64 * lq).exp()).sum();
    tail.min(1.0)
}

/// The result of a randomised permutation test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PermutationTest {
    /// The statistic on the data as observed.
    pub statistic: f64,
    /// The p-value, `(hits + 1) / (resamples + 1)` (`scipy.stats.permutation_test`'s
    /// randomised one); two-sided tests double the smaller tail, up to 1.
    pub p: f64,
    /// Number of random permutations drawn.
    pub resamples: usize,
}

/// Counts `statistic` at or beyond `observed` (greater, less) over `resamples` draws of `draw`,
/// with `scipy`'s relative tolerance for ties.
fn tail_counts(observed: f64, resamples: usize, mut draw: impl FnMut() -> f64) -> (usize, usize) {
    let gamma = 1e-14 * observed.abs().max(1e-300);
    let (mut ge, mut le) = (0, 0);
    for _ in 0..resamples {
        let s = draw();
        ge += usize::from(s >= observed - gamma);
        le += usize::from(s <= observed + gamma);
    }
    (ge, le)
}

/// Two-sided permutation test of the difference in means `mean(a) - mean(b)`: the pooled
/// values are shuffled `resamples` times by `ChaCha8Rng::seed_from_u64(seed)` and split back
/// into groups of the original sizes (`scipy.stats.permutation_test`,
/// `permutation_type="independent"`). `None` when a sample is empty or `resamples` is 0.
pub fn permutation_test_means(a: &[f64], b: &[f64], resamples: usize, seed: u64) -> Option<PermutationTest> {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    if a.is_empty() || b.is_empty() || resamples == 0 {
        return None;
    }
    let statistic = mean(a) - mean(b);
    let mut pooled: Vec<f64> = a.iter().chain(b).copied().collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (ge, le) = tail_counts(statistic, resamples, || {
        pooled.shuffle(&mut rng);
        let (x, y) = pooled.split_at(a.len());
        mean(x) - mean(y)
    });
    let tail = |hits: usize| (hits + 1) as f64 / (resamples + 1) as f64;
    Some(PermutationTest { statistic, p: (2.0 * tail(ge).min(tail(le))).min(1.0), resamples })
}

/// One-sided permutation test that `statistic(labels)` is larger than chance: the labels are
/// shuffled `resamples` times by `ChaCha8Rng::seed_from_u64(seed)` (e.g. a clustering's
/// accuracy against the true classes, the null being that the classes are unrelated to the
/// clusters). `None` when `resamples` is 0.
pub fn label_permutation_test<L: Clone>(
    labels: &[L],
    resamples: usize,
    seed: u64,
    statistic: impl Fn(&[L]) -> f64,
) -> Option<PermutationTest> {
    use rand::SeedableRng;
    use rand::seq::SliceRandom;
    if resamples == 0 {
        return None;
    }
    let observed = statistic(labels);
    let mut shuffled = labels.to_vec();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (ge, _) = tail_counts(observed, resamples, || {
        shuffled.shuffle(&mut rng);
        statistic(&shuffled)
    });
    Some(PermutationTest { statistic: observed, p: (ge + 1) as f64 / (resamples + 1) as f64, resamples })
}

/// A statistic and its bootstrap confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The statistic on the data.
    pub estimate: f64,
    /// Lower end.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

impl Interval {
    /// Whether zero lies outside `[low, high]`.
    pub fn excludes_zero(&self) -> bool {
        self.low > 0.0 || self.high < 0.0
    }
}

/// `1 - mean(a) / mean(b)`: the fraction by which `a`'s mean is below `b`'s.
pub fn reduction(a: &[f64], b: &[f64]) -> f64 {
    1.0 - mean(a) / mean(b)
}

/// The `q` quantile of ascending `sorted` with linear interpolation (numpy's default).
fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    let h = q * (sorted.len() - 1) as f64;
    let (k, frac) = (h.floor() as usize, h - h.floor());
    if k + 1 < sorted.len() { sorted[k] + frac * (sorted[k + 1] - sorted[k]) } else { sorted[k] }
}

/// Percentile bootstrap interval (`confidence`, e.g. 0.95) of a two-sample `statistic`: each
/// sample is resampled with replacement on its own, `resamples` times, by
/// `ChaCha8Rng::seed_from_u64(seed)` (`scipy.stats.bootstrap(method="percentile")`). `None` when
/// a sample is empty or `resamples` is 0.
pub fn bootstrap_two_sample(
    a: &[f64],
    b: &[f64],
    statistic: impl Fn(&[f64], &[f64]) -> f64,
    (resamples, confidence, seed): (usize, f64, u64),
) -> Option<Interval> {
    if a.is_empty() || b.is_empty() || resamples == 0 {
        return None;
    }
    let mut stats = two_sample_draws(a, b, &statistic, resamples, seed);
    stats.sort_by(f64::total_cmp);
    let tail = 0.5 * (1.0 - confidence);
    Some(Interval {
        estimate: statistic(a, b),
        low: quantile_sorted(&stats, tail),
        high: quantile_sorted(&stats, 1.0 - tail),
    })
}

/// `statistic` of `resamples` pairs of resamples of `a` and `b` (each with replacement on its
/// own) by `ChaCha8Rng::seed_from_u64(seed)`.
fn two_sample_draws(
    a: &[f64],
    b: &[f64],
    statistic: impl Fn(&[f64], &[f64]) -> f64,
    resamples: usize,
    seed: u64,
) -> Vec<f64> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut resample =
        |xs: &[f64]| -> Vec<f64> { xs.iter().map(|_| xs[rng.random_range(0..xs.len())]).collect() };
    (0..resamples)
        .map(|_| {
            let (x, y) = (resample(a), resample(b));
            statistic(&x, &y)
        })
        .collect()
}

/// [`bootstrap_two_sample`] with the bootstrap's p of "the statistic is 0"
/// ([`BootstrapTest::p`]; non-finite resampled values left out). `None` as there, or when no
/// resampled value is finite.
pub fn bootstrap_two_sample_test(
    a: &[f64],
    b: &[f64],
    statistic: impl Fn(&[f64], &[f64]) -> f64,
    (resamples, confidence, seed): (usize, f64, u64),
) -> Option<BootstrapTest> {
    if a.is_empty() || b.is_empty() || resamples == 0 {
        return None;
    }
    let draws = two_sample_draws(a, b, &statistic, resamples, seed);
    bootstrap_test(statistic(a, b), draws, confidence)
}

/// The [`BootstrapTest`] of the statistic `estimate` from its resampled values `draws`.
fn bootstrap_test(estimate: f64, draws: Vec<f64>, confidence: f64) -> Option<BootstrapTest> {
    let mut stats: Vec<f64> = draws.into_iter().filter(|s| s.is_finite()).collect();
    if stats.is_empty() {
        return None;
    }
    stats.sort_by(f64::total_cmp);
    let tail = 0.5 * (1.0 - confidence);
    let b = stats.len();
    let below = stats.iter().filter(|&&s| s <= 0.0).count();
    let above = stats.iter().filter(|&&s| s >= 0.0).count();
    Some(BootstrapTest {
        interval: Interval {
            estimate,
            low: quantile_sorted(&stats, tail),
            high: quantile_sorted(&stats, 1.0 - tail),
        },
        p: (2.0 * (below.min(above) + 1) as f64 / (b + 1) as f64).min(1.0),
        resamples: b,
    })
}

/// A percentile-bootstrap interval with the bootstrap's p of "the statistic is 0"
/// ([`bootstrap_items`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BootstrapTest {
    /// The statistic on the data and its percentile interval.
    pub interval: Interval,
    /// `min(1, 2 (min(#{s* <= 0}, #{s* >= 0}) + 1) / (B + 1))` over the `B` finite resampled
    /// values `s*` (never 0, as a permutation test's): below `1 - c` when the percentile
    /// interval of confidence `c` excludes 0 (up to a resample), so p < 0.05 and p < 0.10 are
    /// the 95 % and 90 % intervals excluding 0.
    pub p: f64,
    /// `B`, the resamples whose statistic was finite.
    pub resamples: usize,
}

/// Percentile bootstrap (`confidence`, e.g. 0.95) of a statistic of `n` items resampled together
/// with replacement: `statistic` gets the item indices of one resample (`0..n` for the data),
/// `resamples` times by `ChaCha8Rng::seed_from_u64(seed)` (`scipy.stats.bootstrap(method=
/// "percentile")` of one sample, for a statistic that refits a model on the rows, e.g. a PCA).
/// Non-finite resampled values are left out. `None` when `n` or `resamples` is 0 or no
/// resampled value is finite.
pub fn bootstrap_items(
    n: usize,
    statistic: impl Fn(&[usize]) -> f64,
    (resamples, confidence, seed): (usize, f64, u64),
) -> Option<BootstrapTest> {
    use rand::{RngExt, SeedableRng};
    if n == 0 || resamples == 0 {
        return None;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let draws: Vec<f64> = (0..resamples)
        .map(|_| {
            let idx: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
            statistic(&idx)
        })
        .collect();
    bootstrap_test(statistic(&(0..n).collect::<Vec<_>>()), draws, confidence)
}

/// Two groups' iterations to success, failures censored at the cap, compared the ways a
/// censored measurement allows ([`compare_censored`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CensoredComparison {
    /// `1 - mean(a) / mean(b)` of the times with failures at the cap: the reduction of the
    /// restricted mean survival time (the area under the Kaplan–Meier curve up to the cap, which
    /// equals the mean of the capped times when every censoring is at the cap).
    pub reduction: f64,
    /// 95 % percentile-bootstrap interval of `reduction` (2000 resamples, fixed seed).
    pub ci: Option<Interval>,
    /// Kaplan–Meier medians of `a` and `b` (`None`: more than half never succeeded).
    pub medians: (Option<f64>, Option<f64>),
    /// Log-rank test of `a` against `b` (`None` without an event or a comparison).
    pub log_rank: Option<LogRankTest>,
    /// The smaller group size.
    pub n: usize,
}

impl CensoredComparison {
    /// The log-rank p, NaN without a test.
    pub fn p(&self) -> f64 {
        self.log_rank.map_or(f64::NAN, |t| t.p)
    }
}

/// Seed of the bootstrap intervals of [`compare_censored`] (any fixed value: the interval is
/// the same on every run).
pub const BOOTSTRAP_SEED: u64 = 20;
/// Resamples of the bootstrap intervals of [`compare_censored`].
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// Compares `a` with `b` (e.g. ap150 with direct learning): reduction of the capped mean with
/// its bootstrap interval, Kaplan–Meier medians and the log-rank test.
pub fn compare_censored(a: &[Observation], b: &[Observation]) -> CensoredComparison {
    let times = |s: &[Observation]| s.iter().map(|o| o.time).collect::<Vec<f64>>();
    let (ta, tb) = (times(a), times(b));
    CensoredComparison {
        reduction: reduction(&ta, &tb),
        ci: bootstrap_two_sample(&ta, &tb, reduction, (BOOTSTRAP_RESAMPLES, 0.95, BOOTSTRAP_SEED)),
        medians: (kaplan_meier(a).median(), kaplan_meier(b).median()),
        log_rank: log_rank(a, b),
        n: a.len().min(b.len()),
    }
}

/// A success-rate comparison: the rates of `a` and `b`, their difference and Fisher's test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RateComparison {
    /// Success rate of `a` and of `b`.
    pub rates: (f64, f64),
    /// `rates.0 - rates.1`.
    pub difference: f64,
    /// Fisher's exact test of the 2x2 table (group x success).
    pub fisher: FisherTest,
    /// The smaller group size.
    pub n: usize,
}

/// The `n` runs behind a success `rate` as outcomes (`round(rate n)` successes first), for
/// [`compare_rates`] on a summary that keeps only rates and counts.
pub fn outcomes_from_rate(rate: f64, n: usize) -> Vec<bool> {
    let k = (rate * n as f64).round() as usize;
    (0..n).map(|i| i < k).collect()
}

/// Compares the successes of `a` with those of `b` ([`RateComparison`]).
pub fn compare_rates(a: &[bool], b: &[bool]) -> RateComparison {
    let count = |s: &[bool]| s.iter().filter(|&&x| x).count() as u64;
    let rate = |s: &[bool]| count(s) as f64 / s.len() as f64;
    let (na, nb) = (a.len() as u64, b.len() as u64);
    RateComparison {
        rates: (rate(a), rate(b)),
        difference: rate(a) - rate(b),
        fisher: fisher_exact([[count(a), na - count(a)], [count(b), nb - count(b)]]),
        n: a.len().min(b.len()),
    }
}

/// Ranks of `xs` from 1, ties sharing their mean rank (`scipy.stats.rankdata`, "average").
pub fn average_ranks(xs: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&a, &b| xs[a].total_cmp(&xs[b]));
    let mut ranks = vec![0.0; xs.len()];
    let mut i = 0;
    while i < order.len() {
        let j = (i..order.len()).find(|&j| xs[order[j]] != xs[order[i]]).unwrap_or(order.len());
        let mean_rank = (i + j + 1) as f64 / 2.0;
        order[i..j].iter().for_each(|&k| ranks[k] = mean_rank);
        i = j;
    }
    ranks
}

/// Pearson's correlation `r = Σ (x − x̄)(y − ȳ) / sqrt(Σ (x − x̄)² Σ (y − ȳ)²)`; NaN when the
/// lengths differ, fewer than two pairs, or either sample is constant.
pub fn pearson(x: &[f64], y: &[f64]) -> f64 {
    if x.len() != y.len() || x.len() < 2 {
        return f64::NAN;
    }
    let (mx, my) = (mean(x), mean(y));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    if sxx == 0.0 || syy == 0.0 { f64::NAN } else { (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0) }
}

/// The result of a correlation test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Correlation {
    /// The correlation coefficient.
    pub rho: f64,
    /// Two-sided p-value.
    pub p: f64,
}

/// Spearman's rank correlation, as `scipy.stats.spearmanr`: Pearson's `r` of the
/// [`average_ranks`], with the two-sided p of Student's t,
/// `t = ρ sqrt((n − 2) / (1 − ρ²))` on `n − 2` degrees of freedom. `None` with fewer than three
/// pairs, lengths that differ or a constant sample.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<Correlation> {
    if x.len() != y.len() || x.len() < 3 {
        return None;
    }
    let rho = pearson(&average_ranks(x), &average_ranks(y));
    if rho.is_nan() {
        return None;
    }
    let df = (x.len() - 2) as f64;
    let t = rho * (df / (1.0 - rho * rho).max(0.0)).sqrt();
    Some(Correlation { rho, p: student_two_sided_p(t, df) })
}

/// The result of a one-way analysis of variance ([`one_way_anova`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnovaTest {
    /// `F = (SS_between / (k - 1)) / (SS_within / (N - k))`, infinite when every group is
    /// constant but the groups differ.
    pub f: f64,
    /// `η² = SS_between / SS_total`, the share of the variance the groups explain; for given
    /// group sizes `F = (η² / (k - 1)) / ((1 - η²) / (N - k))` rises with it.
    pub eta_squared: f64,
    /// `k - 1`, for `k` non-empty groups.
    pub df_between: f64,
    /// `N - k`.
    pub df_within: f64,
    /// `P(F_{k-1, N-k} > F) = I_{df_w / (df_w + df_b F)}(df_w / 2, df_b / 2)`.
    pub p: f64,
}

/// One-way ANOVA of `values` grouped by `labels`, as `scipy.stats.f_oneway` on the groups.
/// `None` when the lengths differ, with fewer than two non-empty groups, no within-group degree
/// of freedom, or constant values.
pub fn one_way_anova(values: &[f64], labels: &[usize]) -> Option<AnovaTest> {
    if values.len() != labels.len() {
        return None;
    }
    let classes = labels.iter().max().map_or(0, |m| m + 1);
    let (mut sum, mut count) = (vec![0.0; classes], vec![0.0; classes]);
    for (&x, &l) in values.iter().zip(labels) {
        sum[l] += x;
        count[l] += 1.0;
    }
    let k = count.iter().filter(|&&n| n > 0.0).count() as f64;
    let n = values.len() as f64;
    let grand = mean(values);
    let ss_total: f64 = values.iter().map(|x| (x - grand).powi(2)).sum();
    if k < 2.0 || n - k < 1.0 || ss_total == 0.0 {
        return None;
    }
    let ss_between: f64 =
        sum.iter().zip(&count).filter(|(_, c)| **c > 0.0).map(|(s, c)| c * (s / c - grand).powi(2)).sum();
    let ss_within: f64 = values.iter().zip(labels).map(|(x, &l)| (x - sum[l] / count[l]).powi(2)).sum();
    let (df_between, df_within) = (k - 1.0, n - k);
    let f = if ss_within > 0.0 { (ss_between / df_between) / (ss_within / df_within) } else { f64::INFINITY };
    let p = regularized_incomplete_beta(
        df_within / (df_within + df_between * f),
        0.5 * df_within,
        0.5 * df_between,
    );
    Some(AnovaTest { f, eta_squared: (ss_between / ss_total).clamp(0.0, 1.0), df_between, df_within, p })
}

/// The result of a one-sided Wilcoxon signed-rank test ([`wilcoxon_signed_rank`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SignedRankTest {
    /// `W+`, the rank sum of the positive differences (`scipy`'s statistic, one-sided).
    pub w_plus: f64,
    /// The normal deviate `(W+ - n (n + 1) / 4) / σ` (`scipy`'s `zstatistic`).
    pub z: f64,
    /// One-sided p of "the first sample is larger", `P(Z > z)`.
    pub p: f64,
    /// Pairs with a non-zero difference.
    pub n: usize,
}

/// One-sided Wilcoxon signed-rank test that the paired `x` exceed `y`, in its normal
/// approximation as `scipy.stats.wilcoxon(x, y, alternative="greater", method="approx")`: zero
/// differences dropped (`zero_method="wilcox"`), no continuity correction,
///
/// ```text
/// W+ = Σ_{d_i > 0} rank(|d_i|),   σ² = n (n + 1) (2n + 1) / 24 - Σ_ties (t³ - t) / 48
/// ```
///
/// with ties of `|d|` sharing their mean rank. `None` when the lengths differ or no difference
/// is non-zero.
pub fn wilcoxon_signed_rank(x: &[f64], y: &[f64]) -> Option<SignedRankTest> {
    if x.len() != y.len() {
        return None;
    }
    let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).filter(|&v| v != 0.0).collect();
    if d.is_empty() {
        return None;
    }
    let magnitudes: Vec<f64> = d.iter().map(|v| v.abs()).collect();
    let ranks = average_ranks(&magnitudes);
    let w_plus: f64 = ranks.iter().zip(&d).filter(|(_, v)| **v > 0.0).map(|(r, _)| r).sum();
    let mut sorted = magnitudes;
    sorted.sort_by(f64::total_cmp);
    let mut tie_term = 0.0;
    for run in sorted.chunk_by(|a, b| a == b) {
        let t = run.len() as f64;
        tie_term += t * t * t - t;
    }
    let n = d.len() as f64;
    let sd = (n * (n + 1.0) * (2.0 * n + 1.0) / 24.0 - tie_term / 48.0).sqrt();
    let z = (w_plus - n * (n + 1.0) / 4.0) / sd;
    let p = if z > 0.0 { 0.5 * normal_two_sided_p(z) } else { 1.0 - 0.5 * normal_two_sided_p(-z) };
    Some(SignedRankTest { w_plus, z, p, n: d.len() })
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

    /// `tools/stats_reference.py`'s output (scipy 1.17.1), the reference for the tests below.
    fn reference() -> serde_json::Value {
        serde_json::from_str(include_str!("../tests/data/stats_reference.json")).unwrap()
    }

    fn floats(v: &serde_json::Value) -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    }

    fn observations(v: &serde_json::Value) -> Vec<Observation> {
        let times = floats(&v[0]);
        let events = v[1].as_array().unwrap().iter().map(|e| e.as_bool().unwrap());
        times.into_iter().zip(events).map(|(t, e)| Observation::capped(t, e)).collect()
    }

    #[test]
    fn kaplan_meier_matches_scipy_ecdf() {
        let r = reference();
        for (name, case) in r["kaplan_meier"].as_object().unwrap() {
            let sample = observations(&serde_json::json!([case["times"], case["events"]]));
            let km = kaplan_meier(&sample);
            for (t, s) in floats(&case["jump_times"]).into_iter().zip(floats(&case["survival"])) {
                assert!((km.at(t) - s).abs() < 1e-12, "{name}: S({t}) = {} vs scipy {s}", km.at(t));
            }
            assert_eq!(km.median(), case["median"].as_f64(), "{name}");
        }
        assert_eq!(kaplan_meier(&[]).median(), None);
    }

    #[test]
    fn log_rank_matches_scipy() {
        for (name, case) in reference()["logrank"].as_object().unwrap() {
            let (a, b) = (observations(&case["a"]), observations(&case["b"]));
            let t = log_rank(&a, &b).unwrap();
            assert!(close(t.z, case["z"].as_f64().unwrap(), 1e-10), "{name}: {t:?}");
            assert!(close(t.p, case["p"].as_f64().unwrap(), 1e-9), "{name}: {t:?}");
        }
        let all_censored = [Observation::capped(10.0, false), Observation::capped(10.0, false)];
        assert!(log_rank(&all_censored, &all_censored).is_none(), "no event: no test");
        assert!(log_rank(&[], &all_censored).is_none());
    }

    #[test]
    fn mcnemar_matches_scipy_binomtest() {
        for case in reference()["mcnemar"].as_array().unwrap() {
            let (b, c) = (case["b"].as_u64().unwrap(), case["c"].as_u64().unwrap());
            assert!(close(mcnemar_exact(b, c), case["p"].as_f64().unwrap(), 1e-9), "{case}");
        }
        assert_eq!(mcnemar_exact(0, 0), 1.0);
    }

    #[test]
    fn binomial_test_greater_matches_scipy_binomtest() {
        for case in reference()["binomial_greater"].as_array().unwrap() {
            let (k, n) = (case["k"].as_u64().unwrap(), case["n"].as_u64().unwrap());
            let p = binomial_test_greater(k, n, case["p0"].as_f64().unwrap());
            assert!(close(p, case["p"].as_f64().unwrap(), 1e-9), "{case}: {p}");
        }
        assert_eq!(binomial_test_greater(0, 10, 0.7), 1.0);
        assert_eq!(binomial_test_greater(0, 0, 0.5), 1.0);
        // At p0 = 1/2 the upper tail is half of the two-sided McNemar p (a symmetric law).
        assert!(close(binomial_test_greater(7, 8, 0.5), 0.5 * mcnemar_exact(7, 1), 1e-12));
    }

    #[test]
    fn fisher_exact_matches_scipy() {
        for case in reference()["fisher"].as_array().unwrap() {
            let t = &case["table"];
            let cell = |i: usize, j: usize| t[i][j].as_u64().unwrap();
            let f = fisher_exact([[cell(0, 0), cell(0, 1)], [cell(1, 0), cell(1, 1)]]);
            assert!(close(f.p, case["p"].as_f64().unwrap(), 1e-9), "{t}: {f:?}");
            match &case["odds_ratio"] {
                serde_json::Value::String(s) if s == "nan" => assert!(f.odds_ratio.is_nan(), "{t}"),
                serde_json::Value::String(_) => assert_eq!(f.odds_ratio, f64::INFINITY, "{t}"),
                v => assert!(close(f.odds_ratio, v.as_f64().unwrap(), 1e-12), "{t}: {f:?}"),
            }
        }
    }

    /// Four standard errors of a Monte-Carlo p estimated from `n` draws around the exact `p`.
    fn mc_tolerance(p: f64, n: usize) -> f64 {
        4.0 * (p * (1.0 - p) / n as f64).sqrt() + 1.0 / n as f64
    }

    #[test]
    fn permutation_test_agrees_with_scipy_exact_within_monte_carlo_error() {
        for (name, case) in reference()["permutation"].as_object().unwrap() {
            let (a, b) = (floats(&case["a"]), floats(&case["b"]));
            let t = permutation_test_means(&a, &b, 20_000, 7).unwrap();
            let exact = case["p"].as_f64().unwrap();
            assert!(close(t.statistic, case["statistic"].as_f64().unwrap(), 1e-12), "{name}");
            assert!(
                (t.p - exact).abs() < 2.0 * mc_tolerance(exact, 20_000),
                "{name}: {} vs exact {exact}",
                t.p
            );
            assert_eq!(t, permutation_test_means(&a, &b, 20_000, 7).unwrap(), "same seed, same bits");
        }
        assert!(permutation_test_means(&[], &[1.0], 10, 0).is_none());
    }

    #[test]
    fn label_permutation_agrees_with_exact_enumeration() {
        let r = reference();
        let case = &r["label_permutation"]["clusters"];
        let labels: Vec<u64> =
            case["labels"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
        let clusters: Vec<u64> =
            case["clusters"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
        let accuracy = |l: &[u64]| {
            mean(&l.iter().zip(&clusters).map(|(a, b)| f64::from(u8::from(a == b))).collect::<Vec<_>>())
        };
        let t = label_permutation_test(&labels, 20_000, 3, accuracy).unwrap();
        let exact = case["p_greater"].as_f64().unwrap();
        assert!(close(t.statistic, case["accuracy"].as_f64().unwrap(), 1e-12));
        assert!((t.p - exact).abs() < mc_tolerance(exact, 20_000), "{} vs exact {exact}", t.p);
        assert_eq!(t, label_permutation_test(&labels, 20_000, 3, accuracy).unwrap(), "same seed, same bits");
        assert_ne!(t.p, label_permutation_test(&labels, 20_000, 4, accuracy).unwrap().p, "the seed matters");
    }

    #[test]
    fn item_bootstrap_agrees_with_scipy_percentile_within_monte_carlo_error() {
        let r = reference();
        let case = &r["bootstrap_items"]["mean"];
        let x = floats(&case["x"]);
        let mean_of = |idx: &[usize]| mean(&idx.iter().map(|&i| x[i]).collect::<Vec<_>>());
        let b = bootstrap_items(x.len(), mean_of, (20_000, 0.95, 5)).unwrap();
        assert!(close(b.interval.estimate, case["estimate"].as_f64().unwrap(), 1e-12));
        // The 2.5 % and 97.5 % quantiles of 20,000 draws: Monte-Carlo error ~0.001 here.
        assert!((b.interval.low - case["low"].as_f64().unwrap()).abs() < 0.01, "{b:?}");
        assert!((b.interval.high - case["high"].as_f64().unwrap()).abs() < 0.01, "{b:?}");
        assert_eq!(b.resamples, 20_000);
        assert_eq!(b, bootstrap_items(x.len(), mean_of, (20_000, 0.95, 5)).unwrap(), "same seed, same bits");
        // p against the intervals: the 95 % interval excludes 0 here, p < 0.05; shifted so that
        // 0 lies inside the 90 % interval, p > 0.10.
        assert!(b.interval.low > 0.0 && b.p < 0.05, "{b:?}");
        let shift = b.interval.low + 0.3 * (b.interval.estimate - b.interval.low);
        let shifted =
            bootstrap_items(x.len(), |idx: &[usize]| mean_of(idx) - shift, (20_000, 0.90, 5)).unwrap();
        assert!(shifted.interval.low < 0.0 && shifted.p > 0.10, "{shifted:?}");
        assert!(bootstrap_items(0, mean_of, (10, 0.95, 5)).is_none());
        assert!(bootstrap_items(3, |_: &[usize]| f64::NAN, (10, 0.95, 5)).is_none(), "no finite value");
    }

    #[test]
    fn wilcoxon_signed_rank_matches_scipy() {
        for (name, case) in reference()["wilcoxon"].as_object().unwrap() {
            let r = wilcoxon_signed_rank(&floats(&case["x"]), &floats(&case["y"])).unwrap();
            assert_eq!(r.w_plus, case["statistic"].as_f64().unwrap(), "{name}: {r:?}");
            assert!(close(r.z, case["z"].as_f64().unwrap(), 1e-10), "{name}: {r:?}");
            assert!(close(r.p, case["p"].as_f64().unwrap(), 1e-9), "{name}: {r:?}");
        }
        assert!(wilcoxon_signed_rank(&[1.0, 2.0], &[1.0, 2.0]).is_none(), "no difference");
        assert!(wilcoxon_signed_rank(&[1.0], &[1.0, 2.0]).is_none());
    }

    #[test]
    fn spearman_matches_scipy_spearmanr() {
        for (name, case) in reference()["spearman"].as_object().unwrap() {
            let r = spearman(&floats(&case["x"]), &floats(&case["y"])).unwrap();
            assert!(close(r.rho, case["rho"].as_f64().unwrap(), 1e-12), "{name}: {r:?}");
            assert!(close(r.p, case["p"].as_f64().unwrap(), 1e-9), "{name}: {r:?}");
        }
        assert_eq!(average_ranks(&[3.0, 1.0, 3.0, 2.0]), [3.5, 1.0, 3.5, 2.0]);
        let perfect = spearman(&[1.0, 2.0, 3.0, 4.0], &[0.1, 0.5, 0.7, 2.0]).unwrap();
        assert_eq!((perfect.rho, perfect.p), (1.0, 0.0));
        assert!(spearman(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_none(), "a constant sample");
        assert!(spearman(&[1.0, 2.0], &[1.0, 2.0]).is_none(), "two pairs");
    }

    #[test]
    fn one_way_anova_matches_scipy_f_oneway() {
        for (name, case) in reference()["anova"].as_object().unwrap() {
            let labels: Vec<usize> =
                case["labels"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect();
            let r = one_way_anova(&floats(&case["values"]), &labels).unwrap();
            assert!(close(r.f, case["f"].as_f64().unwrap(), 1e-10), "{name}: {r:?}");
            assert!(close(r.p, case["p"].as_f64().unwrap(), 1e-9), "{name}: {r:?}");
            let (db, dw) = (r.df_between, r.df_within);
            assert!(
                close(r.f, r.eta_squared / db / ((1.0 - r.eta_squared) / dw), 1e-10),
                "{name}: F from η²"
            );
        }
        let separated = one_way_anova(&[1.0, 1.0, 2.0, 2.0], &[0, 0, 1, 1]).unwrap();
        assert_eq!((separated.f, separated.eta_squared, separated.p), (f64::INFINITY, 1.0, 0.0));
        assert!(one_way_anova(&[1.0, 2.0, 3.0], &[0, 0, 0]).is_none(), "one group");
        assert!(one_way_anova(&[1.0, 2.0], &[0, 1]).is_none(), "no within-group freedom");
        assert!(one_way_anova(&[2.0, 2.0, 2.0], &[0, 1, 1]).is_none(), "constant values");
    }

    #[test]
    fn bootstrap_interval_agrees_with_scipy_percentile_within_monte_carlo_error() {
        let r = reference();
        let case = &r["bootstrap"]["reduction"];
        let (a, b) = (floats(&case["a"]), floats(&case["b"]));
        let ci = bootstrap_two_sample(&a, &b, reduction, (20_000, 0.95, 11)).unwrap();
        assert!(close(ci.estimate, case["estimate"].as_f64().unwrap(), 1e-12));
        // The 2.5 % and 97.5 % quantiles of 20,000 draws: Monte-Carlo error ~0.005 here.
        assert!((ci.low - case["low"].as_f64().unwrap()).abs() < 0.02, "{ci:?}");
        assert!((ci.high - case["high"].as_f64().unwrap()).abs() < 0.02, "{ci:?}");
        assert!(ci.excludes_zero());
        assert_eq!(
            ci,
            bootstrap_two_sample(&a, &b, reduction, (20_000, 0.95, 11)).unwrap(),
            "same seed, same bits"
        );
        let t = bootstrap_two_sample_test(&a, &b, reduction, (20_000, 0.95, 11)).unwrap();
        assert_eq!(t.interval, ci, "the same draws");
        assert!(t.p < 0.05 && t.resamples == 20_000, "the 95 % interval excludes 0: {t:?}");
    }
}
