"""Operator profiles: validation that names the field, learning curves, and
teleoperated times that follow the profile's curve."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from pydantic import ValidationError

from tests.world.conftest import helper_operator, settings
from world import (
    ACTIONS,
    ProfileError,
    SimulatedOperator,
    World,
    WorldSettings,
    make_operator,
    parse_operator_profiles,
)
from world.demo import shipped_profiles

GOOD = {
    "novice": {
        "hand_mass": 5.0,
        "skills": {
            "manipulator": {"dock": {"curve": {"family": "log", "a": -20, "b": 90, "floor": 25}}},
            "crane": {"brace": {"curve": {"family": "power", "first": 40, "asymptote": 15,
                                          "rate": 0.5}}},
        },
    }
}


def _errors(data) -> list[str]:
    with pytest.raises(ProfileError) as info:
        parse_operator_profiles(data)
    return info.value.errors


def test_shipped_profiles_load_and_cover_every_skill():
    profiles = shipped_profiles()
    assert {"novice", "intermediate", "expert", "noisy"} <= set(profiles)
    families = set()
    for profile in profiles.values():
        for skill in ACTIONS:
            families.add(profile.skill(skill).curve.family)
    assert families == {"log", "power", "exponential"}
    assert profiles["noisy"].noise > profiles["expert"].noise


def test_good_profile_loads():
    profiles = parse_operator_profiles(GOOD)
    assert profiles["novice"].skill("crane.brace").curve(1) == 40


def test_unknown_skill_is_refused_naming_the_field():
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    data["novice"]["skills"]["manipulator"]["dokc"] = data["novice"]["skills"]["manipulator"][
        "dock"
    ]
    errors = _errors(data)
    assert any(e.startswith("novice.skills.manipulator.dokc: unknown skill") for e in errors)


def test_negative_mass_is_refused_naming_the_field():
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    data["novice"]["hand_mass"] = -2.0
    assert _errors(data) == ["novice.hand_mass: must be >= 0.01"]


@pytest.mark.parametrize(
    ("curve", "field"),
    [
        ({"family": "power", "first": 40, "asymptote": 15}, "curve.rate: field required"),
        ({"family": "cubic", "a": 1},
         "curve.family: 'cubic' is not one of log, power, exponential"),
        ({"family": "log", "a": 5, "b": 90, "floor": 25}, "curve.a: must be <= 0"),
        ({"family": "exponential", "first": 10, "asymptote": 15, "rate": 0.2},
         "curve: asymptote must not exceed first"),
        ({"family": "log", "a": -1, "b": 90, "floor": 25, "c": 1}, "curve.c: unknown field"),
    ],
)
def test_malformed_curve_is_refused_naming_the_field(curve, field):
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    data["novice"]["skills"]["crane"]["brace"]["curve"] = curve
    errors = _errors(data)
    prefix = "novice.skills.crane.brace."
    assert any(e.startswith(prefix + field) for e in errors), errors


def test_every_error_is_reported_at_once():
    data = yaml.safe_load(yaml.safe_dump(GOOD))
    data["novice"]["hand_mass"] = 0
    data["novice"]["skills"]["eye"] = {"acquier": GOOD["novice"]["skills"]["crane"]["brace"]}
    errors = _errors(data)
    assert len(errors) == 2, errors
    assert "novice.skills.eye.acquier" in str(errors) and "novice.hand_mass" in str(errors)


def test_world_settings_name_the_field():
    with pytest.raises(ValidationError) as info:
        WorldSettings.model_validate({"bodies": {"node_mass": -1.0}})
    assert info.value.errors()[0]["loc"] == ("bodies", "node_mass")
    with pytest.raises(ValidationError) as info:
        WorldSettings.model_validate({"crane": {"stuck_probabilty": 0.5}})
    assert info.value.errors()[0]["loc"] == ("crane", "stuck_probabilty")


def test_curve_families():
    ops = shipped_profiles()
    nov = SimulatedOperator(ops["novice"], "novice")
    c = ops["novice"].skill("manipulator.dock").curve
    assert c(1) == 95.0 and math.isclose(c(4), -24 * math.log(4) + 95)
    assert c(10_000) == 28.0  # the floor
    assert nov.true_expected_time("manipulator.dock") == 95.0
    nov.complete_trial("manipulator.dock")
    assert nov.trials_done("manipulator.dock") == 1
    assert nov.true_expected_time("manipulator.dock") == pytest.approx(c(2))


def _brace_trial(world, op):
    """One teleoperated brace trial (retrying after a slip); its successful attempt."""
    while True:
        out = world.run("crane.brace", {"side": 0, "end": "first"}, op)
        if out.success:
            assert world.run("crane.release", {"side": 0, "end": "first"}).success
            return out
        assert out.result == "failure"


def test_teleoperated_times_follow_the_profile_curve():
    profiles = shipped_profiles()
    n_ops, n_trials = 40, 12
    times = np.zeros((n_ops, n_trials))
    for i in range(n_ops):
        op = SimulatedOperator(profiles["intermediate"], "intermediate")
        world = World(settings(), i)
        for j in range(n_trials):
            assert op.trials_done("crane.brace") == j
            expected = op.true_expected_time("crane.brace")
            assert expected == op.curve_time("crane.brace", j + 1)
            times[i, j] = _brace_trial(world, op).duration
    curve = np.array([profiles["intermediate"].skill("crane.brace").curve(k)
                      for k in range(1, n_trials + 1)])
    ratio = times / curve
    # mean time at each trial index within 10% of the curve (noise sd 0.2, n = 40)
    assert np.all(np.abs(ratio.mean(axis=0) - 1.0) < 0.10), ratio.mean(axis=0)
    # and no trend left in log(time / curve): the learning is the curve's
    slope = np.polyfit(np.arange(n_trials), np.log(ratio).mean(axis=0), 1)[0]
    assert abs(slope) < 0.01, slope
    # the operator does learn: later trials are faster
    assert times[:, -3:].mean() < 0.85 * times[:, :3].mean()


def test_teleoperated_dock_runs_in_the_physics_at_the_operator_pace():
    profiles = shipped_profiles()
    durations = []
    for seed in range(25):
        world = World(settings(), seed)
        op = SimulatedOperator(profiles["expert"], "expert")
        assert world.run("manipulator.grasp", {"side": 0}, helper_operator()).success
        assert world.run("eye.acquire", {"side": 0, "end": "first"}).success
        assert world.run("crane.brace", {"side": 0, "end": "first"}).success
        out = world.run("manipulator.dock", {"side": 0, "end": "first"}, op)
        if out.success:
            assert (0, "first") in world.latches
            assert op.trials_done("manipulator.dock") == 1  # learning on success
            durations.append(out.duration)
    assert len(durations) >= 22  # an expert rarely fails
    curve1 = profiles["expert"].skill("manipulator.dock").curve(1)
    assert abs(np.mean(durations) / curve1 - 1.0) < 0.12


def test_whim_takeover_is_seeded():
    def first_takeover(seed):
        op = helper_operator(takeover_rate=6.0)  # one per 10 s on average
        world = World(settings(), seed)  # the world draws the operator's whims
        run = world.start("manipulator.move", {"side": 0})
        while not run.done:
            if op.wants_control(run, world):
                return world.now
            world.step()
        return None

    assert first_takeover(1) == first_takeover(1)
    times = {first_takeover(s) for s in range(8)}
    assert len(times) > 2
    world = World(settings(), 0)
    run = world.start("manipulator.move", {"side": 0})
    world.advance(5.0)
    assert not run.done
    assert helper_operator().wants_control(run, world) is False  # no whims, no anomaly


def test_set_trials_done_restores_practice():
    op = make_operator("novice", shipped_profiles())
    op.set_trials_done("eye.acquire", 5)
    assert op.trials_done("eye.acquire") == 5
    assert op.true_expected_time("eye.acquire") == op.curve_time("eye.acquire", 6)
    with pytest.raises(KeyError, match="no skill"):
        op.set_trials_done("eye.acquier", 1)
    with pytest.raises(ValueError):
        op.set_trials_done("eye.acquire", -1)
