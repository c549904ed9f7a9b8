"""The model store (arbitration/store.py): round trips, calibration data in
and out, bad input, and real processes on a real file and a real
PostgreSQL database (concurrent writers, a writer's commit seen by another,
a writer killed or interrupted in the middle of a transaction). Tests that
take `store`, `locate` or `backend` run on both backends (tests/conftest.py)."""

from __future__ import annotations

import io
import itertools
import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arbitration.human import HumanHistory, HumanModel, HumanTrial
from arbitration.performer import Performer
from arbitration.records import AttemptRecord, TrialRecord
from arbitration.store import ALL, SCHEMA_VERSION, ModelStore
from arbitration.system import Attempt, SystemModel
from tests.arbitration import store_worker
from tests.arbitration.builders import mixed_records, trial

ROOT = Path(__file__).resolve().parents[2]
WORKER = Path(store_worker.__file__).resolve()
DOCK = ("manipulator", "manipulator.dock")


@pytest.fixture(params=["memory", "file", "postgresql"])
def store(request, tmp_path):
    if request.param == "postgresql":
        path = request.getfixturevalue("pg_cluster").new_database()
    else:
        path = ":memory:" if request.param == "memory" else tmp_path / "store.db"
    with ModelStore(path) as s:
        yield s


# ------------------------------------------------------------- round trips


def test_system_attempts_come_back_in_order_with_outcomes(store):
    store.record_trials([trial(["failure", "catastrophic", "success"], [20.5, 3.25, 31.0])])
    store.record_trials([trial(["success"], [29.0], run_id="run-2")])
    store.record_trials([trial(["failure"], [17.0], run_id="run-3")])
    assert store.system_attempts(*DOCK) == [
        Attempt(0, False, 20.5, False),
        Attempt(1, False, 3.25, True),
        Attempt(2, True, 31.0, False),
        Attempt(0, True, 29.0, False),
        Attempt(0, False, 17.0, False),
    ]


def test_system_attempts_exclude_operators_and_other_skills(store):
    store.record_trials(
        [
            trial(["success"], [30.0]),
            trial(["success"], [99.0], operator="alice"),
            trial(["success"], [77.0], skill="manipulator.grasp"),
            trial(["success"], [55.0], skill="crane.dock"),
        ]
    )
    assert store.system_attempts(*DOCK) == [Attempt(0, True, 30.0)]
    assert store.system_attempts("crane", "crane.dock") == [Attempt(0, True, 55.0)]


def test_system_model_matches_from_attempts(store):
    # docs/model.md's worked example made of valid trials: an i=1 attempt needs an
    # i=0 failure before it, so i=0 has a second F20. i=0: S30, S34, F20, F20;
    # i=1: S40, F16.
    store.record_trials([trial(["success"], [30.0], run_id="a")])
    store.record_trials([trial(["success"], [34.0], run_id="b")])
    store.record_trials([trial(["failure", "success"], [20.0, 40.0], run_id="c")])
    store.record_trials([trial(["failure", "failure"], [20.0, 16.0], run_id="d")])
    model = store.system_model(*DOCK)
    direct = SystemModel.from_attempts(
        [
            Attempt(0, True, 30.0),
            Attempt(0, True, 34.0),
            Attempt(0, False, 20.0),
            Attempt(1, True, 40.0),
            Attempt(0, False, 20.0),
            Attempt(1, False, 16.0),
        ]
    )
    assert model.groups == direct.groups
    g0, g1 = model.groups[0], model.groups[1]
    assert (g0.p, g0.s, g0.f, g0.attempts) == (0.5, 32.0, 20.0, 4)
    assert (g1.p, g1.s, g1.f, g1.attempts) == (0.5, 40.0, 16.0, 2)
    # by hand, H = 60: h=1 gives 56, h=2 gives 55, h=3 gives 16 + (20 + 57)/2
    estimate = model.expected_time(0, 60.0)
    assert (estimate.time, estimate.handoff_at) == (54.5, 3)
    for f in (0, 1, 2, 3):
        assert model.expected_time(f, 25.0) == direct.expected_time(f, 25.0)


def test_system_model_is_none_without_system_attempts(store):
    assert store.system_model(*DOCK) is None
    store.record_trials([trial(["success"], operator="alice")])
    assert store.system_model(*DOCK) is None
    assert store.system_attempts(*DOCK) == []


FIRST = {"end": "first"}


