"""What a running tree shares: the world, the model store, the policy, the
one operator and the event stream.

`Runtime` is also where the tree's tasks say whether a tick is needed: the
run loop steps the world and ticks the tree only when some task has
something to react to (an attempt ended, the operator became free, a
take-back deadline passed, the operator wants control). An idle tree is
never ticked, so the physics, not the tree, sets a run's cost.
"""

from __future__ import annotations

import math
import zlib
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import py_trees
from py_trees.common import Status

from arbitration.context import ParamValue
from arbitration.handoff import FREE, SwitchCosts
from arbitration.human import HumanHistory, HumanTrial
from arbitration.performer import Performer
from arbitration.policies import GroundTruth, Policy, Situation
from arbitration.records import TrialRecord
from arbitration.store import ModelStore
from arbitration.system import Attempt, SystemModel
from trees.events import EventStream
from trees.plan import TaskPlan
from world import TIME_EPS
from world.interface import OperatorLike, RunLike, WorldLike

if TYPE_CHECKING:
    from trees.compiler import StatusTracker


class Watched(Protocol):
    node_id: str

    def needs_tick(self) -> bool: ...


# (skill, sorted params items, the trial's failures or the operator's practice)
TruthKey = tuple[str, tuple[tuple[str, Any], ...], int]


