"""Track and bridge: finite-element assembly of the structure (docs/model.md §4).

Layers, top to bottom, each optional (``track.type``):

- rail: Euler–Bernoulli beam of the two rails (EI and mass doubled), Hermite cubic elements,
  consistent mass, ``elements_per_bay`` elements per fastener bay, over the whole line with
  free ends;
- fasteners: spring–dampers (doubled) at x = (j + ½)·spacing, to rigid ground off the bridge
  and over piers, to the slab (``double_layer``) or to the girder (``rail_on_fasteners``);
- slab: rigid units fitted to each span (round(L/unit_length) equal units), heave only, or
  heave and pitch for units of two fastener bays or more, on bearings to the girder (one
  at the centre, or two at the unit ends sharing the stiffness);
- bridge: each span a simply supported Hermite beam, pinned (w = 0) at both ends, with a
  node at every bearing (or fastener) point and at midspan so that supports couple node to
  node; Rayleigh damping on the span's first two modes.

The degrees of freedom are ordered by their position along the track, which keeps the
matrices banded with a small bandwidth: the solver factorises the constant effective
matrix once in banded LDLᵀ form, so each step costs O(N·bandwidth).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .case import Case

_TOL = 1e-9  # geometric and rounding tolerance of the mesh [m, -]


def beam_element(ei: float, m: float, length: float) -> tuple[np.ndarray, np.ndarray]:
    """Hermite cubic beam element: stiffness and consistent mass, DOFs (w1, θ1, w2, θ2), θ = dw/dx."""
    L = length
    k = (ei / L**3) * np.array(
        [
            [12, 6 * L, -12, 6 * L],
            [6 * L, 4 * L * L, -6 * L, 2 * L * L],
            [-12, -6 * L, 12, -6 * L],
            [6 * L, 2 * L * L, -6 * L, 4 * L * L],
        ]
    )
    mm = (m * L / 420.0) * np.array(
        [
            [156, 22 * L, 54, -13 * L],
            [22 * L, 4 * L * L, 13 * L, -3 * L * L],
            [54, 13 * L, 156, -22 * L],
            [-13 * L, -3 * L * L, -22 * L, 4 * L * L],
        ]
    )
    return k, mm


def hermite(xi: np.ndarray, length: float | np.ndarray) -> np.ndarray:
    """Hermite shape functions at local coordinates ξ ∈ [0, 1]; shape (..., 4)."""
    xi = np.asarray(xi, dtype=float)
    L = np.asarray(length, dtype=float)
    x2, x3 = xi * xi, xi * xi * xi
    return np.stack([1 - 3 * x2 + 2 * x3, L * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, L * (x3 - x2)], axis=-1)


@dataclass
class Beam:
    """One beam (the rail, or one span): sorted node positions and each node's DOF numbers (−1 = fixed)."""

    name: str
    x: np.ndarray
    w_dof: np.ndarray
    t_dof: np.ndarray


