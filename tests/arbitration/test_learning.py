"""The learning-curve predictor against docs/model.md's worked examples, hand
computations and properties; the comparison families on curves they share."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from arbitration.families import FAMILIES, score_families
from arbitration.learning import fit_log_curve, predict, predict_next

trial_time = st.floats(min_value=0.5, max_value=1000.0, allow_nan=False)


def test_worked_example_log_fit():
    a, b = fit_log_curve([100, 80, 70, 65, 60])
    assert a == pytest.approx(-24.7800, abs=5e-5)
    assert b == pytest.approx(98.7268, abs=5e-5)
    assert predict_next([100, 80, 70, 65, 60]) == pytest.approx(54.327, abs=5e-4)


def test_worked_example_plateau_drops_outlier():
    prediction = predict([50] * 14 + [40, 42, 90])
    assert prediction.branch == "plateau"
    assert prediction.value == pytest.approx(41.0)


def test_log_fit_matches_numpy_polyfit():
    times = [93.0, 71.5, 80.2, 55.0, 61.3, 48.8, 52.1]
    slope, intercept = np.polyfit(np.log(np.arange(1, 8)), times, 1)
    assert fit_log_curve(times) == pytest.approx((slope, intercept))


def test_branches_by_number_of_trials():
    assert predict([]).branch == "none" and predict([]).value is None
    assert predict([], prior=42.0).value == 42.0
    assert predict([], prior=42.0).branch == "prior"
    assert predict([30, 50]).value == 40.0 and predict([30, 50]).branch == "mean"
    assert predict([30, 50], prior=1000.0).value == 40.0  # data beats the prior
    assert predict([30.0] * 3).branch == "log_fit"
    assert predict([30.0] * 14).branch == "log_fit"
    assert predict([30.0] * 15).branch == "plateau"


def test_boundary_three_uses_log_fit_by_hand():
    # times 90, 60, 50 at ln k = 0, ln2, ln3; N = a ln 4 + b
    x = np.log([1, 2, 3])
    y = np.array([90, 60, 50.0])
    a = ((x - x.mean()) @ (y - y.mean())) / ((x - x.mean()) @ (x - x.mean()))
    b = y.mean() - a * x.mean()
    assert predict_next([90, 60, 50]) == pytest.approx(a * math.log(4) + b)


def test_plateau_keeps_all_three_without_outliers():
    assert predict_next([80] * 12 + [30, 33, 36]) == pytest.approx(33.0)


def test_floor_is_half_the_fastest_trial():
    # A steep fall extrapolates far below zero; the floor catches it.
    times = [200, 100, 20]
    a, b = fit_log_curve(times)
    assert a * math.log(4) + b < 10
    prediction = predict(times)
    assert prediction.floored and prediction.value == pytest.approx(10.0)
    assert prediction.label == "log_fit+floor"


@given(st.lists(trial_time, min_size=1, max_size=30))
def test_prediction_never_below_floor(times):
    assert predict_next(times) >= 0.5 * min(times) - 1e-9


@given(st.lists(trial_time, min_size=1, max_size=30))
def test_constant_series_predicts_itself(times):
    constant = [times[0]] * len(times)
    assert predict_next(constant) == pytest.approx(times[0])


@given(st.lists(trial_time, min_size=3, max_size=14), st.floats(0.1, 10))
def test_prediction_scales_with_the_times(times, factor):
    scaled = [t * factor for t in times]
    assert predict_next(scaled) == pytest.approx(predict_next(times) * factor, rel=1e-6)


@pytest.mark.parametrize(
    "bad, message",
    [
        ([10, -1, 5], r"times\[1\] must not be negative"),
        ([10, float("nan")], r"times\[1\] must be finite"),
        ([10, float("inf")], r"times\[1\] must be finite"),
        ([10, "x"], r"times\[1\] must be a number"),
        ("abc", "sequence of durations"),
        (None, "sequence of durations"),
    ],
)
def test_bad_times_are_value_errors(bad, message):
    with pytest.raises(ValueError, match=message):
        predict_next(bad)


def test_fit_needs_two_points_and_bad_prior_is_refused():
    with pytest.raises(ValueError, match="at least 2"):
        fit_log_curve([5.0])
    with pytest.raises(ValueError, match="prior must not be negative"):
        predict_next([], prior=-3)


@pytest.mark.parametrize(
    "family, curve",
    [
        ("logarithmic", lambda k: 90 - 20 * np.log(k)),
        ("linear", lambda k: 90 - 2 * k),
        ("quadratic", lambda k: 90 - 6 * k + 0.2 * k**2),
        ("exponential", lambda k: 30 + 60 * np.exp(-0.4 * k)),
        ("power", lambda k: 30 + 60 * k**-0.8),
    ],
)
def test_each_family_recovers_its_own_curve(family, curve):
    k = np.arange(1, 13)
    times = list(curve(k))
    assert FAMILIES[family].predict_next(times) == pytest.approx(float(curve(13)), rel=1e-3)


def test_scores_rank_the_generating_family_first():
    k = np.arange(1, 20)
    scores = score_families(list(30 + 60 * k**-0.8))
    best = min(scores.values(), key=lambda s: s.mean_absolute_error)
    assert best.family == "power"
    assert set(scores) == {*FAMILIES, "paper"}
    assert all(len(s.errors) == 16 for s in scores.values())


def test_score_families_refuses_short_series():
    with pytest.raises(ValueError, match="needs more than 3 times"):
        score_families([10, 9, 8])
