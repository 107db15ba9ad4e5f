"""Ensemble statistics: what a set of realisations of one study point says, with its uncertainty.

One home for the statistics the sweep table, the paired defect effects and the convergence view
report. Every function takes the plain per-realisation values (one per seed) and returns plain
floats (``None`` where a statistic is not defined for so few samples).

Definitions
-----------
- mean, and the sample standard deviation (``ddof = 1``; 0 for one sample);
- P50 and P95: ``numpy.percentile`` with linear interpolation between order statistics
  (Hyndman & Fan type 7, the numpy and spreadsheet default);
- the 95 % confidence interval of the mean: Student's t, ``mean ± t(0.975, n−1)·s/√n``
  (needs n ≥ 2; the realisations are independent, their values need not be normal for n ≳ 10);
- the 95 % confidence interval of P95: distribution-free, from order statistics: the ranks
  (l, u) around n·0.95 for which the binomial probability that the true P95 lies between
  x₍l₎ and x₍u₎ is at least 0.95 (Hahn & Meeker, Statistical Intervals, §5.2). An end that
  needs a rank outside 1…n is ``None`` (an upper bound needs n ≥ 59);
- the paired difference of two sets of values taken with the same seeds: the statistics of
  the differences, whose interval is much narrower than that of either set.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache

import numpy as np
from scipy import special as _special  # not scipy.stats: importing that takes 0.4-0.8 s

__all__ = [
    "CONFIDENCE",
    "STATISTICS",
    "WORST_LOCATION_STATISTIC",
    "convergence",
    "describe",
    "describe_many",
    "paired_difference",
    "paired_differences",
    "p95_interval",
]

CONFIDENCE = 0.95
"""Confidence level of every interval [-]."""

STATISTICS = ("mean", "std", "p50", "p95", "max", "ci_low", "ci_high", "p95_ci_low", "p95_ci_high")
"""Names :func:`describe` returns besides ``n``; the sweep table's ``<index>_<statistic>`` keys."""

WORST_LOCATION_STATISTIC = "p95"
"""The statistic the worst location per speed is decided on: the value exceeded by one
realisation in twenty, a comfort criterion that a lucky seed cannot hide."""


def _values(values: Sequence[float]) -> np.ndarray:
    a = np.asarray([v for v in values if v is not None], dtype=np.float64)
    return a[np.isfinite(a)]


@cache
def _t_quantile(dof: int) -> float:
    """t(0.975, dof): the Student factor of the 95 % interval of the mean."""
    return float(_special.stdtrit(dof, 0.5 + CONFIDENCE / 2))


@cache
def _quantile_ranks(n: int, q: float) -> tuple[int | None, int | None]:
    """0-based indices into the sorted n values of the interval ends of the q-quantile (or None).

    P(X_(l) > Q) = P(B <= l-1) with B ~ Binomial(n, q): l is the largest rank with
    cdf(l-1) <= tail; P(X_(u) < Q) = 1 - cdf(u-1): u is the smallest rank with
    1 - cdf(u-1) <= tail. Depends on n and q only, so a table of many points computes it once.
    """
    tail = (1.0 - CONFIDENCE) / 2
    cdf = _special.bdtr(np.arange(0, n + 1), n, q)  # the binomial distribution function
    lows = np.flatnonzero(cdf <= tail)  # k = l-1: index k
    highs = np.flatnonzero(1.0 - cdf <= tail)  # k = u-1: index k
    low = int(lows[-1]) if lows.size else None
    high = int(highs[0]) if highs.size and int(highs[0]) < n else None
    return low, high


def _ranks_interval(a: np.ndarray, q: float) -> tuple[float | None, float | None]:
    """:func:`p95_interval` of values already sorted and filtered."""
    if a.size == 0:
        return None, None
    low, high = _quantile_ranks(int(a.size), float(q))
    return (float(a[low]) if low is not None else None, float(a[high]) if high is not None else None)


