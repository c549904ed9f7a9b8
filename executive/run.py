"""Running one mission headless, as a `MissionSession`: `prepare` checks
every input and builds the plan, the policy, the operator, the model store,
the world and the tree (a BadInput or MissionError there means nothing ran);
`run` ticks the tree in simulated time until the root finishes, every event
going to the observers (the log, the summary, the progress display, any
given), and leaves a valid log and an intact store whatever happens.

The world factory, the tree runner and the observers are the session's
seams: a benchmark or a test injects its own without patching anything.

The run's inputs (the operator, the policy, the calibrated store) are
checked and opened by executive/run_inputs.py; their names are imported
from here too.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import functools
import importlib.metadata
import math
import os
import platform
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from types import FrameType
from typing import Any

import numpy as np
import py_trees
import pymunk
from py_trees.common import Status

from arbitration.handoff import SwitchCosts
from arbitration.policies import Policy
from arbitration.store import ModelStore
from executive.errors import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    BadInput,
    terminate_as_interrupt,
)
from executive.log import JsonlLog, LogWriteError
from executive.outputs import check_output, starts_with
from executive.run_inputs import (
    CALIBRATION_PREFIX,
    calibration_trials,
    check_operator_skills,
    chosen_prices,
    load_operator,
    open_store,
    operator_file,
    policy_for,
)
from executive.summary import Summary
from trees.compiler import compile_plan, describe, setup_tree
from trees.events import EndEvent, EventStream, HeaderEvent, Observer, StalledEvent, WorldEvent
from trees.plan import Plan, load_plan
from trees.runtime import Runtime, Stalled, TreeRunner
from trees.status import StatusTracker
from world import NoDrivableLayout, SimulatedOperator, World
from world.person import Person

__all__ = [  # the run's names, whichever room holds them: their readers import them from here
    "CALIBRATION_PREFIX",
    "MAX_SIM_TIME",
    "QUIET_LIMIT",
    "Interrupted",
    "MissionSession",
    "RunCrashed",
    "RunResult",
    "RunSpec",
    "calibration_trials",
    "check_operator_skills",
    "chosen_prices",
    "crash_text",
    "exit_status",
    "interrupt_between_steps",
    "load_operator",
    "open_store",
    "operator_file",
    "policy_for",
    "run_once",
    "step_guard",
    "versions",
]

MAX_SIM_TIME = 6 * 3600.0  # a square takes minutes; hours means something is stuck
QUIET_LIMIT = 3600.0  # simulated s with no event (no decision, status, attempt): stuck


class Interrupted(Exception):
    """Ctrl-C, taken at a safe point between two steps of the world."""


class RunCrashed(Exception):
    """The run stopped on an error of the program or of its surroundings
    (a full disk); the log, if any, ends `crashed` with the error. `cause`
    is the error, `bad_input` whether the user's arguments were the cause."""

    def __init__(self, message: str, cause: BaseException, bad_input: bool = False):
        super().__init__(message)
        self.cause = cause
        self.bad_input = bad_input

    def __reduce__(self) -> tuple[Any, ...]:
        # A sweep's worker raises it to the driver, across processes: the
        # cause goes as its text, since not every error can be rebuilt there.
        cause = RuntimeError(crash_text(self.cause))
        return (type(self), (str(self), cause, self.bad_input))

    def exit_status(self, command: str) -> int:
        """What a command that ran one mission says and returns for it: bad
        input (raised as BadInput), else the error and a failed run's exit."""
        if self.bad_input:
            raise BadInput(str(self)) from None
        print(f"executive {command}: {self}", file=sys.stderr)
        return EXIT_FAILED


def crash_text(exc: BaseException) -> str:
    """`Type: message (file.py:line)`: the error and where it was raised."""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    where = f" ({os.path.basename(tb.tb_frame.f_code.co_filename)}:{tb.tb_lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


def step_guard(
    world: World, max_sim_time: float, quiet: _Quiet | None = None
) -> Callable[[], None]:
    """A check after each world step: the simulated clock must advance, the
    steps stay within what `max_sim_time` needs (a clock stepping by less
    than its float resolution never reaches the time cap), and something
    happens at least every QUIET_LIMIT simulated seconds (`quiet` watches
    the events): a mission where nothing does is stuck, and at a fine
    control period its six-hour cap would take minutes to reach."""
    budget = math.ceil(max_sim_time / world.dt) + 1 if math.isfinite(max_sim_time) else math.inf
    state = {"steps": 0, "now": world.now}

    def check() -> None:
        state["steps"] += 1
        if world.now <= state["now"]:
            raise Stalled(f"the simulated clock does not advance (stuck at {world.now:g} s)")
        state["now"] = world.now
        if state["steps"] > budget:
            raise Stalled(f"the mission took more than {budget:,} world steps")
        if quiet is not None and world.now - quiet.at > QUIET_LIMIT:
            raise Stalled(
                f"nothing happened for {QUIET_LIMIT:g} s of simulated time"
                f" (since t = {quiet.at:g} s)"
            )

    return check


