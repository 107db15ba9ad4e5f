"""Kernel of the trigonometric series r(x) = Σ a_k·cos(Ω_k·x + φ_k) on plain arrays.

Equally spaced wavenumbers let each cosine follow from the previous one by a complex
rotation: with z_k = exp(i·Ω_k·x) and w = exp(i·ΔΩ·x), z_{k+1} = z_k·w. The kernel
recomputes z exactly (cos/sin) every ``_RESEED`` harmonics so rounding cannot build up,
and runs the rotation over a block of x so the inner loop vectorises.

Per point the arithmetic does not depend on the other points of the array, so r(x) is
the same whether x is evaluated alone or inside a long array (no FMA contraction: numba
does not use fastmath here). ``NUMBA_DISABLE_JIT=1`` switches to a numpy twin of the
same algorithm (a pure-Python loop over 10⁸ terms would take minutes).
"""

from __future__ import annotations

import math

import numba
import numpy as np

_RESEED = 64  # harmonics between exact cos/sin evaluations
_BLOCK = 2048  # points of x processed together (fits in L1/L2)


@numba.njit(cache=True)
def _series_numba(x, omega, dw, cr, ci, out):  # pragma: no cover - compiled
    # x: positions [m]; omega: Ω_k [rad/m], equally spaced by dw; cr, ci: a_k·cos φ_k, a_k·sin φ_k.
    nx = x.size
    nk = omega.size
    zr = np.empty(_BLOCK)
    zi = np.empty(_BLOCK)
    wr = np.empty(_BLOCK)
    wi = np.empty(_BLOCK)
    acc = np.empty(_BLOCK)
    for start in range(0, nx, _BLOCK):
        m = min(_BLOCK, nx - start)
        for i in range(m):
            wr[i] = math.cos(dw * x[start + i])
            wi[i] = math.sin(dw * x[start + i])
            acc[i] = 0.0
        for k0 in range(0, nk, _RESEED):
            for i in range(m):
                theta = omega[k0] * x[start + i]
                zr[i] = math.cos(theta)
                zi[i] = math.sin(theta)
            for k in range(k0, min(k0 + _RESEED, nk)):
                c = cr[k]
                s = ci[k]
                for i in range(m):
                    a = zr[i]
                    b = zi[i]
                    acc[i] += c * a - s * b
                    zr[i] = a * wr[i] - b * wi[i]
                    zi[i] = a * wi[i] + b * wr[i]
        for i in range(m):
            out[start + i] = acc[i]


def _series_numpy(x, omega, dw, cr, ci, out):
    """The same algorithm with numpy array operations over blocks of x."""
    nk = omega.size
    for start in range(0, x.size, _BLOCK):
        xb = x[start : start + _BLOCK]
        wr, wi = np.cos(dw * xb), np.sin(dw * xb)
        acc = np.zeros_like(xb)
        for k0 in range(0, nk, _RESEED):
            theta = omega[k0] * xb
            zr, zi = np.cos(theta), np.sin(theta)
            for k in range(k0, min(k0 + _RESEED, nk)):
                acc += cr[k] * zr - ci[k] * zi
                zr, zi = zr * wr - zi * wi, zr * wi + zi * wr
        out[start : start + _BLOCK] = acc


def trig_series(x: np.ndarray, omega: np.ndarray, dw: float, cr: np.ndarray, ci: np.ndarray) -> np.ndarray:
    """Σ_k (cr_k·cos(Ω_k x) − ci_k·sin(Ω_k x)) at each x (1-D float64 arrays) [m]."""
    out = np.empty_like(x)
    if x.size == 0 or omega.size == 0:
        out[:] = 0.0
        return out
    if numba.config.DISABLE_JIT:
        _series_numpy(x, omega, dw, cr, ci, out)
    else:
        _series_numba(x, omega, float(dw), cr, ci, out)
    return out


@numba.njit(cache=True)
def _hermite_numba(s, base, h, rg, sg, out):  # pragma: no cover - compiled
    # s: positions from the grid's origin [m]; base: where the grid values rg, slopes sg start [m]
    last = rg.size - 2
    for j in range(s.size):
        u = (s[j] - base) / h
        i = min(max(int(math.floor(u)), 0), last)
        t = u - i
        t2 = t * t
        t3 = t * t * t
        r = (2 * t3 - 3 * t2 + 1) * rg[i] + (t3 - 2 * t2 + t) * h * sg[i] + (3 * t2 - 2 * t3) * rg[i + 1]
        r += (t3 - t2) * h * sg[i + 1]
        out[j] = r


def _hermite_numpy(s, base, h, rg, sg, out):
    """The same arithmetic with numpy array operations."""
    u = (s - base) / h
    i = np.clip(np.floor(u).astype(np.int64), 0, len(rg) - 2)
    t = u - i
    t2, t3 = t * t, t * t * t
    r = (2 * t3 - 3 * t2 + 1) * rg[i] + (t3 - 2 * t2 + t) * h * sg[i] + (3 * t2 - 2 * t3) * rg[i + 1]
    r += (t3 - t2) * h * sg[i + 1]
    out[:] = r


def hermite(s: np.ndarray, base: float, h: float, rg: np.ndarray, sg: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation at positions ``s`` [m] (any shape) between grid values ``rg``
    [m] and slopes ``sg`` [-] every ``h`` metres from ``base`` [m], the interval index clipped to
    the grid; one pass per point (no temporaries), the same operations in the same order as the
    numpy twin that ``NUMBA_DISABLE_JIT=1`` runs."""
    flat = np.ascontiguousarray(s, dtype=np.float64).reshape(-1)
    out = np.empty_like(flat)
    if flat.size:
        (_hermite_numpy if numba.config.DISABLE_JIT else _hermite_numba)(
            flat, float(base), float(h), rg, sg, out
        )
    return out.reshape(np.shape(s))
