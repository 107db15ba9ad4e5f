"""Frequency weightings as transfer functions, and the weighted acceleration histories.

Three weightings are realised as rational transfer functions H(s) of the Laplace variable
s = j·2πf, so that they can be applied to a record in two ways:

- ``method="fft"`` (default): the DFT of the whole mean-removed record is multiplied by the
  complex H(j2πf_k) on its lines and transformed back (circular filtering). The weighted
  history then holds exactly the energy the scalar indices see (Parseval): its r.m.s. is
  :func:`~railcomfort.comfort.iso2631_wk_rms` for Wk, and (2·r.m.s.²)^(1/6.67) in cm/s² is
  the filter-form Sperling Wz. No start-up transient, but the record is treated as periodic.
- ``method="iir"``: H(s) mapped to a digital filter by the bilinear transform (no
  pre-warping; the frequency error is (πfΔt)²/3, 0.13 % at 40 Hz for Δt = 0.5 ms), run
  causally as second-order sections. This
  is what a measuring instrument does; it has a start-up transient of about one period of the
  lowest corner and no wrap-around.

Weightings: ``"wk"`` (ISO 2631-1 Wk), ``"wb"`` (EN 12299 / ISO 2631-4 Wb, vertical comfort
on rail vehicles) and ``"sperling"`` (the B(f) of the filter-form Sperling index).
"""

from __future__ import annotations

import functools
import math
from typing import Literal

import numpy as np

from ._validation import as_frequency, as_record, check_positive
from .iso2631 import WK_PARAMETERS, wk_response

__all__ = [
    "WB_PARAMETERS",
    "WB_VARIANTS",
    "WEIGHTINGS",
    "sperling_response",
    "sperling_weighted",
    "wb_magnitude",
    "wb_response",
    "wb_weighted",
    "weighted",
    "wk_weighted",
]

WB_VARIANTS: dict[str, dict[str, float]] = {
    "en12299": {
        "f1": 0.4,
        "f2": 100.0,
        "f3": 16.0,
        "f4": 16.0,
        "q4": 0.63,
        "f5": 2.5,
        "q5": 0.8,
        "f6": 4.0,
        "q6": 0.8,
        "k": 1.0,
    },
    "iso8041": {
        "f1": 0.4,
        "f2": 100.0,
        "f3": 16.0,
        "f4": 16.0,
        "q4": 0.55,
        "f5": 2.5,
        "q5": 0.9,
        "f6": 4.0,
        "q6": 0.95,
        "k": 1.024,
    },
}
"""Wb filter constants [Hz, -] of the two published variants.

``"en12299"`` (default): EN 12299:2009, the railway ride-comfort standard whose Cc and N_MV
are built on Wb (Q4 = 0.63, Q5 = Q6 = 0.8, K = 1). ``"iso8041"``: ISO 8041:2005 / 8041-1:2017
(Q4 = 0.55, Q5 = 0.9, Q6 = 0.95, K = 1.024); ISO 8041 notes that ISO 2631-4:2001 Table A.1 gives
the same Wb with Q1 rounded, and its |Wb(100 rad/s)| = 0.8126 is the reference value
instrument makers tabulate. The two differ by about 10 % near 4 and 16 Hz (docs/comfort.md).
"""

WB_PARAMETERS: dict[str, float] = WB_VARIANTS["en12299"]
"""The Wb constants used by :func:`wb_weighted` unless a variant is named (EN 12299)."""

WEIGHTINGS: tuple[str, ...] = ("wk", "wb", "sperling")
"""Names accepted by :func:`weighted`."""

SPERLING_COEFFICIENTS: dict[str, tuple[float, ...]] = {
    # H(p) = 0.588·(√1.911·p + 0.25·p²)/(1 + 1.563·p + 0.2777·p² + 0.0368·p³), p = s/(2π)
    "gain": (0.588,),
    "numerator": (0.0, math.sqrt(1.911), 0.25),
    "denominator": (1.0, 1.563, 0.2777, 0.0368),
}
"""Coefficients (ascending powers of p = s/2π [Hz]) of the Sperling B(f) transfer function."""

_BUTTERWORTH_Q = 1.0 / math.sqrt(2.0)
_SPERLING_BAND = (0.5, 40.0)


