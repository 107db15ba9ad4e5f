"""The comfort-index registry: every index declared once, with its function, unit, limits and words.

Each :class:`Index` names the function that computes it from a :class:`Signals` record, its
unit, its limits (checked as value <= limit), the word scales it is rated on, where it comes
from, the shortest record it needs, and whether it goes into the sweep table and the carriage
profile. :func:`~railcomfort.comfort.location_summary` iterates over :data:`INDICES`;
:func:`registry_public` is the JSON the service publishes at ``GET /api/indices`` so that the
dashboard reads limits and words from here instead of copying them.

Adding an index means writing its function (one module) and one :func:`register_index` call
(or one entry in :data:`INDICES` below).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from ._power import line_power
from .iso2631 import WK_PARAMETERS, wk_lines, wk_rms_from_power
from .ratings import (
    CONTINUOUS_COMFORT_SCALE,
    GBT5599_SCALE,
    ISO2631_COMFORT_SCALE,
    LIMITS,
    NMV_SCALE,
    SPERLING_WORD_SCALE,
    Scale,
    limit_key,
)
from .running import (
    CONTINUOUS_COMFORT_SECONDS,
    MTVV_SECONDS,
    NMV_BLOCK_SECONDS,
    mtvv_columns,
    nmv_vertical_columns,
    running_rms_columns,
    vdv_columns,
    window_samples,
)
from .sperling import M_TO_CM, filter_form_lines, sperling_filter_from_power, sperling_from_spectrum
from .weighting import WB_PARAMETERS, response_on_grid

__all__ = [
    "INDICES",
    "Index",
    "Limit",
    "Signals",
    "carriage_indices",
    "evaluate",
    "evaluate_many",
    "register_index",
    "registry_public",
    "sweep_indices",
    "unregister_index",
]

SPERLING_LOWEST_FREQUENCY = 0.5
"""Lower end of the Sperling evaluation band [Hz] (the default ``f_min`` of ``sperling``)."""


@dataclass(frozen=True)
class Limit:
    """A limit an index is checked against: passes when value <= ``value``."""

    value: float
    label: str


GRAM_CANCELLATION = 1e-2
"""A record combined from a basis takes its weighted spectral power from the basis's matrix
(``Signals.line_power``) when that power is at least this fraction of the sum of the magnitudes
of its terms, Σ|c_d|·|G_de|·|c_e| [-]: the rounding of cᵀ·G·c, a few ulp of that sum, is then
below about 1e-13 of the power; a record that cancels its basis more deeply has its own spectrum
formed."""


def _combined(b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The columns of ``b`` (N, m) combined by ``c`` (m, k): b·c as a column-major (N, k) block
    (complex ``b``: its real and imaginary parts combined in one product, on the float view of
    its column-major block)."""
    if np.iscomplexobj(b):
        columns = np.asfortranarray(b).T  # (m, N) rows, C-contiguous: each row N (re, im) pairs
        return (c.T @ columns.view(np.float64)).view(np.complex128).T
    return (c.T @ b.T).T


def _spectrum(a: np.ndarray) -> np.ndarray:
    """rfft of the mean-removed record(s) ``a`` along axis 0: the spectrum every spectral index
    reads, of the records themselves or of a basis they are combinations of."""
    return np.fft.rfft(a - a.mean(axis=0), axis=0)


