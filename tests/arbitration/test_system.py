"""The system model (Eq 2-6) against MODEL.md's worked example, hand
computations and properties checked against an independent recursion."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from arbitration.system import Attempt, SystemModel

EXAMPLE = [
    Attempt(0, True, 30),
    Attempt(0, True, 34),
    Attempt(0, False, 20),
    Attempt(1, True, 40),
    Attempt(1, False, 16),
]


def test_worked_example():
    model = SystemModel.from_attempts(EXAMPLE)
    assert model.d == 1
    g0, g1, g2 = model.groups
    assert (g0.p, g0.s, g0.f) == pytest.approx((2 / 3, 32, 20))
    assert (g1.p, g1.s, g1.f) == pytest.approx((1 / 2, 40, 16))
    assert g2.source == 1 and (g2.p, g2.s, g2.f) == (g1.p, g1.s, g1.f)
    assert [model.plan_time(0, 60, h) for h in (1, 2, 3)] == pytest.approx([48.0, 47.333333, 47.0])
    estimate = model.expected_time(0, 60)
    assert estimate.time == pytest.approx(47.0)
    assert estimate.handoff_at == 3


def test_after_failures_the_range_starts_at_f_plus_one():
    model = SystemModel.from_attempts(EXAMPLE)
    # f = 1: h in {2, 3}; h = 2 gives 20 + 0.5*(16 + 60) = 58, h = 3 gives 57.
    estimate = model.expected_time(1, 60)
    assert estimate.time == pytest.approx(57.0) and estimate.handoff_at == 3
    # f = 2 = d + 1: only h = 3, group 2 borrowing group 1: 58.
    assert model.expected_time(2, 60).time == pytest.approx(58.0)
    # f = d + 2: no attempt left.
    none_left = model.expected_time(3, 60)
    assert math.isinf(none_left.time) and none_left.handoff_at is None


def test_ties_go_to_the_smallest_handoff():
    # A certain success: every plan takes 10 s.
    model = SystemModel.from_attempts([Attempt(0, True, 10), Attempt(1, True, 10)])
    assert model.expected_time(0, 99).handoff_at == 1


def test_gaps_borrow_from_the_nearest_lower_group():
    attempts = [Attempt(0, False, 5), Attempt(0, True, 9), Attempt(2, True, 50)]
    model = SystemModel.from_attempts(attempts)
    assert [g.source for g in model.groups] == [0, 0, 2, 2]
    assert model.groups[1].p == model.groups[0].p


def test_missing_group_zero_borrows_upwards():
    model = SystemModel.from_attempts([Attempt(1, True, 12)])
    assert [g.source for g in model.groups] == [1, 1, 1]


def test_repair_exposure_by_hand():
    attempts = [
        Attempt(0, True, 30),
        Attempt(0, False, 20, catastrophic=True),
        Attempt(0, False, 20),
        Attempt(0, True, 30),
    ]
    model = SystemModel.from_attempts(attempts)  # p0 = 1/2, k0 = 1/4, d = 0
    estimate = model.expected_time(0, human_time=1000.0, human_repair=0.1)
    assert estimate.handoff_at == 2  # trying twice beats a 1000 s operator
    # C_2(0) = k0 + (1 - p0) * (k1 + (1 - p1) * C_H) with group 1 = group 0
    assert estimate.repair == pytest.approx(0.25 + 0.5 * (0.25 + 0.5 * 0.1))


def test_a_certain_success_ignores_an_infinite_operator():
    model = SystemModel.from_attempts([Attempt(0, True, 8)])
    assert model.expected_time(0, math.inf).time == 8


def test_an_attempt_from_its_recorded_outcome():
    assert Attempt.from_outcome(2, "success", 4.5) == Attempt(2, True, 4.5, False)
    assert Attempt.from_outcome(0, "failure", 1.0) == Attempt(0, False, 1.0, False)
    assert Attempt.from_outcome(1, "catastrophic", 3.0) == Attempt(1, False, 3.0, True)
    with pytest.raises(ValueError, match="outcome must be 'success', 'failure' or 'catastrophic'"):
        Attempt.from_outcome(0, "Success", 1.0)
    with pytest.raises(ValueError, match="duration must not be negative"):
        Attempt.from_outcome(0, "failure", -1.0)


def test_bad_input():
    with pytest.raises(ValueError, match="no recorded attempts"):
        SystemModel.from_attempts([])
    with pytest.raises(ValueError, match="duration must not be negative"):
        Attempt(0, True, -1)
    with pytest.raises(ValueError, match="duration must be finite"):
        Attempt(0, True, float("nan"))
    with pytest.raises(ValueError, match="failures_before must not be negative"):
        Attempt(-1, True, 3)
    with pytest.raises(ValueError, match="both a success and a catastrophic"):
        Attempt(0, True, 3, catastrophic=True)
    with pytest.raises(ValueError, match=r"attempts\[1\] must be an Attempt"):
        SystemModel.from_attempts([Attempt(0, True, 1), (0, True, 1)])
    model = SystemModel.from_attempts(EXAMPLE)
    with pytest.raises(ValueError, match="human_time must be a non-negative number"):
        model.expected_time(0, float("nan"))
    with pytest.raises(ValueError, match="failures must not be negative"):
        model.expected_time(-1, 60)
    with pytest.raises(ValueError, match=r"handoff_at must be in 1\.\.3"):
        model.plan_time(0, 60, 4)


# --- properties, against an independent transcription of Eq 2 ---------------

attempts_st = st.lists(
    st.builds(
        Attempt,
        failures_before=st.integers(0, 5),
        success=st.booleans(),
        duration=st.floats(0.1, 200, allow_nan=False),
    ),
    min_size=1,
    max_size=40,
)


def reference_plan(attempts, f, h, human_time):
    """Eq 2-4 read straight from MODEL.md, recursively, without the class."""
    groups = {}
    for a in attempts:
        groups.setdefault(a.failures_before, []).append(a)
    d = max(groups)

    def stats(i):
        lower = [g for g in groups if g <= min(i, d)]
        data = groups[max(lower)] if lower else groups[min(groups)]
        wins = [a.duration for a in data if a.success]
        losses = [a.duration for a in data if not a.success]
        p = len(wins) / len(data)
        s = sum(wins) / len(wins) if wins else 0.0
        fl = sum(losses) / len(losses) if losses else 0.0
        return p, s, fl

    def e(i):
        if i == h:
            return human_time
        p, s, fl = stats(i)
        return p * s + (1 - p) * (fl + e(i + 1))

    return e(f), d


@given(attempts_st, st.floats(1, 500), st.integers(0, 3))
def test_expected_time_is_the_best_single_plan(attempts, human_time, f):
    model = SystemModel.from_attempts(attempts)
    estimate = model.expected_time(f, human_time)
    _, d = reference_plan(attempts, 0, 1, human_time)
    if f >= d + 2:
        assert math.isinf(estimate.time)
        return
    plans = {h: reference_plan(attempts, f, h, human_time)[0] for h in range(f + 1, d + 3)}
    best = min(plans.values())
    assert estimate.time == pytest.approx(best, rel=1e-9)
    assert estimate.handoff_at == min(h for h, v in plans.items() if v <= best * (1 + 1e-12))


@given(attempts_st, st.floats(1, 500), st.floats(0, 1), st.integers(0, 3))
def test_never_rises_when_the_operator_gets_faster(attempts, human_time, shrink, f):
    model = SystemModel.from_attempts(attempts)
    slower = model.expected_time(f, human_time).time
    faster = model.expected_time(f, human_time * shrink).time
    assert faster <= slower + 1e-9


@given(attempts_st, st.floats(1, 500))
def test_bounded_by_handing_off_after_one_attempt(attempts, human_time):
    model = SystemModel.from_attempts(attempts)
    assert model.expected_time(0, human_time).time <= model.plan_time(0, human_time, 1) + 1e-9


ATTEMPTS = st.lists(
    st.builds(
        lambda i, outcome, d: Attempt.from_outcome(i, outcome, d),
        st.integers(0, 4),
        st.sampled_from(["success", "failure", "catastrophic"]),
        st.floats(0.1, 100.0),
    ),
    min_size=1,
    max_size=40,
)


@given(ATTEMPTS, ATTEMPTS)
def test_a_grown_model_is_the_model_built_from_all_its_attempts(first, more):
    grown = SystemModel.from_attempts(first).with_attempts(more)
    assert grown.groups == SystemModel.from_attempts(first + more).groups  # the same floats
