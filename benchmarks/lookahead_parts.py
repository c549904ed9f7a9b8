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

Then the same run again without the profiler, a few parts timed by
wrappers (their own cost, measured on an empty call, taken off): each
part's median microseconds a decision, beside the bench's target. What
the decision path cannot go below without doing less: the hot loop's
steps (a few hundred, each a handful of Python operations) and building
the paper's situation, which `principled` needs too.
"""

from __future__ import annotations

import argparse
import cProfile
import importlib
import json
import pstats
import statistics
import sys
import time
from collections.abc import Callable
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


# (what, module, object in it or None, attribute): the parts timed without
# the profiler, each patched where it is called from
TIMED = (
    ("building the situation (outlook included)", "trees.runtime", "Runtime", "situation"),
    ("  the outlook", "trees.runtime", "Runtime", "outlook"),
    ("deciding", "arbitration.policies", None, "decide_lookahead"),
    ("  the value ahead", "arbitration.lookahead.decision", None, "_value_ahead"),
    ("    the hot loop (_chain)", "arbitration.lookahead.rollout", "Rollout", "_chain"),
)
TARGET_US = 100.0  # issue 24's decision_lookahead_us_median


class _Part:
    """One part's time and calls since the last decision, and its wrapper."""

    def __init__(self) -> None:
        self.spent, self.calls = 0.0, 0

    def wrap(self, function: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            self.calls += 1
            start = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                self.spent += time.perf_counter() - start

        return timed


def _nested(names: list[str], i: int) -> list[str]:
    """The parts indented under names[i], up to the next one at its depth."""
    depth = len(names[i]) - len(names[i].lstrip())
    inner = []
    for name in names[i + 1:]:
        if len(name) - len(name.lstrip()) <= depth:
            break
        inner.append(name)
    return inner


def _overhead() -> float:
    """A wrapper's own cost a call (s): the least of five timings of an
    empty call wrapped as the parts are."""
    wrapped, best = _Part().wrap(lambda: None), float("inf")
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(10_000):
            wrapped()
        best = min(best, (time.perf_counter() - start) / 10_000)
    return best


def unprofiled(seed: int) -> dict[str, Any]:
    """Each part's median microseconds a decision with the profiler off
    (its wrappers' own cost taken off), after a warm-up run: the parts'
    time since the decision before, read as each decision ends (its
    situation is built just before it)."""
    parts = {what: _Part() for what, *_ in TIMED}
    saved = []
    for what, module_name, owner_name, attribute in TIMED:
        module = importlib.import_module(module_name)
        owner = module if owner_name is None else getattr(module, owner_name)
        saved.append((owner, attribute, getattr(owner, attribute)))
        setattr(owner, attribute, parts[what].wrap(getattr(owner, attribute)))
    overhead = _overhead()
    per: dict[str, list[float]] = {what: [] for what in parts}
    calls: dict[str, list[int]] = {what: [] for what in parts}
    real_decide = bench._TimedPolicy.decide
    reading = [False]

    names = list(parts)
    # the parts each part's time holds (its own and those indented under it):
    # their wrappers' cost is in it too, and taken off
    within = {what: [what, *_nested(names, i)] for i, what in enumerate(names)}
    paths: list[float] = []

    def decide(self: Any, situation: Any) -> Any:
        decision = real_decide(self, situation)
        if reading[0]:
            paths.append(self.paths[-1] - sum(p.calls for p in parts.values()) * overhead)
        for what, part in parts.items():
            if reading[0]:
                wrapped = sum(parts[inner].calls for inner in within[what])
                per[what].append(max(0.0, part.spent - wrapped * overhead))
                calls[what].append(part.calls)
        for part in parts.values():
            part.spent, part.calls = 0.0, 0
        return decision

    try:
        bench._TimedPolicy.decide = decide  # type: ignore[method-assign]
        bench._lookahead_paths(MISSION, seed)  # warm-up, as the profiled run's
        reading[0] = True
        for part in parts.values():  # the warm-up's pass over its store's tasks
            part.spent, part.calls = 0.0, 0
        bench._lookahead_paths(MISSION, seed)
    finally:
        bench._TimedPolicy.decide = real_decide  # type: ignore[method-assign]
        for owner, attribute, original in reversed(saved):
            setattr(owner, attribute, original)
    return {"decisions": len(paths), "wrapper_us": overhead * 1e6,
            "path_us_median": statistics.median(paths) * 1e6,
            "median_us": {what: statistics.median(v) * 1e6 for what, v in per.items()},
            "calls_median": {what: statistics.median(v) for what, v in calls.items()}}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    figures, plain = shares(args.seed), unprofiled(args.seed)
    if args.json:  # the parts by name, without the text's indentation
        def named(table: dict[str, Any]) -> dict[str, Any]:
            return {what.strip(): value for what, value in table.items()}

        profiled = {key: named(figures[key]) for key in ("shares", "calls_per_decision")}
        timed = {key: named(plain[key]) for key in ("median_us", "calls_median")}
        print(json.dumps({**figures, **profiled, "unprofiled": {**plain, **timed}}))
        return
    print(f"{figures['decisions']} decisions, {figures['profiled_seconds'] * 1e3:.1f} ms "
          "profiled (the profiler's own time included): each part's share and its calls "
          "a decision")  # fmt: skip
    for what, share in figures["shares"].items():
        print(f"  {what:44s} {100 * share:5.1f}%  {figures['calls_per_decision'][what]:7.1f}")
    print(f"a decision makes {figures['every_call_per_decision']:.0f} calls (builtins "
          f"included) and works out {figures['prices_per_decision']:.0f} prices "
          "(the rollout's and the repricings' _price)")  # fmt: skip

    print(f"\nwithout the profiler, {plain['decisions']} decisions: the whole path's median "
          f"{plain['path_us_median']:.0f} us (target {TARGET_US:.0f}); each part's median us "
          f"and calls a decision (a wrapper's {plain['wrapper_us']:.2f} us a call taken off)")
    for what, us in plain["median_us"].items():
        print(f"  {what:44s} {us:7.1f} us  {plain['calls_median'][what]:5.0f}")


if __name__ == "__main__":
    main()
