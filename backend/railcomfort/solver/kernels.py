"""Numba kernels: small private functions on plain arrays and named containers of arrays. The
typed wrapper is ``newmark.py``.

One time loop, ``_advance``, serves a single run and a batch: k runs on one structure advance
in lockstep, one column per run. In a batch the structure's operators (mass and damping
products, the LDLᵀ substitutions, over their non-zeros) act on (n, k) blocks whose rows hold one
DOF of every run, so the innermost loops run across the runs and vectorise, and the
factorisation is shared; one run takes dense band forms whose loops vectorise along the
structure, with the same operations in the same order, so a run gives the same bits alone or in
a batch. The response to the contact loads comes from combined columns K̂⁻¹·N_i, shared by the
slots whose wheels stand at the same places (no second substitution). Everything that differs
between runs (vehicle, wheel positions and irregularity, the contact state and its condensation,
control flags, counters) lives in per-slot rows.

Symbols map to docs/model.md §6: ``a0..a7`` are the Newmark constants, ``x1/x2`` the
structure's Newmark combinations of displacement, velocity and acceleration (which stand for
its velocity and acceleration), ``uv/vv/av`` the vehicle's displacement, velocity and
acceleration, ``W`` the contact flexibility (vehicle + structure), ``d0`` the contact
compression with every contact force zero, ``p`` the contact forces (+ pressing), ``f`` first
f̂, then A = K̂⁻¹·f̂ and then the structure's displacement u, ``g`` the moving-force loads,
``bv`` first B = K̂_v⁻¹·f̂_v and then u_v. ``r`` indexes the slots (runs), ``a`` the spring contacts of
a run, ``i`` a contact point, ``b`` one of its four shape-function entries.

Set ``NUMBA_DISABLE_JIT=1`` to run all of this as plain Python (debugging, coverage).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import config, literally, njit, typeof, types
from numba.core import cgutils
from numba.core.compiler_lock import global_compiler_lock
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

# Contraction (fused multiply-add) only: the loops across runs and along the band vectorise
# without reassociation, and without it the band path (k = 1) rounds exactly as the batch path
# does, so a run gives the same bits alone or in a batch. No finite-math flags: the NaN/inf checks stay meaningful.
_FAST = {"contract"}

# The vehicle's small dense products may also reassociate (they vectorise): they are computed per
# run by the same compiled function whether the run is alone or in a batch, so this costs no
# bit of agreement between the two.
_FAST_VEHICLE = {"reassoc", "contract", "nsz", "arcp"}

# The time loop's functions allocate nothing and every array they get outlives the call, so they
# skip numba's reference counting: counting the references of every array of the containers at
# every call cost about 10 ns per array, some 3 µs per step for a single run.
_KERNEL = {"cache": True, "nogil": True, "_nrt": False}

# The small per-run helpers without fastmath flags, called from functions without them, are
# inlined into their callers (numba's IR inlining, so they take the caller's flags, which are the
# same): a call passes every array argument as its fields on the stack, which for the calls of
# every run at every step came to about 7 % of a batch's kernel time in a profile.
_KERNEL_INLINE = {**_KERNEL, "inline": "always"}

if config.DISABLE_JIT:

    def _lanes(n):
        """Scratch for n runs' values of one row (plain Python: an array)."""
        return np.zeros(n)

else:

    @intrinsic
    def _lanes(typingctx, n):
        """Scratch for n runs' values of one row: a 1-D float64 array of compile-time length n on
        the stack of the calling kernel. Being local, it overlaps no other array, and its
        fixed-length loops keep it in vector registers."""
        if not isinstance(n, types.IntegerLiteral):
            return None
        size = n.literal_value
        aryty = types.Array(types.float64, 1, "C")

        def codegen(context, builder, sig, args):
            intp = lambda v: context.get_constant(types.intp, v)  # noqa: E731
            data = cgutils.alloca_once(builder, context.get_value_type(types.float64), size=size)
            ary = make_array(aryty)(context, builder)
            populate_array(
                ary, data=data, shape=[intp(size)], strides=[intp(8)], itemsize=intp(8), meminfo=None
            )
            return ary._getvalue()

        return aryty(n), codegen


def vectorised(kernel, *args):
    """``kernel`` compiled (or loaded from numba's cache) for these arguments with LLVM's SLP
    vectoriser on, which numba leaves off by default: it turns the fixed-length loops of the
    ``_lanes`` scratch into vector code (the solve and correct stages of a batch take about half
    the time). Only this compilation is affected: the setting is restored at once, under numba's
    compiler lock, so no other compilation runs meanwhile. SLP only packs the same operations in
    the same order into vector lanes (no reassociation is allowed here), so the bits do not change,
    which the batch tests check against a run alone."""
    if config.DISABLE_JIT:
        return kernel
    sig = tuple(typeof(a) for a in args)
    if sig not in kernel.overloads:
        with global_compiler_lock:
            before = config.SLP_VECTORIZE
            config.SLP_VECTORIZE = 1
            try:
                kernel.compile(sig)
            finally:
                config.SLP_VECTORIZE = before
    return kernel


if config.DISABLE_JIT:

    def _fma(a, b, c):
        """a·b + c (plain Python: rounded twice, as this path rounds every product the compiled
        kernel fuses; the two agree to 1e-9, the kernels' contract)."""
        return a * b + c

else:

    @intrinsic
    def _fma(typingctx, a, b, c):
        """a·b + c rounded once (LLVM's fma: one instruction where the processor has it)."""
        if not all(isinstance(t, types.Float) for t in (a, b, c)):
            return None

        def codegen(context, builder, sig, args):
            double = context.get_value_type(types.float64)
            fn = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(double, [double] * 3), "llvm.fma.f64"
            )
            return builder.call(
                fn, [context.cast(builder, v, t, types.float64) for v, t in zip(args, sig.args)]
            )

        return types.float64(a, b, c), codegen


# stats slots, per run
ST_ITERS, ST_CHATTER, ST_MAXIT, ST_STATUS, ST_DONE, ST_COLSOLVES = 0, 1, 2, 3, 4, 5
STATUS_RUNNING, STATUS_OK, STATUS_CANCELLED, STATUS_NONFINITE = -1, 0, 1, 2


@njit(cache=True, nogil=True)
def _band_ldl(ab, bw):
    """LDLᵀ of a symmetric banded matrix. ``ab[i, k] = A[i, i-k]`` (k = 0..bw), overwritten by L.

    Returns (L, Lt, D) with ``Lt[i, k] = L[i+k, i]`` for a cache-friendly back substitution.
    """
    n = ab.shape[0]
    L = ab.copy()
    D = np.zeros(n)
    for j in range(n):
        s = L[j, 0]
        for k in range(max(0, j - bw), j):
            ljk = L[j, j - k]
            s -= ljk * ljk * D[k]
        D[j] = s
        L[j, 0] = 1.0
        for i in range(j + 1, min(n, j + bw + 1)):
            s = L[i, i - j]
            for k in range(max(0, i - bw), j):
                s -= L[i, i - k] * L[j, j - k] * D[k]
            L[i, i - j] = s / D[j]
    Lt = np.zeros_like(L)
    for i in range(n):
        for k in range(bw + 1):
            if i + k < n:
                Lt[i, k] = L[i + k, k]
    return L, Lt, D


