"""A fleet on one store (issue 25): `executive store migrate` between the
backends, teams, a run that loses its database mid-mission, and eight
processes running missions at once against one PostgreSQL store."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path
from urllib.parse import urlsplit

import pytest

from arbitration.store import ModelStore
from executive.cli import main
from executive.run import MissionSession, RunCrashed, RunSpec
from tests.arbitration.builders import trial

ROOT = Path(__file__).resolve().parents[2]
WORKER = Path(__file__).resolve().parent / "fleet_worker.py"
SQUARE = str(ROOT / "missions" / "square.yaml")


def without_wall_clock(path: Path) -> list[str]:
    """The log's lines less what the wall clock wrote (`wall_*`, `started_at`)."""
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        event = json.loads(line)
        event = {k: v for k, v in event.items() if not k.startswith("wall_")}
        event.pop("started_at", None)
        lines.append(json.dumps(event, separators=(",", ":")))
    return lines


def stored_attempts(store: ModelStore, run_id: str) -> Counter:
    return Counter(
        (t.node, t.skill, t.operator or "system", a.failures_before, a.outcome)
        for t in store.trials(run_id=run_id)
        for a in t.attempts
    )


def logged_attempts(path: Path) -> tuple[str, Counter]:
    """The run id and the attempts a run's log says it made, as the store
    keeps them (an aborted attempt is no sample of the skill: not kept)."""
    events = [json.loads(line) for line in path.read_text().splitlines()]
    run_id = events[0]["run_id"]
    return run_id, Counter(
        (e["node"], e["skill"], e["by"], e["failures_before"], e["outcome"])
        for e in events
        if e["event"] == "attempt" and e["outcome"] != "aborted"
    )


# ------------------------------------------------------------ store migrate


def _filled(location: str) -> None:
    with ModelStore(location) as store:
        store.record_trials([trial(["failure", "success"], [3.0, 4.0], run_id="calibration:1")])
        store.record_trials([trial(["success"], [20.0], operator="ann", run_id="m#1")],
                            team="cell-a")  # fmt: skip
        store.record_trials([trial(["success"], [15.0], operator="ann", run_id="m#2")],
                            team="cell-b")  # fmt: skip
        store.new_run_id("m")


def test_migrate_copies_sqlite_into_postgresql_and_back(tmp_path, pg_cluster, capsys):
    source, back = str(tmp_path / "a.db"), str(tmp_path / "back.db")
    url = pg_cluster.new_database()
    _filled(source)
    assert main(["store", "migrate", source, url]) == 0
    assert "copied 3 trials, 4 attempts and 1 run ids" in capsys.readouterr().out
    assert main(["store", "migrate", url, back]) == 0
    assert "(counts checked)" in capsys.readouterr().out
    with ModelStore(source) as a, ModelStore(url) as b, ModelStore(back) as c:
        assert a.dump() == b.dump() == c.dump()
        assert a.dump()[1] == ["m#4"]
        assert [team for _, team in c.dump()[0]] == [None, "cell-a", "cell-b"]
        assert c.new_run_id("m") == a.new_run_id("m") == "m#5"  # the run ids came along


def test_migrate_refuses_bad_input_with_located_messages(tmp_path, pg_cluster, capsys):
    source = str(tmp_path / "a.db")
    _filled(source)
    url = pg_cluster.new_database()
    assert main(["store", "migrate", source, url]) == 0
    capsys.readouterr()
    cases = {
        (str(tmp_path / "missing.db"), str(tmp_path / "x.db")): "missing.db: no such model store",
        (source, url): ": the store is not empty: copy only into an empty one",
        (source, source): "a.db: the same store as the source",
    }
    damaged = tmp_path / "damaged.db"
    _filled(str(damaged))
    raw = sqlite3.connect(damaged)
    raw.execute("PRAGMA ignore_check_constraints = ON")
    raw.execute("UPDATE trials SET duration = -1 WHERE id = 2")
    raw.commit()
    raw.close()
    cases[(str(damaged), str(tmp_path / "y.db"))] = (
        f"{damaged}: damaged model store: trials row 2 is impossible (duration=-1"
    )
    notes = tmp_path / "notes.txt"
    notes.write_text("not a store\n" * 100)
    cases[(str(notes), str(tmp_path / "z.db"))] = f"{notes}: not a model store"
    for (src, dst), said in cases.items():
        assert main(["store", "migrate", src, dst]) == 2, (src, dst)
        err = capsys.readouterr().err
        assert said in err and "Traceback" not in err, err
        assert err.startswith("executive store: ")
    for made in ("x.db", "y.db", "z.db"):
        assert not (tmp_path / made).exists()  # a refused copy leaves no empty store behind


# -------------------------------------------------------------------- teams


def test_runs_record_their_team_and_inspect_shows_the_history_by_team(locate, capsys):
    store = locate("teams.db")
    for seed, team in ((0, "cell-a"), (1, "cell-b")):
        argv = ["run", SQUARE, "--seed", str(seed), "--store", store, "--team", team]
        assert main(argv) == 0
    assert main(["run", SQUARE, "--seed", "2", "--store", store]) == 0  # the default team
    capsys.readouterr()
    assert main(["inspect", "--store", store, "--operator", "novice", "--by-team"]) == 0
    out = capsys.readouterr().out
    with ModelStore(store) as s:
        teams = s.teams("novice")
        history = s.team_history("novice")
    assert [t for t, _, _ in teams] == ["cell-a", "cell-b", "default"]
    assert sum(n for _, n, _ in teams) == len(history) > 0
    for team, n, done in teams:
        assert f"{team:<20} {n:>6} {done:>9}" in out
    assert [t for t, *_ in history] == sorted(t for t, *_ in history)  # the runs in turn
    # bad input: located, exit 2
    assert main(["inspect", "--store", store, "--operator", "nobody", "--by-team"]) == 2
    assert "no trials of operator 'nobody'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as refused:  # argparse's refusal of the option
        main(["run", SQUARE, "--team", " padded "])
    assert refused.value.code == 2
    assert "argument --team: a name is 1 to 100 printable" in capsys.readouterr().err


