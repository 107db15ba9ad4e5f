"""Every read and write of runs and sweeps, shared by the web process and the workers.

The repository owns the records: it builds the rows and answers with its own dataclasses
(:class:`RunItem`, :class:`RunDetail`, :class:`NewRun`, :class:`SweepItem`, :class:`SweepDetail`);
no route or job sees an ORM row.

State changes are compare-and-set updates (``UPDATE … WHERE status = … AND attempt = …``)
so that a late or duplicated job can never overwrite the accepted outcome: a job first
claims its run (queued → running, attempt + 1) and every later write names that attempt.
"""

from __future__ import annotations

import functools
import math
import secrets
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields
from datetime import datetime, timedelta
from typing import Any

from sqlalchemy import String, bindparam, cast, delete, func, or_, select, update
from sqlalchemy import case as sql_case

from .db import ACTIVE, Database, RunRow, SweepRow, utcnow


def new_id() -> str:
    """A 16-hex-digit random id."""
    return secrets.token_hex(8)


def finite_json(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): finite_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v) for v in value]
    if hasattr(value, "item") and callable(value.item):  # numpy scalar
        return finite_json(value.item())
    if hasattr(value, "tolist") and callable(value.tolist):  # numpy array
        return finite_json(value.tolist())
    return value


@functools.cache
def brief_paths() -> tuple[tuple[str, ...], ...]:
    """The case fields of a run's brief: those the case schema marks ``x-brief``
    (railcomfort.model.display), as paths of keys, in the order of the schema."""
    from railcomfort import Case

    schema = Case.model_json_schema()
    defs = schema.get("$defs", {})
    out: list[tuple[str, ...]] = []

    def walk(node: dict, prefix: tuple[str, ...]) -> None:
        for name, prop in node.get("properties", {}).items():
            ref = prop.get("$ref", "")
            if ref.startswith("#/$defs/"):
                walk(defs[ref.removeprefix("#/$defs/")], (*prefix, name))
            elif "x-brief" in prop:
                out.append((*prefix, name))

    walk(schema, ())
    return tuple(out)


def case_brief(case: Any) -> dict[str, Any] | None:
    """The identifying subset of a case (never its measured profile), in the case's own nesting,
    stored with the run so that a list never reads the case JSON; a missing field is None."""
    if not isinstance(case, dict):
        return None
    out: dict[str, Any] = {}
    for path in brief_paths():
        node: Any = case
        into = out
        for key in path[:-1]:
            node = node.get(key) if isinstance(node, dict) else None
            into = into.setdefault(key, {})
        into[path[-1]] = node.get(path[-1]) if isinstance(node, dict) else None
    return out


@dataclass(frozen=True)
class RunItem:
    """A run as a list shows it: state and labels, no case, no results."""

    id: str
    status: str
    progress: float
    created_at: datetime
    updated_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    preset: str | None
    sweep_id: str | None
    attempt: int
    lost: int
    error: str | None
    worst_location: str | None
    brief: dict | None
    name: str | None
    notes: str | None
    tags: list | None
    priority: int | None
    whatif_session: str | None


@dataclass(frozen=True)
class RunDetail(RunItem):
    """A run as its resource shows it, without its case (read once per run, see readcache)."""

    summary: dict | None
    warnings: list | None
    signals: list | None
    points: int | None
    wall_seconds: float | None
    worker: str | None
    sweep_key: dict | None
    histories_file: str | None


@dataclass(frozen=True)
class NewRun(RunDetail):
    """A run just made by :func:`new_run` (queued, not yet written): its resource and its case."""

    case: dict
    sweep_index: int | None


_ITEM_COLUMNS = [getattr(RunRow, f) for f in RunItem.__dataclass_fields__]
_DETAIL_COLUMNS = [getattr(RunRow, f) for f in RunDetail.__dataclass_fields__]
# the columns a new row is written with (the others stay NULL until a worker sets them)
_NEW_COLUMNS = (
    *("id", "status", "progress", "created_at", "updated_at", "preset", "case", "sweep_id", "sweep_index"),
    *("sweep_key", "attempt", "lost", "name", "notes", "tags", "brief", "priority", "whatif_session"),
)


# --------------------------------------------------------------------------- runs (web side)


