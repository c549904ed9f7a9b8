"""A person's attempts (world.driven): the motion from their commands, the
verdict from the same checks as every attempt, the time on their clock."""

import pytest
from pymunk import Vec2d

from world import World
from world.driven import DISCONNECTED, GRASP_START
from world.person import Person


class Clock:
    """The person's clock, set by hand (their attempts are timed on it)."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def person_in(world):
    clock = Clock()
    person = Person("ada", clock=clock)
    person.connected = True
    return person, clock


def drive_to(world, run, person, part, goal, steps=400):
    """Steer `part()` (a pose's x, y) to `goal` with drive commands."""
    for _ in range(steps):
        x, y = part()
        ex, ey = goal[0] - x, goal[1] - y
        if abs(ex) < 1e-4 and abs(ey) < 1e-4:
            person.controls.drive(run.agent, 0.0, 0.0, 0.0)
            return
        person.controls.drive(run.agent, ex / world.dt, ey / world.dt, 0.0)
        world.step()
    raise AssertionError("did not get there")


def test_a_grip_at_the_beams_middle_seats_it_and_the_time_is_the_persons():
    world = World(seed=3)
    person, clock = person_in(world)
    run = world.start_driven("manipulator.grasp", {"side": 0}, person)
    assert run.target is not None
    hand = lambda: tuple(world.arm_pose()[0])  # noqa: E731
    start = Vec2d(*hand())
    assert (start - Vec2d(*run.target[:2])).length == pytest.approx(GRASP_START)
    drive_to(world, run, person, hand, run.target[:2])
    clock.now += 7.5
    person.controls.actions.append("grip")
    world.step()
    assert run.done and run.outcome.result == "success" and world.held == 0
    assert run.outcome.duration == pytest.approx(7.5)  # the person's clock, not the world's
    assert person.trials_done("manipulator.grasp") == 1


def test_a_grip_off_the_middle_fails_as_the_seat_tolerance_says():
    world = World(seed=3)
    person, _ = person_in(world)
    run = world.start_driven("manipulator.grasp", {"side": 0}, person)
    person.controls.actions.append("grip")  # where the hand starts: 80 mm off
    world.step()
    assert run.outcome.result == "failure" and "not seated" in run.outcome.detail
    assert world.held is None and person.trials_done("manipulator.grasp") == 0


@pytest.mark.parametrize("offset, result", [(0.0, "success"), (0.05, "failure")])
def test_the_hooks_tolerance_decides_a_clamp(offset, result):
    world = World(seed=3)
    person, _ = person_in(world)
    run = world.start_driven("crane.brace", {"side": 0, "end": "first"}, person)
    hook = lambda: tuple(world.scene.hook.position)  # noqa: E731
    drive_to(world, run, person, hook, (run.target[0] + offset, run.target[1]))
    person.controls.actions.append("clamp")
    world.step()
    assert run.outcome.result == result
    assert world.braced(0) is (result == "success")


def test_driving_is_no_faster_than_the_agents_top_speed():
    world = World(seed=3)
    person, _ = person_in(world)
    run = world.start_driven("crane.brace", {"side": 0, "end": "first"}, person)
    before = Vec2d(*world.scene.hook.position)
    person.controls.drive("crane", 50.0, 0.0, 0.0)
    world.step()
    moved = (Vec2d(*world.scene.hook.position) - before).length
    assert moved == pytest.approx(world.settings.crane.speed * world.dt)
    assert not run.done


def test_a_console_that_goes_away_aborts_the_attempt_saying_so():
    world = World(seed=3)
    person, _ = person_in(world)
    run = world.start_driven("eye.acquire", {"side": 0, "end": "first"}, person)
    world.step()
    person.connected = False
    world.step()
    assert run.outcome.result == "failure" and run.outcome.detail == DISCONNECTED


def test_a_person_drives_only_their_own_agent_with_their_tasks_actions():
    world = World(seed=3)
    person, _ = person_in(world)
    assert person.drive("eye", 0, 0, 0) == "you have no task to drive"
    person.run = world.start_driven("eye.acquire", {"side": 0, "end": "first"}, person)
    assert "not crane" in person.drive("crane", 0.1, 0, 0)
    assert "no action of eye.acquire" in person.act("clamp")
    assert person.act("acquire") is None and person.drive("eye", 0.1, 0, 0) is None
    assert "finite" in person.drive("eye", float("nan"), 0, 0)