class Signals:
    """One location's record, with its spectrum and weighted histories computed once and shared
    by the indices.

    Parameters
    ----------
    acceleration : numpy.ndarray
        Vertical acceleration record [m/s²] (validated by the caller): (N,), or (N, k) for k
        records of one length as columns (the seats along a carriage); the indices declared
        ``columns=True`` then give k values at once.
    dt : float
        Sample interval [s].
    displacement : numpy.ndarray, optional
        Vertical displacement record [m]; the displacement statistics need it.
    sperling_method : {"filter", "peak"}
        The form reported as ``sperling``.
    """

    def __init__(
        self,
        acceleration: np.ndarray,
        dt: float,
        displacement: np.ndarray | None = None,
        sperling_method: str = "filter",
    ) -> None:
        # k records as columns: column-major, so that reductions and FFTs along axis 0 run on
        # contiguous memory (5–10× faster than across the rows of a row-major block)
        self.acceleration = np.asfortranarray(acceleration) if np.ndim(acceleration) == 2 else acceleration
        self.dt = dt
        self.displacement = (
            np.asfortranarray(displacement)
            if displacement is not None and np.ndim(displacement) == 2
            else displacement
        )
        self.sperling_method = sperling_method
        self._block: Signals | None = None  # the block this record is a column of (``column``)
        self._j = 0
        # (basis, C) when the records are the basis's records combined by C (``evaluate_many``)
        self._basis: tuple[Signals, np.ndarray] | None = None

    @property
    def duration(self) -> float:
        """Record length N·Δt [s]."""
        return self.acceleration.shape[0] * self.dt

    @cached_property
    def constant(self) -> np.ndarray:
        """Whether each record is constant (its spectral indices are exactly 0) [bool]."""
        a = self.acceleration
        return np.all(a == a[0], axis=0)

    @cached_property
    def spectrum(self) -> np.ndarray:
        """rfft of the mean-removed record(s) along axis 0 [m/s²]: the one FFT the spectral indices
        share (records combined from a basis: the basis's spectra combined, the FFT being linear)."""
        if self._basis is not None:
            basis, c = self._basis
            return _combined(basis.spectrum, c)
        return _spectrum(self.acceleration)

    def line_power(self, name: str, lines: slice, weights: np.ndarray) -> np.ndarray:
        """P = Σ w·|X|² of each record's spectrum X over ``lines`` with ``weights`` (one per line),
        the weighting named ``name`` [m²/s⁴]. Records combined from a basis, X = B·c, take it as
        the quadratic form cᵀ·G·c of the basis's matrix G = Re(Bᴴ·diag(w)·B) (m × m, computed
        once per weighting and shared by every block combined from the basis): their own
        spectra are never formed (a carriage's 21 seats from its basis's 5 DOFs in the paper example)."""
        if self._basis is None:
            return line_power(self.spectrum, lines, weights)
        basis, c = self._basis
        grams = basis.__dict__.setdefault("_grams", {})
        if name not in grams:
            b = basis.spectrum[lines]
            grams[name] = (b.conj().T @ (b * weights[:, None])).real
        g = grams[name]
        power = np.sum((g @ c) * c, axis=0)
        # a record that is a near-cancelling difference of its basis records (a point near the
        # node of a motion) loses digits in cᵀ·G·c: those records' spectra are formed instead
        scale = np.sum((np.abs(g) @ np.abs(c)) * np.abs(c), axis=0)
        poor = np.flatnonzero(power < GRAM_CANCELLATION * scale)
        if poor.size:
            power[poor] = line_power(_combined(basis.spectrum[lines], c[:, poor]), slice(None), weights)
        return power

    def sperling_form(self, method: str) -> np.ndarray:
        """Sperling Wz of the record(s) in the form ``method`` ("filter" or "peak"), each form
        computed once, when first asked for."""
        forms = self.__dict__.setdefault("_sperling_forms", {})
        if method not in forms:
            n = self.acceleration.shape[0]
            if method == "filter":
                lines, weights = filter_form_lines(n, self.dt, SPERLING_LOWEST_FREQUENCY)
                power = self.line_power("sperling_filter", lines, weights) * (M_TO_CM * M_TO_CM)
                value = sperling_filter_from_power(power, n, self.dt)
            else:
                cm = self.spectrum * M_TO_CM  # Sperling's constants are for cm/s²
                value = sperling_from_spectrum(cm, n, self.dt, method, SPERLING_LOWEST_FREQUENCY)
            forms[method] = np.where(self.constant, 0.0, value)
        return forms[method]

    @cached_property
    def wk_rms(self) -> np.ndarray:
        """ISO 2631 Wk-weighted r.m.s. [m/s²] (:func:`~railcomfort.comfort.iso2631_wk_rms`)."""
        n = self.acceleration.shape[0]
        power = self.line_power("wk", slice(None), wk_lines(n, self.dt))
        return np.where(self.constant, 0.0, wk_rms_from_power(power, n))

    def _weighted(self, weighting: str) -> np.ndarray:
        """The record(s) weighted by the FFT method of :func:`~railcomfort.comfort.weighted` (EN
        12299 constants for Wb), from the shared spectrum: the same operations as ``weighted``.
        A column of a block takes its column of the block's."""
        if self._block is not None:
            return np.ascontiguousarray(getattr(self._block, weighting)[:, self._j])
        if self._basis is not None:
            basis, c = self._basis
            return _combined(getattr(basis, weighting), c)
        n = self.acceleration.shape[0]
        spectrum = self.spectrum
        if spectrum.ndim == 1:
            return np.fft.irfft(spectrum * response_on_grid(weighting, "en12299", n, self.dt), n=n)
        both = self.__dict__.get("_wk_wb")
        if both is None:
            # a block's Wk and Wb histories in one inverse FFT of both (a run's summary reads
            # both; an FFT of an awkward length pays most of its cost once per call)
            m = spectrum.shape[1]
            stacked = np.empty((spectrum.shape[0], 2 * m), dtype=complex, order="F")
            for j, name in enumerate(("wk", "wb")):
                h = response_on_grid(name, "en12299", n, self.dt)
                np.multiply(spectrum, h[:, None], out=stacked[:, j * m : (j + 1) * m])
            y = np.asfortranarray(np.fft.irfft(stacked, n=n, axis=0))
            both = self.__dict__["_wk_wb"] = {"wk": y[:, :m], "wb": y[:, m:]}
        return both[weighting]

    @cached_property
    def wk(self) -> np.ndarray:
        """Wk-weighted acceleration [m/s²] (FFT method)."""
        return self._weighted("wk")

    @cached_property
    def wb(self) -> np.ndarray:
        """Wb-weighted acceleration [m/s²] (EN 12299 constants, FFT method)."""
        return self._weighted("wb")

    def column(self, j: int) -> Signals:
        """Record j of a block as a Signals of its own, whose weighted histories are the block's
        columns (one inverse FFT of the block serves every column)."""
        disp = self.displacement
        one = Signals(
            self.acceleration[:, j], self.dt, None if disp is None else disp[:, j], self.sperling_method
        )
        one._block, one._j = self, j  # noqa: SLF001 (the same class)
        return one

    @cached_property
    def continuous_comfort(self) -> np.ndarray:
        """Cc_z(t) at every sample from 5 s on [m/s²] (no rows below 5 s), one column per record
        (:func:`~railcomfort.comfort.continuous_comfort`)."""
        m = window_samples(CONTINUOUS_COMFORT_SECONDS, self.dt)
        wb = self.wb
        if wb.shape[0] < m:
            return np.zeros((0,) + wb.shape[1:])
        return running_rms_columns(wb, m)


