"""EVALUATION.md from the evaluation's outputs, so one command regenerates
it (`make evaluate`):

    python -m executive.lab.evaluation DIR [OUT.md]

DIR holds `square/` (an `executive sweep` output folder), `study/`
(`executive study --out`; its `real.json` from `--dataset`), `bench.json`
(`executive bench --json`), optionally the horizon sweeps of `horizon/`
(executive/lab/horizons.py) and `notes.md`, the hand-written
reading of the results: why they come out as they do, with no figures
(`hand_written_figures` finds any).
Every number in the page comes from those files: the tables, the verdicts
("cheaper", "faster", "no clear difference", read off the paired 95%
intervals) and the reading of the results (`reading`) are rendered from
`summary.json`, so the prose cannot drift from the tables.
"""

from __future__ import annotations

import collections
import json
import os
import re
import sys
from collections.abc import Callable
from typing import Any

from arbitration.policies import is_fixed
from executive.errors import BadInput
from executive.lab import horizons, report, study
from executive.lab.report import PRINCIPLED
from executive.outputs import check_output
from executive.words import counted

# A hand-written figure: a number of seconds, milliseconds or percent (what
# the before-stop hook looks for in notes.md, with `%` matched before any
# character).
FIGURE = re.compile(r"[0-9]+(?:\.[0-9]+)? ?(?:ms\b|s\b|%)")


def hand_written_figures(text: str) -> list[str]:
    """The figures (a number with s, % or ms) in hand-written text."""
    return [m.group(0) for m in FIGURE.finditer(text)]


def _verdict(row: dict, prefix: str, reference_wins: str, other_wins: str) -> str:
    """How the reference policy (`principled`, `lookahead`) compares with
    this row's, from the paired interval of `prefix` (baseline minus the
    reference)."""
    low, high = row[f"{prefix}_low"], row[f"{prefix}_high"]
    if low is None:
        return ""
    if low > 0:
        return reference_wins
    if high < 0:
        return other_wins.format(policy=row["policy"])
    return "no clear difference"


def time_verdict(row: dict) -> str:
    return _verdict(row, "vs_principled_ci", "principled is faster", "{policy} is faster")


def cost_verdict(row: dict) -> str:
    return _verdict(row, "cost_vs_principled_ci", "principled is cheaper", "{policy} is cheaper")


def _signed(row: dict, value_key: str, prefix: str) -> str:
    return report.with_interval(row, value_key, prefix, "+.1f")


def _rate(row: dict) -> str:
    return f"{100 * row['success_rate']:.0f}%"


def _baselines(summary: dict) -> list[dict]:
    return [
        r
        for r in summary["rows"]
        if r["vs_principled"] is not None and r["policy"] != summary["reference"]
    ]


def verdicts(summary: dict) -> str:
    level = f"{100 * summary['confidence']:.0f}%"
    lines = [
        "| operator | baseline | missions succeeded (baseline / principled) "
        f"| cost: baseline − principled [{level} CI] | verdict on cost "
        f"| time: baseline − principled (s) [{level} CI] | verdict on time |",
        "|---|---|---:|---:|---|---:|---|",
    ]
    principled = {r["operator"]: r for r in summary["rows"] if r["policy"] == PRINCIPLED}
    for r in _baselines(summary):
        p = principled[r["operator"]]
        lines.append(
            f"| {r['operator']} | {r['policy']} | {_rate(r)} / {_rate(p)} "
            f"| {_signed(r, 'cost_vs_principled', 'cost_vs_principled_ci')} | {cost_verdict(r)} "
            f"| {_signed(r, 'vs_principled', 'vs_principled_ci')} | {time_verdict(r)} |"
        )
    return "\n".join(lines)


def _named(rows: list[dict], value_key: str, prefix: str) -> str:
    return ", ".join(f"`{r['policy']}` ({_signed(r, value_key, prefix)})" for r in rows)


