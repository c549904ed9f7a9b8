"""The model store: every recorded attempt and trial, on SQLite or PostgreSQL.

The store is where the models' data lives between missions (docs/model.md,
"Updating the models"). It keeps each performer's part of each trial of a
task (a `TrialRecord` of `arbitration.records`, with its task's parameters
and the team the run was for) and hands back what the models are built
from: the system's attempts of an (agent, skill), of all its tasks or of
one task context (the trials whose parameters agree with it,
`arbitration.context`), an operator's history of an (agent, skill), and the
first-trial prior of the other operators. `revision()` says when any of it
changed.

One API, two backends, chosen by the location: a path (or `:memory:`) is an
SQLite file (`arbitration.store_sqlite`, the default), a URL
`postgresql://...` a PostgreSQL database (`arbitration.store_pg`, for many
writers on many machines). The logic here (what is written together, the
queries, the cache) is the same on both; the backend owns the connection,
the transactions, the schema and its checks.

Guarantees:

- Every write is one transaction (rolled back on any exception,
  `KeyboardInterrupt` included), so a crash, a kill or a Ctrl-C leaves the
  store as it was before the write or after it, never in between.
  `record_trials` writes a task's segments together. On PostgreSQL a write
  is retried whole after a serialization failure or a lost connection,
  each trial with the id the client made for it (no retry duplicates one);
  a database gone for the whole timeout raises `StoreUnavailable`.
- SQLite files are in WAL mode with a busy timeout, so several processes
  can write to one store at once without losing or corrupting rows.
- The schema version is `SCHEMA_VERSION` (`PRAGMA user_version` of a file, a
  `store_meta` row of a database). A store of an older version is migrated
  when opened, in one transaction (version 1 had no task parameters: its
  trials keep none, so they belong to no context; version 2 had no table
  of run ids; version 3 no teams: its trials have none). A store written by
  a newer version, or a file or database that is not a store, is refused
  with a `ValueError` at open, as is a path that cannot be written, a file
  that fails SQLite's `quick_check` (cut off, overwritten) and one holding a
  row no model could come from (a negative, infinite or text duration, a
  failure count or seq its trial's attempts do not back, params no task
  has...): the message names the store and the first bad row, its table
  and columns. So nothing read later is sized by a number in the store.
- A store holds only what its schema makes: a file (or a database schema)
  with another table, a view, a trigger or an index (or without one of its
  own, or with other columns) is refused at open naming the object, and a
  write refuses a schema changed since (a trigger added by another
  program). No SQL function in a file's schema runs (`PRAGMA
  trusted_schema = OFF`).
- `record_trials_once` looks for a run-id prefix and records in one write
  transaction (on PostgreSQL under an advisory lock): several first runs
  seeding one fresh store import its calibration once.
- `new_run_id` hands out run ids in a write transaction: two runs on one
  store, in two processes at once, never get the same one.
- Queries are parameterised; nothing from a record is ever formatted into SQL.

`import_jsonl` / `export_jsonl` exchange calibration data in the JSON-lines
format of `arbitration.calibration`; an import is one transaction, and
imports nothing if any line is bad. `copy_store` copies one store into an
empty other, of either backend (`executive store migrate`).
"""

from __future__ import annotations

import enum
import math
import os
import threading
import uuid
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import IO, Any, TypeVar, cast

from arbitration import calibration, checks, context
from arbitration.context import Params
from arbitration.human import HumanHistory, HumanTrial, task_key
from arbitration.performer import Performer
from arbitration.records import AttemptRecord, TrialRecord
from arbitration.store_errors import StoreError
from arbitration.store_pg import PostgresDatabase, StoreUnavailable, is_url
from arbitration.store_sqlite import SCHEMA_VERSION, SqliteDatabase
from arbitration.system import Attempt, SystemModel

__all__ = ["ALL", "SCHEMA_VERSION", "ModelStore", "StoreUnavailable", "copy_store", "is_url"]

BUSY_TIMEOUT = 30.0  # seconds a writer waits for another writer's lock, or for the server
CATCH_UP_LIMIT = 2000  # trials by others appended to the cache; more: read anew
_NO_BOUND = 2**63 - 1

_T = TypeVar("_T")


class _Everyone(enum.Enum):
    ALL = "all"

    def __repr__(self) -> str:
        return "ALL"


ALL = _Everyone.ALL
"""`operator=ALL` selects the system's trials and every operator's."""


