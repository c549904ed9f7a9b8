"""One typed event stream, many observers (after BehaviorTree.CPP's loggers).

Everything that happens in a run is an event: a frozen dataclass per kind
(header, world, status, decision, attempt, repair, queued, granted, give_up,
stalled, end)
whose `to_json()` is its log line, with the keys of docs/design.md in order, and
whose `from_json()` reads that line back. Sinks (the JSON-lines log, the
summary, the progress display, test recorders) are observers of the one
stream; none of them is special, and none matches on strings: they dispatch
on the event's type.

JSON has no infinity, so `plain()` writes non-finite numbers as the strings
"inf", "-inf" and "nan", here and everywhere the house writes JSON.

A read line's fields are checked against their annotations by the checks
of trees/field_types.py.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from enum import Enum
from typing import Any, ClassVar, Protocol, TypeVar

from arbitration.cost import Decision, DecisionKind
from arbitration.performer import Performer
from arbitration.records import OUTCOMES
from trees.field_types import Check, _check, _hints, _shown

ATTEMPT_OUTCOMES = (*OUTCOMES, "aborted")
"""An attempt event's outcome: a model's outcome, or `aborted` (the run
ended or the task was taken back while it ran)."""


def plain(value: object) -> object:
    """`value` as JSON can hold it: enums by their value, non-finite numbers
    as strings, tuples as lists, mapping keys as strings."""
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def number(value: object) -> float:
    """A logged number back as a float ("inf" and friends included)."""
    if isinstance(value, str) and value in ("inf", "-inf", "nan"):
        return float(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected a number, got {value!r}")
    return float(value)


def _optional_number(value: object) -> float | None:
    return None if value is None else number(value)


def only_when_set() -> Any:
    """A field of an event that defaults to None and is in its log line
    only when set (a log without the key reads it as None)."""
    return dataclasses.field(default=None, metadata={"only_when_set": True})


@dataclass(frozen=True)
class TaskRef:
    """Which task an event is about: its stable node id, agent and skill."""

    node: str
    agent: str
    skill: str


@dataclass(frozen=True)
class Event:
    """An event of a run. Subclasses name their log kind in `EVENT`; their
    fields, in order, are the log line's keys (a `TaskRef` field stands for
    its three keys, a field's `key` metadata renames it, and a field made by
    `only_when_set` is in the line only when it is not None)."""

    EVENT: ClassVar[str]
    # Keys a run always writes that a log may lack and still be read, with
    # the value read for them: the wall clock and the versions, which no
    # reader needs and which a log stripped to compare logs lacks
    # (docs/determinism.md).
    READ_IF_MISSING: ClassVar[Mapping[str, object]] = {}

    def log_fields(self) -> Iterator[tuple[str, object]]:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is None and f.metadata.get("only_when_set"):
                continue
            if isinstance(value, TaskRef):
                yield from dataclasses.asdict(value).items()
            else:
                yield f.metadata.get("key", f.name), value

    def to_json(self) -> dict[str, object]:
        """The log line's object."""
        return {"event": self.EVENT, **{k: plain(v) for k, v in self.log_fields()}}

    @classmethod
    def from_fields(cls, obj: Mapping[str, Any]) -> Event:
        """The event of a log line's object (the inverse of `log_fields`)."""
        if cls.READ_IF_MISSING:  # (most kinds have none: no copy of their line)
            obj = {**cls.READ_IF_MISSING, **obj}
        values: dict[str, object] = {}
        for f in dataclasses.fields(cls):
            key = f.metadata.get("key", f.name)
            if f.type in ("TaskRef", TaskRef):
                values[f.name] = TaskRef(obj["node"], obj["agent"], obj["skill"])
            elif key in obj or f.default is dataclasses.MISSING:
                values[f.name] = obj[key]
            # else: a key added since, with its default (a log written before it)
        return cls(**values)


