"""A scripted world, operator and policy for driving `Arbitrated` by hand."""

from __future__ import annotations

import math
from collections import defaultdict, deque
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from arbitration.cost import Decision, DecisionKind
from arbitration.performer import Performer
from arbitration.policies import Policy
from trees.events import Recorder
from world import (
    ACCEPT,
    SYSTEM,
    Anomaly,
    OperatorLike,
    OutcomeLike,
    RunLike,
    SystemStats,
    TaskOffer,
    WorldLike,
)


@dataclass(frozen=True)
class Outcome:
    """How a fake attempt ended (an `OutcomeLike`)."""

    result: str
    duration: float
    t_start: float
    t_end: float
    detail: str = ""
    by: str = SYSTEM  # "system", or the name of the operator who teleoperated it
    repair: float = 0.0
    repair_detail: str = ""
    noop: bool = False

    @property
    def success(self) -> bool:
        return self.result == "success"


class FakeRun:
    """One scripted attempt (a `RunLike`): it ends with `result` once the
    world's clock has advanced `duration` past its start."""

    def __init__(
        self,
        world: FakeWorld,
        skill: str,
        params: dict[str, Any],
        operator: FakeOperator | None,
        result: str,
        duration: float,
        run_id: int,
    ):
        self.world, self.skill, self.params, self.operator = world, skill, params, operator
        self.run_id = run_id
        self.agent = skill.split(".")[0]
        self.t_start = world.now
        self.ends_at = world.now + duration
        self.result = result
        self.outcome: Outcome | None = None
        self.watch_rng = np.random.default_rng(run_id)  # a FakeOperator draws nothing
        self.repair = 0.0

    @property
    def done(self) -> bool:
        return self.outcome is not None

    @property
    def elapsed(self) -> float:
        return self.world.now - self.t_start

    def finish(self, result: str, detail: str = "") -> None:
        by = self.operator.name if self.operator else SYSTEM
        self.outcome = Outcome(
            result, self.world.now - self.t_start, self.t_start, self.world.now, detail, by
        )

    def abort(self) -> Outcome:
        if self.outcome is None:
            self.finish("failure", "aborted")
        assert self.outcome is not None
        return self.outcome


class FakeSolver(Enum):
    BASELINE = 0


@dataclass(frozen=True)
class FakeSpace:
    solver_mode: FakeSolver = FakeSolver.BASELINE


@dataclass(frozen=True)
class FakeScene:
    space: FakeSpace = FakeSpace()


class FakeWorld:
    """A `WorldLike` whose attempts are scripted: each (skill, 'system' |
    operator name) has a queue of (result, seconds). It has no physics, so
    nothing an operator could notice and no ground truth for the oracle."""

    def __init__(self, script: dict[tuple[str, str], list[tuple[str, float]]], dt: float = 1.0):
        self.script = {key: deque(value) for key, value in script.items()}
        self.dt = dt
        self.now = 0.0
        self.seed = 0
        self.revision = 0  # nothing physical changes
        self.scene = FakeScene()
        self.runs: list[FakeRun] = []
        self.trials: list[str] = []
        self.steps = 0

    def new_trial(self, skill: str, params: dict[str, Any] | None = None) -> None:
        self.trials.append(skill)

    def start(
        self,
        skill: str,
        params: dict[str, Any] | None = None,
        operator: FakeOperator | None = None,
    ) -> FakeRun:
        who = operator.name if operator else SYSTEM
        result, duration = self.script[(skill, who)].popleft()
        run = FakeRun(
            self, skill, dict(params or {}), operator, result, duration, len(self.runs) + 1
        )
        self.runs.append(run)
        return run

    def step(self) -> None:
        self.steps += 1
        self.now = round(self.now + self.dt, 9)
        for run in self.runs:
            if not run.done and self.now >= run.ends_at - 1e-9:
                run.finish(run.result)

    def true_system_stats(
        self,
        skill: str,
        params: dict[str, Any] | None = None,
        trials: int = 50,
        seed: int = 0,
        max_attempts: int = 6,
        failures: int | None = None,
    ) -> SystemStats:
        raise NotImplementedError("a fake world has no ground truth: test the oracle on World")

    def true_operator_trial_time(
        self, skill: str, params: dict[str, Any], operator: Any, trials: int = 8, seed: int = 0
    ) -> float:
        raise NotImplementedError("a fake world has no ground truth: test the oracle on World")

    def observable_anomalies(self) -> list[Anomaly]:
        return []

    def state(self) -> dict[str, Any]:
        return {}  # nothing physical changes in a fake world

    def scene_layout(self) -> dict[str, Any]:
        return {}


