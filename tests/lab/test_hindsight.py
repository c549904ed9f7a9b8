"""The hindsight reference: a plan replays to the same cost, a policy's own
choices followed reproduce its run, the search never ends above where it
began nor below the bound, a flip in a later mission replays from the
store kept before it, and the command's bad input is located."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from arbitration.performer import Performer
from executive.cli import main
from executive.lab import hindsight
from executive.lab.bound import mission_bound
from executive.lab.hindsight import Campaign, replay, search
from executive.lab.report import Prices, cost_bound
from executive.lab.sweep import SweepSpec, mission_seed
from executive.run import MissionSession, RunSpec, load_operator

ROOT = Path(__file__).resolve().parents[2]
SQUARE = str(ROOT / "missions" / "square.yaml")
SYSTEM, OPERATOR = Performer.SYSTEM, Performer.OPERATOR


def one_mission(seed=3, operator="expert"):
    return Campaign(SQUARE, (mission_seed(seed, 0, 0),), operator)


def policy_cost(campaign: Campaign, policy: str) -> float:
    spec = RunSpec(SQUARE, seed=campaign.seeds[0], operator=campaign.operator, policy=policy)
    with MissionSession.prepare(spec) as session:
        cost = session.run().summary.cost()
    assert cost is not None
    return cost


def test_the_same_plan_replayed_gives_the_same_cost_and_choices():
    campaign = one_mission()
    own = replay(campaign, None, policy="operator")
    plan = {k: (SYSTEM if i % 3 == 0 else p) for i, (k, p) in enumerate(own.made)}
    first, second = replay(campaign, plan), replay(campaign, plan)
    assert first.costs == second.costs and first.made == second.made
    assert first.cost != own.cost  # the plan changed something, and it shows
    for r in (own, first, second):
        r.close()


@pytest.mark.parametrize("policy", ["principled", "operator", "threshold:1"])
def test_a_policys_own_choices_followed_reproduce_its_run(policy):
    campaign = one_mission(seed=4, operator="novice")
    own = replay(campaign, None, policy=policy)
    assert own.cost == policy_cost(campaign, policy)  # the replay's policy run is the run
    followed = replay(campaign, own.plan)
    assert followed.costs == own.costs and followed.made == own.made
    own.close()
    followed.close()


def test_a_decision_the_plan_did_not_see_falls_back_to_principled():
    campaign = one_mission()
    empty = replay(campaign, {})
    assert empty.cost == policy_cost(campaign, "principled")
    empty.close()


def test_a_flip_in_a_later_mission_replays_from_the_store_kept_before_it():
    campaign = Campaign(SQUARE, (mission_seed(1, 0, 0), mission_seed(1, 0, 1)), "novice")
    start = replay(campaign, None, policy="principled")
    key, choice = next((k, p) for k, p in start.made if k[0] == 1)
    flipped = {**start.plan, key: OPERATOR if choice is SYSTEM else SYSTEM}
    partial = replay(campaign, flipped, start=start, from_mission=1)
    whole = replay(campaign, flipped)
    assert partial.costs == whole.costs and partial.made == whole.made
    assert partial.costs[0] == start.costs[0]
    for r in (start, partial, whole):
        r.close()


@pytest.mark.slow
def test_the_search_ends_no_higher_than_it_began_and_no_lower_than_the_bound():
    campaign = one_mission(seed=2, operator="novice")
    own = replay(campaign, None, policy="principled")
    found = search(campaign, own.plan, budget=25)
    best = found.best
    assert found.replays <= 25
    assert best.cost <= found.start_cost == own.cost
    again = replay(campaign, best.plan)  # the plan it reports is the plan it found
    assert again.costs == best.costs
    spec = RunSpec(SQUARE, seed=campaign.seeds[0], operator="novice")
    with MissionSession.prepare(spec) as session:
        bound = mission_bound(session.plan.root, session.world, load_operator("novice"))
    assert best.cost >= cost_bound({"time_bound": bound}, Prices(failure=900.0))
    for r in (own, best, again):
        r.close()


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hs") / "sweep"
    assert main(["sweep", SQUARE, "--runs", "2", "--policies", "principled,operator,full",
                 "--operators", "expert", "--seed", "3", "--out", str(folder), "--no-plots",
                 "--quiet"]) == 0  # fmt: skip
    return folder


@pytest.mark.slow
def test_the_command_writes_hindsight_no_costlier_than_any_policy_that_a_plan_follows(
    small_sweep, capsys
):
    assert main(["hindsight", str(small_sweep), "--budget", "12", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "regret to hindsight" in printed and "expert campaign 1: bound " in printed
    rows = [json.loads(line) for line in (small_sweep / hindsight.ROWS_FILE).open()]
    sweep_rows = [json.loads(line) for line in (small_sweep / "runs.jsonl").open()]
    assert [(r["campaign"], r["operator"]) for r in rows] == [(0, "expert"), (1, "expert")]
    for r in rows:
        costs = {s["policy"]: s["cost"] for s in sweep_rows if s["campaign"] == r["campaign"]}
        for policy in ("principled", "operator"):  # rules a plan follows: never cheaper
            assert r["hindsight"] <= costs[policy] + 1e-9
        assert r["start_cost_replayed"] == r["start_cost_now"] == r["start_cost_in_sweep"]
        bound = next(cost_bound(s, Prices(failure=900.0)) for s in sweep_rows
                     if s["campaign"] == r["campaign"])  # fmt: skip
        assert r["hindsight"] >= bound == pytest.approx(r["bound"])
        assert r["regret"] == {p: pytest.approx(costs[p] - r["hindsight"]) for p in costs}
    summary = json.loads((small_sweep / hindsight.SUMMARY_FILE).read_text())
    (expert,) = summary["operators"]
    by_policy = {p["policy"]: p for p in expert["policies"]}
    assert by_policy["operator"]["regret"]["mean"] >= 0
    assert 0 < expert["bound_over_hindsight"] < 1
    first = (small_sweep / hindsight.SUMMARY_FILE).read_bytes()
    assert main(["hindsight", str(small_sweep), "--budget", "12", "--quiet"]) == 0
    assert (small_sweep / hindsight.SUMMARY_FILE).read_bytes() == first  # same inputs, same bytes


def test_the_summary_reads_regret_against_hindsight_from_the_rows():
    spec = SweepSpec(SQUARE, 3, ("principled", "operator"), ("expert",), seed=0, campaign=1)
    sweep_rows = [
        {"campaign": c, "mission": 0, "policy": p, "operator": "expert", "status": "SUCCESS",
         "cost": cost, "failure_cost": 0.0, "time_bound": 100.0}
        for c, (a, b) in enumerate([(500.0, 450.0), (520.0, 470.0), (480.0, 440.0)])
        for p, cost in (("principled", a), ("operator", b))
    ]  # fmt: skip
    rows = [{"campaign": c, "operator": "expert", "hindsight": h, "start_cost_replayed": 1.0,
             "start_cost_now": 1.0, "start_cost_in_sweep": 1.0, "exhausted": False,
             "replays": 10, "flips": 1, "decisions": 30}
            for c, h in enumerate([400.0, 430.0, 445.0])]  # fmt: skip
    summary = hindsight.summarize(spec, rows, sweep_rows, Prices(failure=900.0))
    (expert,) = summary["operators"]
    by_policy = {p["policy"]: p for p in expert["policies"]}
    assert by_policy["principled"]["regret"]["mean"] == pytest.approx((100 + 90 + 35) / 3)
    assert by_policy["operator"]["beats_hindsight"] == 1  # 440 < 445 on campaign 2
    assert expert["bound"]["mean"] == 100.0
    assert expert["bound_over_hindsight"] == pytest.approx(100 / ((400 + 430 + 445) / 3))


def test_a_zero_width_regret_interval_of_one_campaign_is_noted_as_the_sweeps_are():
    """`hindsight --campaigns 1` printed `+23.7 [+23.7, +23.7]` with no
    word; the sweep's note names such an interval `(single)`."""
    spec = SweepSpec(SQUARE, 1, ("principled", "operator"), ("expert",), seed=0, campaign=1)
    sweep_rows = [
        {"campaign": 0, "mission": 0, "policy": p, "operator": "expert", "status": "SUCCESS",
         "cost": cost, "failure_cost": 0.0, "time_bound": 100.0}
        for p, cost in (("principled", 500.0), ("operator", 450.0))
    ]  # fmt: skip
    rows = [{"campaign": 0, "operator": "expert", "hindsight": 400.0, "start_cost_replayed": 1.0,
             "start_cost_now": 1.0, "start_cost_in_sweep": 1.0, "exhausted": False,
             "replays": 10, "flips": 1, "decisions": 30}]  # fmt: skip
    text = hindsight.table_text(hindsight.summarize(spec, rows, sweep_rows, Prices()))
    assert "principled +100.0 [+100.0, +100.0]" in text
    assert text.endswith(
        "Not BCa (degenerate: every campaign the same; single: one campaign; percentile: BCa "
        "undefined): expert principled regret (single); expert operator regret (single)."
    )
    assert text.splitlines()[-1].startswith("Intervals: 95% BCa bootstrap (scipy.stats.")


