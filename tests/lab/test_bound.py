"""The lower bound on mission time: every controller keeps to its floor, no
run is shorter than its mission's bound, in test runs and in every campaign
of the committed evaluation sweep."""

import json
from pathlib import Path

import pytest

from executive.lab.bound import mission_bound, operator_attempts
from executive.run import MissionSession, RunSpec, load_operator
from world.floors import operator_floor, system_floor

ROOT = Path(__file__).resolve().parents[2]
SQUARE = str(ROOT / "missions" / "square.yaml")
PARALLEL = str(ROOT / "missions" / "square_parallel.yaml")
SWEEP = ROOT / "evaluation" / "square" / "runs.jsonl"

CASES = [  # (mission, seed, operator, policy): each performer on each skill
    (SQUARE, 0, "novice", "operator"),
    (SQUARE, 1, "expert", "operator"),
    (SQUARE, 2, "intermediate", "principled"),
    (SQUARE, 3, "expert", "autonomous"),
    (SQUARE, 4, "novice", "threshold:1"),
    (PARALLEL, 5, "expert", "principled"),
]


def run_with_log(tmp_path, mission, seed, operator, policy):
    log = tmp_path / f"{seed}.jsonl"
    spec = RunSpec(mission, seed=seed, operator=operator, policy=policy)
    with MissionSession.prepare(spec, log_path=str(log)) as session:
        person = load_operator(operator)
        bound = mission_bound(session.plan.root, session.world, person)
        result = session.run()
        world, tasks = session.world, {t.id: dict(t.params) for t in session.plan.tasks()}
        attempts = operator_attempts(session.plan.root)
    events = [json.loads(line) for line in log.read_text().splitlines()]
    return result, bound, world, person, tasks, attempts, events


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{Path(c[0]).stem}-{c[1]}-{c[3]}")
def test_every_successful_attempt_keeps_to_its_floor_and_the_run_to_its_bound(tmp_path, case):
    result, bound, world, person, params, attempts, events = run_with_log(tmp_path, *case)
    checked = 0
    for e in events:
        if e["event"] != "attempt" or e["outcome"] != "success":
            continue
        if e["detail"] == "already latched":  # after a cut-short latching attempt
            continue
        task = params.get(e["node"])
        assert task is not None, e["node"]
        took = e["t_end"] - e["t_start"] - e["switch_wait"]
        if e["by"] == "system":
            floor = system_floor(world, e["skill"], task)
        else:
            key = (e["skill"], tuple(sorted(task.items())))
            floor = operator_floor(world, e["skill"], task, person, attempts[key])
        assert took >= floor - 1e-6, (e, floor)
        checked += 1
    assert checked >= 20
    assert bound > 0
    if result.status == "SUCCESS":
        assert result.sim_time >= bound


def test_the_bound_is_a_critical_path():
    spec = RunSpec(PARALLEL, seed=0, operator="novice")
    with MissionSession.prepare(spec) as session:
        root, world = session.plan.root, session.world
    person = load_operator("novice")
    parallel = [n for n in root.walk() if n.kind == "parallel"]
    assert parallel, "square_parallel.yaml has a parallel node"
    node = parallel[0]
    counts = operator_attempts(root)
    branches = [mission_bound(child, world, person, counts) for child in node.children]
    assert mission_bound(node, world, person, counts) == max(branches) < sum(branches)


def test_decorators_that_can_succeed_without_their_child_bound_nothing(tmp_path):
    # a move from the wrong station fails at once; force_success makes that a
    # success in no time, so the bound of the tree must not count the move
    text = Path(SQUARE).read_text(encoding="utf-8")
    head = text[: text.index("subtrees:")]
    mission = tmp_path / "forced.yaml"
    mission.write_text(
        head.replace("calibration: calibration/square.jsonl",
                     f"calibration: {Path(SQUARE).parent / 'calibration' / 'square.jsonl'}")
        + "tree:\n  sequence: forced\n  children:\n"
        "    - force_success: skip\n      child:\n"
        "        {task: wrong_station, skill: manipulator.move, params: {side: 2}}\n"
        "    - {task: grasp, skill: manipulator.grasp, params: {side: 0}}\n",
        encoding="utf-8",
    )
    with MissionSession.prepare(RunSpec(str(mission))) as session:
        root, world = session.plan.root, session.world
    person, counts = load_operator("novice"), operator_attempts(root)
    skipped, grasp = root.children
    assert mission_bound(skipped, world, person, counts) == 0.0
    assert mission_bound(root, world, person, counts) == mission_bound(grasp, world, person, counts)
    for seed in (0, 1):
        result, bound, *_ = run_with_log(tmp_path, str(mission), seed, "novice", "principled")
        assert result.status == "SUCCESS" and result.sim_time >= bound


def test_no_run_of_the_evaluation_sweep_beats_its_bound():
    """Every campaign of the committed sweep: no successful mission is shorter
    than its bound, and no run's cost is below its cost bound (the report's
    regret is never negative)."""
    from arbitration.cost import Prices
    from executive.lab import report

    rows = [json.loads(line) for line in SWEEP.read_text().splitlines() if line.strip()]
    assert len(rows) >= 1000 and all(report.BOUND in r for r in rows)
    prices = report.mission_prices(str(SQUARE))
    assert isinstance(prices, Prices)
    for r in rows:
        if r["status"] == "SUCCESS":
            assert r["sim_time"] >= r[report.BOUND], r
        assert report.priced(r, prices) >= report.cost_bound(r, prices), r