class ModelStore:
    """The persistent model store: `":memory:"`, a file path, or a
    `postgresql://` URL.

    One connection per store object (guarded by a lock, so threads may share
    it); open one store per process. Use as a context manager or `close()`.
    """

    def __init__(self, path: str | os.PathLike[str] = ":memory:", *, timeout: float = BUSY_TIMEOUT):
        if isinstance(path, str) and (path == ":memory:" or is_url(path)):
            location = path
        else:
            if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
                raise StoreError(f"the store path must be ':memory:' or a file path, got {path!r}")
            location = os.fspath(path)
        self.timeout = checks.positive_or_inf(timeout, "timeout")
        if math.isinf(self.timeout):
            raise StoreError("timeout must be finite")
        self._lock = threading.RLock()
        self._writes = 0
        # What the models read, kept in memory and appended to by this
        # store's own writes; dropped whenever another connection commits.
        self._cache: dict[tuple[str, ...], Any] = {}
        self._cache_version: int | None = None
        # The highest trial id the cache holds every trial up to (ids grow in
        # commit order on both backends: writers take turns), or None when
        # it is not known to be such a prefix (then the next commit noticed
        # drops the whole cache). Another writer's commit is then read as
        # the trials after it, appended, instead of everything anew.
        self._seen: int | None = None
        self._one_state = 0  # inside `one_state`: the version was asked at its start
        self._pid = os.getpid()  # a connection must not be used across fork()
        self._db: SqliteDatabase | PostgresDatabase | None
        self._db = None
        if is_url(location):
            self._db = PostgresDatabase(location, self.timeout)
        else:
            self._db = SqliteDatabase(location, self.timeout)
        self.path = self._db.location  # what messages name (a URL without its password)
        self.backend = self._db.kind  # "sqlite" or "postgresql"

    def close(self) -> None:
        with self._lock:
            if self._db is not None:
                self._db.close()
                self._db = None

    def __enter__(self) -> ModelStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "" if self._db is not None else ", closed"
        return f"ModelStore({self.path!r}{state})"

    def _database(self) -> SqliteDatabase | PostgresDatabase:
        if self._db is None:
            raise StoreError(f"the model store {self.path!r} is closed")
        if os.getpid() != self._pid:
            raise RuntimeError(
                f"the model store {self.path!r} was opened in another process: a forked "
                "process opens its own (a connection must not cross fork())"
            )
        return self._db

    @property
    def _conn(self) -> Any:
        """The backend's raw connection (for tests and tools that look in)."""
        return self._database().connection()

    def _write(self, body: Callable[[Any], _T]) -> _T:
        """`body(conn)` in one write transaction; on PostgreSQL perhaps run
        more than once (a retry), so it must be safe to run again."""
        with self._lock:
            return self._database().write(body)

    def _read(self, body: Callable[[Any], _T]) -> _T:
        """`body(conn)` in one read transaction: every query sees one snapshot."""
        with self._lock:
            return self._database().read(body)

    # ----------------------------------------------------------------- writing

    def record_trials(self, records: Iterable[TrialRecord], *, team: str | None = None) -> int:
        """Record trials in ONE transaction (a task's segments land together
        or not at all), each with the `team` the run was for (None: none
        said). Returns how many were recorded."""
        records = _records(records)
        team = _team(team)
        if not records:
            return 0
        uids = [uuid.uuid4().hex for _ in records]  # made once: a retry sends the same

        def write(conn: Any) -> list[int]:
            return [
                self._insert_trial(conn, record, uid, team)
                for record, uid in zip(records, uids, strict=True)
            ]

        ids = self._write(write)
        self._writes += 1
        self._appended(records, ids)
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
        uids = [uuid.uuid4().hex for _ in records]

        def write(conn: Any) -> list[int]:
            there = conn.execute(
                "SELECT 1 FROM trials WHERE substr(run_id, 1, length(CAST(? AS TEXT))) = ?"
                " LIMIT 1",
                (prefix, prefix),
            ).fetchone()
            if there is not None:
                return []
            return [
                self._insert_trial(conn, record, uid, None)
                for record, uid in zip(records, uids, strict=True)
            ]

        ids = self._write(write)
        if not ids:
            return 0
        self._writes += 1
        self._appended(records, ids)
        return len(records)

    def new_run_id(self, name: str, *, not_counting: str = "") -> str:
        """A run id no run of this store has had: `name#k`, k one more than
        the runs known (those whose id starts with `not_counting` aside), or
        the next free k. Taken in one write transaction and kept, so runs in
        other processes on the same file get other ids."""
        def write(conn: Any) -> str:
            known = {
                r[0]
                for r in conn.execute("SELECT run_id FROM runs UNION SELECT run_id FROM trials")
            }
            k = 1 + sum(1 for r in known if not (not_counting and r.startswith(not_counting)))
            while f"{name}#{k}" in known:
                k += 1
            conn.execute("INSERT INTO runs (run_id) VALUES (?)", (f"{name}#{k}",))
            return f"{name}#{k}"

        return self._write(write)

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

    def _insert_trial(self, conn: Any, record: TrialRecord, uid: str, team: str | None) -> int:
        trial_id = self._database().insert_trial(
            conn,
            uid,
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
                team,
            ),
        )
        for seq, attempt in enumerate(record.attempts):
            self._insert_attempt(conn, trial_id, seq, attempt)
        return trial_id

    def _insert_attempt(self, conn: Any, trial_id: int, seq: int, attempt: AttemptRecord) -> None:
        self._database().insert_attempt(
            conn,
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
            db = self._database()
            if not isinstance(db, SqliteDatabase):  # a server's store: its rows
                copy_store(self, copy)
                return copy
            target = copy._database()
            assert isinstance(target, SqliteDatabase)
            db.backup_into(target)
            # What this store has read holds for the copy too (the values are
            # immutable), as long as nobody else wrote in between.
            if db.data_version() == self._cache_version:
                copy._cache = dict(self._cache)
                copy._cache_version = target.data_version()
                copy._seen = self._seen  # a page copy: the same ids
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
    # The backend's data_version changes when another connection (another
    # process) commits: then the trials recorded since the cache's last
    # (`_seen`, ids growing in commit order) are read and appended as this
    # store's own are; when the cache is not such a prefix (another's commit
    # landed between its reads and this store's own write), or thousands of
    # trials came, every cached read is dropped and read anew. Trials are
    # immutable: the store appends, never updates or deletes.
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
        version = self._database().data_version()
        if version != self._cache_version:
            self._cache_version = version
            self._catch_up()

    def _catch_up(self) -> None:
        """Bring the cache up to the store's last trial: append the trials
        after `_seen`, or drop everything when that is not known."""
        seen = self._seen

        def read(conn: Any) -> Any:
            top = conn.execute("SELECT MAX(id) FROM trials").fetchone()[0] or 0
            if seen is None or not self._cache or not seen <= top <= seen + CATCH_UP_LIMIT:
                return top, None
            return top, self._rows_between(conn, seen, top)

        top, rows = self._read(read)
        if rows is None:
            self._cache.clear()
        elif rows[0]:
            with self._rows_of_records():
                self._append_to_cache(self._records_of(*rows))
        self._seen = top

    @staticmethod
    def _rows_between(conn: Any, low: int, high: int) -> tuple[list[Any], list[Any]]:
        """The trial and attempt rows of the trials low < id <= high."""
        trial_rows = conn.execute(
            "SELECT t.id, t.run_id, t.node, t.params, t.agent, t.skill, t.operator,"
            " t.completed, t.prediction, t.duration FROM trials AS t"
            " WHERE t.id > ? AND t.id <= ? ORDER BY t.id",
            (low, high),
        ).fetchall()
        attempt_rows = conn.execute(
            "SELECT a.trial_id, a.failures_before, a.outcome, a.duration, a.t_start"
            " FROM attempts AS a WHERE a.trial_id > ? AND a.trial_id <= ?"
            " ORDER BY a.trial_id, a.seq",
            (low, high),
        ).fetchall()
        return trial_rows, attempt_rows

    def _appended(self, records: list[TrialRecord], ids: list[int]) -> None:
        """This store's own trials, just committed with `ids`, into the cache:
        right after what it holds, unless another writer's trials came in
        between (then the cache is no prefix, and is read anew at the next
        commit noticed)."""
        with self._lock:
            if self._seen is not None:
                self._seen = max(ids) if min(ids) == self._seen + 1 else None
            self._append_to_cache(records)

    @property
    def _bound(self) -> int:
        """The highest trial id a read for the cache may take."""
        return _NO_BOUND if self._seen is None else self._seen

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
            raise StoreError(f"{self.path}: damaged model store: {e}") from None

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
        bound = self._bound  # what the cache holds, no later trial

        def read(conn: Any) -> Any:
            rows = conn.execute(
                "SELECT t.params, a.failures_before, a.outcome, a.duration FROM attempts AS a"
                " JOIN trials AS t ON a.trial_id = t.id"
                " WHERE t.agent = ? AND t.skill = ? AND t.operator IS NULL AND t.id <= ?"
                " ORDER BY t.id, a.seq",
                (agent, skill, bound),
            ).fetchall()
            return rows

        rows = self._read(read)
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
        bound = self._bound  # what the cache holds, no later trial

        def read(conn: Any) -> Any:
            trials = conn.execute(
                "SELECT t.duration, t.prediction, t.completed, t.run_id, t.node,"
                " (SELECT COUNT(*) FROM attempts AS a"
                "  WHERE a.trial_id = t.id AND a.outcome = 'catastrophic')"
                " FROM trials AS t"
                " WHERE t.agent = ? AND t.skill = ? AND t.operator = ? AND t.id <= ?"
                " ORDER BY t.id",
                (agent, skill, operator, bound),
            ).fetchall()
            attempts = conn.execute(
                "SELECT a.failures_before, a.outcome, a.duration FROM attempts AS a"
                " JOIN trials AS t ON a.trial_id = t.id"
                " WHERE t.agent = ? AND t.skill = ? AND t.operator = ? AND t.id <= ?"
                " ORDER BY t.id, a.seq",
                (agent, skill, operator, bound),
            ).fetchall()
            return trials, attempts

        trials, attempts = self._read(read)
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
        bound = self._bound  # what the cache holds, no later trial

        def read(conn: Any) -> Any:
            rows = conn.execute(
                "SELECT duration FROM trials WHERE id IN ("
                " SELECT MIN(id) FROM trials"
                " WHERE agent = ? AND skill = ? AND operator IS NOT NULL"
                " AND operator IS DISTINCT FROM CAST(? AS TEXT)"
                " AND completed = 1 AND id <= ? GROUP BY operator)"
                " ORDER BY id",
                (agent, skill, excluding, bound),
            ).fetchall()
            return rows

        rows = self._read(read)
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
        def read(conn: Any) -> Any:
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
            return trial_rows, attempt_rows

        trial_rows, attempt_rows = self._read(read)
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
        def read(conn: Any) -> Any:
            rows = conn.execute(
                "SELECT DISTINCT operator FROM trials WHERE operator IS NOT NULL ORDER BY operator"
            ).fetchall()
            return rows

        rows = self._read(read)
        return [r[0] for r in rows]

    def skills(self) -> list[tuple[str, str]]:
        """Every (agent, skill) with a recorded trial, by anyone, sorted."""
        def read(conn: Any) -> Any:
            rows = conn.execute(
                "SELECT DISTINCT agent, skill FROM trials ORDER BY agent, skill"
            ).fetchall()
            return rows

        rows = self._read(read)
        return [(a, s) for a, s in rows]

    def runs(self) -> list[str]:
        """Every run id, in the order runs were first recorded (to check
        whether a run or a calibration file is already in the store)."""
        def read(conn: Any) -> Any:
            rows = conn.execute(
                "SELECT run_id FROM trials GROUP BY run_id ORDER BY MIN(id)"
            ).fetchall()
            return rows

        rows = self._read(read)
        return [r[0] for r in rows]

    def counts(self) -> dict[str, int]:
        """{"trials": ..., "attempts": ...}."""
        def read(conn: Any) -> Any:
            trials = conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
            attempts = conn.execute("SELECT COUNT(*) FROM attempts").fetchone()[0]
            return trials, attempts

        trials, attempts = self._read(read)
        return {"trials": trials, "attempts": attempts}

    def revision(self) -> tuple[int, int]:
        """A cheap token that changes whenever a write is committed, by this
        store object or by any other connection or process: keep a model
        built from the store until the token changes (building a system
        model from thousands of attempts takes milliseconds)."""
        with self._lock:
            # data_version changes on other connections' commits only.
            return (self._writes, self._database().data_version())

    def integrity_check(self) -> str:
        """The backend's check of the whole store: SQLite's `PRAGMA
        integrity_check` and foreign-key check, or the open's checks again
        on PostgreSQL. "ok" for an intact store, otherwise the problems."""
        with self._lock:
            return self._database().integrity_check()

    # ----------------------------------------------------------------- teams

    def teams(self, operator: str | None = None) -> list[tuple[str | None, int, int]]:
        """(team, trials, completed trials) of `operator` (or of everyone),
        by team, sorted (no team, None, first): which teams an operator's
        history was made for. Learning is shared across teams: the models
        read every trial whatever its team."""
        if operator is not None:
            checks.name(operator, "operator")

        def read(conn: Any) -> Any:
            return conn.execute(
                "SELECT team, COUNT(*), SUM(completed) FROM trials"
                " WHERE operator IS NOT NULL AND (CAST(? AS TEXT) IS NULL OR operator = ?)"
                " GROUP BY team ORDER BY team IS NOT NULL, team",
                (operator, operator),
            ).fetchall()

        return [(team, int(n), int(done or 0)) for team, n, done in self._read(read)]

    def team_history(self, operator: str) -> list[tuple[str | None, str, str, float, bool]]:
        """One operator's trials in the order recorded: (team, agent, skill,
        duration, completed)."""
        checks.name(operator, "operator")

        def read(conn: Any) -> Any:
            return conn.execute(
                "SELECT team, agent, skill, duration, completed FROM trials"
                " WHERE operator = ? ORDER BY id",
                (operator,),
            ).fetchall()

        return [(t, a, s, d, bool(c)) for t, a, s, d, c in self._read(read)]

    # ----------------------------------------------------------------- copying

    def dump(self) -> tuple[list[tuple[TrialRecord, str | None]], list[str]]:
        """Everything the store holds, in its order: every trial with its
        team, and the run ids handed out (`copy_store`)."""

        def read(conn: Any) -> Any:
            trial_rows = conn.execute(
                "SELECT t.id, t.run_id, t.node, t.params, t.agent, t.skill, t.operator,"
                " t.completed, t.prediction, t.duration FROM trials AS t ORDER BY t.id"
            ).fetchall()
            attempt_rows = conn.execute(
                "SELECT a.trial_id, a.failures_before, a.outcome, a.duration, a.t_start"
                " FROM attempts AS a ORDER BY a.trial_id, a.seq"
            ).fetchall()
            teams = conn.execute("SELECT team FROM trials ORDER BY id").fetchall()
            runs = conn.execute("SELECT run_id FROM runs ORDER BY run_id").fetchall()
            return trial_rows, attempt_rows, teams, runs

        trial_rows, attempt_rows, teams, runs = self._read(read)
        with self._rows_of_records():
            records = self._records_of(trial_rows, attempt_rows)
        return [(r, t[0]) for r, t in zip(records, teams, strict=True)], [r[0] for r in runs]

    def load(self, trials: list[tuple[TrialRecord, str | None]], runs: list[str]) -> None:
        """Record a `dump` into this store, empty, in ONE transaction."""
        uids = [uuid.uuid4().hex for _ in trials]

        def write(conn: Any) -> None:
            there = conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
            there += conn.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
            if there:
                raise StoreError(
                    f"{self.path}: the store is not empty: copy only into an empty one"
                )
            for (record, team), uid in zip(trials, uids, strict=True):
                self._insert_trial(conn, record, uid, team)
            for run_id in runs:
                conn.execute("INSERT INTO runs (run_id) VALUES (?)", (run_id,))

        self._write(write)
        self._writes += 1
        self._cache.clear()
        self._seen = None



# --------------------------------------------------------------------- helpers


def copy_store(source: ModelStore, target: ModelStore) -> dict[str, int]:
    """Copy every trial (its attempts and team) and run id of `source` into
    `target`, which must be empty, in order, in one write transaction; then
    check the counts agree. Returns the target's counts (with "runs")."""
    trials, runs = source.dump()
    target.load(trials, runs)
    want = {**source.counts(), "runs": len(runs)}
    got = {**target.counts(), "runs": len(target.dump()[1])}
    if want != got:
        raise StoreError(
            f"{target.path}: the copy holds {got}, not the {want} of {source.path}"
        )
    return got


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


def _records(records: Iterable[TrialRecord]) -> list[TrialRecord]:
    if isinstance(records, TrialRecord):
        raise StoreError("record_trials takes a list of TrialRecord; use record_trial for one")
    try:
        items = list(records)
    except TypeError:
        raise StoreError(f"records must be a sequence of TrialRecord, got {records!r}") from None
    for n, r in enumerate(items):
        if not isinstance(r, TrialRecord):
            raise StoreError(f"records[{n}] must be a TrialRecord, got {r!r}")
    return items


def _team(team: object) -> str | None:
    if team is None:
        return None
    return checks.name(team, "team")