@dataclass(frozen=True)
class Index:
    """One comfort index.

    ``function(signals)`` returns a float (or None or NaN when the record cannot give one, e.g.
    a 5 s running r.m.s. of a 3 s record; the summary reports it as null). ``limits`` go into
    the summary under ``limits_key`` as ``{limit_key(value): value_of_index <= value}``; each
    of ``scales`` puts its word under ``scale.key``.
    """

    name: str
    label: str
    unit: str
    function: Callable[[Signals], float | None]
    source: str
    description: str = ""
    limits: tuple[Limit, ...] = ()
    limits_key: str | None = None
    scales: tuple[Scale, ...] = ()
    min_record_seconds: float = 0.0
    """Shortest record for a trustworthy value: one period of the lowest frequency weighed [s]."""
    record_warning: bool = True
    """Whether a window shorter than ``min_record_seconds`` is named in the run's warnings
    (False when another index with the same need already says so)."""
    block_seconds: float = 0.0
    """Averaging time of a running or block r.m.s. [s]; a shorter record gives None."""
    sweep: bool = False
    carriage: bool = False
    columns: bool = False
    """Whether ``function`` also takes k records as the columns of an (N, k) Signals and returns
    k values (the carriage profile then evaluates all seats at once; else seat by seat)."""
    needs_displacement: bool = False
    notes: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def public(self) -> dict[str, Any]:
        """JSON-ready description (see :func:`registry_public`)."""
        return {
            "name": self.name,
            "label": self.label,
            "unit": self.unit,
            "description": self.description,
            "source": self.source,
            "limits": [
                {"value": lim.value, "label": lim.label, "passes": "value <= limit"} for lim in self.limits
            ],
            "limits_key": self.limits_key,
            "ratings": [scale.public() for scale in self.scales],
            "min_record_seconds": self.min_record_seconds,
            "block_seconds": self.block_seconds,
            "sweep": self.sweep,
            "carriage": self.carriage,
            "needs_displacement": self.needs_displacement,
            "notes": self.notes,
            **self.extra,
        }


