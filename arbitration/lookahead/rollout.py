"""The lookahead's rollout (docs/lookahead.md, "practice"): every task
still ahead, this mission's and the scheduled missions', priced for the
operator (their curve continued by the trials each branch gives them) and
for the system (its Eq 2 lines' lower envelope), each arbitrated task
decided by the myopic rule, the tasks of the decision's skill by one of
three plans (the myopic rule, training the operator, sparing them)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import reduce
from operator import add
from typing import Any, Literal, NamedTuple

from arbitration.lookahead.memo import Memo
from arbitration.lookahead.outlook import Outlook, TaskAhead, agent_of
from arbitration.performer import Performer
from arbitration.system import SystemModel

SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR


_Lines = tuple[tuple[float, float], ...]


class SystemTimes:
    """E(t_r | 0) of each task's system model at any operator time H, from
    the lower envelope of its Eq 2 lines (SystemModel.time_lines), made
    once per model (a model is a value: a new trial makes a new one): the
    rollout and the information value evaluate it often. The envelopes
    are kept in `envelopes` (the policy's, or this object's own)."""

    def __init__(self, envelopes: Memo[_Lines] | None = None):
        self._envelopes: Memo[_Lines] = Memo(256) if envelopes is None else envelopes

    def lines(self, system: SystemModel) -> _Lines:
        # keyed on the model's groups (a tuple of frozen statistics), all its lines read
        return self._envelopes.of(system.groups, lambda: _envelope(system.time_lines(0)))

    def __call__(self, system: SystemModel | None, human: float) -> float:
        if system is None:
            return math.inf
        return min(a + b * human for a, b in self.lines(system))


def _envelope(lines: Sequence[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    """The lines a + b*H that are the least at some H >= 0 (the lower
    envelope's), by growing H: the minimum over them is the minimum over
    all."""
    kept: list[tuple[float, float]] = []
    for a, b in sorted(lines):
        if kept and b >= kept[-1][1]:
            continue  # at or above the line before it for every H >= 0
        # drop lines the new one and the one before them undercut everywhere
        while len(kept) >= 2:
            (a1, b1), (a2, b2) = kept[-2], kept[-1]
            if (a - a1) * (b1 - b2) <= (a2 - a1) * (b1 - b):
                kept.pop()
            else:
                break
        kept.append((a, b))
    return tuple(kept)


@dataclass(frozen=True)
class Costs:
    """What the rollout prices every task ahead with: the operator's
    expected first trial of each skill (None: no level), the learning
    slope, the fatigue factor, the hand-off waits and the system's times."""

    first: Mapping[str, float | None]
    slope: float
    factor: float
    switch_in: float
    re_engage: float
    system: SystemTimes

    def human(self, skill: str, k: int) -> float:
        first = self.first.get(skill)
        return math.inf if first is None else first * k**self.slope * self.factor



# The plans that follow each branch of a decision, for the tasks of its skill
# ahead (every other task by the myopic rule): the myopic rule, every one to
# the operator, every one the system can do to the system.
PlanName = Literal["myopic", "train", "spare"]
MYOPIC: PlanName = "myopic"
TRAIN: PlanName = "train"
SPARE: PlanName = "spare"


class Plan(NamedTuple):
    """A plan's rollout: the expected time of the tasks ahead, and whether
    it kept a task of the decision's skill with the system and whether it
    gave one to the operator."""

    total: float
    kept: bool
    gave: bool


def best_total(plans: Mapping[PlanName, Plan]) -> float:
    """The expected time of the tasks ahead under the best of `plans`: each
    is one a team could follow."""
    return min(p.total for p in plans.values())



# A task ahead as the rollout reads it, one of three kinds (a task nobody
# can price, with no level and a plan that hands off, is the same in every
# branch and left out), each with where its cost is among its mission's
# addends: (at, (kind, skill, value, lines, costs by k and last performer)):
_FIXED = 0  # pre-scripted: value its performer, no lines, no costs
_PRICED = 1  # value its first trial's time; its envelope lines, costs by k filled in as walked
_SYSTEM_ONLY = 2  # no level, never hands off: value its E(t_r), no lines, no costs
_Step = tuple[int, tuple[int, int, Any, Any, Any]]
# a mission as the rollout reads it: its addends' count, each agent's steps
_Layout = tuple[int, list[list[_Step]]]
# one agent's part of a mission: the mission's addends with every other
# agent's cost in its place (theirs do not depend on this agent's choices),
# and this agent's steps
_Part = tuple[list[float], list[_Step]]
# a priced task of the decision's skill in a walk: (where its cost is among
# the mission's addends, the operator's time at it at the model's speed,
# the agent's last performer before it, its envelope lines, whether it was
# the operator's)
_Mine = tuple[int, float, Performer, Any, bool]
# per mission of a walk: its addends, its _Mine, the sum of its addends
# before its first _Mine, and its sum
_Trace = list[tuple[list[float], list[_Mine], float, float]]


class Rollout:
    """The tasks ahead (this mission's rest, then `missions_ahead` whole
    missions), each arbitrated one decided by the myopic rule on the model
    (the tasks of the decision's skill by each of its plans, `plans`), the
    operator's trials and each agent's last performer following the
    rollout's own choices; each later mission starts with the robot
    autonomous. A pre-scripted task adds only its hand-off wait (its own
    time is the same whatever is decided now). Built once per decision. A
    skill is one agent's, so an agent's choices, trials and hand-offs follow
    its own tasks only: each agent's tasks are walked apart (`_chain`, the
    lookahead's hot loop), the other agents' once for every branch
    (`_parts`), each mission's costs then summed in tree order."""

    def __init__(
        self,
        costs: Costs,
        outlook: Outlook,
        trials: Mapping[str, int],
        speeds: Memo[list[float]] | None = None,
        repricing: bool = True,
    ):
        """`trials`: the operator's trials so far of every skill the
        decision's and the tasks ahead have; `speeds` keeps the tables of
        k**slope * fatigue (the policy's, or a fresh one); `repricing`:
        plans will be asked at other speeds (the information value), so
        the walks at the model's speed keep their trace for `_repriced`."""
        self.costs = costs
        self.repricing = repricing
        self.skills = sorted(trials)
        self.agents = sorted({agent_of(s) for s in self.skills} | set(outlook.lasts))
        skill_no = {s: i for i, s in enumerate(self.skills)}
        agent_no = {a: i for i, a in enumerate(self.agents)}
        first = costs.first

        def step(t: TaskAhead) -> tuple[int, tuple[int, int, Any, Any, Any]] | None:
            agent, skill = agent_no[agent_of(t.skill)], skill_no[t.skill]
            if t.mode is not None:
                return agent, (_FIXED, skill, t.mode, None, None)
            lines = None if t.system is None else costs.system.lines(t.system)
            base = first.get(t.skill)
            if base is not None:
                return agent, (_PRICED, skill, base, lines or (), [])
            if lines is not None and lines[-1][1] == 0.0:
                return agent, (_SYSTEM_ONLY, skill, lines[-1][0], None, None)  # never hands off
            return None  # nobody can be priced: the same in every branch

        # The tree hands the same TaskAhead for the tasks of one skill and
        # context, so each is priced once.
        tasks = (*outlook.ahead, *outlook.later)
        steps = {i: step(t) for i, t in dict(zip(map(id, tasks), tasks, strict=True)).items()}

        counts = [0] * len(self.skills)  # each skill's tasks, the later missions' once

        def layout(mission: Sequence[TaskAhead]) -> _Layout:
            each: list[list[_Step]] = [[] for _ in self.agents]
            at = 0
            for priced in filter(None, map(steps.__getitem__, map(id, mission))):
                each[priced[0]].append((at, priced[1]))
                counts[priced[1][1]] += 1
                at += 1
            return at, each

        later = layout(outlook.later)
        later_counts, counts = counts, [0] * len(self.skills)
        self.plan = (layout(outlook.ahead), *(later,) * outlook.missions_ahead)
        self.trials = [trials[s] for s in self.skills]
        # the most trials of each skill the rollout can reach (its trials so
        # far, this one and one a task of it ahead), and one more
        reach = [t + n + outlook.missions_ahead * m + 2
                 for t, n, m in zip(self.trials, counts, later_counts, strict=True)]  # fmt: skip
        most = max(reach, default=2)
        for step_of in steps.values():
            if step_of is not None and step_of[1][0] == _PRICED:
                step_of[1][4].extend([None] * (2 * reach[step_of[1][1]] + 2))  # by k and last
        self.lasts = [outlook.lasts.get(a, SYSTEM) for a in self.agents]
        # k**slope * fatigue for every trial number k the rollout can reach
        tables: Memo[list[float]] = Memo(64) if speeds is None else speeds
        self.speed = _speeds(costs.slope, costs.factor, most, tables)
        self.skill_no, self.agent_no = skill_no, agent_no
        self._parts_of: dict[int, tuple[_Part, ...]] = {}
        self._plans: dict[tuple[str, Performer, float], dict[PlanName, Plan]] = {}
        self._best: dict[tuple[str, Performer, float], float] = {}
        # a traced plan's total, its addends' sizes, its operator's time at
        # the skill's tasks and its additions (`_above`)
        self._sums: dict[tuple[str, Performer, PlanName], tuple[float, float, float, int]] = {}
        # each plan's walk at the model's own speeds, step by step (`_Trace`)
        self._traces: dict[tuple[str, Performer, PlanName], tuple[Plan, _Trace]] = {}

    def plans(
        self, skill: str, performer: Performer, scale: float = 1.0
    ) -> dict[PlanName, Plan]:
        """The plans after `performer` does this trial of `skill` (the
        operator's times at it multiplied by `scale`): the
        myopic rule's, and, where it differs from that, the plan that trains
        the operator at `skill` (every task of it ahead theirs: an
        investment the myopic rule, one trial at a time, never makes) and
        the plan that spares them it (every one the system can do, the
        system's: one release instead of a chain of tasks the myopic rule
        leaves with the operator only to save a re-engage each time)."""
        key = (skill, performer, scale)
        plans = self._plans.get(key)
        if plans is None:
            myopic = self.run(skill, performer, MYOPIC, scale)
            plans = self._plans[key] = {MYOPIC: myopic}
            for name, differs in ((TRAIN, myopic.kept), (SPARE, myopic.gave)):
                plan = self.run(skill, performer, name, scale) if differs else myopic
                if plan != myopic:  # e.g. no task of theirs the system can do: nothing to spare
                    plans[name] = plan
        return plans

    def best(self, skill: str, performer: Performer, scale: float = 1.0) -> float:
        """best_total(self.plans(skill, performer, scale)), without pricing
        a plan that a rounding-safe bound shows to cost more than the
        myopic one (`_above`)."""
        key = (skill, performer, scale)
        best = self._best.get(key)
        if best is None:
            if scale == 1.0 or key in self._plans:
                best = best_total(self.plans(skill, performer, scale))
            else:
                myopic = self.run(skill, performer, MYOPIC, scale)
                best = myopic.total
                for name, differs in ((TRAIN, myopic.kept), (SPARE, myopic.gave)):
                    if differs and not self._above(skill, performer, name, scale, best):
                        best = min(best, self.run(skill, performer, name, scale).total)
            self._best[key] = best
        return best

    def _above(
        self, skill: str, performer: Performer, plan: PlanName, scale: float, bound: float
    ) -> bool:
        """Whether `plan` at `scale` is sure to cost more than `bound`: the
        trained plan's tasks of the skill are the operator's at any speed,
        so its total at `scale` is its walk's at the model's speed plus
        (scale - 1) times their operator's time, give or take what rounding
        makes of the sums (less than N ulps of the sum of the addends' sizes
        both ways, N the additions: the margin is twice that)."""
        key = (skill, performer, plan)
        if plan != TRAIN or key not in self._traces:
            return False
        sums = self._sums.get(key)
        if sums is None:
            walked, trace = self._traces[key]
            sums = self._sums[key] = (
                walked.total,
                math.fsum(math.fsum(map(abs, addends)) for addends, *_ in trace),
                math.fsum(abs(m[1]) for _, mine, *_ in trace for m in mine),
                sum(len(addends) for addends, *_ in trace) + len(trace),
            )
        total, sizes, human, additions = sums
        margin = (additions + 8) * 2.0**-51 * (sizes + abs(scale - 1.0) * human)
        lower = total + (scale - 1.0) * human - margin
        return math.isfinite(lower) and lower > bound

    def run(
        self, skill: str, performer: Performer, plan: PlanName = MYOPIC, scale: float = 1.0
    ) -> Plan:
        """The rollout of the tasks ahead after `performer` does this trial
        of `skill`, the tasks of `skill` by `plan` (MYOPIC, TRAIN, SPARE)."""
        agent = self.agent_no[agent_of(skill)]
        me = self.skill_no[skill]
        trained = me if plan == TRAIN else -1
        spared = me if plan == SPARE else -1
        key = (skill, performer, plan)
        if scale != 1.0 and key in self._traces:
            base, steps = self._traces[key]
            repriced = self._repriced(base, steps, trained, spared, scale)
            if repriced is not None:
                return repriced
        trials = list(self.trials)
        if performer is OPERATOR:
            trials[me] += 1
        trace: _Trace | None = [] if scale == 1.0 and self.repricing else None
        walked = self._walk(self._parts(agent), trials, performer, me, trained, spared, scale,
                            trace)  # fmt: skip
        if trace is not None:
            self._traces[key] = (walked, trace)
        return walked

    def _repriced(
        self, walked: Plan, trace: _Trace, trained: int, spared: int, scale: float
    ) -> Plan | None:
        """`walked`, the plan's walk at the model's speeds, with the
        operator's times at the decision's skill multiplied by `scale`: its
        tasks of that skill priced again and every sum made again in the
        walk's order, which is what a walk at `scale` adds, as long as no
        task of the skill is decided otherwise at it (the choices, and so
        every trial count and hand-off after, are then the walk's). None
        where one is: the plan must be walked. A mission's sum is taken up
        at its sum before its first task of the skill (the same additions,
        in the same order, as the walk's), and a mission without one adds
        the walk's own sum."""
        switch_in, re_engage = self.costs.switch_in, self.costs.re_engage
        inf, training, sparing = math.inf, trained >= 0, spared >= 0
        total = 0.0
        for addends, mine, before, subtotal in trace:
            if mine:
                first = mine[0][0]
                part = addends[first:]
                for at, human, last, lines, gave in mine:
                    # a trained task is the operator's whatever the system's time
                    operator, system = _price(human * scale, () if training else lines, last,
                                              switch_in, re_engage)  # fmt: skip
                    to_operator = system == inf if sparing else training or operator < system
                    if to_operator is not gave:
                        return None
                    part[at - first] = operator if to_operator else system
                subtotal = reduce(add, part, before)  # in order, as the walk added
            total += subtotal
        return Plan(total, walked.kept, walked.gave)

    def _parts(self, agent: int) -> tuple[_Part, ...]:
        """`agent`'s part of each mission (`_Part`): the other agents'
        tasks walked, once for every branch of the decision."""
        parts = self._parts_of.get(agent)
        if parts is None:
            addends = [[0.0] * count for count, _ in self.plan]
            for other in range(len(self.agents)):
                if other == agent:
                    continue
                trials, last = list(self.trials), self.lasts[other]
                for n, (_, each) in enumerate(self.plan):
                    if each[other]:
                        self._chain(each[other], addends[n], trials, SYSTEM if n else last)
            parts = tuple((a, each[agent]) for a, (_, each) in zip(addends, self.plan, strict=True))
            self._parts_of[agent] = parts
        return parts

    def _walk(self, parts: Sequence[_Part], trials: list[int], last: Performer, me: int,
              trained: int, spared: int, scale: float = 1.0,
              trace: _Trace | None = None) -> Plan:  # fmt: skip
        """One agent's tasks walked after `last` (its performer now), each
        mission's addends then summed in order; `trace` gets each mission's
        addends, its priced tasks of skill `me`, its sum before the first
        of them and its sum (`_Trace`)."""
        total, kept, gave = 0.0, False, False
        for n, (template, steps) in enumerate(parts):
            addends = template.copy()
            mine: list[_Mine] | None = [] if trace is not None else None
            _, k, g = self._chain(steps, addends, trials, SYSTEM if n else last, me, trained,
                                  spared, scale, mine)  # fmt: skip
            kept, gave = kept or k, gave or g
            # one mission's sum, in order, then added to the run's (as the logs were made)
            subtotal = reduce(add, addends, 0.0)
            if trace is not None:
                assert mine is not None
                before = reduce(add, addends[: mine[0][0]], 0.0) if mine else 0.0
                trace.append((addends, mine, before, subtotal))
            total += subtotal
        return Plan(total, kept, gave)

    def _chain(self, steps: Sequence[_Step], addends: list[float], trials: list[int],
               last: Performer, me: int = -1, trained: int = -1, spared: int = -1,
               scale: float = 1.0, mine: list[_Mine] | None = None,
               ) -> tuple[Performer, bool, bool]:  # fmt: skip
        """The hot loop: one agent's steps of one mission in order after
        `last`, by the myopic rule (skill `trained` the operator's, skill
        `spared` the system's where it can), each cost put in its place in
        `addends`, `trials` counted on; `mine` gets its priced tasks of
        skill `me`. Its last performer, whether it kept a task of `me` with
        the system and whether it gave one to the operator."""
        speed, inf = self.speed, math.inf
        switch_in, re_engage = self.costs.switch_in, self.costs.re_engage
        kept = gave = False
        for at, (kind, skill, value, lines, priced) in steps:
            if kind == _PRICED:
                k = trials[skill] + 1
                if skill == me and scale != 1.0:
                    operator, system = _price(value * speed[k] * scale, lines, last, switch_in,
                                              re_engage)  # fmt: skip
                else:
                    at_k = 2 * k if last is SYSTEM else 2 * k + 1
                    costs = priced[at_k]
                    if costs is None:
                        costs = priced[at_k] = _price(value * speed[k], lines, last, switch_in,
                                                      re_engage)  # fmt: skip
                    operator, system = costs
            elif kind == _FIXED:
                # adding 0.0 (no hand-off) leaves the sum as it is
                addends[at] = 0.0 if value is last else switch_in if value is OPERATOR \
                    else re_engage  # fmt: skip
                if value is OPERATOR:
                    trials[skill] += 1
                last = value
                continue
            else:  # _SYSTEM_ONLY
                operator = inf
                system = value + re_engage if last is OPERATOR else value
            if skill == spared:
                to_operator = system == inf  # only if the system cannot
            else:
                to_operator = skill == trained or operator < system
            if to_operator:
                addends[at] = operator
                trials[skill] += 1
            else:
                addends[at] = system
            if skill == me:
                if to_operator:
                    gave = True
                else:
                    kept = True
                if mine is not None and kind == _PRICED:
                    mine.append((at, value * speed[k], last, lines, to_operator))
            last = OPERATOR if to_operator else SYSTEM
        return last, kept, gave


def _price(
    human: float,
    lines: Sequence[tuple[float, float]],
    last: Performer,
    switch_in: float,
    re_engage: float,
) -> tuple[float, float]:
    """A task's (operator, system) costs in the rollout, the operator's time
    at it `human`: the system's from its lines at the operator's time with
    the switch-in (where the system hands off), each with the hand-off the
    agent's last performer makes it cost."""
    h, system = human + switch_in, math.inf
    for a, b in lines:
        at = a + b * h
        if at < system:
            system = at
    if last is SYSTEM:
        return h, system
    return human + 0.0, system + re_engage


def _speeds(slope: float, factor: float, most: int, tables: Memo[list[float]]) -> list[float]:
    """[0, k**slope * factor for k = 1..most (at least)]: one table per
    (slope, factor), grown as needed (a decision whose model and fatigue
    are the previous one's reads the same)."""
    table = tables.get((slope, factor), lambda: [0.0])
    for k in range(len(table), most + 1):
        table.append(k**slope * factor)
    return table
