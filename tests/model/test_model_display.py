"""Display metadata on the case schema: every field has a display unit; relevance rules point at real fields."""

from __future__ import annotations

import pytest

import railcomfort as rc
from railcomfort.model.display import BRIEF, RELEVANT


def _resolve(schema: dict, node: dict) -> dict:
    while "$ref" in node:
        node = schema["$defs"][node["$ref"].split("/")[-1]]
    for alt in node.get("anyOf", []):
        if alt.get("type") != "null":
            return _resolve(schema, alt)
    return node


def _field(schema: dict, path: str) -> dict:
    node = schema
    prop = None
    for part in path.split("."):
        node = _resolve(schema, node)
        prop = node["properties"][part]
        node = prop
    return prop


def test_every_field_carries_its_display_unit():
    schema = rc.Case.model_json_schema()
    for name, section in schema["$defs"].items():
        for field, prop in section.get("properties", {}).items():
            d = prop["x-display"]
            assert d["factor"] > 0, (name, field)
            if "[" in prop.get("description", ""):
                assert d["si"], (name, field)
    speed = _field(schema, "simulation.speed")["x-display"]
    assert speed["unit"] == "km/h" and speed["factor"] * 72.0 == pytest.approx(20.0)
    assert _field(schema, "simulation.time_step")["x-display"]["unit"] == "ms"
    assert _field(schema, "irregularity.abruptness.depth")["x-display"] == {
        "unit": "mm",
        "factor": 1e-3,
        "si": "m",
    }


def test_relevance_rules_name_real_fields_and_allowed_values():
    schema = rc.Case.model_json_schema()
    assert len(RELEVANT) > 20
    for (section, field), conditions in RELEVANT.items():
        assert field in schema["$defs"][section]["properties"], (section, field)
        for cond in conditions:
            target = _resolve(schema, _field(schema, cond["path"]))
            for value in cond.get("in", []) + cond.get("not_in", []):
                assert value in target["enum"], (cond, target.get("enum"))
    spacing = schema["$defs"]["Vehicle"]["properties"]["car_spacing"]["x-relevant"]
    assert {"path": "vehicle.cars", "gt": 1} in spacing


def test_brief_fields_exist_in_order():
    schema = rc.Case.model_json_schema()
    order = sorted(BRIEF.items(), key=lambda kv: kv[1])
    for (section, field), rank in order:
        assert schema["$defs"][section]["properties"][field]["x-brief"] == rank
