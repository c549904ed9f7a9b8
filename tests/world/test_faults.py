"""Faults: occluded acquisitions, a stuck crane the system cannot see, clutter."""

from __future__ import annotations

import pytest

from tests.world.conftest import helper_operator, ready_to_dock, settings
from world import World, make_operator
from world.demo import shipped_profiles
from world.floors import operator_floor

ACQ = ("eye.acquire", {"side": 0, "end": "first"})
DOCK = ("manipulator.dock", {"side": 0, "end": "first"})
PERFECT = {"bias_scale": 0.0, "noise_scale": 0.0}


def _grasped(world):
    assert world.run("manipulator.grasp", {"side": 0}, helper_operator()).success


def test_occluded_acquisition_fails_and_a_new_viewpoint_succeeds():
    s = settings(clutter={"occluded_views": [{"side": 0, "end": "first"}]})
    world = World(s, 0)
    assert [c.where for c in world.scene.clutter] == ["side 0 first"]
    _grasped(world)
    out = world.run(*ACQ)
    assert out.result == "failure" and out.detail == "line of sight blocked", out
    assert (0, "first") not in world.acquired
    # the eye repositions on each further attempt of the trial and retries
    seen = {tuple(world.scene.eye.position)}
    for _ in range(4):
        out = world.run(*ACQ)
        seen.add(tuple(world.scene.eye.position))
        if out.success:
            break
        assert out.detail == "line of sight blocked"
    assert out.success, out
    assert len(seen) >= 2
    assert (0, "first") in world.acquired


def test_clear_view_acquires_on_the_first_attempt():
    world = World(settings(), 0)
    _grasped(world)
    out = world.run(*ACQ)
    assert out.success and out.detail == "acquired"


def test_occlusion_is_the_line_of_sight_not_a_draw():
    # the same occluder, moved off the line, no longer blocks
    s = settings(clutter={"occluded_views": [{"side": 0, "end": "first"}],
                          "occluder_distance": 3.0})
    world = World(s, 0)
    _grasped(world)
    assert world.run(*ACQ).success


def test_operator_acquires_an_occluded_view():
    s = settings(clutter={"occluded_views": [{"side": 0, "end": "first"}]})
    world = World(s, 0)
    _grasped(world)
    out = world.run(*ACQ, helper_operator())
    assert out.success and out.by == "helper"


def test_stuck_crane_reports_success_and_the_next_dock_fails():
    s = settings(crane={"stuck_probability": 1.0}, manipulator=PERFECT)
    world = World(s, 0)
    ready_to_dock(world, helper_operator(), brace=False)
    out = world.run("crane.brace", {"side": 0, "end": "first"})
    assert out.result == "success" and out.detail == "braced"  # the system cannot tell
    assert world.crane_stuck and not world.braced(0)
    [anomaly] = world.observable_anomalies()
    assert anomaly.kind == "crane_stuck" and "crane" in anomaly.affects
    out = world.run(*DOCK)
    assert out.result == "failure" and out.detail == "node rolled away", out


def test_watching_operator_notices_the_stuck_crane_and_intervenes():
    s = settings(crane={"stuck_probability": 1.0}, manipulator=PERFECT)
    world = World(s, 0)
    ready_to_dock(world, helper_operator(), brace=False)
    watcher = make_operator("expert", shipped_profiles())  # notices after 3 s
    run = world.start("crane.brace", {"side": 0, "end": "first"})
    noticed_at = None
    while not run.done:
        if watcher.wants_control(run, world):
            noticed_at = world.now
            run.abort()
            break
        world.step()
    assert noticed_at is not None
    assert noticed_at - world.crane_jam.since >= 3.0 - 1e-9
    assert run.outcome.detail == "aborted"
    out = world.run("crane.brace", {"side": 0, "end": "first"}, watcher)
    assert out.success and out.by == "expert", out
    assert not world.crane_stuck and world.braced(0)
    out = world.run(*DOCK)
    assert out.success, out


def test_operator_who_never_notices_does_not_take_over():
    s = settings(crane={"stuck_probability": 1.0})
    world = World(s, 0)
    blind = helper_operator(notice_delay=None)
    sighted = helper_operator(notice_delay=0.0)
    run = world.start("crane.brace", {"side": 0, "end": "first"})
    watched, sighted_wanted = 0, False
    while not run.done:
        assert not blind.wants_control(run, world)
        sighted_wanted = sighted_wanted or sighted.wants_control(run, world)
        watched += 1
        world.step()
    # the blind operator watched the whole brace, and there was something to see
    assert watched > 10 and world.crane_stuck
    assert sighted_wanted