@njit(**_KERNEL)
def _gauss(A, b, m):
    """Solve the leading m×m block A x = b in place (b ← x), partial pivoting. Returns False if singular."""
    for k in range(m):
        piv = k
        big = abs(A[k, k])
        for i in range(k + 1, m):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                piv = i
        if big == 0.0:
            return False
        if piv != k:
            for j in range(m):
                t = A[k, j]
                A[k, j] = A[piv, j]
                A[piv, j] = t
            t = b[k]
            b[k] = b[piv]
            b[piv] = t
        for i in range(k + 1, m):
            f = A[i, k] / A[k, k]
            if f != 0.0:
                for j in range(k, m):
                    A[i, j] -= f * A[k, j]
                b[i] -= f * b[k]
    for k in range(m - 1, -1, -1):
        s = b[k]
        for j in range(k + 1, m):
            s -= A[k, j] * b[j]
        b[k] = s / A[k, k]
    return True


@njit(**_KERNEL)
def _contact_linear(W, d0, ke, q, active, p, max_iter, A, rhs, sel):
    """Unilateral affine contact p_i = max(0, ke_i·δ_i + q_i), δ = d0 − W·p, by active-set iteration.

    Returns (iterations, converged).
    """
    ns = d0.shape[0]
    for it in range(1, max_iter + 1):
        m = 0
        for i in range(ns):
            if active[i]:
                sel[m] = i
                m += 1
        for a in range(m):
            i = sel[a]
            for c in range(m):
                A[a, c] = W[i, sel[c]]
            A[a, a] += 1.0 / ke[i]
            rhs[a] = d0[i] + q[i] / ke[i]
        for i in range(ns):
            p[i] = 0.0
        if m > 0:
            _gauss(A, rhs, m)
            for a in range(m):
                p[sel[a]] = rhs[a]
        changed = False
        for i in range(ns):
            if active[i]:
                if p[i] < 0.0:
                    active[i] = False
                    changed = True
            else:
                d = d0[i]
                for j in range(ns):
                    d -= W[i, j] * p[j]
                if ke[i] * d + q[i] > 0.0:
                    active[i] = True
                    changed = True
        if not changed:
            return it, True
    for i in range(ns):
        p[i] = max(p[i], 0.0)
    return max_iter, False


@njit(**_KERNEL)
def _contact_hertz(W, d0, G, delta, p, max_iter, J, rhs, hp):
    """Hertz contact p = 2·(δ/G)^1.5 (δ > 0), δ = d0 − W·p, by Newton on δ (``hp`` scratch for
    dp/dδ). Returns (iterations, converged)."""
    ns = d0.shape[0]
    for it in range(1, max_iter + 1):
        for i in range(ns):
            if delta[i] > 0.0:
                r = np.sqrt(delta[i] / G)
                p[i] = 2.0 * r * r * r
                hp[i] = 3.0 / G * r
            else:
                p[i] = 0.0
                hp[i] = 0.0
        worst = 0.0
        for i in range(ns):
            f = delta[i] - d0[i]
            for j in range(ns):
                f += W[i, j] * p[j]
                J[i, j] = W[i, j] * hp[j]
            J[i, i] += 1.0
            rhs[i] = -f
        _gauss(J, rhs, ns)
        for i in range(ns):
            delta[i] += rhs[i]
            step = abs(rhs[i])
            worst = max(worst, step)
        if worst < 1e-13:
            for i in range(ns):
                if delta[i] > 0.0:
                    r = np.sqrt(delta[i] / G)
                    p[i] = 2.0 * r * r * r
                else:
                    p[i] = 0.0
            return it, True
    return max_iter, False


class Operators(NamedTuple):
    """The structure's constant operators, shared by every run of a batch.

    ``coef`` are the Newmark constants a0..a7, ``dt`` the step [s]. The factor of
    K̂ = K + a0·M + a1·C is ``L·diag(D)·Lᵀ`` with half-bandwidth ``bw``, ``dinv`` = 1/D. Two forms
    of each operator: dense bands for one run (``lt[i, k] = L[i+k, i]``, ``lb[i, k] = L[i, i-k]``,
    ``md[k, i] = M[i, i+k-bw]``, ``cd`` the same for C; fixed-length loops that vectorise along
    the band) and the non-zeros for a batch (``lr_*``: L by rows, columns ascending, ``lc_*``: L
    by columns, rows descending, ``mc_*``: the non-zero terms of M·x1 + C·x2 by rows, in the band
    form's order: columns ascending and at each column M's term, then C's; ``mc_col`` the column,
    ``mc_c`` 1 for C's term, ``mc_val`` the coefficient; their pointers and indices unsigned;
    loops across the runs, no zero work). Both apply the non-zeros in the same order (a zero of
    the band adds nothing), so a run gives the same bits alone or in a batch. ``rx, rw, rt, rok``
    describe the running surface (node positions [m], deflection and rotation DOFs,
    element-on-structure flags), ``mid`` the midspan DOFs and ``midx`` (n,) the row of
    ``State.amid`` that holds DOF i's acceleration (−1: none).
    """

    coef: np.ndarray
    dt: float
    bw: int
    dinv: np.ndarray
    lt: np.ndarray
    lb: np.ndarray
    md: np.ndarray
    cd: np.ndarray
    lr_ptr: np.ndarray
    lr_col: np.ndarray
    lr_val: np.ndarray
    lc_ptr: np.ndarray
    lc_row: np.ndarray
    lc_val: np.ndarray
    mc_ptr: np.ndarray
    mc_col: np.ndarray
    mc_c: np.ndarray
    mc_val: np.ndarray
    rx: np.ndarray
    rw: np.ndarray
    rt: np.ndarray
    rok: np.ndarray
    mid: np.ndarray
    midx: np.ndarray


class Vehicles(NamedTuple):
    """Per slot: ``kvinv`` = K̂_v⁻¹, mass, damping (k, nv, nv) and gravity load (k, nv) [SI]."""

    kvinv: np.ndarray
    mass: np.ndarray
    damping: np.ndarray
    gravity: np.ndarray


class Contacts(NamedTuple):
    """Contact layout (shared) and geometry and law (per slot).

    ``dof`` (nc,) wheel DOF of each contact point (−1: moving force), ``spring`` (ns,) the
    indices of the spring contacts; per slot: ``x0`` (k, nc) positions at t = 0 [m], ``speed``
    (k,) [m/s], ``force`` (k, nc) moving-force loads [N], ``stiffness``/``damping`` (k, nc)
    linear law [N/m, N·s/m], ``hertz_g`` (k,) Hertz constant [m/N^(2/3)]; ``hertz`` selects
    the law, ``max_iter`` bounds the contact iterations per step.
    """

    dof: np.ndarray
    spring: np.ndarray
    x0: np.ndarray
    speed: np.ndarray
    force: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    hertz_g: np.ndarray
    hertz: bool
    max_iter: int


