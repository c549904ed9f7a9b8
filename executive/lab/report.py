"""What a sweep found: per (policy, operator) statistics of its results
file, written as `summary.json` (docs/design.md), a CSV of every run, a table
for the screen and PNG plots.

    python -m executive.lab.report DIR [--prices MISSION]

re-aggregates a finished sweep folder without running anything (the
prices of MISSION, by default those of the swept mission).

Statistics, per policy and operator, over the campaigns of the sweep:
- mean mission time, success rate, and mean cost: the mission's prices
  applied to what each run spent (operator and autonomous time, repairs)
  plus the failure price for each failed mission. A failed mission stops
  early, when a task gives up, so its time is short; its cost is not, so
  policies are compared on cost;
- mean operator time, requests, catastrophic failures;
- paired differences to `principled` in time and in cost (this policy's
  minus principled's on the same seeds): the comparison common random
  numbers make sharp;
- the difference in time to the myopic reference (`oracle`, docs/design.md):
  not regret, because the reference is no bound (other policies beat it);
  mean with its interval, and by position in the campaign;
- regret, the only difference so called: the gap of each run's cost to a
  bound no policy can beat on its seed (`cost_bound`: the lower bound on
  the mission's time, `executive/lab/bound.py`, at the cheaper performer's
  price per second, or the failure price if that is less: a run either
  succeeds and spends at least that time, or fails and pays the failure);
  computed where rows carry the time bound (`BOUND`);
- cost saved per extra operator minute: (autonomous's mean cost - this
  mean cost) / ((this mean operator time - autonomous's) / 60), where this
  policy used the operator more than `autonomous` did. On cost, so a
  failure-shortened mean time flatters no one.

Intervals: `scipy.stats.bootstrap`, BCa, over campaigns (missions of one
campaign share an operator who learns, so they are not independent: the
unit is the campaign's mean; with K = 1 that is a run). A difference
between two policies is the bootstrap of the per-campaign paired
differences. Where BCa cannot be computed the interval says how it was made
instead (`*_ci_method`): `degenerate` (every campaign gives the same value:
the interval is that value), `single` (one campaign), `percentile` (BCa
undefined, the percentile interval of the same resamples), `t` (fewer than
MIN_BOOTSTRAP campaigns, where a bootstrap is no interval: Student's t). The resampling is
seeded from the sweep's seed, so the same results give the same numbers.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os
import sys
import time
import warnings
from collections import defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from scipy import stats

from arbitration.cost import Prices
from arbitration.files import open_regular
from executive.errors import EXIT_BAD_INPUT, BadInput
from executive.lab.sweep import (
    CSV_FILE,
    REFERENCE_PLOT,
    RUNS_FILE,
    SPEC_FILE,
    SUMMARY_FILE,
    TIME_PLOT,
    DamagedRows,
    SweepSpec,
    read_rows,
    unit_key,
)
from executive.text_table import text_table
from trees.errors import MissionError
from trees.events import plain

CONFIDENCE = 0.95
# 9,999 (scipy's default) keeps the Monte Carlo error of BCa's tail
# percentiles small, and is cheap enough: over the committed 8,400 runs (96
# intervals of 100 campaigns) `summarize` takes about 1.0 s (4,999: 0.5 s),
# and `python -m executive.lab.report evaluation/square` with its plots about
# two seconds.
N_RESAMPLES = 9999
# Below this many campaigns a bootstrap is no interval (two campaigns have
# three distinct resampled means: the "interval" is the two values), so
# Student's t stands in, and the note says so.
MIN_BOOTSTRAP = 10
PRINCIPLED = "principled"
AUTONOMOUS = "autonomous"
REFERENCE = "oracle"  # the myopic reference: decides on ground truth, is no bound
LOOKAHEAD = "lookahead"  # beyond the paper: every other policy is compared with it too
# A row's lower bound on its mission's time (same seed and operator; no
# policy's successful mission is shorter): the sweep writes it, the gap of
# the row's cost to `cost_bound` is its regret.
BOUND = "time_bound"
SUCCESS = "SUCCESS"
CSV_FIELDS = (
    "campaign",
    "mission",
    "seed",
    "policy",
    "operator",
    "status",
    "sim_time",
    "operator_time",
    "system_time",
    "requests",
    "takeovers",
    "take_backs",
    "attempts",
    "catastrophic",
    "crane_jams",
    "operator_trials",
    "trials_below_floor",
    "time_bound",
    "cost",
    "failure_cost",
    "wall_seconds",
    "expected_saving",  # lookahead runs only (the sum of its decisions' terms)
)
CSV_DIGITS = 6  # decimals a CSV number keeps: sums of 0.1 s periods are not exact


def _csv_row(row: dict) -> dict:
    """A row as a person reads it in a spreadsheet: 308.0, not 308.00000000000006."""
    return {k: round(v, CSV_DIGITS) if isinstance(v, float) else v for k, v in row.items()}

Key = tuple[int, int]  # (campaign, mission)


def load(spec: SweepSpec, out: str) -> list[dict]:
    """The rows of the units of `spec`, sorted (completion order is not
    deterministic; the sorted rows are)."""
    wanted = set(spec.units())
    rows = [r for r in read_rows(os.path.join(out, RUNS_FILE)) if unit_key(r) in wanted]
    rows.sort(key=lambda r: (r["operator"], r["policy"], r["campaign"], r["mission"]))
    return rows


def priced(row: dict, prices: Prices) -> float:
    """A run's cost under `prices`: what it spent (priced when it ran) plus
    the failure price if the mission failed. Rows written before failures
    were priced carry no `failure_cost`: their `cost` is what they spent."""
    spent = float(row["cost"]) - float(row.get("failure_cost") or 0.0)
    return spent + prices.of_outcome(row["status"] != SUCCESS)


def cost_bound(row: dict, prices: Prices) -> float:
    """The least cost any policy could have had on `row`'s seed (module
    docstring): a successful mission spends at least its time bound in
    attempts (each task's successful attempt lasts at least its floor), each
    second priced at least at the cheaper performer's price; a failed one
    pays the failure price."""
    per_second = min(prices.of_operator(1.0, 0.0), prices.of_system(1.0, 0.0))
    return min(float(row[BOUND]) * per_second, prices.of_outcome(True))


# -- intervals ----------------------------------------------------------------


@dataclass(frozen=True)
class Interval:
    """A mean over campaigns with its interval and how the interval was made
    (`BCa`, `percentile`, `degenerate`, `single`, `t`)."""

    mean: float
    low: float
    high: float
    method: str


def campaign_interval(per_campaign: np.ndarray, seed: int = 0) -> Interval:
    """The mean of `per_campaign` (one value per campaign) with its
    CONFIDENCE BCa bootstrap interval, or the fallback the data allow."""
    values = np.asarray(per_campaign, dtype=float)
    if len(values) == 0:
        return Interval(math.nan, math.nan, math.nan, "none")
    mean = float(values.mean())
    if len(values) == 1:
        return Interval(mean, mean, mean, "single")
    if np.ptp(values) == 0:
        return Interval(mean, mean, mean, "degenerate")
    if len(values) < MIN_BOOTSTRAP:
        half = float(stats.t.ppf((1 + CONFIDENCE) / 2, len(values) - 1) * stats.sem(values))
        return Interval(mean, mean - half, mean + half, "t")
    rng = np.random.default_rng([seed, 20050101])
    with warnings.catch_warnings():
        # BCa's undefined cases warn and give NaN: handled just below.
        warnings.simplefilter("ignore", stats.DegenerateDataWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        result = stats.bootstrap(
            (values,),
            np.mean,
            n_resamples=N_RESAMPLES,
            confidence_level=CONFIDENCE,
            method="BCa",
            vectorized=True,
            batch=_batch(len(values)),
            rng=rng,
        )
    low, high = result.confidence_interval
    if math.isfinite(low) and math.isfinite(high):
        return Interval(mean, float(low), float(high), "BCa")
    fallback = stats.bootstrap(
        (values,),
        np.mean,
        n_resamples=0,  # the same resamples, read as percentiles
        confidence_level=CONFIDENCE,
        method="percentile",
        vectorized=True,
        bootstrap_result=result,
        rng=rng,
    )
    low, high = fallback.confidence_interval
    return Interval(mean, float(low), float(high), "percentile")


def _batch(n: int) -> int:
    """Resamples at a time, so memory stays small however many campaigns."""
    return max(1, min(N_RESAMPLES, 1_000_000 // n))


def per_campaign(values: dict[Key, float]) -> np.ndarray:
    """The mean of each campaign's missions, campaigns in order."""
    by_campaign: dict[int, list[float]] = defaultdict(list)
    for (campaign, _), value in sorted(values.items()):
        by_campaign[campaign].append(value)
    return np.array([np.mean(by_campaign[c]) for c in sorted(by_campaign)])


def paired(mine: dict[Key, float], other: dict[Key, float]) -> dict[Key, float]:
    """Mine minus other's, mission by mission, where both ran the seed."""
    return {key: value - other[key] for key, value in mine.items() if key in other}


def _floor_check(rows: list[dict]) -> dict:
    if not all("operator_trials" in r for r in rows):  # older sweeps
        return {"operator_trials": None, "trials_below_floor": None}
    return {"operator_trials": sum(r["operator_trials"] for r in rows),
            "trials_below_floor": sum(r["trials_below_floor"] for r in rows)}


def _fields(value_key: str, ci_prefix: str, interval: Interval | None) -> dict:
    if interval is None:
        return {value_key: None, f"{ci_prefix}_low": None, f"{ci_prefix}_high": None,
                f"{ci_prefix}_method": None}  # fmt: skip
    return {
        value_key: interval.mean,
        f"{ci_prefix}_low": interval.low,
        f"{ci_prefix}_high": interval.high,
        f"{ci_prefix}_method": interval.method,
    }


# -- the summary --------------------------------------------------------------


def _by_position(
    policy: str, operator: str, differences: dict[Key, float], campaign: int
) -> list[dict]:
    points = []
    for m in range(campaign):
        values = [v for (_, mission), v in differences.items() if mission == m]
        if values:
            points.append({"policy": policy, "operator": operator, "position": m + 1,
                           "difference": float(np.mean(values))})  # fmt: skip
    return points


def summarize(spec: SweepSpec, rows: list[dict], prices: Prices | None = None) -> dict:
    """The summary.json object: {"spec", "prices", "rows": [...], ...}."""
    prices = prices or Prices()
    cell: dict[tuple[str, str], dict[Key, dict]] = defaultdict(dict)
    for r in rows:
        cell[(r["policy"], r["operator"])][(int(r["campaign"]), int(r["mission"]))] = r

    def column(key: tuple[str, str], value: Callable[[dict], float]) -> dict[Key, float]:
        return {k: value(r) for k, r in cell.get(key, {}).items()}

    def sim_time(r: dict) -> float:
        return float(r["sim_time"])

    def cost(r: dict) -> float:
        return priced(r, prices)

    def interval(values: dict[Key, float]) -> Interval | None:
        return campaign_interval(per_campaign(values), spec.seed) if values else None

    table: list[dict] = []
    vs_reference_by_position: list[dict] = []
    gap_to_bound_by_position: list[dict] = []
    for operator in spec.operators:
        for policy in spec.policies:
            key = (policy, operator)
            mine = list(cell.get(key, {}).values())
            if not mine:
                continue
            times, costs = column(key, sim_time), column(key, cost)
            entry: dict = {
                "policy": policy,
                "operator": operator,
                "n": len(mine),
                "campaigns": len({c for c, _ in times}),
                **_fields("mean_time", "ci", interval(times)),
                "success_rate": float(np.mean([r["status"] == SUCCESS for r in mine])),
                "failures": sum(r["status"] != SUCCESS for r in mine),
                **_fields("mean_cost", "cost_ci", interval(costs)),
                "mean_operator_time": float(np.mean([r["operator_time"] for r in mine])),
                "mean_requests": float(np.mean([r["requests"] for r in mine])),
                "mean_takeovers": float(np.mean([r["takeovers"] for r in mine])),
                "catastrophic": int(sum(r["catastrophic"] for r in mine)),
                "catastrophic_per_run": float(np.mean([r["catastrophic"] for r in mine])),
                # failed missions in which a crane stuck (ground truth no robot sees)
                "failures_with_crane_jam": (
                    sum(r["status"] != SUCCESS and r["crane_jams"] > 0 for r in mine)
                    if all("crane_jams" in r for r in mine) else None  # older sweeps
                ),
                # the operator's stored trials, and those below their floor
                # (world.floors.operator_trial_floor): the test bed's own check
                **_floor_check(mine),
                "mean_time_bound": (
                    float(np.mean([r[BOUND] for r in mine])) if all(BOUND in r for r in mine)
                    else None
                ),
            }
            base = (PRINCIPLED, operator)
            compare = policy != PRINCIPLED and base in cell
            entry.update(
                _fields("vs_principled", "vs_principled_ci",
                        interval(paired(times, column(base, sim_time))) if compare else None),
                **_fields("cost_vs_principled", "cost_vs_principled_ci",
                          interval(paired(costs, column(base, cost))) if compare else None),
            )  # fmt: skip
            ahead = (LOOKAHEAD, operator)
            compare = policy != LOOKAHEAD and ahead in cell
            entry.update(
                _fields("cost_vs_lookahead", "cost_vs_lookahead_ci",
                        interval(paired(costs, column(ahead, cost))) if compare else None),
            )  # fmt: skip
            reference = (REFERENCE, operator)
            to_reference = (
                paired(times, column(reference, sim_time))
                if reference in cell and policy != REFERENCE
                else {}
            )
            entry.update(_fields("vs_reference", "vs_reference_ci", interval(to_reference)))
            vs_reference_by_position += _by_position(policy, operator, to_reference, spec.campaign)
            gaps = {k: priced(r, prices) - cost_bound(r, prices) for k, r in cell[key].items()
                    if r.get(BOUND) is not None}  # fmt: skip
            entry.update(_fields("gap_to_bound", "gap_to_bound_ci", interval(gaps)))
            gap_to_bound_by_position += _by_position(policy, operator, gaps, spec.campaign)
            table.append(entry)
    _add_savings(table)
    autonomy = [r for r in table if r["policy"] == AUTONOMOUS]
    jams = [r["failures_with_crane_jam"] for r in autonomy]
    return {
        # pure autonomy over all operators: why it fails (None: not in the sweep,
        # or a sweep that predates the crane's ground truth)
        "autonomy": (
            {"runs": sum(r["n"] for r in autonomy), "failed": sum(r["failures"] for r in autonomy),
             "failed_with_crane_jam": sum(jams),
             "failed_without_crane_jam": sum(r["failures"] for r in autonomy) - sum(jams)}
            if autonomy and None not in jams else None
        ),
        "spec": spec.to_json(),
        "runs": len(rows),
        "prices": dataclasses.asdict(prices),
        "confidence": CONFIDENCE,
        "bootstrap": {
            "method": "BCa",
            "n_resamples": N_RESAMPLES,
            "over": "campaigns",
            "min_campaigns": MIN_BOOTSTRAP,
        },
        "reference": REFERENCE if any(r["policy"] == REFERENCE for r in table) else None,
        "bound": any(r["gap_to_bound"] is not None for r in table),
        "rows": table,
        "vs_reference_by_position": vs_reference_by_position,
        "gap_to_bound_by_position": gap_to_bound_by_position,
    }


def _add_savings(table: list[dict]) -> None:
    """cost_saved_per_operator_minute of each row, against `autonomous`."""
    autonomous = {r["operator"]: r for r in table if r["policy"] == AUTONOMOUS}
    for r in table:
        auto = autonomous.get(r["operator"])
        extra_minutes = (
            (r["mean_operator_time"] - auto["mean_operator_time"]) / 60.0 if auto else 0.0
        )
        r["cost_saved_per_operator_minute"] = (
            float((auto["mean_cost"] - r["mean_cost"]) / extra_minutes)
            if auto and r is not auto and extra_minutes > 0
            else None
        )


def write_outputs(
    spec: SweepSpec, out: str, plots: bool = True, prices: Prices | None = None
) -> dict:
    """summary.json, runs.csv and (unless told not to) the plots; the runs
    priced with `prices`, by default those of the swept mission (runs.csv
    holds each run's cost so priced)."""
    rows = load(spec, out)
    prices = prices or mission_prices(spec.mission)
    summary = summarize(spec, rows, prices)
    with open(os.path.join(out, SUMMARY_FILE), "w", encoding="utf-8") as f:
        json.dump(plain(summary), f, indent=1)
        f.write("\n")
    with open(os.path.join(out, CSV_FILE), "w", encoding="utf-8", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(
            _csv_row({**r, "cost": priced(r, prices),
                      "failure_cost": prices.of_outcome(r["status"] != SUCCESS)})
            for r in rows
        )  # fmt: skip
    if plots and rows:
        plot_times(summary, os.path.join(out, TIME_PLOT))
        if summary["vs_reference_by_position"]:
            plot_vs_reference(summary, os.path.join(out, REFERENCE_PLOT))
    return summary


def mission_prices(mission: str) -> Prices:
    from executive.run import chosen_prices
    from trees.plan import load_plan

    return chosen_prices(load_plan(mission))


# -- tables -------------------------------------------------------------------


def _fmt(value: float | None, spec: str = ".1f") -> str:
    return "-" if value is None else format(value, spec)


def signed_interval(mean: float, low: float, high: float) -> str:
    """`+m [+l, +h]`: a difference with its interval, as the page writes one."""
    return f"{mean:+.1f} [{low:+.1f}, {high:+.1f}]"


def with_interval(row: dict, value_key: str, ci_prefix: str, spec: str = ".1f") -> str:
    """`value [low, high]` of a row's interval, or `-` where it has none."""
    if row[value_key] is None:
        return "-"
    low, high = row[f"{ci_prefix}_low"], row[f"{ci_prefix}_high"]
    return f"{row[value_key]:{spec}} [{low:{spec}}, {high:{spec}}]"


# (value key, interval prefix, what) of every interval a row can carry
INTERVALS = (
    ("mean_time", "ci", "mean time"),
    ("mean_cost", "cost_ci", "mean cost"),
    ("vs_principled", "vs_principled_ci", "time - principled"),
    ("cost_vs_principled", "cost_vs_principled_ci", "cost - principled"),
    ("cost_vs_lookahead", "cost_vs_lookahead_ci", "cost - lookahead"),
    ("vs_reference", "vs_reference_ci", "time - myopic reference"),
    ("gap_to_bound", "gap_to_bound_ci", "regret: cost minus the bound"),
)


def not_bca(summary: dict) -> list[tuple[dict, str, str]]:
    """(row, what, method) of every interval not made by BCa."""
    return [
        (r, what, r[f"{prefix}_method"])
        for r in summary["rows"]
        for _, prefix, what in INTERVALS
        if r[f"{prefix}_method"] not in (None, "BCa")
    ]


def interval_note(summary: dict) -> str:
    """How the intervals were made, with every exception named."""
    b = summary["bootstrap"]
    text = (
        f"Intervals: {100 * summary['confidence']:.0f}% {b['method']} bootstrap "
        f"(scipy.stats.bootstrap, {b['n_resamples']} resamples) over {b['over']}, "
        "paired where two policies are compared."
    )
    others = [(f"{r['operator']} {r['policy']} {what}", method)
              for r, what, method in not_bca(summary)]  # fmt: skip
    return text + not_bca_note(others, b.get("min_campaigns", MIN_BOOTSTRAP))


def not_bca_note(others: list[tuple[str, str]], fewest: int = MIN_BOOTSTRAP) -> str:
    """The part of an interval note that names the intervals not made by
    BCa, given (what, method) of each: Student's t where there were fewer
    than `fewest` campaigns, and every other exception by name, such as a
    zero-width interval of one campaign, `(single)`. Empty if none."""
    text = ""
    if any(method == "t" for _, method in others):
        text += (
            f" With fewer than {fewest} campaigns a bootstrap is no interval: "
            "Student's t instead."
        )
    exceptions = [f"{what} ({method})" for what, method in others if method != "t"]
    if exceptions:
        text += (
            " Not BCa (degenerate: every campaign the same; single: one campaign; "
            "percentile: BCa undefined): " + "; ".join(exceptions) + "."
        )
    return text


TEXT_LEGEND = (
    "ok %: missions that succeeded. cost: the mission's prices applied to each run's time and "
    "repairs, plus {failure:g} per failed mission.\n"
    "t-princ. / c-princ.: paired difference in time / cost to principled on the same seeds "
    "(+: this policy is slower / costlier).\n"
    "op time: operator seconds a run. req: requests to the operator a run. cat/run: "
    "catastrophic failures (a dropped beam, repaired) a run.\n"
    "t-ref: time minus the myopic reference's ({reference}) on the same seeds; not regret, "
    "the reference is no bound.\n"
    "saved/op-min: autonomous's mean cost minus this one, per operator minute spent beyond "
    "autonomous's."
)


def table_text(summary: dict) -> str:
    ci = f"[{100 * summary['confidence']:.0f}% CI]"
    columns = [("operator", 12, False), ("policy", 12, False), ("n", 4, True),
               ("ok %", 5, True), (f"mean time {ci}", 26, True), (f"cost {ci}", 28, True),
               ("t-princ.", 8, True), ("c-princ.", 8, True), ("op time", 8, True),
               ("req", 5, True), ("cat/run", 7, True), ("t-ref", 7, True),
               ("saved/op-min", 12, True)]  # fmt: skip
    rows = [
        [r["operator"], r["policy"], str(r["n"]), f"{100 * r['success_rate']:.0f}",
         with_interval(r, "mean_time", "ci"), with_interval(r, "mean_cost", "cost_ci"),
         _fmt(r["vs_principled"], "+.1f"), _fmt(r["cost_vs_principled"], "+.1f"),
         f"{r['mean_operator_time']:.1f}", f"{r['mean_requests']:.1f}",
         f"{r['catastrophic_per_run']:.2f}", _fmt(r["vs_reference"], "+.1f"),
         _fmt(r["cost_saved_per_operator_minute"])]
        for r in summary["rows"]
    ]  # fmt: skip
    header, *lines = text_table(columns, rows).splitlines()
    lines = [header, "-" * len(header), *lines]
    legend = TEXT_LEGEND.format(
        failure=summary["prices"]["failure"], reference=summary["reference"] or "not in the sweep"
    )
    return "\n".join([*lines, "", legend, interval_note(summary)])


def operator_name(operator: str) -> str:
    """How a table names an operator: `FILE.yaml:NAME` by its NAME."""
    return operator.rpartition(":")[2]


def markdown_table(summary: dict) -> str:
    bound, ci = summary["bound"], f"[{100 * summary['confidence']:.0f}% CI]"
    heads = [
        "operator", "policy", "runs", "missions succeeded", f"mean time (s) {ci}",
        f"mean cost {ci}", "operator time (s)", "requests",
        "catastrophic failures (dropped beams) per run", f"time − myopic reference (s) {ci}",
        *([f"regret: cost − bound {ci}"] if bound else []),
        "cost saved per operator minute beyond `autonomous`'s",
    ]  # fmt: skip
    lines = ["| " + " | ".join(heads) + " |", "|---|---|" + "---:|" * (len(heads) - 2)]
    for r in summary["rows"]:
        cells = [
            operator_name(r["operator"]), r["policy"], str(r["n"]),
            f"{100 * r['success_rate']:.0f}%",
            with_interval(r, "mean_time", "ci"), with_interval(r, "mean_cost", "cost_ci"),
            f"{r['mean_operator_time']:.1f}", f"{r['mean_requests']:.1f}",
            f"{r['catastrophic_per_run']:.2f}",
            with_interval(r, "vs_reference", "vs_reference_ci", "+.1f"),
            *([with_interval(r, "gap_to_bound", "gap_to_bound_ci", "+.1f")] if bound else []),
            _fmt(r["cost_saved_per_operator_minute"]),
        ]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


# -- plots --------------------------------------------------------------------


def plot_times(summary: dict, path: str) -> None:
    """Mean time and mean cost by policy and operator, with their intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = summary["rows"]
    operators = list(dict.fromkeys(r["operator"] for r in rows))
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    width = 0.8 / max(1, len(policies))
    fig, axes = plt.subplots(
        2, 1, figsize=(max(6, 1.2 * len(policies) * len(operators) / 2), 7), squeeze=False
    )
    panels = (
        ("mean_time", "ci", "mean mission time (s)"),
        ("mean_cost", "cost_ci", f"mean cost (failure {summary['prices']['failure']:g})"),
    )
    for ax, (value_key, prefix, label) in zip(axes[:, 0], panels, strict=True):
        for i, policy in enumerate(policies):
            xs: list[float] = []
            ys: list[float] = []
            errs: list[list[float]] = [[], []]  # below and above the mean
            for j, operator in enumerate(operators):
                for r in rows:
                    if r["policy"] == policy and r["operator"] == operator:
                        xs.append(j + (i - (len(policies) - 1) / 2) * width)
                        ys.append(r[value_key])
                        errs[0].append(r[value_key] - r[f"{prefix}_low"])
                        errs[1].append(r[f"{prefix}_high"] - r[value_key])
            ax.bar(xs, ys, width, yerr=errs, capsize=2, label=policy)
        ax.set_xticks(range(len(operators)), operators)
        ax.set_ylabel(f"{label}, {100 * summary['confidence']:.0f}% CI")
    axes[0][0].set_title("Mission time by policy and operator")
    axes[1][0].set_title("Cost, failed missions priced")
    axes[0][0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_vs_reference(summary: dict, path: str) -> None:
    """Time minus the myopic reference's, by position in the campaign."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = summary["vs_reference_by_position"]
    operators = list(dict.fromkeys(p["operator"] for p in points))
    fig, axes = plt.subplots(
        1, len(operators), figsize=(4 * len(operators), 3.5), squeeze=False, sharey=True
    )
    for ax, operator in zip(axes[0], operators, strict=True):
        by_policy: dict[str, list] = defaultdict(list)
        for p in points:
            if p["operator"] == operator:
                by_policy[p["policy"]].append((p["position"], p["difference"]))
        for policy, xy in by_policy.items():
            xy.sort()
            ax.plot([x for x, _ in xy], [y for _, y in xy], marker="o", label=policy)
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_title(operator)
        ax.set_xlabel("mission in campaign")
        ax.set_xticks(range(1, summary["spec"]["campaign"] + 1))
    axes[0][0].set_ylabel(f"time − myopic reference ({summary['reference']}) (s)")
    handles, labels = axes[0][-1].get_legend_handles_labels()
    # beside the panels, never over their data
    fig.legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


# -- re-aggregating a sweep folder --------------------------------------------


def spec_of(out: str) -> SweepSpec:
    """The SweepSpec a sweep folder was run with (its sweep.json)."""
    with open_regular(os.path.join(out, SPEC_FILE), "r", encoding="utf-8") as f:
        saved = json.load(f)
    names = {f.name for f in dataclasses.fields(SweepSpec)}
    fields = {k: v for k, v in saved.items() if k in names}
    return SweepSpec(
        **{**fields, "policies": tuple(fields["policies"]), "operators": tuple(fields["operators"])}
    )


def sweep_folder_spec(folder: str) -> SweepSpec:
    """The SweepSpec of the sweep folder `folder`; BadInput, in one line,
    where it is no folder, holds no sweep.json or a damaged one."""
    from executive.lab.sweep import _read_spec

    spec_path = os.path.join(folder, SPEC_FILE)
    if not os.path.isdir(folder):
        what = "not a folder" if os.path.lexists(folder) else "no such folder"
        raise BadInput(f"{folder}: {what} (a sweep's output folder is needed)")
    if not os.path.isfile(spec_path):
        raise BadInput(f"{folder}: not a sweep's folder (it has no {SPEC_FILE})")
    _read_spec(spec_path)  # damage located, as BadInput
    try:
        return spec_of(folder)
    except (TypeError, KeyError, ValueError) as exc:
        raise BadInput(f"{spec_path}: not a sweep's spec ({exc})") from None


def main(argv: Iterable[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m executive.lab.report", description=__doc__)
    parser.add_argument("out", metavar="DIR", help="a sweep's output folder")
    parser.add_argument("--prices", metavar="MISSION", help="price the runs with this mission's")
    parser.add_argument("--no-plots", action="store_true")
    args = parser.parse_args(None if argv is None else list(argv))
    start = time.perf_counter()
    try:
        spec = sweep_folder_spec(args.out)
        mission = args.prices or spec.mission
        if not os.path.exists(mission):
            parser.error(f"{mission}: the swept mission is not here; price with --prices MISSION")
        prices = mission_prices(mission)
        summary = write_outputs(spec, args.out, plots=not args.no_plots, prices=prices)
    except (BadInput, DamagedRows) as exc:
        print(f"{parser.prog}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MissionError as exc:
        print(exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    print(table_text(summary))
    print(f"\n{summary['runs']} runs aggregated in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
