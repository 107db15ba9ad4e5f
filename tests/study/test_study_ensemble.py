"""Ensembles: realisations of every point on common seeds, statistics equal to the runs they summarise."""

from __future__ import annotations

import numpy as np
import pytest

import railcomfort as rc
from railcomfort.errors import CaseError
from railcomfort.solver.batch import work_chunks
from railcomfort.study import describe, parse_speeds, sweep, sweep_cases


def _small():
    return rc.presets.get("paper-example").updated({"bridge.span_length": 12.0})


def test_realisation_i_of_every_point_uses_seed_plus_i():
    base = _small().updated({"irregularity.seed": 40})
    pts = sweep_cases(base, [10, 20], [0, 0.0007], ["peak", "valley"], samples=3)
    assert len(pts) == 2 * 2 * 2 * 3
    for p in pts:
        assert p.case.irregularity.seed == 40 + p.sample
        assert p.key["sample"] == p.sample
        assert p.case.simulation.speed == p.speed and p.case.irregularity.abruptness.depth == p.abruptness
    # the same seeds at every point
    seeds = {}
    for p in pts:
        seeds.setdefault((p.speed, p.abruptness, p.placement), []).append(p.case.irregularity.seed)
    assert all(s == [40, 41, 42] for s in seeds.values())


def test_bad_samples_and_unbounded_speeds_name_the_field():
    with pytest.raises(CaseError, match="samples"):
        sweep_cases(_small(), [10], samples=0)
    with pytest.raises(CaseError, match="samples"):
        sweep_cases(_small().updated({"irregularity.seed": 2**63 - 2}), [10], samples=5)
    with pytest.raises(CaseError, match="finite"):
        parse_speeds("0:inf:1")
    with pytest.raises(CaseError, match="allowed"):
        parse_speeds("1:1e7:1", max_count=1000)  # refused before any speed is made


@pytest.fixture(scope="module")
def ensemble():
    base = _small()
    res = sweep(
        base, speeds=[15.0, 30.0], abruptness=[0.0, 0.0012], placements=["valley"], samples=4, workers=2
    )
    singles = {}
    for v in (15.0, 30.0):
        for d in (0.0, 0.0012):
            for i in range(4):
                case = base.updated(
                    {
                        "simulation.speed": v,
                        "irregularity.abruptness.depth": d,
                        "irregularity.abruptness.placement": "valley",
                        "irregularity.seed": base.irregularity.seed + i,
                    }
                )
                singles[(v, d, i)] = rc.simulate(case).summary
    return res, singles


def test_ensemble_statistics_equal_those_of_the_individual_runs(ensemble):
    res, singles = ensemble
    t = res.table
    assert t["samples"] == 4 and t["worst_location_statistic"] == "p95"
    for c in t["curves"]:
        assert c["samples"] == 4
        for j, v in enumerate(t["speeds"]):
            for name in ("max_abs_acceleration", "sperling"):
                vals = [singles[(v, c["abruptness"], i)]["locations"][c["location"]][name] for i in range(4)]
                d = describe(vals)
                assert c[name][j] == pytest.approx(np.mean(vals), rel=1e-12)
                assert c[f"{name}_std"][j] == pytest.approx(np.std(vals, ddof=1), rel=1e-12)
                assert c[f"{name}_p50"][j] == pytest.approx(np.median(vals), rel=1e-12)
                assert c[f"{name}_p95"][j] == pytest.approx(np.percentile(vals, 95), rel=1e-12)
                assert c[f"{name}_ci_low"][j] == pytest.approx(d["ci_low"], rel=1e-12)
                assert c[f"{name}_ci_high"][j] == pytest.approx(d["ci_high"], rel=1e-12)
                assert c[f"{name}_max"][j] == max(vals)
    # the worst location per speed: highest P95 of Wz over all curves at that speed
    for j in range(len(t["speeds"])):
        best = max((c["sperling_p95"][j], c["location"]) for c in t["curves"])
        assert t["worst_location"][j] == best[1]


def test_every_realisation_is_an_ordinary_run(ensemble):
    res, singles = ensemble
    drop = ("cost", "warnings")
    for point in res.points:
        k = point["key"]
        ref = singles[(k["speed"], k["abruptness"], k["sample"])]
        assert {a: b for a, b in point["summary"].items() if a not in drop} == {
            a: b for a, b in ref.items() if a not in drop
        }


