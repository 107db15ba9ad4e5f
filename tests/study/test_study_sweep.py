"""Sweeps: grid expansion, the sweep table, and a point equal to the single run."""

from __future__ import annotations

import json
import subprocess
import sys

import numba
import pytest

import railcomfort as rc
from kernel_probe import IMPORT
from railcomfort.errors import CaseError
from railcomfort.study import parse_speeds, sweep, sweep_cases, sweep_table


def test_parse_speeds_includes_the_stop():
    assert parse_speeds("5:90:5") == [float(v) for v in range(5, 95, 5)]
    assert len(parse_speeds("5:90:5")) == 18
    assert parse_speeds("10, 20,35") == [10.0, 20.0, 35.0]
    with pytest.raises(CaseError, match="start:stop:step"):
        parse_speeds("5:abc")


def test_grid_has_every_combination_with_speed_fastest():
    base = rc.presets.get("paper-example")
    pts = sweep_cases(base, [10, 20], [0, 0.0007], ["peak", "valley"])
    assert len(pts) == 8
    assert [p.speed for p in pts[:2]] == [10.0, 20.0]
    assert {(p.abruptness, p.placement) for p in pts} == {
        (d, pl) for d in (0, 0.0007) for pl in ("peak", "valley")
    }
    for p in pts:
        assert p.case.simulation.speed == p.speed
        assert p.case.irregularity.abruptness.depth == p.abruptness
        # nothing else changed
        assert p.case.vehicle == base.vehicle and p.case.bridge == base.bridge


def test_bad_grid_values_name_the_field():
    base = rc.presets.get("paper-example")
    with pytest.raises(CaseError, match="placements"):
        sweep_cases(base, [10], [0], ["top"])
    with pytest.raises(CaseError, match="speed"):
        sweep_cases(base, [0], [0], ["peak"])


def test_sweep_table_picks_the_worst_location_per_speed():
    def fake(a, b):
        return {
            "locations": {
                "car_body": {"max_abs_acceleration": a, "sperling": 2.0},
                "passenger_front": {"max_abs_acceleration": b, "sperling": 2.5},
            }
        }

    finished = [
        ({"speed": 10, "abruptness": 0.0, "placement": "peak"}, fake(0.3, 0.2)),
        ({"speed": 20, "abruptness": 0.0, "placement": "peak"}, fake(0.1, 0.6)),
        ({"speed": 20, "abruptness": 0.001, "placement": "peak"}, None),
    ]
    t = sweep_table([10, 20], finished)
    assert t["speeds"] == [10.0, 20.0]
    assert t["worst_location"] == ["passenger_front", "passenger_front"]
    assert t["worst_location_by_acceleration"] == ["car_body", "passenger_front"]
    body = next(c for c in t["curves"] if c["location"] == "car_body")
    assert body["max_abs_acceleration"] == [0.3, 0.1]


def test_sweep_point_equals_single_run_exactly():
    base = rc.presets.get("paper-example").updated({"bridge.span_length": 12.0})
    res = sweep(base, speeds=[15.0, 25.0], abruptness=[0.0, 0.0007], placements=["valley"], workers=2)
    assert len(res.points) == 4
    single = rc.simulate(
        base.updated(
            {
                "simulation.speed": 25.0,
                "irregularity.abruptness.depth": 0.0007,
                "irregularity.abruptness.placement": "valley",
            }
        )
    )
    point = next(p for p in res.points if p["key"]["speed"] == 25.0 and p["key"]["abruptness"] == 0.0007)
    drop = ("cost", "warnings")
    a = {k: v for k, v in point["summary"].items() if k not in drop}
    b = {k: v for k, v in single.summary.items() if k not in drop}
    assert a == b  # bit-identical numbers: same case, same code path
    curve = next(
        c for c in res.table["curves"] if c["location"] == "passenger_front" and c["abruptness"] == 0.0007
    )
    assert curve["sperling"][1] == single.summary["locations"]["passenger_front"]["sperling"]
    assert len(res.table["worst_location"]) == 2


def test_general_parameter_sweep_gives_one_curve_per_value():
    base = rc.presets.get("sprung-mass-benchmark")
    res = sweep(base, speeds=[20.0, 30.0], parameters={"vehicle.stiffness": [1.0e6, 2.0e6]}, workers=1)
    curves = [c for c in res.table["curves"] if c["location"] == "car_body"]
    assert len(curves) == 2
    assert {c["parameters"]["vehicle.stiffness"] for c in curves} == {1.0e6, 2.0e6}
    assert curves[0]["max_abs_acceleration"] != curves[1]["max_abs_acceleration"]
    with pytest.raises(CaseError, match="no such case field"):
        sweep_cases(base, [20.0], parameters={"vehicle.stiffnes": [1.0]})


_FAULTS = """
import resource
import numpy as np
from railcomfort.study.runner import _reuse_freed_memory

def faults():
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(20):
        blocks = [np.ones(2**17) for _ in range(6)]  # six 1 MiB records, freed together: a run's
        del blocks
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0

before = faults()
took = _reuse_freed_memory()
faults()
print(before, took, faults())
"""


@pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="glibc's allocator (the workers' tuning is Linux's)"
)
def test_a_worker_keeps_freed_records_for_the_next_run():
    # by default glibc returns a run's freed 1 MiB records to the system and the next run faults
    # on every page again (256 a record); a study worker's allocator keeps them
    out = subprocess.run([sys.executable, "-c", _FAULTS], capture_output=True, text=True, check=True).stdout
    before, took, after = out.split()
    assert took == "True"
    assert int(before) > 20 * 6 * 200  # the default: faults on (almost) every page of every record
    assert int(after) < 100  # tuned: the pages are reused


