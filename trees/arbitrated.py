"""The arbitration decorator around every task.

`Arbitrated` owns a trial of its task, from the first attempt to completion.
At each decision point of docs/model.md it asks the policy whether the system or
the operator should make the next attempt, and makes that performer's child
the one py_trees ticks (the decorator's `decorated`); `update` reads how the
child's activation went and, when the performer changes or tries again,
runs the chosen child at once, at the same simulated time. It handles all
three kinds of change: pre-scripted (a fixed mode), system-initiated (the
policy's choice, and taking control back after c*N), and human-initiated
(the operator takes over an autonomous attempt, or declines a task they
are offered). Every decision and attempt is an event; at the
end of the trial its attempts go to the model store in one transaction.

A change of the agent's performer costs time (`Runtime.switch_wait`): the
operator's attempt after the system's begins with their switch-in, the
system's after the operator's with the robot's re-engage; an attempt by the
agent's last performer begins at once. The attempt's log line spans the
wait (and says how long it was); its record in the store holds the attempt
alone.

The rules that keep hand-offs from spinning (docs/model.md leaves them open):

- A pre-scripted task keeps its fixed mode: no decision after a failure, no
  take-back, and no takeover unless the task allows one (`takeover: true`
  on the task or its skill: then the operator may take over an autonomous
  attempt, and keeps the task).
- A trial has at most its task's `attempts` (the mission's by default).
- Each operator stint has its own deadline, c*N(j) from the stint's start
  with the N(j) of the hand-off that began it. A dropped beam ends the
  operator's trial (docs/model.md's failed trial); the next attempt begins a new
  trial, with its own N(j) and deadline.
- After a take-back, the operator's takeovers of the task are not honoured
  for as long as the stint that was cut lasted (a cooldown): the
  system gets the time the operator had, so the trigger that handed the task
  over (a noticed stuck crane) cannot hand it straight back.
- Aborted attempts (cut short by a takeover or a take-back) count toward the
  attempt limit, and no change is made that would leave the new performer
  no attempt under it.
- At most `MAX_AUTONOMY_CHANGES` changes of performer per trial; after the
  last, the task keeps its performer to the end of the trial (or gives up at
  the attempt limit), and the policy is no longer asked.

The two children that make the attempts, `AutonomousTask` (the system's)
and `OperatorTask` (the operator's, through the operator interface), are
in trees/performer_tasks.py; their names are imported from here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import py_trees
from py_trees.common import Status

from arbitration.cost import Decision, DecisionKind
from arbitration.human import HumanTrial
from arbitration.performer import Performer
from arbitration.policies import Policy, Situation, unarbitrated
from arbitration.records import AttemptRecord, TrialRecord
from trees.events import AttemptEvent, DecisionEvent, GiveUpEvent, RepairEvent, TaskRef
from trees.node_ids import Identified
from trees.performer_tasks import OPERATOR, SYSTEM, AutonomousTask, OperatorTask, _ended
from trees.plan import TaskPlan
from trees.runtime import Runtime
from world import ACTIONS, CLOCK_DIGITS
from world.interface import OutcomeLike, RunLike

__all__ = [  # the task's behaviours, whichever room holds them: their readers import them from here
    "MAX_AUTONOMY_CHANGES",
    "OPERATOR",
    "SYSTEM",
    "Arbitrated",
    "AutonomousTask",
    "OperatorTask",
]

STOPPED_BY_TREE = "stopped by the tree above it"  # a timeout, a parallel that ended

MAX_AUTONOMY_CHANGES = 5
"""Changes of performer (a policy's hand-off, a takeover, a take-back) one
trial of a task may have. Odd, so that the stuck-crane cycle (takeover,
take-back, ...) ends with the operator, who can free the crane."""


@dataclass
class _OperatorTrial:
    """One of the operator's trials within the task: the N(j) it began with
    (its take-back deadline is c times it, unless the policy that opened it
    set its own), its attempts so far, and whether it was completed."""

    prediction: float | None
    attempts: list[AttemptRecord] = field(default_factory=list)
    completed: bool = False
    # the deciding policy's own deadline (Decision.take_back_after), else c*N
    take_back_after: float | None = None

    @property
    def time(self) -> float:
        """The operator's time on this trial, as its record will hold it."""
        return math.fsum(a.duration for a in self.attempts)


class Arbitrated(Identified, py_trees.decorators.Decorator):
    """Decides, for each attempt of its task, who makes it: its children are
    the system's side (`AutonomousTask`) and the operator's (`OperatorTask`),
    and the one it decorates is the current performer's."""

    runtime: Runtime  # given by setup(runtime=...)

    def __init__(self, plan: TaskPlan):
        self._autonomous = AutonomousTask(plan)
        super().__init__(name=plan.name, child=self._autonomous)
        self.node_id = plan.id
        self.plan = plan
        self.task = TaskRef(plan.id, plan.agent, plan.skill)
        # A fixed mode is fixed: no decision, no take-back; the operator may
        # take over a fixed autonomous task only if it says so (`takeover`).
        self.fixed = Performer.from_mode(plan.mode) if plan.mode is not None else None
        # (a skill the world does not list, as a test's fake world has, is
        # one the system can do)
        spec = ACTIONS.get(plan.skill)
        may_decline = self.fixed is None and (spec is None or spec.autonomous)
        # The operator's side: the child this decorates while the operator
        # has the task. Not in `children`, which are the tree as shown and
        # logged (the task and its `/auto` child), so it is set up here.
        self._operator = OperatorTask(plan, self.task, may_decline)
        self._operator.parent = self
        self._reset()

    def _reset(self) -> None:
        self.performer: Performer | None = None
        # The system's attempts of this trial; each but a final success is a
        # failure, so len() is F_r. Its aborted attempts are not samples of
        # its skill and only counted.
        self.system_attempts: list[AttemptRecord] = []
        self.aborted_system = 0
        # The operator's trials within this task, the last one maybe open.
        self.operator_trials: list[_OperatorTrial] = []
        self.open_trial: _OperatorTrial | None = None  # while the operator has the task
        self.takeover = False
        self.changes = 0  # changes of performer in this trial
        self.no_takeover_before = -math.inf  # the cooldown after a take-back

    @property
    def autonomous(self) -> AutonomousTask:
        """The system's child, as its own type."""
        return self._autonomous

    @property
    def operator_task(self) -> OperatorTask:
        """The operator's child."""
        return self._operator

    @property
    def operator_run(self) -> RunLike | None:
        """The operator's attempt of their activation under way (None: they
        are not at the task, or are still answering or switching in)."""
        return self._operator.run if self._operator.status == Status.RUNNING else None

    # -- py_trees lifecycle ------------------------------------------------
    def setup(self, **kwargs: Any) -> None:
        self.runtime = kwargs["runtime"]
        self.runtime.policy_for(self.plan)  # a task's own policy is prepared: fail now if not
        self._operator.setup(**kwargs)

    @property
    def policy(self) -> Policy:
        """The task's own policy or the run's (asked each time: a benchmark
        may wrap the run's after setup)."""
        return self.runtime.policy_for(self.plan)

    def initialise(self) -> None:
        self._reset()
        self.runtime.world.new_trial(self.plan.skill, dict(self.plan.params))
        self.runtime.watch(self)
        if self.fixed is not None:
            self._hand_to(self._unarbitrated(DecisionKind.SCRIPT, self.fixed, "pre-scripted mode"))
        else:
            self._decide()

    def update(self) -> Status:
        """py_trees has just ticked the performer's child: react to how it
        stands, and while the performer changes or tries again, run the
        chosen child at once (py_trees' own tick, as a parent gives it)."""
        while True:
            if self.performer == SYSTEM:
                status = self._operator_takes_over() if self.takeover else self._after_autonomous()
            else:
                status = self._after_operator()
            if status is not None:
                return status
            for _ in self.decorated.tick():
                pass

    def terminate(self, new_status: Status) -> None:
        # An attempt still under way is cut short, by either performer, and
        # logged with why: the tree above stopped the task (a timeout, a
        # parallel that ended), or the whole run is being stopped.
        why = self.runtime.stop_reason or STOPPED_BY_TREE
        run = self._operator.run
        if self._operator.status == Status.RUNNING and run is not None and not run.done:
            outcome = run.abort()
            self._log_attempt(OPERATOR, outcome, "aborted", why)
            self.runtime.operator.ended(self.node_id, outcome, "aborted", why)
        run = self.autonomous.run
        if self.autonomous.status == Status.RUNNING and run is not None and not run.done:
            self.autonomous.stop(Status.INVALID)  # aborts the autonomous attempt
            self._log_attempt(SYSTEM, _ended(run), "aborted", why)
        # An interrupted trial is not saved: the store keeps whole trials only.
        # py_trees' Decorator.stop stops the decorated child (when stopped
        # itself, or when the child still runs); the other is stopped here
        # alike, so that either child ends as it would under the decorator.
        for child in (self._operator, self._autonomous):
            if child is not self.decorated and (
                new_status == Status.INVALID or child.status == Status.RUNNING
            ):
                child.stop(Status.INVALID)
        self.runtime.release_operator(self.node_id)
        self.runtime.unwatch(self)

    # -- what the run loop asks between ticks -----------------------------
    def needs_tick(self) -> bool:
        if self.performer == SYSTEM:
            run = self.autonomous.run
            if run is None:  # no attempt yet: tick once the robot has re-engaged
                return self.autonomous.status != Status.RUNNING or self.autonomous.due()
            if run.done:
                return True
            if self._takeover_allowed() and self.runtime.operator.wants_control(
                run, self.runtime.world
            ):
                self.takeover = True
                return True
            return False
        operator = self._operator
        if operator.run is None:
            if operator.waiting():  # the operator's reply, or their switch-in
                return operator.ready()
            return self.runtime.operator_free_for(self.node_id)
        return operator.run.done or self._past_take_back()

    # -- the rules of changing performer ----------------------------------
    def _may_change(self, takeover: bool = False) -> bool:
        """May the performer change now? Never for a pre-scripted task (but
        by a `takeover` the task allows) or after MAX_AUTONOMY_CHANGES; and
        only if the change (which aborts the running attempt) leaves the
        new performer an attempt."""
        return (
            (self.fixed is None or (takeover and self.plan.takeover_allowed))
            and self.changes < MAX_AUTONOMY_CHANGES
            and self._attempts() + 1 < self.plan.attempts
        )

    def _takeover_allowed(self) -> bool:
        runtime = self.runtime
        return (
            runtime.takeovers
            and self.plan.takeover_allowed
            and runtime.now >= self.no_takeover_before
            and self._may_change(takeover=True)
            and runtime.operator_free_for(self.node_id)
        )

    def _deadline(self) -> float:
        """When the system takes control back from the open operator trial:
        the deadline its policy set, else c*N."""
        trial = self.open_trial
        if trial is None:
            return math.inf
        if trial.take_back_after is not None:
            return trial.take_back_after
        c = self.policy.take_back
        if math.isinf(c) or trial.prediction is None:
            return math.inf
        return c * trial.prediction

    def take_back_deadline(self) -> float:
        """The take-back deadline of the operator's open trial, s of their
        working time (inf: none)."""
        return self._deadline()

    def operator_time(self) -> float:
        """The operator's working time on their open trial so far (0: none open)."""
        if self.open_trial is None:
            return 0.0
        run = self._operator.run
        # the attempt's time so far, without the repair it began with (no part of the trial)
        working = 0.0 if run is None or run.done else max(0.0, run.elapsed - run.repair)
        return math.fsum([*(a.duration for a in self.open_trial.attempts), working])

    def _past_take_back(self) -> bool:
        run = self._operator.run
        if run is None or run.done or self.open_trial is None:
            return False
        deadline = self._deadline()
        if math.isinf(deadline):
            return False
        return self.operator_time() > deadline and self._may_change()

    # -- the system's attempts --------------------------------------------
    def _after_autonomous(self) -> Status | None:
        child = self.autonomous
        if child.status == Status.RUNNING:
            return Status.RUNNING
        outcome = _ended(child.run)
        self._log_attempt(SYSTEM, outcome, outcome.result)
        if not outcome.noop:  # a no-op is no sample of the skill
            self.system_attempts.append(self._attempt_record(self.system_attempts, outcome))
        if outcome.success:
            return self._complete()
        return self._after_failure()

    def _operator_takes_over(self) -> Status | None:
        self.takeover = False
        run = self.autonomous.run
        self.autonomous.stop(Status.INVALID)  # aborts the autonomous attempt
        self._log_attempt(SYSTEM, _ended(run), "aborted")
        self.aborted_system += 1
        self._hand_to(
            self._unarbitrated(DecisionKind.TAKEOVER, OPERATOR, "the operator took control")
        )
        return None

    # -- the operator's attempts ------------------------------------------
    def _after_operator(self) -> Status | None:
        child = self._operator
        if child.status == Status.RUNNING:
            if child.run is not None and self._past_take_back():
                self._take_back(child.run)
                return None
            return Status.RUNNING
        runtime = self.runtime
        if child.declined:
            self._declined(child.decline_reason)
            return None
        run = child.run
        trial = self._current_trial()
        outcome = _ended(run)
        self._log_attempt(OPERATOR, outcome, outcome.result)
        runtime.operator.ended(self.node_id, outcome, outcome.result, outcome.detail)
        if not outcome.noop:  # nor practice: the operator's record skips it
            trial.attempts.append(self._attempt_record(trial.attempts, outcome))
        if outcome.success:
            trial.completed = True
            self.open_trial = None
            runtime.release_operator(self.node_id)
            return self._complete()
        if self._attempts() >= self.plan.attempts:
            return self._give_up()
        if outcome.result == "catastrophic":
            # A failed trial (docs/model.md, Eq 9): the operator goes on with a new
            # trial of the task, with its own N(j) and deadline.
            deadline = self.open_trial.take_back_after if self.open_trial else None
            self.open_trial = None  # ended: the new trial's N(j) knows of it
            self.open_trial = _OperatorTrial(
                self._situation(with_truth=False).prediction().value, take_back_after=deadline
            )
            self.operator_trials.append(self.open_trial)
        return None  # the operator tries again

    def _declined(self, why: str | None = None) -> None:
        """The operator declined the task (`why`: their reason, if they gave
        one): the system has it, and the trial the hand-off opened ends with
        no attempt (nothing to record)."""
        if self.open_trial is not None and not self.open_trial.attempts:
            self.operator_trials.remove(self.open_trial)
        self.open_trial = None
        self.runtime.release_operator(self.node_id)
        reason = why or "the operator declined"
        self._hand_to(self._unarbitrated(DecisionKind.DECLINE, SYSTEM, reason))

    def _take_back(self, run: RunLike) -> None:
        """The operator is over c*N: abort their attempt and give the task to
        the system, which goes on with the failures it had."""
        trial = self._current_trial()
        deadline = self._deadline()
        outcome = run.abort()
        self._operator.stop(Status.INVALID)
        over = (f"c*N = {deadline:.1f} s" if trial.take_back_after is None
                else f"the policy's deadline {deadline:.1f} s")  # fmt: skip
        why = f"taken back: the operator was over {over}"
        self._log_attempt(OPERATOR, outcome, "aborted", why)
        self.runtime.operator.ended(self.node_id, outcome, "aborted", why)
        # Taking too long is how a take-back shows (Eq 8): the aborted attempt
        # is the operator's failure, and the trial ran over c*N.
        trial.attempts.append(self._attempt_record(trial.attempts, outcome, aborted=True))
        self.open_trial = None
        # The cooldown: the system gets as long as the operator had.
        self.no_takeover_before = self.runtime.now + trial.time
        self.runtime.release_operator(self.node_id)
        reason = f"take-back: operator over {over}"
        self._hand_to(self._unarbitrated(DecisionKind.TAKE_BACK, SYSTEM, reason))

    def _current_trial(self) -> _OperatorTrial:
        assert self.open_trial is not None, "a hand-off to the operator opens a trial"
        return self.open_trial

    # -- decisions ----------------------------------------------------------
    def _situation(self, with_truth: bool = True) -> Situation:
        """What a decision knows, the operator's trials already ended in this
        task included (the store gets them with the task's other records)."""
        return self.runtime.situation(
            self.plan, len(self.system_attempts), with_truth, self._ended_operator_trials()
        )

    def _unarbitrated(self, kind: DecisionKind, choice: Performer, reason: str) -> Decision:
        return unarbitrated(
            kind,
            choice,
            policy=self.policy.name,
            failures=len(self.system_attempts),
            reason=reason,
            situation=self._situation(with_truth=False) if choice is OPERATOR else None,
        )

    def _decide(self) -> None:
        self._hand_to(self.policy.decide(self._situation()))

    def _hand_to(self, decision: Decision) -> None:
        """Log `decision` and give the next attempt to its choice; a hand-off
        to the operator opens an operator trial with the decision's N(j)."""
        self.runtime.events.emit(DecisionEvent(self.runtime.now, self.task, decision))
        if self.performer is not None and decision.choice is not self.performer:
            self.changes += 1
        self.performer = decision.choice
        self.decorated = self._autonomous if decision.choice is SYSTEM else self._operator
        self._operator.reason = decision.reason
        self._operator.asked = decision.kind is DecisionKind.TAKEOVER
        if decision.choice is OPERATOR and self.open_trial is None:
            self.open_trial = _OperatorTrial(
                decision.prediction, take_back_after=decision.take_back_after
            )
            self.operator_trials.append(self.open_trial)

    def _after_failure(self) -> Status | None:
        if self._attempts() >= self.plan.attempts:
            return self._give_up()
        if self.fixed is None and self.changes < MAX_AUTONOMY_CHANGES:
            self._decide()
        return None

    def _attempts(self) -> int:
        """Attempts of this trial so far, aborted ones included."""
        operator = sum(len(t.attempts) for t in self.operator_trials)
        return len(self.system_attempts) + self.aborted_system + operator

    def _give_up(self) -> Status:
        self.runtime.events.emit(GiveUpEvent(self.runtime.now, self.task, self._attempts()))
        self._save()
        return Status.FAILURE

    def _complete(self) -> Status:
        self._save()
        return Status.SUCCESS

    # -- records -----------------------------------------------------------
    @staticmethod
    def _attempt_record(
        earlier: list[AttemptRecord], outcome: OutcomeLike, aborted: bool = False
    ) -> AttemptRecord:
        return AttemptRecord(
            failures_before=len(earlier),
            outcome="failure" if aborted else outcome.result,
            duration=round(outcome.duration - outcome.repair, CLOCK_DIGITS),
            t_start=round(outcome.t_start + outcome.repair, CLOCK_DIGITS),
        )

    def _ended_operator_trials(self) -> list[HumanTrial]:
        """The operator's trials of this task that have ended, as the human
        model will read them from the store."""
        return [
            self._operator_record(t).to_human_trial()
            for t in self.operator_trials
            if t is not self.open_trial and t.attempts
        ]

    def _operator_record(self, trial: _OperatorTrial) -> TrialRecord:
        return TrialRecord(
            run_id=self.runtime.run_id,
            agent=self.plan.agent,
            skill=self.plan.skill,
            operator=self.runtime.operator.name,
            attempts=tuple(trial.attempts),
            completed=trial.completed,
            prediction=trial.prediction,
            node=self.node_id,
            params=self.plan.params,
        )

    def _save(self) -> None:
        """The system's part of the trial (one record: its failures go on
        across stints) and each of the operator's trials, in order."""
        trials: list[TrialRecord] = []
        if self.system_attempts:
            trials.append(
                TrialRecord(
                    run_id=self.runtime.run_id,
                    agent=self.plan.agent,
                    skill=self.plan.skill,
                    operator=None,
                    attempts=tuple(self.system_attempts),
                    completed=self.system_attempts[-1].success,
                    node=self.node_id,
                    params=self.plan.params,
                )
            )
        trials += [self._operator_record(t) for t in self.operator_trials if t.attempts]
        if trials:
            self.runtime.record_trials(trials)

    def _log_attempt(
        self, performer: Performer, outcome: OutcomeLike, result: str, detail: str | None = None
    ) -> None:
        """The attempt's log line: from the start of the change of performer
        it began with (if any) to its end, its detail the outcome's unless
        `detail` says more. The model store's record of it
        (`_attempt_record`) holds the attempt alone: a switch is no sample of
        the skill."""
        if performer is SYSTEM:
            failures = len(self.system_attempts)
            began = self.autonomous.switch_began
        else:
            # F_h: the open trial's attempts so far, all of them failures
            failures = len(self.open_trial.attempts) if self.open_trial is not None else 0
            began = self._operator.switch_began
        if outcome.repair > 0:
            self.runtime.events.emit(
                RepairEvent(
                    t_start=outcome.t_start,
                    t_end=round(outcome.t_start + outcome.repair, CLOCK_DIGITS),
                    task=self.task,
                    performer=performer,
                    detail=outcome.repair_detail,
                )
            )
        self.runtime.events.emit(
            AttemptEvent(
                t_start=began,
                t_end=outcome.t_end,
                task=self.task,
                performer=performer,
                operator=self.runtime.operator.name if performer is OPERATOR else None,
                failures_before=failures,
                outcome=result,
                detail=outcome.detail if detail is None else detail,
                switch_wait=round(outcome.t_start - began, CLOCK_DIGITS),
                repair=outcome.repair,
            )
        )
        self.runtime.note_world()  # what the attempt changed of the world, if anything
