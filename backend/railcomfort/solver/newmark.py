"""Typed wrapper around the Newmark-β kernel: builds the constant effective matrices, factorises
the structure once (banded LDLᵀ), runs the time loop in the slots of a :class:`Lockstep`
(one slot for ``integrate``, k for ``batch.simulate_many``), returns the raw histories."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from . import kernels
from .cache import cached
from .system import System

CHUNK_STEPS = 256
"""Steps per kernel call of a batch between refills: bounds its output buffers and the latency
of ``SolveControl.cancel`` and ``progress`` for its runs."""


class SolveControl:
    """Progress and cancellation shared with a running solve.

    The kernel writes ``progress`` (0–1) every step and checks the cancel flag every step;
    it releases the GIL, so another thread of the same process can read the progress and
    call :meth:`cancel` while it runs.
    """

    def __init__(self) -> None:
        self._flags = np.zeros(2)

    @property
    def progress(self) -> float:
        return float(self._flags[0])

    def cancel(self) -> None:
        self._flags[1] = 1.0

    @property
    def cancelled(self) -> bool:
        return bool(self._flags[1] != 0.0)

    @property
    def array(self) -> np.ndarray:
        return self._flags


def newmark_coefficients(dt: float, gamma: float, beta: float) -> np.ndarray:
    """Newmark constants a0..a7 (Bathe's notation) for step dt [s]."""
    return np.array(
        [
            1 / (beta * dt * dt),
            gamma / (beta * dt),
            1 / (beta * dt),
            1 / (2 * beta) - 1,
            gamma / beta - 1,
            dt / 2 * (gamma / beta - 2),
            dt * (1 - gamma),
            gamma * dt,
        ]
    )


def lower_band(a: sp.spmatrix) -> tuple[np.ndarray, int]:
    """Banded lower storage ``ab[i, k] = A[i, i-k]`` of a symmetric sparse matrix, and its bandwidth."""
    coo = a.tocoo()
    low = coo.row >= coo.col
    r, c, v = coo.row[low], coo.col[low], coo.data[low]
    bw = int((r - c).max()) if r.size else 0
    ab = np.zeros((a.shape[0], bw + 1))
    np.add.at(ab, (r, r - c), v)
    return ab, bw


def full_band(a: sp.spmatrix, bw: int) -> np.ndarray:
    """Full band storage ``out[i, k] = A[i, i+k-bw]`` (k = 0..2·bw)."""
    coo = a.tocoo()
    out = np.zeros((a.shape[0], 2 * bw + 1))
    np.add.at(out, (coo.row, coo.col - coo.row + bw), coo.data)
    return out


def factorised(st, coef: np.ndarray) -> tuple:
    """Banded LDLᵀ of K̂ = K + a0·M + a1·C and the band forms of M and C, cached on the structure
    (a sweep reuses one structure and one time step for every point)."""
    return cached(st, "factor", (float(coef[0]), float(coef[1])), lambda: _factorise(st, coef))


def _factorise(st, coef: np.ndarray) -> tuple:
    khat = (st.stiffness + coef[0] * st.mass + coef[1] * st.damping).tocsr()
    ab, bw = lower_band(khat)
    L, Lt, D = kernels._band_ldl(ab, bw)
    if not np.all(D > 0):
        from ..errors import SolverError

        raise SolverError("the structure's effective matrix is not positive definite")
    return (L, Lt, D, full_band(st.mass, bw), full_band(st.damping, bw), bw)


@dataclass
class Raw:
    """What the kernel computed."""

    status: int
    steps_done: int
    uv: np.ndarray
    vv: np.ndarray | None  # None: a summary-only run of a batch (``Lockstep.load(..., histories=False)``)
    av: np.ndarray
    contact_force: np.ndarray
    contact_state: np.ndarray
    rail: np.ndarray | None  # as vv
    mid_u: np.ndarray
    mid_a: np.ndarray
    contact_iterations: int
    chatter_steps: int
    max_iterations: int
    column_solves: int
    bandwidth: int
    wall_seconds: float


def operators(system: System) -> kernels.Operators:
    """The structure's shared operators for the system's time step, cached on the structure."""
    st, sim = system.structure, system.case.simulation
    coef = newmark_coefficients(system.dt, sim.newmark_gamma, sim.newmark_beta)
    key = (float(coef[0]), float(coef[1]), float(system.dt))
    return cached(st, "operators", key, lambda: _operators(st, coef, float(system.dt)))


def _operators(st, coef: np.ndarray, dt: float) -> kernels.Operators:
    L, Lt, D, mb, cb, bw = factorised(st, coef)
    n = st.ndof
    # strictly lower non-zeros of L: by column (column j holds L[j+k, j] = Lt[j, k], rows
    # descending, k = bw..1: the order the back substitution takes them) and by row (row i holds
    # L[i, i-k] = L[i, k], columns ascending); indices unsigned, which spares the kernel numba's
    # negative-index handling at every non-zero
    upper = Lt[:, 1:][:, ::-1]  # column j: L[j+bw, j], ..., L[j+1, j]
    keep = upper != 0.0
    rows = np.arange(n)[:, None] + np.arange(bw, 0, -1)[None, :]
    lc_ptr = np.concatenate([[0], np.cumsum(keep.sum(axis=1))]).astype(np.uint64)
    lower = L[:, 1:][:, ::-1]  # row i: L[i, i-bw], ..., L[i, i-1]
    kept = lower != 0.0
    cols = np.arange(n)[:, None] - np.arange(bw, 0, -1)[None, :]
    lr_ptr = np.concatenate([[0], np.cumsum(kept.sum(axis=1))]).astype(np.uint64)
    # the terms of M·x1 + C·x2 by rows in the band form's order (columns ascending, at each the
    # M term, then the C term) without the zero ones, which add exactly nothing there: on the
    # union of the two patterns 71 % of the C entries of the paper example are zero
    union = (abs(sp.csr_matrix(st.mass)) + abs(sp.csr_matrix(st.damping))).tocsr()
    union.sum_duplicates()
    union.eliminate_zeros()
    union.sort_indices()
    urow = np.repeat(np.arange(n), np.diff(union.indptr))
    ucol = union.indices.astype(np.int64)
    pair = np.stack([mb[urow, ucol - urow + bw], cb[urow, ucol - urow + bw]], axis=1)  # (entries, M C)
    some = pair != 0.0
    term_row = np.broadcast_to(urow[:, None], pair.shape)[some]
    return kernels.Operators(
        coef=coef,
        dt=dt,
        bw=int(bw),
        dinv=1.0 / D,
        lt=np.ascontiguousarray(Lt, dtype=float),
        lb=np.ascontiguousarray(L, dtype=float),
        md=np.ascontiguousarray(mb.T, dtype=float),
        cd=np.ascontiguousarray(cb.T, dtype=float),
        lr_ptr=lr_ptr,
        lr_col=cols[kept].astype(np.uint64),
        lr_val=lower[kept].astype(float),
        lc_ptr=lc_ptr,
        lc_row=rows[keep].astype(np.uint64),
        lc_val=upper[keep].astype(float),
        mc_ptr=np.concatenate([[0], np.cumsum(np.bincount(term_row, minlength=n))]).astype(np.uint64),
        mc_col=np.broadcast_to(ucol[:, None], pair.shape)[some].astype(np.uint64),
        mc_c=np.broadcast_to(np.array([0, 1], dtype=np.uint64), pair.shape)[some].astype(np.uint64),
        mc_val=pair[some].astype(float),
        rx=st.running_x.astype(float),
        rw=st.running_w.astype(np.int64),
        rt=st.running_t.astype(np.int64),
        rok=st.running_ok.astype(np.bool_),
        mid=st.midspan_dof.astype(np.int64),
        midx=_mid_rows(n, st.midspan_dof),
    )


_VECTORISED: set[tuple[bool, bool]] = set()
"""The kinds of Lockstep (direct, one slot) whose kernel this process has compiled or loaded
through ``kernels.vectorised``: typing the arguments again costs about 1 ms."""


def _staggered(count: int, rows: int, cols: int) -> tuple[np.ndarray, list[int], list[np.ndarray]]:
    """The block, ``count`` first rows in it and the zero (rows, cols) arrays from them, each
    starting on a 64-byte boundary (a cache line: no vector load across two lines when cols is a
    multiple of 8) and about 1.3 kB further into a 4 kB page than the one before. Separate large arrays start wherever the
    allocator puts them, often 16 bytes into a page, with row i of each at the same low address
    bits: the solve of a batch of 32 then took 1.6 to 2.4 µs per run-step from one process to
    the next, and mostly 1.5 to 1.7 µs laid out like this."""
    pad = -(-1344 // (8 * cols))  # rows between two arrays
    size = count * (rows + pad) * cols
    raw = np.zeros(size + 8)
    start = (-raw.ctypes.data % 64) // 8
    block = raw[start : start + size].reshape(count * (rows + pad), cols)
    starts = [j * (rows + pad) for j in range(count)]
    return block, starts, [block[a : a + rows] for a in starts]


def _mid_rows(n: int, mid: np.ndarray) -> np.ndarray:
    """(n,) the index among the midspan DOFs of each DOF (its first, if repeated), −1 for others."""
    midx = -np.ones(n, dtype=np.int64)
    for m, d in reversed(list(enumerate(np.asarray(mid, dtype=np.int64)))):
        midx[d] = m
    return midx


def batch_key(system: System) -> tuple:
    """Runs with equal keys can share a lockstep batch.

    They must have the same structure object (``build_structure`` returns one object per
    track, bridge and rail length: same matrices, running surface and midspan DOFs), the same
    time step and Newmark γ, β (same factorisation and constants), the same vehicle DOF count
    and contact layout (which contact points are springs and on which wheel DOF), the same
    contact law (linear or Hertz) and the same ``max_contact_iterations``. Everything else may
    differ run by run: speed and number of steps, irregularity, vehicle and contact parameters,
    start state.
    """
    sim = system.case.simulation
    ve = system.vehicle
    return (
        id(system.structure),
        float(system.dt),
        float(sim.newmark_gamma),
        float(sim.newmark_beta),
        int(ve.ndof),
        tuple(int(d) for d in ve.contact_dof),
        bool(system.hertz),
        int(sim.max_contact_iterations),
    )


@dataclass
class _Run:
    """A run in a slot: its system, its full-length histories (those it keeps) and its costs."""

    index: int
    system: System
    control: SolveControl | None
    uv: np.ndarray
    vv: np.ndarray | None
    av: np.ndarray
    p: np.ndarray
    state: np.ndarray
    rail: np.ndarray | None
    mid_u: np.ndarray
    mid_a: np.ndarray
    kernel_seconds: float = 0.0
    kept: tuple[str, ...] = ()
    """The records copied out of the kernel's buffers after each call."""


RECORDS = ("uv", "vv", "av", "p", "state", "rail", "mid_u", "mid_a")
"""The kernel's records of a run (``kernels.Outputs``), each a full-length history of the run."""

SUMMARY_RECORDS = ("uv", "av", "p", "state", "mid_u", "mid_a")
"""The records a run's summary reads (``result.build_result(..., histories=False)``): not the
velocities nor the rail's displacement under the wheels."""


class Lockstep:
    """k slots advancing in lockstep on one structure (the typed wrapper of ``kernels._advance``).

    Parameters
    ----------
    template : System
        Any system of the batch: fixes the structure, time step and contact layout.
    slots : int
        Number of runs advanced together, k.
    chunk : int
        Steps per kernel call: output buffers hold ``chunk + 1`` rows per slot.
    direct : bool
        One slot, one run, one call: the kernel writes straight into the run's histories,
        reads its irregularity in place and its ``SolveControl`` flags every step (``integrate``).
    """

    def __init__(self, template: System, slots: int, chunk: int = CHUNK_STEPS, direct: bool = False) -> None:
        if direct and slots != 1:
            raise ValueError("a direct Lockstep has one slot")
        self.direct = direct
        ve, st = template.vehicle, template.structure
        self.key = batch_key(template)
        self.ops = operators(template)
        sim = template.case.simulation
        self.bandwidth = factorised(
            st, newmark_coefficients(template.dt, sim.newmark_gamma, sim.newmark_beta)
        )[-1]
        self.k, self.chunk = slots, chunk
        n, nv, nc, nmid = st.ndof, ve.ndof, ve.ncontact, len(st.midspan_dof)
        cdof = ve.contact_dof.astype(np.int64)
        spring = np.flatnonzero(cdof >= 0).astype(np.int64)
        ns, k = len(spring), slots
        self.veh = kernels.Vehicles(
            kvinv=np.zeros((k, nv, nv)), mass=np.zeros((k, nv, nv)), damping=np.zeros((k, nv, nv)),
            gravity=np.zeros((k, nv)),
        )  # fmt: skip
        self.con = kernels.Contacts(
            dof=cdof, spring=spring, x0=np.zeros((k, nc)), speed=np.zeros(k), force=np.zeros((k, nc)),
            stiffness=np.ones((k, nc)), damping=np.zeros((k, nc)), hertz_g=np.ones(k),
            hertz=bool(template.hertz), max_iter=int(template.case.simulation.max_contact_iterations),
        )  # fmt: skip
        self.ctl = kernels.Control(
            nsteps=np.ones(k, dtype=np.int64), step=np.zeros(k, dtype=np.int64), live=np.zeros(k, dtype=np.bool_),
            flags=np.zeros((k, 2)), stats=np.zeros((k, 8), dtype=np.int64), row0=np.zeros(k, dtype=np.int64),
        )  # fmt: skip
        bw = self.ops.bw
        ns4 = -(-ns // 4) * 4  # the correct stage takes the contacts four at a time (zero-padded)
        kc = 1 if k == 1 else -(-k // 8) * 8  # the batch loops take blocks of 8, 16 or 32 columns
        z = lambda: np.zeros((n, kc))  # noqa: E731
        xs, (_, x2_row, _), (x1p, x2p, fp) = _staggered(3, n + 2 * bw, kc)  # x1p starts at row 0
        self.st = kernels.State(
            x1p=x1p, x2p=x2p, fp=fp, x1=x1p[bw : bw + n], x2=x2p[bw : bw + n], f=fp[bw : bw + n], xs=xs,
            xrow=self.ops.mc_col + np.uint64(bw) + self.ops.mc_c * np.uint64(x2_row),
            g=z(), gl=np.zeros(n, dtype=np.int8), amid=np.zeros((nmid, kc)),
            uv=np.zeros((k, nv)), vv=np.zeros((k, nv)), av=np.zeros((k, nv)), bv=np.zeros((k, nv)),
            p=np.zeros((k, ns)), pt=np.zeros((ns4, kc)), active=np.zeros((k, ns), dtype=np.bool_), dl=np.zeros((k, ns)),
            dld=np.zeros((k, ns)), dldd=np.zeros((k, ns)), delta=np.zeros((k, ns)),
            idx=np.zeros((k, nc, 4), dtype=np.int64), shp=np.zeros((k, nc, 4)),
            slots=np.zeros((k, nc, 4), dtype=np.int64), elem=-np.ones((k, nc), dtype=np.int64),
            comb=np.zeros((k, ns4, n)), seg=np.zeros(k + 1, dtype=np.int64),
        )  # fmt: skip
        # a run uses about 256 columns (its wheels' DOFs over the vehicle's length); runs at the
        # same positions share them
        nslots = max(256, 16 * nc) * k
        self.cache = kernels.Columns(
            cols=np.zeros((nslots, n)), slot_of=-np.ones(n, dtype=np.int64), dof_of=-np.ones(nslots, dtype=np.int64),
            stamp=-np.ones(nslots, dtype=np.int64), clock=np.zeros(2, dtype=np.int64), pad=np.zeros(n + 2 * bw),
        )  # fmt: skip
        rows = 1 if direct else chunk + 1
        self.out = kernels.Outputs(
            uv=np.zeros((k, rows, nv)), vv=np.zeros((k, rows, nv)), av=np.zeros((k, rows, nv)),
            p=np.zeros((k, rows, nc)), state=np.zeros((k, rows, nc), dtype=np.int8), rail=np.zeros((k, rows, nc)),
            mid_u=np.zeros((k, rows, nmid)), mid_a=np.zeros((k, rows, nmid)),
        )  # fmt: skip
        self.rr = np.zeros((k, rows, nc))
        self.scratch = kernels.Scratch(
            W=np.zeros((ns, ns)), S=np.zeros((ns, ns)), A=np.zeros((ns, ns)), d0=np.zeros(ns), ke=np.zeros(ns), q=np.zeros(ns),
            rhs=np.zeros(ns), hp=np.zeros(ns), sel=np.zeros(ns, dtype=np.int64), y1=np.zeros(nv), y2=np.zeros(nv),
            fv=np.zeros(nv),
        )  # fmt: skip
        self.runs: list[_Run | None] = [None] * k

    def load(
        self,
        slot: int,
        index: int,
        system: System,
        control: SolveControl | None = None,
        histories: bool = True,
    ) -> None:
        """Put a run into a free slot, at its start state; ``histories=False``: keep only the
        records its summary reads (:data:`SUMMARY_RECORDS`), the others stay None in its Raw."""
        if batch_key(system) != self.key:
            raise ValueError("the system does not fit this batch (batch_key differs)")
        ve, st = system.vehicle, system.structure
        coef = self.ops.coef
        nv, nc, n1 = ve.ndof, ve.ncontact, system.nsteps + 1
        kvhat = ve.stiffness + coef[0] * ve.mass + coef[1] * ve.damping
        self.veh.kvinv[slot] = np.linalg.inv(kvhat) if nv else 0.0
        self.veh.mass[slot] = ve.mass
        self.veh.damping[slot] = ve.damping
        self.veh.gravity[slot] = ve.gravity
        self.con.x0[slot] = system.contact_x0
        self.con.speed[slot] = system.speed
        self.con.force[slot] = ve.contact_force
        self.con.stiffness[slot] = ve.contact_stiffness
        self.con.damping[slot] = ve.contact_damping
        self.con.hertz_g[slot] = system.hertz_g
        self.ctl.nsteps[slot] = system.nsteps
        self.ctl.row0[slot] = 0
        vv0 = np.zeros(nv) if system.vv0 is None else np.asarray(system.vv0, float)
        av0 = np.zeros(nv) if system.av0 is None else np.asarray(system.av0, float)
        uv0 = np.asarray(system.uv0, float)
        rail0 = np.zeros(nc)
        kernels._load(
            self.ops, self.con, self.st, self.ctl, np.asarray(system.us0, float), uv0, vv0, av0,
            np.asarray(system.p0, float), np.ascontiguousarray(system.irregularity[0], dtype=float), slot, rail0,
        )  # fmt: skip
        nmid = len(st.midspan_dof)
        kept = RECORDS if histories or self.direct else SUMMARY_RECORDS
        # every row up to the steps done is written (row 0 here, the others by the kernel or
        # copied from its buffers); the rows past them, of a run that failed, are never read
        shapes = {"uv": (nv, float), "vv": (nv, float), "av": (nv, float), "p": (nc, float), "state": (nc, np.int8),
                  "rail": (nc, float), "mid_u": (nmid, float), "mid_a": (nmid, float)}  # fmt: skip
        arrays = {
            name: np.empty((n1, width), dtype=dtype) if name in kept else None
            for name, (width, dtype) in shapes.items()
        }
        run = _Run(index=index, system=system, control=control, kept=kept, **arrays)
        first = {"uv": uv0, "vv": vv0, "av": av0, "p": system.p0, "state": 1, "rail": rail0,
                 "mid_u": system.us0[st.midspan_dof], "mid_a": 0.0}  # fmt: skip
        for name in kept:
            arrays[name][0] = first[name]
        self.runs[slot] = run
        if self.direct:
            self.out = kernels.Outputs(
                uv=run.uv[None], vv=run.vv[None], av=run.av[None], p=run.p[None], state=run.state[None],
                rail=run.rail[None], mid_u=run.mid_u[None], mid_a=run.mid_a[None],
            )  # fmt: skip
            self.rr = np.ascontiguousarray(system.irregularity, dtype=float)[None]
            flags = (control or SolveControl()).array.reshape(1, 2)
            flags[0, 0] = 0.0
            self.ctl = self.ctl._replace(flags=flags)

    def free_slots(self) -> list[int]:
        return [s for s in range(self.k) if self.runs[s] is None]

    @property
    def busy(self) -> bool:
        return any(r is not None for r in self.runs)

    def advance(self) -> list[tuple[_Run, Raw]]:
        """Run one kernel call (up to ``chunk`` steps, until some run ends); return the ended runs."""
        ctl, rows = self.ctl, self.chunk + 1
        live = [s for s in range(self.k) if self.runs[s] is not None]
        if self.direct:
            return self._advance_direct()
        for s in live:
            run = self.runs[s]
            ctl.row0[s] = ctl.step[s]
            a = int(ctl.step[s])
            b = min(a + rows, run.system.nsteps + 1)
            self.rr[s, : b - a] = run.system.irregularity[a:b]
            if run.control is not None:
                ctl.flags[s, 1] = run.control.array[1]
        t0 = time.perf_counter()
        self._kernel()
        share = (time.perf_counter() - t0) / max(len(live), 1)
        ended = []
        for s in live:
            run = self.runs[s]
            run.kernel_seconds += share
            a, b = int(ctl.row0[s]), int(ctl.step[s])
            m = b - a
            if m > 0:
                for name in run.kept:
                    getattr(run, name)[a + 1 : b + 1] = getattr(self.out, name)[s, 1 : m + 1]
            if run.control is not None:
                run.control.array[0] = ctl.flags[s, 0]
            if not ctl.live[s]:
                ended.append((run, self._raw(s, run)))
                self.runs[s] = None
                kernels._clear(self.st, s)
        return ended

    def _advance_direct(self) -> list[tuple[_Run, Raw]]:
        run = self.runs[0]
        t0 = time.perf_counter()
        self._kernel()
        run.kernel_seconds = time.perf_counter() - t0
        self.runs[0] = None
        return [(run, self._raw(0, run))]

    def _kernel(self) -> None:
        """One call of ``kernels._advance`` on this batch (compiled with the vectoriser at the
        first call, see ``kernels.vectorised``)."""
        args = (
            self.ops,
            self.veh,
            self.con,
            self.rr,
            self.ctl,
            self.st,
            self.cache,
            self.out,
            self.scratch,
            self.chunk,
        )
        kind = (self.direct, self.k == 1)  # the argument types follow from these
        if kind not in _VECTORISED:
            kernels.vectorised(kernels._advance, *args)
            _VECTORISED.add(kind)
        kernels._advance(*args)

    def _raw(self, s: int, run: _Run) -> Raw:
        stats = self.ctl.stats[s]
        return Raw(
            status=int(stats[kernels.ST_STATUS]), steps_done=int(stats[kernels.ST_DONE]),
            uv=run.uv, vv=run.vv, av=run.av, contact_force=run.p, contact_state=run.state, rail=run.rail,
            mid_u=run.mid_u, mid_a=run.mid_a, contact_iterations=int(stats[kernels.ST_ITERS]),
            chatter_steps=int(stats[kernels.ST_CHATTER]), max_iterations=int(stats[kernels.ST_MAXIT]),
            column_solves=int(stats[kernels.ST_COLSOLVES]), bandwidth=self.bandwidth,
            wall_seconds=run.kernel_seconds,
        )  # fmt: skip


def integrate(system: System, control: SolveControl | None = None) -> Raw:
    """Run the time loop of a built system: one slot of the lockstep kernel, writing straight into
    the run's histories; ``control`` is read and written by the kernel every step."""
    t0 = time.perf_counter()
    batch = Lockstep(system, 1, chunk=system.nsteps, direct=True)
    batch.load(0, 0, system, control or SolveControl())
    ((_, raw),) = batch.advance()
    raw.wall_seconds = time.perf_counter() - t0
    return raw
