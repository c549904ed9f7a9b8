"""The model store: every recorded attempt and trial, on SQLite.

The store is where the models' data lives between missions (MODEL.md,
"Updating the models"). It records each performer's part of each trial of a
task (a `TrialRecord`: agent, skill, operator or none for the autonomous
system, the attempts with their failures before, outcome, duration and sim
time, the run it belongs to) and hands back what the models are built from:
the system's attempts of an (agent, skill), an operator's history of an
(agent, skill), and the first-trial prior of the other operators.

Guarantees:

- Every write is one transaction (`BEGIN IMMEDIATE` ... `COMMIT`, rolled back
  on any exception, `KeyboardInterrupt` included), so a crash, a kill or a
  Ctrl-C leaves the store as it was before the write or after it, never in
  between. `record_trials` writes a task's segments together.
- Files are in WAL mode with a busy timeout, so several processes can write
  to one store at once without losing or corrupting rows.
- The schema version is `PRAGMA user_version` (`SCHEMA_VERSION`); a store
  written by a newer version, or a file that is not a store, is refused
  with a `ValueError` at open, as is a path that cannot be written.
- Queries are parameterised; nothing from a record is ever formatted into SQL.

Calibration data is exchanged as JSON lines, one trial per line with sorted
keys (`export_jsonl` / `import_jsonl`); an import checks every line first and
imports nothing if any line is bad, listing each as `path:line: problem`.
"""

from __future__ import annotations

import enum
import io
import json
import math
import os
import sqlite3
import threading
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from arbitration import checks
from arbitration.human import HumanHistory, HumanTrial
from arbitration.system import Attempt, SystemModel

SCHEMA_VERSION = 1
OUTCOMES = ("success", "failure", "catastrophic")
APPLICATION_ID = 0x534C4154  # "SLAT": marks an SQLite file as a model store
BUSY_TIMEOUT = 30.0  # seconds a writer waits for another writer's lock

TRIAL_KEYS = frozenset(
    {
        "agent",
        "attempts",
        "completed",
        "duration",
        "node",
        "operator",
        "prediction",
        "run_id",
        "skill",
    }
)
TRIAL_REQUIRED = frozenset({"agent", "attempts", "completed", "run_id", "skill"})
ATTEMPT_KEYS = frozenset({"duration", "failures_before", "outcome", "t_start"})


class _Everyone(enum.Enum):
    ALL = "all"

    def __repr__(self) -> str:
        return "ALL"


ALL = _Everyone.ALL
"""`operator=ALL` selects the system's trials and every operator's."""


def _name(value: object, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ValueError(f"{what} must be a non-empty string, got {value!r}")
    return value


@dataclass(frozen=True)
class AttemptRecord:
    """One attempt, as the executive saw it: failures of this performer
    earlier in this trial, the outcome (one of `OUTCOMES`), the duration in
    sim seconds and the sim time the attempt began."""

    failures_before: int
    outcome: str
    duration: float
    t_start: float

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "failures_before", checks.count(self.failures_before, "failures_before"))
        if not isinstance(self.outcome, str) or self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {', '.join(OUTCOMES)}, got {self.outcome!r}")
        set_(self, "duration", checks.duration(self.duration, "duration"))
        set_(self, "t_start", checks.duration(self.t_start, "t_start"))

    @property
    def success(self) -> bool:
        return self.outcome == "success"

    def to_attempt(self) -> Attempt:
        """The models' view of this attempt."""
        return Attempt(
            failures_before=self.failures_before,
            success=self.outcome == "success",
            duration=self.duration,
            catastrophic=self.outcome == "catastrophic",
        )