def test_bad_input_is_located_without_a_traceback(tmp_path, capsys):
    def refused(*args):
        assert main(["hindsight", *map(str, args)]) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err
        return err

    assert "no such folder" in refused(tmp_path / "nowhere")
    assert "not a sweep's folder" in refused(tmp_path)
    folder = tmp_path / "s"
    folder.mkdir()
    (folder / "sweep.json").write_text("{\"runs\": 1,")
    assert "sweep.json:1:" in refused(folder)


@pytest.mark.slow
def test_bad_options_on_a_real_sweep_are_refused(small_sweep, tmp_path, capsys):
    def refused(*args):
        assert main(["hindsight", str(small_sweep), *map(str, args)]) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err
        return err

    assert "--budget must be at least 1" in refused("--budget", 0)
    assert "holds 2 whole campaigns" in refused("--campaigns", 3)
    assert "not in the sweep" in refused("--operators", "novice")
    other = tmp_path / "other.yaml"
    other.write_text(Path(SQUARE).read_text() + "\n# changed\n")
    assert "not the mission the sweep ran" in refused("--mission", other)


def test_the_committed_sweep_is_read_and_a_mission_of_other_content_refused(capsys):
    committed = ROOT / "evaluation" / "square"
    spec = json.loads((committed / "sweep.json").read_text())
    if not Path(spec["mission"]).exists():
        assert main(["hindsight", str(committed)]) == 2
        assert "give it with --mission MISSION" in capsys.readouterr().err
    if hindsight.sweep._sha256(SQUARE) != spec["mission_sha256"]:  # the mission changed since
        assert main(["hindsight", str(committed), "--mission", SQUARE]) == 2
        assert "not the mission the sweep ran" in capsys.readouterr().err
    saved = hindsight.report.spec_of(str(committed))
    rows = hindsight.report.load(saved, str(committed))
    work = hindsight.jobs(str(committed), saved, SQUARE, rows, 2, ["expert"], 10)
    assert [(j[2], j[3], len(j[4])) for j in work] == [(0, "expert", 4), (1, "expert", 4)]
    assert list(work[0][5]) == spec["policies"]  # each policy's mean cost there
    assert 0 < work[0][6] < min(work[0][5].values())  # the bound, beneath them