@dataclass
class StructureModel:
    """The assembled structure: sparse matrices and how to read it.

    ``running`` is the beam the wheels run on (the rail, or the girders when ``track.type``
    is ``none``), given as sorted nodes with DOF numbers and an ``element_ok`` flag for the
    gap after each node (False between two spans or off the girders: rigid ground there).
    """

    mass: sp.csr_matrix
    damping: sp.csr_matrix
    stiffness: sp.csr_matrix
    dof_x: np.ndarray
    running_x: np.ndarray
    running_w: np.ndarray
    running_t: np.ndarray
    running_ok: np.ndarray
    midspan_dof: np.ndarray
    span_starts: np.ndarray
    span_length: float
    layers: dict[str, int] = field(default_factory=dict)
    rayleigh: list[tuple[float, float]] = field(default_factory=list)
    cache: dict = field(default_factory=dict, repr=False, compare=False)  # solver-side derived data

    @property
    def ndof(self) -> int:
        return self.mass.shape[0]

    def shape_at(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """DOF indices (…, 4) and shape values (…, 4) of the running surface at positions x.

        Off the running surface (rigid ground) the values are 0 and the indices 0.
        """
        return running_shape(
            self.running_x, self.running_w, self.running_t, self.running_ok, np.asarray(x, float)
        )


def running_shape(
    nx: np.ndarray, nw: np.ndarray, nt: np.ndarray, ok: np.ndarray, x: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    x = np.atleast_1d(x)
    e = np.searchsorted(nx, x, side="right") - 1
    inside = (e >= 0) & (e < len(nx) - 1)
    e = np.clip(e, 0, len(nx) - 2)
    inside &= ok[e]
    L = nx[e + 1] - nx[e]
    xi = np.where(inside, (x - nx[e]) / np.where(L > 0, L, 1.0), 0.0)
    n = hermite(xi, L)
    idx = np.stack([nw[e], nt[e], nw[e + 1], nt[e + 1]], axis=-1)
    fixed = idx < 0
    n = np.where(fixed | ~inside[..., None], 0.0, n)
    idx = np.where(fixed | ~inside[..., None], 0, idx)
    return idx.astype(np.int64), n


class _Builder:
    def __init__(self) -> None:
        self.x: list[float] = []
        self.sub: list[int] = []
        self.rows: dict[str, list] = {"k": [], "m": [], "c": []}

    def dof(self, x: float, sub: int) -> int:
        self.x.append(x)
        self.sub.append(sub)
        return len(self.x) - 1

    def add(self, which: str, dofs: np.ndarray, mat: np.ndarray) -> None:
        keep = dofs >= 0
        if not keep.all():
            dofs, mat = dofs[keep], mat[np.ix_(keep, keep)]
        n = dofs.size  # entry (i, j) of mat at (dofs[i], dofs[j]), row by row (a meshgrid, raveled)
        self.rows[which].append((np.repeat(dofs, n), np.tile(dofs, n), mat.ravel()))

    def spring(self, a_dofs: np.ndarray, a_vals: np.ndarray, k: float, c: float) -> None:
        """A spring–damper whose elongation is Σ a_vals·q[a_dofs] (−1 entries are rigid ground)."""
        keep = a_dofs >= 0
        d, v = a_dofs[keep], a_vals[keep]
        if d.size == 0:
            return
        outer = np.outer(v, v)
        self.add("k", d, k * outer)
        if c:
            self.add("c", d, c * outer)

    def matrix(self, which: str, n: int) -> sp.csr_matrix:
        parts = self.rows[which]
        if not parts:
            return sp.csr_matrix((n, n))
        r = np.concatenate([p[0] for p in parts])
        c = np.concatenate([p[1] for p in parts])
        v = np.concatenate([p[2] for p in parts])
        return sp.coo_matrix((v, (r, c)), shape=(n, n)).tocsr()


def _merge_nodes(points: list[float]) -> np.ndarray:
    pts = np.sort(np.asarray(points, dtype=float))
    keep = np.concatenate([[True], np.diff(pts) > 1e-6])
    return pts[keep]


def _beam(builder: _Builder, name: str, x: np.ndarray, ei: float, m: float, sub: int, pinned: bool) -> Beam:
    last = len(x) - 1
    w = np.array([-1 if pinned and i in (0, last) else builder.dof(xi, sub) for i, xi in enumerate(x)])
    t = np.array([builder.dof(xi, sub + 1) for xi in x])
    for i in range(len(x) - 1):
        ke, me = beam_element(ei, m, x[i + 1] - x[i])
        d = np.array([w[i], t[i], w[i + 1], t[i + 1]])
        builder.add("k", d, ke)
        builder.add("m", d, me)
    return Beam(name, x, w, t)


def _point_on(beam: Beam, x: float) -> tuple[np.ndarray, np.ndarray]:
    """DOFs and shape values of a beam at x (a spring attached there)."""
    idx, n = running_shape(beam.x, beam.w_dof, beam.t_dof, np.ones(len(beam.x), bool), np.array([x]))
    idx, n = idx[0], n[0]
    # A point on a node couples to that node only; drop zero weights to keep the band narrow.
    keep = np.abs(n) > 1e-14
    return np.where(keep, idx, -1), np.where(keep, n, 0.0)


_CACHE: dict[str, StructureModel] = {}
_CACHE_SIZE = 8


def build_structure(case: Case, line_end: float | None = None) -> StructureModel:
    """Assemble the structure of a case. ``line_end`` extends the rail (free-vibration tail).

    The rail end is rounded up to a whole fastener bay, and the assembled structure is
    cached per process (a sweep's points share it): treat the returned model as read-only.
    """
    bay = case.track.fastener.spacing
    line_end = max(case.line_length, line_end or 0.0)
    line_end = bay * np.ceil(line_end / bay - _TOL)
    key = json.dumps([case.track.model_dump(), case.bridge.model_dump(), line_end], sort_keys=True)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    st = _assemble(case, line_end)
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = st
    return st


class _Layout:
    """Where things go along the line: spans, fasteners and slab units [m]."""

    def __init__(self, case: Case, line_end: float) -> None:
        tr, br = case.track, case.bridge
        self.x0 = case.bridge_start
        self.L = br.span_length
        self.spans = br.spans
        self.starts = self.x0 + self.L * np.arange(br.spans)
        fs = tr.fastener.spacing
        self.fasteners = np.arange(0.5 * fs, line_end + _TOL, fs) if tr.type != "none" else np.zeros(0)
        # slab units per span (double layer): (centre, length); pitched when a unit spans two bays
        self.units: list[list[tuple[float, float]]] = [[] for _ in range(br.spans)]
        if tr.type == "double_layer":
            nu = max(1, round(self.L / tr.slab.unit_length))
            lu = self.L / nu
            for k in range(br.spans):
                self.units[k] = [(self.starts[k] + (u + 0.5) * lu, lu) for u in range(nu)]
        self.slab_pitch = tr.type == "double_layer" and self.units[0][0][1] >= 2 * fs - _TOL

    def on_span(self, x: float) -> int:
        """Index of the span whose interior holds x, or −1 (ground, pier)."""
        k = int(np.floor((x - self.x0) / self.L))
        if 0 <= k < self.spans and self.starts[k] + 1e-6 < x < self.starts[k] + self.L - 1e-6:
            return k
        return -1


def _girders(b: _Builder, case: Case, lay: _Layout) -> list[Beam]:
    """One pinned beam per span, with nodes at the supports, midspan, a uniform grid and every
    attachment point (slab bearings, fasteners)."""
    tr, br = case.track, case.bridge
    spans: list[Beam] = []
    for k in range(br.spans):
        start = lay.starts[k]
        pts = list(start + np.linspace(0, lay.L, br.elements_per_span + 1))
        pts.append(start + lay.L / 2)
        for c, lu in lay.units[k]:
            pts += [c - lu / 2, c + lu / 2] if lay.slab_pitch else [c]
        if tr.type == "rail_on_fasteners":
            pts += [x for x in lay.fasteners if lay.on_span(x) == k]
        nodes = _merge_nodes([p for p in pts if start - _TOL <= p <= start + lay.L + _TOL])
        spans.append(
            _beam(b, f"span{k + 1}", nodes, br.bending_stiffness, br.mass_per_length, sub=4, pinned=True)
        )
    return spans


def _span_damping(b: _Builder, spans: list[Beam], z: float) -> list[tuple[float, float]]:
    """Rayleigh damping per span from the first two modes of the span's own FE model: (α, β) each."""
    from scipy.linalg import eigh

    rayleigh: list[tuple[float, float]] = []
    kb = b.matrix("k", len(b.x)).tocsc()
    mb = b.matrix("m", len(b.x)).tocsc()
    for span in spans:
        d = np.array([i for i in np.concatenate([span.w_dof, span.t_dof]) if i >= 0])
        w2 = eigh(kb[d][:, d].toarray(), mb[d][:, d].toarray(), eigvals_only=True, subset_by_index=[0, 1])
        w1, w2_ = np.sqrt(w2)
        alpha, beta = 2 * z * w1 * w2_ / (w1 + w2_), 2 * z / (w1 + w2_)
        rayleigh.append((alpha, beta))
        if z > 0:
            b.add("c", d, alpha * mb[d][:, d].toarray() + beta * kb[d][:, d].toarray())
    return rayleigh


def _slab_units(
    b: _Builder, case: Case, lay: _Layout, spans: list[Beam]
) -> list[tuple[int, int, float, float, int]]:
    """The floating-slab units on their bearings: (heave DOF, pitch DOF or −1, centre, length, span) each."""
    slab = case.track.slab
    out: list[tuple[int, int, float, float, int]] = []
    for k in range(lay.spans):
        for c, lu in lay.units[k]:
            m = slab.mass_per_length * lu
            h = b.dof(c, 2)
            b.add("m", np.array([h]), np.array([[m]]))
            p = -1
            if lay.slab_pitch:
                p = b.dof(c, 3)
                b.add("m", np.array([p]), np.array([[m * lu * lu / 12]]))
            out.append((h, p, c, lu, k))
            bearings = [(c, 1.0)] if not lay.slab_pitch else [(c - lu / 2, 0.5), (c + lu / 2, 0.5)]
            for xb, share in bearings:
                gd, gv = _point_on(spans[k], xb)
                dofs = np.concatenate([[h, p], gd])
                vals = np.concatenate([[1.0, -(xb - c) if p >= 0 else 0.0], -gv])
                b.spring(dofs, vals, share * slab.bearing_stiffness, share * slab.bearing_damping)
    return out


def _rail(
    b: _Builder, case: Case, lay: _Layout, line_end: float, spans: list[Beam], slab_units: list
) -> Beam | None:
    """The rail (both rails as one beam) and its fasteners to the ground, the slab or the girders."""
    tr = case.track
    if tr.type == "none":
        return None
    r, fs = tr.rail, tr.fastener.spacing
    h = fs / tr.elements_per_bay
    nn = int(np.ceil(line_end / h - _TOL)) + 1
    rail = _beam(
        b, "rail", h * np.arange(nn), 2 * r.youngs_modulus * r.second_moment, 2 * r.mass_per_length, 0, False
    )
    kf, cf = 2 * tr.fastener.stiffness, 2 * tr.fastener.damping
    centres = np.array([u[2] for u in slab_units]) if slab_units else np.zeros(0)
    for xf in lay.fasteners:
        rd, rv = _point_on(rail, xf)
        k = lay.on_span(xf)
        if k < 0:
            b.spring(rd, rv, kf, cf)
        elif tr.type == "double_layer":
            hd, pd, c, lu, _ = slab_units[int(np.argmin(np.abs(centres - xf)))]
            if abs(xf - c) > lu / 2 + 1e-6:
                b.spring(rd, rv, kf, cf)
                continue
            dofs = np.concatenate([rd, [hd, pd]])
            vals = np.concatenate([rv, [-1.0, (xf - c) if pd >= 0 else 0.0]])
            b.spring(dofs, vals, kf, cf)
        else:
            gd, gv = _point_on(spans[k], xf)
            b.spring(np.concatenate([rd, gd]), np.concatenate([rv, -gv]), kf, cf)
    return rail


def _along_track(
    b: _Builder,
) -> tuple[Callable[[str], sp.csr_matrix], Callable[[np.ndarray], np.ndarray], np.ndarray]:
    """DOFs ordered along the track (position, then sub-index): the banded numbering.

    Returns ``matrix(which)`` (K, M or C renumbered), ``renum(dofs)`` (−1 stays −1) and the
    DOFs' positions in the new order [m].
    """
    n = len(b.x)
    order = np.lexsort((np.asarray(b.sub), np.round(np.asarray(b.x), 9)))
    new = np.empty(n, dtype=np.int64)
    new[order] = np.arange(n)
    perm = sp.csr_matrix((np.ones(n), (np.arange(n), new)), shape=(n, n))  # old → new

    def matrix(which: str) -> sp.csr_matrix:
        out = (perm.T @ b.matrix(which, n) @ perm).tocsr()
        out.sum_duplicates()
        out.eliminate_zeros()
        return out

    def renum(a: np.ndarray) -> np.ndarray:
        return np.where(a >= 0, new[np.maximum(a, 0)], -1)

    return matrix, renum, np.asarray(b.x)[order]


def _assemble(case: Case, line_end: float) -> StructureModel:
    """The line's FE model: girders, their damping, slab units, rail and fasteners, banded numbering."""
    b = _Builder()
    lay = _Layout(case, line_end)
    spans = _girders(b, case, lay)
    bridge_dofs = len(b.x)
    rayleigh = _span_damping(b, spans, case.bridge.damping_ratio)
    slab_units = _slab_units(b, case, lay, spans)
    rail_beam = _rail(b, case, lay, line_end, spans, slab_units)
    matrix, renum, dof_x = _along_track(b)
    K, M, C = (matrix(w) for w in ("k", "m", "c"))

    if rail_beam is not None:
        rx, rw, rt = rail_beam.x, renum(rail_beam.w_dof), renum(rail_beam.t_dof)
        ok = np.ones(len(rx), bool)
    else:  # wheels on the girders: concatenate spans; the gap between spans is a zero-length element
        rx = np.concatenate([s.x for s in spans])
        rw = np.concatenate([renum(s.w_dof) for s in spans])
        rt = np.concatenate([renum(s.t_dof) for s in spans])
        ok = np.ones(len(rx), bool)
        ok[np.cumsum([len(s.x) for s in spans]) - 1] = False
    mids = [renum(s.w_dof)[int(np.argmin(np.abs(s.x - (s.x[0] + lay.L / 2))))] for s in spans]
    return StructureModel(
        mass=M,
        damping=C,
        stiffness=K,
        dof_x=dof_x,
        running_x=rx,
        running_w=rw,
        running_t=rt,
        running_ok=ok,
        midspan_dof=np.asarray(mids, dtype=np.int64),
        span_starts=lay.starts,
        span_length=lay.L,
        layers={
            "bridge": bridge_dofs,
            "slab": sum(2 if lay.slab_pitch else 1 for _ in slab_units),
            "rail": 0 if rail_beam is None else 2 * len(rail_beam.x),
        },
        rayleigh=rayleigh,
    )
