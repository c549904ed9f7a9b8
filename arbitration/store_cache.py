"""The model store's connection and its cache (`arbitration.store`'s room
for keeping what the models read).

`CachedStore` opens the backend a location names (`store_sqlite` for a path
or `:memory:`, `store_pg` for a `postgresql://` URL), guards its one
connection with a lock, refuses it in a forked process, and runs a body in
one read or one write transaction. Above that it keeps what the models read
in memory: this store's own writes append to the cache, and another
connection's commit (the backend's `data_version`) is read as the trials
recorded since, or drops the cache. `ModelStore` (arbitration/store.py) is
the API built on it; the reads that fill the cache are in
arbitration/store_reads.py.
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar, cast

from arbitration import checks, context
from arbitration.context import Params
from arbitration.human import HumanTrial
from arbitration.performer import Performer
from arbitration.records import AttemptRecord, TrialRecord
from arbitration.store_errors import StoreError
from arbitration.store_pg import PostgresDatabase, check_scheme, is_url
from arbitration.store_sqlite import SqliteDatabase
from arbitration.system import Attempt, SystemModel

BUSY_TIMEOUT = 30.0  # seconds a writer waits for another writer's lock, or for the server
CATCH_UP_LIMIT = 2000  # trials by others appended to the cache; more: read anew
_NO_BOUND = 2**63 - 1

_T = TypeVar("_T")


class CachedStore:
    """The connection and the cache beneath `arbitration.store.ModelStore`."""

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
        check_scheme(location)
        if is_url(location):
            self._db = PostgresDatabase(location, self.timeout)
        else:
            self._db = SqliteDatabase(location, self.timeout)
        self.path = self._db.location  # what messages name (a URL without its password)
        self.backend = self._db.kind  # "sqlite" or "postgresql"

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

