"""The Dask engine, on a real local cluster, gives the local engine's rows."""

from __future__ import annotations

import pytest

from executive.lab.engines import DaskEngine, LocalEngine
from executive.lab.sweep import execute
from tests.lab.test_sweep import SMALL, rows_in, strip

pytest.importorskip("dask.distributed")


@pytest.mark.slow
def test_dask_and_local_engines_agree(tmp_path):
    local, dask = str(tmp_path / "local"), str(tmp_path / "dask")
    engine = LocalEngine(2)
    try:
        execute(SMALL, local, engine, chunk=1)
    finally:
        engine.close()
    engine = DaskEngine(workers=2)
    try:
        assert engine.workers == 2
        counts = execute(SMALL, dask, engine, chunk=1)
    finally:
        engine.close()
    assert counts["ran"] == 4
    assert strip(rows_in(dask)) == strip(rows_in(local))
    assert len(rows_in(dask)) == 8


@pytest.fixture
def two_worker_cluster(tmp_path):
    """A Dask cluster of this test's own: `dask scheduler` and two `dask
    worker` processes (one thread each), as on a cluster's nodes, found
    through the scheduler file they share. Yields the file's path."""
    import json
    import shutil
    import subprocess
    import sys
    import time
    from pathlib import Path

    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        pytest.skip("no `dask` command beside this Python")
    scheduler_file = tmp_path / "scheduler.json"
    common = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": tmp_path}
    procs = [subprocess.Popen([dask, "scheduler", "--scheduler-file", str(scheduler_file),
                               "--host", "127.0.0.1", "--port", "0", "--no-dashboard"],
                              **common)]  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert time.monotonic() < deadline, "the scheduler never wrote its file"
            time.sleep(0.1)
        for _ in range(2):
            procs.append(subprocess.Popen(
                [dask, "worker", "--scheduler-file", str(scheduler_file), "--nthreads", "1",
                 "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"], **common,
            ))  # fmt: skip
        from dask.distributed import Client

        with Client(scheduler_file=str(scheduler_file), timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield scheduler_file, json.loads(scheduler_file.read_text())["address"]
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()


@pytest.mark.slow
def test_a_sweep_on_a_two_worker_cluster_gives_the_local_rows(tmp_path, two_worker_cluster):
    import os

    from executive.cli import main

    scheduler_file, address = two_worker_cluster
    local = str(tmp_path / "local")
    engine = LocalEngine(2)
    try:
        execute(SMALL, local, engine, chunk=1)
    finally:
        engine.close()
    by_file = str(tmp_path / "by-file")
    engine = DaskEngine(scheduler_file=str(scheduler_file))
    try:
        assert engine.workers == 2
        pids = engine._client.run(os.getpid)
        assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()
        counts = execute(SMALL, by_file, engine, chunk=1)
    finally:
        engine.close()
    assert counts["ran"] == 4
    assert strip(rows_in(by_file)) == strip(rows_in(local))
    # the command line, by the scheduler's address
    by_address = str(tmp_path / "by-address")
    argv = ["sweep", SMALL.mission, "--runs", str(SMALL.runs), "--seed", str(SMALL.seed),
            "--policies", ",".join(SMALL.policies), "--operators", ",".join(SMALL.operators),
            "--campaign", str(SMALL.campaign), "--engine", "dask", "--scheduler", address,
            "--out", by_address, "--no-plots", "--quiet"]  # fmt: skip
    assert main(argv) == 0
    assert strip(rows_in(by_address)) == strip(rows_in(local))


def test_a_missing_scheduler_file_is_refused(tmp_path):
    from executive.errors import BadInput

    with pytest.raises(BadInput, match=r"nowhere\.json: no such scheduler file"):
        DaskEngine(scheduler_file=str(tmp_path / "nowhere.json"))
    with pytest.raises(BadInput, match="not both"):
        DaskEngine("tcp://127.0.0.1:1", scheduler_file=str(tmp_path / "nowhere.json"))
