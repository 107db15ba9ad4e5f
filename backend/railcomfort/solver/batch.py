"""Many runs through one lockstep kernel: ``simulate_many``.

Runs that share the structure and the time integration (see :func:`batch_key`) advance together
in the slots of one :class:`Lockstep`: the factorisation is shared and the structure's
substitutions and products run over one column per run. A run that finishes leaves its slot to
the next waiting run, so runs of different lengths (different speeds) share a batch. Every run
keeps its own vehicle, irregularity, contact state, counters and control flags, and its
:class:`~railcomfort.solver.result.Result` is built exactly as ``simulate`` builds it (the same
bits: the kernel applies the same operations in the same order to a run alone or in any slot).

Runs whose wheels stand at the same places (same speed and start position: the realisations of
an ensemble point, the depths and placements of one speed) share more: the columns K̂⁻¹·e_d
under their wheels and, per step, the combined columns K̂⁻¹·N_i of each wheel, so that the
response to their contact loads is one rank-(number of wheels) update across them. The kernel
finds such runs among consecutive slots, so ``simulate_many`` loads the runs of a group in the
order (steps, speed, start position): runs at the same places fill adjacent slots and, having
the same length, end together and hand their slots to the next such set.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Hashable, Sequence
from typing import TypeVar

from ..errors import SolveCancelled
from ..model.case import Case
from . import kernels
from .newmark import Lockstep, Raw, SolveControl, batch_key
from .result import Result, build_result
from .system import System, build_system

T = TypeVar("T")

MIN_BATCH = 4
"""Fewest runs that a batch takes when ``batch_size`` allows more: below it the loops across the
runs save nothing (k = 2 runs at about the single-run speed per run-step, k = 4 at twice it), so
smaller groups go through ``simulate`` one by one."""

DEFAULT_BATCH = 32
"""Most slots per batch when ``batch_size`` is not given (about the best k of
``benchmarks/throughput.py``; each chunk of the study runner is one batch of this many slots or
fewer, see ``_slots``)."""


CHUNK_RUNS = 4 * DEFAULT_BATCH
"""Most runs in one chunk of :func:`work_chunks` when costs are given: a remote task (Dask)
reports its progress when it ends, so a large study reports every few lockstep batches."""


def _piece_sizes(n: int) -> list[int]:
    """Sizes of the near-equal pieces, at most :data:`CHUNK_RUNS` each, that n runs at the same
    places are cut into: whole rounds of :data:`DEFAULT_BATCH` runs each, the rest in the last, so
    that only one round of the set's batches runs with columns left empty (300 runs: 96, 96, 108,
    not three pieces of 100, each of whose last four runs took a block of 8 columns alone)."""
    parts = max(1, math.ceil(n / CHUNK_RUNS))
    rounds, rest = divmod(n, DEFAULT_BATCH)
    while True:
        sizes = [DEFAULT_BATCH * (rounds * (j + 1) // parts - rounds * j // parts) for j in range(parts)]
        sizes[-1] += rest
        if max(sizes) <= CHUNK_RUNS:
            return [size for size in sizes if size]
        parts += 1


def work_chunks(
    items: Sequence[T],
    workers: int,
    cost: Callable[[T], float] | None = None,
    place: Callable[[T], Hashable] | None = None,
) -> list[list[T]]:
    """``items`` in chunks for ``workers`` processes, each chunk solved by one ``simulate_many``.

    Without ``cost``: consecutive chunks of at most :data:`DEFAULT_BATCH` items (one lockstep
    batch), small enough that every worker gets four chunks or more; at least one item each.

    With ``cost`` (an item's work, e.g. its time steps) and ``place`` (items with equal places
    stand at the same wheel positions: same speed and start): chunks balanced by work. The items
    of one place stay together (their batch shares the columns under the wheels; a place with
    more than :data:`CHUNK_RUNS` items is cut into near-equal pieces of whole rounds of
    :data:`DEFAULT_BATCH`, ``_piece_sizes``), and the pieces go, dearest
    first, to the cheapest chunk with room for them (the largest-first rule) among
    ``max(workers, items / CHUNK_RUNS)`` chunks: one chunk per worker for a small study, each a
    mix of long and short runs that one lockstep batch works through in lanes of slots (a slot
    freed by a short run takes the next one). Chunks come dearest first."""
    workers = max(1, workers)
    if cost is None:
        size = max(1, min(DEFAULT_BATCH, math.ceil(len(items) / (4 * workers))))
        return [list(items[i : i + size]) for i in range(0, len(items), size)]
    costs = [float(cost(item)) for item in items]
    sets: dict[Hashable, list[int]] = {}
    for i, item in enumerate(items):
        sets.setdefault(place(item) if place is not None else i, []).append(i)
    pieces: list[list[int]] = []
    for members in sets.values():
        start = 0
        for size in _piece_sizes(len(members)):
            pieces.append(members[start : start + size])
            start += size
    pieces.sort(key=lambda piece: -sum(costs[i] for i in piece))
    chunks: list[list[int]] = [[] for _ in range(max(workers, math.ceil(len(items) / CHUNK_RUNS)))]
    spent = [0.0] * len(chunks)
    for piece in pieces:
        room = [j for j in range(len(chunks)) if len(chunks[j]) + len(piece) <= CHUNK_RUNS]
        if not room:
            chunks.append([])
            spent.append(0.0)
            room = [len(chunks) - 1]
        j = min(room, key=lambda j: (spent[j], j))
        chunks[j] += piece
        spent[j] += sum(costs[i] for i in piece)
    order = sorted((j for j in range(len(chunks)) if chunks[j]), key=lambda j: -spent[j])
    return [[items[i] for i in chunks[j]] for j in order]


def finish(system: System, raw: Raw, warnings: list[str], started: float, histories: bool = True) -> Result:
    """The Result of a finished integration, the one path for ``simulate`` and ``simulate_many``:
    raises SolveCancelled when cancelled, warns about contact chatter, gives a failed Result when
    the integration went non-finite, else builds the Result (``started``: perf_counter at the
    run's start, for the wall time in ``summary["cost"]``; ``histories=False``: the summary only,
    see ``build_result``)."""
    case = system.case
    if raw.status == kernels.STATUS_CANCELLED:
        raise SolveCancelled(f"cancelled after {raw.steps_done} of {system.nsteps} steps")
    if raw.chatter_steps:
        warnings.append(
            f"the contact state did not settle within simulation.max_contact_iterations in {raw.chatter_steps} "
            "step(s) (contact chatter); forces there are the last iterate, clipped at zero"
        )
    if raw.status == kernels.STATUS_NONFINITE:
        msg = f"the integration became non-finite at step {raw.steps_done} of {system.nsteps}"
        return Result(case=case, summary={"status": "failed", "message": msg}, histories={}, warnings=warnings,
                      status="failed", message=msg)  # fmt: skip
    return build_result(system, raw, warnings, started=started, histories=histories)


def _order(system: System, index: int) -> tuple:
    """Loading order in a batch: longest first, then runs at the same places together."""
    return (-system.nsteps, float(system.speed), tuple(float(x) for x in system.contact_x0), index)


def _slots(k: int, systems: Sequence[System]) -> int:
    """Slots for a batch of these runs, at most k, fitted to the usual number of runs that stand at
    the same places (same speed and start: they end together). Ten such runs per speed: 30 slots,
    not 32, so that a set that ends frees adjacent slots that the next set fills whole (sets never
    split into groups that each need their own combined columns). A set of k or more: k slots,
    whole blocks of columns. A hundred: 32 slots, three full rounds and four runs in a block of 8
    columns; 25 slots (four rounds of 25 runs in blocks of 32 columns, whose empty columns cost
    what full ones cost) measured 15 % slower per run-step (4.7–5.0 against 5.6–5.8 µs)."""
    k = min(k, len(systems))
    set_sizes = Counter(_order(s, 0)[:3] for s in systems).values()
    runs_in_sets_of: Counter = Counter()
    for size in set_sizes:
        runs_in_sets_of[size] += size
    usual = max(runs_in_sets_of, key=lambda size: (runs_in_sets_of[size], size))
    if usual < MIN_BATCH:
        return k
    if usual >= k:
        return k
    return usual * (k // usual)


def simulate_many(
    cases: Sequence[Case | dict],
    *,
    batch_size: int | None = None,
    controls: Sequence[SolveControl | None] | None = None,
    on_result: Callable[[int, Result], None] | None = None,
    histories: bool = True,
) -> list[Result]:
    """Run many cases, in lockstep batches where they are compatible.

    Parameters
    ----------
    cases : sequence of Case or dict
        The runs (dicts are validated as by ``simulate``).
    batch_size : int, optional
        Most slots per batch, k (default ``DEFAULT_BATCH``), fitted to the sets of runs at the
        same places (see ``_slots``); 1 runs every case through ``simulate``.
    controls : sequence of SolveControl or None, optional
        One per case: its ``progress`` is updated and its ``cancel()`` is honoured every
        ``newmark.CHUNK_STEPS`` steps of the batch; cancelling one run does not stop the others.
    on_result : callable, optional
        ``on_result(i, result)`` as each run ends (not in input order).
    histories : bool, optional
        False: each Result, also the one ``on_result`` sees, comes without its histories, and
        the histories that the summary does not read are never formed (the summary is the
        same), so a chunk of many long runs holds summaries only.

    Returns
    -------
    list of Result
        In the order of ``cases``; each equals ``simulate(cases[i])`` (bit for bit; the contract
        is 1e-9 relative) except the timing entries of ``summary["cost"]`` (a batched run's
        ``kernel_seconds`` is its share of the batch's kernel time) and ``column_solves``
        (runs at the same positions share the cached columns). A cancelled run gives a Result
        with ``status == "cancelled"`` and no histories instead of raising ``SolveCancelled``.

    Notes
    -----
    Runs are grouped by :func:`~railcomfort.solver.newmark.batch_key`; a group of fewer than
    ``min(MIN_BATCH, batch_size)`` runs, or ``batch_size == 1``, goes through ``simulate``. In a
    group the longest runs start first, runs at the same places (speed and start position) in
    adjacent slots, and a finished run's slot is refilled at once, so slots idle only at the very
    end. Memory: the returned histories, plus per batch about
    ``k·(256 + 4 + c)·n`` floats for n structural DOFs (cached columns, the state x1, x2, f and
    the loads, the combined columns of c = the spring contacts rounded up to four).
    """
    from . import simulate

    k = DEFAULT_BATCH if batch_size is None else int(batch_size)
    if k < 1:
        raise ValueError(f"batch_size must be >= 1, got {batch_size}")
    cases = [c if isinstance(c, Case) else Case.model_validate(c) for c in cases]
    if controls is not None and len(controls) != len(cases):
        raise ValueError(f"controls must have one entry per case ({len(cases)}), got {len(controls)}")
    ctrls = list(controls) if controls is not None else [None] * len(cases)
    results: list[Result | None] = [None] * len(cases)

    def done(i: int, res: Result) -> None:
        if not histories:
            res.histories = {}
        if on_result is not None:
            on_result(i, res)
        results[i] = res

    def cancelled(i: int, message: str) -> Result:
        return Result(case=cases[i], summary={"status": "cancelled", "message": message}, histories={},
                      warnings=[], status="cancelled", message=message)  # fmt: skip

    built: dict[int, tuple[System, list[str], float]] = {}
    groups: dict[tuple, list[int]] = {}
    for i, case in enumerate(cases):
        t0 = time.perf_counter()
        warnings = case.warnings()
        system = build_system(case)
        built[i] = (system, warnings, time.perf_counter() - t0)
        groups.setdefault(batch_key(system), []).append(i)

    for members in groups.values():
        if k == 1 or len(members) < min(MIN_BATCH, k):
            for i in members:
                built.pop(i)
                try:
                    done(i, simulate(cases[i], control=ctrls[i]))
                except SolveCancelled as exc:
                    done(i, cancelled(i, str(exc)))
            continue
        # pop() takes the longest first; runs at the same places (speed, start) next to each other
        waiting = sorted(members, key=lambda i: _order(built[i][0], i), reverse=True)
        batch = Lockstep(built[waiting[-1]][0], _slots(k, [built[i][0] for i in members]))
        while waiting or batch.busy:
            for slot in batch.free_slots():
                if not waiting:
                    break
                i = waiting.pop()
                batch.load(slot, i, built[i][0], ctrls[i], histories=histories)
            for run, raw in batch.advance():
                system, warnings, build_seconds = built.pop(run.index)
                started = time.perf_counter() - build_seconds - run.kernel_seconds
                try:
                    done(run.index, finish(system, raw, warnings, started, histories=histories))
                except SolveCancelled as exc:
                    done(run.index, cancelled(run.index, str(exc)))
    return results  # type: ignore[return-value]