def _percentile_sorted(a: np.ndarray, p: float) -> float:
    """``numpy.percentile(a, p)`` (linear, type 7) of values already sorted ascending."""
    h = (a.size - 1) * (p / 100.0)
    lo = math.floor(h)
    if lo >= a.size - 1:
        return float(a[-1])
    t, below, above = h - lo, a[lo], a[lo + 1]
    # numpy's lerp: from the nearer end, so that the result is numpy's to the last bit
    return float(below + (above - below) * t if t < 0.5 else above - (above - below) * (1.0 - t))


def p95_interval(values: Sequence[float], q: float = 0.95) -> tuple[float | None, float | None]:
    """Distribution-free two-sided 95 % interval of the q-quantile from order statistics.

    Returns (low, high); an end is ``None`` when no order statistic gives the coverage.
    The ranks are symmetric in probability: each tail has at most (1 − 0.95)/2.
    """
    return _ranks_interval(np.sort(_values(values)), q)


def _location(a: np.ndarray) -> dict[str, float | int | None]:
    """n, mean, std and the t interval of the mean of filtered values."""
    n = int(a.size)
    if n == 0:
        return {"n": 0, "mean": None, "std": None, "ci_low": None, "ci_high": None}
    if n == 1:  # a one-sample table (216 points: 3 900 of these): the value itself, exactly numpy's mean
        return {"n": 1, "mean": float(a[0]), "std": 0.0, "ci_low": None, "ci_high": None}
    # each reduction once (a 30-sample table of the seed study takes 6 800 of them)
    mean, std = float(np.mean(a)), float(np.std(a, ddof=1))
    half = _t_quantile(n - 1) * std / math.sqrt(n)  # the t interval of the mean
    return {"n": n, "mean": mean, "std": std, "ci_low": mean - half, "ci_high": mean + half}


def describe(values: Sequence[float]) -> dict[str, float | int | None]:
    """n, mean, std, p50, p95, max and the 95 % intervals of the mean and of P95.

    ``None`` values (unfinished realisations) and non-finite ones are left out; with no
    value left every statistic is ``None`` and ``n`` is 0.
    """
    a = _values(values)
    if a.size == 0:
        return {"n": 0, **dict.fromkeys(STATISTICS)}
    loc = _location(a)  # in the given order: the same sums as numpy's mean and std of the values
    a = np.sort(a) if a.size > 1 else a
    plo, phi = _ranks_interval(a, 0.95)
    return {
        "n": loc["n"],
        "mean": loc["mean"],
        "std": loc["std"],
        "p50": _percentile_sorted(a, 50.0),
        "p95": _percentile_sorted(a, 95.0),
        "max": float(a[-1]),
        "ci_low": loc["ci_low"],
        "ci_high": loc["ci_high"],
        "p95_ci_low": plo,
        "p95_ci_high": phi,
    }


def _groups(rows: list[np.ndarray]) -> dict[int, list[int]]:
    """The indices of ``rows`` by their length."""
    by: dict[int, list[int]] = {}
    for j, a in enumerate(rows):
        by.setdefault(int(a.size), []).append(j)
    return by


def _location_many(rows: list[np.ndarray]) -> list[dict[str, float | int | None]]:
    """:func:`_location` of each of ``rows`` (filtered values), the rows of one length reduced
    together: numpy reduces each row of a block as it reduces that row alone (the same pairwise
    sums), so every value is the one-row value to the last bit (tested)."""
    out: list[dict[str, float | int | None]] = [{}] * len(rows)
    for n, members in _groups(rows).items():
        if n <= 1:
            for j in members:
                out[j] = _location(rows[j])
            continue
        block = np.stack([rows[j] for j in members])
        means, stds = np.mean(block, axis=1), np.std(block, ddof=1, axis=1)
        factor = _t_quantile(n - 1)
        root = math.sqrt(n)
        for j, mean, std in zip(members, means.tolist(), stds.tolist()):
            half = factor * std / root
            out[j] = {"n": n, "mean": mean, "std": std, "ci_low": mean - half, "ci_high": mean + half}
    return out