class FakeOperator:
    """An `OperatorLike` that takes over every autonomous run from
    `takes_over_at` (simulated seconds) on."""

    def __init__(
        self,
        name: str = "alice",
        takes_over_at: float = math.inf,
    ):
        self.name = name
        self.takes_over_at = takes_over_at
        self.asked: defaultdict[str, int] = defaultdict(int)  # skill -> wants_control calls
        self.practice: dict[str, int] = {}
        self.offers: list[TaskOffer] = []
        self.replies: dict[str, str | None] = {}  # node -> its reply (ACCEPT if not given)
        self.withdrawn: list[str] = []
        self.results: list[tuple[str, str]] = []

    def wants_control(self, run: RunLike, world: WorldLike[Any]) -> bool:
        self.asked[run.skill] += 1
        return world.now >= self.takes_over_at

    def trials_done(self, skill: str) -> int:
        return self.practice.get(skill, 0)

    def offer(self, offer: TaskOffer) -> None:
        self.offers.append(offer)

    def reply(self, node: str) -> str | None:
        return self.replies.get(node, ACCEPT)

    def withdraw(self, node: str) -> None:
        self.withdrawn.append(node)

    def decline_reason(self, node: str) -> str | None:
        return None

    def start(self, world: WorldLike[Any], skill: str, params: dict[str, Any]) -> RunLike:
        return world.start(skill, params, operator=self)

    def ended(self, node: str, outcome: OutcomeLike, result: str, detail: str) -> None:
        self.results.append((node, result))

    def set_trials_done(self, skill: str, n: int) -> None:
        self.practice[skill] = n


class ScriptedPolicy(Policy):
    """Chooses by the system's failure count: choices[f] (a mode word,
    `autonomous` or `operator`), last one repeating."""

    name = "scripted"

    def __init__(self, choices, take_back=math.inf, deadline=None):
        self.choices = choices
        self.take_back = take_back
        self.deadline = deadline  # the policy's own take-back deadline (s of work)
        self.situations = []

    def decide(self, situation):
        self.situations.append(situation)
        f = situation.failures
        choice = self.choices[min(f, len(self.choices) - 1)]
        return Decision(
            policy=self.name,
            kind=DecisionKind.POLICY,
            choice=Performer.from_mode(choice),
            reason=f"script says {choice}",
            failures=f,
            trials=situation.human.j,
            e_t_r=None,
            handoff_at=None,
            e_t_h=None,
            predictor="none",
            cost=None,
            benefit=None,
            prediction=situation.prediction().value,
            take_back_after=self.deadline,
        )


class LineRecorder(Recorder):
    """Keeps every event; `lines(kind)` gives those of one kind as their
    log lines' objects (what a reader of the log sees)."""

    def lines(self, kind: str) -> list[dict]:
        return [e.to_json() for e in self.events if kind == e.EVENT]


if TYPE_CHECKING:  # pragma: no cover

    def _the_fakes_conform(
        world: FakeWorld, operator: FakeOperator, run: FakeRun, outcome: Outcome
    ) -> None:
        """Never called: mypy checks that the fakes have the protocols they stand in for."""
        _world: WorldLike[FakeOperator] = world
        _any_world: WorldLike[Any] = world
        _operator: OperatorLike = operator
        _run: RunLike = run
        _outcome: OutcomeLike = outcome