@dataclass(frozen=True)
class HeaderEvent(Event):
    EVENT = "header"
    mission: str
    mission_file: str
    seed: int
    policy: str
    operator: str
    missions_ahead: int  # the operator's missions after this one (the lookahead reads it)
    run_id: str
    versions: dict[str, str]
    solver: str
    control_dt: float
    started_at: str
    tree: list[dict[str, Any]]  # each node's id, parent, kind, name
    # the mission's prices as the run had them, so a reader never re-reads
    # the mission file (None: a log written before the header carried them)
    prices: dict[str, float] | None = None
    # a person's seconds to answer an offer they may decline (executive
    # console --answer-within)
    answer_within: float | None = only_when_set()
    READ_IF_MISSING: ClassVar[Mapping[str, object]] = {"versions": {}, "started_at": ""}


@dataclass(frozen=True)
class StatusEvent(Event):
    EVENT = "status"
    t: float
    node: str
    from_: str = dataclasses.field(metadata={"key": "from"})
    to: str


@dataclass(frozen=True)
class DecisionEvent(Event):
    """A decision about a task, logged with every input of the `Decision`.
    `choice` is written in the mission format's words (`autonomous` or
    `operator`) and `initiator` follows from `kind` (docs/design.md's log)."""

    EVENT = "decision"
    t: float
    task: TaskRef
    decision: Decision

    def log_fields(self) -> Iterator[tuple[str, object]]:
        yield "t", self.t
        yield from dataclasses.asdict(self.task).items()
        for f in _FIXED_DECISION_FIELDS:
            value = getattr(self.decision, f.name)
            yield f.name, value.mode if isinstance(value, Performer) else value
        yield "initiator", self.decision.initiator
        for f in _LATER_DECISION_FIELDS:
            yield f.name, getattr(self.decision, f.name)

    @classmethod
    def from_fields(cls, obj: Mapping[str, Any]) -> Event:
        values = {f.name: obj[f.name] for f in _FIXED_DECISION_FIELDS}
        # keys added after the fixed ones: a log written before them lacks them
        values.update({f.name: obj.get(f.name) for f in _LATER_DECISION_FIELDS})
        values.update(
            kind=DecisionKind(obj["kind"]),
            choice=Performer.from_mode(obj["choice"]),
            **{k: _optional_number(values[k]) for k in _DECISION_NUMBERS},
        )
        lookahead = values.get("lookahead")
        if lookahead is not None:
            if not isinstance(lookahead, dict):
                raise ValueError(f"lookahead must be an object, got {_shown(lookahead)}")
            values["lookahead"] = {k: number(v) for k, v in lookahead.items()}
        return cls(
            t=obj["t"],
            task=TaskRef(obj["node"], obj["agent"], obj["skill"]),
            decision=Decision(**values),
        )


_LOGGED_DECISION_FIELDS = [
    f for f in dataclasses.fields(Decision) if f.metadata.get("logged", True)
]
_FIXED_DECISION_FIELDS = tuple(
    f for f in _LOGGED_DECISION_FIELDS if not f.metadata.get("after_initiator", False)
)
_LATER_DECISION_FIELDS = tuple(
    f for f in _LOGGED_DECISION_FIELDS if f.metadata.get("after_initiator", False)
)
_DECISION_NUMBERS = (
    "e_t_r", "e_t_h", "cost", "benefit", "system_repair", "human_repair", "switch_in", "re_engage"
)


@dataclass(frozen=True)
class AttemptEvent(Event):
    """One attempt, ended. The log's `by` is `system` or the operator's name.
    An attempt that changed the agent's performer began with the change:
    its first `switch_wait` seconds from `t_start` are the operator's
    switch-in or the robot's re-engage (0 when the performer stayed)."""

    EVENT = "attempt"
    t_start: float
    t_end: float
    task: TaskRef
    performer: Performer
    operator: str | None  # who teleoperated: the operator's name, None for the system
    failures_before: int
    outcome: str  # one of ATTEMPT_OUTCOMES
    detail: str
    switch_wait: float = 0.0
    repair: float = 0.0  # seconds after the switch spent mending (a RepairEvent)

    def __post_init__(self) -> None:
        if (self.operator is None) != (self.performer is Performer.SYSTEM):
            raise ValueError("an operator's attempt names the operator; the system's does not")

    @property
    def by(self) -> str:
        return self.operator or Performer.SYSTEM.value

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start

    def log_fields(self) -> Iterator[tuple[str, object]]:
        yield "t_start", self.t_start
        yield "t_end", self.t_end
        yield from dataclasses.asdict(self.task).items()
        yield "by", self.by
        yield "failures_before", self.failures_before
        yield "outcome", self.outcome
        yield "detail", self.detail
        yield "switch_wait", self.switch_wait
        yield "repair", self.repair

    @classmethod
    def from_fields(cls, obj: Mapping[str, Any]) -> Event:
        by = obj["by"]
        system = by == Performer.SYSTEM.value
        return cls(
            t_start=obj["t_start"],
            t_end=obj["t_end"],
            task=TaskRef(obj["node"], obj["agent"], obj["skill"]),
            performer=Performer.SYSTEM if system else Performer.OPERATOR,
            operator=None if system else by,
            failures_before=obj["failures_before"],
            outcome=obj["outcome"],
            detail=obj["detail"],
            switch_wait=obj.get("switch_wait", 0.0),  # absent from older logs
            repair=obj.get("repair", 0.0),
        )


