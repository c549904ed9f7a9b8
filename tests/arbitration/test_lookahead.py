"""The lookahead policy (arbitration.lookahead, docs/lookahead.md): its
settings, the trial-time model with skill transfer, practice, information,
hand-off costs and the queue, fatigue, and the worked example of the docs."""

import math

import pytest

from arbitration.handoff import SwitchCosts
from arbitration.human import HumanHistory, HumanTrial
from arbitration.lookahead import (
    LookaheadSettings,
    Outlook,
    TaskAhead,
    TrialTimeModel,
    WorkSpan,
    fit_fatigue,
    improvement,
    recent_work,
)
from arbitration.policies import Situation, get_policy
from arbitration.system import Attempt, SystemModel

# MODEL.md's worked example of the system model: E(t_r) = 47.0 at H = 60.
SYSTEM = SystemModel.from_attempts(
    [Attempt(0, True, 30), Attempt(0, True, 34), Attempt(0, False, 20),
     Attempt(1, True, 40), Attempt(1, False, 16)]
)  # fmt: skip
DOCK, ACQUIRE = "manipulator.dock", "eye.acquire"
PRIORS = {DOCK: 60.0, ACQUIRE: 20.0}


def example(
    acquire=(12.0, 11.0), name="lookahead", wait=0.0, ahead=None, work=(), now=0.0, more=None
):
    """docs/lookahead.md's worked example: an operator who has done two
    acquisitions (12 s, 11 s) and never docked; the dock at hand and two
    more ahead, then an acquisition; the mission's priors 60 s and 20 s;
    switch-in 5 s, re-engage 3 s; the system has made the agent's last
    attempt."""
    histories = {ACQUIRE: HumanHistory.from_times(acquire), DOCK: HumanHistory()}
    histories.update(more or {})
    if ahead is None:
        ahead = (TaskAhead(DOCK, SYSTEM), TaskAhead(DOCK, SYSTEM), TaskAhead(ACQUIRE, SYSTEM))
    outlook = Outlook(DOCK, ahead, histories, {}, PRIORS, now=now, work=tuple(work), wait=wait)
    situation = Situation(
        0, SYSTEM, histories[DOCK], PRIORS[DOCK], switch=SwitchCosts(5.0, 3.0), outlook=outlook
    )
    return get_policy(name).decide(situation)


def test_settings_switch_parts_off_by_name():
    assert LookaheadSettings.parse("lookahead") == LookaheadSettings()
    some = LookaheadSettings.parse("lookahead:no-practice+no-fatigue")
    assert (some.practice, some.fatigue, some.transfer) == (False, False, True)
    with pytest.raises(ValueError, match=r"unknown setting 'no-luck'.*no-transfer"):
        get_policy("lookahead:no-luck")
    with pytest.raises(ValueError, match="given twice"):
        get_policy("lookahead:no-practice+no-practice")
    with pytest.raises(ValueError, match="unknown setting 'practice'"):
        get_policy("lookahead:practice")
    assert get_policy("lookahead:no-information").name == "lookahead:no-information"
    assert get_policy("lookahead").needs_outlook and not get_policy("principled").needs_outlook


def test_the_worked_example_of_the_docs():
    # Every figure here is quoted in docs/lookahead.md.
    paper = example(name="principled")
    assert paper.choice == "system" and paper.lookahead is None
    assert paper.e_t_h == pytest.approx(65.0) and paper.e_t_r == pytest.approx(47.42, abs=0.01)
    model = TrialTimeModel({ACQUIRE: (12.0, 11.0)}, {}, PRIORS)
    assert model.slope == pytest.approx(-0.281, abs=5e-4)
    assert math.sqrt(model.noise_var) == pytest.approx(0.226, abs=5e-4)
    assert math.exp(model.factor) == pytest.approx(0.866, abs=5e-4)
    d = example()
    terms = d.lookahead
    assert d.choice == "operator" and d.predictor == "transfer"
    assert terms["model_time"] == pytest.approx(47.09, abs=0.01)
    assert terms["predictive_sd"] == pytest.approx(18.47, abs=0.01)
    assert d.e_t_h == pytest.approx(52.09, abs=0.01)  # 47.09 + switch-in 5
    assert d.e_t_r == pytest.approx(45.36, abs=0.01)
    assert terms["practice_value"] == pytest.approx(17.41, abs=0.01)
    assert terms["information_value"] == pytest.approx(7.53, abs=0.01)
    assert d.cost == pytest.approx(117.88, abs=0.01)
    assert d.benefit == pytest.approx(136.09, abs=0.01)
    myopic = example(name="lookahead:no-practice+no-information")
    assert myopic.choice == "system"  # 52.09 > 45.36: the paper's comparison on the new model
    assert example(name="lookahead:no-transfer").lookahead["model_time"] == pytest.approx(60.0)


def test_an_unseen_skill_is_predicted_from_the_operators_other_skills():
    fast = example(acquire=(8.0, 7.5, 7.0)).lookahead
    slow = example(acquire=(40.0, 38.0, 35.0)).lookahead
    unknown = example(acquire=()).lookahead
    assert fast["model_time"] < unknown["model_time"] < slow["model_time"]
    assert unknown["model_time"] == pytest.approx(60.0)  # the prior, for nobody known
    assert fast["operator_factor"] < 1.0 < slow["operator_factor"]
    # knowing more of the operator narrows the prediction
    assert fast["predictive_sd"] / fast["model_time"] < (
        unknown["predictive_sd"] / unknown["model_time"]
    )


