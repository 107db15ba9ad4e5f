"""EN 1990 Annex A2 limits and the EN 1991-2 static values (LM71, Φ, φ'')."""

from __future__ import annotations

import math

import numpy as np
import pytest

from railcomfort.codes import limits


def test_deck_and_comfort_limits():
    assert limits.DECK_ACCELERATION == {"ballasted": 3.5, "direct_fastened": 5.0}
    assert limits.COMFORT_LEVELS == {"very_good": 1.0, "good": 1.3, "acceptable": 2.0}
    assert limits.comfort_level(0.9) == "very_good"
    assert limits.comfort_level(1.2) == "good"
    assert limits.comfort_level(-1.9) == "acceptable"
    assert limits.comfort_level(2.1) is None


@pytest.mark.parametrize(
    ("f0", "f3", "expected"),
    [(3.0, 27.0, 30.0), (5.0, 45.0, 45.0), (25.0, 26.0, 37.5), (2.0, 18.0, 30.0)],
)
def test_deck_frequency_limit(f0, f3, expected):
    # the greater of 30 Hz, 1.5 · f0 and f3
    assert limits.deck_frequency_limit(f0, f3) == pytest.approx(expected)


def test_simply_supported_frequency():
    # f0 = π/(2L²)·√(EI/m); the third mode is 9 × f0
    f0 = limits.simply_supported_frequency(15.0, 7.0e9, 15_000.0)
    assert f0 == pytest.approx(math.pi / (2 * 225) * math.sqrt(7.0e9 / 15_000.0))
    assert limits.simply_supported_frequency(15.0, 7.0e9, 15_000.0, 3) == pytest.approx(9 * f0)


def test_span_factor():
    assert limits.span_factor(1) == 0.7
    assert limits.span_factor(2) == 0.7
    assert limits.span_factor(3) == 1.0
    assert limits.span_factor(2, continuous=True) == 0.7
    assert limits.span_factor(4, continuous=True) == 0.9


def test_figure_a2_3_curves():
    spans = np.linspace(0.0, 120.0, 241)
    table = np.array([[limits.l_over_delta(L, v / 3.6) for L in spans] for v in limits.FIG_A2_3_SPEEDS])
    # faster trains need stiffer bridges at every span; never below the general L/600
    assert np.all(np.diff(table, axis=0) >= 0)
    assert table.min() == 600.0
    # each curve: a plateau, a rise to one peak, then a fall (to the floor or to 120 m)
    for v, row in zip(limits.FIG_A2_3_SPEEDS, table, strict=True):
        peak = int(np.argmax(row))
        assert np.all(np.diff(row[: peak + 1]) >= 0) and np.all(np.diff(row[peak:]) <= 0), v
    # the digitised breakpoints come back exactly
    for v, points in limits.FIG_A2_3.items():
        for L, value in points:
            assert limits.l_over_delta(L, v / 3.6) == pytest.approx(value), (v, L)
    # the peak of the 350 km/h curve, and linear in V between two curves
    assert limits.l_over_delta(65.1, 350 / 3.6) == pytest.approx(2648.0)
    mid = limits.l_over_delta(30.0, 265 / 3.6)
    assert mid == pytest.approx(
        (limits.l_over_delta(30.0, 250 / 3.6) + limits.l_over_delta(30.0, 280 / 3.6)) / 2
    )
    # below 120 km/h the lowest curve is used (the safe side)
    assert limits.l_over_delta(15.0, 80 / 3.6) == limits.l_over_delta(15.0, 120 / 3.6)


