"""The wheel is the product: built from the sources, installed in a fresh
virtual environment outside the checkout, it runs and validates a copied
example with the default and a named operator, and runs a bundled one by
name, with nothing of the checkout on the path."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# what the wheel is built from: the build configuration and the packages
SOURCES = ("pyproject.toml", "README.md", "arbitration", "world", "trees", "executive", "missions")


def _clean_env(venv: Path) -> dict[str, str]:
    """The caller's environment (so pip keeps its index), minus anything
    that could put the checkout or another environment on the path."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV")
    }
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    return env


def _run(args, cwd: Path, env: dict[str, str], timeout: float = 600):
    done = subprocess.run(
        [str(a) for a in args], cwd=cwd, env=env, capture_output=True, text=True,
        timeout=timeout,
    )
    assert done.returncode == 0, f"{args}:\n{done.stdout}\n{done.stderr}"
    return done


@pytest.mark.slow
def test_the_installed_wheel_runs_a_copied_and_a_bundled_mission(tmp_path):
    assert not tmp_path.is_relative_to(ROOT)
    # Built from a copy: an in-tree build leaves build/ behind, and a stale
    # build/lib would slip files the sources no longer have into the wheel.
    source = tmp_path / "source"
    source.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, ignore=ignore)
        else:
            shutil.copy(ROOT / name, source / name)
    venv = tmp_path / "venv"
    env = _clean_env(venv)
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", wheels, source],
         tmp_path, env)
    (wheel,) = wheels.glob("sliding_autonomy-*.whl")
    _run([sys.executable, "-m", "venv", venv], tmp_path, env)
    python = venv / "bin" / "python"
    _run([python, "-m", "pip", "install", "-q", wheel], tmp_path, env)

    work = tmp_path / "work"
    work.mkdir()
    where = _run([python, "-c", "import executive, missions; print(executive.__file__); "
                  "print(missions.__file__)"], work, env).stdout.split()
    assert all(Path(p).is_relative_to(venv) for p in where), where

    executive = venv / "bin" / "executive"
    _run([executive, "examples", "--copy", "."], work, env)
    assert (work / "square.yaml").is_file() and (work / "calibration" / "square.jsonl").is_file()
    assert "square.yaml: ok" in _run([executive, "validate", "square.yaml"], work, env).stdout
    for extra in ([], ["--operator", "expert"]):
        done = _run([executive, "run", "square.yaml", *extra], work, env)
        assert "status SUCCESS" in done.stdout
    done = _run([executive, "run", "square", "--operator", "operators.yaml:intermediate"],
                work, env)
    assert "status SUCCESS" in done.stdout
    done = _run([executive, "run", "square", "--log", "square.jsonl"], work, env)
    assert "status SUCCESS" in done.stdout
    # the report's script and styles come with the wheel, inlined into the page
    _run([executive, "report", "square.jsonl", "-o", "square.html"], work, env)
    page = (work / "square.html").read_text(encoding="utf-8")
    assert "const DATA = JSON.parse" in page and "--system:" in page
    # the world's own plain-script driver finds the bundled profiles too
    assert "digest" in _run([python, "-m", "world", "demo", "--sides", "1"], work, env).stdout