def _standing(
    mine: dict, rows: list[dict], verdict: Callable[[dict], str], value_key: str, prefix: str
) -> list[str]:
    """The sentences of a reading that place `mine`'s policy among `rows`:
    its success and cost, then the policies it is cheaper than, costs more
    than and does not differ clearly from, by `verdict` of each row (whose
    paired interval is `prefix`, its value `value_key`)."""
    me = mine["policy"]
    parts = [
        f"`{me}` completes {_rate(mine)} of its missions ({mine['failures']} of {mine['n']} "
        f"failed) at a mean cost of {report.with_interval(mine, 'mean_cost', 'cost_ci')}."
    ]
    groups = (
        ("It is cheaper than", f"{me} is cheaper"),
        ("It costs more than", "{policy} is cheaper"),
        ("On cost it does not differ clearly from", "no clear difference"),
    )
    for lead, wins in groups:
        chosen = [r for r in rows if verdict(r) == wins.format(policy=r["policy"])]
        if chosen:
            parts.append(f"{lead} {_named(chosen, value_key, prefix)}.")
    return parts


def reading(summary: dict) -> str:
    """The reading of the results, every figure from `summary`: per
    operator, where `principled` wins and loses on cost, the fixed policies
    that complete as many missions, where time and cost disagree; then the
    myopic reference and the bound."""
    failure = summary["prices"]["failure"]
    principled = {r["operator"]: r for r in summary["rows"] if r["policy"] == PRINCIPLED}
    by_operator: dict[str, list[dict]] = {}
    for r in _baselines(summary):
        by_operator.setdefault(r["operator"], []).append(r)
    lines = [
        "Costs below are baseline minus `principled` on the same seeds, with their "
        f"{100 * summary['confidence']:.0f}% intervals (positive: the baseline costs more); "
        f"a failed mission is priced {failure:g} on top of what it spent.",
        "",
    ]
    for operator, rows in by_operator.items():
        p = principled[operator]
        parts = _standing(p, rows, cost_verdict, "cost_vs_principled", "cost_vs_principled_ci")
        fixed = [r for r in rows if is_fixed(r["policy"]) and r["failures"] <= p["failures"]]
        if fixed:
            beaten = [r for r in fixed if cost_verdict(r) == f"{r['policy']} is cheaper"]
            parts.append(
                "Of the fixed policies that complete at least as many missions ("
                + ", ".join(f"`{r['policy']}`: {r['failures']} failed" for r in fixed)
                + "), "
                + (
                    "none is cheaper than `principled`."
                    if not beaten
                    else f"{_named(beaten, 'cost_vs_principled', 'cost_vs_principled_ci')} "
                    + ("is" if len(beaten) == 1 else "are")
                    + " cheaper than `principled`."
                )
            )
        else:
            parts.append("No fixed policy completes as many missions as `principled`.")
        for r in rows:
            if time_verdict(r) == f"{r['policy']} is faster" and cost_verdict(r) == (
                "principled is cheaper"
            ):
                parts.append(
                    f"`{r['policy']}` is faster ({_signed(r, 'vs_principled', 'vs_principled_ci')}"
                    f" s) yet costs more: it fails {r['failures']} of {r['n']} missions "
                    f"({_rate(r)} succeed), and a failed mission stops early."
                )
        lines.append(f"- **{operator}.** " + " ".join(parts))
    for paragraph in [*_autonomy_reading(summary), *_reference_reading(summary)]:
        lines += ["", paragraph]
    return "\n".join(lines)


def _autonomy_reading(summary: dict) -> list[str]:
    """Why pure autonomy fails, from the ground truth the sweep records."""
    autonomy = summary.get("autonomy")
    if autonomy is None:
        return []  # not in the sweep, or a sweep that predates the record
    failed, jammed, runs = autonomy["failed"], autonomy["failed_with_crane_jam"], autonomy["runs"]
    other = autonomy["failed_without_crane_jam"]
    if not failed:
        return [f"`autonomous` completes all {runs} of its missions."]
    return [
        f"`autonomous` (no human at all) fails {failed} of its {runs} missions; in {jammed} of "
        "them a crane stuck, which the system cannot detect and nobody frees"
        + (
            ", and none failed otherwise."
            if not other
            else f"; {other} failed with no crane stuck (the attempt limit on another task)."
        )
    ]


