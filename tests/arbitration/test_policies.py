"""Policies: the implemented rule N < E(t_r), Eq 1 with prices, baselines,
fallbacks, and names."""

import dataclasses
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from arbitration.cost import Prices, cost_benefit
from arbitration.human import HumanHistory
from arbitration.learning import predict_next
from arbitration.policies import Situation, get_policy
from arbitration.system import Attempt, SystemModel

SYSTEM = SystemModel.from_attempts(
    [Attempt(0, True, 30), Attempt(0, True, 34), Attempt(0, False, 20),
     Attempt(1, True, 40), Attempt(1, False, 16)]
)  # fmt: skip
LOG_FIELDS = {"failures", "trials", "e_t_r", "handoff_at", "e_t_h", "predictor", "cost",
              "benefit", "choice"}  # fmt: skip


def situation(times, failures=0, system=SYSTEM, prior=None, attempts=()):
    trials = HumanHistory.from_times(times).trials
    return Situation(failures, system, HumanHistory(trials, attempts), prior)


def test_principled_asks_when_the_operator_is_faster():
    # E(t_r | f=0, H) with H = N: the operator at 54.3 s loses to the system's 47-ish.
    slow = get_policy("principled").decide(situation([100, 80, 70, 65, 60]))
    assert slow.choice == "system"
    assert slow.e_t_h == pytest.approx(predict_next([100, 80, 70, 65, 60]))
    assert slow.e_t_r == pytest.approx(SYSTEM.expected_time(0, slow.e_t_h).time)
    assert slow.predictor == "log_fit" and slow.trials == 5
    fast = get_policy("principled").decide(situation([20, 22]))
    assert fast.choice == "operator" and fast.e_t_h == 21.0 and fast.predictor == "mean"
    assert {f.name for f in dataclasses.fields(fast)} >= LOG_FIELDS
    assert fast.prediction == fast.e_t_h  # the hand-off keeps the N(j) it was decided on


def test_principled_re_decides_after_failures():
    # N = 54.33: at f = 0 the system is better, at f = 1 the operator is (55.16).
    policy = get_policy("principled")
    assert policy.decide(situation([100, 80, 70, 65, 60], failures=0)).choice == "system"
    after = policy.decide(situation([100, 80, 70, 65, 60], failures=1))
    assert after.choice == "operator" and after.handoff_at == 2


def test_fallbacks():
    policy = get_policy("principled")
    no_system = policy.decide(situation([10], system=None))
    assert no_system.choice == "system" and no_system.e_t_r is None
    assert "calibrate" in no_system.reason
    no_human = policy.decide(situation([]))
    assert no_human.choice == "system" and no_human.e_t_h is None
    assert no_human.predictor == "none"
    assert policy.decide(situation([], prior=5.0)).choice == "operator"
    exhausted = policy.decide(situation([500.0], failures=3))
    assert exhausted.choice == "operator" and "no attempt left" in exhausted.reason
    assert policy.decide(situation([], failures=3)).choice == "operator"


def test_full_prices_change_the_choice():
    fast_operator = situation([20, 22])
    expensive = get_policy("full", prices=Prices(operator=5.0)).decide(fast_operator)
    assert expensive.choice == "system"
    assert expensive.cost == pytest.approx(5 * 21.0)
    risky = SystemModel.from_attempts([Attempt(0, True, 10), Attempt(0, False, 10, True)])
    careful = get_policy("full", prices=Prices(repair=1000.0)).decide(
        situation([40.0], system=risky)
    )
    assert careful.choice == "operator" and careful.system_repair > 0


def test_full_take_back_makes_a_slow_system_worse_for_the_operator():
    s = situation([20, 22])
    plain = get_policy("full").decide(s)
    with_c = get_policy("full", take_back=1.5).decide(s)
    assert with_c.e_t_h > plain.e_t_h


def test_baselines():
    s = situation([20, 22], failures=1)
    assert get_policy("autonomous").decide(s).choice == "system"
    assert get_policy("operator").decide(situation([500.0])).choice == "operator"
    assert get_policy("threshold:1").decide(s).choice == "operator"
    assert get_policy("threshold:2").decide(s).choice == "system"
    assert get_policy("threshold:2").decide(s).e_t_r is not None  # estimates still logged


@pytest.mark.parametrize("name", ["nope", "threshold:", "threshold:-1", "threshold:x", 3])
def test_unknown_policies_list_the_valid_ones(name):
    with pytest.raises(ValueError, match=r"principled|whole number|must be a string"):
        get_policy(name)


def test_unknown_policy_message_lists_names():
    with pytest.raises(ValueError) as info:
        get_policy("principal")
    assert all(n in str(info.value) for n in ("principled", "full", "threshold:K"))


def test_cost_benefit_by_hand():
    prices = Prices(operator=2.0, teleoperated=0.5, autonomous=1.0, repair=100.0)
    cost, benefit = cost_benefit(prices, 10.0, 0.01, 30.0, 0.2)
    assert cost == pytest.approx(2.5 * 10 + 1.0) and benefit == pytest.approx(30 + 20)
    assert cost_benefit(Prices(), math.inf, math.inf, 5.0, 0.0)[0] == math.inf
    with pytest.raises(ValueError, match="price operator must not be negative"):
        Prices(operator=-1)


attempts_st = st.lists(
    st.builds(Attempt, failures_before=st.integers(0, 4), success=st.booleans(),
              duration=st.floats(0.1, 200, allow_nan=False)),
    min_size=1, max_size=30,
)  # fmt: skip


@given(attempts_st, st.lists(st.floats(1, 400), max_size=20), st.integers(0, 4),
       st.one_of(st.none(), st.floats(1, 400)))  # fmt: skip
def test_full_with_default_prices_decides_as_principled(attempts, times, failures, prior):
    s = situation(times, failures, SystemModel.from_attempts(attempts), prior,
                  attempts=(Attempt(0, True, 5.0),))  # fmt: skip
    principled = get_policy("principled").decide(s)
    full = get_policy("full").decide(s)
    assert full.choice == principled.choice
    for key in ("e_t_r", "e_t_h", "handoff_at", "cost", "benefit"):
        a, b = getattr(full, key), getattr(principled, key)
        assert a == b or a == pytest.approx(b, rel=1e-12)


@pytest.mark.parametrize("name", ["", "  ", "lookahead:"])
def test_an_empty_name_or_a_lookahead_colon_without_settings_is_no_policy(name):
    """`--policy ""` ran the mission's own policy; `lookahead:` ran as
    lookahead under a name of its own."""
    with pytest.raises(ValueError, match=r"the policy name is empty|no setting after ':'"):
        get_policy(name)
