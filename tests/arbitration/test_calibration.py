"""The calibration format (arbitration/calibration.py): one trial per line
with sorted keys, every bad line reported with its location, a file
replaced whole."""

from __future__ import annotations

import io
import json
import re

import pytest

from arbitration.calibration import read_trials, write_trials
from arbitration.records import AttemptRecord, TrialRecord
from tests.arbitration.builders import mixed_records


def test_written_trials_read_back_equal_and_in_order(tmp_path):
    path = tmp_path / "calib.jsonl"
    assert write_trials(mixed_records(), path) == 4
    assert read_trials(path) == mixed_records()
    stream = io.StringIO()
    assert write_trials(reversed(mixed_records()), stream) == 4
    assert read_trials(io.StringIO(stream.getvalue())) == mixed_records()[::-1]
    assert write_trials([], io.StringIO()) == 0


def test_one_trial_per_line_with_sorted_keys():
    out = io.StringIO()
    write_trials(mixed_records()[:1], out)
    (line,) = out.getvalue().splitlines()
    assert line == (
        '{"agent": "manipulator", "attempts": [{"duration": 20.1, "failures_before": 0, '
        '"outcome": "failure", "t_start": 0.0}, {"duration": 3.3, "failures_before": 1, '
        '"outcome": "catastrophic", "t_start": 20.1}, {"duration": 27.9, "failures_before": 2, '
        '"outcome": "success", "t_start": 23.400000000000002}], "completed": true, '
        '"duration": 51.3, "node": "square/side[0]/dock_first", "operator": null, '
        '"params": {"end": "first", "side": 0}, "prediction": null, "run_id": "calib-0001", '
        '"skill": "manipulator.dock"}'
    )


def test_a_line_written_before_params_were_kept_reads_without_them():
    line = mixed_records()[0].to_json()
    del line["params"]
    (record,) = read_trials(io.StringIO(json.dumps(line)))
    assert record.params is None
    assert record == TrialRecord(**{**vars(mixed_records()[0]), "params": None})


def test_a_path_is_replaced_whole_and_a_missing_directory_refused(tmp_path):
    path = tmp_path / "out.jsonl"
    path.write_text("old content that is longer than the new one\n" * 100)
    assert write_trials(mixed_records()[:2], path) == 2
    assert len(path.read_text().splitlines()) == 2
    assert [p.name for p in tmp_path.iterdir()] == ["out.jsonl"]  # no partial file left
    with pytest.raises(ValueError, match=r"nowhere/out\.jsonl: cannot write"):
        write_trials(mixed_records(), tmp_path / "nowhere" / "out.jsonl")


def test_prefixes_run_ids_skips_blank_lines_and_takes_minimal_lines():
    minimal = {
        "agent": "crane",
        "skill": "crane.lift",
        "run_id": "c1",
        "completed": True,
        "attempts": [{"duration": 5, "failures_before": 0, "outcome": "success", "t_start": 0}],
    }
    text = "\n" + json.dumps(minimal) + "\r\n  \n"
    (record,) = read_trials(io.StringIO(text), run_id_prefix="cal/")
    assert record == TrialRecord(
        "cal/c1", "crane", "crane.lift", None, (AttemptRecord(0, "success", 5.0, 0.0),), True
    )
    assert record.duration == 5.0 and record.prediction is None and record.node is None
    assert read_trials(io.StringIO(text))[0].run_id == "c1"
    # a bad run id is reported as written, not with the prefix before it
    with pytest.raises(ValueError, match="run_id must be a non-empty string, got ' '"):
        read_trials(io.StringIO(json.dumps({**minimal, "run_id": " "})), run_id_prefix="cal/")
    with pytest.raises(ValueError, match="run_id_prefix must be a string"):
        read_trials(io.StringIO(""), run_id_prefix=3)


def good_line(**changes) -> dict:
    line = {
        "agent": "manipulator",
        "skill": "manipulator.dock",
        "run_id": "calib-1",
        "operator": None,
        "completed": True,
        "duration": 30.0,
        "node": None,
        "prediction": None,
        "attempts": [
            {"duration": 10.0, "failures_before": 0, "outcome": "failure", "t_start": 0.0},
            {"duration": 20.0, "failures_before": 1, "outcome": "success", "t_start": 10.0},
        ],
    }
    line.update(changes)
    return line


