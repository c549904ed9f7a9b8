"""The model store's SQLite backend: one file (or `:memory:`), the default.

`SqliteDatabase` is the layer beneath `arbitration.store.ModelStore` that
knows SQLite: opening a file, refusing one that is not a store of ours (its
header, its schema objects, impossible rows, SQLite's quick check), the
schema version (`PRAGMA user_version`) and its migrations, WAL mode and the
busy timeout, the write transaction (`BEGIN IMMEDIATE`, so writers take
turns), the read transaction (one snapshot) and `PRAGMA data_version`, which
changes when another connection commits. ModelStore's own SQL is the same
on both backends (`?` parameters); what differs is here and in
`arbitration.store_pg`.
"""

from __future__ import annotations

import functools
import os
import sqlite3
import time
from collections.abc import Callable, Iterable, Mapping
from contextlib import suppress
from pathlib import Path
from typing import Any, TypeVar

from arbitration import context
from arbitration.files import not_regular
from arbitration.store_errors import StoreError

SCHEMA_VERSION = 4
APPLICATION_ID = 0x534C4154  # "SLAT": marks an SQLite file as a model store

_T = TypeVar("_T")

_SCHEMA = (
    """
    CREATE TABLE trials (
        id          INTEGER PRIMARY KEY,
        run_id      TEXT    NOT NULL,
        node        TEXT,
        params      TEXT,   -- the task's parameters, arbitration.context's text; NULL: unknown
        agent       TEXT    NOT NULL,
        skill       TEXT    NOT NULL,
        operator    TEXT,
        completed   INTEGER NOT NULL CHECK (completed IN (0, 1)),
        prediction  REAL    CHECK (prediction IS NULL OR prediction >= 0),
        duration    REAL    NOT NULL CHECK (duration >= 0),
        t_start     REAL    NOT NULL CHECK (t_start >= 0),
        team        TEXT    -- the team the run was for; NULL: none said (calibration)
    )
    """,
    """
    CREATE TABLE attempts (
        id              INTEGER PRIMARY KEY,
        trial_id        INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
        seq             INTEGER NOT NULL CHECK (seq >= 0),
        failures_before INTEGER NOT NULL CHECK (failures_before >= 0),
        outcome         TEXT    NOT NULL
                        CHECK (outcome IN ('success', 'failure', 'catastrophic')),
        duration        REAL    NOT NULL CHECK (duration >= 0),
        t_start         REAL    NOT NULL CHECK (t_start >= 0),
        UNIQUE (trial_id, seq)
    )
    """,
    # system_attempts / human_history / first_trial_mean: by (agent, skill,
    # operator) in insertion order; attempts by their trial via UNIQUE above.
    "CREATE INDEX trials_by_skill ON trials (agent, skill, operator, id)",
    "CREATE INDEX trials_by_operator ON trials (operator)",
    "CREATE INDEX trials_by_run ON trials (run_id)",
    # every run id handed out by new_run_id, so two runs never share one
    "CREATE TABLE runs (run_id TEXT PRIMARY KEY)",
)
_TABLES = ("attempts", "trials")
_MIGRATIONS: dict[int, tuple[str, ...]] = {
    # version -> the statements that make it the next version
    1: ("ALTER TABLE trials ADD COLUMN params TEXT",),
    2: ("CREATE TABLE runs (run_id TEXT PRIMARY KEY)",),
    3: ("ALTER TABLE trials ADD COLUMN team TEXT",),
}
# The first row no model could come from, per table: what the CHECK
# constraints say, for a file written around them (or by another program).
_IMPOSSIBLE_ROWS = (
    (
        "trials",
        "SELECT id, duration, t_start, prediction, completed, typeof(operator),"
        " typeof(node), typeof(params), typeof(team) FROM trials WHERE NOT ("
        " typeof(duration) IN ('real', 'integer') AND duration >= 0 AND duration < 1e308"
        " AND typeof(t_start) IN ('real', 'integer') AND t_start >= 0 AND t_start < 1e308"
        " AND (prediction IS NULL OR (typeof(prediction) IN ('real', 'integer')"
        "  AND prediction >= 0 AND prediction < 1e308))"
        " AND completed IN (0, 1) AND typeof(completed) = 'integer'"
        " AND typeof(agent) = 'text' AND typeof(skill) = 'text' AND typeof(run_id) = 'text'"
        " AND typeof(operator) IN ('text', 'null') AND typeof(node) IN ('text', 'null')"
        " AND typeof(params) IN ('text', 'null') AND typeof(team) IN ('text', 'null'))"
        " ORDER BY id LIMIT 1",
    ),
    (
        "attempts",
        "SELECT id, duration, t_start, failures_before, outcome FROM attempts WHERE NOT ("
        " typeof(duration) IN ('real', 'integer') AND duration >= 0 AND duration < 1e308"
        " AND typeof(t_start) IN ('real', 'integer') AND t_start >= 0 AND t_start < 1e308"
        " AND typeof(failures_before) = 'integer' AND failures_before >= 0"
        " AND outcome IN ('success', 'failure', 'catastrophic'))"
        " ORDER BY id LIMIT 1",
    ),
    # A trial's attempts are its seq 0..n-1, each counting the failures
    # before it (failures_before == seq, as TrialRecord says): so no stored
    # count is larger than the rows that back it, and nothing the models
    # build is sized by a number read from the file.
    (
        "attempts",
        "SELECT a.id, a.seq, a.failures_before FROM attempts AS a WHERE NOT ("
        " typeof(a.seq) = 'integer' AND a.failures_before = a.seq AND a.seq >= 0"
        " AND a.seq < (SELECT COUNT(*) FROM attempts AS b WHERE b.trial_id = a.trial_id))"
        " ORDER BY a.id LIMIT 1",
    ),
)

