"""Ensemble statistics against independent computations (numpy/scipy by hand, Monte Carlo coverage)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from railcomfort.study import convergence, describe, p95_interval, paired_difference


def test_describe_matches_the_textbook_formulas():
    rng = np.random.default_rng(3)
    x = rng.lognormal(0.0, 0.4, 30)
    d = describe(list(x))
    n = x.size
    mean = x.sum() / n
    s = math.sqrt(((x - mean) ** 2).sum() / (n - 1))
    assert d["n"] == 30
    assert d["mean"] == pytest.approx(mean, rel=1e-12)
    assert d["std"] == pytest.approx(s, rel=1e-12)
    srt = np.sort(x)
    # type-7 quantile: h = (n-1)p, interpolate between floor and ceil
    for p, key in ((0.5, "p50"), (0.95, "p95")):
        h = (n - 1) * p
        lo = int(math.floor(h))
        q = srt[lo] + (h - lo) * (srt[min(lo + 1, n - 1)] - srt[lo])
        assert d[key] == pytest.approx(q, rel=1e-12)
    t = stats.t.ppf(0.975, n - 1)
    assert d["ci_low"] == pytest.approx(mean - t * s / math.sqrt(n), rel=1e-12)
    assert d["ci_high"] == pytest.approx(mean + t * s / math.sqrt(n), rel=1e-12)
    assert d["max"] == x.max()
    # n = 30 cannot bound P95 from above at 95 % (needs n >= 59): said so, not invented
    assert d["p95_ci_high"] is None and d["p95_ci_low"] is not None


def test_one_and_no_sample():
    one = describe([0.7])
    assert one["mean"] == one["p95"] == one["max"] == 0.7 and one["std"] == 0.0
    assert one["ci_low"] is None and one["ci_high"] is None
    none = describe([None, float("nan")])
    assert none["n"] == 0 and none["mean"] is None


def test_intervals_cover_the_truth_95_percent_of_the_time():
    """Monte Carlo: the mean's t-interval and P95's order-statistic interval each cover >= 95 %."""
    rng = np.random.default_rng(11)
    true_mean, true_p95 = 1.0, stats.norm.ppf(0.95, loc=1.0, scale=0.3)
    hits_mean = hits_p95 = 0
    trials = 800
    for _ in range(trials):
        x = rng.normal(1.0, 0.3, 120)
        d = describe(list(x))
        hits_mean += d["ci_low"] <= true_mean <= d["ci_high"]
        lo, hi = p95_interval(list(x))
        hits_p95 += lo <= true_p95 <= hi
    # binomial standard error at 0.95 over 800 trials is 0.8 %: allow three of them below
    assert hits_mean / trials > 0.925
    assert hits_p95 / trials > 0.925


def test_paired_difference_uses_only_common_seeds():
    treated = {0: 1.2, 1: 1.5, 2: 0.9, 3: None}
    reference = {0: 1.0, 1: 1.1, 2: 0.8, 3: 0.7, 4: 2.0}
    d = paired_difference(treated, reference)
    diffs = np.array([0.2, 0.4, 0.1])
    assert d["n"] == 3
    assert d["mean"] == pytest.approx(diffs.mean())
    half = stats.t.ppf(0.975, 2) * diffs.std(ddof=1) / math.sqrt(3)
    assert d["ci_low"] == pytest.approx(diffs.mean() - half)


def test_convergence_is_the_running_statistics():
    x = [0.5, 0.9, 0.7, 1.1, 0.6]
    c = convergence(x)
    assert c["n"] == [1, 2, 3, 4, 5]
    for k in range(5):
        assert c["mean"][k] == pytest.approx(np.mean(x[: k + 1]))
        assert c["p95"][k] == pytest.approx(np.percentile(x[: k + 1], 95))
    assert c["ci_low"][0] is None and c["ci_low"][4] < c["mean"][4] < c["ci_high"][4]


def test_percentiles_and_p95_ranks_equal_direct_computations_for_every_sample_size():
    """The table's fast path (one sort, ranks cached per n) against numpy.percentile and the
    binomial ranks recomputed by hand, for n = 1 … 70 (with ties and unfinished runs)."""
    rng = np.random.default_rng(5)
    for n in range(1, 71):
        x = list(np.round(rng.lognormal(0.0, 0.5, n), 2)) + [None, float("nan")]
        finite = np.asarray([v for v in x if v is not None and np.isfinite(v)])
        d = describe(x)
        assert d["p50"] == np.percentile(finite, 50) and d["p95"] == np.percentile(finite, 95)  # to the bit
        assert d["mean"] == np.mean(finite) and d["max"] == finite.max()
        cdf = stats.binom.cdf(np.arange(n + 1), n, 0.95)
        lows = [k for k in range(n + 1) if cdf[k] <= 0.025]
        highs = [k for k in range(n + 1) if 1.0 - cdf[k] <= 0.025 and k < n]
        srt = np.sort(finite)
        assert d["p95_ci_low"] == (srt[lows[-1]] if lows else None)
        assert d["p95_ci_high"] == (srt[highs[0]] if highs else None)


def test_the_study_package_does_not_import_scipy_stats():
    """A study's main process imports the study package before it starts its workers: scipy.stats
    would add 0.4-0.8 s to every sweep (the intervals take their quantiles from scipy.special)."""
    import subprocess
    import sys

    code = "import sys, railcomfort.study, railcomfort.solver; print('scipy.stats' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_interval_quantiles_equal_scipy_stats():
    from railcomfort.study.statistics import _quantile_ranks, _t_quantile

    for dof in (1, 2, 5, 9, 29, 99):
        assert _t_quantile(dof) == pytest.approx(stats.t.ppf(0.975, dof), rel=1e-12)
    for n in (10, 30, 59, 100, 200):
        cdf = stats.binom.cdf(np.arange(0, n + 1), n, 0.95)
        low = np.flatnonzero(cdf <= 0.025)
        high = np.flatnonzero(1.0 - cdf <= 0.025)
        expect = (
            int(low[-1]) if low.size else None,
            int(high[0]) if high.size and int(high[0]) < n else None,
        )
        assert _quantile_ranks(n, 0.95) == expect


def test_many_cells_at_once_are_each_cells_statistics_to_the_last_bit():
    """describe_many / paired_differences (the sweep table's: one reduction per length of list)
    give exactly what describe / paired_difference give cell by cell, for lists of every length
    with unfinished (None) and non-finite realisations left out."""
    from railcomfort.study.statistics import describe_many, paired_differences

    rng = np.random.default_rng(7)
    lists = []
    for n in [0, 1, 2, 3, 7, 8, 9, 16, 17, 30, 59, 64, 100] * 3:
        x = list(rng.lognormal(0.0, 0.6, n) * 10.0 ** rng.integers(-3, 3))
        if n > 4:
            x[1] = None
            x[3] = float("nan") if n % 2 else float("inf")
        lists.append(x)
    assert describe_many(lists) == [describe(x) for x in lists]
    pairs = [(dict(enumerate(a)), dict(enumerate(reversed(b)))) for a, b in zip(lists, lists[1:] + lists[:1])]
    assert paired_differences(pairs) == [paired_difference(t, r) for t, r in pairs]