class Control(NamedTuple):
    """Per slot: ``nsteps`` and ``step`` (steps done), ``live`` (holds an unfinished run),
    ``flags`` (k, 2) progress (0–1) and cancel, ``stats`` (k, 8) counters and status (ST_*),
    ``row0`` the run step that output row 0 and irregularity row 0 hold."""

    nsteps: np.ndarray
    step: np.ndarray
    live: np.ndarray
    flags: np.ndarray
    stats: np.ndarray
    row0: np.ndarray


class State(NamedTuple):
    """The evolving state. Structure (n, kc), one column per slot, kc = k for one slot and k rounded
    up to a multiple of 8 for a batch (the loops across the runs take blocks of 8, 16 or 32
    columns; the columns beyond the slots stay zero): the Newmark combinations ``x1 = a0·u + a2·v + a3·a``,
    ``x2 = a1·u + a4·v + a5·a`` of the last step, which are all of its velocity and acceleration
    the next step needs (a_{n+1} = a0·u_{n+1} − x1, v_{n+1} = a1·u_{n+1} − x2); ``f`` first f̂, then
    A = K̂⁻¹·f̂ and at the end of the step u. ``x1, x2, f`` are the interiors of ``x1p, x2p, fp``
    (n + 2·bw, kc), padded by bw zero rows at both ends for the fixed-length band loops of one run;
    ``xs`` is the block that holds the three, and ``xrow`` the row of ``xs`` each term of
    ``Operators.mc_*`` multiplies (x1's or x2's row of its column), so that the solve takes a term
    of M or of C alike.
    ``g`` (n, kc) the moving-force loads of the step, ``gl`` (n,) flags the rows that hold some
    (both cleared as the solve takes them); ``amid`` (nmid, kc) the midspan accelerations. Vehicle (k, nv):
    ``uv, vv, av``, ``bv`` = B = K̂_v⁻¹·f̂_v. Contacts (k, ns): forces ``p`` (and ``pt`` (ns, kc),
    the same by contact, zero for empty slots), ``active`` set (linear law), compression ``dl`` and
    its rates ``dld, dldd`` (dashpot), Newton iterate ``delta`` (Hertz); wheel shape functions
    ``idx, shp`` and column slots ``slots`` (k, nc, 4), the element under each wheel ``elem``
    (k, nc). ``comb`` (k, ns, n) holds the combined columns K̂⁻¹·N_i of each group of slots whose
    wheels stand at the same places, slots ``seg[g]`` to ``seg[g+1]`` in group g."""

    x1p: np.ndarray
    x2p: np.ndarray
    fp: np.ndarray
    x1: np.ndarray
    x2: np.ndarray
    f: np.ndarray
    xs: np.ndarray
    xrow: np.ndarray
    g: np.ndarray
    gl: np.ndarray
    amid: np.ndarray
    uv: np.ndarray
    vv: np.ndarray
    av: np.ndarray
    bv: np.ndarray
    p: np.ndarray
    pt: np.ndarray
    active: np.ndarray
    dl: np.ndarray
    dld: np.ndarray
    dldd: np.ndarray
    delta: np.ndarray
    idx: np.ndarray
    shp: np.ndarray
    slots: np.ndarray
    elem: np.ndarray
    comb: np.ndarray
    seg: np.ndarray


class Columns(NamedTuple):
    """Cache of columns K̂⁻¹·e_d shared by the slots (runs at the same positions share them):
    ``cols`` (nslots, n), ``slot_of`` (n,) slot of DOF d or −1, ``dof_of`` (nslots,),
    ``stamp`` (nslots,) the lockstep tick that last used a slot, ``clock`` [ring position, tick],
    ``pad`` (n + 2·bw,) scratch for the band solve of a new column."""

    cols: np.ndarray
    slot_of: np.ndarray
    dof_of: np.ndarray
    stamp: np.ndarray
    clock: np.ndarray
    pad: np.ndarray


class Outputs(NamedTuple):
    """Recorded histories per slot, row j holding run step ``row0 + j``: vehicle ``uv, vv, av``
    (k, rows, nv), contact ``p, state, rail`` (k, rows, nc), midspan ``mid_u, mid_a``
    (k, rows, nmid)."""

    uv: np.ndarray
    vv: np.ndarray
    av: np.ndarray
    p: np.ndarray
    state: np.ndarray
    rail: np.ndarray
    mid_u: np.ndarray
    mid_a: np.ndarray


# The structure's operators. Every entry of a result is accumulated in one fixed order, the same
# in the band form (one run) and the sparse form (a batch): f̂_i = loads_i + Σ_j (M_ij·x1_j +
# C_ij·x2_j) for j ascending; the forward substitution subtracts L_im·z_m for m ascending, the
# back substitution starts from z_i·D_i⁻¹ and subtracts L_ji·u_j for j descending.


@njit(**_KERNEL)
def _loads_band(g, gl, f):
    """f ← the step's loads g for one run (1-D), which are cleared with their row flags."""
    for i in range(f.shape[0]):
        f[i] = g[i]
        g[i] = 0.0
        gl[i] = 0


@njit(**_KERNEL, fastmath=_FAST)
def _mass_damping_band(ops, x1p, x2p, f):
    """f += M·x1 + C·x2 for one run (x1p, x2p padded by bw zeros at both ends, 1-D): by diagonals
    of the band, each a contiguous multiply–add along the structure that vectorises without
    reassociation."""
    md, cd = ops.md, ops.cd
    n = md.shape[1]
    for k in range(md.shape[0]):
        mk, ck = md[k], cd[k]
        for i in range(n):
            t = f[i] + mk[i] * x1p[i + k]
            f[i] = t + ck[i] * x2p[i + k]


@njit(**_KERNEL, fastmath=_FAST)
def _solve_band(ops, yp, start):
    """yp ← K̂⁻¹·yp for one vector (1-D, padded by bw zeros at both ends) whose entries before
    ``start`` are zero: column-oriented (axpy) substitutions of fixed length bw, the D⁻¹ scaling
    folded into the forward pass."""
    bw, lt, lb, dinv = ops.bw, ops.lt, ops.lb, ops.dinv
    n = lt.shape[0]
    for i in range(start, n):
        yi = yp[bw + i]
        for k in range(1, bw + 1):
            yp[bw + i + k] -= lt[i, k] * yi
        yp[bw + i] = yi * dinv[i]
    for i in range(n - 1, -1, -1):
        yi = yp[bw + i]
        for k in range(1, bw + 1):
            yp[bw + i - k] -= lb[i, k] * yi


@njit(**_KERNEL)
def _block_width(r0, k, cap):
    """How many columns the block of runs from r0 takes: 32 while more than 16 of the first k
    slots are left, 16 while more than 8 are, else 8; within the cap columns of the state (a
    multiple of 8). Blocks of 16 for 32 runs (which would keep a block's x1, x2 and f in a core's
    level-2 cache through a step) measured 15–25 % slower per run-step, blocks of 48 for 48 runs
    about 15 % slower than 32 for 32."""
    if k - r0 > 16 and r0 + 32 <= cap:
        return 32
    if k - r0 > 8 and r0 + 16 <= cap:
        return 16
    return 8


