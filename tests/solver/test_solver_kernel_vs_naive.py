"""The numba kernel against the slow, obvious reference (tests/solver/naive_newmark.py)."""

from __future__ import annotations

import numpy as np
import pytest
from naive_newmark import run as naive_run

import railcomfort as rc
from railcomfort.solver.newmark import integrate
from railcomfort.solver.system import build_system


def _small_car(**updates):
    """The paper car on a short double-layer bridge over a rough track, coarse step: cheap to run naively."""
    base = {
        "track.approach_length": 24.0,
        "track.exit_length": 24.0,
        "bridge.span_length": 6.0,
        "bridge.elements_per_span": 4,
        "simulation.time_step": 1e-3,
        "simulation.speed": 30.0,
        "irregularity.fra_class": 2,
        "irregularity.extent": "everywhere",
    }
    return rc.presets.get("paper-example").updated({**base, **updates})


@pytest.mark.parametrize(
    "updates",
    [
        {},
        {"track.type": "rail_on_fasteners"},
        {"track.type": "none"},
        # a deep dip at speed: contact is lost and regained inside the compared window
        {
            "irregularity.spectrum": "none",
            "irregularity.abruptness.depth": 0.004,
            "irregularity.abruptness.length": 0.3,
            "irregularity.abruptness.placement": "position",
            "irregularity.abruptness.position": 25.0,
            "simulation.speed": 40.0,
        },
    ],
    ids=["double_layer", "rail_on_fasteners", "none", "contact_loss"],
)
def test_kernel_matches_naive_reference(updates):
    case = _small_car(**updates)
    system = build_system(case)
    steps = min(system.nsteps, 260)
    raw = integrate(system)
    ref = naive_run(system, steps)
    scale_u = np.abs(ref["uv"]).max()
    assert np.abs(raw.uv[: steps + 1] - ref["uv"]).max() <= 1e-8 * scale_u
    scale_p = np.abs(ref["p"]).max()
    assert np.abs(raw.contact_force[: steps + 1] - ref["p"]).max() <= 1e-7 * scale_p
    assert np.abs(raw.mid_u[: steps + 1] - ref["mid"]).max() <= 1e-8 * max(np.abs(ref["mid"]).max(), 1e-12)
    # the kernel takes a = a0·u − x1 from the stored Newmark combination, the reference the
    # textbook update; both amplify rounding of u by a0 = 1/(βΔt²): 2e-10 relative here
    scale_a = max(np.abs(ref["mid_a"]).max(), 1e-12)
    assert np.abs(raw.mid_a[: steps + 1] - ref["mid_a"]).max() <= 1e-8 * scale_a
    if "abruptness.depth" in str(updates):
        assert (ref["p"] == 0).any(), "the reference case must exercise contact loss"


def test_kernel_matches_naive_for_moving_forces_and_sprung_mass():
    for name in ("moving-force-benchmark", "sprung-mass-benchmark"):
        case = rc.presets.get(name).updated({"simulation.time_step": 1e-3, "bridge.elements_per_span": 8})
        system = build_system(case)
        raw = integrate(system)
        steps = min(system.nsteps, 200)
        ref = naive_run(system, steps)
        assert np.abs(raw.mid_u[: steps + 1] - ref["mid"]).max() <= 1e-9 * np.abs(ref["mid"]).max(), name
        scale_a = np.abs(ref["mid_a"]).max()
        assert np.abs(raw.mid_a[: steps + 1] - ref["mid_a"]).max() <= 1e-8 * scale_a, name


def test_contact_dashpot_matches_naive():
    case = rc.presets.get("sprung-mass-benchmark").updated(
        {
            "vehicle.damping": 5e4,
            "simulation.time_step": 1e-3,
            "irregularity.spectrum": "fra",
            "irregularity.extent": "everywhere",
            "irregularity.fra_class": 1,
        }
    )
    system = build_system(case)
    raw = integrate(system)
    ref = naive_run(system, 300)
    assert np.abs(raw.uv[:301] - ref["uv"]).max() <= 1e-8 * np.abs(ref["uv"]).max()
    assert np.abs(raw.contact_force[:301] - ref["p"]).max() <= 1e-7 * np.abs(ref["p"]).max()


def test_kernels_run_as_plain_python_with_jit_disabled():
    """STYLE: one switch turns the JIT off (debugging, coverage); the Python path must give the same answer."""
    import json
    import os
    import subprocess
    import sys

    updates = {
        "bridge.elements_per_span": 10,
        "simulation.time_step": 2e-3,
        "irregularity.spectrum": "fra",
        "irregularity.extent": "everywhere",
        "irregularity.fra_class": 3,
    }
    code = (
        "import json, railcomfort as rc\n"
        f"c = rc.presets.get('sprung-mass-benchmark').updated({updates!r})\n"
        "s = rc.simulate(c).summary\n"
        "print(json.dumps([s['bridge']['max_midspan_displacement'][0], "
        "s['locations']['car_body']['max_abs_acceleration'], s['contact']['min_force'][0]]))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300, check=True
    )
    python_path = json.loads(out.stdout.strip().splitlines()[-1])
    s = rc.simulate(rc.presets.get("sprung-mass-benchmark").updated(updates)).summary
    jit = [
        s["bridge"]["max_midspan_displacement"][0],
        s["locations"]["car_body"]["max_abs_acceleration"],
        s["contact"]["min_force"][0],
    ]
    assert python_path == pytest.approx(jit, rel=1e-9)
