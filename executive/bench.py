"""Speed figures, each a ratio of two things measured in the same run, so
they mean the same on a fast and a slow machine (DESIGN.md's `bench`):

- `physics_ratio`: wall time of one mission (tree, decisions, store, log,
  summary and the world) / the wall time of that mission's own
  `world.step` calls (physics and the actions' controllers): what the
  executive costs over stepping the same physics bare. Target: at most 3.
  `space_step_ratio` is the stricter figure against bare `space.step`
  calls alone (as many as the mission made, on a copy of its final scene);
  the world steps Pymunk only while something physical happens, so most of
  a mission's world time is its controllers, and this ratio is large.
- `tree_tick_ratio`: mean wall time of one tick of the mission's tree
  (decisions included) / one tick of a bare py_trees tree of the same shape
  (the same sequences, a pass-through decorator over a leaf that runs for
  one tick then succeeds, in place of each arbitrated task). The tree is
  ticked only when something changed, so its ticks are few and each does
  real work (a decision, the store, starting an attempt): `tree_fraction`
  is the share of the mission's wall time spent in ticks.
- `decision_us_median` (and p90): the policy's `decide` during the mission,
  situation building excluded; `decision_path_us_median` includes building
  the situation from the store.
- `sweep_speedup`: wall time of a small sweep on one worker / on two
  (the local engine). Target: at least 1.7 on two idle cores.

The peak memory of a 2000-run sweep is `benchmarks/sweep_memory.py`.
"""

from __future__ import annotations

import contextlib
import copy
import os
import statistics
import tempfile
import time
from unittest import mock

import py_trees
from py_trees.common import Status

from executive import run as run_module
from executive.engines import LocalEngine
from executive.sweep import SweepSpec, check_spec, execute
from trees.arbitrated import Arbitrated
from trees.plan import PlanNode, load_plan


class _TimedPolicy:
    """A policy's stand-in that times each decision."""

    def __init__(self, policy):
        self._policy = policy
        self.name = policy.name
        self.take_back = policy.take_back
        self.needs_truth = getattr(policy, "needs_truth", False)
        self.samples: list[float] = []

    def decide(self, situation):
        start = time.perf_counter()
        decision = self._policy.decide(situation)
        self.samples.append(time.perf_counter() - start)
        return decision


def _instrumented_mission(mission: str, seed: int, policy: str) -> dict:
    """Run the mission once, recording its world, its ticks and decisions."""
    worlds, ticks, policies, paths = [], [], [], []
    real_world, real_run_tree = run_module.World, run_module.run_tree
    real_policy_for = run_module.policy_for

    stepping = [0.0]

    def world(*args, **kwargs):
        w = real_world(*args, **kwargs)
        worlds.append(w)
        step = w.step

        def timed_step():
            start = time.perf_counter()
            step()
            stepping[0] += time.perf_counter() - start

        w.step = timed_step
        return w

    def policy_for(plan, name):
        timed = _TimedPolicy(real_policy_for(plan, name))
        policies.append(timed)
        return timed

    def run_tree(root, runtime, tracker, **kwargs):
        tick_once = root.tick_once

        def timed_tick():
            start = time.perf_counter()
            tick_once()
            ticks.append(time.perf_counter() - start)

        root.tick_once = timed_tick
        return real_run_tree(root, runtime, tracker, **kwargs)

    real_situation = Arbitrated._situation

    def situation(self):
        start = time.perf_counter()
        value = real_situation(self)
        paths.append(time.perf_counter() - start)
        return value

    with contextlib.ExitStack() as stack:
        stack.enter_context(mock.patch.object(run_module, "World", world))
        stack.enter_context(mock.patch.object(run_module, "run_tree", run_tree))
        stack.enter_context(mock.patch.object(run_module, "policy_for", policy_for))
        stack.enter_context(mock.patch.object(Arbitrated, "_situation", situation))
        start = time.perf_counter()
        result = run_module.run_mission(mission, seed=seed, policy=policy)
        wall = time.perf_counter() - start
    return {
        "result": result,
        "wall": wall,
        "world": worlds[0],
        "stepping": stepping[0],
        "ticks": ticks,
        "decisions": policies[0].samples,
        "situations": paths,
    }


def bare_space_seconds(world, steps: int) -> float:
    """`steps` bare `space.step` calls on a copy of the mission's final scene
    (all its bodies, joints, latches in place)."""
    space, dt = copy.deepcopy(world.scene.space), world.settings.physics.dt
    start = time.perf_counter()
    for _ in range(steps):
        space.step(dt)
    return time.perf_counter() - start


class _OneTick(py_trees.behaviour.Behaviour):
    def initialise(self) -> None:
        self.ticked = False

    def update(self) -> Status:
        if self.ticked:
            return Status.SUCCESS
        self.ticked = True
        return Status.RUNNING


