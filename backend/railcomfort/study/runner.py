"""Running a study: the grid's runs in parallel worker processes, in batches, summaries back.

A point is exactly the single run of its case (same ``simulate``). Runs go to the workers in
chunks balanced by their time steps, the runs at one speed together — they share the structure,
the time step, the step count and the wheel positions, so a worker advances them together
through :func:`railcomfort.solver.simulate_many` — and only the summaries come back: a
6480-run ensemble ships no histories between processes. Identical point cases (depth 0 at
every placement, say) are solved once and their summary shared.
"""

from __future__ import annotations

import ctypes
import gc
import multiprocessing
import os
import queue
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, as_completed, wait
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from ..model.case import Case
from ..solver.batch import work_chunks
from ..solver.system import estimate
from .grid import point_case, sweep_cases
from .table import sweep_table

__all__ = ["SweepResult", "lent_process", "one_blas_thread", "sweep"]


@dataclass
class SweepResult:
    """Every point's key and summary, and the sweep table.

    Only summaries come back from the workers. A realisation is retrievable exactly: its case is
    the base case with the point's key set (:func:`~railcomfort.study.point_case`), and
    :meth:`rerun` solves it again, histories and all (its summary equals the sweep's to 1e-9, the
    lockstep batches' contract).
    """

    speeds: list[float]
    points: list[dict[str, Any]]
    table: dict
    case: Case | None = None
    """The sweep's base case."""

    def to_dict(self) -> dict:
        return {**self.table, "points": self.points}

    def case_of(self, index: int) -> Case:
        """The exact case of point ``index`` (a realisation of a point of the grid)."""
        if self.case is None:
            raise ValueError("this SweepResult has no base case")
        return point_case(self.case, self.points[index]["key"])

    def rerun(self, index: int):
        """Solve point ``index`` again: its :class:`~railcomfort.Result` with the full histories."""
        from .. import solver

        return solver.simulate(self.case_of(index))


MALLOC_MMAP_THRESHOLD = 32 * 2**20
"""Blocks larger than this [bytes] are mapped on their own by the C allocator in a worker; the
largest value glibc takes (64-bit)."""

MALLOC_TRIM_THRESHOLD = 256 * 2**20
"""Freed memory a worker's C allocator keeps for reuse before returning it to the system [bytes]."""


GLIBC_THRESHOLD = 128 * 2**10
"""glibc's default of both thresholds [bytes], which a remote chunk puts back where the process's
environment (``MALLOC_TRIM_THRESHOLD_``, ``MALLOC_MMAP_THRESHOLD_``) sets none."""

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's malloc.h


def _mallopt() -> Callable[[int, int], int] | None:
    """glibc's ``mallopt``, or None for another C library."""
    try:
        return ctypes.CDLL(None).mallopt
    except (AttributeError, OSError):
        return None


def _reuse_freed_memory() -> bool:
    """Make this (worker) process's C allocator keep freed blocks for the next run.

    A run's records (a 10 400-step run: 1 MB per quantity) are blocks that glibc maps on their
    own and unmaps when freed, or trims off the heap's top, by default; every next run then
    touches new pages, a fault each (about 4 µs on this project's 2-core machine, 1.4 million
    of them in the 6 480-run study's workers: 4.4 s of system time). Fixed thresholds
    (:data:`MALLOC_MMAP_THRESHOLD`, :data:`MALLOC_TRIM_THRESHOLD`) keep the blocks in the heap
    and the heap's freed top for reuse: 0.20–0.25 million faults. True when the C library took both
    (glibc); elsewhere nothing changes."""
    mallopt = _mallopt()
    if mallopt is None:
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, MALLOC_MMAP_THRESHOLD)) & bool(
        mallopt(_M_TRIM_THRESHOLD, MALLOC_TRIM_THRESHOLD)
    )


def _environment_threshold(name: str) -> int:
    """The threshold the process's environment gives glibc (a Dask nanny starts its workers with
    ``MALLOC_TRIM_THRESHOLD_=65536``), else glibc's default [bytes]."""
    try:
        return max(0, int(os.environ[name]))
    except (KeyError, ValueError):
        return GLIBC_THRESHOLD


