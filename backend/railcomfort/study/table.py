"""The sweep table: curves per location × depth × placement (× swept fields) against speed.

Each point of a curve summarises the realisations of that point (one per seed offset): the
mean under the historic keys ``max_abs_acceleration`` and ``sperling``, and beside them the
statistics of :mod:`railcomfort.study.statistics`. With one realisation the mean is the value
and the table is the one-sample table of before.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from typing import Any

from ..comfort import sweep_indices
from .statistics import STATISTICS, WORST_LOCATION_STATISTIC, describe_many, paired_differences

__all__ = ["TABLE_INDICES", "curve_values", "sweep_table"]

TABLE_INDICES = sweep_indices()
"""Summary entries the table reports per location, from the comfort-index registry (max |a| [m/s²],
Sperling Wz [-], ISO 2631 Wk r.m.s. [m/s²] today); an index registered later joins the next table."""
WORST_BY = {"worst_location": "sperling", "worst_location_by_acceleration": "max_abs_acceleration"}
"""Which index decides each worst-location list."""

_GRID_KEYS = ("speed", "abruptness", "placement", "sample")

CurveKey = tuple[str, float, str, str]


def _collect(
    speeds: list[float], finished: Iterable[tuple[dict[str, Any], dict[str, Any] | None]]
) -> tuple[dict[CurveKey, dict[str, list[dict[int, float]]]], dict[CurveKey, dict], int]:
    """Per curve and index: for each speed, realisation index → value."""
    col = {s: i for i, s in enumerate(speeds)}
    values: dict[CurveKey, dict[str, list[dict[int, float]]]] = {}
    extras: dict[CurveKey, dict] = {}
    samples = 0
    for key, summary in finished:
        sample = int(key.get("sample", 0))
        samples = max(samples, sample + 1)
        i = col.get(float(key["speed"]))
        if i is None or not summary:
            continue
        extra = {k: v for k, v in key.items() if k not in _GRID_KEYS}
        tag = json.dumps(extra, sort_keys=True)
        for loc, stats in summary.get("locations", {}).items():
            ck = (loc, float(key["abruptness"]), str(key["placement"]), tag)
            per = values.get(ck)
            if per is None:
                per = values[ck] = {name: [{} for _ in speeds] for name in sweep_indices()}
                extras[ck] = extra
            for name in per:
                v = stats.get(name)
                if v is not None:
                    per[name][i][sample] = float(v)
    return values, extras, samples


def curve_values(
    speeds: Sequence[float],
    finished: Iterable[tuple[dict[str, Any], dict[str, Any] | None]],
    location: str,
    abruptness: float,
    placement: str,
    speed: float,
    index: str = "max_abs_acceleration",
    parameters: dict[str, Any] | None = None,
) -> list[float]:
    """The per-realisation values of one curve at one speed, in seed order (for convergence)."""
    if index not in sweep_indices():
        raise ValueError(f"index must be one of {list(sweep_indices())}, got {index!r}")
    speeds = [float(s) for s in speeds]
    values, _, _ = _collect(speeds, finished)
    ck = (location, float(abruptness), str(placement), json.dumps(parameters or {}, sort_keys=True))
    if ck not in values or float(speed) not in speeds:
        return []
    per = values[ck][index][speeds.index(float(speed))]
    return [per[i] for i in sorted(per)]


def sweep_table(
    speeds: Sequence[float], finished: Iterable[tuple[dict[str, Any], dict[str, Any] | None]]
) -> dict:
    """The sweep table from ``(key, summary)`` pairs; unfinished points give ``None`` values.

    ``key`` holds ``speed``, ``abruptness``, ``placement`` and, for an ensemble, ``sample``
    (the realisation index; absent means 0). Keys with further swept fields (a general
    parameter sweep) give one curve per combination, with a ``parameters`` entry.

    Per curve: ``samples`` (realisations asked for), ``n[]`` (finished per speed), the mean
    per speed as ``max_abs_acceleration[]`` and ``sperling[]``, and
    ``<index>_<statistic>[]`` for every statistic of
    :data:`railcomfort.study.statistics.STATISTICS`. The worst location at a speed is the one
    with the highest P95 (:data:`WORST_LOCATION_STATISTIC`) of Sperling Wz
    (``worst_location``) and of max |a| (``worst_location_by_acceleration``) over every depth
    and placement at that speed. ``effects`` holds, for every curve with a depth other than
    0, the paired difference to the depth-0 curve of the same location, placement and
    parameters, realisation by realisation (same seeds).
    """
    speeds = [float(s) for s in speeds]
    finished = list(finished)
    values, extras, samples = _collect(speeds, finished)
    stat = WORST_LOCATION_STATISTIC
    best: dict[str, list[tuple[float, str] | None]] = {n: [None] * len(speeds) for n in WORST_BY.values()}
    curves = []
    for ck in sorted(values, key=lambda k: (k[1], k[2], k[3], k[0])):
        loc, depth, placement, _ = ck
        c: dict[str, Any] = {"location": loc, "abruptness": depth, "placement": placement, "samples": samples}
        if extras[ck]:
            c["parameters"] = extras[ck]
        for name in values[ck]:
            described = describe_many([list(per.values()) for per in values[ck][name]])
            c["n"] = [d["n"] for d in described]
            c[name] = [d["mean"] for d in described]
            for s in STATISTICS:
                if s != "mean":
                    c[f"{name}_{s}"] = [d[s] for d in described]
            for i, d in enumerate(described):
                v = d[stat]
                if name in best and v is not None and (best[name][i] is None or v > best[name][i][0]):
                    best[name][i] = (v, loc)
        curves.append(c)
    return {
        "speeds": speeds,
        "samples": samples,
        "curves": curves,
        **{key: [b[1] if b else None for b in best[index]] for key, index in WORST_BY.items()},
        "worst_location_statistic": stat,
        "effects": _effects(values, extras, len(speeds)),
        "checks": _checks(speeds, finished),
    }


def _checks(speeds: list[float], finished: list) -> list[dict]:
    """Per check and speed: the largest value over the points there, all passed?, the governing point."""
    col = {s: i for i, s in enumerate(speeds)}
    out: dict[str, dict] = {}
    for key, summary in finished:
        i = col.get(float(key["speed"]))
        if i is None or not summary:
            continue
        for check in summary.get("checks") or []:
            c = out.get(check["name"])
            if c is None:
                c = out[check["name"]] = {
                    "name": check["name"],
                    "unit": check.get("unit"),
                    "limit": check.get("limit"),
                    "value": [None] * len(speeds),
                    "passed": [None] * len(speeds),
                    "governing": [None] * len(speeds),
                }
            v = check.get("value")
            if isinstance(v, (int, float)) and (c["value"][i] is None or v > c["value"][i]):
                c["value"][i], c["governing"][i] = float(v), dict(key)
            if check.get("passed") is not None:
                c["passed"][i] = bool(check["passed"]) and c["passed"][i] is not False
    return list(out.values())


def _effects(values: dict, extras: dict, nspeeds: int) -> list[dict]:
    out = []
    for ck in sorted(values, key=lambda k: (k[1], k[2], k[3], k[0])):
        loc, depth, placement, tag = ck
        ref = values.get((loc, 0.0, placement, tag))
        if depth == 0.0 or ref is None:
            continue
        for name in values[ck]:
            diffs = paired_differences([(values[ck][name][i], ref[name][i]) for i in range(nspeeds)])
            e: dict[str, Any] = {"location": loc, "abruptness": depth, "placement": placement, "index": name}
            if extras[ck]:
                e["parameters"] = extras[ck]
            e["samples"] = [d["n"] for d in diffs]
            for s in ("mean", "std", "ci_low", "ci_high"):
                e[s] = [d[s] for d in diffs]
            out.append(e)
    return out