def test_a_context_s_attempts_are_those_of_its_trials(store):
    store.record_trials(
        [
            trial(["failure", "success"], [5.0, 6.0], params={"side": 0, "end": "first"}),
            trial(["success"], [7.0], params={"side": 1, "end": "second"}),
            trial(["success"], [8.0]),  # no params recorded: only the skill's
            trial(["success"], [9.0], params={"side": 1, "end": "first"}),
            trial(["success"], [99.0], operator="alice", params={"side": 1, "end": "first"}),
        ]
    )
    every = [Attempt(0, False, 5.0), Attempt(1, True, 6.0), Attempt(0, True, 7.0),
             Attempt(0, True, 8.0), Attempt(0, True, 9.0)]  # fmt: skip
    assert store.system_attempts(*DOCK) == every == store.system_attempts(*DOCK, {})
    assert store.system_attempts(*DOCK, FIRST) == [every[0], every[1], every[4]]
    assert store.system_attempts(*DOCK, {"side": 1, "end": "first"}) == [every[4]]
    assert store.system_attempts(*DOCK, {"side": 1}) == [every[2], every[4]]
    assert store.system_attempts(*DOCK, {"side": True}) == []  # True is not 1
    assert store.system_attempts(*DOCK, {"colour": "red"}) == []
    with pytest.raises(ValueError, match="task_context must be a mapping"):
        store.system_attempts(*DOCK, ["end"])


def test_a_context_s_model_is_its_attempts_borrowing_from_the_skill_s(store):
    assert store.system_model(*DOCK, FIRST) is None  # no attempts of the skill at all
    store.record_trials([trial(["failure", "success"], [5.0, 6.0], params={"end": "second"})])
    wide = store.system_model(*DOCK)
    assert store.system_model(*DOCK, FIRST).groups == wide.groups  # none of its own
    store.record_trials([trial(["success"], [9.0], params={"side": 3, "end": "first"})])
    every = [Attempt(0, False, 5.0), Attempt(1, True, 6.0), Attempt(0, True, 9.0)]
    expected = SystemModel.for_context(
        SystemModel.from_attempts([Attempt(0, True, 9.0)]), SystemModel.from_attempts(every)
    )
    assert store.system_model(*DOCK, FIRST).groups == expected.groups
    assert store.system_model(*DOCK, {}) is store.system_model(*DOCK)


# the version-1 schema, verbatim: a store made before trials kept their params
_VERSION_1 = (
    """CREATE TABLE trials (
        id INTEGER PRIMARY KEY, run_id TEXT NOT NULL, node TEXT, agent TEXT NOT NULL,
        skill TEXT NOT NULL, operator TEXT,
        completed INTEGER NOT NULL CHECK (completed IN (0, 1)),
        prediction REAL CHECK (prediction IS NULL OR prediction >= 0),
        duration REAL NOT NULL CHECK (duration >= 0),
        t_start REAL NOT NULL CHECK (t_start >= 0))""",
    """CREATE TABLE attempts (
        id INTEGER PRIMARY KEY,
        trial_id INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        seq INTEGER NOT NULL CHECK (seq >= 0),
        failures_before INTEGER NOT NULL CHECK (failures_before >= 0),
        outcome TEXT NOT NULL CHECK (outcome IN ('success', 'failure', 'catastrophic')),
        duration REAL NOT NULL CHECK (duration >= 0), t_start REAL NOT NULL CHECK (t_start >= 0),
        UNIQUE (trial_id, seq))""",
    "CREATE INDEX trials_by_skill ON trials (agent, skill, operator, id)",
    "CREATE INDEX trials_by_operator ON trials (operator)",
    "CREATE INDEX trials_by_run ON trials (run_id)",
    "PRAGMA application_id = 1397506388",
    "PRAGMA user_version = 1",
    "INSERT INTO trials VALUES (1, 'old#1', 'square/side[0]/dock_first', 'manipulator',"
    " 'manipulator.dock', NULL, 1, NULL, 21.0, 3.0)",
    "INSERT INTO attempts VALUES (1, 1, 0, 0, 'failure', 9.0, 3.0)",
    "INSERT INTO attempts VALUES (2, 1, 1, 1, 'success', 12.0, 12.0)",
)


def _version_1_store(path) -> None:
    raw = sqlite3.connect(path)
    for statement in _VERSION_1:
        raw.execute(statement)
    raw.commit()
    raw.close()


def test_a_version_1_store_is_migrated_and_its_trials_have_no_context(tmp_path):
    path = tmp_path / "old.db"
    _version_1_store(path)
    old = trial(["failure", "success"], [9.0, 12.0], run_id="old#1", t0=3.0,
                node="square/side[0]/dock_first")  # fmt: skip
    new = trial(["success"], [4.0], run_id="new#1", params={"side": 0, "end": "first"})
    with ModelStore(path) as s:
        assert s.trials() == [old] and old.params is None
        assert s.system_attempts(*DOCK, FIRST) == []
        assert s.system_model(*DOCK, FIRST).groups == s.system_model(*DOCK).groups
        s.record_trials([new])
        assert s.system_attempts(*DOCK, FIRST) == [Attempt(0, True, 4.0)]
    raw = sqlite3.connect(path)
    assert raw.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    raw.close()
    with ModelStore(path) as s:  # opened again: nothing left to migrate
        assert s.trials() == [old, new] and s.integrity_check() == "ok"


