"""The take-back path (Eq 8-9) end to end: the square with a finite c and a
15 s dock prior under `full`. Every run must end on its own (no 6-hour cap),
change performer a bounded number of times, never take back the
pre-scripted grasp, and take control back somewhere."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from executive.run import MAX_SIM_TIME, RunSpec, run_once

ROOT = Path(__file__).resolve().parents[2]
SQUARE = ROOT / "missions" / "square.yaml"
SEEDS = range(6)
MOST_CHANGES = 36  # "a few dozen" autonomy changes in a whole mission


def take_back_mission(directory: Path, c: float = 1.5) -> Path:
    """missions/square.yaml with `take_back: c` and a 15 s dock prior."""
    text = SQUARE.read_text(encoding="utf-8")
    edits = {
        "manipulator.dock: {operator_prior: 60.0, context: [end]}": (
            "manipulator.dock: {operator_prior: 15.0, context: [end]}"
        ),
        "  take_back: 2.5\n": f"  take_back: {c}\n",
        "calibration: calibration/square.jsonl": (
            f"calibration: {SQUARE.parent / 'calibration' / 'square.jsonl'}"
        ),
    }
    for old, new in edits.items():
        assert text.count(old) == 1, f"missions/square.yaml no longer has {old!r}"
        text = text.replace(old, new)
    path = directory / "square_take_back.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def autonomy_changes(decisions: list[dict]) -> int:
    """Decisions that changed a task's performer (the square runs each task
    node once, so a node's decisions are one trial's)."""
    performer: dict[str, str] = {}
    changes = 0
    for d in decisions:
        if d["node"] in performer and performer[d["node"]] != d["choice"]:
            changes += 1
        performer[d["node"]] = d["choice"]
    return changes


@pytest.mark.slow
@pytest.mark.parametrize("c", [1.5, 2.5])
def test_take_back_runs_end_with_bounded_changes(tmp_path, c):
    mission = take_back_mission(tmp_path, c)
    take_backs = 0
    for seed in SEEDS:
        log = tmp_path / f"seed{seed}.jsonl"
        result = run_once(RunSpec(str(mission), seed=seed, policy="full"), log_path=str(log))
        events = [json.loads(line) for line in log.read_text().splitlines()]
        decisions = [e for e in events if e["event"] == "decision"]
        assert result.sim_time < MAX_SIM_TIME, f"seed {seed} ran to the cap"
        assert not [e for e in events if e["event"] == "stalled"], f"seed {seed} stalled"
        assert events[-1]["event"] == "end" and events[-1]["status"] in ("SUCCESS", "FAILURE")
        assert autonomy_changes(decisions) <= MOST_CHANGES, f"seed {seed} flip-flops"
        grasps = [d for d in decisions if d["skill"] == "manipulator.grasp"]
        assert grasps and all(d["kind"] == "script" for d in grasps)
        assert len({tuple(d) for d in decisions}) == 1  # every decision line, the same keys
        take_backs += result.summary.take_backs
    assert take_backs > 0
