"""One console's worth of missions on a shared store, for the fleet test
(test_fleet.py): run as a process of its own.

    python fleet_worker.py STORE OUT WORKER COUNT READY GO

Signals READY (creates it), waits for GO to exist, then runs COUNT square
missions with the novice, one after another, on STORE (a PostgreSQL URL
that the other workers write to at the same time), seeds WORKER*1000 + k,
team `cell-WORKER`, each with its log at OUT/wWORKER-k.jsonl. Prints the
run ids it was given, one a line.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

if __name__ == "__main__":  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from executive.run import MissionSession, RunSpec

MISSION = str(Path(__file__).resolve().parents[2] / "missions" / "square.yaml")


def main(store: str, out: str, worker: int, count: int, ready: str, go: str) -> None:
    Path(ready).touch()
    while not Path(go).exists():
        time.sleep(0.005)
    for k in range(count):
        spec = RunSpec(MISSION, seed=worker * 1000 + k, operator="novice")
        log = Path(out) / f"w{worker}-{k:02d}.jsonl"
        with MissionSession.prepare(
            spec, store=store, log_path=str(log), team=f"cell-{worker}"
        ) as session:
            session.run()
            print(session.runtime.run_id, flush=True)


if __name__ == "__main__":
    a = sys.argv[1:]
    main(a[0], a[1], int(a[2]), int(a[3]), a[4], a[5])