def test_an_unknown_older_schema_version_is_refused(tmp_path):
    path = tmp_path / "odd.db"
    _version_1_store(path)
    raw = sqlite3.connect(path)
    raw.execute("PRAGMA user_version = 0")
    raw.close()
    with pytest.raises(ValueError, match="unknown schema version 0"):
        ModelStore(path)


def test_human_history_round_trip(store):
    store.record_trials(
        [
            trial(["failure", "success"], [12.0, 40.0], operator="alice", prediction=70.0),
            trial(["success"], [5.0], operator="bob"),  # someone else's
        ]
    )
    store.record_trials(
        [trial(["catastrophic"], [8.5], operator="alice", run_id="run-2", node="m/dock")]
    )
    store.record_trials(
        [
            trial(
                ["success"],
                [33.0],
                operator="alice",
                run_id="run-3",
                prediction=45.5,
                duration=35.0,
            )
        ]
    )
    history = store.human_history("alice", *DOCK)
    assert isinstance(history, HumanHistory)
    assert history.trials == (
        HumanTrial(52.0, 70.0, True),  # duration defaults to the attempts' sum
        HumanTrial(8.5, None, False, task=("run-2", "m/dock"), repairs=1),  # a failed trial
        HumanTrial(35.0, 45.5, True),  # an explicit duration is kept
    )
    assert history.times == (52.0, 35.0)
    assert history.j == 2
    assert history.attempts == (
        Attempt(0, False, 12.0),
        Attempt(1, True, 40.0),
        Attempt(0, False, 8.5, True),
        Attempt(0, True, 33.0),
    )
    assert store.human_history("carol", *DOCK) == HumanHistory()


def test_an_operators_trials_are_grouped_by_task_for_eq_9(store):
    """P(S_h | F_h = i) from the store: a 100 s trial history with a miss
    inside every trial predicts ~100 s; failed trials count per (run_id, node)."""
    records = [
        trial(["failure", "success"], [40.0, 60.0], operator="alice", run_id=f"m{n}", node="d")
        for n in range(5)
    ]
    store.record_trials(records)
    model = HumanModel(store.human_history("alice", *DOCK), take_back=math.inf)
    assert model.expected_time().time == pytest.approx(100.0)  # not 200: no double count
    # A failed trial (a dropped beam), then the same task completed: i = 1 there.
    store.record_trials(
        [
            trial(["catastrophic"], [30.0], operator="alice", run_id="m9", node="d"),
            trial(["success"], [100.0], operator="alice", run_id="m9", node="d"),
            trial(["success"], [100.0], operator="alice", run_id="m9", node="other"),
        ]
    )
    model = HumanModel(store.human_history("alice", *DOCK))
    assert [model.success_rate(i) for i in range(3)] == pytest.approx([6 / 7, 1.0, 1.0])
    assert model.expected_time().repair == pytest.approx(1 / 7)


def test_first_trial_mean_uses_each_other_operators_first_completed_trial(store):
    assert store.first_trial_mean(*DOCK, excluding="alice") is None
    store.record_trials([trial(["success"], [100.0], operator="alice")])
    assert store.first_trial_mean(*DOCK, excluding="alice") is None  # only the asker
    assert store.first_trial_mean(*DOCK, excluding=None) == 100.0
    store.record_trials([trial(["failure"], [7.0], operator="bob")])  # not completed
    store.record_trials([trial(["success"], [80.0], operator="bob")])  # bob's first completed
    store.record_trials([trial(["success"], [20.0], operator="bob")])
    store.record_trials([trial(["success"], [60.0], operator="carol")])
    store.record_trials([trial(["success"], [1.0])])  # the system is not an operator
    store.record_trials([trial(["success"], [2.0], operator="dave", skill="manipulator.grasp")])
    assert store.first_trial_mean(*DOCK, excluding="alice") == 70.0
    assert store.first_trial_mean(*DOCK, excluding="bob") == 80.0
    assert store.first_trial_mean(*DOCK) == 80.0
    assert store.first_trial_mean("manipulator", "manipulator.grasp", excluding="x") == 2.0


def test_listings_and_counts(store):
    assert store.counts() == {"trials": 0, "attempts": 0}
    assert store.operators() == [] and store.skills() == [] and store.runs() == []
    store.record_trials(
        [
            trial(["failure", "failure"], run_id="r2"),
            trial(["success"], operator="zoe", run_id="r2"),
        ]
    )
    store.record_trials([trial(["success"], operator="amy", skill="crane.lift", run_id="r1")])
    assert store.counts() == {"trials": 3, "attempts": 4}
    assert store.operators() == ["amy", "zoe"]
    assert store.skills() == [("crane", "crane.lift"), ("manipulator", "manipulator.dock")]
    assert store.runs() == ["r2", "r1"]


