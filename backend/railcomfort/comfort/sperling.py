"""Sperling ride index Wz (vertical), in its peak (spectral-line) form and its filter form.

Both forms work on the discrete Fourier transform of the whole, mean-removed record: a
simulation record is short and transient, so no averaging (Welch) and no window is used,
and the spectrum keeps the record's variance exactly (Parseval).
"""

from __future__ import annotations

import functools
from typing import Literal

import numpy as np

from ._power import line_power
from ._validation import as_frequency, as_record, check_positive

__all__ = [
    "M_TO_CM",
    "SPERLING_METHODS",
    "filter_form_lines",
    "one_sided_amplitude",
    "one_sided_psd",
    "sperling",
    "sperling_filter_from_power",
    "sperling_filter_weighting",
    "sperling_frequency_factor",
    "sperling_from_spectrum",
]

SPERLING_METHODS: tuple[str, ...] = ("filter", "peak")
"""Names accepted by ``sperling(..., method=...)``."""

M_TO_CM = 100.0
"""cm per m: Sperling's constants are for accelerations in cm/s² [cm/m]."""
_FILTER_EXPONENT = 6.67
_PEAK_COEFFICIENT = 0.896
# Spectral lines at the band edges are kept when they miss the edge by rounding only.
_EDGE_TOLERANCE = 1e-9


def sperling_filter_weighting(f: np.ndarray | float) -> np.ndarray | float:
    r"""Sperling vertical frequency weighting B(f) of the filter form.

    Parameters
    ----------
    f : array_like or float
        Frequency [Hz], finite and >= 0.

    Returns
    -------
    numpy.ndarray or float
        Weighting B(f) [-] (a float for a scalar input).

    Notes
    -----
    .. math::

        B(f) = 0.588 \sqrt{\frac{1.911 f^2 + (0.25 f^2)^2}
                                  {(1 - 0.2777 f^2)^2 + (1.563 f - 0.0368 f^3)^2}}

    B(2 Hz) = 0.6101.

    References
    ----------
    .. [1] E. Sperling, C. Betzhold, "Beitrag zur Beurteilung des Fahrkomforts in
       Schienenfahrzeugen", Glasers Annalen 80 (1956).
    .. [2] railcomfort documentation, docs/comfort.md.
    """
    freq = as_frequency("f", f)
    f2 = freq * freq
    numerator = 1.911 * f2 + (0.25 * f2) ** 2
    denominator = (1.0 - 0.2777 * f2) ** 2 + (1.563 * freq - 0.0368 * f2 * freq) ** 2
    weighting = 0.588 * np.sqrt(numerator / denominator)
    return float(weighting) if weighting.ndim == 0 else weighting


def sperling_frequency_factor(f: np.ndarray | float) -> np.ndarray | float:
    r"""Sperling frequency correction factor F(f) of the peak (spectral-line) form.

    Parameters
    ----------
    f : array_like or float
        Frequency [Hz], finite and >= 0.

    Returns
    -------
    numpy.ndarray or float
        Factor F(f) [-] (a float for a scalar input).

    Notes
    -----
    .. math::

        F(f) = \begin{cases}
            0.325 f^2 & 0.5 \le f < 5.9\ \mathrm{Hz} \\
            400 / f^2 & 5.9 \le f < 20\ \mathrm{Hz} \\
            1         & f \ge 20\ \mathrm{Hz}
        \end{cases}

    The tabled law starts at 0.5 Hz; below it the 0.325 f² branch is continued (the
    default band of :func:`sperling` starts at 0.5 Hz, so this only matters for a
    lower ``f_min``).

    References
    ----------
    .. [1] E. Sperling, C. Betzhold, Glasers Annalen 80 (1956).
    .. [2] GB/T 5599-1985, Railway vehicles - specification for evaluation the dynamic
       performance and accreditation test.
    """
    freq = as_frequency("f", f)
    with np.errstate(divide="ignore"):
        factor = np.where(freq < 5.9, 0.325 * freq**2, np.where(freq < 20.0, 400.0 / freq**2, 1.0))
    return float(factor) if factor.ndim == 0 else factor


