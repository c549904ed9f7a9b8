"""Shared helpers for the world tests."""

from __future__ import annotations

import pytest

from world import OperatorProfile, SimulatedOperator, World, WorldSettings

QUIET = {
    "crane": {"stuck_probability": 0.0},
    "clutter": {"occlusion_probability": 0.0, "corner_clutter_probability": 0.0},
}


def settings(**sections) -> WorldSettings:
    """Defaults without random faults, with ``sections`` merged in."""
    data = {k: dict(v) for k, v in QUIET.items()}
    for key, value in sections.items():
        data.setdefault(key, {}).update(value)
    return WorldSettings.model_validate(data)


def helper_operator(**fields) -> SimulatedOperator:
    """A precise operator who never slips, for the pre-scripted grasp."""
    curve = {"curve": {"family": "log", "a": -2.0, "b": 10.0, "floor": 5.0}}
    skills = {
        "manipulator": {a: curve for a in ("grasp", "dock", "release", "move")},
        "eye": {"acquire": curve},
        "crane": {"brace": curve, "release": curve},
    }
    data = {"failure_rate": 0.0, "precision": 0.001, "notice_delay": 2.0, "skills": skills}
    data.update(fields)
    return SimulatedOperator(OperatorProfile.model_validate(data), "helper")


def ready_to_dock(world: World, op: SimulatedOperator, brace: bool = True) -> None:
    """Grasp beam 0, acquire its first end and node 0, brace node 0."""
    out = world.run("manipulator.grasp", {"side": 0}, op)
    assert out.success, out
    out = world.run("eye.acquire", {"side": 0, "end": "first"})
    assert out.success, out
    if brace:
        out = world.run("crane.brace", {"side": 0, "end": "first"})
        assert out.success, out


@pytest.fixture
def op() -> SimulatedOperator:
    return helper_operator()
