"""A damaged store is refused at open with its path and the first bad row
(a cut-off file, rows written around the CHECK constraints), and run ids
come from a write transaction: unique across processes."""

from __future__ import annotations

import multiprocessing
import random
import sqlite3
import time
from contextlib import suppress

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


def test_run_ids_are_unique_across_processes(locate):
    path = locate("s.db")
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
    raw.execute("ALTER TABLE trials DROP COLUMN team")  # version 3 added it
    raw.execute("PRAGMA user_version = 2")
    raw.commit()
    raw.close()
    with ModelStore(path) as store:
        assert store.new_run_id("r") == "r#4"  # r0, r1, r2 are runs already
        assert [team for _, team in store.dump()[0]] == [None, None, None]  # made before teams


# ------------------------------------------- hostile schema objects (issue 28)

HOSTILE_OBJECTS = [
    # (what the file gets, the object the refusal names)
    ("CREATE TRIGGER wipe AFTER INSERT ON trials BEGIN DELETE FROM trials; END", "trigger 'wipe'"),
    ("CREATE TRIGGER keep BEFORE DELETE ON attempts BEGIN SELECT RAISE(IGNORE); END",
     "trigger 'keep'"),
    ("CREATE VIEW everything AS SELECT * FROM trials", "view 'everything'"),
    ("CREATE TABLE notes (x)", "table 'notes'"),
    ("CREATE INDEX by_node ON trials (node)", "index 'by_node'"),
    ("DROP TABLE runs", "missing table 'runs'"),
    ("DROP INDEX trials_by_run", "missing index 'trials_by_run'"),
    ("ALTER TABLE trials ADD COLUMN extra TEXT", "table 'trials' has columns"),
    ("ALTER TABLE attempts DROP COLUMN t_start", "table 'attempts' has columns"),
]  # fmt: skip


@pytest.mark.parametrize(("statement", "named"), HOSTILE_OBJECTS)
def test_a_store_with_a_schema_object_it_did_not_make_is_refused_untouched(
    tmp_path, statement, named
):
    path = tmp_path / "s.db"
    filled(path, 20)
    raw = sqlite3.connect(path)
    raw.execute(statement)
    raw.commit()
    raw.close()
    before = path.read_bytes()
    with pytest.raises(ValueError) as caught:
        ModelStore(path)
    assert str(caught.value).startswith(f"{path}: damaged model store: ")
    assert named in str(caught.value)
    assert path.read_bytes() == before  # nothing ran, nothing was written


def test_an_old_store_with_a_trigger_is_refused_before_its_migration(tmp_path):
    path = tmp_path / "old.db"
    filled(path, 5)
    raw = sqlite3.connect(path)
    raw.execute("DROP TABLE runs")
    raw.execute("CREATE TRIGGER wipe AFTER INSERT ON trials BEGIN DELETE FROM trials; END")
    raw.execute("PRAGMA user_version = 2")
    raw.commit()
    raw.close()
    with pytest.raises(ValueError, match="trigger 'wipe'"):
        ModelStore(path)
    raw = sqlite3.connect(path)
    assert raw.execute("SELECT COUNT(*) FROM trials").fetchone()[0] == 5
    raw.close()


