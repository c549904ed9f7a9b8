"""The hindsight reference: per seed, the best plan found knowing every outcome.

The world draws every attempt from its own substream, keyed by the
performer, the task and how many attempts that performer made at it
(world/README.md, "Determinism"), so a seed fixes what each performer's
attempt at each task would bring. A *plan* says who makes each attempt the
arbitration decides: a performer for each (mission of the campaign, node
id, occurrence of that node's policy decision in the mission). Replaying a
plan runs the campaign for real (no model decides anything), with a
`PlanFollower` at every arbitrated task; a decision the plan did not see (a
flip earlier changes what comes after) falls back to `principled`'s choice,
and the replay records every choice it made, so its plan is exactly what
was followed. The same plan replayed gives the same cost, bit for bit.

The search (`search`) is deterministic descent: it starts from the plan
of the cheapest of the sweep's own runs on the seed (among the policies
whose rules a plan can follow: the operator watches, and control is taken
back only at a deadline a decision set, which the plan keeps), tries
a block move for each skill and performer (every decision of the skill to
that performer), then flips one decision at a time, in the order they
were made, keeping a move when the replayed cost falls, until a whole pass
of flips finds none or the budget of replays is spent. Missions before the
first one a move changes are not replayed: the model store before each
mission is kept.

The hindsight cost is reachable (a plan a team could have followed, had
it known), so each policy's gap to it is regret that can close; the loose
bound (executive/lab/bound.py) stays the floor beneath both. It is a local
optimum, not the optimum: a policy can, rarely, beat it (the report says
where).

    executive hindsight SWEEP_DIR [--campaigns N] [--budget R]

writes `SWEEP_DIR/hindsight.jsonl` (a row per campaign and operator) and
`SWEEP_DIR/hindsight.json` (per operator: the mean hindsight cost, the
bound, each policy's regret to hindsight with its paired BCa interval).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from arbitration.cost import Decision, DecisionKind
from arbitration.performer import Performer
from arbitration.policies import Policy, Situation
from executive.errors import EXIT_OK, BadInput
from executive.lab import report, sweep
from trees.events import DecisionEvent, Event
from trees.runtime import Runtime

if TYPE_CHECKING:
    from arbitration.store import ModelStore
    from trees.plan import Plan

ROWS_FILE, SUMMARY_FILE = "hindsight.jsonl", "hindsight.json"
FALLBACK = "principled"  # decides what a plan did not see, and names the replays' runs
DEFAULT_BUDGET = 150  # replays per campaign
EPSILON = 1e-9  # a flip must lower the cost by more than this
SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR

Key = tuple[int, str, int]  # (mission of the campaign, node id, occurrence in the mission)
Assignment = dict[Key, Performer]


# -- following a plan ----------------------------------------------------------


class PlanFollower(Policy):
    """The policy of one arbitrated task in a replay: its n-th decision in
    mission `mission` goes to `plan[(mission, node, n)]`, or to the
    fallback's choice where the plan has none. A decision of the plan that
    hands the task to the operator keeps the take-back deadline the plan
    has for it (`deadlines`: a policy's own, `Decision.take_back_after`,
    as the policy's run set it), so a plan replays a policy that takes
    back. Its estimates are the fallback's (so the log line has every key a
    policy's has); each choice goes into the log as a policy's does
    (`ChoiceRecorder` reads it)."""

    def __init__(
        self, node: str, mission: int, plan: Mapping[Key, Performer], fallback: Policy,
        deadlines: Mapping[Key, float] | None = None,
    ):  # fmt: skip
        self.name = "hindsight"
        self.node, self.mission = node, mission
        self.plan, self.fallback = plan, fallback
        self.deadlines = deadlines or {}
        self.occurrence = 0

    def decide(self, situation: Situation) -> Decision:
        key = (self.mission, self.node, self.occurrence)
        self.occurrence += 1
        informed = self.fallback.decide(situation)
        planned = self.plan.get(key)
        if planned is None:
            return replace(informed, policy=self.name,
                           reason="hindsight: not in the plan, the fallback's")  # fmt: skip
        deadline = self.deadlines.get(key) if planned is OPERATOR else None
        return replace(informed, policy=self.name, choice=planned, reason="hindsight",
                       take_back_after=deadline)  # fmt: skip


def follow(runtime: Runtime, plan: Plan, make: Callable[[str], Policy]) -> None:
    """Give each arbitrated task of the run without a policy of its own its
    PlanFollower, `make(node id)` (Runtime.node_policies)."""
    runtime.node_policies.update(
        {t.id: make(t.id) for t in plan.tasks() if t.mode is None and t.policy is None}
    )


class ChoiceRecorder:
    """An observer keeping each policy decision's choice by its plan key,
    and the take-back deadline of those that set one."""

    def __init__(self, mission: int):
        self.mission = mission
        self.made: list[tuple[Key, Performer]] = []
        self.deadlines: dict[Key, float] = {}
        self._seen: dict[str, int] = {}

    def callback(self, event: Event) -> None:
        if isinstance(event, DecisionEvent) and event.decision.kind is DecisionKind.POLICY:
            node = event.task.node
            n = self._seen.get(node, 0)
            self._seen[node] = n + 1
            key = (self.mission, node, n)
            self.made.append((key, event.decision.choice))
            deadline = event.decision.take_back_after
            if deadline is not None and event.decision.choice is OPERATOR:
                self.deadlines[key] = deadline

    def flush(self) -> None:
        pass


# -- replaying a campaign ------------------------------------------------------


@dataclass(frozen=True)
class Campaign:
    """What a replay needs: the mission file, the seeds of the campaign's
    missions in order, and the operator."""

    mission: str
    seeds: tuple[int, ...]
    operator: str


@dataclass
class Replay:
    """A campaign run under a plan: each mission's cost and status, the plan
    it followed (every choice made, in order), and the model store as it
    was before each mission (so a flip in mission m replays from there)."""

    costs: list[float]
    statuses: list[str]
    made: list[tuple[Key, Performer]]
    stores: list[ModelStore] = field(repr=False)
    deadlines: dict[Key, float] = field(default_factory=dict)  # the operator's take-backs

    @property
    def cost(self) -> float:
        """The mean cost per mission (a sweep's table is per mission)."""
        return math.fsum(self.costs) / len(self.costs)

    @property
    def plan(self) -> Assignment:
        return dict(self.made)

    def close(self) -> None:
        for store in self.stores:
            store.close()
        self.stores = []


def _run_mission(
    campaign: Campaign, m: int, store: ModelStore, policy: str,
    plan: Mapping[Key, Performer] | None, deadlines: Mapping[Key, float],
) -> tuple[float, str, ChoiceRecorder]:  # fmt: skip
    """Mission m of the campaign on `store` (which it changes): under
    `policy` itself when `plan` is None, else following `plan` (with its
    take-back `deadlines`)."""
    from executive.run import MissionSession, RunCrashed, RunSpec

    spec = RunSpec(
        campaign.mission,
        seed=campaign.seeds[m],
        operator=campaign.operator,
        policy=policy if plan is None else FALLBACK,
        missions_ahead=len(campaign.seeds) - 1 - m,
    )
    recorder = ChoiceRecorder(m)
    with MissionSession.prepare(spec, store=store, observers=[recorder]) as session:
        if plan is not None:
            fallback = session.runtime.policy
            follow(session.runtime, session.plan,
                   lambda node: PlanFollower(node, m, plan, fallback, deadlines))  # fmt: skip
        try:
            result = session.run()
        except RunCrashed as exc:
            raise RunCrashed(
                f"hindsight replay of mission {m} ({campaign.operator}, seed "
                f"{campaign.seeds[m]}): {exc}", exc.cause, exc.bad_input
            ) from None
    if result.status == "INTERRUPTED":
        raise KeyboardInterrupt
    cost = result.summary.cost()
    assert cost is not None, "a finished run has its cost"
    return cost, result.status, recorder


def replay(
    campaign: Campaign,
    plan: Mapping[Key, Performer] | None,
    *,
    deadlines: Mapping[Key, float] | None = None,
    policy: str = FALLBACK,
    start: Replay | None = None,
    from_mission: int = 0,
) -> Replay:
    """The campaign under `plan` with its take-back `deadlines` (under
    `policy` itself when `plan` is None), from `from_mission` on, the
    missions before it and their stores taken from `start` (whose plan is
    the same there)."""
    from executive.run import open_store
    from trees.plan import load_plan

    if start is None:
        from_mission = 0
        store = open_store(None, load_plan(campaign.mission))
        costs: list[float] = []
        statuses: list[str] = []
        made: list[tuple[Key, Performer]] = []
        stores: list[ModelStore] = []
        kept: dict[Key, float] = {}
    else:
        store = start.stores[from_mission].copy_in_memory()
        costs, statuses = start.costs[:from_mission], start.statuses[:from_mission]
        made = [(k, p) for k, p in start.made if k[0] < from_mission]
        kept = {k: d for k, d in start.deadlines.items() if k[0] < from_mission}
        stores = [s.copy_in_memory() for s in start.stores[:from_mission]]
    try:
        for m in range(from_mission, len(campaign.seeds)):
            stores.append(store.copy_in_memory())
            cost, status, recorder = _run_mission(campaign, m, store, policy, plan,
                                                  deadlines or {})  # fmt: skip
            costs.append(cost)
            statuses.append(status)
            made += recorder.made
            kept.update(recorder.deadlines)
    finally:
        store.close()
    return Replay(costs, statuses, made, stores, kept)


# -- the search ----------------------------------------------------------------


@dataclass
class Found:
    """The search's outcome for one campaign."""

    best: Replay
    start_cost: float  # the starting plan's replayed cost
    replays: int
    flips: int  # single flips kept
    blocks: int  # block moves kept (every decision of a skill to one performer)
    passes: int
    exhausted: bool  # stopped by the budget, not by a pass without a flip


def flippable(plan: Plan, key: Key, choice: Performer) -> bool:
    """May the search give this decision to the other performer? Not to the
    system a task it cannot do."""
    from world import ACTIONS

    if choice is SYSTEM:
        return True
    task = next((t for t in plan.tasks() if t.id == key[1]), None)
    spec = ACTIONS.get(task.skill) if task is not None else None
    return spec is None or spec.autonomous


def search(
    campaign: Campaign, start: Mapping[Key, Performer], budget: int,
    deadlines: Mapping[Key, float] | None = None,
) -> Found:  # fmt: skip
    """Descent from `start` (module docstring), at most `budget` replays
    (the start's own included): first a block move for each skill and
    performer (every decision of the skill to that performer), then flips
    of one decision at a time, each kept where the replayed cost falls.
    A decision a move changes loses its take-back deadline (`deadlines`,
    the start's); the others keep theirs."""
    from trees.plan import load_plan

    plan_of_mission = load_plan(campaign.mission)
    skill_of = {t.id: t.skill for t in plan_of_mission.tasks()}
    best = replay(campaign, start, deadlines=deadlines)
    start_cost, replays, flips, blocks, passes = best.cost, 1, 0, 0, 0

    def better(changes: dict[Key, Performer]) -> bool:
        nonlocal best, replays
        kept = {k: d for k, d in best.deadlines.items() if k not in changes}
        candidate = replay(campaign, {**best.plan, **changes}, deadlines=kept, start=best,
                           from_mission=min(k[0] for k in changes))  # fmt: skip
        replays += 1
        if candidate.cost < best.cost - EPSILON:
            best.close()
            best = candidate
            return True
        candidate.close()
        return False

    for skill in sorted({skill_of[k[1]] for k, _ in best.made}):
        for performer in (OPERATOR, SYSTEM):
            changes = {k: performer for k, p in best.made if skill_of[k[1]] == skill
                       and p is not performer and flippable(plan_of_mission, k, p)}  # fmt: skip
            if changes and replays < budget and better(changes):
                blocks += 1
    improved = True
    while improved and replays < budget:
        improved, tried = False, set()
        passes += 1
        while replays < budget:
            todo = [(k, p) for k, p in best.made
                    if k not in tried and flippable(plan_of_mission, k, p)]  # fmt: skip
            if not todo:
                break
            key, choice = todo[0]
            tried.add(key)
            if better({key: OPERATOR if choice is SYSTEM else SYSTEM}):
                improved, flips = True, flips + 1
    return Found(best, start_cost, replays, flips, blocks, passes, exhausted=replays >= budget)


# -- over a sweep's folder -----------------------------------------------------


def eligible(plan: Plan, policy: str) -> bool:
    """Can a plan follow `policy`'s runs? Its rules must be a plan's: the
    operator watches (takeovers as in a replay) and no take-back but the
    deadlines of its own decisions (`Decision.take_back_after`, which a plan
    keeps); a c*N rule (`full`) also cuts trials a takeover began, which a
    plan does not decide."""
    from executive.run import policy_for

    made = policy_for(plan, policy)
    return made.operator_watches and math.isinf(made.take_back)


Job = tuple[str, str, int, str, tuple[int, ...], dict[str, float], float, int]


def campaign_unit(job: Job) -> dict:
    """One (campaign, operator) of a sweep: the row of hindsight.jsonl (per
    seed: the hindsight cost and plan, the loose bound, each policy's cost
    and regret to hindsight, how the search went). Module level, so the
    engines can ship it."""
    mission, _folder, c, operator, seeds, by_policy, bound, budget = job
    from trees.plan import load_plan

    plan = load_plan(mission)
    campaign = Campaign(mission, seeds, operator)
    start_cost, start_policy = min((cost, p) for p, cost in by_policy.items()
                                   if eligible(plan, p))  # fmt: skip (jobs checked there is one)
    own = replay(campaign, None, policy=start_policy)
    try:
        found = search(campaign, own.plan, budget, own.deadlines)
    finally:
        own.close()
    best = found.best
    row = {
        "campaign": c,
        "operator": operator,
        "seeds": list(seeds),
        "hindsight": best.cost,
        "hindsight_costs": best.costs,
        "hindsight_statuses": best.statuses,
        "bound": bound,  # the loose bound's cost, a mission's mean (executive/lab/bound.py)
        "policy_costs": by_policy,  # each policy's mean cost a mission, from the sweep
        "regret": {p: cost - best.cost for p, cost in by_policy.items()},
        "start_policy": start_policy,
        "start_cost_in_sweep": start_cost,
        "start_cost_now": own.cost,  # the same run today (differs if the code has changed)
        "start_cost_replayed": found.start_cost,  # its plan, followed
        "replays": found.replays,
        "flips": found.flips,
        "block_moves": found.blocks,
        "passes": found.passes,
        "exhausted": found.exhausted,
        "decisions": len(best.made),
        # (mission, node, occurrence, performer, take-back deadline or null)
        "plan": [[m, node, n, p.value, best.deadlines.get((m, node, n))]
                 for (m, node, n), p in best.made],
    }
    best.close()
    return row


def _sweep_inputs(folder: str, mission: str | None) -> tuple[Any, str, list[dict]]:
    """The sweep's spec, the mission file to replay (its own, or `mission`
    if given; the same content either way) and its rows."""
    spec = report.sweep_folder_spec(folder)
    spec_path = os.path.join(folder, sweep.SPEC_FILE)
    saved = sweep._read_spec(spec_path)
    chosen = mission or spec.mission
    if not os.path.isfile(chosen):
        raise BadInput(f"{spec_path}: the swept mission {spec.mission} is not here: "
                       "give it with --mission MISSION")
    digest = saved.get("mission_sha256")
    if digest is not None and sweep._sha256(chosen) != digest:
        raise BadInput(f"{chosen}: not the mission the sweep ran (its sha256 differs from "
                       f"{spec_path}'s mission_sha256)")
    try:
        rows = report.load(spec, folder)
    except sweep.DamagedRows as exc:
        raise BadInput(str(exc)) from None
    if not rows:
        raise BadInput(f"{folder}: the sweep holds no runs yet")
    return spec, chosen, rows


def jobs(
    folder: str, spec: Any, mission: str, rows: list[dict], campaigns: int | None,
    operators: Sequence[str] | None, budget: int,
) -> list[Job]:  # fmt: skip
    """A job per (campaign, operator) of the first `campaigns` whole
    campaigns: the seeds and each policy's mean cost there."""
    from trees.plan import load_plan

    prices = report.mission_prices(mission)
    plan = load_plan(mission)
    if not any(eligible(plan, p) for p in spec.policies):
        raise BadInput(f"{folder}: no policy of the sweep has rules a plan can follow (one "
                       "whose operator watches and that never takes back): nothing to start from")
    chosen = tuple(operators or spec.operators)
    unknown = [o for o in chosen if o not in spec.operators]
    if unknown:
        raise BadInput(f"--operators: {', '.join(unknown)} not in the sweep "
                       f"(its operators: {', '.join(spec.operators)})")
    cells: dict[tuple[int, str], dict[str, list[dict]]] = {}
    for r in rows:
        cells.setdefault((r["campaign"], r["operator"]), {}).setdefault(r["policy"], []).append(r)
    whole = sorted({c for (c, o), by in cells.items()
                    if all(len(by.get(p, [])) == spec.campaign for p in spec.policies)})
    if campaigns is not None:
        if campaigns > len(whole):
            raise BadInput(f"--campaigns {campaigns}: the sweep holds {len(whole)} whole "
                           "campaigns")
        whole = whole[:campaigns]
    out = []
    for c in whole:
        for operator in chosen:
            by = cells.get((c, operator))
            if by is None:
                continue
            first = sorted(by[spec.policies[0]], key=lambda r: r["mission"])
            seeds = tuple(int(r["seed"]) for r in first)
            means = {p: math.fsum(report.priced(r, prices) for r in by[p]) / len(by[p])
                     for p in spec.policies}  # fmt: skip
            bound = math.fsum(report.cost_bound(r, prices) for r in first) / len(first)
            out.append((mission, folder, c, operator, seeds, means, bound, budget))
    return out


def summarize(spec: Any, rows: list[dict], sweep_rows: list[dict], prices: Any) -> dict:
    """hindsight.json: per operator, the mean hindsight cost and the loose
    bound with their intervals, how tight the pair is, and each policy's
    regret (its cost minus hindsight, paired by campaign, BCa)."""
    import numpy as np

    by_cell: dict[tuple[int, str], dict[str, list[dict]]] = {}
    for r in sweep_rows:
        by_cell.setdefault((r["campaign"], r["operator"]), {}).setdefault(r["policy"], []).append(r)

    def mean(values: list[float]) -> float:
        return math.fsum(values) / len(values)

    def interval(values: list[float]) -> dict:
        i = report.campaign_interval(np.array(values), spec.seed)
        return {"mean": i.mean, "low": i.low, "high": i.high, "method": i.method}

    operators = []
    for operator in spec.operators:
        mine = sorted((r for r in rows if r["operator"] == operator), key=lambda r: r["campaign"])
        if not mine:
            continue
        hindsight = [r["hindsight"] for r in mine]
        bounds = [
            mean([report.cost_bound(s, prices) for s in by_cell[(r["campaign"], operator)][
                spec.policies[0]]]) for r in mine
        ]  # fmt: skip
        policies = []
        for policy in spec.policies:
            cells = [by_cell[(r["campaign"], operator)][policy] for r in mine]
            costs = [mean([report.priced(s, prices) for s in cell]) for cell in cells]
            regret = [c - h for c, h in zip(costs, hindsight, strict=True)]
            policies.append({
                "policy": policy,
                "mean_cost": mean(costs),
                "regret": interval(regret),
                "beats_hindsight": sum(x < -EPSILON for x in regret),
            })  # fmt: skip
        operators.append({
            "operator": operator,
            "campaigns": len(mine),
            "hindsight": interval(hindsight),
            "bound": interval(bounds),
            "hindsight_minus_bound": interval([h - b for h, b in zip(hindsight, bounds,
                                                                      strict=True)]),
            "bound_over_hindsight": mean(bounds) / mean(hindsight),
            "start_reproduced": sum(abs(r["start_cost_replayed"] - r["start_cost_now"]) < 1e-6
                                    for r in mine),
            "start_as_in_sweep": sum(abs(r["start_cost_now"] - r["start_cost_in_sweep"]) < 1e-6
                                     for r in mine),
            "exhausted": sum(r["exhausted"] for r in mine),
            "mean_replays": mean([r["replays"] for r in mine]),
            "mean_flips": mean([r["flips"] for r in mine]),
            "mean_block_moves": mean([r.get("block_moves", 0) for r in mine]),
            "mean_decisions": mean([r["decisions"] for r in mine]),
            "policies": policies,
        })  # fmt: skip
    return {
        "spec": spec.to_json(),
        "confidence": report.CONFIDENCE,
        "budget": max((r["replays"] for r in rows), default=0),
        "operators": operators,
    }


def run(
    folder: str, *, mission: str | None = None, campaigns: int | None = None,
    operators: Sequence[str] | None = None, budget: int = DEFAULT_BUDGET,
    workers: int | None = None, quiet: bool = True,
) -> dict:  # fmt: skip
    """Search every chosen campaign of the sweep in `folder`, write its
    rows and summary there, and return the summary."""
    from executive.lab.engines import LocalEngine
    from executive.outputs import check_output

    if budget < 1:
        raise BadInput(f"--budget must be at least 1 replay, got {budget}")
    if campaigns is not None and campaigns < 1:
        raise BadInput(f"--campaigns must be at least 1, got {campaigns}")
    spec, chosen, rows = _sweep_inputs(folder, mission)
    work = jobs(folder, spec, chosen, rows, campaigns, operators, budget)
    for name in (ROWS_FILE, SUMMARY_FILE):
        check_output(os.path.join(folder, name), f"hindsight's {name}", {})
    found: list[dict] = []
    with sweep.folder_lock(folder):
        engine = LocalEngine(workers)
        try:
            for row in engine.map_unordered(campaign_unit, iter(work)):
                found.append(row)
                if not quiet:
                    print(f"hindsight: {len(found)} of {len(work)} campaigns", file=sys.stderr)
        except BaseException:
            engine.abort()
            raise
        engine.close()
        found.sort(key=lambda r: (spec.operators.index(r["operator"]), r["campaign"]))
        with open(os.path.join(folder, ROWS_FILE), "w", encoding="utf-8") as f:
            f.write("".join(json.dumps(r) + "\n" for r in found))
        summary = summarize(spec, found, rows, report.mission_prices(chosen))
        with open(os.path.join(folder, SUMMARY_FILE), "w", encoding="utf-8") as f:
            json.dump(summary, f, indent=1)
            f.write("\n")
    return summary


def read_rows(folder: str) -> Iterator[dict]:
    with open(os.path.join(folder, ROWS_FILE), encoding="utf-8") as f:
        for line in f:
            yield json.loads(line)


# -- the `executive hindsight` command -------------------------------------------


def per_seed_text(rows: list[dict]) -> str:
    """Each campaign's figures for the screen: the bound, hindsight (and
    where the search began), each policy's regret to hindsight."""
    lines = []
    for r in rows:
        regrets = ", ".join(f"{p} {x:+.1f}" for p, x in r["regret"].items())
        lines.append(
            f"{r['operator'].rpartition(':')[2]} campaign {r['campaign']}: bound {r['bound']:.1f}, "
            f"hindsight {r['hindsight']:.1f} (from {r['start_policy']}'s "
            f"{r['start_cost_replayed']:.1f}, {r['block_moves']} block moves and {r['flips']} "
            f"flips kept of {r['replays']} replays); "
            f"regret {regrets}"
        )
    return "\n".join(lines)


def table_text(summary: dict) -> str:
    """The summary for the screen: per operator, hindsight and the bound,
    then each policy's regret to hindsight."""
    lines = [f"{'operator':14s} {'campaigns':>9s} {'bound':>8s} {'hindsight':>10s} "
             f"{'bound/hindsight':>15s}  regret to hindsight (policy: mean [95% CI])"]
    for o in summary["operators"]:
        regrets = "; ".join(
            f"{p['policy']} {p['regret']['mean']:+.1f} [{p['regret']['low']:+.1f}, "
            f"{p['regret']['high']:+.1f}]" for p in o["policies"]
        )
        lines.append(f"{o['operator'].rpartition(':')[2]:14s} {o['campaigns']:9d} "
                     f"{o['bound']['mean']:8.1f} {o['hindsight']['mean']:10.1f} "
                     f"{o['bound_over_hindsight']:15.2f}  {regrets}")
    # the regrets' intervals, noted as the sweep's are (report.interval_note)
    others = [(f"{o['operator'].rpartition(':')[2]} {p['policy']} regret", p["regret"]["method"])
              for o in summary["operators"] for p in o["policies"]
              if p["regret"]["method"] not in (None, "BCa")]  # fmt: skip
    lines += ["", f"Intervals: {100 * summary['confidence']:.0f}% BCa bootstrap "
              f"(scipy.stats.bootstrap, {report.N_RESAMPLES} resamples) over campaigns, paired "
              f"by campaign.{report.not_bca_note(others)}"]  # fmt: skip
    return "\n".join(lines)


def add_arguments(p: argparse.ArgumentParser) -> None:
    from executive import argtypes

    p.add_argument("folder", metavar="SWEEP_DIR", type=argtypes.path,
                   help="an `executive sweep` output folder")  # fmt: skip
    p.add_argument("--campaigns", type=int, default=None, metavar="N",
                   help="the first N whole campaigns (default: all)")  # fmt: skip
    p.add_argument("--operators", default=None, help="comma-separated (default: the sweep's)")
    p.add_argument("--budget", type=int, default=DEFAULT_BUDGET, metavar="R",
                   help=f"replays per campaign at most (default {DEFAULT_BUDGET})")  # fmt: skip
    p.add_argument("--mission", type=argtypes.path, default=None, metavar="MISSION",
                   help="the swept mission, where its recorded path is gone (the same content)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: cores)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def command(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be at least 1, got {args.workers}")
    operators = None
    if args.operators is not None:
        operators = [n.strip() for n in args.operators.split(",") if n.strip()]
        if not operators:
            raise BadInput("--operators needs at least one name")
    from executive.run import RunCrashed

    start = time.perf_counter()
    try:
        summary = run(args.folder, mission=args.mission, campaigns=args.campaigns,
                      operators=operators, budget=args.budget, workers=args.workers,
                      quiet=args.quiet)  # fmt: skip
    except RunCrashed as exc:
        return exc.exit_status("hindsight")
    print(per_seed_text(list(read_rows(args.folder))))
    print()
    print(table_text(summary))
    print(f"\nhindsight of {sum(o['campaigns'] for o in summary['operators'])} campaigns in "
          f"{time.perf_counter() - start:.0f} s; {args.folder}/{ROWS_FILE} and {SUMMARY_FILE}")
    return EXIT_OK
