"""Throughput: run-steps per second per core of the lockstep kernel for k = 1…64 runs on the
paper-example structure, side by side in one process with the single-run kernel as it was before
the lockstep kernel (loaded from git), the new kernel with one run, and the scipy.sparse
baseline; one whole ``simulate`` against the same build and result around the old time loop; the cost of each stage around the time loop; the wall time and peak memory of the
seed study (216 runs) and of the same study with ``samples=30``.

Run: ``python benchmarks/throughput.py [--repeat N] [--no-study] [--samples 30]``. Prints
figures; asserts nothing. Kernel timings are the CPU time of the calling thread
(``time.thread_time``): on this shared 2-core VM, with a load average of 10, wall-clock per-step
figures were 5× the idle ones while thread CPU time stayed within about 10 % of them (the legacy
kernel: 19–21 µs per step at load 10, 20 µs idle). Compare the ratios, which are measured side
by side; whole runs and studies are wall time.
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "solver"))  # the naive reference lives with the tests

LEGACY_COMMIT = "43d8af0c4b5f80ca98c7858a788075b57de31d1d"
"""The last commit with the single-run kernel (``kernels._integrate``, 45 arguments)."""

KS = (1, 2, 4, 8, 16, 32, 64)

cpu = time.thread_time
"""Clock of every kernel timing: the calling thread's CPU seconds, which other processes on the
machine inflate far less than wall time."""


def legacy_kernel():
    """kernels.py of LEGACY_COMMIT as a module, or None outside a git checkout."""
    try:
        src = subprocess.run(
            ["git", "-C", str(ROOT), "show", f"{LEGACY_COMMIT}:backend/railcomfort/solver/kernels.py"],
            capture_output=True, text=True, check=True,
        ).stdout  # fmt: skip
    except (OSError, subprocess.CalledProcessError):
        return None
    # compiled afresh each time (a cache beside a rewritten temporary file can go stale)
    path = Path(tempfile.mkdtemp()) / "railcomfort_legacy_kernels.py"
    path.write_text(src.replace("cache=True", "cache=False"))
    spec = importlib.util.spec_from_file_location("railcomfort_legacy_kernels", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def legacy_integrate(old, system) -> float:
    """The old ``newmark.integrate`` argument set-up and kernel call; returns the kernel seconds."""
    from railcomfort.solver.newmark import factorised, newmark_coefficients

    case, st, ve = system.case, system.structure, system.vehicle
    sim = case.simulation
    coef = newmark_coefficients(system.dt, sim.newmark_gamma, sim.newmark_beta)
    L, Lt, D, mb, cb, bw = factorised(st, coef)
    nv, ns, nc, n1 = ve.ndof, st.ndof, ve.ncontact, system.nsteps + 1
    kvinv = np.linalg.inv(ve.stiffness + coef[0] * ve.mass + coef[1] * ve.damping)
    nmid = len(st.midspan_dof)
    outs = [np.zeros((n1, nv)), np.zeros((n1, nv)), np.zeros((n1, nv)), np.zeros((n1, nc)),
            np.zeros((n1, nc), dtype=np.int8), np.zeros((n1, nc)), np.zeros((n1, nmid)), np.zeros((n1, nmid))]  # fmt: skip
    outs[3][0] = system.p0
    uv = system.uv0.copy()
    vv = np.zeros(nv) if system.vv0 is None else system.vv0.copy()
    av = np.zeros(nv) if system.av0 is None else system.av0.copy()
    t = cpu()
    old._integrate(
        system.nsteps, system.dt, coef, L, Lt, D, bw, mb, cb, system.us0.copy(), np.zeros(ns), np.zeros(ns),
        st.running_x, st.running_w.astype(np.int64), st.running_t.astype(np.int64), st.running_ok,
        kvinv, np.ascontiguousarray(ve.mass), np.ascontiguousarray(ve.damping), ve.gravity.astype(float), uv, vv, av,
        ve.contact_dof.astype(np.int64), system.contact_x0.astype(float), float(system.speed),
        ve.contact_force.astype(float), ve.contact_stiffness.astype(float), ve.contact_damping.astype(float),
        bool(system.hertz), float(system.hertz_g), system.irregularity, st.midspan_dof.astype(np.int64),
        int(max(256, 16 * nc)), int(sim.max_contact_iterations), np.zeros(2), np.zeros(8, dtype=np.int64), *outs,
    )  # fmt: skip
    return cpu() - t


def lockstep_seconds(systems) -> float:
    """Kernel CPU seconds of len(systems) runs through one Lockstep of as many slots (no refills)."""
    from railcomfort.solver.newmark import Lockstep

    batch = Lockstep(systems[0], len(systems))
    for slot, system in enumerate(systems):
        batch.load(slot, slot, system)
    t = cpu()
    while batch.busy:
        batch.advance()
    return cpu() - t


def single_seconds(system) -> float:
    """Kernel CPU seconds of one run through ``integrate`` (the path ``simulate`` takes)."""
    from railcomfort.solver.newmark import integrate

    t = cpu()
    integrate(system)
    return cpu() - t


def peak_rss_mb() -> tuple[float, float]:
    """Peak resident memory [MB] of this process and of its largest finished child."""
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return own, child


STAGE_FUNCTIONS = (
    "build_system", "build_vehicle", "build_structure", "sampler", "evaluate", "hermite", "trig_series", "wheel_profile",
    "_static_cached", "_static",
    "_run_lead_in", "warnings", "integrate", "operators", "build_result", "_locations", "evaluate_many", "_carriage",
    "_static_midspan", "_loss_events", "_windows",
)  # fmt: skip
"""Functions whose cumulative time is reported (by name, so that the list survives refactors)."""


def stages(case, runs: int = 6) -> None:
    """Cost of each stage of a run around the time loop, for sweep points that share the structure
    and the rest state (new irregularity seeds), measured with cProfile (per run, ms)."""
    import cProfile
    import pstats

    from railcomfort.solver.newmark import integrate
    from railcomfort.solver.result import build_result
    from railcomfort.solver.system import build_system

    def one(c):
        t0 = time.perf_counter()
        warnings = c.warnings()
        system = build_system(c)
        t1 = time.perf_counter()
        raw = integrate(system)
        t2 = time.perf_counter()
        build_result(system, raw, warnings, started=t0)
        return t1 - t0, t2 - t1, time.perf_counter() - t2

    one(case)
    plain = np.array([one(case.updated({"irregularity.seed": 200 + j})) for j in range(runs)]).mean(axis=0)
    prof = cProfile.Profile()
    prof.enable()
    for j in range(runs):
        one(case.updated({"irregularity.seed": 300 + j}))
    prof.disable()
    stats = pstats.Stats(prof).stats
    cum: dict[str, float] = {}
    for (_, _, name), (_, _, _, ct, _) in stats.items():
        if name in STAGE_FUNCTIONS:
            cum[name] = cum.get(name, 0.0) + ct
    print(f"stages of one run (paper-example 20 m/s, new seed each, mean of {runs}), without profiler: "
          f"build {1e3 * plain[0]:.1f} ms, time loop {1e3 * plain[1]:.1f} ms, result {1e3 * plain[2]:.1f} ms "
          f"-> around the loop {(plain[0] + plain[2]) / plain.sum():.0%} of the run")  # fmt: skip
    print("  cumulative per run under cProfile (ms; nested, so they do not add up):")
    for name in STAGE_FUNCTIONS:
        if name in cum:
            print(f"    {name:18s} {1e3 * cum[name] / runs:8.2f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3, help="best (and range) of N for every kernel timing")
    ap.add_argument("--baseline-steps", type=int, default=300)
    ap.add_argument("--no-study", action="store_true", help="skip the seed-study timings")
    ap.add_argument("--samples", type=int, default=30)
    args = ap.parse_args()

    from naive_newmark import run as naive_run

    import railcomfort as rc
    from railcomfort.solver import simulate_many
    from railcomfort.solver.newmark import integrate
    from railcomfort.solver.system import build_system

    case = rc.presets.get("paper-example")
    systems = [build_system(case.updated({"irregularity.seed": 1 + j})) for j in range(max(KS))]
    steps = systems[0].nsteps
    print(
        f"case: paper-example, 20 m/s, dt 0.5 ms, {steps} steps, {systems[0].structure.ndof} structural DOFs"
    )
    print("k runs = k realisations (irregularity seeds) of the case; per core = one process, one thread")
    print(
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; kernel times are thread CPU time"
    )

    old = legacy_kernel()
    lockstep_seconds(systems[:2])  # compile or load the kernels
    integrate(systems[0])
    # the single-run kernels alternate, so that a change of load hits both alike
    olds, ones = [], []
    if old is not None:
        legacy_integrate(old, systems[0])
    for _ in range(args.repeat):
        if old is not None:
            olds.append(legacy_integrate(old, systems[0]) / steps)
        ones.append(single_seconds(systems[0]) / steps)
    t_old = min(olds) if olds else None
    t_one = min(ones)
    t0 = cpu()
    naive_run(systems[0], args.baseline_steps)
    t_naive = (cpu() - t0) / args.baseline_steps

    print()
    span = lambda xs: f"{1e6 * min(xs):6.2f} µs/step (range {1e6 * min(xs):.2f}–{1e6 * max(xs):.2f})"  # noqa: E731
    if t_old is not None:
        print(f"single-run kernel before the lockstep kernel ({LEGACY_COMMIT[:7]}): {span(olds)}")
    else:
        print("single-run kernel before the lockstep kernel: not available (no git checkout)")
    print(f"lockstep kernel, one run (integrate)            : {span(ones)}"
          + (f" -> {t_old / t_one:.2f}× the old one" if t_old else ""))  # fmt: skip
    if old is not None:
        # whole simulate (wall): this kernel's, and the same build and result around the old loop
        wall = time.perf_counter
        sims, loops_new, loops_old = [], [], []
        for _ in range(args.repeat):
            t = wall()
            rc.simulate(case)
            sims.append(wall() - t)
            t = wall()
            integrate(systems[0])
            loops_new.append(wall() - t)
            t = wall()
            legacy_integrate(old, systems[0])
            loops_old.append(wall() - t)
        sim, ln, lo = min(sims), min(loops_new), min(loops_old)
        print(f"one run, whole simulate (wall, best of {args.repeat}): {sim:.3f} s (range {min(sims):.3f}–"
              f"{max(sims):.3f}); time loop {ln:.3f} s; with the old time loop in its place {sim - ln + lo:.3f} s "
              f"(old loop {lo:.3f} s)")  # fmt: skip
    print(
        f"scipy.sparse baseline (naive_newmark, {args.baseline_steps} steps)  : {1e6 * t_naive:6.0f} µs/step"
    )
    print()
    print("   k   µs/run-step (range)   run-steps/s   × old single (range)   × new single   × scipy.sparse")
    print("   (each repeat times the old single-run kernel right before the batch: the ratio is per pair)")
    rates, ratios = {}, {}
    for k in KS:
        pers, pairs = [], []
        for _ in range(args.repeat):
            before = legacy_integrate(old, systems[0]) / steps if old is not None else None
            pers.append(lockstep_seconds(systems[:k]) / (k * steps))
            if before is not None:
                pairs.append(before / pers[-1])
        per = rates[k] = min(pers)
        ratios[k] = pairs
        x_old = f"{max(pairs):6.1f} ({min(pairs):.1f}–{max(pairs):.1f})" if pairs else "         n/a"
        print(
            f"  {k:2d}   {1e6 * per:6.2f} ({1e6 * min(pers):.2f}–{1e6 * max(pers):.2f})   {1 / per:11,.0f}   {x_old:>18}"
            f"   {t_one / per:12.1f}   {t_naive / per:13.0f}"
        )
    kbest = min(rates, key=rates.get)
    pairs = ratios[kbest]
    print(f"best k = {kbest}: {1e6 * rates[kbest]:.2f} µs per run-step"
          + (f", {min(pairs):.1f}–{max(pairs):.1f}× the old single-run kernel (target ≥ 6×)" if pairs else ""))  # fmt: skip

    # whole runs: simulate_many against simulate, the same 32 cases
    cases = [s.case for s in systems]
    simulate_many(cases[:2], batch_size=2)
    t = time.perf_counter()
    for c in cases:
        rc.simulate(c)
    t_single = time.perf_counter() - t
    t = time.perf_counter()
    simulate_many(cases, batch_size=kbest)
    t_many = time.perf_counter() - t
    print(f"whole runs (wall), {len(cases)} cases: simulate one by one {t_single:.2f} s, simulate_many(k={kbest}) "
          f"{t_many:.2f} s ({t_single / t_many:.1f}×)")  # fmt: skip

    print()
    stages(case)

    if args.no_study:
        return
    print()
    study = dict(speeds=range(5, 95, 5), abruptness=[0, 0.0002, 0.0007, 0.0012],
                 placements=["peak", "valley", "middle"], workers=2)  # fmt: skip
    t = time.perf_counter()
    rc.sweep(case, **study)
    wall = time.perf_counter() - t
    own, child = peak_rss_mb()
    # in a session: this process has loaded the kernels and built the structure, which the
    # workers inherit (benchmarks/seed_study.py measures the study from a fresh process)
    print(f"seed study, 216 runs, 2 workers, in this session: {wall:.2f} s wall (target ≤ 3 s); peak memory "
          f"{own:.0f} MB here, {child:.0f} MB largest worker")  # fmt: skip
    from railcomfort.study import sweep

    if "samples" not in inspect.signature(sweep).parameters:
        print(
            f"seed study with samples={args.samples}: not measured, railcomfort.sweep does not accept samples= yet"
        )
        return
    t = time.perf_counter()
    rc.sweep(case, **study, samples=args.samples)
    wall = time.perf_counter() - t
    own, child = peak_rss_mb()
    print(f"seed study, samples={args.samples} ({216 * args.samples} runs), 2 workers, in this session: {wall:.1f} s wall "
          f"(target ≤ 60 s); peak memory {own:.0f} MB here, {child:.0f} MB largest worker")  # fmt: skip


if __name__ == "__main__":
    main()