class _Quiet:
    """When the last event was (simulated s): `step_guard` ends a run where
    nothing has happened for QUIET_LIMIT."""

    def __init__(self, world: World):
        self.world = world
        self.at = world.now

    def callback(self, event: object) -> None:
        if not isinstance(event, WorldEvent):  # the world's record is no sign of progress
            self.at = self.world.now

    def flush(self) -> None:
        pass


@contextlib.contextmanager
def interrupt_between_steps() -> Iterator[Callable[[], None]]:
    """While running, SIGINT (and SIGTERM, where the command line takes it
    for Ctrl-C: `executive.errors.sigterm_interrupts`) only raises a flag;
    the run loop stops at the next step, so no write is ever cut in half."""
    flag = {"raised": False}

    def check() -> None:
        if flag["raised"]:
            raise Interrupted

    if threading.current_thread() is not threading.main_thread():
        yield check
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        flag["raised"] = True

    caught = [signal.SIGINT]
    if signal.getsignal(signal.SIGTERM) is terminate_as_interrupt:
        caught.append(signal.SIGTERM)
    previous = {signum: signal.signal(signum, handler) for signum in caught}
    try:
        yield check
    finally:
        for signum, was in previous.items():
            signal.signal(signum, was)


def exit_status(result: RunResult) -> int:
    """A finished mission's exit: 0 success, 1 failure, 130 interrupted
    (saying that the log and the store are intact)."""
    if result.status == "INTERRUPTED":
        print("interrupted: the log and the store are intact", file=sys.stderr)
        return EXIT_INTERRUPTED
    return EXIT_OK if result.status == "SUCCESS" else EXIT_FAILED


@dataclass
class RunResult:
    status: str  # SUCCESS, FAILURE, INTERRUPTED (a crash raises RunCrashed)
    sim_time: float
    run_id: str
    summary: Summary
    crane_jams: int = 0  # ground truth no robot sees: how often the crane stuck


def versions() -> dict[str, str]:
    """Versions of everything that can change a run's outcome."""
    return dict(_installed_versions())


@functools.cache
def _installed_versions() -> dict[str, str]:
    # Read once per process: importlib.metadata costs ~7 ms, 8% of a mission.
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


@dataclass(frozen=True)
class RunSpec:
    """What to run: the inputs that, with a fresh store, fix the log."""

    mission: str
    seed: int = 0
    operator: str = "novice"
    policy: str | None = None  # None: the mission's own
    takeovers: bool = True  # may the operator take control on their own?
    need_calibration: bool = True  # refuse a mission without calibration data
    max_sim_time: float = MAX_SIM_TIME
    missions_ahead: int = 0  # missions the operator is scheduled for after this one


WorldFactory = Callable[..., World]  # (settings, seed=...) -> a World