def test_trials_come_back_as_equal_records_with_filters(store):
    records = [
        trial(["failure", "success"], [1.1, 2.2], node="square/side[2]/dock_first"),
        trial(["success"], [3.3], operator="alice", prediction=4.4, run_id="run-2"),
        trial(["catastrophic"], [5.5], operator="bob", skill="crane.lift", run_id="run-2"),
    ]
    store.record_trials(records)
    assert store.trials() == records
    assert store.trials(None) == records[:1]
    assert store.trials("alice") == records[1:2]
    assert store.trials(run_id="run-2") == records[1:]
    assert store.trials(ALL, skill="crane.lift") == records[2:]
    assert store.trials("bob", agent="manipulator") == []


def test_a_store_keeps_its_data_when_reopened(locate, backend):
    path = locate("models.db")
    records = [
        trial(["failure", "success"], [9.0, 11.0]),
        trial(["success"], [30.0], operator="alice", prediction=31.0),
    ]
    with ModelStore(path) as s:
        s.record_trials(records)
    with ModelStore(str(path)) as s:
        assert s.trials() == records
        assert s.system_attempts(*DOCK) == [Attempt(0, False, 9.0), Attempt(1, True, 11.0)]
        assert s.integrity_check() == "ok"
        assert s.backend == backend
    if backend == "postgresql":
        import psycopg

        with psycopg.connect(path) as raw:
            assert raw.execute("SELECT schema_version FROM store_meta").fetchall() == [
                (SCHEMA_VERSION,)
            ]
            tables = {r[0] for r in raw.execute("SELECT tablename FROM pg_tables"
                                                " WHERE schemaname = 'public'")}  # fmt: skip
        assert tables == {"trials", "attempts", "runs", "store_meta"}
        return
    raw = sqlite3.connect(path)
    assert raw.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert raw.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION == 4
    tables = {r[0] for r in raw.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert tables == {"trials", "attempts", "runs"}
    raw.close()


def test_a_failed_write_leaves_nothing_of_its_batch(store, monkeypatch):
    store.record_trials([trial(["success"], run_id="before")])
    calls = []
    original = ModelStore._insert_attempt

    def fail_on_second_trial(self, conn, trial_id, seq, attempt):
        calls.append(trial_id)
        if len(set(calls)) == 2 and seq == 1:
            raise RuntimeError("disk on fire")
        original(self, conn, trial_id, seq, attempt)

    monkeypatch.setattr(ModelStore, "_insert_attempt", fail_on_second_trial)
    batch = [
        trial(["failure", "failure"], run_id="lost"),
        trial(["failure", "success"], operator="alice", run_id="lost"),
    ]
    with pytest.raises(RuntimeError, match="disk on fire"):
        store.record_trials(batch)
    assert store.counts() == {"trials": 1, "attempts": 1}
    assert store.runs() == ["before"]
    monkeypatch.undo()
    store.record_trials(batch)  # the store still takes writes
    assert store.counts() == {"trials": 3, "attempts": 5}


def test_ctrl_c_inside_a_write_rolls_it_back(store, monkeypatch):
    original = ModelStore._insert_attempt

    def interrupted(self, conn, trial_id, seq, attempt):
        original(self, conn, trial_id, seq, attempt)
        if seq == 1:
            raise KeyboardInterrupt

    monkeypatch.setattr(ModelStore, "_insert_attempt", interrupted)
    with pytest.raises(KeyboardInterrupt):
        store.record_trials([trial(["failure", "failure", "success"])])
    monkeypatch.undo()
    assert store.counts() == {"trials": 0, "attempts": 0}
    store.record_trials([trial(["success"])])
    assert store.counts() == {"trials": 1, "attempts": 1}


def test_revision_changes_on_every_commit_by_anyone(locate):
    path = locate("s.db")
    with ModelStore(path) as s, ModelStore(path) as other:
        first = s.revision()
        s.counts()
        s.system_model(*DOCK)
        assert s.revision() == first  # reads change nothing
        s.record_trials([trial(["success"])])
        second = s.revision()
        assert second != first
        s.record_trials([])  # nothing written
        assert s.revision() == second
        other.record_trials([trial(["success"], run_id="elsewhere")])
        assert s.revision() != second


def test_another_connection_s_commit_changes_revision_and_the_models(locate):
    # The runtime keeps models until revision() changes: a write by another
    # store object must change data_version and be read by the next query.
    path = locate("s.db")
    with ModelStore(path) as reader, ModelStore(path) as writer:
        writer.record_trials([trial(["failure", "success"], [5.0, 7.0])])
        before = reader.revision()
        assert reader.system_model(*DOCK).groups[0].attempts == 1
        assert reader.revision() == before
        writer.record_trials([trial(["success"], [3.0], run_id="run-2")])
        after = reader.revision()
        assert after[0] == before[0]  # the reader wrote nothing itself
        assert after[1] != before[1]
        group = reader.system_model(*DOCK).groups[0]
        assert (group.attempts, group.p, group.s, group.f) == (2, 0.5, 3.0, 5.0)


def test_a_closed_store_says_so(locate):
    s = ModelStore(locate("s.db"))
    s.close()
    s.close()  # twice is fine
    with pytest.raises(ValueError, match="closed"):
        s.counts()
    with pytest.raises(ValueError, match="closed"):
        s.record_trials([trial(["success"])])


# ------------------------------------------------------- calibration data


def test_export_import_round_trips_exactly(tmp_path, locate):
    path = tmp_path / "calib.jsonl"
    with ModelStore() as a:
        a.record_trials(mixed_records())
        assert a.export_jsonl(path) == 4
    first = path.read_text()
    with ModelStore(locate("b.db")) as b:
        assert b.import_jsonl(path) == 4
        assert b.trials() == mixed_records()
        again = io.StringIO()
        assert b.export_jsonl(again) == 4
    assert again.getvalue() == first
    assert sorted(p.name for p in tmp_path.iterdir() if "jsonl" in p.name) == ["calib.jsonl"]


def test_export_selects_by_operator():
    with ModelStore() as s:
        s.record_trials(mixed_records())
        for operator, runs in ((ALL, 4), (None, 2), ("alice", 1), ("nobody", 0)):
            out = io.StringIO()
            assert s.export_jsonl(out, operator=operator) == runs
            lines = [json.loads(x) for x in out.getvalue().splitlines()]
            assert len(lines) == runs
            if operator is not ALL:
                assert {x["operator"] for x in lines} <= {operator}


def test_import_prefixes_run_ids_and_takes_minimal_lines():
    lines = [
        {
            "agent": "crane",
            "skill": "crane.lift",
            "run_id": "c1",
            "completed": True,
            "attempts": [{"duration": 5, "failures_before": 0, "outcome": "success", "t_start": 0}],
        },
        "",  # blank lines are skipped
    ]
    text = "\n".join(json.dumps(x) if x else x for x in lines)
    with ModelStore() as s:
        assert s.import_jsonl(io.StringIO(text), run_id_prefix="cal/") == 1
        (rec,) = s.trials()
    assert rec == TrialRecord(
        "cal/c1", "crane", "crane.lift", None, (AttemptRecord(0, "success", 5.0, 0.0),), True
    )
    assert rec.duration == 5.0 and rec.prediction is None and rec.node is None


def test_a_bad_line_imports_nothing(tmp_path):
    path = tmp_path / "calib.jsonl"
    good = json.dumps(mixed_records()[0].to_json())
    path.write_text(good + "\n" + good.replace('"completed": true', '"completed": 1') + "\n")
    with ModelStore() as s:
        s.record_trials([trial(["success"], run_id="already")])
        with pytest.raises(ValueError) as raised:
            s.import_jsonl(path)
        assert str(raised.value).startswith(f"1 bad line in {path}; nothing imported:\n{path}:2: ")
        assert s.counts() == {"trials": 1, "attempts": 1}
        with pytest.raises(ValueError, match=r"nope\.jsonl: cannot read"):
            s.import_jsonl(tmp_path / "nope.jsonl")
        assert s.import_jsonl(io.StringIO(good)) == 1


outcome = st.sampled_from(("failure", "catastrophic"))
seconds = st.floats(min_value=0, max_value=1e6, allow_nan=False, allow_infinity=False)
names = st.text(min_size=1, max_size=6).filter(str.strip)
param_values = (
    st.booleans()
    | st.integers(-(2**40), 2**40)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=6)
)


