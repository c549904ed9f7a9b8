"""The model store's speed on both backends (`executive bench MISSION
--stores [--postgresql URL]`): with 1 and with 8 writer processes at once
on one store,

- `trials_per_s`: trials written a second, all writers together: each
  writer records tasks of one or two trials (a system segment, perhaps an
  operator's after a hand-off), one transaction a task, as a mission does;
- `decisions_per_s`: the mission's decisions a second, all writers
  together: each writer runs missions of its own seeds on the shared store
  (reading the models, recording every trial as it ends, noticing the
  others' commits), the decisions counted from its events.

Each figure is the total over the writers divided by the wall time from
the first writer's start to the last one's end; the writers are processes
started first and released together. The SQLite store is a file in a
temporary folder; the PostgreSQL one is the database at the URL given,
which must be empty (the bench writes its trials there and leaves them).
"""

from __future__ import annotations

import multiprocessing
import os
import random
import tempfile
import time
from typing import Any

from arbitration.context import ParamValue
from arbitration.records import AttemptRecord, TrialRecord
from arbitration.store import ModelStore
from executive.errors import BadInput
from trees.events import DecisionEvent

WRITERS = (1, 8)
TASKS = 400  # tasks recorded by the writers together, for trials_per_s
MISSIONS = 8  # missions run by the writers together, for decisions_per_s


def _tasks(writer: int, count: int) -> list[list[TrialRecord]]:
    rng = random.Random(writer)
    tasks = []
    for n in range(count):
        run_id, node = f"bench-w{writer}#{n}", f"square/side[{n % 4}]/dock_first"
        params: dict[str, ParamValue] = {"side": n % 4, "end": "first"}
        failed = rng.random() < 0.5
        system = TrialRecord(
            run_id=run_id, agent="manipulator", skill="manipulator.dock", operator=None,
            attempts=(AttemptRecord(0, "failure" if failed else "success", 10.0, 0.0),),
            completed=not failed, node=node, params=params,
        )  # fmt: skip
        task = [system]
        if failed:
            task.append(TrialRecord(
                run_id=run_id, agent="manipulator", skill="manipulator.dock",
                operator="bench", attempts=(AttemptRecord(0, "success", 30.0, 10.0),),
                completed=True, prediction=40.0, node=node, params=params,
            ))  # fmt: skip
        tasks.append(task)
    return tasks


class _Decisions:
    def __init__(self) -> None:
        self.count = 0

    def callback(self, event: object) -> None:
        if isinstance(event, DecisionEvent):
            self.count += 1

    def flush(self) -> None:
        pass


def _writer(job: tuple[str, str, str, int, int, Any]) -> tuple[int, float, float]:
    """One writer process: (how many done, start, end), wall clock."""
    kind, location, mission, writer, count, go = job
    go.wait()
    start = time.perf_counter()
    done = 0
    if kind == "trials":
        with ModelStore(location) as store:
            for task in _tasks(writer, count):
                done += store.record_trials(task)
    else:
        from executive.run import MissionSession, RunSpec

        with ModelStore(location) as store:
            for k in range(count):
                counter = _Decisions()
                spec = RunSpec(mission, seed=10_000 * writer + k, operator="novice")
                with MissionSession.prepare(spec, store=store, observers=[counter]) as session:
                    session.run()
                done += counter.count
    return done, start, time.perf_counter()


def _measure(kind: str, location: str, mission: str, writers: int, total: int) -> dict:
    context = multiprocessing.get_context("spawn")  # no store crosses a fork
    with context.Manager() as manager:
        go = manager.Event()
        each = max(1, total // writers)
        with context.Pool(writers) as pool:
            jobs = [(kind, location, mission, w, each, go) for w in range(writers)]
            pending = pool.map_async(_writer, jobs)
            time.sleep(0.5 + 0.1 * writers)  # every writer started and waiting
            go.set()
            results = pending.get(timeout=3600)
    done = sum(r[0] for r in results)
    wall = max(r[2] for r in results) - min(r[1] for r in results)
    return {"count": done, "seconds": wall, "per_s": done / wall}


def store_figures(
    mission: str, postgresql: str | None = None, tasks: int = TASKS, missions: int = MISSIONS
) -> dict:
    """{backend: {writers: {"trials_per_s", "decisions_per_s", ...}}}, the
    writers together recording `tasks` tasks, then running `missions`
    missions (at least one each)."""
    figures: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="store-bench-") as folder:
        locations = {"sqlite": os.path.join(folder, "bench.sqlite")}
        if postgresql is not None:
            try:
                with ModelStore(postgresql) as store:
                    if store.counts()["trials"] or store.runs():
                        raise BadInput(f"{store.path}: --postgresql takes an empty database")
            except ValueError as exc:
                raise BadInput(str(exc)) from None
            locations["postgresql"] = postgresql
        for backend, location in locations.items():
            ModelStore(location).close()  # the schema made before the writers race
            figures[backend] = {}
            for writers in WRITERS:
                trials = _measure("trials", location, mission, writers, tasks)
                ran = _measure("missions", location, mission, writers, missions)
                figures[backend][str(writers)] = {
                    "trials_per_s": trials["per_s"],
                    "trials_written": trials["count"],
                    "trials_seconds": trials["seconds"],
                    "decisions_per_s": ran["per_s"],
                    "decisions": ran["count"],
                    "decisions_seconds": ran["seconds"],
                }
            with ModelStore(location) as store:  # every trial the writers said they wrote
                written = sum(figures[backend][str(w)]["trials_written"] for w in WRITERS)
                bench = [r for r in store.runs() if r.startswith("bench-")]
                figures[backend]["bench_trials_stored"] = sum(
                    len(store.trials(run_id=r)) for r in bench
                )
                figures[backend]["bench_trials_written"] = written
    return figures


def text(figures: dict) -> str:
    lines = ["store speed (all writers together)",
             f"{'backend':<11} {'writers':>7} {'trials/s':>9} {'decisions/s':>11}"]  # fmt: skip
    for backend, by in figures.items():
        for writers in WRITERS:
            row = by[str(writers)]
            lines.append(
                f"{backend:<11} {writers:>7} {row['trials_per_s']:>9.0f} "
                f"{row['decisions_per_s']:>11.0f}"
            )
    if "postgresql" not in figures:
        lines.append("postgresql: not measured (give --postgresql URL of an empty database)")
    return "\n".join(lines)


def markdown(figures: dict) -> str:
    """The figures as a Markdown table (for EVALUATION.md's speed section:
    `executive bench --stores --json` writes `{"stores": figures}`)."""
    lines = [
        "| backend | writers | trials written/s | decisions/s |",
        "| --- | ---: | ---: | ---: |",
    ]
    for backend, by in figures.items():
        for writers in WRITERS:
            row = by[str(writers)]
            lines.append(
                f"| {backend} | {writers} | {row['trials_per_s']:.0f} | "
                f"{row['decisions_per_s']:.0f} |"
            )
    return "\n".join(lines)

