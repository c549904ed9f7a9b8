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
