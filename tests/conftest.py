"""Suite-wide collection rule: the long fuzzing runs (marker `fuzz`) run
only when asked for by name (`pytest -m fuzz`); `make test` runs the short
seeded fuzzers that sit beside them."""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if "fuzz" in (config.option.markexpr or ""):
        return
    fuzz = [item for item in items if item.get_closest_marker("fuzz")]
    if fuzz:
        config.hook.pytest_deselected(items=fuzz)
        items[:] = [item for item in items if not item.get_closest_marker("fuzz")]


# ------------------------------------------------ the store's two backends
#
# `locate(name)` gives a store location of the test's backend: a file in the
# test's folder (SQLite) or a fresh database of the session's throwaway
# PostgreSQL cluster (tests/pg.py), the same name giving the same store.
# Every test that takes `locate` (or `backend`) runs on both.

BACKENDS = ("sqlite", "postgresql")


@pytest.fixture(scope="session")
def pg_cluster():
    """The session's PostgreSQL cluster (skips where none can start; fails under CI)."""
    from tests import pg

    cluster = pg.cluster_or_skip()
    yield cluster
    pg.stop_cluster()


@pytest.fixture(params=BACKENDS)
def backend(request) -> str:
    if request.param == "postgresql":
        request.getfixturevalue("pg_cluster")
    return request.param


@pytest.fixture
def locate(request, backend, tmp_path):
    if backend == "sqlite":
        return lambda name="store.db": str(tmp_path / name)
    cluster = request.getfixturevalue("pg_cluster")
    made: dict[str, str] = {}

    def locate(name: str = "store.db") -> str:
        if name not in made:
            made[name] = cluster.new_database()
        return made[name]

    return locate