def _reference_reading(summary: dict) -> list[str]:
    reference = summary["reference"]
    lines = []
    if reference is not None:
        failures = {
            r["operator"]: r["failures"] for r in summary["rows"] if r["policy"] == reference
        }
        faster = [
            r
            for r in summary["rows"]
            if r["vs_reference_ci_high"] is not None
            and r["vs_reference_ci_high"] < 0
            and r["failures"] <= failures[r["operator"]]
        ]
        lines.append(
            f"The myopic reference (`{reference}`) is no bound: "
            + (
                "policies that fail no more missions and are faster than it (time minus the "
                "reference's, interval below zero): "
                + "; ".join(
                    f"{r['operator']} {_named([r], 'vs_reference', 'vs_reference_ci')} s"
                    for r in faster
                )
                + "."
                if faster
                else "no policy is clearly faster than it in this sweep, which does not make "
                "it one (see why below)."
            )
        )
    if summary["bound"]:
        gaps = [r for r in summary["rows"] if r["gap_to_bound"] is not None]
        bounds = {r["operator"]: r["mean_time_bound"] for r in gaps}
        lines.append(
            "Regret is the gap of a run's cost to a bound no policy can beat on its seed: the "
            "lower bound on the mission's time (the critical path of every task's floor, the "
            "least time a successful attempt of it can take), priced at the cheaper "
            "performer's rate, or the failure price if less. The bound is loose (a mean of "
            + ", ".join(f"{b:.1f} s for the {op}" for op, b in bounds.items() if b is not None)
            + "), so regret says how far above a floor a policy is, not how far from the best "
            "achievable: "
            + "; ".join(
                f"{r['operator']} {_named([r], 'gap_to_bound', 'gap_to_bound_ci')}" for r in gaps
            )
            + "."
        )
    else:
        lines.append(
            "No lower bound on mission time is in this sweep yet, so no regret is reported."
        )
    return lines


# -- lookahead (issue 12): against everyone, on unseen profiles, part by part --

LOOKAHEAD_PREFIX = "cost_vs_lookahead_ci"


def lookahead_verdict(row: dict) -> str:
    return _verdict(row, LOOKAHEAD_PREFIX, "lookahead is cheaper", "{policy} is cheaper")


def _against_lookahead(summary: dict) -> dict[str, tuple[dict, list[dict]]]:
    """operator -> (lookahead's row, the other policies' rows)."""
    out: dict[str, tuple[dict, list[dict]]] = {}
    for r in summary["rows"]:
        if r["policy"] == report.LOOKAHEAD:
            out[r["operator"]] = (r, [])
    for r in summary["rows"]:
        if r["operator"] in out and r["cost_vs_lookahead"] is not None:
            out[r["operator"]][1].append(r)
    return out


def lookahead_table(summary: dict) -> str:
    level = f"{100 * summary['confidence']:.0f}%"
    lines = [
        "| operator | baseline | missions succeeded (baseline / lookahead) "
        f"| cost: baseline − lookahead [{level} CI] | verdict on cost |",
        "|---|---|---:|---:|---|",
    ]
    for operator, (mine, rows) in _against_lookahead(summary).items():
        for r in rows:
            lines.append(
                f"| {report.operator_name(operator)} | {r['policy']} | {_rate(r)} / {_rate(mine)} "
                f"| {_signed(r, 'cost_vs_lookahead', LOOKAHEAD_PREFIX)} "
                f"| {lookahead_verdict(r)} |"
            )
    return "\n".join(lines)


def lookahead_reading(summary: dict) -> str:
    """Per operator: where `lookahead` is cheaper and where not, and
    whether it is no worse than `principled` and every fixed policy that
    completes as many missions (issue 12's test), every figure from
    `summary`."""
    lines = []
    for operator, (mine, rows) in _against_lookahead(summary).items():
        parts = _standing(mine, rows, lookahead_verdict, "cost_vs_lookahead", LOOKAHEAD_PREFIX)
        rivals = [
            r for r in rows
            if (r["policy"] == PRINCIPLED or is_fixed(r["policy"]))
            and r["failures"] <= mine["failures"]
        ]  # fmt: skip
        cheaper = [r for r in rivals if lookahead_verdict(r) == f"{r['policy']} is cheaper"]
        names = ", ".join(f"`{r['policy']}`" for r in rivals)
        if cheaper:
            parts.append(
                f"Of `principled` and the fixed policies that complete at least as many "
                f"missions ({names}), "
                f"{_named(cheaper, 'cost_vs_lookahead', LOOKAHEAD_PREFIX)} "
                + ("is" if len(cheaper) == 1 else "are")
                + " clearly cheaper: here `lookahead` is worse."
            )
        elif rivals:
            parts.append(
                f"No policy among `principled` and the fixed policies that complete at least "
                f"as many missions ({names}) is clearly cheaper."
            )
        lines.append(f"- **{report.operator_name(operator)}.** " + " ".join(parts))
    return "\n".join(lines)


