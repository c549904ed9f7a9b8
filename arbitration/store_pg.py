"""The model store's PostgreSQL backend, for a fleet: many consoles, runs
and sweep workers on one database (`--store postgresql://...`).

`PostgresDatabase` is the layer beneath `arbitration.store.ModelStore` that
knows PostgreSQL, through psycopg 3 (imported only when a URL is opened).
What it guarantees, beyond what the SQLite backend does:

- Trials are immutable rows, appended with a client-made id (`uid`, a UUID
  the store makes before the first try), `INSERT ... ON CONFLICT DO
  NOTHING`: a write retried after a lost connection (whose COMMIT may or
  may not have landed) cannot record a trial twice. The order is the
  server's (an identity column), the one order every reader sees.
- Every transaction is short and is retried, whole, on a serialization
  failure, a deadlock or a lost connection (reconnecting) until the
  store's timeout; then the write fails with `StoreUnavailable`, saying so.
- Writers take turns, as SQLite's do: every write transaction holds one
  transaction-scoped advisory lock from its first statement to its COMMIT
  (a write is a few inserts: milliseconds). So the server's order of trials
  is the order of commits (a reader never sees a later id before an earlier
  one), a task's segments are adjacent, and the look-then-write
  transactions (the calibration imported once, a new run id) cannot race:
  of many first runs at once one imports and the others find its rows.
  Nothing is read-modified-written: the models' sums are made by the
  client from the immutable rows.
- Another writer's commit is noticed as SQLite's `data_version` notices
  it: every write transaction sends `NOTIFY` with its writer's token,
  delivered only at commit; a store counts the notifications of others.
- A database holds only what the store makes: at open, its schema (the
  connection's current schema, `public` by default) must hold exactly the
  tables, indexes, sequences and constraints the store's DDL makes, read
  off a probe made of the same DDL among the session's temporary tables
  and rolled back, with no trigger, rule, policy, view or function; every
  write checks the objects again.
- The schema version is a row of `store_meta` (with the application id),
  as `PRAGMA user_version` is for a file.
"""

from __future__ import annotations

import functools
import re
import time
import uuid
from collections.abc import Callable
from contextlib import suppress
from typing import Any, TypeVar

from arbitration.store_errors import StoreError
from arbitration.store_sqlite import (
    APPLICATION_ID,
    PARAMS_QUERY,
    SCHEMA_VERSION,
    check_params,
    check_version,
)

_T = TypeVar("_T")

CHANNEL = "slat_store"  # NOTIFY channel of commits
# advisory lock keys (pg_advisory_xact_lock): the schema's creation, and
# every write transaction (writers take turns, as on SQLite)
LOCK_SCHEMA = APPLICATION_ID * 16 + 1
LOCK_WRITE = APPLICATION_ID * 16 + 2
RETRY_PAUSE = (0.005, 0.5)  # the first and the longest pause between tries, seconds

_FINITE = "{0} >= 0 AND {0} < 1e308"
SCHEMA = (
    f"""
    CREATE TABLE trials (
        id          BIGINT  GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
        uid         UUID    NOT NULL UNIQUE,
        run_id      TEXT    NOT NULL,
        node        TEXT,
        params      TEXT,
        agent       TEXT    NOT NULL,
        skill       TEXT    NOT NULL,
        operator    TEXT,
        completed   INTEGER NOT NULL CHECK (completed IN (0, 1)),
        prediction  DOUBLE PRECISION CHECK (prediction IS NULL OR ({_FINITE.format("prediction")})),
        duration    DOUBLE PRECISION NOT NULL CHECK ({_FINITE.format("duration")}),
        t_start     DOUBLE PRECISION NOT NULL CHECK ({_FINITE.format("t_start")}),
        team        TEXT
    )
    """,
    f"""
    CREATE TABLE attempts (
        id              BIGINT  GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
        trial_id        BIGINT  NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        seq             INTEGER NOT NULL CHECK (seq >= 0),
        failures_before INTEGER NOT NULL CHECK (failures_before = seq),
        outcome         TEXT    NOT NULL
                        CHECK (outcome IN ('success', 'failure', 'catastrophic')),
        duration        DOUBLE PRECISION NOT NULL CHECK ({_FINITE.format("duration")}),
        t_start         DOUBLE PRECISION NOT NULL CHECK ({_FINITE.format("t_start")}),
        UNIQUE (trial_id, seq)
    )
    """,
    "CREATE INDEX trials_by_skill ON trials (agent, skill, operator, id)",
    "CREATE INDEX trials_by_operator ON trials (operator)",
    "CREATE INDEX trials_by_run ON trials (run_id)",
    "CREATE TABLE runs (run_id TEXT PRIMARY KEY)",
    """
    CREATE TABLE store_meta (
        application_id BIGINT  NOT NULL,
        schema_version INTEGER NOT NULL
    )
    """,
)
MIGRATIONS: dict[int, tuple[str, ...]] = {}  # version -> statements to the next (none yet)

