"""The lookahead's value of information (docs/lookahead.md,
"information"): what one more observed trial of the decision's skill buys
the decisions ahead, beyond what the team finds out anyway: the other
skills' tasks one by one (`information_parts`, by segments of the tasks
ahead) and this skill's read together, as the best plan for the speed the
trial shows (`found_out`, an expectation over the rollout)."""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping
from typing import NamedTuple

from arbitration.lookahead.memo import Memo
from arbitration.lookahead.model import TrialTimeModel
from arbitration.lookahead.outlook import Outlook, TaskAhead
from arbitration.lookahead.rollout import OPERATOR, Costs, Rollout
from arbitration.performer import Performer


def _phi(x: float) -> float:
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def improvement(threshold: float, expected: float, learned_var: float) -> float:
    """The expected gain of deciding "operator if X < threshold" on a
    better estimate of the operator's time X: E[(K - X)^+] - (K - E X)^+
    for a log-normal X of mean `expected` whose log's variance resolved by
    the observation is `learned_var` (the value of information of one
    decision; 0 when nothing is learned)."""
    if learned_var <= 0.0 or not math.isfinite(threshold):
        return 0.0
    s = math.sqrt(learned_var)
    d = (math.log(threshold / expected) + learned_var / 2.0) / s
    put = threshold * _phi(d) - expected * _phi(d - s)
    return max(0.0, put - max(0.0, threshold - expected))


def marginal_improvement(
    threshold: float, expected: float, learned_var: float, anyway_var: float
) -> float:
    """What this trial's information adds to a decision that trials made
    whatever is decided now would inform anyway (they resolve
    `anyway_var`): the improvement of the one less that of the other, 0 where
    the others teach as much. Counting the trial as the only way to learn
    (anyway_var = 0) overvalues finding out wherever the team would find
    out soon in any case (a scripted task of the operator's, a task the
    myopic rule gives them)."""
    if learned_var <= anyway_var:
        return 0.0
    gain = improvement(threshold, expected, learned_var)
    if anyway_var > 0.0:
        gain -= improvement(threshold, expected, anyway_var)
    return max(0.0, gain)



# Gauss-Hermite nodes and weights for E f(Z), Z ~ N(0, 1): exact for
# polynomials of degree 5 (and for E exp(sZ) to the fourth order in s).
NODES = ((-math.sqrt(3.0), 1.0 / 6.0), (0.0, 2.0 / 3.0), (math.sqrt(3.0), 1.0 / 6.0))


def found_out(
    rollout: Rollout, skill: str, performer: Performer, learned_var: float, point: float
) -> float:
    """What the tasks ahead gain, after `performer` does this trial of
    `skill`, from finding out how fast the operator is at it: the best plan
    at the mean speed takes `point`; a trial that resolves `learned_var` of
    the log speed's variance lets the team take the best plan for the speed
    it shows, E[min over plans] (by NODES: the speed scaled by exp(sd*z)
    over their weighted mean, so that the scales' mean is 1 exactly) <= min
    over plans of E. One parameter drives
    every task of the skill, and practice makes the later ones faster, so
    this reads the tasks of the skill together: a trial that changes no one
    task's decision can change whether training the operator pays."""
    if learned_var <= 0.0:
        return 0.0
    sd = math.sqrt(learned_var)
    scales = [math.exp(sd * z) for z, _ in NODES]
    mean = math.fsum(w * x for (_, w), x in zip(NODES, scales, strict=True))
    expected = math.fsum(
        w * rollout.best(skill, performer, x / mean)
        for (_, w), x in zip(NODES, scales, strict=True)
    )
    return max(0.0, point - expected)


class _Places(NamedTuple):
    """Where the tasks of a tuple of tasks ahead are: each arbitrated
    task's positions (by id, in order of first), its task, the first
    position of a scripted task of the operator's of each skill, the first
    position of an arbitrated task of each skill, and every task's skill."""

    positions: dict[int, list[int]]
    tasks: dict[int, TaskAhead]
    scripted: dict[str, int]
    firsts: dict[str, int]
    skills: frozenset[str]


def _places(tasks: tuple[TaskAhead, ...], memo: Memo[_Places]) -> _Places:
    """Kept per tuple (the tree hands the same `later` to every decision of
    a run)."""

    def place() -> _Places:
        positions: dict[int, list[int]] = {}
        by_id: dict[int, TaskAhead] = {}
        scripted: dict[str, int] = {}
        firsts: dict[str, int] = {}
        for at, task in enumerate(tasks):
            if task.mode is None:
                positions.setdefault(id(task), []).append(at)
                by_id[id(task)] = task
                firsts.setdefault(task.skill, at)
            elif task.mode is OPERATOR:
                scripted.setdefault(task.skill, at)
        return _Places(positions, by_id, scripted, firsts, frozenset(t.skill for t in tasks))

    return memo.of(tasks, place)


