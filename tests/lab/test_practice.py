"""The learning-curve study on real people: the practice CSV and its located
errors, the predictors on series small enough to check by hand, the
lookahead's leave-one-person-out, the shipped data set (its size and its
derivation from the original file), the command and EVALUATION.md's
section."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from arbitration.learning import predict
from arbitration.lookahead import TrialTimeModel
from executive.cli import main
from executive.errors import BadInput
from executive.lab import evaluation, practice
from trees.errors import MissionError

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "missions" / "data" / "laptrain"
CSV = SHIPPED / "laptrain.csv"


def write(tmp_path, text: str, name: str = "p.csv") -> str:
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8"))
    return str(path)


# -- the CSV ---------------------------------------------------------------------


def test_a_good_file_in_any_column_and_row_order(tmp_path):
    path = write(
        tmp_path,
        "\ufefftime, trial ,person,task\r\n"
        "8,2,ann,dock\r\n"
        "10,1,ann,dock\r\n"
        "\r\n"
        "12.5,1,bob,dock\r\n"
        "9,2,bob,dock\r\n"
        "7,1,ann,grasp\r\n",
    )
    data = practice.load_practice(path)
    assert data.persons == ("ann", "bob")
    assert data.tasks == ("dock", "grasp")
    assert data.trials == 5
    assert [(s.person, s.task, s.times) for s in data.series] == [
        ("ann", "dock", (10.0, 8.0)),
        ("bob", "dock", (12.5, 9.0)),
        ("ann", "grasp", (7.0,)),
    ]


def test_every_bad_row_is_located_at_once(tmp_path):
    path = write(
        tmp_path,
        "person,task,trial,time\n"
        "01,a,1,5\n"
        "01,a,x,4\n"  # line 3: the trial, column 6
        "02,,1,-3\n"  # line 4: no task (column 4), a negative time (column 7)
        "01,a,1,3\n"  # line 5: trial 1 of 01 again
        "03,a,2,4\n"  # line 6: 03 has no trial 1
        '"q",a,1,2\n'  # line 7: quotes
        "01,a,2\n"  # line 8: three fields
        "01,a,0,inf\n",  # line 9: trial 0, an infinite time
    )
    with pytest.raises(MissionError) as caught:
        practice.load_practice(path)
    assert [(e.line, e.column) for e in caught.value.errors] == [
        (3, 6), (4, 4), (4, 7), (5, 6), (6, 1), (7, 1), (8, 1), (9, 6), (9, 8),
    ]  # fmt: skip
    text = str(caught.value)
    assert f"{path}:3:6: trial must be a whole number from 1 to 1000000, got 'x'" in text
    assert f"{path}:4:7: time must be a positive number up to 1e+12, got '-3'" in text
    assert f"{path}:5:6: person 01, task a: trial 1 again (first on line 2)" in text
    assert f"{path}:6:1: person 03, task a: no trial 1 (trials are numbered 1..n)" in text
    assert f"{path}:8:1: 3 fields; the header has 4" in text


def test_a_bad_header_is_located(tmp_path):
    path = write(tmp_path, "person,task,trial,tme,trial\n01,a,1,5,1\n")
    with pytest.raises(MissionError) as caught:
        practice.load_practice(path)
    assert str(caught.value).splitlines() == [
        f"{path}:1:1: the header lacks time (the columns are person, task, trial, time)",
        f"{path}:1:19: unknown column 'tme' (did you mean 'time'?); "
        "the columns are person, task, trial, time",
        f"{path}:1:23: column 'trial' twice",
    ]
    with pytest.raises(MissionError, match=r":1:1: no header"):
        practice.load_practice(write(tmp_path, "", "empty.csv"))
    with pytest.raises(MissionError, match=r":2:1: no trials"):
        practice.load_practice(write(tmp_path, "person,task,trial,time\n", "header.csv"))
    with pytest.raises(MissionError, match=r":1:5: not UTF-8 text"):
        bad = tmp_path / "latin.csv"
        bad.write_bytes(b"pers\xe9n,task,trial,time\n")
        practice.load_practice(str(bad))


def test_no_file_is_bad_input(tmp_path):
    with pytest.raises(BadInput, match="no such file"):
        practice.load_practice(str(tmp_path / "absent.csv"))


def test_too_few_trials_to_score_exits_2_saying_how_many_a_series_needs(tmp_path, capsys):
    """It printed a table of nan and named a winner, exit 0."""
    assert practice.NEEDED == 4  # 3 seen (the quadratic's, exponential's, power's points)
    rows = "a,t,1,10\na,t,2,8\nb,t,1,12\nb,t,2,9\nb,t,3,7\nb,u,1,5\n"  # 3 at most
    path = write(tmp_path, "person,task,trial,time\n" + rows)
    assert main(["study", "--dataset", path, "--out", path + ".out"]) == 2
    assert not Path(path + ".out").exists()  # refused before a folder is made
    assert capsys.readouterr() == ("", (
        f"executive study: {path}: too few trials: a series needs at least 4 to score the "
        "predictors (predicting trial 4 from the 3 before it), and the longest here has 3\n"
    ))  # fmt: skip


def test_one_series_long_enough_is_scored_with_no_nan(tmp_path):
    rows = "a,t,1,10\na,t,2,8\na,t,3,7\na,t,4,6\nb,t,1,12\nb,t,2,9\nb,t,3,7\nc,t,1,5\n"
    result = practice.run_practice_study(
        practice.load_practice(write(tmp_path, "person,task,trial,time\n" + rows))
    )
    assert {r["predictor"]: r["predictions"] for r in result["overall"]} == dict.fromkeys(
        practice.PREDICTORS, 1
    )  # a's trial 4, by every predictor
    assert all(r["method"] == "single" for r in result["against_paper"])  # a alone
    assert "nan" not in practice.text(result)


@pytest.mark.parametrize(
    ("times", "shown"),
    [
        ("10,10,1,5e-324", "4.94066e-324 to 10"),  # an error of trial 4 is inf
        ("1e-300,1,1,1", "1e-300 to 1"),  # the lookahead's prediction overflows
    ],
)
def test_times_too_far_apart_to_score_exit_2_not_nan_or_a_traceback(
    tmp_path, capsys, times, shown
):
    rows = "".join(f"a,t,{k},{t}\n" for k, t in enumerate(times.split(","), start=1))
    path = write(tmp_path, "person,task,trial,time\n" + rows)
    assert main(["study", "--dataset", path]) == 2
    assert capsys.readouterr() == ("", (
        f"executive study: {path}: the times, from {shown}, are too far apart to score: the "
        "predictions overflow (are they all in one unit?)\n"
    ))  # fmt: skip


def test_a_malformed_row_exits_2_with_its_location_and_no_traceback(tmp_path, capsys):
    path = write(tmp_path, "person,task,trial,time\n01,a,1,5\n01,a,2,fast\n")
    assert main(["study", "--dataset", path]) == 2
    err = capsys.readouterr().err
    assert err == f"{path}:3:8: time must be a positive number up to 1e+12, got 'fast'\n"
    assert main(["study", "--dataset", path, "--trials", "5"]) == 2
    assert "--trials: for simulated operators, not with --dataset" in capsys.readouterr().err
    assert main(["study", "--dataset", str(CSV), "--out", path]) == 2
    assert f"{path}: a file, not a folder: refusing to write" in capsys.readouterr().err


# -- the predictors ----------------------------------------------------------------

TINY = "person,task,trial,time\nA,t,1,10\nA,t,2,8\nA,t,3,6\nA,t,4,5\nB,t,1,12\nB,t,2,9\nB,t,3,6\n"


@pytest.fixture
def tiny(tmp_path):
    return practice.load_practice(write(tmp_path, TINY))


def test_the_baselines_and_the_papers_predictor_on_a_tiny_series(tiny):
    a = tiny.series[0]
    by_name = practice.predictors()
    assert [by_name["last trial"](tiny, a, j) for j in range(4)] == [None, 10.0, 8.0, 6.0]
    assert [by_name["mean so far"](tiny, a, j) for j in range(4)] == [None, 10.0, 9.0, 8.0]
    assert by_name["paper"](tiny, a, 0) is None
    for j in range(1, 4):
        assert by_name["paper"](tiny, a, j) == predict(a.times[:j]).value
    assert by_name["quadratic"](tiny, a, 2) is None  # below its three points


def test_the_study_scores_each_prediction_relative_to_the_actual_trial(tiny):
    result = practice.run_practice_study(tiny)
    last = practice.errors_by_trial(result, "last trial")
    # A: 10 -> 8, 8 -> 6, 6 -> 5; B: 12 -> 9, 9 -> 6
    assert last[1] == pytest.approx((2 / 8 + 3 / 9) / 2)
    assert last[2] == pytest.approx((2 / 6 + 3 / 6) / 2)
    assert last[3] == pytest.approx(1 / 5)
    mean = practice.errors_by_trial(result, "mean so far")
    assert mean[2] == pytest.approx((3 / 6 + 4.5 / 6) / 2)
    overall = {r["predictor"]: r for r in result["overall"]}
    assert overall["last trial"]["mean_relative_error"] == pytest.approx(1 / 5)  # j >= 3 only
    assert overall["last trial"]["predictions"] == 1
    assert 0 in practice.errors_by_trial(result, "lookahead")  # it alone predicts trial 1
    assert result["best"] in practice.PREDICTORS
    assert result["best_against_runner_up"]["runner_up"] != result["best"]


def _same(p, q):
    """Two predictions equal up to rounding: the study leaves a person out
    by taking their sums from everyone's."""
    return p.source == q.source and dataclasses.astuple(p)[:3] == pytest.approx(
        dataclasses.astuple(q)[:3], rel=1e-12
    )


