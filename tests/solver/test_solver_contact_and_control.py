"""Hertz contact, progress and cancellation, the carriage profile, result names."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

import railcomfort as rc
from railcomfort.errors import SolveCancelled
from railcomfort.model.case import G_ACC
from railcomfort.solver import SolveControl, simulate
from railcomfort.solver.system import build_system, hertz_constant


def test_hertz_static_compression_matches_closed_form():
    case = rc.presets.get("paper-example").updated(
        {"vehicle.contact.model": "hertz", "track.type": "none", "irregularity.spectrum": "none"}
    )
    s = build_system(case)  # on rigid ground at the start: compression is the wheel's own
    weight = s.vehicle.gravity.sum()
    assert s.p0.sum() == pytest.approx(weight, rel=1e-6)
    g = hertz_constant(case.vehicle.contact.wheel_radius)
    delta = g * (s.p0[0] / 2) ** (2 / 3)  # p = 2 (δ/G)^1.5 per wheelset
    w = s.vehicle.contact_dof[0]
    # the wheelset sits delta below the rail (rigid ground: rail displacement 0)
    assert s.uv0[w] == pytest.approx(delta, rel=1e-6)


def test_hertz_run_is_close_to_the_linearised_law_for_small_motions():
    base = rc.presets.get("paper-example").updated({"irregularity.fra_class": 6})
    hertz = simulate(base.updated({"vehicle.contact.model": "hertz"}))
    # tangent stiffness at the static load
    g = hertz_constant(base.vehicle.contact.wheel_radius)
    p0 = hertz.summary["contact"]["static_force"][0]
    lin_k = 3.0 / g * (p0 / 2) ** (1 / 3)
    lin = simulate(base.updated({"vehicle.contact.stiffness": lin_k}))
    for loc in ("car_body", "passenger_front"):
        a = hertz.summary["locations"][loc]["max_abs_acceleration"]
        b = lin.summary["locations"][loc]["max_abs_acceleration"]
        assert a == pytest.approx(b, rel=0.02), loc
    fh, fl = hertz.histories["contact_force_1"], lin.histories["contact_force_1"]
    assert np.abs(fh - fl).max() < 0.05 * p0
    assert hertz.summary["cost"]["contact_iterations"] >= hertz.summary["cost"]["steps"]


def test_hertz_loses_contact_over_a_deep_dip():
    case = rc.presets.get("paper-example").updated(
        {
            "vehicle.contact.model": "hertz",
            "irregularity.spectrum": "none",
            "irregularity.abruptness.depth": 0.003,
            "irregularity.abruptness.length": 0.3,
            "irregularity.abruptness.placement": "position",
            "irregularity.abruptness.position": 45.0,
            "simulation.speed": 40.0,
        }
    )
    res = simulate(case)
    assert res.summary["contact"]["loss_events"]
    assert res.summary["cost"]["unconverged_contact_steps"] == 0


def test_progress_is_readable_while_the_kernel_runs_and_cancel_stops_it():
    case = rc.presets.get("paper-example").updated({"simulation.speed": 5.0, "simulation.tail_time": 20.0})
    simulate(rc.presets.get("moving-force-benchmark"))  # kernels compiled/loaded
    control = SolveControl()
    seen: list[float] = []
    out: dict = {}

    def run():
        try:
            simulate(case, control=control)
        except SolveCancelled as exc:
            out["cancelled"] = exc

    th = threading.Thread(target=run)
    th.start()
    deadline = time.monotonic() + 60
    while control.progress < 0.05 and time.monotonic() < deadline:
        seen.append(control.progress)
        time.sleep(0.01)
    p = control.progress
    assert 0.0 < p < 1.0, "progress must move while the kernel runs"
    t0 = time.monotonic()
    control.cancel()
    th.join(5)
    assert not th.is_alive()
    assert time.monotonic() - t0 < 1.0
    assert "cancelled" in out and "steps" in str(out["cancelled"])


def test_carriage_profile_is_exact_at_the_group_positions():
    case = rc.presets.get("paper-example").updated(
        {"evaluation.carriage_points": 81}
    )  # 0.25 m: hits ±8.75 and 0
    res = simulate(case)
    car = res.summary["carriage"]
    pos = np.array(car["positions"])
    for g in case.passengers.groups:
        i = int(np.argmin(np.abs(pos - g.position)))
        assert pos[i] == pytest.approx(g.position)
        loc = res.summary["locations"][f"passenger_{g.name}"]
        assert car["sperling"][i] == pytest.approx(loc["sperling"], rel=1e-9)
        assert car["max_abs_acceleration"][i] == pytest.approx(loc["max_abs_acceleration"], rel=1e-9)
    assert car["worst_sperling"] == max(car["sperling"])
    assert car["positions"][0] == -10.0 and car["positions"][-1] == 10.0


def test_every_car_of_a_train_has_its_carriage_profile_exact_at_its_groups():
    case = rc.presets.get("paper-example").updated({"evaluation.carriage_points": 81, "vehicle.cars": 2})
    res = simulate(case)
    profiles = res.summary["carriages"]
    assert [p["car"] for p in profiles] == [1, 2]
    assert {k: v for k, v in profiles[0].items() if k != "car"} == res.summary["carriage"]
    second = profiles[1]
    pos = np.array(second["positions"])
    for g in case.passengers.groups:
        i = int(np.argmin(np.abs(pos - g.position)))
        loc = res.summary["locations"][f"car2.passenger_{g.name}"]
        assert second["sperling"][i] == pytest.approx(loc["sperling"], rel=1e-9)
    assert second["sperling"] != profiles[0]["sperling"]  # the second car runs over other track


def test_history_and_summary_names_follow_the_interfaces():
    res = simulate(rc.presets.get("paper-example"))
    h = res.histories
    for name in (
        "time",
        "position",
        "car_body_displacement",
        "car_body_front_velocity",
        "car_body_rear_acceleration",
        "passenger_front_acceleration",
        "passenger_middle_displacement",
        "passenger_rear_velocity",
        "contact_force_1",
        "contact_state_4",
        "rail_displacement_2",
        "irregularity_3",
        "bridge_midspan_displacement_1",
        "bridge_midspan_acceleration_1",
        "bogie_1_displacement",
        "wheelset_4_acceleration",
    ):
        assert name in h, name
        assert len(h[name]) == len(h["time"])
    s = res.summary
    loc = s["locations"]["car_body"]
    for key in (
        "max_abs_acceleration",
        "rms_acceleration",
        "sperling",
        "sperling_peak_form",
        "iso2631_wk_rms",
        "mean_displacement",
        "displacement_variance",
        "max_abs_displacement",
        "within_limits",
    ):
        assert key in loc
    assert set(loc["within_limits"]) == {"0.49", "1.0", "2.5"}
    assert s["worst_location"] in s["locations"]
    assert set(s["contact"]) >= {"loss_events", "min_force", "max_force", "max_unloading_ratio"}
    assert set(s["bridge"]) >= {
        "max_midspan_displacement",
        "max_midspan_acceleration",
        "dynamic_amplification",
    }
    assert set(s["cost"]) >= {"steps", "contact_iterations", "wall_seconds"}
    checks = {c["name"]: c for c in s["checks"]}
    assert {"deck_acceleration", "car_body_acceleration", "deflection"} <= set(checks)
    for c in checks.values():
        assert {"name", "value", "limit", "unit", "passed"} <= set(c)
    # b_v is judged on the car body's own points, the worst of them in the window
    worst_body = max(
        s["locations"][k]["max_abs_acceleration"] for k in ("car_body", "car_body_front", "car_body_rear")
    )
    assert checks["car_body_acceleration"]["value"] == pytest.approx(worst_body)
    # the vehicle starts in motion, from the state its lead-in over the profile left
    assert h["car_body_displacement"][0] != 0.0 and h["passenger_front_acceleration"][0] != 0.0
    # without a lead-in (or on a smooth track) it starts from its static equilibrium on the smooth
    # track: no displacement, no acceleration at t = 0
    rest = simulate(rc.presets.get("paper-example").updated({"irregularity.spectrum": "none"})).histories
    assert rest["car_body_displacement"][0] == 0.0 and rest["passenger_front_acceleration"][0] == 0.0
    # body rigid: the points above the bogies are consistent with bounce and pitch
    zc, zf, zr = h["car_body_displacement"], h["car_body_front_displacement"], h["car_body_rear_displacement"]
    assert np.allclose(zf + zr, 2 * zc, atol=1e-12)
    assert abs(zf - zr).max() > 0  # pitch happens


def test_train_of_two_cars_reports_prefixed_names():
    case = rc.presets.get("paper-example").updated(
        {
            "vehicle.cars": 2,
            "track.approach_length": 45.0,
            "track.exit_length": 45.0,
            "simulation.speed": 40.0,
        }
    )
    res = simulate(case)
    assert "car2.passenger_front" in res.summary["locations"]
    assert "car2.contact_force_1" in res.histories
    assert len(res.summary["contact"]["min_force"]) == 8
    weight = G_ACC * 2 * (32000 + 2 * 3040 + 4 * 1000 + 3 * 2475)
    assert sum(res.summary["contact"]["static_force"]) == pytest.approx(weight, rel=1e-3)


def test_every_location_history_is_its_vector_times_the_dof_histories():
    # result._motion forms every location's motion as one product of the locations' vectors with
    # the DOF records; it must equal q·c location by location, for one-DOF locations (bit for bit)
    # and for the car-body ends (z ∓ l·φ)
    from railcomfort.solver.newmark import integrate
    from railcomfort.solver.result import _histories, _motion

    case = rc.presets.get("paper-example").updated(
        {
            "vehicle.cars": 2,
            "track.approach_length": 45.0,
            "track.exit_length": 45.0,
            "simulation.speed": 40.0,
        }
    )
    system = build_system(case)
    raw = integrate(system)
    n = raw.steps_done + 1
    motion = _motion(system, raw, n)
    h = _histories(system, raw, n, motion)
    disp = raw.uv[:n] - system.uv_ref[None, :]
    two_dof = 0
    for name, c in system.vehicle.locations.items():
        two_dof += np.count_nonzero(c) > 1
        for quantity, q in (("displacement", disp), ("velocity", raw.vv[:n]), ("acceleration", raw.av[:n])):
            got, want = h[f"{name}_{quantity}"], q @ c
            if np.count_nonzero(c) == 1:
                np.testing.assert_array_equal(got, want, err_msg=f"{name}_{quantity}")
            else:
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * np.max(np.abs(want)), err_msg=name)
        # the history is a row of the motion, not a copy
        assert np.shares_memory(h[f"{name}_acceleration"], motion["acceleration"])
    assert two_dof >= 4  # the front and rear ends of both car bodies


@pytest.mark.parametrize("speed", [15.0, 40.0, 85.0])
def test_the_summary_reads_the_rated_locations_histories_in_their_cars_windows(speed):
    # result._comfort forms the rated locations' motion over their car's window only
    # (result._located), not from every location's whole history: a one-DOF location's values
    # are the history's bit for bit, a car body's end (z ∓ l·φ, a product of other shapes) within
    # an ulp; the summary of a run with histories and of one without is one
    from railcomfort.solver.newmark import integrate
    from railcomfort.solver.result import COMFORT_ROLES, _located, _span, _windows, build_result

    case = rc.presets.get("paper-example").updated(
        {"vehicle.cars": 2, "track.approach_length": 45.0, "track.exit_length": 45.0,
         "simulation.speed": speed, "irregularity.abruptness.depth": 0.0007}
    )  # fmt: skip
    system = build_system(case)
    raw = integrate(system)
    n = raw.steps_done + 1
    result = build_result(system, raw, [], started=0.0)
    light = build_result(system, raw, [], started=0.0, histories=False)
    h, masks = result.histories, _windows(system, n)
    assert not np.array_equal(masks[0], masks[1])
    rated = 0
    for car in (0, 1):
        names = [
            name for name in system.vehicle.locations
            if system.vehicle.roles.get(name) in COMFORT_ROLES and name.startswith("car2.") == (car == 1)
        ]  # fmt: skip
        rated += len(names)
        c, span = np.array([system.vehicle.locations[name] for name in names]), _span(masks[car])
        for quantity, records, reference in (
            ("acceleration", raw.av[:n], None), ("displacement", raw.uv[:n], system.uv_ref)
        ):  # fmt: skip
            got = _located(c, records, span, reference)
            for j, name in enumerate(names):
                want = h[f"{name}_{quantity}"][masks[car]]
                if np.count_nonzero(c[j]) == 1:
                    np.testing.assert_array_equal(got[:, j], want, err_msg=f"{name}_{quantity}")
                else:
                    ulp = np.spacing(np.abs(want).max())
                    np.testing.assert_allclose(got[:, j], want, rtol=0, atol=2 * ulp, err_msg=name)
        for name in names:
            peak = float(np.max(np.abs(h[f"{name}_acceleration"][masks[car]])))
            assert result.summary["locations"][name]["max_abs_acceleration"] == pytest.approx(peak, rel=1e-15)
            assert light.summary["locations"][name] == result.summary["locations"][name], name
    assert rated == 12


def test_a_window_mask_is_read_as_the_slice_it_is():
    from railcomfort.solver.result import _span

    x = np.arange(10.0)
    window = (x >= 3) & (x <= 6)
    assert _span(window) == slice(3, 7)
    assert np.array_equal(x[_span(window)], x[window])
    gaps = (x == 2) | (x == 5)
    assert _span(gaps) is gaps  # not contiguous: the mask itself
    empty = np.zeros(10, bool)
    assert _span(empty) is empty
