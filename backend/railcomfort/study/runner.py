"""Running a study: the grid's runs in parallel worker processes, in batches, summaries back.

A point is exactly the single run of its case (same ``simulate``). Runs go to the workers in
chunks balanced by their time steps, the runs at one speed together — they share the structure,
the time step, the step count and the wheel positions, so a worker advances them together
through :func:`railcomfort.solver.simulate_many` — and only the summaries come back: a
6480-run ensemble ships no histories between processes. Identical point cases (depth 0 at
every placement, say) are solved once and their summary shared.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

from ..model.case import Case
from ..solver.batch import work_chunks
from ..solver.system import estimate
from .grid import point_case, sweep_cases
from .table import sweep_table

__all__ = ["SweepResult", "sweep"]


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


def _solve_chunk(case_jsons: list[str]) -> list[dict]:
    from .. import solver

    cases = [Case.model_validate_json(c) for c in case_jsons]
    return [r.summary for r in solver.simulate_many(cases, histories=False)]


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
    progress line), counting every realisation. ``executor``: run the chunks there instead of
    local processes, any ``concurrent.futures.Executor`` — on a Dask cluster,
    ``distributed.Client(address).get_executor()`` (a chunk of runs is one task; only the
    summaries come back).
    """
    if not isinstance(case, Case):
        case = Case.model_validate(case)
    points = sweep_cases(case, speeds, abruptness, placements, parameters, samples)
    workers = workers or os.cpu_count() or 1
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
    done = 0

    def finish(chunk: list[str], results: list[dict]) -> None:
        nonlocal done
        for key, summary in zip(chunk, results):
            for i in unique[key]:
                summaries[i] = summary
                done += 1
        if on_point:
            on_point(done, len(points))

    chunks = work_chunks(jobs, workers, cost=steps_of.__getitem__, place=steps_of.__getitem__)
    if executor is not None:
        futs = {executor.submit(_solve_chunk, [first[k] for k in chunk]): chunk for chunk in chunks}
        for fut in as_completed(futs):
            finish(futs[fut], fut.result())
    elif workers == 1 or len(jobs) == 1:
        for chunk in chunks:
            finish(chunk, _solve_chunk([first[k] for k in chunk]))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = {pool.submit(_solve_chunk, [first[k] for k in chunk]): chunk for chunk in chunks}
            for fut in as_completed(futs):
                finish(futs[fut], fut.result())
    finished = [(p.key, summaries[p.index]) for p in points]
    return SweepResult(
        speeds=[float(s) for s in speeds],
        points=[{"key": k, "summary": s} for k, s in finished],
        table=sweep_table(speeds, finished),
        case=case,
    )
