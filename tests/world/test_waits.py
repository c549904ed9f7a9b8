"""A controller that only waits for a time is not run before it (World.first_tick,
ActionRun.sleep_until), unless the physics steps."""

from __future__ import annotations

import pytest

from tests.world.conftest import helper_operator, settings
from world import World
from world.actions import CLOCK_DIGITS, TIME_EPS


def _first_by_search(world: World, since: float, deadline: float) -> int:
    tick = world.ticks + 1
    while round(tick * world.dt, CLOCK_DIGITS) - since + TIME_EPS < deadline:
        tick += 1
    return tick


@pytest.mark.parametrize("control_dt", [0.1, 0.05, 0.03])
def test_first_tick_is_the_first_period_that_meets_the_deadline(control_dt):
    world = World(settings(physics={"control_dt": control_dt}), 0)
    world.advance(1.0)
    since = world.now
    for deadline in (0.0, -1.0, 1e-12, control_dt, 3 * control_dt, 0.7, 2.3, 12.345678901):
        expected = _first_by_search(world, since, deadline)
        assert world.first_tick(since, deadline) == expected, deadline
        assert world.first_tick(since - 0.35, deadline) == _first_by_search(
            world, since - 0.35, deadline)


def test_a_waiting_grasp_is_stepped_twice_and_ends_on_time():
    world = World(settings(), 0)
    run = world.start("manipulator.grasp", {"side": 0}, helper_operator())
    calls = []
    on_step = run.on_step
    run.on_step = lambda dt: calls.append(world.now) or on_step(dt)  # type: ignore[method-assign]
    outcome = world.run_until_done(run)
    assert outcome.success
    assert len(calls) == 2 and calls[-1] == outcome.t_end
    assert outcome.duration + TIME_EPS >= run.T > outcome.duration - world.dt


def test_the_physics_wakes_a_waiting_run():
    world = World(settings(), 0)
    run = world.start("manipulator.grasp", {"side": 0}, helper_operator())
    world.step()
    assert run.wake_tick > world.ticks + 1  # asleep
    world.scene.nodes[0].velocity = (0.1, 0.0)
    world.velocities_changed()
    calls = []
    on_step = run.on_step
    run.on_step = lambda dt: calls.append(world.now) or on_step(dt)  # type: ignore[method-assign]
    world.step()
    assert calls == [world.now]  # stepped after the physics, then asleep again
    assert run.wake_tick > world.ticks + 1