@dataclass(frozen=True)
class TrialRecord:
    """One performer's part of one execution of a task.

    `operator` is None for the autonomous system. `attempts` (at least one)
    are in the order they were made: attempt n has `failures_before == n`,
    since only a success ends the performer's part, and only the last one may
    succeed. `completed` says this performer finished the task (its last
    attempt succeeded); False means control passed on (hand-off, take-back,
    takeover). `prediction` is the N(j) made before an operator's trial (for
    P_to); a system trial has none. `duration` defaults to the sum of the
    attempts' durations. `node` is the tree node id, for information.
    """

    run_id: str
    agent: str
    skill: str
    operator: str | None
    attempts: tuple[AttemptRecord, ...]
    completed: bool
    prediction: float | None = None
    duration: float | None = None
    node: str | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        _name(self.run_id, "run_id")
        _name(self.agent, "agent")
        if "." in self.agent:
            raise ValueError(f"agent must not contain '.', got {self.agent!r}")
        _name(self.skill, "skill")
        agent, dot, action = self.skill.partition(".")
        if not dot or not action or agent != self.agent:
            raise ValueError(
                f"skill must be named 'agent.action' with agent {self.agent!r} "
                f"(e.g. {self.agent + '.dock'!r}), got {self.skill!r}"
            )
        if self.operator is not None:
            _name(self.operator, "operator")
        if self.node is not None:
            _name(self.node, "node")
        checks.flag(self.completed, "completed")
        set_(self, "attempts", _checked_attempts(self.attempts, self.completed))
        if self.prediction is not None:
            if self.operator is None:
                raise ValueError(
                    "prediction is the N(j) made before an operator's trial; "
                    "a system trial (operator None) has none"
                )
            set_(self, "prediction", checks.duration(self.prediction, "prediction"))
        if self.duration is None:
            set_(self, "duration", math.fsum(a.duration for a in self.attempts))
        else:
            set_(self, "duration", checks.duration(self.duration, "duration"))

    @property
    def t_start(self) -> float:
        """Sim time the trial (its first attempt) began."""
        return self.attempts[0].t_start

    def to_attempts(self) -> list[Attempt]:
        return [a.to_attempt() for a in self.attempts]

    def to_json(self) -> dict[str, Any]:
        """The calibration-data form: plain JSON values, every key present."""
        return {
            "agent": self.agent,
            "attempts": [
                {
                    "duration": a.duration,
                    "failures_before": a.failures_before,
                    "outcome": a.outcome,
                    "t_start": a.t_start,
                }
                for a in self.attempts
            ],
            "completed": self.completed,
            "duration": self.duration,
            "node": self.node,
            "operator": self.operator,
            "prediction": self.prediction,
            "run_id": self.run_id,
            "skill": self.skill,
        }

    @classmethod
    def from_json(cls, obj: object, run_id_prefix: str = "") -> TrialRecord:
        """A record from one line of calibration data (a decoded JSON object);
        ValueError says which key is missing, unknown or wrong."""
        if not isinstance(obj, dict):
            raise ValueError(f"a trial must be a JSON object, got {type(obj).__name__}")
        _check_keys(obj, TRIAL_KEYS, TRIAL_REQUIRED, "trial")
        raw_attempts = obj["attempts"]
        if not isinstance(raw_attempts, list):
            raise ValueError(f"attempts must be a list, got {raw_attempts!r}")
        attempts = []
        for n, raw in enumerate(raw_attempts):
            where = f"attempts[{n}]"
            if not isinstance(raw, dict):
                raise ValueError(f"{where} must be a JSON object, got {raw!r}")
            _check_keys(raw, ATTEMPT_KEYS, ATTEMPT_KEYS, where)
            try:
                attempts.append(AttemptRecord(**raw))
            except ValueError as e:
                raise ValueError(f"{where}.{e}") from None
        run_id = obj["run_id"]
        if isinstance(run_id, str) and run_id.strip():
            run_id = run_id_prefix + run_id
        return cls(
            run_id=run_id,
            agent=obj["agent"],
            skill=obj["skill"],
            operator=obj.get("operator"),
            attempts=tuple(attempts),
            completed=obj["completed"],
            prediction=obj.get("prediction"),
            duration=obj.get("duration"),
            node=obj.get("node"),
        )


