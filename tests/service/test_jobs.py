"""The job and the dispatcher: claims, idempotency, cancellation, recovery of lost workers."""

from __future__ import annotations

import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from datetime import timedelta
from pathlib import Path

import pytest

from railcomfort import presets
from railcomfort.service.api.cases import resolve
from railcomfort.service.jobs.dispatcher import Dispatcher, pid_alive
from railcomfort.service.jobs.worker import execute_run
from railcomfort.service.settings import Settings
from railcomfort.service.store import repository as repo
from railcomfort.service.store import storage
from railcomfort.service.store.db import Database, RunRow

from .helpers import SLOW, RecordingExecutor


@pytest.fixture
def env(tmp_path: Path) -> tuple[Database, Settings]:
    settings = Settings(data_dir=tmp_path, workers=1, heartbeat_timeout=30, max_attempts=3)
    db = Database(settings.db_url)
    db.migrate()
    yield db, settings
    db.dispose()


def _queued(db: Database, case: dict | None = None) -> str:
    row = repo.new_run(case or presets.get("moving-force-benchmark").model_dump(mode="json"))
    repo.insert_run(db, row)
    return row.id


def _set(db: Database, run_id: str, **values) -> None:
    with db.write() as s:
        row = s.get(RunRow, run_id)
        for k, v in values.items():
            setattr(row, k, v)


def test_the_job_runs_once_and_is_idempotent(env: tuple[Database, Settings]) -> None:
    db, settings = env
    run_id = _queued(db)
    assert execute_run(run_id, settings.db_url, str(settings.data_path)) == "succeeded"
    row = repo.run_detail(db, run_id)
    assert row.status == "succeeded" and row.attempt == 1 and row.progress == 1.0
    assert row.summary["bridge"]["max_midspan_displacement"] and row.points == len(
        storage.read_columns(storage.histories_path(settings.data_path, row.histories_file), ["time"])["time"]
    )
    assert row.signals[:2] == ["time", "position"] and row.worker.endswith(
        ":" + str(__import__("os").getpid())
    )
    # a second delivery of the same job (re-submission, executor retry) changes nothing
    assert execute_run(run_id, settings.db_url, str(settings.data_path)) == "skipped"
    again = repo.run_detail(db, run_id)
    assert again.attempt == 1 and again.finished_at == row.finished_at
    assert execute_run("0" * 16, settings.db_url, str(settings.data_path)) == "skipped"  # deleted run


def test_a_failed_solve_records_the_error(env: tuple[Database, Settings]) -> None:
    db, settings = env
    case = resolve(
        None,
        "moving-force-benchmark",
        {"irregularity": {"spectrum": "measured", "profile": {"x": [0, 1], "r": [0, 0]}}},
    )
    run_id = _queued(db, case.model_dump(mode="json"))
    assert execute_run(run_id, settings.db_url, str(settings.data_path)) == "failed"
    row = repo.run_detail(db, run_id)
    assert row.status == "failed" and "irregularity.profile" in row.error and "cover" in row.error
    assert row.histories_file is None


def test_cancel_flag_stops_the_solve_within_a_second(env: tuple[Database, Settings]) -> None:
    db, settings = env
    case = resolve(None, SLOW["preset"], SLOW["overrides"])
    run_id = _queued(db, case.model_dump(mode="json"))
    out: list[str] = []
    worker = threading.Thread(
        target=lambda: out.append(execute_run(run_id, settings.db_url, str(settings.data_path)))
    )
    worker.start()
    deadline = time.monotonic() + 60
    while not (repo.run_detail(db, run_id).progress > 0.02):
        assert time.monotonic() < deadline and worker.is_alive(), "the solve never made progress"
        time.sleep(0.02)
    t0 = time.monotonic()
    assert repo.cancel_run(db, run_id)
    worker.join(timeout=5)
    stopped = time.monotonic() - t0
    assert out == ["cancelled"] and stopped < 1.0, (out, stopped)
    row = repo.run_detail(db, run_id)
    assert row.status == "cancelled" and row.progress < 0.9 and row.histories_file is None
    assert not storage.run_dir(settings.data_path, run_id).exists()


