"""The model store: every recorded attempt and trial, on SQLite.

The store is where the models' data lives between missions (docs/model.md,
"Updating the models"). It keeps each performer's part of each trial of a
task (a `TrialRecord` of `arbitration.records`, with its task's parameters)
and hands back what the models are built from: the system's attempts of an
(agent, skill), of all its tasks or of one task context (the trials whose
parameters agree with it, `arbitration.context`), an operator's history of
an (agent, skill), and the first-trial prior of the other operators.
`revision()` says when any of it changed.

Guarantees:

- Every write is one transaction (`BEGIN IMMEDIATE` ... `COMMIT`, rolled back
  on any exception, `KeyboardInterrupt` included), so a crash, a kill or a
  Ctrl-C leaves the store as it was before the write or after it, never in
  between. `record_trials` writes a task's segments together.
- Files are in WAL mode with a busy timeout, so several processes can write
  to one store at once without losing or corrupting rows.
- The schema version is `PRAGMA user_version` (`SCHEMA_VERSION`). A store
  of an older version is migrated when opened, in one transaction (version
  1 had no task parameters: its trials keep none, so they belong to no
  context; version 2 had no table of run ids). A store written by a newer
  version, or a file that is not a store, is refused with a `ValueError` at
  open, as is a path that cannot be written, a file that fails SQLite's
  `quick_check` (cut off, overwritten) and one holding a row no model could
  come from (a negative, infinite or text duration, a failure count or seq
  its trial's attempts do not back, params no task has...): the message
  names the path and the first bad row, its table and columns. So nothing
  read later is sized by a number in the file.
- A store holds only what its schema makes: a file with another table, a
  view, a trigger or an index (or without one of its own, or with other
  columns) is refused at open naming the object, and a write refuses a
  schema changed since (a trigger added by another program). No SQL
  function in a file's schema runs (`PRAGMA trusted_schema = OFF`).
- `record_trials_once` looks for a run-id prefix and records in one write
  transaction: several first runs seeding one fresh store import its
  calibration once.
- `new_run_id` hands out run ids in a write transaction: two runs on one
  store, in two processes at once, never get the same one.
- Queries are parameterised; nothing from a record is ever formatted into SQL.

`import_jsonl` / `export_jsonl` exchange calibration data in the JSON-lines
format of `arbitration.calibration`; an import is one transaction, and
imports nothing if any line is bad.
"""

from __future__ import annotations

import enum
import functools
import math
import os
import sqlite3
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO, Any, TypeVar, cast

from arbitration import calibration, checks, context
from arbitration.context import Params
from arbitration.files import not_regular
from arbitration.human import HumanHistory, HumanTrial, task_key
from arbitration.performer import Performer
from arbitration.records import AttemptRecord, TrialRecord
from arbitration.system import Attempt, SystemModel

SCHEMA_VERSION = 3
APPLICATION_ID = 0x534C4154  # "SLAT": marks an SQLite file as a model store
BUSY_TIMEOUT = 30.0  # seconds a writer waits for another writer's lock

_T = TypeVar("_T")


class _Everyone(enum.Enum):
    ALL = "all"

    def __repr__(self) -> str:
        return "ALL"


