"""The throwaway PostgreSQL cluster of the store's tests (tests/pg.py):
where no server can start, a test that needs one skips saying why, and
under CI (CI set) fails instead, as the browser tests do."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NEEDS_SERVER = "tests/arbitration/test_store_pg.py::test_a_newer_schema_version_is_refused"


def _pytest_without_a_server(ci: bool) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    env["SLAT_PG_BIN"] = "/nonexistent/postgresql/bin"
    if ci:
        env["CI"] = "true"
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-rsfE", NEEDS_SERVER],
        capture_output=True, text=True, cwd=ROOT, env=env, timeout=300,
    )  # fmt: skip


@pytest.mark.slow
def test_no_server_skips_with_the_reason_and_fails_under_ci():
    done = _pytest_without_a_server(ci=False)
    assert done.returncode == 0, done.stdout
    assert "1 skipped" in done.stdout
    assert "no PostgreSQL server at /nonexistent/postgresql/bin/initdb" in done.stdout
    assert "apt-get install -y postgresql-15" in done.stdout
    done = _pytest_without_a_server(ci=True)
    assert done.returncode == 1, done.stdout
    assert "1 error" in done.stdout or "1 failed" in done.stdout
    assert "no PostgreSQL server at" in done.stdout
