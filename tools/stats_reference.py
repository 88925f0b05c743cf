#!/usr/bin/env python3
"""Reference values for babble-lab's statistics (pip install scipy numpy).

Writes crates/babble-lab/tests/data/stats_reference.json, which the unit tests of
crates/babble-lab/src/stats.rs read with include_str!:

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install scipy numpy
    /tmp/venv/bin/python tools/stats_reference.py

- `kaplan_meier`: scipy.stats.ecdf on CensoredData (failures right-censored at the cap): the
  survival function's jump times and values, and the median as the first time at which the
  survival function is <= 0.5 (null when it never is);
- `logrank`: scipy.stats.logrank (two-sided), its signed Z statistic and p;
- `fisher`: scipy.stats.fisher_exact on 2x2 tables (two-sided): sample odds ratio and p;
- `mcnemar`: scipy.stats.binomtest(b, b + c, 0.5) (two-sided), the exact McNemar test of
  paired successes (b, c: the discordant pairs);
- `binomial_greater`: scipy.stats.binomtest(k, n, p0, alternative="greater"), the exact test
  of k matches in n against a chance share p0 (Figure 3.7's grasp decisions);
- `permutation`: scipy.stats.permutation_test of the difference in means (two-sided,
  permutation_type="independent"); the samples are small enough that scipy enumerates every
  partition, so its p is exact and babble's randomised p must agree within Monte-Carlo error;
- `label_permutation`: the exact p of a label-permutation test of an accuracy against chance,
  by enumerating every distinct relabelling (itertools), for babble's randomised one;
- `bootstrap`: scipy.stats.bootstrap of 1 - mean(a) / mean(b), percentile method, 95 %,
  200,000 resamples (its Monte-Carlo error is far below the test's tolerance);
- `spearman`: scipy.stats.spearmanr (two-sided, the t approximation), rho and p; one case has
  the ties of Figure 3.5's grasping positions (touch 0..3);
- `anova`: scipy.stats.f_oneway on the groups of `values` by `labels`, F and p;
- `bootstrap_items`: scipy.stats.bootstrap of the mean of one sample, percentile method, 95 %,
  200,000 resamples;
- `wilcoxon`: scipy.stats.wilcoxon(x, y, alternative="greater", method="approx"), W+, its z
  and p (zero differences dropped, no continuity correction).
"""
import itertools
import json
import os

import numpy as np
import scipy
from scipy import stats

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "crates", "babble-lab", "tests", "data", "stats_reference.json")

CAP = 160000.0
# (times, events): events false = censored (a failure counted at the cap).
SURVIVAL = {
    # Figure 2.6-like: direct learning fails 4 of 5 seeds, ap150 fails 1 of 5.
    "fig2_6_like": (
        ([CAP, CAP, 100000.0, CAP, CAP], [False, False, True, False, False]),
        ([40000.0, 60000.0, 62000.0, CAP, 55000.0], [True, True, True, False, True]),
    ),
    # Tied event times across groups, censoring between events.
    "ties": (
        ([3.0, 5.0, 7.0, 10.0, 10.0, 5.0, 2.0], [True, True, True, False, False, True, True]),
        ([1.0, 2.0, 2.0, 4.0, 6.0, 10.0, 5.0, 3.0], [True, True, True, True, True, False, False, True]),
    ),
    # Every seed succeeds in both groups (no censoring).
    "uncensored": (
        ([6750.0, 7000.0, 18250.0, 18000.0, 9250.0, 23750.0, 2500.0, 19000.0], [True] * 8),
        ([3250.0, 11750.0, 3000.0, 28000.0, 3750.0, 1250.0, 15500.0], [True] * 7),
    ),
}

FISHER = [[[1, 4], [5, 0]], [[3, 7], [9, 1]], [[0, 5], [0, 5]], [[10, 0], [0, 10]], [[2, 8], [3, 7]], [[4, 1], [1, 4]]]

MCNEMAR = [(7, 1), (3, 3), (10, 2), (0, 6), (12, 30)]

# (k, n, p0): k matches of n against the chance share p0 (the larger class's share).
BINOMIAL_GREATER = [(9, 12, 0.5), (20, 24, 0.75), (14, 28, 0.5), (30, 40, 0.6), (5, 5, 0.9), (3, 10, 0.2), (40, 56, 32 / 56), (10, 10, 0.5)]

