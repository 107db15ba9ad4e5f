"""Runs: submit, list, inspect, stream, read histories, cancel and delete."""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any, Literal

from fastapi import APIRouter, HTTPException, Query, Request, Response
from fastapi.responses import HTMLResponse, JSONResponse, StreamingResponse

from ...store import repository as repo
from ...store import storage
from ...store.db import ACTIVE, TERMINAL, Database
from ...store.readcache import ReadCache, case_view
from .. import views
from ..cases import check_case, resolve
from ..deps import DbDep, DispatcherDep, NotifierDep, ReadsDep, SettingsDep, WriteAccess
from ..errors import InvalidInput, item
from ..events import event_response
from ..schemas import (
    TAG_PATTERN,
    HistoriesPublic,
    KeepCreate,
    Links,
    Message,
    RunBrief,
    RunCreate,
    RunPublic,
    RunsPublic,
    SignalsPublic,
    SpectraPublic,
    Status,
    TooLargePublic,
)
from .common import (
    AUTH,
    ID,
    INVALID,
    cached_answer,
    discard,
    in_db,
    json_bytes,
    named_preset,
    not_found,
    not_found_doc,
    queue_run,
)

router = APIRouter(prefix="/runs", tags=["runs"])

NOT_FOUND = not_found_doc("run")
MAX_POINTS = 200_000


def brief(row: repo.RunItem) -> RunBrief:
    return RunBrief(
        id=row.id,
        status=row.status,  # type: ignore[arg-type]
        progress=float(row.progress or 0.0),
        created_at=row.created_at,
        updated_at=row.updated_at,
        started_at=row.started_at,
        finished_at=row.finished_at,
        preset=row.preset,
        sweep_id=row.sweep_id,
        attempts=int(row.attempt or 0),
        lost=int(row.lost or 0),
        error=row.error if row.status in ("failed", "cancelled") else None,
        worst_location=row.worst_location,
        case_brief=row.brief,
        name=row.name,
        notes=row.notes,
        tags=list(row.tags or []),
        lane="interactive" if (row.priority or 0) > 0 else "normal",
        whatif_session=row.whatif_session,
    )


def public(row: repo.RunDetail, case: dict, omitted: list[str] | tuple = ()) -> RunPublic:
    """The run resource; ``case`` as it is shown (see readcache.case_view), ``omitted`` its left-out paths."""
    base = f"/api/runs/{row.id}"
    done = row.status == "succeeded"
    return RunPublic(
        **brief(row).model_dump(),
        case=case,
        case_omitted=list(omitted),
        summary=row.summary,
        warnings=list(row.warnings or []),
        signals=row.signals if done else None,
        points=row.points if done else None,
        wall_seconds=row.wall_seconds,
        worker=row.worker,
        sweep_key=row.sweep_key,
        links=Links(
            self=base,
            events=f"{base}/events",
            case=f"{base}/case",
            histories=f"{base}/histories" if done else None,
            csv=f"{base}/histories.csv" if done else None,
            signals=f"{base}/signals" if done else None,
        ),
    )


def new_public(run: repo.NewRun) -> RunPublic:
    """The resource of a run just written (its case at hand)."""
    return public(run, *case_view(run.case))


def _not_found(run_id: str) -> HTTPException:
    return not_found("run", run_id)


def load_detail(db: DbDep, run_id: str) -> repo.RunDetail:
    """The run without its case, or 404."""
    row = repo.run_detail(db, run_id) if ID.match(run_id) else None
    if row is None:
        raise _not_found(run_id)
    return row


MAX_CACHED_BODY = 1 << 20  # [bytes]: larger answers (a whole measured profile) are built each time


def run_body(db: Database, reads: ReadCache, run_id: str, include_case: bool) -> tuple[Any, bytes] | None:
    """(version, JSON of the run resource), built from the database; None if there is no such run."""
    detail = repo.run_detail(db, run_id)
    if detail is None:
        return None
    if include_case:
        case, omitted = repo.run_case(db, run_id), []
    else:
        view = reads.case(run_id)
        if view is None:
            view = reads.put_case(run_id, repo.run_case(db, run_id))
        case, omitted = view
    version = (detail.status, detail.updated_at)
    body = public(detail, case, omitted).model_dump_json().encode()
    if len(body) <= MAX_CACHED_BODY:
        reads.put_run((run_id, "case" if include_case else ""), version, body)
    return version, body


