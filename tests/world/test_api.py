"""The world's public interface: registry, settings, lifecycle, render, demo."""

from __future__ import annotations

import ast
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.world.conftest import helper_operator, settings
from world import ACTIONS, ActionOutcome, World, WorldSettings
from world.__main__ import main as cli

WORLD_DIR = Path(__file__).resolve().parents[2] / "world"
SKILLS = {
    "manipulator.grasp", "eye.acquire", "crane.brace", "crane.release",
    "manipulator.dock", "manipulator.release", "manipulator.move",
}


def test_registry():
    assert set(ACTIONS) == SKILLS
    for name, spec in ACTIONS.items():
        assert spec.skill == name == f"{spec.agent}.{spec.action}"
        assert spec.agent in ("manipulator", "crane", "eye")
        assert spec.description
        for param, typ in spec.params.items():
            assert typ in (int, str)
            assert param in spec.allowed
    assert ACTIONS["manipulator.grasp"].autonomous is False
    assert all(s.autonomous for n, s in ACTIONS.items() if n != "manipulator.grasp")
    assert dict(ACTIONS["manipulator.dock"].params) == {"side": int, "end": str}
    assert ACTIONS["manipulator.dock"].allowed["end"] == ("first", "second")
    with pytest.raises(dataclasses.FrozenInstanceError):
        ACTIONS["eye.acquire"].agent = "crane"


def test_param_checks_name_the_problem():
    spec = ACTIONS["manipulator.dock"]
    with pytest.raises(ValueError, match="missing parameter 'end'"):
        spec.check({"side": 0})
    with pytest.raises(ValueError, match="must be one of"):
        spec.check({"side": 0, "end": "third"})
    with pytest.raises(ValueError, match="must be int"):
        spec.check({"side": True, "end": "first"})
    with pytest.raises(ValueError, match="unknown parameter"):
        spec.check({"side": 0, "end": "first", "speed": 2})


def test_settings_schema_is_draft7_friendly():
    schema = WorldSettings.model_json_schema()
    text = json.dumps(schema)
    assert "prefixItems" not in text
    assert schema["additionalProperties"] is False
    again = WorldSettings.model_validate_json(WorldSettings().model_dump_json())
    assert again == WorldSettings()


def test_start_refuses_bad_requests():
    world = World(settings(), 0)
    with pytest.raises(ValueError, match="unknown skill"):
        world.start("manipulator.dokc", {})
    with pytest.raises(ValueError, match="needs an operator"):
        world.start("manipulator.grasp", {"side": 0})
    run = world.start("manipulator.move", {"side": 0})
    with pytest.raises(RuntimeError, match="busy"):
        world.start("manipulator.release", {"side": 0})
    out = run.abort()
    assert isinstance(out, ActionOutcome)
    assert out.result == "failure" and out.detail == "aborted" and out.by == "system"
    assert run.done and run.abort() is out


def test_runs_in_parallel_on_the_simulated_clock():
    world = World(settings(), 0)
    assert world.now == 0.0
    world.run("manipulator.grasp", {"side": 0}, helper_operator())
    t0 = world.now
    eye = world.start("eye.acquire", {"side": 0, "end": "first"})
    crane = world.start("crane.brace", {"side": 0, "end": "first"})
    assert set(world.active) == {eye, crane}
    world.run_until_done(crane)
    assert eye.done and crane.done
    assert eye.outcome.success and crane.outcome.success
    assert crane.outcome.t_start == eye.outcome.t_start == t0
    assert crane.outcome.t_end == world.now
    assert crane.outcome.duration == pytest.approx(crane.outcome.t_end - t0)
    world.advance(2.0)
    assert world.now == pytest.approx(crane.outcome.t_end + 2.0)


def test_physics_is_stepped_only_while_something_physical_happens():
    world = World(settings(), 0)
    world.run("manipulator.grasp", {"side": 0}, helper_operator())
    world.run("eye.acquire", {"side": 0, "end": "first"})
    world.run("crane.brace", {"side": 0, "end": "first"})
    assert world.physics_steps == 0
    world.run("manipulator.dock", {"side": 0, "end": "first"})
    assert world.physics_steps > 0


def test_render_png(tmp_path):
    from world.render import render

    world = World(settings(clutter={"occluded_views": [{"side": 0, "end": "first"}]}), 0)
    world.run("manipulator.grasp", {"side": 0}, helper_operator())
    world.run("crane.brace", {"side": 0, "end": "first"})
    path = render(world, tmp_path / "scene.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_render_command(tmp_path, capsys):
    out = tmp_path / "at.png"
    assert cli(["render", "--seed", "2", "--at", "40", "--out", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert "wrote" in capsys.readouterr().out


def test_demo_drives_a_side_without_a_tree(capsys):
    assert cli(["demo", "--seed", "1", "--sides", "1"]) == 0
    text = capsys.readouterr().out
    for skill in SKILLS:
        assert skill in text or skill == "crane.release"  # step 6 is one brace
    assert "latched" in text and "simulated" in text


def test_world_imports_nothing_of_ours_but_itself():
    allowed_roots = {"pymunk", "numpy", "pydantic", "yaml", "matplotlib", "world"}
    stdlib = set(sys.stdlib_module_names)
    for path in WORLD_DIR.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            for name in names:
                root = name.split(".")[0]
                assert root in allowed_roots or root in stdlib or root == "__future__", (
                    f"{path.name} imports {name}"
                )
    code = ("import sys, world, world.skills, world.demo; "
            "bad = [m for m in ('arbitration', 'trees', 'executive', 'py_trees') "
            "if m in sys.modules]; print(bad); "
            "import random; assert not hasattr(world, 'random')")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=WORLD_DIR.parent, check=True)
    assert res.stdout.strip() == "[]"


def test_no_global_randomness_in_the_world():
    for path in WORLD_DIR.glob("*.py"):
        text = path.read_text()
        assert "import random" not in text, path.name
        assert "np.random.rand" not in text and "np.random.normal" not in text, path.name
        assert "default_rng()" not in text, path.name


def test_a_world_with_a_run_in_progress_can_be_copied():
    """The oracle's truth trials run on copies of the live world, which may
    have another agent's attempt in progress (a parallel mission)."""
    import copy

    from world import World

    world = World(seed=1)
    run = world.start("eye.acquire", {"side": 0, "end": "first"})
    twin = copy.deepcopy(world)
    for _ in range(3000):
        if run.done:
            break
        world.step()
        twin.step()
    assert run.done
    assert twin.summary() == world.summary()  # the copy went the same way