def ablation_reading(summary: dict) -> str:
    """What each part of `lookahead` buys, per operator: the cost of the
    policy with the part switched off, minus `lookahead`'s, on the same seeds."""
    level = f"{100 * summary['confidence']:.0f}%"
    lines = [
        f"| operator | switched off | cost: without − with the part [{level} CI] | verdict |",
        "|---|---|---:|---|",
    ]
    for operator, (_, rows) in _against_lookahead(summary).items():
        for r in rows:
            if not r["policy"].startswith(report.LOOKAHEAD + ":"):
                continue
            verdict = _verdict(r, LOOKAHEAD_PREFIX, "the part pays", "the part costs")
            part = r["policy"].partition(":")[2]
            lines.append(
                f"| {report.operator_name(operator)} | {part} "
                f"| {_signed(r, 'cost_vs_lookahead', LOOKAHEAD_PREFIX)} "
                f"| {verdict} |"
            )
    return "\n".join(lines)


def _scale(spec: dict, folder: str) -> str:
    """A side sweep's size and seed, and where its files are."""
    return (
        f"{spec['runs']} campaigns of {spec['campaign']} missions, sweep seed {spec['seed']} "
        f"(`evaluation/{folder}/`)"
    )


def lookahead_section(summary: dict, unseen: dict | None, ablation: dict | None) -> str:
    spec = summary["spec"]
    parts = [
        "## Beyond the paper: `lookahead`",
        "",
        "`lookahead` (docs/lookahead.md) against every other policy of the sweep above, on "
        f"the same seeds ({spec['runs']} campaigns of {spec['campaign']} missions; a "
        "campaign's mission m of K is run with K − 1 − m missions scheduled after it, which "
        "only `lookahead` reads). Positive: the baseline costs more.",
        "",
        lookahead_table(summary),
        "",
        "*(Generated from `summary.json`.)*",
        "",
        lookahead_reading(summary),
    ]
    if unseen is not None:
        parts += [
            "",
            "### On operator profiles written after it",
            "",
            "The profiles of `tests/arbitration/data/unseen_profiles.yaml` (a specialist, a "
            "fast learner, a steady operator) were written after the policy was built and never "
            f"used to tune it. {_scale(unseen['spec'], 'unseen')}:",
            "",
            report.markdown_table(unseen),
            "",
            lookahead_table(unseen),
            "",
            lookahead_reading(unseen),
        ]
    if ablation is not None:
        parts += [
            "",
            "### What each part buys (ablation)",
            "",
            "`lookahead` with one part switched off at a time, "
            f"{_scale(ablation['spec'], 'ablation')}. Positive: switching the part off costs "
            "that much, what the part buys.",
            "",
            ablation_reading(ablation),
        ]
    return "\n".join(parts)


def study_section(result: dict) -> str:
    table = study.overall_table(result)
    names = (*study.PREDICTORS, "noise floor")
    lines = [
        "| true curve | " + " | ".join(names) + " |",
        "|---|" + "---:|" * len(names),
    ]
    for curve, row in table.items():
        best = min(row[n] for n in study.PREDICTORS)
        cells = [
            f"**{row[n]:.3f}**" if n in study.PREDICTORS and row[n] == best else f"{row[n]:.3f}"
            for n in names
        ]
        lines.append(f"| {curve} | " + " | ".join(cells) + " |")
    lines.append("")
    for curve in table:
        lines.append(
            f"- {curve} curves: the paper's predictor beats the mean of the times so far from "
            f"{study.predictive_from(result, curve)} trials seen on, and its error stays within "
            f"{study.SETTLED:.2f} of the noise floor from "
            f"{study.settled_at(result, curve)} trials seen on."
        )
    return "\n".join(lines)


