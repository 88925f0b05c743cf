//! The one rule that turns every claim's numbers into a [`Verdict`] (issue 20):
//!
//! ```text
//! inconclusive    fewer than 2 runs in a group (nothing to test)
//! reproduced      effect > 0 (the thesis's direction), effect >= the thesis's size, p < alpha
//! partly          effect > 0, and p < 0.10 or the effect's confidence interval excludes 0
//! not reproduced  otherwise
//! ```
//!
//! `alpha` is the thesis's significance level where it states one (p < 0.01 for Figures 2.6
//! and 2.9, p < 0.05 for Figure 2.12) and 0.05 for a qualitative claim, whose size is 0. A
//! difference in the right direction is never enough on its own: it must be significant at
//! 0.10 (or bounded away from 0) to count even as "partly".
//!
//! A claim that two success rates do *not* differ (Figure 3.12's trained and untrained tools,
//! the door sizes of §2.3.4.2) turns the rule around ([`no_difference`]):
//!
//! ```text
//! inconclusive    fewer than 2 runs in a group
//! not reproduced  Fisher's exact test finds a difference (p < 0.05)
//! reproduced      |rate a - rate b| <= 15 points (babble's margin, NO_DIFFERENCE_MARGIN)
//! partly          otherwise: a larger difference that is not significant
//! ```
//!
//! ```
//! use babble_lab::reproduce::{Evidence, Verdict, verdict};
//! let e = Evidence::new(0.45, 0.40, "log-rank", 0.004, 0.01, 5);
//! assert_eq!(verdict(&e), Verdict::Reproduced);
//! ```

use super::Verdict;
use crate::stats::{Interval, RateComparison};

/// p below which an effect in the thesis's direction counts as "partly" reproduced.
pub const PARTLY_P: f64 = 0.10;
/// Significance level of a claim for which the thesis states none.
pub const QUALITATIVE_ALPHA: f64 = 0.05;
/// Fewest runs (seeds, motions) per group with which a claim can be decided.
pub const MIN_PER_GROUP: usize = 2;

/// What a claim's numbers say, in the thesis's terms: the input of [`verdict`].
#[derive(Debug, Clone, PartialEq)]
pub struct Evidence {
    /// The effect, signed so that positive is the thesis's direction (a reduction in
    /// iterations, a gain in accuracy over chance, a success-rate difference).
    pub effect: f64,
    /// The size the thesis states, in `effect`'s unit (0 for a qualitative claim).
    pub size: f64,
    /// The test behind `p` (`log-rank`, `Fisher`, `permutation`, ...).
    pub test: String,
    /// Its p-value; NaN (no test possible, e.g. identical groups) counts as 1.
    pub p: f64,
    /// The significance level needed for "reproduced".
    pub alpha: f64,
    /// A confidence interval of `effect`, when one was computed.
    pub ci: Option<Interval>,
    /// The smallest group size behind the numbers.
    pub n: usize,
}

impl Evidence {
    /// Evidence without a confidence interval.
    pub fn new(effect: f64, size: f64, test: &str, p: f64, alpha: f64, n: usize) -> Self {
        Self { effect, size, test: test.into(), p, alpha, ci: None, n }
    }

    /// The same, with the effect's confidence interval.
    pub fn with_ci(self, ci: Option<Interval>) -> Self {
        Self { ci, ..self }
    }

    /// The p-value, NaN read as 1.
    fn p_or_one(&self) -> f64 {
        if self.p.is_nan() { 1.0 } else { self.p }
    }

    /// What the report prints in the "test" column: `log-rank p = 0.031` (and the CI).
    pub fn summary(&self) -> String {
        let p = if self.p.is_nan() {
            "no test (degenerate samples)".to_string()
        } else {
            format!("p = {}", p_text(self.p))
        };
        let ci = self.ci.map_or(String::new(), |c| format!(", 95 % CI [{:.3}, {:.3}]", c.low, c.high));
        format!("{} {p}{ci}; n = {} per group", self.test, self.n)
    }