def _give_back_freed_memory() -> None:
    """Undo :func:`_reuse_freed_memory`: the thresholds the environment sets (or glibc's default;
    glibc's own adjustment of the mapping threshold stays off once a value is set) and the freed
    memory returned to the system (``malloc_trim``)."""
    mallopt = _mallopt()
    if mallopt is None:
        return
    mallopt(_M_TRIM_THRESHOLD, _environment_threshold("MALLOC_TRIM_THRESHOLD_"))
    mallopt(_M_MMAP_THRESHOLD, _environment_threshold("MALLOC_MMAP_THRESHOLD_"))
    trim = getattr(ctypes.CDLL(None), "malloc_trim", None)
    if trim is not None:
        trim(0)


def one_blas_thread() -> None:
    """Let the linear algebra library (OpenBLAS, MKL) use one thread in this (worker) process.

    A study runs one worker process per core; a run's results take a few small matrix products
    (its locations' motion from the DOF records, 12 × 13 by the steps), for which OpenBLAS wakes
    a thread per core, and the workers' threads then fight for the cores: the 216-run study's
    post-processing took 2.5–3.1 s of CPU against 1.7 s with one thread each."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _worker_process() -> None:
    """Set up a process that runs a study's chunks: freed records kept for reuse, one BLAS thread."""
    _reuse_freed_memory()
    one_blas_thread()


_LENT_LOCK = threading.Lock()
_LENT: dict[str, Any] = {"chunks": 0, "limits": None, "tuned": False}
"""The remote chunks running in this process, and what the first of them changed."""


@contextmanager
def lent_process() -> Iterator[None]:
    """Run a remote chunk in a process that is the executor's (a Dask worker, say), set up as a
    study's own worker is (one BLAS thread, freed records kept for reuse) while any chunk runs,
    and left as it was found when the last one ends: the BLAS threads it had, the allocator's
    thresholds of its environment (a Dask nanny sets ``MALLOC_TRIM_THRESHOLD_`` to keep a worker's
    unmanaged memory low) and the freed memory returned. Chunks that overlap in the threads of
    one process share the setting up."""
    from threadpoolctl import threadpool_limits

    with _LENT_LOCK:
        if _LENT["chunks"] == 0:
            _take_blas_control()
            _LENT["limits"] = threadpool_limits(limits=1)
            _LENT["tuned"] = _reuse_freed_memory()
        _LENT["chunks"] += 1
    try:
        yield
    finally:
        with _LENT_LOCK:
            _LENT["chunks"] -= 1
            if _LENT["chunks"] == 0:
                _take_blas_control()  # the last chunk to end may run in another thread than the first
                _LENT["limits"].restore_original_limits()
                _take_blas_control()
                if _LENT["tuned"]:
                    _give_back_freed_memory()
                _LENT.update(limits=None, tuned=False)


def _take_blas_control() -> None:
    """Let this thread set OpenBLAS's (process-wide) thread count: threadpoolctl (3.8 here) lets
    only the thread that took control of it set it and silently ignores the others; this clears
    that control (``OpenBLASController.clear_controlling_thread``). Versions without the rule have
    nothing to clear."""
    import threadpoolctl

    clear = getattr(getattr(threadpoolctl, "OpenBLASController", None), "clear_controlling_thread", None)
    if clear is not None:
        clear(force=True)


@contextmanager
def _frozen_heap() -> Iterator[None]:
    """Fork the study's workers inside this: the objects this process holds then sit in the
    collector's permanent generation in the workers (``gc.freeze``), which no collection there
    walks. A worker's first collections would otherwise walk every object it inherited (the
    parent's modules, numba's and pydantic's tables: 0.1 million objects and more), writing
    each object's header and so copying every page that holds one: 0.12–0.15 s per worker
    before its first run in the 216-run seed study (``benchmarks/seed_study.py``). This
    process's objects are unfrozen again on the way out, unless it had frozen some itself
    (they then all stay frozen: ``gc`` cannot unfreeze a part). Workers started otherwise
    (spawn, forkserver) copy nothing and are not affected."""
    own = gc.get_freeze_count() == 0
    gc.freeze()
    try:
        yield
    finally:
        if own:
            gc.unfreeze()