def test_a_late_result_of_a_superseded_attempt_is_dropped(env: tuple[Database, Settings]) -> None:
    db, _ = env
    run_id = _queued(db)
    first = repo.claim(db, run_id, "a:1")
    assert first is not None and repo.claim(db, run_id, "b:2") is None  # only one worker gets it
    assert repo.requeue(db, run_id, first.attempt)  # presumed dead
    second = repo.claim(db, run_id, "b:2")
    assert second is not None and second.attempt == 2
    assert not repo.heartbeat(db, run_id, first.attempt, 0.5)  # the old attempt is told to stop
    assert not repo.finish(db, run_id, first.attempt, "succeeded", summary={})
    assert repo.finish(db, run_id, second.attempt, "succeeded", summary={"ok": True})
    assert repo.run_detail(db, run_id).summary == {"ok": True}


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    assert not pid_alive(p.pid)
    return p.pid


def test_recovery_requeues_lost_work_and_leaves_live_work(env: tuple[Database, Settings]) -> None:
    db, settings = env
    host = socket.gethostname()
    now = repo.utcnow()
    ids = {name: _queued(db) for name in ("queued", "dead", "stale", "live", "elsewhere", "exhausted")}
    for name in ("dead", "stale", "live", "elsewhere", "exhausted"):
        assert repo.claim(db, ids[name], "x:1") is not None
    _set(db, ids["dead"], worker=f"{host}:{_dead_pid()}", heartbeat_at=now)
    _set(db, ids["stale"], worker="otherhost:1", heartbeat_at=now - timedelta(seconds=300))
    _set(db, ids["live"], worker=f"{host}:{__import__('os').getpid()}", heartbeat_at=now)
    _set(db, ids["elsewhere"], worker="otherhost:1", heartbeat_at=now)
    _set(db, ids["exhausted"], worker=f"{host}:{_dead_pid()}", heartbeat_at=now, attempt=3, lost=2)
    executor = RecordingExecutor()
    dispatcher = Dispatcher(db, settings, executor)
    assert dispatcher.recover() == 3
    assert sorted(executor.submitted) == sorted([ids["queued"], ids["dead"], ids["stale"]])
    assert repo.run_detail(db, ids["dead"]).status == "queued"
    assert repo.run_detail(db, ids["live"]).status == "running"
    assert repo.run_detail(db, ids["elsewhere"]).status == "running"
    exhausted = repo.run_detail(db, ids["exhausted"])
    assert exhausted.status == "failed" and "3 attempts" in exhausted.error
    # in flight: not submitted twice
    assert dispatcher.recover() == 0 and len(executor.submitted) == 3
    dispatcher._on_done(ids["queued"], RuntimeError("lost by the executor"))
    assert dispatcher.recover() == 1 and executor.submitted[-1] == ids["queued"]


class _Strangers(RecordingExecutor):
    """A local executor that started none of the workers named in the database (a new life)."""

    def owns(self, worker: str | None) -> bool:
        return False


def test_a_crash_of_the_whole_service_is_never_charged_to_a_run(env: tuple[Database, Settings]) -> None:
    db, settings = env
    host = socket.gethostname()
    run_id = _queued(db)
    # ten lives of the service, each killed while a worker of its own was on this run
    for life in range(10):
        claim = repo.claim(db, run_id, f"{host}:{_dead_pid()}")
        assert claim is not None and claim.attempt == life + 1
        dispatcher = Dispatcher(db, settings, _Strangers())
        assert dispatcher.recover() == 1
        row = repo.run_detail(db, run_id)
        assert (row.status, row.lost) == ("queued", 0), (life, row.status, row.error)
    # the same loss under the executor that started the worker is the run's own: charged
    claim = repo.claim(db, run_id, f"{host}:{_dead_pid()}")
    Dispatcher(db, settings, RecordingExecutor()).recover()
    assert repo.run_detail(db, run_id).lost == 1