    /// The rule text of a claim whose "reproduced" condition on the effect is `condition`
    /// (e.g. `>= 40 % fewer iterations`).
    pub fn rule(&self, condition: &str) -> String {
        format!(
            "reproduced if {condition} and {} p < {}; partly if in the thesis's direction with p < {PARTLY_P}{}; \
             not reproduced otherwise; inconclusive with fewer than {MIN_PER_GROUP} per group",
            self.test,
            self.alpha,
            if self.ci.is_some() { " or a 95 % CI excluding 0" } else { "" }
        )
    }
}

/// `p` with three significant digits (`0.031`, `4.2e-5`).
pub fn p_text(p: f64) -> String {
    if p >= 1e-3 { format!("{p:.3}") } else { format!("{p:.1e}") }
}

/// The verdict of `e` by the module's rule.
pub fn verdict(e: &Evidence) -> Verdict {
    if e.n < MIN_PER_GROUP || e.effect.is_nan() {
        return Verdict::Inconclusive;
    }
    let direction = e.effect > 0.0;
    let p = e.p_or_one();
    if direction && e.effect >= e.size && p < e.alpha {
        Verdict::Reproduced
    } else if direction && (p < PARTLY_P || e.ci.is_some_and(|c| c.low > 0.0)) {
        Verdict::Partly
    } else {
        Verdict::NotReproduced
    }
}

/// Success-rate difference (a share, 0.15 = 15 points) within which a claim of no difference
/// counts as reproduced ([`no_difference`]): babble's equivalence margin, the thesis gives none.
pub const NO_DIFFERENCE_MARGIN: f64 = 0.15;

/// The verdict of a claim that the success rates of two groups do not differ, on their
/// comparison `cmp` ([`crate::stats::compare_rates`]): inconclusive with fewer than
/// [`MIN_PER_GROUP`] runs in a group; not reproduced if Fisher's exact test finds a difference
/// (p < [`QUALITATIVE_ALPHA`]); reproduced if the rates are at most [`NO_DIFFERENCE_MARGIN`]
/// apart; partly otherwise (a larger difference that is not significant). The margin is
/// compared with a 1e-9 tolerance, so 0.65 − 0.5 counts as the 15 points it is.
pub fn no_difference(cmp: &RateComparison) -> Verdict {
    if cmp.n < MIN_PER_GROUP || cmp.difference.is_nan() {
        Verdict::Inconclusive
    } else if cmp.fisher.p < QUALITATIVE_ALPHA {
        Verdict::NotReproduced
    } else if cmp.difference.abs() <= NO_DIFFERENCE_MARGIN + 1e-9 {
        Verdict::Reproduced
    } else {
        Verdict::Partly
    }
}

/// The rule text of [`no_difference`] for groups `a` and `b` (`trained`, `untrained`).
pub fn no_difference_rule(a: &str, b: &str) -> String {
    format!(
        "a claim of no difference: not reproduced if Fisher finds a gap (p < {QUALITATIVE_ALPHA}); reproduced if \
         |{a} - {b}| <= {:.0} points; partly if larger but not significant; inconclusive with fewer than \
         {MIN_PER_GROUP} per group",
        100.0 * NO_DIFFERENCE_MARGIN
    )
}