def bad_attempt(n, **changes) -> list:
    attempts = good_line()["attempts"]
    attempts[n] = {**attempts[n], **changes}
    return attempts


BAD_LINES = [  # (line text, what the message must say)
    ('{"agent": "manipulator", ', "bad JSON"),
    (json.dumps(good_line(skill=None)), "skill must be a non-empty string"),
    (json.dumps({k: v for k, v in good_line().items() if k != "run_id"}), "missing key run_id"),
    (json.dumps(good_line(colour="red")), "unknown key 'colour'"),
    (json.dumps(good_line(completed="yes")), "completed must be true or false"),
    (
        json.dumps(good_line(attempts=bad_attempt(0, duration=-1.5))),
        r"attempts\[0\].duration must not be negative",
    ),
    (
        '{"agent": "manipulator", "skill": "manipulator.dock", "run_id": "x", "completed": true,'
        ' "attempts": [{"duration": NaN, "failures_before": 0, "outcome": "success",'
        ' "t_start": 0}]}',
        r"attempts\[0\].duration must be finite",
    ),
    (
        json.dumps(good_line(attempts=bad_attempt(1, outcome="win"))),
        r"attempts\[1\].outcome must be one of success, failure, catastrophic",
    ),
    (
        json.dumps(good_line(attempts=bad_attempt(1, failures_before=0))),
        r"attempts\[1\].failures_before must be 1",
    ),
    (
        json.dumps(good_line(attempts=bad_attempt(0, failures_before=1.0))),
        r"attempts\[0\].failures_before must be a whole number",
    ),
    (
        json.dumps(good_line(attempts=[{"dur": 1, "failures_before": 0, "outcome": "success"}])),
        r"attempts\[0\]: missing keys duration, t_start; unknown key 'dur'",
    ),
    (json.dumps(good_line(params=["end"])), "params must be a mapping of names to values"),
    (json.dumps(good_line(params={"end": None})), r"params\['end'\] must be a bool, number"),
    (json.dumps(good_line(params={"": 1})), "a name in params must be a non-empty string"),
    (json.dumps(good_line(attempts=[])), "at least one attempt"),
    (json.dumps(good_line(completed=False)), "completed is false but the last attempt succeeded"),
    (json.dumps([1, 2]), "must be a JSON object"),
    ('{"agent": "a", "agent": "b"}', "duplicate key 'agent'"),
]


def test_every_bad_line_is_reported_with_its_location(tmp_path):
    path = tmp_path / "calib.jsonl"
    good = json.dumps(good_line())
    lines = [good]
    for text, _ in BAD_LINES:
        lines += [text, good]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError) as raised:
        read_trials(path)
    message = str(raised.value)
    reported = [x for x in message.splitlines() if x.startswith(f"{path}:")]
    assert len(reported) == len(BAD_LINES), message
    assert message.startswith(f"{len(BAD_LINES)} bad lines in {path}; nothing imported")
    for k, (_, expected) in enumerate(BAD_LINES):
        lineno = 2 + 2 * k
        prefix = f"{path}:{lineno}: "
        assert reported[k].startswith(prefix), reported[k]
        assert re.search(expected, reported[k]), (expected, reported[k])
    (path.parent / "one.jsonl").write_text(good + "\n" + BAD_LINES[0][0] + "\n")
    with pytest.raises(ValueError, match=r"^1 bad line in .*one\.jsonl; nothing imported:\n"):
        read_trials(path.parent / "one.jsonl")


def test_a_stream_is_named_by_its_name_or_as_a_stream():
    stream = io.StringIO("[1]\n")
    with pytest.raises(ValueError, match=r"<stream>:1: a trial must be a JSON object"):
        read_trials(stream)
    stream = io.StringIO("[1]\n")
    stream.name = "piped.jsonl"
    with pytest.raises(ValueError, match=r"piped\.jsonl:1: "):
        read_trials(stream)


def test_a_missing_file_bytes_or_no_file_at_all_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match=r"nope\.jsonl: cannot read"):
        read_trials(tmp_path / "nope.jsonl")
    (tmp_path / "bin.jsonl").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="not UTF-8"):
        read_trials(tmp_path / "bin.jsonl")
    with pytest.raises(ValueError, match="as text"):
        read_trials(io.BytesIO(b"{}"))
    with pytest.raises(ValueError, match="must be a path or a text file"):
        read_trials(42)
