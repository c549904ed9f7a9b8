"""What a change of performer costs, and Eq 1 with it, checked by hand on
docs/model.md's worked system model (p0 = 2/3, s0 = 32, f0 = 20; p1 = 1/2,
s1 = 40, f1 = 16; d = 1)."""

import math

import pytest

from arbitration.handoff import FREE, SwitchCosts
from arbitration.human import HumanHistory
from arbitration.performer import Performer
from arbitration.policies import Situation, get_policy
from arbitration.system import Attempt, SystemModel

SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR
MODEL = SystemModel.from_attempts(
    [Attempt(0, True, 30), Attempt(0, True, 34), Attempt(0, False, 20),
     Attempt(1, True, 40), Attempt(1, False, 16)]
)  # fmt: skip


def at(failures, switch=FREE, last=SYSTEM, prior=50.0):
    """A decision point with N(j) = `prior` (no trials yet)."""
    return Situation(failures, MODEL, HumanHistory(), prior=prior, switch=switch, last=last)


def test_a_change_of_performer_pays_and_a_continuation_does_not():
    costs = SwitchCosts(switch_in=8.0, re_engage=3.0)
    assert costs.wait(OPERATOR, last=SYSTEM) == 8.0
    assert costs.wait(SYSTEM, last=OPERATOR) == 3.0
    assert costs.wait(OPERATOR, last=OPERATOR) == 0.0
    assert costs.wait(SYSTEM, last=SYSTEM) == 0.0
    assert FREE.wait(OPERATOR, last=SYSTEM) == 0.0
    with pytest.raises(ValueError, match="switch_in"):
        SwitchCosts(switch_in=-1.0)
    with pytest.raises(ValueError, match="re_engage"):
        SwitchCosts(re_engage=math.inf)


def test_the_switch_in_can_turn_a_request_into_autonomy():
    # f = 1, N = 50. Free: H = 50, E(t_r|1) = min(h=2: 20 + (16 + 50)/2 = 53,
    # h=3: 20 + (16 + 53)/2 = 54.5) = 53 > 50: ask the operator.
    policy = get_policy("principled")
    free = policy.decide(at(1))
    assert (free.choice, free.e_t_h, free.e_t_r, free.handoff_at) == (OPERATOR, 50.0, 53.0, 2)
    assert (free.switch_in, free.re_engage) == (0.0, 0.0)
    # Switch-in 10 s after the system's failure: E(t_h) = 50 + 10 = 60, and a
    # later hand-off pays it too, H = 60: h=2: 20 + 38 = 58, h=3: 20 + (16 + 58)/2
    # = 57. 57 < 60: the system goes on.
    paid = policy.decide(at(1, SwitchCosts(switch_in=10.0)))
    assert paid.choice == SYSTEM
    assert paid.e_t_h == pytest.approx(60.0)
    assert paid.e_t_r == pytest.approx(57.0) and paid.handoff_at == 3
    assert (paid.switch_in, paid.re_engage) == (10.0, 0.0)
    assert (paid.cost, paid.benefit) == (pytest.approx(60.0), pytest.approx(57.0))


def test_the_re_engage_can_keep_the_task_with_the_operator():
    # f = 0, N = 50, H = 50: h=1: 2/3*32 + (20 + 50)/3 = 44.667 (h=2: 45.667,
    # h=3: 46.167). Free, 44.667 < 50: the system.
    policy = get_policy("principled")
    assert policy.decide(at(0, last=OPERATOR)).choice == SYSTEM
    # The operator made the agent's last attempt: the system first re-engages
    # (6 s), and the operator, already at the controls, pays no switch-in.
    stay = policy.decide(at(0, SwitchCosts(switch_in=10.0, re_engage=6.0), last=OPERATOR))
    assert stay.choice == OPERATOR
    # H = 60 inside the model (a later hand-off pays the switch-in): h=1:
    # 21.333 + 80/3 = 48.0, h=2: 47.333, h=3: 47.0 (docs/model.md's example), + 6.
    assert stay.e_t_r == pytest.approx(47.0 + 6.0) and stay.handoff_at == 3
    assert stay.e_t_h == pytest.approx(50.0)
    assert (stay.switch_in, stay.re_engage) == (0.0, 6.0)


def test_full_prices_the_re_engage_after_a_take_back():
    # c = 2, no trials: P_to = 1/2, P(S) = 1, so E_h = N/2 + (c*N + E_r)/2.
    # Inside the system model E_r = 0: 25 + 50 = 75, and the hand-off pays the
    # switch-in: H = 85. E(t_r|0): h=1: 21.333 + 105/3 = 56.333; h=2: E(1) =
    # 20 + 101/2 = 70.5, 21.333 + 90.5/3 = 51.5; h=3: E(1) = 20 + (16 + 70.5)/2
    # = 63.25, 21.333 + 83.25/3 = 49.083.
    policy = get_policy("full", take_back=2.0)
    costs = SwitchCosts(switch_in=10.0, re_engage=6.0)
    decision = policy.decide(at(0, costs, last=OPERATOR))
    e_r = 64 / 3 + 83.25 / 3
    assert decision.handoff_at == 3
    assert decision.e_t_r == pytest.approx(e_r + 6.0)  # the system acts after the operator
    # Asked now (no switch-in: the operator has the agent), a take-back hands
    # it to a system that first re-engages: 25 + (100 + E_r + 6)/2.
    assert decision.e_t_h == pytest.approx(25 + (100 + e_r + 6.0) / 2)
    assert decision.choice == SYSTEM


def test_the_oracle_adds_the_same_costs():
    from arbitration.policies import GroundTruth

    truth = GroundTruth(50.0, MODEL)
    situation = Situation(
        1, MODEL, HumanHistory(), prior=50.0, truth=truth, switch=SwitchCosts(switch_in=10.0)
    )
    decision = get_policy("oracle").decide(situation)
    assert decision.e_t_h == pytest.approx(60.0) and decision.e_t_r == pytest.approx(57.0)
    assert decision.choice == SYSTEM


def test_a_situation_refuses_what_is_not_a_cost_or_a_performer():
    with pytest.raises(ValueError, match="switch"):
        Situation(0, MODEL, HumanHistory(), switch=(1.0, 2.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="last"):
        Situation(0, MODEL, HumanHistory(), last="operator")  # type: ignore[arg-type]
