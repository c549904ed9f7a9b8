"""The learning-curve study: its numbers, their determinism, the command."""

from __future__ import annotations

import json

import pytest

from executive.cli import main
from executive.lab import study


@pytest.fixture(scope="module")
def result():
    return study.run_study(operators=20, trials=12, seed=4)


def test_the_study_scores_every_predictor_on_every_curve_family(result):
    table = study.overall_table(result)
    assert set(table) == set(study.CURVE_FAMILIES)
    for row in table.values():
        assert set(row) == {*study.PREDICTORS, "noise floor"}
        # nobody beats knowing the true curve, on average
        assert min(row[p] for p in study.PREDICTORS) > row["noise floor"]
        # the log predictor is far better than an unconstrained quadratic
        assert row["paper"] < row["quadratic"]
        assert row["paper"] < row["mean so far"]


def test_errors_by_trial_start_where_each_predictor_can_fit(result):
    first = {}
    for r in result["by_trial"]:
        key = (r["curve"], r["predictor"])
        first[key] = min(first.get(key, 99), r["trials_seen"])
        assert r["predicting"] == r["trials_seen"] + 1
    assert first[("log", "paper")] == 1
    assert first[("log", "quadratic")] == 3
    assert first[("log", "linear")] == 2


def test_the_study_is_deterministic(result):
    assert study.run_study(operators=20, trials=12, seed=4) == result
    assert study.run_study(operators=20, trials=12, seed=5) != result


def test_settled_and_predictive_from_are_read_off_the_curves():
    rows = []
    errors = {1: 0.5, 2: 0.4, 3: 0.2, 4: 0.25, 5: 0.18, 6: 0.17}
    for j, e in errors.items():
        rows += [
            {"curve": "log", "predictor": "paper", "trials_seen": j, "mean_relative_error": e},
            {"curve": "log", "predictor": "noise floor", "trials_seen": j,
             "mean_relative_error": 0.15},
            {"curve": "log", "predictor": "mean so far", "trials_seen": j,
             "mean_relative_error": 0.3},
        ]  # fmt: skip
    made_up = {"by_trial": rows}
    assert study.settled_at(made_up, "log") == 5  # 0.25 at j = 4 is 0.10 over the floor
    assert study.predictive_from(made_up, "log") == 3


def test_study_command(tmp_path, capsys):
    assert main(["study", "--operators", "3", "--trials", "8", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "one-step-ahead relative error" in printed
    saved = json.loads((tmp_path / "study.json").read_text())
    assert saved["operators_per_family"] == 3
    assert (tmp_path / "learning_error.png").stat().st_size > 0
    assert main(["study", "--trials", "2"]) == 2
    assert "--trials must be at least" in capsys.readouterr().err
