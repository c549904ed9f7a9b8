"""Committed reference logs: a refactor or a speed-up must leave a run's log
byte-identical (docs/design.md: same inputs, same log). Each case runs a mission
in-process and compares its log, less the wall-clock keys and the versions
header entry (which a machine may differ in), with the file committed in
tests/data/reference_logs/.

A change that is meant to change logs regenerates them, and says so in its
commit and its note:

    python -m tests.executive.test_reference_logs
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from executive.run import RunSpec, run_once

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "tests" / "data" / "reference_logs"
CASES = {
    # every kind of decision but a take-back, a fresh store
    "square_seed0_novice": (RunSpec(str(ROOT / "missions" / "square.yaml"), seed=0), 1),
    # the shared operator's queue
    "parallel_seed7_intermediate": (
        RunSpec(str(ROOT / "missions" / "square_parallel.yaml"), seed=7, operator="intermediate"),
        1,
    ),
    # the second mission of a campaign: a store the operator has learnt in
    "square_seed8_expert_second": (
        RunSpec(str(ROOT / "missions" / "square.yaml"), seed=8, operator="expert"),
        2,
    ),
    # the lookahead, its every term, with missions scheduled after it
    "square_seed4_tired_lookahead": (
        RunSpec(
            str(ROOT / "missions" / "square.yaml"),
            seed=4,
            operator="tired",
            policy="lookahead",
            missions_ahead=2,
        ),
        1,
    ),
    # the lookahead on a store its operator has learnt in (the same mission
    # run a third time on one store), for the decision path's speed-ups (issue 24)
    "square_seed11_noisy_lookahead_third": (
        RunSpec(
            str(ROOT / "missions" / "square.yaml"),
            seed=11,
            operator="noisy",
            policy="lookahead",
            missions_ahead=3,
        ),
        3,
    ),
    # the lookahead with a shared operator's queue (its expected wait)
    "parallel_seed5_expert_lookahead": (
        RunSpec(
            str(ROOT / "missions" / "square_parallel.yaml"),
            seed=5,
            operator="expert",
            policy="lookahead",
            missions_ahead=1,
        ),
        1,
    ),
}


def normalised(path: Path) -> str:
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        event = json.loads(line)
        event = {k: v for k, v in event.items() if not k.startswith("wall_")}
        for key in ("started_at", "versions"):
            event.pop(key, None)
        if "mission_file" in event:
            event["mission_file"] = Path(event["mission_file"]).name
        lines.append(json.dumps(event, separators=(",", ":")))
    return "\n".join(lines) + "\n"


def run_case(name: str, directory: Path) -> str:
    spec, missions = CASES[name]
    store = directory / f"{name}.sqlite"
    for index in range(missions):
        log = directory / f"{name}.{index}.jsonl"
        run_once(spec, store=str(store), log_path=str(log))
    return normalised(log)


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_log_is_the_committed_reference(name, tmp_path):
    expected = (REFERENCE / f"{name}.jsonl").read_text(encoding="utf-8")
    assert run_case(name, tmp_path) == expected


if __name__ == "__main__":  # regenerate the references
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        for case in sorted(CASES):
            text = run_case(case, Path(scratch))
            (REFERENCE / f"{case}.jsonl").write_text(text, encoding="utf-8")
            print(f"wrote {REFERENCE / case}.jsonl", file=sys.stderr)