def practice_section(result: dict) -> str:
    """The study on real people (`executive study --dataset`), every figure
    from its real.json; the winner as it came out."""
    overall = {r["predictor"]: r["mean_relative_error"] for r in result["overall"]}
    against = {r["predictor"]: r for r in result["against_paper"]}
    best = result["best"]
    low, high = result["trials_per_series"]
    readme = os.path.join(os.path.dirname(result["dataset"]), "README.md")
    lines = [
        f"`executive study --dataset {result['dataset']}`: {result['persons']} people, "
        f"{result['trials']} trials ({low} to {high} a person, "
        f"{counted(len(result['tasks']), 'task')}; the data's source and licence: "
        f"`{readme}`). Mean relative one-step-ahead error predicting trial "
        f"{result['start'] + 1} on (lowest in bold), and each predictor's difference to the "
        "paper's predictor, paired by person, with a 95% bootstrap interval over people:",
        "",
        "| predictor | error | minus paper [95% interval] |",
        "|---|---:|---:|",
    ]
    for name in result["predictors"]:
        error = f"**{overall[name]:.3f}**" if name == best else f"{overall[name]:.3f}"
        a = against.get(name)
        cell = f"{a['minus_paper']:+.3f} [{a['ci_low']:+.3f}, {a['ci_high']:+.3f}]" if a else ""
        lines.append(f"| {name} | {error} | {cell} |")
    margin = result["best_against_runner_up"]
    clearly = margin["ci_high"] < 0
    lines += [
        "",
        f"- Lowest error: {best} ({overall[best]:.3f}); the next, {margin['runner_up']} "
        f"({overall[margin['runner_up']]:.3f}), is "
        f"{'clearly' if clearly else 'not clearly'} worse: {best} minus {margin['runner_up']} "
        f"{margin['difference']:+.3f} [{margin['ci_low']:+.3f}, {margin['ci_high']:+.3f}].",
        "- The paper's predictor is " + _practice_verdicts(against) + ".",
        f"- The lookahead's model was given: as others, {result['lookahead']['others']}; as "
        f"own data, {result['lookahead']['own']}; {result['lookahead']['retries']:g} attempt "
        "per trial; no mission priors.",
    ]
    return "\n".join(lines)


def _practice_verdicts(against: dict[str, dict]) -> str:
    """Which predictors the paper's beats, loses to, and ties with, by the
    paired intervals."""
    beats = [n for n, a in against.items() if a["ci_low"] > 0]
    loses = [n for n, a in against.items() if a["ci_high"] < 0]
    ties = [n for n in against if n not in beats and n not in loses]
    parts = []
    for label, names in (("better than", beats), ("worse than", loses), ("level with", ties)):
        if names:
            parts.append(f"{label} {', '.join(names)}")
    return "; ".join(parts)


def bench_section(figures: dict) -> str:
    rows = [
        ("physics_ratio", "mission wall time / its world's own stepping", "≤ 3"),
        ("space_step_ratio", "mission wall time / bare `space.step` calls alone", ""),
        ("tree_tick_ratio", "tree tick / bare py_trees tick of the same shape", ""),
        ("tree_fraction", "share of mission wall time spent in tree ticks", ""),
        ("decision_us_median", "policy decision, median (µs)", ""),
        ("decision_path_us_median", "decision with building its situation, median (µs)", ""),
        (
            "decision_path_us_10k",
            "the same with 10,000 recorded trials a skill, median (µs)",
            "≤ 2 × `decision_path_us_median`",
        ),
        (
            "decision_lookahead_us_median",
            "`lookahead`'s decision with its outlook, three missions ahead, median over "
            "its decisions of each one's least of {decision_lookahead_repeats} runs (µs)",
            "≤ 100 (issue 24)",
        ),
        (
            "decision_lookahead_us_p90",
            "the same, 90th percentile (µs)",
            "≤ 200 (issue 24)",
        ),
        ("floor_ratio", "mission CPU / the sum of its floors (physics, ticks, decisions)", "≤ 5"),
        (
            "sweep_speedup",
            "sweep wall time, 1 worker / 2 workers, the median of {sweep_pairs} pairs "
            "run back to back",
            "≥ 1.9",
        ),
        (
            "machine_speedup",
            "the same for pure-Python arithmetic: what this machine's two cores allowed then",
            "",
        ),
        ("real_time_factor", "simulated s per wall s, one mission", ""),
    ]
    lines = ["| figure | what | value | target |", "|---|---|---:|---|"]
    # a description names the repeats its figure was measured over, when the run says
    counts = collections.defaultdict(lambda: "several", figures)
    for key, what, target in rows:
        value = figures.get(key)
        text = "-" if value is None else f"{value:.2f}"
        what = what.format_map(counts)
        lines.append(f"| `{key}` | {what} | {text} | {target} |")
    return "\n".join(lines)


