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
NUMBER = re.compile(r"[+-]?\d+(?:\.\d+)?")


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
        out |= {f"{v:.1f}", f"{v:+.1f}", f"{v:.2f}", f"{v:g}", f"{100 * v:.0f}"}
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