@dataclass
class Runtime:
    world: WorldLike[Any]  # it is handed `operator` and nothing else
    store: ModelStore
    policy: Policy
    operator: OperatorLike
    events: EventStream
    run_id: str
    priors: dict[str, float] = field(default_factory=dict)  # skill -> operator prior
    max_attempts: int = 20
    takeovers: bool = True  # may the operator take control on their own?
    _owner: str | None = None  # node id of the task the operator works on
    _queue: deque[str] = field(default_factory=deque)  # node ids waiting for the operator
    _watched: dict[str, Watched] = field(default_factory=dict)
    _wake: bool = True
    truth_trials: int = 4  # simulated trials per ground truth (oracle only)
    _truths: dict[TruthKey, SystemModel | None] = field(default_factory=dict)
    _human_truths: dict[TruthKey, float] = field(default_factory=dict)
    switch: SwitchCosts = FREE  # what a change of an agent's performer costs
    _last: dict[str, Performer] = field(default_factory=dict)  # agent -> its last performer

    @property
    def now(self) -> float:
        return self.world.now

    def reached(self, t: float) -> bool:
        """Has the simulated clock reached `t` (within the world's slack)?"""
        return self.world.now + TIME_EPS >= t

    # -- attempts and what changing performer costs ------------------------
    def last_performer(self, agent: str) -> Performer:
        """Who made `agent`'s last attempt in this mission (the system, as
        the robot is autonomous until someone takes over, if none)."""
        return self._last.get(agent, Performer.SYSTEM)

    def switch_wait(self, agent: str, performer: Performer) -> float:
        """The wait `performer`'s next attempt at `agent` begins with: the
        operator's switch-in or the robot's re-engage, if the agent's last
        attempt was the other's; nothing if it was `performer`'s."""
        return self.switch.wait(performer, self.last_performer(agent))

    def start_attempt(self, task: TaskPlan, performer: Performer) -> RunLike:
        """Start `performer`'s attempt at `task` in the world (the hand-off
        wait, if any, paid before); the agent's last performer is now it."""
        operator = self.operator if performer is Performer.OPERATOR else None
        run = self.world.start(task.skill, dict(task.params), operator=operator)
        self._last[task.agent] = performer
        return run

    # -- the one operator ------------------------------------------------
    def operator_free_for(self, node_id: str) -> bool:
        """Whether `node_id` may have the operator now (first come, first
        served among the tasks that asked)."""
        if self._owner is not None:
            return self._owner == node_id
        return not self._queue or self._queue[0] == node_id

    def claim_operator(self, node_id: str) -> bool:
        """Take the operator if free for `node_id`, else join the queue.
        Returns True when granted."""
        if self.operator_free_for(node_id):
            if self._queue and self._queue[0] == node_id:
                self._queue.popleft()
            self._owner = node_id
            return True
        if node_id not in self._queue:
            self._queue.append(node_id)
        return False

    def queue_position(self, node_id: str) -> int:
        return list(self._queue).index(node_id) if node_id in self._queue else -1

    @property
    def operator_owner(self) -> str | None:
        return self._owner

    def release_operator(self, node_id: str) -> None:
        if self._owner == node_id:
            self._owner = None
            self._wake = True  # someone in the queue can go on
        if node_id in self._queue:
            self._queue.remove(node_id)

    # -- ticking only when needed ----------------------------------------
    def watch(self, task: Watched) -> None:
        self._watched[task.node_id] = task

    def unwatch(self, task: Watched) -> None:
        self._watched.pop(task.node_id, None)

    def wake(self) -> None:
        self._wake = True

    def needs_tick(self) -> bool:
        if self._wake:
            self._wake = False
            return True
        for task in self._watched.values():  # noqa: SIM110 (the hot path: no generator)
            if task.needs_tick():
                return True
        return False

    # -- model inputs ----------------------------------------------------
    def system_model(
        self, agent: str, skill: str, context: Mapping[str, ParamValue] | None = None
    ) -> SystemModel | None:
        """The system model of (agent, skill), of one task context of it if
        given (the store's, borrowing from the skill's where the context
        has few attempts). The store keeps it in memory until a trial of it
        is recorded or another process writes."""
        return self.store.system_model(agent, skill, context)

    def record_trials(self, trials: list[TrialRecord]) -> None:
        self.store.record_trials(trials)

    def ground_truth(self, skill: str, params: dict[str, Any]) -> GroundTruth:
        """For the oracle: the operator's true expected time for their next
        trial of (skill, params) and the system model of the world's true
        statistics for it, both simulated on copies of the world as it is
        now (the open trial's estimation bias and failures included), cached
        while that state lasts: per failure count of the trial, and per
        operator practice (the live world and its generators are untouched)."""
        failures = self.world.failures_in_trial(skill, params)
        key: TruthKey = (skill, tuple(sorted(params.items())), failures)
        if key not in self._truths:
            seed = zlib.crc32(repr((self.world.seed, key)).encode())
            try:
                stats = self.world.true_system_stats(
                    skill, params, trials=self.truth_trials, seed=seed
                )
            except ValueError:  # a skill the system cannot do
                self._truths[key] = None
            else:
                attempts = [
                    Attempt.from_outcome(r.failures_before, r.result, r.duration)
                    for r in stats.attempts
                ]
                self._truths[key] = SystemModel.from_attempts(attempts) if attempts else None
        practice = self.operator.trials_done(skill)
        human_key = (skill, tuple(sorted(params.items())), practice)
        if human_key not in self._human_truths:
            seed = zlib.crc32(repr((self.world.seed, human_key)).encode())
            self._human_truths[human_key] = self.world.true_operator_trial_time(
                skill, params, self.operator, trials=self.truth_trials, seed=seed
            )
        return GroundTruth(self._human_truths[human_key], self._truths[key])

    def situation(
        self,
        task: TaskPlan,
        failures: int,
        with_truth: bool = True,
        live_trials: Sequence[HumanTrial] = (),
    ) -> Situation:
        """What a decision about `task` knows after the system's `failures`
        in this trial (the truth only for a policy that needs it); the
        system model is that of the task's context (`TaskPlan.context`).
        `live_trials` are the operator's trials of this task that have ended
        but are not in the store yet (it gets a task's records at its end)."""
        agent, skill = task.agent, task.skill
        truth = None
        if with_truth and self.policy.needs_truth:
            truth = self.ground_truth(skill, dict(task.params))
        human = self.human_history(agent, skill)
        if live_trials:
            human = human.appended(live_trials)
        return Situation(
            failures=failures,
            system=self.system_model(agent, skill, task.context),
            human=human,
            prior=self.prior(agent, skill),
            truth=truth,
            switch=self.switch,
            last=self.last_performer(agent),
        )

    def human_history(self, agent: str, skill: str) -> HumanHistory:
        return self.store.human_history(self.operator.name, agent, skill)

    def prior(self, agent: str, skill: str) -> float | None:
        if skill in self.priors:
            return self.priors[skill]
        return self.store.first_trial_mean(agent, skill, excluding=self.operator.name)


class Stalled(RuntimeError):
    """The tree is still running but nothing can change any more."""


class TreeRunner:
    """Ticks a root until it finishes, stepping the world in between and
    ticking only when some task needs it. A subclass may override `tick`
    (a benchmark times it) or `step`."""

    def tick(self, root: py_trees.behaviour.Behaviour) -> None:
        root.tick_once()

    def step(self, world: WorldLike[Any]) -> None:
        world.step()

    def run(
        self,
        root: py_trees.behaviour.Behaviour,
        runtime: Runtime,
        tracker: StatusTracker,
        max_sim_time: float = math.inf,
        on_step: Callable[[], None] | None = None,
    ) -> None:
        """`tracker.emit_changes()` follows each tick; `on_step()` (if
        given) follows each world step."""
        runtime.wake()
        world, needs_tick, tick, step = runtime.world, runtime.needs_tick, self.tick, self.step
        running = Status.RUNNING
        while True:  # thousands of rounds a mission: names bound once
            if needs_tick():
                tick(root)
                tracker.emit_changes()
            if root.status is not running:
                return
            if world.now >= max_sim_time:
                raise Stalled(f"the mission ran past {max_sim_time:.0f} simulated seconds")
            step(world)
            if on_step is not None:
                on_step()
