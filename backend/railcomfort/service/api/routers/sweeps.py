"""Sweeps: a speed × abruptness × placement grid of child runs, and its sweep table."""

from __future__ import annotations

import math
import time
from typing import Annotated, Any

from fastapi import APIRouter, Query, Request, Response
from fastapi.responses import HTMLResponse, StreamingResponse
from pydantic import ValidationError

from railcomfort import Case
from railcomfort.errors import CaseError
from railcomfort.study import parse_speeds, sweep_cases, sweep_table

from ...settings import Settings
from ...store import repository as repo
from ...store.db import TERMINAL
from ..cases import SECONDS_PER_DOF_STEP, TooLarge, check_case, resolve
from ..deps import DbDep, DispatcherDep, NotifierDep, ReadsDep, SettingsDep, WriteAccess
from ..errors import InvalidInput, case_items, item
from ..events import event_response
from ..schemas import (
    TAG_PATTERN,
    ConvergencePublic,
    Index,
    Links,
    Placement,
    SweepBrief,
    SweepCreate,
    SweepPublic,
    SweepsPublic,
    TooLargePublic,
    sweep_axes,
)
from .common import (
    AUTH,
    ID,
    INVALID,
    cached_answer,
    discard,
    in_db,
    named_preset,
    not_found,
    not_found_doc,
    queue_sweep,
)

router = APIRouter(prefix="/sweeps", tags=["sweeps"])

NOT_FOUND = not_found_doc("sweep")
# what a grid error on a point case means in terms of the sweep body: the body field that sets it
_RENAME = sweep_axes()


FINAL = ("succeeded", "partial", "failed", "cancelled")


def _status(counts: dict[str, int], stopped: bool) -> str:
    queued, running = counts.get("queued", 0), counts.get("running", 0)
    finished = sum(counts.get(s, 0) for s in TERMINAL)
    if queued or running:
        return "running" if running or finished else "queued"
    if stopped:
        return "cancelled"
    succeeded = counts.get("succeeded", 0)
    if succeeded == finished:
        return "succeeded"
    return "partial" if succeeded else "failed"


def brief(row: repo.SweepItem, tally: repo.SweepProgress) -> SweepBrief:
    total = max(int(row.total), 1)
    stopped = row.stopped_at is not None
    counts = tally.counts
    return SweepBrief(
        id=row.id,
        status=_status(counts, stopped),  # type: ignore[arg-type]
        stopped=stopped,
        progress=min(1.0, tally.progress / total),
        done=counts.get("succeeded", 0),
        failed=counts.get("failed", 0),
        cancelled=counts.get("cancelled", 0),
        finished=sum(counts.get(s, 0) for s in TERMINAL),
        total=int(row.total),
        counts=counts,
        created_at=row.created_at,
        preset=row.preset,
        speeds=row.speeds,
        abruptness=row.abruptness,
        placements=row.placements,
        samples=int(row.samples or 1),
        name=row.name,
        notes=row.notes,
        tags=list(row.tags or []),
    )


def load(db: DbDep, sweep_id: str) -> repo.SweepDetail:
    row = repo.get_sweep(db, sweep_id) if ID.match(sweep_id) else None
    if row is None:
        raise not_found("sweep", sweep_id)
    return row


def _state(db: DbDep, sweep_id: str) -> SweepBrief | None:
    row = repo.get_sweep(db, sweep_id)
    if row is None:
        return None
    return brief(row, repo.sweep_status_counts(db, [sweep_id])[sweep_id])


def _key(point) -> dict:  # noqa: ANN001 - a study SweepPoint
    key = getattr(point, "key", None)
    if isinstance(key, dict):
        return dict(key)
    return {"speed": point.speed, "abruptness": point.abruptness, "placement": point.placement}


def _too_many(n: int, cap: int, samples: int) -> None:
    raise TooLarge(
        f"the sweep has {n} runs ({n // samples} grid points × {samples} samples), above the limit of {cap} "
        "(RAILCOMFORT_MAX_SWEEP_POINTS)",
        [{"field": "speeds", "value": None, "fits": None, "message": f"at most {cap} runs in all"}],
    )


