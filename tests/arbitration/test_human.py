"""The operator's model: the full Eq 8-9 by hand and its limits."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from arbitration.human import HumanHistory, HumanModel, HumanTrial, take_back_probability
from arbitration.learning import fit_log_curve, predict_next
from arbitration.system import Attempt

TIMES = [100, 80, 70, 65, 60]


def test_implemented_model_is_the_learning_curve():
    model = HumanModel(HumanHistory.from_times(TIMES))
    assert model.implemented_time() == pytest.approx(54.327, abs=5e-4)
    assert model.expected_time().time == pytest.approx(model.implemented_time())


def test_failures_continue_along_the_curve_by_hand():
    # One task's first trial failed and its second was completed (100 s); the
    # other trials are tasks of their own. p0 = 4/5 (four of five first trials
    # completed), p1 = 1: E = N(5) + 1/5 * N(6), N(6) on the same fitted curve.
    task = ("r1", "square/side[0]/dock_first")
    trials = (
        HumanTrial(30, completed=False, task=task),
        HumanTrial(100, task=task),
        *HumanHistory.from_times(TIMES[1:]).trials,
    )
    model = HumanModel(HumanHistory(trials))
    a, b = fit_log_curve(TIMES)
    assert model.success_rate(0) == 0.8 and model.success_rate(1) == 1.0
    expected = (a * math.log(6) + b) + 0.2 * (a * math.log(7) + b)
    assert model.expected_time().time == pytest.approx(expected)


def test_misses_inside_a_trial_are_not_counted_twice():
    # Five 100 s trials, each a miss and a recovery: the trial time holds the
    # miss, so E(t_h) is N (100 s), not N / (per-attempt success 1/2) = 200 s.
    attempts = tuple(a for _ in range(5) for a in (Attempt(0, False, 50), Attempt(1, True, 50)))
    history = HumanHistory(HumanHistory.from_times([100.0] * 5).trials, attempts)
    model = HumanModel(history, take_back=math.inf)
    assert model.success_rate(0) == 1.0
    assert model.expected_time().time == pytest.approx(100.0)


def test_failed_trials_are_counted_per_task_in_order():
    # Tasks, oldest first: A: failed, completed. B: completed. C: failed,
    # failed, completed. By failed trials before: i=0: 1 of 3 completed,
    # i=1: 1 of 2, i=2: 1 of 1; group 3 borrows group 2. Every completed
    # trial took 60 s, so N = 60 at every j, and by hand
    # E(2) = 60, E(1) = 60 + 1/2 * 60 = 90, E(0) = 60 + 2/3 * 90 = 120.
    a, b, c = ("run-1", "dock_first"), ("run-1", "dock_second"), ("run-2", "dock_first")
    trials = (
        HumanTrial(20, completed=False, task=a),
        HumanTrial(60, task=a),
        HumanTrial(60, task=b),
        HumanTrial(25, completed=False, task=c),
        HumanTrial(15, completed=False, task=c),
        HumanTrial(60, task=c),
    )
    model = HumanModel(HumanHistory(trials))
    assert [model.success_rate(i) for i in range(4)] == pytest.approx([1 / 3, 1 / 2, 1, 1])
    assert model.depth == 4
    assert model.expected_time(0).time == pytest.approx(120.0)
    assert model.expected_time(1).time == pytest.approx(90.0)


def test_a_trial_over_c_times_its_prediction_is_the_take_back_branch():
    # Taken back (130 s > 2 * 60): neither a failed trial nor a completion,
    # and the trial after it in the same task still has i = 0.
    task = ("run-1", "dock_first")
    trials = (
        HumanTrial(130, prediction=60, completed=False, task=task),
        HumanTrial(50, prediction=60, completed=False, task=task),  # failed within c*N
        HumanTrial(60, prediction=60, task=task),
    )
    with_c = HumanModel(HumanHistory(trials), take_back=2.0)
    assert [with_c.success_rate(i) for i in range(3)] == [0.0, 1.0, 1.0]
    assert with_c.p_take_back == pytest.approx((1 + 1) / (3 + 2))
    # With c infinite nothing runs over: the 130 s trial is a failed one too.
    without = HumanModel(HumanHistory(trials))
    assert [without.success_rate(i) for i in range(3)] == [0.0, 0.0, 1.0]


def test_take_back_probability_is_smoothed():
    trials = (
        HumanTrial(100, prediction=50),  # over 1.5 * 50
        HumanTrial(60, prediction=50),  # under
        HumanTrial(40),  # no prediction: not judged
        HumanTrial(31, prediction=20, completed=False),  # taken back: over 30
        HumanTrial(25, prediction=20, completed=False),  # failed within c*N: under
    )
    history = HumanHistory(trials=trials)
    assert take_back_probability(history, 1.5) == pytest.approx(3 / 6)
    assert take_back_probability(history, math.inf) == 0.0
    assert take_back_probability(HumanHistory(), 2.0) == pytest.approx(1 / 2)
    assert history.times == (100, 60, 40)  # the taken-back trial is not on the curve


def test_take_back_term_counts_the_time_already_spent():
    model = HumanModel(HumanHistory.from_times(TIMES), take_back=2.0)
    n = predict_next(TIMES)
    assert model.p_take_back == 0.5
    e = model.expected_time(0, system_take_back=30.0).time
    assert e == pytest.approx(0.5 * n + 0.5 * (2.0 * n + 30.0))


def test_stationary_closed_form_for_an_operator_who_always_fails():
    task = ("run-1", "dock_first")
    failed = HumanTrial(10, completed=False, task=task)
    history = HumanHistory(trials=(failed, failed))
    never = HumanModel(history, prior=40.0)
    assert math.isinf(never.expected_time().time)
    with_take_back = HumanModel(history, prior=40.0, take_back=2.0)
    # E = [(1 - P)N + P(cN + E_r)] / P with P = 1/2, N = 40, E_r = 7
    assert with_take_back.expected_time(0, system_take_back=7.0).time == pytest.approx(127.0)


def test_repair_exposure_of_a_careless_operator():
    # Task A: a dropped beam (a failed trial), then completed; task B completed.
    # k0 = 1/2, p0 = 1/2; k1 = 0, p1 = 1: C0 = 1/2 + 1/2 * 0 = 1/2.
    a, b = ("run-1", "dock_first"), ("run-1", "dock_second")
    trials = (
        HumanTrial(10, completed=False, task=a, repairs=1),
        HumanTrial(10, task=a),
        HumanTrial(10, task=b),
    )
    model = HumanModel(HumanHistory(trials), prior=20.0)
    assert model.expected_time().repair == pytest.approx(0.5)


def test_no_prediction_is_an_error_and_bad_input_is_refused():
    with pytest.raises(ValueError, match="no trials and no prior"):
        HumanModel(HumanHistory()).expected_time()
    with pytest.raises(ValueError, match="c must be greater than 0"):
        HumanModel(HumanHistory(), take_back=0)
    with pytest.raises(ValueError, match="system_take_back must be a non-negative"):
        HumanModel(HumanHistory.from_times([5])).expected_time(0, -1)
    with pytest.raises(ValueError, match="trial time must be finite"):
        HumanTrial(float("nan"))
    with pytest.raises(ValueError, match=r"trials\[0\] must be a HumanTrial"):
        HumanHistory(trials=(5.0,))
    with pytest.raises(ValueError, match="task must be a"):
        HumanTrial(5.0, task="run-1")
    with pytest.raises(ValueError, match="repairs must not be negative"):
        HumanTrial(5.0, repairs=-1)


times_st = st.lists(st.floats(1, 500, allow_nan=False), min_size=1, max_size=25)


@given(times_st, st.integers(0, 4), st.floats(0, 1000), st.integers(1, 6))
def test_full_equals_implemented_without_take_back_or_failures(times, failures, e_r, wins):
    successes = tuple(Attempt(0, True, 10.0) for _ in range(wins))
    model = HumanModel(HumanHistory(HumanHistory.from_times(times).trials, successes))
    full = model.expected_time(failures, system_take_back=e_r)
    assert full.time == pytest.approx(model.implemented_time(), rel=1e-12)
    assert full.repair == 0.0


@given(times_st, st.floats(1.01, 10), st.floats(0, 1000))
def test_take_back_raises_the_estimate_when_the_system_is_slow(times, c, e_r):
    history = HumanHistory.from_times(times)
    n = HumanModel(history).implemented_time()
    with_c = HumanModel(history, take_back=c).expected_time(0, system_take_back=e_r).time
    assert with_c >= n - 1e-9


def test_a_history_appended_to_is_the_history_made_whole():
    first = HumanHistory.from_times([50.0, 40.0])
    more = (HumanTrial(35.0, prediction=38.0), HumanTrial(90.0, completed=False))
    attempts = (Attempt(0, False, 20.0), Attempt(1, True, 15.0))
    longer = first.appended(more, attempts)
    assert longer == HumanHistory(first.trials + more, attempts)
    assert longer.times == (50.0, 40.0, 35.0) and longer.fastest == 35.0 and longer.j == 3
    assert first.times == (50.0, 40.0)  # a history is a value: the original is unchanged
    with pytest.raises(ValueError, match="trials"):
        first.appended([35.0])
