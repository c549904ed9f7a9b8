"""The world's randomness for a faithful comparison: every attempt draws from
its own substream (the same attempt of the same task draws the same, whatever
ran before), an autonomous miss corrects part of the bias so docking chains end,
operators drop beams at their profile's rate, repairs and no-ops are told
apart from the skill's own time."""

from __future__ import annotations

import numpy as np
import pytest

from tests.world.conftest import helper_operator, ready_to_dock, settings
from world import World

BRACE = ("crane.brace", {"side": 0, "end": "first"})
DOCK = ("manipulator.dock", {"side": 0, "end": "first"})


def test_an_attempt_draws_the_same_whatever_ran_before_it():
    plain, busy = World(settings(), 5), World(settings(), 5)
    # another brace first: in one shared fault stream it shifted every later draw
    assert busy.run("crane.brace", {"side": 1, "end": "first"}).success
    assert busy.run("crane.release", {"side": 1, "end": "first"}).success
    a, b = plain.run(*BRACE), busy.run(*BRACE)
    assert a.success and b.success
    # the hook ends where the attempt's own goal noise put it, in both worlds
    node = plain.node_position(0)
    assert plain.scene.hook.position - node == busy.scene.hook.position - node
    assert plain.scene.hook.position != node  # there is noise to compare


def test_substreams_are_keyed_by_seed_and_key():
    w = World(settings(), 1)
    same = World(settings(), 1)
    assert w.substream("bias", "x", 0).random() == same.substream("bias", "x", 0).random()
    draws = {w.substream("bias", "x", i).random() for i in range(5)}
    assert len(draws) == 5
    assert World(settings(), 2).substream("bias", "x", 0).random() not in draws


@pytest.mark.parametrize("share", [0.0, 0.1, 1.0])
def test_a_miss_corrects_a_share_of_the_bias(share):
    w = World(settings(manipulator={"bias_correction": share}), 0)
    trial = w._trial(*DOCK)
    old = trial.bias.copy()
    w._reestimate(trial)
    assert np.allclose(trial.bias, (1 - share) * old)


def test_autonomous_docking_chains_end_in_a_success_or_a_drop():
    # a bias that misses by far at first: the system looks again after each miss
    s = settings(manipulator={"bias_scale": 0.03})
    ended = 0
    for seed in range(6):
        world = World(s, seed)
        ready_to_dock(world, helper_operator())
        for _ in range(20):
            out = world.run(*DOCK)
            if out.result != "failure":
                ended += 1
                break
    assert ended == 6


def test_an_operator_drops_a_beam_at_the_profile_rate_and_the_repair_is_its_own_time():
    world = World(settings(), 0)
    clumsy = helper_operator(drop_rate=0.99)
    ready_to_dock(world, clumsy)
    out = world.run(*DOCK, clumsy)
    assert (out.result, out.detail) == ("catastrophic", "the operator dropped the beam")
    assert world.dropped_beam == 0 and out.repair == 0.0
    again = world.run(*DOCK, helper_operator())
    assert again.repair == world.settings.manipulator.repair_time
    assert again.repair_detail == "beam recovered into the grip"
    assert again.duration > again.repair  # then it docked, in its own time


def test_a_repair_cut_short_says_so_and_counts_only_its_time():
    world = World(settings(), 0)
    clumsy = helper_operator(drop_rate=0.99)
    ready_to_dock(world, clumsy)
    assert world.run(*DOCK, clumsy).result == "catastrophic"
    run = world.start(*DOCK, operator=helper_operator())
    while world.now - run.t_start < 0.5 * world.settings.manipulator.repair_time:
        world.step()
    out = run.abort()
    assert out.result == "failure" and out.detail == "aborted"
    assert out.repair == out.duration < world.settings.manipulator.repair_time
    assert out.repair_detail == "beam recovered into the grip (cut short)"


def test_an_already_braced_node_is_no_practice():
    world, op = World(settings(), 0), helper_operator()
    assert world.run(*BRACE, op).success
    assert op.trials_done("crane.brace") == 1
    out = world.run(*BRACE, op)
    assert (out.detail, out.noop) == ("already braced", True)
    assert op.trials_done("crane.brace") == 1


def test_only_a_miss_seen_through_corrects_the_bias():
    world = World(settings(), 0)
    ready_to_dock(world, helper_operator())
    trial = world._trial(*DOCK)
    before = trial.bias.copy()
    run = world.start(*DOCK)
    for _ in range(3):
        world.step()
    run.abort()  # cut short: it saw nothing of where it would have touched
    assert np.array_equal(trial.bias, before)
    while True:  # a miss it saw through: a tenth of the error corrected
        out = world.run(*DOCK)
        if out.result != "failure" or "aborted" in out.detail:
            break
        assert np.allclose(trial.bias, (1 - world.settings.manipulator.bias_correction) * before)
        before = trial.bias.copy()
