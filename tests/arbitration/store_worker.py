"""A separate writer process for the model store's tests (test_store.py).

    python store_worker.py write STORE WORKER COUNT PAUSE READY GO
        Signals READY (creates the file), waits for GO to exist, then opens
        STORE (possibly a file that does not exist yet, like the other
        writer) and records `make_tasks(WORKER, COUNT)`, one transaction per
        task, sleeping PAUSE seconds between tasks as a real process does
        other work between writes (with none, SQLite's busy handler lets one
        writer hold the file until it is done). Prints {"start": ...,
        "end": ...} (wall clock) when done.

    python store_worker.py open READY GO STORE...
        Signals READY, waits for GO, then opens each STORE (fresh files the other workers
        open at the same moment) and records one task in it.

    python store_worker.py seed READY GO STORE
        Signals READY, waits for GO, then opens STORE (a fresh file the
        other workers open at the same moment) and seeds it with
        `seed_trials()` once (`record_trials_once`), as a first run imports
        its calibration. Prints how many trials it recorded.

    python store_worker.py hang STORE MARKER    (STORE: a file or a PostgreSQL URL)
        Records `committed_tasks()`, then starts the transaction of
        `victim_task()` with ModelStore._insert_attempt patched so that, after
        the victim's first trial and some attempts of its second trial are
        inserted but before COMMIT, it creates MARKER (JSON: the trial id,
        the attempt seq, the WAL size before the transaction) and sleeps. The test
        then kills it (SIGKILL) or interrupts it (SIGINT: the interrupt is
        caught at the top, the store's own counts are printed, exit 130).

The record-making functions are imported by the tests too, so both sides
agree on exactly what was written.
"""

from __future__ import annotations

import json
import random
import signal
import sys
import time
from pathlib import Path

if __name__ == "__main__":  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from arbitration.records import AttemptRecord, TrialRecord
from arbitration.store import ModelStore

VICTIM_RUN = "victim"
HANG_AFTER_ATTEMPT = 3  # the victim blocks after inserting this attempt (seq) of its 2nd trial


def _trial(
    rng: random.Random,
    run_id: str,
    operator: str | None,
    node: str,
    t0: float,
    end_with_success: bool,
    max_attempts: int = 3,
    params: dict[str, object] | None = None,
) -> TrialRecord:
    n = rng.randint(1, max_attempts)
    attempts, t = [], t0
    for i in range(n):
        last = i == n - 1
        if last and end_with_success:
            outcome = "success"
        else:
            outcome = "catastrophic" if rng.random() < 0.1 else "failure"
        duration = round(rng.uniform(1.0, 60.0), 3) + rng.random() * 1e-6
        attempts.append(AttemptRecord(i, outcome, duration, t))
        t += duration
    return TrialRecord(
        run_id=run_id,
        agent="manipulator",
        skill=rng.choice(("manipulator.dock", "manipulator.grasp")),
        operator=operator,
        attempts=tuple(attempts),
        completed=end_with_success,
        prediction=round(rng.uniform(10, 90), 2) if operator is not None else None,
        node=node,
        params=params,
    )


def make_tasks(worker: int, count: int) -> list[list[TrialRecord]]:
    """`count` tasks of writer `worker`: each one trial by the system, or a
    system segment handed off to an operator who completes it."""
    rng = random.Random(1000 + worker)
    tasks = []
    for n in range(count):
        run_id = f"w{worker}-{n:04d}"
        node = f"square/side[{n % 4}]/dock_first"
        params = {"side": n % 4, "end": "first"}
        if rng.random() < 0.5:
            tasks.append([_trial(rng, run_id, None, node, 0.0, True, params=params)])
        else:
            system = _trial(rng, run_id, None, node, 0.0, False, params=params)
            t = system.attempts[-1].t_start + system.attempts[-1].duration
            operator = rng.choice(("alice", "bob"))
            tasks.append([system, _trial(rng, run_id, operator, node, t, True, params=params)])
    return tasks


def committed_tasks() -> list[list[TrialRecord]]:
    return make_tasks(7, 5)