@njit(**_KERNEL)
def _solve_block(ops, st, r0, lanes):
    """``_solve_lanes`` for the block of ``lanes`` (32, 16 or 8) columns from r0."""
    if lanes == 32:
        _solve_lanes(ops, st.xs, st.xrow, st.g, st.gl, st.f, r0, 32)
    elif lanes == 16:
        _solve_lanes(ops, st.xs, st.xrow, st.g, st.gl, st.f, r0, 16)
    else:
        _solve_lanes(ops, st.xs, st.xrow, st.g, st.gl, st.f, r0, 8)


@njit(**_KERNEL)
def _correct_block(coef, midx, st, ngroups, r0, lanes):
    """``_correct_lanes`` for the block of ``lanes`` (32, 16 or 8) columns from r0."""
    if lanes == 32:
        _correct_lanes(coef, midx, st, ngroups, r0, 32, 16)
    elif lanes == 16:
        _correct_lanes(coef, midx, st, ngroups, r0, 16, 16)
    else:
        _correct_lanes(coef, midx, st, ngroups, r0, 8, 8)


@njit(**_KERNEL, fastmath=_FAST)
def _scale(yi, d, lanes):
    """yi ← yi·d for ``lanes`` entries (a compile-time constant)."""
    literally(lanes)
    for r in range(lanes):
        yi[r] = yi[r] * d


@njit(**_KERNEL, fastmath=_FAST)
def _solve_lanes(ops, xs, xrow, g, gl, y, r0, lanes):
    """y ← K̂⁻¹·(g + M·x1 + C·x2) for the ``lanes`` columns of y (n, slots) from r0 (a
    compile-time constant), x1 and x2 being the rows of ``xs`` that ``xrow`` gives each term;
    taking the loads g of the rows flagged in ``gl`` (its entries are cleared as they are taken;
    the caller clears ``gl`` once every block has): the structure's share of f̂ and the forward
    substitution in one pass over the rows (row i of f̂ is complete before its substitution), the
    D⁻¹ scaling of each row once the rows after it no longer need it unscaled, then the back
    substitution; row-oriented over the non-zero terms of M and C (one multiply–add across the
    runs each, whichever matrix it is from) and of the shared LDLᵀ. Each row accumulates in
    ``_lanes`` scratch (vector registers), the innermost loops run across the runs with a fixed
    trip count: no overlap checks, no loop set-up per non-zero. The scaled rows go to memory
    before the back substitution takes them up, so that no contraction can fuse the scaling into
    its first subtraction (which would round differently from the band form)."""
    literally(lanes)
    n, bw = y.shape[0], ops.bw
    r1 = r0 + lanes
    mp, mv = ops.mc_ptr, ops.mc_val
    rp, rc, rv = ops.lr_ptr, ops.lr_col, ops.lr_val
    cp, cr, cv, dinv = ops.lc_ptr, ops.lc_row, ops.lc_val, ops.dinv
    acc = _lanes(lanes)
    for i in range(n):
        if gl[i]:
            gi = g[i, r0:r1]
            for r in range(lanes):
                acc[r] = gi[r]
            for r in range(lanes):
                gi[r] = 0.0
        else:
            for r in range(lanes):
                acc[r] = 0.0
        for e in range(mp[i], mp[i + 1]):
            v = mv[e]
            xe = xs[xrow[e], r0:r1]
            for r in range(lanes):
                acc[r] = acc[r] + v * xe[r]
        for e in range(rp[i], rp[i + 1]):
            c = rv[e]
            yj = y[rc[e], r0:r1]
            for r in range(lanes):
                acc[r] -= c * yj[r]
        yi = y[i, r0:r1]
        for r in range(lanes):
            yi[r] = acc[r]
        if i >= bw:  # row i - bw is no longer needed unscaled (rows after i reach back to i + 1 - bw)
            _scale(y[i - bw, r0:r1], dinv[i - bw], lanes)
    for i in range(max(n - bw, 0), n):
        _scale(y[i, r0:r1], dinv[i], lanes)
    for i in range(n - 1, -1, -1):
        yi = y[i, r0:r1]
        for r in range(lanes):
            acc[r] = yi[r]
        for e in range(cp[i], cp[i + 1]):
            c = cv[e]
            yj = y[cr[e], r0:r1]
            for r in range(lanes):
                acc[r] -= c * yj[r]
        for r in range(lanes):
            yi[r] = acc[r]


@njit(**_KERNEL)
def _column_miss(ops, cache, d):
    """Solve K̂⁻¹·e_d into a cache slot not used in the current tick and return the slot."""
    cols, slot_of, dof_of, stamp, clock, pad = (
        cache.cols,
        cache.slot_of,
        cache.dof_of,
        cache.stamp,
        cache.clock,
        cache.pad,
    )
    tick = clock[1]
    nslots = cols.shape[0]
    s = clock[0]
    for _ in range(nslots):
        if stamp[s] != tick:
            break
        s = (s + 1) % nslots
    clock[0] = (s + 1) % nslots
    if dof_of[s] >= 0:
        slot_of[dof_of[s]] = -1
    for i in range(pad.shape[0]):
        pad[i] = 0.0
    pad[ops.bw + d] = 1.0
    _solve_band(ops, pad, d)
    col = cols[s]
    for i in range(col.shape[0]):
        col[i] = pad[ops.bw + i]
    dof_of[s] = d
    slot_of[d] = s
    stamp[s] = tick
    return s


@njit(**_KERNEL, fastmath=_FAST_VEHICLE)
def _predict_vehicle(coef, uv, vv, av, mv, cv, kvinv, gv, bv, y1, y2, fv):
    """B = K̂_v⁻¹·(g + M_v·y1 + C_v·y2) for one run (its rows of the per-slot arrays), y1/y2 the
    vehicle's Newmark combinations (``y1, y2, fv`` are scratch vectors of length nv)."""
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    nv = uv.shape[0]
    for i in range(nv):
        y1[i] = a0 * uv[i] + a2 * vv[i] + a3 * av[i]
        y2[i] = a1 * uv[i] + a4 * vv[i] + a5 * av[i]
    for i in range(nv):
        s = gv[i]
        for j in range(nv):
            s += mv[i, j] * y1[j] + cv[i, j] * y2[j]
        fv[i] = s
    for i in range(nv):
        s = 0.0
        for j in range(nv):
            s += kvinv[i, j] * fv[j]
        bv[i] = s