def wb_response(f: np.ndarray | float, variant: str = "en12299") -> np.ndarray | complex:
    r"""Complex frequency response of the Wb weighting (band limiting included).

    Parameters
    ----------
    f : array_like or float
        Frequency [Hz], finite and >= 0.
    variant : {"en12299", "iso8041"}
        Which published constants (:data:`WB_VARIANTS`).

    Returns
    -------
    numpy.ndarray or complex
        Wb(j·2πf) [-].

    Notes
    -----
    The same four-section structure as Wk (ISO 2631-1 Annex A; ISO 8041), with s = j2πf,
    ω_i = 2πf_i and gain K:

    .. math::

        W_b = K\,H_h H_l H_t H_s,\quad
        H_h = \frac{s^2}{s^2 + \omega_1 s/Q_1 + \omega_1^2},\quad
        H_l = \frac{\omega_2^2}{s^2 + \omega_2 s/Q_1 + \omega_2^2},\quad Q_1 = 1/\sqrt2,

        H_t = \frac{1 + s/\omega_3}{1 + s/(Q_4\omega_4) + s^2/\omega_4^2},\quad
        H_s = \frac{s^2 + s\,\omega_5/Q_5 + \omega_5^2}{s^2 + s\,\omega_6/Q_6 + \omega_6^2}.

    EN 12299: f1 = 0.4, f2 = 100, f3 = f4 = 16 Hz, Q4 = 0.63, f5 = 2.5 Hz, Q5 = 0.8,
    f6 = 4 Hz, Q6 = 0.8, K = 1. ISO 8041 (= ISO 2631-4 Table A.1): Q4 = 0.55, Q5 = 0.9,
    Q6 = 0.95, K = 1.024; |Wb(100 rad/s)| = 0.8126.
    Below the step the gain is K·(f5/f6)² ≈ 0.39; between 4 and 16 Hz it is about 1.

    References
    ----------
    .. [1] EN 12299:2009, Railway applications - Ride comfort for passengers - Measurement
       and evaluation, Annex (frequency weightings).
    .. [2] ISO 2631-4:2001, Mechanical vibration and shock - Part 4: Guidelines for the
       evaluation of the effects of vibration and rotational motion on passenger and crew
       comfort in fixed-guideway transport systems, Table A.1.
    .. [3] ISO 8041:2005 / ISO 8041-1:2017, Human response to vibration - Measuring
       instrumentation, table of weighting parameters.
    """
    if variant not in WB_VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(map(repr, WB_VARIANTS))}, got {variant!r}")
    freq = as_frequency("f", f)
    response = _cascade_response(WB_VARIANTS[variant], 2j * np.pi * freq)
    return complex(response) if response.ndim == 0 else response


def wb_magnitude(f: np.ndarray | float, variant: str = "en12299") -> np.ndarray | float:
    """Magnitude |Wb(f)| [-] of :func:`wb_response`."""
    magnitude = np.abs(wb_response(f, variant))
    return float(magnitude) if np.ndim(magnitude) == 0 else magnitude


def sperling_response(f: np.ndarray | float) -> np.ndarray | complex:
    r"""Complex transfer function whose magnitude is Sperling's B(f).

    Parameters
    ----------
    f : array_like or float
        Frequency [Hz], finite and >= 0.

    Returns
    -------
    numpy.ndarray or complex
        H(j2πf) [-], with ``abs(H) == sperling_filter_weighting(f)``.

    Notes
    -----
    B(f)² = 0.588²·(1.911 f² + (0.25 f²)²)/((1 − 0.2777 f²)² + (1.563 f − 0.0368 f³)²) is the
    squared magnitude, at p = j·f (p = s/2π), of

    .. math::

        H(p) = 0.588\,\frac{\sqrt{1.911}\,p + 0.25\,p^2}{1 + 1.563\,p + 0.2777\,p^2 + 0.0368\,p^3}

    since |√1.911·jf − 0.25 f²|² = 1.911 f² + 0.0625 f⁴ and
    |1 − 0.2777 f² + j(1.563 f − 0.0368 f³)|² is the denominator. The cubic is Hurwitz
    (all coefficients > 0 and 1.563·0.2777 > 0.0368), so H is a stable, causal,
    minimum-phase filter (zeros at 0 and −5.53 Hz·2π): the time-domain realisation of the
    weighting.

    References
    ----------
    .. [1] E. Sperling, C. Betzhold, Glasers Annalen 80 (1956).
    .. [2] railcomfort documentation, docs/comfort.md (weighted signals).
    """
    freq = as_frequency("f", f)
    response = _sperling_polynomial(1j * freq)
    return complex(response) if response.ndim == 0 else response


