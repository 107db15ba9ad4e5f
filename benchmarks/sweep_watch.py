"""A sweep through the service with and without a dashboard following it, in the same run.

Starts a local server (``python -m railcomfort.service``, embedded SQLite, ``--workers`` local
worker processes) on a free 127.0.0.1 port, sends one small warm-up sweep, then the seed study
(FRA class 4, 5–90 m/s in 5 m/s steps, abruptness 0 / 0.2 / 0.7 / 1.2 mm at the peak, valley and
middle, ``--samples`` realisations: 864 points with the default 4) twice: once watched only by a
light poll of ``GET /api/sweeps`` every second, once also followed as the dashboard follows it
(the sweep's event stream, and ``GET /api/sweeps/{id}`` again after a push, one read at a time and
at most one a second; ``--every-push``: after each push, as the dashboard did before). Prints the wall time of each, their ratio, and the follower's reads (count, median, p99).
Asserts nothing.

    .venv/bin/python benchmarks/sweep_watch.py [--samples 4] [--workers 2] [--repeat 1]
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import statistics
import threading
import time

import httpx
from load import start_server

FINAL = {"succeeded", "failed", "cancelled", "partial"}
STUDY = {
    "preset": "paper-example",
    "speeds": "5:90:5",
    "abruptness": [0.0, 0.0002, 0.0007, 0.0012],
    "placements": ["peak", "valley", "middle"],
}


MIN_READ = 1.0
"""The dashboard reads a running sweep at most once a second (frontend/js/views/sweep.js
``MIN_READ_MS``) [s]."""


def _follow(url: str, sweep_id: str, reads: list[float], stop: threading.Event, min_read: float) -> None:
    """The dashboard: the sweep's stream, and the sweep read again after a push (one read at a
    time, at most one a ``min_read`` seconds; once more when the stream ends)."""

    def read(c: httpx.Client) -> None:
        t0 = time.perf_counter()
        c.get(f"{url}/api/sweeps/{sweep_id}")
        reads.append(time.perf_counter() - t0)

    last = -min_read
    try:
        with httpx.Client(timeout=300) as c, c.stream("GET", f"{url}/api/sweeps/{sweep_id}/events") as events:
            for line in events.iter_lines():
                if stop.is_set():
                    return
                if line.startswith("event: end"):
                    read(c)
                    return
                if line.startswith("data:") and time.perf_counter() - last >= min_read:
                    last = time.perf_counter()
                    read(c)
    except httpx.HTTPError:
        if not stop.is_set():  # the server went away during the sweep, not after it
            raise


def _sweep(url: str, body: dict, follow: bool, min_read: float = MIN_READ) -> tuple[float, str, list[float]]:
    """Seconds from the POST to the sweep's final state (seen in the light list poll), its status,
    and the follower's read times [s]."""
    t0 = time.perf_counter()
    r = httpx.post(f"{url}/api/sweeps", json=body, timeout=60)
    r.raise_for_status()
    sweep_id = r.json()["id"]
    reads: list[float] = []
    stop = threading.Event()
    follower = threading.Thread(target=_follow, args=(url, sweep_id, reads, stop, min_read), daemon=True)
    if follow:
        follower.start()
    try:
        while True:
            listed = httpx.get(f"{url}/api/sweeps", timeout=60).json()["data"]
            status = next(s["status"] for s in listed if s["id"] == sweep_id)
            if status in FINAL:
                return time.perf_counter() - t0, status, reads
            time.sleep(1.0)
    finally:
        stop.set()
        if follow:
            follower.join(timeout=30)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=4, help="realisations per point (4: 864 points)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1, help="pairs (alone, followed), the order alternating")
    ap.add_argument(
        "--every-push", action="store_true", help="the follower reads after every push (the dashboard before)"
    )
    args = ap.parse_args()
    proc, url, data = start_server(args.workers)
    try:
        _sweep(url, {"preset": "paper-example", "speeds": [40.0, 60.0], "abruptness": [0.0, 0.0007]}, False)
        body = {**STUDY, "samples": args.samples}
        for rep in range(args.repeat):
            walls = {}
            for follow in (False, True) if rep % 2 == 0 else (True, False):
                wall, status, reads = _sweep(url, body, follow, 0.0 if args.every_push else MIN_READ)
                walls[follow] = wall
                line = f"{216 * args.samples} points, {'followed' if follow else 'alone   '}: {wall:6.1f} s ({status})"
                if follow and reads:
                    ms = sorted(1e3 * t for t in reads)
                    p99 = ms[min(len(ms) - 1, int(0.99 * len(ms)))]
                    line += f"; {len(ms)} reads of the sweep, median {statistics.median(ms):.0f} ms, p99 {p99:.0f} ms"
                print(line, flush=True)
            print(f"followed / alone: {walls[True] / walls[False]:.2f}", flush=True)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        shutil.rmtree(data, ignore_errors=True)


if __name__ == "__main__":
    main()
