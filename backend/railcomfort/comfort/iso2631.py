"""ISO 2631-1 frequency weighting Wk (vertical, seated/standing/recumbent) and its weighted r.m.s."""

from __future__ import annotations

import functools
import math

import numpy as np

from ._power import line_power
from ._validation import as_frequency, as_record, check_positive

__all__ = [
    "WK_PARAMETERS",
    "iso2631_wk_rms",
    "wk_lines",
    "wk_magnitude",
    "wk_response",
    "wk_rms_from_power",
    "wk_rms_from_spectrum",
]

WK_PARAMETERS: dict[str, float] = {
    "f1": 0.4,
    "f2": 100.0,
    "f3": 12.5,
    "f4": 12.5,
    "q4": 0.63,
    "f5": 2.37,
    "q5": 0.91,
    "f6": 3.35,
    "q6": 0.91,
}
"""Wk filter parameters, ISO 2631-1:1997 Annex A Table A.2 (frequencies [Hz], Q [-])."""

_BUTTERWORTH_Q = 1.0 / math.sqrt(2.0)


def wk_response(f: np.ndarray | float) -> np.ndarray | complex:
    r"""Complex frequency response of the ISO 2631-1 Wk weighting (band limiting included).

    Parameters
    ----------
    f : array_like or float
        Frequency [Hz], finite and >= 0.

    Returns
    -------
    numpy.ndarray or complex
        Wk(j·2πf) [-] (a complex for a scalar input).

    Notes
    -----
    With s = j·2πf and ω_i = 2πf_i, Wk = H_h·H_l·H_t·H_s:

    .. math::

        H_h = \frac{s^2}{s^2 + \sqrt{2}\,\omega_1 s + \omega_1^2}, \quad
        H_l = \frac{\omega_2^2}{s^2 + \sqrt{2}\,\omega_2 s + \omega_2^2},

        H_t = \frac{1 + s/\omega_3}{1 + s/(Q_4\omega_4) + s^2/\omega_4^2}, \quad
        H_s = \frac{s^2 + s\,\omega_5/Q_5 + \omega_5^2}{s^2 + s\,\omega_6/Q_6 + \omega_6^2},

    f1 = 0.4 Hz, f2 = 100 Hz (2nd-order Butterworth, Q = 1/√2), f3 = f4 = 12.5 Hz,
    Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91.

    ISO 2631-1 writes the upward step as
    (1 + s/(Q5ω5) + s²/ω5²)/(1 + s/(Q6ω6) + s²/ω6²)·(ω5/ω6)², which is the same H_s:
    gain (ω5/ω6)² ≈ 0.50 below the step and 1 above it. An extra factor (ω6/ω5)² on
    H_s doubles every value and does not reproduce the standard's Table 3; without it
    |Wk| = 0.4825 at 1 Hz, 1.0364 at 8 Hz and 1.0544 at 6.3 Hz, the tabled
    0.482, 1.036 and 1.054.

    References
    ----------
    .. [1] ISO 2631-1:1997, Mechanical vibration and shock - Evaluation of human
       exposure to whole-body vibration - Part 1: General requirements, Annex A and
       Table 3.
    .. [2] ISO 8041-1:2017, Human response to vibration - Measuring instrumentation -
       Part 1: General purpose vibration meters (weighting filter definitions).
    """
    freq = as_frequency("f", f)
    p = WK_PARAMETERS
    s = 2j * np.pi * freq
    w1, w2, w3, w4, w5, w6 = (2.0 * np.pi * p[key] for key in ("f1", "f2", "f3", "f4", "f5", "f6"))
    high_pass = s**2 / (s**2 + s * w1 / _BUTTERWORTH_Q + w1**2)
    low_pass = w2**2 / (s**2 + s * w2 / _BUTTERWORTH_Q + w2**2)
    transition = (1.0 + s / w3) / (1.0 + s / (p["q4"] * w4) + (s / w4) ** 2)
    step = (s**2 + s * w5 / p["q5"] + w5**2) / (s**2 + s * w6 / p["q6"] + w6**2)
    response = high_pass * low_pass * transition * step
    return complex(response) if response.ndim == 0 else response


