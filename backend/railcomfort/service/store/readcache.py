"""Encoded answers of the hot reads, each checked against the version of what it shows.

Dashboards poll ``GET /api/runs/{id}`` and ``GET /api/runs``; building those answers (reading the
row's JSON columns, the pydantic model, the JSON text) costs far more than asking the database
whether anything changed. So the web process keeps the encoded JSON of recent answers and, per
request, runs one indexed query for the version:

- a run: ``(status, updated_at)`` of its row (every write of a run sets ``updated_at``: claim,
  heartbeat, finish, cancel, re-queue); a deleted run has none (404);
- a list: ``(count(*), max(updated_at))`` of the runs table (``ix_runs_updated``), and at most
  ``LIST_TTL`` seconds old, in case a worker on another machine writes with a clock behind ours.
  While the workers write progress the version changes several times a second; a list answer
  younger than ``LIST_STALE`` is then served at once while one request rebuilds it in the
  background (stale-while-revalidate), so a polling dashboard never queues behind a rebuild and a
  list is at most ``LIST_STALE`` behind the workers. The web process's own writes (submit,
  cancel, delete, keep) drop the cached lists: a client sees its own change in the next list.

Concurrent requests that miss the same answer at the same version share one build (the first
builds in a worker thread, the others await it): with 200 clients polling while the workers write
progress five times a second, a list is built a few times a second, not once per request.

A run's case never changes after it is written, so its case (without the measured profile, see
:func:`case_view`) is read once per run, not once per version.

A sweep (``GET /api/sweeps/{id}``: every point and the table over the realisations) is checked
against ``(stopped_at, runs, active runs, max(updated_at))`` of the sweep and its runs. Its
answer costs far more (0.3–0.5 s for 864 points: every summary read and the statistics of every
curve), and while its points run the version changes several times a second; a dashboard that
reads the sweep again whenever a point finishes would then rebuild it back to back, taking a
core from the workers. So while any of its runs is active, a sweep's answer is served, whatever
changed, until it is ``max(SWEEP_STALE, build time / SWEEP_REBUILD_SHARE)`` old: the rebuilds of
a followed sweep take at most that share of the web process. A final sweep's answer is current
at once (rebuilt when its version changes, then cached until the next change).
"""

from __future__ import annotations

import asyncio
import gzip
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import anyio

LIST_TTL = 1.0  # [s]
LIST_STALE = 0.5  # [s]
SWEEP_STALE = 1.0  # [s]: how long an active sweep's answer is served at least, whatever changed
SWEEP_REBUILD_SHARE = 0.2  # [-]: the most of the web process's time a followed sweep's rebuilds take


def case_view(case: Any) -> tuple[Any, list[str]]:
    """The case as the run resource shows it by default: a measured profile's arrays left out
    (``irregularity.profile`` null) and the dotted paths left out; ``?include=case`` or
    ``GET /api/runs/{id}/case`` give the whole case."""
    if not isinstance(case, dict):
        return case, []
    irr = case.get("irregularity")
    if not isinstance(irr, dict) or irr.get("profile") is None:
        return case, []
    out = dict(case)
    out["irregularity"] = {k: v for k, v in irr.items() if k != "profile"} | {"profile": None}
    return out, ["irregularity.profile"]


class _LRU:
    def __init__(self, size: int) -> None:
        self.size = size
        self.data: OrderedDict[Any, Any] = OrderedDict()

    def get(self, key: Any) -> Any:
        value = self.data.get(key)
        if value is not None:
            self.data.move_to_end(key)
        return value

    def put(self, key: Any, value: Any) -> None:
        self.data[key] = value
        self.data.move_to_end(key)
        while len(self.data) > self.size:
            self.data.popitem(last=False)

    def pop(self, key: Any) -> None:
        self.data.pop(key, None)


