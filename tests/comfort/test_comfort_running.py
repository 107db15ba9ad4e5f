"""Running r.m.s., MTVV, VDV, Cc_z and the N_MV vertical term against closed forms for sines."""

import math

import numpy as np
import pytest

from railcomfort.comfort import (
    block_rms,
    continuous_comfort,
    continuous_comfort_percentiles,
    location_summary,
    mtvv,
    nmv_vertical,
    running_rms,
    vdv,
    wb_magnitude,
    wk_magnitude,
)

DT = 0.002
T = np.arange(10_000) * DT  # 20 s


def test_running_rms_against_a_direct_loop():
    rng = np.random.default_rng(3)
    x = rng.normal(size=700)
    t, r = running_rms(x, 0.01, tau=1.0)
    m = 100
    direct = [math.sqrt(sum(v * v for v in x[i - m + 1 : i + 1]) / m) for i in range(m - 1, x.size)]
    assert np.allclose(r, direct, rtol=1e-10)
    assert t[0] == pytest.approx(0.99) and t.size == x.size - m + 1


def test_running_rms_of_a_short_record_is_empty():
    t, r = running_rms(np.ones(50), 0.01, tau=1.0)
    assert t.size == r.size == 0


@pytest.mark.parametrize("f", [1.0, 2.0, 5.0, 10.0])
def test_mtvv_and_vdv_of_a_sine(f):
    amplitude = 0.6
    a = amplitude * np.sin(2 * np.pi * f * T)
    aw = amplitude * wk_magnitude(f)
    # 1 s windows hold whole periods: every running value is aw/√2, so MTVV is too
    assert mtvv(a, DT) == pytest.approx(aw / math.sqrt(2), rel=1e-6)
    # ∫ (aw sin)⁴ dt over whole periods = aw⁴ · 3T/8
    assert vdv(a, DT) == pytest.approx(aw * (3 * 20.0 / 8) ** 0.25, rel=1e-6)


@pytest.mark.parametrize("f", [1.0, 2.0, 4.0, 8.0])
def test_continuous_comfort_of_a_sine_is_its_wb_rms_everywhere(f):
    a = 0.5 * np.sin(2 * np.pi * f * T)
    expected = 0.5 * wb_magnitude(f) / math.sqrt(2)
    t, cc = continuous_comfort(a, DT)
    assert t[0] == pytest.approx(5.0 - DT)
    assert np.allclose(cc, expected, rtol=1e-6)
    p = continuous_comfort_percentiles(a, DT)
    assert p["p50"] == pytest.approx(expected, rel=1e-6) and p["p95"] == pytest.approx(expected, rel=1e-6)
    # 4 whole 5 s blocks of the same r.m.s.: the vertical term is 6 times it
    assert nmv_vertical(a, DT) == pytest.approx(6 * expected, rel=1e-6)


def test_cc_percentiles_follow_a_step_in_amplitude():
    a = np.where(T < 10.0, 0.2, 0.6) * np.sin(2 * np.pi * 2.0 * T)
    t, cc = continuous_comfort(a, DT)
    low, high = 0.2 * wb_magnitude(2.0) / math.sqrt(2), 0.6 * wb_magnitude(2.0) / math.sqrt(2)
    # circular (FFT) filtering puts the record's end next to its start: a few % of ringing there
    assert cc[0] == pytest.approx(low, rel=5e-2)
    assert cc[-1] == pytest.approx(high, rel=5e-2)
    assert cc[round(9.0 / DT) - len(T) + cc.size - 1] == pytest.approx(low, rel=1e-2)
    p = continuous_comfort_percentiles(a, DT)
    assert low * 0.99 < p["p50"] < high and p["p95"] == pytest.approx(high, rel=1e-2)


def test_blocks_and_short_records():
    assert np.allclose(block_rms(np.r_[np.ones(5), 2 * np.ones(5), [9.0]], 1.0, block=5.0), [1.0, 2.0])
    short = 0.5 * np.sin(2 * np.pi * 2.0 * T[:1500])  # 3 s
    assert nmv_vertical(short, DT) is None
    assert continuous_comfort_percentiles(short, DT) == {"p50": None, "p95": None, "max": None}
    assert mtvv(short[:400], DT) is None  # 0.8 s < 1 s


def test_summary_values_match_the_functions():
    a = 0.5 * np.sin(2 * np.pi * 2.0 * T)
    s = location_summary(np.zeros_like(a), a, DT)
    assert s["mtvv"] == pytest.approx(mtvv(a, DT), rel=1e-12)
    assert s["vdv"] == pytest.approx(vdv(a, DT), rel=1e-12)
    assert s["continuous_comfort_p95"] == pytest.approx(0.5 * wb_magnitude(2.0) / math.sqrt(2), rel=1e-6)
    assert s["nmv_vertical"] == pytest.approx(6 * s["continuous_comfort_p95"], rel=1e-6)
    assert s["continuous_comfort_scale"] == "very comfortable"  # Cc = 0.151 m/s² < 0.2
    assert s["nmv_vertical_scale"] == "very comfortable"  # 6 · 0.151 = 0.90 < 1
    assert s["iso2631_comfort"] == "not uncomfortable"  # a_w = 0.188 m/s² < 0.315


def test_columns_give_what_each_record_gives_alone():
    """The block forms behind the registry (k records as the columns of one (N, k) array) against
    direct loops over each record: running r.m.s., MTVV, VDV, block r.m.s. and 6·P95."""
    from railcomfort.comfort.running import (
        block_rms_columns,
        mtvv_columns,
        nmv_vertical_columns,
        running_rms_columns,
        vdv_columns,
    )

    rng = np.random.default_rng(5)
    dt = 0.01
    block = np.asfortranarray(
        np.column_stack([rng.normal(size=1200), np.sin(np.arange(1200) * 0.3), np.full(1200, 0.2)])
    )
    m = 100  # 1 s at 0.01 s
    rr = running_rms_columns(block, m)
    assert rr.shape == (1200 - m + 1, 3)
    for j in range(3):
        x = block[:, j]
        direct = [math.sqrt(sum(v * v for v in x[i - m + 1 : i + 1]) / m) for i in range(m - 1, x.size)]
        assert np.allclose(rr[:, j], direct, rtol=1e-10, atol=1e-14)
        assert mtvv_columns(block, dt)[j] == pytest.approx(max(direct), rel=1e-10)
        assert vdv_columns(block, dt)[j] == pytest.approx((dt * sum(v**4 for v in x)) ** 0.25, rel=1e-12)
        blocks = [
            math.sqrt(sum(v * v for v in x[b * 500 : (b + 1) * 500]) / 500) for b in range(2)
        ]  # 5 s blocks
        assert np.allclose(block_rms_columns(block, 500)[:, j], blocks, rtol=1e-12)
        assert nmv_vertical_columns(block, dt)[j] == pytest.approx(6 * np.percentile(blocks, 95.0), rel=1e-12)
        # and the public one-record functions give the same
        assert mtvv(x, dt, weighted=True) == mtvv_columns(block, dt)[j]
        assert nmv_vertical(x, dt, weighted=True) == nmv_vertical_columns(block, dt)[j]
    # records shorter than the window: no rows, and NaN (reported as null) per record
    assert np.isnan(mtvv_columns(block[:50], dt)).all() and mtvv_columns(block[:50], dt).shape == (3,)
    assert np.isnan(nmv_vertical_columns(block[:400], dt)).all()