@router.post(
    "",
    status_code=202,
    response_model=RunPublic,
    dependencies=[WriteAccess],
    responses={
        **INVALID,
        **AUTH,
        413: {"model": TooLargePublic, "description": "The body or the problem is too large."},
    },
)
def create_run(
    body: RunCreate,
    db: DbDep,
    dispatcher: DispatcherDep,
    settings: SettingsDep,
    reads: ReadsDep,
    response: Response,
) -> RunPublic:
    """Queue one run (202); poll GET /api/runs/{id} or stream /events."""
    case = resolve(body.case, body.preset, body.overrides)
    est = check_case(case, settings)
    interactive = est.work <= settings.instant_max_work  # short: never behind a sweep's points
    run = repo.new_run(
        case.model_dump(mode="json"),
        preset=body.preset,
        name=body.name,
        notes=body.notes,
        tags=body.tags,
        priority=1 if interactive else 0,
    )
    queue_run(db, dispatcher, reads, response, run, interactive)
    return new_public(run)


@router.get("", response_model=RunsPublic, responses=INVALID)
async def list_runs(
    request: Request,
    db: DbDep,
    reads: ReadsDep,
    status: Status | None = None,
    sweep_id: Annotated[str | None, Query(max_length=64, description="Only the runs of this sweep.")] = None,
    standalone: Annotated[bool, Query(description="Leave out the runs that belong to sweeps.")] = False,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
    offset: Annotated[int, Query(ge=0, le=10**9)] = 0,
    q: Annotated[
        str | None, Query(max_length=200, description="Only runs whose name or notes contain this text.")
    ] = None,
    tag: Annotated[str | None, Query(pattern=TAG_PATTERN, description="Only runs with this tag.")] = None,
    whatif_session: Annotated[
        str | None,
        Query(
            pattern=r"^[A-Za-z0-9_-]{1,64}$",
            description="Only the re-runs of this what-if session (left out of the list otherwise).",
        ),
    ] = None,
) -> Response:
    """Runs, newest first."""
    if sweep_id is not None and not ID.match(sweep_id):
        return json_bytes(RunsPublic(data=[], count=0).model_dump_json().encode())
    query = str(request.url.query)
    version = await in_db(db, lambda: repo.runs_version(db))
    body = reads.listing(query, version)
    if body is None:

        def build() -> bytes:
            rows, count = repo.list_runs(
                db, status, sweep_id, standalone, limit, offset, q=q, tag=tag, whatif_session=whatif_session
            )
            out = RunsPublic(data=[brief(r) for r in rows], count=count).model_dump_json().encode()
            reads.put_listing(query, version, out)
            return out

        stale = reads.stale_listing(query)
        if stale is not None:
            reads.refresh_in_background(("list", query, version), build)
            body = stale
        else:
            body = await reads.shared_build(("list", query, version), build)
    return cached_answer(request, reads, ("list", query), body)


@router.get("/{run_id}", response_model=RunPublic, responses=NOT_FOUND)
async def get_run(
    run_id: str,
    request: Request,
    db: DbDep,
    reads: ReadsDep,
    include: Annotated[
        Literal["case"] | None,
        Query(description="case: the whole case, a measured profile's arrays included."),
    ] = None,
) -> Response:
    """One run: case always (a measured profile's arrays with ?include=case), summary once succeeded,
    error once failed."""
    if not ID.match(run_id):
        raise _not_found(run_id)
    with_case = include == "case"
    version = await in_db(db, lambda: repo.run_version(db, run_id))
    if version is None:
        raise _not_found(run_id)
    body = reads.run((run_id, "case" if with_case else ""), version)
    if body is None:

        def build() -> bytes:
            built = run_body(db, reads, run_id, with_case)
            if built is None:
                raise _not_found(run_id)
            return built[1]

        body = await reads.shared_build(("run", run_id, with_case, version), build)
    return cached_answer(request, reads, ("run", run_id, with_case), body)