def _checked_attempts(attempts: object, completed: bool) -> tuple[AttemptRecord, ...]:
    if isinstance(attempts, (str, bytes, dict)):
        raise ValueError(f"attempts must be a sequence of AttemptRecord, got {attempts!r}")
    try:
        items = tuple(attempts)  # type: ignore[arg-type]
    except TypeError:
        raise ValueError(
            f"attempts must be a sequence of AttemptRecord, got {attempts!r}"
        ) from None
    if not items:
        raise ValueError("attempts must hold at least one attempt (a trial with none is no data)")
    for n, a in enumerate(items):
        if not isinstance(a, AttemptRecord):
            raise ValueError(f"attempts[{n}] must be an AttemptRecord, got {a!r}")
        if a.failures_before != n:
            raise ValueError(
                f"attempts[{n}].failures_before must be {n} (the attempts before it in this "
                f"trial, all of them failures), got {a.failures_before}"
            )
        if a.success and n != len(items) - 1:
            raise ValueError(
                f"attempts[{n}] succeeded but is not the last attempt: a success ends the trial"
            )
        if n and a.t_start < items[n - 1].t_start:
            raise ValueError(
                f"attempts[{n}].t_start ({a.t_start}) is before attempts[{n - 1}].t_start "
                f"({items[n - 1].t_start}): attempts must be in the order they were made"
            )
    if completed != items[-1].success:
        if completed:
            raise ValueError(
                f"completed is true but the last attempt's outcome is {items[-1].outcome!r}: "
                "a performer completes a task by succeeding"
            )
        raise ValueError(
            "completed is false but the last attempt succeeded: a success completes the task"
        )
    return items


def _check_keys(obj: dict, allowed: frozenset, required: frozenset, what: str) -> None:
    missing = sorted(required - obj.keys())
    unknown = sorted(k for k in obj if k not in allowed)
    problems = []
    if missing:
        problems.append("missing key" + ("s " if len(missing) > 1 else " ") + ", ".join(missing))
    if unknown:
        problems.append(
            "unknown key" + ("s " if len(unknown) > 1 else " ") + ", ".join(map(repr, unknown))
        )
    if problems:
        raise ValueError(f"{what}: " + "; ".join(problems))