_FORKS = {"sweeps": 0, "warm": False}
"""The sweeps that this process has forked local workers for, and whether it has loaded every
kernel for them (:func:`_warm_for_fork`)."""


def _warm_for_fork(context: Any) -> None:
    """Before this process forks a study's local workers (``context``: their multiprocessing
    context): from its second such sweep on, load every kernel here first, once, so that the
    forked workers start with them loaded. Each worker otherwise loads them at its first run,
    every sweep: numba's own start and every kernel from its cache, 0.25–0.4 s a worker. The
    first sweep of a process (a CLI command's one sweep) lets its workers load side by side, the
    quickest start for a lone sweep: loading them here first made the 216-run seed study about
    0.07 s slower. The second pays that once here (about what its workers would have paid), and
    every later one starts at once (``benchmarks/seed_study.py --sweeps 4``, the third and fourth
    sweeps: 2.42–2.59 s, one of 3.67, against 2.70–3.05 s; the workers' CPU 4.4–4.6 s against
    4.9–5.3 s). Workers started otherwise (spawn, forkserver) load their own, and with numba's JIT off
    there is nothing to load."""
    from numba import config

    first = _FORKS["sweeps"] == 0
    _FORKS["sweeps"] += 1
    if first or _FORKS["warm"] or context.get_start_method() != "fork" or config.DISABLE_JIT:
        return
    from .. import solver

    solver.warm_up()
    _FORKS["warm"] = True


_RUN_ENDED: Any = None
"""In a local worker process: the queue that takes ``(chunk, run)`` as each run of a chunk ends
(set by :func:`_start_worker`), so that a study's progress moves run by run, not chunk by chunk."""


def _start_worker(ended: Any) -> None:
    global _RUN_ENDED
    _RUN_ENDED = ended
    _worker_process()


def _solve_chunk(case_jsons: list[str], chunk: int | None = None) -> list[dict]:
    """A chunk's summaries, in a worker process or a remote task (no histories come back)."""
    if chunk is None:  # a remote task: its worker process is the executor's (a Dask worker's, say)
        with lent_process():
            return [r.summary for r in _simulate_chunk(case_jsons, None)]
    ended = _RUN_ENDED
    on_result = None if ended is None else (lambda i, _res: ended.put((chunk, i)))
    return [r.summary for r in _simulate_chunk(case_jsons, on_result)]


def _simulate_chunk(case_jsons: list[str], on_result: Callable[[int, Any], None] | None) -> list:
    """A chunk's Results without histories, ``on_result(i, result)`` as each run ends."""
    from .. import solver

    cases = [Case.model_validate_json(c) for c in case_jsons]
    return solver.simulate_many(cases, histories=False, on_result=on_result)


def _executor_workers(executor: Executor) -> int | None:
    """How many tasks the executor runs at once, where it says: a Dask client's threads, a
    process or thread pool's workers."""
    client = getattr(executor, "_client", None)
    if client is not None and hasattr(client, "nthreads"):
        try:
            return max(1, sum(client.nthreads().values()))
        except Exception:  # noqa: BLE001 - a client that cannot say: fall back to the local cores
            return None
    n = getattr(executor, "_max_workers", None)
    return n if isinstance(n, int) and n > 0 else None


