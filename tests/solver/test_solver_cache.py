"""The solver's one cache: every entry on a structure is a named, bounded entry of solver/cache.py."""

import pytest

import railcomfort as rc
from railcomfort.solver.cache import ENTRIES, cached
from railcomfort.solver.system import build_system


def test_a_run_leaves_only_named_bounded_entries_on_its_structure():
    case = rc.presets.get("paper-example").updated({"simulation.speed": 80.0})
    system = build_system(case)
    rc.simulate(case)  # the same structure object: build_system caches structures per case geometry
    cache = build_system(case).structure.cache
    assert set(cache) <= set(ENTRIES) and {"factor", "operators", "static"} <= set(cache)
    for name, entry in cache.items():
        assert len(entry) <= ENTRIES[name], name
    assert system.structure.cache is cache


def test_entries_are_bounded_least_recently_used_first_out():
    class Holder:
        cache: dict = {}

    holder = Holder()
    holder.cache = {}
    for key in range(ENTRIES["factor"] + 3):
        assert cached(holder, "factor", key, lambda key=key: key * 2) == key * 2
    assert list(holder.cache["factor"]) == list(range(3, ENTRIES["factor"] + 3))
    with pytest.raises(KeyError, match="unknown solver cache entry"):
        cached(holder, "nonsense", 1, lambda: 1)


def test_the_depths_and_placements_of_one_speed_and_seed_share_one_lead_in():
    import numpy as np

    base = rc.presets.get("paper-example").updated({"simulation.speed": 60.0, "irregularity.seed": 41})
    plain = build_system(base)
    entry = plain.structure.cache["lead_in"]
    before = len(entry)
    deep = build_system(
        base.updated({"irregularity.abruptness.depth": 0.0012, "irregularity.abruptness.placement": "valley"})
    )
    assert len(entry) == before, "a defect on the bridge must not change the lead-in's key"
    entry.clear()
    fresh = build_system(base)  # computed again, not taken from the cache
    for name in ("uv0", "vv0", "av0", "p0"):
        assert np.array_equal(getattr(deep, name), getattr(fresh, name)), name
        assert np.array_equal(getattr(plain, name), getattr(fresh, name)), name
    other = build_system(base.updated({"irregularity.seed": 42}))  # another profile before the start
    assert len(entry) == 2 and not np.array_equal(other.vv0, fresh.vv0)
    # the cache hands out copies: changing a system's start state leaves the cached one
    fresh.vv0[:] = 0.0
    assert np.array_equal(build_system(base).vv0, plain.vv0)


def test_lead_in_profiles_that_differ_only_between_the_rows_of_the_key_are_not_confused():
    """The lead-in's key holds a sample of its profile's rows: a profile equal to a cached one at
    those rows and different between them gets its own lead-in, the one computed afresh."""
    import numpy as np

    from railcomfort.irregularity import sampler
    from railcomfort.solver import system as S

    case = rc.presets.get("paper-example").updated({"simulation.speed": 60.0, "irregularity.seed": 43})
    plain = build_system(case)
    vehicle, structure, x0 = plain.vehicle, plain.structure, plain.contact_x0
    law = case.vehicle.contact.law()
    nlead = S.lead_in_steps(case)
    t = np.arange(-nlead, 1) * case.simulation.time_step
    xs = x0[None, :] + case.simulation.speed * t[:, None]
    r_lead = sampler(case)(xs.ravel()).reshape(xs.shape)
    statics = S._static_cached(case, vehicle, structure, x0, np.zeros(len(x0)), law)
    sampled = S._sample_rows(r_lead)
    other = r_lead.copy()
    row = next(i for i in range(1, len(other)) if not any(np.array_equal(other[i], s) for s in sampled))
    other[row] += 1e-4  # a 0.1 mm step in one row the key does not hold
    assert np.array_equal(S._sample_rows(other), sampled)

    first = S._lead_in_cached(case, vehicle, structure, x0, *statics, r_lead, law)
    second = S._lead_in_cached(case, vehicle, structure, x0, *statics, other, law)
    again = S._lead_in_cached(case, vehicle, structure, x0, *statics, r_lead, law)
    fresh = S._run_lead_in(case, vehicle, structure, x0, *statics, other, law)
    assert not np.array_equal(first[1], second[1])  # the velocities at the start differ
    for got, want in zip(second, fresh):
        assert np.array_equal(got, want)
    for got, want in zip(again, first):
        assert np.array_equal(got, want)
    assert np.array_equal(first[0], plain.uv0) and np.array_equal(first[1], plain.vv0)


def test_the_runs_of_a_sweep_share_one_read_only_vehicle():
    """Runs with the same vehicle and passengers (any speed, seed or defect) share one vehicle
    model, whose arrays cannot be written; other passengers give another."""
    import numpy as np

    base = rc.presets.get("paper-example")
    one = build_system(base.updated({"simulation.speed": 40.0}))
    two = build_system(base.updated({"irregularity.seed": 9, "irregularity.abruptness.depth": 0.001}))
    assert one.vehicle is two.vehicle
    for array in (one.vehicle.mass, one.vehicle.contact_stiffness, *one.vehicle.locations.values()):
        assert not array.flags.writeable
        with pytest.raises(ValueError):
            array[...] = 0.0
    groups = [g.model_dump() for g in base.passengers.groups][:1]
    other = build_system(base.updated({"passengers.groups": groups}))
    assert other.vehicle is not one.vehicle and other.vehicle.ndof == one.vehicle.ndof - 2
    assert np.array_equal(one.vehicle.mass, rc.model.vehicle.build_vehicle(base).mass)


def test_a_key_evicted_by_another_thread_while_it_is_looked_up_is_a_value_or_a_miss():
    """A Dask worker runs chunks in threads that share a structure's cache: another thread's
    insertion may evict a key at any moment of this thread's lookup. The lookup then gives the
    value it read, or builds it again (a miss); never a KeyError out of a run."""
    from collections import OrderedDict

    class Evicting(OrderedDict):
        """An entry that loses a key the moment it is found, as if another thread evicted it."""

        def _evict_after(self, found, key):
            if found:
                super().pop(key, None)

        def __contains__(self, key):
            found = super().__contains__(key)
            self._evict_after(found, key)
            return found

        def __getitem__(self, key):
            value = super().__getitem__(key)
            self._evict_after(True, key)
            return value

        def get(self, key, default=None):
            found = super().__contains__(key)
            value = super().get(key, default)
            self._evict_after(found, key)
            return value

    class Holder:
        cache: dict = {}

    holder = Holder()
    holder.cache = {"factor": Evicting()}
    builds = []
    for _ in range(4):
        assert cached(holder, "factor", "k", lambda: builds.append(1) or 42) == 42
    assert len(builds) == 2  # found (and evicted at once) every second lookup, built the others
