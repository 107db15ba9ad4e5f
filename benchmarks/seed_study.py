"""The seed paper's whole study: FRA class 4, 5–90 m/s in 5 m/s steps, abruptness 0 / 0.2 / 0.7 /
1.2 mm at the peak, valley and middle of the profile: 18 × 4 × 3 = 216 points.

``--samples N`` runs N realisations of every point (seeds 1 … N, common random numbers):
``--samples 30`` is the 6480-run ensemble of docs/seed-study.md. Depth 0 is the same case at the
three placements and is solved once, so 216 points need 180 solves and 6480 runs 5400.

Prints the wall time, runs per second (and solves per second), how the time splits between the
solver's time loop and everything else, and the peak memory of this process and of its worker
processes. ``--sweeps N`` runs the study N times in one process, as a session does, and prints the
wall time of each one after the first (the first is the one reported in full; the worker CPU and
peak memory lines cover them all). It prints figures and asserts nothing. ``--out DIR`` keeps the
sweep table and every realisation's summary as ``DIR/sweep.json`` (docs/seed_study_figures.py
reads it).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

SPEEDS = [float(v) for v in range(5, 95, 5)]
DEPTHS = [0.0, 0.0002, 0.0007, 0.0012]
PLACEMENTS = ["peak", "valley", "middle"]


def _peak_rss_mib(who: int) -> float:
    """Peak resident set size [MiB] of this process or of its waited-for children (Linux: KiB)."""
    kib = resource.getrusage(who).ru_maxrss
    return kib / (1024.0 * 1024.0) if sys.platform == "darwin" else kib / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--samples", type=int, default=1, help="realisations per point (seeds 1…N)")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--sweeps", type=int, default=1, help="run the study this many times in this process")
    args = ap.parse_args()

    started = time.perf_counter()
    import railcomfort as rc
    import railcomfort.study  # noqa: F401 - the solver and the study's modules, before the clock starts

    imported = time.perf_counter() - started
    case = rc.presets.get("paper-example")
    done = {"n": 0, "last": 0.0}
    t0 = time.perf_counter()

    def progress(n: int, total: int) -> None:
        now = time.perf_counter()
        if now - done["last"] > 30 or n == total:
            done["last"] = now
            print(f"  {n}/{total} runs after {now - t0:7.1f} s", flush=True)

    def study(on_point=None):
        return rc.sweep(
            case,
            speeds=SPEEDS,
            abruptness=DEPTHS,
            placements=PLACEMENTS,
            workers=args.workers,
            samples=args.samples,
            on_point=on_point,
        )

    res = study(progress)
    wall = time.perf_counter() - t0
    again = []
    for _ in range(args.sweeps - 1):
        t1 = time.perf_counter()
        study()
        again.append(time.perf_counter() - t1)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "sweep.json").write_text(json.dumps(res.to_dict()))
        print(f"wrote {args.out / 'sweep.json'}", flush=True)
    n = len(res.points)
    solves = (len(DEPTHS) - 1) * len(PLACEMENTS) + 1
    solves *= len(SPEEDS) * args.samples
    # depth-0 summaries are shared between placements: count each solve once
    seen: dict[int, dict] = {id(p["summary"]): p["summary"] for p in res.points if p["summary"]}
    costs = [s["cost"] for s in seen.values()] if len(seen) == solves else None
    if costs is None:  # summaries were copied (other runners): every third depth-0 point is a duplicate
        costs = [
            p["summary"]["cost"]
            for p in res.points
            if p["summary"] and (p["key"]["abruptness"] != 0.0 or p["key"]["placement"] == PLACEMENTS[0])
        ]
    kernel = sum(c["kernel_seconds"] for c in costs)
    simulate = sum(c["wall_seconds"] for c in costs)
    steps = sum(c["steps"] for c in costs)
    print(
        f"runs                      {n} ({len(SPEEDS)} speeds x {len(DEPTHS)} depths x {len(PLACEMENTS)} "
        f"placements x {args.samples} samples; {len(costs)} solved, depth 0 once for all placements)"
    )
    print(f"workers                   {args.workers} (os.cpu_count() = {os.cpu_count()})")
    print(f"import of railcomfort     {imported:7.2f} s  (before the clock starts, as in a session)")
    print(
        f"total wall                {wall:7.2f} s  ({n / wall:.1f} runs/s, {len(costs) / wall:.1f} solves/s)"
    )
    if again:
        print(
            f"again in this process     {', '.join(f'{w:.2f}' for w in again)} s  (the same study, {len(again)} more times)"
        )
    print(f"time steps                {steps:,} ({steps / wall:,.0f} steps/s over the wall time)")
    print(
        f"CPU in the time loop      {kernel:7.2f} s  ({100 * kernel / (wall * args.workers):.0f} % of worker time)"
    )
    print(
        f"CPU in the rest of simulate {simulate - kernel:5.2f} s  (building the system, statics, comfort, summary)"
    )
    print(
        f"outside simulate          {wall * args.workers - simulate:7.2f} s of worker time "
        "(process start, kernel cache load, scheduling, transfer, other load on the machine)"
    )
    print(
        f"peak memory               {_peak_rss_mib(resource.RUSAGE_SELF):7.0f} MiB this process, "
        f"{_peak_rss_mib(resource.RUSAGE_CHILDREN):.0f} MiB the largest worker"
    )
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    print(
        f"worker CPU                {children.ru_utime:7.2f} s user, {children.ru_stime:.2f} s system, "
        f"{children.ru_minflt:,} page faults (minor)"
    )
    worst = res.table["worst_location"]
    print(
        f"worst location per speed  (by {res.table.get('worst_location_statistic', 'value')} of Wz) "
        + ", ".join(f"{v:g}:{w}" for v, w in zip(SPEEDS, worst))
    )


if __name__ == "__main__":
    main()
