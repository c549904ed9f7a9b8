"""Every number a world or an operator profile takes is finite and within
stated bounds, and the bounds are in the JSON Schema an editor reads: the
class of fault where `.inf` aborted Chipmunk or `1e300` overflowed."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest
from pydantic import BaseModel, ValidationError

from world import WorldSettings
from world.operators import OperatorProfile, SkillProfile

NUMBER_TYPES = {"number", "integer"}


def numeric_leaves(schema: dict, defs: dict, path: tuple = ()) -> Iterator[tuple[tuple, dict]]:
    """(path, schema) of every number or integer a document can hold."""
    if "$ref" in schema:
        yield from numeric_leaves(defs[schema["$ref"].rsplit("/", 1)[-1]], defs, path)
        return
    for option in schema.get("anyOf", []) + schema.get("oneOf", []):
        yield from numeric_leaves(option, defs, path)
    if schema.get("type") in NUMBER_TYPES:
        yield path, schema
    for name, sub in schema.get("properties", {}).items():
        yield from numeric_leaves(sub, defs, (*path, name))
    if isinstance(schema.get("items"), dict):
        yield from numeric_leaves(schema["items"], defs, (*path, 0))
    if isinstance(schema.get("additionalProperties"), dict):
        yield from numeric_leaves(schema["additionalProperties"], defs, (*path, "*"))


def leaves_of(model: type[BaseModel]) -> list[tuple[tuple, dict]]:
    schema = model.model_json_schema()
    return list(numeric_leaves(schema, schema.get("$defs", {})))


@pytest.mark.parametrize("model", [WorldSettings, OperatorProfile, SkillProfile])
def test_every_number_has_both_bounds_in_the_schema(model):
    leaves = leaves_of(model)
    assert len(leaves) > 5
    unbounded = [
        path
        for path, s in leaves
        if not (
            {"minimum", "exclusiveMinimum"} & s.keys()
            and {"maximum", "exclusiveMaximum"} & s.keys()
        )
    ]
    assert unbounded == []


def world_fields() -> list[tuple[str, str]]:
    return [
        (section, name)
        for section, field in WorldSettings.model_fields.items()
        for name, inner in field.annotation.model_fields.items()  # type: ignore[union-attr]
        if inner.annotation in (float, int)
    ]


@pytest.mark.parametrize(("section", "name"), world_fields())
@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan, 1e300])
def test_no_world_number_takes_an_infinite_or_huge_value(section, name, value):
    with pytest.raises(ValidationError) as caught:
        WorldSettings.model_validate({section: {name: value}})
    assert caught.value.errors()[0]["loc"][:2] == (section, name)


@pytest.mark.parametrize("value", [math.inf, math.nan, 1e300])
@pytest.mark.parametrize(
    "name", ["precision", "hand_mass", "notice_delay", "takeover_rate", "switch_in_time"]
)
def test_no_profile_number_takes_an_infinite_or_huge_value(name, value):
    curve = {"family": "log", "a": -1.0, "b": 10.0, "floor": 1.0}
    profile = {"skills": {"manipulator": {"dock": {"curve": curve}}}, name: value}
    with pytest.raises(ValidationError):
        OperatorProfile.model_validate(profile)


def test_the_world_bounds_are_wide_enough_for_the_shipped_defaults():
    settings = WorldSettings()
    for path, schema in leaves_of(WorldSettings):
        value: object = settings
        for key in path:
            value = value[key] if isinstance(key, int) else getattr(value, key, None)
            if value is None or (isinstance(value, list) and not value):
                break
        if isinstance(value, (int, float)):
            assert schema.get("minimum", -math.inf) <= value <= schema.get("maximum", math.inf)