@st.composite
def trial_records(draw):
    failures = draw(st.lists(outcome, max_size=4))
    completed = draw(st.booleans()) or not failures
    outcomes = [*failures, "success"] if completed else failures
    durations = draw(st.lists(seconds, min_size=len(outcomes), max_size=len(outcomes)))
    starts = sorted(draw(st.lists(seconds, min_size=len(outcomes), max_size=len(outcomes))))
    operator = draw(st.one_of(st.none(), st.sampled_from(("alice", "bob", "ünïcode \u2028"))))
    return TrialRecord(
        run_id=draw(st.text(min_size=1, max_size=8).filter(str.strip)),
        agent="crane",
        skill=draw(st.sampled_from(("crane.lift", "crane.dock"))),
        operator=operator,
        attempts=tuple(
            AttemptRecord(i, o, d, t)
            for i, (o, d, t) in enumerate(zip(outcomes, durations, starts, strict=True))
        ),
        completed=completed,
        prediction=draw(st.one_of(st.none(), seconds)) if operator else None,
        duration=draw(st.one_of(st.none(), seconds)),
        node=draw(st.one_of(st.none(), st.just("square/side[1]/dock_second"))),
        params=draw(st.one_of(st.none(), st.dictionaries(names, param_values, max_size=3))),
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(trial_records(), max_size=6))
def test_any_valid_trials_round_trip_through_store_and_jsonl(records):
    with ModelStore() as a, ModelStore() as b:
        a.record_trials(records)
        assert a.trials() == records
        text = io.StringIO()
        a.export_jsonl(text)
        b.import_jsonl(io.StringIO(text.getvalue()))
        assert b.trials() == records
        for agent_skill in a.skills():
            assert a.system_attempts(*agent_skill) == [
                x.to_attempt()
                for r in records
                if r.performer is Performer.SYSTEM and (r.agent, r.skill) == agent_skill
                for x in r.attempts
            ]


