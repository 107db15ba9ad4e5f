"""simulate_many: runs in lockstep batches give the Results that simulate gives one by one."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import railcomfort as rc
from railcomfort.solver import SolveControl, simulate, simulate_many
from railcomfort.solver.newmark import batch_key
from railcomfort.solver.system import build_system

# cost entries that measure the machine or the cache, not the run
_COSTS = {"kernel_seconds", "wall_seconds", "column_solves"}

DEEP = {  # a deep, short dip at speed: the wheels leave the rail and land again
    "irregularity.spectrum": "none",
    "irregularity.abruptness.depth": 0.004,
    "irregularity.abruptness.length": 0.3,
    "irregularity.abruptness.placement": "position",
    "irregularity.abruptness.position": 45.0,
}


def _assert_same_summary(a, b, path="summary"):
    if isinstance(b, dict):
        assert set(a) == set(b), path
        for key in b:
            if path.endswith("cost") and key in _COSTS:
                continue
            _assert_same_summary(a[key], b[key], f"{path}.{key}")
    elif isinstance(b, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _assert_same_summary(x, y, f"{path}[{i}]")
    elif isinstance(b, float) and not isinstance(b, bool):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-300), path
    else:
        assert a == b, path


def _assert_same_result(batched, single):
    assert batched.status == single.status
    assert batched.warnings == single.warnings
    assert set(batched.histories) == set(single.histories)
    for name, ref in single.histories.items():
        got = batched.histories[name]
        assert got.shape == ref.shape, name
        scale = np.abs(ref).max()
        assert np.abs(got - ref).max() <= 1e-9 * scale, name
    _assert_same_summary(batched.summary, single.summary)


def _cases(base, speeds, updates=()):
    return [base.updated({"simulation.speed": v, **u}) for v in speeds for u in (updates or [{}])]


def test_mixed_speeds_with_contact_loss_equal_single_runs():
    base = rc.presets.get("paper-example")
    cases = _cases(base, (40.0, 70.0, 90.0), [{}, DEEP, {"irregularity.abruptness.depth": 0.0012}])
    # 9 runs of three lengths in 3 slots: finished runs retire and waiting ones take their slots
    keys = {batch_key(build_system(c)) for c in cases}
    assert len(keys) == 1, "the cases must form one batch"
    seen = []
    batched = simulate_many(cases, batch_size=3, on_result=lambda i, r: seen.append(i))
    assert sorted(seen) == list(range(len(cases)))
    for case, got in zip(cases, batched):
        _assert_same_result(got, simulate(case))
    losses = [len(r.summary["contact"]["loss_events"]) for r in batched]
    assert any(n > 0 for n in losses), "the deep dip must make a wheel lose contact"
    assert any(n == 0 for n in losses)


def test_runs_at_the_same_places_share_columns_and_give_the_same_bits():
    """Realisations of one speed (their wheels stand at the same places: one group of slots with
    shared combined columns) next to runs of another speed and a contact-losing run: every history
    and summary value is bit for bit the single run's, and the groups share the cached columns."""
    base = rc.presets.get("paper-example")
    cases = [base.updated({"simulation.speed": 60.0, "irregularity.seed": s}) for s in (1, 2, 3, 4, 5)]
    cases += [base.updated({"simulation.speed": 80.0, "irregularity.seed": s}) for s in (1, 2)]
    cases.append(base.updated({"simulation.speed": 60.0, **DEEP}))
    batched = simulate_many(cases, batch_size=4)
    singles = [simulate(c) for c in cases]
    for got, ref in zip(batched, singles):
        assert set(got.histories) == set(ref.histories)
        for name in ref.histories:
            assert np.array_equal(got.histories[name], ref.histories[name]), name
        drop = ("cost", "warnings")
        assert {k: v for k, v in got.summary.items() if k not in drop} == {
            k: v for k, v in ref.summary.items() if k not in drop
        }
    solves = lambda results: sum(r.summary["cost"]["column_solves"] for r in results)  # noqa: E731
    assert solves(batched) < 0.5 * solves(singles)
    assert batched[-1].summary["contact"]["loss_events"], "the deep dip must make a wheel lose contact"