def new_run(
    case: dict,
    preset: str | None = None,
    sweep_id: str | None = None,
    sweep_index: int | None = None,
    sweep_key: dict | None = None,
    name: str | None = None,
    notes: str | None = None,
    tags: list[str] | None = None,
    priority: int = 0,
    whatif_session: str | None = None,
) -> NewRun:
    """A queued run of ``case``, with a new id; written by :func:`insert_run` or :func:`insert_sweep`."""
    now = utcnow()
    unset = dict.fromkeys(f.name for f in fields(NewRun))  # what a worker fills in stays None
    return NewRun(
        **{
            **unset,
            "id": new_id(),
            "status": "queued",
            "progress": 0.0,
            "created_at": now,
            "updated_at": now,
            "attempt": 0,
            "lost": 0,
            "preset": preset,
            "case": case,
            "brief": case_brief(case),
            "sweep_id": sweep_id,
            "sweep_index": sweep_index,
            "sweep_key": sweep_key,
            "name": name,
            "notes": notes,
            "tags": list(tags or []),
            "priority": priority,
            "whatif_session": whatif_session,
        }
    )


def _run_row(run: NewRun) -> RunRow:
    return RunRow(**{c: getattr(run, c) for c in _NEW_COLUMNS})


def _like(text: str) -> str:
    return "%" + text.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_") + "%"


def _label_conds(model: Any, q: str | None, tag: str | None) -> list:
    conds = []
    if q:
        pattern = _like(q.lower())
        conds.append(
            or_(
                func.lower(model.name).like(pattern, escape="\\"),
                func.lower(model.notes).like(pattern, escape="\\"),
            )
        )
    if tag:  # tags are a JSON list of strings that cannot hold quotes (schemas.TAG_PATTERN)
        conds.append(cast(model.tags, String).like(_like(f'"{tag}"'), escape="\\"))
    return conds


def list_runs(
    db: Database,
    status: str | None = None,
    sweep_id: str | None = None,
    standalone: bool = False,
    limit: int = 100,
    offset: int = 0,
    q: str | None = None,
    tag: str | None = None,
    whatif_session: str | None = None,
) -> tuple[list[RunItem], int]:
    """One page of runs, newest first, and the number matching; never reads a case or a summary.
    What-if re-runs are left out unless ``whatif_session`` names their session."""
    conds = _label_conds(RunRow, q, tag)
    if whatif_session:
        conds.append(RunRow.whatif_session == whatif_session)
    else:
        conds.append(RunRow.whatif_session.is_(None))
    if status:
        conds.append(RunRow.status == status)
    if sweep_id:
        conds.append(RunRow.sweep_id == sweep_id)
    if standalone:
        conds.append(RunRow.sweep_id.is_(None))
    with db.read() as s:
        count = s.scalar(select(func.count()).select_from(RunRow).where(*conds)) or 0
        rows = s.execute(
            select(*_ITEM_COLUMNS)
            .where(*conds)
            .order_by(RunRow.created_at.desc(), RunRow.id.desc())
            .limit(limit)
            .offset(offset)
        ).all()
    return [RunItem(*r) for r in rows], int(count)


def run_item(db: Database, run_id: str) -> RunItem | None:
    with db.read() as s:
        r = s.execute(select(*_ITEM_COLUMNS).where(RunRow.id == run_id)).first()
    return RunItem(*r) if r is not None else None


_VERSION = select(RunRow.status, RunRow.updated_at).where(RunRow.id == bindparam("run_id"))
_TABLE_VERSION = select(func.count(), func.max(RunRow.updated_at))


def run_version(db: Database, run_id: str) -> tuple[str, datetime] | None:
    """(status, updated_at) of a run: what a cached answer is checked against (a Core query on a
    pooled connection: no ORM session for the hottest read)."""
    with db.engine.connect() as conn:
        r = conn.execute(_VERSION, {"run_id": run_id}).first()
    return (r[0], r[1]) if r is not None else None


def runs_version(db: Database) -> tuple[int, datetime | None]:
    """(number of runs, newest updated_at): changes with every write of any run."""
    with db.engine.connect() as conn:
        r = conn.execute(_TABLE_VERSION).first()
    return (int(r[0]), r[1]) if r is not None else (0, None)


def run_detail(db: Database, run_id: str) -> RunDetail | None:
    with db.read() as s:
        r = s.execute(select(*_DETAIL_COLUMNS).where(RunRow.id == run_id)).first()
    return RunDetail(*r) if r is not None else None


def run_case(db: Database, run_id: str) -> dict | None:
    with db.read() as s:
        return s.scalar(select(RunRow.case).where(RunRow.id == run_id))


