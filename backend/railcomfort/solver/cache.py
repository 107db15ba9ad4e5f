"""The solver's one cache: named, bounded entries derived from a structure.

A sweep or an ensemble solves many cases on one structure; what depends only on the
structure (and the time step, or the vehicle at rest) is computed once per process and kept
on the :class:`~railcomfort.model.structure.StructureModel` (``structure.cache``, which the
model leaves to the solver); what depends on no structure (the vehicle of a case) is kept on
:data:`PROCESS`. Every entry has a name from :data:`ENTRIES`, with the number of keys it keeps
(least recently used first out), so what is cached, and how much, is in one place.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

__all__ = ["ENTRIES", "PROCESS", "cached"]

T = TypeVar("T")
_MISSING: Any = object()

ENTRIES: dict[str, int] = {
    "factor": 8,  # banded LDLᵀ of K̂ and the band forms of M and C, per (a0, a1)
    "operators": 8,  # the kernels' shared structure operators, per time step and Newmark constants
    "static": 32,  # the static state of a vehicle at its start position, per vehicle and profile there
    "lead_in": 64,  # the vehicle's state after its lead-in, per vehicle, start and profile before it (seeds of a speed; each keeps its profile, 0.2 MB for 3 s)
    "midspan_flexibility": 1,  # K⁻¹·e_mid per span: the midspan influence lines
    "static_midspan": 32,  # quasi-static midspan deflections along a run, per speed, start, loads and steps
    "vehicle": 8,  # on PROCESS: the vehicle model (read-only arrays), per vehicle and passengers
}
"""Entry name → how many keys it keeps."""


class _Process:
    """The holder of the entries that depend on no structure."""

    def __init__(self) -> None:
        self.cache: dict = {}


PROCESS = _Process()
"""The entries of this process that no structure holds (``cached(PROCESS, "vehicle", ...)``)."""


def cached(structure: Any, name: str, key: Hashable, build: Callable[[], T]) -> T:
    """``structure``'s entry ``name`` at ``key``, built by ``build()`` on a miss."""
    if name not in ENTRIES:
        raise KeyError(f"unknown solver cache entry {name!r}; entries: {', '.join(ENTRIES)}")
    entry = structure.cache.setdefault(name, OrderedDict())
    # no lock: a Dask worker's threads share a structure's entries, and another thread's insertion
    # may evict a key at any moment; one read (atomic under the GIL) takes the value or misses,
    # and a key evicted after it was read keeps the value read
    value = entry.get(key, _MISSING)
    if value is not _MISSING:
        try:
            entry.move_to_end(key)
        except KeyError:
            pass
        return value
    value = build()
    entry[key] = value
    while len(entry) > ENTRIES[name]:
        entry.popitem(last=False)
    return value