ALL = _Everyone.ALL
"""`operator=ALL` selects the system's trials and every operator's."""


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
        t_start     REAL    NOT NULL CHECK (t_start >= 0)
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
}
# The first row no model could come from, per table: what the CHECK
# constraints say, for a file written around them (or by another program).
_IMPOSSIBLE_ROWS = (
    (
        "trials",
        "SELECT id, duration, t_start, prediction, completed, typeof(operator),"
        " typeof(node), typeof(params) FROM trials WHERE NOT ("
        " typeof(duration) IN ('real', 'integer') AND duration >= 0 AND duration < 1e308"
        " AND typeof(t_start) IN ('real', 'integer') AND t_start >= 0 AND t_start < 1e308"
        " AND (prediction IS NULL OR (typeof(prediction) IN ('real', 'integer')"
        "  AND prediction >= 0 AND prediction < 1e308))"
        " AND completed IN (0, 1) AND typeof(completed) = 'integer'"
        " AND typeof(agent) = 'text' AND typeof(skill) = 'text' AND typeof(run_id) = 'text'"
        " AND typeof(operator) IN ('text', 'null') AND typeof(node) IN ('text', 'null')"
        " AND typeof(params) IN ('text', 'null'))"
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


class ModelStore:
    """The persistent model store; `":memory:"` or a file path.

    One connection per store object (guarded by a lock, so threads may share
    it); open one store per process. Use as a context manager or `close()`.
    """

    def __init__(self, path: str | os.PathLike[str] = ":memory:", *, timeout: float = BUSY_TIMEOUT):
        if isinstance(path, str) and path == ":memory:":
            self.path = ":memory:"
        else:
            if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
                raise ValueError(f"the store path must be ':memory:' or a file path, got {path!r}")
            self.path = os.fspath(path)
        self.timeout = checks.positive_or_inf(timeout, "timeout")
        if math.isinf(self.timeout):
            raise ValueError("timeout must be finite")
        self._lock = threading.RLock()
        self._conn: sqlite3.Connection | None = None
        self._writes = 0
        # What the models read, kept in memory and appended to by this
        # store's own writes; dropped whenever another connection commits.
        self._cache: dict[tuple[str, ...], Any] = {}
        self._cache_version: int | None = None
        self._one_state = 0  # inside `one_state`: the version was asked at its start
        self._pid = os.getpid()  # SQLite: a connection must not be used across fork()
        self._schema_version: int | None = None  # the file's, when its schema was checked
        if self.path != ":memory:":
            _check_path(Path(self.path))
        try:
            conn = sqlite3.connect(
                self.path, timeout=self.timeout, isolation_level=None, check_same_thread=False
            )
        except sqlite3.Error as e:
            raise ValueError(f"{self.path}: cannot open the model store: {e}") from None
        try:
            self._open(conn)
        except UnicodeDecodeError:  # SQLite's message quotes damaged schema bytes
            conn.close()
            raise ValueError(f"{self.path}: damaged model store (its schema is garbled)") from None
        except ValueError:
            conn.close()
            raise
        except sqlite3.DatabaseError as e:
            conn.close()
            if "not a database" in str(e) or "malformed" in str(e):
                raise ValueError(
                    f"{self.path}: not a model store (not an SQLite database)"
                ) from None
            raise ValueError(f"{self.path}: cannot open the model store: {e}") from None
        except BaseException:
            conn.close()
            raise
        self._conn = conn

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
            if self._check_header(conn) and self.path != ":memory:":
                self._check_rows(conn)
        finally:
            _rollback(conn)
        if self.path != ":memory:":
            mode = self._retry_busy(lambda: conn.execute("PRAGMA journal_mode = WAL").fetchone()[0])
            if str(mode).lower() != "wal":
                raise ValueError(f"{self.path}: cannot put the store in WAL mode (got {mode!r})")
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
            raise ValueError(
                f"{self.path}: not a model store (an SQLite database of something else"
                + (f", with {listed}" if names else "")
                + ")"
            )
        if version > SCHEMA_VERSION:
            raise ValueError(
                f"{self.path}: the store has schema version {version}, newer than this code "
                f"reads ({SCHEMA_VERSION}); use a newer version of the code"
            )
        if version not in _MIGRATIONS and version != SCHEMA_VERSION:
            raise ValueError(
                f"{self.path}: the store has unknown schema version {version} "
                f"(this code reads {SCHEMA_VERSION})"
            )
        self._check_objects(objects)
        missing = [t for t in _TABLES if t not in names]
        if missing:
            raise ValueError(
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
                raise ValueError(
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
                raise ValueError(f"{self.path}: damaged model store: missing {kind} {name!r}")
            if kind == "table" and _columns(conn, name) != columns:
                raise ValueError(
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
                raise ValueError(
                    f"{self.path}: damaged model store: {table} row {row[0]} is impossible "
                    f"({values})"
                )
        self._check_params(conn)
        try:
            problems = [r[0] for r in conn.execute("PRAGMA quick_check(1)").fetchall()]
        except sqlite3.DatabaseError as exc:
            problems = [str(exc)]
        if problems != ["ok"]:
            raise ValueError(f"{self.path}: damaged model store: {problems[0]}")

    def _check_params(self, conn: sqlite3.Connection) -> None:
        """Refuse, at open, the first trial whose params text is no task's
        parameters: found mid-run it would end a mission. Each distinct
        text is parsed once (a store holds a few contexts many times)."""
        try:
            rows = conn.execute(
                "SELECT MIN(id), params FROM trials WHERE params IS NOT NULL"
                " GROUP BY params ORDER BY MIN(id)"
            ).fetchall()
        except sqlite3.DatabaseError:
            return  # the file itself is damaged: the quick check says how
        for trial_id, text in rows:
            try:
                context.from_text(text)
            except ValueError as e:
                shown = text if len(text) <= 60 else text[:60] + "..."
                raise ValueError(
                    f"{self.path}: damaged model store: trials row {trial_id} is impossible "
                    f"(params={shown!r}: {e})"
                ) from None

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
                    raise ValueError(
                        f"{self.path}: the store stayed locked for {self.timeout} s"
                    ) from None
                time.sleep(0.01)

    def close(self) -> None:
        with self._lock:
            if self._conn is not None:
                self._conn.close()
                self._conn = None

    def __enter__(self) -> ModelStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "" if self._conn is not None else ", closed"
        return f"ModelStore({self.path!r}{state})"

    def _connection(self) -> sqlite3.Connection:
        if self._conn is None:
            raise ValueError(f"the model store {self.path!r} is closed")
        if os.getpid() != self._pid:
            raise RuntimeError(
                f"the model store {self.path!r} was opened in another process: a forked "
                "process opens its own (SQLite's connections must not cross fork())"
            )
        return self._conn

    @contextmanager
    def _writing(self) -> Iterator[sqlite3.Connection]:
        """One write transaction; rolled back on any exception (Ctrl-C too)."""
        with self._lock:
            conn = self._connection()
            conn.execute("BEGIN IMMEDIATE")
            try:
                # Another program may have changed the schema since the open
                # (a trigger added): write only through the store's own.
                if conn.execute("PRAGMA schema_version").fetchone()[0] != self._schema_version:
                    self._check_schema(conn)
                yield conn
                conn.execute("COMMIT")
            except sqlite3.DatabaseError as e:
                _rollback(conn)
                raise self._damaged(e) from None
            except BaseException:
                _rollback(conn)
                raise

    @contextmanager
    def _reading(self) -> Iterator[sqlite3.Connection]:
        """One read transaction: every query inside sees the same snapshot."""
        with self._lock:
            conn = self._connection()
            conn.execute("BEGIN")
            try:
                yield conn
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
            return ValueError(f"{self.path}: damaged model store: {text}")
        return error

    # ----------------------------------------------------------------- writing

    def record_trials(self, records: Iterable[TrialRecord]) -> int:
        """Record trials in ONE transaction (a task's segments land together
        or not at all). Returns how many were recorded."""
        records = _records(records)
        if not records:
            return 0
        with self._writing() as conn:
            for record in records:
                self._insert_trial(conn, record)
        self._writes += 1
        self._append_to_cache(records)
        return len(records)

    def record_trials_once(self, records: Iterable[TrialRecord], run_id_prefix: str) -> int:
        """Record `records` unless the store holds a trial whose run id
        starts with `run_id_prefix` already (a calibration imported before):
        the check and the write are ONE write transaction, so of several
        processes seeding one fresh store at once exactly one records them
        and the others find them there. Returns how many were recorded."""
        records = _records(records)
        prefix = checks.name(run_id_prefix, "run_id_prefix")
        if not records:
            return 0
        with self._writing() as conn:
            there = conn.execute(
                "SELECT 1 FROM trials WHERE substr(run_id, 1, ?) = ? LIMIT 1",
                (len(prefix), prefix),
            ).fetchone()
            if there is None:
                for record in records:
                    self._insert_trial(conn, record)
        if there is not None:
            return 0
        self._writes += 1
        self._append_to_cache(records)
        return len(records)

    def new_run_id(self, name: str, *, not_counting: str = "") -> str:
        """A run id no run of this store has had: `name#k`, k one more than
        the runs known (those whose id starts with `not_counting` aside), or
        the next free k. Taken in one write transaction and kept, so runs in
        other processes on the same file get other ids."""
        with self._writing() as conn:
            known = {
                r[0]
                for r in conn.execute("SELECT run_id FROM runs UNION SELECT run_id FROM trials")
            }
            k = 1 + sum(1 for r in known if not (not_counting and r.startswith(not_counting)))
            while f"{name}#{k}" in known:
                k += 1
            conn.execute("INSERT INTO runs (run_id) VALUES (?)", (f"{name}#{k}",))
        return f"{name}#{k}"

    def record_trial(self, record: TrialRecord) -> None:
        self.record_trials([record])

    def import_jsonl(
        self, source: str | os.PathLike[str] | IO[str], run_id_prefix: str = ""
    ) -> int:
        """Read calibration data (one trial per line) in ONE transaction.

        Every line is checked first; if any is bad, nothing is imported and
        the ValueError lists each bad line as `path:line: problem`. Blank
        lines are skipped. `run_id_prefix` is put before every run id.
        Returns the number of trials imported.
        """
        return self.record_trials(calibration.read_trials(source, run_id_prefix))

    def _insert_trial(self, conn: sqlite3.Connection, record: TrialRecord) -> int:
        cursor = conn.execute(
            "INSERT INTO trials (run_id, node, params, agent, skill, operator, completed,"
            " prediction, duration, t_start) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                record.run_id,
                record.node,
                None if record.params is None else context.to_text(record.params),
                record.agent,
                record.skill,
                record.operator,
                int(record.completed),
                record.prediction,
                record.duration,
                record.t_start,
            ),
        )
        trial_id = cursor.lastrowid
        assert trial_id is not None  # every INSERT into a rowid table sets it
        for seq, attempt in enumerate(record.attempts):
            self._insert_attempt(conn, trial_id, seq, attempt)
        return trial_id

    def _insert_attempt(
        self, conn: sqlite3.Connection, trial_id: int, seq: int, attempt: AttemptRecord
    ) -> None:
        conn.execute(
            "INSERT INTO attempts (trial_id, seq, failures_before, outcome, duration, t_start)"
            " VALUES (?, ?, ?, ?, ?, ?)",
            (
                trial_id,
                seq,
                attempt.failures_before,
                attempt.outcome,
                attempt.duration,
                attempt.t_start,
            ),
        )

    def copy_in_memory(self) -> ModelStore:
        """A new in-memory store holding what this one holds, made with
        SQLite's backup API: a page copy, far cheaper than recording the
        same trials again (a fresh run's store starts as a copy of one that
        holds the calibration data)."""
        copy = ModelStore(":memory:", timeout=self.timeout)
        with self._lock:
            conn = self._connection()
            conn.backup(copy._connection())
            # What this store has read holds for the copy too (the values are
            # immutable), as long as nobody else wrote in between.
            if conn.execute("PRAGMA data_version").fetchone()[0] == self._cache_version:
                copy._cache = dict(self._cache)
                copy._cache_version = copy._connection().execute(
                    "PRAGMA data_version"
                ).fetchone()[0]
        return copy

    def warm(self, contexts: Iterable[tuple[str, str, Params]] = ()) -> None:
        """Read every skill's system model now, and those of the given
        (agent, skill, context)s, so that reads (and copies) later find them
        in memory."""
        for agent, skill in self.skills():
            self.system_model(agent, skill)
        for agent, skill, task_context in contexts:
            self.system_model(agent, skill, task_context)

    # ----------------------------------------------------------------- caching
    #
    # A decision reads the system's attempts and the operator's history of
    # one skill; read from SQL every time, that costs O(trials) per decision.
    # So reads are cached, and this store's own writes append to the cache.
    # SQLite's data_version changes when another connection (another
    # process) commits: then every cached read is dropped and read anew.
    #
    # The keys: ("system", agent, skill) the system's (params, attempt)s;
    # ("system_model", agent, skill) the skill's model; per context (its
    # text), ("context_own", agent, skill, text) the model of the context's
    # attempts alone and ("system_model", agent, skill, text) the context's
    # model made of the two (SystemModel.for_context); ("human", operator,
    # agent, skill) and ("first_trial", agent, skill, excluding) the
    # operator's side.

    @contextmanager
    def one_state(self) -> Iterator[None]:
        """Whether another connection has committed since the cache was
        filled (SQLite's `PRAGMA data_version`) is asked once, at the start,
        instead of at every lookup inside: a decision's dozen lookups are
        served from the cache as it was then, and a lookup the cache does not
        hold reads the file as it is (not one read transaction). This
        store's own writes still reach them."""
        with self._lock:
            self._drop_cache_if_written_elsewhere()
            self._one_state += 1
            try:
                yield
            finally:
                self._one_state -= 1

    def _drop_cache_if_written_elsewhere(self) -> None:
        version = self._connection().execute("PRAGMA data_version").fetchone()[0]
        if version != self._cache_version:
            self._cache.clear()
            self._cache_version = version

    def _cached(self, key: tuple[str, ...], load: Callable[[], _T]) -> _T:
        with self._lock:
            if not self._one_state:
                self._drop_cache_if_written_elsewhere()
            if key not in self._cache:
                with self._rows_of_records():
                    self._cache[key] = load()
            return cast(_T, self._cache[key])

    @contextmanager
    def _rows_of_records(self) -> Iterator[None]:
        """Rows that make no record (they passed the open checks one by one,
        not as a trial: failure counts out of step) name the store."""
        try:
            yield
        except ValueError as e:
            if str(e).startswith(f"{self.path}: "):
                raise
            raise ValueError(f"{self.path}: damaged model store: {e}") from None

    def _append_to_cache(self, records: list[TrialRecord]) -> None:
        system: dict[tuple[str, str], list[tuple[Params | None, Attempt]]] = {}
        human: dict[tuple[str, ...], tuple[list[HumanTrial], list[Attempt]]] = {}
        for r in records:
            attempts = [a.to_attempt() for a in r.attempts]
            if r.performer is Performer.SYSTEM:
                system.setdefault((r.agent, r.skill), []).extend((r.params, a) for a in attempts)
                continue
            assert r.operator is not None and r.duration is not None
            trials, attempts_of = human.setdefault(
                ("human", r.operator, r.agent, r.skill), ([], [])
            )
            trials.append(r.to_human_trial())
            attempts_of.extend(attempts)
        with self._lock:
            for (agent, skill), new in system.items():
                self._append_system(agent, skill, new)
            cache = self._cache
            for key, (trials, attempts) in human.items():
                if key in cache:
                    cache[key] = cache[key].appended(trials, attempts)
                agent_skill = key[2:]
                for stale in [k for k in cache if k[0] == "first_trial" and k[1:3] == agent_skill]:
                    del cache[stale]

    def _append_system(
        self, agent: str, skill: str, new: list[tuple[Params | None, Attempt]]
    ) -> None:
        """The system's new attempts of (agent, skill) into every cached
        read of it: models grow (from the new attempts only), and each
        context's model is made again from its grown parts."""
        cache = self._cache
        key = ("system", agent, skill)
        if key in cache:
            cache[key] = cache[key] + tuple(new)
        wide_key = ("system_model", agent, skill)
        wide = cache.get(wide_key)
        if wide is not None:  # grown, not rebuilt from every attempt
            cache[wide_key] = wide = wide.with_attempts(a for _, a in new)
        else:
            cache.pop(wide_key, None)
        of_skill = [k for k in cache if len(k) == 4 and k[1:3] == (agent, skill)]
        for own_key in (k for k in of_skill if k[0] == "context_own"):
            wanted = context.from_text(own_key[3])
            mine = [a for params, a in new if context.within(params, wanted)]
            if mine:
                own = cache[own_key]
                cache[own_key] = (
                    SystemModel.from_attempts(mine) if own is None else own.with_attempts(mine)
                )
        for model_key in (k for k in of_skill if k[0] == "system_model"):
            own_key = ("context_own", *model_key[1:])
            if wide is not None and own_key in cache:
                cache[model_key] = SystemModel.for_context(cache[own_key], wide)
            else:
                del cache[model_key]

    # ----------------------------------------------------------------- reading

    def system_attempts(
        self, agent: str, skill: str, task_context: Params | None = None
    ) -> list[Attempt]:
        """The autonomous system's attempts of (agent, skill), in the order
        they were recorded; with a `task_context`, only those of the trials
        within it (`arbitration.context.within`)."""
        checks.name(agent, "agent")
        checks.name(skill, "skill")
        rows = self._system_rows(agent, skill)
        if not task_context:
            return [a for _, a in rows]
        wanted = context.checked(task_context, "task_context")
        return [a for params, a in rows if context.within(params, wanted)]

    def _system_rows(self, agent: str, skill: str) -> tuple[tuple[Params | None, Attempt], ...]:
        return self._cached(("system", agent, skill), lambda: self._system(agent, skill))

    def _system(self, agent: str, skill: str) -> tuple[tuple[Params | None, Attempt], ...]:
        with self._reading() as conn:
            rows = conn.execute(
                "SELECT t.params, a.failures_before, a.outcome, a.duration FROM attempts AS a"
                " JOIN trials AS t ON a.trial_id = t.id"
                " WHERE t.agent = ? AND t.skill = ? AND t.operator IS NULL"
                " ORDER BY t.id, a.seq",
                (agent, skill),
            ).fetchall()
        parsed = _ParsedParams()
        return tuple((parsed(text), Attempt.from_outcome(*row)) for text, *row in rows)

    def system_model(
        self, agent: str, skill: str, task_context: Params | None = None
    ) -> SystemModel | None:
        """The system model of (agent, skill), or of one task context of it
        (`SystemModel.for_context`: the context's attempts, borrowing from
        the skill's); None with no recorded attempts of the skill. Built
        once, and again (from its grown parts) only after new attempts."""
        checks.name(agent, "agent")
        checks.name(skill, "skill")

        def skill_model() -> SystemModel | None:
            attempts = self.system_attempts(agent, skill)
            return SystemModel.from_attempts(attempts) if attempts else None

        if not task_context:
            return self._cached(("system_model", agent, skill), skill_model)
        wanted = context.checked(task_context, "task_context")
        text = context.to_text(wanted)

        def context_model() -> SystemModel | None:
            wide = self._cached(("system_model", agent, skill), skill_model)
            if wide is None:
                return None
            own = self._cached(("context_own", agent, skill, text), own_model)
            return SystemModel.for_context(own, wide)

        def own_model() -> SystemModel | None:
            attempts = self.system_attempts(agent, skill, wanted)
            return SystemModel.from_attempts(attempts) if attempts else None

        return self._cached(("system_model", agent, skill, text), context_model)

    def human_history(self, operator: str, agent: str, skill: str) -> HumanHistory:
        """One operator's trials of (agent, skill), oldest first, each with
        its task (run_id, node) and catastrophic count, and their attempts
        (failures_before is the operator's own F_h)."""
        checks.name(operator, "operator")
        checks.name(agent, "agent")
        checks.name(skill, "skill")
        key = ("human", operator, agent, skill)
        return self._cached(key, lambda: self._human(operator, agent, skill))

    def _human(self, operator: str, agent: str, skill: str) -> HumanHistory:
        with self._reading() as conn:
            trials = conn.execute(
                "SELECT t.duration, t.prediction, t.completed, t.run_id, t.node,"
                " (SELECT COUNT(*) FROM attempts AS a"
                "  WHERE a.trial_id = t.id AND a.outcome = 'catastrophic')"
                " FROM trials AS t"
                " WHERE t.agent = ? AND t.skill = ? AND t.operator = ? ORDER BY t.id",
                (agent, skill, operator),
            ).fetchall()
            attempts = conn.execute(
                "SELECT a.failures_before, a.outcome, a.duration FROM attempts AS a"
                " JOIN trials AS t ON a.trial_id = t.id"
                " WHERE t.agent = ? AND t.skill = ? AND t.operator = ?"
                " ORDER BY t.id, a.seq",
                (agent, skill, operator),
            ).fetchall()
        return HumanHistory(
            trials=tuple(
                HumanTrial(d, p, bool(c), task_key(run, node), repairs)
                for d, p, c, run, node, repairs in trials
            ),
            attempts=tuple(Attempt.from_outcome(*row) for row in attempts),
        )

    def first_trial_mean(
        self, agent: str, skill: str, excluding: str | None = None
    ) -> float | None:
        """The prior of docs/model.md: the mean, over the operators other than
        `excluding`, of each one's first completed trial time of (agent,
        skill). None when no other operator has completed one."""
        checks.name(agent, "agent")
        checks.name(skill, "skill")
        if excluding is not None:
            checks.name(excluding, "excluding")
        key = ("first_trial", agent, skill, excluding or "")
        return self._cached(key, lambda: self._first_trial_mean(agent, skill, excluding))

    def _first_trial_mean(self, agent: str, skill: str, excluding: str | None) -> float | None:
        with self._reading() as conn:
            rows = conn.execute(
                "SELECT duration FROM trials WHERE id IN ("
                " SELECT MIN(id) FROM trials"
                " WHERE agent = ? AND skill = ? AND operator IS NOT NULL AND operator IS NOT ?"
                " AND completed = 1 GROUP BY operator)"
                " ORDER BY id",
                (agent, skill, excluding),
            ).fetchall()
        if not rows:
            return None
        return math.fsum(r[0] for r in rows) / len(rows)

    def trials(
        self,
        operator: str | _Everyone | None = ALL,
        *,
        agent: str | None = None,
        skill: str | None = None,
        run_id: str | None = None,
    ) -> list[TrialRecord]:
        """Recorded trials as records, in insertion order. `operator`: ALL
        (default), None (the system's only) or an operator's name; the other
        filters apply when given."""
        where, params = [], []
        if operator is None:
            where.append("t.operator IS NULL")
        elif operator is not ALL:
            params.append(checks.name(operator, "operator"))
            where.append("t.operator = ?")
        for column, value in (("agent", agent), ("skill", skill), ("run_id", run_id)):
            if value is not None:
                params.append(checks.name(value, column))
                where.append(f"t.{column} = ?")  # column names are ours, values are parameters
        condition = (" WHERE " + " AND ".join(where)) if where else ""
        with self._reading() as conn:
            trial_rows = conn.execute(
                "SELECT t.id, t.run_id, t.node, t.params, t.agent, t.skill, t.operator,"
                " t.completed, t.prediction, t.duration FROM trials AS t"
                + condition
                + " ORDER BY t.id",
                params,
            ).fetchall()
            attempt_rows = conn.execute(
                "SELECT a.trial_id, a.failures_before, a.outcome, a.duration, a.t_start"
                " FROM attempts AS a JOIN trials AS t ON a.trial_id = t.id"
                + condition
                + " ORDER BY a.trial_id, a.seq",
                params,
            ).fetchall()
        with self._rows_of_records():
            return self._records_of(trial_rows, attempt_rows)

    @staticmethod
    def _records_of(trial_rows: list[Any], attempt_rows: list[Any]) -> list[TrialRecord]:
        by_trial: dict[int, list[AttemptRecord]] = {}
        for trial_id, failures, outcome, duration, t_start in attempt_rows:
            by_trial.setdefault(trial_id, []).append(
                AttemptRecord(failures, outcome, duration, t_start)
            )
        parsed = _ParsedParams()
        return [
            TrialRecord(
                run_id=run,
                agent=ag,
                skill=sk,
                operator=op,
                attempts=tuple(by_trial.get(trial_id, ())),
                completed=bool(completed),
                prediction=prediction,
                duration=duration,
                node=node,
                params=parsed(params),
            )
            for trial_id, run, node, params, ag, sk, op, completed, prediction, duration in (
                trial_rows
            )
        ]

    def export_jsonl(
        self, target: str | os.PathLike[str] | IO[str], operator: str | _Everyone | None = ALL
    ) -> int:
        """Write trials as calibration data, one per line with sorted keys,
        in insertion order. `operator` as for `trials`. A path is replaced
        whole (written aside, then renamed); a text file is written to at
        its position. Returns the number of trials written."""
        return calibration.write_trials(self.trials(operator), target)

    def operators(self) -> list[str]:
        """Every operator with a recorded trial, sorted."""
        with self._reading() as conn:
            rows = conn.execute(
                "SELECT DISTINCT operator FROM trials WHERE operator IS NOT NULL ORDER BY operator"
            ).fetchall()
        return [r[0] for r in rows]

    def skills(self) -> list[tuple[str, str]]:
        """Every (agent, skill) with a recorded trial, by anyone, sorted."""
        with self._reading() as conn:
            rows = conn.execute(
                "SELECT DISTINCT agent, skill FROM trials ORDER BY agent, skill"
            ).fetchall()
        return [(a, s) for a, s in rows]

    def runs(self) -> list[str]:
        """Every run id, in the order runs were first recorded (to check
        whether a run or a calibration file is already in the store)."""
        with self._reading() as conn:
            rows = conn.execute(
                "SELECT run_id FROM trials GROUP BY run_id ORDER BY MIN(id)"
            ).fetchall()
        return [r[0] for r in rows]

    def counts(self) -> dict[str, int]:
        """{"trials": ..., "attempts": ...}."""
        with self._reading() as conn:
            trials = conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
            attempts = conn.execute("SELECT COUNT(*) FROM attempts").fetchone()[0]
        return {"trials": trials, "attempts": attempts}

    def revision(self) -> tuple[int, int]:
        """A cheap token that changes whenever a write is committed, by this
        store object or by any other connection or process: keep a model
        built from the store until the token changes (building a system
        model from thousands of attempts takes milliseconds)."""
        with self._lock:
            conn = self._connection()
            # data_version changes on other connections' commits only.
            return (self._writes, conn.execute("PRAGMA data_version").fetchone()[0])

    def integrity_check(self) -> str:
        """SQLite's `PRAGMA integrity_check` plus the foreign-key check:
        "ok" for an intact store, otherwise the problems found."""
        with self._lock:
            conn = self._connection()
            problems = [r[0] for r in conn.execute("PRAGMA integrity_check").fetchall()]
            if problems == ["ok"]:
                problems = []
            problems += [f"foreign key: {r}" for r in conn.execute("PRAGMA foreign_key_check")]
        return "\n".join(problems) if problems else "ok"


# --------------------------------------------------------------------- helpers


class _ParsedParams:
    """Parameters from their stored text, each distinct text parsed once
    (a read returns the same few contexts thousands of times)."""

    def __init__(self) -> None:
        self._seen: dict[str, Params] = {}

    def __call__(self, text: str | None) -> Params | None:
        if text is None:
            return None
        params = self._seen.get(text)
        if params is None:
            params = self._seen[text] = context.from_text(text)
        return params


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


def _records(records: Iterable[TrialRecord]) -> list[TrialRecord]:
    if isinstance(records, TrialRecord):
        raise ValueError("record_trials takes a list of TrialRecord; use record_trial for one")
    try:
        items = list(records)
    except TypeError:
        raise ValueError(f"records must be a sequence of TrialRecord, got {records!r}") from None
    for n, r in enumerate(items):
        if not isinstance(r, TrialRecord):
            raise ValueError(f"records[{n}] must be a TrialRecord, got {r!r}")
    return items


def _rollback(conn: sqlite3.Connection) -> None:
    if conn.in_transaction:
        # The original error matters more; SQLite rolls back on close anyway.
        with suppress(sqlite3.Error):
            conn.execute("ROLLBACK")


def _check_path(path: Path) -> None:
    """Refuse, at open, a path the store could not be written at."""
    kind = not_regular(path)
    if kind:  # a FIFO would block SQLite's open, a device be written to
        raise ValueError(f"{path}: {kind}, not a store file")
    parent = path.parent
    if not parent.exists():
        raise ValueError(f"{path}: the directory {parent} does not exist")
    if not parent.is_dir():
        raise ValueError(f"{path}: {parent} is not a directory")
    # WAL mode needs the directory writable too (the -wal and -shm files).
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{path}: the directory {parent} is not writable")
    if path.exists() and not os.access(path, os.R_OK | os.W_OK):
        raise ValueError(f"{path}: the file is not readable and writable")