def whatif_runs(db: Database, session: str) -> list[tuple[str, str]]:
    """(id, status) of a what-if session's runs, newest first."""
    with db.read() as s:
        rows = s.execute(
            select(RunRow.id, RunRow.status)
            .where(RunRow.whatif_session == session)
            .order_by(RunRow.created_at.desc(), RunRow.id.desc())
        ).all()
    return [(r[0], r[1]) for r in rows]


def keep_run(db: Database, run_id: str, name: str | None = None) -> bool:
    """A what-if re-run becomes a stored run (listed, never pruned)."""
    values: dict[str, Any] = {"whatif_session": None, "priority": 0, "updated_at": utcnow()}
    if name is not None:
        values["name"] = name
    with db.write() as s:
        res = s.execute(update(RunRow).where(RunRow.id == run_id).values(**values))
        return res.rowcount > 0


def cancel_run(db: Database, run_id: str) -> bool:
    """Mark a queued or running run cancelled; the worker's monitor sees it and stops the solve."""
    now = utcnow()
    with db.write() as s:
        res = s.execute(
            update(RunRow)
            .where(RunRow.id == run_id, RunRow.status.in_(ACTIVE))
            .values(status="cancelled", finished_at=now, updated_at=now, error="cancelled by request")
        )
        return res.rowcount > 0


def delete_run(db: Database, run_id: str) -> bool:
    """Delete a run (its worker, if any, sees the row vanish and stops); False if there is none."""
    with db.write() as s:
        res = s.execute(delete(RunRow).where(RunRow.id == run_id))
        return res.rowcount > 0


def active_runs(db: Database) -> list[tuple[str, str, int, int, str | None, datetime | None, int]]:
    """(id, status, attempt, lost, worker, heartbeat_at, priority) of every queued or running run,
    oldest first."""
    with db.read() as s:
        rows = s.execute(
            select(
                RunRow.id,
                RunRow.status,
                RunRow.attempt,
                RunRow.lost,
                RunRow.worker,
                RunRow.heartbeat_at,
                RunRow.priority,
            )
            .where(RunRow.status.in_(ACTIVE))
            .order_by(RunRow.created_at, RunRow.sweep_index)
        ).all()
    return [(r[0], r[1], int(r[2] or 0), int(r[3] or 0), r[4], r[5], int(r[6] or 0)) for r in rows]


def _back_in_queue(db: Database, run_id: str, running: int, **values: Any) -> bool:
    """running (attempt ``running``) → queued, with no worker, progress or heartbeat, and
    ``values``; False if the run is no longer that attempt's."""
    with db.write() as s:
        res = s.execute(
            update(RunRow)
            .where(RunRow.id == run_id, RunRow.status == "running", RunRow.attempt == running)
            .values(
                status="queued", progress=0.0, worker=None, heartbeat_at=None, updated_at=utcnow(), **values
            )
        )
        return res.rowcount > 0


def requeue(db: Database, run_id: str, attempt: int, charge: bool = True) -> bool:
    """Put a running run whose worker is gone back in the queue (if nobody else did); ``charge``
    counts the loss against the run (``lost`` + 1)."""
    return _back_in_queue(db, run_id, attempt, lost=RunRow.lost + (1 if charge else 0))


def fail_active(db: Database, run_id: str, message: str) -> bool:
    now = utcnow()
    with db.write() as s:
        res = s.execute(
            update(RunRow)
            .where(RunRow.id == run_id, RunRow.status.in_(ACTIVE))
            .values(status="failed", error=message, finished_at=now, updated_at=now)
        )
        return res.rowcount > 0


def status_counts(db: Database) -> dict[str, int]:
    with db.read() as s:
        rows = s.execute(select(RunRow.status, func.count()).group_by(RunRow.status)).all()
    return {status: int(n) for status, n in rows}


# --------------------------------------------------------------------------- runs (worker side)


@dataclass(frozen=True)
class Claim:
    attempt: int
    case: dict
    sweep_id: str | None = None
    sweep_key: dict | None = None


_RUNS = RunRow.__table__


def _claim_statement(*conditions: Any) -> Any:
    """queued → running for a worker (``c_worker``), the next attempt, its clocks started
    (``c_now``), for the run ``c_id`` if ``conditions`` hold too; returns what a :class:`Claim`
    holds."""
    return (
        update(_RUNS)
        .where(_RUNS.c.id == bindparam("c_id"), _RUNS.c.status == "queued", *conditions)
        .values(
            status="running",
            attempt=_RUNS.c.attempt + 1,
            progress=0.0,
            started_at=bindparam("c_now"),
            heartbeat_at=bindparam("c_now"),
            updated_at=bindparam("c_now"),
            worker=bindparam("c_worker"),
            error=None,
        )
        .returning(_RUNS.c.attempt, _RUNS.c.case, _RUNS.c.sweep_id, _RUNS.c.sweep_key)
    )


