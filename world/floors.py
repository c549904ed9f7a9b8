"""Floors: the least time a successful attempt of a skill can take in this
world, by the system or by a given operator, whatever came before it.

They make the lab's lower bound on a mission's time (a sequence of tasks
takes at least the sum of their floors). Each floor follows its controller
in ``world/skills.py`` and leaves out everything that can only add time
(travel the system may not need, failed attempts, hand-offs, repairs):

- system: the eye looks for ``frames`` clear frames (the first at once);
  the crane's brace grasps for ``grasp_time`` (a no-op check takes
  ``check_time``); releases take their ``release_time``; docking servos for
  at least ``servo_time``; the base drives at most at ``open_speed`` over at
  least the straight line between the two stations (at the faster of its
  two speeds).
- operator: an attempt paces itself to a target time, the curve's value at
  the operator's practice times the attempt's pace noise. The curve never
  goes below its infimum, and the pace noise of the task's operator attempts
  is fixed by the world's seed (``World.attempt_stream``), so the floor takes
  the smallest of the draws of as many attempts as the run can give the
  operator at the task (the lab's bound counts them from the tree). The controllers end an
  attempt no sooner than its target, but for the eye (an eye already near
  its view arrives early: only its frames are certain), the base's last
  period and docking's insertion and press,
  which are counted in the transport's share; a brace of a node braced
  already is a ``check_time`` check, for anyone.

A dock finds its end latched already only after an attempt of the same task
that latched and was cut short: that attempt took the floor, so the task's
time still does.

``tests/lab/test_bound.py`` holds every controller to its floor in real runs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from world.actions import ACTIONS

if TYPE_CHECKING:  # pragma: no cover
    from world.core import World
    from world.operators import SimulatedOperator
    from world.settings import WorldSettings

def system_floor(world: World, skill: str, params: dict[str, Any]) -> float:
    """The least time of a successful autonomous attempt (inf: the system
    cannot do the skill)."""
    if not ACTIONS[skill].autonomous:
        return float("inf")
    s = world.settings
    if skill == "eye.acquire":
        return (s.eye.frames - 1) * s.eye.frame_time
    if skill == "crane.brace":
        return min(s.crane.grasp_time, s.crane.check_time)
    if skill == "crane.release":
        return s.crane.release_time
    if skill == "manipulator.dock":
        return s.manipulator.servo_time
    if skill == "manipulator.release":
        return s.manipulator.release_time
    if skill == "manipulator.move":
        side = int(params["side"])
        here, there = world.station(side), world.station((side + 1) % world.sides)
        return (there - here).length / max(s.move.open_speed, s.move.clutter_speed)
    raise ValueError(f"no floor known for {skill}")


def operator_floor(
    world: World, skill: str, params: dict[str, Any], operator: SimulatedOperator,
    attempts: int,
) -> float:
    """The least time of a successful attempt of ``operator``'s at (skill,
    params) in this world, among its first ``attempts`` (module docstring)."""
    pace = min(
        operator.pace_factor(skill, world.attempt_stream("operator", skill, params, n))
        for n in range(attempts)
    )
    return _controller_floor(world.settings, skill, operator.fastest_curve_time(skill) * pace)


def _controller_floor(settings: WorldSettings, skill: str, target: float) -> float:
    """The least time an operator's attempt paced to ``target`` can take."""
    s = settings
    if skill == "eye.acquire":  # an eye already at its view drives no travel of the target's
        return (s.eye.frames - 1) * s.eye.frame_time
    if skill == "crane.brace":  # a node braced already is checked, not braced again
        return min(target, s.crane.check_time)
    if skill == "manipulator.dock":
        arm, tele = s.manipulator, s.teleop
        insert = (arm.standoff + arm.press_depth) / arm.insert_speed
        return max(tele.dock_transport_time, target - insert - tele.dock_press_time)
    if skill == "manipulator.move":
        return max(0.0, target - s.physics.control_dt)
    return target


def task_floor(
    world: World, skill: str, params: dict[str, Any], operator: SimulatedOperator | None,
    operator_attempts: int = 0,
) -> float:
    """The least time any performer needs for a successful attempt (the
    operator's among their first ``operator_attempts`` at it)."""
    floor = system_floor(world, skill, params)
    if operator is not None and operator_attempts > 0:
        floor = min(floor, operator_floor(world, skill, params, operator, operator_attempts))
    return floor