@dataclass
class MissionSession:
    """One mission run: `prepare(...)`, then `run()`, then `close()` (or use
    it as a context manager). Between the two steps the prepared parts
    (`plan`, `world`, `runtime`, `root`, `summary`) may be looked at."""

    spec: RunSpec
    plan: Plan
    world: World
    runtime: Runtime
    root: py_trees.behaviour.Behaviour
    summary: Summary
    tree_runner: TreeRunner
    owned: list[Any]  # what close() closes: the log, a store the session opened
    # a person's seconds to answer an offer (executive console --answer-within)
    answer_within: float | None = None

    @classmethod
    def prepare(
        cls,
        spec: RunSpec,
        *,
        store: ModelStore | str | None = None,
        log_path: str | None = None,
        observers: Sequence[Observer] = (),
        world_factory: WorldFactory = World,
        tree_runner: TreeRunner | None = None,
        progress: bool = False,
        person: Person | None = None,
        team: str | None = None,
    ) -> MissionSession:
        """Check every input and build everything; nothing runs yet.
        `store` is an open ModelStore (the caller keeps it open), a path to
        a store file, or None for a fresh in-memory store. `person`, if
        given, is the operator (a person at the console, under their own
        name) instead of `spec.operator`'s simulated profile. `team` is the
        team (robot cell, site) the run is for, kept with its trials in the
        store (the models read every team's)."""
        plan = load_plan(spec.mission, need_calibration=spec.need_calibration)
        policy = policy_for(plan, spec.policy)
        # the world owns every draw; its seed is the first child of the run's
        # (the operator's draws come from the world's substreams)
        world_seed = np.random.SeedSequence(spec.seed).spawn(1)[0]
        operator, switch_in, inputs = _operator(spec, plan, policy, person)
        if log_path is not None:
            _check_log(log_path, store, plan, inputs)
        # the world first of what the run builds: settings that give it no
        # layout at this seed are bad input, found before a store or log is opened
        try:
            world = world_factory(plan.mission.world, seed=int(world_seed.generate_state(1)[0]))
        except NoDrivableLayout as exc:
            raise BadInput(f"{plan.path}: world at --seed {spec.seed}: {exc}") from None
        owned: list[Any] = []
        try:
            model_store, sinks = _store_and_log(store, plan, log_path, owned)
            _trials_done(model_store, operator)
            if isinstance(operator, SimulatedOperator):
                operator.attach_clock(lambda: world.now)  # fatigue reads the sim time
            summary = Summary(chosen_prices(plan))
            if progress:  # rich is imported only for a person at a terminal
                from executive.progress import ProgressDisplay

                sinks.append(ProgressDisplay(len(plan.tasks())))
            runtime = _runtime(
                spec,
                plan,
                policy,
                world,
                model_store,
                operator,
                EventStream([summary, *sinks, *observers]),
                switch_in,
                team,
            )
            root = compile_plan(plan)
            setup_tree(root, runtime)
        except BaseException:
            for resource in reversed(owned):
                resource.close()
            raise
        return cls(spec, plan, world, runtime, root, summary, tree_runner or TreeRunner(), owned,
                   None if person is None else person.answer_within)  # fmt: skip

    def header(self) -> HeaderEvent:
        return HeaderEvent(
            mission=self.plan.mission.mission,
            mission_file=os.path.relpath(self.plan.path),
            seed=self.spec.seed,
            policy=self.runtime.policy.name,
            operator=self.runtime.operator.name,
            missions_ahead=self.spec.missions_ahead,
            run_id=self.runtime.run_id,
            versions=versions(),
            solver=self.world.scene.space.solver_mode.name,
            control_dt=self.world.dt,
            started_at=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            tree=describe(self.root),
            prices=dataclasses.asdict(chosen_prices(self.plan)),
            answer_within=self.answer_within,
        )

    def run(self) -> RunResult:
        """Tick the tree to its end (or Ctrl-C, or a stall); every event is
        delivered, the last one `end`, and the observers flushed. An error
        ends the log `crashed` with the error, and raises RunCrashed."""
        events, world, root = self.runtime.events, self.world, self.root
        wall_start = time.perf_counter()
        status, crash, stalled = "INTERRUPTED", None, None
        try:
            events.emit(self.header())
            self.runtime.log_world()
            quiet = _Quiet(world)
            events.observers.append(quiet)
            guard = step_guard(world, self.spec.max_sim_time, quiet)
            with interrupt_between_steps() as interrupted:

                note_world = self.runtime.world_stepped

                def check() -> None:
                    interrupted()
                    guard()
                    note_world()  # a change of the world's state, logged as it happens

                tracker = StatusTracker(root, self.runtime)
                self.tree_runner.run(
                    root, self.runtime, tracker, self.spec.max_sim_time, on_step=check
                )
            status = root.status.name
        except Stalled as exc:
            status, stalled = "FAILURE", str(exc)
        except (Interrupted, KeyboardInterrupt):
            pass  # INTERRUPTED: the runs are aborted below; unfinished trials are not saved
        except Exception as exc:
            status, crash = "CRASHED", exc
        if status not in ("SUCCESS", "FAILURE") or stalled is not None:
            # Stop the tree (aborting its runs), and say why it stalled: an error
            # here is the run's crash too, and the log still gets its end.
            self.runtime.stop_reason = (
                "the run stalled" if stalled is not None
                else "the run crashed" if crash is not None
                else "the run was interrupted"
            )  # fmt: skip
            try:
                root.stop(Status.INVALID)
                if stalled is not None:
                    events.emit(StalledEvent(world.now, stalled))
            except Exception as exc:
                if crash is None:
                    status, crash = "CRASHED", exc
            except KeyboardInterrupt:
                status = "INTERRUPTED" if crash is None else status
        summary = self.summary
        end = EndEvent(
            status=status,
            sim_time=world.now,
            operator_time=summary.operator_time,
            requests=summary.requests,
            attempts=summary.attempts,
            wall_seconds=time.perf_counter() - wall_start,
            error=None if crash is None else crash_text(crash),
        )
        try:
            events.emit(end)
            events.flush()
        except Exception as exc:
            if crash is None:  # the run went well, its end could not be written
                status, crash = "CRASHED", exc
        if crash is not None:
            raise self.crashed(crash) from crash
        return RunResult(status, world.now, self.runtime.run_id, self.summary, world.crane_jams)

    def crashed(self, exc: Exception) -> RunCrashed:
        logs = [r for r in self.owned if isinstance(r, JsonlLog)]
        if isinstance(exc, LogWriteError):
            return RunCrashed(str(exc), exc, bad_input=True)
        where = f"; the log {logs[0].path} ends 'crashed' with it" if logs else ""
        return RunCrashed(
            f"the run crashed at t = {self.world.now:g} s: {crash_text(exc)}{where}", exc
        )

    def close(self) -> None:
        while self.owned:
            self.owned.pop().close()

    def __enter__(self) -> MissionSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()




