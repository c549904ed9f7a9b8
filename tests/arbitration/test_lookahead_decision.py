"""The lookahead's decision record (arbitration/lookahead/decision.py) field
by field: the deadline read back from the terms it logs, the fatigue part
off, the expected saving where the choice is the myopic one, a skill with
no level or no attempt left, and the edges of `take_back_after`. Each test pins a line the
mutation run (`make mutation`) found no test of tests/arbitration/ held."""

from __future__ import annotations

import math

import pytest

from arbitration import lookahead
from arbitration.handoff import SwitchCosts
from arbitration.human import HumanHistory
from arbitration.lookahead import LookaheadSettings, Outlook, TaskAhead
from arbitration.performer import Performer
from arbitration.policies import Situation, get_policy
from tests.arbitration.test_lookahead import DOCK, PRIORS, SYSTEM, _tired_history, example

BRACE = "crane.brace"


def _tired(name="lookahead"):
    """The worked example with a tired operator quick at acquisitions:
    twelve braces of this run, just done (the fatigue factor above 1)."""
    work, times, _ = _tired_history(1.5, BRACE)
    now = work[-1].start + work[-1].duration
    more = {BRACE: HumanHistory.from_times(times)}
    return example(acquire=(5.0, 4.5), name=name, work=work, now=now, more=more)


def test_the_deadline_is_take_back_after_of_the_terms_the_decision_logs():
    d = _tired()
    terms = d.lookahead
    factor = terms["fatigue_factor"]
    assert factor > 1.2 and d.choice is Performer.OPERATOR
    # the system made the agent's last attempt: no re-engage now, but 3 s to
    # hand the task back to it after the operator's trial is cut
    assert d.re_engage == 0.0
    threshold = d.e_t_r + 3.0 + terms["practice_value"] + terms["information_value"]
    human, sd = terms["model_time"] * factor, terms["predictive_sd"] * factor
    assert d.take_back_after == lookahead.take_back_after(human, sd, threshold)
    # every part of the threshold moves the deadline the way it should
    assert lookahead.take_back_after(human, sd, threshold - 3.0) < d.take_back_after
    assert lookahead.take_back_after(human, sd / factor, threshold) != d.take_back_after


def test_with_fatigue_off_the_factor_is_one_and_no_work_is_counted():
    d = _tired("lookahead:no-fatigue")
    assert d.lookahead["fatigue_factor"] == 1.0 and d.lookahead["recent_work"] == 0.0
    assert _tired().lookahead["recent_work"] > 0.0


def test_the_decision_carries_the_estimates_it_was_made_on():
    d = example()
    assert d.prediction == d.lookahead["model_time"] and d.predictor == "transfer"
    assert d.human_repair == 0.0 and d.system_repair is None
    # the hand-off point is Eq 6's for H = E(t_h) less the switch-in
    estimate = SYSTEM.expected_time(0, d.e_t_h)
    assert d.handoff_at == estimate.handoff_at and d.e_t_r == estimate.time
    assert d.reason == f"lookahead: benefit {d.benefit:.2f} > cost {d.cost:.2f}"


def test_a_choice_the_myopic_rule_makes_too_expects_no_saving():
    fast = example(acquire=(3.0, 2.8))  # fast enough that E(t_h) < E(t_r) for the dock
    assert fast.e_t_h < fast.e_t_r and fast.choice is Performer.OPERATOR
    assert fast.lookahead["expected_saving"] == 0.0
    trained = example()  # asked on practice and information alone
    assert trained.e_t_h > trained.e_t_r and trained.choice is Performer.OPERATOR
    assert trained.lookahead["expected_saving"] == pytest.approx(trained.benefit - trained.cost)


def _situation(skill, priors, failures=0):
    histories = {skill: HumanHistory()}
    outlook = Outlook(skill, (TaskAhead(skill, SYSTEM),), histories, {}, priors)
    return Situation(failures, SYSTEM, histories[skill], priors.get(skill),
                     switch=SwitchCosts(5.0, 3.0), outlook=outlook)  # fmt: skip


def test_a_skill_with_no_level_leaves_the_decision_to_the_system():
    decided = get_policy("lookahead").decide(_situation("crane.release", {}))  # nothing known
    assert decided.reason == "lookahead: no level for this skill: system acts"
    assert decided.choice is Performer.SYSTEM and decided.lookahead is None


def test_a_system_with_no_attempt_left_hands_the_task_over():
    # the example's system model has data for 0 and 1 failures (d = 1): none after 3
    situation = _situation(DOCK, PRIORS, failures=3)
    blank = get_policy("lookahead").decide(situation)  # the policy stops before the model
    assert blank.reason == "system has no attempt left" and blank.lookahead is None
    decided = lookahead.decide_lookahead(
        LookaheadSettings(), blank, failures=3, system=SYSTEM, outlook=situation.outlook,
        last=Performer.SYSTEM, switch_in=5.0, re_engage=3.0,
    )  # fmt: skip
    assert math.isinf(decided.e_t_r) and decided.choice is Performer.OPERATOR
    assert decided.reason == "lookahead: the system has no attempt left"
    assert decided.lookahead["expected_saving"] == 0.0  # the myopic rule asks too
    assert decided.take_back_after is None  # nothing to hand back to


@pytest.mark.parametrize("mean, sd, threshold", [(0.5, 0.4, 2.0), (60.0, 30.0, 70.0),
                                                 (0.9, 0.8, 1.0), (60.0, 45.0, 0.5)])  # fmt: skip
def test_take_back_after_works_at_any_scale(mean, sd, threshold):
    """Small means, spreads and thresholds (below one second) are no edge:
    the deadline is the least working time whose expected rest reaches the
    threshold (the rest by scipy's quadrature, not the code's formula)."""
    from scipy import stats

    deadline = lookahead.take_back_after(mean, sd, threshold)
    log_var = math.log1p((sd / mean) ** 2)
    t = stats.lognorm(s=math.sqrt(log_var), scale=mean * math.exp(-log_var / 2))

    def rest(d):  # E[T - d | T > d]
        return t.expect(lambda x: x - d, lb=d, conditional=True)

    if threshold < mean:  # handing back is cheap from the start: cut at once
        assert deadline < 1e-9 * mean
        return
    assert math.isfinite(deadline) and deadline > mean
    assert rest(deadline) == pytest.approx(threshold, rel=1e-4)
    assert rest(0.99 * deadline) < threshold


def test_take_back_after_never_for_no_threshold_or_no_spread():
    assert lookahead.take_back_after(60.0, 30.0, 0.0) == math.inf
    assert lookahead.take_back_after(60.0, 30.0, -1.0) == math.inf
    assert lookahead.take_back_after(0.0, 30.0, 100.0) == math.inf
    assert lookahead.take_back_after(60.0, 0.0, 100.0) == math.inf