# ------------------------------------------------------------- bad input


def test_bad_store_arguments_raise_value_errors():
    with ModelStore() as s:
        with pytest.raises(ValueError, match="use record_trial for one"):
            s.record_trials(trial(["success"]))
        with pytest.raises(ValueError, match=r"records\[1\] must be a TrialRecord"):
            s.record_trials([trial(["success"]), "trial"])
        with pytest.raises(ValueError, match="operator must be a non-empty"):
            s.human_history(None, *DOCK)
        with pytest.raises(ValueError, match="skill must be a non-empty"):
            s.system_model("manipulator", "")
        with pytest.raises(ValueError, match="run_id_prefix must be a string"):
            s.import_jsonl(io.StringIO(""), run_id_prefix=3)
        assert s.counts() == {"trials": 0, "attempts": 0}


def test_unusable_paths_are_refused_at_open(tmp_path):
    with pytest.raises(ValueError, match=r"missing.*does not exist"):
        ModelStore(tmp_path / "missing" / "store.db")
    with pytest.raises(ValueError, match="a folder, not a regular file"):
        ModelStore(tmp_path)
    (tmp_path / "plain").write_text("x")
    with pytest.raises(ValueError, match="is not a directory"):
        ModelStore(tmp_path / "plain" / "store.db")
    with pytest.raises(ValueError, match="':memory:' or a file path"):
        ModelStore("")
    for url in ("mysql://u:secret@host/db", "sqlite:///tmp/x.db", "https://example.org/s"):
        with pytest.raises(ValueError) as refused:  # not taken for a file path
            ModelStore(url)
        scheme = url.partition(":")[0]
        assert str(refused.value) == (f"{scheme}://...: not a store this executive opens "
                                      "(give a file path, :memory: or a postgresql:// URL)")


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs Linux /proc")
def test_a_directory_nobody_can_create_files_in_is_refused_at_open():
    # /proc refuses new files even to root, who passes every permission check
    with pytest.raises(ValueError, match=r"^/proc/store\.db: cannot open the model store"):
        ModelStore("/proc/store.db")


