"""Running r.m.s., MTVV, VDV (ISO 2631-1 §6.3) and EN 12299 continuous comfort Cc_z.

All of them work on a weighted acceleration history (see :mod:`.weighting`); the functions
that take a raw record weight it first (Wk for MTVV and VDV, Wb for Cc_z).
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import as_record, check_positive
from .weighting import wb_weighted, wk_weighted

__all__ = [
    "CONTINUOUS_COMFORT_SECONDS",
    "MTVV_SECONDS",
    "NMV_BLOCK_SECONDS",
    "NMV_BLOCKS",
    "block_rms",
    "continuous_comfort",
    "continuous_comfort_percentiles",
    "mtvv",
    "nmv_vertical",
    "running_rms",
    "vdv",
]

MTVV_SECONDS = 1.0
"""Integration time τ of the running r.m.s. behind MTVV, ISO 2631-1 §6.3.1 [s]."""

CONTINUOUS_COMFORT_SECONDS = 5.0
"""Integration time τ of the continuous comfort Cc, EN 12299 [s]."""

NMV_BLOCK_SECONDS = 5.0
"""Length of the blocks of the mean comfort N_MV, EN 12299 [s]."""

NMV_BLOCKS = 60
"""Blocks in one N_MV evaluation, EN 12299 (60 × 5 s = 5 min) [-]."""

NMV_FACTOR = 6.0
"""Factor of the mean comfort formula N_MV = 6·√(…), EN 12299 [s²/m]."""


def running_rms(signal: np.ndarray, dt: float, tau: float = MTVV_SECONDS) -> tuple[np.ndarray, np.ndarray]:
    r"""Running r.m.s. with linear integration over the last ``tau`` seconds.

    Parameters
    ----------
    signal : array_like
        A (weighted) acceleration history [m/s²]; 1-D, >= 2 samples, finite.
    dt : float
        Sample interval [s], > 0.
    tau : float
        Integration time [s], > 0 (1 s for MTVV, 5 s for Cc).

    Returns
    -------
    time : numpy.ndarray
        Time of the last sample of each window from the record's start, n·Δt [s].
    rms : numpy.ndarray
        The running r.m.s. [m/s²]; both arrays are empty when the record is shorter than
        ``tau`` (fewer than m = round(τ/Δt) samples).

    Notes
    -----
    ISO 2631-1:1997 §6.3.1, eq. (2), linear integration, evaluated at every sample n ≥ m − 1:

    .. math::

        a_w(t_n) = \sqrt{\frac{1}{m}\sum_{i=n-m+1}^{n} a_i^2}, \qquad m = \mathrm{round}(\tau/\Delta t)

    (the rectangle rule of (1/τ)∫_{t−τ}^{t} a² dt), computed by a cumulative sum.

    References
    ----------
    .. [1] ISO 2631-1:1997, clause 6.3.1 (running r.m.s. method).
    """
    x = as_record("signal", signal)
    step = check_positive("dt", dt, "s")
    m = window_samples(check_positive("tau", tau, "s"), step)
    if x.size < m:
        return np.zeros(0), np.zeros(0)
    return np.arange(m - 1, x.size) * step, running_rms_columns(x, m)


def window_samples(seconds: float, dt: float) -> int:
    """Samples in a running or block window of ``seconds`` at ``dt`` [s]: m = round(τ/Δt), at least 1."""
    return max(1, round(seconds / dt))


def running_rms_columns(x: np.ndarray, m: int) -> np.ndarray:
    """The running r.m.s. over the last ``m`` samples along axis 0 of ``x`` [m/s²]: (N,) gives
    (N − m + 1,), (N, k) records as columns give (N − m + 1, k) with each column what its record
    gives alone (the same operations in the same order). The one home of the arithmetic of
    :func:`running_rms`; ``x`` is not checked here and must hold at least m samples."""
    shape = (x.shape[0] + 1,) + x.shape[1:]
    cumulative = np.zeros(shape, order="F")
    np.cumsum(x * x, axis=0, out=cumulative[1:])
    power = (cumulative[m:] - cumulative[:-m]) / m
    return np.sqrt(np.clip(power, 0.0, None, out=power), out=power)


def mtvv_columns(aw: np.ndarray, dt: float) -> np.ndarray:
    """MTVV of each Wk-weighted record along axis 0 of ``aw`` (0-d or (k,); NaN for a record shorter
    than 1 s): the arithmetic of :func:`mtvv`, unchecked."""
    m = window_samples(MTVV_SECONDS, dt)
    if aw.shape[0] < m:
        return np.full(aw.shape[1:], np.nan)
    return running_rms_columns(aw, m).max(axis=0)


def vdv_columns(aw: np.ndarray, dt: float) -> np.ndarray:
    """VDV of each Wk-weighted record along axis 0 of ``aw`` (0-d or (k,)): the arithmetic of
    :func:`vdv`, unchecked."""
    square = aw * aw  # a⁴ as (a²)²: numpy's aw**4 calls pow() per sample, 15× slower
    return (dt * np.sum(square * square, axis=0)) ** 0.25


def block_rms_columns(x: np.ndarray, m: int) -> np.ndarray:
    """r.m.s. of each whole block of ``m`` samples along axis 0 of ``x``: (N,) gives (N // m,),
    (N, k) gives (N // m, k), each column what its record gives alone. The arithmetic of
    :func:`block_rms`, unchecked."""
    count = x.shape[0] // m
    if x.ndim == 1:
        return np.sqrt(np.mean(x[: count * m].reshape(count, m) ** 2, axis=1))
    return np.stack([block_rms_columns(np.ascontiguousarray(x[:, j]), m) for j in range(x.shape[1])], axis=1)


def nmv_vertical_columns(aw: np.ndarray, dt: float) -> np.ndarray:
    """6·P95 of the 5 s block r.m.s. values of each Wb-weighted record along axis 0 of ``aw``
    (0-d or (k,); NaN for a record without a whole block): the arithmetic of :func:`nmv_vertical`,
    unchecked."""
    blocks = block_rms_columns(aw, window_samples(NMV_BLOCK_SECONDS, dt))
    if blocks.shape[0] == 0:
        return np.full(aw.shape[1:], np.nan)
    return NMV_FACTOR * np.percentile(blocks, 95.0, axis=0)


def mtvv(acceleration: np.ndarray, dt: float, *, weighted: bool = False) -> float | None:
    r"""Maximum transient vibration value MTVV [m/s²] (ISO 2631-1 §6.3.1).

    Parameters
    ----------
    acceleration : array_like
        Vertical acceleration record [m/s²]; Wk-weighted here first unless ``weighted``.
    dt : float
        Sample interval [s], > 0.
    weighted : bool
        True when ``acceleration`` is already Wk-weighted.

    Returns
    -------
    float or None
        max_t a_w(t) of the 1 s running r.m.s.; None for a record shorter than 1 s.

    Notes
    -----
    MTVV = max a_w(t₀), a_w(t₀) = [(1/τ)∫_{t₀−τ}^{t₀} a_w(t)² dt]^{1/2}, τ = 1 s. ISO 2631-1
    §6.3.3: the basic r.m.s. method may underestimate shocks when MTVV/a_w > 1.5.

    References
    ----------
    .. [1] ISO 2631-1:1997, clauses 6.3.1 and 6.3.3.
    """
    aw = as_record("acceleration", acceleration) if weighted else wk_weighted(acceleration, dt)
    value = float(mtvv_columns(aw, check_positive("dt", dt, "s")))
    return value if math.isfinite(value) else None


def vdv(acceleration: np.ndarray, dt: float, *, weighted: bool = False) -> float:
    r"""Fourth-power vibration dose value VDV [m/s^1.75] (ISO 2631-1 §6.3.2).

    Parameters
    ----------
    acceleration : array_like
        Vertical acceleration record [m/s²]; Wk-weighted here first unless ``weighted``.
    dt : float
        Sample interval [s], > 0.
    weighted : bool
        True when ``acceleration`` is already Wk-weighted.

    Returns
    -------
    float
        VDV [m/s^1.75].

    Notes
    -----
    .. math::

        VDV = \Bigl(\int_0^T a_w(t)^4\, dt\Bigr)^{1/4} \approx \Bigl(\Delta t \sum a_{w,n}^4\Bigr)^{1/4}

    For a sine of weighted amplitude A over T seconds, VDV = A·(3T/8)^{1/4}. ISO 2631-1
    §6.3.3: the basic method may underestimate shocks when VDV/(a_w·T^{1/4}) > 1.75.

    References
    ----------
    .. [1] ISO 2631-1:1997, clauses 6.3.2 and 6.3.3.
    """
    step = check_positive("dt", dt, "s")
    aw = as_record("acceleration", acceleration) if weighted else wk_weighted(acceleration, step)
    return float(vdv_columns(aw, step))


def continuous_comfort(
    acceleration: np.ndarray, dt: float, *, weighted: bool = False, variant: str = "en12299"
) -> tuple[np.ndarray, np.ndarray]:
    r"""EN 12299 vertical continuous comfort Cc_z(t) [m/s²].

    Parameters
    ----------
    acceleration : array_like
        Vertical floor acceleration record [m/s²]; Wb-weighted here first unless ``weighted``.
    dt : float
        Sample interval [s], > 0.
    weighted : bool
        True when ``acceleration`` is already Wb-weighted.
    variant : str
        Wb constants (see :data:`~railcomfort.comfort.WB_VARIANTS`).

    Returns
    -------
    time : numpy.ndarray
        End of each 5 s window from the record's start [s].
    cc : numpy.ndarray
        Cc_z(t) [m/s²]; empty for a record shorter than 5 s.

    Notes
    -----
    .. math::

        C_{c,z}(t) = \sqrt{\frac{1}{\tau}\int_{t-\tau}^{t} \bigl(a_z^{W_b}(u)\bigr)^2 du},
        \qquad \tau = 5\ \mathrm{s},

    evaluated at every sample (:func:`running_rms`). EN 12299 rates it: < 0.20 very
    comfortable, 0.20–0.30 comfortable, 0.30–0.40 medium, >= 0.40 less comfortable [m/s²].

    References
    ----------
    .. [1] EN 12299:2009, Railway applications - Ride comfort for passengers - Measurement
       and evaluation, clause on continuous comfort.
    """
    step = check_positive("dt", dt, "s")
    aw = (
        as_record("acceleration", acceleration)
        if weighted
        else wb_weighted(acceleration, step, variant=variant)
    )
    return running_rms(aw, step, CONTINUOUS_COMFORT_SECONDS)


def continuous_comfort_percentiles(
    acceleration: np.ndarray,
    dt: float,
    *,
    weighted: bool = False,
    percentiles: tuple[float, ...] = (50.0, 95.0),
) -> dict[str, float | None]:
    """P50/P95 (and max) of Cc_z(t) over the record [m/s²]; None for a record shorter than 5 s.

    Percentiles by linear interpolation between order statistics (numpy's default, type 7)
    over the Cc_z values at every sample. Keys ``"p50"``, ``"p95"`` (one per requested
    percentile, ``f"p{q:g}"``) and ``"max"``.
    """
    _, cc = continuous_comfort(acceleration, dt, weighted=weighted)
    out: dict[str, float | None] = {}
    for q in percentiles:
        out[f"p{q:g}"] = float(np.percentile(cc, q)) if cc.size else None
    out["max"] = float(cc.max()) if cc.size else None
    return out


def block_rms(signal: np.ndarray, dt: float, block: float = NMV_BLOCK_SECONDS) -> np.ndarray:
    """r.m.s. of each whole, non-overlapping block of ``block`` seconds [m/s²] (a short tail is dropped)."""
    x = as_record("signal", signal)
    step = check_positive("dt", dt, "s")
    return block_rms_columns(x, window_samples(check_positive("block", block, "s"), step))


def nmv_vertical(acceleration: np.ndarray, dt: float, *, weighted: bool = False) -> float | None:
    r"""The vertical term of the EN 12299 mean comfort, 6·a_ZP95^Wb [-].

    Parameters
    ----------
    acceleration : array_like
        Vertical floor acceleration record [m/s²]; Wb-weighted here first unless ``weighted``.
    dt : float
        Sample interval [s], > 0.
    weighted : bool
        True when ``acceleration`` is already Wb-weighted.

    Returns
    -------
    float or None
        6·P95 of the 5 s block r.m.s. values of a_z^Wb; None when the record holds no
        whole 5 s block.

    Notes
    -----
    EN 12299's standard method for the mean comfort, seated or standing, is

    .. math::

        N_{MV} = 6\sqrt{(a_{XP95}^{W_d})^2 + (a_{YP95}^{W_d})^2 + (a_{ZP95}^{W_b})^2}

    with a_P95 the 95th percentile of 60 consecutive 5 s r.m.s. values (5 min). This model
    has no longitudinal or lateral motion, so only the vertical term 6·a_ZP95^Wb is
    computed; it is a lower bound on N_MV, **not** N_MV. The record is also much shorter
    than 5 min, so P95 is taken over the whole 5 s blocks it has (type-7 percentile).

    References
    ----------
    .. [1] EN 12299:2009, Railway applications - Ride comfort for passengers - Measurement
       and evaluation, mean comfort standard method.
    """
    step = check_positive("dt", dt, "s")
    aw = as_record("acceleration", acceleration) if weighted else wb_weighted(acceleration, step)
    value = float(nmv_vertical_columns(aw, step))
    return value if math.isfinite(value) else None