def test_paired_defect_effect_against_depth_zero_on_the_same_seeds(ensemble):
    res, singles = ensemble
    effects = [
        e
        for e in res.table["effects"]
        if e["location"] == "passenger_front" and e["index"] == "max_abs_acceleration"
    ]
    assert len(effects) == 1
    e = effects[0]
    assert e["abruptness"] == 0.0012
    for j, v in enumerate(res.table["speeds"]):
        diffs = [
            singles[(v, 0.0012, i)]["locations"]["passenger_front"]["max_abs_acceleration"]
            - singles[(v, 0.0, i)]["locations"]["passenger_front"]["max_abs_acceleration"]
            for i in range(4)
        ]
        assert e["samples"][j] == 4
        assert e["mean"][j] == pytest.approx(np.mean(diffs), rel=1e-9, abs=1e-15)
        assert e["ci_low"][j] <= e["mean"][j] <= e["ci_high"][j]


def test_identical_points_are_solved_once_and_share_their_result():
    calls = []
    base = _small()
    res = sweep(
        base, speeds=[25.0], abruptness=[0.0], placements=["peak", "valley", "middle"], workers=1,
        on_point=lambda done, total: calls.append((done, total)),
    )  # fmt: skip
    a, b, c = (p["summary"] for p in res.points)
    assert a is b is c  # one run for the three depth-0 points
    assert calls[-1] == (3, 3)


@pytest.mark.dask
def test_an_ensemble_on_a_dask_cluster_equals_the_local_one(dask_scheduler):
    from distributed import Client

    base = _small()
    kwargs = {"speeds": [20.0], "abruptness": [0.0, 0.0007], "placements": ["peak"], "samples": 3}
    local = sweep(base, workers=1, **kwargs)
    with Client(dask_scheduler, timeout="30s") as client:
        remote = sweep(base, executor=client.get_executor(), **kwargs)
    assert remote.table["curves"] == local.table["curves"]
    assert remote.table["effects"] == local.table["effects"]


def test_the_table_carries_the_bridge_checks_per_speed(ensemble):
    res, singles = ensemble
    checks = {c["name"]: c for c in res.table["checks"]}
    assert {"deck_acceleration", "car_body_acceleration", "deflection"} <= set(checks)
    deck = checks["deck_acceleration"]
    for j, v in enumerate(res.table["speeds"]):
        values = [
            next(c for c in s["checks"] if c["name"] == "deck_acceleration")["value"]
            for (speed, _, _), s in singles.items()
            if speed == v
        ]
        assert deck["value"][j] == pytest.approx(max(values))
        assert deck["passed"][j] is (max(values) <= deck["limit"])
        assert deck["governing"][j]["speed"] == v


def test_a_study_in_worker_processes_reports_its_progress_run_by_run():
    # two workers, one chunk each (a small study): the progress must still move as runs end,
    # not only when a worker's whole chunk is back
    calls = []
    base = _small()
    speeds = [20.0, 25.0, 30.0, 35.0]
    res = sweep(
        base, speeds=speeds, abruptness=[0.0007], placements=["peak"], samples=3, workers=2,
        on_point=lambda done, total: calls.append((done, total)),
    )  # fmt: skip
    total = len(speeds) * 3
    assert len(res.points) == total
    # the runner's chunks for these 12 runs (four speeds of three): one per worker, so counting
    # chunks alone would report twice
    assert len(work_chunks(list(range(total)), 2, cost=lambda i: 4 - i // 3, place=lambda i: i // 3)) == 2
    assert all(t == total for _, t in calls)
    # every run counted as it ended, inside the chunks (the runs of one speed end in the same
    # step, and a worker's chunk result can arrive before its last messages), each count once
    assert [d for d, _ in calls] == list(range(1, total + 1)), calls


def test_on_an_executor_the_chunks_are_made_for_its_workers():
    from concurrent.futures import ThreadPoolExecutor

    from railcomfort.study.runner import _executor_workers

    with ThreadPoolExecutor(max_workers=5) as pool:
        assert _executor_workers(pool) == 5

    class Client:
        def nthreads(self):
            return {"tcp://a": 2, "tcp://b": 4}

    class ClientExecutor(ThreadPoolExecutor):
        _client = Client()

    with ClientExecutor(max_workers=1) as dask_like:
        assert _executor_workers(dask_like) == 6
