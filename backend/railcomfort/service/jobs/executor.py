"""Executors: where jobs run. The database decides what runs; an executor only executes.

- :class:`LocalExecutor`: local worker processes (spawned, not forked: the web process has
  threads) under a supervisor that replaces a dead one, the embedded default.
- :class:`DaskExecutor`: the same job function submitted to a Dask cluster
  (``RAILCOMFORT_DASK_SCHEDULER``); the workers need the same database URL and data dir.

Both call :func:`railcomfort.service.jobs.worker.execute_run` with a run id and report each
job's end through ``on_done(run_id, error)``; the :class:`~.dispatcher.Dispatcher` above them
re-submits what was lost.
"""

from __future__ import annotations

import logging
import math
import multiprocessing
import secrets
import threading
import time
from collections import deque
from collections.abc import Callable
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from typing import Any, Protocol

from .worker import execute_run, worker_main

log = logging.getLogger("railcomfort.executor")

DoneCallback = Callable[[str, BaseException | None], None]


class Executor(Protocol):
    kind: str

    def start(self) -> None: ...

    def submit(self, run_id: str, priority: bool = False) -> None: ...

    def workers(self) -> int: ...

    def owns(self, worker: str | None) -> bool: ...

    def close(self) -> None: ...


class WorkerLost(RuntimeError):
    """The process running a job died (killed, out of memory): the job's run is recovered by the
    dispatcher from the database, charged to that run alone."""


class _Slot:
    """One worker process and the job it is on; a reserved slot takes interactive jobs only."""

    def __init__(self, process: BaseProcess, conn: Connection, reserved: bool = False) -> None:
        self.process, self.conn, self.reserved = process, conn, reserved
        self.job: str | None = None


class LocalExecutor:
    """``workers`` spawned processes under a supervisor thread of our own.

    Each worker has its own pipe and takes one job at a time; the queue of jobs not yet handed
    out lives here, not in the workers, so the death of one worker concerns only the job it was
    on: the supervisor reports that job as lost (its run is re-queued and charged by the
    dispatcher), starts a replacement process, and the other workers and the queue go on.
    (``ProcessPoolExecutor`` and loky's executor instead break as a whole and fail every pending
    future.)

    Two lanes: interactive jobs (``submit(..., priority=True)``: what-if re-runs, short standalone
    runs) are handed out before any queued normal job, and ``reserved`` extra processes take
    interactive jobs only, so one is always warm and free for them while sweeps keep the
    ``workers`` busy.
    """

    kind = "local"

    def __init__(
        self,
        database_url: str,
        data_dir: str,
        workers: int,
        on_done: DoneCallback,
        log_level: str,
        reserved: int = 0,
        nice: int = 0,
        batch: int = 1,
        batch_memory: float = math.inf,
    ) -> None:
        self.database_url, self.data_dir, self.n, self.reserved = database_url, data_dir, workers, reserved
        # runs of one sweep a job may take at once, and the memory of their histories (``execute_run``)
        self.batch, self.batch_memory = batch, batch_memory
        self.nice = nice  # of the normal workers; the reserved ones keep the service's priority
        self.on_done, self.log_level = on_done, log_level
        self._ctx = multiprocessing.get_context("spawn")
        self._pending: deque[str] = deque()
        self._priority: deque[str] = deque()
        self._slots: list[_Slot] = []
        self._pids: set[int] = set()
        self._lock = threading.Lock()
        self._wake_r, self._wake_w = self._ctx.Pipe(duplex=False)
        self._closed = threading.Event()
        self._thread: threading.Thread | None = None
        self.deaths = 0  # worker processes that died under this executor

    def _spawn(self, reserved: bool = False) -> _Slot:
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(
            target=worker_main,
            args=(
                child,
                self.database_url,
                self.data_dir,
                self.log_level,
                self.nice // 2 if reserved else self.nice,
                self.batch,
                self.batch_memory,
            ),
            name="railcomfort-worker",
            daemon=True,
        )
        proc.start()
        child.close()
        with self._lock:
            self._pids.add(proc.pid or -1)
        return _Slot(proc, parent, reserved)

    def start(self) -> None:
        self._slots = [self._spawn() for _ in range(self.n)] + [
            self._spawn(reserved=True) for _ in range(self.reserved)
        ]
        self._thread = threading.Thread(target=self._supervise, name="railcomfort-supervisor", daemon=True)
        self._thread.start()

    def submit(self, run_id: str, priority: bool = False) -> None:
        with self._lock:
            (self._priority if priority else self._pending).append(run_id)
        self._wake()

    def _wake(self) -> None:
        try:
            self._wake_w.send_bytes(b"w")
        except OSError:
            pass

    def owns(self, worker: str | None) -> bool:
        """True for a worker process that this executor started (so its death is the run's fault)."""
        pid = (worker or "").rpartition(":")[2]
        with self._lock:
            return pid.isdigit() and int(pid) in self._pids

    def _assign(self) -> None:
        # reserved slots first: an interactive job takes the reserved worker and leaves the others
        # to the normal queue
        for slot in sorted(self._slots, key=lambda s: not s.reserved):
            if slot.job is not None:
                continue
            with self._lock:
                if self._priority:
                    lane = self._priority
                elif self._pending and not slot.reserved:
                    lane = self._pending
                else:
                    continue
                run_id = lane.popleft()
            try:
                slot.conn.send(run_id)
                slot.job = run_id
            except OSError:  # the worker just died: the job goes back to the front
                with self._lock:
                    lane.appendleft(run_id)

    def _supervise(self) -> None:
        while not self._closed.is_set():
            try:
                self._assign()
                handles: dict[Any, tuple[str, _Slot | None]] = {self._wake_r: ("wake", None)}
                for slot in self._slots:
                    handles[slot.conn] = ("conn", slot)
                    handles[slot.process.sentinel] = ("dead", slot)
                for ready in wait(list(handles), timeout=1.0):
                    what, slot = handles[ready]
                    if what == "wake":
                        while self._wake_r.poll():
                            self._wake_r.recv_bytes()
                    elif what == "conn" and slot is not None:
                        self._receive(slot)
                    elif slot is not None:
                        self._replace(slot)
            except Exception:  # noqa: BLE001 - the supervisor must outlive any surprise
                log.exception("worker supervisor pass failed")
                time.sleep(0.5)

    def _receive(self, slot: _Slot) -> None:
        try:
            kind, run_id, error = slot.conn.recv()
        except (EOFError, OSError):
            self._replace(slot)
            return
        if kind == "done":
            slot.job = None
            self.on_done(run_id, None if error is None else RuntimeError(error))

    def _replace(self, slot: _Slot) -> None:
        if slot not in self._slots or self._closed.is_set():
            return
        slot.process.join(timeout=1)
        job, code = slot.job, slot.process.exitcode
        self.deaths += 1
        log.warning(
            "worker process %s died (exit code %s) during %s; starting another",
            slot.process.pid,
            code,
            f"run {job}" if job else "no job",
        )
        slot.conn.close()
        self._slots[self._slots.index(slot)] = self._spawn(reserved=slot.reserved)
        if job is not None:
            self.on_done(job, WorkerLost(f"worker process {slot.process.pid} died (exit code {code})"))

    def pids(self, reserved: bool | None = None) -> list[int]:
        """The pids of the current worker processes (``reserved``: only those, or only the others)."""
        return [
            s.process.pid
            for s in self._slots
            if s.process.pid is not None and (reserved is None or s.reserved == reserved)
        ]

    def workers(self) -> int:
        return self.n

    def close(self) -> None:
        self._closed.set()
        self._wake()
        if self._thread is not None:
            self._thread.join(timeout=5)
        # running solves are abandoned: their runs stay 'running' in the database and the next start
        # re-queues them (not charged: they were not the runs' fault)
        for slot in self._slots:
            if slot.process.is_alive():
                slot.process.kill()  # the workers ignore SIGTERM (see worker.worker_main)
        for slot in self._slots:
            slot.process.join(timeout=5)
            slot.conn.close()
        self._slots = []