def _speeds(value: list[float] | str, max_count: int) -> list[float]:
    """The speeds of a body; a 'start:stop:step' range is counted before any speed is made."""
    if not isinstance(value, str):
        return [float(v) for v in value]
    text = value.strip()
    if ":" in text:

        def bad(message: str) -> InvalidInput:
            return InvalidInput(
                [item("speeds", f"{message}, got {text[:80]!r}", text[:80], ["body", "speeds"])]
            )

        parts = text.split(":")
        try:
            start, stop, step = (float(p) for p in parts) if len(parts) == 3 else (None, None, None)
        except ValueError:
            start = stop = step = None
        if start is None:
            raise bad("expected start:stop:step in m/s")
        if not all(math.isfinite(p) for p in (start, stop, step)):
            raise bad("start:stop:step must be finite m/s values")
        if step <= 0 or stop < start:
            raise bad("start:stop:step needs step > 0 and stop >= start [m/s]")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > max_count:
            raise TooLarge(
                f"speeds {text!r} gives {count:.3g} speeds; with the other lists at most {max_count} fit "
                "(RAILCOMFORT_MAX_SWEEP_POINTS)",
                [
                    {
                        "field": "speeds",
                        "value": text,
                        "fits": max_count,
                        "message": f"{count:.3g} speeds; at most {max_count} fit (use a larger step)",
                    }
                ],
            )
    try:
        return parse_speeds(text)
    except CaseError as exc:
        raise InvalidInput(case_items(exc, ["body"])) from None


def _distinct(values: list, field: str) -> None:
    seen = set()
    for v in values:
        if v in seen:
            raise InvalidInput(
                [item(field, f"values must be distinct, {v!r} appears twice", v, ["body", field])]
            )
        seen.add(v)


@router.post(
    "",
    status_code=202,
    response_model=SweepPublic,
    dependencies=[WriteAccess],
    responses={
        **INVALID,
        **AUTH,
        413: {
            "model": TooLargePublic,
            "description": "The body, the grid, its work or a point is too large.",
        },
    },
)
def create_sweep(
    body: SweepCreate,
    db: DbDep,
    dispatcher: DispatcherDep,
    settings: SettingsDep,
    reads: ReadsDep,
    response: Response,
) -> SweepPublic:
    """Queue one child run per grid point (202)."""
    case = resolve(body.case, body.preset, body.overrides)
    speeds, n = _grid(body, settings)
    rename = {**_RENAME, **{path: f"parameters.{path}" for path in body.parameters or {}}}
    _check_work(case, body, speeds, n, settings, rename)
    try:
        points = sweep_cases(
            case,
            speeds,
            body.abruptness,
            body.placements,
            parameters=body.parameters or None,
            samples=body.samples,
        )
    except (CaseError, ValidationError) as exc:
        raise InvalidInput(case_items(exc, ["body"], rename=rename)) from None
    # identical point cases (depth 0 at every placement) are one run: the others are its "also" keys
    unique: dict[str, tuple] = {}
    for p in points:
        unique.setdefault(p.case.solve_key(), (p, []))[1].append(_key(p))
    sweep = repo.new_sweep(
        case.model_dump(mode="json"),
        speeds,
        body.abruptness,
        body.placements,
        total=len(unique),
        samples=body.samples,
        preset=body.preset,
        name=body.name,
        notes=body.notes,
        tags=body.tags,
    )
    runs = [_child(body, sweep.id, p, keys) for p, keys in unique.values()]
    queue_sweep(db, dispatcher, reads, response, sweep, runs)
    return _public(db, sweep)


def _child(body: SweepCreate, sweep_id: str, point: Any, keys: list[dict]) -> repo.NewRun:
    """The run of a grid point; ``keys``: the points it stands for (identical cases are one run)."""
    return repo.new_run(
        point.case.model_dump(mode="json"),
        preset=body.preset,
        sweep_id=sweep_id,
        sweep_index=point.index,
        sweep_key={**keys[0], **({"also": keys[1:]} if len(keys) > 1 else {})},
        name=body.name,
        tags=list(body.tags),
    )