def one_sided_psd(signal: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    r"""One-sided periodogram of the whole mean-removed record.

    Parameters
    ----------
    signal : array_like
        Samples, 1-D, >= 2, finite [u].
    dt : float
        Sample interval [s], > 0.

    Returns
    -------
    frequency : numpy.ndarray
        Spectral lines k/(N·dt), k = 0 … N//2 [Hz].
    psd : numpy.ndarray
        One-sided power spectral density [u²/Hz].

    Notes
    -----
    With X_k the DFT of the mean-removed record x_n (n = 0 … N−1),

    .. math::

        G_k = c_k \frac{|X_k|^2 \Delta t}{N}, \qquad
        c_k = 1 \text{ at } k = 0 \text{ and (even } N) \ k = N/2, \quad c_k = 2 \text{ otherwise,}

    a rectangular-window, single-segment periodogram, so that
    ``sum(G) · Δf = mean((x − mean x)²)`` exactly (Parseval), Δf = 1/(N·Δt).

    References
    ----------
    .. [1] J. S. Bendat, A. G. Piersol, Random Data, 4th ed., Wiley, 2010, section 11.5.
    """
    x = as_record("signal", signal)
    step = check_positive("dt", dt, "s")
    spectrum = np.fft.rfft(x - x.mean())
    n = x.size
    psd = np.abs(spectrum) ** 2 * (step / n)
    psd[1 : (n + 1) // 2] *= 2.0
    return np.fft.rfftfreq(n, step), psd


def one_sided_amplitude(signal: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    r"""Single-sided amplitude spectrum of the whole mean-removed record.

    Parameters
    ----------
    signal : array_like
        Samples, 1-D, >= 2, finite [u].
    dt : float
        Sample interval [s], > 0.

    Returns
    -------
    frequency : numpy.ndarray
        Spectral lines k/(N·dt), k = 0 … N//2 [Hz].
    amplitude : numpy.ndarray
        Amplitude of each line [u]: a sine A·sin(2πf_k t) on a line gives A there.

    Notes
    -----
    .. math::

        A_k = c_k \frac{|X_k|}{N}, \qquad c_k = 1 \text{ at } k = 0 \text{ and (even } N)
        \ k = N/2, \quad c_k = 2 \text{ otherwise.}

    References
    ----------
    .. [1] J. S. Bendat, A. G. Piersol, Random Data, 4th ed., Wiley, 2010, section 11.2.
    """
    x = as_record("signal", signal)
    step = check_positive("dt", dt, "s")
    n = x.size
    amplitude = np.abs(np.fft.rfft(x - x.mean())) / n
    amplitude[1 : (n + 1) // 2] *= 2.0
    return np.fft.rfftfreq(n, step), amplitude


def sperling(
    acceleration: np.ndarray,
    dt: float,
    method: Literal["filter", "peak"] = "filter",
    f_min: float = 0.5,
    f_max: float = 40.0,
) -> float:
    r"""Sperling ride index Wz for vertical vibration.

    Parameters
    ----------
    acceleration : array_like
        Vertical acceleration record, already cut to the evaluation window [m/s²];
        1-D, >= 2 samples, finite. Converted to cm/s² internally; the mean is removed.
    dt : float
        Sample interval [s], > 0.
    method : {"filter", "peak"}
        ``"filter"``: the weighted-PSD (filter) form; ``"peak"``: the spectral-line
        (peak) form. See Notes.
    f_min, f_max : float
        Evaluation band [Hz], 0 < f_min < f_max. Lines inside [f_min, f_max] (both ends
        included) count; lines above the Nyquist frequency 1/(2·dt) do not exist, so the
        band is cut there silently.

    Returns
    -------
    float
        Wz [-]; exactly 0.0 for a constant record.

    Raises
    ------
    ValueError
        For a bad record, dt, method or band.

    Notes
    -----
    Spectra come from the DFT of the whole mean-removed record, no window, no
    averaging (see :func:`one_sided_psd`, :func:`one_sided_amplitude`); the spectral
    lines are f_k = k/(N·Δt).

    Filter form, with G_a the one-sided acceleration PSD [(cm/s²)²/Hz] and B(f) from
    :func:`sperling_filter_weighting`, the integral being the rectangle sum over the
    lines in the band (exact for the periodogram, by Parseval):

    .. math::

        W_z = \Bigl(2 \int_{f_{min}}^{f_{max}} G_a(f) B(f)^2\, df\Bigr)^{1/6.67}

    Peak form, with A_i the single-sided amplitude of line i [cm/s²] and F(f) from
    :func:`sperling_frequency_factor`:

    .. math::

        W_{z,i} = 0.896 \Bigl(\frac{A_i^3 F(f_i)}{f_i}\Bigr)^{0.1}, \qquad
        W_z = \Bigl(\sum_i W_{z,i}^{10}\Bigr)^{0.1}
            = 0.896 \Bigl(\sum_i \frac{A_i^3 F(f_i)}{f_i}\Bigr)^{0.1}

    For a 0.5 m/s², 2 Hz sine on a spectral line the filter form gives 2.787 and the
    peak form 2.775. The filter form keeps the record's energy whatever the record
    length (a 2 Hz sine over a non-whole number of periods still gives 2.77-2.79); the
    peak form depends on the spectral resolution: leakage of an off-line sine spreads its
    amplitude over several lines (Wz a few % low), and for a broadband record
    Σ A_i³ scales as N^(-1/2), so Wz falls slowly as the record lengthens.

    References
    ----------
    .. [1] E. Sperling, C. Betzhold, "Beitrag zur Beurteilung des Fahrkomforts in
       Schienenfahrzeugen", Glasers Annalen 80 (1956).
    .. [2] GB/T 5599-1985, Railway vehicles - specification for evaluation the dynamic
       performance and accreditation test.
    .. [3] railcomfort documentation, docs/comfort.md.
    """
    record = as_record("acceleration", acceleration) * M_TO_CM
    step = check_positive("dt", dt, "s")
    if method not in SPERLING_METHODS:
        raise ValueError(f"method must be one of {', '.join(map(repr, SPERLING_METHODS))}, got {method!r}")
    low = check_positive("f_min", f_min, "Hz")
    high = check_positive("f_max", f_max, "Hz")
    if not high > low:
        raise ValueError(f"f_max must be > f_min = {low} Hz, got {high}")
    if np.all(record == record[0]):
        # Removing the mean of a constant record can leave rounding noise; its index is 0.
        return 0.0
    spectrum = np.fft.rfft(record - record.mean())
    return float(sperling_from_spectrum(spectrum, record.size, step, method, low, high))


def sperling_from_spectrum(
    spectrum: np.ndarray,
    n: int,
    dt: float,
    method: str = "filter",
    f_min: float = 0.5,
    f_max: float = 40.0,
) -> np.ndarray:
    """Wz from ``spectrum`` = rfft of the mean-removed record(s) [cm/s²], along axis 0.

    The one home of both forms' arithmetic (Notes of :func:`sperling`): ``spectrum`` is
    (N//2 + 1,) for one record or (N//2 + 1, k) for k records of N samples at ``dt`` [s];
    returns Wz [-] as a 0-d or (k,) array. Arguments are not checked here.
    """
    if method == "filter":
        band, weights = filter_form_lines(n, dt, f_min, f_max)
        return sperling_filter_from_power(line_power(spectrum, band, weights), n, dt)
    band, double, weight = _lines(n, dt, method, f_min, f_max)
    in_band = spectrum[band]
    power = in_band.real**2 + in_band.imag**2
    shape = (-1,) + (1,) * (spectrum.ndim - 1)
    amplitude = np.sqrt(power) / n * double.reshape(shape)
    return _PEAK_COEFFICIENT * np.sum(amplitude**3 * weight.reshape(shape), axis=0) ** 0.1


@functools.lru_cache(maxsize=64)
def filter_form_lines(n: int, dt: float, f_min: float = 0.5, f_max: float = 40.0) -> tuple[slice, np.ndarray]:
    """The spectral lines of the filter form for an n-sample record at ``dt`` [s] (a slice of the
    rfft lines in [f_min, f_max] [Hz]) and each line's weight w = c·B(f)² (c = 2, or 1 at 0 Hz
    and at the Nyquist line of an even n) [-]: the filter form reads a record's spectrum X only
    through P = Σ w·|X|² over these lines (:func:`sperling_filter_from_power`), a quadratic form
    that records combined from a few others can take from those others' spectra."""
    band, double, weight = _lines(n, dt, "filter", f_min, f_max)
    weights = double * weight
    weights.setflags(write=False)
    return band, weights


def sperling_filter_from_power(power: np.ndarray, n: int, dt: float) -> np.ndarray:
    """Wz of the filter form [-] from P = Σ w·|X|² over :func:`filter_form_lines` (X the rfft of
    the mean-removed record in cm/s², n samples at ``dt`` [s]): the weighted PSD integral
    ∫G·B² df = P·(Δt/N)·Δf, and Wz = (2∫G·B² df)^(1/6.67) (Notes of :func:`sperling`)."""
    df = 1.0 / (n * dt)
    return (2.0 * (power * (dt / n) * df)) ** (1.0 / _FILTER_EXPONENT)


@functools.lru_cache(maxsize=64)
def _lines(
    n: int, dt: float, method: str, f_min: float, f_max: float
) -> tuple[slice, np.ndarray, np.ndarray]:
    """The spectral lines of an n-sample record at dt [s] in [f_min, f_max] [Hz] (a slice: the band
    is contiguous), how often each counts in the one-sided spectrum (1 or 2) [-], and each
    line's weight: B(f)² of the filter form, or F(f)/f of the peak form [1/Hz]. A run evaluates
    many records of one length."""
    frequency = np.fft.rfftfreq(n, dt)
    where = np.flatnonzero(_band(frequency, f_min, f_max, 1.0 / (n * dt)))
    band = slice(int(where[0]), int(where[-1]) + 1) if where.size else slice(0, 0)
    lines = frequency[band]
    # one-sided: every line but 0 and (even N) N/2 counts twice
    sides = np.full(frequency.size, 2.0)
    sides[0] = 1.0
    if n % 2 == 0:
        sides[-1] = 1.0
    double = sides[band]
    if method == "filter":
        weight = sperling_filter_weighting(lines) ** 2
    else:
        weight = sperling_frequency_factor(lines) / lines
    for array in (double, weight):
        array.setflags(write=False)
    return band, double, weight


def _band(frequency: np.ndarray, low: float, high: float, df: float) -> np.ndarray:
    """Boolean mask of the lines in [low, high], tolerant of rounding at the edges."""
    slack = _EDGE_TOLERANCE * df
    return (frequency >= low - slack) & (frequency <= high + slack) & (frequency > 0.0)
