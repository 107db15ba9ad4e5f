"""Result files: each run's histories as one Parquet file under the data directory.

Layout: ``<data_dir>/runs/<run id>/histories-<attempt>.parquet``. The attempt number in
the name keeps a late writer (a worker that was presumed dead) from overwriting the file
of the attempt that the database accepted; the database row names the accepted file,
relative to the data directory.

Encoding: every column is float64, written with zstd compression and BYTE_STREAM_SPLIT
(which groups the bytes of the floats so zstd finds the redundancy in smooth signals),
dictionary encoding off (floats rarely repeat).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

ROW_GROUP_ROWS = 65_536
PRETHIN_ROWS = 1_000_000  # a window longer than this is thinned row group by row group while read
CSV_BATCH_ROWS = 16_384

HISTORY_COPIES = 4
"""A worker holds each history sample about this many times (solver arrays, result, Arrow table,
Parquet buffers): the memory estimate is steps × columns × 8 bytes × this."""


def histories_memory(estimate: Any) -> float:
    """The memory a worker holds for the histories of a run while it solves and stores them
    [bytes], from the run's O(1) estimate (``railcomfort.solver.system.estimate(case)``)."""
    return estimate.steps * estimate.history_columns * 8.0 * HISTORY_COPIES


def run_dir(data_dir: Path, run_id: str) -> Path:
    return Path(data_dir) / "runs" / run_id


def write_histories(
    data_dir: Path,
    run_id: str,
    attempt: int,
    histories: Mapping[str, np.ndarray],
    metadata: Mapping[str, str],
) -> str:
    """Write the histories atomically; return the file path relative to ``data_dir``."""
    names = list(histories)
    if "time" in names:  # time first, then the solver's order
        names.remove("time")
        names.insert(0, "time")
    arrays = [pa.array(np.ascontiguousarray(histories[n], dtype=np.float64)) for n in names]
    table = pa.Table.from_arrays(arrays, names=names)
    table = table.replace_schema_metadata({f"railcomfort.{k}": v for k, v in metadata.items()})
    folder = run_dir(data_dir, run_id)
    folder.mkdir(parents=True, exist_ok=True)
    final = folder / f"histories-{attempt}.parquet"
    tmp = folder / f".histories-{attempt}.{os.getpid()}.tmp"
    pq.write_table(
        table,
        tmp,
        compression="zstd",
        use_dictionary=False,
        use_byte_stream_split=names,
        row_group_size=ROW_GROUP_ROWS,
    )
    os.replace(tmp, final)
    return final.relative_to(data_dir).as_posix()


def histories_path(data_dir: Path, relative: str) -> Path:
    return Path(data_dir) / relative


def read_columns(path: Path, columns: Sequence[str]) -> dict[str, np.ndarray]:
    table = pq.read_table(path, columns=list(columns))
    return {name: table.column(name).to_numpy() for name in columns}


def read_window(
    path: Path,
    columns: Sequence[str],
    t0: float | None,
    t1: float | None,
    keep: int,
    thin: Callable[[np.ndarray, list[np.ndarray], int], np.ndarray],
) -> tuple[dict[str, np.ndarray], int]:
    """``columns`` (``time`` first) for t0 <= time <= t1, read one row group at a time.

    Row groups wholly outside the window are skipped by their time statistics. When the window
    holds more than ``PRETHIN_ROWS`` samples, each row group is first thinned by ``thin(time,
    signals, n)`` to a share of ``keep`` samples (extremes included), so that what is held in
    memory stays near ``keep`` whatever the size of the run. Returns the columns and the number of
    stored samples of the whole run.
    """
    pf = pq.ParquetFile(path)
    meta = pf.metadata
    total = meta.num_rows
    groups: list[tuple[int, int]] = []  # (row group, rows)
    for g in range(meta.num_row_groups):
        rg = meta.row_group(g)
        stats = rg.column(0).statistics
        if stats is not None and stats.has_min_max:
            if (t1 is not None and stats.min > t1) or (t0 is not None and stats.max < t0):
                continue
        groups.append((g, rg.num_rows))
    in_window = sum(n for _, n in groups)
    prethin = in_window > PRETHIN_ROWS
    parts: dict[str, list[np.ndarray]] = {c: [] for c in columns}
    for g, _rows in groups:
        table = pf.read_row_group(g, columns=list(columns))
        t = table.column(0).to_numpy()
        lo = 0 if t0 is None else int(np.searchsorted(t, t0, side="left"))
        hi = t.shape[0] if t1 is None else int(np.searchsorted(t, t1, side="right"))
        if hi <= lo:
            continue
        arrays = [table.column(i).to_numpy()[lo:hi] for i in range(len(columns))]
        if prethin:
            share = max(16, int(2 * keep * (hi - lo) / max(in_window, 1)))
            if hi - lo > share:
                idx = thin(arrays[0], arrays[1:], share)
                arrays = [a[idx] for a in arrays]
        for name, a in zip(columns, arrays):
            parts[name].append(a)
    out = {c: (np.concatenate(v) if v else np.empty(0)) for c, v in parts.items()}
    return out, int(total)


def column_names(path: Path) -> list[str]:
    return pq.read_schema(path).names


def _with_unit(name: str) -> str:
    """``contact_force_1`` → ``contact_force_1 [N]``: every CSV header states its SI unit."""
    from railcomfort.solver.result import history_unit

    try:
        return f"{name} [{history_unit(name)}]"
    except KeyError:
        return name


def iter_csv(path: Path) -> Iterator[bytes]:
    """The whole file as CSV, a batch of rows at a time (header first with units, no quoting)."""
    pf = pq.ParquetFile(path)
    yield (",".join(_with_unit(n) for n in pf.schema_arrow.names) + "\n").encode()
    options = pacsv.WriteOptions(include_header=False, quoting_style="none")
    for batch in pf.iter_batches(batch_size=CSV_BATCH_ROWS):
        sink = pa.BufferOutputStream()
        pacsv.write_csv(pa.Table.from_batches([batch]), sink, write_options=options)
        yield sink.getvalue().to_pybytes()


def remove_file(data_dir: Path, relative: str) -> None:
    try:
        histories_path(data_dir, relative).unlink()
    except FileNotFoundError:
        pass
    folder = histories_path(data_dir, relative).parent
    try:
        folder.rmdir()  # only if empty
    except OSError:
        pass


def remove_run(data_dir: Path, run_id: str) -> None:
    shutil.rmtree(run_dir(data_dir, run_id), ignore_errors=True)
