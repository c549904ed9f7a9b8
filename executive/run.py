"""Running one mission headless: build the world, the store, the operator
and the tree; tick in simulated time until the root finishes; log every
event; leave a valid log and an intact store whatever happens."""

from __future__ import annotations

import contextlib
import datetime
import importlib.metadata
import math
import os
import platform
import signal
import threading
import time
from dataclasses import dataclass

import numpy as np
import pymunk
from py_trees.common import Status

from arbitration.cost import Prices
from arbitration.policies import Policy, get_policy
from arbitration.store import ModelStore
from executive.errors import BadInput
from executive.examples import default_profiles
from executive.log import JsonlLog
from executive.progress import ProgressDisplay
from executive.summary import Summary
from trees.compiler import StatusTracker, compile_plan, describe
from trees.events import EventStream, Observer
from trees.plan import Plan, load_plan
from trees.profiles import load_operator_profiles
from trees.runtime import Runtime, Stalled, run_tree
from world import SimulatedOperator, World

CALIBRATION_PREFIX = "calibration:"
MAX_SIM_TIME = 6 * 3600.0  # a square takes minutes; hours means something is stuck


class Interrupted(Exception):
    """Ctrl-C, taken at a safe point between two steps of the world."""


@contextlib.contextmanager
def interrupt_between_steps():
    """While running, SIGINT only raises a flag; the run loop stops at the
    next step, so no write is ever cut in half."""
    flag = {"raised": False}

    def check() -> None:
        if flag["raised"]:
            raise Interrupted

    if threading.current_thread() is not threading.main_thread():
        yield check
        return

    def handler(signum, frame):
        flag["raised"] = True

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield check
    finally:
        signal.signal(signal.SIGINT, previous)


@dataclass
class RunResult:
    status: str  # SUCCESS, FAILURE, INTERRUPTED
    sim_time: float
    run_id: str
    summary: Summary


def versions() -> dict[str, str]:
    """Versions of everything that can change a run's outcome."""
    found = {"python": platform.python_version()}
    for package in (
        "sliding-autonomy",
        "py_trees",
        "pymunk",
        "numpy",
        "scipy",
        "pydantic",
        "pyyaml",
    ):
        try:
            found[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            found[package] = "unknown"
    found["chipmunk"] = pymunk.chipmunk_version
    return found


def load_operator(spec: str, seed_sequence: np.random.SeedSequence) -> SimulatedOperator:
    """`NAME` from the bundled operators.yaml, or `FILE.yaml:NAME`; a
    MissionError locates every problem of the file."""
    if ":" in spec:
        path, name = spec.rsplit(":", 1)
    else:
        path, name = default_profiles(), spec
    profiles = load_operator_profiles(path)
    if name not in profiles:
        raise BadInput(f"{path}: no operator profile '{name}' (profiles: {', '.join(profiles)})")
    return SimulatedOperator(profiles[name], name, np.random.default_rng(seed_sequence))


def chosen_prices(plan: Plan) -> Prices:
    return Prices(**plan.mission.policy.prices.model_dump())


def policy_for(plan: Plan, name: str | None) -> Policy:
    settings = plan.mission.policy
    prices = chosen_prices(plan)
    take_back = settings.take_back if settings.take_back is not None else math.inf
    try:
        return get_policy(name or settings.name, prices=prices, take_back=take_back)
    except ValueError as exc:
        raise BadInput(str(exc)) from None


def open_store(path: str | None, plan: Plan, calibrate: bool = True) -> ModelStore:
    """The model store, seeded with the mission's calibration data if it has
    none yet (a fresh in-memory store by default, so runs reproduce)."""
    try:
        store = ModelStore(path or ":memory:")
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    calibrated = any(r.startswith(CALIBRATION_PREFIX) for r in store.runs())
    if calibrate and plan.calibration and not calibrated:
        try:
            store.import_jsonl(plan.calibration, run_id_prefix=CALIBRATION_PREFIX)
        except ValueError as exc:
            store.close()
            raise BadInput(str(exc)) from None
    return store


def run_mission(
    mission: str,
    *,
    seed: int = 0,
    operator: str = "novice",
    policy: str | None = None,
    log_path: str | None = None,
    store_path: str | None = None,
    observers: tuple[Observer, ...] = (),
    max_sim_time: float = MAX_SIM_TIME,
    store: ModelStore | None = None,
    takeovers: bool = True,
    need_calibration: bool = True,
    progress: bool = False,
) -> RunResult:
    """Run `mission` once. Every input is checked before the mission starts;
    a BadInput or MissionError means nothing ran. An open `store` may be
    given instead of `store_path` (the caller keeps it open)."""
    plan = load_plan(mission, need_calibration=need_calibration)
    chosen = policy_for(plan, policy)
    world_seed, operator_seed = np.random.SeedSequence(seed).spawn(2)
    human = load_operator(operator, operator_seed)
    own_store = store is None
    if own_store:
        store = open_store(store_path, plan)
    log = None
    try:
        if log_path is not None:
            try:
                log = JsonlLog(log_path)
            except ValueError as exc:
                raise BadInput(str(exc)) from None
        for agent, skill in store.skills():
            done = sum(t.completed for t in store.human_history(human.name, agent, skill).trials)
            if done:
                human.set_trials_done(skill, done)
        world = World(plan.mission.world, seed=int(world_seed.generate_state(1)[0]))
        missions_before = [r for r in store.runs() if not r.startswith(CALIBRATION_PREFIX)]
        run_id = f"{plan.mission.mission}#{len(missions_before) + 1}"
        summary = Summary(chosen_prices(plan))
        display = ProgressDisplay(len(plan.tasks())) if progress else None
        events = EventStream([o for o in (summary, log, display, *observers) if o is not None])
        priors = {
            skill: s.operator_prior
            for skill, s in plan.mission.skills.items()
            if s.operator_prior is not None
        }
        runtime = Runtime(
            world=world,
            store=store,
            policy=chosen,
            operator=human,
            events=events,
            run_id=run_id,
            priors=priors,
            takeovers=takeovers,
        )
        root = compile_plan(plan, runtime)
        for observer in observers:  # test recorders may look at the live tree
            attach = getattr(observer, "attach", None)
            if attach is not None:
                attach(root)
        events.emit(
            "header",
            mission=plan.mission.mission,
            mission_file=os.path.relpath(plan.path),
            seed=seed,
            policy=chosen.name,
            operator=human.name,
            run_id=run_id,
            versions=versions(),
            solver=world.scene.space.solver_mode.name,
            control_dt=world.dt,
            started_at=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            tree=describe(root),
        )
        wall_start = time.perf_counter()
        status = "INTERRUPTED"
        try:
            with interrupt_between_steps() as check:
                tracker = StatusTracker(root, runtime)
                run_tree(root, runtime, tracker, max_sim_time=max_sim_time, on_step=check)
            status = root.status.name
        except Stalled as exc:
            root.stop(Status.INVALID)
            status = "FAILURE"
            events.emit("stalled", t=world.now, reason=str(exc))
        except (Interrupted, KeyboardInterrupt):
            root.stop(Status.INVALID)  # aborts the runs; unfinished trials are not saved
        finally:
            events.emit(
                "end",
                status=status,
                sim_time=world.now,
                operator_time=summary.operator_time,
                requests=summary.requests,
                attempts=summary.attempts,
                wall_seconds=time.perf_counter() - wall_start,
            )
            events.flush()
        return RunResult(status, world.now, run_id, summary)
    finally:
        if log is not None:
            log.close()
        if own_store:
            store.close()
