"""What the model store keeps: one performer's part of one trial of a task.

A `TrialRecord` is one performer's segment of one execution of a task (the
system's attempts, then perhaps an operator's after a hand-off), with the
run it belongs to; an `AttemptRecord` is one attempt in it. Both check
themselves when made, so a record that exists is well-formed: its attempts
are in order, each counts the failures before it, and only the last may
succeed. The performer is said by `operator`: None for the autonomous
system, else the operator's name (`TrialRecord.performer` names which).
A trial carries its task's parameters (`params`), so that a system model
can be kept per task context (`arbitration.context`); records made before
they were kept have none.

A record's JSON form (`to_json` / `from_json`) is one line of calibration
data; `arbitration.calibration` reads and writes the lines, and
`arbitration.store` keeps the records in SQLite.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from arbitration import checks, context
from arbitration.human import HumanTrial, task_key
from arbitration.performer import Performer
from arbitration.system import Attempt

OUTCOMES = ("success", "failure", "catastrophic")
"""An attempt's outcome; `catastrophic` is a failure that did damage."""

TRIAL_KEYS = frozenset(
    {
        "agent",
        "attempts",
        "completed",
        "duration",
        "node",
        "operator",
        "params",
        "prediction",
        "run_id",
        "skill",
    }
)
"""The keys of a trial's JSON form; `TRIAL_REQUIRED` must be present (a line
written before a key existed lacks it: `params` is newer than the rest)."""
TRIAL_REQUIRED = frozenset({"agent", "attempts", "completed", "run_id", "skill"})
ATTEMPT_KEYS = frozenset({"duration", "failures_before", "outcome", "t_start"})
"""The keys of an attempt's JSON form, all required."""


@dataclass(frozen=True)
class AttemptRecord:
    """One attempt, as the executive saw it: failures of this performer
    earlier in this trial, the outcome (one of `OUTCOMES`), the duration in
    sim seconds and the sim time the attempt began."""

    failures_before: int
    outcome: str
    duration: float
    t_start: float

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "failures_before", checks.count(self.failures_before, "failures_before"))
        if not isinstance(self.outcome, str) or self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {', '.join(OUTCOMES)}, got {self.outcome!r}")
        set_(self, "duration", checks.duration(self.duration, "duration"))
        set_(self, "t_start", checks.duration(self.t_start, "t_start"))

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    def to_attempt(self) -> Attempt:
        """The models' view of this attempt."""
        return Attempt.from_outcome(self.failures_before, self.outcome, self.duration)

    def to_json(self) -> dict[str, Any]:
        return {
            "duration": self.duration,
            "failures_before": self.failures_before,
            "outcome": self.outcome,
            "t_start": self.t_start,
        }

    @classmethod
    def from_json(cls, obj: object, where: str = "attempt") -> AttemptRecord:
        """An attempt from its JSON form; ValueError messages start with `where`."""
        if not isinstance(obj, dict):
            raise ValueError(f"{where} must be a JSON object, got {obj!r}")
        _check_keys(obj, ATTEMPT_KEYS, ATTEMPT_KEYS, where)
        try:
            return cls(**obj)
        except ValueError as e:
            raise ValueError(f"{where}.{e}") from None


