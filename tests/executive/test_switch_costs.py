"""Hand-offs cost time end to end: a mission under `operator` pays one
switch-in per change of an agent's performer, and the decisions of the
model policies log the costs they included."""

import json
from pathlib import Path

import pytest
import yaml

from executive.run import RunSpec, run_once

ROOT = Path(__file__).resolve().parents[2]
SQUARE = str(ROOT / "missions" / "square.yaml")
PROFILES = ROOT / "missions" / "operators.yaml"


def events(path):
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


def operator_run(tmp_path, switch_in):
    """The square under `operator`, the novice switching in in `switch_in` s."""
    profiles = yaml.safe_load(PROFILES.read_text())
    profiles["novice"]["switch_in_time"] = switch_in
    path = tmp_path / f"operators_{switch_in:g}.yaml"
    path.write_text(yaml.safe_dump(profiles))
    log = tmp_path / f"operator_{switch_in:g}.jsonl"
    spec = RunSpec(SQUARE, seed=0, operator=f"{path}:novice", policy="operator")
    result = run_once(spec, log_path=str(log))
    assert result.status == "SUCCESS"
    return result.sim_time, [e for e in events(log) if e["event"] == "attempt"]


def test_an_operator_run_pays_its_changes_of_performer(tmp_path):
    free_time, free_attempts = operator_run(tmp_path, 0.0)
    paid_time, paid_attempts = operator_run(tmp_path, 8.0)
    assert all(a["switch_wait"] == 0.0 for a in free_attempts)
    # Everything is the operator's, so each agent changes performer once: at
    # the operator's first attempt at it (the mission begins autonomous).
    assert all(a["by"] == "novice" for a in paid_attempts)
    changes = [a for a in paid_attempts if a["switch_wait"] > 0]
    assert sorted(a["agent"] for a in changes) == ["crane", "eye", "manipulator"]
    assert all(a["switch_wait"] == pytest.approx(8.0) for a in changes)
    assert paid_time - free_time == pytest.approx(len(changes) * 8.0, abs=1.0)


def test_decisions_log_the_costs_they_included(tmp_path):
    log = tmp_path / "principled.jsonl"
    run_once(RunSpec(SQUARE, seed=0), log_path=str(log))
    decisions = [e for e in events(log) if e["event"] == "decision"]
    policy = [d for d in decisions if d["kind"] == "policy" and d["e_t_r"] is not None]
    assert policy
    for d in decisions:  # the new keys come after the fixed ones
        assert list(d)[-4:] == ["initiator", "switch_in", "re_engage", "lookahead"]
    # Asking the operator after the system costs the novice's 8 s; going on
    # after the operator costs the robot's 3 s: never both.
    assert {(d["switch_in"], d["re_engage"]) for d in policy} == {(8.0, 0.0), (0.0, 3.0)}
    assert all(d["cost"] == pytest.approx(d["e_t_h"]) for d in policy)
