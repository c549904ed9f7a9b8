"""EVALUATION.md's table of each policy's largest clear loss (issue 24):
for every policy of a horizon sweep, the largest mean cost a mission by
which another policy of the sweep is clearly cheaper on some operator
(the paired 95% interval of the difference below zero; a fixed policy
counts only where it fails no more missions than the policy it is set
against, as for the horizons table's rivals). Issue 24 asks `lookahead`
to have none at 1, 2 and 4 missions; the table shows which policy of the
sweep has none, and whose largest loss is smallest.

Every figure is computed from the sweep's rows (its `runs.jsonl`), each
interval as the summary makes its intervals (`report.campaign_interval`
over campaigns, the sweep's seed), so `lookahead`'s row agrees with the
horizons table.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from dataclasses import dataclass

import numpy as np

from arbitration.cost import Prices
from arbitration.policies import is_fixed
from executive.lab import report
from executive.lab.report import LOOKAHEAD, Key
from executive.lab.sweep import SweepSpec
from executive.words import counted


@dataclass(frozen=True)
class Worst:
    """A policy's largest clear loss in one sweep: the rival's mean cost a
    mission minus the policy's, its interval, the operator and the rival;
    `loss` None where no policy is clearly cheaper on any operator."""

    policy: str
    loss: float | None = None
    low: float | None = None
    high: float | None = None
    operator: str | None = None
    rival: str | None = None


def largest_losses(
    spec: SweepSpec, rows: list[dict], prices: Prices, operators: list[str] | None = None
) -> list[Worst]:
    """Each policy of `spec`'s largest clear loss over `operators` (None:
    all of the sweep's), in the sweep's order."""
    costs: dict[tuple[str, str], dict[Key, float]] = defaultdict(dict)
    failures: Counter[tuple[str, str]] = Counter()
    for r in rows:
        cell = (r["policy"], r["operator"])
        costs[cell][(int(r["campaign"]), int(r["mission"]))] = report.priced(r, prices)
        failures[cell] += r["status"] != report.SUCCESS
    out = []
    for policy in spec.policies:
        worst = Worst(policy)
        for operator in spec.operators if operators is None else operators:
            mine = costs.get((policy, operator))
            if not mine:
                continue
            leads: list[tuple[float, str, np.ndarray]] = []
            for rival in spec.policies:
                theirs = costs.get((rival, operator))
                if rival == policy or not theirs:
                    continue
                if is_fixed(rival) and failures[(rival, operator)] > failures[(policy, operator)]:
                    continue
                values = report.per_campaign(report.paired(theirs, mine))
                if len(values) and float(values.mean()) < 0:
                    leads.append((float(values.mean()), rival, values))
            # the largest lead first: the first clearly cheaper one is this operator's worst
            for mean, rival, values in sorted(leads, key=lambda lead: lead[0]):
                if worst.loss is not None and mean >= worst.loss:
                    break
                interval = report.campaign_interval(values, spec.seed)
                if interval.high < 0:
                    worst = Worst(policy, interval.mean, interval.low, interval.high, operator,
                                  rival)  # fmt: skip
                    break
        out.append(worst)
    return out


def _cell(worst: Worst) -> str:
    if worst.loss is None:
        return "none"
    assert worst.operator is not None
    return f"{worst.loss:+.1f} ({report.operator_name(worst.operator)}: `{worst.rival}`)"


def _interval(worst: Worst) -> str:
    assert worst.loss is not None and worst.low is not None and worst.high is not None
    return report.signed_interval(worst.loss, worst.low, worst.high)


# (missions per campaign, sweep seed, each policy's largest clear loss)
Found = list[tuple[int, int, list[Worst]]]


def table(found: Found) -> str:
    """A row per sweep, a column per policy (those of the first sweep)."""
    if not found:
        return ""
    policies = [w.policy for w in found[0][2]]
    heads = ["missions per campaign", "sweep seed"] + [f"`{p}`" for p in policies]
    lines = ["| " + " | ".join(heads) + " |", "|---:|---:|" + "---|" * len(policies)]
    for horizon, seed, worst in found:
        by_policy = {w.policy: w for w in worst}
        cells = [str(horizon), str(seed)] + [
            _cell(by_policy[p]) if p in by_policy else "-" for p in policies
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def reading(found: Found) -> str:
    """Sweep by sweep: the policies with no clear loss, or, where every one
    has one, whose largest loss is smallest; and `lookahead`'s where it is
    not that."""
    lines = []
    for horizon, seed, worst in found:
        where = f"**{counted(horizon, 'mission')} a campaign, sweep seed {seed}**"
        safe = [f"`{w.policy}`" for w in worst if w.loss is None]
        beaten = sorted((w for w in worst if w.loss is not None), key=lambda w: -(w.loss or 0.0))
        if safe:
            said = f"no policy is clearly cheaper than {', '.join(safe)} on any operator"
        else:
            least = beaten[0]
            said = (f"every policy has a clear loss on some operator; the smallest of these "
                    f"largest losses is `{least.policy}`'s, {_interval(least)} "
                    f"({report.operator_name(least.operator or '')}: `{least.rival}`)")  # fmt: skip
        mine = next((w for w in worst if w.policy == LOOKAHEAD), None)
        if mine is not None and mine.loss is not None and (safe or mine is not beaten[0]):
            said += (f"; `lookahead`'s is {_interval(mine)} "
                     f"({report.operator_name(mine.operator or '')}: `{mine.rival}`)")  # fmt: skip
        lines.append(f"- {where}: {said}.")
    return "\n".join(lines)
