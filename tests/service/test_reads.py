"""Reads that scale (issue 11 item 5) and the interactive routes: the run resource without the measured
profile, cached answers that still show every change, the interactive lane, what-if sessions, the
comfort-index registry (TestClient; an executor that runs nothing; a real database)."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient

from railcomfort import presets
from railcomfort.comfort import registry_public
from railcomfort.service import create_app
from railcomfort.service.api.routers.whatif import KEEP
from railcomfort.service.settings import Settings
from railcomfort.service.store import repository as repo
from railcomfort.service.store.db import Database
from railcomfort.service.store.readcache import LIST_STALE
from railcomfort.study import TABLE_INDICES

from .helpers import FAST, SLOW, Factory, RecordingExecutor

PROFILE_POINTS = 450_000


def _profile_body() -> dict:
    length = presets.get("paper-example").line_length
    x = np.linspace(0.0, length + 5.0, PROFILE_POINTS)
    r = 1e-3 * np.sin(2 * np.pi * x / 7.3)
    return {
        "preset": "paper-example",
        "overrides": {
            "irregularity": {"spectrum": "measured", "profile": {"x": x.tolist(), "r": r.tolist()}}
        },
    }


def _worker_finishes(db: Database, run_id: str, status: str = "succeeded") -> None:
    """What a worker writes: claim, one heartbeat, the outcome."""
    claim = repo.claim(db, run_id, "elsewhere:1")
    assert claim is not None
    assert repo.heartbeat(db, run_id, claim.attempt, 0.5)
    assert repo.finish(db, run_id, claim.attempt, status, summary={"worst_location": "car_body"})


def test_the_run_resource_leaves_out_a_measured_profile(make_client: Factory) -> None:
    client, _ = make_client(max_body_bytes=64 * 2**20)
    body = _profile_body()
    created = client.post("/api/runs", json=body)
    assert created.status_code == 202, created.text[:500]
    run_id = created.json()["id"]
    assert len(created.content) < 100_000  # the 202 is small too
    r = client.get(f"/api/runs/{run_id}")
    assert r.status_code == 200
    assert len(r.content) < 100_000, len(r.content)  # was 6 MB and more
    run = r.json()
    assert run["case"]["irregularity"]["profile"] is None
    assert run["case"]["irregularity"]["spectrum"] == "measured"
    assert run["case_omitted"] == ["irregularity.profile"]
    assert run["links"]["case"] == f"/api/runs/{run_id}/case"
    full = client.get(f"/api/runs/{run_id}", params={"include": "case"}).json()
    assert len(full["case"]["irregularity"]["profile"]["x"]) == PROFILE_POINTS and full["case_omitted"] == []
    case = client.get(f"/api/runs/{run_id}/case").json()
    assert case == full["case"]
    assert case["irregularity"]["profile"]["r"][1] == pytest.approx(
        body["overrides"]["irregularity"]["profile"]["r"][1]
    )
    # the whole case replays: submitting it again is accepted
    again = client.post("/api/runs", json={"case": case})
    assert again.status_code == 202
    listing = client.get("/api/runs")
    assert listing.json()["count"] == 2 and len(listing.content) < 20_000


def test_a_run_without_a_profile_shows_its_whole_case(client: TestClient) -> None:
    run = client.post("/api/runs", json=FAST).json()
    got = client.get(f"/api/runs/{run['id']}").json()
    assert got["case"] == presets.get("moving-force-benchmark").model_dump(mode="json")
    assert got["case_omitted"] == []


def test_cached_answers_show_every_change_at_once(client: TestClient) -> None:
    db: Database = client.app.state.db
    run_id = client.post("/api/runs", json=FAST).json()["id"]
    for _ in range(3):  # warm the cache
        assert client.get(f"/api/runs/{run_id}").json()["status"] == "queued"
        assert client.get("/api/runs").json()["data"][0]["status"] == "queued"
    claim = repo.claim(db, run_id, "elsewhere:1")  # another process writes: the run shows it at once
    assert client.get(f"/api/runs/{run_id}").json()["status"] == "running"
    assert _listed(client, lambda r: r["status"] == "running")  # a list within LIST_STALE
    repo.heartbeat(db, run_id, claim.attempt, 0.25)
    assert client.get(f"/api/runs/{run_id}").json()["progress"] == 0.25
    assert _listed(client, lambda r: r["progress"] == 0.25)
    repo.finish(db, run_id, claim.attempt, "succeeded", summary={"worst_location": "car_body"})
    run = client.get(f"/api/runs/{run_id}").json()
    assert run["status"] == "succeeded" and run["summary"] == {"worst_location": "car_body"}
    second = client.post("/api/runs", json=FAST).json()["id"]
    listing = client.get("/api/runs").json()
    assert listing["count"] == 2 and listing["data"][0]["id"] == second
    assert client.get("/api/runs", params={"status": "queued"}).json()["count"] == 1
    repo.delete_run(db, run_id)  # deleted by another process: gone at once
    assert client.get(f"/api/runs/{run_id}").status_code == 404
    deadline = time.monotonic() + 5 * LIST_STALE
    while client.get("/api/runs").json()["count"] != 1:
        assert time.monotonic() < deadline
        time.sleep(0.05)
    assert client.delete(f"/api/runs/{second}").status_code == 204
    assert client.get(f"/api/runs/{second}").status_code == 404
    assert client.get("/api/runs").json() == {"data": [], "count": 0}


def _listed(client: TestClient, ok: Callable[[dict], bool]) -> bool:
    """The newest listed run satisfies ``ok`` within a few LIST_STALE (a list may be that old)."""
    deadline = time.monotonic() + 5 * LIST_STALE
    while not ok(client.get("/api/runs").json()["data"][0]):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def test_short_standalone_runs_take_the_interactive_lane(make_client: Factory) -> None:
    client, executor = make_client()
    fast = client.post("/api/runs", json=FAST).json()
    slow = client.post("/api/runs", json=SLOW).json()
    sweep = client.post("/api/sweeps", json={**FAST, "speeds": [10, 20]}).json()
    assert fast["lane"] == "interactive" and slow["lane"] == "normal"
    assert executor.priority == [fast["id"]]
    assert set(sweep["runs"]) <= set(executor.submitted) and not set(sweep["runs"]) & set(executor.priority)


def test_the_interactive_lane_survives_a_restart(tmp_path: Path) -> None:
    """The lane is stored with the run: a run queued by an earlier life is re-submitted to it."""
    settings = Settings(data_dir=tmp_path, workers=1)
    with TestClient(create_app(settings, executor=RecordingExecutor())) as c:
        fast = c.post("/api/runs", json=FAST).json()["id"]
        slow = c.post("/api/runs", json=SLOW).json()["id"]
    executor = RecordingExecutor()
    with TestClient(create_app(settings, executor=executor)):
        assert set(executor.submitted) == {fast, slow} and executor.priority == [fast]


def test_a_newer_whatif_value_cancels_the_previous_rerun(make_client: Factory) -> None:
    client, executor = make_client()
    body = {"session": "tab-1", "preset": "paper-example", "overrides": {"simulation.speed": 20}}
    first = client.post("/api/whatif", json=body)
    assert first.status_code == 202, first.text
    first = first.json()
    assert first["lane"] == "interactive" and first["whatif_session"] == "tab-1" and first["cancelled"] == []
    second = client.post("/api/whatif", json={**body, "overrides": {"simulation.speed": 25}}).json()
    assert second["cancelled"] == [first["id"]]
    assert client.get(f"/api/runs/{first['id']}").json()["status"] == "cancelled"
    assert client.get(f"/api/runs/{second['id']}").json()["case"]["simulation"]["speed"] == 25
    other = client.post("/api/whatif", json={**body, "session": "tab-2"}).json()  # another view
    assert other["cancelled"] == []
    assert client.get(f"/api/runs/{second['id']}").json()["status"] == "queued"
    assert executor.priority == [first["id"], second["id"], other["id"]]
    # re-runs stay out of the list until kept
    assert client.get("/api/runs").json()["count"] == 0
    session = client.get("/api/runs", params={"whatif_session": "tab-1"}).json()
    assert [r["id"] for r in session["data"]] == [second["id"], first["id"]]
    kept = client.post(f"/api/runs/{second['id']}/keep", json={"name": "speed 25"})
    assert kept.status_code == 200, kept.text
    assert kept.json()["whatif_session"] is None and kept.json()["name"] == "speed 25"
    assert [r["id"] for r in client.get("/api/runs").json()["data"]] == [second["id"]]
    # a kept run is no longer the session's: a newer value leaves it alone
    third = client.post("/api/whatif", json=body).json()
    assert third["cancelled"] == [] and client.get(f"/api/runs/{second['id']}").json()["status"] == "queued"


def test_a_whatif_on_a_base_run_uses_its_whole_case(make_client: Factory) -> None:
    client, _ = make_client(max_body_bytes=64 * 2**20)
    base = client.post("/api/runs", json=_profile_body()).json()["id"]
    r = client.post(
        "/api/whatif", json={"session": "s", "base": base, "overrides": {"vehicle.secondary_damping": 7e4}}
    )
    assert r.status_code == 202, r.text[:300]
    case = client.get(f"/api/runs/{r.json()['id']}/case").json()
    assert len(case["irregularity"]["profile"]["x"]) == PROFILE_POINTS
    assert case["vehicle"]["secondary_damping"] == 7e4
    assert client.post("/api/whatif", json={"session": "s", "base": "0" * 16}).status_code == 404
    both = client.post("/api/whatif", json={"session": "s", "base": base, "preset": "paper-example"})
    assert both.status_code == 422 and both.json()["detail"][0]["field"] == "base"


def test_a_case_too_big_for_an_instant_run_is_refused_with_the_reason(client: TestClient) -> None:
    r = client.post("/api/whatif", json={"session": "s", **SLOW})
    assert r.status_code == 413, r.text
    body = r.json()
    assert "RAILCOMFORT_INSTANT_MAX_WORK" in body["detail"] and "POST /api/runs" in body["detail"]
    fields = {f["field"]: f for f in body["fields"]}
    assert "simulation.speed" in fields and fields["simulation.speed"]["fits"] > 2.0
    # what the 413 says would fit, fits
    fits = client.post(
        "/api/whatif",
        json={
            "session": "s",
            **SLOW,
            "overrides": {**SLOW["overrides"], "simulation.speed": fields["simulation.speed"]["fits"] * 1.01},
        },
    )
    assert fits.status_code == 202, fits.text
    assert client.post("/api/runs", json=SLOW).status_code == 202  # as a normal run it is fine
    bad = client.post("/api/whatif", json={"session": "no spaces", **FAST})
    assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "session"


def test_a_session_keeps_its_newest_finished_reruns(client: TestClient) -> None:
    db: Database = client.app.state.db
    ids = []
    for k in range(KEEP + 3):
        run = client.post("/api/whatif", json={"session": "s", **FAST}).json()
        _worker_finishes(db, run["id"])
        ids.append(run["id"])
        if k >= KEEP:
            assert run["removed"] == [ids[k - KEEP]]
    left = [r["id"] for r in client.get("/api/runs", params={"whatif_session": "s"}).json()["data"]]
    assert left == ids[::-1][:KEEP]
    assert client.get(f"/api/runs/{ids[0]}").status_code == 404


def test_indices_are_the_registry(client: TestClient) -> None:
    r = client.get("/api/indices")
    assert r.status_code == 200
    body = r.json()
    expected = json.loads(json.dumps(registry_public()))
    assert body["count"] == len(expected) and body["data"] == expected
    names = {i["name"] for i in body["data"]}
    assert {"sperling", "max_abs_acceleration", "iso2631_wk_rms"} <= names


def _point_finishes(db: Database, run_id: str, value: float) -> None:
    """What a worker writes for a sweep point: claim, a heartbeat, the summary the table reads."""
    claim = repo.claim(db, run_id, "elsewhere:1")
    assert claim is not None
    assert repo.heartbeat(db, run_id, claim.attempt, 0.5)
    summary = {"locations": {"car_body": dict.fromkeys(TABLE_INDICES, value)}}
    assert repo.finish(db, run_id, claim.attempt, "succeeded", summary=summary)


def test_a_followed_sweep_is_not_rebuilt_at_every_change(client: TestClient, monkeypatch) -> None:
    """A dashboard follows a sweep by reading it again whenever a point finishes: the answer (every
    point, the table over the realisations) was rebuilt at every read, 0.45 s for 864 points, which
    took a core from the workers (an 864-point sweep 92 s watched against 46 s unwatched). While
    points are active, an answer is now served for a while whatever changed; the final answer is
    current at once and the same as a fresh build."""
    import railcomfort.service.api.routers.sweeps as sweeps_router
    import railcomfort.service.store.readcache as readcache

    builds = []
    table = sweeps_router.sweep_table
    monkeypatch.setattr(sweeps_router, "sweep_table", lambda *a, **k: builds.append(1) or table(*a, **k))
    monkeypatch.setattr(readcache, "SWEEP_STALE", 60.0)  # an active sweep's answer serves for 60 s
    db: Database = client.app.state.db
    body = {"preset": "sprung-mass-benchmark", "speeds": [10, 20], "samples": 3}
    sweep_id = client.post("/api/sweeps", json=body).json()["id"]
    builds.clear()  # the answer to the POST is built for it
    first = client.get(f"/api/sweeps/{sweep_id}").json()
    assert first["status"] == "queued" and len(builds) == 1
    children = repo.sweep_children(db, sweep_id, with_summaries=False)
    values = {}
    for n, child in enumerate(children[:-1]):
        values[child.id] = 0.1 * (n + 1)
        _point_finishes(db, child.id, values[child.id])
        assert client.get(f"/api/sweeps/{sweep_id}").json() == first  # within the 60 s: as it was
    assert len(builds) == 1
    values[children[-1].id] = 0.7
    _point_finishes(db, children[-1].id, 0.7)  # the last point: the sweep is final, shown at once
    final = client.get(f"/api/sweeps/{sweep_id}").json()
    assert final["status"] == "succeeded" and len(builds) == 2
    assert client.get(f"/api/sweeps/{sweep_id}").json() == final and len(builds) == 2  # unchanged: cached
    by_speed = {10.0: [], 20.0: []}
    for child in children:
        by_speed[child.key["speed"]].append(values[child.id])
    curve = final["curves"][0]
    assert curve["max_abs_acceleration"] == pytest.approx([np.mean(by_speed[10.0]), np.mean(by_speed[20.0])])
    assert curve["n"] == [3, 3]
    fresh = sweeps_router._public(db, repo.get_sweep(db, sweep_id)).model_dump(mode="json")
    assert final == fresh


def test_an_active_sweeps_answer_is_served_for_a_fifth_of_its_build_time_per_second(monkeypatch) -> None:
    """The bound of ``recent_sweep``: max(SWEEP_STALE, build seconds / SWEEP_REBUILD_SHARE)."""
    import railcomfort.service.store.readcache as readcache

    now = [1000.0]
    monkeypatch.setattr(readcache.time, "monotonic", lambda: now[0])
    reads = readcache.ReadCache()
    reads.put_sweep("quick", ("v", 1), 0.01, b"quick")  # built in 10 ms: served for SWEEP_STALE
    reads.put_sweep("slow", ("v", 1), 1.0, b"slow")  # built in 1 s: served for 1 / SHARE = 5 s
    assert readcache.SWEEP_REBUILD_SHARE == 0.2 and readcache.SWEEP_STALE == 1.0
    assert reads.sweep("quick", ("v", 1)) == b"quick" and reads.sweep("quick", ("v", 2)) is None
    now[0] += 0.9
    assert reads.recent_sweep("quick") == b"quick" and reads.recent_sweep("slow") == b"slow"
    now[0] += 0.2
    assert reads.recent_sweep("quick") is None and reads.recent_sweep("slow") == b"slow"
    now[0] += 3.8
    assert reads.recent_sweep("slow") == b"slow"
    now[0] += 0.2
    assert reads.recent_sweep("slow") is None
    reads.forget_sweep("slow")
    assert reads.sweep("slow", ("v", 1)) is None