def sweep(
    case: Case,
    speeds: Sequence[float],
    abruptness: Sequence[float] = (0.0,),
    placements: Sequence[str] = ("peak",),
    workers: int | None = None,
    parameters: dict[str, Sequence[Any]] | None = None,
    on_point: Callable[[int, int], None] | None = None,
    samples: int = 1,
    executor: Executor | None = None,
) -> SweepResult:
    """Run the sweep grid in ``workers`` processes (default: all cores; 1 runs in-process).

    ``samples`` realisations per point (seeds ``irregularity.seed + i``); the table then holds
    ensemble statistics. ``on_point(done, total)`` is called as runs finish (the CLI's
    progress line), counting every realisation: run by run in this process and in local worker
    processes (they report each run's end as it happens; this process looks every 0.25 s and
    counts every run it finds, one call each), chunk by chunk on an executor. ``executor``: run the chunks there instead of local processes, any
    ``concurrent.futures.Executor`` — on a Dask cluster,
    ``distributed.Client(address).get_executor()`` (a chunk of runs is one task; only the
    summaries come back); the chunks are then made for its workers (a Dask client's threads, a
    pool's workers) unless ``workers`` says how many. A process that solves chunks is set to one
    BLAS thread and to keep freed memory for its next runs: a local worker for its life
    (``_worker_process``), an executor's worker process while its chunks run, after which it is
    left as it was found (``lent_process``).
    """
    if not isinstance(case, Case):
        case = Case.model_validate(case)
    points = sweep_cases(case, speeds, abruptness, placements, parameters, samples)
    workers = (
        workers or (_executor_workers(executor) if executor is not None else None) or os.cpu_count() or 1
    )
    unique: dict[str, list[int]] = {}
    first: dict[str, str] = {}
    steps_of: dict[str, float] = {}
    for p in points:
        key = p.case.solve_key()
        unique.setdefault(key, []).append(p.index)
        if key not in first:
            first[key] = p.case.model_dump_json()
            steps_of[key] = estimate(p.case).steps
    # same speed together: runs with the same step count and the same wheel positions at every
    # step share a lockstep batch's columns and keep its slots busy to the end; chunks balanced
    # by time steps (a 5 m/s run costs 18 times a 90 m/s one)
    jobs = sorted(unique, key=lambda key: (-steps_of[key], key))
    summaries: list[dict | None] = [None] * len(points)
    chunks = work_chunks(jobs, workers, cost=steps_of.__getitem__, place=steps_of.__getitem__)
    counted: set[tuple[int, int]] = set()  # (chunk, run) already counted in the progress
    done = 0
    reported = -1  # the count on_point last saw

    def ended(c: int, i: int) -> None:
        """Run i of chunk c has ended: its points count as done (once)."""
        nonlocal done
        if (c, i) not in counted:
            counted.add((c, i))
            done += len(unique[chunks[c][i]])

    def report() -> None:
        """Tell on_point the count, once per new count."""
        nonlocal reported
        if on_point and done != reported:
            reported = done
            on_point(done, len(points))

    def finish(c: int, results: list[dict]) -> None:
        for i, (key, summary) in enumerate(zip(chunks[c], results)):
            for j in unique[key]:
                summaries[j] = summary
            ended(c, i)
        report()

    def cases_of(c: int) -> list[str]:
        return [first[k] for k in chunks[c]]

    if executor is not None:  # progress by chunk (a remote task reports when it ends)
        futs = {executor.submit(_solve_chunk, cases_of(c)): c for c in range(len(chunks))}
        for fut in as_completed(futs):
            finish(futs[fut], fut.result())
    elif workers == 1 or len(jobs) == 1:
        for c in range(len(chunks)):

            def one(i: int, _res: Any, c: int = c) -> None:
                ended(c, i)
                report()

            finish(c, [r.summary for r in _simulate_chunk(cases_of(c), one)])
    else:
        context = multiprocessing.get_context()
        _warm_for_fork(context)
        runs_ended = context.Queue()
        with ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=_start_worker, initargs=(runs_ended,)
        ) as pool:
            with _frozen_heap():  # a fork-started pool forks all its workers at the first submit
                futs: dict[Future, int] = {
                    pool.submit(_solve_chunk, cases_of(c), c): c for c in range(len(chunks))
                }
            pending = set(futs)

            def take(wait_s: float) -> bool:
                """Count one run a worker reported as ended (waiting up to wait_s); False if none came."""
                try:
                    ended(*(runs_ended.get(timeout=wait_s) if wait_s > 0 else runs_ended.get_nowait()))
                except queue.Empty:
                    return False
                report()  # run by run, even when several ended since the last look
                return True

            while pending:
                finished, pending = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                while take(0.0):
                    pass
                for fut in finished:
                    c = futs[fut]
                    results = fut.result()
                    # a chunk's result can overtake the queue's last messages of its runs: take
                    # them first, so that its runs are not all counted at once
                    while any((c, i) not in counted for i in range(len(chunks[c]))) and take(1.0):
                        pass
                    finish(c, results)
    finished = [(p.key, summaries[p.index]) for p in points]
    return SweepResult(
        speeds=[float(s) for s in speeds],
        points=[{"key": k, "summary": s} for k, s in finished],
        table=sweep_table(speeds, finished),
        case=case,
    )
