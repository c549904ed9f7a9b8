"""The lookahead's choice (docs/lookahead.md): the paper's estimates of
the system against the per-operator model of the operator's time, with
practice, information, hand-off costs and fatigue, and the take-back
deadline from the model's predictive distribution."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import replace
from typing import NamedTuple

from arbitration.cost import Decision, ask_operator
from arbitration.lookahead.fatigue import Fatigue, fit_fatigue
from arbitration.lookahead.information import found_out, information_parts
from arbitration.lookahead.memo import LookaheadCaches, Memo
from arbitration.lookahead.model import TrialTimeModel, fitted_model
from arbitration.lookahead.outlook import Outlook, TaskAhead
from arbitration.lookahead.rollout import OPERATOR, SYSTEM, Costs, Rollout, SystemTimes, best_total
from arbitration.lookahead.settings import LookaheadSettings
from arbitration.performer import Performer
from arbitration.system import SystemModel


def take_back_after(mean: float, sd: float, threshold: float) -> float:
    """The operator's working time on a trial after which finishing it is
    expected to take longer than `threshold` (what handing it back costs,
    less the value of the trial completed): the least d with
    E[T - d | T > d] >= threshold, T log-normal of this mean and sd (the
    model's predictive distribution), found by scanning up from the mean
    and bisecting. A log-normal's mean residual life falls, then grows
    without bound, so a stuck or very slow trial is cut and a normal one is
    not. inf where no such d lies within eight sd of the log's mean (or
    there is no spread)."""
    if not (sd > 0.0 and mean > 0.0 and math.isfinite(threshold)) or threshold <= 0.0:
        return math.inf
    log_var = math.log1p((sd / mean) ** 2)
    s = math.sqrt(log_var)
    mu = math.log(mean) - log_var / 2.0
    root2 = math.sqrt(2.0)

    def residual_life(d: float) -> float:
        z = (math.log(d) - mu) / s
        tail = math.erfc(z / root2)
        return mean * math.erfc((z - s) / root2) / tail - d

    top = math.exp(mu + 8.0 * s)
    low, high = 0.0, mean
    while residual_life(high) < threshold:
        low, high = high, high * 1.25
        if high > top:
            return math.inf
    for _ in range(40):
        mid = 0.5 * (low + high) if low > 0.0 else 0.5 * high
        if residual_life(mid) < threshold:
            low = mid
        else:
            high = mid
    return high



_Tally = tuple[Counter[int], dict[int, TaskAhead], int]
def _tally(tasks: tuple[TaskAhead, ...], memo: Memo[_Tally]) -> _Tally:
    """How often each TaskAhead is in `tasks` (by id, in order of first),
    each by id, and the arbitrated tasks' count: kept per tuple (the tree
    hands the same `later` to every decision of a run)."""

    def tally() -> _Tally:
        counts = Counter(map(id, tasks))
        by_id = {id(t): t for t in tasks}
        return counts, by_id, sum(c for i, c in counts.items() if by_id[i].mode is None)

    return memo.of(tasks, tally)


def _rollout(
    costs: Costs,
    outlook: Outlook,
    trials: Mapping[str, int],
    caches: LookaheadCaches,
    repricing: bool,
) -> Rollout:
    """The rollout of these costs, tasks ahead, last performers and
    trials, kept while they stay the same (a retry after the system's
    failure decides on the same ones): its plans are kept with it."""
    key = (
        tuple(costs.first.items()), costs.slope, costs.factor, costs.switch_in, costs.re_engage,
        id(outlook.ahead), id(outlook.later), outlook.missions_ahead,
        tuple(outlook.lasts.items()), tuple(trials.items()), repricing,
    )  # fmt: skip
    return caches.rollouts.get(
        key,
        lambda: Rollout(costs, outlook, trials, caches.speeds, repricing),
        (outlook.ahead, outlook.later),
    )


class _Ahead(NamedTuple):
    """What the tasks ahead add to a decision: the best plan's expected
    time after each branch, the practice value (their difference), the
    information value and the count of arbitrated tasks ahead."""

    future_op: float
    future_sys: float
    practice: float
    information: float
    arbitrated: int


def _value_ahead(
    settings: LookaheadSettings,
    model: TrialTimeModel,
    outlook: Outlook,
    own: Mapping[str, tuple[float, ...]],
    caches: LookaheadCaches,
    factor: float,
    switch_in: float,
    re_engage: float,
    excess: float,
) -> _Ahead:
    """The rollout's two branches and the value of information, for a
    decision on `outlook.skill` whose E(t_h) exceeds its E(t_r) by
    `excess`."""
    skill = outlook.skill
    # the scheduled missions are `later` again and again: counted, not walked;
    # the tree hands one TaskAhead for the tasks of a skill and context, so
    # the tasks are read by how often each one is there (in order of first)
    repeats = ((outlook.ahead, 1), (outlook.later, outlook.missions_ahead))
    counted = [(*_tally(tasks, caches.tallies), n) for tasks, n in repeats]
    arbitrated = sum(n * arbitrated for _, _, arbitrated, n in counted)
    skills = {skill} | {t.skill for _, tasks, _, _ in counted for t in tasks.values()}
    first = {}
    for s in sorted(skills):
        p = model.predict(s, 1)
        first[s] = None if p is None else p.time
    costs = Costs(first, model.slope, factor, switch_in, re_engage, SystemTimes(caches.envelopes))
    practice = future_op = future_sys = 0.0
    rollout: Rollout | None = None
    if settings.practice and any(tasks for tasks, n in repeats if n):
        trials = {s: len(own.get(s, ())) for s in skills}
        rollout = _rollout(costs, outlook, trials, caches, settings.information)
        # each branch is followed by the best of its plans
        after_op, after_sys = (rollout.plans(skill, p) for p in (OPERATOR, SYSTEM))
        future_op, future_sys = best_total(after_op), best_total(after_sys)
        practice = future_sys - future_op
    information = 0.0
    if settings.information:
        this_skill, others, anyway_first = information_parts(
            model, costs, outlook, own, switch_in, excess, caches.places
        )
        if rollout is None:
            information = others + this_skill  # this skill's tasks one by one
        else:
            # this skill's tasks together: what this trial shows of the
            # operator's speed at it, less what the system-now branch finds
            # out anyway before the skill's next task ahead
            learned = max(model.learned_var(skill, skill), anyway_first)
            now = found_out(rollout, skill, OPERATOR, learned, future_op)
            anyway = found_out(rollout, skill, SYSTEM, anyway_first, future_sys)
            information = others + now - anyway
    return _Ahead(future_op, future_sys, practice, information, arbitrated)


def _choice(e_t_r: float, cost: float, benefit: float) -> tuple[Performer, str]:
    """Operator when the system has no attempt left or the benefit of
    asking exceeds its cost (Eq 1's comparison), with the reason."""
    if math.isinf(e_t_r):
        return OPERATOR, "lookahead: the system has no attempt left"
    if ask_operator(cost, benefit):
        return OPERATOR, f"lookahead: benefit {benefit:.2f} > cost {cost:.2f}"
    return SYSTEM, f"lookahead: benefit {benefit:.2f} <= cost {cost:.2f}"


def decide_lookahead(
    settings: LookaheadSettings,
    decision: Decision,
    *,
    failures: int,
    system: SystemModel,
    outlook: Outlook,
    last: Performer,
    switch_in: float,
    re_engage: float,
    caches: LookaheadCaches | None = None,
) -> Decision:
    """The lookahead's choice, filled into `decision` (the paper's estimates
    already blank): every term in `decision.lookahead`. `caches`: what the
    policy keeps of what its decisions derive (None: nothing kept)."""
    caches = LookaheadCaches() if caches is None else caches
    skill = outlook.skill
    own, model = fitted_model(outlook, settings.transfer, caches, settings.model)
    j = len(own.get(skill, ()))
    pred = model.predict(skill, j + 1)
    if pred is None:
        return replace(decision, reason="lookahead: no level for this skill: system acts")
    fatigue = (fit_fatigue(model, outlook, settings.model, caches.residuals) if settings.fatigue
               else Fatigue(0.0, 0.0, 0, 0.0))  # fmt: skip
    factor = fatigue.factor
    if not settings.handoff:
        switch_in = re_engage = 0.0
    wait = outlook.wait if settings.handoff else 0.0
    human = pred.time * factor
    estimate = system.expected_time(failures, human + switch_in)
    system_now, handoff_at = estimate.time, estimate.handoff_at
    now_switch_in = switch_in if last is SYSTEM else 0.0
    now_re_engage = re_engage if last is OPERATOR else 0.0
    e_t_h = human + now_switch_in + wait
    e_t_r = system_now + now_re_engage
    ahead = _value_ahead(settings, model, outlook, own, caches, factor, switch_in, re_engage,
                         e_t_h - e_t_r)  # fmt: skip
    practice, information = ahead.practice, ahead.information
    cost = e_t_h + ahead.future_op - information
    benefit = e_t_r + ahead.future_sys
    terms = {
        "model_time": pred.time,
        "predictive_sd": pred.sd,
        "operator_factor": math.exp(model.factor),
        "learning_slope": model.slope,
        "practice_value": practice,
        "information_value": information,
        "fatigue_factor": factor,
        "recent_work": fatigue.work,
        "expected_wait": wait,
        "tasks_ahead": float(ahead.arbitrated),
    }
    choice, reason = _choice(e_t_r, cost, benefit)
    # What the choice is expected to save over the myopic one on this model
    # (this trial's times alone): the evaluation sets it against what was saved.
    myopic = OPERATOR if math.isinf(e_t_r) or ask_operator(e_t_h, e_t_r) else SYSTEM
    terms["expected_saving"] = 0.0 if choice is myopic else abs(benefit - cost)
    deadline = math.inf
    if settings.takeback and choice is OPERATOR and not math.isinf(e_t_r):
        # Cut the trial once finishing it is expected to cost more than
        # handing it back (the system goes on with its failures, after a
        # re-engage) and losing what the trial was worth beyond its time.
        deadline = take_back_after(human, pred.sd * factor,
                                   system_now + re_engage + practice + information)  # fmt: skip
    terms["take_back_after"] = deadline
    return replace(
        decision,
        choice=choice,
        reason=reason,
        e_t_r=e_t_r, handoff_at=handoff_at, e_t_h=e_t_h, predictor=pred.source,
        cost=cost, benefit=benefit, system_repair=None, human_repair=0.0,
        switch_in=now_switch_in, re_engage=now_re_engage,
        prediction=pred.time,
        take_back_after=None if math.isinf(deadline) else deadline,
        lookahead=terms,
    )

