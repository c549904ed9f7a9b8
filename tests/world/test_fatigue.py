"""Simulated fatigue: an operator whose profile sets it is slower after
recent work and recovers with rest; without the setting, or without a
clock, nothing changes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.world.conftest import helper_operator
from world import ProfileError, parse_operator_profiles
from world.demo import shipped_profiles

FATIGUE = {"alpha": 1.0, "time_constant": 100.0}


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _tired():
    operator = helper_operator(noise=0.0, fatigue=FATIGUE)
    clock = Clock()
    operator.attach_clock(clock)
    return operator, clock


def test_times_inflate_with_recent_work_and_recover_with_rest():
    operator, clock = _tired()
    rested = operator.true_expected_time("manipulator.dock")
    first, _ = operator.draw_attempt("manipulator.dock", np.random.default_rng(0))
    assert first == pytest.approx(rested)  # nothing worked yet: W = 0
    clock.now = first  # back to back
    w = 1.0 - math.exp(-first / 100.0)
    assert operator.recent_work() == pytest.approx(w)
    assert operator.fatigue_factor() == pytest.approx(1.0 + w)
    assert operator.true_expected_time("eye.acquire") == pytest.approx(10.0 * (1.0 + w))
    clock.now = first + 300.0  # three time constants of rest
    assert operator.recent_work() == pytest.approx(w * math.exp(-3.0))


def test_work_without_a_break_tends_to_alpha():
    operator, clock = _tired()
    rng = np.random.default_rng(0)
    for _ in range(60):
        t, _ = operator.draw_attempt("eye.acquire", rng)
        clock.now += t
    assert operator.fatigue_factor() == pytest.approx(2.0, abs=0.02)


def test_no_setting_or_no_clock_changes_nothing():
    plain, tired_unclocked = (
        helper_operator(noise=0.2),
        helper_operator(noise=0.2, fatigue=FATIGUE),
    )

    def draws(operator):  # the same generator's draws for each
        rng = np.random.default_rng(3)
        return [operator.draw_attempt("manipulator.dock", rng) for _ in range(5)]

    a = draws(plain)
    assert draws(tired_unclocked) == a and tired_unclocked.fatigue_factor() == 1.0
    clocked = helper_operator(noise=0.2)
    clocked.attach_clock(Clock())
    assert draws(clocked) == a


def test_the_shipped_tired_profile_and_bad_settings():
    assert shipped_profiles()["tired"].fatigue is not None
    assert shipped_profiles()["expert"].fatigue is None
    data = {"x": {"fatigue": {"alpha": -1.0}, "skills": {}}}
    with pytest.raises(ProfileError) as info:
        parse_operator_profiles(data)
    assert info.value.errors == ["x.fatigue.alpha: must be > 0"]
