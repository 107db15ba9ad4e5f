"""EN 1990 Annex A2 limits and the EN 1991-2 static comparison values for railway bridges.

- deck acceleration, A2.4.4.2.1(4)P: 3.5 m/s² ballasted track, 5 m/s² direct-fastened track,
  counting frequencies up to max(30 Hz, 1.5·f0, f3);
- car-body acceleration b_v, A2.4.4.3.1 Table A2.9: 1.0 / 1.3 / 2.0 m/s² for very good / good /
  acceptable comfort;
- vertical deflection for passenger comfort, A2.4.4.3.2 and Figure A2.3: L/δ against span and
  speed for b_v = 1 m/s² and three or more simply supported spans, × 0.7 for one or two simply
  supported spans (or two continuous spans), × 0.9 for three or more continuous spans, divided by
  b_v for other comfort levels, and never below the general L/600 of A2.4.4.2.3(1);
- EN 1991-2 Load Model 71 (6.3.2), the dynamic factors Φ2 / Φ3 (6.4.5.2) and the irregularity
  allowance φ'' of Annex C, for the static comparison of 6.4.6.5(3).

**Figure A2.3** (:data:`FIG_A2_3`): the curves for V = 120, 160, 200, 220, 250, 280, 300 and
350 km/h as piecewise-linear breakpoints (a plateau for short spans, a linear rise to the curve's
peak, a linear fall to the L/600 floor or to L = 120 m), from an independent digitisation of
Figure A2.3 as printed in NF EN 1990/A1:2006 (the French edition of EN 1990:2002/A1:2005): the
scan straightened, the grid located to the pixel and straight segments fitted by least squares to
the drawn lines, 1–5 px residuals, about ±2 % in L/δ. The digitisation is not this project's
own reading of the printed figure; check a governing value against the figure when a design
decision rests on the deflection check. Everything else in this module is exact to the
standard's text.
"""

from __future__ import annotations

import functools
import math
from typing import Literal

import numpy as np

__all__ = [
    "COMFORT_LEVELS",
    "DECK_ACCELERATION",
    "FIG_A2_3",
    "FIG_A2_3_MAX_SPAN",
    "FIG_A2_3_SPEEDS",
    "ComfortLevel",
    "TrackForm",
    "comfort_level",
    "deck_frequency_limit",
    "deflection_limit",
    "dynamic_factor",
    "irregularity_allowance",
    "lm71_midspan_deflection",
    "l_over_delta",
    "span_factor",
    "simply_supported_frequency",
]

TrackForm = Literal["ballasted", "direct_fastened"]
ComfortLevel = Literal["very_good", "good", "acceptable"]

DECK_ACCELERATION: dict[str, float] = {"ballasted": 3.5, "direct_fastened": 5.0}
"""Peak deck acceleration limits γ_bt and γ_df, EN 1990 A2.4.4.2.1(4)P [m/s²]."""

DECK_FREQUENCY_FLOOR = 30.0
"""The deck acceleration counts frequencies up to at least this [Hz] (A2.4.4.2.1(4)P)."""

COMFORT_LEVELS: dict[str, float] = {"very_good": 1.0, "good": 1.3, "acceptable": 2.0}
"""Vertical car-body acceleration b_v per comfort level, EN 1990 Table A2.9 [m/s²]."""

GENERAL_L_OVER_DELTA = 600.0
"""General deflection limit L/600 under the classified LM71 × Φ, EN 1990 A2.4.4.2.3(1) [-]."""

FIG_A2_3: dict[float, tuple[tuple[float, float], ...]] = {
    # V [km/h]: (L [m], L/δ [-]) breakpoints; plateau to the first, peak at the third, then the
    # fall to L/δ = 600 (the floor, held to 120 m) or to L = 120 m
    120.0: ((0.0, 800.0), (10.2, 800.0), (22.2, 889.0), (36.8, 600.0), (120.0, 600.0)),
    160.0: ((0.0, 900.0), (12.4, 900.0), (29.5, 1196.0), (63.6, 600.0), (120.0, 600.0)),
    200.0: ((0.0, 1000.0), (14.7, 1000.0), (37.5, 1518.0), (90.0, 600.0), (120.0, 600.0)),
    220.0: ((0.0, 1100.0), (17.1, 1100.0), (41.1, 1662.0), (101.8, 600.0), (120.0, 600.0)),
    250.0: ((0.0, 1200.0), (19.6, 1200.0), (47.1, 1910.0), (120.0, 644.0)),
    280.0: ((0.0, 1300.0), (22.2, 1300.0), (52.4, 2119.0), (120.0, 954.0)),
    300.0: ((0.0, 1400.0), (24.6, 1400.0), (56.2, 2276.0), (120.0, 1173.0)),
    350.0: ((0.0, 1500.0), (27.2, 1500.0), (65.1, 2648.0), (120.0, 1695.0)),
}
"""L/δ of Figure A2.3 for b_v = 1 m/s² and three or more simply supported spans, per curve (V
[km/h]) as (span L [m], L/δ [-]) breakpoints joined by straight lines (module doc: source)."""

