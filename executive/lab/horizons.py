"""EVALUATION.md's part on horizons (issue 24): `lookahead` over campaigns
of 1, 2, 4 and 8 missions, against every rival, on two seed sets; what its
decisions expected to save against what they saved; and the hindsight
reference with each policy's regret to it.

The sweeps are `executive sweep` folders `DIR/horizon/SET/K<n>/` (SET a
seed set's name, `first` and `second` in `make evaluate`; n the missions
per campaign); each may hold `hindsight.json` (`executive hindsight`).
Every one is optional: the page has what is there. Every figure in the
tables and the prose is read from those files (`summary.json`,
`runs.jsonl`, `hindsight.json`).
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, replace
from typing import Any

from arbitration.cost import Prices
from arbitration.policies import is_fixed
from executive.lab import losses, report, savings, worst
from executive.lab.report import LOOKAHEAD, PRINCIPLED
from executive.lab.sweep import SweepSpec
from executive.words import counted, listed

FOLDER = "horizon"
SWEEP = re.compile(r"K([0-9]+)")
RIVALS = (PRINCIPLED, "full")  # always rivals; a fixed policy is one if it fails no more
HINDSIGHT_COLUMNS = (LOOKAHEAD, savings.MYOPIC, PRINCIPLED, "full")


def shipped(operator: str) -> bool:
    """A shipped operator profile (operators.yaml's NAME), not one of a
    file of its own (`FILE.yaml:NAME`, the unseen profiles): the issue's
    test is on the shipped ones."""
    return ":" not in operator


@dataclass(frozen=True)
class Sweep:
    """One horizon sweep: its seed set's name, missions per campaign, the
    folder (relative to the evaluation's), summary.json, and hindsight.json
    if it has one."""

    seed_set: str
    horizon: int
    folder: str
    summary: dict
    hindsight: dict | None

    @property
    def seed(self) -> int:
        return int(self.summary["spec"]["seed"])

    @property
    def campaigns(self) -> int:
        return int(self.summary["spec"]["runs"])


def _json(path: str) -> Any:
    if not os.path.isfile(path) or os.path.getsize(path) == 0:
        return None
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def find(directory: str, folder: str = FOLDER) -> list[Sweep]:
    """Every sweep under `directory/folder/SET/K<n>/` with a summary (the
    horizon sweeps by default), by set (name order) then horizon."""
    root = os.path.join(directory, folder)
    if not os.path.isdir(root):
        return []
    found = []
    for seed_set in sorted(os.listdir(root)):
        if not os.path.isdir(os.path.join(root, seed_set)):
            continue
        for name in os.listdir(os.path.join(root, seed_set)):
            match = SWEEP.fullmatch(name)
            where = os.path.join(folder, seed_set, name)
            summary = _json(os.path.join(directory, where, report.SUMMARY_FILE))
            if match is None or summary is None:
                continue
            hindsight = _json(os.path.join(directory, where, "hindsight.json"))
            found.append(Sweep(seed_set, int(match.group(1)), where, summary, hindsight))
    return sorted(found, key=lambda s: (s.seed_set, s.horizon))


# -- lookahead against its rivals, by horizon -----------------------------------


def _cell(row: dict, key: str, prefix: str) -> str:
    return report.with_interval(row, key, prefix, "+.1f")


def _rivals(rows: list[dict], mine: dict) -> list[dict]:
    """`principled`, `full` and each fixed policy that fails no more
    missions than `lookahead` (the issue's rivals), as they are in the sweep."""
    return [
        r for r in rows
        if r["cost_vs_lookahead"] is not None
        and (r["policy"] in RIVALS or (is_fixed(r["policy"]) and r["failures"] <= mine["failures"]))
    ]  # fmt: skip


def _clearly_cheaper(row: dict) -> bool:
    high = row["cost_vs_lookahead_ci_high"]
    return high is not None and high < 0


def _clearly_costlier(row: dict) -> bool:
    low = row["cost_vs_lookahead_ci_low"]
    return low is not None and low > 0


@dataclass(frozen=True)
class Standing:
    """`lookahead` on one operator of one sweep: its row, its rivals' rows,
    the rivals clearly cheaper than it, and principled's row (None if absent)."""

    operator: str
    mine: dict
    rivals: list[dict]
    beaten_by: list[dict]
    principled: dict | None


def standings(sweep: Sweep) -> list[Standing]:
    rows = sweep.summary["rows"]
    out = []
    for mine in (r for r in rows if r["policy"] == LOOKAHEAD):
        others = [r for r in rows if r["operator"] == mine["operator"] and r is not mine]
        rivals = _rivals(others, mine)
        principled = next((r for r in others if r["policy"] == PRINCIPLED), None)
        out.append(Standing(mine["operator"], mine, rivals,
                            [r for r in rivals if _clearly_cheaper(r)], principled))  # fmt: skip
    return out


def _named(rows: list[dict]) -> str:
    return ", ".join(
        f"`{r['policy']}` ({_cell(r, 'cost_vs_lookahead', 'cost_vs_lookahead_ci')})" for r in rows
    )


def rival_losses(directory: str, sweeps: list[Sweep]) -> list[tuple[Sweep, losses.Loss]]:
    """Each rival clearly cheaper than `lookahead`, with what differs in
    the runs (`losses.losses_of`), sweep by sweep, where the runs are here."""
    found = []
    for sweep in sweeps:
        rows = {(s.operator, r["policy"]): r for s in standings(sweep) for r in s.beaten_by}
        runs = runs_of(directory, sweep) if rows else None
        if runs is not None:
            found += [(sweep, replace(x, over_principled=losses.over_principled(
                          rows[(x.operator, x.rival)])))
                      for x in losses.losses_of(runs[1], list(rows), _prices(sweep))]  # fmt: skip
    return found


def horizon_table(sweeps: list[Sweep]) -> str:
    heads = [
        "operator", "missions per campaign", "sweep seed", "campaigns",
        "`lookahead` mean cost [95% CI]", "`principled` − `lookahead`", "`full` − `lookahead`",
        f"`{savings.MYOPIC}` − `lookahead`",
        "rivals clearly cheaper (fixed: those failing no more)",
    ]  # fmt: skip
    lines = ["| " + " | ".join(heads) + " |", "|---|---:|---:|---:|" + "---:|" * 4 + "---|"]
    for sweep in sweeps:
        for s in standings(sweep):
            by = {r["policy"]: r for r in sweep.summary["rows"] if r["operator"] == s.operator}

            def diff(policy: str, by: dict = by) -> str:
                r = by.get(policy)
                return "-" if r is None else _cell(r, "cost_vs_lookahead", "cost_vs_lookahead_ci")

            lines.append(
                f"| {report.operator_name(s.operator)} | {sweep.horizon} | {sweep.seed} "
                f"| {sweep.campaigns} | {report.with_interval(s.mine, 'mean_cost', 'cost_ci')} "
                f"| {diff(PRINCIPLED)} | {diff('full')} | {diff(savings.MYOPIC)} "
                f"| {_named(s.beaten_by) or 'none'} |"
            )
    return "\n".join(lines)


def horizon_reading(sweeps: list[Sweep]) -> str:
    """Per sweep: for how many operators no rival is clearly cheaper, where
    one is, and where `lookahead` is clearly cheaper than `principled`;
    then the issue's test (every shipped operator at 1, 2 and 4 missions on
    each seed set; clearly cheaper than `principled` for three at 4)."""
    lines = []
    shipped_losses: list[str] = []
    checked: list[Sweep] = []
    for sweep in sweeps:
        table = standings(sweep)
        losing = [s for s in table if s.beaten_by]
        ahead = [s for s in table if s.principled is not None and _clearly_costlier(s.principled)]
        part = (
            f"- **{counted(sweep.horizon, 'mission')} a campaign, sweep "
            f"seed {sweep.seed}** ({counted(sweep.campaigns, 'campaign')}): no rival is clearly "
            f"cheaper than `lookahead` for {len(table) - len(losing)} of {len(table)} operators."
        )
        if losing:
            part += " Clearly cheaper: " + "; ".join(
                f"{report.operator_name(s.operator)}: {_named(s.beaten_by)}" for s in losing
            ) + "."
        part += (
            " `lookahead` is clearly cheaper than `principled` for "
            + (", ".join(report.operator_name(s.operator) for s in ahead) or "no operator")
            + "."
        )
        lines.append(part)
        if sweep.horizon in (1, 2, 4):
            checked.append(sweep)
            shipped_losses += [
                f"{s.operator} at {sweep.horizon} (seed {sweep.seed})"
                for s in losing if shipped(s.operator)
            ]
    if checked:
        sets = sorted({(s.seed_set, s.seed) for s in checked})
        fours = [s for s in checked if s.horizon == 4]
        verdict = (
            "holds" if not shipped_losses else
            f"does not hold: a rival is clearly cheaper for {'; '.join(shipped_losses)}"
        )
        lines += ["", (
            "The issue's test, no rival clearly cheaper for every shipped operator at "
            + listed([str(h) for h in sorted({s.horizon for s in checked})])
            + " missions on the seed sets here (sweep seeds "
            + ", ".join(str(seed) for _, seed in sets) + f"), {verdict}."
        )]
        for sweep in fours:
            ahead = [s for s in standings(sweep) if shipped(s.operator)
                     and s.principled is not None and _clearly_costlier(s.principled)]
            lines.append(
                f"At 4 missions (sweep seed {sweep.seed}) `lookahead` is clearly cheaper than "
                f"`principled` for {counted(len(ahead), 'shipped operator')}"
                + (f" ({', '.join(s.operator for s in ahead)})" if ahead else "")
                + ("; the issue asks for at least three." if len(ahead) < 3 else
                   ", at least three as the issue asks.")
            )
    return "\n".join(lines)


# -- expected against realised savings ------------------------------------------


def _verdict(interval: dict | None) -> str:
    if interval is None:
        return "not recorded in these runs"
    if interval["high"] < 0:
        return "saved less than it expected"
    if interval["low"] > 0:
        return "saved more than it expected"
    return "no clear difference"


def _interval_text(interval: dict | None) -> str:
    if interval is None:
        return "-"
    return report.signed_interval(interval["mean"], interval["low"], interval["high"])


def runs_of(directory: str, sweep: Sweep) -> tuple[SweepSpec, list[dict]] | None:
    """The sweep's spec and runs' rows, or None if the runs are not here
    (a page may be rendered from the summaries alone)."""
    folder = os.path.join(directory, sweep.folder)
    if not os.path.isfile(os.path.join(folder, report.RUNS_FILE)):
        return None
    spec = report.spec_of(folder)
    return spec, report.load(spec, folder)


def largest_losses(directory: str, sweeps: list[Sweep]) -> worst.Found:
    """Each policy's largest clear loss on a shipped operator, sweep by
    sweep, where the runs are here (`worst.largest_losses`)."""
    found = []
    for sweep in sweeps:
        runs = runs_of(directory, sweep)
        if runs is not None:
            ours = [o for o in runs[0].operators if shipped(o)]
            found.append((sweep.horizon, sweep.seed,
                          worst.largest_losses(*runs, _prices(sweep), ours)))  # fmt: skip
    return found


def _prices(sweep: Sweep) -> Prices:
    return Prices(**sweep.summary["prices"])


def savings_of(directory: str, sweep: Sweep) -> list[dict]:
    """The sweep's expected and realised savings (executive.lab.savings),
    from its runs; none if the runs are not here."""
    runs = runs_of(directory, sweep)
    if runs is None:
        return []
    return savings.expected_against_realised(*runs, _prices(sweep))


def savings_table(directory: str, sweeps: list[Sweep]) -> tuple[str, list[str]]:
    """The table, and the cells (operator at horizon) that saved clearly
    less than they expected."""
    lines = [
        "| operator | missions per campaign | sweep seed | campaigns | expected saving per "
        f"campaign (s) [95% CI] | realised: `{savings.MYOPIC}` − `lookahead` cost [95% CI] "
        "| realised − expected [95% CI] | reading |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    over = []
    for sweep in sweeps:
        for s in savings_of(directory, sweep):
            verdict = _verdict(s["realised_minus_expected"])
            if verdict == "saved less than it expected":
                over.append(f"{report.operator_name(s['operator'])} at {sweep.horizon} "
                            f"(seed {sweep.seed}): "
                            f"{_interval_text(s['realised_minus_expected'])}")  # fmt: skip
            lines.append(
                f"| {report.operator_name(s['operator'])} | {sweep.horizon} | {sweep.seed} "
                f"| {s['campaigns']} | {_interval_text(s['expected'])} "
                f"| {_interval_text(s['realised'])} "
                f"| {_interval_text(s['realised_minus_expected'])} | {verdict} |"
            )
    return ("\n".join(lines) if len(lines) > 2 else ""), over


# -- take-backs ------------------------------------------------------------------

TAKE_BACK_POLICIES = (LOOKAHEAD, "full")  # the policies with a take-back deadline


def take_backs(directory: str, sweeps: list[Sweep]) -> dict[str, tuple[int, int]]:
    """Per policy with a take-back: (take-backs, missions) over the sweeps'
    runs that are here."""
    counts = {policy: (0, 0) for policy in TAKE_BACK_POLICIES}
    for sweep in sweeps:
        runs = runs_of(directory, sweep)
        for row in runs[1] if runs is not None else ():
            if row["policy"] in counts:
                backs, missions = counts[row["policy"]]
                counts[row["policy"]] = (backs + int(row.get("take_backs", 0)), missions + 1)
    return {policy: n for policy, n in counts.items() if n[1]}


def take_back_reading(directory: str, sweeps: list[Sweep]) -> str:
    """What the take-back deadlines did over the sweeps, and, where
    `lookahead`'s never cut a trial, why."""
    counts = take_backs(directory, sweeps)
    if LOOKAHEAD not in counts:
        return ""
    said = "; ".join(f"`{policy}` {backs:,} in {missions:,} missions"
                     for policy, (backs, missions) in counts.items())  # fmt: skip
    text = f"Take-backs (a trial the operator holds cut and handed back) over these sweeps: {said}."
    if counts[LOOKAHEAD][0] == 0:
        text += (
            " `lookahead`'s deadline never cut a trial. It is the working time past which "
            "the expected rest of the trial (under the model's log-normal predictive "
            "distribution) exceeds what handing it back costs; a log-normal's expected rest "
            "grows slowly, so that time lies far past the prediction (or beyond "
            "eight predictive sd, where none is set), and no trial here ran that long: its "
            "take-back part was inert. `full` cuts at a fixed multiple of the prediction."
        )
    return text


TAKEBACK_FOLDER = "takeback"  # DIR/takeback/PROFILE/K<n>/: the take-back's own sweeps
NO_TAKEBACK = f"{LOOKAHEAD}:no-takeback"


def _difference(row: dict) -> str:
    """A rival's mean cost minus `lookahead`'s, its interval and what it says."""
    text = _cell(row, "cost_vs_lookahead", "cost_vs_lookahead_ci")
    if text == "-":
        return text
    if _clearly_costlier(row):
        return f"{text}, `lookahead` clearly cheaper"
    if _clearly_cheaper(row):
        return f"{text}, `lookahead` clearly costlier"
    return f"{text}, no clear difference"


def heavy_tailed_reading(directory: str) -> str:
    """The take-back on operators whose trials now and then run long (the
    sweeps of `DIR/takeback/`): how many trials `lookahead` cut, and its
    cost against the same policy without the take-back and its rivals."""
    sweeps = find(directory, TAKEBACK_FOLDER)
    parts = []
    for sweep in sweeps:
        counts = take_backs(directory, [sweep])
        if LOOKAHEAD not in counts:
            continue
        backs, missions = counts[LOOKAHEAD]
        rows = [r for r in sweep.summary["rows"] if r["policy"] != LOOKAHEAD]
        against = "; ".join(f"`{r['policy']}` − `lookahead` {_difference(r)}" for r in rows)
        parts.append(
            f"- **{sweep.seed_set}, {counted(sweep.horizon, 'mission')} "
            f"a campaign** ({counted(sweep.campaigns, 'campaign')}, sweep seed {sweep.seed}): "
            f"`lookahead` cut {backs:,} trials in {missions:,} missions; {against}."
        )
    if not parts:
        return ""
    head = (
        f"The same deadline on operators of the tests' own whose trials now and then run many "
        f"times their usual length (`evaluation/{TAKEBACK_FOLDER}/`; `heavy_tailed` is an "
        "intermediate's curves with a far larger trial-to-trial noise, tests/arbitration/data/"
        f"heavy_tailed.yaml), against `{NO_TAKEBACK}` and the paper's rules (mean cost per "
        "mission, paired 95% BCa intervals over campaigns; positive: `lookahead` is cheaper):"
    )
    return "\n".join([head, "", *parts])


# -- the hindsight reference -----------------------------------------------------


def hindsight_table(sweeps: list[Sweep]) -> str:
    with_hindsight = [s for s in sweeps if s.hindsight is not None]
    if not with_hindsight:
        return ""
    policies = [p for p in HINDSIGHT_COLUMNS
                if any(p in s.summary["spec"]["policies"] for s in with_hindsight)]  # fmt: skip
    heads = ["operator", "missions per campaign", "sweep seed", "campaigns",
             "loose bound (cost)", "hindsight cost [95% CI]", "bound ÷ hindsight",
             *[f"regret of `{p}` to hindsight [95% CI]" for p in policies],
             "best fixed policy's regret"]  # fmt: skip
    lines = ["| " + " | ".join(heads) + " |", "|---|" + "---:|" * (len(heads) - 1)]
    for sweep in with_hindsight:
        assert sweep.hindsight is not None
        for o in sweep.hindsight["operators"]:
            by = {p["policy"]: p for p in o["policies"]}
            fixed = [p for p in o["policies"] if is_fixed(p["policy"])]
            best = min(fixed, key=lambda p: p["regret"]["mean"], default=None)
            cells = [
                report.operator_name(o["operator"]), str(sweep.horizon), str(sweep.seed),
                str(o["campaigns"]), f"{o['bound']['mean']:.1f}",
                f"{o['hindsight']['mean']:.1f} [{o['hindsight']['low']:.1f}, "
                f"{o['hindsight']['high']:.1f}]",
                f"{o['bound_over_hindsight']:.2f}",
                *[_interval_text(by[p]["regret"]) if p in by else "-" for p in policies],
                "-" if best is None else f"`{best['policy']}` {_interval_text(best['regret'])}",
            ]  # fmt: skip
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def hindsight_reading(sweeps: list[Sweep]) -> str:
    parts = []
    for sweep in sweeps:
        h = sweep.hindsight
        if h is None:
            continue
        operators = h["operators"]
        campaigns = sum(o["campaigns"] for o in operators)
        ratios = [o["bound_over_hindsight"] for o in operators]
        gaps = [o["hindsight_minus_bound"]["mean"] for o in operators]
        exhausted = sum(o["exhausted"] for o in operators)
        beaten = [f"{report.operator_name(o['operator'])} `{p['policy']}` ({p['beats_hindsight']})"
                  for o in operators for p in o["policies"] if p["beats_hindsight"]]  # fmt: skip
        parts.append(
            f"- **{counted(sweep.horizon, 'mission')} a campaign, sweep "
            f"seed {sweep.seed}**: {counted(campaigns, 'campaign')} searched with at most "
            f"{h['budget']} replays each ({exhausted} stopped by that budget, "
            f"{campaigns - exhausted} when a whole pass of flips found nothing cheaper). The "
            f"loose bound is {min(ratios):.2f} to {max(ratios):.2f} of the hindsight cost, by "
            f"operator, and hindsight is {min(gaps):.1f} to {max(gaps):.1f} above it a mission: "
            "that much of every policy's gap to the bound no plan found could close. The "
            "starting plan, followed, gave its own run's cost in "
            f"{sum(o['start_reproduced'] for o in operators)} of {campaigns} campaigns; the "
            f"sweep's runs were the same today in {sum(o['start_as_in_sweep'] for o in operators)}"
            ". Campaigns in which a policy was cheaper than hindsight (the search is local, and "
            "a plan runs with the operator watching and no take-back, the rules `autonomous` "
            f"and `full` do not keep): {'; '.join(beaten) if beaten else 'none'}."
        )
    return "\n".join(parts)


# -- the section -----------------------------------------------------------------


def section(directory: str) -> str:
    """The page's section, or "" where no horizon sweep is there."""
    sweeps = find(directory)
    if not sweeps:
        return ""
    parts = [
        "## Horizons (issue 24)",
        "",
        "`lookahead` against its rivals over campaigns of different lengths (a campaign's "
        "mission m of K is run with K − 1 − m missions scheduled after it), every shipped "
        "operator and the unseen profiles, on two seed sets (`evaluation/horizon/`). "
        f"`{savings.MYOPIC}` is the myopic rule on the lookahead's own model. Differences "
        "are the rival's mean cost per mission minus `lookahead`'s on the same seeds, with "
        "paired 95% BCa intervals over campaigns (positive: `lookahead` is cheaper). A fixed "
        "policy is a rival only where it fails no more missions than `lookahead`.",
        "",
        horizon_table(sweeps),
        "",
        "*(Generated from each sweep's `summary.json`.)*",
        "",
        horizon_reading(sweeps),
    ]
    largest = largest_losses(directory, sweeps)
    if largest:
        parts += [
            "",
            "### Each policy's largest clear loss",
            "",
            "The issue's test put to every policy of the sweeps, with every other policy of "
            "the sweep as its rival: for each policy (a column) and each sweep (a row), the "
            "largest mean cost a mission by which another policy is clearly cheaper on some "
            "shipped operator (the paired 95% interval below zero), with that operator and "
            "policy; `none` where no policy is clearly cheaper on any. A fixed policy counts "
            "only where it fails no more missions than the policy it is set against.",
            "",
            worst.table(largest),
            "",
            "*(Computed from each sweep's `runs.jsonl`.)*",
            "",
            worst.reading(largest),
        ]
    found = rival_losses(directory, sweeps)
    if found:
        parts += [
            "",
            "### Where a rival is clearly cheaper, what differs",
            "",
            "For each rival clearly cheaper than `lookahead` above, per mission of each policy "
            "on the same seeds: the operator's requests and working time, the stuck cranes "
            "(the world's ground truth: a brace of the system's that stopped short, which a "
            "watching operator frees by taking over), and the rival's mean cost per mission "
            "minus `lookahead`'s, over the campaigns in which `lookahead` met no stuck crane "
            "and over those in which it met one; last, the rival's mean cost per mission minus "
            "`principled`'s, with its paired interval: whether the paper's own rule loses to "
            "the rival too.",
            "",
            losses.table(found),
            "",
            losses.reading(found),
        ]
    table, over = savings_table(directory, sweeps)
    if table:
        parts += [
            "",
            "### Expected against realised savings",
            "",
            "Per campaign: the sum over its missions of what `lookahead`'s decisions expected "
            "to save over the myopic choice on its own model (`expected_saving`), against "
            f"what it saved: `{savings.MYOPIC}`'s cost minus `lookahead`'s on the same seeds, "
            "summed over the campaign's missions. Below zero in the last interval: it "
            "promised more than it delivered. Each decision's term is a one-decision "
            "counterfactual on the policy's own valuation (this choice against the myopic "
            "one, the tasks ahead valued as the policy values them), so their sum is not the "
            "value of the whole policy: the two can differ even where the model is right, and "
            "the table shows by how much.",
            "",
            table,
            "",
            "Clearly over-optimistic (realised minus expected, below zero): "
            + ("; ".join(over) if over else "none") + ".",
        ]
    backs = take_back_reading(directory, sweeps)
    heavy = heavy_tailed_reading(directory)
    if backs or heavy:
        parts += ["", "### Take-backs", *(["", backs] if backs else []),
                  *(["", heavy] if heavy else [])]  # fmt: skip
    hindsight = hindsight_table(sweeps)
    if hindsight:
        parts += [
            "",
            "### The hindsight reference",
            "",
            "Per campaign, the cheapest plan found knowing every outcome (`executive "
            "hindsight`, executive/lab/hindsight.py): who makes each arbitrated decision, "
            "searched by coordinate descent from the cheapest of the policies' own runs, each "
            "candidate replayed for real on the seed. It is reachable, so a policy's regret to "
            "it (its cost minus hindsight, paired by campaign) is what a better policy could "
            "win; the loose bound stays beneath it as the floor.",
            "",
            hindsight,
            "",
            hindsight_reading(sweeps),
        ]
    return "\n".join(parts)