def victim_task() -> list[TrialRecord]:
    """A hand-off: a long failed system segment (many rows, so uncommitted
    pages reach the WAL file), then the operator's segment it blocks in."""
    system = TrialRecord(
        run_id=VICTIM_RUN,
        agent="manipulator",
        skill="manipulator.dock",
        operator=None,
        attempts=tuple(AttemptRecord(i, "failure", 1.5, 1.5 * i) for i in range(400)),
        completed=False,
        node="square/side[0]/dock_first",
        params={"side": 0, "end": "first"},
    )
    operator = TrialRecord(
        run_id=VICTIM_RUN,
        agent="manipulator",
        skill="manipulator.dock",
        operator="alice",
        attempts=(
            *(AttemptRecord(i, "failure", 2.0, 600.0 + 2 * i) for i in range(6)),
            AttemptRecord(6, "success", 9.0, 612.0),
        ),
        completed=True,
        prediction=30.0,
        node="square/side[0]/dock_first",
    )
    return [system, operator]


def _write(path: str, worker: int, count: int, pause: float, ready: str, go: str) -> None:
    tasks = make_tasks(worker, count)
    Path(ready).touch()
    while not Path(go).exists():
        time.sleep(0.001)
    start = time.time()
    with ModelStore(path) as store:
        for task in tasks:
            store.record_trials(task)
            if pause:
                time.sleep(pause)
    print(json.dumps({"start": start, "end": time.time()}), flush=True)


def _open_at_once(ready: str, go: str, paths: list[str]) -> None:
    """Wait for GO, then open each store (fresh files, which the other
    processes open at the same moment) and record one trial in it."""
    record = make_tasks(9, 1)[0]
    Path(ready).touch()
    while not Path(go).exists():
        time.sleep(0.0005)
    for path in paths:
        with ModelStore(path) as store:
            store.record_trials(record)


SEED_PREFIX = "calibration:"


def seed_trials() -> list[TrialRecord]:
    """A calibration's worth of trials, every run id under SEED_PREFIX."""
    return [
        TrialRecord(
            run_id=f"{SEED_PREFIX}c{k}",
            agent="manipulator",
            skill="manipulator.dock",
            operator=None,
            attempts=(AttemptRecord(0, "success", 5.0 + k, 0.0),),
            completed=True,
        )
        for k in range(50)
    ]


def _seed(ready: str, go: str, path: str) -> None:
    records = seed_trials()
    Path(ready).touch()
    while not Path(go).exists():
        time.sleep(0.0005)
    with ModelStore(path) as store:
        print(store.record_trials_once(records, SEED_PREFIX), flush=True)


def _hang(path: str, marker: str) -> None:
    store = ModelStore(path)
    for task in committed_tasks():
        store.record_trials(task)
    if store.backend == "sqlite":
        store._conn.execute("PRAGMA cache_size = 1")  # spill uncommitted pages to the WAL file
    original = ModelStore._insert_attempt
    inserted = []

    def insert_then_hang(self, conn, trial_id, seq, attempt):
        original(self, conn, trial_id, seq, attempt)
        inserted.append(trial_id)
        if len(set(inserted)) == 2 and seq == HANG_AFTER_ATTEMPT:
            state = {"trial_id": trial_id, "seq": seq, "wal_before": wal_before}
            Path(marker + ".tmp").write_text(json.dumps(state))
            Path(marker + ".tmp").rename(marker)  # the test never sees it half-written
            while True:
                time.sleep(0.05)

    ModelStore._insert_attempt = insert_then_hang
    wal = Path(path + "-wal")
    wal_before = wal.stat().st_size if store.backend == "sqlite" and wal.exists() else 0
    try:
        store.record_trials(victim_task())
    except KeyboardInterrupt:
        ModelStore._insert_attempt = original
        print(json.dumps(store.counts()), flush=True)
        store.close()
        sys.exit(130)
    raise AssertionError("the victim transaction should not have finished")


def main(argv: list[str]) -> None:
    if argv[0] == "write":
        _write(argv[1], int(argv[2]), int(argv[3]), float(argv[4]), argv[5], argv[6])
    elif argv[0] == "open":
        _open_at_once(argv[1], argv[2], argv[3:])
    elif argv[0] == "seed":
        _seed(argv[1], argv[2], argv[3])
    elif argv[0] == "hang":
        _hang(argv[1], argv[2])
    else:
        raise SystemExit(f"unknown mode {argv[0]!r}")


if __name__ == "__main__":
    # A worker started from a background job inherits SIGINT ignored; the
    # interrupt test needs Python's own handler whatever started it.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    main(sys.argv[1:])
