"""The job: solve one run (and, for a sweep's point on its first attempt, a batch of its sweep's
other queued points with it), in a worker process (local pool or Dask worker).

``execute_run(run_id, database_url, data_dir, batch, batch_memory)`` is the only function an
executor calls. It is idempotent: it claims the run first (queued → running, attempt + 1) and
does nothing if the run is gone, cancelled, finished or taken by another worker (a batch of
another job, say); every later write names its attempt, so a duplicate or late job can never
overwrite the accepted outcome. A monitor thread writes the kernel's progress and a heartbeat
every ``MONITOR_INTERVAL`` seconds (one transaction for a batch) and calls ``control.cancel()``
as soon as the row says the run is no longer this attempt's to finish (DELETE, sweep deletion,
re-queue).
"""

from __future__ import annotations

import logging
import math
import os
import socket
import threading
import time
from pathlib import Path
from typing import Any

from ..store import repository as repo
from ..store import storage
from ..store.db import Database

log = logging.getLogger("railcomfort.worker")

MONITOR_INTERVAL = 0.2  # [s]

_databases: dict[str, Database] = {}
_warm = False
_lock = threading.Lock()
_jobs = 0  # jobs in progress in this process
_orphaned = False  # a local worker whose service died
_local = False  # a local worker process (its own BLAS setting for life), not a Dask worker's


def worker_name() -> str:
    """``host:pid`` of this process; the service uses it to tell a dead local worker."""
    return f"{socket.gethostname()}:{os.getpid()}"


def database(url: str) -> Database:
    """One engine per database URL per process."""
    with _lock:
        db = _databases.get(url)
        if db is None:
            db = _databases[url] = Database(url)
        return db


def warm_up() -> None:
    """Load (or compile, once) the solver's kernels; once per process."""
    global _warm
    if _warm:
        return
    from railcomfort.solver import warm_up as solver_warm_up

    t0 = time.perf_counter()
    solver_warm_up()
    _warm = True
    log.info("solver kernels ready in %.1f s", time.perf_counter() - t0)


def init_process(log_level: str = "INFO") -> None:
    """Initializer of a local worker process: logging, one BLAS thread, then the kernels.

    One BLAS thread: OpenBLAS otherwise wakes a thread per core for each run's small products
    and the workers' threads fight the solves for the cores (the 216-point seed sweep through
    the service on 2 workers: 12.0 s against 7.1 s; a study's own workers do the same,
    :func:`railcomfort.study.runner.one_blas_thread`)."""
    global _local
    from railcomfort.study.runner import one_blas_thread

    logging.basicConfig(
        level=log_level.upper(), format="%(asctime)s %(levelname)s %(name)s[%(process)d] %(message)s"
    )
    one_blas_thread()
    _local = True
    threading.Thread(target=_watch_parent, args=(os.getppid(),), name="parent-watch", daemon=True).start()
    warm_up()


_Claimed = tuple[str, repo.Claim, Any]
"""A claimed run of a batch: its id, its claim and its validated Case (or the validation's error)."""


class _BatchMonitor(threading.Thread):
    """The heartbeat and progress of the runs of a batch, in one transaction every
    ``MONITOR_INTERVAL`` seconds; cancels a run's solve as soon as its row says it is no longer
    this attempt's (DELETE, sweep stop or deletion, re-queue)."""

    def __init__(self, db: Database, runs: dict[str, tuple[int, Any]]) -> None:
        super().__init__(name=f"monitor-batch-{len(runs)}", daemon=True)
        self.db, self.runs = db, runs  # run id → (attempt, SolveControl)
        self.stop_event = threading.Event()

    def run(self) -> None:
        while not self.stop_event.wait(MONITOR_INTERVAL):
            beats = [(rid, attempt, float(ctl.progress)) for rid, (attempt, ctl) in self.runs.items()]
            try:
                lost = repo.heartbeats(self.db, beats)
            except Exception as exc:  # noqa: BLE001 - a transient database error must not kill the solves
                log.warning("batch of %d runs: progress update failed: %s", len(beats), exc)
                continue
            for rid in lost:
                self.runs[rid][1].cancel()

    def stop(self) -> None:
        self.stop_event.set()
        self.join(timeout=5)