def test_the_lookahead_is_told_one_attempt_per_trial_and_leaves_the_person_out(tiny):
    a, b = tiny.series
    made = practice.lookahead_model(tiny, a, 2).predict("t", 3)
    own, one = {"t": (10.0, 8.0)}, {"t": 1.0}
    by_hand = TrialTimeModel(own, {"t": [b.times]}, {}, retries=one)
    assert _same(made, by_hand.predict("t", 3))
    with_self = TrialTimeModel(own, {"t": [b.times, a.times]}, {}, retries=one)
    assert not _same(made, with_self.predict("t", 3))
    default_retries = TrialTimeModel(own, {"t": [b.times]}, {})
    assert made.time < default_retries.predict("t", 3).time


def test_the_lookahead_sees_neither_its_own_future_nor_itself_among_others(tmp_path, tiny):
    changed = TINY.replace("A,t,3,6", "A,t,3,60").replace("A,t,4,5", "A,t,4,50")
    other = practice.load_practice(write(tmp_path, changed, "changed.csv"))
    assert _same(
        practice.lookahead_model(other, other.series[0], 2).predict("t", 3),
        practice.lookahead_model(tiny, tiny.series[0], 2).predict("t", 3),
    )
    # B's prediction does read A's whole series: A is one of B's others
    assert not _same(
        practice.lookahead_model(other, other.series[1], 2).predict("t", 3),
        practice.lookahead_model(tiny, tiny.series[1], 2).predict("t", 3),
    )