def test_migrations_upgrade_a_database_made_before_them(tmp_path: Path) -> None:
    import sqlite3

    db = Database(f"sqlite:///{tmp_path / 'old.db'}")
    db.migrate("0001")
    con = sqlite3.connect(tmp_path / "old.db")
    con.execute("DROP TABLE alembic_version")  # the first schema, as create_all made it
    con.execute(
        'INSERT INTO runs (id, status, progress, created_at, updated_at, "case", attempt) '
        "VALUES ('00000000000000aa', 'succeeded', 1, '2026-01-01', '2026-01-01', ?, 1)",
        ('{"simulation": {"speed": 33.0}, "vehicle": {"type": "car"}}',),
    )
    con.commit()
    con.close()
    db.dispose()
    db = Database(f"sqlite:///{tmp_path / 'old.db'}")
    db.migrate()
    row = repo.run_detail(db, "00000000000000aa")
    assert row.lost == 0 and row.brief["simulation"]["speed"] == 33.0
    db.dispose()


def _sweep(db: Database, cases: list, speeds: list[float]) -> list[str]:
    """Queued runs of one sweep, one per case, at the given speeds (their sweep keys)."""
    sweep = repo.new_sweep(cases[0], sorted(set(speeds)), [0.0], ["peak"], total=len(cases))
    runs = [
        repo.new_run(
            case,
            sweep_id=sweep.id,
            sweep_index=i,
            sweep_key={"speed": speed, "abruptness": 0.0, "placement": "peak", "sample": i},
        )
        for i, (case, speed) in enumerate(zip(cases, speeds))
    ]
    repo.insert_sweep(db, sweep, runs)
    return [r.id for r in runs]


def _without_cost(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in ("cost", "warnings")}


def test_a_sweeps_first_attempts_are_solved_together_with_the_results_of_single_runs(
    env: tuple[Database, Settings],
) -> None:
    import railcomfort as rc

    db, settings = env
    url, data = settings.db_url, str(settings.data_path)
    base = presets.get("paper-example")
    cases = [base.updated({"simulation.speed": 40.0, "irregularity.seed": seed}) for seed in (1, 2, 3, 4)]
    other = base.updated({"simulation.speed": 60.0})
    ids = _sweep(db, [c.model_dump(mode="json") for c in [*cases, other]], [40.0] * 4 + [60.0])
    # the first job takes its sweep's other first-attempt runs, those at its speed first
    assert execute_run(ids[0], url, data, 4) == "succeeded"
    rows = [repo.run_detail(db, i) for i in ids]
    assert [r.status for r in rows] == ["succeeded"] * 4 + ["queued"]
    assert len({r.worker for r in rows[:4]}) == 1 and all(r.attempt == 1 for r in rows[:4])
    assert max(r.started_at for r in rows[:4]) < min(r.finished_at for r in rows[:4])  # together
    assert execute_run(ids[1], url, data, 4) == "skipped"  # its own job comes later and finds it done
    for case, row in zip(cases, rows):
        single = rc.simulate(case)
        assert _without_cost(row.summary) == _without_cost(repo.finite_json(single.summary))  # bit for bit
        stored = storage.read_columns(
            storage.histories_path(settings.data_path, row.histories_file), ["time"]
        )
        assert row.points == len(stored["time"]) == len(single.histories["time"])
    assert execute_run(ids[4], url, data, 4) == "succeeded"  # alone: nothing else is queued


def test_a_run_on_a_later_attempt_runs_alone_and_takes_no_others(env: tuple[Database, Settings]) -> None:
    # a run whose worker died may be what killed it: it runs alone, so that its sweep's other
    # runs are not lost with it again
    db, settings = env
    case = presets.get("moving-force-benchmark").model_dump(mode="json")
    ids = _sweep(db, [case] * 3, [20.0] * 3)
    first = repo.claim(db, ids[0], "gone:1")
    assert first is not None and repo.requeue(db, ids[0], first.attempt)  # its worker died
    assert execute_run(ids[0], settings.db_url, str(settings.data_path), 16) == "succeeded"
    assert [repo.run_detail(db, i).status for i in ids] == ["succeeded", "queued", "queued"]
    assert repo.run_detail(db, ids[0]).attempt == 2
    assert execute_run(ids[1], settings.db_url, str(settings.data_path), 1) == "succeeded"  # batch 1: alone
    assert repo.run_detail(db, ids[2]).status == "queued"