def information_parts(
    model: TrialTimeModel,
    costs: Costs,
    outlook: Outlook,
    own: Mapping[str, tuple[float, ...]],
    switch_in: float,
    excess: float,
    places: Memo[_Places] | None = None,
) -> tuple[float, float, float]:
    """The value of one more observed trial of the decision's skill to the
    decisions on the tasks ahead, task by task: the tasks of the skill's and
    the other skills' apart, and what is learned anyway before the skill's
    next task ahead (for the plans' reading, `found_out`).

    For each arbitrated task, the trial resolves `learned_var(task's skill,
    this skill)` of its uncertainty (the preposterior variance) and improves
    its decision (operator if X < K, K its E(t_r)) by the put of
    `improvement`. But the team learns anyway from the operator's trials
    ahead of that task in the branch that does not observe this one
    ("system now"): a scripted task of theirs, a task the myopic rule gives
    them on the model as it is, or a task that asks less of them than this
    one for finding out (its E(t_h) over its E(t_r) below this decision's
    `excess`: if finding out is worth this trial's price, it is worth that
    one's, so the rule would find out there); so each task counts only what
    this trial adds to those (`marginal_improvement`). The scheduled
    missions after the first are alike: every skill the operator does in
    one has been done before them."""
    kept: Memo[_Places] = Memo(64) if places is None else places
    ahead, later = _places(outlook.ahead, kept), _places(outlook.later, kept)
    skills = sorted({outlook.skill} | ahead.skills | later.skills)
    reading = _Reading(model, costs, outlook.skill, skills, own, switch_in, max(0.0, excess))
    reading.walk(ahead, 1, True)
    if outlook.missions_ahead:
        reading.walk(later, 1, True)
    if outlook.missions_ahead > 1:
        reading.walk(later, outlook.missions_ahead - 1, False)
    anyway_first = reading.anyway_first
    return reading.mine, reading.theirs, 0.0 if anyway_first is None else anyway_first


class _Reading:
    """`information_parts`' walk over the tasks ahead: what is learned
    anyway so far (`anyway`, by skill, and the skills `seen`), each task's
    gain at that, and the sums of this skill's tasks (`mine`) and the
    others' (`theirs`)."""

    def __init__(
        self,
        model: TrialTimeModel,
        costs: Costs,
        skill: str,
        skills: list[str],
        own: Mapping[str, tuple[float, ...]],
        switch_in: float,
        cheaper: float,
    ):
        self.model, self.costs, self.own = model, costs, own
        self.switch_in, self.cheaper = switch_in, cheaper
        self.skill, self.skills = skill, skills
        self.learned = {s: model.learned_var(s, skill) for s in self.skills}
        self.anyway = dict.fromkeys(self.skills, 0.0)
        self.seen: set[str] = set()
        self.gains: dict[tuple[int, float], float] = {}
        self.expected: dict[int, float] = {}
        self.system: dict[int, float] = {}
        self.mine = self.theirs = 0.0
        self.anyway_first: float | None = None

    def gain(self, i: int, task: TaskAhead) -> float:
        anyway = self.anyway[task.skill]
        key = (i, anyway)
        gain = self.gains.get(key)
        if gain is None:
            x, learned = self.expected[i], self.learned[task.skill]
            if math.isinf(x) or learned <= 0.0:
                gain = 0.0
            else:
                gain = marginal_improvement(self.system[i], x, learned, anyway)
            self.gains[key] = gain
        return gain

    def learn(self, about: str) -> None:
        self.seen.add(about)
        anyway, learned_var = self.anyway, self.model.learned_var
        for s in self.skills:
            anyway[s] = max(anyway[s], learned_var(s, about))

    def events(self, places: _Places) -> list[tuple[int, str]]:
        """Where the operator's trials teach of a skill not yet learnt of:
        its first scripted task, or its first task that asks less of them
        for finding out than this decision (position, skill), in order."""
        events: dict[str, int] = {}
        for about, at in places.scripted.items():
            if about not in self.seen:
                events[about] = at
        for i, task in places.tasks.items():
            if (task.skill not in self.seen
                    and self.expected[i] + self.switch_in - self.system[i] < self.cheaper):
                at = places.positions[i][0]
                if at < events.get(task.skill, at + 1):
                    events[task.skill] = at
        return sorted((at, about) for about, at in events.items())

    def walk(self, places: _Places, times: int, learning: bool) -> None:
        """Every task of one tuple, in segments between the places where
        the operator's trials teach of a skill not yet learnt of (each
        segment's tasks in order of first, as the sums were made)."""
        for i, task in places.tasks.items():
            if i not in self.expected:
                x = self.costs.human(task.skill, len(self.own.get(task.skill, ())) + 1)
                self.expected[i] = x
                self.system[i] = self.costs.system(task.system, x + self.switch_in)
        events = self.events(places) if learning else []
        ends = [at for at, _ in events]
        # each segment's (task, count): the tasks after the event before it,
        # up to and with its own
        segments: list[list[tuple[int, TaskAhead, int]]] = [[] for _ in range(len(events) + 1)]
        for i, task in places.tasks.items():
            at_task, done = places.positions[i], 0
            for n, end in enumerate(ends):
                upto = bisect.bisect_right(at_task, end, done)  # its places up to the event
                if upto > done:
                    segments[n].append((i, task, upto - done))
                    done = upto
            if done < len(at_task):
                segments[-1].append((i, task, len(at_task) - done))
        own_first = places.firsts.get(self.skill)
        for n, segment in enumerate(segments):
            end = ends[n] if n < len(ends) else 2**62
            if self.anyway_first is None and own_first is not None and own_first <= end:
                self.anyway_first = self.anyway[self.skill]
            for i, task, count in segment:
                if task.skill == self.skill:
                    self.mine += count * times * self.gain(i, task)
                else:
                    self.theirs += count * times * self.gain(i, task)
            if n < len(events):
                self.learn(events[n][1])
