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
from enum import StrEnum

import py_trees
from py_trees.common import Status

from arbitration.cost import AUTONOMOUS, OPERATOR
from arbitration.learning import predict
from arbitration.policies import Situation
from arbitration.records import AttemptRecord, TrialRecord
from trees.plan import PlanNode
from trees.runtime import Runtime

SYSTEM = "system"


class Initiator(StrEnum):
    SCRIPT = "script"
    SYSTEM = "system"
    OPERATOR = "operator"


class AutonomousTask(py_trees.behaviour.Behaviour):
    """One autonomous attempt of a task per activation."""

    def __init__(self, plan: PlanNode, runtime: Runtime):
        arguments = " ".join(f"{k}={v}" for k, v in plan.params.items())
        super().__init__(name=f"{plan.skill} {arguments}".strip())
        self.node_id = plan.id + "/auto"
        self.plan = plan
        self.runtime = runtime
        self.run = None

    def initialise(self) -> None:
        self.run = self.runtime.world.start(self.plan.skill, dict(self.plan.params))

    def update(self) -> Status:
        if not self.run.done:
            return Status.RUNNING
        return Status.SUCCESS if self.run.outcome.success else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.run is not None and not self.run.done:
            self.run.abort()


class Arbitrated(py_trees.decorators.Decorator):
    """Decides, for each attempt of its task, who makes it."""

    def __init__(self, plan: PlanNode, runtime: Runtime):
        super().__init__(name=plan.name, child=AutonomousTask(plan, runtime))
        self.node_id = plan.id
        self.plan = plan
        self.runtime = runtime
        self._reset()

    def _reset(self) -> None:
        self.performer: str | None = None
        # Attempts of this trial, by performer. Each recorded attempt but a
        # final success is a failure, so len() is that performer's F.
        self.records: dict[str, list[AttemptRecord]] = {SYSTEM: [], OPERATOR: []}
        self.operator_run = None
        self.operator_time = 0.0  # the operator's time on this trial so far
        self.prediction: float | None = None  # N(j) before the operator's trial
        self.requested_at: float | None = None
        self.queued_at: float | None = None  # waiting for the operator since
        self.takeover = False

    # -- py_trees lifecycle ------------------------------------------------
    def initialise(self) -> None:
        self._reset()
        new_trial = getattr(self.runtime.world, "new_trial", None)
        if new_trial is not None:
            new_trial(self.plan.skill, dict(self.plan.params))
        self.runtime.watch(self)
        if self.plan.mode is not None:
            self._log_decision(self.plan.mode, Initiator.SCRIPT, None, "pre-scripted mode")
            self.performer = SYSTEM if self.plan.mode == AUTONOMOUS else OPERATOR
        else:
            self._decide(Initiator.SYSTEM)

    def tick(self):
        if self.status != Status.RUNNING:
            self.initialise()
        while True:
            if self.performer == SYSTEM:
                if self.takeover:
                    new_status = self._operator_takes_over()
                else:
                    yield from self.decorated.tick()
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
            self.operator_run.abort()
            self._log_attempt(OPERATOR, self.operator_run.outcome, "aborted")
        # An interrupted trial is not saved: the store keeps whole trials only.
        self.operator_run = None
        self.runtime.release_operator(self.node_id)
        self.runtime.unwatch(self)

    # -- what the run loop asks between ticks -----------------------------
    def needs_tick(self) -> bool:
        if self.performer == SYSTEM:
            run = self.decorated.run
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
        child = self.decorated
        if child.status == Status.RUNNING:
            return Status.RUNNING
        outcome = child.run.outcome
        self._record(SYSTEM, outcome)
        if outcome.success:
            return self._complete(SYSTEM)
        return self._after_failure()

    def _operator_takes_over(self) -> Status | None:
        self.takeover = False
        run = self.decorated.run
        self.decorated.stop(Status.INVALID)  # aborts the autonomous attempt
        self._log_attempt(SYSTEM, run.outcome, "aborted")
        self._log_decision(OPERATOR, Initiator.OPERATOR, None, "the operator took control")
        self.performer = OPERATOR
        return None

    # -- the operator's attempts ------------------------------------------
    def _operator_step(self) -> Status | None:
        runtime = self.runtime
        if self.operator_run is None:
            if self.requested_at is None:
                self.requested_at = runtime.now
                self.prediction = self._prediction()
            if not runtime.claim_operator(self.node_id):
                if self.queued_at is None:  # one operator: wait in line
                    self.queued_at = runtime.now
                    self._emit(
                        "queued",
                        t=runtime.now,
                        waiting_for=runtime.operator_owner,
                        queue_position=runtime.queue_position(self.node_id),
                    )
                return Status.RUNNING
            if self.queued_at is not None:
                self._emit("granted", t=runtime.now, waited=runtime.now - self.queued_at)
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
            run.abort()
            self.operator_run = None
            self.operator_time += run.outcome.duration
            self._record(OPERATOR, run.outcome, aborted=True)
            runtime.release_operator(self.node_id)
            self.requested_at = None
            self._log_decision(
                AUTONOMOUS,
                Initiator.SYSTEM,
                None,
                f"take-back: operator over c*N = {self._deadline():.1f} s",
            )
            self.performer = SYSTEM
            return None
        self.operator_run = None
        self.operator_time += run.outcome.duration
        self._record(OPERATOR, run.outcome)
        if run.outcome.success:
            runtime.release_operator(self.node_id)
            return self._complete(OPERATOR)
        if self._attempts() >= runtime.max_attempts:
            return self._give_up()
        return None  # the operator tries again

    def _deadline(self) -> float:
        c = self.runtime.take_back
        if math.isinf(c) or self.prediction is None:
            return math.inf
        return c * self.prediction

    def _past_take_back(self) -> bool:
        if self.operator_run is None or self.operator_run.done:
            return False
        return self.operator_time + self.operator_run.elapsed > self._deadline()

    # -- decisions ----------------------------------------------------------
    def _situation(self) -> Situation:
        agent, skill = self.plan.agent, self.plan.skill
        truth = None
        if getattr(self.runtime.policy, "needs_truth", False):
            truth = self.runtime.ground_truth(skill, dict(self.plan.params))
        return Situation(
            failures=len(self.records[SYSTEM]),
            system=self.runtime.system_model(agent, skill),
            human=self.runtime.human_history(agent, skill),
            prior=self.runtime.prior(agent, skill),
            truth=truth,
        )

    def _prediction(self) -> float | None:
        situation = self._situation()
        return predict(situation.human.times, situation.prior).value

    def _decide(self, initiator: Initiator) -> None:
        decision = self.runtime.policy.decide(self._situation())
        self._log_decision(decision.choice, initiator, decision, decision.reason)
        self.performer = SYSTEM if decision.choice == AUTONOMOUS else OPERATOR

    def _after_failure(self) -> Status | None:
        if self._attempts() >= self.runtime.max_attempts:
            return self._give_up()
        if self.plan.mode is None:
            self._decide(Initiator.SYSTEM)
        return None

    def _attempts(self) -> int:
        return len(self.records[SYSTEM]) + len(self.records[OPERATOR])

    def _give_up(self) -> Status:
        self._emit("give_up", t=self.runtime.now, attempts=self._attempts())
        self._save(completed_by=None)
        return Status.FAILURE

    def _complete(self, performer: str) -> Status:
        self._save(completed_by=performer)
        return Status.SUCCESS

    # -- records -----------------------------------------------------------
    def _record(self, performer: str, outcome, aborted: bool = False) -> None:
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

    def _save(self, completed_by: str | None) -> None:
        trials = []
        for performer, attempts in self.records.items():
            if not attempts:
                continue
            operator = None if performer == SYSTEM else self.runtime.operator.name
            trials.append(
                TrialRecord(
                    run_id=self.runtime.run_id,
                    agent=self.plan.agent,
                    skill=self.plan.skill,
                    operator=operator,
                    attempts=tuple(attempts),
                    completed=completed_by == performer,
                    prediction=self.prediction if operator else None,
                    node=self.node_id,
                )
            )
        if trials:
            self.runtime.record_trials(trials)

    def _emit(self, event: str, **fields: object) -> None:
        """An event about this task: its times first, then which task."""
        times = {k: fields.pop(k) for k in ("t", "t_start", "t_end") if k in fields}
        self.runtime.events.emit(
            event,
            **times,
            node=self.node_id,
            agent=self.plan.agent,
            skill=self.plan.skill,
            **fields,
        )

    def _log_attempt(self, performer: str, outcome, result: str) -> None:
        self._emit(
            "attempt",
            t_start=outcome.t_start,
            t_end=outcome.t_end,
            by=SYSTEM if performer == SYSTEM else self.runtime.operator.name,
            failures_before=len(self.records[performer]),
            outcome=result,
            detail=outcome.detail,
        )

    def _log_decision(self, choice: str, initiator: Initiator, decision, reason: str) -> None:
        fields = (
            decision.fields()
            if decision is not None
            else {
                "policy": self.runtime.policy.name,
                "failures": len(self.records[SYSTEM]),
                "trials": None,
                "e_t_r": None,
                "handoff_at": None,
                "e_t_h": None,
                "predictor": None,
                "cost": None,
                "benefit": None,
            }
        )
        fields.update(choice=choice, initiator=initiator.value, reason=reason)
        self._emit("decision", t=self.runtime.now, **fields)