# What the current schema holds, one (kind, table, name, definition) a row:
# relations, columns, constraints, indexes, and anything that would run on
# our reads or writes (triggers, rules, policies, functions).
_OBJECTS = r"""
SELECT 'relation:' || c.relkind::text, '', c.relname::text, '' FROM pg_class AS c
 WHERE c.relnamespace = current_schema()::regnamespace
UNION ALL
SELECT 'column', c.relname::text, a.attname::text,
       format_type(a.atttypid, a.atttypmod) || CASE WHEN a.attnotnull THEN ' not null' ELSE '' END
       || ' ' || a.attidentity::text || a.attgenerated::text
       || coalesce(' default ' || pg_get_expr(d.adbin, d.adrelid), '')
  FROM pg_attribute AS a JOIN pg_class AS c ON c.oid = a.attrelid
  LEFT JOIN pg_attrdef AS d ON d.adrelid = a.attrelid AND d.adnum = a.attnum
 WHERE c.relnamespace = current_schema()::regnamespace AND c.relkind = 'r'
   AND a.attnum > 0 AND NOT a.attisdropped
UNION ALL
SELECT 'constraint', c.relname::text, k.conname::text,
       pg_get_constraintdef(k.oid) || CASE WHEN k.convalidated THEN '' ELSE ' not valid' END
  FROM pg_constraint AS k JOIN pg_class AS c ON c.oid = k.conrelid
 WHERE c.relnamespace = current_schema()::regnamespace
UNION ALL
SELECT 'index', c.relname::text, i.relname::text,
       regexp_replace(pg_get_indexdef(i.oid), ' ON \S+ ', ' ON ')
  FROM pg_index AS x JOIN pg_class AS i ON i.oid = x.indexrelid
  JOIN pg_class AS c ON c.oid = x.indrelid
 WHERE c.relnamespace = current_schema()::regnamespace
UNION ALL
SELECT 'trigger', c.relname::text, t.tgname::text, '' FROM pg_trigger AS t
  JOIN pg_class AS c ON c.oid = t.tgrelid
 WHERE c.relnamespace = current_schema()::regnamespace AND NOT t.tgisinternal
UNION ALL
SELECT 'rule', c.relname::text, r.rulename::text, '' FROM pg_rewrite AS r
  JOIN pg_class AS c ON c.oid = r.ev_class
 WHERE c.relnamespace = current_schema()::regnamespace
UNION ALL
SELECT 'policy', c.relname::text, p.polname::text, '' FROM pg_policy AS p
  JOIN pg_class AS c ON c.oid = p.polrelid
 WHERE c.relnamespace = current_schema()::regnamespace
UNION ALL
SELECT 'row security', c.relname::text, '', '' FROM pg_class AS c
 WHERE c.relnamespace = current_schema()::regnamespace AND c.relrowsecurity
UNION ALL
SELECT 'function', '', p.proname::text, '' FROM pg_proc AS p
 WHERE p.pronamespace = current_schema()::regnamespace
UNION ALL
SELECT 'type', '', t.typname::text, '' FROM pg_type AS t
 WHERE t.typnamespace = current_schema()::regnamespace AND t.typtype NOT IN ('c', 'b')
"""
# the cheap check of every write: what could run on it, and the relations
_WRITE_OBJECTS = _OBJECTS.split("UNION ALL")
_WRITE_CHECK = "UNION ALL".join(
    part for part in _WRITE_OBJECTS if "'column'" not in part and "'index'" not in part
)
# A trial's attempts are its seq 0..n-1 (failures_before == seq is a CHECK).
_IMPOSSIBLE_ATTEMPTS = (
    "SELECT a.id, a.seq, a.failures_before FROM attempts AS a WHERE a.seq >="
    " (SELECT COUNT(*) FROM attempts AS b WHERE b.trial_id = a.trial_id) ORDER BY a.id LIMIT 1"
)

