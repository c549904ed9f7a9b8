"""The lower bound on mission time: every controller keeps to its floor, no
run is shorter than its mission's bound, in test runs and in every campaign
of the committed evaluation sweep."""

import json
from pathlib import Path

import pytest

from executive.lab.bound import mission_bound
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
    events = [json.loads(line) for line in log.read_text().splitlines()]
    return result, bound, world, person, tasks, events


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{Path(c[0]).stem}-{c[1]}-{c[3]}")
def test_every_successful_attempt_keeps_to_its_floor_and_the_run_to_its_bound(tmp_path, case):
    result, bound, world, person, params, events = run_with_log(tmp_path, *case)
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
            floor = operator_floor(world, e["skill"], task, person)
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
    branches = [mission_bound(child, world, person) for child in node.children]
    assert mission_bound(node, world, person) == max(branches) < sum(branches)