def _max_abs(s: Signals) -> np.ndarray:
    return np.max(np.abs(s.acceleration), axis=0)


def _rms(s: Signals) -> np.ndarray:
    return np.sqrt(np.mean(s.acceleration * s.acceleration, axis=0))


def _cc_percentile(q: float) -> Callable[[Signals], np.ndarray]:
    """P``q`` of Cc_z(t) of each record (type-7 percentile; NaN, reported as null, below 5 s)."""

    def value(s: Signals) -> np.ndarray:
        cc = s.continuous_comfort
        return np.percentile(cc, q, axis=0) if cc.shape[0] else np.full(cc.shape[1:], np.nan)

    return value


def _cc_max(s: Signals) -> np.ndarray:
    cc = s.continuous_comfort
    return cc.max(axis=0) if cc.shape[0] else np.full(cc.shape[1:], np.nan)


_WK_MIN_RECORD = 1.0 / WK_PARAMETERS["f1"]
_WB_MIN_RECORD = 1.0 / WB_PARAMETERS["f1"]
_SPERLING_MIN_RECORD = 1.0 / SPERLING_LOWEST_FREQUENCY
_SPERLING_SOURCE = (
    "E. Sperling, C. Betzhold, Glasers Annalen 80 (1956); GB/T 5599-1985; band 0.5-40 Hz, docs/comfort.md"
)
_NO_LATERAL = (
    "N_MV needs longitudinal and lateral accelerations (Wd-weighted), which this vertical model does not have; "
    "this is its vertical term only, a lower bound on N_MV, and it is not N_MV."
)

