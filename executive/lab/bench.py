"""Speed figures, each a ratio of two things measured in the same run, so
they mean the same on a fast and a slow machine (docs/design.md's `bench`):

- `physics_ratio`: wall time of one mission (tree, decisions, store, log,
  summary and the world) / the wall time of that mission's own
  `world.step` calls (physics and the actions' controllers): what the
  executive costs over the world's own stepping. `space_step_ratio` is the
  stricter figure against bare `space.step` calls alone (as many as the
  mission made, on a copy of its final scene); the world steps Pymunk only
  while something physical happens, so most of a mission's world time is
  its controllers, and this ratio is large.
- `tree_tick_ratio`: mean wall time of one tick of the mission's tree
  (decisions included) / one tick of a bare py_trees tree of the same shape
  (the same sequences, a pass-through decorator over a leaf that runs for
  one tick then succeeds, in place of each arbitrated task). The tree is
  ticked only when something changed, so its ticks are few and each does
  real work (a decision, the store, starting an attempt): `tree_fraction`
  is the share of the mission's wall time spent in ticks.
- `floor_ratio`: the mission's CPU time / the sum of its floors, each
  measured in the same run: bare `space.step` calls (as many as the mission
  made), bare py_trees ticks of the mission's shape (as many as it made) and
  the decisions' math. Target: at most 5.
- `decision_us_median` (and p90): the policy's `decide` during the mission,
  situation building excluded; `decision_path_us_median` is the whole path,
  building each task's situation from the store the mission left, then
  deciding; `decision_path_us_10k` the same on a store holding 10,000 trials
  of every skill by the system and by the operator (target: at most twice
  `decision_path_us_median`).
- `decision_lookahead_us_median`: the `lookahead` policy's whole decision
  path during a mission of its own (building the situation with its
  outlook: the tasks ahead, every skill's history, the operator's work;
  then deciding), at each decision it made, with three missions scheduled
  after it (the evaluation's campaigns: its rollouts cover them too),
  each decision's least time over LOOKAHEAD_REPEATS runs of the mission
  in fresh processes, and `decision_lookahead_us_p90` its 90th percentile
  (targets, issue 24: at most 100 and 200).
- `sweep_speedup`: wall time of a small sweep on one worker / on two
  (the local engine), the median ratio of SWEEP_PAIRS pairs run back to
  back. Target: at least 1.9 on two idle cores. `machine_speedup` is the
  same ratio, measured the same way, for pure-Python arithmetic: what the
  machine's two cores allow at the time (a shared VM's are not always two
  whole cores).

The peak memory of a 2000-run sweep is `benchmarks/sweep_memory.py`. The
model store's figures on both backends, 1 and 8 writers (trials written and
decisions a second), are `--stores` (`executive.lab.store_bench`): a bench
of their own, not in the default one, since they take minutes.
"""

from __future__ import annotations

import argparse
import copy
import json
import multiprocessing
import os
import statistics
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from arbitration.cost import Decision
from arbitration.policies import Policy, Situation
from arbitration.records import AttemptRecord, TrialRecord
from executive.errors import EXIT_OK, BadInput
from executive.examples import resolve_mission
from executive.lab.engines import LocalEngine, sigterm_ends_worker
from executive.lab.sweep import SweepSpec, check_spec, execute
from executive.run import MissionSession, RunSpec, run_once
from trees.plan import PlanNode, load_plan
from trees.runtime import Runtime, TreeRunner
from world import World


class _TimedPolicy(Policy):
    """A policy that times each decision of the policy it wraps."""

    def __init__(self, policy: Policy):
        self._policy = policy
        self.name = policy.name
        self.take_back = policy.take_back
        self.needs_truth = policy.needs_truth
        self.needs_outlook = policy.needs_outlook
        self.samples: list[float] = []
        self.paths: list[float] = []
        self.building = 0.0  # the wall time of building the last situation

    def decide(self, situation: Situation) -> Decision:
        start = time.perf_counter()
        decision = self._policy.decide(situation)
        spent = time.perf_counter() - start
        self.samples.append(spent)
        self.paths.append(self.building + spent)
        return decision

    def time_situations(self, runtime: Runtime) -> None:
        """Keep the time `runtime` takes to build each situation, so that a
        decision's path (building, then deciding) is timed as it happens."""
        build = runtime.situation

        def timed(*args: Any, **kwargs: Any) -> Situation:
            start = time.perf_counter()
            situation = build(*args, **kwargs)
            self.building = time.perf_counter() - start
            return situation

        runtime.situation = timed  # type: ignore[method-assign]


