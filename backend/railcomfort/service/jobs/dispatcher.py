"""The dispatcher: hands queued runs to the executor and recovers what was lost.

The database is the queue of record. A run row is written before its job is submitted;
on start-up and then every ``SWEEP_INTERVAL`` seconds the dispatcher

- submits every queued run that this process has not handed to its executor (runs left
  queued by a previous life of the service, jobs the executor lost);
- re-queues every running run whose worker is gone: a local worker process that no longer
  exists, or any worker whose heartbeat is older than ``heartbeat_timeout``.

A loss is charged to the run (``runs.lost``) only when it can have been the run's fault: the
worker died while its service lived (a local worker of this executor, or any Dask worker). A
run whose local worker belonged to an earlier life of the service (the whole service crashed,
was killed or stopped) is re-queued free of charge. After ``max_attempts`` charged losses the run
is marked failed (a case that kills its worker, e.g. out of memory, must not loop forever).
"""

from __future__ import annotations

import logging
import os
import socket
import threading
from collections.abc import Callable
from datetime import datetime

from ..settings import Settings
from ..store import repository as repo
from ..store.db import Database
from .executor import DaskExecutor, Executor, LocalExecutor, WorkerLost

log = logging.getLogger("railcomfort.jobs")

SWEEP_INTERVAL = 2.0  # [s]
SUBMIT_FAILURES = 10  # executor errors (not solve errors) before a queued run is failed


def pid_alive(pid: int) -> bool:
    """True while a process with this pid exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
        return state not in ("Z", "X")
    except FileNotFoundError:
        return False
    except (OSError, IndexError):
        pass
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class Dispatcher:
    def __init__(
        self,
        db: Database,
        settings: Settings,
        executor: Executor | None = None,
        notify: Callable[[str], None] | None = None,
    ) -> None:
        self.db, self.settings = db, settings
        self.notify = notify or (lambda run_id: None)
        self.host = socket.gethostname()
        self._inflight: set[str] = set()
        self._failures: dict[str, int] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.executor = executor or self._make_executor()

    def _make_executor(self) -> Executor:
        s = self.settings
        if s.dask_scheduler:
            return DaskExecutor(
                s.dask_scheduler,
                s.db_url,
                str(s.data_path),
                self._on_done,
                batch=s.sweep_batch,
                batch_memory=s.max_run_memory,
            )
        return LocalExecutor(
            s.db_url,
            str(s.data_path),
            s.workers,
            self._on_done,
            s.log_level,
            reserved=s.interactive_workers,
            nice=s.worker_nice,
            batch=s.sweep_batch,
            batch_memory=s.max_run_memory,  # a batch's histories take no more than one run's may
        )

    # ---- life cycle
    def start(self) -> None:
        self.executor.start()
        self.recover()
        self._thread = threading.Thread(target=self._loop, name="railcomfort-dispatcher", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self.executor.close()

    def _loop(self) -> None:
        while not self._stop.wait(SWEEP_INTERVAL):
            try:
                self.recover()
            except Exception:
                log.exception("recovery pass failed")

    # ---- submission
    def submit(self, run_id: str, priority: bool = False) -> None:
        with self._lock:
            self._inflight.add(run_id)
        self.executor.submit(run_id, priority)

    def enqueue(self, run_ids: list[str], insert: Callable[[], None], priority: bool = False) -> None:
        """Write the rows (``insert``), then submit: no run exists that was not written first.

        The ids count as in flight from before the insert so that a concurrent recovery pass
        does not submit them a second time.
        """
        with self._lock:
            self._inflight.update(run_ids)
        try:
            insert()
        except BaseException:
            with self._lock:
                self._inflight.difference_update(run_ids)
            raise
        for run_id in run_ids:
            self.executor.submit(run_id, priority)

    def _on_done(self, run_id: str, error: BaseException | None) -> None:
        try:
            self.notify(run_id)  # the worker wrote the outcome before it reported: streams push it now
        except Exception:  # noqa: BLE001 - a listener must not break the dispatcher
            log.exception("notifying the streams of run %s failed", run_id)
        with self._lock:
            self._inflight.discard(run_id)
            if error is None or isinstance(error, WorkerLost):
                # a lost worker is the run's own loss, charged by recover() from the database
                self._failures.pop(run_id, None)
                return
            n = self._failures[run_id] = self._failures.get(run_id, 0) + 1
        log.warning("job of run %s ended abnormally (%d): %s: %s", run_id, n, type(error).__name__, error)
        if n >= SUBMIT_FAILURES:
            with self._lock:
                self._failures.pop(run_id, None)
            repo.fail_active(
                self.db, run_id, f"the executor could not run this job: {type(error).__name__}: {error}"
            )

    # ---- recovery
    def _worker_gone(self, worker: str | None, heartbeat: datetime | None) -> bool:
        if heartbeat is None or heartbeat < repo.stale_cutoff(self.settings.heartbeat_timeout):
            return True
        host, _, pid = (worker or "").rpartition(":")
        return host == self.host and pid.isdigit() and not pid_alive(int(pid))

    def _charged(self, worker: str | None) -> bool:
        """Is the loss of this worker the run's fault? Not when the worker died with an earlier life
        of this service (a local worker on this host that our executor did not start)."""
        host, _, pid = (worker or "").rpartition(":")
        if self.executor.kind == "local" and host == self.host and pid.isdigit():
            return self.executor.owns(worker)
        return True

    def recover(self) -> int:
        """One pass over the active runs; returns how many were (re)submitted."""
        submitted = 0
        for run_id, status, attempt, lost, worker, heartbeat, priority in repo.active_runs(self.db):
            if status == "running":
                if not self._worker_gone(worker, heartbeat):
                    continue
                charged = self._charged(worker)
                if charged and lost + 1 >= self.settings.max_attempts:
                    repo.fail_active(
                        self.db,
                        run_id,
                        f"the worker died during {lost + 1} attempts of this run (killed, out of memory or "
                        "a lost machine); giving up (RAILCOMFORT_MAX_ATTEMPTS)",
                    )
                    log.error("run %s: failed after %d lost workers", run_id, lost + 1)
                    continue
                if not repo.requeue(self.db, run_id, attempt, charged):
                    continue
                log.warning(
                    "run %s: worker %s is gone; re-queued (attempt %d lost, %s)",
                    run_id,
                    worker,
                    attempt,
                    "charged to the run" if charged else "the service had stopped: not charged",
                )
            with self._lock:
                if run_id in self._inflight:
                    continue
            self.submit(run_id, priority > 0)
            submitted += 1
        if submitted:
            log.info("submitted %d queued run(s) that were not in flight", submitted)
        return submitted