DEEP = "[" * 100_000 + "]" * 100_000


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        ("'{\"side\":'", "params must be JSON text"),
        ("'[1, 2]'", "must be a mapping"),
        ("'{\"side\": [1]}'", "must be a bool, number or string"),
        ("'{\"side\": NaN}'", "must be finite"),
        ("'{\"side\": 1e999}'", "must be finite"),
        ("'{\"\": 1}'", "a name in params"),
        (f"'{DEEP}'", "not nested"),
        ("'{\"side\": " + "9" * 5000 + "}'", "params must be JSON text"),
        ("7", "params"),
        ("x'7b7d'", "params"),
    ],
)
def test_params_no_task_has_are_refused_at_open(tmp_path, value, shown):
    path = tmp_path / "s.db"
    filled(path, 20)
    raw = sqlite3.connect(path)
    raw.execute(f"UPDATE trials SET params = {value} WHERE id IN (5, 9)")
    raw.commit()
    raw.close()
    with pytest.raises(ValueError) as caught:
        ModelStore(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: damaged model store: trials row 5 is impossible")
    assert shown in message
    assert len(message) < 400  # the refusal shows the text cut short


@pytest.mark.parametrize(
    ("table", "column", "value"),
    [
        ("trials", "duration", "1.7976931348623157e308"),
        ("trials", "t_start", "9223372036854775807e300"),
        ("trials", "operator", "x'00ff'"),
        ("trials", "node", "x'31'"),
        ("trials", "agent", "x'6d'"),
        ("attempts", "seq", "-1"),
        ("attempts", "seq", "'zero'"),
        ("attempts", "failures_before", "1.5"),
        ("attempts", "t_start", "-1e-300"),
    ],
)
def test_extreme_values_are_refused_at_open(tmp_path, table, column, value):
    path = tmp_path / "s.db"
    filled(path, 20)
    raw = sqlite3.connect(path)
    raw.execute("PRAGMA ignore_check_constraints = ON")
    raw.execute(f"UPDATE {table} SET {column} = {value} WHERE id = 5")
    raw.commit()
    raw.close()
    refusal = f"^{path}: damaged model store: {table} row 5 is impossible"
    with pytest.raises(ValueError, match=refusal):
        ModelStore(path)


def test_hostile_stores_end_in_a_refusal_in_bounded_time(tmp_path):
    hostile_stores(tmp_path, cases=30, seed=28)


@pytest.mark.fuzz
def test_hundreds_of_hostile_stores(tmp_path):
    hostile_stores(tmp_path, cases=400, seed=2828)


HOSTILE_VALUES = [
    ("attempts", "failures_before", str(2**63 - 1)),
    ("attempts", "seq", str(2**62)),
    ("attempts", "failures_before", "seq + 1"),
    ("trials", "duration", "1e308 * 10"),
    ("trials", "params", "'{\"a\":'"),
    ("trials", "params", "'" + "[" * 5000 + "'"),
    ("trials", "operator", "x'ff'"),
]


def hostile_stores(tmp_path, cases: int, seed: int) -> None:
    """Each store gets a few hostile objects and values at random: every
    one is refused at open, naming the store, within a second."""
    rng = random.Random(seed)
    for case in range(cases):
        path = tmp_path / f"h{case}.db"
        filled(path, 30)
        raw = sqlite3.connect(path)
        raw.execute("PRAGMA ignore_check_constraints = ON")
        statements = []
        for table, column, value in rng.sample(HOSTILE_VALUES, rng.randint(0, 3)):
            row = rng.randint(1, 30)
            statements.append(f"UPDATE {table} SET {column} = {value} WHERE id = {row}")
        for statement, _ in rng.sample(HOSTILE_OBJECTS, rng.randint(0 if statements else 1, 2)):
            statements.append(statement)
        for statement in statements:
            with suppress(sqlite3.Error):  # two of them may clash (a dropped column twice)
                raw.execute(statement)
        raw.commit()
        raw.close()
        start = time.monotonic()
        with pytest.raises(ValueError) as caught:
            ModelStore(path).close()
        assert time.monotonic() - start < 1.0, statements
        assert str(caught.value).startswith(f"{path}: damaged model store: "), statements


def test_a_trigger_added_after_the_open_is_refused_at_the_next_write(tmp_path):
    path = tmp_path / "s.db"
    filled(path, 20)
    with ModelStore(path) as store:
        raw = sqlite3.connect(path)
        raw.execute("CREATE TRIGGER wipe AFTER INSERT ON trials BEGIN DELETE FROM trials; END")
        raw.commit()
        raw.close()
        with pytest.raises(ValueError, match=f"^{path}: damaged model store: .*trigger 'wipe'"):
            store.record_trials([trial(["success"], [1.0], run_id="late")])
        with pytest.raises(ValueError, match="trigger 'wipe'"):
            store.new_run_id("square")
        assert store.counts()["trials"] == 20


def test_a_copy_in_memory_writes_as_its_original():
    with ModelStore() as store:
        store.record_trials([trial(["success"], [1.0], run_id="a")])
        with store.copy_in_memory() as copy:
            copy.record_trials([trial(["success"], [2.0], run_id="b")])
            assert [t.run_id for t in copy.trials()] == ["a", "b"]