INDICES: dict[str, Index] = {
    index.name: index
    for index in (
        Index(
            name="max_abs_acceleration",
            label="max |a|",
            unit="m/s²",
            function=_max_abs,
            columns=True,
            source="the seed study's three acceleration criteria (docs/model.md §7)",
            description="Largest absolute vertical acceleration over the window.",
            limits=tuple(Limit(value, f"{value:g} m/s²") for value in LIMITS),
            limits_key="within_limits",
            sweep=True,
            carriage=True,
        ),
        Index(
            name="rms_acceleration",
            label="r.m.s. a",
            unit="m/s²",
            function=_rms,
            columns=True,
            source="unweighted r.m.s. about zero",
            description="√(mean a²) over the window.",
        ),
        Index(
            name="sperling",
            label="Sperling Wz",
            unit="-",
            function=lambda s: s.sperling_form(s.sperling_method),
            columns=True,
            source=_SPERLING_SOURCE,
            description="Sperling ride index Wz by evaluation.sperling_method (filter form by default).",
            scales=(GBT5599_SCALE, SPERLING_WORD_SCALE),
            min_record_seconds=_SPERLING_MIN_RECORD,
            sweep=True,
            carriage=True,
            notes="5 s or more give a stable value (EN 12299's block length).",
        ),
        Index(
            name="sperling_peak_form",
            label="Sperling Wz (peak form)",
            unit="-",
            function=lambda s: s.sperling_form("peak"),
            columns=True,
            source=_SPERLING_SOURCE,
            description="Spectral-line form 0.896·(Σ A³F(f)/f)^0.1; depends on the record length.",
            min_record_seconds=_SPERLING_MIN_RECORD,
            record_warning=False,
            extra={"rated_by": "sperling"},
        ),
        Index(
            name="sperling_filter_form",
            label="Sperling Wz (filter form)",
            unit="-",
            function=lambda s: s.sperling_form("filter"),
            columns=True,
            source=_SPERLING_SOURCE,
            description="Weighted-PSD form (2∫G·B² df)^(1/6.67).",
            min_record_seconds=_SPERLING_MIN_RECORD,
            record_warning=False,
            extra={"rated_by": "sperling"},
        ),
        Index(
            name="iso2631_wk_rms",
            label="ISO 2631 a_w (Wk)",
            unit="m/s²",
            function=lambda s: s.wk_rms,
            columns=True,
            source="ISO 2631-1:1997 clause 6.1 and Annex A (Wk); comfort reactions Annex C",
            description="Wk frequency-weighted r.m.s. acceleration.",
            scales=(ISO2631_COMFORT_SCALE,),
            min_record_seconds=_WK_MIN_RECORD,
            sweep=True,
            carriage=True,
        ),
        Index(
            name="mean_displacement",
            label="mean u",
            unit="m",
            function=lambda s: np.mean(s.displacement, axis=0),
            columns=True,
            source="mean of the displacement record",
            needs_displacement=True,
        ),
        Index(
            name="displacement_variance",
            label="var u",
            unit="m²",
            function=lambda s: np.var(s.displacement, axis=0),
            columns=True,
            source="population variance of the displacement, about its mean",
            needs_displacement=True,
        ),
        Index(
            name="max_abs_displacement",
            label="max |u|",
            unit="m",
            function=lambda s: np.max(np.abs(s.displacement), axis=0),
            columns=True,
            source="largest absolute displacement",
            needs_displacement=True,
        ),
        Index(
            name="mtvv",
            label="MTVV (Wk, 1 s)",
            unit="m/s²",
            function=lambda s: mtvv_columns(s.wk, s.dt),
            columns=True,
            source="ISO 2631-1:1997 clause 6.3.1 (running r.m.s., τ = 1 s, linear integration, Wk)",
            description="Maximum transient vibration value: the largest 1 s running r.m.s. of the Wk-weighted record.",
            min_record_seconds=_WK_MIN_RECORD,
            record_warning=False,
            block_seconds=MTVV_SECONDS,
            notes="MTVV/a_w > 1.5 means the basic r.m.s. method underestimates the shocks (ISO 2631-1 §6.3.3).",
        ),
        Index(
            name="vdv",
            label="VDV (Wk)",
            unit="m/s^1.75",
            function=lambda s: vdv_columns(s.wk, s.dt),
            columns=True,
            source="ISO 2631-1:1997 clause 6.3.2 (fourth-power vibration dose value, Wk)",
            description="(∫ a_w⁴ dt)^(1/4) over the window.",
            limits=(Limit(8.5, "8.5 m/s^1.75"), Limit(17.0, "17 m/s^1.75")),
            limits_key="vdv_within_limits",
            min_record_seconds=_WK_MIN_RECORD,
            record_warning=False,
            notes="The limits are the ISO 2631-1 Annex B health guidance caution zone (daily exposure); a bridge "
            "crossing of a few seconds is far below them, they show the scale.",
        ),
        Index(
            name="continuous_comfort_p50",
            label="Cc_z P50 (Wb, 5 s)",
            unit="m/s²",
            function=_cc_percentile(50.0),
            columns=True,
            source="EN 12299:2009, continuous comfort Cc_z (Wb, 5 s running r.m.s.)",
            description="Median of Cc_z(t) over the window; None when the window is shorter than 5 s.",
            scales=(),
            min_record_seconds=_WB_MIN_RECORD,
            record_warning=False,
            block_seconds=CONTINUOUS_COMFORT_SECONDS,
        ),
        Index(
            name="continuous_comfort_p95",
            label="Cc_z P95 (Wb, 5 s)",
            unit="m/s²",
            function=_cc_percentile(95.0),
            columns=True,
            source="EN 12299:2009, continuous comfort Cc_z (Wb, 5 s running r.m.s.) and its scale",
            description="95th percentile of Cc_z(t) over the window; None when the window is shorter than 5 s.",
            scales=(CONTINUOUS_COMFORT_SCALE,),
            min_record_seconds=_WB_MIN_RECORD,
            record_warning=False,
            block_seconds=CONTINUOUS_COMFORT_SECONDS,
        ),
        Index(
            name="continuous_comfort_max",
            label="Cc_z max (Wb, 5 s)",
            unit="m/s²",
            function=_cc_max,
            columns=True,
            source="EN 12299:2009, continuous comfort Cc_z",
            description="Largest Cc_z(t) over the window; None when the window is shorter than 5 s.",
            min_record_seconds=_WB_MIN_RECORD,
            record_warning=False,
            block_seconds=CONTINUOUS_COMFORT_SECONDS,
        ),
        Index(
            name="nmv_vertical",
            label="N_MV vertical term 6·a_ZP95 (Wb)",
            unit="-",
            function=lambda s: nmv_vertical_columns(s.wb, s.dt),
            columns=True,
            source="EN 12299:2009, mean comfort standard method N_MV = 6·√(a_XP95² + a_YP95² + a_ZP95²), "
            "vertical term only",
            description="6 × the 95th percentile of the 5 s block r.m.s. values of the Wb-weighted vertical "
            "acceleration. " + _NO_LATERAL,
            scales=(NMV_SCALE,),
            min_record_seconds=_WB_MIN_RECORD,
            record_warning=False,
            block_seconds=NMV_BLOCK_SECONDS,
            notes=_NO_LATERAL
            + " EN 12299 takes P95 over 60 blocks (5 min); a bridge window holds a few at most.",
        ),
    )
}
"""The registered comfort indices, in summary order (name -> :class:`Index`)."""