_KIND_NAMES = {
    "relation:r": "table", "relation:i": "index", "relation:S": "sequence",
    "relation:v": "view", "relation:m": "materialized view", "relation:f": "foreign table",
    "relation:p": "partitioned table", "relation:c": "composite type",
}


class StoreUnavailable(RuntimeError):
    """The database could not be reached (or a transaction kept failing)
    for the store's whole timeout: what was recorded before stays."""


def is_url(location: object) -> bool:
    return isinstance(location, str) and location.startswith(("postgresql://", "postgres://"))


# a URL's scheme (two characters at least: `C://` is a Windows path)
_SCHEME = re.compile(r"([A-Za-z][A-Za-z0-9+.-]+)://")


def check_scheme(location: object) -> None:
    """Refuse a URL of a scheme other than postgresql's (`mysql://`,
    `sqlite://`), which would otherwise be taken for a file path; named by
    its scheme alone, since a URL may hold a password."""
    found = _SCHEME.match(location) if isinstance(location, str) else None
    if found is not None and not is_url(location):
        raise StoreError(f"{found.group(1)}://...: not a store this executive opens (give a "
                         "file path, :memory: or a postgresql:// URL)")


def shown(url: str) -> str:
    """The URL as messages show it: without a password (in the user part
    or as a `password=` parameter)."""
    url = re.sub(r"^([a-z]+://[^:/@?]*):[^@/?]*@", r"\1:***@", url)
    return re.sub(r"([?&])password=[^&]*", r"\1password=***", url)


def in_schema(url: str, schema: str) -> str:
    """The URL with the connection's search path set to `schema` (kept
    with any other `options` the URL has): a store opened on it lives in
    that schema of the database."""
    from urllib.parse import parse_qsl, urlencode, urlsplit, urlunsplit

    parts = urlsplit(url)
    query = parse_qsl(parts.query, keep_blank_values=True)
    kept = [(k, v) for k, v in query if k != "options"]
    options = " ".join([*(v for k, v in query if k == "options"), f"-csearch_path={schema}"])
    return urlunsplit(parts._replace(query=urlencode([*kept, ("options", options)])))


def make_fresh_schema(url: str, schema: str) -> None:
    """Create `schema` in the database at `url`, empty: one left by a unit
    cut short is dropped first, with what it held (the unit runs again
    whole). `schema` must be a plain lower-case name."""
    if not re.fullmatch(r"[a-z_][a-z0-9_]{0,62}", schema):
        raise ValueError(f"not a plain schema name: {schema!r}")
    import psycopg

    try:
        with (
            psycopg.connect(url, autocommit=True, connect_timeout=10) as raw,
            raw.transaction(),
        ):
            raw.execute(f"DROP SCHEMA IF EXISTS {schema} CASCADE")
            raw.execute(f"CREATE SCHEMA {schema}")
    except psycopg.Error as e:
        raise StoreError(f"{shown(url)}: cannot make the schema {schema}: {_said(e)}") from None


class _Conn:
    """The connection as ModelStore's SQL sees it: `?` parameters, as the
    sqlite3 module takes them."""

    def __init__(self, raw: Any):
        self.raw = raw

    def execute(self, sql: str, params: Any = ()) -> Any:
        return self.raw.execute(sql.replace("?", "%s"), params)


