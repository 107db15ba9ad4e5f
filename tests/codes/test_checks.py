"""One run's checks: values, limits, pass/fail, and the deck filter; against a modal reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

import railcomfort
from railcomfort import presets
from railcomfort.codes import CHECK_NAMES, checks, limits
from railcomfort.codes.checks import PASS_BAND, STOP_BAND, lowpass

from .modal_reference import midspan_response


def test_lowpass_counts_up_to_the_limit():
    dt = 1e-3
    t = np.arange(0, 4, dt)
    keep = np.sin(2 * np.pi * 45 * t)  # exactly at the limit: counted whole
    drop = np.sin(2 * np.pi * 80 * t)
    out = lowpass(keep + drop, dt, 45.0)
    core = slice(500, -500)
    assert np.max(np.abs(out[core] - keep[core])) < 0.02
    assert lowpass(keep, dt, 450.0) is not None and np.array_equal(lowpass(keep, dt, 450.0), keep)


def test_lowpass_of_a_prime_length_record_is_the_same_filter():
    """A record of prime length (5 209 samples) is padded to a fast FFT length, not to exactly 2N:
    the same filter, to 1e-6 of the signal, as the plain 2N-padded transform."""
    dt, cutoff = 1e-3, 45.0
    t = np.arange(5209) * dt
    x = np.sin(2 * np.pi * 20 * t) + 0.3 * np.sin(2 * np.pi * 70 * t) + 0.1 * np.sin(2 * np.pi * 50 * t)
    n = 2 * x.size
    f = np.fft.rfftfreq(n, dt)
    lo, hi = PASS_BAND * cutoff, STOP_BAND * cutoff
    gain = np.where(f <= lo, 1.0, np.where(f >= hi, 0.0, 0.5 * (1 + np.cos(np.pi * (f - lo) / (hi - lo)))))
    plain = np.fft.irfft(np.fft.rfft(x, n) * gain, n)[: x.size]
    assert np.max(np.abs(lowpass(x, dt, cutoff) - plain)) < 1e-6


@pytest.fixture(scope="module")
def worked():
    case = presets.get("en-worked-example")
    result = railcomfort.simulate(case)
    return (
        case,
        result,
        {c["name"]: c for c in checks(case, result.summary, result.histories, case.simulation.time_step)},
    )


def test_checks_records(worked):
    case, _, found = worked
    assert tuple(found) == CHECK_NAMES
    for c in found.values():
        assert {"name", "value", "limit", "unit", "passed", "governing", "source"} <= set(c)
        if c["value"] is not None:
            assert c["passed"] == (c["value"] <= c["limit"]) or c["passed"] is None
    deck = found["deck_acceleration"]
    assert deck["limit"] == 3.5 and deck["source"] == "EN 1990 A2.4.4.2.1(4)P"
    assert deck["f0"] == pytest.approx(5.0) and deck["frequency_limit"] == pytest.approx(45.0)
    assert found["car_body_acceleration"]["passed"] is None  # moving forces: no car body
    assert deck["warnings"] == []
    d = found["deflection"]
    assert d["phi"] == pytest.approx(1.44 / (math.sqrt(15) - 0.2) + 0.82)
    assert d["value"] == pytest.approx(
        d["phi"] * limits.lm71_midspan_deflection(15.0, case.bridge.bending_stiffness)
    )
    assert d["span_factor"] == 0.7 and d["limit"] == pytest.approx(15.0 / d["l_over_delta"])
    # the worked example's line: 15 m at the case's speed, on the digitised Fig. A2.3
    assert d["figure_l_over_delta"] == pytest.approx(limits.l_over_delta(15.0, case.simulation.speed))
    assert d["in_figure"] and "reason" not in d
    dyn = found["dynamic_amplification"]
    assert dyn["value"] == pytest.approx(
        (dyn["dynamic_deflection"] + 0.5 * dyn["phi_irregularity"] * dyn["static_deflection"]) / d["value"]
    )


def test_deflection_outside_the_figure_is_not_judged(worked):
    case, result, _ = worked
    fast = case.updated({"simulation": {"speed": 360 / 3.6}})
    d = {c["name"]: c for c in checks(fast, result.summary, result.histories, case.simulation.time_step)}[
        "deflection"
    ]
    assert d["passed"] is None and not d["in_figure"] and "A2.4.4.3.2(6)" in d["reason"]


@pytest.mark.slow
def test_worked_example_against_modal_superposition(worked):
    case, result, found = worked
    b, v = case.bridge, case.vehicle
    ref = midspan_response(
        b.span_length, b.bending_stiffness, b.mass_per_length, b.damping_ratio, v.axle_offsets, v.force,
        case.simulation.speed, modes=(1, 3), dt=1e-3,
    )  # fmt: skip
    assert found["deck_acceleration"]["value"] == pytest.approx(np.abs(ref["acceleration"]).max(), rel=0.02)
    assert max(result.summary["bridge"]["max_midspan_displacement"]) == pytest.approx(
        np.abs(ref["displacement"]).max(), rel=0.02
    )


def test_direct_fastened_limit_and_car_body():
    case = presets.get("paper-example").updated(
        {
            "bridge.track_form": "direct_fastened",
            "irregularity.spectrum": "none",
            "simulation.lead_in_time": 0.0,
        }
    )
    result = railcomfort.simulate(case)
    found = {c["name"]: c for c in checks(case, result.summary, result.histories, case.simulation.time_step)}
    assert found["deck_acceleration"]["limit"] == 5.0
    assert found["deck_acceleration"]["warnings"] == []
    doubled = case.updated({"bridge.damping": "en1991_table_6_6", "bridge.additional_damping": True})
    again = checks(doubled, result.summary, result.histories, case.simulation.time_step)
    assert "moving forces only" in again[0]["warnings"][0]
    body = found["car_body_acceleration"]
    locs = result.summary["locations"]
    assert body["value"] == pytest.approx(
        max(locs[n]["max_abs_acceleration"] for n in locs if n.startswith("car_body"))
    )
    assert body["passed"] is True and body["level"] == "very_good"
    strict = checks(case, result.summary, result.histories, case.simulation.time_step, comfort="acceptable")
    assert next(c for c in strict if c["name"] == "car_body_acceleration")["limit"] == 2.0