_SCHEMA = (
    """
    CREATE TABLE trials (
        id          INTEGER PRIMARY KEY,
        run_id      TEXT    NOT NULL,
        node        TEXT,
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
)
_TABLES = ("attempts", "trials")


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
        # Refuse foreign files before touching them. One read transaction, so
        # the version, the id and the tables are of one moment even while
        # another process is creating the same store.
        self._retry_busy(lambda: conn.execute("BEGIN"))
        try:
            self._check_header(conn)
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
            if self._check_header(conn) == 0:
                for statement in _SCHEMA:
                    conn.execute(statement)
                conn.execute(f"PRAGMA application_id = {APPLICATION_ID:d}")
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION:d}")
            conn.execute("COMMIT")
        except BaseException:
            _rollback(conn)
            raise

    def _check_header(self, conn: sqlite3.Connection) -> int:
        """The file's schema version; 0 for an empty database. Refuses
        anything that is not a store of a version this code reads."""
        version = conn.execute("PRAGMA user_version").fetchone()[0]
        app = conn.execute("PRAGMA application_id").fetchone()[0]
        names = [
            r[0]
            for r in conn.execute(
                "SELECT name FROM sqlite_master WHERE name NOT LIKE 'sqlite_%' ORDER BY name"
            )
        ]
        if version == 0 and app == 0 and not names:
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
        if version != SCHEMA_VERSION:
            raise ValueError(
                f"{self.path}: the store has unknown schema version {version} "
                f"(this code reads {SCHEMA_VERSION})"
            )
        missing = [t for t in _TABLES if t not in names]
        if missing:
            raise ValueError(
                f"{self.path}: damaged model store: missing table(s) {', '.join(missing)}"
            )
        return version

    def _retry_busy(self, action):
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
        return self._conn

    @contextmanager
    def _writing(self) -> Iterator[sqlite3.Connection]:
        """One write transaction; rolled back on any exception (Ctrl-C too)."""
        with self._lock:
            conn = self._connection()
            conn.execute("BEGIN IMMEDIATE")
            try:
                yield conn
                conn.execute("COMMIT")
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
            finally:
                _rollback(conn)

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
        return len(records)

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
        if not isinstance(run_id_prefix, str):
            raise ValueError(f"run_id_prefix must be a string, got {run_id_prefix!r}")
        name, lines = _read_lines(source)
        records: list[TrialRecord] = []
        errors: list[str] = []
        for lineno, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                obj = json.loads(line, object_pairs_hook=_no_duplicate_keys)
            except json.JSONDecodeError as e:
                errors.append(f"{name}:{lineno}: bad JSON: {e.msg} at column {e.colno}")
                continue
            except ValueError as e:
                errors.append(f"{name}:{lineno}: {e}")
                continue
            try:
                records.append(TrialRecord.from_json(obj, run_id_prefix))
            except ValueError as e:
                errors.append(f"{name}:{lineno}: {e}")
        if errors:
            count = len(errors)
            raise ValueError(
                f"{count} bad line{'s' if count > 1 else ''} in {name}; nothing imported:\n"
                + "\n".join(errors)
            )
        return self.record_trials(records)

    def _insert_trial(self, conn: sqlite3.Connection, record: TrialRecord) -> int:
        cursor = conn.execute(
            "INSERT INTO trials (run_id, node, agent, skill, operator, completed, prediction,"
            " duration, t_start) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                record.run_id,
                record.node,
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

    # ----------------------------------------------------------------- reading

    def system_attempts(self, agent: str, skill: str) -> list[Attempt]:
        """The autonomous system's attempts of (agent, skill), in the order
        they were recorded."""
        _name(agent, "agent")
        _name(skill, "skill")
        with self._reading() as conn:
            rows = conn.execute(
                "SELECT a.failures_before, a.outcome, a.duration FROM attempts AS a"
                " JOIN trials AS t ON a.trial_id = t.id"
                " WHERE t.agent = ? AND t.skill = ? AND t.operator IS NULL"
                " ORDER BY t.id, a.seq",
                (agent, skill),
            ).fetchall()
        return [_attempt(row) for row in rows]

    def system_model(self, agent: str, skill: str) -> SystemModel | None:
        """The system model of (agent, skill); None with no recorded attempts."""
        attempts = self.system_attempts(agent, skill)
        return SystemModel.from_attempts(attempts) if attempts else None

    def human_history(self, operator: str, agent: str, skill: str) -> HumanHistory:
        """One operator's trials of (agent, skill), oldest first, with their
        attempts (failures_before is the operator's own F_h)."""
        _name(operator, "operator")
        _name(agent, "agent")
        _name(skill, "skill")
        with self._reading() as conn:
            trials = conn.execute(
                "SELECT duration, prediction, completed FROM trials"
                " WHERE agent = ? AND skill = ? AND operator = ? ORDER BY id",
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
            trials=tuple(HumanTrial(time=d, prediction=p, completed=bool(c)) for d, p, c in trials),
            attempts=tuple(_attempt(row) for row in attempts),
        )

    def first_trial_mean(
        self, agent: str, skill: str, excluding: str | None = None
    ) -> float | None:
        """The prior of MODEL.md: the mean, over the operators other than
        `excluding`, of each one's first completed trial time of (agent,
        skill). None when no other operator has completed one."""
        _name(agent, "agent")
        _name(skill, "skill")
        if excluding is not None:
            _name(excluding, "excluding")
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
            params.append(_name(operator, "operator"))
            where.append("t.operator = ?")
        for column, value in (("agent", agent), ("skill", skill), ("run_id", run_id)):
            if value is not None:
                params.append(_name(value, column))
                where.append(f"t.{column} = ?")  # column names are ours, values are parameters
        condition = (" WHERE " + " AND ".join(where)) if where else ""
        with self._reading() as conn:
            trial_rows = conn.execute(
                "SELECT t.id, t.run_id, t.node, t.agent, t.skill, t.operator, t.completed,"
                " t.prediction, t.duration FROM trials AS t" + condition + " ORDER BY t.id",
                params,
            ).fetchall()
            attempt_rows = conn.execute(
                "SELECT a.trial_id, a.failures_before, a.outcome, a.duration, a.t_start"
                " FROM attempts AS a JOIN trials AS t ON a.trial_id = t.id"
                + condition
                + " ORDER BY a.trial_id, a.seq",
                params,
            ).fetchall()
        by_trial: dict[int, list[AttemptRecord]] = {}
        for trial_id, failures, outcome, duration, t_start in attempt_rows:
            by_trial.setdefault(trial_id, []).append(
                AttemptRecord(failures, outcome, duration, t_start)
            )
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
            )
            for trial_id, run, node, ag, sk, op, completed, prediction, duration in trial_rows
        ]

    def export_jsonl(
        self, target: str | os.PathLike[str] | IO[str], operator: str | _Everyone | None = ALL
    ) -> int:
        """Write trials as calibration data, one per line with sorted keys,
        in insertion order. `operator` as for `trials`. A path is replaced
        whole (written aside, then renamed); a text file is written to at
        its position. Returns the number of trials written."""
        records = self.trials(operator)
        lines = [json.dumps(r.to_json(), sort_keys=True, allow_nan=False) + "\n" for r in records]
        if isinstance(target, (str, os.PathLike)):
            # Written next to the target and renamed over it: a crash leaves
            # the old file or the new one, never half of it.
            final = Path(target)
            partial = final.with_name(f".{final.name}.{os.getpid()}.partial")
            try:
                with open(partial, "w", encoding="utf-8", newline="\n") as f:
                    f.writelines(lines)
                os.replace(partial, final)
            except OSError as e:
                with suppress(OSError):
                    partial.unlink()
                raise ValueError(f"{final}: cannot write: {e.strerror}") from None
        else:
            target.writelines(lines)
        return len(records)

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


