"""Eq 1's decision rule (arbitration/cost.py): ask the operator only when the
benefit is strictly greater than the cost; a tie stays with the system."""

import math

from arbitration.cost import ask_operator
from arbitration.human import HumanHistory
from arbitration.policies import Situation, get_policy
from arbitration.system import Attempt, SystemModel


def test_ask_only_when_the_benefit_is_strictly_greater():
    assert ask_operator(40.0, 40.5) is True
    assert ask_operator(40.0, 40.0) is False  # a tie stays with the system
    assert ask_operator(0.0, 0.0) is False
    assert ask_operator(40.5, 40.0) is False
    assert ask_operator(math.inf, math.inf) is False  # undefined: the system
    assert ask_operator(10.0, math.inf) is True


def test_principled_keeps_the_system_when_n_equals_its_expected_time():
    # A system that always succeeds in 40 s: E(t_r) = 40 whatever the hand-off
    # costs. One trial of 40 s: N(1) = 40, the mean. So cost == benefit exactly.
    system = SystemModel.from_attempts([Attempt(0, True, 40.0), Attempt(0, True, 40.0)])
    tie = Situation(0, system, HumanHistory.from_times([40.0]))
    # the two baselines say what the system's and the operator's choice are
    the_system = get_policy("autonomous").decide(tie).choice
    the_operator = get_policy("operator").decide(tie).choice
    assert the_system != the_operator
    decision = get_policy("principled").decide(tie)
    assert (decision.e_t_h, decision.e_t_r) == (40.0, 40.0)
    assert decision.cost == decision.benefit == 40.0
    assert decision.choice == the_system
    # one second faster and the operator is asked: the tie is what decides
    faster = Situation(0, system, HumanHistory.from_times([39.0]))
    assert get_policy("principled").decide(faster).choice == the_operator