class PostgresDatabase:
    """One psycopg connection (autocommit, transactions explicit) to a
    database; the caller (ModelStore) serialises calls with its lock."""

    kind = "postgresql"
    in_memory = False

    def __init__(self, url: str, timeout: float):
        try:
            import psycopg
        except ImportError:
            raise StoreError(
                f"{shown(url)}: a PostgreSQL store needs the psycopg driver: "
                "pip install 'sliding-autonomy[postgres]'"
            ) from None
        self._psycopg = psycopg
        self.url = url
        self.path = self.location = shown(url)
        self.timeout = timeout
        self.token = uuid.uuid4().hex  # this store's NOTIFY payload
        self._others = 0  # commits by others, noticed
        self.raw: Any = None
        self._connect(first=True)
        try:
            self._retrying(self._open, "open")
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------ connecting

    def _connect(self, first: bool = False) -> None:
        psycopg = self._psycopg
        try:
            raw = psycopg.connect(self.url, autocommit=True, connect_timeout=10)
        except psycopg.ProgrammingError as e:  # a malformed URL
            raise StoreError(f"{self.location}: not a PostgreSQL URL: {e}") from None
        except psycopg.OperationalError as e:
            if first:
                raise StoreError(
                    f"{self.location}: cannot open the model store: {_said(e)}"
                ) from None
            raise
        raw.add_notify_handler(self._notified)
        raw.execute(f"LISTEN {CHANNEL}")
        self.raw = raw
        self._others += 1  # a new session: whatever happened meanwhile, read anew

    def _notified(self, notify: Any) -> None:
        if notify.channel == CHANNEL and notify.payload != self.token:
            self._others += 1

    def connection(self) -> Any:
        if self.raw is None:
            raise StoreError(f"the model store {self.location!r} is closed")
        return self.raw

    # ---------------------------------------------------------------- opening

    def _open(self, conn: _Conn) -> None:
        conn.execute("BEGIN")
        try:
            # one creator at a time; the others find its schema made
            conn.execute("SELECT pg_advisory_xact_lock(?)", (LOCK_SCHEMA,))
            objects = self._objects(conn)
            if not objects:
                for statement in SCHEMA:
                    conn.execute(statement)
                conn.execute(
                    "INSERT INTO store_meta (application_id, schema_version) VALUES (?, ?)",
                    (APPLICATION_ID, SCHEMA_VERSION),
                )
            else:
                version = self._check_header(conn, objects)
                for old in range(version, SCHEMA_VERSION):
                    for statement in MIGRATIONS[old]:
                        conn.execute(statement)
                    conn.execute("UPDATE store_meta SET schema_version = ?", (old + 1,))
                self.check_schema(conn)
                self._check_rows(conn)
            conn.execute("COMMIT")
        except BaseException:
            self._rollback()
            raise

    def _objects(self, conn: _Conn, query: str = _OBJECTS) -> set[tuple[str, str, str, str]]:
        return {tuple(r) for r in conn.execute(query).fetchall()}

    def _check_header(self, conn: _Conn, objects: set[tuple[str, str, str, str]]) -> int:
        tables = sorted(name for kind, _, name, _ in objects if kind == "relation:r")
        if "store_meta" not in tables:
            listed = ", ".join(tables[:5]) + (", ..." if len(tables) > 5 else "")
            raise StoreError(
                f"{self.location}: not a model store (a database of something else"
                + (f", with {listed}" if tables else "")
                + "); give an empty database or another schema"
            )
        rows = conn.execute("SELECT application_id, schema_version FROM store_meta").fetchall()
        if len(rows) != 1 or rows[0][0] != APPLICATION_ID:
            raise StoreError(f"{self.location}: not a model store (its store_meta is not ours)")
        version = rows[0][1]
        check_version(self.location, version, MIGRATIONS)
        return int(version)

    def check_schema(self, conn: _Conn, query: str = _OBJECTS) -> None:
        """Refuse a schema that is not exactly the one the store makes: an
        object it does not make (a trigger, a view, a function, a policy),
        one it lacks, or a table with other columns or constraints."""
        made = _made_objects(self.url, query)
        present = self._objects(conn, query)
        for kind, table, name, definition in sorted(present - made, key=_first_said):
            what = _KIND_NAMES.get(kind, kind)
            on = f" on {table}" if table else ""
            detail = f" ({definition})" if definition else ""
            raise StoreError(
                f"{self.location}: damaged model store: it holds a {what} {name!r}{on}{detail} "
                "the store does not make (a store holds its own tables, indexes and "
                "constraints only: no triggers, rules, policies, views or functions)"
            )
        for kind, table, name, definition in sorted(made - present, key=_first_said):
            what = _KIND_NAMES.get(kind, kind)
            on = f" of {table}" if table else ""
            raise StoreError(
                f"{self.location}: damaged model store: missing {what} {name!r}{on}"
                + (f" ({definition})" if definition else "")
            )

    def _check_rows(self, conn: _Conn) -> None:
        row = conn.execute(_IMPOSSIBLE_ATTEMPTS).fetchone()
        if row is not None:
            raise StoreError(
                f"{self.location}: damaged model store: attempts row {row[0]} is impossible "
                f"(seq={row[1]!r}, failures_before={row[2]!r})"
            )
        check_params(self.location, conn.execute(PARAMS_QUERY).fetchall())

    # ---------------------------------------------------------- transactions

    def _rollback(self) -> None:
        raw = self.raw
        if raw is not None and not raw.closed:
            with suppress(self._psycopg.Error):
                raw.execute("ROLLBACK")

    def _retrying(self, attempt: Callable[[_Conn], _T], what: str) -> _T:
        """`attempt(conn)` (one whole transaction) until it succeeds: again
        after a serialization failure or a deadlock, and after a lost
        connection once connected anew, until the timeout."""
        psycopg = self._psycopg
        errors = psycopg.errors
        deadline = time.monotonic() + self.timeout
        pause = RETRY_PAUSE[0]
        while True:
            try:
                if self.raw is None or self.raw.closed:
                    if self.raw is None and what != "open":
                        raise StoreError(f"the model store {self.location!r} is closed")
                    self._connect()
                return attempt(_Conn(self.raw))
            except (errors.SerializationFailure, errors.DeadlockDetected) as e:
                self._rollback()
                error: Exception = e
            except psycopg.OperationalError as e:
                if isinstance(e, errors.QueryCanceled | errors.LockNotAvailable):
                    self._rollback()
                elif self.raw is not None:
                    with suppress(psycopg.Error):
                        self.raw.close()
                error = e
            except psycopg.DatabaseError as e:
                self._rollback()
                raise StoreError(f"{self.location}: the model store refused a {what}: "
                                 f"{_said(e)}") from None
            except BaseException:
                self._rollback()
                raise
            if time.monotonic() + pause > deadline:
                raise StoreUnavailable(
                    f"{self.location}: the model store could not be reached for "
                    f"{self.timeout:g} s ({what}): {_said(error)}"
                ) from None
            time.sleep(pause)
            pause = min(pause * 2, RETRY_PAUSE[1])

    def write(self, body: Callable[[Any], _T]) -> _T:
        """`body(conn)` in one short write transaction, retried whole (the
        body must be safe to run again: trials carry their client-made ids);
        every write holds the writers' advisory lock."""

        def attempt(conn: _Conn) -> _T:
            conn.execute("BEGIN")
            try:
                conn.execute("SELECT pg_advisory_xact_lock(?)", (LOCK_WRITE,))
                self.check_schema(conn, _WRITE_CHECK)
                result = body(conn)
                conn.execute("SELECT pg_notify(?, ?)", (CHANNEL, self.token))
                conn.execute("COMMIT")
                return result
            except BaseException:
                self._rollback()
                raise

        return self._retrying(attempt, "write")

    def read(self, body: Callable[[Any], _T]) -> _T:
        """`body(conn)` in one read transaction of one snapshot."""

        def attempt(conn: _Conn) -> _T:
            conn.execute("BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY")
            try:
                return body(conn)
            finally:
                self._rollback()

        return self._retrying(attempt, "read")

    def insert_trial(self, conn: _Conn, uid: str, values: tuple[Any, ...]) -> int:
        """A trial row, or the one a try before this one committed (the same
        client-made id); its id."""
        row = conn.execute(
            "INSERT INTO trials (uid, run_id, node, params, agent, skill, operator, completed,"
            " prediction, duration, t_start, team) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"
            " ON CONFLICT (uid) DO NOTHING RETURNING id",
            (uid, *values),
        ).fetchone()
        if row is None:
            row = conn.execute("SELECT id FROM trials WHERE uid = ?", (uid,)).fetchone()
        return int(row[0])

    def insert_attempt(self, conn: _Conn, values: tuple[Any, ...]) -> None:
        conn.execute(
            "INSERT INTO attempts (trial_id, seq, failures_before, outcome, duration, t_start)"
            " VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (trial_id, seq) DO NOTHING",
            values,
        )

    def data_version(self) -> int:
        """Changes when another store commits (a NOTIFY not of our token)
        and when the connection was made anew; never for our own commits.
        One round trip: the server delivers the notifications pending for
        this session before it answers, and a commit's are pending before
        its COMMIT returns, so a commit another process has finished is
        noticed here as SQLite's `data_version` notices it."""
        raw = self.connection()
        if raw.closed:
            return self._others + 1
        try:
            raw.execute("SELECT 1")  # the handler counts what arrives with it
        except self._psycopg.OperationalError:
            with suppress(self._psycopg.Error):
                raw.close()
            return self._others + 1  # lost: the next read connects anew
        return self._others

    def integrity_check(self) -> str:
        """The open's checks again (the schema's objects, every attempt's
        seq, every params text): "ok", or the first problem found."""

        def check(conn: _Conn) -> str:
            try:
                self.check_schema(conn)
                self._check_rows(conn)
            except ValueError as e:
                return str(e)
            return "ok"

        return self.read(check)

    def close(self) -> None:
        if self.raw is not None:
            with suppress(self._psycopg.Error):
                self.raw.close()
            self.raw = None