@dataclass(frozen=True)
class RepairEvent(Event):
    """Mending what an earlier attempt broke (a dropped beam recovered, a
    stuck crane freed) at the start of an attempt: the team's time, but no
    sample of the skill, so the models never see it."""

    EVENT = "repair"
    t_start: float
    t_end: float
    task: TaskRef
    performer: Performer = dataclasses.field(metadata={"key": "by"})
    detail: str

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start

    @classmethod
    def from_fields(cls, obj: Mapping[str, Any]) -> Event:
        event = super().from_fields(obj)
        assert isinstance(event, RepairEvent)
        return dataclasses.replace(event, performer=Performer(obj["by"]))


@dataclass(frozen=True)
class QueuedEvent(Event):
    """A task waits for the one operator."""

    EVENT = "queued"
    t: float
    task: TaskRef
    waiting_for: str | None
    queue_position: int


@dataclass(frozen=True)
class GrantedEvent(Event):
    """A waiting task got the operator after `waited` seconds."""

    EVENT = "granted"
    t: float
    task: TaskRef
    waited: float


@dataclass(frozen=True)
class GiveUpEvent(Event):
    """A trial reached the attempt limit: its task fails."""

    EVENT = "give_up"
    t: float
    task: TaskRef
    attempts: int


@dataclass(frozen=True)
class StalledEvent(Event):
    """The tree still runs but nothing can change any more."""

    EVENT = "stalled"
    t: float
    reason: str


WORLD_KEYS = ("held", "braced", "latched", "acquired", "dropped", "crane_stuck",
              "beams", "nodes", "base", "eye", "hook")  # fmt: skip
"""The keys of the world's state (`world.core.World.state`), in order."""


@dataclass(frozen=True)
class WorldEvent(Event):
    """The world's own state (`world.core.World.state`: the truth, not what
    the team believes) as it changes: the beam in the grip (`held`), the
    nodes the crane braces, the latched beam ends (`[side, end, node]`), what
    the eye has acquired (`[side, end, node]`), a `dropped` beam, whether
    the crane is stuck, and where the beams, nodes, base, eye and hook are.
    The first, at the run's start, holds every key of WORLD_KEYS and the
    scene's `layout` (what never changes of it, to draw it from the log
    alone); each later one only the keys whose values changed, so a reader
    folds them in order (`folded`)."""

    EVENT = "world"
    t: float
    state: dict[str, Any]  # keys of WORLD_KEYS, each line's at the top level
    layout: dict[str, Any] | None = None  # the key is in the log only then

    def log_fields(self) -> Iterator[tuple[str, object]]:
        yield "t", self.t
        yield from self.state.items()
        if self.layout is not None:
            yield "layout", self.layout

    @classmethod
    def from_fields(cls, obj: Mapping[str, Any]) -> Event:
        return cls(
            t=obj["t"],
            state={k: obj[k] for k in WORLD_KEYS if k in obj},  # others: a later version's
            layout=obj.get("layout"),
        )


def folded(events: Iterable[WorldEvent]) -> Iterator[tuple[float, dict[str, Any]]]:
    """Each world event's time with the whole state then: the keys it
    changed over those before it."""
    state: dict[str, Any] = {}
    for event in events:
        state = {**state, **event.state}
        yield event.t, state