FIG_A2_3_SPEEDS = np.array(sorted(FIG_A2_3))
"""The curves of Figure A2.3, train speed V [km/h]."""

FIG_A2_3_MAX_SPAN = 120.0
"""Figure A2.3 covers spans up to this [m]; longer spans need a vehicle–bridge analysis (A2.4.4.3.2(6))."""

FIG_A2_3_MAX_SPEED = 350.0
"""Figure A2.3 covers speeds up to this [km/h]; beyond it A2.4.4.3.2(6) asks for a vehicle–bridge analysis."""


def simply_supported_frequency(span: float, bending_stiffness: float, mass_per_length: float, mode: int = 1):
    """Natural bending frequency of mode n of a simply supported beam [Hz].

    f_n = n²·π / (2·L²) · √(EI / m) with L [m], EI [N·m²], m [kg/m].
    """
    return mode**2 * math.pi / (2 * span**2) * math.sqrt(bending_stiffness / mass_per_length)


def deck_frequency_limit(f0: float, f3: float) -> float:
    """Highest frequency counted in the deck acceleration: max(30 Hz, 1.5·f0, f3) [Hz] (A2.4.4.2.1(4)P)."""
    return max(DECK_FREQUENCY_FLOOR, 1.5 * f0, f3)


def comfort_level(acceleration: float) -> str | None:
    """The best EN 1990 Table A2.9 level met by a car-body acceleration [m/s²], or None beyond 2 m/s²."""
    for name, limit in COMFORT_LEVELS.items():
        if abs(acceleration) <= limit:
            return name
    return None


def span_factor(spans: int, continuous: bool = False) -> float:
    """Factor on the Figure A2.3 L/δ for the bridge configuration, A2.4.4.3.2(5) [-].

    1.0 for three or more simply supported spans (the figure's case), 0.7 for one or two simply
    supported spans or two continuous spans, 0.9 for three or more continuous spans.
    """
    if spans < 1:
        raise ValueError(f"spans must be >= 1, got {spans}")
    if continuous and spans >= 3:
        return 0.9
    if spans <= 2:
        return 0.7
    return 1.0


def l_over_delta(span: float, speed: float) -> float:
    """Figure A2.3 L/δ at span L [m] and speed V [m/s], b_v = 1 m/s², 3+ simply supported spans [-].

    Each curve is read at L along its straight segments; between curves the value is linear in
    V. Below 120 km/h the 120 km/h curve is used (the lowest drawn, on the safe side); the value
    is clamped to the figure's range above 350 km/h and 120 m, where :func:`deflection_limit`
    reports ``in_figure`` False.
    """
    v_kmh = float(np.clip(speed * 3.6, FIG_A2_3_SPEEDS[0], FIG_A2_3_SPEEDS[-1]))
    length = float(np.clip(span, 0.0, FIG_A2_3_MAX_SPAN))
    by_speed = [np.interp(length, spans, ratios) for spans, ratios in _figure_a2_3_curves()]
    return float(np.interp(v_kmh, FIG_A2_3_SPEEDS, by_speed))


@functools.cache
def _figure_a2_3_curves() -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """:data:`FIG_A2_3`'s curves as (spans [m], L/δ [-]) arrays, in the order of FIG_A2_3_SPEEDS."""
    return tuple(tuple(np.array(FIG_A2_3[v], dtype=float).T) for v in FIG_A2_3_SPEEDS)


def deflection_limit(
    span: float, speed: float, spans: int, level: str = "very_good", continuous: bool = False
) -> dict:
    """Largest midspan deflection for passenger comfort, EN 1990 A2.4.4.3.2 [m], with its parts.

    L/δ = max(600, Fig. A2.3(L, V) · span_factor / b_v); δ_lim = L / (L/δ). Returns
    ``{"limit", "l_over_delta", "figure_l_over_delta", "span_factor", "b_v", "in_figure"}``;
    ``in_figure`` is False above 350 km/h or 120 m, where the standard asks for a dynamic
    vehicle–bridge analysis instead (A2.4.4.3.2(6)).
    """
    if level not in COMFORT_LEVELS:
        raise ValueError(f"comfort level must be one of {list(COMFORT_LEVELS)}, got {level!r}")
    b_v = COMFORT_LEVELS[level]
    fig = l_over_delta(span, speed)
    factor = span_factor(spans, continuous)
    ratio = max(GENERAL_L_OVER_DELTA, fig * factor / b_v)
    return {
        "limit": span / ratio,
        "l_over_delta": ratio,
        "figure_l_over_delta": fig,
        "span_factor": factor,
        "b_v": b_v,
        "in_figure": speed * 3.6 <= FIG_A2_3_MAX_SPEED + 1e-9 and span <= FIG_A2_3_MAX_SPAN + 1e-9,
    }