/// The weakest of `verdicts` (a claim over several conditions holds as far as its weakest
/// part): inconclusive if any is, then not reproduced, partly, reproduced.
pub fn weakest(verdicts: impl IntoIterator<Item = Verdict>) -> Verdict {
    let rank = |v: Verdict| match v {
        Verdict::Inconclusive => 0,
        Verdict::NotReproduced => 1,
        Verdict::Partly => 2,
        Verdict::Reproduced => 3,
    };
    verdicts.into_iter().min_by_key(|&v| rank(v)).unwrap_or(Verdict::Inconclusive)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Figure 2.6's shape: >= 40 % fewer iterations, log-rank at the thesis's p < 0.01.
    fn fig2_6(effect: f64, p: f64, n: usize) -> Evidence {
        Evidence::new(effect, 0.40, "log-rank", p, 0.01, n)
    }

    #[test]
    fn each_of_the_four_answers() {
        assert_eq!(verdict(&fig2_6(0.61, 0.002, 10)), Verdict::Reproduced);
        assert_eq!(verdict(&fig2_6(0.61, 0.04, 10)), Verdict::Partly, "significant at 0.10 only");
        assert_eq!(verdict(&fig2_6(0.20, 0.002, 10)), Verdict::Partly, "significant but smaller");
        assert_eq!(verdict(&fig2_6(0.61, 0.40, 10)), Verdict::NotReproduced);
        assert_eq!(verdict(&fig2_6(-0.30, 0.001, 10)), Verdict::NotReproduced, "the other way");
        assert_eq!(verdict(&fig2_6(0.61, 0.002, 1)), Verdict::Inconclusive, "one seed");
    }

    #[test]
    fn a_difference_in_the_right_direction_alone_is_not_partly() {
        // The old rules said "partly if fewer at all": 38 % fewer at p = 0.30 (a noisy 3-seed
        // run) was "partly"; now it is not reproduced.
        let e = fig2_6(0.38, 0.30, 3);
        assert_eq!(verdict(&e), Verdict::NotReproduced);
        // A CI bounded away from 0 rescues it to "partly", never to "reproduced".
        let ci = Interval { estimate: 0.38, low: 0.05, high: 0.6 };
        assert_eq!(verdict(&e.clone().with_ci(Some(ci))), Verdict::Partly);
        let straddles = Interval { estimate: 0.38, low: -0.1, high: 0.6 };
        assert_eq!(verdict(&e.with_ci(Some(straddles))), Verdict::NotReproduced);
    }

    #[test]
    fn an_untestable_comparison_is_not_reproduced_and_says_so() {
        let e = Evidence::new(0.0, 0.0, "log-rank", f64::NAN, 0.05, 3);
        assert_eq!(verdict(&e), Verdict::NotReproduced);
        assert!(e.summary().contains("no test"), "{}", e.summary());
        assert_eq!(verdict(&Evidence::new(f64::NAN, 0.0, "t", 0.01, 0.05, 3)), Verdict::Inconclusive);
    }

    /// `k` of `n` successes against `m` of `n`, Fisher's p from [`crate::stats::fisher_exact`]
    /// (checked against scipy there): 10/10 vs 5/10 p = 0.033, 9/10 vs 7/10 p = 0.582,
    /// 10/10 vs 7/10 p = 0.211.
    fn rates(k: usize, m: usize, n: usize) -> RateComparison {
        let group = |s: usize| (0..n).map(|i| i < s).collect::<Vec<bool>>();
        crate::stats::compare_rates(&group(k), &group(m))
    }

    #[test]
    fn a_claim_of_no_difference_has_each_of_the_four_answers() {
        assert_eq!(no_difference(&rates(10, 9, 10)), Verdict::Reproduced, "10 points apart");
        assert_eq!(no_difference(&rates(10, 10, 10)), Verdict::Reproduced, "equal");
        assert_eq!(no_difference(&rates(10, 7, 10)), Verdict::Partly, "30 points, p = 0.211");
        assert_eq!(no_difference(&rates(10, 5, 10)), Verdict::NotReproduced, "50 points, p = 0.033");
        assert_eq!(no_difference(&rates(1, 0, 1)), Verdict::Inconclusive, "one run a group");
        // 13 of 20 against 10 of 20: 65 % - 50 % is 15 points, within the margin.
        assert_eq!(no_difference(&rates(13, 10, 20)), Verdict::Reproduced);
        assert!(no_difference_rule("trained", "untrained").contains("|trained - untrained| <= 15 points"));
    }

    #[test]
    fn the_weakest_part_decides() {
        use Verdict::*;
        assert_eq!(weakest([Reproduced, Partly]), Partly);
        assert_eq!(weakest([Reproduced, NotReproduced, Partly]), NotReproduced);
        assert_eq!(weakest([Reproduced, Inconclusive]), Inconclusive);
        assert_eq!(weakest([]), Inconclusive);
    }

    #[test]
    fn summary_and_rule_name_the_test() {
        let e = fig2_6(0.5, 0.031, 5);
        assert_eq!(e.summary(), "log-rank p = 0.031; n = 5 per group");
        assert!(
            e.rule(">= 40 % fewer iterations")
                .starts_with("reproduced if >= 40 % fewer iterations and log-rank p < 0.01")
        );
        assert_eq!(p_text(4.2e-5), "4.2e-5");
    }
}