def register_index(index: Index, *, replace: bool = False) -> Index:
    """Add ``index`` to :data:`INDICES` (at the end); ``replace=True`` to overwrite a name."""
    if not isinstance(index, Index):
        raise TypeError(f"index must be a railcomfort.comfort.Index, got {type(index).__name__}")
    if index.name in INDICES and not replace:
        raise ValueError(f"an index named {index.name!r} is already registered (pass replace=True)")
    if index.name == "sperling_method":
        raise ValueError("'sperling_method' is a summary key, not an index name")
    INDICES[index.name] = index
    return index


def unregister_index(name: str) -> Index:
    """Remove and return the index ``name``; KeyError names the registered ones."""
    try:
        return INDICES.pop(name)
    except KeyError:
        raise KeyError(f"no index {name!r}; registered: {', '.join(INDICES)}") from None


def sweep_indices() -> tuple[str, ...]:
    """Names of the indices that go into the sweep table."""
    return tuple(name for name, index in INDICES.items() if index.sweep)


def carriage_indices() -> tuple[str, ...]:
    """Names of the indices computed along the carriage (they need the acceleration only)."""
    return tuple(name for name, index in INDICES.items() if index.carriage and not index.needs_displacement)


def evaluate(
    acceleration: np.ndarray,
    dt: float,
    *,
    displacement: np.ndarray | None = None,
    sperling_method: str = "filter",
    names: Iterable[str] | None = None,
    ratings: bool = True,
) -> dict[str, Any]:
    """Values (and, with ``ratings``, limits and words) of the named indices for one record.

    ``names`` defaults to every registered index (those that need a displacement are left
    out without one). The records must already be validated 1-D finite float arrays.
    """
    signals = Signals(acceleration, dt, displacement, sperling_method)
    chosen = _chosen(names, displacement is not None)
    return _record(
        {index.name: index.function(signals) for index in chosen}, chosen, sperling_method, ratings
    )


