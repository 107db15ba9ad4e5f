"""The work around the time loop of a study's run, as a study's worker does it: the CPU time of
building each run's system and of forming its summary, per run, for the sweep points of the seed
study at a few speeds (all depths and placements, ``--samples`` seeds), summary only
(``histories=False``), with the caches warm as they are after a worker's first runs.

Run: ``python benchmarks/study_stages.py [--samples 2] [--repeat 15]``. Prints figures; asserts
nothing. The clock is the calling thread's CPU time (``time.thread_time``), best of ``--repeat``
passes over the same runs, which other load on the machine inflates far less than wall time. To
compare two versions of the code, run it in a checkout of each, one after the other, twice.
"""

from __future__ import annotations

import argparse
import time

SPEEDS = (10.0, 25.0, 40.0, 60.0, 90.0)
DEPTHS = (0.0, 0.0002, 0.0007, 0.0012)
PLACEMENTS = ("peak", "valley", "middle")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=2, help="seeds per point")
    ap.add_argument("--repeat", type=int, default=15, help="passes over the runs (best is printed)")
    args = ap.parse_args()

    import railcomfort as rc
    import railcomfort.solver.batch as batch
    from railcomfort.solver import simulate_many
    from railcomfort.solver.result import build_result
    from railcomfort.solver.system import build_system
    from railcomfort.study import runner
    from railcomfort.study.grid import sweep_cases

    runner._worker_process()  # one BLAS thread, freed memory kept: a study worker's setting
    base = rc.presets.get("paper-example")
    by_speed: dict[float, list] = {}
    for speed in SPEEDS:
        unique = {}
        for point in sweep_cases(base, [speed], DEPTHS, PLACEMENTS, None, args.samples):
            unique.setdefault(point.case.solve_key(), point.case)
        by_speed[speed] = list(unique.values())

    finished: dict[int, tuple] = {}  # id(system) -> (system, raw, warnings), as the batches end them
    finish = batch.finish

    def keep(system, raw, warnings, started, histories=True):
        finished[id(system)] = (system, raw, list(warnings))
        return finish(system, raw, warnings, started, histories)

    batch.finish = keep
    try:
        for cases in by_speed.values():
            simulate_many(cases, histories=False)
    finally:
        batch.finish = finish
    runs = {speed: [f for f in finished.values() if f[0].speed == speed] for speed in SPEEDS}

    cpu = time.thread_time
    print(f"per run, CPU ms (best of {args.repeat}); {sum(map(len, by_speed.values()))} runs, summary only")
    print(
        f"{'speed':>8} {'window':>8} {'runs':>5} {'system':>8} {'summary':>8}   (window: samples the comfort reads)"
    )
    total = [0.0, 0.0, 0]
    for speed in SPEEDS:
        cases, done = by_speed[speed], runs[speed]
        best_build = best_result = float("inf")
        for _ in range(args.repeat):
            t0 = cpu()
            for case in cases:
                build_system(case)
            t1 = cpu()
            for system, raw, warnings in done:
                build_result(system, raw, list(warnings), started=0.0, histories=False)
            t2 = cpu()
            best_build = min(best_build, (t1 - t0) / len(cases))
            best_result = min(best_result, (t2 - t1) / len(done))
        system, raw, warnings = done[0]
        window = build_result(system, raw, list(warnings), started=0.0, histories=False).summary["evaluation"]
        samples = round(window["duration"] / system.dt)
        print(f"{speed:6.0f} m/s {samples:8d} {len(done):5d} {1e3 * best_build:8.3f} {1e3 * best_result:8.3f}"
              f"   ({raw.steps_done} steps)")  # fmt: skip
        total[0] += best_build * len(cases)
        total[1] += best_result * len(done)
        total[2] += len(done)
    print(
        f"{'all':>8} {'':>8} {total[2]:5d} {1e3 * total[0] / total[2]:8.3f} {1e3 * total[1] / total[2]:8.3f}"
    )


if __name__ == "__main__":
    main()