class _TimedWorld(World):
    """The world, with the wall time of its own stepping added up."""

    stepping = 0.0

    def step(self) -> None:
        start = time.perf_counter()
        super().step()
        self.stepping += time.perf_counter() - start


class _TimedRunner(TreeRunner):
    """The run loop, with the wall time of each tick kept."""

    def __init__(self) -> None:
        self.ticks: list[float] = []

    def tick(self, root: py_trees.behaviour.Behaviour) -> None:
        start = time.perf_counter()
        root.tick_once()
        self.ticks.append(time.perf_counter() - start)


def _decision_paths(session: MissionSession, policy: Policy) -> list[float]:
    """Wall time of building each task's situation from the store as the
    mission left it and deciding on it: the whole path of a decision."""
    runtime, samples = session.runtime, []
    for task in session.plan.tasks():
        start = time.perf_counter()
        policy.decide(runtime.situation(task, 0))
        samples.append(time.perf_counter() - start)
    return samples


def _instrumented_mission(
    mission: str, seed: int, policy: str, missions_ahead: int = 0
) -> dict:
    """Run the mission once, recording its world, its ticks and decisions."""
    runner = _TimedRunner()
    spec = RunSpec(mission, seed=seed, policy=policy, missions_ahead=missions_ahead)
    with MissionSession.prepare(spec, world_factory=_TimedWorld, tree_runner=runner) as session:
        chosen = session.runtime.policy
        timed = _TimedPolicy(chosen)
        session.runtime.policy = timed
        timed.time_situations(session.runtime)
        start, cpu = time.perf_counter(), time.process_time()
        result = session.run()
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        paths = _decision_paths(session, chosen)
        world = session.world
    assert isinstance(world, _TimedWorld)
    return {
        "result": result,
        "wall": wall,
        "cpu": cpu,
        "world": world,
        "stepping": world.stepping,
        "ticks": runner.ticks,
        "decisions": timed.samples,
        "paths": paths,
        "live_paths": timed.paths,
    }


def _lookahead_paths(mission: str, seed: int) -> list[float]:
    """One run's lookahead decision paths, in decision order (module
    level, so that a fresh process can run it)."""
    return _instrumented_mission(
        mission, seed, "lookahead", missions_ahead=LOOKAHEAD_MISSIONS_AHEAD
    )["live_paths"]


def lookahead_decision_seconds(mission: str, seed: int, repeats: int) -> list[float]:
    """Each lookahead decision's least time over `repeats` runs of the
    mission, each in a fresh process (the run is deterministic, so each
    makes the same decisions, and no run reads the values another kept):
    what a decision costs, with the machine's other load filtered out as
    timeit's least-of-repeats does."""
    runs = []
    for _ in range(repeats):
        with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as fresh:
            runs.append(fresh.submit(_lookahead_paths, mission, seed).result())
    if len({len(run) for run in runs}) != 1:
        raise RuntimeError("the lookahead's mission made different decisions run to run")
    return [min(times) for times in zip(*runs, strict=True)]


def bare_space_seconds(world: World, steps: int) -> float:
    """CPU time of `steps` bare `space.step` calls on a copy of the
    mission's final scene (all its bodies, joints, latches in place)."""
    space, dt = copy.deepcopy(world.scene.space), world.settings.physics.dt
    start = time.process_time()
    for _ in range(steps):
        space.step(dt)
    return time.process_time() - start


def decision_path_seconds(mission: str, trials: int, seed: int = 0) -> list[float]:
    """The decision path (building each task's situation from the store,
    then deciding) of `principled` on a store that holds `trials` recorded
    trials of every skill of the mission, by the system and by the novice:
    what a decision costs after a long life of the models."""
    rng = np.random.default_rng(seed)
    spec = RunSpec(mission, seed=seed)
    with MissionSession.prepare(spec) as session:
        runtime, records = session.runtime, []
        for skill in sorted({task.skill for task in session.plan.tasks()}):
            agent = skill.split(".", 1)[0]
            for n in range(trials):
                for operator in (None, runtime.operator.name):
                    outcome = "success" if rng.random() < 0.7 else "failure"
                    seconds = float(rng.uniform(5.0, 60.0))
                    attempt = AttemptRecord(0, outcome, seconds, 0.0)
                    records.append(TrialRecord(f"history#{n}", agent, skill, operator,
                                               (attempt,), outcome == "success"))  # fmt: skip
        runtime.store.record_trials(records)
        return _decision_paths(session, runtime.policy)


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
    if node.kind == "condition":  # false, as a task's "done already?" is at first
        return py_trees.behaviours.Failure(node.name)
    children = [bare_tree(c) for c in node.children]
    if node.kind == "sequence":
        return py_trees.composites.Sequence(node.name, memory=True, children=children)
    if node.kind == "selector":
        return py_trees.composites.Selector(node.name, memory=True, children=children)
    policy = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True)
    return py_trees.composites.Parallel(node.name, policy=policy, children=children)


