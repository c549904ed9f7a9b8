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
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Protocol

from py_trees.common import Status

from arbitration.human import HumanHistory
from arbitration.policies import Policy
from arbitration.store import ModelStore
from trees.events import EventStream


class Watched(Protocol):
    node_id: str

    def needs_tick(self) -> bool: ...


@dataclass
class Runtime:
    world: Any  # world.World, or any object with now/start(...)
    store: ModelStore
    policy: Policy
    operator: Any  # world.SimulatedOperator: name, wants_control(run, world)
    events: EventStream
    run_id: str
    priors: dict[str, float] = field(default_factory=dict)  # skill -> operator prior
    max_attempts: int = 20
    takeovers: bool = True  # may the operator take control on their own?
    _owner: str | None = None  # node id of the task the operator works on
    _queue: deque = field(default_factory=deque)
    _watched: dict[str, Watched] = field(default_factory=dict)
    _wake: bool = True

    @property
    def now(self) -> float:
        return self.world.now

    @property
    def take_back(self) -> float:
        return getattr(self.policy, "take_back", math.inf)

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
        return any(task.needs_tick() for task in self._watched.values())

    # -- model inputs ----------------------------------------------------
    def human_history(self, agent: str, skill: str) -> HumanHistory:
        return self.store.human_history(self.operator.name, agent, skill)

    def prior(self, agent: str, skill: str) -> float | None:
        if skill in self.priors:
            return self.priors[skill]
        return self.store.first_trial_mean(agent, skill, excluding=self.operator.name)


class Stalled(RuntimeError):
    """The tree is still running but nothing can change any more."""


def run_tree(root, runtime: Runtime, tracker, max_sim_time: float = math.inf, on_step=None) -> None:
    """Tick `root` until it finishes, stepping the world in between and
    ticking only when some task needs it. `tracker.emit_changes()` follows
    each tick; `on_step()` (if given) follows each world step."""
    runtime.wake()
    while True:
        if runtime.needs_tick():
            root.tick_once()
            tracker.emit_changes()
        if root.status != Status.RUNNING:
            return
        if runtime.now >= max_sim_time:
            raise Stalled(f"the mission ran past {max_sim_time:.0f} simulated seconds")
        runtime.world.step()
        if on_step is not None:
            on_step()
