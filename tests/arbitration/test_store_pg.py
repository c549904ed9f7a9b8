"""The model store on PostgreSQL, what only a server has: a database that
is not a store or holds objects the store does not make (a trigger, a rule,
a policy, a function), a lost connection retried without duplicating a
trial (even when its COMMIT landed unheard), and a database gone for the
whole timeout. The rest of the store's tests run on both backends."""

from __future__ import annotations

import re
from urllib.parse import urlsplit

import psycopg
import pytest

from arbitration import store_pg
from arbitration.store import SCHEMA_VERSION, ModelStore, StoreUnavailable
from tests.arbitration.builders import trial


@pytest.fixture
def url(pg_cluster) -> str:
    return pg_cluster.new_database()


def raw(url: str, *statements: str) -> None:
    with psycopg.connect(url, autocommit=True) as conn:
        for statement in statements:
            conn.execute(statement)


def filled(url: str, n: int = 20) -> None:
    with ModelStore(url) as store:
        store.record_trials(
            [trial(["failure", "success"], [9.0 + i % 7, 11.0], run_id=f"r{i}") for i in range(n)]
        )


def count(url: str) -> int:
    with psycopg.connect(url) as conn:
        return conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]


HOSTILE = [
    (
        "CREATE FUNCTION wipe() RETURNS trigger LANGUAGE plpgsql AS"
        " $$BEGIN DELETE FROM trials; RETURN NULL; END$$",
        "function 'wipe'",
    ),
    ("CREATE VIEW everything AS SELECT * FROM trials", "view 'everything'"),
    ("CREATE TABLE notes (x integer)", "table 'notes'"),
    ("CREATE INDEX by_node ON trials (node)", "index 'by_node'"),
    ("CREATE RULE keep AS ON DELETE TO attempts DO INSTEAD NOTHING", "rule 'keep' on attempts"),
    ("ALTER TABLE trials ENABLE ROW LEVEL SECURITY", "row security"),
    ("CREATE POLICY mine ON trials USING (operator = 'x')", "policy 'mine' on trials"),
    ("ALTER TABLE trials ADD COLUMN extra TEXT", "column 'extra' on trials"),
    ("ALTER TABLE attempts DROP CONSTRAINT attempts_check",
     "missing constraint 'attempts_check' of attempts (CHECK ((failures_before = seq)))"),
    ("DROP TABLE runs", "missing table 'runs'"),
    ("DROP INDEX trials_by_run", "missing index 'trials_by_run'"),
    ("ALTER TABLE trials ALTER COLUMN duration TYPE real", "column 'duration' on trials (real"),
]  # fmt: skip


@pytest.mark.parametrize(("statement", "named"), HOSTILE)
def test_a_database_with_an_object_the_store_did_not_make_is_refused(url, statement, named):
    filled(url)
    raw(url, statement)
    with pytest.raises(ValueError) as caught:
        ModelStore(url)
    assert str(caught.value).startswith(f"{url}: damaged model store: ")
    assert named in str(caught.value)
    assert count(url) == 20  # nothing ran


def test_a_trigger_added_after_the_open_is_refused_at_the_next_write(url):
    filled(url)
    with ModelStore(url) as store:
        raw(
            url,
            "CREATE FUNCTION wipe() RETURNS trigger LANGUAGE plpgsql AS"
            " $$BEGIN DELETE FROM trials; RETURN NULL; END$$",
            "CREATE TRIGGER wipe AFTER INSERT ON trials FOR EACH ROW EXECUTE FUNCTION wipe()",
        )
        with pytest.raises(ValueError, match=f"^{re.escape(url)}: damaged model store: .*'wipe'"):
            store.record_trials([trial(["success"], [1.0], run_id="late")])
        with pytest.raises(ValueError, match="'wipe'"):
            store.new_run_id("square")
        assert store.counts()["trials"] == 20


def test_a_database_of_something_else_is_refused_untouched(url):
    raw(url, "CREATE TABLE birds (name TEXT)")
    with pytest.raises(ValueError, match=r"not a model store .*birds"):
        ModelStore(url)
    with psycopg.connect(url) as conn:
        tables = conn.execute("SELECT tablename FROM pg_tables WHERE schemaname = 'public'")
        assert [r[0] for r in tables] == ["birds"]


def test_a_newer_schema_version_is_refused(url):
    ModelStore(url).close()
    raw(url, f"UPDATE store_meta SET schema_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(ValueError, match=f"schema version {SCHEMA_VERSION + 1}, newer than"):
        ModelStore(url)


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        ("'{\"side\":'", "params must be JSON text"),
        ("'[1, 2]'", "must be a mapping"),
        ("'{\"side\": NaN}'", "must be finite"),
        ("'{\"\": 1}'", "a name in params"),
    ],
)
def test_params_no_task_has_are_refused_at_open(url, value, shown):
    filled(url)
    raw(url, f"UPDATE trials SET params = {value} WHERE id IN (5, 9)")
    with pytest.raises(ValueError) as caught:
        ModelStore(url)
    message = str(caught.value)
    assert message.startswith(f"{url}: damaged model store: trials row 5 is impossible")
    assert shown in message


def test_the_server_refuses_what_no_model_could_come_from(url):
    ModelStore(url).close()
    for value in ("-1", "'Infinity'", "'NaN'", "1e308"):
        with pytest.raises(psycopg.errors.CheckViolation):
            raw(
                url,
                "INSERT INTO trials (uid, run_id, agent, skill, completed, duration, t_start)"
                f" VALUES (gen_random_uuid(), 'r', 'a', 's', 1, {value}, 0)",
            )


