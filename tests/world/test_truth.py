"""Ground truth for the oracle: simulated on copies from the live state, the
live world untouched; a pickled copy is the same world as a deep copy."""

from __future__ import annotations

import copy
import pickle

from tests.world.conftest import helper_operator, ready_to_dock, settings
from world import World

DOCK = ("manipulator.dock", {"side": 0, "end": "first"})


def _mid_mission() -> World:
    world = World(settings(), 3)
    ready_to_dock(world, helper_operator())
    return world


def test_a_pickled_copy_runs_as_a_deep_copy_does():
    world = _mid_mission()
    deep, pickled = copy.deepcopy(world), pickle.loads(pickle.dumps(world))
    a, b = deep.run(*DOCK), pickled.run(*DOCK)
    assert (a.result, a.duration, a.detail) == (b.result, b.duration, b.detail)
    assert deep.digest() == pickled.digest()


def test_truth_starts_from_the_open_trial_and_leaves_the_world_alone():
    world = _mid_mission()
    first = world.run(*DOCK)
    digest = world.digest()
    stats = world.true_system_stats(*DOCK, trials=3, seed=1)
    assert world.digest() == digest
    if first.result == "failure":  # the open trial goes on: its failures count on
        assert min(a.failures_before for a in stats.attempts) == 1
    else:
        assert min(a.failures_before for a in stats.attempts) == 0


def test_the_operators_truth_is_whole_simulated_trials():
    world = _mid_mission()
    op = helper_operator()
    digest, practice = world.digest(), op.trials_done("manipulator.dock")
    t = world.true_operator_trial_time(*DOCK, op, trials=3, seed=2)
    assert t >= 0.5 * op.true_expected_time("manipulator.dock")
    assert world.digest() == digest and op.trials_done("manipulator.dock") == practice