PERMUTATION = {
    "separated": ([1.2, 3.4, 0.5, 7.7, 2.2], [5.5, 6.1, 8.0, 9.3, 4.4, 7.0]),
    "overlapping": ([4.0, 5.5, 3.1, 6.0, 5.0, 4.4], [4.9, 6.2, 5.8, 3.9, 6.6, 5.1, 7.0]),
}

# Accuracy of labels against a fixed assignment (a clustering): the fraction of items whose
# label equals the cluster's label; the null permutes the labels.
LABEL_PERMUTATION = {
    "clusters": ([0, 0, 0, 1, 1, 1, 1, 0, 1, 0], [0, 0, 1, 1, 1, 1, 0, 0, 1, 0]),
}

BOOTSTRAP = {
    "reduction": ([40000.0, 60000.0, 62000.0, 160000.0, 55000.0, 48000.0], [160000.0, 160000.0, 100000.0, 160000.0, 120000.0, 90000.0]),
}

SPEARMAN = {
    # Grasping positions (4 classes of 3, heavy ties) against a PC score.
    "touch_ties": ([0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3], [0.3, -0.2, 0.5, 0.1, 0.9, 0.4, 1.2, 0.2, 0.8, 1.1, 1.5, 0.7]),
    # Ties in both samples, a negative correlation.
    "both_ties": ([1.0, 2.0, 2.0, 3.0, 4.0, 4.0, 5.0, 6.0], [9.0, 7.5, 8.0, 8.0, 6.0, 7.5, 3.0, 4.0]),
    # No ties.
    "no_ties": ([0.5, 1.7, -0.3, 2.2, 0.9, 1.1, -1.4], [0.2, -0.8, 0.4, 0.1, 1.3, -0.5, 0.6]),
}

# (values, labels): a PC score by grasping position (4 groups, unequal sizes) and by grasping
# state (2 groups).
ANOVA = {
    "four_groups": ([0.3, -0.2, 0.5, 0.1, 0.9, 0.4, 1.2, 0.2, 0.8, 1.1, 1.5, 0.7, 1.9], [0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 3]),
    "two_groups": ([0.1, 0.5, -0.3, 0.8, 0.2, 0.4, 0.6, 0.9, 0.3, 1.0, 0.5, 0.7], [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1]),
    "weak_three": ([2.0, -1.0, 0.0, 1.0, -2.0, 0.5, -0.5, 1.5, -1.5], [0, 1, 2, 0, 1, 2, 0, 1, 2]),
}

BOOTSTRAP_ITEMS = {
    "mean": [0.42, 0.13, 0.35, 0.61, 0.08, 0.27, 0.55, 0.31, 0.19, 0.47, 0.38, 0.24],
}

# Paired per-image errors (x, y): the test asks whether x exceeds y.
WILCOXON = {
    "larger": ([0.12, 0.30, 0.25, 0.41, 0.18, 0.22, 0.35, 0.28, 0.19, 0.33], [0.10, 0.31, 0.20, 0.30, 0.18, 0.15, 0.36, 0.20, 0.11, 0.25]),
    # Tied magnitudes and a zero difference.
    "ties": ([3.0, 5.0, 2.0, 4.0, 6.0, 1.0, 7.0, 5.0, 2.0, 8.0, 4.0, 3.0], [1.0, 6.0, 2.0, 2.0, 5.0, 3.0, 5.0, 4.0, 1.0, 6.0, 5.0, 1.0]),
    # Mostly smaller: z < 0, p > 1/2.
    "smaller": ([1.1, 0.4, 0.9, 0.2, 0.7, 0.3, 0.8, 0.5], [1.5, 0.9, 0.8, 0.6, 1.2, 0.35, 1.0, 0.9]),
}


def censored(times, events):
    t = np.asarray(times)
    e = np.asarray(events)
    return stats.CensoredData(uncensored=t[e], right=t[~e])