def bare_tick_seconds(plan_root: PlanNode, repeats: int = 20) -> float:
    """Mean CPU time of one tick of the bare tree, ticked to completion."""
    total, count = 0.0, 0
    for _ in range(repeats):
        root = bare_tree(plan_root)
        while True:
            start = time.process_time()
            root.tick_once()
            total += time.process_time() - start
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


def median_pair(timed: Callable[[int], float], pairs: int) -> tuple[float, float]:
    """(1 worker, 2 workers) wall times of `timed(workers)`: of `pairs`
    pairs run back to back, so that both halves of a pair meet the same
    phase of the machine's other load, the pair whose ratio is the median."""
    runs = [(timed(1), timed(2)) for _ in range(pairs)]
    runs.sort(key=lambda pair: pair[0] / pair[1])
    return runs[len(runs) // 2]


def _spin(_: int) -> int:
    total = 0
    for i in range(1_000_000):
        total += i * i
    return total


def machine_seconds(workers: int, chunks: int = 16) -> float:
    """Wall time of `chunks` pieces of pure-Python arithmetic (about 0.1 s
    each) on `workers` forked processes: what the machine's cores allow a
    sweep, with nothing of ours in it."""
    start = time.perf_counter()
    with multiprocessing.get_context("fork").Pool(workers, sigterm_ends_worker) as pool:
        pool.map(_spin, range(chunks), chunksize=1)
    return time.perf_counter() - start


HISTORY_TRIALS = 10_000  # per skill and performer, for decision_path_us_10k
LOOKAHEAD_MISSIONS_AHEAD = 3  # the evaluation's campaigns of four missions
LOOKAHEAD_REPEATS = 5  # runs of the lookahead's mission, each decision's least time kept
SWEEP_PAIRS = 3  # (1 worker, 2 workers) sweeps back to back, the median ratio's kept


def _percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def run_bench(
    mission: str, seed: int = 1, sweep_runs: int = 8, repeats: int = LOOKAHEAD_REPEATS
) -> dict:
    spec = SweepSpec(mission=os.path.abspath(mission), runs=1, policies=("principled",),
                     operators=("novice",))  # fmt: skip
    check_spec(spec)  # a clear message on bad input, before any timing
    plan = load_plan(mission)
    run_once(RunSpec(mission, seed=seed))  # warm-up: imports, caches
    measured = _instrumented_mission(mission, seed, "principled")
    world = measured["world"]
    stepping = measured["stepping"]
    space = bare_space_seconds(world, world.physics_steps)
    tick = statistics.fmean(measured["ticks"])
    bare_tick = bare_tick_seconds(plan.root)
    one, two = median_pair(lambda workers: sweep_seconds(mission, sweep_runs, workers), SWEEP_PAIRS)
    machine_one, machine_two = median_pair(machine_seconds, SWEEP_PAIRS)
    decisions = measured["decisions"]
    floors = space + bare_tick * len(measured["ticks"]) + sum(decisions)
    path_10k = decision_path_seconds(mission, HISTORY_TRIALS)
    lookahead = lookahead_decision_seconds(mission, seed, repeats)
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
        "decision_path_us_median": statistics.median(measured["paths"]) * 1e6,
        "decision_path_us_10k": statistics.median(path_10k) * 1e6,
        "decision_lookahead_us_median": statistics.median(lookahead) * 1e6,
        "decision_lookahead_us_p90": _percentile(lookahead, 0.9) * 1e6,
        "decision_lookahead_repeats": repeats,
        "mission_cpu_seconds": measured["cpu"],
        "floor_seconds": floors,
        "floor_ratio": measured["cpu"] / floors,
        "sweep_runs": sweep_runs,
        "sweep_seconds_1_worker": one,
        "sweep_seconds_2_workers": two,
        "sweep_runs_per_second_2_workers": sweep_runs / two,
        "sweep_speedup": one / two,
        "sweep_pairs": SWEEP_PAIRS,
        "machine_speedup": machine_one / machine_two,
        "cores": os.cpu_count(),
    }


