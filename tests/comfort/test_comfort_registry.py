"""The index registry: it drives location_summary, publishes JSON, and the scales match the rating functions."""

import json
import math

import numpy as np
import pytest

from railcomfort import comfort
from railcomfort.comfort import (
    GBT5599_SCALE,
    INDICES,
    MIN_RECORD_SECONDS,
    SPERLING_SCALE,
    SPERLING_WORD_SCALE,
    Index,
    Limit,
    Scale,
    carriage_indices,
    gbt5599_grade,
    location_summary,
    register_index,
    registry_public,
    short_record_warnings,
    sperling_comfort_scale,
    summary_keys,
    sweep_indices,
    unregister_index,
)

DT = 0.005
T = np.arange(2000) * DT
A = 0.5 * np.sin(2 * np.pi * 2.0 * T)


@pytest.fixture
def peak_to_peak():
    index = Index(
        name="peak_to_peak",
        label="peak-to-peak a",
        unit="m/s²",
        function=lambda s: float(np.ptp(s.acceleration)),
        source="a test",
        limits=(Limit(0.5, "0.5 m/s²"), Limit(2.0, "2 m/s²")),
        limits_key="peak_to_peak_within",
        scales=(
            Scale(
                "peak_to_peak_words",
                "test words",
                "a test",
                ((0.5, "small", True), (math.inf, "large", False)),
            ),
        ),
    )
    register_index(index)
    yield index
    unregister_index("peak_to_peak")


def test_a_new_index_registered_in_a_test_appears_in_the_summary_and_the_public_registry(peak_to_peak):
    s = location_summary(np.zeros_like(A), A, DT)
    assert s["peak_to_peak"] == pytest.approx(1.0, rel=1e-3)
    assert s["peak_to_peak_within"] == {"0.5": False, "2.0": True}
    assert s["peak_to_peak_words"] == "large"
    assert "peak_to_peak" in summary_keys() and list(s) == list(summary_keys())
    public = {item["name"]: item for item in registry_public()}
    assert public["peak_to_peak"]["unit"] == "m/s²"
    assert public["peak_to_peak"]["ratings"][0]["bands"][-1] == {
        "upper": None,
        "word": "large",
        "upper_inclusive": False,
    }


def test_unregistering_removes_it_again():
    assert "peak_to_peak" not in INDICES
    assert "peak_to_peak" not in location_summary(np.zeros_like(A), A, DT)
    with pytest.raises(KeyError, match="registered"):
        unregister_index("peak_to_peak")


def test_duplicate_names_are_refused():
    with pytest.raises(ValueError, match="already registered"):
        register_index(INDICES["sperling"])


def test_public_registry_is_json_and_complete():
    items = registry_public()
    assert json.loads(json.dumps(items)) == items
    names = [item["name"] for item in items]
    assert names == list(INDICES)
    required = {"name", "label", "unit", "limits", "ratings", "source", "min_record_seconds", "block_seconds", "sweep",
                "carriage", "notes", "description"}  # fmt: skip
    for item in items:
        assert required <= set(item), item["name"]
        assert item["source"], item["name"]
    nmv = next(i for i in items if i["name"] == "nmv_vertical")
    assert "lateral" in nmv["notes"] and "not N_MV" in nmv["notes"]
    mx = next(i for i in items if i["name"] == "max_abs_acceleration")
    assert [lim["value"] for lim in mx["limits"]] == list(comfort.LIMITS)


def test_min_record_seconds_come_from_the_registry():
    assert MIN_RECORD_SECONDS == {"sperling": 2.0, "iso2631_wk_rms": 2.5}
    assert {
        n: i.min_record_seconds for n, i in INDICES.items() if n in MIN_RECORD_SECONDS
    } == MIN_RECORD_SECONDS
    warnings = short_record_warnings(0.56, "bridge")
    assert any("sperling needs" in w for w in warnings) and any("iso2631_wk_rms needs" in w for w in warnings)
    assert short_record_warnings(3.3, "bridge") == []
    blocks = short_record_warnings(3.3, "bridge", blocks=True)
    assert {w.split(" block ")[1].split()[0] for w in blocks} == {
        "continuous_comfort_p50", "continuous_comfort_p95", "continuous_comfort_max", "nmv_vertical"}  # fmt: skip