def test_a_sweep_with_no_policy_a_plan_can_follow_is_refused(tmp_path, capsys):
    folder = tmp_path / "s"
    folder.mkdir()
    spec = SweepSpec(SQUARE, 1, ("full", "autonomous"), ("expert",), seed=0)
    (folder / "sweep.json").write_text(json.dumps(spec.to_json()))
    rows = [{"campaign": 0, "mission": 0, "seed": 1, "policy": p, "operator": "expert",
             "status": "SUCCESS", "cost": 500.0, "failure_cost": 0.0, "time_bound": 130.0}
            for p in spec.policies]  # fmt: skip
    (folder / "runs.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert main(["hindsight", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "no policy of the sweep has rules a plan can follow" in err and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["lookahead", "oracle"])
def test_a_campaigns_choices_followed_reproduce_it_for_the_policies_that_read_more(policy):
    """lookahead reads the missions ahead and the outlook, the oracle the
    truth simulated on copies of the world: neither may leave a trace the
    replay lacks."""
    campaign = Campaign(SQUARE, (mission_seed(7, 0, 0), mission_seed(7, 0, 1)), "novice")
    own = replay(campaign, None, policy=policy)
    followed = replay(campaign, own.plan)
    assert followed.costs == own.costs and followed.made == own.made
    own.close()
    followed.close()


@pytest.mark.slow
def test_block_moves_hand_a_skill_to_the_faster_performer_at_once():
    """An expert, from principled's plan (which keeps much of the work with
    the system): a block move per skill and performer comes first, and
    handing skills to the expert pays."""
    campaign = Campaign(SQUARE, (mission_seed(5, 0, 0),), "expert")
    own = replay(campaign, None, policy="principled")
    found = search(campaign, own.plan, budget=13)
    assert found.blocks >= 1 and found.best.cost < own.cost
    assert found.replays == 13
    own.close()
    found.best.close()


def take_backs(campaign: Campaign, plan, deadlines) -> list:
    from arbitration.cost import DecisionKind
    from executive.lab.hindsight import PlanFollower, follow
    from trees.events import DecisionEvent, Recorder

    recorder = Recorder()
    spec = RunSpec(SQUARE, seed=campaign.seeds[0], operator=campaign.operator)
    with MissionSession.prepare(spec, observers=[recorder]) as session:
        fallback = session.runtime.policy
        follow(session.runtime, session.plan,
               lambda node: PlanFollower(node, 0, plan, fallback, deadlines))  # fmt: skip
        session.run()
    return [e for e in recorder.of(DecisionEvent) if e.decision.kind is DecisionKind.TAKE_BACK]


def test_a_plans_take_back_deadline_cuts_the_operators_trial_and_is_kept():
    campaign = one_mission(seed=4, operator="novice")
    own = replay(campaign, None, policy="operator")
    key = next(k for k, p in own.made if p is OPERATOR)
    assert take_backs(campaign, own.plan, {}) == []
    (cut,) = take_backs(campaign, own.plan, {key: 2.0})
    assert cut.task.node == key[1] and "the policy's deadline 2.0 s" in cut.decision.reason
    followed = replay(campaign, own.plan, deadlines={key: 2.0})
    assert followed.deadlines == {key: 2.0} and followed.cost != own.cost
    again = replay(campaign, followed.plan, deadlines=followed.deadlines)
    assert again.costs == followed.costs
    for r in (own, followed, again):
        r.close()


@pytest.mark.slow
def test_a_policy_that_takes_back_is_replayed_with_its_deadlines(monkeypatch):
    """A stand-in for lookahead's own deadlines (Decision.take_back_after):
    every trial it gives the operator is cut after 3 s of work. Followed
    with the deadlines its run recorded, the plan gives the run again."""
    from dataclasses import replace as replaced

    from arbitration import policies

    decide = policies.decide_lookahead

    def impatient(*args, **kwargs):
        d = decide(*args, **kwargs)
        return replaced(d, take_back_after=3.0) if d.choice is OPERATOR else d

    monkeypatch.setattr(policies, "decide_lookahead", impatient)
    campaign = one_mission(seed=4, operator="novice")
    own = replay(campaign, None, policy="lookahead")
    assert own.deadlines and set(own.deadlines.values()) == {3.0}
    followed = replay(campaign, own.plan, deadlines=own.deadlines)
    assert followed.costs == own.costs and followed.made == own.made
    without = replay(campaign, own.plan)
    assert without.costs != own.costs  # the deadlines are what made the run
    for r in (own, followed, without):
        r.close()
