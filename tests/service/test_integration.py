"""The API suite against real workers: local processes on SQLite and on PostgreSQL, and a Dask cluster.

Each backend runs the same tests: a run from submission to histories, progress over SSE,
cancellation of running solves, a sweep whose table fills in, deletion, health.
"""

from __future__ import annotations

import os
import signal
import socket
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient

from railcomfort.service import create_app
from railcomfort.service.settings import Settings
from railcomfort.service.store import storage

from .helpers import FAST, MEDIUM, SLOW, WITH_LOCATIONS, Api, sse_events

BACKENDS = [
    pytest.param("sqlite-local", marks=pytest.mark.slow, id="sqlite-local"),
    pytest.param("postgres-local", marks=[pytest.mark.slow, pytest.mark.postgres], id="postgres-local"),
    pytest.param(
        "postgres-dask", marks=[pytest.mark.slow, pytest.mark.postgres, pytest.mark.dask], id="postgres-dask"
    ),
]


@pytest.fixture(scope="module", params=BACKENDS)
def backend(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[tuple[str, Api]]:
    name: str = request.param
    data = tmp_path_factory.mktemp(name)
    overrides: dict = {"workers": 2}
    if name.startswith("postgres"):
        overrides["database_url"] = request.getfixturevalue("postgres_database")(f"service_{name}")
    if name.endswith("dask"):
        overrides["dask_scheduler"] = request.getfixturevalue("dask_scheduler")
    settings = Settings(data_dir=data, **overrides)
    with TestClient(create_app(settings)) as client:
        yield name, Api(client)


def test_health_names_the_backend(backend: tuple[str, Api]) -> None:
    name, api = backend
    body = api.c.get("/api/health").json()
    assert body["status"] == "ok"
    assert body["database"] == ("postgresql" if name.startswith("postgres") else "sqlite")
    assert body["executor"] == ("dask" if name.endswith("dask") else "local")
    assert body["workers"] == 2


def test_a_run_from_submission_to_histories(backend: tuple[str, Api]) -> None:
    _, api = backend
    run = api.submit(FAST)
    assert run["status"] == "queued"
    done = api.wait(run["id"], timeout=180)
    assert done["status"] == "succeeded", done["error"]
    assert done["progress"] == 1.0 and done["attempts"] == 1
    assert done["created_at"] <= done["started_at"] <= done["finished_at"]
    summary = done["summary"]
    assert summary["bridge"]["dynamic_amplification"][0] > 1.0  # a real solve, Frýba's DAF ≈ 1.73
    assert summary["cost"]["steps"] == done["points"] - 1
    signals = done["signals"]
    assert signals[:2] == ["time", "position"] and "bridge_midspan_displacement_1" in signals

    h = api.c.get(
        f"/api/runs/{run['id']}/histories?signals=bridge_midspan_displacement_1,position&max_points=150"
    )
    assert h.status_code == 200, h.text
    body = h.json()
    assert (
        130 <= body["points"] <= 150 and body["total_points"] == done["points"] and body["method"] == "lttb"
    )
    assert len(body["time"]) == len(body["signals"]["position"]) == body["points"]
    disp = np.array(body["signals"]["bridge_midspan_displacement_1"])
    assert np.abs(disp).max() > 1e-4  # the beam deflects under the force [m]

    csv = api.c.get(f"/api/runs/{run['id']}/histories.csv")
    lines = csv.text.splitlines()
    header = lines[0].split(",")
    assert [h.split(" [")[0] for h in header] == signals and len(lines) == done["points"] + 1
    assert "bridge_midspan_displacement_1 [m]" in header and header[0] == "time [s]"
    full_disp = np.array(
        [float(r.split(",")[signals.index("bridge_midspan_displacement_1")]) for r in lines[1:]]
    )
    assert np.abs(full_disp).max() == np.abs(disp).max()  # thinning keeps each signal's extremes
    assert api.c.get(f"/api/runs/{run['id']}/signals").json()["signals"] == signals
    assert run["id"] in [r["id"] for r in api.c.get("/api/runs?status=succeeded").json()["data"]]


def test_progress_streams_over_sse(backend: tuple[str, Api]) -> None:
    _, api = backend
    # a run whose time loop lasts seconds, many of the monitor's 0.2 s ticks: at 8 m/s the loop took
    # about 0.2 s, and a run could end between two ticks, its stream showing progress 0 until done
    run = api.submit(SLOW)
    events = list(sse_events(api.c, f"/api/runs/{run['id']}/events", timeout=240))
    kinds = [e for e, _ in events]
    assert kinds[-2:] == ["result", "end"] and events[-1][1] == {"status": "succeeded"}
    states = [d for e, d in events if e == "run"]
    assert states[-1]["status"] == "succeeded" and states[-1]["progress"] == 1.0
    running = [s["progress"] for s in states if s["status"] == "running"]
    assert any(0 < p < 1 for p in running), running  # progress while the kernel runs
    assert running == sorted(running)
    # a finished run's stream gives the final state and its result, and ends at once
    again = list(sse_events(api.c, f"/api/runs/{run['id']}/events", timeout=10))
    assert [e for e, _ in again] == ["run", "result", "end"]


def test_cancel_stops_running_solves_and_frees_the_workers(backend: tuple[str, Api]) -> None:
    _, api = backend
    slow = [api.submit(SLOW)["id"] for _ in range(2)]  # both workers busy for several seconds
    for run_id in slow:
        api.wait_running(run_id, timeout=180)
    fast = api.submit(FAST)["id"]
    t0 = time.monotonic()
    for run_id in slow:
        r = api.c.post(f"/api/runs/{run_id}/cancel")
        assert r.status_code == 202 and r.json()["status"] == "cancelled"
    done = api.wait(fast, timeout=60)
    freed = time.monotonic() - t0
    assert done["status"] == "succeeded"
    # a slow run takes several seconds; the queued fast run got a worker long before that
    assert freed < 4.0, f"the queued run waited {freed:.1f} s after the cancels"
    for run_id in slow:
        run = api.run(run_id)
        assert run["status"] == "cancelled" and run["progress"] < 1.0 and run["summary"] is None
        assert api.c.delete(f"/api/runs/{run_id}").status_code == 204
        assert api.c.get(f"/api/runs/{run_id}").status_code == 404


def test_a_sweep_fills_its_table_and_deletes_cleanly(backend: tuple[str, Api]) -> None:
    _, api = backend
    r = api.c.post(
        "/api/sweeps",
        json={
            "preset": WITH_LOCATIONS,
            "speeds": [20.0, 27.5],
            "abruptness": [0.0, 0.001],
            "placements": ["peak"],
        },
    )
    assert r.status_code == 202, r.text
    sweep = r.json()
    assert sweep["total"] == 4 and len(sweep["runs"]) == 4
    events = list(sse_events(api.c, f"/api/sweeps/{sweep['id']}/events", timeout=240))
    assert events[-1] == ("end", {"status": "succeeded"})
    done = [d["done"] for e, d in events if e == "sweep"]
    assert done == sorted(done) and done[-1] == 4
    body = api.c.get(f"/api/sweeps/{sweep['id']}").json()
    assert body["status"] == "succeeded" and body["done"] == body["total"] == 4 and body["progress"] == 1.0
    curves = {(c["location"], c["abruptness"]): c for c in body["curves"]}
    assert set(curves) == {("car_body", 0.0), ("car_body", 0.001)}
    for c in curves.values():
        assert all(v is not None and v > 0 for v in c["max_abs_acceleration"] + c["sperling"])
    assert body["worst_location"] == ["car_body", "car_body"]
    # the curves are the children's own summaries
    child = api.run(body["points"][1]["run_id"])
    assert child["case"]["simulation"]["speed"] == 27.5
    assert curves[("car_body", 0.0)]["sperling"][1] == child["summary"]["locations"]["car_body"]["sperling"]
    data_dir = api.c.app.state.settings.data_path
    assert all(storage.run_dir(data_dir, i).exists() for i in body["runs"])
    assert api.c.delete(f"/api/sweeps/{sweep['id']}").status_code == 204
    assert api.c.get(f"/api/sweeps/{sweep['id']}").status_code == 404
    assert all(api.c.get(f"/api/runs/{i}").status_code == 404 for i in body["runs"])
    assert not any(storage.run_dir(data_dir, i).exists() for i in body["runs"])


def test_stopping_a_sweep_keeps_finished_points_and_frees_the_workers(backend: tuple[str, Api]) -> None:
    _, api = backend
    sweep = api.c.post("/api/sweeps", json={**FAST, "speeds": [100.0]}).json()
    first = api.wait(sweep["runs"][0], timeout=120)
    assert first["status"] == "succeeded"
    slow = api.c.post(
        "/api/sweeps", json={**SLOW, "speeds": [2.0, 2.5, 3.0, 3.5], "name": "stop me", "tags": ["t1"]}
    ).json()
    api.wait_running(slow["runs"][0], timeout=180)
    r = api.c.post(f"/api/sweeps/{slow['id']}/cancel")
    assert r.status_code == 202, r.text
    fast = api.submit(FAST)["id"]
    t0 = time.monotonic()
    assert api.wait(fast, timeout=60)["status"] == "succeeded"
    assert time.monotonic() - t0 < 4.0  # the workers left the stopped sweep's solves
    body = api.c.get(f"/api/sweeps/{slow['id']}").json()
    assert body["status"] == "cancelled" and body["stopped"] is True
    assert body["cancelled"] == 4 and body["done"] == 0 and body["total"] == 4 and body["name"] == "stop me"
    assert all(api.run(i)["status"] == "cancelled" for i in slow["runs"])  # kept, not deleted


def test_deleting_a_running_sweep_cancels_its_points(backend: tuple[str, Api]) -> None:
    _, api = backend
    body = {**SLOW, "speeds": [2.0, 2.5, 3.0]}
    sweep = api.c.post("/api/sweeps", json=body).json()
    api.wait_running(sweep["runs"][0], timeout=180)
    assert api.c.delete(f"/api/sweeps/{sweep['id']}").status_code == 204
    fast = api.submit(FAST)["id"]
    t0 = time.monotonic()
    assert api.wait(fast, timeout=60)["status"] == "succeeded"
    assert time.monotonic() - t0 < 4.0  # the workers left the deleted sweep's solves
    assert api.c.get(f"/api/runs?sweep_id={sweep['id']}").json()["count"] == 0


def test_the_data_dir_holds_parquet_per_run(backend: tuple[str, Api]) -> None:
    _, api = backend
    run = api.wait(api.submit(FAST)["id"], timeout=120)
    folder = storage.run_dir(api.c.app.state.settings.data_path, run["id"])
    files = sorted(p.name for p in Path(folder).iterdir())
    assert files == ["histories-1.parquet"]


def test_a_killed_worker_is_replaced_and_its_run_restarted(backend: tuple[str, Api]) -> None:
    name, api = backend
    run_id = api.submit(MEDIUM)["id"]
    api.wait_running(run_id, timeout=180)
    host, _, pid = api.run(run_id)["worker"].rpartition(":")
    assert host == socket.gethostname() and pid.isdigit()
    os.kill(int(pid), signal.SIGKILL)  # the worker process dies mid-solve (OOM killer, crash)
    done = api.wait(run_id, timeout=240)
    assert done["status"] == "succeeded", done["error"]
    assert done["attempts"] == 2 and done["worker"] != f"{host}:{pid}"
    assert api.wait(api.submit(FAST)["id"], timeout=120)["status"] == "succeeded"  # the pool works again
