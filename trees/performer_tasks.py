"""The task behaviours of each performer, the children of the arbitration
decorator (`trees.arbitrated.Arbitrated`) that make the attempts.

`AutonomousTask` runs one autonomous attempt of its skill in the world per
activation (py_trees' lifecycle: `initialise` starts it, `update` reports
it, `terminate` aborts it if it is cut short).

`OperatorTask` is the operator's side: one attempt by the operator per
activation, through the operator interface (`world.interface.OperatorLike`,
a simulated operator or a person at the console): it waits for the one
operator (first come, first served), offers them the task, waits out their
switch-in and starts their attempt. A declined offer ends the activation
with nothing started. It is not in the decorator's `children`, which are
the tree as `show` draws it and the log's header lists it (a task and its
`/auto` child); its status changes are not logged.
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from arbitration.performer import Performer
from trees.events import GrantedEvent, QueuedEvent, TaskRef
from trees.node_ids import Identified
from trees.plan import TaskPlan
from trees.runtime import Runtime
from world.interface import DECLINE, OutcomeLike, RunLike, TaskOffer

SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR


def _ended(run: RunLike | None) -> OutcomeLike:
    """How `run` ended; asked only of a run that is done."""
    assert run is not None and run.outcome is not None, "the attempt has not ended"
    return run.outcome


class AutonomousTask(Identified, py_trees.behaviour.Behaviour):
    """One autonomous attempt of a task per activation. If the operator made
    the agent's last attempt, the robot first re-engages (the runtime's
    `switch_wait`): the attempt starts when that time has passed."""

    runtime: Runtime  # given by setup(runtime=...), as py_trees hands dependencies

    def __init__(self, plan: TaskPlan):
        arguments = " ".join(f"{k}={v}" for k, v in plan.params.items())
        super().__init__(name=f"{plan.skill} {arguments}".strip())
        self.node_id = plan.id + "/auto"
        self.plan = plan
        self.run: RunLike | None = None  # the attempt of this activation, once started
        self.switch_began = 0.0  # when this activation began: its attempt's re-engage
        self._starts_at = 0.0

    def setup(self, **kwargs: Any) -> None:
        self.runtime = kwargs["runtime"]

    def initialise(self) -> None:
        runtime = self.runtime
        self.run = None
        self.switch_began = runtime.now
        self._starts_at = runtime.now + runtime.switch_wait(self.plan.agent, SYSTEM)

    def due(self) -> bool:
        """Is the re-engage over, so that the attempt can start?"""
        return self.runtime.reached(self._starts_at)

    def update(self) -> Status:
        if self.run is None:
            if not self.due():
                return Status.RUNNING
            self.run = self.runtime.start_attempt(self.plan, SYSTEM)
        if not self.run.done:
            return Status.RUNNING
        return Status.SUCCESS if _ended(self.run).success else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.run is not None and not self.run.done:
            self.run.abort()


class OperatorTask(Identified, py_trees.behaviour.Behaviour):
    """One attempt by the operator per activation: the operator claimed
    (queueing behind another task that has them), the task offered and
    accepted, the switch-in waited out (`Runtime.switch_wait`), then the
    attempt through the operator interface. FAILURE with `declined` set:
    the operator declined the offer, and nothing was started."""

    runtime: Runtime  # given by setup(runtime=...)

    def __init__(self, plan: TaskPlan, task: TaskRef, may_decline: bool):
        super().__init__(name=f"operator: {plan.name}")
        self.node_id = plan.id + "/operator"
        self.plan = plan
        self.task = task
        self.may_decline = may_decline
        self.reason = ""  # why the task is the operator's (the decision's reason)
        self.asked = False  # the next offer is of a task the operator took over
        self.run: RunLike | None = None  # the attempt of this activation, once started
        self.declined = False
        self.decline_reason: str | None = None  # the operator's own why, if they gave one
        self.queued_at: float | None = None  # waiting for the operator since
        self.offered = False
        # the operator's switch-in: when it began and when the attempt starts
        self.switch_began = 0.0
        self.starts_at: float | None = None

    def setup(self, **kwargs: Any) -> None:
        self.runtime = kwargs["runtime"]

    def initialise(self) -> None:
        self.run = None
        self.declined = self.offered = False
        self.decline_reason = None
        self.queued_at = self.starts_at = None

    def waiting(self) -> bool:
        """Does the activation wait for something other than a tick (the
        operator's reply, or the end of their switch-in)?"""
        return self.run is None and (self.offered or self.starts_at is not None)

    def ready(self) -> bool:
        """Has what the activation waits for come (`waiting`)?"""
        if self.starts_at is not None:
            return self.runtime.reached(self.starts_at)
        return self.runtime.operator.reply(self.plan.id) is not None

    def update(self) -> Status:
        runtime = self.runtime
        if self.run is None:
            if not self._claimed():
                return Status.RUNNING
            if self.starts_at is None:
                if not self.offered:
                    self.offered = True
                    runtime.operator.offer(
                        TaskOffer(
                            self.plan.id,
                            self.plan.agent,
                            self.plan.skill,
                            self.plan.params,
                            self.reason,
                            self.may_decline,
                            self.asked,
                        )
                    )
                    self.asked = False
                reply = runtime.operator.reply(self.plan.id)
                if reply is None:
                    return Status.RUNNING
                self.offered = False
                if reply == DECLINE and self.may_decline:
                    self.declined = True
                    # an operator may say why (a person's console that went away,
                    # or their time to answer ran out)
                    self.decline_reason = runtime.operator.decline_reason(self.plan.id)
                    runtime.operator.withdraw(self.plan.id)  # answered: no longer open
                    return Status.FAILURE
                # the operator is ours and takes the task: switch in
                self.switch_began = runtime.now
                self.starts_at = runtime.now + runtime.switch_wait(self.plan.agent, OPERATOR)
            if not runtime.reached(self.starts_at):
                return Status.RUNNING
            self.starts_at = None
            self.run = runtime.start_attempt(self.plan, OPERATOR)
        if not self.run.done:
            return Status.RUNNING
        return Status.SUCCESS if _ended(self.run).success else Status.FAILURE

    def _claimed(self) -> bool:
        """Is the operator this task's? If not, it waits in line (logged once)."""
        runtime = self.runtime
        node = self.plan.id
        if not runtime.claim_operator(node):
            if self.queued_at is None:  # one operator: wait in line
                self.queued_at = runtime.now
                runtime.events.emit(
                    QueuedEvent(
                        runtime.now, self.task, runtime.operator_owner, runtime.queue_position(node)
                    )
                )
            return False
        if self.queued_at is not None:
            runtime.events.emit(GrantedEvent(runtime.now, self.task, runtime.now - self.queued_at))
            self.queued_at = None
        return True

    def terminate(self, new_status: Status) -> None:
        if new_status != Status.INVALID:
            return
        if self.run is not None and not self.run.done:
            self.run.abort()
        if self.offered:
            self.runtime.operator.withdraw(self.plan.id)
            self.offered = False
        self.starts_at = None  # a switch-in cut short starts nothing