_CLAIM = _claim_statement()
_CLAIM_UNTRIED = _claim_statement(_RUNS.c.attempt == 0)
"""A batch's claim of one untried point by its id (a statement a point, in one transaction: an
update of all at once by ``id IN (…)`` made SQLite search its status index, every queued run)."""


def claim(db: Database, run_id: str, worker: str) -> Claim | None:
    """queued → running for this worker; None if the run is gone, cancelled, finished or taken."""
    with db.write() as s:
        row = s.execute(_CLAIM, {"c_id": run_id, "c_now": utcnow(), "c_worker": worker}).first()
    return Claim(int(row[0]), row[1], row[2], row[3]) if row is not None else None


def claim_siblings(
    db: Database, sweep_id: str, worker: str, limit: int, speed: float | None = None
) -> list[tuple[str, Claim]]:
    """Up to ``limit`` queued runs of sweep ``sweep_id`` that no worker has tried before (attempt
    0), those at ``speed`` first (their wheels stand at the same places: they share a lockstep
    batch's columns and end together), then the others in grid order; claimed for this worker as
    :func:`claim` does, all in one transaction (a run another worker takes meanwhile is left to
    it; a transaction a run took 1.5 ms of CPU each, 24 ms for a batch of 16)."""
    if limit < 1:
        return []
    with db.read() as s:
        rows = s.execute(
            select(RunRow.id, RunRow.sweep_key)
            .where(RunRow.sweep_id == sweep_id, RunRow.status == "queued", RunRow.attempt == 0)
            .order_by(RunRow.sweep_index)
        ).all()
    same = [r[0] for r in rows if isinstance(r[1], dict) and r[1].get("speed") == speed]
    taken = set(same)
    ids = (same + [r[0] for r in rows if r[0] not in taken])[:limit]
    if not ids:
        return []
    claimed = []
    with db.write() as s:
        for run_id in ids:
            row = s.execute(_CLAIM_UNTRIED, {"c_id": run_id, "c_now": utcnow(), "c_worker": worker}).first()
            if row is not None:
                claimed.append((run_id, Claim(int(row[0]), row[1], row[2], row[3])))
    return claimed


def heartbeat(db: Database, run_id: str, attempt: int, progress: float) -> bool:
    """Record progress; False when this attempt should stop (cancelled, deleted or superseded)."""
    return run_id not in heartbeats(db, [(run_id, attempt, progress)])


def release(db: Database, run_id: str, attempt: int) -> bool:
    """Undo a :func:`claim` of a run not yet started (a sibling a batch has no room for): back in
    the queue with its attempt as before, so that its own job claims it as a first attempt."""
    return _back_in_queue(db, run_id, attempt, attempt=attempt - 1, started_at=None)


_BEAT = (
    update(_RUNS)
    .where(
        _RUNS.c.id == bindparam("b_id"),
        _RUNS.c.attempt == bindparam("b_attempt"),
        _RUNS.c.status == "running",
    )
    .values(progress=bindparam("b_progress"), heartbeat_at=bindparam("b_now"), updated_at=bindparam("b_now"))
)
"""A heartbeat's compare-and-set update of one run, executed for a batch's runs at once."""


def heartbeats(db: Database, beats: Sequence[tuple[str, int, float]]) -> set[str]:
    """:func:`heartbeat` for several runs ``(run_id, attempt, progress)`` in one transaction;
    returns the ids whose attempt should stop.

    Two statements whatever the number of runs (a batch's monitor beats five times a second): the
    compare-and-set update executed for every run at once, then the runs still this attempt's,
    read by their ids (``benchmarks/batch_writes.py``: 1.0 ms of CPU a beat for 16 runs; one
    ORM update a run took 8.8–10 ms, 5 % of a worker's core)."""
    if not beats:
        return set()
    now = utcnow()
    rows = [
        {
            "b_id": run_id,
            "b_attempt": attempt,
            "b_progress": min(max(float(progress), 0.0), 1.0),
            "b_now": now,
        }
        for run_id, attempt, progress in beats
    ]
    with db.write() as s:
        s.execute(_BEAT, rows)
        # by the ids alone (with the status in the query, SQLite searched its status index)
        now_held = s.execute(
            select(_RUNS.c.id, _RUNS.c.attempt, _RUNS.c.status).where(
                _RUNS.c.id.in_([run_id for run_id, _, _ in beats])
            )
        )
        ours = {(run_id, attempt) for run_id, attempt, status in now_held if status == "running"}
    return {run_id for run_id, attempt, _ in beats if (run_id, attempt) not in ours}


