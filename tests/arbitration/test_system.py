"""The system model (Eq 2-6) against docs/model.md's worked example, hand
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
    """Eq 2-4 read straight from docs/model.md, recursively, without the class."""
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


# --- a task context's model (beyond the paper): borrowing from the skill ----

CONTEXT = [Attempt(0, True, 10), Attempt(0, False, 4), Attempt(1, True, 12)]
OTHERS = [Attempt(0, True, 20), Attempt(0, True, 30), Attempt(0, False, 6),
          Attempt(1, False, 8, catastrophic=True)]  # fmt: skip


def test_a_context_s_model_by_hand():
    # The skill (all seven): i=0 p 3/5, s 20, f 5; i=1 p 1/2, s 12, f 8, k 1/2.
    # The context: i=0 S10 F4; i=1 S12. With n0 = 2 virtual attempts:
    #   i=0: p = (1 + 2*0.6)/(2 + 2) = 0.55, s = (10 + 1.2*20)/(1 + 1.2) = 34/2.2,
    #        f = (4 + 0.8*5)/(1 + 0.8) = 8/1.8, k = 0
    #   i=1: p = (1 + 2*0.5)/(1 + 2) = 2/3, s = (12 + 1*12)/(1 + 1) = 12,
    #        f = (0 + 1*8)/(0 + 1) = 8, k = (0 + 2*0.5)/3 = 1/3
    skill = SystemModel.from_attempts(CONTEXT + OTHERS)
    model = SystemModel.for_context(SystemModel.from_attempts(CONTEXT), skill, prior_attempts=2)
    g0, g1, g2 = model.groups
    assert (g0.p, g0.s, g0.f, g0.k, g0.attempts) == pytest.approx((0.55, 34 / 2.2, 8 / 1.8, 0, 2))
    assert (g1.p, g1.s, g1.f, g1.k, g1.attempts) == pytest.approx((2 / 3, 12, 8, 1 / 3, 1))
    assert g2 == g1 and g2.source == 1  # Eq 4: d + 1 borrows d
    # H = 60: h=1 0.55*34/2.2 + 0.45*(8/1.8 + 60) = 8.5 + 29 = 37.5; h=2: E(1) = 8 + (68)/3,
    # E(0) = 10.5 + 0.45*E(1) = 24.3; h=3: E(1) = 8 + (8 + E(1 of h=2))/3, E(0) = 19.9.
    plans = [model.plan_time(0, 60, h) for h in (1, 2, 3)]
    assert plans == pytest.approx([37.5, 24.3, 19.9])
    assert model.expected_time(0, 60).handoff_at == 3


def test_a_context_without_attempts_has_the_skill_s_model():
    skill = SystemModel.from_attempts(CONTEXT + OTHERS)
    assert SystemModel.for_context(None, skill) is skill
    # a context with data in group 0 only has the skill's group 1 exactly
    model = SystemModel.for_context(SystemModel.from_attempts(CONTEXT[:2]), skill)
    assert model.groups[1] == skill.groups[1] and model.groups[2] == skill.groups[2]


def test_no_virtual_attempts_is_the_context_alone():
    skill = SystemModel.from_attempts(CONTEXT + OTHERS)
    own = SystemModel.from_attempts(CONTEXT)
    model = SystemModel.for_context(own, skill, prior_attempts=0)
    assert model.groups == own.groups


def test_a_context_s_model_refuses_what_it_cannot_read():
    skill = SystemModel.from_attempts(CONTEXT)
    with pytest.raises(ValueError, match="after 2 failures and the skill none"):
        SystemModel.for_context(SystemModel.from_attempts([Attempt(2, True, 1)]), skill)
    for bad in (-1, math.inf, math.nan, True, "10"):
        with pytest.raises(ValueError, match="prior_attempts"):
            SystemModel.for_context(None, skill, prior_attempts=bad)
    made = SystemModel(skill.groups)  # not built from attempts: nothing to weigh
    with pytest.raises(ValueError, match="built from attempts"):
        SystemModel.for_context(None, made)
    with pytest.raises(ValueError, match="built from attempts"):
        made.with_attempts(CONTEXT)


def _split(attempts, chosen):
    """The attempts split into a context and the rest, by the flags."""
    context = [a for a, c in zip(attempts, chosen, strict=False) if c]
    return context, attempts


@given(ATTEMPTS, st.lists(st.booleans(), min_size=40, max_size=40), st.floats(0.5, 50))
def test_each_statistic_lies_between_the_context_s_and_the_skill_s(attempts, chosen, n0):
    context, every = _split(attempts, chosen)
    if not context:
        return
    own, skill = SystemModel.from_attempts(context), SystemModel.from_attempts(every)
    model = SystemModel.for_context(own, skill, prior_attempts=n0)
    for i in range(own.d + 1):
        if own.groups[i].source != i:
            continue  # the context has no data of its own here
        mine, wide, made = own.groups[i], skill.groups[i], model.groups[i]
        n = mine.attempts
        assert made.p == pytest.approx((n * mine.p + n0 * wide.p) / (n + n0))
        assert made.k == pytest.approx((n * mine.k + n0 * wide.k) / (n + n0))
        for stat in ("s", "f"):
            low, high = sorted((getattr(mine, stat), getattr(wide, stat)))
            value = getattr(made, stat)
            if (stat == "s" and mine.p > 0) or (stat == "f" and mine.p < 1):
                assert low - 1e-9 <= value <= high + 1e-9


@given(ATTEMPTS, st.lists(st.booleans(), min_size=40, max_size=40))
def test_with_much_data_a_context_tends_to_its_own_statistics(attempts, chosen):
    context, every = _split(attempts, chosen)
    if not context:
        return
    gaps = []
    for copies in (1, 1000):
        own = SystemModel.from_attempts(context * copies)
        skill = SystemModel.from_attempts(context * copies + every)
        model = SystemModel.for_context(own, skill)
        gap = 0.0
        for i in range(own.d + 1):
            made, mine = model.groups[i], own.groups[i]
            if mine.source != i:
                continue  # the context has no data of its own here
            gap = max(gap, abs(made.p - mine.p), abs(made.k - mine.k))
            if mine.p > 0:  # durations relative to the longest one drawn (100 s)
                gap = max(gap, abs(made.s - mine.s) / 100)
            if mine.p < 1:
                gap = max(gap, abs(made.f - mine.f) / 100)
        gaps.append(gap)
    # the skill's weight is at most n0 / (n + n0) < 0.01 with a thousand copies
    assert gaps[1] < 0.01
    assert gaps[1] <= gaps[0] or gaps[0] < 0.01


@pytest.mark.parametrize("failures", [0, 1, 2])
def test_the_plans_as_lines_give_eq_6_at_every_operator_time(failures):
    model = SystemModel.from_attempts(
        [Attempt(0, True, 30), Attempt(0, True, 34), Attempt(0, False, 20),
         Attempt(1, True, 40), Attempt(1, False, 16), Attempt(2, False, 9)]
    )  # fmt: skip
    lines = model.time_lines(failures)
    assert len(lines) == model.d + 2 - failures  # h = f+1 .. d+2
    for h, (a, b) in enumerate(lines, start=failures + 1):
        assert 0.0 <= b <= 1.0
        assert a + b * 25.0 == pytest.approx(model.plan_time(failures, 25.0, h))
    for human in (0.0, 3.0, 47.0, 400.0):
        best = min(a + b * human for a, b in lines)
        assert best == pytest.approx(model.expected_time(failures, human).time)


def test_a_failure_count_beyond_the_data_is_refused_not_built():
    # 2^63-1 from a hostile store: a model of that many groups would never
    # be built; sparse hand-made data within the bound still borrows.
    huge = 2**63 - 1
    with pytest.raises(ValueError, match="failures_before must be at most 10,000"):
        SystemModel.from_attempts([Attempt(0, False, 5), Attempt(huge, True, 9)])
    sparse = SystemModel.from_attempts([Attempt(0, False, 5), Attempt(3, True, 9)])
    assert sparse.d == 3 and sparse.groups[1] == sparse.groups[0]
    grown = SystemModel.from_attempts([Attempt(0, False, 5)])
    with pytest.raises(ValueError, match=f"got {huge}"):
        grown.with_attempts([Attempt(huge, True, 9)])
