"""What the other packages use of the world: typed protocols.

The trees and the run loop drive a world, hand it an operator, and watch the
runs it starts, through the members listed here and no others. ``World``,
``SimulatedOperator``, ``ActionRun`` and ``ActionOutcome`` have them (mypy
checks it below); a test's fake world needs only these.

A world is driven by operators of its own kind (``World`` teleoperates with a
``SimulatedOperator``'s pace and placement errors), so ``WorldLike`` is generic
in the operators it accepts: ``WorldLike[SimulatedOperator]`` is ``World``;
``WorldLike[Any]`` is any world, for code that only passes on the operator it
was given.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, runtime_checkable

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from world.core import Anomaly, SystemStats


@runtime_checkable
class OutcomeLike(Protocol):
    """How an attempt ended; times are simulated seconds."""

    @property
    def result(self) -> str: ...  # "success", "failure" or "catastrophic"

    @property
    def success(self) -> bool: ...

    @property
    def duration(self) -> float: ...

    @property
    def t_start(self) -> float: ...

    @property
    def t_end(self) -> float: ...

    @property
    def detail(self) -> str: ...

    @property
    def repair(self) -> float: ...  # the first seconds, spent mending, not on the skill

    @property
    def repair_detail(self) -> str: ...

    @property
    def noop(self) -> bool: ...  # nothing was left to do: no sample of the skill


@runtime_checkable
class RunLike(Protocol):
    """One attempt the world runs. The first five members are what an operator
    watching it reads; the rest, what the trees read."""

    @property
    def skill(self) -> str: ...

    @property
    def params(self) -> Mapping[str, Any]: ...

    @property
    def run_id(self) -> int: ...

    @property
    def t_start(self) -> float: ...

    @property
    def operator(self) -> OperatorLike | None: ...  # None: the system's own attempt

    @property
    def watch_rng(self) -> np.random.Generator: ...  # draws of whoever watches it

    @property
    def repair(self) -> float: ...  # its first seconds go on mending (once started)

    @property
    def done(self) -> bool: ...

    @property
    def outcome(self) -> OutcomeLike | None: ...  # None until done

    @property
    def elapsed(self) -> float: ...  # simulated seconds since it started

    def abort(self) -> OutcomeLike:
        """End it now as a failure "aborted" (its outcome if it is done already)."""
        ...


ACCEPT, DECLINE = "accept", "decline"  # an operator's replies to an offer


@dataclass(frozen=True)
class TaskOffer:
    """A task the tree hands the operator: the task's node, agent, skill
    and params, why (the decision's reason), whether they may decline it
    (not a pre-scripted task, nor one the system cannot do), and whether
    they asked for it (they took it over)."""

    node: str
    agent: str
    skill: str
    params: Mapping[str, Any]
    reason: str
    may_decline: bool
    asked: bool = False


@runtime_checkable
class OperatorLike(Protocol):
    """The one operator, simulated or a person at the console: is offered a
    task and answers, starts their attempts (which report their time and
    outcome as any run does, and are aborted as any run is), is told how
    each ended, watches the system's runs and may take one over."""

    @property
    def name(self) -> str: ...

    def offer(self, offer: TaskOffer) -> None:
        """The tree hands the operator a task; `reply` says what they answer."""
        ...

    def reply(self, node: str) -> str | None:
        """ACCEPT or DECLINE of the offer of `node`'s task; None: not yet."""
        ...

    def withdraw(self, node: str) -> None:
        """The offer of `node`'s task is no longer open (the task was stopped)."""
        ...

    def decline_reason(self, node: str) -> str | None:
        """Why `node`'s offer was declined, where it was not the operator's
        own answer (a person's console that went away, or their time to
        answer ran out); None otherwise."""
        ...

    def start(self, world: WorldLike[Any], skill: str, params: dict[str, Any]) -> RunLike:
        """Start the operator's attempt of (skill, params) in `world`."""
        ...

    def ended(self, node: str, outcome: OutcomeLike, result: str, detail: str) -> None:
        """The operator's attempt at `node`'s task ended: `result` and
        `detail` as the log says them (``aborted`` for a take-back, with why
        it was cut short)."""
        ...

    def wants_control(self, run: RunLike, world: WorldLike[Any]) -> bool:
        """Does the operator, watching the system's ``run``, take over now?"""
        ...

    def trials_done(self, skill: str) -> int:
        """Trials of ``skill`` this operator has completed."""
        ...

    def set_trials_done(self, skill: str, n: int) -> None:
        """Restore past practice: ``n`` completed trials of ``skill``."""
        ...


OperatorT = TypeVar("OperatorT", bound=OperatorLike, contravariant=True)


@runtime_checkable
class SpaceLike(Protocol):
    @property
    def solver_mode(self) -> Enum: ...  # its name goes in the log's header


@runtime_checkable
class SceneLike(Protocol):
    @property
    def space(self) -> SpaceLike: ...


@runtime_checkable
class WorldLike(Protocol[OperatorT]):
    """A world on a simulated clock, driven in control periods."""

    @property
    def now(self) -> float: ...  # simulated seconds

    @property
    def dt(self) -> float: ...  # the control period one step advances

    @property
    def seed(self) -> int: ...

    @property
    def revision(self) -> int: ...  # grows at each change of its state but the poses

    @property
    def scene(self) -> SceneLike: ...

    def start(
        self,
        skill: str,
        params: dict[str, Any] | None = None,
        operator: OperatorT | None = None,
    ) -> RunLike:
        """Start one attempt; teleoperated when ``operator`` is given."""
        ...

    def step(self) -> None:
        """Advance one control period (the physics, the clock, every run)."""
        ...

    def new_trial(self, skill: str, params: dict[str, Any] | None = None) -> None:
        """The next attempt of (skill, params) begins a new trial."""
        ...

    def true_system_stats(
        self,
        skill: str,
        params: dict[str, Any] | None = None,
        trials: int = ...,
        seed: int = ...,
        max_attempts: int = ...,
        failures: int | None = ...,
    ) -> SystemStats:
        """Ground truth (for the oracle): autonomous trials simulated on copies."""
        ...

    def true_operator_trial_time(
        self, skill: str, params: dict[str, Any], operator: Any, trials: int = ..., seed: int = ...
    ) -> float:
        """Ground truth (for the oracle): the operator's next trial, simulated on copies."""
        ...

    def observable_anomalies(self) -> list[Anomaly]:
        """What an operator watching the scene could notice."""
        ...

    def state(self) -> dict[str, Any]:
        """The world's state now in plain values, as the log keeps it
        (``World.state``); equal values: nothing changed."""
        ...

    def scene_layout(self) -> dict[str, Any]:
        """What never changes of the scene, to draw it with ``state``."""
        ...


if TYPE_CHECKING:  # pragma: no cover
    from world.actions import ActionOutcome, ActionRun
    from world.core import World
    from world.operators import SimulatedOperator

    def _the_world_conforms(
        world: World, operator: SimulatedOperator, run: ActionRun, outcome: ActionOutcome
    ) -> None:
        """Never called: mypy checks that the real classes have the protocols."""
        _world: WorldLike[SimulatedOperator] = world
        _any_world: WorldLike[Any] = world
        _operator: OperatorLike = operator
        _run: RunLike = run
        _outcome: OutcomeLike = outcome