def placed(state: Mapping[str, Any]) -> list[int]:
    """The beams with both ends latched in a world state."""
    ends: dict[int, set[str]] = {}
    for side, end, _ in state["latched"]:
        ends.setdefault(side, set()).add(end)
    return sorted(side for side, found in ends.items() if {"first", "second"} <= found)


@dataclass(frozen=True)
class EndEvent(Event):
    EVENT = "end"
    status: str  # SUCCESS, FAILURE, INTERRUPTED or CRASHED
    sim_time: float
    operator_time: float
    requests: int
    attempts: int
    wall_seconds: float
    error: str | None = only_when_set()  # a crash's error
    READ_IF_MISSING: ClassVar[Mapping[str, object]] = {"wall_seconds": 0.0}


EVENT_TYPES: dict[str, type[Event]] = {
    cls.EVENT: cls
    for cls in (
        HeaderEvent,
        WorldEvent,
        StatusEvent,
        DecisionEvent,
        AttemptEvent,
        RepairEvent,
        QueuedEvent,
        GrantedEvent,
        GiveUpEvent,
        StalledEvent,
        EndEvent,
    )
}


def from_json(obj: object) -> Event:
    """The typed event of one log line's object. Raises ValueError saying
    what is wrong with it."""
    if not isinstance(obj, dict) or "event" not in obj:
        raise ValueError("not an event")
    kind = obj["event"]
    cls = EVENT_TYPES.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise ValueError(f"unknown event {kind!r}")
    try:
        event = cls.from_fields(obj)
        wrong = _mistyped(event)
    except KeyError as exc:
        raise ValueError(f"{kind} event without {exc.args[0]!r}") from None
    except (TypeError, ValueError) as exc:
        raise ValueError(f"bad {kind} event: {exc}") from None
    if wrong:
        raise ValueError(f"bad {kind} event: {wrong}")
    return event


# -- the types of a read event's fields -------------------------------------------
#
# A log line is JSON: any key may hold any type. Each field is checked
# against its dataclass annotation when the line is read (here, the one
# place), so no reader meets an integer run_id or a null time later.


def _key_of(cls: type, f: dataclasses.Field[Any]) -> str:
    """A field's key in the log line (AttemptEvent's operator is its `by`)."""
    if cls is AttemptEvent and f.name == "operator":
        return "by"
    return str(f.metadata.get("key", f.name))


_FIELD_CHECKS: dict[type, tuple[tuple[str, str, Check], ...]] = {}


def _mistyped(event: Event) -> str | None:
    """What is wrong with the first field of `event` whose value is not of
    its declared type (`key must be a number, got None`), or None. Each
    class's checks are made once from its annotations (a log may hold a
    million lines)."""
    cls = type(event)
    checks = _FIELD_CHECKS.get(cls)
    if checks is None:
        hints = _hints(cls)
        checks = _FIELD_CHECKS[cls] = tuple(
            (f.name, _key_of(cls, f), _check(hints[f.name])) for f in dataclasses.fields(cls)
        )
    for name, key, check in checks:
        wrong = check(getattr(event, name), key)
        if wrong:
            return wrong
    return None


class Observer(Protocol):
    def callback(self, event: Event) -> None: ...

    def flush(self) -> None: ...


class EventStream:
    """Delivers each event to every observer, in the order they were given."""

    def __init__(self, observers: list[Observer] | None = None):
        self.observers: list[Observer] = list(observers or [])

    def emit(self, event: Event) -> None:
        for observer in self.observers:
            observer.callback(event)

    def flush(self) -> None:
        for observer in self.observers:
            observer.flush()


E = TypeVar("E", bound=Event)


class Recorder:
    """An observer that keeps every event (tests, and tools)."""

    def __init__(self) -> None:
        self.events: list[Event] = []

    def callback(self, event: Event) -> None:
        self.events.append(event)

    def flush(self) -> None:
        pass

    def of(self, kind: type[E]) -> list[E]:
        return [e for e in self.events if isinstance(e, kind)]
