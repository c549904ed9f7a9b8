"""The aggregation of a sweep, on made-up rows whose answers are known:
failed missions priced, BCa intervals over campaigns with their fallbacks,
differences to the myopic reference (not regret) and to a bound."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from arbitration.cost import Prices
from executive.lab import report
from executive.lab.sweep import SweepSpec, mission_seed

ROOT = Path(__file__).resolve().parents[2]
SQUARE = str(ROOT / "missions" / "square.yaml")
PRICES = Prices(failure=1000.0)
BASE = {"principled": 100.0, "autonomous": 130.0, "oracle": 90.0}
OPERATOR_TIME = {"principled": 60.0, "autonomous": 0.0, "oracle": 80.0}


def made_up_rows(campaigns: int = 3, failing: tuple[str, ...] = ()):
    """Sim time = base + 10 c - 5 m; cost = sim time (+ the failure price
    where the mission failed: every mission 0 of the `failing` policies)."""
    spec = SweepSpec(
        mission=SQUARE,
        runs=campaigns,
        policies=tuple(BASE),
        operators=("novice",),
        campaign=2,
    )
    rows = []
    for c in range(campaigns):
        for m in range(2):
            for policy, t in BASE.items():
                failed = policy in failing and m == 0
                time = t + 10 * c - 5 * m
                rows.append(
                    {
                        "campaign": c, "mission": m, "seed": mission_seed(0, c, m),
                        "policy": policy, "operator": "novice",
                        "status": "FAILURE" if failed else "SUCCESS",
                        "sim_time": time, "operator_time": OPERATOR_TIME[policy],
                        "requests": 2, "takeovers": 0, "catastrophic": int(policy == "oracle"),
                        "cost": time + (PRICES.failure if failed else 0.0),
                        "failure_cost": PRICES.failure if failed else 0.0, "attempts": 30,
                    }
                )  # fmt: skip
    return spec, rows


def by_policy(summary):
    return {r["policy"]: r for r in summary["rows"]}


def test_summary_statistics():
    spec, rows = made_up_rows()
    summary = report.summarize(spec, rows, PRICES)
    by = by_policy(summary)
    p = by["principled"]
    assert p["n"] == 6 and p["campaigns"] == 3 and p["failures"] == 0
    assert p["mean_time"] == pytest.approx(100 + 10 - 2.5)
    # three campaigns: too few for a bootstrap, Student's t
    assert p["ci_low"] < p["mean_time"] < p["ci_high"] and p["ci_method"] == "t"
    assert p["mean_cost"] == pytest.approx(p["mean_time"])  # no failure, 1 a second
    # Paired differences are the same in every campaign: exact, degenerate.
    assert by["autonomous"]["vs_principled"] == pytest.approx(30.0)
    assert by["autonomous"]["vs_principled_ci_method"] == "degenerate"
    assert p["vs_reference"] == pytest.approx(10.0)
    assert by["oracle"]["vs_reference"] is None  # the reference is not compared with itself
    assert p["vs_principled"] is None
    # (130 - 107.5 autonomous's cost - principled's) per (60 - 0) / 60 extra operator minute
    assert p["cost_saved_per_operator_minute"] == pytest.approx(30.0)
    assert by["autonomous"]["cost_saved_per_operator_minute"] is None
    assert by["oracle"]["catastrophic"] == 6
    positions = {(r["policy"], r["position"]): r["difference"]
                 for r in summary["vs_reference_by_position"]}  # fmt: skip
    assert positions[("principled", 1)] == pytest.approx(10.0)
    assert positions[("autonomous", 2)] == pytest.approx(40.0)
    assert "regret" not in " ".join(p)  # no difference to the reference is called regret
    assert summary["bound"] is False and p["gap_to_bound"] is None


def test_summary_is_deterministic():
    spec, rows = made_up_rows()
    assert report.summarize(spec, rows, PRICES) == report.summarize(
        spec, list(reversed(rows)), PRICES
    )


# -- failed missions priced ------------------------------------------------------


def test_a_failed_mission_costs_the_failure_price_and_is_compared_on_it():
    spec, rows = made_up_rows(failing=("autonomous",))
    by = by_policy(report.summarize(spec, rows, PRICES))
    auto, p = by["autonomous"], by["principled"]
    assert auto["success_rate"] == pytest.approx(0.5) and auto["failures"] == 3
    assert auto["mean_time"] == pytest.approx(130 + 10 - 2.5)  # time does not see it
    assert auto["mean_cost"] == pytest.approx(auto["mean_time"] + PRICES.failure / 2)
    assert auto["cost_vs_principled"] == pytest.approx(30.0 + PRICES.failure / 2)
    assert auto["cost_vs_principled"] > auto["vs_principled"]
    # principled saves autonomous's failures too, per extra operator minute
    assert p["cost_saved_per_operator_minute"] == pytest.approx(30.0 + PRICES.failure / 2)


def test_the_failure_price_is_the_reports_own_and_never_counted_twice():
    row = {"status": "FAILURE", "cost": 1100.0, "failure_cost": 1000.0}
    assert report.priced(row, PRICES) == pytest.approx(1100.0)
    assert report.priced(row, Prices(failure=50.0)) == pytest.approx(150.0)
    assert report.priced({**row, "status": "SUCCESS", "failure_cost": 0.0}, PRICES) == 1100.0
    # A row written before failures were priced: its cost is what it spent.
    legacy = {"status": "FAILURE", "cost": 100.0}
    assert report.priced(legacy, PRICES) == pytest.approx(1100.0)
    assert report.priced(legacy, Prices()) == pytest.approx(100.0)


def test_the_square_prices_its_failed_missions():
    prices = report.mission_prices(SQUARE)
    assert prices.failure > 0
    assert (prices.operator, prices.autonomous) == (1.0, 1.0)


# -- intervals --------------------------------------------------------------------


def test_bca_interval_of_a_large_normal_sample():
    values = np.random.default_rng(0).normal(50.0, 10.0, size=400)
    interval = report.campaign_interval(values, seed=3)
    assert interval.method == "BCa"
    assert interval.mean == pytest.approx(values.mean())
    assert interval.low < 50.0 < interval.high
    assert interval.high - interval.low == pytest.approx(2 * 1.96 * 10.0 / np.sqrt(400), rel=0.1)
    assert report.campaign_interval(values, seed=3) == interval  # seeded


def test_bca_intervals_cover_the_true_mean_about_as_often_as_they_say():
    rng = np.random.default_rng(1)
    samples = rng.lognormal(0.0, 0.5, size=(100, 60))  # skewed, like costs
    true_mean = np.exp(0.5**2 / 2)
    covered = 0
    for i, sample in enumerate(samples):
        interval = report.campaign_interval(sample, seed=i)
        covered += interval.low < true_mean < interval.high
    assert 88 <= covered <= 99


def test_identical_policies_differ_by_exactly_zero_with_a_degenerate_interval():
    spec, rows = made_up_rows()
    twin = [{**r, "policy": "twin"} for r in rows if r["policy"] == "principled"]
    spec = SweepSpec(**{**spec.__dict__, "policies": (*spec.policies, "twin")})
    summary = report.summarize(spec, rows + twin, PRICES)
    t = by_policy(summary)["twin"]
    for prefix in ("vs_principled", "cost_vs_principled"):
        assert t[prefix] == 0.0
        assert (t[f"{prefix}_ci_low"], t[f"{prefix}_ci_high"]) == (0.0, 0.0)
        assert t[f"{prefix}_ci_method"] == "degenerate"
    note = report.interval_note(summary)
    assert "novice twin time - principled (degenerate)" in note
    assert "novice twin cost - principled (degenerate)" in note


def test_fallbacks_say_what_they_are():
    assert report.campaign_interval(np.array([7.0])).method == "single"
    assert report.campaign_interval(np.full(20, 7.0)) == report.Interval(7.0, 7.0, 7.0,
                                                                          "degenerate")  # fmt: skip
    # Different only by float noise: BCa is undefined, the percentile is not.
    noisy = report.campaign_interval(np.array([1.0] * 99 + [1.0 + 1e-15]))
    assert noisy.method == "percentile"
    assert noisy.low == pytest.approx(1.0) and noisy.high == pytest.approx(1.0)
    assert np.isnan(report.campaign_interval(np.array([])).mean)


def test_the_report_summarizes_many_campaigns():
    # Its speed over the committed 8,400 runs is benchmarks/report_speed.py's.
    spec, rows = made_up_rows(campaigns=400)
    summary = report.summarize(spec, rows, PRICES)
    assert {r["n"] for r in summary["rows"]} == {400 * spec.campaign}


# -- the bound's place --------------------------------------------------------------


def test_regret_is_the_gap_to_a_bound_where_rows_carry_one():
    spec, rows = made_up_rows()
    bounded = [{**r, report.BOUND: 80.0 + 10 * r["campaign"] - 5 * r["mission"]} for r in rows]
    summary = report.summarize(spec, bounded, PRICES)
    by = by_policy(summary)
    assert summary["bound"] is True
    assert by["principled"]["gap_to_bound"] == pytest.approx(20.0)
    assert by["oracle"]["gap_to_bound"] == pytest.approx(10.0)
    assert "regret: cost − bound" in report.markdown_table(summary)
    assert "regret" not in report.markdown_table(report.summarize(spec, rows, PRICES))


def test_the_cost_bound_holds_for_a_failed_run_too():
    ok = {"status": "SUCCESS", report.BOUND: 300.0}
    failed = {"status": "FAILURE", report.BOUND: 300.0}
    assert report.cost_bound(ok, PRICES) == 300.0 * min(PRICES.operator, PRICES.autonomous)
    cheap_failure = dataclasses.replace(PRICES, failure=100.0)
    # a failed run pays the failure price and nothing says it spent more
    assert report.cost_bound(failed, cheap_failure) == 100.0


# -- the tables ---------------------------------------------------------------------


def test_the_text_table_explains_its_columns():
    spec, rows = made_up_rows(failing=("autonomous",))
    text = report.table_text(report.summarize(spec, rows, PRICES))
    for column in ("cat/run", "saved/op-min", "t-ref", "c-princ."):
        assert column in text.splitlines()[0]  # in the header
        assert f"{column}:" in text or f"/ {column}:" in text  # and in the legend
    assert "plus 1000 per failed mission" in text
    assert "regret" not in text.splitlines()[0]


def test_too_few_campaigns_for_a_bootstrap_get_students_t():
    import math

    two = report.campaign_interval(np.array([100.0, 110.0]))
    # mean 105, sd 7.071, t(0.975, 1) = 12.706: 105 -+ 12.706 * 7.071 / sqrt(2)
    assert (two.method, two.mean) == ("t", 105.0)
    assert two.high - 105.0 == pytest.approx(12.7062047 * 5.0, rel=1e-6)
    assert two.low == pytest.approx(210.0 - two.high)
    many = report.campaign_interval(np.array([100.0 + (k * 7) % 13 for k in range(12)]))
    assert many.method == "BCa" and math.isfinite(many.low)
    spec, rows = made_up_rows()
    note = report.interval_note(report.summarize(spec, rows, PRICES))
    assert "With fewer than 10 campaigns a bootstrap is no interval: Student's t instead." in note


@pytest.mark.parametrize("what", ["missing", "file", "folder", "damaged"])
def test_re_aggregating_what_is_no_sweep_folder_is_one_line_and_exit_2(what, tmp_path, capsys):
    """`python -m executive.lab.report DIR` raised FileNotFoundError on a
    folder without sweep.json and NotADirectoryError on a file."""
    target = tmp_path / "out"
    expected = {"missing": "no such folder", "file": "not a folder",
                "folder": "not a sweep's folder (it has no sweep.json)",
                "damaged": "sweep.json:1:1: damaged"}[what]  # fmt: skip
    if what == "file":
        target.write_text("mission: mine\n")
    elif what != "missing":
        target.mkdir()
        (target / "notes.txt").write_text("mine\n")
        if what == "damaged":
            (target / "sweep.json").write_text("not json\n")
    assert report.main([str(target), "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"python -m executive.lab.report: {target}") and expected in err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