# the first trial of each distinct params text (both backends check them at open)
PARAMS_QUERY = (
    "SELECT MIN(id), params FROM trials WHERE params IS NOT NULL GROUP BY params ORDER BY MIN(id)"
)


def check_version(location: str, version: int, migrations: Mapping[int, object]) -> None:
    """Refuse a store whose schema version this code neither reads nor
    migrates (either backend's: `migrations` are its steps from each old
    version)."""
    if version > SCHEMA_VERSION:
        raise StoreError(
            f"{location}: the store has schema version {version}, newer than this code "
            f"reads ({SCHEMA_VERSION}); use a newer version of the code"
        )
    if version not in migrations and version != SCHEMA_VERSION:
        raise StoreError(
            f"{location}: the store has unknown schema version {version} "
            f"(this code reads {SCHEMA_VERSION})"
        )


def check_params(location: str, rows: Iterable[tuple[Any, str]]) -> None:
    """Refuse, at open, the first trial whose params text is no task's
    parameters: found mid-run it would end a mission."""
    for trial_id, text in rows:
        try:
            context.from_text(text)
        except ValueError as e:
            shown = text if len(text) <= 60 else text[:60] + "..."
            raise StoreError(
                f"{location}: damaged model store: trials row {trial_id} is impossible "
                f"(params={shown!r}: {e})"
            ) from None