class _Monitor(threading.Thread):
    def __init__(self, db: Database, run_id: str, attempt: int) -> None:
        super().__init__(name=f"monitor-{run_id}", daemon=True)
        self.db, self.run_id, self.attempt = db, run_id, attempt
        self.control = None
        self.stop_event = threading.Event()
        self.lost = threading.Event()  # the run is no longer ours: stop the solve

    def run(self) -> None:
        while not self.stop_event.wait(MONITOR_INTERVAL):
            control = self.control
            progress = float(getattr(control, "progress", 0.0) or 0.0) if control is not None else 0.0
            try:
                ours = repo.heartbeat(self.db, self.run_id, self.attempt, progress)
            except Exception as exc:  # noqa: BLE001 - a transient database error must not kill the solve
                log.warning("run %s: progress update failed: %s", self.run_id, exc)
                continue
            if not ours:
                self.lost.set()
                if control is not None:
                    control.cancel()
                return

    def stop(self) -> None:
        self.stop_event.set()
        self.join(timeout=5)


def _describe(exc: BaseException) -> str:
    from railcomfort.errors import CaseError

    if isinstance(exc, CaseError):
        return f"invalid case: {exc.field}: {exc.message}"
    text = str(exc).strip() or repr(exc)
    return f"{type(exc).__name__}: {text}"


def execute_run(
    run_id: str, database_url: str, data_dir: str, batch: int = 1, batch_memory: float = math.inf
) -> str:
    """Solve run ``run_id`` and record the outcome; returns the final status (or 'skipped').

    A sweep's run on its first attempt takes up to ``batch − 1`` more queued first-attempt runs
    of its sweep, as many as the estimated memory of their histories together allows
    (``batch_memory`` [bytes], the service's cap on one run's), and solves them together in
    lockstep (:func:`_solve_batch`); their own jobs, when they come, find them taken and skip. A
    run on a later attempt (its worker died) runs alone and takes none: a run that kills its
    worker dies alone the next time, and the runs it shared a batch with lose one attempt at most."""
    global _jobs
    with _lock:
        _jobs += 1
    try:
        if _local:
            return _execute(run_id, database_url, data_dir, batch, batch_memory)
        from railcomfort.study.runner import lent_process

        with lent_process():  # a Dask worker's process: one BLAS thread while it solves, then as it was
            return _execute(run_id, database_url, data_dir, batch, batch_memory)
    finally:
        with _lock:
            _jobs -= 1
            if _orphaned and _jobs == 0:
                os._exit(0)


def _execute(run_id: str, database_url: str, data_dir: str, batch: int, batch_memory: float) -> str:
    """:func:`execute_run`'s work, in a process set up for it."""
    db = database(database_url)
    claim = repo.claim(db, run_id, worker_name())
    if claim is None:
        return "skipped"
    attempt = claim.attempt
    if claim.sweep_id is not None and attempt == 1 and batch > 1:
        speed = (claim.sweep_key or {}).get("speed")
        siblings = repo.claim_siblings(db, claim.sweep_id, worker_name(), batch - 1, speed)
        if siblings:
            own = (run_id, claim, _validated(claim.case))
            mates = _within(db, own, [(rid, c, _validated(c.case)) for rid, c in siblings], batch_memory)
            if mates:
                return _solve_batch(db, [own, *mates], Path(data_dir))
    log.info("run %s: attempt %d started", run_id, attempt)
    monitor = _Monitor(db, run_id, attempt)
    monitor.start()
    try:
        return _solve_and_store(db, run_id, attempt, claim.case, Path(data_dir), monitor)
    finally:
        monitor.stop()


