"""The fakes that drive `Arbitrated` stand in for the world's own classes:
they have every member of the protocols of world/interface.py, with the
same arguments (mypy checks their types: see the end of fakes.py)."""

import inspect

import pytest

from tests.trees.fakes import FakeOperator, FakeRun, FakeWorld
from world.interface import OperatorLike, OutcomeLike, RunLike, WorldLike

DOCK = "manipulator.dock"
PARAMS = {"side": 0, "end": "first"}


def scripted_world() -> FakeWorld:
    return FakeWorld({(DOCK, "system"): [("failure", 1.0)], (DOCK, "alice"): [("success", 2.0)]})


def test_the_fakes_are_what_they_stand_in_for():
    world, operator = scripted_world(), FakeOperator("alice")
    run = world.start(DOCK, PARAMS)
    assert isinstance(world, WorldLike)
    assert isinstance(operator, OperatorLike)
    assert isinstance(run, RunLike)
    world.step()
    assert run.done and isinstance(run.outcome, OutcomeLike)


def _methods(protocol: type) -> dict[str, object]:
    return {
        name: member
        for name, member in vars(protocol).items()
        if inspect.isfunction(member) and not name.startswith("_")
    }


def _arguments(function) -> list[tuple[str, bool]]:
    """(name, has a default) of each argument but self."""
    parameters = inspect.signature(function).parameters.values()
    return [(p.name, p.default is not p.empty) for p in parameters if p.name != "self"]


@pytest.mark.parametrize(
    "protocol, fake",
    [
        (WorldLike, FakeWorld),
        (RunLike, FakeRun),
        (OperatorLike, FakeOperator),
    ],
)
def test_the_fakes_methods_take_the_protocols_arguments(protocol, fake):
    methods = _methods(protocol)
    assert methods
    for name, method in methods.items():
        assert _arguments(getattr(fake, name)) == _arguments(method), name


def test_an_outcome_is_by_the_system_or_by_the_operator_named():
    world, alice = scripted_world(), FakeOperator("alice")
    mine = world.start(DOCK, PARAMS)
    theirs = world.start(DOCK, PARAMS, operator=alice)
    world.step()
    world.step()
    assert (mine.outcome.by, theirs.outcome.by) == ("system", "alice")
    assert (mine.params, mine.run_id, theirs.run_id) == (PARAMS, 1, 2)


def test_aborting_returns_the_outcome_and_ends_the_run_once():
    world = scripted_world()
    run = world.start(DOCK, PARAMS)
    outcome = run.abort()
    assert outcome is run.outcome and outcome.detail == "aborted" and not outcome.success
    world.step()
    assert run.abort() is outcome  # the scripted end does not overwrite it