def test_teleoperated_dock_frees_a_noticed_stuck_crane():
    s = settings(crane={"stuck_probability": 1.0}, manipulator=PERFECT)
    world = World(s, 0)
    ready_to_dock(world, helper_operator(), brace=False)
    assert world.run("crane.brace", {"side": 0, "end": "first"}).success
    world.advance(5.0)  # the helper notices after 2 s
    out = world.run(*DOCK, helper_operator())
    assert out.success, out
    assert not world.crane_stuck


def test_move_in_clutter_is_slower_and_less_reliable_autonomously():
    clutter = settings(clutter={"cluttered_corners": [1]})
    open_ = settings()
    auto_open, auto_clutter, human_clutter = [], [], []
    failures = 0
    for seed in range(30):
        world = World(open_, seed)
        auto_open.append(world.run("manipulator.move", {"side": 0}).duration)
        world = World(clutter, seed)
        total = 0.0
        for _ in range(6):
            out = world.run("manipulator.move", {"side": 0})
            total += out.duration
            if out.success:
                break
            failures += 1
            assert out.detail == "collided with clutter"
        auto_clutter.append(total)
        world = World(clutter, seed)
        op = make_operator("expert", shipped_profiles())
        op.complete_trial("manipulator.move")
        human_clutter.append(world.run("manipulator.move", {"side": 0}, op).duration)
    mean = lambda xs: sum(xs) / len(xs)  # noqa: E731
    assert mean(auto_clutter) > 1.5 * mean(auto_open)
    assert failures >= 3
    assert mean(human_clutter) < mean(auto_clutter)


def test_stuck_crane_concerns_the_crane_and_the_dock_into_its_node_only():
    s = settings(crane={"stuck_probability": 1.0})
    world = World(s, 0)
    watcher = helper_operator(notice_delay=0.0)
    assert world.run("crane.brace", {"side": 0, "end": "first"}).success
    [anomaly] = world.observable_anomalies()
    assert anomaly.nodes == (0,)
    assert anomaly.concerns("manipulator.dock", {"side": 0, "end": "first"})
    assert anomaly.concerns("manipulator.dock", {"side": 3, "end": "second"})
    assert not anomaly.concerns("manipulator.dock", {"side": 1, "end": "first"})
    assert anomaly.concerns("crane.release", {"side": 0, "end": "first"})
    move = world.start("manipulator.move", {"side": 0})
    world.step()
    assert not watcher.wants_control(move, world)  # nothing to do with the base
    move.abort()
    brace = world.start("crane.brace", {"side": 0, "end": "second"})
    world.step()
    assert watcher.wants_control(brace, world)


def test_step_six_releases_the_first_node_and_braces_the_second():
    world = World(settings(), 0)
    assert world.run("crane.brace", {"side": 0, "end": "first"}).success
    assert world.braced(0)
    out = world.run("crane.brace", {"side": 0, "end": "second"})
    assert out.success and world.braced(1) and not world.braced(0)
    direct = World(settings(), 0).run("crane.brace", {"side": 0, "end": "second"})
    assert out.duration >= world.settings.crane.release_time
    assert direct.success
    again = world.run("crane.brace", {"side": 1, "end": "first"})  # node 1 again
    assert again.success and again.detail == "already braced"


def test_freeing_the_crane_before_a_dock_is_a_repair_apart_from_the_docking():
    # the operator's dock begins by freeing the stuck crane (the repair); the
    # rest is docking at the operator's own drawn pace, none of it taken away
    s = settings(crane={"stuck_probability": 1.0}, manipulator=PERFECT)
    world = World(s, 0)
    ready_to_dock(world, helper_operator(), brace=False)
    assert world.run("crane.brace", {"side": 0, "end": "first"}).success  # stuck, unseen
    person = make_operator("novice", shipped_profiles())
    person.set_trials_done("manipulator.dock", 30)  # fast: the fix outlasts their docking
    while not person.notices(world, *DOCK):  # they have seen the crane stuck
        world.step()
    target = person.true_expected_time("manipulator.dock") * person.pace_factor(
        "manipulator.dock", world.attempt_stream("operator", *DOCK, 0))
    fix = person.true_expected_time("crane.brace")
    assert fix > target
    floor = operator_floor(world, *DOCK, person, 1)  # what docking alone can take
    assert target > floor > 0.5 * target
    out = world.run(*DOCK, person)
    assert out.success, out
    assert out.repair == pytest.approx(fix, abs=0.1)
    assert out.duration - out.repair >= floor