def finish(db: Database, run_id: str, attempt: int, status: str, **values: Any) -> bool:
    """running → ``status`` for this attempt; False if the run was cancelled or taken meanwhile."""
    now = utcnow()
    extra = {"progress": 1.0} if status == "succeeded" else {}
    with db.write() as s:
        res = s.execute(
            update(RunRow)
            .where(RunRow.id == run_id, RunRow.attempt == attempt, RunRow.status == "running")
            .values(status=status, finished_at=now, updated_at=now, heartbeat_at=now, **extra, **values)
        )
        return res.rowcount > 0


# --------------------------------------------------------------------------- sweeps


@dataclass(frozen=True)
class SweepItem:
    """A sweep as a list shows it: its grid and labels, not its case."""

    id: str
    created_at: datetime
    preset: str | None
    speeds: list
    abruptness: list
    placements: list
    total: int
    samples: int
    name: str | None
    notes: str | None
    tags: list | None
    stopped_at: datetime | None


@dataclass(frozen=True)
class SweepDetail(SweepItem):
    """A sweep with its base case."""

    case: dict


_SWEEP_ITEM_COLUMNS = [getattr(SweepRow, f) for f in SweepItem.__dataclass_fields__]
_SWEEP_DETAIL_COLUMNS = [getattr(SweepRow, f) for f in SweepDetail.__dataclass_fields__]


def new_sweep(
    case: dict,
    speeds: Sequence[float],
    abruptness: Sequence[float],
    placements: Sequence[str],
    total: int,
    samples: int = 1,
    preset: str | None = None,
    name: str | None = None,
    notes: str | None = None,
    tags: Sequence[str] | None = None,
) -> SweepDetail:
    """A sweep of ``total`` runs with a new id; written with its runs by :func:`insert_sweep`."""
    return SweepDetail(
        id=new_id(),
        created_at=utcnow(),
        preset=preset,
        speeds=list(speeds),
        abruptness=[float(a) for a in abruptness],
        placements=list(placements),
        total=total,
        samples=samples,
        name=name,
        notes=notes,
        tags=list(tags or []),
        stopped_at=None,
        case=case,
    )


def insert_sweep(db: Database, sweep: SweepDetail, runs: Sequence[NewRun]) -> None:
    row = SweepRow(**{f.name: getattr(sweep, f.name) for f in fields(sweep) if f.name != "stopped_at"})
    with db.write() as s:
        s.add(row)
        s.flush()
        s.add_all([_run_row(r) for r in runs])


def insert_run(db: Database, run: NewRun) -> None:
    with db.write() as s:
        s.add(_run_row(run))


def get_sweep(db: Database, sweep_id: str) -> SweepDetail | None:
    with db.read() as s:
        r = s.execute(select(*_SWEEP_DETAIL_COLUMNS).where(SweepRow.id == sweep_id)).first()
    return SweepDetail(*r) if r is not None else None


@dataclass
class SweepChild:
    id: str
    index: int | None
    key: dict | None
    status: str
    progress: float
    summary: dict | None


def sweep_children(db: Database, sweep_id: str, with_summaries: bool) -> list[SweepChild]:
    """Every grid point of a sweep with its run: a run shared by identical points appears once per point."""
    cols = [RunRow.id, RunRow.sweep_index, RunRow.sweep_key, RunRow.status, RunRow.progress]
    if with_summaries:
        cols.append(RunRow.summary)
    with db.read() as s:
        rows = s.execute(select(*cols).where(RunRow.sweep_id == sweep_id).order_by(RunRow.sweep_index)).all()
    out = []
    for r in rows:
        key = dict(r[2]) if isinstance(r[2], dict) else r[2]
        also = key.pop("also", []) if isinstance(key, dict) else []
        summary = r[5] if with_summaries else None
        out.append(SweepChild(r[0], r[1], key, r[3], float(r[4] or 0.0), summary))
        # a run shared by identical grid points (depth 0 at every placement) stands for each of them
        out.extend(SweepChild(r[0], r[1], dict(k), r[3], float(r[4] or 0.0), summary) for k in also)
    return out


