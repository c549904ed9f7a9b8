"""EVALUATION.md's account of where `lookahead` loses (issue 24): for every
operator and horizon where a rival is clearly cheaper, what differs in the
runs themselves, read from the sweep's rows: how often each policy asks
the operator, how long the operator works, how often the crane stuck
under a brace of the system's (the world's ground truth, `crane_jams`),
and the rival's gap split by whether `lookahead`'s campaign had a stuck
crane at all. A watching operator frees a stuck crane by taking over, so
a policy that leaves braces to the system pays for every jam, and
`operator`, which leaves it none, for no jam: the split says how much of
a gap that is. Beside them, the rival's paired interval against `principled`
(from the sweep's summary): whether the paper's own rule loses to it too.
Every figure is computed here from a sweep's rows (its `runs.jsonl`).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import TYPE_CHECKING

from arbitration.cost import Prices
from executive.lab import report
from executive.lab.report import LOOKAHEAD

if TYPE_CHECKING:
    from executive.lab.horizons import Sweep


@dataclass(frozen=True)
class Split:
    """The rival's mean cost per mission minus `lookahead`'s over some
    campaigns (None where there are none), and how many."""

    gap: float | None
    campaigns: int


@dataclass(frozen=True)
class Loss:
    """One rival clearly cheaper than `lookahead` for one operator of one
    sweep, and per mission of each: requests, operator time, stuck cranes;
    the gap over campaigns in which `lookahead` met no stuck crane and
    over those in which it met one."""

    operator: str
    rival: str
    requests: tuple[float, float]  # lookahead's, the rival's
    operator_time: tuple[float, float]
    jams: tuple[float, float]
    without_jam: Split
    with_jam: Split
    # the rival's cost a mission minus `principled`'s, (mean, low, high) of
    # its paired interval in the sweep's summary; None for `principled`
    over_principled: tuple[float, float, float] | None = None


def _per_campaign(rows: list[dict], operator: str, policy: str, prices: Prices) -> dict[int, dict]:
    """Per campaign: the sums over its missions of cost, requests, operator
    time and stuck cranes, and its missions."""
    out: dict[int, dict] = defaultdict(lambda: defaultdict(float))
    for row in rows:
        if row["operator"] == operator and row["policy"] == policy:
            sums = out[int(row["campaign"])]
            sums["cost"] += report.priced(row, prices)
            for key in ("requests", "operator_time", "crane_jams"):
                sums[key] += float(row.get(key) or 0.0)
            sums["missions"] += 1
    return out


def _split(mine: dict[int, dict], theirs: dict[int, dict], jammed: bool) -> Split:
    gaps = [
        (theirs[c]["cost"] - m["cost"]) / m["missions"]
        for c, m in mine.items()
        if c in theirs and (m["crane_jams"] > 0) == jammed
    ]
    return Split(sum(gaps) / len(gaps) if gaps else None, len(gaps))


def _mean(campaigns: dict[int, dict], key: str) -> float:
    missions = sum(c["missions"] for c in campaigns.values())
    return sum(c[key] for c in campaigns.values()) / missions if missions else 0.0


def losses_of(rows: list[dict], beaten: list[tuple[str, str]], prices: Prices) -> list[Loss]:
    """A `Loss` for each (operator, rival) of `beaten`, from a sweep's rows."""
    out = []
    for operator, rival in beaten:
        mine = _per_campaign(rows, operator, LOOKAHEAD, prices)
        theirs = _per_campaign(rows, operator, rival, prices)
        if not mine or not theirs:
            continue
        requests, time, jams = (
            (_mean(mine, key), _mean(theirs, key))
            for key in ("requests", "operator_time", "crane_jams")
        )
        without, with_ = _split(mine, theirs, False), _split(mine, theirs, True)
        out.append(Loss(operator, rival, requests, time, jams, without, with_))
    return out


def over_principled(row: dict) -> tuple[float, float, float] | None:
    """A summary row's cost minus `principled`'s, with its interval."""
    if row["cost_vs_principled"] is None:
        return None
    return (row["cost_vs_principled"], row["cost_vs_principled_ci_low"],
            row["cost_vs_principled_ci_high"])  # fmt: skip


def _interval(values: tuple[float, float, float] | None) -> str:
    return "-" if values is None else report.signed_interval(*values)


def _gap(split: Split) -> str:
    return "-" if split.gap is None else f"{split.gap:+.1f} ({split.campaigns})"


Found = list[tuple["Sweep", Loss]]


def table(found: Found) -> str:
    """The table of the losses of `found` (each with its sweep)."""
    if not found:
        return ""
    heads = ["operator", "missions per campaign", "sweep seed", "rival",
             "requests a mission (`lookahead`, rival)",
             "operator time a mission, s (`lookahead`, rival)",
             "stuck cranes a mission (`lookahead`, rival)",
             "rival − `lookahead` a mission, campaigns with no stuck crane for `lookahead` "
             "(campaigns)",
             "the same, campaigns with one (campaigns)",
             "rival − `principled` a mission"]  # fmt: skip
    lines = ["| " + " | ".join(heads) + " |", "|---|---:|---:|---|" + "---:|" * (len(heads) - 4)]
    for sweep, loss in found:
        cells = [report.operator_name(loss.operator), str(sweep.horizon), str(sweep.seed),
                 f"`{loss.rival}`", "{:.1f}, {:.1f}".format(*loss.requests),
                 "{:.1f}, {:.1f}".format(*loss.operator_time), "{:.2f}, {:.2f}".format(*loss.jams),
                 _gap(loss.without_jam), _gap(loss.with_jam),
                 _interval(loss.over_principled)]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _where(sweep: Sweep, loss: Loss) -> str:
    missions = "mission" if sweep.horizon == 1 else "missions"
    return (f"{report.operator_name(loss.operator)} ({sweep.horizon} {missions}, seed "
            f"{sweep.seed}) `{loss.rival}`")


def reading(found: Found) -> str:
    """What the table says, rival by rival: where the rival asks the
    operator less, where `lookahead` met stuck cranes more often, and where
    `principled` loses to the rival too."""
    parts = []
    fewer = [(s, x) for s, x in found if x.requests[1] < x.requests[0]]
    jams = [(s, x) for s, x in found if x.jams[1] < x.jams[0]]
    ahead = [(s, x) for s, x in found if x.over_principled is not None
             and x.over_principled[2] < 0]  # fmt: skip
    if fewer:
        asks = [f"{_where(s, x)} {x.requests[1]:.1f} against {x.requests[0]:.1f}"
                for s, x in fewer]  # fmt: skip
        parts.append(
            f"In {len(fewer)} of the {len(found)} the rival asks the operator less often a "
            f"mission than `lookahead` ({'; '.join(asks)}): there `lookahead` pays for "
            "the operator's trials it asks for beyond the rival's."
        )
    if jams:
        split = [f"{_where(s, x)} {_gap(x.without_jam)} without against {_gap(x.with_jam)} with"
                 for s, x in jams]  # fmt: skip
        parts.append(
            f"In {len(jams)} the crane stuck more often a mission under `lookahead` than under "
            "the rival; the rival's gap per mission, over `lookahead`'s campaigns without a "
            "stuck crane and with one: "
            f"{'; '.join(split)}."
        )
    if ahead:
        leads = [f"{_where(s, x)} {_interval(x.over_principled)}" for s, x in ahead]
        parts.append(
            f"In {len(ahead)} of the {len(found)} the rival is clearly cheaper than "
            f"`principled` too ({'; '.join(leads)}): there the paper's own rule loses to "
            "it as well."
        )
    return " ".join(parts)
