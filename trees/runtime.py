"""What a running tree shares: the world, the model store, the policy, the
one operator and the event stream, and the collaborators the tree's tasks
reach through it, one room each:

- `trees.operator_queue`: who has the one operator and who waits for them;
- `trees.tick_schedule`: whether the run loop must tick the tree;
- `trees.model_inputs`: what the models read (the store's models and
  histories, the priors, the hand-off costs, each agent's last performer);
- `trees.ground_truth`: the simulator's truth, for the oracle alone;
- `trees.outlook_builder`: the lookahead's outlook, built and kept;
- `trees.world_log`: the world's state in the log.

`Runtime` composes them and is the one interface the behaviours are set up
with (`setup(runtime=...)`); what a decision knows is its `situation`, the
truth in it only for a policy that needs it. The run loop steps the world
and ticks the tree only when some task has something to react to (an
attempt ended, the operator became free, a take-back deadline passed, the
operator wants control). An idle tree is never ticked, so the physics, not
the tree, sets a run's cost.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Protocol

import py_trees
from py_trees.common import Status

from arbitration.context import ParamValue
from arbitration.handoff import FREE, SwitchCosts
from arbitration.human import HumanHistory, HumanTrial
from arbitration.lookahead import Outlook
from arbitration.performer import Performer
from arbitration.policies import GroundTruth, Policy, Situation
from arbitration.records import TrialRecord
from arbitration.store import ModelStore
from arbitration.system import SystemModel
from trees.events import EventStream
from trees.ground_truth import TruthSimulator
from trees.model_inputs import ModelInputs
from trees.operator_queue import OperatorQueue
from trees.outlook_builder import OutlookBuilder
from trees.plan import TaskPlan
from trees.tick_schedule import TickSchedule, Watched
from trees.world_log import WorldLog
from world import TIME_EPS
from world.conditions import observe
from world.interface import OperatorLike, RunLike, WorldLike


class Tracker(Protocol):
    """What the run loop tells after each tick (trees.status.StatusTracker)."""

    def emit_changes(self) -> None: ...


class Runtime:
    """One run's shared state. Made with keywords: the `world` (handed
    `operator` and nothing else), the model `store`, the run's `policy`,
    the one `operator`, the `events` stream and the `run_id`; and, if given,
    the mission's operator `priors` by skill, whether the operator may take
    control on their own (`takeovers`; a task's `takeover` setting can only
    forbid it further: `TaskPlan.takeover`), the tasks' own policies by name
    (`task_policies`) and a policy for one task by its node id, before any
    other (`node_policies`: the lab's hindsight replays give each arbitrated
    task its plan's follower), the simulated trials per ground truth
    (`truth_trials`, the oracle's only), what a change of an agent's
    performer costs (`switch`), the mission's tasks in tree order and the
    missions the operator is scheduled for after this one (`tasks`,
    `missions_ahead`: the outlook's) and the `team` (robot cell, site) the
    run is for, kept with its trials."""

    def __init__(
        self,
        *,
        world: WorldLike[Any],
        store: ModelStore,
        policy: Policy,
        operator: OperatorLike,
        events: EventStream,
        run_id: str,
        priors: dict[str, float] | None = None,
        takeovers: bool = True,
        task_policies: dict[str, Policy] | None = None,
        node_policies: dict[str, Policy] | None = None,
        truth_trials: int = 4,
        switch: SwitchCosts = FREE,
        tasks: tuple[TaskPlan, ...] = (),
        missions_ahead: int = 0,
        team: str | None = None,
    ) -> None:
        self.world = world
        self.store = store
        self.policy = policy
        self.operator = operator
        self.events = events
        self.run_id = run_id
        self.takeovers = takeovers
        self.task_policies = {} if task_policies is None else task_policies
        self.node_policies = {} if node_policies is None else node_policies
        self.queue = OperatorQueue()
        self.ticks = TickSchedule()
        self.inputs = ModelInputs(store, operator, {} if priors is None else priors, switch, team)
        self.outlooks = OutlookBuilder(tasks, self.inputs, self.queue, missions_ahead)
        self.world_log = WorldLog(world, events)
        # why the whole tree is being stopped (the run interrupted, stalled or
        # crashed), for the attempts it cuts short; None while it runs
        self.stop_reason: str | None = None
        # the oracle's alone: asked only for a policy that needs the truth
        self._truth = TruthSimulator(world, operator, truth_trials)

    @property
    def now(self) -> float:
        return self.world.now

    def policy_for(self, task: TaskPlan) -> Policy:
        """The policy deciding `task`: the one given for its node, else its
        own if it names one, else the run's."""
        if task.id in self.node_policies:
            return self.node_policies[task.id]
        if task.policy is None:
            return self.policy
        if task.policy not in self.task_policies:
            raise KeyError(f"task {task.id}: policy {task.policy!r} was not prepared for the run")
        return self.task_policies[task.policy]

    def observe(self, condition: str, params: Mapping[str, ParamValue]) -> bool:
        """Does the world's `condition` (world.conditions) hold, as the team sees it?"""
        return observe(self.world, condition, params)

    def reached(self, t: float) -> bool:
        """Has the simulated clock reached `t` (within the world's slack)?"""
        return self.world.now + TIME_EPS >= t

    # -- attempts and what changing performer costs ------------------------
    def last_performer(self, agent: str) -> Performer:
        """Who made `agent`'s last attempt in this mission (`ModelInputs`)."""
        return self.inputs.last_performer(agent)

    def switch_wait(self, agent: str, performer: Performer) -> float:
        """The wait `performer`'s next attempt at `agent` begins with: the
        operator's switch-in or the robot's re-engage, if the agent's last
        attempt was the other's; nothing if it was `performer`'s."""
        return self.inputs.switch_wait(agent, performer)

    def start_attempt(self, task: TaskPlan, performer: Performer) -> RunLike:
        """Start `performer`'s attempt at `task` in the world (the hand-off
        wait, if any, paid before); the agent's last performer is now it."""
        if performer is Performer.OPERATOR:  # through the operator interface
            run = self.operator.start(self.world, task.skill, dict(task.params))
        else:
            run = self.world.start(task.skill, dict(task.params))
        self.inputs.performed(task.agent, performer)
        self.outlooks.begin(task.id)
        self.world_stepped()  # what its start changed (the eye moving loses what it saw)
        return run

    def passed_over(self, task_ids: Iterable[str]) -> None:
        """The tree finished the part these tasks are in: those not begun
        never will be, so they are not ahead of anyone either."""
        self.outlooks.passed_over(task_ids)

    # -- the world's state in the log (`trees.world_log`) ------------------
    def log_world(self) -> None:
        """Begin the log's record of the world: the scene's layout and its state now."""
        self.world_log.begin()

    def note_world(self) -> None:
        """What changed of the world's state since the log last had it goes
        in the log, if anything did (once the record has begun)."""
        self.world_log.note()

    def world_stepped(self) -> None:
        """After a world step (or a start): the world's state goes in the
        log if its revision moved."""
        self.world_log.stepped()

    # -- the one operator (`trees.operator_queue`) -------------------------
    def operator_free_for(self, node_id: str) -> bool:
        """Whether `node_id` may have the operator now (first come, first
        served among the tasks that asked)."""
        return self.queue.free_for(node_id)

    def claim_operator(self, node_id: str) -> bool:
        """Take the operator if free for `node_id`, else join the queue.
        Returns True when granted."""
        return self.queue.claim(node_id, self.now)

    def queue_position(self, node_id: str) -> int:
        return self.queue.position(node_id)

    @property
    def operator_owner(self) -> str | None:
        return self.queue.owner

    def release_operator(self, node_id: str) -> None:
        if self.queue.release(node_id):
            self.ticks.wake()  # someone in the queue can go on

    # -- ticking only when needed (`trees.tick_schedule`) ------------------
    def watch(self, task: Watched) -> None:
        self.ticks.watch(task)

    def unwatch(self, task: Watched) -> None:
        self.ticks.unwatch(task)

    def wake(self) -> None:
        self.ticks.wake()

    def needs_tick(self) -> bool:
        return self.ticks.needs_tick()

    # -- model inputs (`trees.model_inputs`) -------------------------------
    def system_model(
        self, agent: str, skill: str, context: Mapping[str, ParamValue] | None = None
    ) -> SystemModel | None:
        """The system model of (agent, skill), of one task context of it if
        given (the store's, borrowing from the skill's where the context
        has few attempts)."""
        return self.inputs.system_model(agent, skill, context)

    def record_trials(self, trials: list[TrialRecord]) -> None:
        """Record `trials` in the store; the outlook follows them."""
        self.inputs.record_trials(trials)
        self.outlooks.recorded(trials)

    def human_history(self, agent: str, skill: str) -> HumanHistory:
        return self.inputs.human_history(agent, skill)

    def prior_for(self, task: TaskPlan) -> float | None:
        """The operator prior of `task`: its own, else its skill's (`prior`)."""
        return self.inputs.prior_for(task)

    def prior(self, agent: str, skill: str) -> float | None:
        return self.inputs.prior(agent, skill)

    def ground_truth(self, skill: str, params: dict[str, Any], failures: int = 0) -> GroundTruth:
        """For the oracle: the operator's true expected time for their next
        trial of (skill, params) and the system model of the world's true
        statistics for it after the system's `failures` in this trial
        (`trees.ground_truth`). The live world and its generators are untouched."""
        return self._truth.truth(skill, params, failures)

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
        inputs = self.inputs
        with self.store.one_state():  # the decision reads one state of the store
            agent, skill = task.agent, task.skill
            truth = None
            policy = self.policy_for(task)
            if with_truth and policy.needs_truth:
                truth = self.ground_truth(skill, dict(task.params), failures)
            human = inputs.human_history(agent, skill)
            if live_trials:
                human = human.appended(live_trials)
            outlook = None
            if policy.needs_outlook:
                outlook = self.outlook(task, human)
            return Situation(
                failures=failures,
                system=inputs.system_model(agent, skill, task.context),
                human=human,
                prior=inputs.prior_for(task),
                truth=truth,
                switch=inputs.switch,
                last=inputs.last_performer(agent),
                outlook=outlook,
            )

    def outlook(self, task: TaskPlan, human: HumanHistory) -> Outlook:
        """What the lookahead reads besides the models of `task`
        (`trees.outlook_builder`), `human` its operator's history."""
        return self.outlooks.outlook(task, human, self.now)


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
        tracker: Tracker,
        max_sim_time: float = math.inf,
        on_step: Callable[[], None] | None = None,
    ) -> None:
        """`tracker.emit_changes()` follows each tick; `on_step()` (if
        given) follows each world step."""
        runtime.wake()
        world, needs_tick = runtime.world, runtime.ticks.needs_tick
        tick, step = self.tick, self.step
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
