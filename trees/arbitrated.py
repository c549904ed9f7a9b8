"""The task behaviour and the arbitration decorator around every task.

`AutonomousTask` runs one autonomous attempt of its skill in the world per
activation (py_trees' lifecycle: `initialise` starts it, `update` reports
it, `terminate` aborts it if it is cut short).

`Arbitrated` owns a trial of its task, from the first attempt to completion.
At each decision point of MODEL.md it asks the policy whether the system or
the operator should make the next attempt; for the system it ticks the
child, for the operator it runs a teleoperated attempt through the world
itself and does not tick the child. It handles all three kinds of change:
pre-scripted (a fixed mode), system-initiated (the policy's choice, and
taking control back after c*N), and human-initiated (the operator takes
over an autonomous attempt). Every decision and attempt is an event; at the
end of the trial its attempts go to the model store in one transaction.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import py_trees
from py_trees.common import Status

from arbitration.cost import Decision, DecisionKind
from arbitration.performer import Performer
from arbitration.policies import Situation, unarbitrated
from arbitration.records import AttemptRecord, TrialRecord
from trees.events import (
    AttemptEvent,
    DecisionEvent,
    GiveUpEvent,
    GrantedEvent,
    QueuedEvent,
    TaskRef,
)
from trees.node_ids import Identified
from trees.plan import TaskPlan
from trees.runtime import Runtime
from world.interface import OutcomeLike, RunLike

SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR


def _ended(run: RunLike | None) -> OutcomeLike:
    """How `run` ended; asked only of a run that is done."""
    assert run is not None and run.outcome is not None, "the attempt has not ended"
    return run.outcome


class AutonomousTask(Identified, py_trees.behaviour.Behaviour):
    """One autonomous attempt of a task per activation."""

    runtime: Runtime  # given by setup(runtime=...), as py_trees hands dependencies

    def __init__(self, plan: TaskPlan):
        arguments = " ".join(f"{k}={v}" for k, v in plan.params.items())
        super().__init__(name=f"{plan.skill} {arguments}".strip())
        self.node_id = plan.id + "/auto"
        self.plan = plan
        self.run: RunLike | None = None  # the attempt of this activation

    def setup(self, **kwargs: Any) -> None:
        self.runtime = kwargs["runtime"]

    def initialise(self) -> None:
        self.run = self.runtime.world.start(self.plan.skill, dict(self.plan.params))

    def update(self) -> Status:
        assert self.run is not None, "initialise starts the attempt"
        if not self.run.done:
            return Status.RUNNING
        return Status.SUCCESS if _ended(self.run).success else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.run is not None and not self.run.done:
            self.run.abort()


class Arbitrated(Identified, py_trees.decorators.Decorator):
    """Decides, for each attempt of its task, who makes it."""

    runtime: Runtime  # given by setup(runtime=...)

    def __init__(self, plan: TaskPlan):
        self._autonomous = AutonomousTask(plan)
        super().__init__(name=plan.name, child=self._autonomous)
        self.node_id = plan.id
        self.plan = plan
        self.task = TaskRef(plan.id, plan.agent, plan.skill)
        self.fixed = Performer.from_mode(plan.mode) if plan.mode is not None else None
        self._reset()

    def _reset(self) -> None:
        self.performer: Performer | None = None
        # Attempts of this trial, by performer. Each recorded attempt but a
        # final success is a failure, so len() is that performer's F.
        self.records: dict[Performer, list[AttemptRecord]] = {SYSTEM: [], OPERATOR: []}
        self.operator_run: RunLike | None = None
        self.operator_time = 0.0  # the operator's time on this trial so far
        self.prediction: float | None = None  # N(j) of the hand-off to the operator
        self.queued_at: float | None = None  # waiting for the operator since
        self.takeover = False

    @property
    def autonomous(self) -> AutonomousTask:
        """The child (py_trees' `decorated`), as its own type: the system's attempts."""
        return self._autonomous

    # -- py_trees lifecycle ------------------------------------------------
    def setup(self, **kwargs: Any) -> None:
        self.runtime = kwargs["runtime"]

    def initialise(self) -> None:
        self._reset()
        self.runtime.world.new_trial(self.plan.skill, dict(self.plan.params))
        self.runtime.watch(self)
        if self.fixed is not None:
            self._hand_to(self._unarbitrated(DecisionKind.SCRIPT, self.fixed, "pre-scripted mode"))
        else:
            self._decide()

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status != Status.RUNNING:
            self.initialise()
        while True:
            if self.performer == SYSTEM:
                if self.takeover:
                    new_status = self._operator_takes_over()
                else:
                    yield from self.autonomous.tick()
                    new_status = self._after_autonomous()
            else:
                new_status = self._operator_step()
            if new_status is not None:
                break
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def update(self) -> Status:  # the work is in tick(); kept for the protocol
        return self.status

    def terminate(self, new_status: Status) -> None:
        if self.operator_run is not None and not self.operator_run.done:
            self._log_attempt(OPERATOR, self.operator_run.abort(), "aborted")
        # An interrupted trial is not saved: the store keeps whole trials only.
        self.operator_run = None
        self.runtime.release_operator(self.node_id)
        self.runtime.unwatch(self)

    # -- what the run loop asks between ticks -----------------------------
    def needs_tick(self) -> bool:
        if self.performer == SYSTEM:
            run = self.autonomous.run
            if run is None or run.done:
                return True
            runtime = self.runtime
            if (
                runtime.takeovers
                and runtime.operator_free_for(self.node_id)
                and runtime.operator.wants_control(run, runtime.world)
            ):
                self.takeover = True
                return True
            return False
        if self.operator_run is None:
            return self.runtime.operator_free_for(self.node_id)
        return self.operator_run.done or self._past_take_back()

    # -- the system's attempts --------------------------------------------
    def _after_autonomous(self) -> Status | None:
        child = self.autonomous
        if child.status == Status.RUNNING:
            return Status.RUNNING
        outcome = _ended(child.run)
        self._record(SYSTEM, outcome)
        if outcome.success:
            return self._complete(SYSTEM)
        return self._after_failure()

    def _operator_takes_over(self) -> Status | None:
        self.takeover = False
        run = self.autonomous.run
        self.autonomous.stop(Status.INVALID)  # aborts the autonomous attempt
        self._log_attempt(SYSTEM, _ended(run), "aborted")
        self._hand_to(
            self._unarbitrated(DecisionKind.TAKEOVER, OPERATOR, "the operator took control")
        )
        return None

    # -- the operator's attempts ------------------------------------------
    def _operator_step(self) -> Status | None:
        runtime = self.runtime
        if self.operator_run is None:
            if not runtime.claim_operator(self.node_id):
                if self.queued_at is None:  # one operator: wait in line
                    self.queued_at = runtime.now
                    runtime.events.emit(
                        QueuedEvent(
                            runtime.now,
                            self.task,
                            runtime.operator_owner,
                            runtime.queue_position(self.node_id),
                        )
                    )
                return Status.RUNNING
            if self.queued_at is not None:
                runtime.events.emit(
                    GrantedEvent(runtime.now, self.task, runtime.now - self.queued_at)
                )
                self.queued_at = None
            self.operator_run = runtime.world.start(
                self.plan.skill, dict(self.plan.params), operator=runtime.operator
            )
            if self.operator_run.done:  # an attempt that ends at once
                return None
            return Status.RUNNING
        run = self.operator_run
        if not run.done:
            if not self._past_take_back():
                return Status.RUNNING
            outcome = run.abort()
            self.operator_run = None
            self.operator_time += outcome.duration
            self._record(OPERATOR, outcome, aborted=True)
            runtime.release_operator(self.node_id)
            reason = f"take-back: operator over c*N = {self._deadline():.1f} s"
            self._hand_to(self._unarbitrated(DecisionKind.TAKE_BACK, SYSTEM, reason))
            return None
        self.operator_run = None
        outcome = _ended(run)
        self.operator_time += outcome.duration
        self._record(OPERATOR, outcome)
        if outcome.success:
            runtime.release_operator(self.node_id)
            return self._complete(OPERATOR)
        if self._attempts() >= runtime.max_attempts:
            return self._give_up()
        return None  # the operator tries again

    def _deadline(self) -> float:
        c = self.runtime.policy.take_back
        if math.isinf(c) or self.prediction is None:
            return math.inf
        return c * self.prediction

    def _past_take_back(self) -> bool:
        if self.operator_run is None or self.operator_run.done:
            return False
        return self.operator_time + self.operator_run.elapsed > self._deadline()

    # -- decisions ----------------------------------------------------------
    def _situation(self, with_truth: bool = True) -> Situation:
        return self.runtime.situation(self.plan, len(self.records[SYSTEM]), with_truth)

    def _unarbitrated(self, kind: DecisionKind, choice: Performer, reason: str) -> Decision:
        return unarbitrated(
            kind,
            choice,
            policy=self.runtime.policy.name,
            failures=len(self.records[SYSTEM]),
            reason=reason,
            situation=self._situation(with_truth=False) if choice is OPERATOR else None,
        )

    def _decide(self) -> None:
        self._hand_to(self.runtime.policy.decide(self._situation()))

    def _hand_to(self, decision: Decision) -> None:
        """Log `decision` and give the next attempt to its choice; a hand-off
        to the operator keeps the decision's N(j) for the trial."""
        self.runtime.events.emit(DecisionEvent(self.runtime.now, self.task, decision))
        self.performer = decision.choice
        if decision.choice is OPERATOR:
            self.prediction = decision.prediction

    def _after_failure(self) -> Status | None:
        if self._attempts() >= self.runtime.max_attempts:
            return self._give_up()
        if self.fixed is None:
            self._decide()
        return None

    def _attempts(self) -> int:
        return len(self.records[SYSTEM]) + len(self.records[OPERATOR])

    def _give_up(self) -> Status:
        self.runtime.events.emit(GiveUpEvent(self.runtime.now, self.task, self._attempts()))
        self._save(completed_by=None)
        return Status.FAILURE

    def _complete(self, performer: Performer) -> Status:
        self._save(completed_by=performer)
        return Status.SUCCESS

    # -- records -----------------------------------------------------------
    def _record(self, performer: Performer, outcome: OutcomeLike, aborted: bool = False) -> None:
        """Log an attempt and keep it for the store. A take-back counts as
        the operator's failure (Eq 8: taking too long is how it shows)."""
        self._log_attempt(performer, outcome, "aborted" if aborted else outcome.result)
        self.records[performer].append(
            AttemptRecord(
                failures_before=len(self.records[performer]),
                outcome="failure" if aborted else outcome.result,
                duration=outcome.duration,
                t_start=outcome.t_start,
            )
        )

    def _save(self, completed_by: Performer | None) -> None:
        trials: list[TrialRecord] = []
        for performer, attempts in self.records.items():
            if not attempts:
                continue
            by_operator = performer is OPERATOR
            trials.append(
                TrialRecord(
                    run_id=self.runtime.run_id,
                    agent=self.plan.agent,
                    skill=self.plan.skill,
                    operator=self.runtime.operator.name if by_operator else None,
                    attempts=tuple(attempts),
                    completed=completed_by == performer,
                    prediction=self.prediction if by_operator else None,
                    node=self.node_id,
                )
            )
        if trials:
            self.runtime.record_trials(trials)

    def _log_attempt(self, performer: Performer, outcome: OutcomeLike, result: str) -> None:
        self.runtime.events.emit(
            AttemptEvent(
                t_start=outcome.t_start,
                t_end=outcome.t_end,
                task=self.task,
                performer=performer,
                operator=self.runtime.operator.name if performer is OPERATOR else None,
                failures_before=len(self.records[performer]),
                outcome=result,
                detail=outcome.detail,
            )
        )