@dataclass(frozen=True)
class TrialRecord:
    """One performer's part of one execution of a task.

    `operator` is None for the autonomous system. `attempts` (at least one)
    are in the order they were made: attempt n has `failures_before == n`,
    since only a success ends the performer's part, and only the last one may
    succeed. `completed` says this performer finished the task (its last
    attempt succeeded); False means control passed on (hand-off, take-back,
    takeover). `prediction` is the N(j) made before an operator's trial (for
    P_to); a system trial has none. `duration` defaults to the sum of the
    attempts' durations. `node` is the tree node id, for information.
    `params` are the task's parameters (name -> bool, int, float or str;
    None: not recorded), from which a task context is read.
    """

    run_id: str
    agent: str
    skill: str
    operator: str | None
    attempts: tuple[AttemptRecord, ...]
    completed: bool
    prediction: float | None = None
    duration: float | None = None
    node: str | None = None
    params: context.Params | None = field(default=None, hash=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        checks.name(self.run_id, "run_id")
        checks.name(self.agent, "agent")
        if "." in self.agent:
            raise ValueError(f"agent must not contain '.', got {self.agent!r}")
        checks.name(self.skill, "skill")
        agent, dot, action = self.skill.partition(".")
        if not dot or not action or agent != self.agent:
            raise ValueError(
                f"skill must be named 'agent.action' with agent {self.agent!r} "
                f"(e.g. {self.agent + '.dock'!r}), got {self.skill!r}"
            )
        if self.performer is Performer.OPERATOR:
            checks.name(self.operator, "operator")
        if self.node is not None:
            checks.name(self.node, "node")
        if self.params is not None:
            set_(self, "params", context.checked(self.params, "params"))
        checks.flag(self.completed, "completed")
        set_(self, "attempts", _checked_attempts(self.attempts, self.completed))
        if self.prediction is not None:
            if self.performer is Performer.SYSTEM:
                raise ValueError(
                    "prediction is the N(j) made before an operator's trial; "
                    "a system trial (operator None) has none"
                )
            set_(self, "prediction", checks.duration(self.prediction, "prediction"))
        if self.duration is None:
            set_(self, "duration", math.fsum(a.duration for a in self.attempts))
        else:
            set_(self, "duration", checks.duration(self.duration, "duration"))

    @property
    def performer(self) -> Performer:
        """Who made these attempts: the system when `operator` is None."""
        return Performer.SYSTEM if self.operator is None else Performer.OPERATOR

    @property
    def t_start(self) -> float:
        """Sim time the trial (its first attempt) began."""
        return self.attempts[0].t_start

    def to_human_trial(self) -> HumanTrial:
        """The human model's view of an operator's trial."""
        assert self.duration is not None  # filled in when the record is made
        return HumanTrial(
            self.duration,
            self.prediction,
            self.completed,
            task_key(self.run_id, self.node),
            sum(a.outcome == "catastrophic" for a in self.attempts),
        )

    def to_json(self) -> dict[str, Any]:
        """The calibration-data form: plain JSON values, every key present."""
        return {
            "agent": self.agent,
            "attempts": [a.to_json() for a in self.attempts],
            "completed": self.completed,
            "duration": self.duration,
            "node": self.node,
            "operator": self.operator,
            "params": None if self.params is None else dict(self.params),
            "prediction": self.prediction,
            "run_id": self.run_id,
            "skill": self.skill,
        }

    @classmethod
    def from_json(cls, obj: object) -> TrialRecord:
        """A record from its JSON form (one decoded line of calibration data);
        ValueError says which key is missing, unknown or wrong."""
        if not isinstance(obj, dict):
            raise ValueError(f"a trial must be a JSON object, got {type(obj).__name__}")
        _check_keys(obj, TRIAL_KEYS, TRIAL_REQUIRED, "trial")
        raw_attempts = obj["attempts"]
        if not isinstance(raw_attempts, list):
            raise ValueError(f"attempts must be a list, got {raw_attempts!r}")
        return cls(
            run_id=obj["run_id"],
            agent=obj["agent"],
            skill=obj["skill"],
            operator=obj.get("operator"),
            attempts=tuple(
                AttemptRecord.from_json(raw, f"attempts[{n}]") for n, raw in enumerate(raw_attempts)
            ),
            completed=obj["completed"],
            prediction=obj.get("prediction"),
            duration=obj.get("duration"),
            node=obj.get("node"),
            params=obj.get("params"),
        )


def _checked_attempts(attempts: Iterable[object], completed: bool) -> tuple[AttemptRecord, ...]:
    if isinstance(attempts, (str, bytes, dict)):
        raise ValueError(f"attempts must be a sequence of AttemptRecord, got {attempts!r}")
    try:
        items = tuple(attempts)
    except TypeError:
        raise ValueError(
            f"attempts must be a sequence of AttemptRecord, got {attempts!r}"
        ) from None
    if not items:
        raise ValueError("attempts must hold at least one attempt (a trial with none is no data)")
    checked: list[AttemptRecord] = []
    for n, a in enumerate(items):
        if not isinstance(a, AttemptRecord):
            raise ValueError(f"attempts[{n}] must be an AttemptRecord, got {a!r}")
        if a.failures_before != n:
            raise ValueError(
                f"attempts[{n}].failures_before must be {n} (the attempts before it in this "
                f"trial, all of them failures), got {a.failures_before}"
            )
        if a.success and n != len(items) - 1:
            raise ValueError(
                f"attempts[{n}] succeeded but is not the last attempt: a success ends the trial"
            )
        if n and a.t_start < checked[-1].t_start:
            raise ValueError(
                f"attempts[{n}].t_start ({a.t_start}) is before attempts[{n - 1}].t_start "
                f"({checked[-1].t_start}): attempts must be in the order they were made"
            )
        checked.append(a)
    last = checked[-1]
    if completed != last.success:
        if completed:
            raise ValueError(
                f"completed is true but the last attempt's outcome is {last.outcome!r}: "
                "a performer completes a task by succeeding"
            )
        raise ValueError(
            "completed is false but the last attempt succeeded: a success completes the task"
        )
    return tuple(checked)


def _check_keys(
    obj: dict[str, object], allowed: frozenset[str], required: frozenset[str], what: str
) -> None:
    missing = sorted(required - obj.keys())
    unknown = sorted(k for k in obj if k not in allowed)
    problems = []
    if missing:
        problems.append("missing key" + ("s " if len(missing) > 1 else " ") + ", ".join(missing))
    if unknown:
        problems.append(
            "unknown key" + ("s " if len(unknown) > 1 else " ") + ", ".join(map(repr, unknown))
        )
    if problems:
        raise ValueError(f"{what}: " + "; ".join(problems))