def _json_file(path: str) -> Any:
    """The JSON in `path`; None where there is no such file, or it is empty
    (a figure not measured)."""
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return None
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def memory_section(path: str) -> str:
    m = _json_file(path)
    if m is None:
        return "Not measured in this run: `python benchmarks/sweep_memory.py --runs 2000`."
    s, big = m["small"], m["large"]
    return (
        f"`benchmarks/sweep_memory.py`: a {s['runs']}-run sweep peaked at "
        f"{s['driver_peak_mb']:.0f} MB in the driver ({s['worker_peak_mb']:.0f} MB largest "
        f"worker); a {big['runs']}-run sweep at {big['driver_peak_mb']:.0f} MB "
        f"({big['worker_peak_mb']:.0f} MB): ratio {m['driver_memory_ratio']:.2f}."
    )


def floor_check_note(summary: dict) -> str:
    """The test bed's own check on what the models learnt from: every
    operator trial the sweep's stores recorded, against the least time the
    operator's own work at that task can take (world.floors)."""
    rows = summary["rows"]
    if any(r.get("operator_trials") is None for r in rows):
        return ("The test bed's check of the operator trials against their floors is not "
                "in this sweep's rows (it was run before the check).")
    looked_at = sum(r["operator_trials"] for r in rows)
    below = sum(r["trials_below_floor"] for r in rows)
    return (f"Of the {looked_at:,} operator trials the sweep's stores recorded, {below:,} "
            "took less than the operator's own work at the task can take (the curve's "
            "infimum at the fastest pace drawn there): "
            + ("none, as it must be." if below == 0 else
               "**the learning curves were fed times that were not the operator's**."))


def square_section(summary: dict) -> str:
    """The sweep's part of the page: scale, prices, tables, plots and the
    reading of the results, every figure from `summary`."""
    spec, prices = summary["spec"], summary["prices"]
    reference = summary["reference"]
    return "\n".join(
        [
            "## Does the arbitration pay? (the square)",
            "",
            f"Scale of this run: **{spec['runs']} campaigns of {spec['campaign']} missions** "
            f"per policy and operator, sweep seed {spec['seed']}, {summary['runs']} mission "
            "runs in all. Every policy meets the same seeds (common random numbers); a "
            "campaign shares one model store, so the operator's practice carries across its "
            "missions.",
            "",
            f"Cost is the mission's prices applied to each run: {prices['operator']:g} a "
            f"second of operator time (plus {prices['teleoperated']:g} for the robot "
            f"teleoperated), {prices['autonomous']:g} a second of autonomy, "
            f"{prices['repair']:g} a repair, and {prices['failure']:g} for each failed "
            "mission (its reset and redo). A failed mission stops early, so its time is short "
            "and mean times flatter the policies that fail; policies are compared on cost.",
            "",
            (
                f"`{reference}` is a myopic reference, not a policy a robot has and not a "
                "bound: it decides on the simulator's ground truth (the operator's true "
                "expected trial time, the system's statistics simulated from the world's "
                "state), one decision at a time, and other policies can beat it. Differences "
                "to it are not regret."
                if reference
                else "The myopic reference is not in this sweep."
            )
            + (
                " Regret is the gap of a run's cost to a bound no policy beats on its seed "
                "(below)."
                if summary["bound"]
                else " Regret is reported only against a lower bound on mission time; this "
                "sweep records none yet."
            ),
            "",
            report.markdown_table(summary),
            "",
            report.interval_note(summary),
            "",
            floor_check_note(summary),
            "",
            "Paired comparison with `principled` (same seeds; positive: the baseline is "
            "costlier or slower):",
            "",
            verdicts(summary),
            "",
            "![mission time and cost by policy and operator](evaluation/square/mission_time.png)",
            "",
            *(
                [
                    "![time minus the myopic reference's, by position in the campaign]"
                    "(evaluation/square/vs_reference_by_position.png)",
                    "",
                ]
                if summary["vs_reference_by_position"]
                else []
            ),
            "### Reading the results",
            "",
            "*(Generated from `summary.json`.)*",
            "",
            reading(summary),
        ]
    )