def evaluate_many(
    acceleration: np.ndarray,
    dt: float,
    *,
    displacement: np.ndarray | None = None,
    sperling_method: str = "filter",
    names: Iterable[str] | None = None,
    ratings: bool = True,
    basis: tuple[np.ndarray, np.ndarray] | None = None,
) -> list[dict[str, Any]]:
    """:func:`evaluate` for k records of one length, the columns of ``acceleration`` (N, k)
    (and of ``displacement``): one dict per column, equal to what :func:`evaluate` gives it.

    An index declared ``columns=True`` is computed for every column at once (one FFT of the
    block for the spectral ones); any other index column by column. ``basis`` = (B, C), when
    every record is a combination of m others, ``acceleration == B @ C`` with B (N, m) and
    C (m, k) (a car's locations and seats: combinations of its body's bounce and pitch and the
    passengers' motions): the spectrum and the Wk and Wb histories are then those of B combined
    by C, m FFTs instead of k (the FFT and the weightings are linear; the values agree with the
    records' own to rounding, about 1e-15). B may be a :class:`Signals` of the basis records,
    whose FFTs are then shared by every block combined from it (a car's locations and its seats).
    """
    k = acceleration.shape[1]
    block = Signals(acceleration, dt, displacement, sperling_method)
    if basis is not None:
        b, c = basis
        block._basis = (b if isinstance(b, Signals) else Signals(b, dt), np.asarray(c, dtype=float))  # noqa: SLF001
    chosen = _chosen(names, displacement is not None)
    columns: list[Signals] = []  # one Signals per record, made only for an index that needs it
    values: dict[str, list] = {}
    for index in chosen:
        if index.columns:
            value = np.asarray(index.function(block), dtype=float)  # (k,), or one value for all
            values[index.name] = value.tolist() if value.shape == (k,) else [float(value)] * k
        else:
            columns = columns or [block.column(j) for j in range(k)]
            values[index.name] = [index.function(c) for c in columns]
    return [
        _record({name: v[j] for name, v in values.items()}, chosen, sperling_method, ratings)
        for j in range(k)
    ]


def _chosen(names: Iterable[str] | None, with_displacement: bool) -> list[Index]:
    chosen = [INDICES[name] for name in names] if names is not None else list(INDICES.values())
    return [index for index in chosen if with_displacement or not index.needs_displacement]


def _record(
    values: dict[str, Any], chosen: list[Index], sperling_method: str, ratings: bool
) -> dict[str, Any]:
    """One record's JSON-ready values in registry order, then its limit checks and words."""
    out: dict[str, Any] = {}
    for index in chosen:
        out[index.name] = _plain(values[index.name])
        if index.name == "sperling":
            out["sperling_method"] = str(sperling_method)
    if ratings:
        for index in chosen:
            value = out[index.name]
            if index.limits_key:
                out[index.limits_key] = {
                    limit_key(lim.value): (None if value is None else bool(value <= lim.value))
                    for lim in index.limits
                }
            for scale in index.scales:
                out[scale.key] = scale.rate(value)
    return out


def registry_public() -> list[dict[str, Any]]:
    """JSON-ready list of every registered index, for ``GET /api/indices``.

    Each item: ``name``, ``label``, ``unit``, ``description``, ``source``, ``limits``
    (``[{value, label, passes}]``), ``limits_key``, ``ratings`` (``[{key, label, source,
    bands: [{upper, word, upper_inclusive}]}]``, ``upper`` None for ∞), ``min_record_seconds``,
    ``block_seconds``, ``sweep``, ``carriage``, ``needs_displacement``, ``notes``.
    """
    return [index.public() for index in INDICES.values()]


def _plain(value: object) -> float | None:
    if value is None:
        return None
    number = float(value)  # type: ignore[arg-type]
    return number if math.isfinite(number) else None