def test_a_persons_other_tasks_are_their_own_transfer(tmp_path):
    text = TINY + "A,u,1,3\nA,u,2,2\nB,u,1,30\nB,u,2,20\n"
    data = practice.load_practice(write(tmp_path, text))
    model = practice.lookahead_model(data, data.series[0], 1)
    assert set(model.own_levels) == {"t", "u"}
    assert model.own_levels["u"][1] == 2 and model.own_levels["t"][1] == 1


# -- the shipped data set -----------------------------------------------------------


@pytest.fixture(scope="module")
def shipped():
    return practice.load_practice(str(CSV))


def test_the_shipped_data_set_is_as_its_readme_says(shipped):
    assert len(shipped.persons) == 19
    assert shipped.trials == 226
    assert shipped.tasks == (practice.LAPTRAIN_TASK,)
    lengths = {s.person: len(s.times) for s in shipped.series}
    assert lengths.pop("07") == 10
    assert set(lengths.values()) == {12}
    readme = (SHIPPED / "README.md").read_text(encoding="utf-8")
    assert "| people | 19 (`01` .. `19`) |" in readme
    assert "226: 12 per person, 10 for person `07`" in readme
    assert "License: GPL-3" in readme
    assert (SHIPPED / "COPYING").read_text().lstrip().startswith("GNU GENERAL PUBLIC LICENSE")


def test_the_shipped_csv_is_exactly_the_conversion_of_the_original_file():
    assert CSV.read_text(encoding="utf-8") == practice.laptrain_csv(str(SHIPPED / "Laptrain.rda"))


def test_the_r_reader_reads_the_original_data_frame():
    columns = practice.read_data_frame(str(SHIPPED / "Laptrain.rda"), "Laptrain")
    assert list(columns) == ["Obs", "Part", "trial", "Duration"]
    assert columns["Obs"] == list(range(1, 227))
    assert columns["Part"][:13] == ["01"] * 12 + ["02"]
    assert columns["Duration"][0] == pytest.approx(9.2405283610026)
    # Python's own values, as the CSV writes them (no numpy or pandas scalars)
    assert {type(v) for v in columns["trial"] + columns["Duration"]} == {int, float}


