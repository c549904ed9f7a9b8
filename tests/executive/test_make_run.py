"""`make run` keeps its log at a known path and prints the next commands;
each printed command works as printed."""

from __future__ import annotations

import shlex
import shutil
import subprocess

import pytest

from tests.executive.test_cli import ROOT


@pytest.mark.slow
def test_make_run_then_each_printed_command_works(tmp_path):
    if shutil.which("make") is None or not (ROOT / ".venv" / "bin" / "executive").exists():
        pytest.skip("`make run` needs make and the checkout's .venv (`make test-fast` makes it)")
    runs = tmp_path / "runs"
    done = subprocess.run(
        ["make", "--no-print-directory", "run", f"RUN_DIR={runs}"],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "status SUCCESS" in done.stdout
    assert (runs / "square.jsonl").exists()
    assert f"The run's log is {runs}/square.jsonl. Next:" in done.stdout
    # the README shows these last lines as they are, with the default RUN_DIR
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    shown = readme.split("ends by printing\nthe commands that read it:\n\n```\n", 1)[1]
    shown = shown.split("```", 1)[0].rstrip("\n").splitlines()
    tail = done.stdout.rstrip("\n").splitlines()[-len(shown) :]
    assert [line.replace(str(runs), "runs") for line in tail] == shown
    printed = [line.strip() for line in done.stdout.splitlines() if line.startswith("  .venv/bin/")]
    assert [shlex.split(c)[1] for c in printed] == ["inspect", "inspect", "inspect", "report"]
    for command in printed:
        ran = subprocess.run(
            shlex.split(command), cwd=ROOT, capture_output=True, text=True, timeout=120
        )
        assert ran.returncode == 0, f"{command}: {ran.stderr}"
        assert ran.stdout.strip(), command
    assert (runs / "square.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