def test_other_operators_replace_the_missions_prior():
    mine = {ACQUIRE: (12.0,)}
    alone = TrialTimeModel(mine, {}, PRIORS)
    crowd = TrialTimeModel(mine, {DOCK: ((30.0, 28.0), (34.0, 30.0))}, PRIORS)
    assert alone.predict(DOCK, 1).time > crowd.predict(DOCK, 1).time
    # no prior and no one else: no level for the skill
    assert TrialTimeModel(mine, {}, {}).predict(DOCK, 1) is None


def test_practice_is_worth_more_with_more_tasks_ahead():
    one = example(ahead=(TaskAhead(DOCK, SYSTEM),)).lookahead["practice_value"]
    three = example(ahead=(TaskAhead(DOCK, SYSTEM),) * 3).lookahead["practice_value"]
    none = example(ahead=()).lookahead["practice_value"]
    assert none == 0.0 and 0.0 < one < three


def test_information_is_worth_something_only_while_the_speed_is_uncertain():
    assert improvement(50.0, 60.0, 0.0) == 0.0
    assert improvement(50.0, 60.0, 0.3) > improvement(50.0, 60.0, 0.05) > 0.0
    unsure = example(acquire=()).lookahead["information_value"]
    sure = example(acquire=(12.0,) * 30).lookahead["information_value"]
    assert unsure > sure >= 0.0
    assert example(name="lookahead:no-information").lookahead["information_value"] == 0.0


def test_a_busy_operator_costs_the_wait_unless_hand_offs_are_off():
    free, busy = example(), example(wait=40.0)
    assert busy.e_t_h == pytest.approx(free.e_t_h + 40.0)
    assert busy.lookahead["expected_wait"] == 40.0
    off = example(wait=40.0, name="lookahead:no-handoff")
    assert off.e_t_h == pytest.approx(off.lookahead["model_time"]) and off.switch_in == 0.0


def test_recent_work_rises_with_work_and_falls_with_rest():
    assert recent_work([], 100.0) == 0.0
    span = [WorkSpan(DOCK, 0.0, 300.0, 30.0)]
    assert recent_work(span, 300.0) == pytest.approx(1 - math.exp(-1))
    assert recent_work(span, 600.0) == pytest.approx((1 - math.exp(-1)) * math.exp(-1))
    assert recent_work(span, 150.0) == pytest.approx(1 - math.exp(-0.5))


def _tired_history(alpha, skill=ACQUIRE):
    """Twelve trials of `skill` in a run, 12 s rested, the first six back to
    back, then with rests of 200 s; each slower by 1 + alpha*W."""
    work, times, t = [], [], 0.0
    for n in range(12):
        w = recent_work(work, t)
        time = 12.0 * (1.0 + alpha * w) * (1.0 + 0.02 * ((-1) ** n))
        work.append(WorkSpan(skill, t, time, time))
        times.append(time)
        t += time + (0.0 if n < 6 else 200.0)
    return work, times, t


@pytest.mark.parametrize("alpha", [0.0, 1.5])
def test_fatigue_is_fitted_from_the_residuals_of_this_runs_trials(alpha):
    work, times, now = _tired_history(alpha)
    histories = {ACQUIRE: HumanHistory(tuple(HumanTrial(x) for x in times)), DOCK: HumanHistory()}
    model = TrialTimeModel({ACQUIRE: tuple(times)}, {}, PRIORS)
    outlook = Outlook(ACQUIRE, (), histories, {}, PRIORS, now=now, work=tuple(work))
    fatigue = fit_fatigue(model, outlook)
    if alpha == 0.0:
        assert fatigue.alpha == 0.0 and fatigue.factor == 1.0
    else:
        assert fatigue.alpha > 0.5 and fatigue.factor > 1.0 and fatigue.trials == 12


def test_a_tired_operator_is_spared_where_they_are_only_a_little_better():
    brace = "crane.brace"
    work, times, _ = _tired_history(1.5, brace)
    now = work[-1].start + work[-1].duration  # just after the last trial
    more = {brace: HumanHistory.from_times(times)}
    myopic = "lookahead:no-practice+no-information"
    fast = (9.0, 8.5)  # acquisitions: a little better than the system at docking
    fresh = example(fast, myopic, now=now, more=more)  # the same trials, their times unknown
    tired = example(fast, myopic, work=work, now=now, more=more)
    assert fresh.lookahead["fatigue_factor"] == 1.0
    factor = tired.lookahead["fatigue_factor"]
    assert factor > 1.2
    # the factor multiplies the model's time; the switch-in (5 s) is added after
    assert tired.e_t_h == pytest.approx(tired.lookahead["model_time"] * factor + 5.0)
    assert fresh.choice == "operator" and tired.choice == "system"


def test_without_the_system_model_or_the_outlook():
    histories = {DOCK: HumanHistory()}
    no_system = Situation(0, None, histories[DOCK], 60.0, outlook=Outlook(DOCK))
    assert get_policy("lookahead").decide(no_system).choice == "system"
    with pytest.raises(ValueError, match="needs the outlook"):
        get_policy("lookahead").decide(Situation(0, SYSTEM, histories[DOCK], 60.0))
    spent = Situation(SYSTEM.d + 2, SYSTEM, histories[DOCK], 60.0, outlook=Outlook(DOCK))
    assert get_policy("lookahead").decide(spent).choice == "operator"