def _grid(body: SweepCreate, settings: Settings) -> tuple[list[float], int]:
    """The speeds of the grid and its number of runs, refused (422, 413) before any point is made."""
    if body.samples > settings.max_samples:
        raise InvalidInput(
            [
                item(
                    "samples",
                    f"at most {settings.max_samples} realisations per point are allowed "
                    f"(RAILCOMFORT_MAX_SAMPLES), got {body.samples}",
                    body.samples,
                    ["body", "samples"],
                )
            ]
        )
    parameters = body.parameters or {}
    per_speed = (
        len(body.abruptness) * len(body.placements) * body.samples * math.prod(map(len, parameters.values()))
    )
    speeds = _speeds(body.speeds, max(1, settings.max_sweep_points // per_speed))
    _distinct(speeds, "speeds")
    _distinct(body.abruptness, "abruptness")
    _distinct(body.placements, "placements")
    n = len(speeds) * per_speed
    if n > settings.max_sweep_points:
        _too_many(n, settings.max_sweep_points, body.samples)
    return speeds, n


def _check_work(
    case: Case, body: SweepCreate, speeds: list[float], n: int, settings: Settings, rename: dict[str, str]
) -> None:
    """413 when a point or the whole grid is too large (RAILCOMFORT_MAX_SWEEP_WORK).

    O(1) per speed, before any point case is built: depth, placement and seed do not change the
    size, so one estimate per speed covers the whole grid."""
    work = 0.0
    combos: list[dict] = [{}]
    for path, values in (body.parameters or {}).items():  # a swept field may change the size (spans, …)
        combos = [{**c, path: v} for c in combos for v in values]
    per_combo = n // len(speeds) // len(combos) if speeds else 0
    for v in speeds:
        if not (math.isfinite(v) and v > 0):
            continue  # refused with its field by sweep_cases
        for combo in combos:
            try:
                if combo:
                    at_speed = case.updated({"simulation.speed": v, **combo})
                else:
                    sim = case.simulation.model_copy(update={"speed": v})
                    at_speed = case.model_copy(update={"simulation": sim})
                est = check_case(at_speed, settings, what=f"the point at {v:g} m/s")
            except (CaseError, ValidationError) as exc:
                raise InvalidInput(case_items(exc, ["body"], rename=rename)) from None
            work += est.work * per_combo
    if work > settings.max_sweep_work:
        fits = max(1, int(n * settings.max_sweep_work / work))
        lists = (("speeds", speeds), ("abruptness", body.abruptness), ("placements", body.placements))
        raise TooLarge(
            f"the sweep is too large: {n} runs worth {work:.3g} steps × DOFs (about "
            f"{work * SECONDS_PER_DOF_STEP / 60:.3g} min of one worker), above the limit of "
            f"{settings.max_sweep_work:.3g} (RAILCOMFORT_MAX_SWEEP_WORK); about {fits} such runs would fit",
            [
                {"field": f, "value": len(vals), "fits": None, "message": f"{len(vals)} values"}
                for f, vals in lists
            ]
            + [
                {
                    "field": "samples",
                    "value": body.samples,
                    "fits": None,
                    "message": f"{body.samples} realisations",
                }
            ],
        )


def _public(db: DbDep, row: repo.SweepDetail) -> SweepPublic:
    children = repo.sweep_children(db, row.id, with_summaries=True)
    table = sweep_table(
        row.speeds, [(c.key, c.summary) for c in children if c.status == "succeeded" and c.summary and c.key]
    )
    top = {k: table[k] for k in ("worst_location_statistic", "effects", "checks") if k in table}
    return SweepPublic(
        **brief(row, repo.sweep_progress(children)).model_dump(),
        case=row.case,
        runs=list(dict.fromkeys(c.id for c in children)),  # a run shared by identical points once
        points=[
            {
                "index": c.index if c.index is not None else i,
                "run_id": c.id,
                "speed": (c.key or {}).get("speed"),
                "abruptness": (c.key or {}).get("abruptness"),
                "placement": (c.key or {}).get("placement"),
                "sample": int((c.key or {}).get("sample", 0) or 0),
                "status": c.status,
            }
            for i, c in enumerate(children)
        ],
        curves=table["curves"],
        worst_location=table["worst_location"],
        worst_location_by_acceleration=table["worst_location_by_acceleration"],
        **top,
        links=Links(self=f"/api/sweeps/{row.id}", events=f"/api/sweeps/{row.id}/events"),
    )


@router.get("", response_model=SweepsPublic, responses=INVALID)
def list_sweeps(
    db: DbDep,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
    offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
    q: Annotated[
        str | None, Query(max_length=200, description="Only sweeps whose name or notes contain this text.")
    ] = None,
    tag: Annotated[str | None, Query(pattern=TAG_PATTERN, description="Only sweeps with this tag.")] = None,
) -> SweepsPublic:
    """Sweeps, newest first, with their progress."""
    rows, count = repo.list_sweeps(db, limit, offset, q=q, tag=tag)
    aggs = repo.sweep_status_counts(db, [r.id for r in rows])
    return SweepsPublic(data=[brief(r, aggs[r.id]) for r in rows], count=count)


@router.get("/{sweep_id}", response_model=SweepPublic, responses=NOT_FOUND)
async def get_sweep(sweep_id: str, request: Request, db: DbDep, reads: ReadsDep) -> Response:
    """A sweep: done/total, child runs, and the sweep table so far. While points are active the
    answer may be up to a second old (longer for a sweep whose answer takes long to build: its
    rebuilds take at most a fifth of the server's time); once no point is active it is current."""
    version = await in_db(db, lambda: repo.sweep_version(db, sweep_id)) if ID.match(sweep_id) else None
    if version is None:
        raise not_found("sweep", sweep_id)
    body = reads.sweep(sweep_id, version)
    if body is None:

        def build() -> bytes:
            t0 = time.perf_counter()
            out = _public(db, load(db, sweep_id)).model_dump_json().encode()
            reads.put_sweep(sweep_id, version, time.perf_counter() - t0, out)
            return out

        active = version[2] > 0
        body = reads.recent_sweep(sweep_id) if active else None
        if body is None:
            body = await reads.shared_build(("sweep", sweep_id, version), build)
    return cached_answer(request, reads, ("sweep", sweep_id), body)


@router.post(
    "/{sweep_id}/cancel",
    status_code=202,
    response_model=SweepPublic,
    dependencies=[WriteAccess],
    responses={**NOT_FOUND, **AUTH},
)
def cancel_sweep(sweep_id: str, db: DbDep, reads: ReadsDep, notifier: NotifierDep) -> SweepPublic:
    """Stop a sweep: queued and running points are cancelled, finished points kept (202)."""
    load(db, sweep_id)
    if not repo.stop_sweep(db, sweep_id):
        raise not_found("sweep", sweep_id)
    reads.invalidate_lists()
    reads.forget_sweep(sweep_id)
    notifier.notify(sweep_id)
    return _public(db, load(db, sweep_id))


@router.get(
    "/{sweep_id}/convergence",
    response_model=ConvergencePublic,
    responses={**NOT_FOUND, **INVALID},
)
def sweep_convergence(
    sweep_id: str,
    db: DbDep,
    location: Annotated[str, Query(max_length=128, description="A location of the summaries (car_body, …).")],
    speed: Annotated[float, Query(allow_inf_nan=False, description="A speed of the grid [m/s].")],
    abruptness: Annotated[float, Query(allow_inf_nan=False, description="A depth of the grid [m].")] = 0.0,
    placement: Annotated[Placement, Query()] = "peak",
    index: Annotated[Index, Query(description="A sweep index of the registry.")] = "sperling",
) -> ConvergencePublic:
    """How the mean, its 95 % interval and P95 of one point settle as realisations are added (seed order)."""
    from railcomfort.study import convergence

    row = load(db, sweep_id)
    for field, value, allowed in (
        ("speed", speed, row.speeds),
        ("abruptness", abruptness, row.abruptness),
        ("placement", placement, row.placements),
    ):
        if value not in allowed:
            raise InvalidInput(
                [item(field, f"not a value of this sweep; allowed: {allowed[:20]}", value, ["query", field])]
            )
    values = _point_values(
        repo.sweep_children(db, sweep_id, with_summaries=True),
        (speed, abruptness, placement),
        location,
        index,
    )
    values.sort()
    out: dict[str, Any] = (
        convergence([v for _, v in values])
        if values
        else {"n": [], "mean": [], "p95": [], "ci_low": [], "ci_high": []}
    )
    return ConvergencePublic(**out, samples=[s for s, _ in values], index=index, location=location)


def _point_values(
    children: list[repo.SweepChild], point: tuple, location: str, index: str
) -> list[tuple[int, float]]:
    """(realisation, value of ``index`` at ``location``) of each succeeded realisation of a grid
    ``point`` (speed, depth, placement); 422 for a location the summaries do not have."""
    speed, abruptness, placement = point
    values: list[tuple[int, float]] = []
    seen_location = False
    for c in children:
        key = c.key or {}
        if (key.get("speed"), key.get("abruptness"), key.get("placement")) != (speed, abruptness, placement):
            continue
        if c.status != "succeeded" or not isinstance(c.summary, dict):
            continue
        loc = (c.summary.get("locations") or {}).get(location)
        if loc is None:
            continue
        seen_location = True
        v = loc.get(index)
        if isinstance(v, (int, float)):
            values.append((int(key.get("sample", 0) or 0), float(v)))
    if not seen_location and values == []:
        known = sorted({name for c in children[:1] for name in ((c.summary or {}).get("locations") or {})})
        if known:
            raise InvalidInput(
                [
                    item(
                        "location",
                        f"unknown location; valid: {', '.join(known)}",
                        location,
                        ["query", "location"],
                    )
                ]
            )
    return values


@router.delete(
    "/{sweep_id}",
    status_code=204,
    dependencies=[WriteAccess],
    responses={**NOT_FOUND, **AUTH},
)
def delete_sweep(
    sweep_id: str, db: DbDep, settings: SettingsDep, reads: ReadsDep, notifier: NotifierDep
) -> Response:
    """Delete the sweep and all its runs (running points stop within a second)."""
    load(db, sweep_id)
    ids = repo.delete_sweep(db, sweep_id)
    if ids is None:
        raise not_found("sweep", sweep_id)
    reads.forget_sweep(sweep_id)
    discard(ids, settings.data_path, reads, notifier)
    return Response(status_code=204)


@router.get("/{sweep_id}/events", responses={**NOT_FOUND, 200: {"content": {"text/event-stream": {}}}})
def sweep_events(sweep_id: str, request: Request, db: DbDep, notifier: NotifierDep) -> StreamingResponse:
    """Server-Sent Events: `sweep` on every change of the counts or progress (as soon as a point
    finishes), then `end`."""
    load(db, sweep_id)

    def state() -> dict | None:
        s = _state(db, sweep_id)
        return s.model_dump(mode="json") if s is not None else None

    # woken by any finished run (the dispatcher does not know a run's sweep), else every POLL
    return event_response(request, "sweep", state, lambda s: s["status"] in FINAL, notifier)


@router.get(
    "/{sweep_id}/report",
    response_model=None,
    responses={
        **NOT_FOUND,
        200: {
            "content": {"text/html": {"schema": {"type": "string"}}},
            "description": "A self-contained HTML page (prints to PDF).",
        },
    },
)
def sweep_report(sweep_id: str, db: DbDep) -> HTMLResponse:
    """Self-contained HTML report of a sweep's table so far (railcomfort.report.sweep_report)."""
    import railcomfort
    from railcomfort.report import sweep_report as build

    row = load(db, sweep_id)
    children = repo.sweep_children(db, sweep_id, with_summaries=True)
    done = [(c.key, c.summary) for c in children if c.status == "succeeded" and c.summary and c.key]
    table = sweep_table(row.speeds, done)
    warnings = []
    if len(done) < len(children):
        warnings.append(f"{len(done)} of {len(children)} points have succeeded; the others are left out")
    html = build(
        table,
        Case.model_validate(row.case),
        preset=named_preset(row.preset),
        preset_name=row.preset,
        version=railcomfort.__version__,
        warnings=warnings,
        title=f"Sweep report · {row.name or sweep_id}",
    )
    return HTMLResponse(
        html, headers={"Content-Disposition": f'inline; filename="sweep-{sweep_id}-report.html"'}
    )
