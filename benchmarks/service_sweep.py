"""The seed paper's study through the service: ``POST /api/sweeps`` to a local server, timed from
the request to the sweep's end, with the sweep's points solved in lockstep batches
(``RAILCOMFORT_SWEEP_BATCH``, default 16) and one by one (batch 1) in the same run.

Starts a local server (``python -m railcomfort.service``, embedded SQLite, ``--workers`` local
worker processes) on a free 127.0.0.1 port for each setting, sends one small warm-up sweep (the
workers load the kernels), then the study: FRA class 4, 5–90 m/s in 5 m/s steps, abruptness
0 / 0.2 / 0.7 / 1.2 mm at the peak, valley and middle (216 points, 180 runs: depth 0 is one run
for the three placements), ``--samples`` realisations each (the service caps a sweep at
``RAILCOMFORT_MAX_SWEEP_POINTS``, 1000 by default: ``--samples 4`` is the most). Prints the wall
time of each setting, runs per second and the ratio; asserts nothing. Each run stores its
histories, as every run of the service does.

    .venv/bin/python benchmarks/service_sweep.py [--samples 1] [--workers 2] [--repeat 1]
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import time

import httpx
from load import start_server

SPEEDS = "5:90:5"
DEPTHS = [0.0, 0.0002, 0.0007, 0.0012]
PLACEMENTS = ["peak", "valley", "middle"]
FINAL = {"succeeded", "failed", "cancelled", "partial"}


def _sweep(url: str, body: dict, timeout: float = 3600) -> tuple[float, dict]:
    """Seconds from the POST to the sweep's final state, and that state. The end is seen on the
    sweep's event stream, as a client waits for it (reading the sweep again and again would take
    the CPU the sweep's workers use, on a machine with as many workers as cores)."""
    t0 = time.perf_counter()
    r = httpx.post(f"{url}/api/sweeps", json=body, timeout=60)
    r.raise_for_status()
    sweep_id = r.json()["id"]
    with httpx.Client(timeout=timeout) as client:
        with client.stream("GET", f"{url}/api/sweeps/{sweep_id}/events") as events:
            for line in events.iter_lines():
                if line.startswith("event: end"):
                    break
        wall = time.perf_counter() - t0
        state = client.get(f"{url}/api/sweeps/{sweep_id}").json()
    if state["status"] not in FINAL:
        raise RuntimeError(f"the sweep's stream ended with the sweep {state['status']}")
    return wall, state


def measure(batch: int, workers: int, samples: int) -> tuple[float, dict]:
    proc, url, data = start_server(workers, {"RAILCOMFORT_SWEEP_BATCH": str(batch)})
    try:
        _sweep(
            url,
            {"preset": "paper-example", "speeds": [40.0, 60.0], "abruptness": [0.0, 0.0007], "samples": 2},
        )
        body = {"preset": "paper-example", "speeds": SPEEDS, "abruptness": DEPTHS, "placements": PLACEMENTS}
        return _sweep(url, {**body, "samples": samples})
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        shutil.rmtree(data, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1, help="pairs of (batched, one by one)")
    args = ap.parse_args()
    for _ in range(args.repeat):
        figures = {}
        for batch in (16, 1):
            wall, state = measure(batch, args.workers, args.samples)
            figures[batch] = wall
            print(
                f"sweep batch {batch:2d}: {state['total']} runs ({216 * args.samples} points) in {wall:6.1f} s "
                f"({state['total'] / wall:5.1f} runs/s), status {state['status']}, done {state['done']}",
                flush=True,
            )
        print(f"batched / one by one: {figures[1] / figures[16]:.2f}× faster", flush=True)


if __name__ == "__main__":
    main()
