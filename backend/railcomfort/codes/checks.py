"""One run's EN checks: deck acceleration, car-body acceleration, deflection, dynamic amplification.

:func:`checks` turns a finished run (its case, summary and histories) into a list of check
records, each ``{"name", "value", "limit", "unit", "passed", "governing", "source", ...}``;
``passed`` is None where a check does not apply (a moving force has no car body).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

import numpy as np
import scipy.fft

from ..model.case import Case
from . import limits

__all__ = ["CHECK_NAMES", "checks", "deck_acceleration", "lowpass"]

CHECK_NAMES: tuple[str, ...] = (
    "deck_acceleration",
    "car_body_acceleration",
    "deflection",
    "deflection_l600",
    "dynamic_amplification",
)
"""The checks :func:`checks` returns, in order."""


PASS_BAND = 1.05
"""The low-pass keeps everything up to this times the frequency limit [-] (so f3 itself counts whole)."""
STOP_BAND = 1.25
"""… and removes everything above this times the limit, with a raised-cosine taper between [-]."""


def lowpass(signal: np.ndarray, dt: float, cutoff: float) -> np.ndarray:
    """Zero-phase low-pass of a record that counts the frequencies up to ``cutoff`` [Hz], dt [s].

    In the frequency domain (the record zero-padded to at least twice its length, to the next
    length the FFT factors quickly, so that a record of a prime length costs no more than any
    other; the padding keeps the circular filter from wrapping round): gain 1 up to
    1.05 × cutoff, a raised-cosine taper to 0 at 1.25 × cutoff, 0 above. The pass band reaches a
    little beyond the cutoff because the limit frequency is itself a mode (f3) that
    A2.4.4.2.1(4)P counts; a Butterworth at the cutoff would halve it. Returned unchanged when
    1.25 × cutoff is at or above the Nyquist frequency.
    """
    x = np.asarray(signal, dtype=float)
    nyquist = 0.5 / dt
    if STOP_BAND * cutoff >= nyquist or x.size < 4:
        return x
    n = scipy.fft.next_fast_len(2 * x.size, real=True)
    spec = np.fft.rfft(x, n)
    return np.fft.irfft(spec * _lowpass_gain(n, float(dt), float(cutoff)), n)[: x.size]


@functools.lru_cache(maxsize=32)
def _lowpass_gain(n: int, dt: float, cutoff: float) -> np.ndarray:
    """The gain of :func:`lowpass` on the rfft lines of an n-sample (padded) record at ``dt`` [s]
    [-], read-only: the runs of a sweep at one speed filter records of one length."""
    f = np.fft.rfftfreq(n, dt)
    lo, hi = PASS_BAND * cutoff, STOP_BAND * cutoff
    gain = np.where(f <= lo, 1.0, np.where(f >= hi, 0.0, 0.5 * (1 + np.cos(np.pi * (f - lo) / (hi - lo)))))
    gain.setflags(write=False)
    return gain


def _frequencies(case: Case) -> tuple[float, float]:
    b = case.bridge
    f0 = limits.simply_supported_frequency(b.span_length, b.bending_stiffness, b.mass_per_length, 1)
    f3 = limits.simply_supported_frequency(b.span_length, b.bending_stiffness, b.mass_per_length, 3)
    return f0, f3


def deck_acceleration(case: Case, histories: Mapping[str, np.ndarray], dt: float) -> dict:
    """Peak midspan deck acceleration per span, low-passed to max(30 Hz, 1.5·f0, f3) [m/s²].

    Returns ``{"value", "span", "time", "unfiltered", "frequency_limit", "f0", "f3"}`` with the
    largest span; f0 and f3 the first and third bending frequencies of a span [Hz].
    """
    f0, f3 = _frequencies(case)
    flim = limits.deck_frequency_limit(f0, f3)
    best = {"value": 0.0, "span": 1, "time": 0.0, "unfiltered": 0.0}
    t = histories.get("time")
    for k in range(case.bridge.spans):
        a = np.asarray(histories[f"bridge_midspan_acceleration_{k + 1}"], dtype=float)
        af = np.abs(lowpass(a, dt, flim))
        i = int(np.argmax(af))
        if af[i] >= best["value"]:
            best = {
                "value": float(af[i]),
                "span": k + 1,
                "time": float(t[i]) if t is not None else i * dt,
                "unfiltered": float(np.max(np.abs(a))),
            }
    return {**best, "frequency_limit": flim, "f0": f0, "f3": f3}


def checks(
    case: Case,
    summary: Mapping,
    histories: Mapping[str, np.ndarray],
    dt: float,
    *,
    comfort: str = "very_good",
    maintenance: str = "careful",
    line_speed: float | None = None,
    alpha: float = 1.0,
) -> list[dict]:
    """The EN 1990 Annex A2 / EN 1991-2 checks of one run.

    Parameters
    ----------
    case, summary, histories, dt
        The run: its case, ``result.summary``, ``result.histories`` and time step [s].
    comfort : {"very_good", "good", "acceptable"}
        EN 1990 Table A2.9 level checked for b_v and the deflection limit.
    maintenance : {"careful", "standard"}
        Track maintenance for the dynamic factor: Φ2 (careful) or Φ3 (standard).
    line_speed : float, optional
        Speed V for the Fig. A2.3 limit [m/s]; default the run's speed.
    alpha : float
        Classification factor α on LM71 for the L/600 check [-] (the comfort check uses α = 1).

    Returns
    -------
    list of dict
        One record per name in :data:`CHECK_NAMES`: ``name``, ``value``, ``limit``, ``unit``,
        ``passed`` (None when it does not apply), ``governing`` (span, time, …), ``source`` and
        the intermediate values an engineer checks by hand.

    Notes
    -----
    - Deck: max |a| at midspan of every span, zero-phase low-passed to max(30 Hz, 1.5·f0, f3)
      (A2.4.4.2.1(4)P; :func:`lowpass`), against 3.5 / 5 m/s² for ``bridge.track_form`` ballasted / direct fastened.
    - Car body: max |a| over the car-body points in the evaluation window against b_v (Table A2.9).
    - Deflection: δ of LM71 × Φ (α = 1) at midspan, closed form, against L / (L/δ) of Fig. A2.3
      (A2.4.4.3.2); ``deflection_l600``: α·LM71·Φ against L/600 (A2.4.4.2.3(1)).
    - Dynamic amplification (EN 1991-2 6.4.6.5(3)): (1 + φ'_dyn + φ''/2)·y_stat = y_dyn + φ''/2·y_stat
      of the run's train against Φ·y_LM71; ≤ 1 means the static Φ·LM71 design covers the dynamic
      effects, > 1 that the dynamic load effects govern.
    """
    speed = float(line_speed if line_speed is not None else case.simulation.speed)
    deck = _deck_check(case, histories, dt)
    deflections = _deflection_checks(case, summary, speed, comfort, maintenance, alpha)
    return [
        deck,
        _car_body_check(case, summary, comfort),
        *deflections,
        _amplification_check(case, summary, deck["f0"], deflections[0]["value"]),
    ]


def _deck_check(case: Case, histories: Mapping[str, np.ndarray], dt: float) -> dict:
    """Deck acceleration, low-passed, against 3.5 / 5 m/s² by track form (A2.4.4.2.1(4)P)."""
    b = case.bridge
    deck = deck_acceleration(case, histories, dt)
    lim = limits.DECK_ACCELERATION[b.track_form]
    double_counted = (
        b.damping == "en1991_table_6_6" and b.additional_damping and case.vehicle.type != "moving_force"
    )
    return {
        "name": "deck_acceleration",
        "value": deck["value"],
        "limit": lim,
        "unit": "m/s²",
        "passed": deck["value"] <= lim,
        "governing": {"span": deck["span"], "time": deck["time"], "speed": case.simulation.speed},
        "source": "EN 1990 A2.4.4.2.1(4)P",
        "track_form": b.track_form,
        "frequency_limit": deck["frequency_limit"],
        "f0": deck["f0"],
        "f3": deck["f3"],
        "unfiltered": deck["unfiltered"],
        "damping_ratio": b.damping_ratio,
        "damping": b.damping,
        "warnings": (
            [
                "bridge.additional_damping adds Δζ (EN 1991-2 eq. 6.13) for the vehicle–bridge interaction "
                f"that a '{case.vehicle.type}' vehicle already models: use it with moving forces only "
                "(6.4.6.3.1(3))"
            ]
            if double_counted
            else []
        ),
    }


def _car_body_check(case: Case, summary: Mapping, comfort: str) -> dict:
    """The worst car-body point's max |a| against b_v (Table A2.9)."""
    b_v = limits.COMFORT_LEVELS[comfort]
    record = {
        "name": "car_body_acceleration",
        "limit": b_v,
        "unit": "m/s²",
        "source": "EN 1990 A2.4.4.3.1 Table A2.9",
        "comfort": comfort,
    }
    body = {
        name: loc["max_abs_acceleration"]
        for name, loc in (summary.get("locations") or {}).items()
        if name.rpartition(".")[2].startswith("car_body")
    }
    if not body:
        reason = f"no car body (vehicle type '{case.vehicle.type}')"
        return {**record, "value": None, "passed": None, "governing": {}, "level": None, "reason": reason}
    worst = max(body, key=body.get)
    value = float(body[worst])
    return {
        **record,
        "value": value,
        "passed": value <= b_v,
        "governing": {"location": worst, "speed": case.simulation.speed},
        "level": limits.comfort_level(value),
    }


def _deflection_checks(
    case: Case, summary: Mapping, speed: float, comfort: str, maintenance: str, alpha: float
) -> list[dict]:
    """Deflection for passenger comfort (LM71 × Φ, α = 1, Fig. A2.3) and the general L/600 (α·LM71·Φ)."""
    b = case.bridge
    phi = limits.dynamic_factor(b.span_length, maintenance)
    y_lm71 = limits.lm71_midspan_deflection(b.span_length, b.bending_stiffness, 1.0)
    comfort_def = limits.deflection_limit(b.span_length, speed, b.spans, comfort)
    dyn = [float(v) for v in summary.get("bridge", {}).get("max_midspan_displacement", [])]
    outside = "outside Fig. A2.3 (V > 350 km/h or L > 120 m): a vehicle–bridge analysis, A2.4.4.3.2(6)"
    l600 = b.span_length / limits.GENERAL_L_OVER_DELTA
    return [
        {
            "name": "deflection",
            "value": phi * y_lm71,
            "limit": comfort_def["limit"],
            "unit": "m",
            "passed": phi * y_lm71 <= comfort_def["limit"] if comfort_def["in_figure"] else None,
            "governing": {"span": 1, "speed": speed},
            "source": "EN 1990 A2.4.4.3.2, Fig. A2.3",
            "phi": phi,
            "maintenance": maintenance,
            "lm71_deflection": y_lm71,
            "run_max_deflection": max(dyn) if dyn else None,
            **{k: v for k, v in comfort_def.items() if k != "limit"},
            **({} if comfort_def["in_figure"] else {"reason": outside}),
        },
        {
            "name": "deflection_l600",
            "value": alpha * phi * y_lm71,
            "limit": l600,
            "unit": "m",
            "passed": alpha * phi * y_lm71 <= l600,
            "governing": {"span": 1},
            "source": "EN 1990 A2.4.4.2.3(1)",
            "alpha": alpha,
            "phi": phi,
        },
    ]


def _amplification_check(case: Case, summary: Mapping, f0: float, lm71_phi_deflection: float) -> dict:
    """(1 + φ'dyn + φ''/2)·y_stat = y_dyn + φ''/2·y_stat of the run against Φ·y_LM71 (EN 1991-2 6.4.6.5(3))."""
    record = {"name": "dynamic_amplification", "limit": 1.0, "unit": "-", "source": "EN 1991-2 6.4.6.5(3)"}
    br = summary.get("bridge", {})
    dyn = [float(v) for v in br.get("max_midspan_displacement", [])]
    stat = [float(v) for v in br.get("max_static_midspan_displacement", [])]
    if not (dyn and stat and max(stat) > 0):
        return {
            **record,
            "value": None,
            "passed": None,
            "governing": {},
            "reason": "no bridge deflection in the summary",
        }
    phi2 = limits.irregularity_allowance(case.bridge.span_length, f0, case.simulation.speed)
    effect = [yd + 0.5 * phi2 * ys for yd, ys in zip(dyn, stat)]
    k = int(np.argmax(effect))
    ratio = effect[k] / lm71_phi_deflection
    return {
        **record,
        "value": ratio,
        "passed": ratio <= 1.0,
        "governing": {"span": k + 1, "speed": case.simulation.speed},
        "dynamic_deflection": dyn[k],
        "static_deflection": stat[k],
        "phi_dyn": dyn[k] / stat[k] - 1.0,
        "phi_irregularity": phi2,
        "lm71_phi_deflection": lm71_phi_deflection,
        "meaning": "<= 1: LM71 × Φ covers the dynamic effects; > 1: design for the dynamic load effects",
    }
