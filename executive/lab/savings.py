"""Expected against realised savings: does `lookahead` keep its promises?

Each `lookahead` decision logs the seconds it expected its choice to save
over the myopic choice on its own model (`expected_saving` in its
`lookahead` object, 0 where the two agree), and the sweep sums them per run
(`executive/lab/sweep.py`, `ExpectedSavings`). What it saved in fact is
the paired cost difference to the myopic rule on the same model,
`lookahead:no-practice+no-information`, on the same seeds and campaign.
Per campaign (the unit of the sweep's intervals: missions of one campaign
share an operator who learns), both are summed over its missions; the
report gives their means with BCa intervals, and the realised minus the
expected saving paired by campaign: below zero, the policy promised more
than it delivered (over-optimism, as a number).
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any

import numpy as np

from arbitration.cost import Prices
from executive.lab.report import LOOKAHEAD, campaign_interval, priced
from executive.lab.sweep import EXPECTED_SAVING, SweepSpec

MYOPIC = "lookahead:no-practice+no-information"  # the myopic rule on the lookahead's model


def _interval(values: list[float], seed: int) -> dict[str, Any]:
    i = campaign_interval(np.array(values), seed)
    return {"mean": i.mean, "low": i.low, "high": i.high, "method": i.method}


def expected_against_realised(spec: SweepSpec, rows: list[dict], prices: Prices) -> list[dict]:
    """Per operator of `spec` with both policies' whole campaigns: the
    campaigns compared, the expected saving per campaign, the realised one
    (myopic minus lookahead cost, summed over the campaign's missions) and
    realised minus expected, each with its interval. An operator whose
    lookahead runs carry no `expected_saving` (a sweep from before the term)
    gets `expected` None; one without the myopic policy, no entry."""
    cost: dict[tuple[str, str], dict[int, dict[int, float]]] = defaultdict(
        lambda: defaultdict(dict)
    )
    promised: dict[str, dict[int, dict[int, float | None]]] = defaultdict(lambda: defaultdict(dict))
    for r in rows:
        key = (r["policy"], r["operator"])
        if r["policy"] not in (LOOKAHEAD, MYOPIC):
            continue
        cost[key][int(r["campaign"])][int(r["mission"])] = priced(r, prices)
        if r["policy"] == LOOKAHEAD:
            saving = r.get(EXPECTED_SAVING)
            promised[r["operator"]][int(r["campaign"])][int(r["mission"])] = (
                None if saving is None else float(saving)
            )
    out = []
    for operator in spec.operators:
        mine, myopic = cost.get((LOOKAHEAD, operator), {}), cost.get((MYOPIC, operator), {})
        campaigns = sorted(
            c for c in mine.keys() & myopic.keys()
            if len(mine[c]) == len(myopic[c]) == spec.campaign
        )  # fmt: skip
        if not campaigns:
            continue
        realised = [math.fsum(myopic[c][m] - mine[c][m] for m in sorted(mine[c]))
                    for c in campaigns]  # fmt: skip
        said = [[promised[operator][c][m] for m in sorted(mine[c])] for c in campaigns]
        recorded = all(s is not None for ss in said for s in ss)
        expected = [math.fsum(s for s in ss if s is not None) for ss in said]
        out.append({
            "operator": operator,
            "campaigns": len(campaigns),
            "missions": spec.campaign,
            "realised": _interval(realised, spec.seed),
            "expected": _interval(expected, spec.seed) if recorded else None,
            "realised_minus_expected": (
                _interval([r - e for r, e in zip(realised, expected, strict=True)], spec.seed)
                if recorded else None
            ),
        })  # fmt: skip
    return out