def _solve_and_store(
    db: Database, run_id: str, attempt: int, case_data: dict, data_dir: Path, monitor: _Monitor
) -> str:
    from railcomfort import Case
    from railcomfort.errors import SolveCancelled
    from railcomfort.solver import SolveControl, simulate

    try:
        warm_up()
        case = Case.model_validate(case_data)
        control = SolveControl()
        monitor.control = control
        if monitor.lost.is_set():
            raise SolveCancelled("cancelled before the solve started")
        t0 = time.perf_counter()
        result = simulate(case, control=control)
        wall = time.perf_counter() - t0
    except SolveCancelled:
        # the row already says cancelled (or is gone); this only covers a cancel from elsewhere
        repo.finish(db, run_id, attempt, "cancelled", error="cancelled")
        log.info("run %s: attempt %d cancelled", run_id, attempt)
        return "cancelled"
    except Exception as exc:
        log.exception("run %s: attempt %d failed", run_id, attempt)
        repo.finish(db, run_id, attempt, "failed", error=_describe(exc))
        return "failed"

    return _outcome(db, run_id, attempt, case, result, wall, data_dir)


def _validated(case: dict) -> Any:
    """The run's Case, or the exception its validation raised (the run then fails in the batch,
    as it would alone); each claimed case of a batch is validated once."""
    from railcomfort import Case

    try:
        return Case.model_validate(case)
    except Exception as exc:  # noqa: BLE001 - this run's own fault: the others go on
        return exc


def _within(db: Database, own: _Claimed, mates: list[_Claimed], budget: float) -> list[_Claimed]:
    """The claimed siblings whose histories' estimated memory, with the run's own, fits in
    ``budget`` [bytes], in claim order; the others are released to the queue as they were."""
    from railcomfort.solver.system import estimate

    def memory(case: Any) -> float:  # an invalid case (an exception) takes none
        return 0.0 if isinstance(case, Exception) else storage.histories_memory(estimate(case))

    used, kept = memory(own[2]), []
    for mate in mates:
        run_id, claim, case = mate
        need = memory(case)
        if used + need <= budget:
            used += need
            kept.append(mate)
        else:
            repo.release(db, run_id, claim.attempt)
    return kept


def _solve_batch(db: Database, claims: list[_Claimed], data_dir: Path) -> str:
    """Solve the claimed runs of a sweep together (``simulate_many``: lockstep batches of the runs
    that share a structure and a time step, the same results as one by one) and record each
    outcome as its run ends; returns the status of the first."""
    from railcomfort.solver import SolveControl, simulate_many

    statuses: dict[str, str] = {}
    cases, runs = [], []
    for run_id, claim, case in claims:
        if isinstance(case, Exception):
            repo.finish(db, run_id, claim.attempt, "failed", error=_describe(case))
            statuses[run_id] = "failed"
        else:
            cases.append(case)
            runs.append((run_id, claim.attempt))
    log.info("runs %s: a batch of %d started", ", ".join(r for r, _ in runs), len(runs))
    controls = [SolveControl() for _ in runs]
    monitor = _BatchMonitor(db, {rid: (attempt, ctl) for (rid, attempt), ctl in zip(runs, controls)})
    monitor.start()
    t0 = time.perf_counter()

    def ended(i: int, result: Any) -> None:
        run_id, attempt = runs[i]
        if result.status == "cancelled":
            repo.finish(db, run_id, attempt, "cancelled", error="cancelled")
            statuses[run_id] = "cancelled"
            return
        cost = result.summary.get("cost") or {}  # the run's share of the batch
        wall = float(cost.get("wall_seconds") or (time.perf_counter() - t0))
        statuses[run_id] = _outcome(db, run_id, attempt, cases[i], result, wall, data_dir)

    try:
        warm_up()
        simulate_many(cases, controls=controls, on_result=ended)
    except Exception as exc:  # noqa: BLE001 - the runs not yet recorded fail with it
        log.exception("a batch of %d runs failed", len(runs))
        for run_id, attempt in runs:
            if run_id not in statuses:
                repo.finish(db, run_id, attempt, "failed", error=_describe(exc))
                statuses[run_id] = "failed"
    finally:
        monitor.stop()
    return statuses.get(claims[0][0], "failed")