def test_the_workers_fork_with_the_heap_frozen_and_the_parent_gets_it_back():
    # a worker's collections must not walk (and so copy) every object it inherits: the study
    # forks its workers with this process's objects in the permanent generation, then unfreezes
    import gc
    import os

    from railcomfort.study import runner

    seen: list[int] = []
    watching = {"on": True}
    os.register_at_fork(before=lambda: seen.append(gc.get_freeze_count()) if watching["on"] else None)
    try:
        base = rc.presets.get("sprung-mass-benchmark")
        assert gc.get_freeze_count() == 0
        sweep(base, speeds=[20.0, 25.0, 30.0, 35.0], workers=2)
    finally:
        watching["on"] = False
    assert len(seen) == 2  # one fork per worker
    assert all(count > 10_000 for count in seen)  # the modules' objects, at least
    assert gc.get_freeze_count() == 0 and gc.isenabled()

    # a caller's own frozen objects stay frozen
    gc.freeze()
    try:
        with runner._frozen_heap():
            pass
        assert gc.get_freeze_count() > 0
    finally:
        gc.unfreeze()


_LENT = """
import json, resource, threading
import numpy as np
from threadpoolctl import threadpool_info, threadpool_limits
import railcomfort as rc
from railcomfort.study import runner

def blas_threads():
    return sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"})

def faults():
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(20):
        blocks = [np.ones(2**17) for _ in range(6)]
        del blocks
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0

threadpool_limits(limits=2)  # the executor's process: two BLAS threads, glibc's allocator as its environment sets
before = blas_threads()
seen = {}
simulate_chunk = runner._simulate_chunk

def watched(case_jsons, on_result):
    seen.setdefault("blas", blas_threads())
    faults()  # the heap grows to hold the records once
    seen.setdefault("faults", faults())
    return simulate_chunk(case_jsons, on_result)

runner._simulate_chunk = watched
case = rc.presets.get("sprung-mass-benchmark").model_dump_json()
summaries = runner._solve_chunk([case, case])  # a remote task: no chunk number

# two chunks overlapping in two threads: set up by the first (in another thread), put back by
# the last (this one)
inside = threading.Event()
release = threading.Event()
def first_chunk():
    with runner.lent_process():
        inside.set()
        release.wait()
t = threading.Thread(target=first_chunk)
t.start()
inside.wait()
with runner.lent_process():
    release.set()
    t.join()
    still = blas_threads()
print(json.dumps({"before": before, "during": seen["blas"], "faults_during": seen["faults"],
                  "after": blas_threads(), "faults_after": faults(), "overlap": still,
                  "restored": blas_threads(), "runs": len(summaries)}))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's allocator")
def test_a_remote_chunk_leaves_the_executors_process_as_it_found_it():
    # a chunk on a caller's executor (a Dask worker) runs with one BLAS thread and freed records
    # kept, then gives the process back: its BLAS threads, and the allocator's thresholds of its
    # environment (a Dask nanny sets MALLOC_TRIM_THRESHOLD_ to 64 KiB) with the memory returned
    import json
    import os

    env = {**os.environ, "MALLOC_TRIM_THRESHOLD_": "65536"}
    out = subprocess.run(
        [sys.executable, "-c", _LENT], capture_output=True, text=True, check=True, env=env, timeout=600
    ).stdout
    got = json.loads(out.strip().splitlines()[-1])
    assert got["runs"] == 2
    assert got["before"] == [2] and got["during"] == [1] and got["after"] == [2]
    assert got["faults_during"] < 100  # freed 1 MiB records reused while the chunk runs
    assert got["faults_after"] > 20 * 6 * 200  # afterwards returned to the system again, page by page
    assert got["overlap"] == [1] and got["restored"] == [2]  # the last of overlapping chunks restores


_FORKED_WORKERS = (
    IMPORT
    + r"""
import json, os, sys
import railcomfort as rc
from railcomfort.study import runner


chunk = runner._simulate_chunk
into = None  # this sweep's folder, set before its workers fork


def probed(case_jsons, on_result):  # a worker's chunk (forked workers run this one)
    before = loaded()
    results = chunk(case_jsons, on_result)
    grown = {k: n for k, n in loaded().items() if n != before.get(k, 0)}
    with open(os.path.join(into, f"{os.getpid()}-{len(os.listdir(into))}.json"), "w") as f:
        json.dump(grown, f)
    return results


runner._simulate_chunk = probed
base = rc.presets.get("paper-example")
for i in range(3):  # a session's three sweeps
    into = os.path.join(sys.argv[1], str(i))
    os.mkdir(into)
    rc.sweep(base, speeds=[80.0, 90.0], abruptness=[0.0007], placements=["peak"], samples=4, workers=2)
"""
)


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="with numba's JIT off there are no kernels to load")
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forked workers (Linux's default start)")
def test_a_sessions_later_sweeps_fork_workers_with_every_kernel_loaded(tmp_path):
    # each worker loaded the kernels at its first run, 0.3-0.4 s a worker, at every sweep; from
    # a process's second sweep on, the kernels are loaded once in the process before it forks
    subprocess.run([sys.executable, "-c", _FORKED_WORKERS, str(tmp_path)], check=True, timeout=900)
    chunks = []
    for i in range(3):
        files = sorted((tmp_path / str(i)).iterdir())
        assert len({f.name.split("-")[0] for f in files}) == 2  # two workers
        chunks.append([json.loads(f.read_text()) for f in files])
    first, second, third = chunks
    # the first sweep's workers load them (the probe sees loading), each worker once
    assert sum("railcomfort.solver.kernels._advance" in grown for grown in first) == 2
    assert all(grown == {} for grown in second + third)
