"""A slow, obvious reference implementation of the Newmark time step (linear contact law).

Every step it assembles the whole coupled vehicle + structure effective matrix with the
current contact springs as scipy.sparse, solves it with ``spsolve``, and repeats with the
contact states flipped until they are consistent. No banded factorisation, no cached
columns, no Schur complement: if the numba kernel and this agree, the kernel's algebra is
right. The benchmark ``benchmarks/single_run.py`` times it as the straightforward baseline.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from railcomfort.solver.newmark import newmark_coefficients
from railcomfort.solver.system import System


def run(system: System, steps: int | None = None) -> dict[str, np.ndarray]:
    """Integrate ``steps`` steps (default all); returns vehicle, contact and midspan histories (the
    midspan accelerations from the textbook update a_{n+1} = a0·(u_{n+1} − u_n) − a2·v_n − a3·a_n)."""
    if system.hertz:
        raise NotImplementedError("the reference implements the linear contact law only")
    case, st, ve = system.case, system.structure, system.vehicle
    sim = case.simulation
    dt = system.dt
    a0, a1, a2, a3, a4, a5, a6, a7 = newmark_coefficients(dt, sim.newmark_gamma, sim.newmark_beta)
    n, nv, nc = st.ndof, ve.ndof, ve.ncontact
    steps = system.nsteps if steps is None else steps
    big_m = sp.block_diag([st.mass, sp.csr_matrix(ve.mass)], format="csr")
    big_c = sp.block_diag([st.damping, sp.csr_matrix(ve.damping)], format="csr")
    big_k = sp.block_diag([st.stiffness, sp.csr_matrix(ve.stiffness)], format="csr")
    k_eff = (big_k + a0 * big_m + a1 * big_c).tocsr()
    gravity = np.concatenate([np.zeros(n), ve.gravity])
    u = np.concatenate([system.us0, system.uv0])
    v = np.zeros(n + nv)
    a = np.zeros(n + nv)
    if system.vv0 is not None:  # the vehicle's state at the end of its lead-in
        v[n:] = system.vv0
        a[n:] = system.av0
    springs = [i for i in range(nc) if ve.contact_dof[i] >= 0]
    p_prev = system.p0.copy()
    active = {i: p_prev[i] > 0 for i in springs}
    # compression history for the contact dashpot
    idx0, shp0 = st.shape_at(system.contact_x0)

    def vec(i: int, idx: np.ndarray, shp: np.ndarray) -> np.ndarray:
        """a_i: compression δ_i = a_iᵀU − r_i."""
        out = np.zeros(n + nv)
        np.add.at(out, idx[i], -shp[i])
        out[n + ve.contact_dof[i]] += 1.0
        return out

    dl = {i: vec(i, idx0, shp0) @ u - system.irregularity[0, i] for i in springs}
    dld = {i: 0.0 for i in springs}
    dldd = {i: 0.0 for i in springs}
    hist = {
        "uv": [u[n:].copy()],
        "p": [system.p0.copy()],
        "mid": [u[st.midspan_dof].copy()],
        "mid_a": [a[st.midspan_dof].copy()],
    }
    for step in range(steps):
        t1 = (step + 1) * dt
        x = system.contact_x0 + system.speed * t1
        idx, shp = st.shape_at(x)
        rhs = gravity + big_m @ (a0 * u + a2 * v + a3 * a) + big_c @ (a1 * u + a4 * v + a5 * a)
        for i in range(nc):
            if ve.contact_dof[i] < 0:
                np.add.at(rhs, idx[i], shp[i] * ve.contact_force[i])
        ke = {i: ve.contact_stiffness[i] + ve.contact_damping[i] * a1 for i in springs}
        q = {i: -ve.contact_damping[i] * (a1 * dl[i] + a4 * dld[i] + a5 * dldd[i]) for i in springs}
        avec = {i: vec(i, idx, shp) for i in springs}
        r = system.irregularity[step + 1]
        for _ in range(sim.max_contact_iterations):
            rows, cols, vals = [], [], []
            b = rhs.copy()
            for i in springs:
                if active[i]:
                    nz = np.flatnonzero(avec[i])
                    rr, cc = np.meshgrid(nz, nz, indexing="ij")
                    rows.append(rr.ravel())
                    cols.append(cc.ravel())
                    vals.append(ke[i] * np.outer(avec[i][nz], avec[i][nz]).ravel())
                    b += avec[i] * (ke[i] * r[i] - q[i])
            mat = k_eff
            if rows:
                coupling = sp.coo_matrix(
                    (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=k_eff.shape
                )
                mat = k_eff + coupling
            un = spla.spsolve(mat.tocsc(), b)
            p = {i: (ke[i] * (avec[i] @ un - r[i]) + q[i]) for i in springs}
            changed = False
            for i in springs:
                if active[i] and p[i] < 0:
                    active[i], changed = False, True
                elif not active[i] and p[i] > 0:
                    active[i], changed = True, True
            if not changed:
                break
        an = a0 * (un - u) - a2 * v - a3 * a
        v = v + a6 * a + a7 * an
        a, u = an, un
        pout = np.array(ve.contact_force, dtype=float)
        for i in springs:
            d = avec[i] @ u - r[i]
            dnd = a1 * (d - dl[i]) - a4 * dld[i] - a5 * dldd[i]
            dndd = a0 * (d - dl[i]) - a2 * dld[i] - a3 * dldd[i]
            dl[i], dld[i], dldd[i] = d, dnd, dndd
            pout[i] = p[i] if active[i] else 0.0
        hist["uv"].append(u[n:].copy())
        hist["p"].append(pout)
        hist["mid"].append(u[st.midspan_dof].copy())
        hist["mid_a"].append(a[st.midspan_dof].copy())
    return {k: np.array(v_) for k, v_ in hist.items()}