def describe_many(value_lists: Sequence[Sequence[float]]) -> list[dict[str, float | int | None]]:
    """:func:`describe` of each list of values, the same numbers to the last bit, the lists of one
    length (after leaving out ``None`` and non-finite values) computed together: a sweep table's
    curve (one list per speed) in one reduction per length instead of one numpy call per
    statistic and speed (the 3 900 cells of the seed study with 30 realisations 0.25–0.29 s
    against 0.39–0.55 s)."""
    rows = [_values(v) for v in value_lists]
    out: list[dict[str, float | int | None]] = [{}] * len(rows)
    located = _location_many(rows)
    for n, members in _groups(rows).items():
        if n <= 1:
            for j in members:
                out[j] = describe(rows[j])
            continue
        block = np.sort(np.stack([rows[j] for j in members]), axis=1)
        p50, p95 = _percentile_columns(block, 50.0), _percentile_columns(block, 95.0)
        low, high = _quantile_ranks(n, 0.95)
        tops = block[:, -1].tolist()
        lows = block[:, low].tolist() if low is not None else [None] * len(members)
        highs = block[:, high].tolist() if high is not None else [None] * len(members)
        for r, j in enumerate(members):
            loc = located[j]
            out[j] = {
                "n": n,
                "mean": loc["mean"],
                "std": loc["std"],
                "p50": p50[r],
                "p95": p95[r],
                "max": tops[r],
                "ci_low": loc["ci_low"],
                "ci_high": loc["ci_high"],
                "p95_ci_low": lows[r],
                "p95_ci_high": highs[r],
            }
    return out


def _percentile_columns(block: np.ndarray, p: float) -> list[float]:
    """:func:`_percentile_sorted` of every row of ``block`` (rows sorted ascending, n ≥ 2 each):
    the same operations, elementwise."""
    n = block.shape[1]
    h = (n - 1) * (p / 100.0)
    lo = math.floor(h)
    if lo >= n - 1:
        return block[:, -1].tolist()
    t, below, above = h - lo, block[:, lo], block[:, lo + 1]
    return (below + (above - below) * t if t < 0.5 else above - (above - below) * (1.0 - t)).tolist()


def paired_differences(
    pairs: Sequence[tuple[dict[int, float | None], dict[int, float | None]]],
) -> list[dict[str, float | int | None]]:
    """:func:`paired_difference` of each (treated, reference) pair, the same numbers to the last
    bit, the pairs with as many common seeds reduced together."""
    return _location_many([_differences(treated, reference) for treated, reference in pairs])


def _differences(treated: dict[int, float | None], reference: dict[int, float | None]) -> np.ndarray:
    """treated − reference over the seeds both have, in seed order, filtered."""
    common = sorted(i for i in treated if treated[i] is not None and reference.get(i) is not None)
    return _values(np.asarray([treated[i] - reference[i] for i in common], dtype=np.float64))  # type: ignore[operator]


def paired_difference(
    treated: dict[int, float | None], reference: dict[int, float | None]
) -> dict[str, float | int | None]:
    """Statistics of treated − reference over the seeds (keys) both have.

    Parameters
    ----------
    treated, reference : dict
        Realisation index (seed offset) → value; the same index means the same profile.
    """
    return _location(_differences(treated, reference))


def convergence(values: Sequence[float]) -> dict[str, list[float | None]]:
    """How the mean, its interval and P95 settle as realisations are added in seed order.

    Returns ``{"n": [1..N], "mean": [...], "ci_low": [...], "ci_high": [...], "p95": [...]}``:
    entry k uses the first k + 1 values.
    """
    a = _values(values)
    out: dict[str, list] = {"n": [], "mean": [], "ci_low": [], "ci_high": [], "p95": []}
    for k in range(1, a.size + 1):
        d = describe(a[:k])
        out["n"].append(k)
        for name in ("mean", "ci_low", "ci_high", "p95"):
            out[name].append(d[name])
    return out