def _outcome(
    db: Database, run_id: str, attempt: int, case: Any, result: Any, wall: float, data_dir: Path
) -> str:
    """Record a finished solve: a numerical failure with its message, a success with its histories."""
    if getattr(result, "status", "succeeded") != "succeeded":
        message = getattr(result, "message", "") or "the solver reported a failure"
        repo.finish(
            db,
            run_id,
            attempt,
            "failed",
            error=f"SolverError: {message}",
            summary=repo.finite_json(result.summary),
            warnings=[str(w) for w in (result.warnings or [])],
            wall_seconds=wall,
        )
        log.info("run %s: attempt %d failed numerically: %s", run_id, attempt, message)
        return "failed"
    return _store(db, run_id, attempt, case, result, wall, data_dir)


def _store(
    db: Database, run_id: str, attempt: int, case: Any, result: Any, wall: float, data_dir: Path
) -> str:
    """Write the histories of a succeeded solve, then the outcome (if the run is still this attempt's)."""
    from railcomfort import __version__

    try:
        relative = storage.write_histories(
            data_dir,
            run_id,
            attempt,
            result.histories,
            {"run_id": run_id, "version": __version__, "case": case.model_dump_json()},
        )
    except Exception as exc:
        log.exception("run %s: could not store histories", run_id)
        repo.finish(db, run_id, attempt, "failed", error=f"could not store the histories: {_describe(exc)}")
        return "failed"
    summary = repo.finite_json(result.summary)
    signals = storage.column_names(storage.histories_path(data_dir, relative))
    points = len(result.histories["time"]) if "time" in result.histories else 0
    accepted = repo.finish(
        db,
        run_id,
        attempt,
        "succeeded",
        summary=summary,
        warnings=[str(w) for w in (result.warnings or [])],
        signals=signals,
        points=points,
        histories_file=relative,
        worst_location=summary.get("worst_location") if isinstance(summary, dict) else None,
        wall_seconds=wall,
    )
    if not accepted:  # cancelled, deleted or superseded meanwhile: drop our file
        storage.remove_file(data_dir, relative)
        log.info("run %s: attempt %d finished but was no longer current; result dropped", run_id, attempt)
        return "dropped"
    log.info("run %s: attempt %d succeeded in %.2f s", run_id, attempt, wall)
    return "succeeded"


def worker_main(
    conn: Any,
    database_url: str,
    data_dir: str,
    log_level: str = "INFO",
    nice: int = 0,
    batch: int = 1,
    batch_memory: float = math.inf,
) -> None:
    """A local worker process: take run ids from ``conn`` one at a time, answer each when done.

    ``nice`` lowers the process's CPU priority (``os.nice``): on a machine with as many workers as
    cores, the web process still gets the CPU it needs to answer at once, and the interactive worker
    (``nice`` 0) gets it before the sweep workers.

    SIGINT and SIGTERM are ignored: a Ctrl-C or a SIGTERM to the whole process group is the service's
    to handle (it abandons the solves, uncharged); a worker dying of it would be charged to its run.
    The service stops its workers with SIGKILL.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if nice > 0:
        try:
            os.nice(nice)
        except OSError as exc:  # not allowed here: run at the service's priority
            log.warning("could not lower the worker's priority by %d: %s", nice, exc)
    init_process(log_level)
    while True:
        try:
            run_id = conn.recv()
        except (EOFError, OSError):  # the service is gone
            return
        error = None
        try:
            execute_run(run_id, database_url, data_dir, batch, batch_memory)
        except Exception as exc:  # noqa: BLE001 - reported to the dispatcher, which retries
            log.exception("run %s: job failed", run_id)
            error = f"{type(exc).__name__}: {exc}"
        try:
            conn.send(("done", run_id, error))
        except OSError:
            return


def _watch_parent(parent: int) -> None:
    """Exit a local worker whose service process died, once its current job is done.

    A pool worker would otherwise wait on its job queue forever. The job in progress is
    allowed to finish: its result is recorded and the restarted service accepts it.
    """
    global _orphaned
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            with _lock:
                _orphaned = True
                if _jobs == 0:
                    os._exit(0)
            return
