"""`executive bench --stores`: trials written and decisions a second on
both backends with 1 and 8 writers, each the count the writers made over
the wall time they took, every trial they wrote found in the store."""

from __future__ import annotations

from pathlib import Path

import pytest

from executive.cli import main
from executive.lab import store_bench

SQUARE = str(Path(__file__).resolve().parents[2] / "missions" / "square.yaml")


@pytest.mark.slow
def test_store_figures_on_both_backends_with_1_and_8_writers(pg_cluster):
    figures = store_bench.store_figures(SQUARE, pg_cluster.new_database(), tasks=40, missions=8)
    assert set(figures) == {"sqlite", "postgresql"}
    for backend, by in figures.items():
        assert by["bench_trials_stored"] == by["bench_trials_written"] > 0, backend
        for writers in store_bench.WRITERS:
            row = by[str(writers)]
            assert row["trials_written"] >= 40  # a task is one or two trials
            assert row["trials_per_s"] == pytest.approx(
                row["trials_written"] / row["trials_seconds"]
            )
            assert row["decisions"] > 10 * (8 // writers or 1)  # a square has dozens
            assert row["decisions_per_s"] == pytest.approx(
                row["decisions"] / row["decisions_seconds"]
            )
    text = store_bench.text(figures)
    assert "postgresql        8" in text and "sqlite            1" in text
    table = store_bench.markdown(figures).splitlines()
    assert len(table) == 2 + 2 * len(store_bench.WRITERS)
    row = figures["postgresql"]["8"]
    assert table[-1] == (
        f"| postgresql | 8 | {row['trials_per_s']:.0f} | {row['decisions_per_s']:.0f} |"
    )


def test_bench_stores_refuses_a_database_that_is_not_empty(pg_cluster, capsys):
    from arbitration.store import ModelStore
    from tests.arbitration.builders import trial

    url = pg_cluster.new_database()
    with ModelStore(url) as store:
        store.record_trials([trial(["success"])])
    assert main(["bench", SQUARE, "--stores", "--postgresql", url]) == 2
    assert "--postgresql takes an empty database" in capsys.readouterr().err
    assert main(["bench", SQUARE, "--postgresql", url]) == 2
    assert "give both" in capsys.readouterr().err