# --------------------------------------------------------------------------- EN 1991-2 static values

LM71_AXLE = 250e3
"""LM71 concentrated axle force Q_vk [N] (EN 1991-2 6.3.2, Figure 6.1)."""
LM71_AXLE_SPACING = 1.6
"""LM71 axle spacing [m]."""
LM71_UDL = 80e3
"""LM71 distributed load q_vk outside the 6.4 m axle zone [N/m]."""
LM71_AXLE_ZONE = 6.4
"""Length of LM71's axle zone (4 axles 1.6 m apart, 0.8 m from its ends) [m]."""


def _midspan_influence(a: np.ndarray, span: float) -> np.ndarray:
    """Midspan deflection of a simply supported beam per unit force at a, times EI [m³]."""
    b = np.minimum(a, span - a)
    return np.where((a >= 0) & (a <= span), b * (3 * span**2 - 4 * b**2) / 48.0, 0.0)


def _midspan_influence_integral(x: np.ndarray, span: float) -> np.ndarray:
    """∫₀ˣ of the midspan influence line, times EI [m⁴] (x clipped to the span)."""
    x = np.clip(x, 0.0, span)
    half = span / 2

    def left(u):
        return (1.5 * span**2 * u**2 - u**4) / 48.0

    return np.where(x <= half, left(x), 2 * left(half) - left(span - x))


@functools.lru_cache(maxsize=256)  # a function of its floats: a sweep's runs on one bridge ask for one
def lm71_midspan_deflection(span: float, bending_stiffness: float, alpha: float = 1.0) -> float:
    """Largest static midspan deflection of a simply supported span under α·LM71 (one track) [m].

    LM71 (EN 1991-2 Fig. 6.1): four 250 kN axles 1.6 m apart in a 6.4 m zone (0.8 m from its
    ends) and 80 kN/m everywhere outside the zone. The zone is slid over the span (steps of
    L/4000) and the worst midspan deflection kept, from the exact influence line; for spans
    of 6.4 m and more the worst place is the symmetric one. EI [N·m²], α [-].
    """
    starts = np.linspace(-LM71_AXLE_ZONE, span, 4001)
    axles = starts[:, None] + np.array([0.8, 2.4, 4.0, 5.6])[None, :]
    w = LM71_AXLE * _midspan_influence(axles, span).sum(axis=1)
    total = float(_midspan_influence_integral(np.array(span), span))
    udl = (
        _midspan_influence_integral(starts, span)
        + total
        - _midspan_influence_integral(starts + LM71_AXLE_ZONE, span)
    )
    w = w + LM71_UDL * udl
    c = span / 2  # the symmetric placement, exactly
    sym = LM71_AXLE * float(
        _midspan_influence(c + LM71_AXLE_SPACING * np.array([-1.5, -0.5, 0.5, 1.5]), span).sum()
    )
    sym += LM71_UDL * float(
        _midspan_influence_integral(np.array(c - LM71_AXLE_ZONE / 2), span)
        + total
        - _midspan_influence_integral(np.array(c + LM71_AXLE_ZONE / 2), span)
    )
    return alpha * max(float(w.max()), sym) / bending_stiffness


def dynamic_factor(determinant_length: float, maintenance: str = "careful") -> float:
    """EN 1991-2 6.4.5.2 dynamic factor Φ2 (carefully maintained track) or Φ3 (standard) [-].

    Φ2 = 1.44/(√LΦ − 0.2) + 0.82 within [1.00, 1.67]; Φ3 = 2.16/(√LΦ − 0.2) + 0.73 within
    [1.00, 2.00]; LΦ the determinant length [m] (the span, for a simply supported girder).
    """
    root = math.sqrt(determinant_length) - 0.2
    if maintenance == "careful":
        return min(1.67, max(1.0, 1.44 / root + 0.82))
    if maintenance == "standard":
        return min(2.0, max(1.0, 2.16 / root + 0.73))
    raise ValueError(f"maintenance must be 'careful' (Φ2) or 'standard' (Φ3), got {maintenance!r}")


def irregularity_allowance(determinant_length: float, f0: float, speed: float) -> float:
    """EN 1991-2 Annex C irregularity allowance φ'' for the 6.4.6.5(3) comparison [-].

    φ'' = a/100·[56·e^(−(LΦ/10)²) + 50·(LΦ·n0/80 − 1)·e^(−(LΦ/20)²)] ≥ 0, a = min(v/22, 1);
    LΦ [m], n0 = f0 the first bending frequency [Hz], v [m/s]. Carefully maintained track
    uses φ''/2 (6.4.6.5(3)).
    """
    lp = determinant_length
    a = min(speed / 22.0, 1.0)
    val = (
        a / 100.0 * (56 * math.exp(-((lp / 10) ** 2)) + 50 * (lp * f0 / 80 - 1) * math.exp(-((lp / 20) ** 2)))
    )
    return max(0.0, val)