@router.get("/{run_id}/case", response_model=dict[str, Any], responses=NOT_FOUND)
def get_run_case(run_id: str, db: DbDep) -> Response:
    """The run's whole case (measured profile included), as stored: submit it again to replay the run."""
    case = repo.run_case(db, run_id) if ID.match(run_id) else None
    if case is None:
        raise _not_found(run_id)
    return JSONResponse(case)


@router.post(
    "/{run_id}/keep",
    response_model=RunPublic,
    dependencies=[WriteAccess],
    responses={**NOT_FOUND, **AUTH},
)
def keep_run(run_id: str, db: DbDep, reads: ReadsDep, body: KeepCreate | None = None) -> Response:
    """Keep a what-if re-run as a stored run (listed, never pruned); a stored run is left as it is."""
    load_detail(db, run_id)
    repo.keep_run(db, run_id, body.name if body is not None else None)
    reads.invalidate_lists()
    built = run_body(db, reads, run_id, False)
    if built is None:
        raise _not_found(run_id)
    return json_bytes(built[1])


@router.post(
    "/{run_id}/cancel",
    status_code=202,
    response_model=RunPublic,
    dependencies=[WriteAccess],
    responses={
        **NOT_FOUND,
        409: {"model": Message, "description": "The run has already finished."},
        **AUTH,
    },
)
def cancel_run(run_id: str, db: DbDep, reads: ReadsDep, notifier: NotifierDep) -> Response:
    """Stop a queued or running run (202, status cancelled); the run is kept."""
    row = load_detail(db, run_id)
    if row.status not in ACTIVE or not repo.cancel_run(db, run_id):
        row = load_detail(db, run_id)
        raise HTTPException(
            status_code=409,
            detail=f"run {run_id} is {row.status}; only a queued or running run can be cancelled",
        )
    notifier.notify(run_id)
    reads.invalidate_lists()
    built = run_body(db, reads, run_id, False)
    if built is None:
        raise _not_found(run_id)
    return json_bytes(built[1], 202)


@router.delete(
    "/{run_id}",
    status_code=204,
    dependencies=[WriteAccess],
    responses={
        **NOT_FOUND,
        204: {"description": "The run and its files are deleted (a queued or running one is stopped first)."},
        **AUTH,
    },
)
def delete_run(
    run_id: str, db: DbDep, settings: SettingsDep, reads: ReadsDep, notifier: NotifierDep
) -> Response:
    """Delete a run and its files; its worker, if any, stops within a second (204)."""
    if not ID.match(run_id) or not repo.delete_run(db, run_id):
        raise _not_found(run_id)
    discard([run_id], settings.data_path, reads, notifier)
    return Response(status_code=204)


@router.get("/{run_id}/events", responses={**NOT_FOUND, 200: {"content": {"text/event-stream": {}}}})
def run_events(
    run_id: str,
    request: Request,
    db: DbDep,
    settings: SettingsDep,
    notifier: NotifierDep,
    histories: Annotated[
        str,
        Query(
            max_length=20_000,
            description="With the completion (event `result`): 'view' (the run view's columns, the "
            "default), 'none', or comma-separated columns.",
        ),
    ] = "view",
    max_points: Annotated[
        int, Query(ge=2, le=MAX_POINTS, description="At most this many samples per signal in `result`.")
    ] = 2000,
) -> StreamingResponse:
    """Server-Sent Events: `run` on every change of status or progress; once succeeded `result`
    (summary and thinned histories); then `end`."""
    if not ID.match(run_id) or repo.run_version(db, run_id) is None:
        raise _not_found(run_id)

    def state() -> dict | None:
        row = repo.run_item(db, run_id)
        return brief(row).model_dump(mode="json") if row is not None else None

    def result(final: dict) -> dict | None:
        if final.get("status") != "succeeded":
            return None
        return result_payload(db, settings, run_id, histories, max_points)

    return event_response(request, "run", state, lambda s: s["status"] in TERMINAL, notifier, run_id, result)


