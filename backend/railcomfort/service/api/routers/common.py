"""What the resource routers share: ids, the documented error answers, submitting and discarding runs,
short database reads and cached answers."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import anyio
from fastapi import HTTPException, Request, Response

from ...jobs.dispatcher import Dispatcher
from ...store import repository as repo
from ...store import storage
from ...store.db import Database
from ...store.readcache import ReadCache
from ..events import Notifier
from ..schemas import Message, ValidationErrorPublic

ID = re.compile(r"^[0-9a-f]{16}$")
"""The ids of runs and sweeps (repository.new_id)."""

INVALID = {422: {"model": ValidationErrorPublic, "description": "Invalid input; each item names its field."}}
AUTH = {401: {"model": Message, "description": "A bearer token is required."}}


def not_found_doc(kind: str) -> dict[int | str, dict[str, Any]]:
    """The documented 404 of a ``kind`` ('run', 'sweep') looked up by id."""
    return {404: {"model": Message, "description": f"No {kind} with that id."}}


def not_found(kind: str, id_: str) -> HTTPException:
    return HTTPException(status_code=404, detail=f"no {kind} with id {id_!r}")


def _queue(
    dispatcher: Dispatcher,
    reads: ReadCache,
    response: Response,
    location: str,
    run_ids: Sequence[str],
    insert: Callable[[], None],
    priority: bool = False,
) -> None:
    """Write new runs (``insert``) and hand them to the workers; the answer is a 202 at ``location``."""
    dispatcher.enqueue(list(run_ids), insert, priority=priority)
    reads.invalidate_lists()
    response.headers["Location"] = location


def queue_run(
    db: Database,
    dispatcher: Dispatcher,
    reads: ReadCache,
    response: Response,
    run: repo.NewRun,
    priority: bool,
) -> None:
    """Write a new run and hand it to the workers (``priority``: the interactive lane)."""
    _queue(
        dispatcher,
        reads,
        response,
        f"/api/runs/{run.id}",
        [run.id],
        lambda: repo.insert_run(db, run),
        priority,
    )


def queue_sweep(
    db: Database,
    dispatcher: Dispatcher,
    reads: ReadCache,
    response: Response,
    sweep: repo.SweepDetail,
    runs: Sequence[repo.NewRun],
) -> None:
    """Write a new sweep with its runs and hand the runs to the workers."""
    ids = [r.id for r in runs]
    _queue(
        dispatcher,
        reads,
        response,
        f"/api/sweeps/{sweep.id}",
        ids,
        lambda: repo.insert_sweep(db, sweep, runs),
    )


def named_preset(name: str | None) -> Any:
    """The preset a stored run or sweep names, for its report; None if it names none or one renamed
    since (the report then lists the case alone)."""
    if not name:
        return None
    from railcomfort import presets

    try:
        return presets.get(name)
    except Exception:  # noqa: BLE001 - a preset renamed since
        return None


def discard(run_ids: Sequence[str], data_dir: Path, reads: ReadCache, notifier: Notifier) -> None:
    """After runs were deleted from the database: drop their cached answers, wake their streams (which
    end with `deleted`), remove their files."""
    for run_id in run_ids:
        reads.forget(run_id)
        notifier.notify(run_id)
        storage.remove_run(data_dir, run_id)


async def in_db(db: Database, fn: Callable[[], Any]) -> Any:
    """``fn()`` (a short indexed read): inline on SQLite, whose WAL readers never wait for a writer,
    in a worker thread on PostgreSQL (a network round trip)."""
    if db.backend == "sqlite":
        return fn()
    return await anyio.to_thread.run_sync(fn)


def json_bytes(body: bytes, status_code: int = 200) -> Response:
    return Response(content=body, status_code=status_code, media_type="application/json")


GZIP_MIN = 2048  # [bytes], as the GZip middleware


def cached_answer(request: Request, reads: ReadCache, key: Any, body: bytes) -> Response:
    """A cached JSON body, gzip-compressed once per body when the client accepts it (the GZip
    middleware passes an encoded answer through)."""
    if len(body) >= GZIP_MIN and "gzip" in request.headers.get("accept-encoding", ""):
        return Response(
            content=reads.gzipped(key, body),
            media_type="application/json",
            headers={"Content-Encoding": "gzip", "Vary": "Accept-Encoding"},
        )
    return json_bytes(body)
