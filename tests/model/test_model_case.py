"""The case schema: defaults, lossless JSON, rejected and questionable input."""

from __future__ import annotations

import json

import pytest
from pydantic import ValidationError

import railcomfort as rc
from railcomfort.errors import CaseError
from railcomfort.model.case import Case, format_errors, validation_errors


def test_empty_case_is_the_paper_example_and_round_trips():
    case = Case.model_validate({})
    assert case == rc.presets.get("paper-example")
    for name in rc.presets.names():
        c = rc.presets.get(name)
        again = Case.model_validate_json(c.model_dump_json())
        assert again == c
        assert again.model_dump_json() == c.model_dump_json()


def test_partial_case_overrides_only_what_it_names():
    case = Case.model_validate({"simulation": {"speed": 35.0}, "vehicle": {"contact": {"model": "hertz"}}})
    assert case.simulation.speed == 35.0
    assert case.simulation.time_step == Case().simulation.time_step
    assert case.vehicle.contact.model == "hertz" and case.vehicle.contact.wheel_radius == 0.43


def _errors(data):
    with pytest.raises(ValidationError) as ei:
        Case.model_validate(data)
    return validation_errors(ei.value)


@pytest.mark.parametrize(
    "data, field, words",
    [
        ({"vehicle": {"car_body_mass": -1}}, "vehicle.car_body_mass", "greater than 0"),
        ({"simulation": {"speed": 0}}, "simulation.speed", "greater than 0"),
        ({"vehicle": {"sprung": 1}}, "vehicle.sprung", "unknown field"),
        ({"track": {"approach_length": 10}}, "track.approach_length", "must be >= 23"),
        ({"track": {"exit_length": 5}}, "track.exit_length", "must be >= 23"),
        (
            {"vehicle": {"wheelbase": 9, "bogie_spacing": 8}},
            "vehicle.wheelbase",
            "must be < vehicle.bogie_spacing",
        ),
        ({"passengers": {"groups": [{"name": "a", "position": 12}]}}, "passengers.groups[0].position", "±10"),
        ({"irregularity": {"fra_class": 7}}, "irregularity.fra_class", "less than or equal to 6"),
        ({"irregularity": {"wavelength_min": 60}}, "irregularity.wavelength_min", "must be <"),
        ({"irregularity": {"spectrum": "measured"}}, "irregularity.profile", "required"),
        (
            {"irregularity": {"abruptness": {"placement": "position", "position": 5}}},
            "irregularity.abruptness.position",
            "must lie on the bridge",
        ),
        (
            {"irregularity": {"profile": {"x": [0, 2, 1], "r": [0, 0, 0]}}},
            "irregularity.profile",
            "strictly increasing",
        ),
        ({"simulation": {"time_step": "fast"}}, "simulation.time_step", "valid number"),
        ({"simulation": {"speed": float("nan")}}, "simulation.speed", "finite"),
        ({"vehicle": {"axle_offsets": [1.0, 2.0]}}, "vehicle.axle_offsets", "start with 0"),
    ],
)
def test_impossible_values_name_the_field_and_the_rule(data, field, words):
    errs = _errors(data)
    assert any(e["field"].startswith(field) and words in e["message"] for e in errs), errs


def test_error_lines_name_field_value_and_rule():
    with pytest.raises(ValidationError) as ei:
        Case.model_validate({"simulation": {"speed": -3}})
    assert format_errors(ei.value) == "simulation.speed: Input should be greater than 0 (got -3)"


def test_questionable_time_step_is_accepted_with_a_warning():
    case = Case.model_validate({"simulation": {"time_step": 0.002}})
    w = case.warnings()
    assert any("contact frequency" in m and "0.002" in m for m in w)
    assert Case().warnings() == []
    beta = Case.model_validate({"simulation": {"newmark_beta": 0.2}}).warnings()
    assert any("conditionally stable" in m for m in beta)


def test_warning_is_carried_in_the_result():
    case = rc.presets.get("moving-force-benchmark").updated({"simulation.newmark_beta": 0.24})
    res = rc.simulate(case)
    assert any("conditionally stable" in m for m in res.summary["warnings"])


def test_json_schema_documents_units():
    schema = Case.model_json_schema()
    text = json.dumps(schema, ensure_ascii=False)
    assert "Secondary suspension damping per bogie [N·s/m]" in text
    assert schema["additionalProperties"] is False


def test_presets_have_sources_and_distinct_values():
    for name in rc.presets.names():
        assert len(rc.presets.describe(name)) > 80
    assert rc.presets.get("paper-example").vehicle.car_body_mass == 32_000.0  # not the printed 3.2 t
    assert rc.presets.get("metro-line5-validation").simulation.speed == pytest.approx(60 / 3.6)
    assert rc.presets.get("metro-line5-validation").irregularity.fra_class == 6
    s300 = rc.presets.get("shinkansen-s300")
    assert (s300.vehicle.car_body_mass, s300.vehicle.wheelset_mass, s300.vehicle.car_length) == (
        41_750.0,
        1_780.0,
        25.0,
    )
    with pytest.raises(KeyError, match="available"):
        rc.presets.get("nope")


def test_one_override_merger_takes_dotted_and_nested_keys():
    from railcomfort.model.case import merge_overrides

    data = Case().model_dump()
    out = merge_overrides(data, {"simulation.speed": 30.0, "vehicle": {"contact": {"model": "hertz"}}})
    assert out["simulation"]["speed"] == 30.0 and out["vehicle"]["contact"]["model"] == "hertz"
    assert out["vehicle"]["contact"]["stiffness"] == 2.3e9  # a nested section merges, it does not replace
    assert Case().updated({"vehicle": {"cars": 2}}).vehicle.cars == 2
    with pytest.raises(CaseError, match="no such case field"):
        Case().updated({"simulation.sped": 3.0})
    with pytest.raises(CaseError, match="not a section"):
        merge_overrides(Case().model_dump(), {"simulation": {"speed": {"value": 3}}})
    with pytest.raises(CaseError, match="dotted parts"):
        merge_overrides({}, {".".join(["a"] * 1000): 1})
    # lenient (service and CLI): new keys go in and the schema judges them
    assert merge_overrides({}, {"vehicle.colour": "red"}) == {"vehicle": {"colour": "red"}}


def test_the_solve_key_is_equal_exactly_when_the_run_is():
    base = rc.presets.get("paper-example")

    def key(**fields):
        return base.updated(fields).solve_key()

    flat = "irregularity.abruptness.depth"
    where = "irregularity.abruptness.placement"
    # depth 0: the defect's placement cannot change the run
    assert key(**{flat: 0.0, where: "peak"}) == key(**{flat: 0.0, where: "valley"}) == key(**{flat: 0.0})
    # a defect: its placement, depth, the speed, the seed all can
    keys = {
        key(**{flat: 0.0007, where: "peak"}),
        key(**{flat: 0.0007, where: "valley"}),
        key(**{flat: 0.0012, where: "peak"}),
        key(**{flat: 0.0, "simulation.speed": 30.0}),
        key(**{flat: 0.0, "irregularity.seed": 2}),
        key(**{flat: 0.0}),
    }
    assert len(keys) == 6
    # the key holds the whole case: the case it stands for validates back from it
    again = rc.Case.model_validate_json(key(**{flat: 0.0007, where: "valley"}))
    assert again == base.updated({flat: 0.0007, where: "valley"})
