"""The irregularity profile r(x): random sample, extent window and local defect (abruptness).

r is positive where the rail surface lies lower (docs/model.md §3), x is the case's x [m]
(0 at the start of the approach zone). The steps, in order:

1. the random profile (trigonometric series of the spectrum, a function of the distance
   from the first bridge support, x − bridge start, so that the bridge sees the same
   profile whatever the approach length) or the measured profile (in the case's x);
2. the extent window: with 'everywhere' (default) none, the profile runs before, on and
   after the bridge; with 'bridge', 1 on the bridge and a raised-cosine fade to 0 *outside*
   each bridge end, over a length that keeps the fade no steeper than the profile's own
   r.m.s. slope (:func:`fade_length`);
3. the abruptness, a cosine dip of the given depth and length, added after the window at
   a centre found on the windowed profile (peak, valley, mean-level crossing) or given.

:func:`sampler` is the fast evaluator the solver uses: the same r(x), with the random part
read from a cached grid of values and slopes.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import CaseError
from ..model.case import Abruptness, Case, Irregularity
from . import _kernels
from .measured import interpolate_measured
from .spectra import band_limits, psd

__all__ = [
    "SEARCH_STEP",
    "TrigSeries",
    "abruptness_centre",
    "abruptness_shape",
    "extent_window",
    "fade_length",
    "profile",
    "sampler",
    "search_region",
    "trig_series",
]

SEARCH_STEP = 0.01
"""Grid step of the placement search [m] (finer when wavelength_min < 0.1 m: λmin/10)."""


@dataclass(frozen=True)
class TrigSeries:
    """The cosines of a random profile: r(x) = Σ amplitude_k·cos(wavenumber_k·x + phase_k).

    Attributes
    ----------
    wavenumber : numpy.ndarray
        Midpoint wavenumbers Ω_k of ``harmonics`` equal sub-bands [rad/m].
    spacing : float
        Sub-band width ΔΩ [rad/m].
    amplitude : numpy.ndarray
        a_k = √(2·S(Ω_k)·ΔΩ) [m].
    phase : numpy.ndarray
        φ_k, uniform on [0, 2π) from ``numpy.random.default_rng(seed)`` [rad].
    """

    wavenumber: np.ndarray
    spacing: float
    amplitude: np.ndarray
    phase: np.ndarray

    @property
    def variance(self) -> float:
        """Variance of the series over an infinite line, Σ a_k²/2 = Σ S(Ω_k)·ΔΩ [m²]."""
        return float(0.5 * np.sum(self.amplitude * self.amplitude))

    @property
    def slope_variance(self) -> float:
        """Variance of the slope dr/dx over an infinite line, Σ a_k²·Ω_k²/2 [-]."""
        return float(0.5 * np.sum((self.amplitude * self.wavenumber) ** 2))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """r at the positions x (1-D float64 array) [m]."""
        cr = self.amplitude * np.cos(self.phase)
        ci = self.amplitude * np.sin(self.phase)
        return _kernels.trig_series(
            np.ascontiguousarray(x, dtype=np.float64), self.wavenumber, self.spacing, cr, ci
        )

    def slope(self, x: np.ndarray) -> np.ndarray:
        """dr/dx at the positions x (1-D float64 array) [-]: Σ −a_k·Ω_k·sin(Ω_k·x + φ_k)."""
        cr = self.amplitude * np.cos(self.phase)
        ci = self.amplitude * np.sin(self.phase)
        return _kernels.trig_series(
            np.ascontiguousarray(x, dtype=np.float64), self.wavenumber, self.spacing,
            -self.wavenumber * ci, self.wavenumber * cr,
        )  # fmt: skip


def trig_series(irregularity: Irregularity) -> TrigSeries:
    r"""The trigonometric series that samples the irregularity's random spectrum.

    Parameters
    ----------
    irregularity : railcomfort.model.case.Irregularity
        Uses ``spectrum``, ``fra_class``, ``wavelength_min``, ``wavelength_max``,
        ``harmonics`` and ``seed``; 'none' gives zero amplitudes.

    Returns
    -------
    TrigSeries
        Read-only arrays; the same inputs always give bit-identical arrays.

    Raises
    ------
    railcomfort.errors.CaseError
        For 'measured' (it has no spectrum to sample).

    Notes
    -----
    .. math:: r(x) = \sum_{k=1}^{N} \sqrt{2 S(\Omega_k)\Delta\Omega}\,\cos(\Omega_k x + \phi_k),
              \quad \Omega_k = \Omega_1 + (k - \tfrac12)\Delta\Omega,
              \quad \Delta\Omega = \frac{\Omega_2 - \Omega_1}{N}

    with [Ω1, Ω2] = [2π/λmax, 2π/λmin] and φ_k = ``default_rng(seed).uniform(0, 2π, N)``.
    Its variance over a long line is Σ S(Ω_k)ΔΩ, the midpoint rule for ∫S dΩ.

    References
    ----------
    .. [1] M. Shinozuka, C.-M. Jan, "Digital simulation of random processes and its
       applications", J. Sound Vib. 25 (1972) 111–128.
    """
    if irregularity.spectrum == "measured":
        raise CaseError(
            "irregularity.spectrum", "a measured profile has no random series to sample", "measured"
        )
    return _series(
        irregularity.spectrum,
        irregularity.fra_class,
        irregularity.wavelength_min,
        irregularity.wavelength_max,
        irregularity.harmonics,
        irregularity.seed,
    )


@functools.lru_cache(maxsize=256)  # an ensemble's seeds (30 by default) and more
def _series(spectrum: str, fra_class: int, wl_min: float, wl_max: float, n: int, seed: int) -> TrigSeries:
    irr = Irregularity(spectrum=spectrum, fra_class=fra_class, wavelength_min=wl_min, wavelength_max=wl_max)
    lo, hi = band_limits(irr)
    dw = (hi - lo) / n
    omega = lo + (np.arange(n) + 0.5) * dw
    amplitude = np.sqrt(2.0 * psd(irr, omega) * dw)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, n)
    for a in (omega, amplitude, phase):
        a.setflags(write=False)
    return TrigSeries(omega, dw, amplitude, phase)


def extent_window(
    irregularity: Irregularity, x: np.ndarray | float, case: Case | None = None
) -> np.ndarray | float:
    r"""The extent window w(x) the random or measured profile is multiplied by [-].

    Parameters
    ----------
    irregularity : railcomfort.model.case.Irregularity
        Uses ``extent`` and ``taper_length``.
    x : array_like or float
        Positions [m].
    case : railcomfort.model.case.Case, optional
        For the bridge limits; without it the extent is treated as 'everywhere'.

    Returns
    -------
    numpy.ndarray or float
        1 everywhere for 'everywhere'; for 'bridge', with the bridge on [x_s, x_e] and
        T = :func:`fade_length`:

        .. math:: w = \begin{cases}
                  1 & x_s \le x \le x_e \\
                  \tfrac12\,(1 + \cos(\pi (x_s - x)/T)) & x_s - T < x < x_s \\
                  \tfrac12\,(1 + \cos(\pi (x - x_e)/T)) & x_e < x < x_e + T \\
                  0 & \text{otherwise}
                  \end{cases}

        continuous with a continuous slope. The fade lies off the bridge: the bridge
        carries the full profile.
    """
    xa = np.asarray(x, dtype=np.float64)
    if case is None or irregularity.extent == "everywhere":
        w = np.ones_like(xa)
    else:
        xs, xe = case.bridge_start, case.bridge_end
        taper = fade_length(irregularity, case)
        w = ((xa >= xs) & (xa <= xe)).astype(np.float64)
        if taper > 0.0:
            for d in (xs - xa, xa - xe):
                ramp = (d > 0.0) & (d < taper)
                w[ramp] = 0.5 * (1.0 + np.cos(math.pi * d[ramp] / taper))
    return float(w) if w.ndim == 0 else w


def fade_length(irregularity: Irregularity, case: Case | _Geometry) -> float:
    r"""Length of the fade outside each bridge end for extent 'bridge' [m].

    ``taper_length``, lengthened where needed so that the slope the fade adds,
    at most :math:`\pi\,r_{max}/(2T)`, is no larger than the profile's own r.m.s. slope
    :math:`\sigma_{r'}`: :math:`T \ge \pi\,r_{max}/(2\sigma_{r'})`, with
    :math:`r_{max} = 3\sigma_r` for a random profile (σ from the series) and the largest
    |r| on the bridge for a measured one (σ_r' from its differences). A flat profile
    needs no fade.
    """
    spectrum = irregularity.spectrum
    if spectrum == "none":
        return float(irregularity.taper_length)
    if spectrum == "measured":
        px = np.asarray(irregularity.profile.x, dtype=np.float64)  # type: ignore[union-attr]
        pr = np.asarray(irregularity.profile.r, dtype=np.float64)  # type: ignore[union-attr]
        on = (px >= case.bridge_start) & (px <= case.bridge_end)
        if on.sum() < 3:
            return float(irregularity.taper_length)
        rmax = float(np.max(np.abs(pr[on])))
        sigma_slope = float(np.sqrt(np.mean((np.diff(pr[on]) / np.diff(px[on])) ** 2)))
    else:
        ts = trig_series(irregularity)
        rmax, sigma_slope = 3.0 * math.sqrt(ts.variance), math.sqrt(ts.slope_variance)
    need = math.pi * rmax / (2.0 * sigma_slope) if sigma_slope > 0.0 else 0.0
    return float(max(irregularity.taper_length, need))


def abruptness_shape(abruptness: Abruptness, x: np.ndarray | float, centre: float) -> np.ndarray | float:
    r"""The local defect r_a(x) centred at ``centre`` [m].

    .. math:: r_a(x) = \frac{d}{2}\Big(1 - \cos\frac{2\pi(x - x_0 + L/2)}{L}\Big)
              \quad \text{for } |x - x_0| \le L/2, \text{ else } 0

    with d = ``abruptness.depth`` [m] (> 0 a dip: the rail lower) and L = ``abruptness.length``
    [m]; r_a(x0) = d, and r_a and its slope vanish at both ends.
    """
    xa = np.asarray(x, dtype=np.float64)
    length = abruptness.length
    u = xa - centre + 0.5 * length
    inside = (u >= 0.0) & (u <= length)
    r = np.zeros_like(u)
    ui = u[inside]  # the cosine only where the defect is (a run's wheels spend most steps elsewhere)
    r[inside] = 0.5 * abruptness.depth * (1.0 - np.cos(2.0 * math.pi * ui / length))
    return float(r) if r.ndim == 0 else r


def search_region(irregularity: Irregularity, case: Case) -> tuple[float, float]:
    """Where a 'peak' / 'valley' / 'middle' defect centre may lie [m].

    The bridge minus half the defect length at each end (the fade of extent 'bridge' lies
    off the bridge). An empty region (a bridge shorter than the defect) is returned as
    lo > hi; the defect then goes to the bridge centre.
    """
    margin = 0.5 * irregularity.abruptness.length
    return case.bridge_start + margin, case.bridge_end - margin


def abruptness_centre(irregularity: Irregularity, case: Case) -> float:
    """Centre x0 of the abruptness on the bridge [m].

    Parameters
    ----------
    irregularity : railcomfort.model.case.Irregularity
        Uses ``abruptness`` and, for the search, the profile settings.
    case : railcomfort.model.case.Case
        For the bridge limits.

    Returns
    -------
    float
        'position': ``abruptness.position``. Otherwise found on the windowed profile
        without the defect, sampled every :data:`SEARCH_STEP` over the bridge:

        - 'peak': the grid point of maximum r in the :func:`search_region` (r > 0 is the
          rail lower, so this is the deepest point of the rail surface);
        - 'valley': the grid point of minimum r in the search region;
        - 'middle': the mean-level crossing (r − mean of r over the whole bridge = 0,
          located by linear interpolation between grid points) nearest the bridge
          centre; with no crossing, the point closest to the mean level.

        A flat profile (spectrum 'none') or an empty search region gives the bridge centre.
        The result does not depend on the depth.
    """
    ab = irregularity.abruptness
    if ab.placement == "position":
        return float(ab.position)  # type: ignore[arg-type]  # the schema requires it for 'position'
    geometry = _Geometry(case.bridge_start, case.bridge_end, case.line_length)
    if irregularity.spectrum == "measured":
        return _centre(irregularity, geometry)
    it = irregularity
    key = (it.spectrum, it.fra_class, it.wavelength_min, it.wavelength_max, it.harmonics, it.seed)
    key += (it.extent, it.taper_length, ab.placement, ab.length)
    return _centre_cached(key, tuple(geometry))


def profile(
    irregularity: Irregularity, x: np.ndarray | float, *, case: Case | None = None
) -> np.ndarray | float:
    """The vertical irregularity r(x) [m], positive where the rail surface lies lower.

    Parameters
    ----------
    irregularity : railcomfort.model.case.Irregularity
        The case's ``irregularity`` section.
    x : array_like or float
        Positions along the track [m], the case's x; any shape, finite.
    case : railcomfort.model.case.Case, optional
        Needed for extent 'bridge' (without it the extent is 'everywhere'), for placing an
        abruptness other than at 'position', and for the coverage check of a measured
        profile.

    Returns
    -------
    numpy.ndarray or float
        r(x) [m], same shape as x (a float for a scalar input).

    Raises
    ------
    railcomfort.errors.ProfileError
        A measured profile that is not finite or increasing, or does not cover the bridge
        (extent 'bridge') or the whole line 0…line_length (extent 'everywhere'); without a
        case, the requested x range.
    railcomfort.errors.CaseError
        An abruptness with depth ≠ 0 placed by 'peak'/'valley'/'middle' and no case.

    Notes
    -----
    r = w(x)·r_0(x) + r_a(x) with r_0 the random (:func:`trig_series`) or measured
    profile (linear interpolation; beyond the data, outside the needed range, the end
    values are held), w the :func:`extent_window` and r_a the :func:`abruptness_shape` at
    :func:`abruptness_centre`. Same irregularity section, same x: bit-identical r, and r
    at a point does not depend on the other points asked for.
    """
    xa = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(xa)):
        raise ValueError("x must be finite positions [m]")
    flat = xa.ravel()
    r = _windowed(irregularity, flat, case)
    ab = irregularity.abruptness
    if ab.depth != 0.0:
        if case is None and ab.placement != "position":
            raise CaseError(
                "irregularity.abruptness.placement",
                f"placing the abruptness at the {ab.placement!r} of the profile needs the bridge limits; "
                "pass case=... (or use placement 'position')",
                ab.placement,
            )
        centre = float(ab.position) if case is None else abruptness_centre(irregularity, case)  # type: ignore[arg-type]
        r = r + abruptness_shape(ab, flat, centre)
    r = r.reshape(xa.shape)
    return float(r) if r.ndim == 0 else r


# --------------------------------------------------------------------------- internals


class _Geometry(NamedTuple):
    """The bridge limits of a case [m]: all the profile needs of it (duck-types as a Case)."""

    bridge_start: float
    bridge_end: float
    line_length: float

    @property
    def bridge_length(self) -> float:
        return self.bridge_end - self.bridge_start


def _windowed(irregularity: Irregularity, x: np.ndarray, case: Case | _Geometry | None) -> np.ndarray:
    """w(x)·r_0(x) on a 1-D array x."""
    spectrum = irregularity.spectrum
    if spectrum == "none":
        return np.zeros_like(x)
    if spectrum == "measured":
        if case is None:
            needed = (float(x.min()), float(x.max())) if x.size else (math.inf, -math.inf)
        elif irregularity.extent == "bridge":
            needed = (case.bridge_start, case.bridge_end)
        else:
            needed = (0.0, case.line_length)
        r = interpolate_measured(irregularity.profile, x, needed)  # type: ignore[arg-type]
    else:
        origin = 0.0 if case is None else case.bridge_start
        r = trig_series(irregularity)(x - origin)
    if case is not None and irregularity.extent == "bridge":
        r = r * extent_window(irregularity, x, case)
    return r


@functools.lru_cache(maxsize=4096)  # seeds × placements × lengths of a study: 30 × 3 in the seed study
def _centre_cached(key: tuple, geometry: tuple[float, float, float]) -> float:
    spectrum, fra_class, wl_min, wl_max, n, seed, extent, taper, placement, length = key
    irr = Irregularity(
        spectrum=spectrum,
        fra_class=fra_class,
        wavelength_min=wl_min,
        wavelength_max=wl_max,
        harmonics=n,
        seed=seed,
        extent=extent,
        taper_length=taper,
        abruptness={"placement": placement, "length": length},
    )
    return _centre(irr, _Geometry(*geometry))


def _centre(irregularity: Irregularity, case: Case | _Geometry) -> float:
    ab = irregularity.abruptness
    xs, xe = case.bridge_start, case.bridge_end
    mid = 0.5 * (xs + xe)
    lo, hi = search_region(irregularity, case)
    if lo > hi:
        return mid
    step = min(SEARCH_STEP, irregularity.wavelength_min / 10.0)
    grid = np.linspace(xs, xe, math.ceil((xe - xs) / step) + 1)
    r = _windowed(irregularity, grid, case)
    inside = np.flatnonzero((grid >= lo) & (grid <= hi))
    if inside.size == 0:
        return mid
    g, v = grid[inside], r[inside]
    if np.ptp(v) == 0.0:
        return float(np.clip(mid, lo, hi))
    if ab.placement == "peak":
        return float(g[np.argmax(v)])
    if ab.placement == "valley":
        return float(g[np.argmin(v)])
    d = v - np.mean(r)
    cross = np.flatnonzero((d[:-1] == 0.0) | (d[:-1] * d[1:] < 0.0))
    if cross.size == 0:
        i = np.flatnonzero(np.abs(d) == np.abs(d).min())
        return float(g[i[np.argmin(np.abs(g[i] - mid))]])
    d0, d1 = d[cross], d[cross + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(d0 == 0.0, 0.0, d0 / (d0 - d1))
    roots = g[cross] + t * (g[cross + 1] - g[cross])
    return float(roots[np.argmin(np.abs(roots - mid))])


# --------------------------------------------------------------------------- fast sampler

GRID_BLOCK = 50.0
"""Length of one cached block of the sampler's grid [m]."""

_BLOCKS: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
_MAX_BLOCKS = 1024  # 13 MB at the defaults: an ensemble's 30 seeds over a whole line and lead-in
GRID_POINTS_PER_WAVELENGTH = 16
"""Grid points per shortest wavelength of the sampler: cubic Hermite between exact values and
slopes errs by at most (Ω·h)⁴/384 of a wave's amplitude, 1.6e-6 σ for the paper example (1.5e-8 m)."""


def _block(series_key: tuple, series: TrigSeries, b: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    key = (*series_key, b)
    hit = _BLOCKS.get(key)
    if hit is None:
        n = int(round(GRID_BLOCK / h))
        s = b * GRID_BLOCK + h * np.arange(n)
        hit = (series(s), series.slope(s))
        if len(_BLOCKS) >= _MAX_BLOCKS:
            _BLOCKS.pop(next(iter(_BLOCKS)))
        _BLOCKS[key] = hit
    return hit


def sampler(case: Case):
    """A fast evaluator of the case's r(x) [m]: ``sampler(case)(x)`` equals ``profile(..., case=case)``.

    The random series is sampled once per irregularity in cached blocks of
    :data:`GRID_BLOCK` metres (values and exact slopes every λmin/16) and evaluated between
    grid points by cubic Hermite interpolation, whose error (Ω·h)⁴/384 is below 6e-5 of the
    shortest wave's amplitude (1.6e-6 of the profile's σ for FRA over 1–50 m, tested); the
    extent window and the abruptness are applied exactly, as
    :func:`profile` does. Measured and flat profiles go through :func:`profile` directly.
    A sweep over speeds, seeds' neighbours or lead-in lengths reuses the blocks it shares.
    """
    irr = case.irregularity
    if irr.spectrum in ("none", "measured"):
        return lambda x: np.asarray(profile(irr, x, case=case), dtype=float)
    series = trig_series(irr)
    series_key = (
        irr.spectrum,
        irr.fra_class,
        irr.wavelength_min,
        irr.wavelength_max,
        irr.harmonics,
        irr.seed,
    )
    h = GRID_BLOCK / math.ceil(GRID_BLOCK * GRID_POINTS_PER_WAVELENGTH / irr.wavelength_min)
    origin = case.bridge_start
    centre = abruptness_centre(irr, case) if irr.abruptness.depth != 0.0 else None

    def evaluate(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        s = x - origin
        b0 = int(math.floor(float(s.min()) / GRID_BLOCK))
        b1 = int(math.floor(float(s.max()) / GRID_BLOCK)) + 1  # one block past the end for the last interval
        parts = [_block(series_key, series, b, h) for b in range(b0, b1 + 1)]
        rg = np.concatenate([p[0] for p in parts])
        sg = np.concatenate([p[1] for p in parts])
        r = _kernels.hermite(s, b0 * GRID_BLOCK, h, rg, sg)
        if irr.extent == "bridge":
            r = r * extent_window(irr, x, case)
        if centre is not None:
            r = r + abruptness_shape(irr.abruptness, x, centre)
        return r

    return evaluate
