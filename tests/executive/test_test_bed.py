"""The test bed end to end: repairs are logged as repairs and never reach
the models' data; pure autonomy has no human watching; the layouts the sweep
draws are drivable."""

import json
from pathlib import Path

from arbitration.policies import get_policy
from arbitration.store import ModelStore
from executive.run import RunSpec, run_once

ROOT = Path(__file__).resolve().parents[2]
SQUARE = str(ROOT / "missions" / "square.yaml")


def events(path):
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


def test_a_repair_is_its_own_event_and_no_part_of_any_record(tmp_path):
    # seed 10 under `principled`: a system dock drops its beam, the next dock
    # begins by recovering it (found by scanning seeds; any such seed will do)
    log = tmp_path / "run.jsonl"
    with ModelStore(":memory:") as store:
        run_once(RunSpec(SQUARE, seed=10), store=store, log_path=str(log))
        records = store.trials(run_id="square#1")
    lines = events(log)
    repairs = [e for e in lines if e["event"] == "repair"]
    assert repairs, "seed 10 no longer drops a beam: pick another seed"
    for repair in repairs:
        attempt = next(e for e in lines if e["event"] == "attempt"
                       and e["t_end"] >= repair["t_end"] and e["node"] == repair["node"])
        assert attempt["repair"] == round(repair["t_end"] - repair["t_start"], 6) > 0
        began = round(attempt["t_start"] + attempt["switch_wait"] + attempt["repair"], 6)
        # the store holds the attempt from the end of the repair on, and only that
        held = [a for r in records if r.node == attempt["node"] for a in r.attempts
                if a.t_start == began]
        assert len(held) == 1
        assert held[0].duration == round(attempt["t_end"] - began, 6)


def test_pure_autonomy_has_no_human_watching(tmp_path):
    assert get_policy("autonomous").operator_watches is False
    assert all(get_policy(name).operator_watches
               for name in ("principled", "operator", "threshold:2"))
    log = tmp_path / "auto.jsonl"
    # the expert notices a stuck crane in 3 s; under autonomy nobody looks
    result = run_once(RunSpec(SQUARE, seed=2968811710, operator="expert",
                              policy="autonomous"), log_path=str(log))
    assert result.crane_jams >= 1
    kinds = {e["kind"] for e in events(log) if e["event"] == "decision"}
    assert "takeover" not in kinds