def test_a_batch_takes_no_more_runs_than_the_memory_of_their_histories_allows(
    env: tuple[Database, Settings],
) -> None:
    from railcomfort import Case
    from railcomfort.solver.system import estimate

    db, settings = env
    case = presets.get("moving-force-benchmark").model_dump(mode="json")
    one = storage.histories_memory(estimate(Case.model_validate(case)))
    ids = _sweep(db, [case] * 5, [20.0] * 5)
    # room for the run's own histories and two more
    assert execute_run(ids[0], settings.db_url, str(settings.data_path), 16, 3.5 * one) == "succeeded"
    rows = [repo.run_detail(db, i) for i in ids]
    assert [r.status for r in rows] == ["succeeded"] * 3 + ["queued"] * 2
    # the others went back as they were: their own jobs claim them as first attempts
    assert [r.attempt for r in rows[3:]] == [0, 0] and all(r.worker is None for r in rows[3:])


def test_a_batch_fails_an_invalid_point_alone_and_solves_the_others(env: tuple[Database, Settings]) -> None:
    # a stored case that no longer validates (a schema changed under a queued sweep, say) fails
    # its own run, with the field named, and the batch's other points are solved
    db, settings = env
    case = presets.get("moving-force-benchmark").model_dump(mode="json")
    bad = {**case, "simulation": {**case["simulation"], "speed": -5.0}}
    ids = _sweep(db, [case, bad, case], [20.0] * 3)
    assert execute_run(ids[0], settings.db_url, str(settings.data_path), 16) == "succeeded"
    rows = [repo.run_detail(db, i) for i in ids]
    assert [r.status for r in rows] == ["succeeded", "failed", "succeeded"]
    assert "speed" in rows[1].error and len({r.worker for r in rows}) == 1


_BLAS_OF_A_LOCAL_WORKER = """
from threadpoolctl import threadpool_info, threadpool_limits
from railcomfort.service.jobs import worker

def blas():
    return max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")

threadpool_limits(limits=4, user_api="blas")  # what a process has on a machine of 4 cores or more
before = blas()
worker.init_process("warning")  # what the executor runs in each local worker process it starts
print(before, blas())
"""


