"""Issue 23's criterion: a square file with only `sides` and the count
changed runs to success for 3, 5, 6 and 8 sides with every shipped operator
on ten seeds each (the mission's own policy, `principled`). Before the rack
was derived from the polygon, five sides and more failed every run at
side[0]/move_on ("collided with the structure").

200 missions of about 0.2 s each, on two processes: about 20 s of wall time.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

from executive.run import RunSpec, run_once
from world.demo import shipped_profiles

ROOT = Path(__file__).resolve().parents[2]
SIDES = (3, 5, 6, 8)
SEEDS = range(10)


def square_with_sides(sides: int) -> str:
    """missions/square.yaml with `world.layout.sides` and the repeat's count
    changed, nothing else (the calibration path made absolute)."""
    text = (ROOT / "missions" / "square.yaml").read_text(encoding="utf-8")
    edits = {
        "\nagents: [manipulator, crane, eye]\n": (
            f"\nworld:\n  layout: {{sides: {sides}}}\n\nagents: [manipulator, crane, eye]\n"
        ),
        "\n  count: 4\n": f"\n  count: {sides}\n",
        "calibration: calibration/": f"calibration: {ROOT / 'missions' / 'calibration'}/",
    }
    for old, new in edits.items():
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    return text


def _status(job: tuple[str, int, str]) -> tuple[str, int, str, str, str]:
    path, seed, operator = job
    result = run_once(RunSpec(path, seed=seed, operator=operator))
    return path, seed, operator, result.status, str(result.summary.cause)


@pytest.mark.slow
def test_the_square_file_with_only_its_sides_changed_runs_to_success(tmp_path):
    operators = sorted(shipped_profiles())
    assert operators == ["expert", "intermediate", "noisy", "novice", "tired"]
    jobs = []
    for sides in SIDES:
        path = tmp_path / f"square_{sides}.yaml"
        path.write_text(square_with_sides(sides), encoding="utf-8")
        jobs += [(str(path), seed, op) for op in operators for seed in SEEDS]
    fork = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(2, mp_context=fork) as pool:
        outcomes = list(pool.map(_status, jobs, chunksize=5))
    failed = [o for o in outcomes if o[3] != "SUCCESS"]
    assert len(outcomes) == 200 and not failed, failed
