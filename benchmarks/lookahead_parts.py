"""Where a `lookahead` decision's time goes: the bench's lookahead mission
(`executive bench`'s, three missions scheduled after it) run once under
cProfile, profiling only the decision path (building each situation with
its outlook, then deciding), and each part's share of it printed.

    python benchmarks/lookahead_parts.py [--seed 1] [--json]

The profiler slows every Python call alike, so the shares, not the
seconds, are the figures to read, with the calls: every call a decision
makes against the prices it works out, the work's overhead against the work
(issue 24's speed target is on the unprofiled path, `executive bench`'s
`decision_lookahead_us_median`). A part's share is its cumulative time:
the parts nest (the rollout's walk is inside its plans), so the shares do
not add up to one. Figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from executive.lab import bench

MISSION = str(Path(__file__).resolve().parents[1] / "missions" / "square.yaml")
# (what, module path's ending, function): the decision path's parts
PARTS = (
    ("building the situation (outlook included)", "trees/runtime.py", "situation"),
    ("  the outlook", "trees/outlook_builder.py", "outlook"),
    ("deciding", "arbitration/lookahead/decision.py", "decide_lookahead"),
    ("  the fitted model", "arbitration/lookahead/model.py", "fitted_model"),
    ("  the fatigue fit", "arbitration/lookahead/fatigue.py", "fit_fatigue"),
    ("  the value ahead", "arbitration/lookahead/decision.py", "_value_ahead"),
    ("    laying the missions out", "arbitration/lookahead/rollout.py", "__init__"),
    ("    the rollout's plans", "arbitration/lookahead/rollout.py", "plans"),
    ("    the information value", "arbitration/lookahead/information.py", "information_parts"),
    ("    finding out (the plan at each node)", "arbitration/lookahead/information.py",
     "found_out"),
    ("      a walk", "arbitration/lookahead/rollout.py", "_walk"),
    ("      a repricing", "arbitration/lookahead/rollout.py", "_repriced"),
    ("      the hot loop (_chain)", "arbitration/lookahead/rollout.py", "_chain"),
)


class _ProfiledPolicy(bench._TimedPolicy):
    """The bench's timed policy, with the profiler on for each situation
    built and each decision made, and off between them."""

    profiler = cProfile.Profile()

    def decide(self, situation: Any) -> Any:
        self.profiler.enable()
        try:
            return super().decide(situation)
        finally:
            self.profiler.disable()

    def time_situations(self, runtime: Any) -> None:
        build = runtime.situation
        profiler = self.profiler

        def profiled(*args: Any, **kwargs: Any) -> Any:
            profiler.enable()
            try:
                return build(*args, **kwargs)
            finally:
                profiler.disable()

        runtime.situation = profiled


def shares(seed: int) -> dict[str, Any]:
    bench._lookahead_paths(MISSION, seed)  # warm-up: imports and first-use caches
    real = bench._TimedPolicy
    bench._TimedPolicy = _ProfiledPolicy  # type: ignore[misc]
    try:
        start = time.perf_counter()
        decisions = len(bench._lookahead_paths(MISSION, seed))
        wall = time.perf_counter() - start
    finally:
        bench._TimedPolicy = real  # type: ignore[misc]
    stats = pstats.Stats(_ProfiledPolicy.profiler).stats  # type: ignore[attr-defined]
    total = sum(tt for _, _, tt, _, _ in stats.values())  # every profiled second, once
    cumulative: dict[str, float] = {}
    calls: dict[str, float] = {}
    for what, ending, function in PARTS:
        rows = [(ct, nc) for (file, _, name), (_, nc, _, ct, _) in stats.items()
                if file.endswith(ending) and name == function]  # fmt: skip
        cumulative[what] = sum(ct for ct, _ in rows)
        calls[what] = sum(nc for _, nc in rows) / decisions
    # The work itself against its overhead: every Python-level call a decision
    # makes (C builtins included), and the prices the rollout's walks and
    # repricings work out among them (_price's calls: a walk reads back a
    # price already made for the same trial number and last performer).
    every_call = sum(nc for _, nc, _, _, _ in stats.values()) / decisions
    rollout = "arbitration/lookahead/rollout.py"
    priced = sum(nc for (file, _, name), (_, nc, _, _, _) in stats.items()
                 if file.endswith(rollout) and name == "_price")  # fmt: skip
    return {"decisions": decisions, "profiled_seconds": total, "mission_wall_seconds": wall,
            "shares": {what: ct / total for what, ct in cumulative.items()},
            "calls_per_decision": calls, "every_call_per_decision": every_call,
            "prices_per_decision": priced / decisions}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    figures = shares(args.seed)
    if args.json:  # the parts by name, without the text's indentation
        print(json.dumps({**figures, **{key: {what.strip(): value for what, value
                                              in figures[key].items()}
                                        for key in ("shares", "calls_per_decision")}}))  # fmt: skip
        return
    print(f"{figures['decisions']} decisions, {figures['profiled_seconds'] * 1e3:.1f} ms "
          "profiled (the profiler's own time included): each part's share and its calls "
          "a decision")  # fmt: skip
    for what, share in figures["shares"].items():
        print(f"  {what:44s} {100 * share:5.1f}%  {figures['calls_per_decision'][what]:7.1f}")
    print(f"a decision makes {figures['every_call_per_decision']:.0f} calls (builtins "
          f"included) and works out {figures['prices_per_decision']:.0f} prices "
          "(the rollout's and the repricings' _price)")  # fmt: skip


if __name__ == "__main__":
    main()