def km(times, events):
    sf = stats.ecdf(censored(times, events)).sf
    q, p = list(map(float, sf.quantiles)), list(map(float, sf.probabilities))
    below = [t for t, s in zip(q, p) if s <= 0.5 + 1e-12]
    return {"times": times, "events": events, "jump_times": q, "survival": p, "median": below[0] if below else None}


def accuracy(labels, clusters):
    return float(np.mean(np.asarray(labels) == np.asarray(clusters)))


def main():
    out = {"scipy": scipy.__version__, "kaplan_meier": {}, "logrank": {}, "fisher": [], "mcnemar": [], "binomial_greater": [], "permutation": {}, "label_permutation": {}, "bootstrap": {}, "spearman": {}, "anova": {}, "bootstrap_items": {}, "wilcoxon": {}}
    for name, (a, b) in SURVIVAL.items():
        out["kaplan_meier"][name + "_a"] = km(*a)
        out["kaplan_meier"][name + "_b"] = km(*b)
        r = stats.logrank(censored(*a), censored(*b))
        out["logrank"][name] = {"a": a, "b": b, "z": float(r.statistic), "p": float(r.pvalue)}
    for table in FISHER:
        r = stats.fisher_exact(table)
        odds = float(r.statistic)
        # JSON has no NaN or infinity: those odds ratios are written as the strings "nan", "inf".
        out["fisher"].append({"table": table, "odds_ratio": odds if np.isfinite(odds) else str(odds), "p": float(r.pvalue)})
    for b, c in MCNEMAR:
        out["mcnemar"].append({"b": b, "c": c, "p": float(stats.binomtest(b, b + c, 0.5).pvalue)})
    for k, n, p0 in BINOMIAL_GREATER:
        out["binomial_greater"].append({"k": k, "n": n, "p0": p0, "p": float(stats.binomtest(k, n, p0, alternative="greater").pvalue)})
    for name, (a, b) in PERMUTATION.items():
        r = stats.permutation_test((a, b), lambda x, y: np.mean(x) - np.mean(y), permutation_type="independent", n_resamples=np.inf, alternative="two-sided")
        out["permutation"][name] = {"a": a, "b": b, "statistic": float(r.statistic), "p": float(r.pvalue)}
    for name, (labels, clusters) in LABEL_PERMUTATION.items():
        observed = accuracy(labels, clusters)
        perms = set(itertools.permutations(labels))
        hits = sum(accuracy(p, clusters) >= observed - 1e-12 for p in perms)
        out["label_permutation"][name] = {"labels": labels, "clusters": clusters, "accuracy": observed, "p_greater": hits / len(perms)}
    for name, (a, b) in BOOTSTRAP.items():
        r = stats.bootstrap((a, b), lambda x, y, axis=-1: 1.0 - np.mean(x, axis=axis) / np.mean(y, axis=axis), method="percentile", n_resamples=200000, confidence_level=0.95, rng=np.random.default_rng(20))
        out["bootstrap"][name] = {"a": a, "b": b, "estimate": 1.0 - np.mean(a) / np.mean(b), "low": float(r.confidence_interval.low), "high": float(r.confidence_interval.high)}
    for name, (x, y) in SPEARMAN.items():
        r = stats.spearmanr(x, y)
        out["spearman"][name] = {"x": x, "y": y, "rho": float(r.statistic), "p": float(r.pvalue)}
    for name, (values, labels) in ANOVA.items():
        groups = [[v for v, l in zip(values, labels) if l == g] for g in sorted(set(labels))]
        r = stats.f_oneway(*groups)
        out["anova"][name] = {"values": values, "labels": labels, "f": float(r.statistic), "p": float(r.pvalue)}
    for name, x in BOOTSTRAP_ITEMS.items():
        r = stats.bootstrap((x,), np.mean, method="percentile", n_resamples=200000, confidence_level=0.95, rng=np.random.default_rng(21))
        out["bootstrap_items"][name] = {"x": x, "estimate": float(np.mean(x)), "low": float(r.confidence_interval.low), "high": float(r.confidence_interval.high)}
    for name, (x, y) in WILCOXON.items():
        r = stats.wilcoxon(x, y, alternative="greater", method="approx")
        out["wilcoxon"][name] = {"x": x, "y": y, "statistic": float(r.statistic), "z": float(r.zstatistic), "p": float(r.pvalue)}
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