@njit(**_KERNEL_INLINE)
def _place(rx, rw, rt, rok, x, idx, shp, elem, r, i):
    """Running-surface DOFs and Hermite values under contact point i of slot r at x [m] (none on
    rigid ground), written into the (k, nc, 4) arrays. ``elem`` remembers the element: a wheel
    only moves forward, so the search is a step or two."""
    for a in range(4):
        idx[r, i, a] = -1
        shp[r, i, a] = 0.0
    n = rx.shape[0]
    if x < rx[0] or x >= rx[n - 1]:
        return
    e = elem[r, i]
    if e < 0 or rx[e] > x:
        e = np.searchsorted(rx, x, side="right") - 1
    else:  # the last node at or before x, as searchsorted(side="right") - 1
        while e + 1 < n and rx[e + 1] <= x:
            e += 1
    elem[r, i] = e
    if e < 0 or e >= n - 1 or not rok[e]:
        return
    le = rx[e + 1] - rx[e]
    xi = (x - rx[e]) / le
    x2 = xi * xi
    x3 = x2 * xi
    vals = (1 - 3 * x2 + 2 * x3, le * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, le * (x3 - x2))
    dofs = (rw[e], rt[e], rw[e + 1], rt[e + 1])
    for a in range(4):
        if dofs[a] >= 0 and vals[a] != 0.0:
            idx[r, i, a] = dofs[a]
            shp[r, i, a] = vals[a]


@njit(**_KERNEL)
def _predict(ops, veh, con, st, ctl, y1, y2, fv):
    """Stage predict, per run: B of the vehicle, the contact points' places at t_{n+1} and the
    moving forces into the loads g (which the solve of the step before left zero).

    The stages loop over the runs themselves and hand plain arrays to the helpers they call for
    each run and contact point: a call that takes the containers passes all their arrays."""
    rx, rw, rt, rok, dt = ops.rx, ops.rw, ops.rt, ops.rok, ops.dt
    idx, shp, elem, g, gl = st.idx, st.shp, st.elem, st.g, st.gl
    nc = con.dof.shape[0]
    for r in range(ctl.nsteps.shape[0]):
        if not ctl.live[r]:
            continue
        _predict_vehicle(
            ops.coef, st.uv[r], st.vv[r], st.av[r], veh.mass[r], veh.damping[r], veh.kvinv[r], veh.gravity[r],
            st.bv[r], y1, y2, fv,
        )  # fmt: skip
        t1 = (ctl.step[r] + 1) * dt
        for i in range(nc):
            _place(rx, rw, rt, rok, con.x0[r, i] + con.speed[r] * t1, idx, shp, elem, r, i)
            if con.dof[i] < 0:
                for b in range(4):
                    d = idx[r, i, b]
                    if d >= 0:
                        g[d, r] += shp[r, i, b] * con.force[r, i]
                        gl[d] = 1


@njit(**_KERNEL)
def _flexibility(spr, idx, shp, slots, cols, S, r):
    """The structure's part of the contact flexibility for slot r: S_ac = N_aᵀK̂_s⁻¹N_c (§6), from
    the cached columns. It depends only on where the wheels stand, so slots at the same places
    share it."""
    ns = spr.shape[0]
    for a in range(ns):
        i = spr[a]
        for c in range(ns):
            j = spr[c]
            w = 0.0
            for b in range(4):
                if idx[r, j, b] >= 0:
                    sb = slots[r, j, b]
                    for e in range(4):
                        if idx[r, i, e] >= 0:
                            w += shp[r, i, e] * shp[r, j, b] * cols[sb, idx[r, i, e]]
            S[a, c] = w


@njit(**_KERNEL_INLINE)
def _condense(spr, cdof, idx, shp, kvinv, bv, f, rrow, S, W, d0, r):
    """W_ac = e_aᵀK̂_v⁻¹e_c + S_ac (S from ``_flexibility``) and d0_a = e_aᵀB − N_aᵀA − r_a for
    slot r (§6)."""
    ns = spr.shape[0]
    for a in range(ns):
        i = spr[a]
        d = bv[cdof[i]] - rrow[i]
        for b in range(4):
            if idx[r, i, b] >= 0:
                d -= shp[r, i, b] * f[idx[r, i, b], r]
        d0[a] = d
        for c in range(ns):
            W[a, c] = kvinv[cdof[i], cdof[spr[c]]] + S[a, c]


@njit(**_KERNEL_INLINE)
def _compression(coef, W, d0, p, dl, dld, dldd, delta, hertz):
    """Compression δ = d0 − W·p at t_{n+1} and its Newmark rates (the dashpot's history)."""
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    ns = d0.shape[0]
    for a in range(ns):
        d = d0[a]
        for c in range(ns):
            d -= W[a, c] * p[c]
        dnd = a1 * (d - dl[a]) - a4 * dld[a] - a5 * dldd[a]
        dndd = a0 * (d - dl[a]) - a2 * dld[a] - a3 * dldd[a]
        dl[a] = d
        dld[a] = dnd
        dldd[a] = dndd
        if hertz:
            delta[a] = d


@njit(**_KERNEL, fastmath=_FAST)
def _correct_vehicle(coef, spr, cdof, p, kvinv, uv, vv, av, bv):
    """u_v = B − Σ p·K̂_v⁻¹e (§6) and the vehicle's Newmark update, one run."""
    a0, a2, a3, a6, a7 = coef[0], coef[2], coef[3], coef[6], coef[7]
    nv = uv.shape[0]
    for a in range(spr.shape[0]):
        if p[a] != 0.0:
            wd = cdof[spr[a]]
            for i in range(nv):
                bv[i] -= p[a] * kvinv[i, wd]
    for i in range(nv):
        anew = a0 * (bv[i] - uv[i]) - a2 * vv[i] - a3 * av[i]
        vv[i] = vv[i] + a6 * av[i] + a7 * anew
        av[i] = anew
        uv[i] = bv[i]


@njit(**_KERNEL)
def _contact(ops, veh, con, st, cache, rr, ctl, scr, lo, hi):
    """Stage contact solve, per run: the columns under its wheels (solved on a miss), W and d0,
    the contact law for p (§3), the compression history and the vehicle's correction. A slot
    whose wheels stand where the last live slot's stand takes its columns and the structure's
    part of W (``S``) from it. Slots lo to hi − 1; ``scr`` the scratch arrays.
    ``rr`` (k, rows, nc) is the irregularity, row j at run step ``row0 + j`` [m]."""
    a1, a4, a5 = ops.coef[1], ops.coef[4], ops.coef[5]
    W, S, d0, ke, q, A, rhs, sel, hp = scr.W, scr.S, scr.d0, scr.ke, scr.q, scr.A, scr.rhs, scr.sel, scr.hp
    spr, cdof = con.spring, con.dof
    ns = spr.shape[0]
    idx, shp, slots = st.idx, st.shp, st.slots
    cols, slot_of, stamp = cache.cols, cache.slot_of, cache.stamp
    tick = cache.clock[1]
    last = -1  # the last live slot, whose columns and S are at hand
    for r in range(lo, hi):
        if not ctl.live[r]:
            continue
        p, stats_r, kvinv = st.p[r], ctl.stats[r], veh.kvinv[r]
        if ns > 0:
            if last >= 0 and _same_place(spr, idx, shp, last, r):  # same columns, same S
                for a in range(ns):
                    for b in range(4):
                        slots[r, spr[a], b] = slots[last, spr[a], b]
            else:
                for a in range(ns):
                    i = spr[a]
                    for b in range(4):
                        d = idx[r, i, b]
                        if d >= 0:
                            s = slot_of[d]
                            if s < 0:
                                s = _column_miss(ops, cache, d)
                                stats_r[ST_COLSOLVES] += 1
                            stamp[s] = tick
                            slots[r, i, b] = s
                _flexibility(spr, idx, shp, slots, cols, S, r)
            last = r
            row = ctl.step[r] + 1 - ctl.row0[r]
            _condense(spr, cdof, idx, shp, kvinv, st.bv[r], st.f, rr[r, row], S, W, d0, r)
            dl, dld, dldd, delta = st.dl[r], st.dld[r], st.dldd[r], st.delta[r]
            for a in range(ns):
                i = spr[a]
                ke[a] = con.stiffness[r, i] + con.damping[r, i] * a1
                q[a] = -con.damping[r, i] * (a1 * dl[a] + a4 * dld[a] + a5 * dldd[a])
            if con.hertz:
                for a in range(ns):
                    if not (delta[a] == delta[a]):
                        delta[a] = 0.0
                it, ok = _contact_hertz(W, d0, con.hertz_g[r], delta, p, con.max_iter, A, rhs, hp)
            else:
                it, ok = _contact_linear(W, d0, ke, q, st.active[r], p, con.max_iter, A, rhs, sel)
            stats_r[ST_ITERS] += it
            stats_r[ST_MAXIT] = max(stats_r[ST_MAXIT], it)
            if not ok:
                stats_r[ST_CHATTER] += 1
            _compression(ops.coef, W, d0, p, dl, dld, dldd, delta, con.hertz)
        _correct_vehicle(ops.coef, spr, cdof, p, kvinv, st.uv[r], st.vv[r], st.av[r], st.bv[r])