def weighted(
    acceleration: np.ndarray,
    dt: float,
    weighting: Literal["wk", "wb", "sperling"],
    *,
    method: Literal["fft", "iir"] = "fft",
    variant: str = "en12299",
) -> np.ndarray:
    r"""Frequency-weighted acceleration history.

    Parameters
    ----------
    acceleration : array_like
        Acceleration record [m/s²]; 1-D, >= 2 samples, finite.
    dt : float
        Sample interval [s], > 0.
    weighting : {"wk", "wb", "sperling"}
        ISO 2631-1 Wk, EN 12299 Wb (``variant`` chooses the constants) or Sperling's B(f).
    method : {"fft", "iir"}
        ``"fft"``: circular filtering of the whole record by its DFT (consistent with the
        scalar indices; default). ``"iir"``: causal bilinear-transform filter.
    variant : str
        Wb constants, see :data:`WB_VARIANTS`.

    Returns
    -------
    numpy.ndarray
        The weighted acceleration [m/s²], same length as the record.

    Notes
    -----
    FFT method, with X_k the DFT of the mean-removed record and f_k = k/(NΔt):

    .. math::

        y_n = \mathrm{IDFT}\{X_k\,H(j2\pi f_k)\}_n

    with H replaced by |H| on the Nyquist line (a real line). For Sperling the lines outside
    the index's band 0.5–40 Hz are set to zero, so that
    Wz = (2·Σ(100·y_n)²/N)^(1/6.67) is the filter-form :func:`~railcomfort.comfort.sperling`
    exactly. For Wk, √(Σy_n²/N) is :func:`~railcomfort.comfort.iso2631_wk_rms`.

    IIR method: the zeros and poles of H(s) are mapped by the bilinear
    transform s → 2/Δt·(z − 1)/(z + 1); the digital response at f equals the analogue one at
    (1/πΔt)·tan(πfΔt), e.g. 0.13 % off in frequency at 40 Hz for Δt = 0.5 ms. The record's
    mean is removed first.

    References
    ----------
    .. [1] ISO 2631-1:1997, Annex A; EN 12299:2009; ISO 8041-1:2017 (filter realisation).
    .. [2] A. V. Oppenheim, R. W. Schafer, Discrete-Time Signal Processing, 3rd ed., 2010,
       section 7.2 (bilinear transformation).
    """
    a = as_record("acceleration", acceleration)
    step = check_positive("dt", dt, "s")
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting must be one of {', '.join(map(repr, WEIGHTINGS))}, got {weighting!r}")
    if variant not in WB_VARIANTS:
        raise ValueError(f"variant must be one of {', '.join(map(repr, WB_VARIANTS))}, got {variant!r}")
    x = a - a.mean()
    if method == "fft":
        h = response_on_grid(weighting, variant, x.size, step)
        return np.fft.irfft(np.fft.rfft(x) * h, n=x.size)
    if method == "iir":
        from scipy.signal import bilinear_zpk, sosfilt, zpk2sos

        zeros, poles, gain = _analog_zpk(weighting, variant)
        fs = 1.0 / step
        z, p, k = bilinear_zpk(zeros, poles, gain, fs)
        return sosfilt(zpk2sos(z, p, k), x)
    raise ValueError(f"method must be 'fft' or 'iir', got {method!r}")


def wk_weighted(acceleration: np.ndarray, dt: float, *, method: Literal["fft", "iir"] = "fft") -> np.ndarray:
    """ISO 2631-1 Wk-weighted acceleration history [m/s²] (see :func:`weighted`)."""
    return weighted(acceleration, dt, "wk", method=method)


def wb_weighted(
    acceleration: np.ndarray,
    dt: float,
    *,
    method: Literal["fft", "iir"] = "fft",
    variant: str = "en12299",
) -> np.ndarray:
    r"""EN 12299 Wb-weighted vertical acceleration history [m/s²].

    Parameters
    ----------
    acceleration : array_like
        Vertical acceleration record at the floor or seat [m/s²]; 1-D, >= 2 samples, finite.
    dt : float
        Sample interval [s], > 0.
    method : {"fft", "iir"}
        See :func:`weighted`.
    variant : {"en12299", "iso8041"}
        Filter constants (:data:`WB_VARIANTS`); EN 12299 by default.

    Returns
    -------
    numpy.ndarray
        a_z^Wb(t) [m/s²].

    Notes
    -----
    y = IDFT{X_k·Wb(j2πf_k)} (FFT method), Wb from :func:`wb_response`. A sine of amplitude
    A on a spectral line comes out with amplitude A·|Wb(f)|.

    References
    ----------
    .. [1] EN 12299:2009, Railway applications - Ride comfort for passengers.
    .. [2] ISO 8041-1:2017 and ISO 2631-4:2001 Table A.1 (the ``"iso8041"`` variant).
    """
    return weighted(acceleration, dt, "wb", method=method, variant=variant)


