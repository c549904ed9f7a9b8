"""`executive bench --json` prints one object with DESIGN.md's figures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from executive.cli import main
from executive.lab import bench

SQUARE = str(Path(__file__).resolve().parents[2] / "missions" / "square.yaml")


def test_bare_tree_has_the_missions_shape():
    from trees.plan import load_plan

    plan = load_plan(SQUARE)
    root = bench.bare_tree(plan.root)
    leaves = [n for n in root.iterate() if not n.children]
    assert len(leaves) == len(plan.tasks())
    assert bench.bare_tick_seconds(plan.root, repeats=1) > 0


@pytest.mark.slow
def test_bench_json(capsys):
    assert main(["bench", SQUARE, "--json", "--sweep-runs", "2"]) == 0
    out = capsys.readouterr().out.strip()
    figures = json.loads(out)  # one object, nothing else printed
    assert figures["physics_ratio"] > 1.0  # the mission includes its world's stepping
    assert figures["space_step_ratio"] > figures["physics_ratio"]
    assert 0 < figures["decision_us_median"] < 100_000
    assert figures["decisions"] > 0 and figures["ticks"] > 0
    assert figures["sweep_speedup"] > 0


def test_bench_bad_input(capsys):
    assert main(["bench", SQUARE, "--sweep-runs", "1"]) == 2
    assert "--sweep-runs must be at least 2" in capsys.readouterr().err
    assert main(["bench", "no/such/mission.yaml"]) == 2