def result_payload(db: Database, settings: Any, run_id: str, which: str, max_points: int) -> dict | None:
    """The `result` event: the run's summary, warnings and columns, and its thinned histories
    (``which``: 'view', 'none' or comma-separated columns; unknown columns are left out)."""
    detail = repo.run_detail(db, run_id)
    if detail is None or detail.status != "succeeded" or not detail.histories_file:
        return None
    out: dict[str, Any] = {
        "id": run_id,
        "status": detail.status,
        "summary": detail.summary,
        "warnings": list(detail.warnings or []),
        "signals": detail.signals,
        "points": detail.points,
        "wall_seconds": detail.wall_seconds,
        "histories": None,
    }
    path = storage.histories_path(settings.data_path, detail.histories_file)
    if which.strip() == "none" or not path.is_file():
        return out
    available = detail.signals or storage.column_names(path)
    if which.strip() in ("", "view"):
        wanted = views.view_signals(detail.summary, available)
    else:
        have = set(available)
        wanted = [n for n in dict.fromkeys(x.strip() for x in which.split(",")) if n in have and n != "time"]
    out["histories"] = views.histories(path, wanted, max_points)
    return out


def _histories_file(row: repo.RunDetail, settings: SettingsDep):
    if row.status != "succeeded" or not row.histories_file:
        raise HTTPException(
            status_code=409, detail=f"run {row.id} is {row.status}; its histories exist once it has succeeded"
        )
    path = storage.histories_path(settings.data_path, row.histories_file)
    if not path.is_file():
        raise HTTPException(
            status_code=404, detail=f"the histories file of run {row.id} is missing from the data dir"
        )
    return path


def _wanted(
    signals: str | None,
    available: list[str],
    default: Callable[[str], bool],
    unknown: Callable[[str], str],
) -> list[str]:
    """The columns a ``signals`` query names (``time`` aside), or the ``default`` ones; 422 with
    ``unknown(name)`` for each column the run does not have."""
    if signals is None or not signals.strip():
        return [n for n in available if default(n)]
    wanted = list(dict.fromkeys(s.strip() for s in signals.split(",") if s.strip() and s.strip() != "time"))
    missing = [s for s in wanted if s not in available]
    if missing:
        raise InvalidInput(
            [item("signals", unknown(name), name, ["query", "signals"]) for name in missing[:20]]
        )
    return wanted


_CONFLICT = {409: {"model": Message, "description": "The run has not succeeded (yet)."}}


@router.get("/{run_id}/signals", response_model=SignalsPublic, responses={**NOT_FOUND, **_CONFLICT})
def run_signals(run_id: str, db: DbDep, settings: SettingsDep) -> SignalsPublic:
    """The history columns of a succeeded run."""
    row = load_detail(db, run_id)
    path = _histories_file(row, settings)
    names = row.signals or storage.column_names(path)
    return SignalsPublic(signals=names, points=int(row.points or 0))