_RANK = ("relation", "trigger", "rule", "policy", "row security", "function", "type", "index",
         "constraint", "column")  # fmt: skip


def _first_said(row: tuple[str, str, str, str]) -> tuple[int, bool, tuple[str, str, str, str]]:
    """The order differences are named in: whole objects before their parts
    (a foreign table before its columns, a table before its indexes)."""
    return _RANK.index(row[0].split(":")[0]), row[0] != "relation:r", row


def _said(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


@functools.cache
def _made_objects(url: str, query: str) -> frozenset[tuple[str, str, str, str]]:
    """What the store's DDL makes, read off a probe made with it among the
    session's temporary tables (`pg_temp`: no privilege beyond a session's
    own) in a transaction that is rolled back, so the DDL is the one place
    that says what a store holds, on the server's own version."""
    import psycopg

    with psycopg.connect(url, autocommit=True, connect_timeout=10) as raw:
        conn = _Conn(raw)
        conn.execute("BEGIN")
        try:
            conn.execute("SET LOCAL search_path = pg_temp")
            for statement in SCHEMA:
                conn.execute(statement)
            probe = conn.execute("SELECT current_schema()").fetchone()[0]
            rows = conn.execute(query).fetchall()
        finally:
            conn.execute("ROLLBACK")
    qualified = re.compile(rf"\b(?:{re.escape(probe)}|pg_temp)\.")
    made = set()
    for kind, table, name, definition in rows:
        kind, table, name, definition = (qualified.sub("", str(v))
                                         for v in (kind, table, name, definition))  # fmt: skip
        made.add((kind, table, name, definition))
    return frozenset(made)