def test_columns_are_evaluated_as_one_record_each(peak_to_peak):
    """k records as the columns of one block (a car's locations, its seats) give what each gives
    alone, through the one-FFT path (columns=True) and column by column (an index without it)."""
    rng = np.random.default_rng(3)
    block = np.column_stack([A, 0.3 * A + 0.05 * rng.standard_normal(A.size), np.full(A.size, 0.2), A[::-1]])
    disp = np.cumsum(block, axis=0) * DT * DT
    assert not peak_to_peak.columns
    many = comfort.evaluate_many(block, DT, displacement=disp, sperling_method="peak")
    assert len(many) == block.shape[1]
    for j in range(block.shape[1]):
        one = comfort.evaluate(
            np.ascontiguousarray(block[:, j]),
            DT,
            displacement=np.ascontiguousarray(disp[:, j]),
            sperling_method="peak",
        )
        assert list(many[j]) == list(one)  # the same keys in the same order
        for key, value in one.items():
            if isinstance(value, float):
                assert many[j][key] == pytest.approx(value, rel=1e-12, abs=1e-15), (key, j)
            else:
                assert many[j][key] == value, (key, j)
    # a constant record: the spectral indices are exactly 0, as for a single record
    assert many[2]["sperling"] == 0.0 and many[2]["iso2631_wk_rms"] == 0.0
    assert many[2]["max_abs_acceleration"] == pytest.approx(0.2)
    # and against the stand-alone functions
    assert many[0]["sperling_filter_form"] == pytest.approx(comfort.sperling(A, DT), rel=1e-12)
    assert many[1]["iso2631_wk_rms"] == pytest.approx(comfort.iso2631_wk_rms(block[:, 1], DT), rel=1e-12)
    values_only = comfort.evaluate_many(block, DT, names=carriage_indices(), ratings=False)
    assert set(values_only[0]) == {*carriage_indices(), "sperling_method"}


def test_sweep_and_carriage_flags():
    assert set(sweep_indices()) >= {"max_abs_acceleration", "sperling"}
    assert set(carriage_indices()) == {"max_abs_acceleration", "sperling", "iso2631_wk_rms"}


@pytest.mark.parametrize(
    "wz", [0.0, 0.99, 1.0, 2.0, 2.49, 2.5, 2.6, 2.75, 2.9, 3.0, 3.0001, 3.25, 3.4999, 3.5, 3.9, 4.0, 7.0]
)
def test_the_scales_equal_the_rating_functions_at_every_boundary(wz):
    assert GBT5599_SCALE.rate(wz) == gbt5599_grade(wz)
    assert SPERLING_WORD_SCALE.rate(wz) == sperling_comfort_scale(wz)


def test_the_sperling_35_step_has_its_full_words():
    # Sperling's scale at 3.5 (Garg & Dukkipati's table): "extremely irregular, unpleasant, annoying; prolonged
    # exposure intolerable" — frontend/js/format.js drops the second half; the registry publishes the full words.
    assert (
        dict(SPERLING_SCALE)[3.5]
        == "extremely irregular, unpleasant, annoying; prolonged exposure intolerable"
    )
    assert sperling_comfort_scale(3.6) == dict(SPERLING_SCALE)[3.5]


@pytest.mark.parametrize(
    ("value", "cc", "nmv", "iso"),
    [
        (0.1, "very comfortable", "very comfortable", "not uncomfortable"),
        (0.2, "comfortable", "very comfortable", "not uncomfortable"),
        (0.3, "medium", "very comfortable", "not uncomfortable"),
        (0.4, "less comfortable", "very comfortable", "a little uncomfortable"),
        (1.0, "less comfortable", "comfortable", "uncomfortable"),
        (2.0, "less comfortable", "medium", "very uncomfortable"),
        (4.0, "less comfortable", "uncomfortable", "extremely uncomfortable"),
        (5.0, "less comfortable", "very uncomfortable", "extremely uncomfortable"),
    ],
)
def test_en12299_and_iso2631_words(value, cc, nmv, iso):
    assert comfort.CONTINUOUS_COMFORT_SCALE.rate(value) == cc
    assert comfort.NMV_SCALE.rate(value) == nmv
    assert comfort.ISO2631_COMFORT_SCALE.rate(value) == iso


def test_a_blocks_columns_take_their_weighted_histories_from_the_block():
    """One inverse FFT of the block gives every column's Wk and Wb history, equal to weighting
    the column alone (comfort.wk_weighted / wb_weighted)."""
    from railcomfort.comfort.registry import Signals

    rng = np.random.default_rng(8)
    block = np.column_stack([A, 0.5 * A + 0.02 * rng.standard_normal(A.size), np.full(A.size, 0.3)])
    signals = Signals(block, DT)
    for j in range(block.shape[1]):
        col = signals.column(j)
        alone = np.ascontiguousarray(block[:, j])
        for got, ref in ((col.wk, comfort.wk_weighted(alone, DT)), (col.wb, comfort.wb_weighted(alone, DT))):
            assert got.shape == alone.shape
            assert np.abs(got - ref).max() <= 1e-12 * max(np.abs(ref).max(), 1e-300)
    assert np.abs(signals.column(2).wk).max() < 1e-15  # a constant record weights to (round-off) zero
    assert "wk" in signals.__dict__  # computed once, on the block


