"""``solver.warm_up`` loads every kernel that a run alone or a study's lockstep batch calls: a
process forked after it (a study's local worker) loads none when it runs them."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from numba import config

from kernel_probe import IMPORT

PROBE = (
    IMPORT
    + r"""
import json, multiprocessing, sys
import railcomfort as rc
from railcomfort.solver import simulate, simulate_many, warm_up
from railcomfort.study.grid import sweep_cases


def runs(out):
    before = loaded()
    base = rc.presets.get("paper-example")
    points = sweep_cases(base, [90.0], [0.0, 0.0007], ["peak", "middle"], None, 2)
    cases = [p.case for p in points]
    simulate_many(cases, histories=False)  # a study's chunk: six solves in one lockstep batch
    simulate(cases[-1])  # a run alone, with its histories
    out.put({k: [before.get(k, 0), n] for k, n in loaded().items() if n != before.get(k, 0)})


if __name__ == "__main__":
    if sys.argv[1] == "warm":
        warm_up()
    context = multiprocessing.get_context("fork")
    out = context.Queue()
    child = context.Process(target=runs, args=(out,))
    child.start()
    print(json.dumps(out.get(timeout=600)))
    child.join()
"""
)


def _kernels_loaded_by_a_forked_child(mode: str) -> dict[str, list[int]]:
    done = subprocess.run(
        [sys.executable, "-c", PROBE, mode], capture_output=True, text=True, timeout=900, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(config.DISABLE_JIT, reason="with numba's JIT off there are no kernels to load")
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks a child (Linux's default start)")
def test_a_process_forked_after_warm_up_loads_no_kernel_at_its_runs():
    # without the warm-up the child loads them: the probe sees loading
    cold = _kernels_loaded_by_a_forked_child("cold")
    assert "railcomfort.solver.kernels._advance" in cold
    assert "railcomfort.solver.leadin._lead_in" in cold
    assert "railcomfort.irregularity._kernels._series_numba" in cold
    # after it: nothing (before this, the lead-in and a batch's slot clearing were missed)
    assert _kernels_loaded_by_a_forked_child("warm") == {}