@router.get(
    "/{run_id}/histories",
    response_model=HistoriesPublic,
    responses={**NOT_FOUND, **INVALID, **_CONFLICT},
)
def run_histories(
    run_id: str,
    db: DbDep,
    settings: SettingsDep,
    signals: Annotated[
        str | None, Query(max_length=20_000, description="Comma-separated columns; default every column.")
    ] = None,
    max_points: Annotated[
        int, Query(ge=2, le=MAX_POINTS, description="At most this many samples per signal.")
    ] = 2000,
    t0: Annotated[
        float | None,
        Query(
            description="Only samples at time >= t0 [s] (zoom); full resolution when it fits max_points.",
            allow_inf_nan=False,
        ),
    ] = None,
    t1: Annotated[
        float | None, Query(description="Only samples at time <= t1 [s].", allow_inf_nan=False)
    ] = None,
    start: Annotated[
        float | None, Query(description="Same as t0 (older name) [s].", allow_inf_nan=False)
    ] = None,
    end: Annotated[
        float | None, Query(description="Same as t1 (older name) [s].", allow_inf_nan=False)
    ] = None,
) -> Response:
    """Histories for plotting, thinned by largest-triangle-three-buckets on one shared time axis."""
    row = load_detail(db, run_id)
    path = _histories_file(row, settings)
    available = row.signals or storage.column_names(path)
    wanted = _wanted(
        signals,
        available,
        lambda n: n != "time",
        lambda name: (
            f"unknown signal {name!r}; valid signals include {', '.join(available[:8])}, … "
            f"(GET /api/runs/{run_id}/signals lists all {len(available)})"
        ),
    )
    lo = t0 if t0 is not None else start
    hi = t1 if t1 is not None else end
    if lo is not None and hi is not None and hi < lo:
        raise InvalidInput([item("t1", f"must be >= t0 ({lo:g} s), got {hi:g} s", hi, ["query", "t1"])])
    content = views.histories(path, wanted, max_points, lo, hi)
    return JSONResponse(content)


@router.get(
    "/{run_id}/histories.csv",
    responses={
        **NOT_FOUND,
        **_CONFLICT,
        200: {"content": {"text/csv": {}}, "description": "Every column, every step."},
    },
    response_class=StreamingResponse,
)
def run_histories_csv(run_id: str, db: DbDep, settings: SettingsDep) -> StreamingResponse:
    """The full histories as CSV (streamed)."""
    row = load_detail(db, run_id)
    path = _histories_file(row, settings)
    return StreamingResponse(
        storage.iter_csv(path),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="run-{row.id}-histories.csv"'},
    )


MAX_SPECTRA_SIGNALS = 24


@router.get(
    "/{run_id}/spectra",
    response_model=SpectraPublic,
    responses={
        **NOT_FOUND,
        **INVALID,
        **_CONFLICT,
        413: {"model": Message, "description": "The window holds too many samples; give t0 and t1."},
    },
)
def run_spectra(
    run_id: str,
    db: DbDep,
    settings: SettingsDep,
    signals: Annotated[
        str | None,
        Query(max_length=20_000, description="Comma-separated columns; default every acceleration."),
    ] = None,
    t0: Annotated[
        float | None,
        Query(description="Window start [s]; default the summary's evaluation window.", allow_inf_nan=False),
    ] = None,
    t1: Annotated[float | None, Query(description="Window end [s].", allow_inf_nan=False)] = None,
    segment_seconds: Annotated[
        float | None,
        Query(gt=0, le=1e4, description="Welch segment length [s]; default 4 s.", allow_inf_nan=False),
    ] = None,
    window: Annotated[
        Literal["hann", "boxcar", "hamming", "blackman", "flattop"], Query(description="Segment window.")
    ] = "hann",
) -> Response:
    """One-sided PSD (Welch) of each signal over the window (railcomfort.comfort.spectrum)."""
    row = load_detail(db, run_id)
    path = _histories_file(row, settings)
    available = row.signals or storage.column_names(path)
    wanted = _wanted(
        signals,
        available,
        lambda n: n.endswith("_acceleration"),
        lambda name: f"unknown signal {name!r} (GET /api/runs/{run_id}/signals lists them)",
    )
    if len(wanted) > MAX_SPECTRA_SIGNALS:
        raise InvalidInput(
            [
                item(
                    "signals",
                    f"at most {MAX_SPECTRA_SIGNALS} signals per request, got {len(wanted)}",
                    None,
                    ["query", "signals"],
                )
            ]
        )
    data, dt = _uniform_window(row, path, wanted, t0, t1)
    t = data["time"]
    out, meta = _spectra(data, wanted, dt, segment_seconds, window)
    method = {**meta, "t0": float(t[0]), "t1": float(t[-1]), "dt": dt}
    method.pop("unit", None)
    return JSONResponse({"signals": out, "method": method})