@njit(**_KERNEL_INLINE)
def _record_run(spr, cdof, force, mid, midx, p, idx, shp, us, amid, uv, vv, av, out, row, r):
    """Write slot r's state into output row ``row`` (``us`` the structure's displacements, (n, k))."""
    ns, nc, nv = spr.shape[0], cdof.shape[0], uv.shape[1]
    for a in range(ns):
        i = spr[a]
        out.p[r, row, i] = p[r, a]
        out.state[r, row, i] = 1 if p[r, a] > 0.0 else 0
    for i in range(nc):
        if cdof[i] < 0:
            out.p[r, row, i] = force[r, i]
            out.state[r, row, i] = 1
        s = 0.0
        for b in range(4):
            d = idx[r, i, b]
            if d >= 0:
                s += shp[r, i, b] * us[d, r]
        out.rail[r, row, i] = s
    for i in range(nv):
        out.uv[r, row, i] = uv[r, i]
        out.vv[r, row, i] = vv[r, i]
        out.av[r, row, i] = av[r, i]
    for m in range(mid.shape[0]):
        out.mid_u[r, row, m] = us[mid[m], r]
        out.mid_a[r, row, m] = amid[midx[mid[m]], r]


@njit(**_KERNEL)
def _record(ops, con, st, out, ctl):
    """Stage record, per run: count the step, write the histories, progress and status; a run
    that is done or went non-finite leaves its slot. Returns whether some run ended."""
    ended = False
    for r in range(ctl.nsteps.shape[0]):
        if not ctl.live[r]:
            continue
        ctl.step[r] += 1
        s = ctl.step[r]
        _record_run(
            con.spring, con.dof, con.force, ops.mid, ops.midx, st.p, st.idx, st.shp, st.f, st.amid, st.uv, st.vv,
            st.av, out,
            s - ctl.row0[r], r,
        )  # fmt: skip
        ctl.stats[r, ST_DONE] = s
        ctl.flags[r, 0] = s / ctl.nsteps[r]
        bad = (st.uv.shape[1] > 0 and not np.isfinite(st.uv[r, 0])) or (
            st.f.shape[0] > 0 and not np.isfinite(st.f[0, r])
        )
        if bad:
            ctl.stats[r, ST_STATUS] = STATUS_NONFINITE
            ctl.live[r] = False
            ended = True
        elif s == ctl.nsteps[r]:
            ctl.stats[r, ST_STATUS] = STATUS_OK
            ctl.live[r] = False
            ended = True
    return ended


@njit(**_KERNEL_INLINE)
def _same_place(spr, idx, shp, r, q):
    """Whether every spring contact of slots r and q stands on the same DOFs with the same shape
    values (runs at the same positions: same speed and start)."""
    for a in range(spr.shape[0]):
        i = spr[a]
        for b in range(4):
            if idx[r, i, b] != idx[q, i, b] or shp[r, i, b] != shp[q, i, b]:
                return False
    return True


@njit(**_KERNEL)
def _term(idx, shp, slots, r, i, b, fallback):
    """Shape value and column slot of entry b under contact point i of slot r; an entry off the
    structure gives 0 times the ``fallback`` slot (adds nothing)."""
    if idx[r, i, b] >= 0:
        return shp[r, i, b], slots[r, i, b]
    return 0.0, fallback


@njit(**_KERNEL, fastmath=_FAST)
def _combine(spr, idx, shp, slots, cols, comb, r):
    """Combined columns from slot r's wheels: comb[a] = K̂⁻¹·N_a = Σ_b N_ab·K̂⁻¹e_d, b ascending,
    in one pass over the structure."""
    n = cols.shape[1]
    for a in range(spr.shape[0]):
        i = spr[a]
        h = comb[a]
        some = -1
        for b in range(4):
            if idx[r, i, b] >= 0:
                some = slots[r, i, b]
        if some < 0:  # the wheel is off the structure
            for j in range(n):
                h[j] = 0.0
            continue
        c0, s0 = _term(idx, shp, slots, r, i, 0, some)
        c1, s1 = _term(idx, shp, slots, r, i, 1, some)
        c2, s2 = _term(idx, shp, slots, r, i, 2, some)
        c3, s3 = _term(idx, shp, slots, r, i, 3, some)
        col0, col1, col2, col3 = cols[s0], cols[s1], cols[s2], cols[s3]
        for j in range(n):
            h[j] = c0 * col0[j] + c1 * col1[j] + c2 * col2[j] + c3 * col3[j]


@njit(**_KERNEL)
def _group(con, st, cache, live, lo, hi, end):
    """Group slots lo to hi − 1 by where their wheels stand (consecutive slots at the same places;
    empty slots join any group), build each group's combined columns and the contact forces by
    contact ``pt`` (zero for empty slots and for the block's columns hi to end − 1, which hold no
    run). Returns the number of groups."""
    spr, idx, shp = con.spring, st.idx, st.shp
    ns = spr.shape[0]
    g = 0
    first = -1  # the slot whose wheels define the current group
    st.seg[0] = lo
    for r in range(lo, hi):
        for a in range(ns):
            st.pt[a, r] = st.p[r, a] if live[r] else 0.0
        if not live[r] or ns == 0:
            continue
        if first >= 0 and _same_place(spr, idx, shp, first, r):
            continue
        if first >= 0:
            g += 1
            st.seg[g] = r
        first = r
        _combine(spr, idx, shp, st.slots, cache.cols, st.comb[g], r)
    st.seg[g + 1] = hi
    for r in range(hi, end):
        for a in range(st.pt.shape[0]):
            st.pt[a, r] = 0.0
    return g + 1


