"""A damaged store is refused at open with its path and the first bad row
(a cut-off file, rows written around the CHECK constraints), and run ids
come from a write transaction: unique across processes."""

from __future__ import annotations

import multiprocessing
import random
import sqlite3

import pytest

from arbitration.store import ModelStore
from tests.arbitration.builders import trial


def filled(path, n: int = 300) -> None:
    with ModelStore(path) as store:
        store.record_trials(
            [trial(["failure", "success"], [9.0 + i % 7, 11.0], run_id=f"r{i}") for i in range(n)]
        )


@pytest.mark.parametrize(
    ("table", "column", "value", "shown"),
    [
        ("trials", "duration", "-1.0", "duration=-1.0"),
        ("trials", "duration", "1e999", "duration=inf"),
        ("trials", "duration", "'abc'", "duration='abc'"),
        ("trials", "t_start", "-5", "t_start=-5"),
        ("trials", "completed", "7", "completed=7"),
        ("trials", "prediction", "-2.5", "prediction=-2.5"),
        ("attempts", "duration", "1e999", "duration=inf"),
        ("attempts", "failures_before", "-3", "failures_before=-3"),
        ("attempts", "outcome", "'meh'", "outcome='meh'"),
        # counts no rows back, which would size a model (issue 28)
        ("attempts", "failures_before", str(2**63 - 1), f"failures_before={2**63 - 1}"),
        ("attempts", "seq", str(2**63 - 1), f"seq={2**63 - 1}"),
        ("attempts", "failures_before", "1", "failures_before=1"),
    ],
)
def test_an_impossible_row_is_refused_with_the_path_and_the_row(
    tmp_path, table, column, value, shown
):
    path = tmp_path / "s.db"
    filled(path, 20)
    raw = sqlite3.connect(path)
    raw.execute("PRAGMA ignore_check_constraints = ON")
    raw.execute(f"UPDATE {table} SET {column} = {value} WHERE id IN (5, 9)")
    raw.commit()
    raw.close()
    with pytest.raises(ValueError) as caught:
        ModelStore(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: damaged model store: {table} row 5 is impossible")
    assert shown in message


@pytest.mark.parametrize("cut", [0.01, 0.1, 0.5])
def test_a_cut_off_store_is_refused_at_open(tmp_path, cut):
    path = tmp_path / "s.db"
    filled(path)
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * (1 - cut))])
    with pytest.raises(ValueError, match=f"^{path}: "), ModelStore(path) as store:
        store.trials()  # a store that opens must read whole


def test_a_store_with_random_bytes_overwritten_is_refused_or_reads_whole(tmp_path):
    overwrite_and_open(tmp_path, cases=20, seed=15)


@pytest.mark.fuzz
def test_hundreds_of_damaged_stores(tmp_path):
    overwrite_and_open(tmp_path, cases=400, seed=1506)


def overwrite_and_open(tmp_path, cases: int, seed: int) -> None:
    rng = random.Random(seed)
    for case in range(cases):
        path = tmp_path / f"s{case}.db"
        filled(path, 100)
        data = bytearray(path.read_bytes())
        for _ in range(rng.randint(1, 20)):
            data[rng.randrange(100, len(data))] = rng.randrange(256)
        path.write_bytes(bytes(data))
        try:
            store = ModelStore(path)
        except ValueError as exc:
            assert str(exc).startswith(f"{path}: ")
            continue
        with store:  # what opens reads, or names the damage it meets
            try:
                store.trials()
                store.system_attempts("manipulator", "manipulator.dock")
            except ValueError as exc:
                assert str(exc).startswith(f"{path}: damaged model store: ")


def test_run_ids_count_runs_and_skip_the_excluded_prefix():
    with ModelStore() as store:
        store.record_trials([trial(["success"], [1.0], run_id="calibration:x")])
        assert store.new_run_id("square", not_counting="calibration:") == "square#1"
        assert store.new_run_id("square", not_counting="calibration:") == "square#2"
        store.record_trials([trial(["success"], [1.0], run_id="square#3")])
        assert store.new_run_id("square", not_counting="calibration:") == "square#4"


def _take_ids(path: str, n: int) -> list[str]:
    with ModelStore(path) as store:
        return [store.new_run_id("square") for _ in range(n)]


def test_run_ids_are_unique_across_processes(tmp_path):
    path = str(tmp_path / "s.db")
    ModelStore(path).close()
    with multiprocessing.get_context("fork").Pool(4) as pool:
        taken = pool.starmap(_take_ids, [(path, 15)] * 4)
    ids = [i for batch in taken for i in batch]
    assert len(ids) == len(set(ids)) == 60
    assert set(ids) == {f"square#{k}" for k in range(1, 61)}


def test_a_version_2_store_gets_the_runs_table_and_keeps_its_ids(tmp_path):
    path = tmp_path / "old.db"
    filled(path, 3)
    raw = sqlite3.connect(path)
    raw.execute("DROP TABLE runs")
    raw.execute("PRAGMA user_version = 2")
    raw.commit()
    raw.close()
    with ModelStore(path) as store:
        assert store.new_run_id("r") == "r#4"  # r0, r1, r2 are runs already