def _uniform_window(
    row: repo.RunDetail, path: Any, wanted: list[str], t0: float | None, t1: float | None
) -> tuple[dict[str, Any], float]:
    """The columns over the window (default: the summary's evaluation window) at full resolution,
    and their time step; 413 when the window is too long to read unthinned."""
    import numpy as np

    evaluation = (row.summary or {}).get("evaluation") if isinstance(row.summary, dict) else None
    if t0 is None and t1 is None and isinstance(evaluation, dict):
        t0, t1 = evaluation.get("start_time"), evaluation.get("end_time")
    if t0 is not None and t1 is not None and t1 <= t0:
        raise InvalidInput([item("t1", f"must be > t0 ({t0:g} s), got {t1:g} s", t1, ["query", "t1"])])
    data, _total = storage.read_window(
        path, ["time", *wanted], t0, t1, storage.PRETHIN_ROWS, views.lttb_indices
    )
    t = data["time"]
    steps = np.diff(t)
    if t.shape[0] < 2 or (steps.size and not np.allclose(steps, steps[0], rtol=1e-6, atol=0.0)):
        raise HTTPException(
            status_code=413,
            detail=f"the window holds more than {storage.PRETHIN_ROWS} samples per signal; give a "
            "shorter one with t0 and t1 [s]",
        )
    return data, float(steps[0])


def _spectra(
    data: dict[str, Any], wanted: list[str], dt: float, segment_seconds: float | None, window: str
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The PSD of each finite signal, and how it was estimated."""
    import numpy as np

    from railcomfort.comfort import spectrum
    from railcomfort.errors import RailcomfortError

    out: dict[str, Any] = {}
    meta: dict[str, Any] = {}
    for name in wanted:
        a = data[name]
        if not np.isfinite(a).all():
            continue  # a non-finite record (a failed contact) has no spectrum
        try:
            sp = spectrum(a, dt, segment_seconds=segment_seconds, window=window)
        except (RailcomfortError, ValueError) as exc:
            raise InvalidInput(
                [item("segment_seconds", str(exc), segment_seconds, ["query", "segment_seconds"])]
            ) from None
        freq, psd = sp
        meta = dict(getattr(sp, "metadata", {}) or {})
        out[name] = {
            "frequency": views.finite_list(np.asarray(freq)),
            "psd": views.finite_list(np.asarray(psd)),
        }
    return out, meta


REPORT_MAX_POINTS = storage.PRETHIN_ROWS
"""Longest run whose report gets its figures (read at full resolution: the spectrum needs it)."""


@router.get(
    "/{run_id}/report",
    response_model=None,
    responses={
        **NOT_FOUND,
        **_CONFLICT,
        200: {
            "content": {"text/html": {"schema": {"type": "string"}}},
            "description": "A self-contained HTML page (prints to PDF).",
        },
    },
)
def run_report(run_id: str, db: DbDep, settings: SettingsDep) -> HTMLResponse:
    """Self-contained HTML report of a succeeded run (railcomfort.report.run_report)."""
    import numpy as np

    import railcomfort
    from railcomfort import Case
    from railcomfort.report import run_report as build

    row = load_detail(db, run_id)
    path = _histories_file(row, settings)
    case = Case.model_validate(repo.run_case(db, run_id))
    summary = row.summary or {}
    histories = None
    if int(row.points or 0) <= REPORT_MAX_POINTS:
        available = set(row.signals or storage.column_names(path))
        names = [f"{loc}_acceleration" for loc in summary.get("locations", {})]
        names = [n for n in names if n in available]
        data, _ = storage.read_window(
            path, ["time", *names], None, None, REPORT_MAX_POINTS, views.lttb_indices
        )
        histories = {k: np.asarray(v) for k, v in data.items()}
    html = build(
        case,
        summary,
        histories,
        preset=named_preset(row.preset),
        preset_name=row.preset,
        version=railcomfort.__version__,
        title=f"Run report · {row.name or run_id}",
    )
    return HTMLResponse(html, headers={"Content-Disposition": f'inline; filename="run-{run_id}-report.html"'})