def render(directory: str) -> str:
    with open(os.path.join(directory, "square", "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)  # required: a missing one is an error
    parts = [
        "# Evaluation",
        "",
        "Generated by `make evaluate` (`python -m executive.lab.evaluation evaluation`) from "
        "the files in `evaluation/`; do not edit by hand except `evaluation/notes.md`.",
        "",
        square_section(summary),
        "",
    ]
    if any(r["policy"] == report.LOOKAHEAD for r in summary["rows"]):
        unseen, ablation = (
            _json_file(os.path.join(directory, name, "summary.json"))
            for name in ("unseen", "ablation")
        )
        parts += [lookahead_section(summary, unseen, ablation), ""]
    by_horizon = horizons.section(directory)  # the horizon sweeps, if any were run
    if by_horizon:
        parts += [by_horizon, ""]
    notes = os.path.join(directory, "notes.md")
    if os.path.exists(notes):
        with open(notes, encoding="utf-8") as f:
            text = f.read().rstrip()
        figures = hand_written_figures(text)
        if figures:
            print(
                f"{notes}: hand-written figures ({', '.join(figures[:5])}): prose numbers "
                "belong in the generated reading",
                file=sys.stderr,
            )
        parts += [text, ""]
    result = _json_file(os.path.join(directory, "study", "study.json"))
    if result is not None:
        parts += [
            "## The learning curve (the paper's Section 4.3 claim)",
            "",
            f"`executive study`: {result['operators_per_family']} simulated operators per "
            f"curve family, {result['trials']} trials each, lognormal noise sd "
            f"{result['noise_sd']}. Mean relative one-step-ahead error over trials "
            f"{result['start'] + 1}..{result['trials']} (best predictor in bold; the noise "
            "floor is the error of knowing the true curve):",
            "",
            study_section(result),
            "",
            "![error by trials seen](evaluation/study/learning_error.png)",
            "",
        ]
    practice = _json_file(os.path.join(directory, "study", "real.json"))
    if practice is not None:
        parts += ["## The learning curve on real people", "", practice_section(practice), ""]
    figures = _json_file(os.path.join(directory, "bench.json"))
    if figures is not None:
        parts += [
            "## Speed (`executive bench`)",
            "",
            f"Each figure is measured in one run of `executive bench` (a ratio's two sides in "
            "the same run) "
            f"({figures.get('cores')} cores).",
            "",
            bench_section(figures),
            "",
            memory_section(os.path.join(directory, "sweep_memory.json")),
            "",
        ]
    stores = _json_file(os.path.join(directory, "bench_stores.json"))
    if stores is not None:
        from executive.lab import store_bench

        parts += [
            "### The model store on each backend (`executive bench --stores`)",
            "",
            "Trials written and decisions made per second, with one writer and with "
            "several at once on one store:",
            "",
            store_bench.markdown(stores["stores"]),
            "",
        ]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args or len(args) > 2:
        print(__doc__.strip().splitlines()[3].strip(), file=sys.stderr)
        return 2
    out = args[1] if len(args) == 2 else "EVALUATION.md"
    try:
        check_output(out, "evaluation", {})
        if not os.path.isdir(args[0]):
            raise BadInput(f"{args[0]}: not a folder of the evaluation's results")
    except BadInput as exc:
        print(f"evaluation: {exc}", file=sys.stderr)
        return 2
    text = render(args[0])
    with open(out, "w", encoding="utf-8") as f:
        f.write(text)
    print(f"{out} written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
