"""Docking: an early failure predicts the next; an unbraced node never latches;
a dropped beam is catastrophic."""

from __future__ import annotations

import pytest

from tests.world.conftest import helper_operator, ready_to_dock, settings
from world import World

DOCK = ("manipulator.dock", {"side": 0, "end": "first"})


@pytest.mark.slow
def test_success_rate_falls_with_preceding_failures():
    s = settings()
    tally: dict[int, list[int]] = {}
    catastrophic = 0
    for seed in range(200):
        world = World(s, seed)
        ready_to_dock(world, helper_operator())
        world.new_trial(*DOCK)
        for failures in range(4):
            out = world.run(*DOCK)
            group = tally.setdefault(min(failures, 2), [0, 0])
            group[0] += 1
            group[1] += out.result == "success"
            catastrophic += out.result == "catastrophic"
            if out.result != "failure":
                break
    p = {i: ok / n for i, (n, ok) in tally.items()}
    assert tally[0][0] == 200
    assert tally[1][0] >= 40 and tally[2][0] >= 40, tally
    # a first failure predicts the next (a large bias; each miss corrects a tenth)
    assert p[0] > p[1] + 0.05, p
    assert p[1] > p[2], p
    assert 0.3 < p[0] < 0.9, p  # docking often fails once or more first
    assert catastrophic > 0  # and sometimes drops the beam


@pytest.mark.slow
def test_unbraced_node_never_latches():
    s = settings()
    results = []
    for seed in range(200):
        world = World(s, seed)
        ready_to_dock(world, helper_operator(), brace=False)
        start = world.node_position(0)
        out = world.run(*DOCK)
        results.append(out.detail)
        assert out.result != "success", (seed, out)
        assert (0, "first") not in world.latches
        if out.result == "failure" and out.detail == "node rolled away":
            assert (world.node_position(0) - start).length > 0.01
    assert results.count("node rolled away") >= 150, set(results)


def test_braced_node_latches_with_a_perfect_estimate():
    s = settings(manipulator={"bias_scale": 0.0, "noise_scale": 0.0})
    world = World(s, 1)
    ready_to_dock(world, helper_operator())
    out = world.run(*DOCK)
    assert out.result == "success" and out.detail == "latched", out
    assert (0, "first") in world.latches
    assert out.duration > 5.0  # visual servoing and insertion take simulated time


def test_failed_attempt_leaves_a_retryable_state():
    s = settings(manipulator={"bias_scale": 0.0, "noise_scale": 0.0})
    world = World(s, 2)
    ready_to_dock(world, helper_operator(), brace=False)
    first = world.run(*DOCK)
    assert first.result == "failure"
    assert world.held == 0
    assert world.failures_in_trial(*DOCK) == 1
    out = world.run("crane.brace", {"side": 0, "end": "first"})
    assert out.success
    out = world.run("eye.acquire", {"side": 0, "end": "first"})
    assert out.success
    second = world.run(*DOCK)
    assert second.result == "success", second


def test_overloaded_grip_drops_the_beam_catastrophically():
    # a weak grip: the arm's push overloads it before the latch engages
    s = settings(manipulator={"grip_force": 8.0, "bias_scale": 0.0, "noise_scale": 0.0})
    world = World(s, 3)
    ready_to_dock(world, helper_operator())
    out = world.run(*DOCK)
    assert out.result == "catastrophic", out
    assert out.detail == "grip overloaded: beam dropped"
    assert world.held is None
    # the dropped beam can be placed in the grip again (the operator's repair)
    again = world.run("manipulator.grasp", {"side": 0}, helper_operator())
    assert again.success


def test_dock_needs_an_acquisition_and_a_beam():
    world = World(settings(), 4)
    out = world.run(*DOCK)
    assert out.result == "failure" and "not holding beam 0" in out.detail
    world.run("manipulator.grasp", {"side": 0}, helper_operator())
    out = world.run(*DOCK)
    assert out.result == "failure" and "not acquired" in out.detail
    assert out.duration == 0.0


def test_second_end_and_release():
    s = settings(manipulator={"bias_scale": 0.0, "noise_scale": 0.0})
    world = World(s, 5)
    ready_to_dock(world, helper_operator())
    assert world.run(*DOCK).success
    assert world.run("eye.acquire", {"side": 0, "end": "second"}).success
    assert world.run("crane.release", {"side": 0, "end": "first"}).success
    assert world.run("crane.brace", {"side": 0, "end": "second"}).success
    out = world.run("manipulator.dock", {"side": 0, "end": "second"})
    assert out.success, out
    out = world.run("manipulator.release", {"side": 0})
    assert out.success and out.detail == "released"
    assert world.held is None
    assert set(world.latches) == {(0, "first"), (0, "second")}


def test_operator_docks_by_looking_not_by_the_eye():
    world = World(settings(), 6)
    assert world.run("manipulator.grasp", {"side": 0}, helper_operator()).success
    assert world.run("crane.brace", {"side": 0, "end": "first"}).success
    assert world.run(*DOCK).detail.startswith("no pose estimate")
    out = world.run(*DOCK, helper_operator())
    assert out.success and out.by == "helper", out
