"""EVALUATION.md: every figure of the sweep's prose is one of summary.json,
the verdicts are read off the paired intervals, the hand-written notes hold
no figures, and the committed page is what the committed data render."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from executive.lab import evaluation, report
from tests.lab.test_report import PRICES, made_up_rows

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "evaluation"
NUMBER = re.compile(r"[+-]?\d{1,3}(?:,\d{3})+(?:\.\d+)?|[+-]?\d+(?:\.\d+)?")  # 242,456 is one


def numbers_in(value) -> list[float]:
    """Every number of a summary, including those inside its strings."""
    if isinstance(value, bool) or value is None:
        return []
    if isinstance(value, int | float):
        return [float(value)]
    if isinstance(value, str):
        return [float(n) for n in NUMBER.findall(value)]
    items = value.values() if isinstance(value, dict) else value
    return [n for item in items for n in numbers_in(item)]


def renderings(summary) -> set[str]:
    """Each number of `summary` written in every way the page writes one."""
    out = set()
    for v in numbers_in(summary):
        out |= {f"{v:.1f}", f"{v:+.1f}", f"{v:.2f}", f"{v:g}", f"{100 * v:.0f}", f"{v:,.0f}"}
    return out


def figures_of(text: str, summary: dict) -> list[str]:
    """The numbers in rendered text, leaving out code spans and policy names."""
    text = re.sub(r"`[^`]*`", "", text)
    for name in sorted(summary["spec"]["policies"], key=len, reverse=True):
        text = text.replace(name, "")
    return NUMBER.findall(text)


def made_up_summary():
    spec, rows = made_up_rows(failing=("autonomous",))
    operator = [
        {**r, "policy": "operator", "sim_time": r["sim_time"] - 40.0, "cost": r["cost"] - 40.0}
        for r in rows
        if r["policy"] == "principled"
    ]
    spec = report.SweepSpec(**{**spec.__dict__, "policies": (*spec.policies, "operator")})
    return report.summarize(spec, rows + operator, PRICES)


def committed_summary():
    return json.loads((COMMITTED / "square" / "summary.json").read_text())


@pytest.mark.parametrize("make", [made_up_summary, committed_summary])
def test_every_figure_of_the_sweeps_prose_comes_from_summary_json(make):
    summary = make()
    text = evaluation.square_section(summary)
    allowed = renderings(summary)
    for key in ("operator_trials", "trials_below_floor"):  # the test bed's check sums them
        allowed.add(f"{sum(r.get(key) or 0 for r in summary['rows']):,}")
    figures = figures_of(text, summary)
    assert len(figures) > 20
    assert [f for f in figures if f not in allowed] == []


def test_a_figure_not_in_the_summary_would_be_caught():
    summary = made_up_summary()
    text = evaluation.square_section(summary) + " principled completes 97.3 of them"
    assert "97.3" in [f for f in figures_of(text, summary) if f not in renderings(summary)]


def test_the_reading_states_the_verdicts_on_cost():
    summary = made_up_summary()
    text = evaluation.reading(summary)
    by = {r["policy"]: r for r in summary["rows"]}
    assert evaluation.cost_verdict(by["autonomous"]) == "principled is cheaper"
    assert evaluation.cost_verdict(by["operator"]) == "operator is cheaper"
    assert "It is cheaper than `autonomous`" in text
    assert "It costs more than `operator` (-40.0 [-40.0, -40.0])" in text
    # the fixed policies completing as many missions, and the one that wins
    assert "(`operator`: 0 failed), `operator` (-40.0 [-40.0, -40.0]) is cheaper" in text
    # autonomous fails, so on time alone it would look better than it is
    assert "it fails 3 of 6 missions (50% succeed)" not in text  # it is not faster here
    assert "No lower bound on mission time is in this sweep yet" in text


def test_faster_on_time_yet_costlier_is_said():
    spec, rows = made_up_rows(failing=("autonomous",))
    rows = [
        {**r, "sim_time": r["sim_time"] - 60.0, "cost": r["cost"] - 60.0}
        if r["policy"] == "autonomous"
        else r
        for r in rows
    ]
    summary = report.summarize(spec, rows, PRICES)
    text = evaluation.reading(summary)
    assert "`autonomous` is faster (-30.0 [-30.0, -30.0] s) yet costs more" in text
    assert "it fails 3 of 6 missions (50% succeed)" in text


def test_the_notes_hold_no_hand_written_figures():
    notes = (COMMITTED / "notes.md").read_text()
    assert evaluation.hand_written_figures(notes) == []
    assert evaluation.hand_written_figures("about 130 s, 43% of them, 1 ms") == [
        "130 s",
        "43%",
        "1 ms",
    ]


def test_the_committed_page_is_what_the_committed_data_render():
    assert (ROOT / "EVALUATION.md").read_text(encoding="utf-8") == evaluation.render(str(COMMITTED))


def made_up_lookahead_summary():
    """principled, autonomous (fails), oracle; operator 40 cheaper than
    principled; lookahead 30 cheaper; lookahead:no-practice 12 costlier than
    lookahead."""
    spec, rows = made_up_rows(failing=("autonomous",))
    principled = [r for r in rows if r["policy"] == "principled"]

    def shifted(policy, by):
        return [{**r, "policy": policy, "sim_time": r["sim_time"] + by, "cost": r["cost"] + by}
                for r in principled]  # fmt: skip

    extra = [*shifted("operator", -40.0), *shifted("lookahead", -30.0),
             *shifted("lookahead:no-practice", -18.0)]  # fmt: skip
    policies = (*spec.policies, "operator", "lookahead", "lookahead:no-practice")
    spec = report.SweepSpec(**{**spec.__dict__, "policies": policies})
    return report.summarize(spec, rows + extra, PRICES)


def test_lookahead_is_read_against_principled_and_every_fixed_policy():
    summary = made_up_lookahead_summary()
    by = {r["policy"]: r for r in summary["rows"]}
    assert by["lookahead"]["cost_vs_lookahead"] is None
    assert by["principled"]["cost_vs_lookahead"] == pytest.approx(30.0)
    assert evaluation.lookahead_verdict(by["principled"]) == "lookahead is cheaper"
    assert evaluation.lookahead_verdict(by["operator"]) == "operator is cheaper"
    text = evaluation.lookahead_reading(summary)
    assert "It is cheaper than `principled` (+30.0 [+30.0, +30.0])" in text
    assert "It costs more than `operator` (-10.0 [-10.0, -10.0])" in text
    # autonomous fails missions, so it is no rival; operator is, and wins
    assert "at least as many missions (`principled`, `operator`), `operator`" in text
    assert "here `lookahead` is worse" in text
    table = evaluation.lookahead_table(summary)
    row = "| novice | operator | 100% / 100% | -10.0 [-10.0, -10.0] | operator is cheaper |"
    assert row in table
    ablation = evaluation.ablation_reading(summary)
    assert "| novice | no-practice | +12.0 [+12.0, +12.0] | the part pays |" in ablation


def test_no_clear_winner_is_said_as_such():
    summary = made_up_lookahead_summary()
    rows = [r for r in summary["rows"] if r["policy"] != "operator"]
    text = evaluation.lookahead_reading({**summary, "rows": rows})
    assert "No policy among `principled` and the fixed policies" in text


def test_every_figure_of_the_lookahead_prose_comes_from_summary_json():
    summary = made_up_lookahead_summary()
    text = evaluation.lookahead_section(summary, summary, summary)
    figures = figures_of(text, summary)
    assert len(figures) > 10
    assert [f for f in figures if f not in renderings(summary)] == []


def test_the_speed_table_says_over_how_many_repeats_each_figure_was_taken():
    figures = {"decision_lookahead_us_median": 512.0, "decision_lookahead_repeats": 7,
               "decision_lookahead_us_p90": 640.0, "sweep_speedup": 1.95,
               "sweep_pairs": 3}  # fmt: skip
    table = evaluation.bench_section(figures)
    assert "each one's least of 7 runs (µs) | 512.00 | ≤ 100 (issue 24) |" in table
    assert "| the same, 90th percentile (µs) | 640.00 | ≤ 200 (issue 24) |" in table
    assert "the median of 3 pairs run back to back | 1.95 | ≥ 1.9 |" in table
    # a bench run from before the repeats were recorded does not claim a number
    older = evaluation.bench_section({"sweep_speedup": 1.95})
    assert "median of several pairs" in older and "| `floor_ratio` |" in older


def test_the_floor_check_counts_every_trial_and_says_when_some_fall_below():
    rows = [{"operator_trials": 3, "trials_below_floor": 0},
            {"operator_trials": 1204, "trials_below_floor": 0}]
    note = evaluation.floor_check_note({"rows": rows})
    assert "Of the 1,207 operator trials" in note and "0 took less" in note and "none" in note
    rows[0]["trials_below_floor"] = 2
    assert "2 took less" in evaluation.floor_check_note({"rows": rows})
    assert "were not the operator's" in evaluation.floor_check_note({"rows": rows})
    older = [{"operator_trials": None, "trials_below_floor": None}]
    assert "run before the check" in evaluation.floor_check_note({"rows": older})


def test_the_renderer_refuses_a_bad_output_or_a_missing_folder(tmp_path, capsys):
    import os

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert evaluation.main(["evaluation", str(fifo)]) == 2  # would block for ever
    assert "refusing to write the evaluation there" in capsys.readouterr().err
    assert evaluation.main([str(tmp_path / "nothing"), str(tmp_path / "E.md")]) == 2
    assert "not a folder of the evaluation's results" in capsys.readouterr().err
    assert not (tmp_path / "E.md").exists()


def test_the_store_figures_are_rendered_when_measured(tmp_path):
    import shutil

    for name in ("square", "study"):
        if (COMMITTED / name).exists():
            shutil.copytree(COMMITTED / name, tmp_path / name)
    shutil.copy(COMMITTED / "bench.json", tmp_path / "bench.json")
    assert "The model store on each backend" not in evaluation.render(str(tmp_path))
    figures = {backend: {str(w): {"trials_per_s": 100.0 * w + k, "decisions_per_s": 10.0 + k}
                         for w in (1, 8)}
               for k, backend in enumerate(("sqlite", "postgresql"))}  # fmt: skip
    (tmp_path / "bench_stores.json").write_text(json.dumps({"stores": figures}))
    text = evaluation.render(str(tmp_path))
    assert "The model store on each backend" in text
    assert "| postgresql | 8 | 801 | 11 |" in text and "| sqlite | 1 | 100 | 10 |" in text