class DaskExecutor:
    """Submit the job to a Dask cluster; tasks outlive this client (fire-and-forget)."""

    kind = "dask"

    def __init__(
        self,
        address: str,
        database_url: str,
        data_dir: str,
        on_done: DoneCallback,
        batch: int = 1,
        batch_memory: float = math.inf,
    ) -> None:
        self.address, self.database_url, self.data_dir, self.on_done = (
            address,
            database_url,
            data_dir,
            on_done,
        )
        self.batch, self.batch_memory = batch, batch_memory
        self._client: Any = None
        self._futures: dict[str, Any] = {}
        self._lock = threading.Lock()

    def start(self) -> None:
        from distributed import Client

        try:
            self._client = Client(self.address, timeout="30s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise RuntimeError(
                f"cannot reach the Dask scheduler at {self.address} (RAILCOMFORT_DASK_SCHEDULER): {exc}"
            ) from exc

    def submit(self, run_id: str, priority: bool = False) -> None:
        from distributed import fire_and_forget

        client = self._client
        try:
            fut = client.submit(
                execute_run,
                run_id,
                self.database_url,
                self.data_dir,
                self.batch,
                self.batch_memory,
                key=f"railcomfort-run-{run_id}-{secrets.token_hex(4)}",
                pure=False,
                priority=10 if priority else 0,  # the scheduler runs higher priorities first
            )
        except Exception as exc:  # noqa: BLE001 - scheduler unreachable: the dispatcher retries
            self.on_done(run_id, exc)
            return
        fire_and_forget(fut)
        with self._lock:
            self._futures[run_id] = fut
        fut.add_done_callback(lambda f: self._done(run_id, f))

    def _done(self, run_id: str, fut: Any) -> None:
        with self._lock:
            self._futures.pop(run_id, None)
        try:
            exc = fut.exception() if fut.status in ("error", "cancelled") else None
        except Exception as err:  # noqa: BLE001 - a cancelled future raises here
            exc = err
        if fut.status == "cancelled" and exc is None:
            exc = RuntimeError("dask task cancelled")
        self.on_done(run_id, exc)

    def owns(self, worker: str | None) -> bool:
        # a Dask worker outlives the web process: its death is never a crash of the service
        return True

    def workers(self) -> int:
        try:
            return len(self._client.scheduler_info(n_workers=-1)["workers"])
        except TypeError:  # older distributed: no n_workers argument
            return len(self._client.scheduler_info()["workers"])
        except Exception:  # noqa: BLE001 - scheduler unreachable
            return 0

    def close(self) -> None:
        if self._client is not None:
            try:
                self._client.close(timeout=5)
            except Exception as exc:  # noqa: BLE001 - closing a dead connection may fail; nothing to do
                log.debug("closing the dask client: %s", exc)
            self._client = None
