"""The action vocabulary and the one lifecycle every action follows.

``ACTIONS`` is the registry the mission compiler checks missions against
(skill name -> ``ActionSpec``): each skill's agent, parameters and what it
needs and makes (its ``Contract`` of ``world.facts``, which the static
checks read; its controller, in ``world.skills``, refuses to start without
its needs). ``ActionRun`` is the template-method base
class, after py_trees' ``Behaviour``: subclasses implement ``on_start``,
``on_step`` (returning an ``ActionOutcome`` to finish, or None to keep going)
and ``on_abort``; the base class owns the state (pending/running/done), the
timing against the world's simulated clock, and the outcome. The concrete
actions live in ``world.skills``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Literal

from world.facts import (
    Acquired,
    AtStation,
    Braced,
    Contract,
    Fact,
    GripEmpty,
    Holding,
    Latched,
    Unbraced,
)

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from world.core import Trial, World
    from world.operators import SimulatedOperator

Result = Literal["success", "failure", "catastrophic"]
AGENTS: tuple[str, ...] = ("manipulator", "crane", "eye")
MAX_SIDES = 8  # the largest structure, `world.layout.sides` (3 to 8; the square is 4)
SIDES: tuple[int, ...] = tuple(range(MAX_SIDES))  # a world of n sides has 0 .. n-1
ENDS: tuple[str, ...] = ("first", "second")

# Who made an autonomous attempt, in the house's vocabulary (a performer is
# `system` or `operator`: arbitration.performer, which the world does not import).
SYSTEM = "system"

# Simulated times are sums of control periods that binary floats do not hold
# exactly (0.1 s). The clock and durations are rounded to CLOCK_DIGITS decimals
# (nanoseconds), and a comparison of times allows TIME_EPS, so that a deadline
# falling on a period boundary is met in that period and not one later.
CLOCK_DIGITS = 9
TIME_EPS = 1e-9


@dataclass(frozen=True)
class ActionSpec:
    """What a skill is called, who performs it, and which parameters it takes."""

    agent: str
    action: str
    params: MappingProxyType  # name -> type, e.g. {"side": int, "end": str}
    allowed: MappingProxyType  # name -> tuple of allowed values
    description: str
    autonomous: bool = True  # can the system run it at all (grasp: no)
    contract: Contract = field(default_factory=Contract)  # its needs and effects

    @property
    def needs(self) -> tuple[Fact, ...]:
        return self.contract.needs

    @property
    def makes(self) -> tuple[Fact, ...]:
        return self.contract.makes

    @property
    def skill(self) -> str:
        return f"{self.agent}.{self.action}"

    def __deepcopy__(self, memo: dict[int, Any]) -> ActionSpec:
        # Immutable (frozen, read-only mappings) and shared by every run: a
        # copy of the world (the oracle's truth trials) shares it too.
        return self

    def check(self, params: dict[str, Any]) -> dict[str, Any]:
        """Validate a params dict; returns it, raises ValueError naming the problem."""
        if not isinstance(params, dict):
            raise ValueError(f"{self.skill}: params must be a mapping, got {params!r}")
        unknown = sorted(set(params) - set(self.params))
        if unknown:
            raise ValueError(f"{self.skill}: unknown parameter(s) {', '.join(unknown)}")
        for name, typ in self.params.items():
            if name not in params:
                raise ValueError(f"{self.skill}: missing parameter {name!r}")
            value = params[name]
            if type(value) is not typ:
                raise ValueError(
                    f"{self.skill}: parameter {name!r} must be {typ.__name__}, got {value!r}"
                )
            allowed = self.allowed.get(name)
            if allowed is not None and value not in allowed:
                raise ValueError(
                    f"{self.skill}: parameter {name!r} must be one of {list(allowed)}, "
                    f"got {value!r}"
                )
        return params


def _spec(agent, action, params, description, autonomous=True, needs=(), makes=()) -> ActionSpec:
    allowed = {"side": SIDES, "end": ENDS}
    return ActionSpec(
        agent=agent,
        action=action,
        params=MappingProxyType(dict(params)),
        allowed=MappingProxyType({k: v for k, v in allowed.items() if k in params}),
        description=description,
        autonomous=autonomous,
        contract=Contract(tuple(needs), tuple(makes), end="end" if "end" in params else None),
    )


# What each skill needs before it starts (its controller refuses to start
# without; the first that does not hold is reported) and what holds once it
# succeeded (world/facts.py).
_DECLARED: dict[str, ActionSpec] = {
    s.skill: s
    for s in (
        _spec(
            "manipulator",
            "grasp",
            {"side": int},
            "the operator places beam `side` in the manipulator's grip (step 1)",
            autonomous=False,
            needs=(GripEmpty(), AtStation("manipulator")),
            makes=(Holding(),),
        ),
        _spec(
            "eye",
            "acquire",
            {"side": int, "end": str},
            "the roving eye moves to a viewpoint and acquires beam `side`'s end and its node",
            makes=(Acquired(),),
        ),
        _spec(
            "crane",
            "brace",
            {"side": int, "end": str},
            "the crane braces the node beam `side`'s `end` docks into, releasing any "
            "other node first (steps 3 and 6)",
            makes=(Braced(),),
        ),
        _spec(
            "crane",
            "release",
            {"side": int, "end": str},
            "the crane releases its brace of the node beam `side`'s `end` docks into",
            needs=(Braced(),),
            makes=(Unbraced(),),
        ),
        _spec(
            "manipulator",
            "dock",
            {"side": int, "end": str},
            "visually servo beam `side`'s end into its node until the latch engages",
            needs=(Holding(), Latched("first", when_end="second"), Acquired(system_only=True)),
            makes=(Latched(),),
        ),
        _spec(
            "manipulator",
            "release",
            {"side": int},
            "open the grip on beam `side` and retract the arm",
            needs=(Holding(),),
            makes=(GripEmpty(),),
        ),
        _spec(
            "manipulator",
            "move",
            {"side": int},
            "drive the base from side `side`'s station round the corner to the next side's",
            needs=(AtStation("base"), GripEmpty()),
            makes=(AtStation(offset=1),),
        ),
    )
}
ACTIONS: MappingProxyType = MappingProxyType(_DECLARED)  # a read-only view of the registry


def declare(spec: ActionSpec) -> None:
    """Add a skill to ``ACTIONS`` (its controller goes into ``world.skills.SKILLS``)."""
    if spec.skill in _DECLARED:
        raise ValueError(f"skill {spec.skill!r} is declared already")
    _DECLARED[spec.skill] = spec


def withdraw(skill: str) -> None:
    """Take a skill ``declare`` added out of ``ACTIONS`` again."""
    del _DECLARED[skill]


def node_of(side: int, end: str, sides: int) -> int:
    """The node a beam end docks into, in a structure of `sides` sides: beam
    k's first end -> node k, second -> node k+1 (node 0 after the last)."""
    return side if end == "first" else (side + 1) % sides


