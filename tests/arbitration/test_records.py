"""The model store's records (arbitration/records.py): what a well-formed
trial is, who performed it, the models' view of its attempts, and its JSON
form."""

from __future__ import annotations

import json
import math

import pytest

from arbitration.performer import Performer
from arbitration.records import OUTCOMES, AttemptRecord, TrialRecord
from arbitration.system import Attempt
from tests.arbitration.builders import mixed_records, trial


def A(n=0, outcome="success", duration=1.0, t_start=0.0):
    return AttemptRecord(n, outcome, duration, t_start)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: A(duration=-1.0), "duration must not be negative"),
        (lambda: A(duration=math.nan), "duration must be finite"),
        (lambda: A(duration=math.inf), "duration must be finite"),
        (lambda: A(duration="5"), "duration must be a number of seconds"),
        (lambda: A(t_start=-0.5), "t_start must not be negative"),
        (lambda: A(n=-1), "failures_before must not be negative"),
        (lambda: A(n=True), "failures_before must be a whole number"),
        (lambda: A(outcome="ok"), "outcome must be one of success, failure, catastrophic"),
        (lambda: TrialRecord("", "m", "m.dock", None, (A(),), True), "run_id must be a non-empty"),
        (lambda: TrialRecord("r", " ", "m.dock", None, (A(),), True), "agent must be a non-empty"),
        (
            lambda: TrialRecord("r", "m", "dock", None, (A(),), True),
            "skill must be named 'agent.action'",
        ),
        (lambda: TrialRecord("r", "m", "crane.dock", None, (A(),), True), "with agent 'm'"),
        (lambda: TrialRecord("r", "m", "m.", None, (A(),), True), "skill must be named"),
        (lambda: TrialRecord("r", "m.x", "m.x.dock", None, (A(),), True), "agent must not contain"),
        (lambda: TrialRecord("r", "m", "m.dock", "", (A(),), True), "operator must be a non-empty"),
        (lambda: TrialRecord("r", "m", "m.dock", None, (A(),), True, node=""), "node must be"),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(),), True, params={"x": math.nan}),
            r"params\['x'\] must be finite",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(),), True, params={"x": [1]}),
            r"params\['x'\] must be a bool, number or string",
        ),
        (lambda: TrialRecord("r", "m", "m.dock", None, (), True), "at least one attempt"),
        (lambda: TrialRecord("r", "m", "m.dock", None, A(), True), "sequence of AttemptRecord"),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (Attempt(0, True, 1.0),), True),
            r"attempts\[0\] must be an AttemptRecord",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(1),), True),
            r"attempts\[0\].failures_before must be 0",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(0, "failure"), A(2)), True),
            r"attempts\[1\].failures_before must be 1",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(0), A(1)), True),
            r"attempts\[0\] succeeded but is not the last",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(0, "failure"),), True),
            "completed is true but the last attempt's outcome is 'failure'",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(0),), False),
            "completed is false but the last attempt succeeded",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(0),), 1),
            "completed must be true or false",
        ),
        (
            lambda: TrialRecord(
                "r", "m", "m.dock", None, (A(0, "failure", 1, 5.0), A(1, t_start=4.0)), True
            ),
            r"attempts\[1\].t_start \(4.0\) is before",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", None, (A(),), True, prediction=3.0),
            "a system trial .* has none",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", "al", (A(),), True, prediction=-3.0),
            "prediction must not be negative",
        ),
        (
            lambda: TrialRecord("r", "m", "m.dock", "al", (A(),), True, duration=math.nan),
            "duration must be finite",
        ),
    ],
)
def test_bad_records_raise_value_errors_that_say_what_is_wrong(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_outcomes_become_the_models_attempts():
    assert OUTCOMES == ("success", "failure", "catastrophic")
    assert [A(0, o, 2.5).to_attempt() for o in OUTCOMES] == [
        Attempt(0, True, 2.5, False),
        Attempt(0, False, 2.5, False),
        Attempt(0, False, 2.5, True),
    ]
    assert A(3, "failure", 1.0).to_attempt().failures_before == 3


def test_the_performer_is_the_system_exactly_when_there_is_no_operator():
    system = trial(["failure", "success"])
    operator = trial(["success"], operator="alice", prediction=12.0)
    assert system.performer is Performer.SYSTEM and system.operator is None
    assert operator.performer is Performer.OPERATOR and operator.operator == "alice"


def test_the_json_form_has_every_key_and_reads_back_equal():
    for record in mixed_records():
        obj = record.to_json()
        assert set(obj) == {
            "agent", "attempts", "completed", "duration", "node", "operator", "params",
            "prediction", "run_id", "skill",
        }  # fmt: skip
        assert all(
            set(a) == {"duration", "failures_before", "outcome", "t_start"} for a in obj["attempts"]
        )
        assert TrialRecord.from_json(json.loads(json.dumps(obj))) == record


def test_params_are_kept_sorted_read_only_and_compared_by_value():
    record = trial(["success"], params={"side": 2, "end": "second"})
    assert list(record.params) == ["end", "side"]
    with pytest.raises(TypeError):
        record.params["side"] = 3
    assert record == trial(["success"], params={"end": "second", "side": 2})
    assert record != trial(["success"], params={"end": "second", "side": 3})
    assert record != trial(["success"])  # no params recorded is not the same
    assert hash(record) == hash(trial(["success"], params={"end": "second", "side": 2}))


def test_the_json_form_defaults_what_may_be_left_out():
    record = TrialRecord.from_json(
        {
            "agent": "crane",
            "skill": "crane.lift",
            "run_id": "c1",
            "completed": False,
            "attempts": [
                {"duration": 2, "failures_before": 0, "outcome": "failure", "t_start": 0},
                {"duration": 3, "failures_before": 1, "outcome": "catastrophic", "t_start": 2},
            ],
        }
    )
    assert record == TrialRecord(
        "c1",
        "crane",
        "crane.lift",
        None,
        (A(0, "failure", 2.0, 0.0), A(1, "catastrophic", 3.0, 2.0)),
        False,
    )
    assert record.duration == 5.0 and record.performer is Performer.SYSTEM


@pytest.mark.parametrize(
    ("obj", "message"),
    [
        ([], "a trial must be a JSON object, got list"),
        ({"agent": "m"}, "trial: missing keys attempts, completed, run_id, skill"),
        (
            {"agent": "m", "skill": "m.d", "run_id": "r", "completed": True, "attempts": {}},
            "attempts must be a list",
        ),
        (
            {"agent": "m", "skill": "m.d", "run_id": "r", "completed": True, "attempts": [3]},
            r"attempts\[0\] must be a JSON object, got 3",
        ),
    ],
)
def test_a_bad_json_form_says_what_is_wrong(obj, message):
    with pytest.raises(ValueError, match=message):
        TrialRecord.from_json(obj)