def test_learning_is_shared_across_teams(tmp_path):
    """A run for one team decides on the operator's trials made for another:
    the same log as when every run was for one team."""
    logs = {}
    for layout in ("one", "two"):
        store = str(tmp_path / f"{layout}.db")
        for k in range(2):
            team = "cell-a" if layout == "one" or k == 0 else "cell-b"
            log = tmp_path / f"{layout}{k}.jsonl"
            with MissionSession.prepare(
                RunSpec(SQUARE, seed=k), store=store, log_path=str(log), team=team
            ) as session:
                session.run()
            logs[layout, k] = without_wall_clock(log)
    assert logs["one", 1] == logs["two", 1]


# ------------------------------------------------ losing the database mid-run


def test_a_run_that_loses_its_database_says_so_and_keeps_what_it_recorded(pg_cluster, tmp_path):
    url = pg_cluster.new_database()
    name = urlsplit(url).path.lstrip("/")
    admin = pg_cluster.url()
    import psycopg

    def sql(statement: str) -> None:
        with psycopg.connect(admin, autocommit=True) as conn:
            conn.execute(statement)

    class PullThePlug:
        """After the tenth attempt, the database refuses connections and
        the run's session is ended."""

        def __init__(self) -> None:
            self.attempts = 0

        def callback(self, event: object) -> None:
            if type(event).__name__ == "AttemptEvent":
                self.attempts += 1
                if self.attempts == 10:
                    sql(f'ALTER DATABASE "{name}" ALLOW_CONNECTIONS false')
                    sql(f"SELECT pg_terminate_backend(pid) FROM pg_stat_activity"
                        f" WHERE datname = '{name}'")  # fmt: skip

        def flush(self) -> None:
            pass

    log = tmp_path / "lost.jsonl"
    store = ModelStore(url, timeout=1.0)
    try:
        with (
            pytest.raises(RunCrashed, match="could not be reached for 1 s") as crashed,
            MissionSession.prepare(
                RunSpec(SQUARE), store=store, log_path=str(log), observers=[PullThePlug()]
            ) as session,
        ):
            session.run()
        run_id = session.runtime.run_id
    finally:
        store.close()
        sql(f'ALTER DATABASE "{name}" ALLOW_CONNECTIONS true')
    assert "the log" in str(crashed.value) and "ends 'crashed'" in str(crashed.value)
    events = [json.loads(line) for line in log.read_text().splitlines()]  # every line whole
    assert events[-1]["event"] == "end" and events[-1]["status"] == "CRASHED"
    assert "StoreUnavailable" in events[-1]["error"]
    with ModelStore(url) as after:
        kept = stored_attempts(after, run_id)
    _, logged = logged_attempts(log)
    assert kept and not kept - logged  # what was recorded before the loss is there, whole


# ------------------------------------------------ eight processes, one store


@pytest.mark.slow
def test_eight_processes_share_one_postgresql_store(pg_cluster, tmp_path):
    """8 processes x 25 missions, one operator, one database: every trial of
    every log is in the store once; then a mission on the store decides as
    the same mission on an SQLite copy made by `store migrate`."""
    url = pg_cluster.new_database()
    ModelStore(url).close()  # the schema made once, before the race to seed it
    workers, missions = 8, 25
    go = tmp_path / "go"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    procs = [
        subprocess.Popen(
            [
                *(sys.executable, str(WORKER), url, str(tmp_path)),
                *(str(w), str(missions), str(tmp_path / f"ready{w}"), str(go)),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for w in range(workers)
    ]
    try:
        deadline = time.monotonic() + 120
        while not all((tmp_path / f"ready{w}").exists() for w in range(workers)):
            assert time.monotonic() < deadline and all(p.poll() is None for p in procs)
            time.sleep(0.05)
        go.touch()
        outputs = []
        for proc in procs:
            out, err = proc.communicate(timeout=1800)
            assert proc.returncode == 0, err
            outputs.append(out.split())
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
    run_ids = [r for out in outputs for r in out]
    assert len(run_ids) == len(set(run_ids)) == workers * missions
    logs = sorted(tmp_path.glob("w*-*.jsonl"))
    assert len(logs) == workers * missions
    with ModelStore(url) as store:
        assert store.integrity_check() == "ok"
        total = 0
        for log in logs:
            run_id, logged = logged_attempts(log)
            assert stored_attempts(store, run_id) == logged, log.name  # none lost, none twice
            total += sum(logged.values())
        calibration = sum(
            len(t.attempts) for t in store.trials() if t.run_id.startswith("calibration:")
        )
        assert store.counts()["attempts"] == total + calibration  # nothing else either
        assert {t for t, _, _ in store.teams("novice")} == {f"cell-{w}" for w in range(workers)}
    copy = tmp_path / "copy.db"
    assert main(["store", "migrate", url, str(copy)]) == 0
    after = {}
    for kind, location in (("postgresql", url), ("sqlite", str(copy))):
        log = tmp_path / f"after-{kind}.jsonl"
        assert main(["run", SQUARE, "--seed", "77", "--store", location, "--log", str(log)]) == 0
        after[kind] = without_wall_clock(log)
    assert after["postgresql"] == after["sqlite"]
    assert json.loads(after["sqlite"][0])["run_id"] == f"square#{workers * missions + 1}"
