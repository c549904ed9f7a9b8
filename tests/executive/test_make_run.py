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
    printed = [line.strip() for line in done.stdout.splitlines() if line.startswith("  .venv/bin/")]
    assert [shlex.split(c)[1] for c in printed] == ["inspect", "inspect", "inspect", "report"]
    for command in printed:
        ran = subprocess.run(
            shlex.split(command), cwd=ROOT, capture_output=True, text=True, timeout=120
        )
        assert ran.returncode == 0, f"{command}: {ran.stderr}"
        assert ran.stdout.strip(), command
    assert (runs / "square.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