def wk_magnitude(f: np.ndarray | float) -> np.ndarray | float:
    """Magnitude |Wk(f)| of the ISO 2631-1 Wk weighting (band limiting included).

    Parameters
    ----------
    f : array_like or float
        Frequency [Hz], finite and >= 0.

    Returns
    -------
    numpy.ndarray or float
        |Wk| [-] (a float for a scalar input); 0 at 0 Hz.

    Notes
    -----
    |Wk| = |H_h·H_l·H_t·H_s| at s = j·2πf, see :func:`wk_response`. Selected values:
    0.482 (1 Hz), 0.531 (2 Hz), 0.967 (4 Hz), 1.054 (6.3 Hz), 1.036 (8 Hz),
    0.902 (12.5 Hz), 0.314 (40 Hz).

    References
    ----------
    .. [1] ISO 2631-1:1997, Annex A and Table 3.
    """
    magnitude = np.abs(wk_response(f))
    return float(magnitude) if np.ndim(magnitude) == 0 else magnitude


def iso2631_wk_rms(acceleration: np.ndarray, dt: float) -> float:
    r"""Wk frequency-weighted r.m.s. acceleration of a record (ISO 2631-1).

    Parameters
    ----------
    acceleration : array_like
        Vertical acceleration record, already cut to the evaluation window [m/s²];
        1-D, >= 2 samples, finite.
    dt : float
        Sample interval [s], > 0.

    Returns
    -------
    float
        Weighted r.m.s. a_w [m/s²]; exactly 0.0 for a constant record.

    Raises
    ------
    ValueError
        For a bad record or dt.

    Notes
    -----
    The weighting is applied in the frequency domain: X_k, the DFT of the
    mean-removed record (|Wk(0)| = 0, so removing the mean changes nothing else),
    is multiplied by |Wk(f_k)| at f_k = k/(N·Δt), and by Parseval

    .. math::

        a_w = \sqrt{\sum_{k=0}^{\lfloor N/2 \rfloor}
                     c_k \frac{|X_k|^2 |W_k(f_k)|^2}{N^2}}, \qquad
        c_k = 1 \text{ at } k = 0 \text{ and (even } N) \ k = N/2,
        \quad c_k = 2 \text{ otherwise.}

    This equals the r.m.s. of the record filtered circularly (as if periodic): exact for
    a periodic record with whole periods, and free of the start-up transient a causal
    time-domain filter would add to a short record. Above the Nyquist frequency nothing
    is weighted (Wk is 0.089 at 100 Hz and falls steeply beyond).

    References
    ----------
    .. [1] ISO 2631-1:1997, clause 6.1 and Annex A.
    """
    record = as_record("acceleration", acceleration)
    step = check_positive("dt", dt, "s")
    if np.all(record == record[0]):
        return 0.0
    return float(wk_rms_from_spectrum(np.fft.rfft(record - record.mean()), record.size, step))


def wk_rms_from_spectrum(spectrum: np.ndarray, n: int, dt: float) -> np.ndarray:
    """a_w [m/s²] from ``spectrum`` = rfft of the mean-removed record(s) [m/s²], along axis 0.

    The one home of the arithmetic in the Notes of :func:`iso2631_wk_rms`: ``spectrum`` is
    (N//2 + 1,) or (N//2 + 1, k) for k records of N samples at ``dt`` [s]; returns a 0-d or
    (k,) array. Arguments are not checked here.
    """
    return wk_rms_from_power(line_power(spectrum, slice(None), wk_lines(n, dt)), n)


def wk_rms_from_power(power: np.ndarray, n: int) -> np.ndarray:
    """a_w [m/s²] from P = Σ w·|X|² over every rfft line with the weights of :func:`wk_lines`
    (X [m/s²] the rfft of an n-sample mean-removed record): a_w = √(P/N²)."""
    return np.sqrt(power / (n * n))


@functools.lru_cache(maxsize=32)
def wk_lines(n: int, dt: float) -> np.ndarray:
    """Each rfft line's weight c_k·|Wk(f_k)|² for an n-sample record at ``dt`` [s] (c_k of the Notes
    of :func:`iso2631_wk_rms`) [-]: a_w reads the record's spectrum only through P = Σ w·|X|²
    (:func:`wk_rms_from_power`). Read-only; a run evaluates many records of one length."""
    w2 = wk_magnitude(np.fft.rfftfreq(n, dt)) ** 2
    w2[1 : (n + 1) // 2] *= 2.0
    w2.setflags(write=False)
    return w2