def test_deflection_limit_rules():
    v = 300 / 3.6
    three = limits.deflection_limit(30.0, v, spans=3)
    assert three["l_over_delta"] == pytest.approx(limits.l_over_delta(30.0, v))
    assert three["limit"] == pytest.approx(30.0 / three["l_over_delta"])
    one = limits.deflection_limit(30.0, v, spans=1)
    assert one["l_over_delta"] == pytest.approx(0.7 * three["l_over_delta"])
    good = limits.deflection_limit(30.0, v, spans=3, level="good")
    assert good["l_over_delta"] == pytest.approx(three["l_over_delta"] / 1.3)
    # the L/600 floor
    slow = limits.deflection_limit(30.0, 100 / 3.6, spans=1, level="acceptable")
    assert slow["l_over_delta"] == 600.0
    assert three["in_figure"] and not limits.deflection_limit(30.0, 360 / 3.6, 3)["in_figure"]
    assert not limits.deflection_limit(130.0, v, 3)["in_figure"]
    with pytest.raises(ValueError, match="comfort level"):
        limits.deflection_limit(30.0, v, 3, level="superb")


def _lm71_brute_force(span: float, ei: float) -> float:
    """LM71 slid along the beam in 5 cm steps; midspan deflection from the exact influence line."""
    x = np.linspace(0.0, span, 4001)
    infl = np.where(
        x <= span / 2, x * (3 * span**2 - 4 * x**2), (span - x) * (3 * span**2 - 4 * (span - x) ** 2)
    ) / (48 * ei)
    best = 0.0
    for start in np.arange(-6.4, span + 0.05, 0.05):  # start of the 6.4 m axle zone
        axles = start + np.array([0.8, 2.4, 4.0, 5.6])
        w = sum(250e3 * np.interp(a, x, infl, left=0, right=0) for a in axles)
        udl = (x < start) | (x > start + 6.4)
        w += 80e3 * np.trapezoid(np.where(udl, infl, 0.0), x)
        best = max(best, w)
    return best


@pytest.mark.parametrize("span", [5.0, 15.0, 40.0])
def test_lm71_deflection_against_brute_force(span):
    ei = 1e10
    assert limits.lm71_midspan_deflection(span, ei) == pytest.approx(_lm71_brute_force(span, ei), rel=2e-3)
    assert limits.lm71_midspan_deflection(span, ei, alpha=1.33) == pytest.approx(
        1.33 * limits.lm71_midspan_deflection(span, ei)
    )


def test_lm71_long_span_closed_form():
    # far from the axles LM71 is ~ a UDL: 5qL⁴/(384EI) plus the axles' excess over the UDL they replace
    span, ei = 200.0, 1e12
    udl = 5 * 80e3 * span**4 / (384 * ei)
    extra = (4 * 250e3 - 80e3 * 6.4) * span**3 / (48 * ei)
    assert limits.lm71_midspan_deflection(span, ei) == pytest.approx(udl + extra, rel=1e-3)


def test_dynamic_factors():
    # Φ2 = 1.44/(√L − 0.2) + 0.82 in [1, 1.67]; Φ3 = 2.16/(√L − 0.2) + 0.73 in [1, 2]
    assert limits.dynamic_factor(15.0) == pytest.approx(1.44 / (math.sqrt(15) - 0.2) + 0.82)
    assert limits.dynamic_factor(15.0, "standard") == pytest.approx(2.16 / (math.sqrt(15) - 0.2) + 0.73)
    assert limits.dynamic_factor(1.0) == 1.67
    assert limits.dynamic_factor(1.0, "standard") == 2.0
    assert limits.dynamic_factor(400.0) == 1.0
    with pytest.raises(ValueError, match="maintenance"):
        limits.dynamic_factor(10.0, "poor")


def test_irregularity_allowance():
    # Annex C: a/100·[56·e^(−(L/10)²) + 50·(L·n0/80 − 1)·e^(−(L/20)²)], a = min(v/22, 1)
    lp, n0 = 15.0, 5.0
    full = (56 * math.exp(-2.25) + 50 * (15 * 5 / 80 - 1) * math.exp(-0.5625)) / 100
    assert limits.irregularity_allowance(lp, n0, 90.0) == pytest.approx(full)
    assert limits.irregularity_allowance(lp, n0, 11.0) == pytest.approx(full / 2)
    assert limits.irregularity_allowance(3.0, 0.5, 90.0) >= 0.0