def test_records_given_as_combinations_of_a_basis_give_what_their_own_ffts_give():
    """A carriage's seats are combinations of a few records: evaluate_many with ``basis`` (their
    spectra combined) against the seats' own FFTs, for every carriage index, on a record of a
    prime length (4001 samples)."""
    rng = np.random.default_rng(11)
    n = 4001
    b = np.column_stack([rng.standard_normal(n), 0.1 * rng.standard_normal(n), np.sin(np.arange(n) * 0.05)])
    c = np.vstack([np.ones(5), -np.linspace(-10, 10, 5), np.linspace(0, 1, 5)])
    seats = np.asfortranarray(b @ c)
    names = carriage_indices()
    plain = comfort.evaluate_many(seats, DT, names=names, ratings=False)
    combined = comfort.evaluate_many(seats, DT, names=names, ratings=False, basis=(b, c))
    for one, other in zip(plain, combined):
        for name in names:
            assert other[name] == pytest.approx(one[name], rel=1e-12), name
    # the spectra come from the basis: a basis the seats do not equal gives other spectral values
    # (and the same time-domain ones)
    doubled = comfort.evaluate_many(seats, DT, names=names, ratings=False, basis=(b, 2 * c))
    assert doubled[0]["iso2631_wk_rms"] == pytest.approx(2 * plain[0]["iso2631_wk_rms"], rel=1e-12)
    assert doubled[0]["max_abs_acceleration"] == plain[0]["max_abs_acceleration"]


def test_every_index_of_records_combined_from_a_shared_basis_is_what_the_records_give():
    """A car's locations and seats share one Signals of their basis records: every index (the
    weighted-history ones, Wk and Wb, included) equals the records' own evaluation to 1e-12 on a
    prime-length record, and the basis's spectrum and weighted histories are computed once."""
    from railcomfort.comfort.registry import Signals

    rng = np.random.default_rng(12)
    n = 4001
    b = np.column_stack([rng.standard_normal(n), 0.1 * rng.standard_normal(n), np.sin(np.arange(n) * 0.05)])
    disp = np.asfortranarray(np.cumsum(np.cumsum(b, axis=0), axis=0)[:, :2] * DT**2)
    shared = Signals(b, DT)
    for c in (
        np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]),
        np.array([[1.0, 1.0], [-8.0, 8.0], [0.5, 0.0]]),
    ):
        records = np.asfortranarray(b @ c)
        plain = comfort.evaluate_many(records, DT, displacement=disp)
        combined = comfort.evaluate_many(records, DT, displacement=disp, basis=(shared, c))
        assert set(plain[0]) == set(combined[0]) and len(plain[0]) > 20
        for one, other in zip(plain, combined):
            for name, value in one.items():
                if isinstance(value, float):
                    assert other[name] == pytest.approx(value, rel=1e-12, abs=1e-15), name
                else:
                    assert other[name] == value, name
    assert {"spectrum", "wk", "wb"} <= set(shared.__dict__)  # the basis's FFTs, once for both blocks


def test_a_seat_that_cancels_its_basis_records_keeps_its_digits():
    """Records that are near-cancelling differences of their basis records (a seat near the node
    of the body's pitch: what is left of bounce − 8·pitch is d = 1e-1 … 1e-6 of the terms) lose
    no more digits than combining their spectra loses (about 1e-16/d relative: the matrix form
    cᵀ·G·c alone would lose 1e-16/d², 2e-10 at d = 1e-3); an ordinary combination takes the
    basis's matrices, computed once, to 1e-12 of the records' own FFTs."""
    from railcomfort.comfort.registry import Signals

    rng = np.random.default_rng(13)
    n = 3001
    bounce = rng.standard_normal(n)
    lever = 8.0
    depths = [1e-1, 1e-2, 1e-3, 1e-4, 1e-6]
    b = np.column_stack([bounce, *[(bounce + d * rng.standard_normal(n)) / lever for d in depths]])
    c = np.zeros((b.shape[1], len(depths) + 1))
    c[0, :] = 1.0
    for j in range(len(depths)):
        c[j + 1, j] = -lever  # bounce − 8·pitch_j: exactly the d-sized rest, in the time domain
    c[1, -1] = 0.5  # an ordinary combination
    records = np.asfortranarray(b @ c)
    names = ["sperling", "iso2631_wk_rms"]
    plain = comfort.evaluate_many(records, DT, names=names, ratings=False)
    shared = Signals(b, DT)
    combined = comfort.evaluate_many(records, DT, names=names, ratings=False, basis=(shared, c))
    for j, (one, other) in enumerate(zip(plain, combined)):
        rel = 1e-13 + 1e-14 / depths[j] if j < len(depths) else 1e-12
        for name in names:
            assert other[name] == pytest.approx(one[name], rel=rel), (j, name)
    assert set(shared.__dict__["_grams"]) == {"sperling_filter", "wk"}  # the basis's matrices, once