def test_a_local_worker_solves_with_one_blas_thread() -> None:
    # OpenBLAS woke a thread per core for each run's small products, and the two workers' threads
    # fought the solves for the cores: the 216-point sweep took 12.0 s against 7.1 s
    out = subprocess.run(
        [sys.executable, "-c", _BLAS_OF_A_LOCAL_WORKER], capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == ["4", "1"]


def test_a_job_in_a_dask_workers_process_solves_with_one_blas_thread_and_gives_it_back(
    env: tuple[Database, Settings], monkeypatch: pytest.MonkeyPatch
) -> None:
    # a Dask worker's process is not the service's: the job sets one BLAS thread while it solves
    # and leaves the process as it found it (the study's remote chunks do the same)
    from threadpoolctl import threadpool_info, threadpool_limits

    import railcomfort.solver as solver

    def blas() -> int:
        return max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")

    db, settings = env
    seen = []
    simulate = solver.simulate
    monkeypatch.setattr(solver, "simulate", lambda *a, **k: (seen.append(blas()), simulate(*a, **k))[1])
    with threadpool_limits(limits=4, user_api="blas"):
        assert blas() == 4
        assert execute_run(_queued(db), settings.db_url, str(settings.data_path)) == "succeeded"
        assert seen and set(seen) == {1}  # the kernels' warm-up and the run
        assert blas() == 4


@pytest.fixture(params=["sqlite", "postgres"])
def either_db(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Database]:
    """A migrated, empty database on SQLite, then on the session's PostgreSQL server."""
    name = request.function.__name__[:40]
    url = (
        f"sqlite:///{tmp_path / 'jobs.db'}"
        if request.param == "sqlite"
        else request.getfixturevalue("postgres_database")(name)
    )
    db = Database(url)
    db.migrate()
    yield db
    db.dispose()


def test_a_batchs_heartbeat_stops_exactly_the_runs_no_longer_its_own(either_db: Database) -> None:
    # one beat for a batch's runs (two statements whatever their number): a run cancelled, taken
    # again by another attempt or deleted is told to stop, and only its own rows are written
    db = either_db
    names = ("ours", "also_ours", "cancelled", "taken_again", "deleted")
    ids = {name: _queued(db) for name in names}
    claims = {name: repo.claim(db, ids[name], "here:1") for name in names}
    assert repo.cancel_run(db, ids["cancelled"])
    assert repo.requeue(db, ids["taken_again"], claims["taken_again"].attempt)
    again = repo.claim(db, ids["taken_again"], "there:2")
    assert again is not None and again.attempt == 2
    assert repo.delete_run(db, ids["deleted"])

    def rows() -> dict[str, dict | None]:
        with db.read() as s:
            found = {name: s.get(RunRow, ids[name]) for name in names}
            keep = ("status", "attempt", "worker", "progress", "heartbeat_at", "updated_at")
            return {n: None if r is None else {k: getattr(r, k) for k in keep} for n, r in found.items()}

    before = rows()
    time.sleep(0.01)
    beats = [(ids[name], claims[name].attempt, p) for name, p in zip(names, (0.5, 1.7, 0.6, 0.7, 0.8))]
    assert repo.heartbeats(db, beats) == {ids["cancelled"], ids["taken_again"], ids["deleted"]}
    after = rows()
    assert after["ours"]["progress"] == 0.5 and after["also_ours"]["progress"] == 1.0  # clamped
    for name in ("ours", "also_ours"):
        assert after[name]["heartbeat_at"] > before[name]["heartbeat_at"]
        assert after[name]["updated_at"] > before[name]["updated_at"]
    assert after["cancelled"] == before["cancelled"] and after["cancelled"]["status"] == "cancelled"
    assert after["taken_again"] == before["taken_again"]  # the other attempt's row, untouched
    assert after["deleted"] is None
    assert repo.heartbeats(db, []) == set()


def test_a_batch_claims_only_untried_queued_points_its_speed_first_in_grid_order(either_db: Database) -> None:
    # one transaction claims them all: a point another worker runs, a point back in the queue
    # after a lost attempt (it runs alone) and a cancelled one are left; the limit holds
    db = either_db
    case = presets.get("moving-force-benchmark").model_dump(mode="json")
    speeds = [20.0, 30.0, 20.0, 30.0, 20.0, 30.0, 20.0, 30.0]
    ids = _sweep(db, [case] * len(speeds), speeds)
    assert repo.claim(db, ids[2], "other:1") is not None  # running elsewhere
    lost = repo.claim(db, ids[4], "other:1")
    assert repo.requeue(db, ids[4], lost.attempt)  # queued again, on its second attempt
    assert repo.cancel_run(db, ids[5])
    sweep_id = repo.run_detail(db, ids[0]).sweep_id
    got = repo.claim_siblings(db, sweep_id, "here:1", 4, 30.0)
    assert [run_id for run_id, _ in got] == [ids[1], ids[3], ids[7], ids[0]]
    assert all(c.attempt == 1 and c.sweep_id == sweep_id and c.case == case for _, c in got)
    for run_id, _ in got:
        row = repo.run_detail(db, run_id)
        assert row.status == "running" and row.worker == "here:1" and row.attempt == 1
    assert [r.status for r in (repo.run_detail(db, ids[i]) for i in (2, 4, 5, 6))] == [
        "running", "queued", "cancelled", "queued"
    ]  # fmt: skip
    assert repo.run_detail(db, ids[2]).worker == "other:1"
    assert [run_id for run_id, _ in repo.claim_siblings(db, sweep_id, "here:1", 4, 30.0)] == [ids[6]]
    assert repo.claim_siblings(db, sweep_id, "here:1", 4, 30.0) == []