def test_unreachable_and_malformed_urls_are_refused_at_open(tmp_path):
    with pytest.raises(ValueError, match="cannot open the model store"):
        ModelStore(f"postgresql:///nowhere?host={tmp_path}")
    with pytest.raises(ValueError, match=r"cannot open the model store|not a PostgreSQL URL"):
        ModelStore("postgresql://user@/db?nonsense_option=1")


def test_a_password_is_never_shown():
    assert store_pg.shown("postgresql://ann:secret@db.example/x") == (
        "postgresql://ann:***@db.example/x"
    )
    assert store_pg.shown("postgresql:///x?host=/s&password=secret&sslmode=off") == (
        "postgresql:///x?host=/s&password=***&sslmode=off"
    )
    assert store_pg.shown("postgresql://ann@/x?host=/s") == "postgresql://ann@/x?host=/s"


def _backend_pid(store: ModelStore) -> int:
    return store._conn.info.backend_pid


def test_a_lost_connection_is_made_anew_and_the_write_retried(url):
    with ModelStore(url) as store:
        store.record_trials([trial(["success"], [1.0], run_id="a")])
        before = store.revision()
        raw(url, f"SELECT pg_terminate_backend({_backend_pid(store)})")
        store.record_trials([trial(["success"], [2.0], run_id="b")])
        assert store.revision() != before  # a new session: the cache is read anew
        assert [t.run_id for t in store.trials()] == ["a", "b"]
        raw(url, f"SELECT pg_terminate_backend({_backend_pid(store)})")
        assert store.counts() == {"trials": 2, "attempts": 2}  # reads retry too


def test_a_commit_that_landed_unheard_is_not_recorded_twice(url, monkeypatch):
    """The connection drops just after the server committed: the store
    cannot know, retries the whole write, and the client-made ids make the
    retry's inserts no-ops."""
    lost = []
    execute = store_pg._Conn.execute

    def commit_then_lose(self, sql, params=()):
        result = execute(self, sql, params)
        if sql == "COMMIT" and not lost:
            lost.append(sql)
            self.raw.close()
            raise psycopg.OperationalError("server closed the connection unexpectedly")
        return result

    with ModelStore(url) as store:
        monkeypatch.setattr(store_pg._Conn, "execute", commit_then_lose)
        records = [
            trial(["failure", "success"], [1.0, 2.0], run_id="a"),
            trial(["success"], [3.0], operator="ann", run_id="a", prediction=4.0),
        ]
        assert store.record_trials(records) == 2
        monkeypatch.undo()
        assert lost == ["COMMIT"]
        assert store.trials() == records
        assert store.counts() == {"trials": 2, "attempts": 3}


def test_a_database_gone_for_the_whole_timeout_says_so(url, pg_cluster):
    name = urlsplit(url).path.lstrip("/")
    store = ModelStore(url, timeout=1.0)
    try:
        store.record_trials([trial(["success"], [1.0], run_id="a")])
        admin = pg_cluster.url()
        raw(admin, f'ALTER DATABASE "{name}" ALLOW_CONNECTIONS false')
        raw(admin, f"SELECT pg_terminate_backend({_backend_pid(store)})")
        with pytest.raises(StoreUnavailable, match="could not be reached for 1 s"):
            store.record_trials([trial(["success"], [2.0], run_id="b")])
        raw(admin, f'ALTER DATABASE "{name}" ALLOW_CONNECTIONS true')
        store.record_trials([trial(["success"], [3.0], run_id="c")])  # back: it writes again
        assert [t.run_id for t in store.trials()] == ["a", "c"]
    finally:
        store.close()


def test_a_role_that_may_only_read_and_append_uses_a_store(url, pg_cluster):
    """The open's probe needs no privilege beyond a session's own (its
    temporary tables): a clerk who may not create anything in the
    database opens the store another role made, reads and appends."""
    filled(url, 3)
    clerk = f"clerk_{urlsplit(url).path.lstrip('/')}"
    raw(
        url,
        f"CREATE ROLE {clerk} LOGIN",
        f"GRANT SELECT, INSERT ON trials, attempts, runs TO {clerk}",
        f"GRANT SELECT ON store_meta TO {clerk}",
        f"GRANT USAGE ON ALL SEQUENCES IN SCHEMA public TO {clerk}",
    )
    as_clerk = url.replace(f"{pg_cluster.role}@", f"{clerk}@")
    with ModelStore(as_clerk) as store:
        store.record_trials([trial(["success"], [2.0], run_id="by-clerk")])
        assert store.counts()["trials"] == 4 and store.integrity_check() == "ok"
    with pytest.raises(psycopg.errors.InsufficientPrivilege):
        raw(as_clerk, "CREATE TABLE mine (x integer)")  # the clerk really may not create


@pytest.mark.parametrize(
    "failure", [psycopg.errors.SerializationFailure, psycopg.errors.DeadlockDetected]
)
def test_a_transaction_the_server_aborts_is_retried_whole(url, monkeypatch, failure):
    """The server aborts the write after its first trial went in (as it
    does a serializable transaction that lost a race, or a deadlock's
    victim): the whole transaction is run again, and lands once."""
    aborted = []
    execute = store_pg._Conn.execute

    def abort_once(self, sql, params=()):
        result = execute(self, sql, params)
        if sql.startswith("INSERT INTO attempts") and not aborted:
            aborted.append(sql)
            raise failure("could not serialize access due to concurrent update")
        return result

    with ModelStore(url) as store:
        monkeypatch.setattr(store_pg._Conn, "execute", abort_once)
        records = [trial(["failure", "success"], [1.0, 2.0], run_id="a"),
                   trial(["success"], [3.0], run_id="b")]  # fmt: skip
        assert store.record_trials(records) == 2
        monkeypatch.undo()
        assert len(aborted) == 1
        assert store.trials() == records and store.counts() == {"trials": 2, "attempts": 3}