def _attempt(row: tuple) -> Attempt:
    failures, outcome, duration = row
    return Attempt(
        failures_before=failures,
        success=outcome == "success",
        duration=duration,
        catastrophic=outcome == "catastrophic",
    )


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
    if path.is_dir():
        raise ValueError(f"{path}: is a directory, not a store file")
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


def _read_lines(source: str | os.PathLike[str] | IO[str]) -> tuple[str, list[str]]:
    if isinstance(source, (str, os.PathLike)):
        name = os.fspath(source)
        try:
            with open(source, encoding="utf-8") as f:
                return name, f.read().split("\n")
        except OSError as e:
            raise ValueError(f"{name}: cannot read: {e.strerror}") from None
        except UnicodeDecodeError as e:
            raise ValueError(f"{name}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    name = getattr(source, "name", None)
    if not isinstance(name, str):
        name = "<stream>"
    if isinstance(source, io.TextIOBase) or hasattr(source, "read"):
        text = source.read()
        if not isinstance(text, str):
            raise ValueError(f"{name}: must be opened as text, not bytes")
        # Only newlines end a line (str.splitlines would also split a JSON
        # string at U+2028 and the like).
        return name, text.replace("\r\n", "\n").split("\n")
    raise ValueError(f"source must be a path or a text file, got {source!r}")


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    obj: dict[str, Any] = {}
    for key, value in pairs:
        if key in obj:
            raise ValueError(f"duplicate key {key!r}")
        obj[key] = value
    return obj