def bare_tree(node: PlanNode) -> py_trees.behaviour.Behaviour:
    """A bare py_trees tree of the mission's shape."""
    if node.kind == "task":
        return py_trees.decorators.PassThrough(node.name, _OneTick(node.name + "/leaf"))
    children = [bare_tree(c) for c in node.children]
    if node.kind == "sequence":
        return py_trees.composites.Sequence(node.name, memory=True, children=children)
    if node.kind == "selector":
        return py_trees.composites.Selector(node.name, memory=True, children=children)
    policy = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True)
    return py_trees.composites.Parallel(node.name, policy=policy, children=children)


def bare_tick_seconds(plan_root: PlanNode, repeats: int = 20) -> float:
    """Mean wall time of one tick of the bare tree, ticked to completion."""
    total, count = 0.0, 0
    for _ in range(repeats):
        root = bare_tree(plan_root)
        while True:
            start = time.perf_counter()
            root.tick_once()
            total += time.perf_counter() - start
            count += 1
            if root.status != Status.RUNNING:
                break
    return total / count


def sweep_seconds(mission: str, runs: int, workers: int) -> float:
    spec = SweepSpec(mission=os.path.abspath(mission), runs=runs, policies=("principled",),
                     operators=("novice",), seed=0, campaign=1)  # fmt: skip
    engine = LocalEngine(workers)
    try:
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            execute(spec, out, engine, chunk=1)
            return time.perf_counter() - start
    finally:
        engine.close()


def _percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def run_bench(mission: str, seed: int = 1, sweep_runs: int = 8) -> dict:
    spec = SweepSpec(mission=os.path.abspath(mission), runs=1, policies=("principled",),
                     operators=("novice",))  # fmt: skip
    check_spec(spec)  # a clear message on bad input, before any timing
    plan = load_plan(mission)
    run_module.run_mission(mission, seed=seed)  # warm-up: imports, caches
    measured = _instrumented_mission(mission, seed, "principled")
    world = measured["world"]
    stepping = measured["stepping"]
    space = bare_space_seconds(world, world.physics_steps)
    tick = statistics.fmean(measured["ticks"])
    bare_tick = bare_tick_seconds(plan.root)
    one = sweep_seconds(mission, sweep_runs, 1)
    two = sweep_seconds(mission, sweep_runs, 2)
    decisions = measured["decisions"]
    return {
        "mission": plan.mission.mission,
        "seed": seed,
        "mission_wall_seconds": measured["wall"],
        "sim_seconds": measured["result"].sim_time,
        "real_time_factor": measured["result"].sim_time / measured["wall"],
        "world_step_seconds": stepping,
        "physics_ratio": measured["wall"] / stepping,
        "physics_steps": world.physics_steps,
        "bare_space_seconds": space,
        "space_step_ratio": measured["wall"] / space,
        "ticks": len(measured["ticks"]),
        "tree_fraction": sum(measured["ticks"]) / measured["wall"],
        "tree_tick_us": tick * 1e6,
        "bare_tick_us": bare_tick * 1e6,
        "tree_tick_ratio": tick / bare_tick,
        "decisions": len(decisions),
        "decision_us_median": statistics.median(decisions) * 1e6,
        "decision_us_p90": _percentile(decisions, 0.9) * 1e6,
        "decision_path_us_median": statistics.median(measured["situations"]) * 1e6
        + statistics.median(decisions) * 1e6,
        "sweep_runs": sweep_runs,
        "sweep_seconds_1_worker": one,
        "sweep_seconds_2_workers": two,
        "sweep_runs_per_second_2_workers": sweep_runs / two,
        "sweep_speedup": one / two,
        "cores": os.cpu_count(),
    }


def text(figures: dict) -> str:
    return "\n".join(
        [
            f"mission {figures['mission']} seed {figures['seed']}: "
            f"{figures['mission_wall_seconds']:.2f} s wall for {figures['sim_seconds']:.0f} s "
            f"simulated ({figures['real_time_factor']:.0f}x real time)",
            f"physics ratio      {figures['physics_ratio']:.2f}  (mission / its world's own "
            f"stepping, {figures['world_step_seconds']:.2f} s; target <= 3)",
            f"space step ratio   {figures['space_step_ratio']:.1f}  (mission / "
            f"{figures['physics_steps']} bare space.step calls on its final scene, "
            f"{figures['bare_space_seconds']:.3f} s)",
            f"tree tick ratio    {figures['tree_tick_ratio']:.2f}  ({figures['tree_tick_us']:.0f}"
            f" us per tick over {figures['ticks']} ticks vs bare py_trees "
            f"{figures['bare_tick_us']:.0f} us; ticks are {100 * figures['tree_fraction']:.0f}% "
            "of the mission)",
            f"decision latency   {figures['decision_us_median']:.0f} us median, "
            f"{figures['decision_us_p90']:.0f} us p90 ({figures['decisions']} decisions); "
            f"{figures['decision_path_us_median']:.0f} us with the situation",
            f"sweep speedup      {figures['sweep_speedup']:.2f}  ({figures['sweep_runs']} runs: "
            f"{figures['sweep_seconds_1_worker']:.1f} s on 1 worker, "
            f"{figures['sweep_seconds_2_workers']:.1f} s on 2; target >= 1.7)",
        ]
    )