def test_files_that_are_not_stores_are_refused_clearly(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("this is not a database, just some notes\n" * 50)
    with pytest.raises(ValueError, match=r"notes\.txt: not a model store \(not an SQLite"):
        ModelStore(text)
    assert text.read_text().startswith("this is not")  # left alone
    other = tmp_path / "other.db"
    raw = sqlite3.connect(other)
    raw.execute("CREATE TABLE birds (name TEXT)")
    raw.commit()
    raw.close()
    with pytest.raises(ValueError, match=r"not a model store .*birds"):
        ModelStore(other)
    raw = sqlite3.connect(other)
    assert raw.execute("PRAGMA journal_mode").fetchone()[0] == "delete"  # untouched
    raw.close()


def test_a_newer_schema_version_is_refused(tmp_path):
    path = tmp_path / "future.db"
    ModelStore(path).close()
    raw = sqlite3.connect(path)
    raw.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    raw.close()
    with pytest.raises(ValueError, match=f"schema version {SCHEMA_VERSION + 1}, newer than"):
        ModelStore(path)


def test_an_empty_file_becomes_a_store(tmp_path):
    path = tmp_path / "touched.db"
    path.touch()
    with ModelStore(path) as s:
        s.record_trials([trial(["success"])])
        assert s.counts() == {"trials": 1, "attempts": 1}


# ------------------------------------------------------------- real processes


def _env():
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def _wait_for(path: Path, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"worker exited ({proc.returncode}) early:\n{out}\n{err}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"worker never created {path}")
        time.sleep(0.005)


def _start(*args: object) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(WORKER), *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
    )


def _finish(procs: list[subprocess.Popen], timeout: float = 60) -> list[str]:
    outputs = []
    try:
        for proc in procs:
            out, err = proc.communicate(timeout=timeout)
            assert proc.returncode == 0, err
            outputs.append(out)
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
    return outputs


# pause 0: the writers contend for every transaction (SQLite's busy handler
# lets one of them run ahead); pause 0.5 ms: their transactions interleave.
@pytest.mark.parametrize("pause", [0.0, 0.0005])
def test_two_processes_writing_at_once_lose_no_row(tmp_path, locate, pause):
    path = locate("shared.db")  # does not exist yet: both writers create it at once
    go = tmp_path / "go"
    count = 300
    procs = [
        _start("write", path, worker, count, pause, tmp_path / f"ready{worker}", go)
        for worker in (0, 1)
    ]
    for worker, proc in enumerate(procs):
        _wait_for(tmp_path / f"ready{worker}", proc)
    go.touch()
    results = [json.loads(out) for out in _finish(procs)]
    # the writers really overlapped, or this test proves nothing
    assert results[0]["start"] < results[1]["end"] and results[1]["start"] < results[0]["end"]

    expected = {w: [r for task in store_worker.make_tasks(w, count) for r in task] for w in (0, 1)}
    with ModelStore(path) as s:
        assert s.integrity_check() == "ok"
        stored = s.trials()
        attempts = sum(len(r.attempts) for rs in expected.values() for r in rs)
        assert s.counts() == {"trials": len(expected[0]) + len(expected[1]), "attempts": attempts}
        for w in (0, 1):  # each writer's rows, exact and in its own order
            assert [r for r in stored if r.run_id.startswith(f"w{w}-")] == expected[w]
        # each task's segments are adjacent: a transaction is never split
        for a, b in itertools.pairwise(stored):
            if a.performer is Performer.SYSTEM and not a.completed:
                assert b.run_id == a.run_id and b.performer is Performer.OPERATOR
    writers = [r.run_id[:2] for r in stored]
    switches = sum(a != b for a, b in itertools.pairwise(writers))
    assert switches >= (10 if pause else 1)


def _open_all_at_once(tmp_path, paths, processes: int) -> None:
    """`processes` workers, all ready, open (and write to) every store of
    `paths` at the same moment."""
    go = tmp_path / "go"
    procs = [_start("open", tmp_path / f"ready{k}", go, *paths) for k in range(processes)]
    for k, proc in enumerate(procs):
        _wait_for(tmp_path / f"ready{k}", proc)
    go.touch()
    _finish(procs)


def test_many_processes_creating_the_same_fresh_stores_at_once(tmp_path, locate, backend):
    paths = [locate(f"fresh{n}.db") for n in range(30 if backend == "sqlite" else 8)]
    _open_all_at_once(tmp_path, paths, 6)
    (task,) = store_worker.make_tasks(9, 1)
    for path in paths:
        with ModelStore(path) as s:
            assert s.trials() == task * 6
            assert s.integrity_check() == "ok"


def test_eight_first_runs_at_once_seed_a_fresh_store_once(tmp_path, locate):
    # Issue 28: "is it seeded?" and the seeding were two transactions, so
    # two or three of eight processes each imported the calibration.
    path = locate("fresh.db")
    go = tmp_path / "go"
    procs = [_start("seed", tmp_path / f"ready{k}", go, path) for k in range(8)]
    for k, proc in enumerate(procs):
        _wait_for(tmp_path / f"ready{k}", proc)
    go.touch()
    outputs = _finish(procs)
    seeds = store_worker.seed_trials()
    assert sorted(int(out) for out in outputs) == [0] * 7 + [len(seeds)]
    with ModelStore(path) as s:
        assert s.trials() == seeds
        assert s.integrity_check() == "ok"


def test_seeding_once_records_nothing_where_the_prefix_is_there(store):
    seeds = store_worker.seed_trials()
    assert store.record_trials_once(seeds, store_worker.SEED_PREFIX) == len(seeds)
    assert store.record_trials_once(seeds, store_worker.SEED_PREFIX) == 0
    assert store.trials() == seeds
    assert store.record_trials_once([], "x") == 0
    with pytest.raises(ValueError, match="run_id_prefix must be a non-empty string"):
        store.record_trials_once(seeds, "")


def test_many_processes_opening_the_same_version_1_stores_migrate_each_once(tmp_path):
    paths = [tmp_path / f"old{n}.db" for n in range(10)]
    for path in paths:
        _version_1_store(path)
    _open_all_at_once(tmp_path, paths, 4)
    (task,) = store_worker.make_tasks(9, 1)
    for path in paths:
        with ModelStore(path) as s:
            old, *new = s.trials()
            assert old.run_id == "old#1" and old.params is None
            assert new == task * 4  # every writer's trials, with their params
            assert s.integrity_check() == "ok"


def test_another_process_s_commit_changes_revision_and_the_models(tmp_path, locate):
    path = locate("shared.db")
    go = tmp_path / "go"
    own = [
        trial(["failure", "success"], [5.0, 7.0], skill="manipulator.grasp"),
        trial(["success"], [4.0], skill="manipulator.dock"),
    ]
    (task,) = store_worker.make_tasks(9, 1)  # what the worker records
    theirs = [r for r in task if r.performer is Performer.SYSTEM]
    assert theirs  # the worker writes system attempts, or this proves nothing
    with ModelStore(path) as reader:
        reader.record_trials(own)
        before = reader.revision()
        models = {r.skill: reader.system_model(r.agent, r.skill) for r in own}
        contexts = {r.skill: reader.system_model(r.agent, r.skill, FIRST) for r in own}
        proc = _start("open", tmp_path / "ready", go, path)
        _wait_for(tmp_path / "ready", proc)
        assert reader.revision() == before  # nothing written yet
        go.touch()
        _finish([proc])
        after = reader.revision()
        assert after[0] == before[0] and after[1] != before[1]
        for skill, model in models.items():
            attempts = [
                a.to_attempt() for r in own + theirs if r.skill == skill for a in r.attempts
            ]
            expected = SystemModel.from_attempts(attempts)
            assert reader.system_model("manipulator", skill).groups == expected.groups
            if any(r.skill == skill for r in theirs):
                assert expected.groups != model.groups
            # the models of a context follow too (the worker's trials are of the first end)
            mine = [a.to_attempt() for r in theirs if r.skill == skill for a in r.attempts]
            of_first = SystemModel.for_context(
                SystemModel.from_attempts(mine) if mine else None, expected
            )
            context = reader.system_model("manipulator", skill, FIRST)
            assert context.groups == of_first.groups
            if mine:
                assert context.groups != contexts[skill].groups


def _hang(tmp_path, path):
    marker = tmp_path / "marker"
    proc = subprocess.Popen(
        [sys.executable, str(WORKER), "hang", str(path), str(marker)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(),
    )
    _wait_for(marker, proc)
    state = json.loads(marker.read_text())
    if str(path).startswith("postgresql://"):
        # The worker is inside its transaction: it holds the writers' lock,
        # and none of its rows is visible to another session.
        import psycopg

        with psycopg.connect(str(path), autocommit=True) as raw:
            held = raw.execute(
                "SELECT COUNT(*) FROM pg_locks WHERE locktype = 'advisory' AND granted"
            ).fetchone()[0]
            assert held == 1
            assert (
                raw.execute(
                    "SELECT COUNT(*) FROM trials WHERE run_id = %s", (store_worker.VICTIM_RUN,)
                ).fetchone()[0]
                == 0
            )
        return path, proc
    # The worker is inside its transaction: it holds the write lock, its rows
    # are on disk in the WAL file, and none of them is visible to a reader.
    assert Path(f"{path}-wal").stat().st_size > state["wal_before"]
    raw = sqlite3.connect(path, timeout=0.1)
    with pytest.raises(sqlite3.OperationalError, match="locked"):
        raw.execute("BEGIN IMMEDIATE")
    assert (
        raw.execute(
            "SELECT COUNT(*) FROM trials WHERE run_id = ?", (store_worker.VICTIM_RUN,)
        ).fetchone()[0]
        == 0
    )
    raw.close()
    return path, proc


def _check_after_victim(path):
    committed = [r for task in store_worker.committed_tasks() for r in task]
    with ModelStore(path) as s:
        assert s.integrity_check() == "ok"
        assert s.trials() == committed  # every committed trial, nothing of the victim
        assert store_worker.VICTIM_RUN not in s.runs()
        assert s.counts() == {
            "trials": len(committed),
            "attempts": sum(len(r.attempts) for r in committed),
        }
        victim = store_worker.victim_task()
        s.record_trials(victim)  # the store takes new writes
        assert s.trials(run_id=store_worker.VICTIM_RUN) == victim
    with ModelStore(path) as s:
        assert s.trials() == committed + victim


def test_a_writer_killed_mid_transaction_leaves_no_partial_trial(tmp_path, locate):
    path, proc = _hang(tmp_path, locate("victim.db"))
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=20)
    assert proc.returncode == -signal.SIGKILL
    _check_after_victim(path)


def test_a_writer_interrupted_mid_transaction_rolls_back(tmp_path, locate):
    path, proc = _hang(tmp_path, locate("victim.db"))
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 130, err
    committed = [r for task in store_worker.committed_tasks() for r in task]
    assert json.loads(out)["trials"] == len(committed)  # what the writer itself saw after ^C
    _check_after_victim(path)