def text(figures: dict) -> str:
    return "\n".join(
        [
            f"mission {figures['mission']} seed {figures['seed']}: "
            f"{figures['mission_wall_seconds']:.2f} s wall for {figures['sim_seconds']:.0f} s "
            f"simulated ({figures['real_time_factor']:.0f}x real time)",
            f"floor ratio        {figures['floor_ratio']:.1f}  (mission CPU "
            f"{figures['mission_cpu_seconds']:.3f} s / its floors {figures['floor_seconds']:.3f} s:"
            " bare space.step, bare ticks, decision math; target <= 5)",
            f"physics ratio      {figures['physics_ratio']:.2f}  (mission / its world's own "
            f"stepping, {figures['world_step_seconds']:.2f} s)",
            f"space step ratio   {figures['space_step_ratio']:.1f}  (mission / "
            f"{figures['physics_steps']} bare space.step calls on its final scene, "
            f"{figures['bare_space_seconds']:.3f} s)",
            f"tree tick ratio    {figures['tree_tick_ratio']:.2f}  ({figures['tree_tick_us']:.0f}"
            f" us per tick over {figures['ticks']} ticks vs bare py_trees "
            f"{figures['bare_tick_us']:.0f} us; ticks are {100 * figures['tree_fraction']:.0f}% "
            "of the mission)",
            f"decision latency   {figures['decision_us_median']:.0f} us median, "
            f"{figures['decision_us_p90']:.0f} us p90 ({figures['decisions']} decisions); "
            f"{figures['decision_path_us_median']:.0f} us with the situation, "
            f"{figures['decision_path_us_10k']:.0f} us with {HISTORY_TRIALS} trials a skill; "
            f"lookahead {figures['decision_lookahead_us_median']:.0f} us median, "
            f"{figures['decision_lookahead_us_p90']:.0f} us p90 (with its outlook, "
            f"{LOOKAHEAD_MISSIONS_AHEAD} missions ahead; each decision's least of "
            f"{figures['decision_lookahead_repeats']} runs)",
            f"sweep speedup      {figures['sweep_speedup']:.2f}  ({figures['sweep_runs']} runs: "
            f"{figures['sweep_seconds_1_worker']:.1f} s on 1 worker, "
            f"{figures['sweep_seconds_2_workers']:.1f} s on 2; target >= 1.9; a pure-CPU "
            f"task's on this machine {figures['machine_speedup']:.2f})",
        ]
    )


# -- the `executive bench` command ---------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("mission", metavar="MISSION")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument(
        "--sweep-runs", type=int, default=8, help="missions in the throughput figure (default 8)"
    )
    p.add_argument(
        "--repeats",
        type=int,
        default=LOOKAHEAD_REPEATS,
        help="runs of the lookahead's mission, each decision's least time kept "
        f"(default {LOOKAHEAD_REPEATS})",
    )
    p.add_argument(
        "--stores",
        action="store_true",
        help="instead: the model store's trials written and decisions a second, on SQLite "
        "(and PostgreSQL with --postgresql), with 1 and 8 writers",
    )
    p.add_argument(
        "--postgresql",
        metavar="URL",
        help="with --stores: an empty PostgreSQL database to measure (postgresql://...)",
    )


def command(args: argparse.Namespace) -> int:
    if args.sweep_runs < 2:
        raise BadInput(f"--sweep-runs must be at least 2, got {args.sweep_runs}")
    if not 1 <= args.repeats <= 100:
        raise BadInput(f"--repeats must be at least 1 and at most 100, got {args.repeats}")
    mission = resolve_mission(args.mission)
    if args.postgresql is not None and not args.stores:
        raise BadInput("--postgresql is the database of --stores: give both")
    if args.stores:
        from executive.lab import store_bench

        load_plan(mission)  # a bad mission is said before any timing
        stores = store_bench.store_figures(mission, args.postgresql)
        print(json.dumps({"stores": stores}) if args.json else store_bench.text(stores))
        return EXIT_OK
    figures = run_bench(
        mission, seed=args.seed, sweep_runs=args.sweep_runs, repeats=args.repeats
    )
    print(json.dumps(figures) if args.json else text(figures))
    return EXIT_OK
