"""A scripted world, operator and policy for driving `Arbitrated` by hand."""

from __future__ import annotations

import math
from collections import defaultdict, deque
from dataclasses import dataclass

from arbitration.cost import Decision, DecisionKind
from arbitration.performer import Performer
from arbitration.policies import Policy
from trees.events import Recorder


@dataclass(frozen=True)
class Outcome:
    result: str
    duration: float
    t_start: float
    t_end: float
    detail: str = ""
    by: str | None = None

    @property
    def success(self) -> bool:
        return self.result == "success"


class FakeRun:
    def __init__(self, world, skill, operator, result, duration):
        self.world, self.skill, self.operator = world, skill, operator
        self.agent = skill.split(".")[0]
        self.t_start = world.now
        self.ends_at = world.now + duration
        self.result = result
        self.outcome = None

    @property
    def done(self) -> bool:
        return self.outcome is not None

    @property
    def elapsed(self) -> float:
        return self.world.now - self.t_start

    def finish(self, result, detail=""):
        by = self.operator.name if self.operator else None
        self.outcome = Outcome(
            result, self.world.now - self.t_start, self.t_start, self.world.now, detail, by
        )

    def abort(self):
        if not self.done:
            self.finish("failure", "aborted")
        return self.outcome


class FakeWorld:
    """Each (skill, 'system' | operator name) has a queue of (result, seconds)."""

    def __init__(self, script: dict, dt: float = 1.0):
        self.script = {key: deque(value) for key, value in script.items()}
        self.dt = dt
        self.now = 0.0
        self.runs: list[FakeRun] = []
        self.trials: list[str] = []
        self.steps = 0

    def new_trial(self, skill, params):
        self.trials.append(skill)

    def start(self, skill, params, operator=None):
        who = operator.name if operator else "system"
        result, duration = self.script[(skill, who)].popleft()
        run = FakeRun(self, skill, operator, result, duration)
        self.runs.append(run)
        return run

    def step(self):
        self.steps += 1
        self.now = round(self.now + self.dt, 9)
        for run in self.runs:
            if not run.done and self.now >= run.ends_at - 1e-9:
                run.finish(run.result)


class FakeOperator:
    def __init__(self, name="alice", takes_over_at=math.inf):
        self.name = name
        self.takes_over_at = takes_over_at
        self.asked = defaultdict(int)

    def wants_control(self, run, world):
        self.asked[run.skill] += 1
        return world.now >= self.takes_over_at


class ScriptedPolicy(Policy):
    """Chooses by the system's failure count: choices[f] (a mode word,
    `autonomous` or `operator`), last one repeating."""

    name = "scripted"

    def __init__(self, choices, take_back=math.inf):
        self.choices = choices
        self.take_back = take_back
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
        )


class LineRecorder(Recorder):
    """Keeps every event; `lines(kind)` gives those of one kind as their
    log lines' objects (what a reader of the log sees)."""

    def lines(self, kind: str) -> list[dict]:
        return [e.to_json() for e in self.events if kind == e.EVENT]