@njit(**_KERNEL, fastmath=False)
def _newmark(a0, a1, a2, a3, a4, a5, u1, x1, x2):
    """The structure's Newmark update of one entry: (a, x1, x2) of the new step from its u and the
    step's x1, x2 (a = a0·u − x1, v = a1·u − x2). Its fused multiply–adds are written out
    (``_fma``) and it is compiled without contraction (``fastmath=False`` set, so that it does
    not inherit its caller's flags), so that every loop that calls it rounds alike, whatever the
    loop shares between its expressions (whether the compiler fuses a0·u depends on how often a
    loop reuses the product)."""
    anew = _fma(a0, u1, -x1)
    v1 = _fma(a1, u1, -x2)
    return anew, _fma(a3, anew, _fma(a2, v1, a0 * u1)), _fma(a5, anew, _fma(a4, v1, a1 * u1))


@njit(**_KERNEL, fastmath=_FAST)
def _correct_one(coef, con, st, cache, mid, f, x1, x2, amid):
    """``_group`` and ``_correct_lanes`` for one run: the same operations in the same order as
    straight loops along the structure (``f .. amid``: 1-D views of the slot's column of the
    state), each wheel's combined column formed on the fly, not stored; a wheel without force
    adds nothing and is skipped."""
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    n = f.shape[0]
    spr, idx, shp, slots, cols = con.spring, st.idx, st.shp, st.slots, cache.cols
    for a in range(spr.shape[0]):
        pa = st.p[0, a]
        i = spr[a]
        some = -1
        for b in range(4):
            if idx[0, i, b] >= 0:
                some = slots[0, i, b]
        if pa == 0.0 or some < 0:
            continue
        c0, s0 = _term(idx, shp, slots, 0, i, 0, some)
        c1, s1 = _term(idx, shp, slots, 0, i, 1, some)
        c2, s2 = _term(idx, shp, slots, 0, i, 2, some)
        c3, s3 = _term(idx, shp, slots, 0, i, 3, some)
        col0, col1, col2, col3 = cols[s0], cols[s1], cols[s2], cols[s3]
        for j in range(n):
            h = c0 * col0[j] + c1 * col1[j] + c2 * col2[j] + c3 * col3[j]
            f[j] += pa * h
    for m in range(mid.shape[0]):
        amid[m] = _newmark(a0, a1, a2, a3, a4, a5, f[mid[m]], x1[mid[m]], x2[mid[m]])[0]
    for i in range(n):
        _, x1[i], x2[i] = _newmark(a0, a1, a2, a3, a4, a5, f[i], x1[i], x2[i])


@njit(**_KERNEL, fastmath=_FAST)
def _groups_response(st, ngroups, r0, r1):
    """f += Σ_a p_a·K̂⁻¹N_a for a block of several groups (columns r0 to r1 − 1), in place: group by
    group over its own range of columns, four contacts per pass over the rows, the pass's forces
    and the range taken once, not per row (each column gets the operations of the one-group update
    of ``_correct_lanes`` in its order: per row, the contacts' passes in order). Against forming
    each group's range in the row's pass: 30 runs in 30 groups 7.5–9.1 against 13.2–13.4 µs per
    run-step; a 72-speed sweep (one run a speed) 1.7–1.9 against 2.6–3.1 s of time-loop CPU."""
    f, pt, comb, seg = st.f, st.pt, st.comb, st.seg
    n = f.shape[0]
    for g in range(ngroups):
        # unsigned bounds: no negative-index handling, so that the loop vectorises
        lo = np.uint64(max(seg[g], r0))
        hi = np.uint64(max(min(seg[g + 1], r1), max(seg[g], r0)))
        for c in range(0, pt.shape[0], 4):
            p0, p1, p2, p3 = pt[c], pt[c + 1], pt[c + 2], pt[c + 3]
            c0, c1, c2, c3 = comb[g, c], comb[g, c + 1], comb[g, c + 2], comb[g, c + 3]
            for i in range(n):
                h0, h1, h2, h3 = c0[i], c1[i], c2[i], c3[i]
                fi = f[i]
                for r in range(lo, hi):
                    fi[r] = fi[r] + p0[r] * h0 + p1[r] * h1 + p2[r] * h2 + p3[r] * h3


@njit(**_KERNEL, fastmath=_FAST)
def _correct_lanes(coef, midx, st, ngroups, r0, lanes, half):
    """u = A + Σ_a p_a·K̂⁻¹N_a (the response to the contact loads: each group's combined columns
    weighted by its runs' forces, a rank-ns update across the runs, four contacts per pass; ``pt``
    and ``comb`` are zero-padded to a multiple of four; one group: in the row's pass with fixed
    trip counts, several: before it, ``_groups_response``), left in f, then the Newmark update as the
    next step's x1, x2 (a = a0·u − x1 and v = a1·u − x2 of the step's x1, x2: no velocity or
    acceleration is stored), the midspan accelerations into ``amid``; for the ``lanes`` columns
    from r0 (a compile-time constant). The row's u is formed in ``_lanes`` scratch; the Newmark
    update reads x1, x2 from the state and writes scratch, which is then written back (no loop both
    reads and writes the state's arrays, and no copy of x1, x2 or u is made on the way), ``half``
    columns at a time (16 of a block of 32: u, the new x1 and x2 of 32 runs would need 24 of the 16
    vector registers, and the scratch went through the stack); a midspan row's acceleration is the
    update's own first result, formed on its own for that row."""
    literally(lanes)
    literally(half)
    a0, a1, a2, a3, a4, a5 = coef[0], coef[1], coef[2], coef[3], coef[4], coef[5]
    n = st.f.shape[0]
    r1 = r0 + lanes
    pt, comb = st.pt, st.comb
    t, w1, w2 = _lanes(lanes), _lanes(half), _lanes(half)
    if ngroups > 1:
        _groups_response(st, ngroups, r0, r1)
    for i in range(n):
        fi, x1i, x2i = st.f[i, r0:r1], st.x1[i, r0:r1], st.x2[i, r0:r1]
        for r in range(lanes):
            t[r] = fi[r]
        if ngroups == 1:
            # the block is one group (``_group`` zeroes the forces of its empty columns): fixed
            # trip counts, t stays in registers
            for c in range(0, pt.shape[0], 4):
                h0, h1, h2, h3 = comb[0, c, i], comb[0, c + 1, i], comb[0, c + 2, i], comb[0, c + 3, i]
                p0, p1, p2, p3 = pt[c, r0:r1], pt[c + 1, r0:r1], pt[c + 2, r0:r1], pt[c + 3, r0:r1]
                for r in range(lanes):
                    t[r] = t[r] + p0[r] * h0 + p1[r] * h1 + p2[r] * h2 + p3[r] * h3
        m = midx[i]
        if m >= 0:  # the acceleration of a midspan row, as the update below forms it
            am = st.amid[m, r0:r1]
            for r in range(lanes):
                am[r] = _newmark(a0, a1, a2, a3, a4, a5, t[r], x1i[r], x2i[r])[0]
        for q in range(0, lanes, half):
            for r in range(half):
                _, w1[r], w2[r] = _newmark(a0, a1, a2, a3, a4, a5, t[q + r], x1i[q + r], x2i[q + r])
            for r in range(half):
                x1i[q + r] = w1[r]
            for r in range(half):
                x2i[q + r] = w2[r]
        for r in range(lanes):
            fi[r] = t[r]


