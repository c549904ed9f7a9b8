"""The clock's integer path gives round(tick * dt, CLOCK_DIGITS) exactly."""

import random

from world.actions import CLOCK_DIGITS
from world.clock import EXACT_SECONDS, Clock


def _check(clock: Clock, ticks) -> None:
    for tick in ticks:
        assert clock.at(tick) == round(tick * clock.dt, CLOCK_DIGITS), (clock.dt, tick)


def test_the_control_periods_take_the_integer_path_and_agree_with_round():
    clock = Clock(0.1)
    assert clock.nanos == 100_000_000 and clock.exact_ticks == int(EXACT_SECONDS / 0.1)
    _check(clock, range(300_000))  # a mission is about 10,000 ticks
    last = clock.exact_ticks
    _check(clock, range(last - 100_000, last + 1000))  # to the end of the path, and past it


def test_other_periods_agree_with_round():
    rng = random.Random(7)
    for dt in (0.05, 0.02, 0.3, 0.7, 1.0, 0.123456789, 0.000000001, 0.25):
        clock = Clock(dt)
        assert clock.exact_ticks > 0, dt
        _check(clock, range(20_000))
        _check(clock, (rng.randrange(clock.exact_ticks) for _ in range(20_000)))


def test_a_period_of_more_decimals_calls_round():
    for dt in (1 / 60, 0.1 / 3, 0.1234567891):
        clock = Clock(dt)
        assert clock.exact_ticks == 0, dt
        _check(clock, range(5_000))