@pytest.mark.parametrize("batch", [12, 20, 40])
def test_blocks_of_8_16_and_32_runs_give_the_single_runs_bits(batch):
    """12 runs take one block of 16 columns, 20 runs blocks of 16 and 8, 40 runs blocks of 32 and
    8 (the state has a multiple of 8 columns): three speeds (three groups of combined columns,
    one across a block boundary) and a run that loses contact, every history bit for bit."""
    short = {
        "track.approach_length": 24.0,
        "track.exit_length": 24.0,
        "bridge.span_length": 6.0,
        "bridge.elements_per_span": 4,
        "simulation.time_step": 2e-3,
    }
    base = rc.presets.get("paper-example").updated(short)
    speeds = (30.0, 40.0, 50.0)
    cases = [
        base.updated({"simulation.speed": speeds[i * len(speeds) // batch], "irregularity.seed": i + 1})
        for i in range(batch - 1)
    ]
    cases.append(base.updated({"simulation.speed": 40.0, **DEEP, "irregularity.abruptness.position": 25.0}))
    batched = simulate_many(cases, batch_size=batch)
    for case, got in zip(cases, batched):
        ref = simulate(case)
        for name in ref.histories:
            assert np.array_equal(got.histories[name], ref.histories[name]), name
    assert batched[-1].summary["contact"]["loss_events"], "the deep dip must make a wheel lose contact"


def test_the_batch_terms_of_m_and_c_are_the_band_forms_non_zeros_in_its_order():
    """The solve of a batch takes M·x1 + C·x2 from a list of terms without the zero ones: summed
    in their order, they give the band form's sum (every diagonal, zeros included) bit for bit,
    none is zero, and each term's row of the state block is x1's or x2's row of its column."""
    from railcomfort.solver.newmark import Lockstep, operators

    system = build_system(rc.presets.get("paper-example"))
    ops = operators(system)
    n, bw = len(ops.dinv), ops.bw
    rng = np.random.default_rng(7)
    x1, x2 = rng.standard_normal(n), rng.standard_normal(n)
    x1p, x2p = np.pad(x1, bw), np.pad(x2, bw)
    import scipy.sparse as sp

    product = sp.csr_matrix(system.structure.mass) @ x1 + sp.csr_matrix(system.structure.damping) @ x2
    for i in range(n):
        band = 0.0
        for k in range(2 * bw + 1):
            band = band + ops.md[k, i] * x1p[i + k]
            band = band + ops.cd[k, i] * x2p[i + k]
        terms = 0.0
        for e in range(int(ops.mc_ptr[i]), int(ops.mc_ptr[i + 1])):
            terms = terms + ops.mc_val[e] * (x2 if ops.mc_c[e] else x1)[int(ops.mc_col[e])]
        assert terms == band, i
        assert terms == pytest.approx(product[i], rel=1e-12, abs=1e-12 * np.abs(product).max()), i
    assert np.all(ops.mc_val != 0.0)
    assert len(ops.mc_val) == np.count_nonzero(ops.md) + np.count_nonzero(ops.cd)  # all of them, only them
    st = Lockstep(system, 20).st
    for e in range(len(ops.mc_val)):
        row = st.xs[int(st.xrow[e])]
        want = (st.x2 if ops.mc_c[e] else st.x1)[int(ops.mc_col[e])]
        assert row.ctypes.data == want.ctypes.data, e


def test_vectorised_compiles_with_the_slp_vectoriser_on_and_restores_the_setting():
    """``kernels.vectorised`` turns numba's SLP setting on for the compilation it starts, and only
    for it: an intrinsic records the setting while the function is being compiled."""
    from numba import njit, types
    from numba.core import config
    from numba.extending import intrinsic

    from railcomfort.solver import kernels

    seen = []

    @intrinsic
    def _spy(typingctx, x):
        seen.append(config.SLP_VECTORIZE)
        return types.float64(x), lambda context, builder, sig, args: args[0]

    @njit
    def twice(x):
        return 2.0 * _spy(x)

    before = config.SLP_VECTORIZE
    assert kernels.vectorised(twice, 1.5) is twice
    assert seen and all(v == 1 for v in seen)
    assert config.SLP_VECTORIZE == before
    assert twice(1.5) == 3.0
    typed = len(seen)
    kernels.vectorised(twice, 2.5)  # compiled already for a float: nothing is compiled again
    assert len(seen) == typed


def test_hertz_contact_with_and_without_loss_equals_single_runs():
    base = rc.presets.get("paper-example").updated({"vehicle.contact.model": "hertz"})
    cases = _cases(base, (40.0, 80.0), [{}, {**DEEP, "irregularity.abruptness.depth": 0.003}])
    batched = simulate_many(cases, batch_size=4)
    for case, got in zip(cases, batched):
        _assert_same_result(got, simulate(case))
    assert any(r.summary["contact"]["loss_events"] for r in batched)


def test_runs_that_cannot_share_a_batch_fall_back_and_still_match():
    base = rc.presets.get("paper-example").updated({"simulation.speed": 60.0})
    cases = [
        base,
        base.updated({"simulation.time_step": 1e-3}),  # another factorisation: its own group
        base.updated({"vehicle.contact.model": "hertz"}),  # another contact law: its own group
        base.updated({"irregularity.fra_class": 4}),  # batches with the first
        rc.presets.get("moving-force-benchmark"),  # another structure and vehicle
    ]
    assert batch_key(build_system(cases[0])) == batch_key(build_system(cases[3]))
    assert batch_key(build_system(cases[0])) != batch_key(build_system(cases[1]))
    assert batch_key(build_system(cases[0])) != batch_key(build_system(cases[2]))
    for case, got in zip(cases, simulate_many(cases)):
        _assert_same_result(got, simulate(case))


def test_moving_forces_and_sprung_masses_batch_too():
    for name in ("moving-force-benchmark", "sprung-mass-benchmark"):
        base = rc.presets.get(name)
        cases = _cases(base, (base.simulation.speed, 0.7 * base.simulation.speed))
        for case, got in zip(cases, simulate_many(cases, batch_size=2)):
            _assert_same_result(got, simulate(case))


def test_cancelling_one_run_does_not_stop_the_others():
    base = rc.presets.get("paper-example")
    cases = _cases(base, (90.0, 30.0, 60.0, 45.0))
    controls = [SolveControl() for _ in cases]
    controls[0].cancel()  # before it starts

    def on_result(i, res):  # the shortest run (90 m/s) ends first: cancel the 30 m/s one mid-run
        if i == 2:
            controls[1].cancel()

    out = simulate_many(cases, batch_size=4, controls=controls, on_result=on_result)
    assert out[0].status == "cancelled" and not out[0].histories
    assert out[1].status == "cancelled" and "cancelled after" in out[1].message
    steps_done = int(out[1].message.split()[2])
    assert 0 < steps_done < build_system(cases[1]).nsteps
    for i in (2, 3):
        _assert_same_result(out[i], simulate(cases[i]))
        assert controls[i].progress == 1.0
    assert 0.0 < controls[1].progress < 1.0


def test_batch_size_one_and_input_checks():
    base = rc.presets.get("paper-example").updated({"simulation.speed": 90.0})
    cases = [base, base.model_dump()]  # a dict is validated as simulate does
    for got in simulate_many(cases, batch_size=1):
        _assert_same_result(got, simulate(base))
    with pytest.raises(ValueError, match="batch_size"):
        simulate_many(cases, batch_size=0)
    with pytest.raises(ValueError, match="controls"):
        simulate_many(cases, controls=[None])


def test_batched_kernel_runs_as_plain_python_with_jit_disabled():
    """The lockstep kernel with NUMBA_DISABLE_JIT=1 (three runs in three slots: two realisations
    at the same places sharing combined columns, one of another length losing contact) gives what
    the compiled kernel gives."""
    updates = {
        "track.approach_length": 24.0,
        "track.exit_length": 24.0,
        "bridge.span_length": 6.0,
        "bridge.elements_per_span": 4,
        "simulation.time_step": 2e-3,
    }
    speeds = [
        (30.0, {}),
        (40.0, {**DEEP, "irregularity.abruptness.position": 25.0}),
        (30.0, {"irregularity.seed": 7}),
    ]
    code = (
        "import json, railcomfort as rc\n"
        "from railcomfort.solver import simulate_many\n"
        f"base = rc.presets.get('paper-example').updated({updates!r})\n"
        f"cases = [base.updated({{'simulation.speed': v, **u}}) for v, u in {speeds!r}]\n"
        "out = simulate_many(cases, batch_size=3)\n"
        "print(json.dumps([[r.summary['locations']['passenger_front']['max_abs_acceleration'], "
        "r.summary['contact']['min_force'][0], len(r.summary['contact']['loss_events'])] for r in out]))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    proc = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600, check=True
    )
    python_path = json.loads(proc.stdout.strip().splitlines()[-1])
    base = rc.presets.get("paper-example").updated(updates)
    jit = []
    for v, u in speeds:
        s = simulate(base.updated({"simulation.speed": v, **u})).summary
        jit.append(
            [
                s["locations"]["passenger_front"]["max_abs_acceleration"],
                s["contact"]["min_force"][0],
                len(s["contact"]["loss_events"]),
            ]
        )
    assert jit[1][2] > 0, "the second run must lose contact"
    for got, ref in zip(python_path, jit):
        assert got[:2] == pytest.approx(ref[:2], rel=1e-9)
        assert got[2] == ref[2]
    assert not math.isnan(python_path[0][0])


def test_work_chunks_are_one_batch_each_and_four_per_worker_at_least():
    from railcomfort.solver.batch import DEFAULT_BATCH, work_chunks

    jobs = list(range(5400))
    chunks = work_chunks(jobs, 2)
    assert [j for c in chunks for j in c] == jobs  # consecutive, every job once
    assert max(map(len, chunks)) == DEFAULT_BATCH
    small = work_chunks(list(range(180)), 2)
    assert len(small) >= 8 and max(map(len, small)) == 23  # ceil(180 / (4 · 2))
    assert work_chunks([1, 2, 3], 4) == [[1], [2], [3]] and work_chunks([], 2) == []


def test_work_chunks_by_cost_balance_the_work_and_keep_each_place_together():
    """The seed study's shape: ten runs at each of 18 speeds, a run's cost its time steps (a 5 m/s
    run costs 18 times a 90 m/s one); and the 30-realisation ensemble, 300 runs per speed."""
    from railcomfort.solver.batch import CHUNK_RUNS, work_chunks

    steps = {v: 104_000 / v for v in range(5, 95, 5)}
    cost, place = (lambda it: steps[it[0]]), (lambda it: it[0])
    for per_speed in (10, 300):
        items = [(v, j) for v in steps for j in range(per_speed)]
        chunks = work_chunks(items, 2, cost=cost, place=place)
        assert sorted(j for c in chunks for j in c) == sorted(items)  # every run once
        assert max(map(len, chunks)) <= CHUNK_RUNS
        spent = [sum(map(cost, c)) for c in chunks]
        assert spent == sorted(spent, reverse=True)  # dearest first
        pieces = {v: sum(1 for c in chunks if any(it[0] == v for it in c)) for v in steps}
        if per_speed == 10:
            # two chunks, one per worker; every speed's runs in one of them; equal work within
            # the cheapest speed's cost (the largest-first rule's bound for these pieces)
            assert len(chunks) == 2 and set(pieces.values()) == {1}
            assert spent[0] - spent[1] <= 10 * steps[90]
        else:
            # a speed's 300 runs in three pieces, each a chunk of its own: whole rounds of 32 runs
            # and the rest (12) in one of them, so that one round per speed has empty columns
            assert set(pieces.values()) == {3} and all(len({it[0] for it in c}) == 1 for c in chunks)
            sizes = {v: sorted(len(c) for c in chunks if c[0][0] == v) for v in steps}
            assert all(s == [96, 96, 108] for s in sizes.values())


def test_pieces_of_a_set_are_whole_rounds_of_a_batch_but_one():
    from railcomfort.solver.batch import CHUNK_RUNS, DEFAULT_BATCH, _piece_sizes

    for n in range(1, 1200):
        sizes = _piece_sizes(n)
        assert sum(sizes) == n and max(sizes) <= CHUNK_RUNS and min(sizes) > 0, n
        assert sum(1 for s in sizes[:-1] if s % DEFAULT_BATCH) == 0, n  # only the last has a partial round
        assert len(sizes) <= -(-n // CHUNK_RUNS) + 4, n  # not many more pieces than the fewest


def test_batch_slots_fit_the_sets_of_runs_at_the_same_places():
    from types import SimpleNamespace

    from railcomfort.solver.batch import _slots

    def runs(per_place: int, places: int) -> list:
        return [SimpleNamespace(nsteps=1000 + p, speed=10.0 + p, contact_x0=np.zeros(4))
                for p in range(places) for _ in range(per_place)]  # fmt: skip

    assert _slots(32, runs(10, 18)) == 30  # three sets of ten at a time, never split
    assert _slots(32, runs(100, 1)) == 32  # whole blocks: three full rounds and four runs in a block of 8
    assert _slots(32, runs(32, 3)) == 32
    assert _slots(32, runs(1, 40)) == 32  # every run elsewhere: nothing to fit
    assert _slots(32, runs(10, 1)) == 10 and _slots(3, runs(10, 2)) == 3


def test_results_without_histories_keep_the_summary():
    # the summary-only path forms no velocity or contact histories; its summary is the full path's
    base = rc.presets.get("paper-example")
    cases = [base.updated({"simulation.speed": 70.0, "irregularity.seed": s}) for s in (1, 2, 3, 4)]
    seen = {}
    light = simulate_many(cases, histories=False, on_result=lambda i, r: seen.setdefault(i, len(r.histories)))
    full = simulate_many(cases)
    assert all(r.histories == {} for r in light) and set(seen.values()) == {0}  # on_result too
    assert all(len(r.histories) > 50 for r in full)
    for a, b in zip(light, full):
        _assert_same_summary(a.summary, b.summary)


def test_summary_only_runs_keep_the_records_their_summary_reads_and_the_same_bits():
    # a batch's summary-only run copies no velocities nor rail displacements out of the kernel;
    # the records it keeps are those of the full run, bit for bit
    from railcomfort.solver.newmark import RECORDS, SUMMARY_RECORDS, Lockstep

    base = rc.presets.get("paper-example").updated({"simulation.speed": 80.0})
    systems = [build_system(base.updated({"irregularity.seed": s})) for s in (1, 2, 3, 4)]
    raws = {}
    for histories in (True, False):
        batch = Lockstep(systems[0], 4)
        for slot, system in enumerate(systems):
            batch.load(slot, slot, system, histories=histories)
        ended = []
        while batch.busy:
            ended += batch.advance()
        raws[histories] = {run.index: raw for run, raw in ended}
    fields = {"p": "contact_force", "state": "contact_state"}  # a record's name in Raw
    assert set(RECORDS) - set(SUMMARY_RECORDS) == {"vv", "rail"}
    for i in range(4):
        full, light = raws[True][i], raws[False][i]
        assert light.vv is None and light.rail is None and full.vv is not None and full.rail is not None
        for name in SUMMARY_RECORDS:
            field = fields.get(name, name)
            np.testing.assert_array_equal(getattr(light, field), getattr(full, field), err_msg=name)
        assert full.steps_done == light.steps_done == systems[i].nsteps