@njit(cache=True, nogil=True)
def _load(ops, con, st, ctl, us0, uv0, vv0, av0, p0, r0, r, rail0):
    """Put a run into slot r: structure at rest in ``us0``, vehicle at ``uv0, vv0, av0``, contact
    forces ``p0``, irregularity ``r0`` under the contact points at t = 0 [m]. Writes the rail
    displacement under each contact point at t = 0 into ``rail0``."""
    a0, a1, a2, a3, a4, a5 = ops.coef[0], ops.coef[1], ops.coef[2], ops.coef[3], ops.coef[4], ops.coef[5]
    _clear(st, r)
    n = us0.shape[0]
    for i in range(n):
        st.f[i, r] = us0[i]
        st.x1[i, r] = a0 * us0[i] + a2 * 0.0 + a3 * 0.0
        st.x2[i, r] = a1 * us0[i] + a4 * 0.0 + a5 * 0.0
    for i in range(uv0.shape[0]):
        st.uv[r, i] = uv0[i]
        st.vv[r, i] = vv0[i]
        st.av[r, i] = av0[i]
    for i in range(con.dof.shape[0]):
        st.elem[r, i] = -1
        _place(ops.rx, ops.rw, ops.rt, ops.rok, con.x0[r, i], st.idx, st.shp, st.elem, r, i)
        s = 0.0
        for b in range(4):
            if st.idx[r, i, b] >= 0:
                s += st.shp[r, i, b] * us0[st.idx[r, i, b]]
        rail0[i] = s
    for a in range(con.spring.shape[0]):
        i = con.spring[a]
        st.p[r, a] = p0[i]
        st.active[r, a] = p0[i] > 0.0
        d = uv0[con.dof[i]] - r0[i] - rail0[i]
        st.dl[r, a] = d
        st.dld[r, a] = 0.0
        st.dldd[r, a] = 0.0
        st.delta[r, a] = d
    ctl.step[r] = 0
    ctl.live[r] = True
    ctl.flags[r, 0] = 0.0
    for j in range(ctl.stats.shape[1]):
        ctl.stats[r, j] = 0
    ctl.stats[r, ST_STATUS] = STATUS_RUNNING


@njit(cache=True, nogil=True)
def _clear(st, r):
    """Empty slot r: zero columns cost nothing numerically and cannot turn non-finite."""
    for i in range(st.g.shape[0]):
        st.g[i, r] = 0.0
    for m in range(st.amid.shape[0]):
        st.amid[m, r] = 0.0
    for i in range(st.fp.shape[0]):
        st.x1p[i, r] = 0.0
        st.x2p[i, r] = 0.0
        st.fp[i, r] = 0.0
    for a in range(st.p.shape[1]):
        st.p[r, a] = 0.0


class Scratch(NamedTuple):
    """Work arrays of the contact solve (ns = spring contacts): ``W, S, A`` (ns, ns), ``d0, ke, q,
    rhs, hp`` (ns,), ``sel`` (ns,) int; of the vehicle's predictor ``y1, y2, fv`` (nv,)."""

    W: np.ndarray
    S: np.ndarray
    A: np.ndarray
    d0: np.ndarray
    ke: np.ndarray
    q: np.ndarray
    rhs: np.ndarray
    hp: np.ndarray
    sel: np.ndarray
    y1: np.ndarray
    y2: np.ndarray
    fv: np.ndarray


@njit(**_KERNEL)
def _advance(ops, veh, con, rr, ctl, st, cache, out, scr, max_steps):
    """Advance every live slot by up to ``max_steps`` Newmark steps in lockstep.

    Each step: predict (per run: B and the wheels' places, moving forces into the loads g), then
    block by block of up to 32 runs (``_block_width``) solve (f̂ = g + M·x1 + C·x2 and
    A = K̂⁻¹·f̂ across the block's runs), contact solve (per run: W, d0, the law, the vehicle's
    update), correct (the response to the contact loads from each group's combined columns and
    the Newmark update, across the block's runs), then record (per run). One slot takes the band
    forms of the structure's operators, more slots the sparse forms across the runs: the same
    operations in the same order. ``rr`` (k, rows, nc) holds each slot's irregularity, row j at
    run step ``row0 + j``. Returns after the step in which some run ended (done, cancelled,
    non-finite) so that the caller can refill its slot; returns the number of steps taken.
    """
    k, cap = ctl.nsteps.shape[0], st.f.shape[1]
    y1, y2, fv = scr.y1, scr.y2, scr.fv
    # one slot: 1-D views of its column for the band loops (used only when k == 1)
    n, npad = st.f.size, st.fp.size
    x1p, x2p, fp, f, g = (
        st.x1p.reshape(npad),
        st.x2p.reshape(npad),
        st.fp.reshape(npad),
        st.f.reshape(n),
        st.g.reshape(n),
    )
    one = (ops.mid, f, st.x1.reshape(n), st.x2.reshape(n), st.amid.reshape(st.amid.size))
    # the structure's loops stop after the last live slot: slots beyond it are empty (runs end only
    # at a return, and the caller fills the lowest free slots first), so they cost nothing
    width = 0
    for r in range(k):
        if ctl.live[r]:
            width = r + 1
    for it in range(max_steps):
        ended = False
        nlive = 0
        for r in range(k):
            if ctl.live[r]:
                if ctl.flags[r, 1] != 0.0:
                    ctl.stats[r, ST_STATUS] = STATUS_CANCELLED
                    ctl.live[r] = False
                    ended = True
                else:
                    nlive += 1
        if ended or nlive == 0:
            return it
        cache.clock[1] += 1
        _predict(ops, veh, con, st, ctl, y1, y2, fv)
        r0 = 0
        while r0 < width:  # block by block (one run: one block, the band forms)
            lanes = 1 if k == 1 else _block_width(r0, width, cap)
            if k == 1:
                _loads_band(g, st.gl, f)
                _mass_damping_band(ops, x1p, x2p, f)
                _solve_band(ops, fp, 0)  # f now holds A = K̂⁻¹·f̂
            else:
                _solve_block(ops, st, r0, lanes)
            _contact(ops, veh, con, st, cache, rr, ctl, scr, r0, min(r0 + lanes, width))
            if k == 1:
                _correct_one(ops.coef, con, st, cache, *one)
            else:
                ngroups = _group(con, st, cache, ctl.live, r0, min(r0 + lanes, width), r0 + lanes)
                _correct_block(ops.coef, ops.midx, st, ngroups, r0, lanes)
            r0 += lanes
        if k > 1:
            for i in range(st.gl.shape[0]):  # every block has taken its loads
                st.gl[i] = 0
        if _record(ops, con, st, out, ctl):
            return it + 1
    return max_steps
