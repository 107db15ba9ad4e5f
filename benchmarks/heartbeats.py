"""A batch's heartbeat: the CPU time of one ``repository.heartbeats`` call for the runs of a
lockstep batch (a worker's monitor makes one every ``MONITOR_INTERVAL``, 0.2 s, while the batch
solves), against the same runs beaten one at a time (``repository.heartbeat`` each), in the same
run, on a fresh SQLite database (or ``--database-url``, e.g. a PostgreSQL one).

Run: ``python benchmarks/heartbeats.py [--runs 16] [--repeat 200]``. Prints figures; asserts
nothing. The clock is the calling thread's CPU time, best of five passes.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=16, help="runs in the batch (RAILCOMFORT_SWEEP_BATCH)")
    ap.add_argument("--repeat", type=int, default=200, help="beats per pass")
    ap.add_argument("--database-url", default=None)
    args = ap.parse_args()

    from railcomfort import presets
    from railcomfort.service.jobs.worker import MONITOR_INTERVAL
    from railcomfort.service.store import repository as repo
    from railcomfort.service.store.db import Database

    url = args.database_url or f"sqlite:///{Path(tempfile.mkdtemp()) / 'beats.db'}"
    db = Database(url)
    db.migrate()
    case = presets.get("moving-force-benchmark").model_dump(mode="json")
    beats = []
    for _ in range(args.runs):
        run = repo.new_run(case)
        repo.insert_run(db, run)
        beats.append((run.id, repo.claim(db, run.id, "bench:1").attempt, 0.5))

    def best(beat) -> float:
        passes = []
        for _ in range(5):
            t0 = time.thread_time()
            for _ in range(args.repeat):
                beat()
            passes.append((time.thread_time() - t0) / args.repeat)
        return min(passes)

    together = best(lambda: repo.heartbeats(db, beats))
    alone = best(lambda: [repo.heartbeat(db, run_id, attempt, p) for run_id, attempt, p in beats])
    print(f"database                  {db.backend}")
    print(f"a batch's beat            {1e3 * together:6.2f} ms CPU for {args.runs} runs")
    print(f"the runs one at a time    {1e3 * alone:6.2f} ms CPU ({alone / together:.1f}x)")
    print(
        f"share of a core           {100 * together / MONITOR_INTERVAL:5.1f} % (a beat every {MONITOR_INTERVAL} s)"
    )
    db.dispose()


if __name__ == "__main__":
    main()
