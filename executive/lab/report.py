"""What a sweep found: per (policy, operator) statistics of its results
file, written as `summary.json` (DESIGN.md), a CSV of every run, a table
for the screen and PNG plots.

Statistics, per policy and operator, over the campaigns of the sweep:
- mean mission time with a 95% bootstrap interval. Missions of one campaign
  share an operator who learns, so they are not independent: the bootstrap
  resamples whole campaigns (with K = 1 that is resampling runs);
- mean operator time, requests, catastrophic failures, cost under the
  mission's prices, success rate (a failed mission ends early, when a task
  gives up, so its time is short: read mean times with the success rate);
- regret: mission time minus the oracle's on the same seed and operator
  (only when the oracle is in the sweep), mean with its interval, and by
  position in the campaign;
- time saved per operator minute: (autonomous mean time - this mean time)
  / (this mean operator time / 60), only when `autonomous` is in the sweep
  and the policy used the operator at all;
- paired difference to `principled` (this policy's time minus principled's
  on the same seeds), with its interval: the comparison common random
  numbers make sharp.
The bootstrap uses a numpy Generator seeded from the sweep's seed, so the
same results give the same numbers.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections import defaultdict

import numpy as np

from executive.lab.sweep import RUNS_FILE, SweepSpec, read_rows, unit_key
from trees.events import plain

BOOTSTRAP = 2000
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
    "cost",
    "wall_seconds",
)


def load(spec: SweepSpec, out: str) -> list[dict]:
    """The rows of the units of `spec`, sorted (completion order is not
    deterministic; the sorted rows are)."""
    wanted = set(spec.units())
    rows = [r for r in read_rows(os.path.join(out, RUNS_FILE)) if unit_key(r) in wanted]
    rows.sort(key=lambda r: (r["operator"], r["policy"], r["campaign"], r["mission"]))
    return rows


def bootstrap_ci(
    per_campaign: np.ndarray, rng: np.random.Generator, level: float = 0.95
) -> tuple[float, float]:
    """Percentile interval of the mean of campaign means (BOOTSTRAP resamples)."""
    n = len(per_campaign)
    if n < 2:
        value = float(per_campaign.mean()) if n else math.nan
        return value, value
    # In blocks, so memory stays small however many campaigns there are.
    block = max(1, min(BOOTSTRAP, 1_000_000 // n))
    means = np.concatenate(
        [
            per_campaign[rng.integers(0, n, size=(min(block, BOOTSTRAP - start), n))].mean(axis=1)
            for start in range(0, BOOTSTRAP, block)
        ]
    )
    tail = (1 - level) / 2 * 100
    low, high = np.percentile(means, [tail, 100 - tail])
    return float(low), float(high)


def _matrix(rows: list[dict], key: str) -> dict[tuple[str, str], dict[int, list[float]]]:
    """(policy, operator) -> campaign -> values of `key` by mission index."""
    out: dict = defaultdict(lambda: defaultdict(list))
    for r in rows:
        out[(r["policy"], r["operator"])][r["campaign"]].append(float(r[key]))
    return out


def _rng(spec: SweepSpec) -> np.random.Generator:
    return np.random.default_rng([spec.seed, 20050101])


def _mean_ci(values_by_campaign: dict[int, list[float]], spec: SweepSpec) -> dict:
    campaigns = sorted(values_by_campaign)
    per = np.array([np.mean(values_by_campaign[c]) for c in campaigns])
    low, high = bootstrap_ci(per, _rng(spec))
    return {"mean": float(per.mean()) if len(per) else math.nan, "low": low, "high": high}


def _paired(rows: list[dict], policy: str, other: str, operator: str) -> dict[int, list[float]]:
    """campaign -> (policy's time - other's time) per mission, on the same seeds."""
    times = {
        (r["policy"], r["campaign"], r["mission"]): r["sim_time"]
        for r in rows
        if r["operator"] == operator and r["policy"] in (policy, other)
    }
    out: dict[int, list[float]] = defaultdict(list)
    for (p, c, m), t in sorted(times.items()):
        if p == policy and (other, c, m) in times:
            out[c].append(t - times[(other, c, m)])
    return out


def summarize(spec: SweepSpec, rows: list[dict]) -> dict:
    """The summary.json object: {"rows": [...], "spec": ..., "regret_by_position": ...}."""
    times = _matrix(rows, "sim_time")
    mean_of = {key: np.mean([v for vs in by_c.values() for v in vs]) for key, by_c in times.items()}
    table = []
    regret_by_position = []
    for operator in spec.operators:
        for policy in spec.policies:
            key = (policy, operator)
            mine = [r for r in rows if r["policy"] == policy and r["operator"] == operator]
            if not mine:
                continue
            time = _mean_ci(times[key], spec)
            op_time = float(np.mean([r["operator_time"] for r in mine]))
            entry = {
                "policy": policy,
                "operator": operator,
                "n": len(mine),
                "campaigns": len(times[key]),
                "mean_time": time["mean"],
                "ci_low": time["low"],
                "ci_high": time["high"],
                "mean_operator_time": op_time,
                "mean_requests": float(np.mean([r["requests"] for r in mine])),
                "mean_takeovers": float(np.mean([r["takeovers"] for r in mine])),
                "catastrophic": int(sum(r["catastrophic"] for r in mine)),
                "catastrophic_per_run": float(np.mean([r["catastrophic"] for r in mine])),
                "mean_cost": float(np.mean([r["cost"] for r in mine])),
                "success_rate": float(np.mean([r["status"] == "SUCCESS" for r in mine])),
                "regret": None,
                "regret_ci_low": None,
                "regret_ci_high": None,
                "vs_principled": None,
                "vs_principled_ci_low": None,
                "vs_principled_ci_high": None,
                "time_saved_per_operator_minute": None,
            }
            if "oracle" in spec.policies and ("oracle", operator) in times:
                regret = _paired(rows, policy, "oracle", operator)
                if regret:
                    r = _mean_ci(regret, spec)
                    entry.update(regret=r["mean"], regret_ci_low=r["low"], regret_ci_high=r["high"])
                    for m in range(spec.campaign):
                        values = [vs[m] for vs in regret.values() if len(vs) > m]
                        regret_by_position.append(
                            {
                                "policy": policy,
                                "operator": operator,
                                "position": m + 1,
                                "regret": float(np.mean(values)),
                            }
                        )
            if "principled" in spec.policies and policy != "principled":
                diff = _paired(rows, policy, "principled", operator)
                if diff:
                    d = _mean_ci(diff, spec)
                    entry.update(
                        vs_principled=d["mean"],
                        vs_principled_ci_low=d["low"],
                        vs_principled_ci_high=d["high"],
                    )
            auto = mean_of.get(("autonomous", operator))
            if auto is not None and op_time > 0:
                entry["time_saved_per_operator_minute"] = float(
                    (auto - time["mean"]) / (op_time / 60.0)
                )
            table.append(entry)
    return {"spec": spec.to_json(), "rows": table, "regret_by_position": regret_by_position}


def write_outputs(spec: SweepSpec, out: str, plots: bool = True) -> dict:
    """summary.json, runs.csv and (unless told not to) the plots."""
    rows = load(spec, out)
    summary = summarize(spec, rows)
    with open(os.path.join(out, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(plain(summary), f, indent=1)
        f.write("\n")
    with open(os.path.join(out, "runs.csv"), "w", encoding="utf-8", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    if plots and rows:
        plot_times(summary, os.path.join(out, "mission_time.png"))
        if summary["regret_by_position"]:
            plot_regret(summary, os.path.join(out, "regret_by_position.png"))
    return summary


def _fmt(value: float | None, spec: str = ".1f") -> str:
    return "-" if value is None else format(value, spec)


def table_text(summary: dict) -> str:
    header = (
        f"{'operator':12s} {'policy':12s} {'n':>4s} {'mean time [95% CI]':>26s} "
        f"{'vs princ.':>9s} {'ok %':>5s} {'op time':>8s} {'req':>5s} {'cat':>4s} {'cost':>8s} "
        f"{'regret':>8s} {'saved/op-min':>12s}"
    )
    lines = [header, "-" * len(header)]
    for r in summary["rows"]:
        ci = f"{r['mean_time']:.1f} [{r['ci_low']:.1f}, {r['ci_high']:.1f}]"
        lines.append(
            f"{r['operator']:12s} {r['policy']:12s} {r['n']:4d} {ci:>26s} "
            f"{_fmt(r['vs_principled'], '+.1f'):>9s} {100 * r['success_rate']:5.0f} "
            f"{r['mean_operator_time']:8.1f} "
            f"{r['mean_requests']:5.1f} {r['catastrophic']:4d} {r['mean_cost']:8.1f} "
            f"{_fmt(r['regret'], '+.1f'):>8s} {_fmt(r['time_saved_per_operator_minute']):>12s}"
        )
    return "\n".join(lines)


def markdown_table(summary: dict) -> str:
    lines = [
        "| operator | policy | runs | mean time (s) [95% CI] | − principled (s) [95% CI] "
        "| missions succeeded | operator time (s) | requests | catastrophic | cost "
        "| regret vs oracle (s) | saved s per operator min |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in summary["rows"]:
        vs = (
            "-"
            if r["vs_principled"] is None
            else f"{r['vs_principled']:+.1f} [{r['vs_principled_ci_low']:+.1f}, "
            f"{r['vs_principled_ci_high']:+.1f}]"
        )
        lines.append(
            f"| {r['operator']} | {r['policy']} | {r['n']} | {r['mean_time']:.1f} "
            f"[{r['ci_low']:.1f}, {r['ci_high']:.1f}] | {vs} | {100 * r['success_rate']:.0f}% "
            f"| {r['mean_operator_time']:.1f} "
            f"| {r['mean_requests']:.1f} | {r['catastrophic']} | {r['mean_cost']:.1f} "
            f"| {_fmt(r['regret'], '+.1f')} | {_fmt(r['time_saved_per_operator_minute'])} |"
        )
    return "\n".join(lines)


def plot_times(summary: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = summary["rows"]
    operators = list(dict.fromkeys(r["operator"] for r in rows))
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(policies) * len(operators) / 2), 4))
    width = 0.8 / max(1, len(policies))
    for i, policy in enumerate(policies):
        xs: list[float] = []
        ys: list[float] = []
        errs: list[list[float]] = [[], []]  # below and above the mean
        for j, operator in enumerate(operators):
            for r in rows:
                if r["policy"] == policy and r["operator"] == operator:
                    xs.append(j + (i - (len(policies) - 1) / 2) * width)
                    ys.append(r["mean_time"])
                    errs[0].append(r["mean_time"] - r["ci_low"])
                    errs[1].append(r["ci_high"] - r["mean_time"])
        ax.bar(xs, ys, width, yerr=errs, capsize=2, label=policy)
    ax.set_xticks(range(len(operators)), operators)
    ax.set_ylabel("mean mission time (s), 95% CI")
    ax.set_title("Mission time by policy and operator")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_regret(summary: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = summary["regret_by_position"]
    operators = list(dict.fromkeys(p["operator"] for p in points))
    fig, axes = plt.subplots(
        1, len(operators), figsize=(4 * len(operators), 3.5), squeeze=False, sharey=True
    )
    for ax, operator in zip(axes[0], operators, strict=True):
        by_policy: dict[str, list] = defaultdict(list)
        for p in points:
            if p["operator"] == operator:
                by_policy[p["policy"]].append((p["position"], p["regret"]))
        for policy, xy in by_policy.items():
            xy.sort()
            ax.plot([x for x, _ in xy], [y for _, y in xy], marker="o", label=policy)
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_title(operator)
        ax.set_xlabel("mission in campaign")
    axes[0][0].set_ylabel("regret vs oracle (s)")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