def test_the_r_reader_refuses_what_is_not_r_data(tmp_path):
    path = tmp_path / "x.rda"
    path.write_bytes(b"person,task\n")
    with pytest.raises(ValueError, match="not an R data file"):
        practice.read_data_frame(str(path), "Laptrain")
    with pytest.raises(ValueError, match="no data frame 'Other' \\(objects: Laptrain\\)"):
        practice.read_data_frame(str(SHIPPED / "Laptrain.rda"), "Other")


def test_the_study_command_on_the_shipped_data(tmp_path, capsys):
    assert main(["study", "--dataset", str(CSV), "--out", str(tmp_path), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    saved = json.loads((tmp_path / "real.json").read_text())
    assert printed == saved
    assert saved["persons"] == 19 and saved["trials"] == 226
    overall = {r["predictor"]: r["mean_relative_error"] for r in saved["overall"]}
    assert set(overall) == set(practice.PREDICTORS)
    assert all(math.isfinite(e) and e > 0 for e in overall.values())
    assert saved["best"] == min(overall, key=overall.__getitem__)
    assert not (tmp_path / "study.json").exists()  # the simulated study did not run


# -- EVALUATION.md ---------------------------------------------------------------------


def test_the_evaluation_section_says_who_wins_from_the_json(tiny):
    result = practice.run_practice_study(tiny)
    section = evaluation.practice_section(result)
    best = result["best"]
    overall = {r["predictor"]: r["mean_relative_error"] for r in result["overall"]}
    assert f"| {best} | **{overall[best]:.3f}** |" in section
    assert f"Lowest error: {best} ({overall[best]:.3f})" in section
    result["best"] = "paper"  # the page follows the data, whatever they say
    assert "| paper | **" in evaluation.practice_section(result)


def test_the_data_set_is_not_one_of_the_bundled_examples():
    from executive.examples import bundled_files

    assert all(p.parts[0] != "data" for p in bundled_files())
    assert any(p.name == "square.yaml" for p in bundled_files())


# -- hostile files: bounded time and memory, a located error, no traceback ---------


def _study_in_a_subprocess(path: str) -> subprocess.CompletedProcess[str]:
    """`study --dataset path` in a child limited to 1 GB and 60 s: a check
    sized by a number in the file would be killed, not finish."""
    code = (
        "import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30));"
        "from executive.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    return subprocess.run(
        [sys.executable, "-c", code, "study", "--dataset", path, "--out", path + ".out"],
        capture_output=True,
        text=True,
        timeout=60,
    )


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ("a,t,1,5\na,t,1000000000,4\n", ":3:5: trial must be a whole number from 1 to 1000000"),
        ("a,t,1,5\na,t,1000000,4\n", ":2:1: person a, task t: no trial 2, 3, 4, 5, 6"),
        ("a,t,1,5\na,t," + "9" * 5000 + ",4\n", ":3:5: trial must be a whole number"),
        ("a,t,1,1e308\na,t,2,1e308\n", ":2:7: time must be a positive number up to 1e+12"),
    ],
)
def test_a_hostile_csv_is_bad_input_at_once(tmp_path, rows, message):
    path = write(tmp_path, "person,task,trial,time\n" + rows)
    done = _study_in_a_subprocess(path)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert done.stderr.startswith(path + message), done.stderr
    assert not Path(path + ".out").exists()


def test_times_at_the_bound_are_studied(tmp_path):
    rows = "".join(f"{p},t,{k},{practice.MAX_TIME:g}\n" for p in "ab" for k in (1, 2, 3, 4))
    data = practice.load_practice(write(tmp_path, "person,task,trial,time\n" + rows))
    practice.run_practice_study(data)  # the fits stay finite: no OverflowError


def test_the_study_reads_each_persons_series_a_bounded_number_of_times(tmp_path, monkeypatch):
    # leave one person out by subtraction: the work is linear in the file,
    # not quadratic (a file of 2,000 people ran for minutes)
    from arbitration.lookahead import Others

    rows = ["person,task,trial,time"]
    for p in range(60):
        rows += [f"p{p},t,{k},{30.0 * k**-0.3 + p % 7:.3f}" for k in range(1, 7)]
    data = practice.load_practice(write(tmp_path, "\n".join(rows) + "\n"))
    summed = []
    plus = Others.plus

    def counting(self, sequences, sign):
        summed.append(sum(len(s) for s in sequences.values()))
        return plus(self, sequences, sign)

    monkeypatch.setattr(Others, "plus", counting)
    result = practice.run_practice_study(data)
    assert result["overall"]  # the study ran, every person's every trial predicted
    assert sum(summed) == 2 * 60  # everyone once, then each person taken out once
