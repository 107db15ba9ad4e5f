"""A lockstep batch's writes in a sweep's worker: the CPU time of claiming a batch's points
(``repository.claim_siblings``, once a batch: the sweep's queued points read, then each claimed)
and of one heartbeat for them (``repository.heartbeats``, every ``MONITOR_INTERVAL``, 0.2 s,
while the batch solves), each against the same runs taken one at a time (``repository.claim``,
``repository.heartbeat``), in the same run, on a fresh SQLite database (or ``--database-url``,
e.g. a PostgreSQL one), in a sweep of ``--runs × --repeat × 10`` points.

Run: ``python benchmarks/batch_writes.py [--runs 16] [--repeat 10]``. Prints figures; asserts
nothing. The clock is the calling thread's CPU time, best of five passes.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=16, help="runs in the batch (RAILCOMFORT_SWEEP_BATCH)")
    ap.add_argument("--repeat", type=int, default=10, help="batches per pass")
    ap.add_argument("--database-url", default=None)
    args = ap.parse_args()

    from railcomfort import presets
    from railcomfort.service.jobs.worker import MONITOR_INTERVAL
    from railcomfort.service.store import repository as repo
    from railcomfort.service.store.db import Database

    url = args.database_url or f"sqlite:///{Path(tempfile.mkdtemp()) / 'batch.db'}"
    db = Database(url)
    db.migrate()
    case = presets.get("moving-force-benchmark").model_dump(mode="json")
    n = args.runs * args.repeat * 10  # a sweep with a fresh batch of points for every claim timed
    sweep = repo.new_sweep(case, [20.0], [0.0], ["peak"], total=n)
    runs = [
        repo.new_run(
            case,
            sweep_id=sweep.id,
            sweep_index=i,
            sweep_key={"speed": 20.0, "abruptness": 0.0, "placement": "peak", "sample": i},
        )
        for i in range(n)
    ]
    repo.insert_sweep(db, sweep, runs)
    queued = iter(r.id for r in runs)

    def best(work: Callable[[], object]) -> float:
        passes = []
        for _ in range(5):
            t0 = time.thread_time()
            for _ in range(args.repeat):
                work()
            passes.append((time.thread_time() - t0) / args.repeat)
        return min(passes)

    def claim_alone() -> None:
        for _ in range(args.runs):
            repo.claim(db, next(queued), "bench:1")

    claimed_together = best(lambda: repo.claim_siblings(db, sweep.id, "bench:1", args.runs, 20.0))
    claimed_alone = best(claim_alone)
    beats = [
        (run_id, c.attempt, 0.5) for run_id, c in repo.claim_siblings(db, sweep.id, "b:2", args.runs, 20.0)
    ]
    beat_together = best(lambda: repo.heartbeats(db, beats))
    beat_alone = best(lambda: [repo.heartbeat(db, run_id, attempt, p) for run_id, attempt, p in beats])
    print(f"database                  {db.backend}, a batch of {args.runs} runs (a sweep of {n} points)")
    print(
        f"claiming the batch        {1e3 * claimed_together:6.2f} ms CPU (its sweep's queued points read, then "
        f"each claimed, in one transaction); each in its own transaction, nothing read: "
        f"{1e3 * claimed_alone:6.2f} ms"
    )
    print(
        f"one heartbeat             {1e3 * beat_together:6.2f} ms CPU; one run at a time "
        f"{1e3 * beat_alone:6.2f} ms ({beat_alone / beat_together:.1f}x), "
        f"{100 * beat_together / MONITOR_INTERVAL:.1f} % of a core at one beat every {MONITOR_INTERVAL} s"
    )
    db.dispose()


if __name__ == "__main__":
    main()