class SqliteDatabase:
    """One SQLite connection to a store file or `:memory:`; the caller
    (ModelStore) serialises calls with its lock."""

    kind = "sqlite"

    def __init__(self, path: str, timeout: float):
        self.path = self.location = path
        self.in_memory = path == ":memory:"
        self.timeout = timeout
        self._schema_version: int | None = None
        if not self.in_memory:
            _check_path(Path(path))
        try:
            conn = sqlite3.connect(
                path, timeout=timeout, isolation_level=None, check_same_thread=False
            )
        except sqlite3.Error as e:
            raise StoreError(f"{path}: cannot open the model store: {e}") from None
        try:
            self._open(conn)
        except UnicodeDecodeError:  # SQLite's message quotes damaged schema bytes
            conn.close()
            raise StoreError(f"{path}: damaged model store (its schema is garbled)") from None
        except ValueError:
            conn.close()
            raise
        except sqlite3.DatabaseError as e:
            conn.close()
            if "not a database" in str(e) or "malformed" in str(e):
                raise StoreError(f"{path}: not a model store (not an SQLite database)") from None
            raise StoreError(f"{path}: cannot open the model store: {e}") from None
        except BaseException:
            conn.close()
            raise
        self.conn: sqlite3.Connection | None = conn

    # ----------------------------------------------------------------- opening

    def _open(self, conn: sqlite3.Connection) -> None:
        conn.execute("PRAGMA foreign_keys = ON")
        # No SQL function runs from the file's schema (a generated column, a
        # CHECK, an index expression a foreign program put there).
        conn.execute("PRAGMA trusted_schema = OFF")
        # Refuse foreign files before touching them. One read transaction, so
        # the version, the id and the tables are of one moment even while
        # another process is creating the same store.
        self._retry_busy(lambda: conn.execute("BEGIN"))
        try:
            if self._check_header(conn) and not self.in_memory:
                self._check_rows(conn)
        finally:
            _rollback(conn)
        if not self.in_memory:
            mode = self._retry_busy(lambda: conn.execute("PRAGMA journal_mode = WAL").fetchone()[0])
            if str(mode).lower() != "wal":
                raise StoreError(f"{self.path}: cannot put the store in WAL mode (got {mode!r})")
            conn.execute("PRAGMA synchronous = FULL")
        # BEGIN IMMEDIATE also proves the file is writable now, not mid-mission.
        self._retry_busy(lambda: conn.execute("BEGIN IMMEDIATE"))
        try:
            version = self._check_header(conn)
            if version == 0:
                for statement in _SCHEMA:
                    conn.execute(statement)
                conn.execute(f"PRAGMA application_id = {APPLICATION_ID:d}")
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION:d}")
            for old in range(version or SCHEMA_VERSION, SCHEMA_VERSION):
                for statement in _MIGRATIONS[old]:
                    conn.execute(statement)
                conn.execute(f"PRAGMA user_version = {old + 1:d}")
            self._check_schema(conn)
            conn.execute("COMMIT")
        except BaseException:
            _rollback(conn)
            raise

    def _check_header(self, conn: sqlite3.Connection) -> int:
        """The file's schema version; 0 for an empty database. Refuses
        anything that is not a store of a version this code reads or
        migrates."""
        version = conn.execute("PRAGMA user_version").fetchone()[0]
        app = conn.execute("PRAGMA application_id").fetchone()[0]
        objects = conn.execute("SELECT type, name FROM sqlite_master ORDER BY name").fetchall()
        names = [name for _, name in objects if not name.startswith("sqlite_")]
        if version == 0 and app == 0 and not objects:
            return 0
        if app != APPLICATION_ID:
            listed = ", ".join(names[:5]) + (", ..." if len(names) > 5 else "")
            raise StoreError(
                f"{self.path}: not a model store (an SQLite database of something else"
                + (f", with {listed}" if names else "")
                + ")"
            )
        check_version(self.path, version, _MIGRATIONS)
        self._check_objects(objects)
        missing = [t for t in _TABLES if t not in names]
        if missing:
            raise StoreError(
                f"{self.path}: damaged model store: missing table(s) {', '.join(missing)}"
            )
        if version == SCHEMA_VERSION:
            self._check_schema(conn)
        return version

    def _check_objects(self, objects: Iterable[tuple[str, str]]) -> None:
        """Refuse a file holding a (type, name) the schema does not make: a
        trigger would run on our writes (one deleted every trial but one on
        the first insert), a view or table is not ours to read."""
        made = _made_objects()
        for kind, name in objects:
            if made.get(name, (None,))[0] != kind:
                raise StoreError(
                    f"{self.path}: damaged model store: it holds a {kind} {name!r} the store "
                    "does not make (a store holds its own tables and indexes only: no "
                    "triggers, no views)"
                )

    def _check_schema(self, conn: sqlite3.Connection) -> None:
        """Refuse a store of this version that holds an object the schema
        does not make, lacks one it makes, or whose table has other columns
        than the schema's (a table made by another program under our name):
        every query after the open may then rely on them. Remembers the
        file's schema version, so a write finds a schema changed since."""
        objects = conn.execute("SELECT type, name FROM sqlite_master").fetchall()
        self._check_objects(objects)
        present = {name for _, name in objects}
        for name, (kind, columns) in _made_objects().items():
            if name not in present:
                raise StoreError(f"{self.path}: damaged model store: missing {kind} {name!r}")
            if kind == "table" and _columns(conn, name) != columns:
                raise StoreError(
                    f"{self.path}: damaged model store: table {name!r} has columns "
                    f"{', '.join(c[0] for c in _columns(conn, name))}, not the store's "
                    f"{', '.join(c[0] for c in columns)}"
                )
        self._schema_version = conn.execute("PRAGMA schema_version").fetchone()[0]

    def _check_rows(self, conn: sqlite3.Connection) -> None:
        """Refuse a damaged file: the first row of each table that breaks
        what the schema's CHECKs say (named, so it can be mended), then
        SQLite's quick check of the whole file."""
        for table, query in _IMPOSSIBLE_ROWS:
            try:
                cursor = conn.execute(query)
                row = cursor.fetchone()
            except sqlite3.DatabaseError:
                break  # the file itself is damaged: the quick check says how
            if row is not None:
                names = [d[0] for d in cursor.description]
                values = ", ".join(f"{n}={v!r}" for n, v in zip(names[1:], row[1:], strict=True))
                raise StoreError(
                    f"{self.path}: damaged model store: {table} row {row[0]} is impossible "
                    f"({values})"
                )
        try:
            rows = conn.execute(PARAMS_QUERY).fetchall()
        except sqlite3.DatabaseError:
            rows = []  # the file itself is damaged: the quick check says how
        check_params(self.path, rows)
        try:
            problems = [r[0] for r in conn.execute("PRAGMA quick_check(1)").fetchall()]
        except sqlite3.DatabaseError as exc:
            problems = [str(exc)]
        if problems != ["ok"]:
            raise StoreError(f"{self.path}: damaged model store: {problems[0]}")

    def _retry_busy(self, action: Callable[[], _T]) -> _T:
        # Changing the journal mode can report SQLITE_BUSY without waiting
        # on the busy handler when another process is opening the file too.
        deadline = time.monotonic() + self.timeout
        while True:
            try:
                return action()
            except sqlite3.OperationalError as e:
                if "locked" not in str(e) and "busy" not in str(e):
                    raise
                if time.monotonic() > deadline:
                    raise StoreError(
                        f"{self.path}: the store stayed locked for {self.timeout} s"
                    ) from None
                time.sleep(0.01)

    # ---------------------------------------------------------- transactions

    def connection(self) -> sqlite3.Connection:
        if self.conn is None:
            raise StoreError(f"the model store {self.path!r} is closed")
        return self.conn

    def write(self, body: Callable[[Any], _T]) -> _T:
        """`body(conn)` in one write transaction (`BEGIN IMMEDIATE`: writers
        take turns); rolled back on any
        exception, Ctrl-C too."""
        conn = self.connection()
        conn.execute("BEGIN IMMEDIATE")
        try:
            # Another program may have changed the schema since the open
            # (a trigger added): write only through the store's own.
            if conn.execute("PRAGMA schema_version").fetchone()[0] != self._schema_version:
                self._check_schema(conn)
            result = body(conn)
            conn.execute("COMMIT")
            return result
        except sqlite3.DatabaseError as e:
            _rollback(conn)
            raise self._damaged(e) from None
        except BaseException:
            _rollback(conn)
            raise

    def read(self, body: Callable[[Any], _T]) -> _T:
        """`body(conn)` in one read transaction: every query sees one snapshot."""
        conn = self.connection()
        conn.execute("BEGIN")
        try:
            return body(conn)
        except sqlite3.DatabaseError as e:
            raise self._damaged(e) from None
        finally:
            _rollback(conn)

    def _damaged(self, error: sqlite3.DatabaseError) -> Exception:
        """A damaged file found by a read or write after the open checks
        (pages they did not reach) as a ValueError naming the store; other
        database errors (a lock held too long) as they are."""
        text = str(error)
        if any(sign in text for sign in ("malformed", "corrupt", "not a database", "decode")):
            return StoreError(f"{self.path}: damaged model store: {text}")
        return error

    def insert_trial(self, conn: sqlite3.Connection, uid: str, values: tuple[Any, ...]) -> int:
        """A trial row (`values` in `TRIAL_COLUMNS` order); its id. The
        client's `uid` is for the server backend's retries: a file's
        transaction is never retried, so SQLite keeps none."""
        cursor = conn.execute(
            "INSERT INTO trials (run_id, node, params, agent, skill, operator, completed,"
            " prediction, duration, t_start, team) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            values,
        )
        trial_id = cursor.lastrowid
        assert trial_id is not None  # every INSERT into a rowid table sets it
        return trial_id

    def insert_attempt(self, conn: sqlite3.Connection, values: tuple[Any, ...]) -> None:
        conn.execute(
            "INSERT INTO attempts (trial_id, seq, failures_before, outcome, duration, t_start)"
            " VALUES (?, ?, ?, ?, ?, ?)",
            values,
        )

    def data_version(self) -> int:
        """Changes when another connection commits (never for our own)."""
        return self.connection().execute("PRAGMA data_version").fetchone()[0]

    def integrity_check(self) -> str:
        """SQLite's `PRAGMA integrity_check` plus the foreign-key check:
        "ok" for an intact store, otherwise the problems found."""
        conn = self.connection()
        problems = [r[0] for r in conn.execute("PRAGMA integrity_check").fetchall()]
        if problems == ["ok"]:
            problems = []
        problems += [f"foreign key: {r}" for r in conn.execute("PRAGMA foreign_key_check")]
        return "\n".join(problems) if problems else "ok"

    def backup_into(self, other: SqliteDatabase) -> None:
        """A page copy of this database into `other` (SQLite's backup API)."""
        self.connection().backup(other.connection())

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()
            self.conn = None


