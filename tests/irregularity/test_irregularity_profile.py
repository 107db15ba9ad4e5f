"""Random profile sampling: kernel vs a naive sum, variance, PSD, reproducibility, window, defect."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from railcomfort.errors import CaseError
from railcomfort.irregularity import (
    _kernels,
    abruptness_centre,
    abruptness_shape,
    band_variance,
    extent_window,
    fade_length,
    profile,
    psd,
    sampling,
    search_region,
    trig_series,
)
from railcomfort.irregularity.sampling import SEARCH_STEP
from railcomfort.model.case import Case, Irregularity


def naive_series(irregularity: Irregularity, x: np.ndarray) -> np.ndarray:
    """The slow, obvious reference: r(x) = Σ √(2 S(Ωk) ΔΩ) cos(Ωk x + φk), Ωk midpoints."""
    lo, hi = 2 * math.pi / irregularity.wavelength_max, 2 * math.pi / irregularity.wavelength_min
    n = irregularity.harmonics
    dw = (hi - lo) / n
    omega = lo + (np.arange(n) + 0.5) * dw
    phase = np.random.default_rng(irregularity.seed).uniform(0, 2 * math.pi, n)
    amp = np.sqrt(2 * psd(irregularity, omega) * dw)
    return np.sum(amp[:, None] * np.cos(omega[:, None] * x[None, :] + phase[:, None]), axis=0)


def make_case(**irr) -> Case:
    return Case(irregularity=Irregularity(**irr))


def without_defect(irregularity: Irregularity) -> Irregularity:
    return Irregularity.model_validate({**irregularity.model_dump(), "abruptness": {"depth": 0.0}})


# --------------------------------------------------------------------------- the series


@pytest.mark.parametrize("spectrum", ["fra", "german_high", "chinese_ballastless"])
def test_kernel_matches_naive_sum(spectrum):
    it = Irregularity(spectrum=spectrum, harmonics=300, seed=7, extent="everywhere")
    x = np.concatenate([np.linspace(-50.0, 5000.0, 3001), [19_999.37]])
    ref = naive_series(it, x)
    scale = np.std(ref)
    assert np.max(np.abs(profile(it, x) - ref)) < 1e-11 * scale


def test_numpy_twin_matches_numba_kernel():
    it = Irregularity(harmonics=200, seed=3)
    s = trig_series(it)
    x = np.linspace(0.0, 3000.0, 2500)
    cr, ci = s.amplitude * np.cos(s.phase), s.amplitude * np.sin(s.phase)
    a, b = np.empty_like(x), np.empty_like(x)
    _kernels._series_numba(x, s.wavenumber, s.spacing, cr, ci, a)
    _kernels._series_numpy(x, s.wavenumber, s.spacing, cr, ci, b)
    assert np.max(np.abs(a - b)) < 1e-13 * np.std(a)


def test_series_definition():
    it = Irregularity(harmonics=100, wavelength_min=2.0, wavelength_max=40.0, seed=11)
    s = trig_series(it)
    lo, hi = 2 * math.pi / 40.0, 2 * math.pi / 2.0
    assert s.spacing == pytest.approx((hi - lo) / 100)
    assert s.wavenumber[0] == pytest.approx(lo + s.spacing / 2) and s.wavenumber[-1] == pytest.approx(
        hi - s.spacing / 2
    )
    assert np.array_equal(s.phase, np.random.default_rng(11).uniform(0, 2 * math.pi, 100))
    assert np.allclose(s.amplitude, np.sqrt(2 * psd(it, s.wavenumber) * s.spacing), rtol=1e-14, atol=0)


@pytest.mark.parametrize("fra_class", [1, 4, 6])
@pytest.mark.parametrize("band", [(1.0, 50.0), (0.5, 20.0)])
def test_sample_variance_of_long_profile_equals_band_integral(fra_class, band):
    it = Irregularity(
        fra_class=fra_class, wavelength_min=band[0], wavelength_max=band[1], extent="everywhere"
    )
    x = np.arange(0.0, 20_000.0, band[0] / 8)
    r = profile(it, x)
    assert abs(np.mean(r)) < 0.05 * np.std(r)
    assert np.var(r) == pytest.approx(band_variance(it), rel=0.03)


def test_sample_variance_other_spectra():
    for spectrum in ("german_low", "chinese_ballastless"):
        it = Irregularity(spectrum=spectrum, extent="everywhere", seed=5)
        r = profile(it, np.arange(0.0, 20_000.0, 0.125))
        assert np.var(r) == pytest.approx(band_variance(it), rel=0.03)


def test_welch_psd_of_long_sample_matches_model_psd():
    it = Irregularity(fra_class=4, extent="everywhere", seed=2)
    dx = 0.125
    r = profile(it, np.arange(0.0, 40_000.0, dx))
    f, g = signal.welch(r, fs=1 / dx, nperseg=4096)  # G(f) one-sided [m²/(1/m)]
    omega, s_est = 2 * math.pi * f, g / (2 * math.pi)  # per rad/m
    mid = (omega >= 2 * math.pi / 20.0) & (omega <= 2 * math.pi / 2.0)
    ratio = s_est[mid] / psd(it, omega[mid])
    assert np.mean(ratio) == pytest.approx(1.0, abs=0.15)
    # band by band (octaves) too, so a slope error cannot hide behind the mean
    for lam_hi, lam_lo in [(20.0, 10.0), (10.0, 5.0), (5.0, 2.5)]:
        band = (omega >= 2 * math.pi / lam_hi) & (omega < 2 * math.pi / lam_lo)
        assert np.mean(s_est[band] / psd(it, omega[band])) == pytest.approx(1.0, abs=0.2)


# --------------------------------------------------------------------------- reproducibility


def test_same_seed_bit_identical_different_seed_differs():
    x = np.linspace(0.0, 500.0, 20_001)
    a = profile(Irregularity(seed=42, extent="everywhere"), x)
    sampling._series.cache_clear()  # recomputed from scratch, not served from the cache
    b = profile(Irregularity(seed=42, extent="everywhere"), x)
    assert a.tobytes() == b.tobytes()
    c = profile(Irregularity(seed=43, extent="everywhere"), x)
    assert not np.allclose(a, c)
    assert np.corrcoef(a, c)[0, 1] < 0.5


def test_value_at_a_point_does_not_depend_on_the_other_points():
    it = Irregularity(seed=9, extent="everywhere")
    x = np.linspace(0.0, 12_345.0, 9_999)
    r = profile(it, x)
    for i in (0, 1, 2047, 2048, 5000, 9998):
        assert profile(it, x[i]) == r[i]
        assert profile(it, x[i : i + 3])[0] == r[i]


def test_shape_scalar_and_bad_x():
    it = Irregularity(extent="everywhere")
    assert isinstance(profile(it, 3.0), float)
    assert profile(it, np.zeros((3, 4))).shape == (3, 4)
    with pytest.raises(ValueError, match="finite"):
        profile(it, [0.0, math.nan])


def test_spectrum_none_is_zero():
    case = make_case(spectrum="none")
    assert np.array_equal(profile(case.irregularity, np.linspace(0, 90, 50), case=case), np.zeros(50))


# --------------------------------------------------------------------------- extent window


@pytest.mark.parametrize("seed", [1, 4, 6])
def test_bridge_extent_full_on_the_bridge_and_faded_outside_no_steeper_than_the_profile(seed):
    case = make_case(extent="bridge", taper_length=2.0, seed=seed)
    it = case.irregularity
    every = make_case(extent="everywhere", seed=seed)
    xs, xe = case.bridge_start, case.bridge_end
    fade = fade_length(it, case)
    assert fade > 2.0  # the 2 m asked for would make a ramp steeper than the profile's own
    h = 0.001
    x = np.arange(0.0, case.line_length + 1e-9, h)
    r = profile(it, x, case=case)
    full = profile(every.irregularity, x, case=every)
    assert np.all(r[(x < xs - fade) | (x > xe + fade)] == 0.0)
    on = (x >= xs) & (x <= xe)
    assert np.array_equal(r[on], full[on])  # the bridge carries the whole profile
    # the slope the fade adds, w'·r, is no steeper than the profile's own r.m.s. slope
    ts = trig_series(it)
    w = extent_window(it, x, case)
    added = np.abs(np.gradient(w, h) * full)
    rmax = np.max(np.abs(full[(w > 0) & (w < 1)]))
    assert np.max(added) <= math.pi * rmax / (2 * fade) * (1 + 1e-3)
    if rmax <= 3 * math.sqrt(ts.variance):
        assert np.max(added) <= math.sqrt(ts.slope_variance) * (1 + 1e-3)
    assert np.max(added) < np.max(np.abs(np.gradient(full, h)))
    ends = extent_window(
        it, np.array([xs - fade - 1, xs - fade / 2, xs, 45.0, xe, xe + fade / 2, xe + fade + 1]), case
    )
    assert np.allclose(ends, [0, 0.5, 1, 1, 1, 0.5, 0], atol=1e-12)


def test_fade_length_is_the_taper_asked_for_when_that_is_gentle_enough():
    case = make_case(extent="bridge", taper_length=40.0)
    assert fade_length(case.irregularity, case) == 40.0
    flat = make_case(extent="bridge", spectrum="none", taper_length=0.0)
    assert fade_length(flat.irregularity, flat) == 0.0


def test_everywhere_is_the_default_and_the_profile_is_not_zero_on_the_approach():
    case = Case()
    assert case.irregularity.extent == "everywhere"
    x = np.linspace(0.0, case.bridge_start, 3001)
    r = profile(case.irregularity, x, case=case)
    assert np.std(r) > 0.3 * math.sqrt(trig_series(case.irregularity).variance)


def test_the_random_profile_is_anchored_at_the_bridge_start():
    """Lengthening the approach moves the line, not the profile under the bridge."""
    short = make_case(seed=5)
    long = Case(track={"approach_length": 60.0}, irregularity={"seed": 5})
    s = np.linspace(-25.0, 40.0, 2001)  # distance from the first support
    a = profile(short.irregularity, short.bridge_start + s, case=short)
    b = profile(long.irregularity, long.bridge_start + s, case=long)
    assert np.allclose(a, b, rtol=0, atol=1e-15)
    assert np.array_equal(
        profile(short.irregularity, s), trig_series(short.irregularity)(s)
    )  # no case: s = x


def test_everywhere_extent_and_no_case_apply_no_window():
    case = make_case(extent="everywhere")
    x = np.linspace(0.0, 90.0, 901)
    assert np.array_equal(
        profile(case.irregularity, x, case=case), profile(case.irregularity, x - case.bridge_start)
    )
    bridge_case = make_case(extent="bridge")
    assert np.all(extent_window(bridge_case.irregularity, x) == 1.0)


# --------------------------------------------------------------------------- abruptness


def base_on_region(case: Case) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    flat = without_defect(case.irregularity)
    lo, hi = search_region(case.irregularity, case)
    grid = np.arange(lo, hi, 0.001)
    bridge = np.arange(case.bridge_start, case.bridge_end, 0.001)
    return grid, profile(flat, grid, case=case), profile(flat, bridge, case=case)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
@pytest.mark.parametrize("extent", ["bridge", "everywhere"])
def test_peak_and_valley_placement(seed, extent):
    for placement, pick in (("peak", np.max), ("valley", np.min)):
        case = make_case(
            seed=seed, extent=extent, abruptness={"depth": 0.0012, "length": 1.0, "placement": placement}
        )
        x0 = abruptness_centre(case.irregularity, case)
        grid, base, _ = base_on_region(case)
        assert grid[0] - 1e-9 <= x0 <= grid[-1] + 1e-3
        at = profile(without_defect(case.irregularity), x0, case=case)
        # within the grid step: |r'| ≤ max slope, so the miss is below slope·step/2
        slack = np.max(np.abs(np.diff(base))) / 0.001 * SEARCH_STEP / 2
        assert abs(at - pick(base)) <= slack
        assert np.std(base) > 10 * slack  # the check is meaningful


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_middle_placement_is_the_mean_crossing_nearest_the_centre(seed):
    case = make_case(seed=seed, abruptness={"depth": 0.0007, "placement": "middle"})
    x0 = abruptness_centre(case.irregularity, case)
    grid, base, bridge_part = base_on_region(case)
    mean = np.mean(bridge_part)
    at = profile(without_defect(case.irregularity), x0, case=case)
    assert abs(at - mean) < 2e-3 * np.std(base)
    # nearest to the centre: no crossing strictly between the centre and x0
    mid = 0.5 * (case.bridge_start + case.bridge_end)
    lo, hi = sorted((mid, x0))
    between = (grid > lo + 0.02) & (grid < hi - 0.02)
    if np.count_nonzero(between) > 1:
        d = base[between] - mean
        assert np.all(d > 0) or np.all(d < 0)


def test_defect_depth_length_and_placement_at_position():
    case = make_case(
        seed=8, abruptness={"depth": 0.0012, "length": 2.0, "placement": "position", "position": 47.3}
    )
    it = case.irregularity
    assert abruptness_centre(it, case) == 47.3
    flat = without_defect(it)
    x = np.linspace(40.0, 55.0, 15_001)
    dip = profile(it, x, case=case) - profile(flat, x, case=case)
    assert np.max(dip) == pytest.approx(0.0012, rel=1e-9)
    assert x[np.argmax(dip)] == pytest.approx(47.3, abs=1e-3)
    support = x[dip > 1e-12]
    assert support[0] == pytest.approx(46.3, abs=2e-3) and support[-1] == pytest.approx(48.3, abs=2e-3)
    assert np.all(dip[(x < 46.3 - 1e-9) | (x > 48.3 + 1e-9)] == 0.0)
    # cosine shape: half depth at a quarter length from the centre
    assert abruptness_shape(it.abruptness, 47.3 + 0.5, 47.3) == pytest.approx(0.0006, rel=1e-12)


def test_bump_and_zero_depth():
    bump = make_case(spectrum="none", abruptness={"depth": -0.0005, "placement": "peak"})
    x = np.linspace(30.0, 60.0, 3001)
    r = profile(bump.irregularity, x, case=bump)
    assert np.min(r) == pytest.approx(-0.0005, rel=1e-9)
    assert x[np.argmin(r)] == pytest.approx(45.0, abs=0.01)  # flat profile: bridge centre
    zero = make_case(seed=3, extent="bridge", abruptness={"depth": 0.0, "placement": "valley"})
    windowed = extent_window(zero.irregularity, x, zero) * trig_series(zero.irregularity)(
        x - zero.bridge_start
    )
    assert np.array_equal(profile(zero.irregularity, x, case=zero), windowed)


def test_search_region_excludes_half_the_defect_length():
    case = make_case(extent="bridge", taper_length=3.0, abruptness={"length": 4.0})
    assert search_region(case.irregularity, case) == (32.0, 58.0)  # the fade lies off the bridge
    every = make_case(extent="everywhere", taper_length=3.0, abruptness={"length": 4.0})
    assert search_region(every.irregularity, every) == (32.0, 58.0)
    for seed in range(6):
        c = make_case(
            seed=seed, taper_length=3.0, abruptness={"length": 4.0, "placement": "peak", "depth": 1e-3}
        )
        assert 35.0 - 1e-9 <= abruptness_centre(c.irregularity, c) <= 55.0 + 1e-9


def test_placement_by_the_profile_needs_the_case():
    it = Irregularity(abruptness={"depth": 0.001, "placement": "peak"})
    with pytest.raises(CaseError, match="needs the bridge limits") as err:
        profile(it, [1.0, 2.0])
    assert err.value.field == "irregularity.abruptness.placement"
    pos = Irregularity(
        spectrum="none", abruptness={"depth": 0.001, "placement": "position", "position": 40.0}
    )
    assert profile(pos, 40.0) == pytest.approx(0.001)


def test_profile_of_a_long_line_is_fast_enough():
    import time

    it = Irregularity(extent="everywhere")
    x = np.linspace(0.0, 2000.0, 50_000)
    profile(it, x[:10])  # compile / load the cache
    t = time.perf_counter()
    profile(it, x)
    assert time.perf_counter() - t < 1.0  # ~0.1 s expected; generous for a loaded CI machine


@pytest.mark.parametrize(
    "irr",
    [
        {"seed": 3},
        {"seed": 4, "extent": "bridge", "abruptness": {"depth": 0.0012, "placement": "valley"}},
        {"spectrum": "german_high", "seed": 2, "wavelength_min": 0.5},
    ],
)
def test_the_solvers_fast_sampler_equals_the_profile(irr):
    """sampler(case) reads a cached Hermite grid: within 1e-5 σ of the exact series, window and defect exact."""
    case = make_case(**irr)
    x = np.linspace(-120.0, case.line_length + 20.0, 40001)  # lead-in before the line, too
    exact = profile(case.irregularity, x, case=case)
    fast = sampling.sampler(case)(x)
    sigma = math.sqrt(trig_series(case.irregularity).variance)
    assert np.max(np.abs(fast - exact)) < 1e-5 * sigma
    assert np.array_equal(sampling.sampler(case)(x[::7]), fast[::7])  # a point does not depend on the others


def test_hermite_kernel_is_exact_for_a_cubic_and_equals_its_numpy_twin():
    """The sampler's interpolation between grid values and slopes: exact (to rounding) for a
    cubic, whose values and slopes it is given; the compiled kernel and the numpy twin that
    NUMBA_DISABLE_JIT runs give the same bits, off the grid's ends too (clipped intervals)."""
    h, base = 0.25, -3.0
    grid = base + h * np.arange(41)

    def cubic(x):
        return 0.3 * x**3 - 1.1 * x**2 + 0.7 * x - 2.0

    def slope(x):
        return 0.9 * x**2 - 2.2 * x + 0.7

    x = np.linspace(base, grid[-1], 997).reshape(-1, 1) * np.ones((1, 3))  # any shape
    r = _kernels.hermite(x, base, h, cubic(grid), slope(grid))
    assert r.shape == x.shape
    assert np.allclose(r, cubic(x), rtol=1e-12, atol=1e-12)
    wide = np.linspace(base - 2.0, grid[-1] + 2.0, 501)  # beyond the grid: the end intervals extended
    twin = np.empty(wide.size)
    _kernels._hermite_numpy(wide, base, h, cubic(grid), slope(grid), twin)
    assert np.array_equal(_kernels.hermite(wide, base, h, cubic(grid), slope(grid)), twin)
    assert np.allclose(twin, cubic(wide), rtol=1e-12, atol=1e-12)  # a cubic's Hermite extension is itself