def sperling_weighted(
    acceleration: np.ndarray, dt: float, *, method: Literal["fft", "iir"] = "fft"
) -> np.ndarray:
    """Sperling-filtered acceleration history [m/s²]: the record through B(f), see :func:`weighted`.

    With the FFT method the lines outside 0.5–40 Hz are dropped, so (2·mean((100·y)²))^(1/6.67)
    is the filter-form Sperling Wz of the record.
    """
    return weighted(acceleration, dt, "sperling", method=method)


# --------------------------------------------------------------------------- internals


def _cascade_response(p: dict[str, float], s: np.ndarray) -> np.ndarray:
    w1, w2, w3, w4, w5, w6 = (2.0 * np.pi * p[key] for key in ("f1", "f2", "f3", "f4", "f5", "f6"))
    high_pass = s**2 / (s**2 + s * w1 / _BUTTERWORTH_Q + w1**2)
    low_pass = w2**2 / (s**2 + s * w2 / _BUTTERWORTH_Q + w2**2)
    transition = (1.0 + s / w3) / (1.0 + s / (p["q4"] * w4) + (s / w4) ** 2)
    upward = (s**2 + s * w5 / p["q5"] + w5**2) / (s**2 + s * w6 / p["q6"] + w6**2)
    return p.get("k", 1.0) * high_pass * low_pass * transition * upward


def _sperling_polynomial(p: np.ndarray) -> np.ndarray:
    c = SPERLING_COEFFICIENTS
    num = sum(coef * p**i for i, coef in enumerate(c["numerator"]))
    den = sum(coef * p**i for i, coef in enumerate(c["denominator"]))
    return c["gain"][0] * num / den


@functools.lru_cache(maxsize=64)
def response_on_grid(weighting: str, variant: str, n: int, dt: float) -> np.ndarray:
    """H on the rfft frequencies of an n-sample record (|H| on the Nyquist line), read-only and
    cached (a run weights many records of one length): what :func:`weighted` multiplies by."""
    f = np.fft.rfftfreq(n, dt)
    if weighting == "wk":
        h = np.asarray(wk_response(f), dtype=complex)
    elif weighting == "wb":
        h = np.asarray(wb_response(f, variant), dtype=complex)
    else:
        h = np.asarray(sperling_response(f), dtype=complex)
        low, high = _SPERLING_BAND
        slack = 1e-9 / (n * dt)
        h = np.where((f >= low - slack) & (f <= high + slack) & (f > 0.0), h, 0.0)
    if n % 2 == 0:
        h[-1] = abs(h[-1])
    h.setflags(write=False)
    return h


def _analog_zpk(weighting: str, variant: str) -> tuple[np.ndarray, np.ndarray, float]:
    """Zeros, poles [rad/s] and gain of the analogue weighting, for the bilinear transform."""
    if weighting == "sperling":
        c = SPERLING_COEFFICIENTS
        scale = 2.0 * np.pi  # p = s/(2π): the p^i coefficient becomes coef/(2π)^i in s
        num = np.array([coef / scale**i for i, coef in enumerate(c["numerator"])])[::-1] * c["gain"][0]
        den = np.array([coef / scale**i for i, coef in enumerate(c["denominator"])])[::-1]
    else:
        p = WK_PARAMETERS if weighting == "wk" else WB_VARIANTS[variant]
        w1, w2, w3, w4, w5, w6 = (2.0 * np.pi * p[key] for key in ("f1", "f2", "f3", "f4", "f5", "f6"))
        q1 = _BUTTERWORTH_Q
        num = functools.reduce(
            np.polymul, ([1.0, 0.0, 0.0], [w2**2], [1.0 / w3, 1.0], [1.0, w5 / p["q5"], w5**2])
        ) * p.get("k", 1.0)
        den = functools.reduce(
            np.polymul,
            ([1.0, w1 / q1, w1**2], [1.0, w2 / q1, w2**2], [1.0 / w4**2, 1.0 / (p["q4"] * w4), 1.0],
             [1.0, w6 / p["q6"], w6**2]),
        )  # fmt: skip
    num = np.trim_zeros(np.asarray(num, dtype=float), "f")
    return np.roots(num), np.roots(den), float(num[0] / den[0])
