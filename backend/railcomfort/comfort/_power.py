"""The weighted power of a record's spectrum over some of its lines, P = Σ w·|X|²: what the
quadratic spectral indices (Sperling's filter form, the ISO 2631 Wk r.m.s.) read of a record."""

from __future__ import annotations

import numpy as np


def line_power(spectrum: np.ndarray, lines: slice, weights: np.ndarray) -> np.ndarray:
    """P = Σ_k w_k·|X_k|² over the ``lines`` of ``spectrum`` (rfft lines along axis 0; (L,) or
    (L, k) for k records), ``weights`` one per line [-]: a 0-d or (k,) array [X's unit²]."""
    x = spectrum[lines]
    shape = (-1,) + (1,) * (spectrum.ndim - 1)
    return np.sum((x.real**2 + x.imag**2) * weights.reshape(shape), axis=0)