@dataclass(frozen=True)
class SweepProgress:
    """A sweep's runs by status, and their summed progress (a finished run counts 1)."""

    counts: dict[str, int]
    progress: float


def _tally(groups: Iterable[tuple[str, int, float]]) -> SweepProgress:
    """From (status, number of runs, their summed progress) groups."""
    counts: dict[str, int] = {}
    progress = 0.0
    for status, n, summed in groups:
        counts[status] = counts.get(status, 0) + int(n)
        progress += float(summed or 0.0) if status in ACTIVE else float(n)
    return SweepProgress(counts, progress)


def sweep_progress(children: Iterable[SweepChild]) -> SweepProgress:
    """The progress of :func:`sweep_children` (a run shared by identical grid points counts once)."""
    runs = {c.id: c for c in children}
    return _tally((c.status, 1, c.progress) for c in runs.values())


def sweep_version(db: Database, sweep_id: str) -> tuple[Any, ...] | None:
    """(stopped_at, number of runs, active runs, newest updated_at of its runs) of a sweep, or None
    (no such sweep): changes with every write of the sweep or of any of its runs (indexed by
    ``ix_runs_sweep``); the sweep is final when no run is active."""
    with db.engine.connect() as conn:
        row = conn.execute(select(SweepRow.stopped_at).where(SweepRow.id == sweep_id)).first()
        if row is None:
            return None
        runs = conn.execute(
            select(
                func.count(),
                func.sum(sql_case((RunRow.status.in_(ACTIVE), 1), else_=0)),
                func.max(RunRow.updated_at),
            ).where(RunRow.sweep_id == sweep_id)
        ).first()
    return (row[0], int(runs[0] or 0), int(runs[1] or 0), runs[2])


def sweep_status_counts(db: Database, sweep_ids: Iterable[str]) -> dict[str, SweepProgress]:
    """The progress of each sweep, counted in the database."""
    ids = list(sweep_ids)
    groups: dict[str, list[tuple[str, int, float]]] = {i: [] for i in ids}
    if ids:
        with db.read() as s:
            rows = s.execute(
                select(RunRow.sweep_id, RunRow.status, func.count(), func.sum(RunRow.progress))
                .where(RunRow.sweep_id.in_(ids))
                .group_by(RunRow.sweep_id, RunRow.status)
            ).all()
        for sid, status, n, summed in rows:
            groups[sid].append((status, n, summed))
    return {i: _tally(g) for i, g in groups.items()}


def list_sweeps(
    db: Database, limit: int = 100, offset: int = 0, q: str | None = None, tag: str | None = None
) -> tuple[list[SweepItem], int]:
    conds = _label_conds(SweepRow, q, tag)
    with db.read() as s:
        count = s.scalar(select(func.count()).select_from(SweepRow).where(*conds)) or 0
        rows = s.execute(
            select(*_SWEEP_ITEM_COLUMNS)
            .where(*conds)
            .order_by(SweepRow.created_at.desc(), SweepRow.id.desc())
            .limit(limit)
            .offset(offset)
        ).all()
    return [SweepItem(*r) for r in rows], int(count)


def stop_sweep(db: Database, sweep_id: str) -> bool:
    """Stop a sweep: its queued and running points are cancelled, finished ones kept."""
    now = utcnow()
    with db.write() as s:
        res = s.execute(
            update(SweepRow)
            .where(SweepRow.id == sweep_id)
            .values(stopped_at=func.coalesce(SweepRow.stopped_at, now))
        )
        if res.rowcount == 0:
            return False
        s.execute(
            update(RunRow)
            .where(RunRow.sweep_id == sweep_id, RunRow.status.in_(ACTIVE))
            .values(
                status="cancelled", finished_at=now, updated_at=now, error="cancelled: the sweep was stopped"
            )
        )
    return True


def delete_sweep(db: Database, sweep_id: str) -> list[str] | None:
    """Cancel and delete a sweep and its children; the children's ids, or None if unknown."""
    with db.write() as s:
        sweep = s.get(SweepRow, sweep_id)
        if sweep is None:
            return None
        ids = list(s.scalars(select(RunRow.id).where(RunRow.sweep_id == sweep_id)))
        # the workers' monitors see the rows vanish and cancel their solves
        s.execute(delete(RunRow).where(RunRow.sweep_id == sweep_id))
        s.delete(sweep)
    return ids


def stale_cutoff(timeout: float) -> datetime:
    return utcnow() - timedelta(seconds=timeout)