class ReadCache:
    """Thread-safe; one per app (``app.state.reads``)."""

    def __init__(self, runs: int = 4096, cases: int = 512, lists: int = 256, sweeps: int = 16) -> None:
        self._lock = threading.Lock()
        self._runs = _LRU(runs)  # (run id, variant) -> (version, bytes)
        self._cases = _LRU(cases)  # run id -> (case view, omitted paths)
        self._lists = _LRU(lists)  # query -> (version, monotonic time, bytes)
        self._sweeps = _LRU(sweeps)  # sweep id -> (version, monotonic time built, build seconds, bytes)
        self.hits = self.misses = 0
        self._building: dict[Any, asyncio.Future] = {}  # touched from the event loop only
        self._gzip = _LRU(runs)  # key -> (the body it compresses, gzip bytes)
        self._tasks: set[asyncio.Task] = set()

    def run(self, key: tuple[str, str], version: Any) -> bytes | None:
        with self._lock:
            entry = self._runs.get(key)
            if entry is not None and entry[0] == version:
                self.hits += 1
                return entry[1]
            self.misses += 1
            return None

    def put_run(self, key: tuple[str, str], version: Any, body: bytes) -> None:
        with self._lock:
            self._runs.put(key, (version, body))

    def case(self, run_id: str) -> tuple[Any, list[str]] | None:
        with self._lock:
            return self._cases.get(run_id)

    def put_case(self, run_id: str, case: Any) -> tuple[Any, list[str]]:
        view = case_view(case)
        with self._lock:
            self._cases.put(run_id, view)
        return view

    def listing(self, query: str, version: Any) -> bytes | None:
        now = time.monotonic()
        with self._lock:
            entry = self._lists.get(query)
            if entry is not None and entry[0] == version and now - entry[1] < LIST_TTL:
                self.hits += 1
                return entry[2]
            self.misses += 1
            return None

    def stale_listing(self, query: str) -> bytes | None:
        """The cached list answer if it is younger than LIST_STALE, whatever its version."""
        now = time.monotonic()
        with self._lock:
            entry = self._lists.get(query)
            if entry is not None and now - entry[1] < LIST_STALE:
                return entry[2]
            return None

    def put_listing(self, query: str, version: Any, body: bytes) -> None:
        with self._lock:
            self._lists.put(query, (version, time.monotonic(), body))

    def sweep(self, sweep_id: str, version: Any) -> bytes | None:
        """The cached answer of the sweep at this version, or None."""
        with self._lock:
            entry = self._sweeps.get(sweep_id)
            if entry is not None and entry[0] == version:
                self.hits += 1
                return entry[3]
            self.misses += 1
            return None

    def recent_sweep(self, sweep_id: str) -> bytes | None:
        """The cached answer of an active sweep, whatever its version, while it is younger than
        ``max(SWEEP_STALE, build seconds / SWEEP_REBUILD_SHARE)``; else None."""
        now = time.monotonic()
        with self._lock:
            entry = self._sweeps.get(sweep_id)
            if entry is not None and now - entry[1] < max(SWEEP_STALE, entry[2] / SWEEP_REBUILD_SHARE):
                return entry[3]
            return None

    def put_sweep(self, sweep_id: str, version: Any, seconds: float, body: bytes) -> None:
        """Keep a sweep's answer at ``version``, built in ``seconds``."""
        with self._lock:
            self._sweeps.put(sweep_id, (version, time.monotonic(), seconds, body))

    def forget_sweep(self, sweep_id: str) -> None:
        """Drop a sweep's cached answer (the web process has just changed or deleted it)."""
        with self._lock:
            self._sweeps.pop(sweep_id)

    def invalidate_lists(self) -> None:
        """Drop every cached list (the web process has just changed the runs table)."""
        with self._lock:
            self._lists.data.clear()

    def refresh_in_background(self, key: Any, build: Callable[[], bytes]) -> None:
        """Start :meth:`shared_build` of ``key`` unless it is running; do not wait for it."""
        if key in self._building:
            return
        task = asyncio.get_running_loop().create_task(self.shared_build(key, build))
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)
        task.add_done_callback(lambda t: t.cancelled() or t.exception())  # retrieved: logged by nobody

    def gzipped(self, key: Any, body: bytes) -> bytes:
        """``body`` gzip-compressed, compressed once per cached body (not once per request)."""
        with self._lock:
            entry = self._gzip.get(key)
            if entry is not None and entry[0] is body:
                return entry[1]
        packed = gzip.compress(body, compresslevel=6, mtime=0)
        with self._lock:
            self._gzip.put(key, (body, packed))
        return packed

    def forget(self, run_id: str) -> None:
        """Drop what is cached of a run (it was deleted)."""
        with self._lock:
            self._lists.data.clear()
            self._cases.pop(run_id)
            for key in [k for k in self._runs.data if k[0] == run_id]:
                self._runs.pop(key)

    async def shared_build(self, key: Any, build: Callable[[], bytes]) -> bytes:
        """``build()`` in a worker thread, once for all the requests awaiting ``key`` meanwhile."""
        pending = self._building.get(key)
        if pending is not None:
            return await asyncio.shield(pending)
        future: asyncio.Future = asyncio.get_running_loop().create_future()
        self._building[key] = future
        try:
            body = await anyio.to_thread.run_sync(build)
        except BaseException as exc:
            future.set_exception(exc)
            future.exception()  # retrieved: no "never retrieved" warning when nobody waited
            raise
        else:
            future.set_result(body)
            return body
        finally:
            self._building.pop(key, None)
