"""Each skill's declared needs (``ActionSpec.needs``, world/facts.py) are
what its controller refuses to start without: for every need of every
skill, a world in which only that need fails, and the attempt refused at
its start. The static checks (trees/checks.py) read these declarations, so
a skill whose controller refuses more or less than it declares would be
judged wrongly before a run."""

from __future__ import annotations

import pytest

from tests.world.conftest import helper_operator, settings
from world import ACTIONS, World
from world.facts import Acquired, AtStation, Braced, GripEmpty, Holding, Latched

OP = "op"  # the attempt is teleoperated by the helper operator
# (skill, need) -> (what the world does first, the attempt's params, by whom, its refusal)
GRASP_0 = ("manipulator.grasp", {"side": 0}, OP)
CASES = {
    ("manipulator.grasp", AtStation("manipulator")):
        ([], {"side": 1}, OP, "manipulator is at side 0's station, not side 1's"),
    ("manipulator.grasp", GripEmpty()):
        ([GRASP_0], {"side": 0}, OP, "gripper already holds beam 0"),
    ("crane.release", Braced()):
        ([], {"side": 0, "end": "first"}, None, "crane is not holding node 0"),
    ("manipulator.dock", Holding()):
        ([], {"side": 0, "end": "first"}, None, "not holding beam 0"),
    ("manipulator.dock", Latched("first", when_end="second")):
        ([GRASP_0], {"side": 0, "end": "second"}, None, "first end not latched"),
    ("manipulator.dock", Acquired(system_only=True)):
        ([GRASP_0], {"side": 0, "end": "first"}, None,
         "no pose estimate: beam 0 first end not acquired"),
    ("manipulator.release", Holding()):
        ([], {"side": 0}, None, "not holding beam 0"),
    ("manipulator.move", AtStation("base")):
        ([], {"side": 1}, None, "base is at side 0's station, not side 1's"),
    ("manipulator.move", GripEmpty()):
        ([GRASP_0], {"side": 0}, None, "still holding beam 0"),
}  # fmt: skip


def test_every_declared_need_has_a_case():
    declared = {(skill, need) for skill, spec in ACTIONS.items() for need in spec.needs}
    assert declared == set(CASES)


@pytest.mark.parametrize(("skill", "need"), list(CASES), ids=lambda v: str(v))
def test_a_controller_refuses_to_start_without_a_declared_need(skill, need):
    before, params, by, refusal = CASES[skill, need]
    world, op = World(settings(), 0), helper_operator()
    for first, first_params, first_by in before:
        assert world.run(first, first_params, op if first_by == OP else None).success
    out = world.run(skill, params, op if by == OP else None)
    assert (out.result, out.detail, out.duration) == ("failure", refusal, 0.0)


# (skill, params, by): a world where the grasp of beam 0 leaves the grip full
# and the base at side 0, so a task of side 1 fails both of its two needs
BOTH_UNMET = [("manipulator.grasp", {"side": 1}, OP), ("manipulator.move", {"side": 1}, None)]


@pytest.mark.parametrize(("skill", "params", "by"), BOTH_UNMET, ids=lambda v: str(v))
def test_the_first_declared_need_is_the_one_the_controller_refuses_first(skill, params, by):
    """trees/checks.py reports the first need that does not hold, in the
    order declared: it must be the controller's own order of refusals."""
    world, op = World(settings(), 0), helper_operator()
    assert world.run(*GRASP_0[:2], op).success
    out = world.run(skill, params, op if by == OP else None)
    first = ACTIONS[skill].needs[0]
    assert out.result == "failure" and out.detail == CASES[skill, first][3]