@dataclass(frozen=True)
class ActionOutcome:
    """How one attempt ended. ``duration`` and times are simulated seconds."""

    result: Result
    duration: float
    t_start: float
    t_end: float
    detail: str = ""
    by: str = SYSTEM  # "system", or the name of the operator who teleoperated it
    # The first `repair` seconds went on mending what an earlier attempt broke
    # (a dropped beam recovered, a stuck crane freed), not on the skill.
    repair: float = 0.0
    repair_detail: str = ""
    noop: bool = False  # nothing was left to do (e.g. "already braced"): no practice

    @property
    def success(self) -> bool:
        return self.result == "success"


@dataclass(frozen=True)
class Verdict:
    """What ``on_step`` returns to finish a run; the base class adds the timing."""

    result: Result
    detail: str = ""
    noop: bool = False  # the task was done already: the attempt did nothing


class ActionRun:
    """One attempt of one skill, autonomous (``operator is None``) or teleoperated.

    Lifecycle (owned here): ``World.start`` builds the run and calls
    ``_begin`` -> ``on_start`` (which sets the first controls); at the end of
    each control period ``World.step`` calls the running run's ``on_step(dt)``,
    which reads the state the physics reached by ``world.now`` and sets the
    controls for the next period; a ``Verdict`` it returns ends the run at
    ``world.now`` (``_finish``).
    ``abort()`` calls ``on_abort`` and ends it with failure "aborted".

    A controller that only waits for a time may say so (``sleep_until``): its
    ``on_step`` is then not called before that time, unless the physics steps
    in between (which wakes every run). It must be a true wait: until then
    ``on_step`` would have returned None and changed nothing, whatever other
    runs do.
    """

    needs_physics: bool = False  # subclasses set it while contact dynamics matter
    wake_tick: int = 0  # World.step ticks the run from this tick on (``sleep_until``)
    # a failed attempt that ran to its end and so saw how it missed (docking: the
    # contact, or none where one was expected): the system corrects its estimate
    # from it (World._reestimate); an abort, or a refusal at the start, sees nothing
    miss_seen: bool = False
    repair: float = 0.0  # seconds at the start spent mending (ActionOutcome.repair)
    repair_detail: str = ""

    def __init__(
        self,
        world: World,
        spec: ActionSpec,
        params: dict[str, Any],
        operator: SimulatedOperator | None,
        run_id: int,
        trial: Trial,
        stream_key: tuple[Any, ...],
    ) -> None:
        self.world = world
        self.spec = spec
        self.skill = spec.skill  # read on every period by whoever watches the run
        self.params = dict(params)
        self.operator = operator
        self.run_id = run_id
        self.trial = trial  # the trial this attempt belongs to (its estimation bias)
        # every draw of this attempt comes from its own substream (World.substream),
        # keyed by the performer, the task and that performer's attempts at it so far
        self.stream_key = stream_key
        self.rng = world.substream("attempt", *stream_key)  # World.attempt_stream's
        self._watch_rng: np.random.Generator | None = None
        self.failures_before = trial.failures  # within the trial so far, ground truth
        self.t_start = world.now
        self.status = "pending"
        self.done = False  # status == "done": a plain attribute, read every period
        self.outcome: ActionOutcome | None = None
        self.phase = ""
        self.notes: dict[str, Any] = {}

    @property
    def watch_rng(self) -> np.random.Generator:
        """Draws of whoever watches this attempt (the operator's whims): a
        substream of its own, so watching never shifts the attempt's draws."""
        if self._watch_rng is None:
            self._watch_rng = self.world.substream("watch", *self.stream_key)
        return self._watch_rng

    # -- read-only views -------------------------------------------------
    @property
    def agent(self) -> str:
        return self.spec.agent

    @property
    def by(self) -> str:
        """Who makes the attempt: ``"system"`` or the operator's name."""
        return SYSTEM if self.operator is None else self.operator.name

    @property
    def elapsed(self) -> float:
        """Simulated seconds since the run started."""
        return self.world.now - self.t_start

    def __repr__(self) -> str:
        return (
            f"<{type(self).__name__} #{self.run_id} {self.skill} {self.params} "
            f"by={self.by} {self.status} {self.phase}>"
        )

    # -- protocol owned by the base class -------------------------------
    def _begin(self) -> None:
        self.status = "running"
        verdict = self.on_start()
        if verdict is not None:
            self._finish(verdict)

    def sleep_until(self, deadline: float) -> None:
        """Nothing to do before ``elapsed + TIME_EPS >= deadline`` (the controllers'
        test of a deadline), unless the physics steps first."""
        self.wake_tick = self.world.first_tick(self.t_start, deadline)

    def _finish(self, verdict: Verdict) -> None:
        t_end = self.world.now
        repair_detail = self.repair_detail
        if repair_detail and t_end - self.t_start < self.repair:  # aborted while mending
            repair_detail += " (cut short)"
        self.outcome = ActionOutcome(
            result=verdict.result,
            duration=round(t_end - self.t_start, CLOCK_DIGITS),
            t_start=self.t_start,
            t_end=t_end,
            detail=verdict.detail,
            by=self.by,
            repair=round(min(self.repair, t_end - self.t_start), CLOCK_DIGITS),
            repair_detail=repair_detail,
            noop=verdict.noop,
        )
        self.status, self.done = "done", True
        self.needs_physics = False
        self.world._on_finished(self)

    def abort(self) -> ActionOutcome:
        """End the run now: the world is left as it is, the outcome is 'aborted'."""
        if self.status == "done":
            assert self.outcome is not None
            return self.outcome
        self.on_abort()
        self._finish(Verdict("failure", "aborted"))
        assert self.outcome is not None
        return self.outcome

    # -- what subclasses implement ---------------------------------------
    def on_start(self) -> Verdict | None:
        """Set up; may finish at once by returning a Verdict."""
        return None

    def on_step(self, dt: float) -> Verdict | None:  # pragma: no cover - abstract
        raise NotImplementedError

    def on_abort(self) -> None:
        """Stop moving; leave the world consistent."""

    def on_physics_step(self, dt: float) -> None:
        """Called after every physics step while the run is a world monitor."""