@functools.cache
def _made_objects() -> dict[str, tuple[str, tuple[tuple[Any, ...], ...]]]:
    """Every object `_SCHEMA` makes, SQLite's own indexes of its keys too:
    name -> (type, a table's columns). Read off an in-memory store made
    with it, so the schema is the one place that says what a store holds."""
    conn = sqlite3.connect(":memory:")
    try:
        for statement in _SCHEMA:
            conn.execute(statement)
        return {
            name: (kind, _columns(conn, name) if kind == "table" else ())
            for kind, name in conn.execute("SELECT type, name FROM sqlite_master")
        }
    finally:
        conn.close()


def _columns(conn: sqlite3.Connection, table: str) -> tuple[tuple[Any, ...], ...]:
    """A table's columns, hidden and generated ones too: (name, declared
    type, not null, default, primary key, hidden), by name (a migration's
    ALTER TABLE adds its column last)."""
    rows = conn.execute("SELECT * FROM pragma_table_xinfo(?)", (table,)).fetchall()
    return tuple(sorted(tuple(r[1:]) for r in rows))


def _rollback(conn: sqlite3.Connection) -> None:
    if conn.in_transaction:
        # The original error matters more; SQLite rolls back on close anyway.
        with suppress(sqlite3.Error):
            conn.execute("ROLLBACK")


def _check_path(path: Path) -> None:
    """Refuse, at open, a path the store could not be written at."""
    kind = not_regular(path)
    if kind:  # a FIFO would block SQLite's open, a device be written to
        raise StoreError(f"{path}: {kind}, not a store file")
    parent = path.parent
    if not parent.exists():
        raise StoreError(f"{path}: the directory {parent} does not exist")
    if not parent.is_dir():
        raise StoreError(f"{path}: {parent} is not a directory")
    # WAL mode needs the directory writable too (the -wal and -shm files).
    if not os.access(parent, os.W_OK | os.X_OK):
        raise StoreError(f"{path}: the directory {parent} is not writable")
    if path.exists() and not os.access(path, os.R_OK | os.W_OK):
        raise StoreError(f"{path}: the file is not readable and writable")