def _operator(
    spec: RunSpec, plan: Plan, policy: Policy, person: Person | None
) -> tuple[SimulatedOperator | Person, float, dict[str, str]]:
    """The run's operator, their switch-in time and the input files they
    were read from: `spec.operator`'s simulated profile, or `person` (a
    person at the console), whom a policy deciding on the simulator's
    ground truth of the operator cannot have."""
    operator: SimulatedOperator | Person
    if person is None:
        operator = simulated = load_operator(spec.operator)
        check_operator_skills(simulated, spec.operator, plan)
        switch_in = simulated.profile.switch_in_time
        inputs = {"operator profile": operator_file(spec.operator)}
    else:
        if policy.needs_truth:
            raise BadInput(
                f"policy {policy.name}: it decides on the simulator's ground truth of "
                "the operator, and a person has none"
            )
        # a person's switch-in is no model's: it is the time they take to
        # accept, which no attempt counts
        operator, switch_in, inputs = person, 0.0, {}
    return operator, switch_in, inputs


def _check_log(
    log_path: str, store: ModelStore | str | None, plan: Plan, inputs: dict[str, str]
) -> None:
    """A BadInput unless the run's log may go to `log_path`: a regular file,
    none of the run's inputs, and empty or a run log already."""
    check_output(
        log_path,
        "run log",
        {
            "store": store.path if isinstance(store, ModelStore) else store,
            "mission": plan.path,
            "calibration": plan.calibration,
            **inputs,
        },
        is_own_kind=starts_with(b'{"event":"header"'),
    )


def _store_and_log(
    store: ModelStore | str | None, plan: Plan, log_path: str | None, owned: list[Any]
) -> tuple[ModelStore, list[Observer]]:
    """The model store (the one given, or one opened) and the sinks (the
    log, if any); what is opened here goes into `owned` as it opens, for
    the caller to close."""
    if isinstance(store, ModelStore):
        model_store = store
    else:
        model_store = open_store(store, plan)
        owned.append(model_store)
    sinks: list[Observer] = []
    if log_path is not None:
        try:
            log = JsonlLog(log_path)
        except ValueError as exc:
            raise BadInput(str(exc)) from None
        owned.append(log)
        sinks.append(log)
    return model_store, sinks


def _trials_done(model_store: ModelStore, operator: SimulatedOperator | Person) -> None:
    """The operator's completed trials of each skill the store holds."""
    for agent, skill in model_store.skills():
        history = model_store.human_history(operator.name, agent, skill)
        done = sum(t.completed for t in history.trials)
        if done:
            operator.set_trials_done(skill, done)


def _runtime(
    spec: RunSpec,
    plan: Plan,
    policy: Policy,
    world: World,
    model_store: ModelStore,
    operator: SimulatedOperator | Person,
    events: EventStream,
    switch_in: float,
    team: str | None,
) -> Runtime:
    """The runtime the tree's behaviours are set up with."""
    return Runtime(
        world=world,
        store=model_store,
        policy=policy,
        operator=operator,
        events=events,
        run_id=model_store.new_run_id(
            plan.mission.mission, not_counting=CALIBRATION_PREFIX
        ),
        priors={
            skill: s.operator_prior
            for skill, s in plan.mission.skills.items()
            if s.operator_prior is not None
        },
        takeovers=spec.takeovers and policy.operator_watches,
        tasks=tuple(plan.tasks()),
        missions_ahead=spec.missions_ahead,
        team=team,
        task_policies={name: policy_for(plan, name) for name in plan.task_policies()},
        switch=SwitchCosts(
            switch_in=switch_in,
            re_engage=plan.mission.world.handoff.re_engage_time,
        ),
    )


def run_once(spec: RunSpec, **seams: Any) -> RunResult:
    """Prepare, run and close one session (`seams` as `prepare` takes them)."""
    with MissionSession.prepare(spec, **seams) as session:
        return session.run()
